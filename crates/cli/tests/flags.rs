//! The command line's flags as a new user meets them: defaults shown as written in the docs and
//! equal to the library's, `known`'s two modes both named, `--quiet` for `report`, and the
//! words of the summary the same as the flags'.

use std::path::{Path, PathBuf};
use std::process::Command;

use clap::Parser;
use ddgame_cli::commands::{Cli, Command as Sub};
use ddgame_engine::{SolveOptions, SweepOptions};

const BIN: &str = env!("CARGO_BIN_EXE_ddgame");

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json")
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(BIN).args(args).output().expect("ddgame runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn flag_defaults_are_the_library_defaults() {
    let cli = Cli::try_parse_from(["ddgame", "solve", "f.json", "--horizon", "3"]).unwrap();
    let Sub::Solve(a) = cli.command else {
        panic!("solve")
    };
    assert_eq!(
        a.opts,
        SolveOptions {
            horizon: 3,
            ..Default::default()
        }
    );
    let cli = Cli::try_parse_from(["ddgame", "sweep", "f.json", "--t-max", "4"]).unwrap();
    let Sub::Sweep(a) = cli.command else {
        panic!("sweep")
    };
    assert_eq!(
        a.opts,
        SweepOptions {
            t_max: 4,
            ..Default::default()
        }
    );
}

#[test]
fn help_prints_defaults_in_scientific_notation() {
    let (code, help, _) = run(&["solve", "--help"]);
    assert_eq!(code, 0);
    assert!(help.contains("[default: 1e12]"), "{help}");
    assert!(help.contains("[default: 1e-6]"), "{help}");
    let (_, help, _) = run(&["known", "--help"]);
    assert!(help.contains("[default: 1e-12]"), "{help}");
}

#[test]
fn known_without_a_mode_names_both() {
    let (code, _, err) = run(&["known", paper().to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--horizon") && err.contains("--infinite"),
        "{err}"
    );
}

#[test]
fn one_horizon_has_nothing_to_compare_and_says_so() {
    let (code, out, _) = run(&["sweep", paper().to_str().unwrap(), "--t-max", "1"]);
    assert_eq!(code, 0);
    assert!(!out.contains("NaN"), "{out}");
    assert!(out.contains("the test needs T_max ≥ 2"), "{out}");
}

#[test]
fn report_summary_speaks_the_flags_words_and_quiet_silences_it() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("flags_report");
    let d = dir.to_str().unwrap();
    let paper = paper();
    let report = [
        "report",
        paper.to_str().unwrap(),
        "--t-max",
        "5",
        "--out-dir",
        d,
    ];
    let (code, out, _) = run(&report);
    assert_eq!(code, 0);
    assert!(out.contains("sweep T = 1..5 (window)"), "{out}");
    let (code, out, _) = run(&[&["--quiet"], &report[..]].concat());
    assert_eq!(code, 0);
    assert_eq!(out, "");
    assert!(dir.join("report.json").is_file());
}

#[test]
fn global_options_are_listed_apart_from_the_commands() {
    let (code, help, _) = run(&["check", "--help"]);
    assert_eq!(code, 0);
    let heading = help.find("Global options:").expect("a global heading");
    let quiet = help.find("--quiet").expect("--quiet listed");
    let rank = help.find("--rank-tol").expect("check's own flag");
    assert!(rank < heading && heading < quiet, "{help}");
}

#[test]
fn a_list_of_negative_numbers_is_read_as_numbers() {
    let cli = Cli::try_parse_from([
        "ddgame",
        "simulate",
        "f.json",
        "--lengths",
        "10",
        "--initial-state",
        "-1,-2.5,-1e-3",
    ])
    .unwrap();
    let Sub::Simulate(a) = cli.command else {
        panic!("simulate")
    };
    assert_eq!(a.opts.initial_state, Some(vec![-1.0, -2.5, -1e-3]));
}

#[test]
fn the_rank_tolerance_has_one_json_shape() {
    let shape = |extra: &[&str]| {
        let (code, out, err) = run(&[&["check", paper().to_str().unwrap()], extra].concat());
        assert_eq!(code, 0, "{err}");
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
        doc["rank_tolerance"].clone()
    };
    assert_eq!(
        shape(&[]),
        serde_json::json!({"kind": "default", "value": null})
    );
    assert_eq!(
        shape(&["--rank-tol", "1e-8"]),
        serde_json::json!({"kind": "relative", "value": 1e-8})
    );
    assert_eq!(
        shape(&["--rank-abs-tol", "1e-9"]),
        serde_json::json!({"kind": "absolute", "value": 1e-9})
    );
}

/// The paper's problem with its record cut to `samples` and, if `keep_system` is false, without
/// its known system: written into a scratch folder.
fn paper_cut(name: &str, samples: usize, keep_system: bool) -> PathBuf {
    let mut doc = paper_json();
    for field in ["u", "y"] {
        let rows = doc["data"][0][field].as_array_mut().unwrap();
        rows.truncate(samples);
    }
    if !keep_system {
        doc.as_object_mut().unwrap().remove("system");
    }
    write_problem(name, &doc)
}

/// `doc` (a problem file's JSON) written into a scratch folder.
fn write_problem(name: &str, doc: &serde_json::Value) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("problem.json");
    std::fs::write(&path, doc.to_string()).unwrap();
    path
}

fn paper_json() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(paper()).unwrap()).unwrap()
}

/// `simulate FILE ARGS -o OUT` of the binary, which must succeed.
fn simulate(file: &Path, args: &[&str], out: &Path) {
    let (code, _, err) = run(&[
        &["simulate", file.to_str().unwrap()],
        args,
        &["-o", out.to_str().unwrap()],
    ]
    .concat());
    assert_eq!(code, 0, "{err}");
}

/// `report FILE --t-max T --out-dir OUT` of the binary: its exit code, stdout, stderr, and
/// the report.json it wrote (null when none).
fn report(file: &Path, t_max: &str, out_dir: &Path) -> (i32, String, String, serde_json::Value) {
    let (code, out, err) = run(&[
        "report",
        file.to_str().unwrap(),
        "--t-max",
        t_max,
        "--out-dir",
        out_dir.to_str().unwrap(),
    ]);
    let doc = std::fs::read_to_string(out_dir.join("report.json"))
        .map(|text| serde_json::from_str(&text).unwrap())
        .unwrap_or(serde_json::Value::Null);
    (code, out, err, doc)
}

#[test]
fn report_caps_t_max_at_t_limit_with_a_note() {
    let file = paper_cut("flags_cap", 60, true);
    let out_dir = file.with_file_name("out");
    let (code, out, err, report) = report(&file, "500", &out_dir);
    assert_eq!(code, 0, "{err}");
    let t_limit = report["check"]["t_limit"].as_u64().unwrap();
    assert!(t_limit < 500);
    assert_eq!(
        report["sweep"]["horizons"].as_array().unwrap().len() as u64,
        t_limit
    );
    let note = format!("note: --t-max 500 capped at t_limit = {t_limit}");
    assert!(out.contains(&note), "{out}");
    assert!(report["notes"][0].as_str().unwrap().contains("capped"));
}

#[test]
fn report_says_why_the_known_game_is_not_compared() {
    let file = paper_cut("flags_known", 60, false);
    let out_dir = file.with_file_name("out");
    let (code, out, err, _) = report(&file, "3", &out_dir);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("known game J^i(x1): not compared, the file gives no \"system\""),
        "{out}"
    );
    let file = paper_cut("flags_known_given", 60, true);
    let (_, out, _, _) = report(&file, "3", &out_dir);
    assert!(!out.contains("not compared"), "{out}");
    assert!(out.contains("known game J^i(x1) = "), "{out}");
}

#[test]
fn a_wrong_size_q_is_reported_against_its_own_field() {
    let eye3 = serde_json::json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]);
    for i in 0..2 {
        let mut doc = paper_json();
        doc["players"][i]["q"] = eye3.clone();
        let file = write_problem(&format!("flags_q{i}"), &doc);
        let (code, _, err) = run(&["check", file.to_str().unwrap()]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains(&format!("players[{i}].q: is 3×3, expected p × p = 2×2"))
                && err.contains("data[0].y has p = 2 outputs"),
            "{err}"
        );
    }
}

#[test]
fn swapped_inputs_and_outputs_are_suggested() {
    // With D = 0 the outputs follow from the past window, so, read as inputs, they are not
    // independent of it: the error a swapped record meets.
    let mut doc = paper_json();
    doc["system"]["d"] = serde_json::json!([[0.0, 0.0], [0.0, 0.0]]);
    let strictly_proper = write_problem("flags_swap", &doc);
    let simulated = strictly_proper.with_file_name("simulated.json");
    simulate(&strictly_proper, &["--lengths", "300"], &simulated);
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&simulated).unwrap()).unwrap();
    for part in ["/data/0", "/initial"] {
        let part = doc.pointer_mut(part).unwrap();
        let u = part["u"].take();
        part["u"] = part["y"].take();
        part["y"] = u;
    }
    let swapped = write_problem("flags_swap", &doc);
    let (code, _, err) = run(&["solve", swapped.to_str().unwrap(), "--horizon", "3"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("u and y are swapped"), "{err}");
}

#[test]
fn the_memory_budget_error_names_its_flag() {
    let (code, _, err) = run(&["check", paper().to_str().unwrap(), "--max-elements", "1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--max-elements"), "{err}");
}

#[test]
fn a_t_limit_the_probe_budget_capped_does_not_cap_the_report() {
    // 30 000 samples: the search for t_limit stops at the 2e9-flop probe budget near L = 30, so
    // t_limit is a lower bound, and the sweep itself judges T = 40.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("flags_capped_search");
    std::fs::create_dir_all(&dir).unwrap();
    let long = dir.join("long.json");
    simulate(&paper(), &["--lengths", "30000"], &long);
    let out_dir = dir.join("out");
    let (code, out, err, report) = report(&long, "40", &out_dir);
    assert_eq!(code, 0, "{err}");
    assert_eq!(report["check"]["t_limit_capped"], true);
    let t_limit = report["check"]["t_limit"].as_u64().unwrap();
    assert!(t_limit < 40, "t_limit {t_limit}");
    assert_eq!(report["sweep"]["horizons"].as_array().unwrap().len(), 40);
    assert!(out.contains(&format!("t_limit ≥ {t_limit}")), "{out}");
    assert!(!out.contains("note:"), "{out}");
}

#[test]
fn a_noisy_record_keeps_to_the_memory_budget_too() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("flags_noisy_budget");
    std::fs::create_dir_all(&dir).unwrap();
    let noisy = dir.join("noisy.json");
    simulate(
        &paper(),
        &["--lengths", "2000", "--output-noise", "0.01"],
        &noisy,
    );
    let file = noisy.to_str().unwrap();
    for args in [
        vec!["check", file],
        vec!["sweep", file, "--t-max", "5"],
        vec!["solve", file, "--horizon", "3", "--estimator", "iv"],
    ] {
        let (code, _, err) = run(&[&args[..], &["--max-elements", "1000"]].concat());
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains("at most 1000 allowed") && err.contains("--max-elements"),
            "{err}"
        );
    }
}
