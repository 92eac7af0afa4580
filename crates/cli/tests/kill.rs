//! A result is never lost: a writing command killed at any moment leaves the previous output
//! intact or the new one complete, never an empty or truncated file.
//!
//! The loop alternates between two results of different content, kills each run at a random
//! moment within (a little more than) the time a whole run takes, and checks the file after
//! each kill. Bounded: [`ROUNDS`] kills per command and [`BUDGET`] of wall time in all.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_ddgame");
const ROUNDS: usize = 30;
const BUDGET: Duration = Duration::from_secs(30);

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json")
}

/// A small xorshift generator seeded from the clock: each run kills at other moments.
struct Moments(u64);

impl Moments {
    fn new() -> Self {
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(1);
        eprintln!("kill moments seeded with {t}");
        Moments(t | 1)
    }
    /// A moment in [0, `span`).
    fn within(&mut self, span: Duration) -> Duration {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        span.mul_f64((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn run_to_end(args: &[String]) -> Duration {
    let start = Instant::now();
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    start.elapsed()
}

/// Starts `args`, kills the process after `after`, and reaps it.
fn run_killed(args: &[String], after: Duration) {
    let mut child = Command::new(BIN)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    let _ = child.kill();
    let _ = child.wait();
}

#[test]
fn a_killed_output_is_the_previous_result_or_the_new_one_whole() {
    let start = Instant::now();
    let dir = common::scratch("kill", "output");
    let out = dir.join("result.json");
    let args = |horizon: &str| -> Vec<String> {
        [
            "solve",
            &paper().display().to_string(),
            "--horizon",
            horizon,
            "-o",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect()
    };
    // The two complete results, and how long a run takes.
    let full = ["3", "4"].map(|t| {
        let took = run_to_end(&args(t));
        (std::fs::read(&out).unwrap(), took)
    });
    assert_ne!(full[0].0, full[1].0);
    let span = full[0].1.max(full[1].1).mul_f64(1.2);
    let mut moments = Moments::new();
    let (mut kept, mut replaced) = (0, 0);
    for round in 0..ROUNDS {
        if start.elapsed() > BUDGET {
            eprintln!("time budget spent after {round} rounds");
            break;
        }
        let before = std::fs::read(&out).unwrap();
        let next = &full[(round + 1) % 2].0;
        run_killed(&args(["3", "4"][(round + 1) % 2]), moments.within(span));
        let after = std::fs::read(&out).unwrap();
        if after == before {
            kept += 1;
        } else {
            assert_eq!(
                &after, next,
                "round {round}: the file is neither result whole"
            );
            replaced += 1;
        }
        // Whichever it is, it is a whole JSON document.
        serde_json::from_slice::<serde_json::Value>(&after)
            .unwrap_or_else(|e| panic!("round {round}: not JSON: {e}"));
    }
    eprintln!("previous result kept {kept} times, new result complete {replaced} times");
}

/// Whether `bytes` is a whole file of the kind its name says.
fn whole(name: &str, bytes: &[u8]) -> bool {
    if name.ends_with(".json") {
        serde_json::from_slice::<serde_json::Value>(bytes).is_ok()
    } else if name.ends_with(".svg") {
        bytes.trim_ascii_end().ends_with(b"</svg>")
    } else if name.ends_with(".png") {
        bytes.starts_with(b"\x89PNG")
            && bytes.len() >= 12
            && &bytes[bytes.len() - 8..bytes.len() - 4] == b"IEND"
    } else {
        false
    }
}

#[test]
fn a_killed_report_leaves_every_file_whole() {
    let start = Instant::now();
    let dir = common::scratch("kill", "report");
    let args: Vec<String> = [
        "report",
        &paper().display().to_string(),
        "--t-max",
        "4",
        "--out-dir",
        &dir.display().to_string(),
        "--quiet",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let span = run_to_end(&args).mul_f64(1.2);
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.'))
        .collect();
    // report.json and four figures (gains, costs, singular values, ε-Nash gap) as SVG and PNG.
    assert_eq!(names.len(), 9, "{names:?}");
    let mut moments = Moments::new();
    for round in 0..ROUNDS {
        if start.elapsed() > BUDGET {
            eprintln!("time budget spent after {round} rounds");
            break;
        }
        run_killed(&args, moments.within(span));
        for n in &names {
            let bytes = std::fs::read(dir.join(n)).unwrap();
            assert!(
                whole(n, &bytes),
                "round {round}: {n} is not whole ({} bytes)",
                bytes.len()
            );
        }
    }
}
