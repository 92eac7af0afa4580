//! `ddgame play`: receding-horizon play with one horizon per player (Theorem 4).

use std::path::PathBuf;

use clap::Args;
use ddgame_engine::{play, PlayOptions};

use super::{load, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `play`.
pub struct PlayArgs {
    /// The problem file.
    pub file: PathBuf,
    #[command(flatten)]
    /// What is played.
    pub opts: PlayOptions,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
}

/// Runs `play`.
pub fn run(a: PlayArgs) -> Result<(), CliError> {
    let game = load(&a.file)?;
    a.out.emit("play", &play(&game, &a.opts)?)
}
