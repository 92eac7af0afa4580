//! `ddgame sweep`: Algorithm 2 over T = 1..t-max.

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::Args;
use ddgame_game::Game;
use ddgame_hankel::predictors_for_horizon;
use ddgame_horizon::{sweep, HorizonResult, Method, Sweep, SweepOptions};
use ddgame_oracle::{infinite_horizon, Dynamics, InfiniteOptions};
use serde::{Deserialize, Serialize};

use super::{initial_window, load, DataArgs, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `sweep`.
pub struct SweepArgs {
    /// The problem file.
    pub file: PathBuf,
    /// Largest horizon swept (at most t_limit).
    #[arg(long)]
    pub t_max: usize,
    #[command(flatten)]
    /// How the sweep runs.
    pub settings: SweepSettings,
    /// Write Figure 1 (gains against T) and Figure 2 (costs against T) as SVG and PNG here.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    /// How the data are judged.
    pub data: DataArgs,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
    #[command(flatten)]
    /// How the figures are drawn.
    pub figure: super::plots::FigureArgs,
}

#[derive(Args, Debug, Clone)]
/// How a sweep runs: shared by `sweep` and `report`.
pub struct SweepSettings {
    /// How K_1(T), L_1(T) are computed: the one-pass window recursion or Algorithm 1 per horizon.
    #[arg(long, value_enum, default_value = "window")]
    pub method: MethodArg,
    /// ε of the convergence test max_i ‖K^i_1(T) − K^i_1(T+1)‖₂ ≤ ε.
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    pub tol: f64,
    /// M, the closed-loop steps per horizon.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Largest M accepted.
    #[arg(long, default_value_t = 10_000_000)]
    pub max_steps: usize,
    /// H̃_t counts as singular above this condition number κ₁.
    #[arg(long, default_value_t = 1e12, allow_negative_numbers = true)]
    pub max_condition: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
/// `--method`.
pub enum MethodArg {
    /// The one-pass window recursion.
    Window,
    /// Algorithm 1 per horizon.
    Backward,
}

/// The `sweep` document (interface.md names first).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct SweepDoc {
    /// T = 1..t-max.
    pub horizons: Vec<HorizonResult>,
    /// Algorithm 2's stop.
    pub selected_horizon: Option<usize>,
    /// The first T from which the change stays ≤ ε within the sweep.
    pub settled_horizon: Option<usize>,
    /// J^i(x1) of the infinite-horizon known game, when the file gives the system and x1.
    pub known_cost: Option<Vec<f64>>,
    /// How the gains were computed.
    pub method: Method,
    /// ε.
    pub tol: f64,
    /// M.
    pub steps: usize,
    /// The outcome in words.
    pub message: String,
    /// Its relative distance from the behavior.
    pub initial_residual: f64,
}

/// Runs the sweep of `a` on `game`; shared with `report`.
pub fn compute(
    game: &Game,
    t_max: usize,
    a: &SweepSettings,
    data: &DataArgs,
    quiet: bool,
) -> Result<SweepDoc, CliError> {
    super::positive("--tol", a.tol)?;
    super::positive("--max-condition", a.max_condition)?;
    if a.steps == 0 || a.steps > a.max_steps {
        return Err(CliError::input(format!(
            "--steps {}: must be between 1 and --max-steps {}",
            a.steps, a.max_steps
        )));
    }
    let opts = data.rank_options()?;
    // The known game's cost needs none of the data: it runs beside the data layer, and its
    // errors are still reported after the sweep's.
    let (pred, known_cost) = rayon::join(
        || predictors_for_horizon(&game.data, game.t_ini, t_max, &opts),
        || known_cost(game),
    );
    let (pred, _) = pred.map_err(|e| super::horizon_arg(&format!("--t-max {t_max}"), e))?;
    if a.method == MethodArg::Backward {
        let dims = ddgame_backward::Dims {
            inputs: game.players.iter().map(|p| p.inputs).collect(),
            outputs: game.p(),
            t_ini: game.t_ini,
            t_max,
        };
        super::admit_solver(&dims, rayon::current_num_threads(), data)?;
    }
    let (z0, residual) = initial_window(game, &pred, data)?;
    let method = match a.method {
        MethodArg::Window => Method::Window,
        MethodArg::Backward => Method::Backward,
    };
    let sopts = SweepOptions {
        method,
        t_max,
        tol: a.tol,
        steps: a.steps,
        max_condition: a.max_condition,
    };
    let bar =
        (method == Method::Backward && !quiet && std::io::stderr().is_terminal()).then(|| {
            let pb = indicatif::ProgressBar::new(t_max as u64);
            pb.set_style(
                indicatif::ProgressStyle::with_template(
                    "solving horizons {bar:40} {pos}/{len} [{elapsed_precise}, eta {eta}]",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            pb
        });
    let tick = || {
        if let Some(pb) = &bar {
            pb.inc(1);
        }
    };
    let s: Sweep =
        sweep(&pred, game.costs(), z0.as_ref(), &sopts, Some(&tick)).map_err(horizon_error)?;
    if let Some(pb) = bar {
        pb.finish_and_clear();
    }
    let known_cost = known_cost?;
    Ok(SweepDoc {
        horizons: s.horizons,
        selected_horizon: s.selected_horizon,
        settled_horizon: s.settled_horizon,
        known_cost,
        method: s.method,
        tol: s.tol,
        steps: s.steps,
        message: s.message,
        initial_residual: residual,
    })
}

/// J^i(x1) of the infinite-horizon known game, when the file gives the system and x1.
pub fn known_cost(game: &Game) -> Result<Option<Vec<f64>>, CliError> {
    let Some(sys) = &game.system else {
        return Ok(None);
    };
    let Some(x1) = &sys.x1 else { return Ok(None) };
    let r = infinite_horizon(
        Dynamics::from(sys),
        game.costs(),
        Some(x1.as_ref()),
        InfiniteOptions::default(),
    )?;
    Ok(r.cost)
}

/// Exit status 1 for numerical failures of a sweep, 2 for bad input.
pub fn horizon_error(e: ddgame_horizon::HorizonError) -> CliError {
    use ddgame_horizon::HorizonError as H;
    match e {
        H::Backward {
            source:
                ddgame_backward::BackwardError::Singular { .. }
                | ddgame_backward::BackwardError::NotConvex { .. },
            ..
        }
        | H::Window { .. } => CliError::numerical(e.to_string()),
        _ => CliError::input(e.to_string()),
    }
}

/// Runs `sweep`.
pub fn run(a: SweepArgs, quiet: bool) -> Result<(), CliError> {
    let game = load(&a.file)?;
    let doc = compute(&game, a.t_max, &a.settings, &a.data, quiet)?;
    if let Some(dir) = &a.plot {
        super::plots::sweep_figures(dir, &game, &doc, &a.figure)?;
    }
    a.out.emit("sweep", &doc)
}
