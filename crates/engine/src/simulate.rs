//! `simulate`: offline data and matched initial data from a problem file's known system, with
//! measurement and process noise on request.

use ddgame_game::problem::{DataSpec, MatrixSpec, ProblemFile, WindowSpec};
use ddgame_game::{gaussian_noise, mat_from_rows, mat_to_rows, uniform_inputs, System};
use faer::{Col, Mat};
use serde::{Deserialize, Serialize};

use crate::options::{non_negative, positive};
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
    // `allow_negative_numbers` reads "-1" but not "-1,-1": the list needs hyphen values.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_delimiter = ',', allow_hyphen_values = true)
    )]
    pub initial_state: Option<Vec<f64>>,
    /// Keep the file's `initial.u` (if any) instead of drawing new initial inputs.
    #[cfg_attr(feature = "clap", arg(long))]
    pub keep_initial_inputs: bool,
    /// Largest number of samples generated.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 10_000_000))]
    pub max_samples: usize,
    /// Measurement noise: white Gaussian of standard deviation S times the RMS of the clean
    /// outputs, on every offline output and on the initial window's outputs (S = 0.01 is an
    /// SNR of 40 dB).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "S",
            default_value_t = 0.0,
            allow_negative_numbers = true
        )
    )]
    pub output_noise: f64,
    /// Process noise: white Gaussian w_t of standard deviation S in x_{t+1} = Ax + Bu + G w_t,
    /// through the channel G of `process_channel`, in the offline data and the initial window.
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "S",
            default_value_t = 0.0,
            allow_negative_numbers = true
        )
    )]
    pub process_noise: f64,
    /// The channel G of process noise: `input` (G = B, the inputs as applied are disturbed) or
    /// `state` (G = I, every state).
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value = "input"))]
    pub process_channel: ProcessChannel,
    /// Seed of the noise (default: `seed`).
    #[cfg_attr(feature = "clap", arg(long))]
    pub noise_seed: Option<u64>,
}

/// Where process noise enters the state (`--process-channel`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum ProcessChannel {
    /// G = B: noise on the inputs as the plant receives them.
    #[default]
    Input,
    /// G = I: noise on every state.
    State,
}

/// An independent seed for each noise stream: `kind` names the stream, `index` the trajectory.
fn stream(seed: u64, kind: u64, index: u64) -> u64 {
    seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(kind.wrapping_mul(0x1000_0000_01b3))
        .wrapping_add(index)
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
            output_noise: 0.0,
            process_noise: 0.0,
            process_channel: ProcessChannel::Input,
            noise_seed: None,
        }
    }
}

/// `file` with its data and initial data replaced by a simulation of its `system`.
pub fn simulate(mut file: ProblemFile, opts: &SimulateOptions) -> Result<ProblemFile, Error> {
    let spec = file
        .system
        .clone()
        .ok_or_else(|| Error::input("system: `simulate` needs the known system (A, B, C, D)"))?;
    if file.exogenous.is_some() {
        return Err(Error::input(
            "exogenous: `simulate` does not generate exogenous records yet; write their data by hand",
        ));
    }
    positive("--range", opts.range)?;
    if !(opts.range + opts.range).is_finite() {
        return Err(Error::input(format!(
            "--range {:e}: inputs are drawn from [−RANGE, RANGE], whose width must be a finite \
             number: RANGE at most {:e}",
            opts.range,
            f64::MAX / 2.0
        )));
    }
    non_negative("--output-noise", opts.output_noise)?;
    non_negative("--process-noise", opts.process_noise)?;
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
    let noise_seed = opts.noise_seed.unwrap_or(opts.seed);
    let channel = match opts.process_channel {
        ProcessChannel::Input => sys.b.clone(),
        ProcessChannel::State => Mat::identity(n, n),
    };
    let disturbed = |u: &Mat<f64>, x0: faer::ColRef<'_, f64>, kind: u64, s: u64| {
        if opts.process_noise > 0.0 {
            let w = gaussian_noise(
                stream(noise_seed, kind, s),
                u.nrows(),
                channel.ncols(),
                opts.process_noise,
            );
            sys.simulate_disturbed(x0, u.as_ref(), Some((channel.as_ref(), w.as_ref())))
        } else {
            sys.simulate(x0, u.as_ref())
        }
    };
    // Offline data from x^d_1 = 0.
    let runs: Vec<(Mat<f64>, Mat<f64>)> = opts
        .lengths
        .iter()
        .enumerate()
        .map(|(s, &len)| {
            let u = uniform_inputs(opts.seed.wrapping_add(s as u64), len, m, opts.range);
            let (y, _) = disturbed(&u, Col::zeros(n).as_ref(), 1, s as u64);
            (u, y)
        })
        .collect();
    // Measurement noise relative to the RMS of the clean outputs of all trajectories.
    let (sq, count) = runs.iter().fold((0.0, 0usize), |(sq, c), (_, y)| {
        (sq + y.squared_norm_l2(), c + y.nrows() * y.ncols())
    });
    let noise_std = opts.output_noise * (sq / count.max(1) as f64).sqrt();
    let measured = |y: Mat<f64>, kind: u64, s: u64| {
        if noise_std > 0.0 {
            &y + gaussian_noise(stream(noise_seed, kind, s), y.nrows(), y.ncols(), noise_std)
        } else {
            y
        }
    };
    file.data = runs
        .into_iter()
        .enumerate()
        .map(|(s, (u, y))| {
            let y = measured(y, 2, s as u64);
            DataSpec {
                u: Some(MatrixSpec::Inline(mat_to_rows(u.as_ref()))),
                y: Some(MatrixSpec::Inline(mat_to_rows(y.as_ref()))),
                file: None,
                u_columns: None,
                y_columns: None,
                w: None,
                w_columns: None,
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
        let MatrixSpec::Inline(u) = &file.initial.u else {
            return Err(Error::input(
                "initial.u: --keep-initial-inputs needs the initial inputs inline, not in a file",
            ));
        };
        if u.len() != t_ini || u.iter().any(|r| r.len() != m) {
            return Err(Error::input(format!(
                "initial.u: --keep-initial-inputs needs {t_ini} rows of {m} entries"
            )));
        }
        mat_from_rows(u, m)
    } else {
        uniform_inputs(opts.seed.wrapping_add(1_000_003), t_ini, m, opts.range)
    };
    let (y_ini, x1) = disturbed(&u_ini, x0.as_ref(), 3, 0);
    let y_ini = measured(y_ini, 4, 0);
    file.initial = WindowSpec {
        u: MatrixSpec::Inline(mat_to_rows(u_ini.as_ref())),
        y: MatrixSpec::Inline(mat_to_rows(y_ini.as_ref())),
        w: None,
    };
    let mut spec = spec;
    spec.x1 = Some(x1.iter().copied().collect());
    file.system = Some(spec);
    crate::finite::ensure("simulate", &file)?;
    Ok(file)
}
