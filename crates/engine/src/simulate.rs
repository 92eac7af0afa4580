//! `simulate`: offline data and matched initial data from a problem file's known system.

use ddgame_game::problem::{DataSpec, MatrixSpec, ProblemFile, WindowSpec};
use ddgame_game::{mat_from_rows, mat_to_rows, uniform_inputs, System};
use faer::Col;
use serde::{Deserialize, Serialize};

use crate::options::positive;
use crate::Error;

/// Options of `simulate`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct SimulateOptions {
    /// Length of each trajectory, e.g. `500` or `120,80,80`.
    #[cfg_attr(feature = "clap", arg(long, value_delimiter = ',', required = true))]
    pub lengths: Vec<usize>,
    /// Seed of the input generator (trajectory s uses seed + s).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 0))]
    pub seed: u64,
    /// Inputs are drawn uniformly from [−RANGE, RANGE].
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 5.0, allow_negative_numbers = true)
    )]
    pub range: f64,
    /// State at the start of the initial window (x_{−T_ini+1}), comma separated; default zero.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_delimiter = ',', allow_negative_numbers = true)
    )]
    pub initial_state: Option<Vec<f64>>,
    /// Keep the file's `initial.u` (if any) instead of drawing new initial inputs.
    #[cfg_attr(feature = "clap", arg(long))]
    pub keep_initial_inputs: bool,
    /// Largest number of samples generated.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 10_000_000))]
    pub max_samples: usize,
}

impl Default for SimulateOptions {
    fn default() -> Self {
        SimulateOptions {
            lengths: Vec::new(),
            seed: 0,
            range: 5.0,
            initial_state: None,
            keep_initial_inputs: false,
            max_samples: 10_000_000,
        }
    }
}

/// `file` with its data and initial data replaced by a simulation of its `system`.
pub fn simulate(mut file: ProblemFile, opts: &SimulateOptions) -> Result<ProblemFile, Error> {
    let spec = file
        .system
        .clone()
        .ok_or_else(|| Error::input("system: `simulate` needs the known system (A, B, C, D)"))?;
    positive("--range", opts.range)?;
    if opts.lengths.is_empty() {
        return Err(Error::input(
            "--lengths: give at least one trajectory length",
        ));
    }
    let total: usize = opts
        .lengths
        .iter()
        .fold(0usize, |s, &l| s.saturating_add(l));
    if opts.lengths.contains(&0) {
        return Err(Error::input(
            "--lengths: every trajectory needs at least one sample",
        ));
    }
    if total > opts.max_samples {
        return Err(Error::input(format!(
            "--lengths: {total} samples asked, at most --max-samples {} allowed",
            opts.max_samples
        )));
    }
    let n = spec.a.len();
    let check = |name: &str, rows: &Vec<Vec<f64>>, r: usize, c: Option<usize>| {
        let c = c.unwrap_or_else(|| rows.first().map(Vec::len).unwrap_or(0));
        if rows.len() != r || rows.iter().any(|row| row.len() != c) {
            return Err(Error::input(format!(
                "system.{name}: expected {r} rows of {c} entries"
            )));
        }
        Ok(c)
    };
    check("a", &spec.a, n, Some(n))?;
    let m = check("b", &spec.b, n, None)?;
    let p = spec.c.len();
    check("c", &spec.c, p, Some(n))?;
    check("d", &spec.d, p, Some(m))?;
    let inputs: usize = file.players.iter().map(|pl| pl.inputs).sum();
    if inputs != m {
        return Err(Error::input(format!(
            "system.b has {m} columns but the players have {inputs} inputs in all"
        )));
    }
    let sys = System {
        a: mat_from_rows(&spec.a, n),
        b: mat_from_rows(&spec.b, m),
        c: mat_from_rows(&spec.c, n),
        d: mat_from_rows(&spec.d, m),
        x1: None,
    };
    let t_ini = file.t_ini;
    // Offline data from x^d_1 = 0.
    file.data = opts
        .lengths
        .iter()
        .enumerate()
        .map(|(s, &len)| {
            let u = uniform_inputs(opts.seed.wrapping_add(s as u64), len, m, opts.range);
            let (y, _) = sys.simulate(Col::zeros(n).as_ref(), u.as_ref());
            DataSpec {
                u: Some(MatrixSpec::Inline(mat_to_rows(u.as_ref()))),
                y: Some(MatrixSpec::Inline(mat_to_rows(y.as_ref()))),
                file: None,
                u_columns: None,
                y_columns: None,
            }
        })
        .collect();
    // Initial window from x_{−T_ini+1}; x_1 is the state after it.
    let x0 = match &opts.initial_state {
        Some(v) if v.len() != n => {
            return Err(Error::input(format!(
                "--initial-state has {} entries, expected n = {n}",
                v.len()
            )))
        }
        Some(v) => Col::from_fn(n, |k| v[k]),
        None => Col::zeros(n),
    };
    let u_ini = if opts.keep_initial_inputs {
        let u = &file.initial.u;
        if u.len() != t_ini || u.iter().any(|r| r.len() != m) {
            return Err(Error::input(format!(
                "initial.u: --keep-initial-inputs needs {t_ini} rows of {m} entries"
            )));
        }
        mat_from_rows(u, m)
    } else {
        uniform_inputs(opts.seed.wrapping_add(1_000_003), t_ini, m, opts.range)
    };
    let (y_ini, x1) = sys.simulate(x0.as_ref(), u_ini.as_ref());
    file.initial = WindowSpec {
        u: mat_to_rows(u_ini.as_ref()),
        y: mat_to_rows(y_ini.as_ref()),
    };
    let mut spec = spec;
    spec.x1 = Some(x1.iter().copied().collect());
    file.system = Some(spec);
    Ok(file)
}
