//! Arbitrary bytes as a problem file: `ProblemFile::from_json`, then `into_game` with data
//! files resolved in a scratch folder holding a few small fixtures (`a.csv`, `b.tsv`, `c.txt`,
//! `d.npy`, `e.npy`), after the same bytes are read from a file with `ProblemFile::read`. Every input must give `Ok` or `Err`: no panic, no unbounded allocation.
#![no_main]

use std::sync::Once;

use ddgame_game::problem::ProblemFile;
use libfuzzer_sys::fuzz_target;

fn all_finite(a: faer::MatRef<'_, f64>) -> bool {
    (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| a[(i, j)].is_finite()))
}

fuzz_target!(|data: &[u8]| {
    let dir = ddgame_fuzz::scratch_dir("problem_file");
    static FIXTURES: Once = Once::new();
    FIXTURES.call_once(|| ddgame_fuzz::write_fixtures(dir));

    // The file layer first: the bytes as a file on disk, read as the command line reads it
    // (one open, a regular file, a bounded read, UTF-8 without a BOM, one JSON document).
    let on_disk = dir.join("input.json");
    ddgame_game::source::write_atomic(&on_disk, data).expect("write input.json");
    let read = ProblemFile::read(&on_disk);
    let Ok(text) = std::str::from_utf8(data) else {
        assert!(read.is_err(), "a file that is not UTF-8 was read");
        return;
    };
    // From disk and from text agree, but for a byte-order mark, refused on disk only.
    if !text.starts_with('\u{feff}') {
        assert_eq!(read.is_ok(), ProblemFile::from_json(text).is_ok());
    }
    let file = match ProblemFile::from_json(text) {
        Ok(f) => f,
        Err(e) => {
            ddgame_fuzz::note!("from_json: {e}");
            return;
        }
    };
    // Only the scratch folder's files: no absolute paths, no `..`.
    if !ddgame_fuzz::names_only_local_files(&file) {
        ddgame_fuzz::note!("skipped: names a file outside the scratch folder");
        return;
    }
    // What was read can be written again and read back.
    let again = serde_json::to_string(&file).expect("a parsed problem file serializes");
    ProblemFile::from_json(&again).expect("a serialized problem file parses");

    match file.into_game(dir) {
        Ok(game) => {
            ddgame_fuzz::note!("into_game: Ok");
            let (m, p) = (game.m(), game.p());
            assert!(p >= 1 && m >= 1);
            assert_eq!(game.initial.u.nrows(), game.t_ini);
            assert_eq!(game.initial.stacked().nrows(), game.t_ini * (m + p));
            for w in &game.data {
                assert!(!w.is_empty());
                assert_eq!((w.u.ncols(), w.y.ncols()), (m, p));
                assert!(all_finite(w.u.as_ref()) && all_finite(w.y.as_ref()));
            }
        }
        Err(e) => {
            let _ = e.field();
            ddgame_fuzz::note!("into_game: {e}");
        }
    }
});
