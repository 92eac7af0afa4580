//! `ddgame solve`: Algorithm 1 for one horizon.

use std::path::PathBuf;

use clap::Args;
use ddgame_engine::{solve, SolveOptions};

use super::{load, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `solve`.
pub struct SolveArgs {
    /// The problem file.
    pub file: PathBuf,
    #[command(flatten)]
    /// What the solve computes.
    pub opts: SolveOptions,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
}

/// Runs `solve`.
pub fn run(a: SolveArgs) -> Result<(), CliError> {
    let game = load(&a.file)?;
    let doc = solve(&game, &a.opts)?;
    a.out
        .emit_tabular("solve", &doc, || crate::table::solve_table(&game, &doc))
}
