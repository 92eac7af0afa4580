//! `ddgame sweep`: Algorithm 2 over T = 1..t-max.

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::Args;
use ddgame_engine::{SweepDoc, SweepMethod, SweepOptions};
use ddgame_game::Game;

use super::{load, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `sweep`.
pub struct SweepArgs {
    /// The problem file.
    pub file: PathBuf,
    #[command(flatten)]
    /// What the sweep computes.
    pub opts: SweepOptions,
    /// Write Figure 1 (gains against T) and Figure 2 (costs against T) as SVG and PNG here.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    /// Where the result goes.
    pub out: OutputArgs,
    #[command(flatten)]
    /// How the figures are drawn.
    pub figure: super::plots::FigureArgs,
}

/// The sweep of `opts` on `game`, with a progress bar on a terminal for the backward method;
/// shared with `report`.
pub fn with_progress<T>(
    method: SweepMethod,
    t_max: usize,
    quiet: bool,
    run: impl FnOnce(Option<&(dyn Fn() + Sync)>) -> Result<T, CliError>,
) -> Result<T, CliError> {
    let bar =
        (method == SweepMethod::Backward && !quiet && std::io::stderr().is_terminal()).then(|| {
            let pb = indicatif::ProgressBar::new(t_max as u64);
            pb.set_style(
                indicatif::ProgressStyle::with_template(
                    "solving horizons {bar:40} {pos}/{len} [{elapsed_precise}, eta {eta}]",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            pb
        });
    let tick = || {
        if let Some(pb) = &bar {
            pb.inc(1);
        }
    };
    let out = run(Some(&tick));
    if let Some(pb) = bar {
        pb.finish_and_clear();
    }
    out
}

/// Runs the sweep of `opts` on `game`.
pub fn compute(game: &Game, opts: &SweepOptions, quiet: bool) -> Result<SweepDoc, CliError> {
    with_progress(opts.settings.method, opts.t_max, quiet, |progress| {
        ddgame_engine::sweep(game, opts, progress)
    })
}

/// Runs `sweep`.
pub fn run(a: SweepArgs, quiet: bool) -> Result<(), CliError> {
    let game = load(&a.file)?;
    let doc = compute(&game, &a.opts, quiet)?;
    if let Some(dir) = &a.plot {
        super::plots::sweep_figures(dir, &game, &doc, &a.figure)?;
    }
    a.out
        .emit_tabular("sweep", &doc, || crate::table::sweep_table(&game, &doc))
}
