//! `ddgame check`: what the data say (Assumption 1) and whether the initial data fit them.

use std::path::PathBuf;

use clap::Args;
use ddgame_game::Game;
use ddgame_hankel::{Predictors, RankReport};
use serde::Serialize;

use super::{load, DataArgs, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// The problem file.
    pub file: PathBuf,
    #[command(flatten)]
    pub data: DataArgs,
    /// Deepest L probed for t_limit.
    #[arg(long, value_name = "L")]
    pub l_max: Option<usize>,
    /// Write the singular values of H_L around the cut as SVG and PNG into this folder.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub out: OutputArgs,
}

/// One probed depth, as printed.
#[derive(Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
pub struct ProbeDoc {
    pub depth: usize,
    pub rows: usize,
    pub columns: usize,
    pub rank: usize,
    pub expected_rank: Option<usize>,
    pub threshold: f64,
    pub sigma_max: f64,
    pub sigma_last_kept: Option<f64>,
    pub sigma_first_dropped: Option<f64>,
    pub gap_ratio: Option<f64>,
}

/// The `check` document (interface.md names first).
#[derive(Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
pub struct CheckDoc {
    pub order: usize,
    pub lag: usize,
    pub t_limit: usize,
    pub initial_consistent: bool,
    pub initial_residual: f64,
    pub initial_tolerance: f64,
    pub t_ini: usize,
    pub t_ini_sufficient: bool,
    pub t_limit_capped: bool,
    pub limit_reason: String,
    pub rank_tolerance: ddgame_hankel::Tolerance,
    pub probes: Vec<ProbeDoc>,
    pub warnings: Vec<String>,
}

pub fn run(a: CheckArgs, quiet: bool) -> Result<(), CliError> {
    let game = load(&a.file)?;
    let (doc, report) = compute(&game, &a.data, a.l_max)?;
    if !quiet {
        for w in &doc.warnings {
            eprintln!("warning: {w}");
        }
    }
    if let Some(dir) = &a.plot {
        super::plots::singular_values(dir, &report)?;
    }
    a.out.emit("check", &doc)
}

/// The rank report and the initial-data check of `game`; shared with `report`.
pub fn compute(
    game: &Game,
    data: &DataArgs,
    l_max: Option<usize>,
) -> Result<(CheckDoc, RankReport), CliError> {
    let mut opts = data.rank_options()?;
    opts.max_depth = l_max;
    let report = RankReport::analyze(&game.data, game.t_ini, &opts)?;
    let basis = Predictors::new(&game.data, game.t_ini, 1, &opts)?;
    let initial = basis.check_initial(game.initial.stacked().as_ref(), data.initial_tol);
    let mut warnings = report.warnings.clone();
    if !initial.consistent {
        warnings.push(format!(
            "the initial data lie off the behavior of the offline data: relative residual {:.3e} > {:.1e}",
            initial.residual, initial.tolerance
        ));
    }
    let doc = CheckDoc {
        order: report.order,
        lag: report.lag,
        t_limit: report.t_limit,
        initial_consistent: initial.consistent,
        initial_residual: initial.residual,
        initial_tolerance: initial.tolerance,
        t_ini: game.t_ini,
        t_ini_sufficient: game.t_ini >= report.lag,
        t_limit_capped: report.t_limit_capped,
        limit_reason: report.limit_reason.clone(),
        rank_tolerance: opts.tol,
        probes: report
            .probes
            .iter()
            .map(|p| ProbeDoc {
                depth: p.depth,
                rows: p.rows,
                columns: p.columns,
                rank: p.rank,
                expected_rank: p.expected,
                threshold: p.info.threshold,
                sigma_max: p.info.sigma_max,
                sigma_last_kept: p.info.sigma_last_kept,
                sigma_first_dropped: p.info.sigma_first_dropped,
                gap_ratio: p.info.gap_ratio,
            })
            .collect(),
        warnings,
    };
    Ok((doc, report))
}
