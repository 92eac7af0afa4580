//! Inputs that hung or panicked `ProblemFile::into_game` and the data file readers (see fuzz/,
//! targets `problem_file` and `data_files`), kept so that they stay refused, and quickly.

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use ddgame_game::problem::ProblemFile;
use ddgame_game::GameError;
use ddgame_testkit::npy::npy_bytes;

/// Parses and validates `json` on another thread; fails if that takes more than a few seconds.
fn load_within_seconds(json: &'static str) -> Result<(), GameError> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = ProblemFile::from_json(json).and_then(|f| f.into_game(Path::new(".")));
        let _ = tx.send(r.map(|_| ()));
    });
    rx.recv_timeout(Duration::from_secs(20))
        .expect("the problem file was not refused within 20 s")
}

/// `inputs` of 10^12 with an empty `u` and an empty initial window: the data matrices were
/// sized 0 × 10^12 before any rule was checked (faer walks every column of a 0-row matrix),
/// which took hours. Now `players[0].r[0]`, a 1 × 1 matrix, is refused first.
#[test]
fn huge_inputs_with_empty_data_are_refused_at_once() {
    let err = load_within_seconds(
        r#"{"t_ini":1,"players":[{"inputs":1000000000000,"q":[[1]],"r":[[[1]]],"discount":1,
            "reference":[0]}],"data":[{"u":[],"y":[]}],"initial":{"u":[],"y":[]}}"#,
    )
    .unwrap_err();
    assert_eq!(err.field(), "players[0].r[0]", "{err}");
}

/// Σ inputs overflowing usize panicked (overflow check) before any rule was checked.
#[test]
fn inputs_whose_sum_overflows_are_refused() {
    let err = load_within_seconds(
        r#"{"t_ini":1,"players":[
            {"inputs":18446744073709551615,"q":[[1]],"r":[[[1]],[[1]]],"discount":1,"reference":[0]},
            {"inputs":2,"q":[[1]],"r":[[[1]],[[1]]],"discount":1,"reference":[0]}],
            "data":[{"u":[],"y":[]}],"initial":{"u":[],"y":[]}}"#,
    )
    .unwrap_err();
    assert_eq!(err.field(), "players[0].r[0]", "{err}");
}

/// The same rules still apply in the same order once the players are fine: an empty
/// trajectory is reported as such.
#[test]
fn empty_trajectory_is_still_reported_after_the_players() {
    let err = load_within_seconds(
        r#"{"t_ini":1,"players":[{"inputs":1,"q":[[1]],"r":[[[1]]],"discount":1,
            "reference":[0]}],"data":[{"u":[],"y":[]}],"initial":{"u":[[0]],"y":[[0]]}}"#,
    )
    .unwrap_err();
    assert_eq!(err.field(), "data[0].u", "{err}");
    assert!(err.to_string().contains("trajectory is empty"), "{err}");
}

/// A `.npy` v1.0 file of this shape and no data.
fn empty_npy(shape: &str) -> Vec<u8> {
    npy_bytes(
        &format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}"),
        &[],
    )
}

/// A `.npy` of shape (2^62, 0) holds no data, so its length bounded nothing: the reader asked
/// faer for a 2^62 × 0 matrix, which panics (capacity overflow). Zero columns are refused now,
/// like zero rows, read directly or through a problem file.
#[test]
fn npy_with_no_columns_is_refused_without_panic() {
    let dir = std::env::temp_dir().join(format!(
        "ddgame-game-fuzz-regressions-{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    for (k, shape) in [
        "(4611686018427387904, 0)",
        "(18446744073709551615, 0)",
        "(3, 0)",
    ]
    .into_iter()
    .enumerate()
    {
        let name = format!("wide{k}.npy");
        let path = dir.join(&name);
        std::fs::write(&path, empty_npy(shape)).unwrap();
        let err = ddgame_game::read_npy(&path, &name).unwrap_err();
        assert!(err.to_string().contains("has no data columns"), "{err}");
        let json = format!(
            r#"{{"t_ini":1,"players":[{{"inputs":1,"q":[[1]],"r":[[[1]]],"discount":1,
                "reference":[0]}}],"data":[{{"u":"{name}","y":"{name}"}}],
                "initial":{{"u":[[0]],"y":[[0]]}}}}"#
        );
        let err = ProblemFile::from_json(&json)
            .and_then(|f| f.into_game(&dir))
            .unwrap_err();
        assert_eq!(err.field(), name, "{err}");
        assert!(err.to_string().contains("has no data columns"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
