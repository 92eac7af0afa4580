//! `ddgame simulate`: offline data and matched initial data from the file's known system.

use std::path::PathBuf;

use clap::Args;
use ddgame_engine::{simulate, SimulateOptions};
use ddgame_game::problem::ProblemFile;

use super::OutputArgs;
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `simulate`.
pub struct SimulateArgs {
    /// A problem file with `system` (its data and initial data are replaced).
    pub file: PathBuf,
    #[command(flatten)]
    /// What is simulated.
    pub opts: SimulateOptions,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
}

/// Runs `simulate`.
pub fn run(a: SimulateArgs) -> Result<(), CliError> {
    let file = simulate(ProblemFile::read(&a.file)?, &a.opts)?;
    if a.out.format == Some(crate::output::Format::Bincode) {
        return Err(CliError::input(
            "--format bincode: a problem file is JSON only",
        ));
    }
    a.out.emit("problem", &file)
}
