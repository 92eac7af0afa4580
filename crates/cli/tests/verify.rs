//! `ddgame verify` on the paper's problem file: a solution written by `solve` is certified
//! through `--profile`, the same profile with one player's first-stage gains moved by 1 % is
//! not, and bad profiles and flags exit 2 with a message that names the field or flag.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{json, Value};

const BIN: &str = env!("CARGO_BIN_EXE_ddgame");

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json")
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run ddgame")
}

fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "status {:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

fn write(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_vec(v).unwrap()).unwrap();
    p
}

/// Each player's (regret, |cost|) on the predictors.
fn regrets(doc: &Value) -> Vec<(f64, f64)> {
    doc["predictors"]["players"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["regret"].as_f64().unwrap(),
                p["cost"].as_f64().unwrap().abs(),
            )
        })
        .collect()
}

#[test]
fn a_solution_is_certified_through_a_profile_file_and_a_perturbed_one_is_not() {
    let dir = common::scratch("verify", "profile");
    let file = paper();
    let file = file.to_str().unwrap();
    let s = dir.join("s.json");
    let out = run(&["solve", file, "--horizon", "10", "-o", s.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let solved: Value = serde_json::from_slice(&std::fs::read(&s).unwrap()).unwrap();

    let doc = json_of(&run(&["verify", file, "--profile", s.to_str().unwrap()]));
    assert_eq!(doc["profile"], "file");
    assert_eq!(doc["game"], "finite");
    assert_eq!(doc["horizon"], 10);
    for (i, (r, j)) in regrets(&doc).into_iter().enumerate() {
        assert!(r.abs() <= 1e-10 * j, "player {i}: regret {r:e}, |J| = {j}");
        let cost = doc["predictors"]["players"][i]["cost"].as_f64().unwrap();
        let want = solved["cost"][i].as_f64().unwrap();
        assert!(
            (cost - want).abs() <= 1e-10 * want.abs(),
            "{cost} vs {want}"
        );
    }
    assert!(doc["true_system"]["players"].is_array());

    // The default source, Algorithm 1's equilibrium, is the same certificate.
    let direct = json_of(&run(&["verify", file, "--horizon", "10"]));
    assert_eq!(direct["profile"], "equilibrium");
    for (a, b) in regrets(&direct).into_iter().zip(regrets(&doc)) {
        assert!((a.0 - b.0).abs() <= 1e-10 * a.1 && (a.1 - b.1).abs() <= 1e-10 * a.1);
    }

    // Player 1's K_1 and L_1 off by 1 %.
    let mut moved = solved.clone();
    for x in moved["stages"][0]["k"][0].as_array_mut().unwrap() {
        *x = json!(x.as_f64().unwrap() * 1.01);
    }
    let l = moved["stages"][0]["l"][0].as_f64().unwrap();
    moved["stages"][0]["l"][0] = json!(1.01 * l + 0.01);
    let p = write(&dir, "moved.json", &moved);
    let doc = json_of(&run(&["verify", file, "--profile", p.to_str().unwrap()]));
    let (r, j) = regrets(&doc)[0];
    eprintln!("perturbed profile: player 1's regret {r:e} (|J| = {j})");
    assert!(r > 1e-7 * j, "player 1: regret {r:e}, |J| = {j}");
    let sys = doc["true_system"]["players"][0]["regret"].as_f64().unwrap();
    assert!(sys > 1e-7 * j, "true system: {sys:e}");
}

#[test]
fn a_stationary_profile_file_is_the_receding_horizon_certificate() {
    let dir = common::scratch("verify", "stationary");
    let file = paper();
    let file = file.to_str().unwrap();
    let sweep = json_of(&run(&["sweep", file, "--t-max", "20"]));
    let h = &sweep["horizons"][19];
    let p = write(&dir, "k.json", &json!({"k": h["k1"], "l": h["l1"]}));
    let doc = json_of(&run(&["verify", file, "--profile", p.to_str().unwrap()]));
    let receding = json_of(&run(&["verify", file, "--horizon", "20", "--receding"]));
    assert_eq!(doc["game"], "infinite");
    assert_eq!(receding["profile"], "receding");
    for (a, b) in regrets(&doc).into_iter().zip(regrets(&receding)) {
        assert!((a.0 - b.0).abs() <= 1e-8 * a.1, "{a:?} vs {b:?}");
    }
}

fn fails_with(args: &[&str], needle: &str) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
}

#[test]
fn bad_profiles_and_flags_exit_2_naming_the_field() {
    let dir = common::scratch("verify", "bad");
    let file = paper();
    let file = file.to_str().unwrap();
    // T_ini = 2, m = 2, p = 2: d_0 = 8, d_1 = 10.
    let row = |n: usize| json!(vec![0.0; n]);
    let short = write(
        &dir,
        "short.json",
        &json!({"stages": [{"k": [row(8), row(8)], "l": [0.0, 0.0]},
                           {"k": [row(10), row(9)], "l": [0.0, 0.0]}]}),
    );
    fails_with(
        &["verify", file, "--profile", short.to_str().unwrap()],
        "stages[1]: expected k 2 × 10 and l 2 entries",
    );
    let rows = write(&dir, "rows.json", &json!({"k": [row(8)], "l": [0.0, 0.0]}));
    fails_with(
        &["verify", file, "--profile", rows.to_str().unwrap()],
        "k: expected k 2 × 8",
    );
    let both = write(
        &dir,
        "both.json",
        &json!({"k": [row(8), row(8)], "l": [0.0, 0.0], "stages": []}),
    );
    fails_with(
        &["verify", file, "--profile", both.to_str().unwrap()],
        "expected `stages`",
    );
    let stages = write(
        &dir,
        "one.json",
        &json!({"stages": [{"k": [row(8), row(8)], "l": [0.0, 0.0]}]}),
    );
    fails_with(
        &[
            "verify",
            file,
            "--profile",
            stages.to_str().unwrap(),
            "--horizon",
            "3",
        ],
        "1 stages, but --horizon 3",
    );
    fails_with(&["verify", file, "--horizon", "0"], "--horizon 0");
    fails_with(&["verify", file], "--horizon");
    fails_with(
        &[
            "verify",
            file,
            "--horizon",
            "5",
            "--receding",
            "--profile",
            stages.to_str().unwrap(),
        ],
        "--profile",
    );
    fails_with(
        &[
            "verify",
            file,
            "--profile",
            dir.join("missing.json").to_str().unwrap(),
        ],
        "missing.json",
    );
}
