//! `ddgame play`: receding-horizon play with one horizon per player (Theorem 4).

use std::path::PathBuf;

use clap::Args;
use ddgame_hankel::predictors_for_horizon;
use ddgame_horizon::{play, Play};

use super::{initial_window, load, DataArgs, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `play`.
pub struct PlayArgs {
    /// The problem file.
    pub file: PathBuf,
    /// T_1,…,T_N: each player's horizon.
    #[arg(long, value_delimiter = ',', required = true)]
    pub horizons: Vec<usize>,
    /// M, the number of steps played.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Largest M accepted (the trajectory is printed in full).
    #[arg(long, default_value_t = 1_000_000)]
    pub max_steps: usize,
    /// H̄ counts as singular above this condition number κ₁.
    #[arg(long, default_value_t = 1e12, allow_negative_numbers = true)]
    pub max_condition: f64,
    #[command(flatten)]
    /// How the data are judged.
    pub data: DataArgs,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
}

/// Runs `play`.
pub fn run(a: PlayArgs) -> Result<(), CliError> {
    let game = load(&a.file)?;
    if a.horizons.len() != game.n_players() {
        return Err(CliError::input(format!(
            "--horizons: {} given, one per player ({}) needed",
            a.horizons.len(),
            game.n_players()
        )));
    }
    if a.steps == 0 || a.steps > a.max_steps {
        return Err(CliError::input(format!(
            "--steps {}: must be between 1 and --max-steps {}",
            a.steps, a.max_steps
        )));
    }
    super::positive("--max-condition", a.max_condition)?;
    let t_max = a.horizons.iter().copied().max().unwrap_or(0);
    if a.horizons.contains(&0) {
        return Err(CliError::input(
            "--horizons: every horizon must be at least 1",
        ));
    }
    let opts = a.data.rank_options()?;
    let (pred, _) = predictors_for_horizon(&game.data, game.t_ini, t_max, &opts).map_err(|e| {
        super::horizon_arg(
            &format!(
                "--horizons {}",
                a.horizons
                    .iter()
                    .map(|t| t.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            ),
            e,
        )
    })?;
    let (z0, _) = initial_window(&game, &pred, &a.data)?;
    let result: Play = play(
        &pred,
        game.costs(),
        z0.as_ref(),
        &a.horizons,
        a.steps,
        a.max_condition,
    )
    .map_err(super::sweep::horizon_error)?;
    a.out.emit("play", &result)
}
