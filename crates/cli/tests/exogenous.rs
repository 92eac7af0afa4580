//! The `ddgame` binary on problem files with exogenous signals: each broken rule exits with
//! status 2 and names the field. The files are the paper's `testdata/paper/problem.json` with a
//! declared signal `r` (recorded as zeros, so every record and the initial window are valid) and
//! one thing broken.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{json, Value};

const BIN: &str = env!("CARGO_BIN_EXE_ddgame");

/// The paper's problem file with the signal `r` declared, recorded and given a future of `steps`.
fn with_signal(steps: usize) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for traj in v["data"].as_array_mut().unwrap() {
        let len = traj["u"].as_array().unwrap().len();
        traj["w"] = json!(vec![vec![0.0]; len]);
    }
    let t_ini = v["t_ini"].as_u64().unwrap() as usize;
    v["initial"]["w"] = json!(vec![vec![0.0]; t_ini]);
    v["exogenous"] = json!({ "signals": ["r"], "future": vec![vec![0.0]; steps] });
    v
}

fn write(name: &str, v: &Value) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("exogenous");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, serde_json::to_vec(v).unwrap()).unwrap();
    path
}

/// Runs `ddgame solve FILE --horizon 5` and expects exit 2 with `field` on stderr.
fn refused(name: &str, v: &Value, field: &str) {
    let out = Command::new(BIN)
        .args(["solve".as_ref(), write(name, v).as_os_str()])
        .args(["--horizon", "5"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
    assert!(
        stderr.contains(field),
        "{name}: expected {field} in {stderr}"
    );
}

#[test]
fn bad_exogenous_input_exits_2_naming_the_field() {
    let mut v = with_signal(5);
    v["data"][0].as_object_mut().unwrap().remove("w");
    refused("missing record", &v, "data[0].w");

    let mut v = with_signal(5);
    v["data"][0]["w"][3] = json!([0.0, 1.0]);
    refused("wide record", &v, "data[0].w[3]");

    let mut v = with_signal(5);
    v["initial"].as_object_mut().unwrap().remove("w");
    refused("missing initial", &v, "initial.w");

    refused("short future", &with_signal(3), "exogenous.future");

    let mut v = with_signal(5);
    v["exogenous"]["future"] = json!([1.0, 2.0]);
    refused("wide future", &v, "exogenous.future");

    let mut v = with_signal(5);
    v["data"][0]["w"][2] = json!(["nan"]);
    refused("non-finite", &v, "data[0].w");

    let mut v = with_signal(5);
    v["exogenous"] = json!({ "affine": true });
    for traj in v["data"].as_array_mut().unwrap() {
        traj.as_object_mut().unwrap().remove("w");
    }
    v["initial"].as_object_mut().unwrap().remove("w");
    refused("affine", &v, "exogenous.affine");
}
