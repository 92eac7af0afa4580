//! `ddgame known`: the known-dynamics equilibrium from the file's system (the oracle).

use std::path::PathBuf;

use clap::Args;
use ddgame_oracle::{finite_horizon, infinite_horizon, Dynamics, InfiniteOptions};

use super::{load, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `known`.
pub struct KnownArgs {
    /// The problem file (needs `system`).
    pub file: PathBuf,
    /// T, the number of stages.
    #[arg(
        long,
        conflicts_with = "infinite",
        required_unless_present = "infinite"
    )]
    pub horizon: Option<usize>,
    /// The infinite-horizon equilibrium associated with the limiting matrices.
    #[arg(long)]
    pub infinite: bool,
    /// Convergence tolerance of the infinite-horizon iteration.
    #[arg(long, default_value_t = 1e-12, allow_negative_numbers = true)]
    pub tol: f64,
    /// Iteration limit of the infinite-horizon iteration.
    #[arg(long, default_value_t = 100_000)]
    pub max_iter: usize,
    /// Largest horizon accepted.
    #[arg(long, default_value_t = 1_000_000)]
    pub max_horizon: usize,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
}

/// Runs `known`.
pub fn run(a: KnownArgs) -> Result<(), CliError> {
    let game = load(&a.file)?;
    let sys = game
        .system
        .as_ref()
        .ok_or_else(|| CliError::input("system: `known` needs the known system (A, B, C, D)"))?;
    let x1 = sys.x1.as_ref().map(|x| x.as_ref());
    if a.infinite {
        super::positive("--tol", a.tol)?;
        let opts = InfiniteOptions {
            tol: a.tol,
            max_iter: a.max_iter,
            ..Default::default()
        };
        let r = infinite_horizon(Dynamics::from(sys), game.costs(), x1, opts)?;
        a.out.emit("known-infinite", &r)
    } else {
        let horizon = a.horizon.unwrap_or(0);
        if horizon == 0 || horizon > a.max_horizon {
            return Err(CliError::input(format!(
                "--horizon {horizon}: must be between 1 and --max-horizon {}",
                a.max_horizon
            )));
        }
        let r = finite_horizon(Dynamics::from(sys), game.costs(), horizon, x1, 1e12)?;
        a.out.emit("known", &r)
    }
}
