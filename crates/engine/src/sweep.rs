//! `sweep`: Algorithm 2 over T = 1..t_max.

use ddgame_game::Game;
use ddgame_hankel::{EstimateDoc, InitialAssessment};
use ddgame_horizon::{sweep as run_sweep, HorizonResult, Method, SweepOptions as HorizonSweep};
use ddgame_oracle::{infinite_horizon, Dynamics, InfiniteOptions};
use serde::{Deserialize, Serialize};

use crate::bootstrap::{bootstrap, BootstrapDoc, BootstrapOptions, Resampled, Sample};
use crate::options::{own_optional_values, positive};
use crate::solve::DEFAULT_MAX_CONDITION;
use crate::{DataOptions, Error};

/// How K_1(T), L_1(T) are computed (`--method`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SweepMethod {
    /// The window recursion where the predictors are consistent across stages (exact data, or
    /// the predictors of an identified model), Algorithm 1 per horizon otherwise.
    #[default]
    Auto,
    /// The one-pass window recursion.
    Window,
    /// Algorithm 1 per horizon.
    Backward,
}

impl SweepMethod {
    /// The method for predictors that are (or are not) consistent across stages: the window
    /// recursion iterates the one-step predictor G_1, which equals Algorithm 1 on every G_t
    /// only when the G_t agree with each other; the data-based G_t of noisy records do not
    /// (measured on the paper's system at 2000 samples, σ = 10⁻²: ε-Nash gap 2.7e-4 with the
    /// window recursion against 1.3e-4 with Algorithm 1, 20× worse at σ = 0.1).
    pub fn resolve(self, consistent: bool) -> Method {
        match self {
            SweepMethod::Window => Method::Window,
            SweepMethod::Backward => Method::Backward,
            SweepMethod::Auto if consistent => Method::Window,
            SweepMethod::Auto => Method::Backward,
        }
    }
}

/// How a sweep runs: shared by `sweep` and `report`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct SweepSettings {
    /// How K_1(T), L_1(T) are computed: auto (the window recursion where the predictors are
    /// consistent across stages, else Algorithm 1 per horizon), window, or backward.
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value = "auto"))]
    pub method: SweepMethod,
    /// ε of the convergence test max_i ‖K^i_1(T) − K^i_1(T+1)‖₂ ≤ ε.
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.01, allow_negative_numbers = true)
    )]
    pub tol: f64,
    /// M, the closed-loop steps per horizon.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 1000))]
    pub steps: usize,
    /// Largest M accepted.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 10_000_000))]
    pub max_steps: usize,
    /// H̃_t counts as singular above this condition number κ₁.
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value = "1e12", allow_negative_numbers = true)
    )]
    pub max_condition: f64,
}

impl Default for SweepSettings {
    fn default() -> Self {
        SweepSettings {
            method: SweepMethod::Auto,
            tol: 0.01,
            steps: 1000,
            max_steps: 10_000_000,
            max_condition: DEFAULT_MAX_CONDITION,
        }
    }
}

/// Options of `sweep`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct SweepOptions {
    /// Largest horizon swept (at most t_limit).
    #[cfg_attr(feature = "clap", arg(long))]
    pub t_max: usize,
    /// How the sweep runs.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub settings: SweepSettings,
    /// How the data are judged.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub data: DataOptions,
    /// The spread of K_1(T), L_1(T) and J̃^i(T) at the last horizon over resamples of the record.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub bootstrap: BootstrapOptions,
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
    /// J^i(x1) of the infinite-horizon known game, when the file gives the system and x1
    /// (`null` for a player whose cost is unbounded).
    pub known_cost: Option<Vec<Option<f64>>>,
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
    /// The initial window's residual off the behavior, and whether it was projected.
    pub initial: InitialAssessment,
    /// How the predictors were estimated: estimator, order, lag, noise report.
    pub estimate: EstimateDoc,
    /// The policies played on the true system, when the file gives it with x1: each player's
    /// cost and ε-Nash gap there (`closed_loop_cost` is predictor-based).
    pub true_system: Option<crate::evaluate::TrueSystemDoc>,
    /// With `--bootstrap B`: the spread of K_1(T), L_1(T) and J̃^i(T) at the last horizon over
    /// resamples of the record.
    #[serde(default)]
    pub bootstrap: Option<BootstrapDoc>,
}

/// Algorithm 2 for T = 1..`opts.t_max`. `progress` is called once per horizon solved by the
/// backward method (the command line draws a bar with it).
pub fn sweep(
    game: &Game,
    opts: &SweepOptions,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<SweepDoc, Error> {
    crate::DataOptions::no_exogenous(game, "sweep")?;
    opts.bootstrap.check()?;
    let mut doc = sweep_once(game, opts, progress)?;
    doc.bootstrap = bootstrap(game, opts, &doc.estimate, &last_horizon(&doc))?;
    Ok(doc)
}

impl Resampled for SweepOptions {
    fn bootstrap(&self) -> &BootstrapOptions {
        &self.bootstrap
    }
    fn data(&self) -> &DataOptions {
        &self.data
    }
    fn horizon(&self) -> usize {
        self.t_max
    }
    fn sample(&self, game: &Game, data: DataOptions) -> Result<Sample, Error> {
        let once = SweepOptions {
            data,
            bootstrap: BootstrapOptions::default(),
            ..self.clone()
        };
        sweep_once(game, &once, None).map(|d| last_horizon(&d))
    }
}

/// K_1(T), L_1(T) and J̃^i(T) at the last horizon of a sweep.
fn last_horizon(doc: &SweepDoc) -> Sample {
    let h = doc
        .horizons
        .last()
        .expect("a sweep has at least one horizon");
    Sample {
        k1: h.k1.clone(),
        l1: h.l1.clone(),
        cost: h.closed_loop_cost.clone(),
    }
}

/// [`sweep`] without the bootstrap.
fn sweep_once(
    game: &Game,
    opts: &SweepOptions,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<SweepDoc, Error> {
    let (a, data, t_max) = (&opts.settings, &opts.data, opts.t_max);
    positive("--tol", a.tol)?;
    positive("--max-condition", a.max_condition)?;
    if a.steps == 0 || a.steps > a.max_steps {
        return Err(Error::input(format!(
            "--steps {}: must be between 1 and --max-steps {}",
            a.steps, a.max_steps
        )));
    }
    // The known game's cost needs none of the data: it runs beside the data layer, and its
    // errors are still reported after the sweep's.
    let (prep, known_cost) = rayon::join(
        || data.prepare(game, t_max, &format!("--t-max {t_max}")),
        || known_cost(game),
    );
    let prep = prep?;
    let method = a.method.resolve(prep.estimate.consistent_predictors());
    if method == Method::Backward {
        data.admit_solver(
            &ddgame_backward::Dims::for_game(game, t_max),
            rayon::current_num_threads(),
        )?;
    }
    let (pred, z0) = (&prep.estimate.predictors, &prep.z0);
    let hopts = HorizonSweep {
        method,
        t_max,
        tol: a.tol,
        steps: a.steps,
        max_condition: a.max_condition,
    };
    let mut s = run_sweep(pred, game.costs(), z0.as_ref(), &hopts, progress)?;
    let true_system = crate::evaluate::true_system(game, &s.horizons)?;
    for h in s.horizons.iter_mut() {
        own_optional_values(game, &mut h.closed_loop_cost);
    }
    let known_cost = known_cost?;
    let doc = SweepDoc {
        horizons: s.horizons,
        selected_horizon: s.selected_horizon,
        settled_horizon: s.settled_horizon,
        known_cost,
        method: s.method,
        tol: s.tol,
        steps: s.steps,
        message: s.message,
        initial_residual: prep.initial.residual,
        initial: prep.initial.clone(),
        estimate: prep.estimate.doc(),
        true_system,
        bootstrap: None,
    };
    crate::finite::ensure("sweep", &doc)?;
    Ok(doc)
}

/// J^i(x1) of the infinite-horizon known game, when the game gives the system and x1.
pub fn known_cost(game: &Game) -> Result<Option<Vec<Option<f64>>>, Error> {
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
    Ok(r.cost.map(|mut c| {
        own_optional_values(game, &mut c);
        c
    }))
}
