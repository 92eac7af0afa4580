//! `play`: receding-horizon play with one horizon per player (Theorem 4).

use ddgame_game::Game;
use ddgame_horizon::{play as run_play, Play};
use serde::{Deserialize, Serialize};

use crate::options::{own_optional_values, positive};
use crate::solve::DEFAULT_MAX_CONDITION;
use crate::{DataOptions, Error};

/// Options of `play`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct PlayOptions {
    /// T_1,…,T_N: each player's horizon.
    #[cfg_attr(feature = "clap", arg(long, value_delimiter = ',', required = true))]
    pub horizons: Vec<usize>,
    /// M, the number of steps played.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 1000))]
    pub steps: usize,
    /// Largest M accepted (the trajectory is printed in full).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 1_000_000))]
    pub max_steps: usize,
    /// H̄ counts as singular above this condition number κ₁.
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value = "1e12", allow_negative_numbers = true)
    )]
    pub max_condition: f64,
    /// How the data are judged.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub data: DataOptions,
}

impl Default for PlayOptions {
    fn default() -> Self {
        PlayOptions {
            horizons: Vec::new(),
            steps: 1000,
            max_steps: 1_000_000,
            max_condition: DEFAULT_MAX_CONDITION,
            data: DataOptions::default(),
        }
    }
}

/// f64 elements' worth of memory per value of the recorded trajectory: the matrix it is
/// recorded in, its rows in the result, and their JSON text (about 20 bytes a number).
const RECORDED_ELEMENTS_PER_VALUE: u128 = 5;

/// Refuses a trajectory larger than the memory budget (`--max-elements`) before anything is
/// allocated for it: play records every step, and the result prints them all.
fn admit_trajectory(game: &Game, opts: &PlayOptions) -> Result<(), Error> {
    let per_step = (game.m() + game.p()) as u128 * RECORDED_ELEMENTS_PER_VALUE;
    let asked = opts.steps as u128 * per_step;
    if asked > opts.data.max_elements as u128 {
        return Err(Error::input(format!(
            "--steps {}: the trajectory played would take {asked} f64 elements of memory \
             ({per_step} per step), more than the budget --max-elements {} allows",
            opts.steps, opts.data.max_elements
        )));
    }
    Ok(())
}

/// `opts.steps` steps of receding-horizon play from the game's initial window.
pub fn play(game: &Game, opts: &PlayOptions) -> Result<Play, Error> {
    crate::DataOptions::no_exogenous(game, "play")?;
    if opts.horizons.len() != game.n_players() {
        return Err(Error::input(format!(
            "--horizons: {} given, one per player ({}) needed",
            opts.horizons.len(),
            game.n_players()
        )));
    }
    if opts.steps == 0 || opts.steps > opts.max_steps {
        return Err(Error::input(format!(
            "--steps {}: must be between 1 and --max-steps {}",
            opts.steps, opts.max_steps
        )));
    }
    positive("--max-condition", opts.max_condition)?;
    admit_trajectory(game, opts)?;
    let t_max = opts.horizons.iter().copied().max().unwrap_or(0);
    if opts.horizons.contains(&0) {
        return Err(Error::input("--horizons: every horizon must be at least 1"));
    }
    let listed: Vec<String> = opts.horizons.iter().map(|t| t.to_string()).collect();
    let prep = opts
        .data
        .prepare(game, t_max, &format!("--horizons {}", listed.join(",")))?;
    let (pred, z0) = (&prep.estimate.predictors, &prep.z0);
    let mut result = run_play(
        pred,
        game.costs(),
        z0.as_ref(),
        &opts.horizons,
        opts.steps,
        opts.max_condition,
    )?;
    own_optional_values(game, &mut result.closed_loop_cost);
    crate::finite::ensure("play", &result)?;
    Ok(result)
}
