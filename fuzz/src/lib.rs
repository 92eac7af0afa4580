//! Helpers shared by the fuzz targets: a scratch folder per process, the problem file's
//! hermetic-path rule, and a copy of the bincode result format of `ddgame show`.

use std::path::{Component, Path, PathBuf};
use std::sync::OnceLock;

use ddgame_game::problem::{DataSpec, MatrixSpec, ProblemFile};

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
    file.data.iter().all(|d: &DataSpec| {
        matrix_ok(&d.u) && matrix_ok(&d.y) && d.file.as_deref().is_none_or(is_local)
    })
}

/// A `.npy` file: the v1.0 preamble, the header padded to a multiple of 64, then the data.
pub fn npy_bytes(header: &str, data: &[u8]) -> Vec<u8> {
    let mut h = header.to_string();
    while !(10 + h.len() + 1).is_multiple_of(64) {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h.as_bytes());
    out.extend(data);
    out
}

/// A 2-D C-order `<f8` `.npy` file of `rows`.
pub fn npy_f64(rows: &[Vec<f64>]) -> Vec<u8> {
    let cols = rows.first().map_or(0, Vec::len);
    let header = format!(
        "{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, {cols}), }}",
        rows.len()
    );
    let data: Vec<u8> = rows
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    npy_bytes(&header, &data)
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
    std::fs::write(dir.join("d.npy"), npy_f64(&rows)).expect("write d.npy");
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

/// A copy of `crates/cli/src/output.rs` and of the result documents `ddgame show` decodes.
///
/// The CLI is a binary crate, so its decoder cannot be called from here; this module repeats it
/// line for line: the magic, the configuration (`standard()` with a 2^30-byte limit), the
/// kind tag followed by the payload, trailing bytes refused. The documents the CLI defines
/// itself (`check`, `solve`, `sweep`, `report`) are repeated field for field, in the same order,
/// because bincode is positional: when a document in `crates/cli/src/commands/` changes, change
/// it here too (the seeds of `bincode_results`, written by `ddgame`, then stop decoding).
pub mod show {
    use serde::de::DeserializeOwned;
    use serde::{Deserialize, Serialize};

    /// `output::BINCODE_LIMIT`.
    pub const BINCODE_LIMIT: usize = 1 << 30;

    /// `output::MAGIC`.
    pub const MAGIC: &[u8; 8] = b"DDGAME\x01\x00";

    /// `output::config()`.
    pub fn config() -> impl bincode::config::Config {
        bincode::config::standard().with_limit::<BINCODE_LIMIT>()
    }

    /// `output::to_bincode`.
    pub fn to_bincode<T: Serialize>(kind: &str, value: &T) -> Result<Vec<u8>, String> {
        let mut out = MAGIC.to_vec();
        out.extend(bincode::serde::encode_to_vec(kind, config()).map_err(|e| e.to_string())?);
        out.extend(
            bincode::serde::encode_to_vec(value, config())
                .map_err(|e| format!("cannot encode the result: {e}"))?,
        );
        Ok(out)
    }

    /// `output::bincode_kind`.
    pub fn bincode_kind(bytes: &[u8]) -> Result<(String, &[u8]), String> {
        let rest = bytes
            .strip_prefix(MAGIC.as_slice())
            .ok_or_else(|| "not a ddgame bincode result (bad magic bytes)".to_string())?;
        let (kind, used): (String, usize) = bincode::serde::decode_from_slice(rest, config())
            .map_err(|e| format!("corrupt result header: {e}"))?;
        Ok((kind, &rest[used..]))
    }

    /// `output::from_bincode`.
    pub fn from_bincode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, String> {
        let (value, used): (T, usize) = bincode::serde::decode_from_slice(payload, config())
            .map_err(|e| format!("corrupt result: {e}"))?;
        if used != payload.len() {
            return Err(format!(
                "corrupt result: {} trailing bytes",
                payload.len() - used
            ));
        }
        Ok(value)
    }

    /// `commands::check::ProbeDoc`.
    #[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
    pub struct ProbeDoc {
        pub depth: usize,
        pub rows: usize,
        pub columns: usize,
        pub rank: usize,
        pub expected_rank: Option<usize>,
        pub threshold: f64,
        pub sigma_max: f64,
        pub sigma_last_kept: Option<f64>,
        pub sigma_first_dropped: Option<f64>,
        pub gap_ratio: Option<f64>,
    }

    /// `commands::check::CheckDoc`.
    #[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
    pub struct CheckDoc {
        pub order: usize,
        pub lag: usize,
        pub t_limit: usize,
        pub initial_consistent: bool,
        pub initial_residual: f64,
        pub initial_tolerance: f64,
        pub t_ini: usize,
        pub t_ini_sufficient: bool,
        pub t_limit_capped: bool,
        pub limit_reason: String,
        pub rank_tolerance: ddgame_hankel::Tolerance,
        pub probes: Vec<ProbeDoc>,
        pub warnings: Vec<String>,
    }

    /// `commands::solve::SolveDoc`.
    #[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
    pub struct SolveDoc {
        pub horizon: usize,
        pub stages: Vec<ddgame_backward::StageGains>,
        pub cost: Vec<f64>,
        pub max_condition: f64,
        pub initial_residual: f64,
        pub value: Option<Vec<ddgame_backward::PlayerValue>>,
    }

    /// `commands::sweep::SweepDoc`.
    #[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
    pub struct SweepDoc {
        pub horizons: Vec<ddgame_horizon::HorizonResult>,
        pub selected_horizon: Option<usize>,
        pub settled_horizon: Option<usize>,
        pub known_cost: Option<Vec<f64>>,
        pub method: ddgame_horizon::Method,
        pub tol: f64,
        pub steps: usize,
        pub message: String,
        pub initial_residual: f64,
    }

    /// `commands::report::ReportDoc`.
    #[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
    pub struct ReportDoc {
        pub check: CheckDoc,
        pub sweep: SweepDoc,
    }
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

/// True when `DDGAME_FUZZ_STRICT` is set: the targets then also fail on the known, reported
/// bugs they otherwise step over (each marked "Known issue" in its target).
pub fn strict() -> bool {
    static STRICT: OnceLock<bool> = OnceLock::new();
    *STRICT.get_or_init(|| std::env::var_os("DDGAME_FUZZ_STRICT").is_some())
}
