//! `--format csv`: the gains and costs of `solve` and `sweep` as a table that reads back to the
//! JSON document's numbers, bit for bit.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_ddgame");

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json")
}

fn run(args: &[&str]) -> (i32, Vec<u8>, String) {
    let out = Command::new(BIN).args(args).output().expect("ddgame runs");
    (
        out.status.code().unwrap_or(-1),
        out.stdout,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The header and the rows of a CSV document.
fn table(bytes: &[u8]) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_reader(bytes);
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn cell(x: &serde_json::Value) -> String {
    x.as_f64().map(|v| format!("{v:?}")).unwrap_or_default()
}

#[test]
fn sweep_rows_are_horizons_and_players_with_the_json_numbers() {
    let file = paper();
    let args = ["sweep", file.to_str().unwrap(), "--t-max", "4"];
    let (code, json, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_slice(&json).unwrap();
    let (code, csv, err) = run(&[&args[..], &["--format", "csv"]].concat());
    assert_eq!(code, 0, "{err}");
    let (header, rows) = table(&csv);
    assert_eq!(
        header[..8],
        ["horizon", "player", "input", "K_u1[-1]", "K_u2[-1]", "K_u1[0]", "K_u2[0]", "K_y1[-1]"]
    );
    assert_eq!(
        header[header.len() - 4..],
        ["L", "cost", "true_cost", "true_gap"]
    );
    assert_eq!(rows.len(), 4 * 2, "one row per horizon and player input");
    for (k, row) in rows.iter().enumerate() {
        let (t, i) = (k / 2, k % 2);
        let h = &doc["horizons"][t];
        assert_eq!(row[0], (t + 1).to_string());
        assert_eq!(row[1], format!("player {}", i + 1));
        let k1: Vec<String> = h["k1"][i].as_array().unwrap().iter().map(cell).collect();
        assert_eq!(row[3..11], k1[..]);
        assert_eq!(row[11], cell(&h["l1"][i]));
        assert_eq!(row[12], cell(&h["closed_loop_cost"][i]));
        let truth = &doc["true_system"]["horizons"][t];
        assert_eq!(row[13], cell(&truth["cost"][i]));
        assert_eq!(row[14], cell(&truth["regret"][i]));
    }
}

#[test]
fn solve_rows_are_stages_padded_to_the_last_stages_columns() {
    let file = paper();
    let args = ["solve", file.to_str().unwrap(), "--horizon", "3"];
    let (_, json, _) = run(&args);
    let doc: serde_json::Value = serde_json::from_slice(&json).unwrap();
    let (code, csv, err) = run(&[&args[..], &["--format", "csv"]].concat());
    assert_eq!(code, 0, "{err}");
    let (header, rows) = table(&csv);
    // The window's 8 entries, then u_1 and u_2 of both players.
    assert_eq!(header.len(), 3 + 8 + 4 + 2);
    assert_eq!(header[11..15], ["K_u1[1]", "K_u2[1]", "K_u1[2]", "K_u2[2]"]);
    assert_eq!(rows.len(), 3 * 2);
    for (k, row) in rows.iter().enumerate() {
        let (t, i) = (k / 2, k % 2);
        let gains: Vec<String> = doc["stages"][t]["k"][i]
            .as_array()
            .unwrap()
            .iter()
            .map(cell)
            .collect();
        assert_eq!(row[3..3 + gains.len()], gains[..]);
        assert!(row[3 + gains.len()..15].iter().all(String::is_empty));
        assert_eq!(row[15], cell(&doc["stages"][t]["l"][i]));
        assert_eq!(row[16], cell(&doc["cost"][i]));
    }
}

#[test]
fn a_name_with_commas_and_quotes_stays_one_cell() {
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(paper()).unwrap()).unwrap();
    doc["players"][0]["name"] = "firm \"A\", east".into();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("csv_export");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("problem.json");
    std::fs::write(&file, doc.to_string()).unwrap();
    let out = dir.join("gains.csv");
    let (code, _, err) = run(&[
        "sweep",
        file.to_str().unwrap(),
        "--t-max",
        "2",
        "--format",
        "csv",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (_, rows) = table(&std::fs::read(&out).unwrap());
    assert_eq!(rows[0][1], "firm \"A\", east");
}

#[test]
fn other_results_have_no_table_form() {
    let (code, out, err) = run(&["check", paper().to_str().unwrap(), "--format", "csv"]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(
        err.contains("--format csv: a check result has no table form"),
        "{err}"
    );
}
