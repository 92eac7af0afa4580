//! `ddgame init`: a problem file from a recorded u and y that the other commands take as it is,
//! with T_ini from the lag, the record's last samples as the initial window, and its refusals.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_ddgame");

/// A scratch folder with the paper's record as `rec/u.csv` (with a header) and `rec/y.csv`
/// (whitespace separated), and the record's rows.
fn record(name: &str) -> (PathBuf, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("init")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("rec")).unwrap();
    std::fs::create_dir_all(dir.join("proj")).unwrap();
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(paper).unwrap()).unwrap();
    let rows =
        |f: &str| -> Vec<Vec<f64>> { serde_json::from_value(doc["data"][0][f].clone()).unwrap() };
    let (u, y) = (rows("u"), rows("y"));
    let text = |rows: &[Vec<f64>], sep: &str| -> String {
        rows.iter()
            .map(|r| {
                r.iter()
                    .map(|v| format!("{v:?}"))
                    .collect::<Vec<_>>()
                    .join(sep)
                    + "\n"
            })
            .collect()
    };
    std::fs::write(dir.join("rec/u.csv"), format!("u1,u2\n{}", text(&u, ","))).unwrap();
    std::fs::write(dir.join("rec/y.csv"), text(&y, " ")).unwrap();
    (dir, u, y)
}

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .current_dir(dir)
        .args(args)
        .output()
        .expect("ddgame runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

const INIT: [&str; 7] = [
    "init",
    "--u",
    "rec/u.csv",
    "--y",
    "rec/y.csv",
    "--inputs",
    "1,1",
];

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn the_drafted_file_is_solved_as_it_is() {
    let (dir, u, y) = record("drafted");
    let out = run(&dir, &[&INIT[..], &["-o", "proj/problem.json"]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("order n = 3, lag = 2: T_ini = 2"), "{err}");
    assert!(err.contains("players[1].reference"), "{err}");

    let doc = read_json(&dir.join("proj/problem.json"));
    assert_eq!(doc["t_ini"], 2);
    assert_eq!(doc["data"][0]["u"], "../rec/u.csv");
    assert_eq!(doc["data"][0]["y"], "../rec/y.csv");
    // The initial window is the record's last T_ini samples, bit for bit.
    let n = u.len();
    assert_eq!(doc["initial"]["u"], serde_json::json!(u[n - 2..]));
    assert_eq!(doc["initial"]["y"], serde_json::json!(y[n - 2..]));
    assert!(doc["players"][0]["comment"]
        .as_str()
        .unwrap()
        .contains("placeholder"));

    let solve = run(&dir, &["solve", "proj/problem.json", "--horizon", "3"]);
    assert_eq!(solve.status.code(), Some(0), "{}", stderr(&solve));
    // The window is on the record's behavior: consistent for exact data.
    let check = run(&dir, &["check", "proj/problem.json"]);
    let check: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    assert_eq!(check["initial_consistent"], true);
}

#[test]
fn printed_it_names_the_files_from_here_and_takes_a_t_ini() {
    let (dir, _, y) = record("printed");
    let out = run(&dir, &[&INIT[..], &["--t-ini", "3"]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["t_ini"], 3);
    assert_eq!(doc["data"][0]["y"], "rec/y.csv");
    assert_eq!(doc["initial"]["y"], serde_json::json!(y[y.len() - 3..]));

    let out = run(&dir, &[&INIT[..], &["--t-ini", "1"]].concat());
    assert_eq!(out.status.code(), Some(0));
    assert!(
        stderr(&out).contains("less than the lag 2"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn it_refuses_what_it_cannot_draft_and_keeps_what_exists() {
    let (dir, _, _) = record("refusals");
    let target = dir.join("proj/problem.json");
    std::fs::write(&target, "mine").unwrap();
    let args = [&INIT[..], &["-o", "proj/problem.json"]].concat();
    let out = run(&dir, &args);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("pass --force"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "mine");
    let out = run(&dir, &[&args[..], &["--force"]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_eq!(read_json(&target)["t_ini"], 2);

    let cases: [(&[&str], &str); 5] = [
        (
            &["--inputs", "1,2"],
            "--inputs 1,2 adds up to m = 3, but rec/u.csv has 2 columns",
        ),
        (
            &["--inputs", "2,0"],
            "--inputs: every player needs at least one input",
        ),
        (&["--t-ini", "0"], "T_ini must be at least 1"),
        (&["--t-ini", "two"], "neither `auto` nor a whole number"),
        (
            &["-o", "rec/u.csv", "--force"],
            "is the data file given to --u",
        ),
    ];
    for (extra, message) in cases {
        let mut args: Vec<&str> = INIT.to_vec();
        if extra[0] == "--inputs" {
            args.truncate(5);
        }
        args.extend_from_slice(extra);
        let out = run(&dir, &args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(message), "{args:?}: {}", stderr(&out));
    }
    let out = run(
        &dir,
        &[
            "init",
            "--u",
            "rec/none.csv",
            "--y",
            "rec/y.csv",
            "--inputs",
            "2",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("none.csv"), "{}", stderr(&out));
}
