//! The `ddgame` binary on bad input: every case exits with the documented status (2 for bad
//! input, 1 for a numerical failure) and a message on stderr that names the field or argument and
//! what is wrong with it. Bad problem files are the paper's `testdata/paper/problem.json` with one
//! thing broken, written into a scratch folder under the target directory.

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
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("bad_input")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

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
        name: "report --t-max beyond t_limit",
        args: |d| {
            let out = os(&d.join("out"));
            edited(
                d,
                &["report", "--t-max", "500", "--out-dir", &out],
                short_data,
            )
        },
        status: 2,
        stderr: &["500 exceeds what the data support", "t_limit = 64"],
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
fn bad_inputs_exit_with_their_status_and_name_what_is_wrong() {
    assert!(CASES.len() >= 25);
    let failures = Mutex::new(Vec::<String>::new());
    let next = AtomicUsize::new(0);
    let workers = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(2)
        .min(4);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let idx = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = CASES.get(idx) else { break };
                let dir = scratch(&format!("case{idx:02}"));
                let args = (case.args)(&dir);
                let start = std::time::Instant::now();
                let out = run(&args);
                eprintln!(
                    "[{idx:02}] {:>6.2} s  {}",
                    start.elapsed().as_secs_f64(),
                    case.name
                );
                let err = stderr(&out);
                let mut wrong = Vec::new();
                if out.status.code() != Some(case.status) {
                    wrong.push(format!(
                        "exit {:?}, expected {}",
                        out.status.code(),
                        case.status
                    ));
                }
                for piece in case.stderr {
                    if !err.contains(piece) {
                        wrong.push(format!("stderr lacks {piece:?}"));
                    }
                }
                if !out.stdout.is_empty() {
                    wrong.push(format!("{} bytes on stdout", out.stdout.len()));
                }
                if err.contains("panicked") {
                    wrong.push("panicked".into());
                }
                if !wrong.is_empty() {
                    failures.lock().unwrap().push(format!(
                        "[{}] {}: {}\n    args: {:?}\n    stderr: {}",
                        idx,
                        case.name,
                        wrong.join("; "),
                        args,
                        err.trim_end()
                    ));
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        CASES.len(),
        failures.join("\n")
    );
}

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
    let dir = scratch("roundtrip");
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
    let dir = scratch("simulate");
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
