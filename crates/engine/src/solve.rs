//! `solve`: Algorithm 1 for one horizon.

use ddgame_backward::{PlayerValue, Solver, SolverSettings, StageGains};
use ddgame_game::Game;
use ddgame_hankel::{EstimateDoc, InitialAssessment};
use serde::{Deserialize, Serialize};

use crate::bootstrap::{bootstrap, BootstrapDoc, BootstrapOptions, Resampled, Sample};
use crate::options::{own_values, positive};
use crate::{DataOptions, Error};

/// Default condition-number limit of the stage matrices H̃_t (and H̄): at most 12 of the 16
/// digits are lost in the gains.
pub const DEFAULT_MAX_CONDITION: f64 = 1e12;

/// Options of `solve`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct SolveOptions {
    /// T, the number of stages.
    #[cfg_attr(feature = "clap", arg(long))]
    pub horizon: usize,
    /// H̃_t counts as singular above this condition number κ₁.
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value = "1e12", allow_negative_numbers = true)
    )]
    pub max_condition: f64,
    /// Also print P^i_1, S^i_1, w^i_1.
    #[cfg_attr(feature = "clap", arg(long))]
    pub with_value: bool,
    /// How the data are judged.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub data: DataOptions,
    /// The spread of K_1, L_1 and J^{i*} over resamples of the record.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub bootstrap: BootstrapOptions,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            horizon: 0,
            max_condition: DEFAULT_MAX_CONDITION,
            with_value: false,
            data: DataOptions::default(),
            bootstrap: BootstrapOptions::default(),
        }
    }
}

/// The `solve` document.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct SolveDoc {
    /// T.
    pub horizon: usize,
    /// K_t, L_t for t = 1..T.
    pub stages: Vec<StageGains>,
    /// J^{i*} per player at the initial data.
    pub cost: Vec<f64>,
    /// The largest κ₁(H̃_t) met.
    pub max_condition: f64,
    /// Its relative distance from the behavior.
    pub initial_residual: f64,
    /// P^i_1, S^i_1, w^i_1 with `with_value` (null otherwise; kept so bincode stays positional).
    pub value: Option<Vec<PlayerValue>>,
    /// The initial window's residual off the behavior, and whether it was projected.
    pub initial: InitialAssessment,
    /// How the predictors were estimated: estimator, order, lag, noise report.
    pub estimate: EstimateDoc,
    /// With `--bootstrap B`: the spread of K_1, L_1 and J^{i*} over resamples of the record.
    #[serde(default)]
    pub bootstrap: Option<BootstrapDoc>,
}

/// Algorithm 1 for `opts.horizon` stages at the game's initial window.
pub fn solve(game: &Game, opts: &SolveOptions) -> Result<SolveDoc, Error> {
    opts.bootstrap.check()?;
    let mut doc = solve_once(game, opts)?;
    doc.bootstrap = bootstrap(game, opts, &doc.estimate, &first_stage(&doc))?;
    Ok(doc)
}

impl Resampled for SolveOptions {
    fn bootstrap(&self) -> &BootstrapOptions {
        &self.bootstrap
    }
    fn data(&self) -> &DataOptions {
        &self.data
    }
    fn horizon(&self) -> usize {
        self.horizon
    }
    fn sample(&self, game: &Game, data: DataOptions) -> Result<Sample, Error> {
        let once = SolveOptions {
            with_value: false,
            data,
            bootstrap: BootstrapOptions::default(),
            ..self.clone()
        };
        solve_once(game, &once).map(|d| first_stage(&d))
    }
}

/// K_1, L_1 and J^{i*} of a solve.
fn first_stage(doc: &SolveDoc) -> Sample {
    Sample {
        k1: doc.stages[0].k.clone(),
        l1: doc.stages[0].l.clone(),
        cost: doc.cost.iter().map(|&c| Some(c)).collect(),
    }
}

/// [`solve`] without the bootstrap.
fn solve_once(game: &Game, opts: &SolveOptions) -> Result<SolveDoc, Error> {
    positive("--max-condition", opts.max_condition)?;
    let horizon = opts.horizon;
    let exo = &game.exogenous;
    if exo.affine {
        return Err(Error::input(
            "exogenous.affine: the constant input is not persistently exciting (it adds 1 to the rank of H_L, not L), and the data layer does not count it so yet; keep the constant as a state instead",
        ));
    }
    let future = if exo.is_empty() {
        None
    } else {
        Some(exo.horizon(horizon).ok_or_else(|| {
            Error::input(format!(
                "exogenous.future: gives {} steps, --horizon {horizon} needs {horizon}",
                exo.steps().unwrap_or(0)
            ))
        })?)
    };
    let prep = opts
        .data
        .prepare(game, horizon, &format!("--horizon {horizon}"))?;
    let (pred, z0) = (&prep.estimate.predictors, &prep.z0);
    let dims = ddgame_backward::Dims::for_game(game, horizon);
    opts.data.admit_solver(&dims, 1)?;
    let settings = SolverSettings {
        max_condition: opts.max_condition,
        ..Default::default()
    };
    let mut solver = Solver::new(dims, settings);
    match &future {
        None => solver.solve(pred, game.costs(), horizon)?,
        Some(w) => solver.solve_exogenous(pred, game.costs(), horizon, w.as_ref())?,
    };
    let mut eq = solver.equilibrium(z0.as_ref());
    // The players' rows only: the exogenous rows are (0, w_t).
    let m = game.m();
    for st in &mut eq.stages {
        st.k.truncate(m);
        st.l.truncate(m);
    }
    own_values(game, &mut eq.cost);
    for (v, pl) in eq.value.iter_mut().zip(&game.players) {
        let sign = pl.objective.sign();
        v.p.iter_mut().flatten().for_each(|x| *x *= sign);
        v.s.iter_mut().for_each(|x| *x *= sign);
        v.w *= sign;
    }
    let doc = SolveDoc {
        horizon: eq.horizon,
        stages: eq.stages,
        cost: eq.cost,
        max_condition: eq.max_condition,
        initial_residual: prep.initial.residual,
        value: opts.with_value.then_some(eq.value),
        initial: prep.initial.clone(),
        estimate: prep.estimate.doc(),
        bootstrap: None,
    };
    crate::finite::ensure(&format!("solve --horizon {horizon}"), &doc)?;
    Ok(doc)
}
