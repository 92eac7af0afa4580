//! `ddgame known`: the known-dynamics equilibrium from the file's system (the oracle).

use std::path::PathBuf;

use clap::Args;
use ddgame_engine::{known, KnownOptions};

use super::{load, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `known`.
pub struct KnownArgs {
    /// The problem file (needs `system`).
    pub file: PathBuf,
    #[command(flatten)]
    /// Which game.
    pub opts: KnownOptions,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
}

/// Runs `known`.
pub fn run(a: KnownArgs) -> Result<(), CliError> {
    let game = load(&a.file)?;
    let doc = known(&game, &a.opts)?;
    a.out.emit(doc.kind(), &doc)
}
