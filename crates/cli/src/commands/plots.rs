//! Figures from results: the figure flags shared by `check --plot`, `sweep --plot` and
//! `report`, and the adapter from their documents to `ddgame-figures`' plain-data inputs.

use std::path::{Path, PathBuf};

use clap::Args;
use ddgame_figures as fig;
use ddgame_figures::{FigureError, FigureOptions, Scale};
use ddgame_hankel::{DepthRank, RankReport};

use crate::error::CliError;
use ddgame_engine::DataOptions;

/// How figures are drawn: shared by `check --plot`, `sweep --plot` and `report`.
#[derive(Args, Debug, Clone)]
#[command(next_help_heading = "Figures")]
pub struct FigureArgs {
    /// Figure width in px (the SVG's size; the PNG has width × dpi / 96 pixels) [default: 640]
    #[arg(long, value_name = "PX")]
    pub figure_width: Option<u32>,
    /// Figure height in px [default: each figure's own]
    #[arg(long, value_name = "PX")]
    pub figure_height: Option<u32>,
    /// Resolution of the PNG in dots per inch (scales the raster, not the layout).
    #[arg(long, value_name = "DPI", default_value_t = FigureOptions::default().dpi)]
    pub dpi: f64,
    /// Size of the figures' body text in px (tick labels 0.9 of it, notes 0.85).
    #[arg(long, value_name = "PX", default_value_t = FigureOptions::default().font_size)]
    pub font_size: f64,
    /// y scale of the costs figure: log when the framed costs span more than a factor of 20
    /// (auto), or always linear or log.
    #[arg(long, value_enum, default_value = "auto")]
    pub cost_scale: CostScale,
    /// Frame every finite value instead of the values from the first marked horizon on (and
    /// earlier ones within reach).
    #[arg(long)]
    pub no_clip: bool,
    /// Depth L of the singular-value figure [default: lag + 1, the depth that decides the order]
    #[arg(long, value_name = "L")]
    pub sv_depth: Option<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
/// `--cost-scale`.
pub enum CostScale {
    /// Log when the costs span more than a factor of 20.
    Auto,
    /// Linear.
    Linear,
    /// Logarithmic.
    Log,
}

impl FigureArgs {
    /// The drawing options these flags ask for.
    pub fn options(&self) -> FigureOptions {
        FigureOptions {
            width: self.figure_width,
            height: self.figure_height,
            dpi: self.dpi,
            font_size: self.font_size,
            cost_scale: match self.cost_scale {
                CostScale::Auto => Scale::Auto,
                CostScale::Linear => Scale::Linear,
                CostScale::Log => Scale::Log,
            },
            no_clip: self.no_clip,
        }
    }
}

/// A figure error as the command line reports it, naming the flag for a bad option.
fn figure_error(e: FigureError) -> CliError {
    match e {
        FigureError::InvalidOptions { field, message } => {
            let flag = match field {
                "width" => "--figure-width",
                "height" => "--figure-height",
                "dpi" => "--dpi",
                "font_size" => "--font-size",
                other => other,
            };
            CliError::input(format!("{flag} {message}"))
        }
        FigureError::Draw { .. } | FigureError::Font => CliError::numerical(e.to_string()),
        e => CliError::input(e.to_string()),
    }
}

fn create_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::input(format!("--plot {}: {e}", dir.display())))
}

/// The singular values of H_L at the depth that decides the order (lag + 1), or at
/// `--sv-depth`, computed here when the rank test did not probe it.
pub fn singular_values(
    dir: &Path,
    report: &RankReport,
    game: &ddgame_game::Game,
    data: &DataOptions,
    args: &FigureArgs,
) -> Result<Vec<PathBuf>, CliError> {
    create_dir(dir)?;
    let mut probes: Vec<fig::Probe> = report
        .probes
        .iter()
        .map(|p| fig::Probe {
            depth: p.depth,
            singular_values: p.singular_values.clone(),
            rank: p.rank,
            threshold: p.info.threshold,
            expected_rank: p.expected,
        })
        .collect();
    if let Some(depth) = args.sv_depth {
        if !probes.iter().any(|p| p.depth == depth) {
            probes.push(probe(game, report, data, depth)?);
        }
    }
    let input = fig::SingularValuesData {
        probes,
        lag: report.lag,
        depth: args.sv_depth,
    };
    fig::singular_values(&input, &args.options())
        .and_then(|f| f.write(&dir.join("singular_values")))
        .map_err(figure_error)
}

/// The singular values and the rank of H_L at `depth`, as the rank test finds them.
fn probe(
    game: &ddgame_game::Game,
    report: &RankReport,
    data: &DataOptions,
    depth: usize,
) -> Result<fig::Probe, CliError> {
    let pr = DepthRank::probe(&game.data, depth, &data.rank_options()?)
        .map_err(|e| CliError::from(e).prefixed(&format!("--sv-depth {depth}")))?;
    Ok(fig::Probe {
        depth,
        rank: pr.rank,
        threshold: pr.info.threshold,
        expected_rank: Some(game.m() * depth + report.order),
        singular_values: pr.singular_values,
    })
}

/// Figure 1 (gains against T, one row per player) and Figure 2 (costs against T).
pub fn sweep_figures(
    dir: &Path,
    game: &ddgame_game::Game,
    doc: &ddgame_engine::SweepDoc,
    args: &FigureArgs,
) -> Result<Vec<PathBuf>, CliError> {
    create_dir(dir)?;
    let opts = args.options();
    let horizons: Vec<usize> = doc.horizons.iter().map(|h| h.horizon).collect();
    let offsets = game.input_offsets();
    let window = fig::WindowLayout {
        t_ini: game.t_ini,
        inputs: game.players.iter().map(|p| p.inputs).collect(),
        outputs: game.p(),
    };
    let players = game
        .players
        .iter()
        .enumerate()
        .map(|(i, pl)| {
            let rows = offsets[i]..offsets[i] + pl.inputs;
            fig::PlayerGains {
                name: pl.name.clone(),
                k: doc
                    .horizons
                    .iter()
                    .map(|h| h.k1[rows.clone()].to_vec())
                    .collect(),
                l: doc
                    .horizons
                    .iter()
                    .map(|h| h.l1[rows.clone()].to_vec())
                    .collect(),
            }
        })
        .collect();
    let gains = fig::GainsData {
        horizons: horizons.clone(),
        window,
        players,
        selected_horizon: doc.selected_horizon,
        settled_horizon: doc.settled_horizon,
    };
    let mut written = fig::gains(&gains, &opts)
        .and_then(|f| f.write(&dir.join("gains")))
        .map_err(figure_error)?;
    let costs = fig::CostsData {
        horizons,
        players: game
            .players
            .iter()
            .enumerate()
            .map(|(i, pl)| fig::PlayerCosts {
                name: pl.name.clone(),
                cost: doc.horizons.iter().map(|h| h.closed_loop_cost[i]).collect(),
                known_cost: doc.known_cost.as_ref().and_then(|k| k[i]),
            })
            .collect(),
        divergent: doc.horizons.iter().map(|h| h.divergent).collect(),
        selected_horizon: doc.selected_horizon,
        settled_horizon: doc.settled_horizon,
    };
    written.extend(
        fig::costs(&costs, &opts)
            .and_then(|f| f.write(&dir.join("costs")))
            .map_err(figure_error)?,
    );
    Ok(written)
}

/// The ε-Nash gap against T: each player's regret relative to its cost, regret^i/|J^i|, of the
/// receding-horizon policy of each horizon played on the true system (`true_system` of the
/// sweep); nothing when the sweep has no true-system certificate (no `system` with `x1`).
pub fn nash_gap(
    dir: &Path,
    game: &ddgame_game::Game,
    doc: &ddgame_engine::SweepDoc,
    args: &FigureArgs,
) -> Result<Vec<PathBuf>, CliError> {
    let Some(truth) = &doc.true_system else {
        return Ok(Vec::new());
    };
    create_dir(dir)?;
    let data = fig::NashGapData {
        horizons: truth.horizons.iter().map(|h| h.horizon).collect(),
        players: game
            .players
            .iter()
            .enumerate()
            .map(|(i, pl)| fig::PlayerGap {
                name: pl.name.clone(),
                gap: truth
                    .horizons
                    .iter()
                    .map(|h| h.relative_regret[i])
                    .collect(),
            })
            .collect(),
        tolerance: None,
        selected_horizon: doc.selected_horizon,
        settled_horizon: doc.settled_horizon,
    };
    fig::nash_gap(&data, &args.options())
        .and_then(|f| f.write(&dir.join("nash_gap")))
        .map_err(figure_error)
}
