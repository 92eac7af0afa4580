//! Helpers shared by the fuzz targets: a scratch folder per process, the problem file's
//! hermetic-path rule; the bincode result format comes from `ddgame_cli::output` itself.

use std::path::{Component, Path, PathBuf};
use std::sync::OnceLock;

use ddgame_game::problem::{DataSpec, MatrixSpec, ProblemFile};
use ddgame_testkit::npy::{npy_bytes, npy_f64};

/// A folder of this process under the system's temp dir (`ddgame-fuzz/<tag>/<pid>`), created on
/// first use. Every target writes its files here. Folders of processes that are gone are removed
/// then (where `/proc` tells which are alive), so that runs do not pile up files.
pub fn scratch_dir(tag: &str) -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let base = std::env::temp_dir().join("ddgame-fuzz").join(tag);
        if Path::new("/proc/self").exists() {
            for entry in std::fs::read_dir(&base).into_iter().flatten().flatten() {
                let name = entry.file_name();
                let is_pid = name.to_str().is_some_and(|n| n.parse::<u32>().is_ok());
                if is_pid && !Path::new("/proc").join(&name).exists() {
                    let _ = std::fs::remove_dir_all(entry.path());
                }
            }
        }
        let dir = base.join(std::process::id().to_string());
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create the fuzz scratch folder");
        dir
    })
}

/// True when `name` stays inside the folder it is joined to: relative, with no `..`.
/// The targets skip problem files naming anything else, so that a run reads only its own
/// fixtures and never the machine's files.
pub fn is_local(name: &str) -> bool {
    !name.is_empty()
        && !name.contains('\0')
        && Path::new(name)
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

/// True when every data file the problem names is local (see [`is_local`]).
pub fn names_only_local_files(file: &ProblemFile) -> bool {
    let matrix_ok = |m: &Option<MatrixSpec>| match m {
        Some(MatrixSpec::File(name)) => is_local(name),
        _ => true,
    };
    let initial = &file.initial;
    let initial_ok = [Some(&initial.u), Some(&initial.y), initial.w.as_ref()]
        .into_iter()
        .all(|m| matrix_ok(&m.cloned()));
    initial_ok
        && file.data.iter().all(|d: &DataSpec| {
            matrix_ok(&d.u)
                && matrix_ok(&d.y)
                && matrix_ok(&d.w)
                && d.file.as_deref().is_none_or(is_local)
        })
}

/// Small data files the problem-file target can name: `a.csv`, `b.tsv`, `c.txt`, `d.npy`
/// (two columns "u", "y" of 12 rows) and `e.npy` (one 1-D column).
pub fn write_fixtures(dir: &Path) {
    let rows: Vec<Vec<f64>> = (0..12)
        .map(|k| {
            let t = k as f64;
            vec![(0.7 * t).sin(), (1.3 * t).cos() - 0.25 * t]
        })
        .collect();
    let text = |sep: &str| {
        let mut s = format!("u{sep}y\n");
        for r in &rows {
            s.push_str(&format!("{:?}{sep}{:?}\n", r[0], r[1]));
        }
        s
    };
    std::fs::write(dir.join("a.csv"), text(",")).expect("write a.csv");
    std::fs::write(dir.join("b.tsv"), text("\t")).expect("write b.tsv");
    std::fs::write(dir.join("c.txt"), format!("# comment\n{}", text(" "))).expect("write c.txt");
    std::fs::write(dir.join("d.npy"), npy_f64(&rows, false)).expect("write d.npy");
    let col: Vec<u8> = rows.iter().flat_map(|r| r[1].to_le_bytes()).collect();
    std::fs::write(
        dir.join("e.npy"),
        npy_bytes(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (12,), }",
            &col,
        ),
    )
    .expect("write e.npy");
}

/// True when `DDGAME_FUZZ_VERBOSE` is set: the targets then print how far each input got, to
/// check seeds and triage findings (`cargo fuzz run <target> <file>` with the variable set).
pub fn verbose() -> bool {
    static VERBOSE: OnceLock<bool> = OnceLock::new();
    *VERBOSE.get_or_init(|| std::env::var_os("DDGAME_FUZZ_VERBOSE").is_some())
}

/// Formats its arguments (always, so that every error message is built and its `Display`
/// exercised) and prints them when [`verbose`].
#[macro_export]
macro_rules! note {
    ($($arg:tt)*) => {{
        let text = format!($($arg)*);
        if $crate::verbose() {
            eprintln!("{text}");
        }
    }};
}
