//! `ddgame check`: what the data say (Assumption 1) and whether the initial data fit them.

use std::path::PathBuf;

use clap::Args;
use ddgame_engine::{check, CheckOptions};

use super::{load, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `check`.
pub struct CheckArgs {
    /// The problem file.
    pub file: PathBuf,
    #[command(flatten)]
    /// What the check computes.
    pub opts: CheckOptions,
    /// Write the singular values of H_L around the cut as SVG and PNG into this folder.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
    #[command(flatten)]
    /// How the figure is drawn.
    pub figure: super::plots::FigureArgs,
}

/// Runs `check`.
pub fn run(a: CheckArgs, quiet: bool) -> Result<(), CliError> {
    let game = load(&a.file)?;
    let (doc, report) = check(&game, &a.opts)?;
    if !quiet {
        for w in &doc.warnings {
            eprintln!("warning: {}", crate::output::terminal_safe(w));
        }
    }
    if let Some(dir) = &a.plot {
        super::plots::singular_values(dir, &report, &game, &a.opts.data, &a.figure)?;
    }
    a.out.emit("check", &doc)
}
