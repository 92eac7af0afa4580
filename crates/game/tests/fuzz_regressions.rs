//! Problem files that hung or panicked `ProblemFile::into_game` (see fuzz/, target `problem_file`),
//! kept so that they stay refused, and quickly.

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use ddgame_game::problem::ProblemFile;
use ddgame_game::GameError;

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
