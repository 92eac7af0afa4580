//! The file layer: inputs are regular files read once through a bounded reader, outputs appear
//! whole or not at all, and a problem file is exactly one JSON document.

use std::path::{Path, PathBuf};

use ddgame_game::problem::ProblemFile;
use ddgame_game::read_csv;
use ddgame_game::source::{open_input, read_input, write_atomic};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("file_layer")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn paper() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json"),
    )
    .unwrap()
}

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_at_once_without_waiting_for_a_writer() {
    let dir = scratch("fifo");
    let fifo = dir.join("data.csv");
    let ok = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(ok.success());
    let start = std::time::Instant::now();
    let e = read_csv(&fifo, "data.csv").unwrap_err().to_string();
    assert!(e.contains("data.csv") && e.contains("FIFO"), "{e}");
    let e = ProblemFile::read(&fifo).unwrap_err().to_string();
    assert!(e.contains("FIFO"), "{e}");
    assert!(start.elapsed().as_secs() < 5);
}

#[cfg(unix)]
#[test]
fn devices_and_folders_are_refused_whatever_size_they_report() {
    for (path, kind) in [
        ("/dev/zero", "character device"),
        ("/dev/null", "character device"),
    ] {
        let e = open_input(Path::new(path), 1 << 20).unwrap_err();
        assert!(e.contains(kind), "{path}: {e}");
        let e = ProblemFile::read(Path::new(path)).unwrap_err().to_string();
        assert!(e.contains(path) && e.contains(kind), "{e}");
    }
    let dir = scratch("folder");
    let e = read_input(&dir, 1 << 20).unwrap_err();
    assert!(e.contains("directory"), "{e}");
}

#[cfg(unix)]
#[test]
fn a_symlink_loop_is_an_error_naming_the_file() {
    let dir = scratch("loop");
    std::os::unix::fs::symlink(dir.join("b.json"), dir.join("a.json")).unwrap();
    std::os::unix::fs::symlink(dir.join("a.json"), dir.join("b.json")).unwrap();
    let e = ProblemFile::read(&dir.join("a.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("a.json") && e.contains("symbolic links"), "{e}");
}

#[test]
fn reads_are_bounded_by_the_limit() {
    let dir = scratch("limit");
    let f = dir.join("big.csv");
    std::fs::write(&f, vec![b'1'; 4096]).unwrap();
    assert!(read_input(&f, 4095)
        .unwrap_err()
        .contains("more than the 4095"));
    assert_eq!(read_input(&f, 4096).unwrap().len(), 4096);
}

#[test]
fn a_problem_file_is_one_json_document() {
    let text = paper();
    for (tail, what) in [
        (" garbage", "trailing"),
        ("\n{}", "trailing"),
        ("[]", "trailing"),
    ] {
        let e = ProblemFile::from_json(&format!("{text}{tail}"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(what) && e.contains("one JSON document"), "{e}");
    }
    assert!(ProblemFile::from_json(&format!("{text}\n  \n")).is_ok());
}

#[test]
fn a_byte_order_mark_and_lone_carriage_returns_get_their_own_message() {
    let dir = scratch("bom");
    let f = dir.join("problem.json");
    std::fs::write(&f, format!("\u{feff}{}", paper())).unwrap();
    let e = ProblemFile::read(&f).unwrap_err().to_string();
    assert!(e.contains("byte-order mark"), "{e}");
    let csv = dir.join("u.csv");
    std::fs::write(&csv, "1,2\r3,4\r5,6\r").unwrap();
    let e = read_csv(&csv, "u.csv").unwrap_err().to_string();
    assert!(
        e.contains("u.csv, row 1") && e.contains("carriage return"),
        "{e}"
    );
    // CRLF is fine.
    std::fs::write(&csv, "1,2\r\n3,4\r\n").unwrap();
    assert_eq!(read_csv(&csv, "u.csv").unwrap().0.nrows(), 2);
}

#[test]
fn an_empty_data_file_name_names_the_field() {
    let dir = scratch("empty-name");
    let mut v: serde_json::Value = serde_json::from_str(&paper()).unwrap();
    v["data"][0]["u"] = serde_json::json!("");
    let f = dir.join("problem.json");
    std::fs::write(&f, v.to_string()).unwrap();
    let e = ProblemFile::load(&f).unwrap_err().to_string();
    assert!(
        e.contains("data[0].u") && e.contains("data-file name is empty"),
        "{e}"
    );
}

#[test]
fn an_atomic_write_replaces_the_file_whole_and_keeps_it_on_failure() {
    let dir = scratch("atomic");
    let f = dir.join("out.json");
    write_atomic(&f, b"old").unwrap();
    write_atomic(&f, b"new").unwrap();
    assert_eq!(std::fs::read(&f).unwrap(), b"new");
    // A target that cannot be replaced (a non-empty folder) fails, and leaves no temporary file.
    let blocked = dir.join("blocked");
    std::fs::create_dir_all(blocked.join("inside")).unwrap();
    assert!(write_atomic(&blocked, b"x").is_err());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(left.iter().all(|n| !n.ends_with(".tmp")), "{left:?}");
    assert_eq!(std::fs::read(&f).unwrap(), b"new");
}
