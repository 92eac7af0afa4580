//! The `ddgame` binary on bad input: every case exits with the documented status (2 for bad
//! input, 1 for a numerical failure) and a message on stderr that names the field or argument and
//! what is wrong with it. Bad problem files are the paper's `testdata/paper/problem.json` with one
//! thing broken, written into a scratch folder under the target directory.

mod common;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

use serde_json::{json, Value};

const BIN: &str = env!("CARGO_BIN_EXE_ddgame");

fn testdata(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../testdata/paper")
        .join(name)
}

/// The paper's problem file as a JSON value (read once).
fn paper_value() -> &'static Value {
    static V: OnceLock<Value> = OnceLock::new();
    V.get_or_init(|| {
        let text = std::fs::read_to_string(testdata("problem.json")).expect("paper problem file");
        serde_json::from_str(&text).expect("paper problem file is JSON")
    })
}

/// A fresh, empty scratch folder for one case.
/// Writes the paper's problem file with `edit` applied into `dir`; returns its path.
fn problem_with(dir: &Path, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let mut v = paper_value().clone();
    edit(&mut v);
    let path = dir.join("problem.json");
    std::fs::write(&path, serde_json::to_vec(&v).expect("encode")).expect("write problem");
    path
}

fn run<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: Into<OsString>,
{
    Command::new(BIN)
        .args(args.into_iter().map(Into::into))
        .output()
        .expect("run ddgame")
}

fn os(p: &Path) -> String {
    p.display().to_string()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout_json(out: &Output, what: &str) -> Value {
    assert!(
        out.status.success(),
        "{what}: exit {:?}, stderr: {}",
        out.status.code(),
        stderr(out)
    );
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{what}: stdout is not JSON ({e})"))
}

/// One row of the table: how to make the input, the arguments, and what must come back.
struct Case {
    name: &'static str,
    /// Builds the inputs in the case's scratch folder and returns the command line.
    args: fn(&Path) -> Vec<String>,
    status: i32,
    /// Pieces that must all appear in stderr.
    stderr: &'static [&'static str],
}

fn paper() -> String {
    os(&testdata("problem.json"))
}

fn edited(dir: &Path, cmd: &[&str], edit: impl FnOnce(&mut Value)) -> Vec<String> {
    let file = problem_with(dir, edit);
    let mut args: Vec<String> = vec![cmd[0].into(), os(&file)];
    args.extend(cmd[1..].iter().map(|s| s.to_string()));
    args
}

fn with(base: &[&str], file: String, rest: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = base.iter().map(|s| s.to_string()).collect();
    v.push(file);
    v.extend(rest.iter().map(|s| s.to_string()));
    v
}

/// Keeps the first 200 samples of the offline data.
fn short_data(v: &mut Value) {
    for key in ["u", "y"] {
        v["data"][0][key].as_array_mut().unwrap().truncate(200);
    }
}

/// A per-stage reference of `stages` copies of player 1's constant reference.
fn per_stage_reference(v: &mut Value, stages: usize) {
    v["players"][0]["reference"] = json!(vec![json!([-1.0, 0.3]); stages]);
}

const CASES: &[Case] = &[
    // --- the problem file itself
    Case {
        name: "missing problem file",
        args: |d| vec!["check".into(), os(&d.join("nothere.json"))],
        status: 2,
        stderr: &["nothere.json", "No such file"],
    },
    Case {
        name: "not JSON",
        args: |d| {
            let f = d.join("problem.json");
            std::fs::write(&f, "{ this is not json").unwrap();
            vec!["check".into(), os(&f)]
        },
        status: 2,
        stderr: &["key must be a string", "line 1, column 3"],
    },
    Case {
        name: "unknown field",
        args: |d| edited(d, &["check"], |v| v["colour"] = json!("blue")),
        status: 2,
        stderr: &["colour", "unknown field"],
    },
    Case {
        name: "unknown field inside a player",
        args: |d| edited(d, &["check"], |v| v["players"][1]["weight"] = json!(1.0)),
        status: 2,
        stderr: &["players[1].weight", "unknown field"],
    },
    Case {
        name: "string for t_ini",
        args: |d| edited(d, &["check"], |v| v["t_ini"] = json!("2")),
        status: 2,
        stderr: &["t_ini", "invalid type: string \"2\""],
    },
    Case {
        name: "string inside an inline data matrix",
        args: |d| edited(d, &["check"], |v| v["data"][0]["u"][3][1] = json!("x")),
        status: 2,
        stderr: &[
            "data[0].u[3][1]",
            "invalid type: string \"x\", expected f64",
        ],
    },
    Case {
        name: "number for a data matrix",
        args: |d| edited(d, &["check"], |v| v["data"][0]["y"] = json!(5)),
        status: 2,
        stderr: &[
            "data[0].y",
            "expected a list of rows of numbers, or the name of a CSV",
        ],
    },
    Case {
        name: "t_ini = 0",
        args: |d| edited(d, &["check"], |v| v["t_ini"] = json!(0)),
        status: 2,
        stderr: &["t_ini", "must be at least 1"],
    },
    Case {
        name: "initial rows differ from t_ini",
        args: |d| {
            edited(d, &["check"], |v| {
                let first = v["initial"]["u"][0].clone();
                v["initial"]["u"] = json!([first]);
            })
        },
        status: 2,
        stderr: &["initial.u", "has 1 rows, expected t_ini = 2"],
    },
    Case {
        name: "ragged q",
        args: |d| {
            edited(d, &["check"], |v| {
                v["players"][0]["q"] = json!([[2.0, 0.2], [0.2]])
            })
        },
        status: 2,
        stderr: &["players[0].q[1]", "row has 1 entries, expected 2"],
    },
    Case {
        name: "non-symmetric q",
        args: |d| {
            edited(d, &["check"], |v| {
                v["players"][0]["q"] = json!([[2.0, 0.2], [0.3, 2.0]])
            })
        },
        status: 2,
        stderr: &["players[0].q", "is not symmetric"],
    },
    Case {
        name: "own-input Hessian indefinite at a stage",
        args: |d| {
            edited(d, &["solve", "--horizon", "5"], |v| {
                v["players"][1]["q"] = json!([[-30.0, 0.0], [0.0, -30.0]])
            })
        },
        status: 2,
        stderr: &[
            "players[1]",
            "at stage t = 5",
            "not convex in their own input",
        ],
    },
    Case {
        name: "a maximizer with a positive own-input weight",
        args: |d| {
            edited(d, &["check"], |v| {
                v["players"][0]["objective"] = json!("maximize")
            })
        },
        status: 2,
        stderr: &["players[0].r[0]", "negative definite for a maximizer"],
    },
    Case {
        name: "R^ii not positive definite",
        args: |d| edited(d, &["check"], |v| v["players"][1]["r"][1] = json!([[-1.0]])),
        status: 2,
        stderr: &["players[1].r[1]", "R^ii must be positive definite"],
    },
    Case {
        name: "R^ii zero",
        args: |d| edited(d, &["check"], |v| v["players"][0]["r"][0] = json!([[0.0]])),
        status: 2,
        stderr: &["players[0].r[0]", "R^ii must be positive definite"],
    },
    Case {
        name: "wrong number of r matrices",
        args: |d| edited(d, &["check"], |v| v["players"][0]["r"] = json!([[[0.5]]])),
        status: 2,
        stderr: &[
            "players[0].r",
            "has 1 matrices, expected one per player (2)",
        ],
    },
    Case {
        name: "discount 0",
        args: |d| edited(d, &["check"], |v| v["players"][0]["discount"] = json!(0.0)),
        status: 2,
        stderr: &["players[0].discount", "must satisfy 0 < discount ≤ 1"],
    },
    Case {
        name: "discount 1.5",
        args: |d| edited(d, &["check"], |v| v["players"][1]["discount"] = json!(1.5)),
        status: 2,
        stderr: &["players[1].discount", "is 1.5"],
    },
    Case {
        name: "reference of wrong length",
        args: |d| {
            edited(d, &["check"], |v| {
                v["players"][0]["reference"] = json!([-1.0, 0.3, 7.0])
            })
        },
        status: 2,
        stderr: &["players[0].reference", "has 3 entries, expected p = 2"],
    },
    Case {
        name: "Σ m_i differs from the data width",
        args: |d| {
            edited(d, &["check"], |v| {
                // Player 2 claims two inputs (with matching R's): m = 3, the data have 2 columns.
                v["players"][1]["inputs"] = json!(2);
                v["players"][0]["r"][1] = json!([[1.0, 0.0], [0.0, 1.0]]);
                v["players"][1]["r"][1] = json!([[1.0, 0.0], [0.0, 1.0]]);
            })
        },
        status: 2,
        stderr: &["data[0].u[0]", "row has 2 entries, expected 3"],
    },
    Case {
        name: "u and y of different lengths",
        args: |d| {
            edited(d, &["check"], |v| {
                v["data"][0]["y"].as_array_mut().unwrap().pop();
            })
        },
        status: 2,
        stderr: &["data[0]", "u has 500 rows but y has 499"],
    },
    Case {
        name: "no data",
        args: |d| edited(d, &["check"], |v| v["data"] = json!([])),
        status: 2,
        stderr: &["data", "at least one offline trajectory is needed"],
    },
    Case {
        name: "empty trajectory",
        args: |d| edited(d, &["check"], |v| v["data"][0] = json!({"u": [], "y": []})),
        status: 2,
        stderr: &["data[0].u", "trajectory is empty"],
    },
    Case {
        name: "data file missing",
        args: |d| {
            edited(d, &["check"], |v| {
                v["data"][0] = json!({"u": "run-u.csv", "y": "run-y.csv"})
            })
        },
        status: 2,
        stderr: &["run-u.csv", "cannot read", "No such file"],
    },
    Case {
        name: "data file malformed",
        args: |d| {
            std::fs::write(d.join("run-u.csv"), "0.1,0.2\n0.3,abc\n").unwrap();
            std::fs::write(d.join("run-y.csv"), "1,2\n3,4\n").unwrap();
            edited(d, &["check"], |v| {
                v["data"][0] = json!({"u": "run-u.csv", "y": "run-y.csv"})
            })
        },
        status: 2,
        stderr: &["run-u.csv", "row 2, column 2", "\"abc\" is not a number"],
    },
    Case {
        name: "data file with the wrong number of columns",
        args: |d| {
            std::fs::write(d.join("run-u.csv"), "0.1\n0.3\n").unwrap();
            std::fs::write(d.join("run-y.csv"), "1,2\n3,4\n").unwrap();
            edited(d, &["check"], |v| {
                v["data"][0] = json!({"u": "run-u.csv", "y": "run-y.csv"})
            })
        },
        status: 2,
        stderr: &["run-u.csv"],
    },
    Case {
        name: "system of the wrong size",
        args: |d| {
            edited(d, &["known", "--horizon", "3"], |v| {
                v["system"]["x1"] = json!([1.0, 2.0])
            })
        },
        status: 2,
        stderr: &["system.x1", "has 2 entries, expected n = 3"],
    },
    // --- horizons
    Case {
        name: "solve without --horizon",
        args: |_| vec!["solve".into(), paper()],
        status: 2,
        stderr: &["--horizon"],
    },
    Case {
        name: "horizon 0",
        args: |_| with(&["solve"], paper(), &["--horizon", "0"]),
        status: 2,
        stderr: &["horizon", "must be at least 1"],
    },
    Case {
        name: "negative horizon",
        args: |_| with(&["solve"], paper(), &["--horizon=-5"]),
        status: 2,
        stderr: &["--horizon", "-5"],
    },
    Case {
        name: "horizon just beyond t_limit",
        args: |_| with(&["solve"], paper(), &["--horizon", "165"]),
        status: 2,
        stderr: &["horizon 165 exceeds what the data support", "t_limit = 164"],
    },
    Case {
        // Refused from the column count before any matrix of that depth is built.
        name: "absurd horizon 10^15",
        args: |_| with(&["solve"], paper(), &["--horizon", "1000000000000000"]),
        status: 2,
        stderr: &[
            "horizon 1000000000000000 exceeds what the data support",
            "t_limit = 164",
        ],
    },
    // The cases below cut the data to their first 200 samples (t_limit = 64), which keeps the
    // rank report behind the message cheap: 201 − L columns reach 2L + 3 up to L = 66.
    Case {
        name: "horizon usize::MAX",
        args: |d| {
            edited(
                d,
                &["solve", "--horizon", "18446744073709551615"],
                short_data,
            )
        },
        status: 2,
        stderr: &[
            "horizon 18446744073709551615 exceeds what the data support",
            "t_limit = 64",
        ],
    },
    Case {
        name: "sweep --t-max beyond t_limit",
        args: |d| edited(d, &["sweep", "--t-max", "65"], short_data),
        status: 2,
        stderr: &["65 exceeds what the data support", "t_limit = 64"],
    },
    Case {
        // Above t_limit, report caps --t-max with a note (tests/flags.rs); zero is refused.
        name: "report --t-max 0",
        args: |d| {
            let out = os(&d.join("out"));
            edited(
                d,
                &["report", "--t-max", "0", "--out-dir", &out],
                short_data,
            )
        },
        status: 2,
        stderr: &["--t-max 0", "at least 1"],
    },
    Case {
        name: "known --horizon 0",
        args: |_| with(&["known"], paper(), &["--horizon", "0"]),
        status: 2,
        stderr: &["--horizon 0", "must be between 1 and"],
    },
    Case {
        name: "t_ini below the lag",
        args: |d| {
            edited(d, &["solve", "--horizon", "3"], |v| {
                v["t_ini"] = json!(1);
                let (u, y) = (v["initial"]["u"][1].clone(), v["initial"]["y"][1].clone());
                v["initial"] = json!({"u": [u], "y": [y]});
            })
        },
        status: 2,
        stderr: &["t_ini = 1 is less than the lag 2"],
    },
    // --- play
    Case {
        name: "play with one horizon for two players",
        args: |_| with(&["play"], paper(), &["--horizons", "3"]),
        status: 2,
        stderr: &["--horizons", "1 given, one per player (2) needed"],
    },
    Case {
        name: "play with three horizons for two players",
        args: |_| with(&["play"], paper(), &["--horizons", "3,3,3"]),
        status: 2,
        stderr: &["--horizons", "3 given, one per player (2) needed"],
    },
    Case {
        name: "play with a zero horizon",
        args: |_| with(&["play"], paper(), &["--horizons", "0,3"]),
        status: 2,
        stderr: &["--horizons", "at least 1"],
    },
    Case {
        name: "play beyond t_limit",
        args: |d| edited(d, &["play", "--horizons", "3,70"], short_data),
        status: 2,
        stderr: &["70 exceeds what the data support", "t_limit = 64"],
    },
    Case {
        name: "play --steps 0",
        args: |_| with(&["play"], paper(), &["--horizons", "3,3", "--steps", "0"]),
        status: 2,
        stderr: &["--steps 0", "must be between 1 and"],
    },
    // --- references
    Case {
        name: "time-varying reference for sweep",
        args: |d| {
            edited(d, &["sweep", "--t-max", "5"], |v| {
                per_stage_reference(v, 60)
            })
        },
        status: 2,
        stderr: &[
            "players[0].reference varies with the stage",
            "constant reference",
        ],
    },
    Case {
        name: "time-varying reference for play",
        args: |d| {
            edited(d, &["play", "--horizons", "3,3"], |v| {
                per_stage_reference(v, 60)
            })
        },
        status: 2,
        stderr: &[
            "players[0].reference varies with the stage",
            "constant reference",
        ],
    },
    Case {
        name: "time-varying reference for known --infinite",
        args: |d| edited(d, &["known", "--infinite"], |v| per_stage_reference(v, 60)),
        status: 2,
        stderr: &[
            "players[0].reference varies with the stage",
            "constant reference",
        ],
    },
    Case {
        name: "per-stage reference shorter than the horizon",
        args: |d| {
            edited(d, &["solve", "--horizon", "6"], |v| {
                per_stage_reference(v, 5)
            })
        },
        status: 2,
        stderr: &["players[0].reference has 5 stages but the horizon is 6"],
    },
    // --- known / simulate without a system
    Case {
        name: "known without a system",
        args: |d| {
            edited(d, &["known", "--horizon", "3"], |v| {
                v.as_object_mut().unwrap().remove("system");
            })
        },
        status: 2,
        stderr: &["system", "`known` needs the known system"],
    },
    Case {
        name: "simulate without a system",
        args: |d| {
            edited(d, &["simulate", "--lengths", "50"], |v| {
                v.as_object_mut().unwrap().remove("system");
            })
        },
        status: 2,
        stderr: &["system", "`simulate` needs the known system"],
    },
    Case {
        name: "simulate --lengths with an empty trajectory",
        args: |_| with(&["simulate"], paper(), &["--lengths", "100,0"]),
        status: 2,
        stderr: &["--lengths", "at least one sample"],
    },
    // --- initial data
    Case {
        name: "inconsistent initial data for solve",
        args: |_| {
            vec![
                "solve".into(),
                os(&testdata("problem-printed-d.json")),
                "--horizon".into(),
                "5".into(),
            ]
        },
        status: 2,
        stderr: &[
            "initial: col(u_ini, y_ini) lies off the behavior",
            "relative residual 1.276e-1",
            "--project-initial",
        ],
    },
    Case {
        name: "inconsistent initial data for sweep",
        args: |_| {
            vec![
                "sweep".into(),
                os(&testdata("problem-printed-d.json")),
                "--t-max".into(),
                "5".into(),
            ]
        },
        status: 2,
        stderr: &["relative residual", "--project-initial"],
    },
    // --- output and show
    Case {
        name: "--format bincode without --output",
        args: |_| {
            with(
                &["solve"],
                paper(),
                &["--horizon", "3", "--format", "bincode"],
            )
        },
        status: 2,
        stderr: &["--format bincode needs --output"],
    },
    Case {
        name: "show of a JSON file",
        args: |_| vec!["show".into(), paper()],
        status: 2,
        stderr: &["problem.json", "not a ddgame bincode result"],
    },
    Case {
        name: "show of a missing file",
        args: |d| vec!["show".into(), os(&d.join("none.bin"))],
        status: 2,
        stderr: &["none.bin", "No such file"],
    },
    Case {
        name: "show of a truncated bincode result",
        args: |d| {
            let full = d.join("full.bin");
            let out = run(with(
                &["solve"],
                paper(),
                &["--horizon", "3", "--format", "bincode", "-o", &os(&full)],
            ));
            assert!(out.status.success(), "solve to bincode: {}", stderr(&out));
            let bytes = std::fs::read(&full).unwrap();
            let cut = d.join("cut.bin");
            std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
            vec!["show".into(), os(&cut)]
        },
        status: 2,
        stderr: &["cut.bin", "corrupt result"],
    },
    Case {
        name: "show of a bincode result cut inside its header",
        args: |d| {
            let full = d.join("full.bin");
            let out = run(with(
                &["known"],
                paper(),
                &["--horizon", "2", "--format", "bincode", "-o", &os(&full)],
            ));
            assert!(out.status.success(), "known to bincode: {}", stderr(&out));
            let bytes = std::fs::read(&full).unwrap();
            let cut = d.join("cut.bin");
            std::fs::write(&cut, &bytes[..11]).unwrap();
            vec!["show".into(), os(&cut)]
        },
        status: 2,
        stderr: &["cut.bin", "corrupt result header"],
    },
    Case {
        name: "show of an 18-byte file claiming a 1 GiB kind",
        args: |d| {
            let mut bytes = b"DDGAME\x01\x00".to_vec();
            bytes.push(0xFC); // a u32 length follows: 2^30 - 64
            bytes.extend(((1u32 << 30) - 64).to_le_bytes());
            bytes.extend(b"solve");
            let tiny = d.join("tiny.bin");
            std::fs::write(&tiny, bytes).unwrap();
            vec!["show".into(), os(&tiny)]
        },
        status: 2,
        stderr: &["tiny.bin", "a length prefix claims more than the 10 bytes"],
    },
    // --- numeric arguments
    Case {
        name: "negative --rank-tol",
        args: |_| with(&["check"], paper(), &["--rank-tol=-1"]),
        status: 2,
        stderr: &["--rank-tol -1", "must be a finite number ≥ 0"],
    },
    Case {
        name: "negative --rank-tol as a separate word",
        args: |_| with(&["check"], paper(), &["--rank-tol", "-1"]),
        status: 2,
        stderr: &["--rank-tol -1", "must be a finite number ≥ 0"],
    },
    Case {
        name: "NaN --rank-abs-tol",
        args: |_| {
            with(
                &["solve"],
                paper(),
                &["--horizon", "3", "--rank-abs-tol", "nan"],
            )
        },
        status: 2,
        stderr: &["--rank-abs-tol NaN", "must be a finite number ≥ 0"],
    },
    Case {
        name: "sweep --steps 0",
        args: |_| with(&["sweep"], paper(), &["--t-max", "5", "--steps", "0"]),
        status: 2,
        stderr: &["--steps 0", "must be between 1 and"],
    },
    Case {
        name: "sweep --tol 0",
        args: |_| with(&["sweep"], paper(), &["--t-max", "5", "--tol", "0"]),
        status: 2,
        stderr: &["--tol 0", "must be a finite number > 0"],
    },
    Case {
        name: "solve --max-condition 0",
        args: |_| {
            with(
                &["solve"],
                paper(),
                &["--horizon", "3", "--max-condition", "0"],
            )
        },
        status: 2,
        stderr: &["--max-condition 0", "must be a finite number > 0"],
    },
    // --- numerical failures (exit 1)
    Case {
        name: "solve: H̃_t judged singular (--max-condition 1)",
        args: |_| {
            with(
                &["solve"],
                paper(),
                &["--horizon", "5", "--max-condition", "1"],
            )
        },
        status: 1,
        stderr: &[
            "H̃_t is singular or near-singular at stage t = 5",
            "exceeds the limit 1.0e0",
        ],
    },
    Case {
        name: "sweep --method backward: H̃_t judged singular",
        args: |_| {
            with(
                &["sweep"],
                paper(),
                &[
                    "--t-max",
                    "3",
                    "--method",
                    "backward",
                    "--max-condition",
                    "1",
                ],
            )
        },
        status: 1,
        // Horizons run longest first; the failing horizon reported is one of those computed.
        stderr: &[
            "horizon T = ",
            "H̃_t is singular or near-singular at stage t = ",
        ],
    },
    Case {
        name: "sweep (window): H̄ judged singular",
        args: |_| {
            with(
                &["sweep"],
                paper(),
                &["--t-max", "3", "--max-condition", "1"],
            )
        },
        status: 1,
        stderr: &["window recursion", "singular"],
    },
    Case {
        name: "play: H̄ judged singular",
        args: |_| {
            with(
                &["play"],
                paper(),
                &["--horizons", "2,2", "--max-condition", "1"],
            )
        },
        status: 1,
        stderr: &["singular"],
    },
    Case {
        name: "known: H̄ judged singular",
        args: |d| {
            // R^{11} tiny and D's first column zero: player 1's own block of H̄_T is 1e-300.
            edited(d, &["known", "--horizon", "2"], |v| {
                v["players"][0]["r"][0] = json!([[1e-300]]);
                v["system"]["d"] = json!([[0.0, 0.5], [0.0, 1.0]]);
            })
        },
        status: 1,
        stderr: &["H̄ is singular or near-singular", "at stage t = 2"],
    },
];

#[test]
fn error_format_json_puts_the_error_on_stderr_as_json() {
    for (args, status, kind, piece) in [
        (
            with(
                &["--error-format", "json", "solve"],
                paper(),
                &["--horizon", "0"],
            ),
            2,
            "input",
            "at least 1",
        ),
        (
            with(
                &["solve"],
                paper(),
                &[
                    "--horizon",
                    "4",
                    "--max-condition",
                    "1",
                    "--error-format",
                    "json",
                ],
            ),
            1,
            "numerical",
            "stage t = 4",
        ),
        (
            // A command's --format json asks for JSON errors as well.
            with(&["known"], paper(), &["--horizon", "0", "--format", "json"]),
            2,
            "input",
            "--horizon 0",
        ),
    ] {
        let out = run(&args);
        assert_eq!(out.status.code(), Some(status), "{args:?}");
        let err: Value = serde_json::from_slice(&out.stderr)
            .unwrap_or_else(|e| panic!("{args:?}: stderr is not JSON ({e}): {}", stderr(&out)));
        let body = &err["error"];
        assert_eq!(body["kind"], kind, "{err}");
        assert_eq!(body["exit_status"], status, "{err}");
        let message = body["message"].as_str().expect("message");
        assert!(message.contains(piece), "{message}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn check_reads_order_lag_and_t_limit_of_the_paper_data() {
    let v = stdout_json(&run(["check".to_string(), paper()]), "check");
    assert_eq!(v["order"], 3);
    assert_eq!(v["lag"], 2);
    assert_eq!(v["t_limit"], 164);
    assert_eq!(v["initial_consistent"], true);
    let residual = v["initial_residual"].as_f64().expect("initial_residual");
    assert!(residual < 1e-12, "residual {residual}");

    let out = run(["check".to_string(), os(&testdata("problem-printed-d.json"))]);
    let v = stdout_json(&out, "check printed D");
    assert_eq!(v["initial_consistent"], false);
    let residual = v["initial_residual"].as_f64().expect("initial_residual");
    assert!(residual > 1e-2, "residual {residual}");
    assert_eq!(v["order"], 3);
    // The verdict is also a warning on stderr (exit 0).
    assert!(stderr(&out).contains("initial data lie off the behavior"));
}

fn matrix_shape(v: &Value) -> (usize, usize) {
    let rows = v.as_array().expect("rows");
    let cols = rows
        .first()
        .map(|r| r.as_array().expect("row").len())
        .unwrap_or(0);
    assert!(
        rows.iter().all(|r| r.as_array().unwrap().len() == cols),
        "ragged"
    );
    (rows.len(), cols)
}

fn numbers(v: &Value, len: usize) -> Vec<f64> {
    let a = v.as_array().expect("array");
    assert_eq!(a.len(), len, "{v}");
    a.iter().map(|x| x.as_f64().expect("number")).collect()
}

#[test]
fn solve_prints_stages_and_costs() {
    let v = stdout_json(
        &run(with(&["solve"], paper(), &["--horizon", "4"])),
        "solve",
    );
    assert_eq!(v["horizon"], 4);
    let stages = v["stages"].as_array().expect("stages");
    assert_eq!(stages.len(), 4);
    for (idx, s) in stages.iter().enumerate() {
        let t = idx + 1;
        assert_eq!(s["stage"], t);
        // K_t is m × d_{t−1}, d_{t−1} = T_ini(m + p) + (t − 1)m = 8 + 2(t − 1).
        assert_eq!(matrix_shape(&s["k"]), (2, 8 + 2 * (t - 1)));
        numbers(&s["l"], 2);
    }
    let cost = numbers(&v["cost"], 2);
    assert!(cost.iter().all(|c| c.is_finite()));

    // The printed-D copy with --project-initial solves.
    let out = run([
        "solve".to_string(),
        os(&testdata("problem-printed-d.json")),
        "--horizon".into(),
        "4".into(),
        "--project-initial".into(),
    ]);
    let v = stdout_json(&out, "solve --project-initial");
    assert_eq!(v["stages"].as_array().unwrap().len(), 4);
    let residual = v["initial_residual"].as_f64().unwrap();
    assert!(
        residual > 1e-2,
        "the residual before projection is reported: {residual}"
    );
}

#[test]
fn sweep_prints_every_horizon_and_the_selected_one() {
    let v = stdout_json(
        &run(with(
            &["sweep"],
            paper(),
            &["--t-max", "12", "--steps", "200"],
        )),
        "sweep",
    );
    let hs = v["horizons"].as_array().expect("horizons");
    assert_eq!(hs.len(), 12);
    for (idx, h) in hs.iter().enumerate() {
        assert_eq!(h["horizon"], idx + 1);
        assert_eq!(matrix_shape(&h["k1"]), (2, 8));
        numbers(&h["l1"], 2);
        assert_eq!(h["closed_loop_cost"].as_array().unwrap().len(), 2);
    }
    // T = 1 is a divergent closed loop, reported, not an error.
    assert_eq!(hs[0]["divergent"], true);
    assert_eq!(hs[11]["divergent"], false);
    let selected = v["selected_horizon"].as_u64().expect("converges within 12");
    assert!((1..12).contains(&selected));
    // The file gives the system: the known-game costs come along.
    numbers(&v["known_cost"], 2);
}

#[test]
fn play_prints_costs_and_the_trajectory() {
    let v = stdout_json(
        &run(with(
            &["play"],
            paper(),
            &["--horizons", "3,10", "--steps", "25"],
        )),
        "play",
    );
    assert_eq!(v["horizons"], json!([3, 10]));
    assert_eq!(v["closed_loop_cost"].as_array().unwrap().len(), 2);
    assert_eq!(matrix_shape(&v["trajectory"]["u"]), (25, 2));
    assert_eq!(matrix_shape(&v["trajectory"]["y"]), (25, 2));

    // Both players short-sighted (T = 1): divergent, reported as such.
    let v = stdout_json(
        &run(with(
            &["play"],
            paper(),
            &["--horizons", "1,1", "--steps", "40"],
        )),
        "play 1,1",
    );
    assert_eq!(v["divergent"], true);
    assert!(v["spectral_radius"].as_f64().unwrap() > 1.0);
}

#[test]
fn known_prints_finite_and_infinite_equilibria() {
    let v = stdout_json(
        &run(with(&["known"], paper(), &["--horizon", "3"])),
        "known --horizon",
    );
    let stages = v["stages"].as_array().expect("stages");
    assert_eq!(stages.len(), 3);
    for (idx, s) in stages.iter().enumerate() {
        assert_eq!(s["stage"], idx + 1);
        assert_eq!(matrix_shape(&s["k"]), (2, 3));
        numbers(&s["l"], 2);
    }
    numbers(&v["cost"], 2);

    let v = stdout_json(
        &run(with(&["known"], paper(), &["--infinite"])),
        "known --infinite",
    );
    assert_eq!(matrix_shape(&v["k"]), (2, 3));
    numbers(&v["l"], 2);
    let cost = numbers(&v["cost"], 2);
    // README: J^1(x1) = 5.580933, J^2(x1) = 12.019317.
    assert!((cost[0] - 5.580933).abs() < 1e-5, "{cost:?}");
    assert!((cost[1] - 12.019317).abs() < 1e-5, "{cost:?}");
}

#[test]
fn bincode_results_show_as_the_same_json() {
    let dir = common::scratch("bad_input", "roundtrip");
    // `check` probes every depth of the data: on the first 200 samples, to stay quick.
    let short = os(&problem_with(&dir, short_data));
    let commands: [(&[&str], String); 5] = [
        (&["solve", "--horizon", "5", "--with-value"], paper()),
        (&["sweep", "--t-max", "6", "--steps", "50"], paper()),
        (&["play", "--horizons", "2,5", "--steps", "30"], paper()),
        (&["known", "--infinite"], paper()),
        (&["check"], short),
    ];
    for (cmd, file) in commands {
        let json_out = run(with(&cmd[..1], file.clone(), &cmd[1..]));
        let direct = stdout_json(&json_out, cmd[0]);
        let bin = dir.join(format!("{}.bin", cmd[0]));
        let mut rest: Vec<&str> = cmd[1..].to_vec();
        let bin_s = os(&bin);
        rest.extend(["--format", "bincode", "-o", &bin_s]);
        let out = run(with(&cmd[..1], file, &rest));
        assert!(out.status.success(), "{cmd:?} to bincode: {}", stderr(&out));
        assert!(out.stdout.is_empty(), "bincode goes to the file only");
        let shown = stdout_json(&run(["show".to_string(), bin_s]), "show");
        assert_eq!(shown, direct, "{cmd:?}: show differs from the JSON output");
    }
}

#[test]
fn simulate_writes_a_problem_file_that_checks() {
    let dir = common::scratch("bad_input", "simulate");
    let file = dir.join("sim.json");
    let out = run(with(
        &["simulate"],
        paper(),
        &["--lengths", "120,90,90", "--seed", "3", "-o", &os(&file)],
    ));
    assert!(out.status.success(), "simulate: {}", stderr(&out));
    let v = stdout_json(&run(["check".to_string(), os(&file)]), "check simulated");
    assert_eq!(v["order"], 3);
    assert_eq!(v["lag"], 2);
    assert_eq!(v["initial_consistent"], true);
    // Three runs: Σ_s (len_s − L + 1) = 303 − 3L columns must reach mL + n = 2L + 3, so
    // L ≤ 60 and t_limit = 60 − T_ini = 58.
    assert_eq!(v["t_limit"], 58);
}

// ---------------------------------------------------------------------------------------------
// Hostile inputs: file kinds, format strictness, budgets, extreme numbers, outputs that would
// destroy the input, and text that would reach the terminal raw. Each row runs the binary under
// a memory limit and a timeout (see `run_bounded`).

/// One hostile row: like [`Case`], with text that must not appear in stderr, and whether the
/// row means nothing when run as root (root reads a file whatever its permissions).
#[derive(Clone, Copy)]
struct Hostile {
    name: &'static str,
    args: fn(&Path) -> Vec<String>,
    status: i32,
    stderr: &'static [&'static str],
    forbid: &'static [&'static str],
    not_as_root: bool,
}

const fn row(
    name: &'static str,
    args: fn(&Path) -> Vec<String>,
    status: i32,
    stderr: &'static [&'static str],
) -> Hostile {
    Hostile {
        name,
        args,
        status,
        stderr,
        forbid: &[],
        not_as_root: false,
    }
}

/// Address space allowed to each run (faer reserves a workspace per thread up front).
const MEMORY_LIMIT: u64 = 6 << 30;
/// Wall time allowed to each run (a debug build, on a shared machine).
const TIME_LIMIT: std::time::Duration = std::time::Duration::from_secs(120);

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().expect("mkfifo");
    assert!(ok.success(), "mkfifo {}", path.display());
}

#[cfg(unix)]
fn symlink(target: &Path, link: &Path) {
    std::os::unix::fs::symlink(target, link).expect("symlink");
}

/// Two links that point at each other; returns the first.
fn symlink_loop(d: &Path, a: &str, b: &str) -> PathBuf {
    symlink(&d.join(b), &d.join(a));
    symlink(&d.join(a), &d.join(b));
    d.join(a)
}

/// The paper's problem with `data[0].u` read from the file `name` in `d` (made by `make`).
fn u_from(d: &Path, cmd: &[&str], name: &'static str, make: fn(&Path)) -> Vec<String> {
    make(&d.join(name));
    edited(d, cmd, |v| v["data"][0]["u"] = json!(name))
}

fn unreadable(path: &Path) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::write(path, "1,2\n").unwrap();
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o000)).unwrap();
}

/// The paper's problem copied into `d` (a file the command may be asked to overwrite).
fn copy_paper(d: &Path) -> PathBuf {
    let f = d.join("problem.json");
    std::fs::copy(testdata("problem.json"), &f).unwrap();
    f
}

fn text_problem(d: &Path, text: String) -> Vec<String> {
    let f = d.join("problem.json");
    std::fs::write(&f, text).unwrap();
    vec!["check".into(), os(&f)]
}

fn paper_text() -> String {
    serde_json::to_string(paper_value()).unwrap()
}

/// A known system that doubles its state every step: its outputs leave f64 within 1100 steps.
fn unstable(v: &mut Value) {
    v["system"]["a"] = json!([[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]]);
}

fn huge_reference(v: &mut Value) {
    v["players"][0]["reference"] = json!([1e200, 1e200]);
}

const HOSTILE: &[Hostile] = &[
    // --- file kinds: the problem file
    row(
        "problem file is a FIFO",
        |d| {
            let f = d.join("fifo.json");
            mkfifo(&f);
            vec!["check".into(), os(&f)]
        },
        2,
        &["fifo.json", "FIFO (named pipe), not a regular file"],
    ),
    row(
        "problem file is /dev/zero",
        |_| vec!["check".into(), "/dev/zero".into()],
        2,
        &["/dev/zero", "character device"],
    ),
    row(
        "problem file is /dev/null",
        |_| {
            vec![
                "solve".into(),
                "/dev/null".into(),
                "--horizon".into(),
                "3".into(),
            ]
        },
        2,
        &["/dev/null", "character device"],
    ),
    row(
        "problem file is /dev/zero through a link",
        |d| {
            let f = d.join("zero.json");
            symlink(Path::new("/dev/zero"), &f);
            vec!["sweep".into(), os(&f), "--t-max".into(), "3".into()]
        },
        2,
        &["zero.json", "character device"],
    ),
    row(
        "problem file is a directory",
        |d| vec!["check".into(), os(d)],
        2,
        &["directory, not a regular file"],
    ),
    row(
        "problem file is a symlink loop",
        |d| {
            let f = symlink_loop(d, "a.json", "b.json");
            vec!["check".into(), os(&f)]
        },
        2,
        &["a.json", "symbolic links"],
    ),
    Hostile {
        name: "problem file is unreadable",
        args: |d| {
            let f = d.join("locked.json");
            unreadable(&f);
            vec!["check".into(), os(&f)]
        },
        status: 2,
        stderr: &["locked.json", "Permission denied"],
        forbid: &[],
        not_as_root: true,
    },
    row(
        "problem file is a dangling link",
        |d| {
            let f = d.join("dangling.json");
            symlink(&d.join("gone.json"), &f);
            vec!["check".into(), os(&f)]
        },
        2,
        &["dangling.json", "No such file"],
    ),
    row(
        "simulate reads a FIFO",
        |d| {
            let f = d.join("fifo.json");
            mkfifo(&f);
            vec!["simulate".into(), os(&f), "--lengths".into(), "50".into()]
        },
        2,
        &["fifo.json", "FIFO"],
    ),
    row(
        "report reads /dev/zero",
        |d| {
            vec![
                "report".into(),
                "/dev/zero".into(),
                "--t-max".into(),
                "3".into(),
                "--out-dir".into(),
                os(&d.join("out")),
            ]
        },
        2,
        &["/dev/zero", "character device"],
    ),
    // --- file kinds: data files
    row(
        "data file is a FIFO",
        |d| u_from(d, &["check"], "u.csv", mkfifo),
        2,
        &["u.csv", "FIFO"],
    ),
    row(
        ".npy data file is a FIFO",
        |d| u_from(d, &["check"], "u.npy", mkfifo),
        2,
        &["u.npy", "FIFO"],
    ),
    row(
        "data file is /dev/zero",
        |d| {
            u_from(d, &["check"], "zero.csv", |f| {
                symlink(Path::new("/dev/zero"), f)
            })
        },
        2,
        &["zero.csv", "character device"],
    ),
    row(
        ".npy data file is /dev/zero",
        |d| {
            u_from(d, &["check"], "zero.npy", |f| {
                symlink(Path::new("/dev/zero"), f)
            })
        },
        2,
        &["zero.npy", "character device"],
    ),
    row(
        "data file is /dev/null",
        |d| {
            u_from(d, &["check"], "null.txt", |f| {
                symlink(Path::new("/dev/null"), f)
            })
        },
        2,
        &["null.txt", "character device"],
    ),
    row(
        "data file is a directory",
        |d| {
            u_from(d, &["check"], "dir.csv", |f| {
                std::fs::create_dir(f).unwrap()
            })
        },
        2,
        &["dir.csv", "directory"],
    ),
    row(
        "data file is a symlink loop",
        |d| {
            symlink_loop(d, "l1.csv", "l2.csv");
            edited(d, &["check"], |v| v["data"][0]["u"] = json!("l1.csv"))
        },
        2,
        &["l1.csv", "symbolic links"],
    ),
    Hostile {
        name: "data file is unreadable",
        args: |d| u_from(d, &["check"], "locked.csv", unreadable),
        status: 2,
        stderr: &["locked.csv", "Permission denied"],
        forbid: &[],
        not_as_root: true,
    },
    row(
        "data file is missing",
        |d| edited(d, &["check"], |v| v["data"][0]["y"] = json!("nothere.csv")),
        2,
        &["nothere.csv", "No such file"],
    ),
    row(
        "shared data file is a FIFO",
        |d| {
            mkfifo(&d.join("both.csv"));
            edited(
                d,
                &["check"],
                |v| {
                    v["data"][0] =
                        json!({"file": "both.csv", "u_columns": [0, 2], "y_columns": [2, 4]})
                },
            )
        },
        2,
        &["both.csv", "FIFO"],
    ),
    row(
        "shared data file is /dev/zero",
        |d| {
            symlink(Path::new("/dev/zero"), &d.join("both.tsv"));
            edited(
                d,
                &["check"],
                |v| {
                    v["data"][0] =
                        json!({"file": "both.tsv", "u_columns": [0, 2], "y_columns": [2, 4]})
                },
            )
        },
        2,
        &["both.tsv", "character device"],
    ),
    // --- file kinds: show
    row(
        "show of a FIFO",
        |d| {
            let f = d.join("r.bin");
            mkfifo(&f);
            vec!["show".into(), os(&f)]
        },
        2,
        &["r.bin", "FIFO"],
    ),
    row(
        "show of /dev/zero",
        |_| vec!["show".into(), "/dev/zero".into()],
        2,
        &["/dev/zero", "character device"],
    ),
    row(
        "show of /dev/urandom",
        |_| vec!["show".into(), "/dev/urandom".into()],
        2,
        &["/dev/urandom", "character device"],
    ),
    row(
        "show of a directory",
        |d| vec!["show".into(), os(d)],
        2,
        &["directory"],
    ),
    row(
        "show of a symlink loop",
        |d| {
            let f = symlink_loop(d, "a.bin", "b.bin");
            vec!["show".into(), os(&f)]
        },
        2,
        &["a.bin", "symbolic links"],
    ),
    Hostile {
        name: "show of an unreadable file",
        args: |d| {
            let f = d.join("locked.bin");
            unreadable(&f);
            vec!["show".into(), os(&f)]
        },
        status: 2,
        stderr: &["locked.bin", "Permission denied"],
        forbid: &[],
        not_as_root: true,
    },
    // --- format strictness
    row(
        "trailing garbage after the problem",
        |d| text_problem(d, format!("{} garbage", paper_text())),
        2,
        &["trailing characters", "one JSON document"],
    ),
    row(
        "a second JSON document after the problem",
        |d| text_problem(d, format!("{}\n{}", paper_text(), paper_text())),
        2,
        &["trailing characters", "line 2, column 1"],
    ),
    row(
        "an empty object after the problem",
        |d| text_problem(d, format!("{} {{}}", paper_text())),
        2,
        &["trailing characters"],
    ),
    row(
        "a byte-order mark before the JSON",
        |d| text_problem(d, format!("\u{feff}{}", paper_text())),
        2,
        &["problem.json", "byte-order mark"],
    ),
    row(
        "a problem file that is not UTF-8",
        |d| {
            let f = d.join("problem.json");
            let mut b = paper_text().into_bytes();
            b[10] = 0xff;
            std::fs::write(&f, b).unwrap();
            vec!["check".into(), os(&f)]
        },
        2,
        &["problem.json", "not UTF-8", "offset 10"],
    ),
    row(
        "an empty problem file",
        |d| text_problem(d, String::new()),
        2,
        &["problem file", "EOF while parsing"],
    ),
    row(
        "a CSV with CR-only line ends",
        |d| {
            u_from(d, &["check"], "u.csv", |f| {
                std::fs::write(f, "0.1,0.2\r0.3,0.4\r").unwrap()
            })
        },
        2,
        &["u.csv, row 1", "lone carriage return"],
    ),
    row(
        "an empty data-file name for u",
        |d| edited(d, &["check"], |v| v["data"][0]["u"] = json!("")),
        2,
        &["data[0].u", "data-file name is empty"],
    ),
    row(
        "a blank data-file name for y",
        |d| edited(d, &["check"], |v| v["data"][0]["y"] = json!("  ")),
        2,
        &["data[0].y", "data-file name is empty"],
    ),
    row(
        "an empty shared data-file name",
        |d| {
            edited(d, &["check"], |v| {
                v["data"][0] = json!({"file": "", "u_columns": [0, 2], "y_columns": [2, 4]})
            })
        },
        2,
        &["data[0].file", "data-file name is empty"],
    ),
    // --- argument-driven allocation: one memory budget, checked before allocating
    row(
        "play --steps 10^12 --max-steps 10^12",
        |_| {
            with(
                &["play"],
                paper(),
                &[
                    "--horizons",
                    "3,3",
                    "--steps",
                    "1000000000000",
                    "--max-steps",
                    "1000000000000",
                ],
            )
        },
        2,
        &["--steps 1000000000000", "--max-elements 268435456"],
    ),
    row(
        "play --steps 10^9 --max-steps 10^9",
        |_| {
            with(
                &["play"],
                paper(),
                &[
                    "--horizons",
                    "3,3",
                    "--steps",
                    "1000000000",
                    "--max-steps",
                    "1000000000",
                ],
            )
        },
        2,
        &["--steps 1000000000", "--max-elements"],
    ),
    row(
        "play --steps over a small budget",
        |_| {
            with(
                &["play"],
                paper(),
                &[
                    "--horizons",
                    "3,3",
                    "--steps",
                    "1000",
                    "--max-elements",
                    "1000",
                ],
            )
        },
        2,
        &["--steps 1000", "20000 f64 elements", "--max-elements 1000"],
    ),
    row(
        "play --steps usize::MAX",
        |_| {
            with(
                &["play"],
                paper(),
                &[
                    "--horizons",
                    "3,3",
                    "--steps",
                    "18446744073709551615",
                    "--max-steps",
                    "18446744073709551615",
                ],
            )
        },
        2,
        &["--steps 18446744073709551615", "--max-elements"],
    ),
    row(
        "play --steps beyond usize",
        |_| {
            with(
                &["play"],
                paper(),
                &["--horizons", "3,3", "--steps", "18446744073709551616"],
            )
        },
        2,
        &["--steps"],
    ),
    row(
        "simulate --lengths beyond --max-samples",
        |_| {
            with(
                &["simulate"],
                paper(),
                &["--lengths", "18446744073709551615,18446744073709551615"],
            )
        },
        2,
        &["--lengths", "--max-samples"],
    ),
    row(
        "sweep --steps 10^12",
        |_| {
            with(
                &["sweep"],
                paper(),
                &["--t-max", "3", "--steps", "1000000000000"],
            )
        },
        2,
        &["--steps 1000000000000", "--max-steps"],
    ),
    row(
        "solve --horizon 10^12",
        |_| with(&["solve"], paper(), &["--horizon", "1000000000000"]),
        2,
        &["--horizon 1000000000000"],
    ),
    row(
        "known --horizon 10^12",
        |_| with(&["known"], paper(), &["--horizon", "1000000000000"]),
        2,
        &["--horizon 1000000000000", "--max-horizon"],
    ),
    row(
        "check --max-elements 1",
        |_| with(&["check"], paper(), &["--max-elements", "1"]),
        2,
        &["elements asked, at most 1 allowed"],
    ),
    // --- extreme but valid numbers
    row(
        "simulate --range 1e308",
        |_| {
            with(
                &["simulate"],
                paper(),
                &["--lengths", "100", "--range", "1e308"],
            )
        },
        2,
        &["--range 1e308", "finite"],
    ),
    row(
        "simulate --range inf",
        |_| {
            with(
                &["simulate"],
                paper(),
                &["--lengths", "100", "--range", "inf"],
            )
        },
        2,
        &["--range inf", "finite number > 0"],
    ),
    row(
        "simulate --output-noise 1e308",
        |_| {
            with(
                &["simulate"],
                paper(),
                &["--lengths", "100", "--output-noise", "1e308"],
            )
        },
        1,
        &["simulate", "not a finite number"],
    ),
    row(
        "simulate on an unstable system",
        |d| edited(d, &["simulate", "--lengths", "2000"], unstable),
        1,
        &["simulate: data[0].y[", "not a finite number"],
    ),
    row(
        "solve with a 1e200 reference",
        |d| edited(d, &["solve", "--horizon", "3"], huge_reference),
        1,
        &["solve --horizon 3", "not a finite number"],
    ),
    row(
        "sweep with a 1e200 reference",
        |d| edited(d, &["sweep", "--t-max", "3"], huge_reference),
        1,
        &["non-finite"],
    ),
    row(
        "play with a 1e200 reference",
        |d| edited(d, &["play", "--horizons", "3,3"], huge_reference),
        1,
        &["non-finite"],
    ),
    row(
        "known with a 1e200 reference",
        |d| edited(d, &["known", "--horizon", "3"], huge_reference),
        1,
        &["diverged", "non-finite"],
    ),
    row(
        "known --infinite with a 1e200 reference",
        |d| edited(d, &["known", "--infinite"], huge_reference),
        1,
        &["finite"],
    ),
    row(
        "solve with q of 1e300",
        |d| {
            edited(d, &["solve", "--horizon", "3"], |v| {
                v["players"][1]["q"] = json!([[1e300, 0.0], [0.0, 1e300]])
            })
        },
        1,
        &["H̃_t is singular", "at stage t = 3"],
    ),
    // --- outputs: never destroy the input, and say which flag chose the file
    row(
        "--output is the input",
        |d| {
            let f = copy_paper(d);
            vec![
                "solve".into(),
                os(&f),
                "--horizon".into(),
                "3".into(),
                "--output".into(),
                os(&f),
            ]
        },
        2,
        &["--output", "is the input problem file"],
    ),
    row(
        "--output is the input by another path",
        |d| {
            let f = copy_paper(d);
            std::fs::create_dir(d.join("sub")).unwrap();
            vec![
                "check".into(),
                os(&f),
                "-o".into(),
                os(&d.join("sub/../problem.json")),
            ]
        },
        2,
        &["--output", "is the input problem file"],
    ),
    row(
        "--output is a link to the input",
        |d| {
            let f = copy_paper(d);
            symlink(&f, &d.join("link.json"));
            vec![
                "sweep".into(),
                os(&f),
                "--t-max".into(),
                "3".into(),
                "-o".into(),
                os(&d.join("link.json")),
            ]
        },
        2,
        &["--output", "link.json", "is the input problem file"],
    ),
    row(
        "--output is a hard link to the input",
        |d| {
            let f = copy_paper(d);
            std::fs::hard_link(&f, d.join("hard.json")).unwrap();
            vec![
                "known".into(),
                os(&f),
                "--horizon".into(),
                "2".into(),
                "-o".into(),
                os(&d.join("hard.json")),
            ]
        },
        2,
        &["--output", "hard.json", "is the input problem file"],
    ),
    row(
        "simulate --output is the input",
        |d| {
            let f = copy_paper(d);
            vec![
                "simulate".into(),
                os(&f),
                "--lengths".into(),
                "50".into(),
                "-o".into(),
                os(&f),
            ]
        },
        2,
        &["--output", "is the input problem file"],
    ),
    row(
        "play --output is the input",
        |d| {
            let f = copy_paper(d);
            vec![
                "play".into(),
                os(&f),
                "--horizons".into(),
                "2,2".into(),
                "-o".into(),
                os(&f),
            ]
        },
        2,
        &["--output", "is the input problem file"],
    ),
    row(
        "report --out-dir holding the input as report.json",
        |d| {
            let f = d.join("report.json");
            std::fs::copy(testdata("problem.json"), &f).unwrap();
            vec![
                "report".into(),
                os(&f),
                "--t-max".into(),
                "3".into(),
                "--out-dir".into(),
                os(d),
            ]
        },
        2,
        &["--out-dir", "is the input problem file"],
    ),
    row(
        "--output in a missing folder",
        |d| {
            with(
                &["solve"],
                paper(),
                &["--horizon", "3", "-o", &os(&d.join("no/such/out.json"))],
            )
        },
        2,
        &["--output", "out.json", "No such file"],
    ),
    row(
        "--output is a directory",
        |d| {
            std::fs::create_dir_all(d.join("out.json/inside")).unwrap();
            with(
                &["solve"],
                paper(),
                &["--horizon", "3", "-o", &os(&d.join("out.json"))],
            )
        },
        2,
        &["--output", "out.json"],
    ),
    row(
        "report --out-dir is a file",
        |d| {
            let f = d.join("file");
            std::fs::write(&f, "x").unwrap();
            vec![
                "report".into(),
                paper(),
                "--t-max".into(),
                "3".into(),
                "--out-dir".into(),
                os(&f),
            ]
        },
        2,
        &["--out-dir"],
    ),
    row(
        "sweep --plot is a file",
        |d| {
            let f = d.join("file");
            std::fs::write(&f, "x").unwrap();
            with(&["sweep"], paper(), &["--t-max", "3", "--plot", &os(&f)])
        },
        2,
        &["--plot"],
    ),
    // --- terminal safety: control characters are escaped in text output
    Hostile {
        name: "escape sequence in a data-file name",
        args: |d| {
            edited(d, &["check"], |v| {
                v["data"][0]["u"] = json!("\u{1b}[2J\rfake.csv")
            })
        },
        status: 2,
        stderr: &["\\u{1b}[2J\\rfake.csv", "No such file"],
        forbid: &["\u{1b}", "\r"],
        not_as_root: false,
    },
    Hostile {
        name: "escape sequence in a column name",
        args: |d| {
            std::fs::write(d.join("both.csv"), "a,b,c,d\n1,2,3,4\n").unwrap();
            edited(
                d,
                &["check"],
                |v| v["data"][0] = json!({"file": "both.csv", "u_columns": ["\u{1b}]0;owned\u{7}", "b"], "y_columns": ["c", "d"]}),
            )
        },
        status: 2,
        stderr: &["\\u{1b}]0;owned\\u{7}"],
        forbid: &["\u{1b}", "\u{7}"],
        not_as_root: false,
    },
    Hostile {
        name: "newline in a data-file name",
        args: |d| {
            edited(d, &["check"], |v| {
                v["data"][0]["y"] = json!("a\nerror: fake.csv")
            })
        },
        status: 2,
        stderr: &["a\\nerror: fake.csv"],
        forbid: &["\nerror: fake"],
        not_as_root: false,
    },
    Hostile {
        name: "control characters in a data field",
        args: |d| {
            u_from(d, &["check"], "u.csv", |f| {
                std::fs::write(f, "1,2\n\u{1b}[31m,4\n").unwrap()
            })
        },
        status: 2,
        stderr: &["u.csv, row 2, column 1", "\\u{1b}[31m"],
        forbid: &["\u{1b}"],
        not_as_root: false,
    },
];

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

/// Runs the binary with at most [`MEMORY_LIMIT`] of address space and [`TIME_LIMIT`] of wall
/// time; `None` when the time ran out (the process is killed).
fn run_bounded(args: &[String]) -> Option<Output> {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(BIN);
    cmd.args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let lim = libc::rlimit {
                rlim_cur: MEMORY_LIMIT,
                rlim_max: MEMORY_LIMIT,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let child = cmd.spawn().expect("run ddgame");
    let pid = child.id() as libc::pid_t;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(TIME_LIMIT) {
        Ok(out) => Some(out.expect("wait for ddgame")),
        Err(_) => {
            // SAFETY: the child has not been reaped (its waiter is still waiting).
            unsafe { libc::kill(pid, libc::SIGKILL) };
            None
        }
    }
}

/// Every row of [`CASES`] and [`HOSTILE`]: the documented exit status (never 101, never a
/// signal), the field or flag named on stderr, nothing on stdout, within [`TIME_LIMIT`] and
/// [`MEMORY_LIMIT`].
#[test]
fn bad_inputs_exit_with_their_status_and_name_what_is_wrong() {
    let rows: Vec<Hostile> = CASES
        .iter()
        .map(|c| row(c.name, c.args, c.status, c.stderr))
        .chain(HOSTILE.iter().copied())
        .collect();
    assert!(rows.len() >= 100, "{} rows", rows.len());
    let root = is_root();
    let failures = Mutex::new(Vec::<String>::new());
    let skipped = Mutex::new(Vec::<&str>::new());
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let idx = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = rows.get(idx) else { break };
                if case.not_as_root && root {
                    skipped.lock().unwrap().push(case.name);
                    continue;
                }
                let dir = common::scratch("bad_input", &format!("hostile{idx:03}"));
                let args = (case.args)(&dir);
                let start = std::time::Instant::now();
                let out = run_bounded(&args);
                let secs = start.elapsed().as_secs_f64();
                let mut wrong = Vec::new();
                let err = match &out {
                    None => {
                        wrong.push(format!("still running after {TIME_LIMIT:?}"));
                        String::new()
                    }
                    Some(out) => {
                        let err = stderr(out);
                        match out.status.code() {
                            Some(101) => wrong.push("exit 101 (a panic)".into()),
                            None => wrong.push(format!("killed by a signal: {:?}", out.status)),
                            Some(c) if c != case.status => {
                                wrong.push(format!("exit {c}, expected {}", case.status))
                            }
                            _ => {}
                        }
                        for piece in case.stderr {
                            if !err.contains(piece) {
                                wrong.push(format!("stderr lacks {piece:?}"));
                            }
                        }
                        for piece in case.forbid {
                            if err.contains(piece) {
                                wrong.push(format!("stderr holds {piece:?} raw"));
                            }
                        }
                        if !out.stdout.is_empty() {
                            wrong.push(format!("{} bytes on stdout", out.stdout.len()));
                        }
                        if err.contains("panicked") || err.contains("memory allocation") {
                            wrong.push("panicked or ran out of memory".into());
                        }
                        err
                    }
                };
                eprintln!("[{idx:03}] {secs:>6.2} s  {}", case.name);
                if !wrong.is_empty() {
                    failures.lock().unwrap().push(format!(
                        "[{idx}] {}: {}\n    args: {args:?}\n    stderr: {}",
                        case.name,
                        wrong.join("; "),
                        err.trim_end()
                    ));
                }
            });
        }
    });
    for name in skipped.into_inner().unwrap() {
        eprintln!("skipped (running as root, which reads any file): {name}");
    }
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} hostile rows failed:\n{}",
        failures.len(),
        rows.len(),
        failures.join("\n")
    );
}
