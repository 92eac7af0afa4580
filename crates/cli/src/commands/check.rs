//! `ddgame check`: what the data say (Assumption 1) and whether the initial data fit them.

use std::path::PathBuf;

use clap::Args;
use ddgame_game::Game;
use ddgame_hankel::{Predictors, RankReport};
use serde::Serialize;

use super::{load, DataArgs, OutputArgs};
use crate::error::CliError;

#[derive(Args, Debug)]
/// Arguments of `check`.
pub struct CheckArgs {
    /// The problem file.
    pub file: PathBuf,
    #[command(flatten)]
    /// How the data are judged.
    pub data: DataArgs,
    /// Deepest L probed for t_limit.
    #[arg(long, value_name = "L")]
    pub l_max: Option<usize>,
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

/// One probed depth, as printed.
#[derive(Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
pub struct ProbeDoc {
    /// L.
    pub depth: usize,
    /// (m + p)L.
    pub rows: usize,
    /// Columns of the mosaic H_L.
    pub columns: usize,
    /// Numerical rank of H_L.
    pub rank: usize,
    /// mL + n.
    pub expected_rank: Option<usize>,
    /// Singular values at or below this count as zero.
    pub threshold: f64,
    /// σ_1.
    pub sigma_max: f64,
    /// σ_r.
    pub sigma_last_kept: Option<f64>,
    /// σ_{r+1}.
    pub sigma_first_dropped: Option<f64>,
    /// σ_r / σ_{r+1}.
    pub gap_ratio: Option<f64>,
}

/// The `check` document (interface.md names first).
#[derive(Serialize, serde::Deserialize, Debug, Clone, PartialEq)]
pub struct CheckDoc {
    /// n, the state dimension the data show.
    pub order: usize,
    /// The smallest L with rank H_L − mL = n.
    pub lag: usize,
    /// The longest horizon the data support.
    pub t_limit: usize,
    /// Whether col(u_ini, y_ini) lies on the behavior of the data.
    pub initial_consistent: bool,
    /// Its relative distance from the behavior.
    pub initial_residual: f64,
    /// The largest distance accepted.
    pub initial_tolerance: f64,
    /// T_ini.
    pub t_ini: usize,
    /// T_ini ≥ lag (Assumption 1).
    pub t_ini_sufficient: bool,
    /// True when the search hit the memory or depth cap (t_limit is then a lower bound).
    pub t_limit_capped: bool,
    /// Why the next depth fails.
    pub limit_reason: String,
    /// The rank tolerance used.
    pub rank_tolerance: ddgame_hankel::Tolerance,
    /// Every depth probed.
    pub probes: Vec<ProbeDoc>,
    /// Things worth a look.
    pub warnings: Vec<String>,
}

/// Runs `check`.
pub fn run(a: CheckArgs, quiet: bool) -> Result<(), CliError> {
    let game = load(&a.file)?;
    let (doc, report) = compute(&game, &a.data, a.l_max)?;
    if !quiet {
        for w in &doc.warnings {
            eprintln!("warning: {w}");
        }
    }
    if let Some(dir) = &a.plot {
        super::plots::singular_values(dir, &report, &game, &a.data, &a.figure)?;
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
