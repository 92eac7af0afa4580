//! `ddgame solve`: Algorithm 1 for one horizon.

use std::path::PathBuf;

use clap::Args;
use ddgame_backward::{Dims, Solver, SolverSettings, StageGains};
use ddgame_hankel::predictors_for_horizon;
use serde::{Deserialize, Serialize};

use super::{initial_window, load, DataArgs, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `solve`.
pub struct SolveArgs {
    /// The problem file.
    pub file: PathBuf,
    /// T, the number of stages.
    #[arg(long)]
    pub horizon: usize,
    /// H̃_t counts as singular above this condition number κ₁.
    #[arg(long, default_value_t = 1e12, allow_negative_numbers = true)]
    pub max_condition: f64,
    /// Also print P^i_1, S^i_1, w^i_1.
    #[arg(long)]
    pub with_value: bool,
    #[command(flatten)]
    /// How the data are judged.
    pub data: DataArgs,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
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
    /// P^i_1, S^i_1, w^i_1 with --with-value (null otherwise; kept so bincode stays positional).
    pub value: Option<Vec<ddgame_backward::PlayerValue>>,
}

/// Runs `solve`.
pub fn run(a: SolveArgs) -> Result<(), CliError> {
    let game = load(&a.file)?;
    super::positive("--max-condition", a.max_condition)?;
    let opts = a.data.rank_options()?;
    let dims = Dims {
        inputs: game.players.iter().map(|p| p.inputs).collect(),
        outputs: game.p(),
        t_ini: game.t_ini,
        t_max: a.horizon,
    };
    let (pred, _) = predictors_for_horizon(&game.data, game.t_ini, a.horizon, &opts)
        .map_err(|e| super::horizon_arg(&format!("--horizon {}", a.horizon), e))?;
    let (z0, residual) = initial_window(&game, &pred, &a.data)?;
    super::admit_solver(&dims, 1, &a.data)?;
    let settings = SolverSettings {
        max_condition: a.max_condition,
        ..Default::default()
    };
    let mut solver = Solver::new(dims, settings);
    solver.solve(&pred, game.costs(), a.horizon)?;
    let eq = solver.equilibrium(z0.as_ref());
    let doc = SolveDoc {
        horizon: eq.horizon,
        stages: eq.stages,
        cost: eq.cost,
        max_condition: eq.max_condition,
        initial_residual: residual,
        value: a.with_value.then_some(eq.value),
    };
    a.out.emit("solve", &doc)
}
