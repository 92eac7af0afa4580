//! Figures from results, through the plotting module.

use std::path::Path;

use ddgame_hankel::RankReport;

use crate::error::CliError;
use crate::plot;

/// The singular values of a probed H_L around its rank cut.
pub fn singular_values(
    dir: &Path,
    report: &RankReport,
) -> Result<Vec<std::path::PathBuf>, CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::input(format!("--plot {}: {e}", dir.display())))?;
    // The deepest probe with a genuine cut (rank below both dimensions) shows the gap; a
    // full-rank probe has none to show.
    let probe = report
        .probes
        .iter()
        .filter(|p| p.rank < p.rows.min(p.columns))
        .max_by_key(|p| p.depth)
        .or_else(|| report.probes.last())
        .ok_or_else(|| CliError::input("no rank probe to plot"))?;
    let fig = plot::SingularValuesPlot {
        depth: probe.depth,
        sigma: probe.singular_values.clone(),
        rank: probe.rank,
        threshold: probe.info.threshold,
        expected_rank: probe.expected,
    };
    plot::singular_values_figure(&dir.join("singular_values"), &fig)
        .map_err(|e| CliError::input(e.to_string()))
}

/// Figure 1 (gains against T, one panel per player) and Figure 2 (costs against T).
pub fn sweep_figures(
    dir: &Path,
    game: &ddgame_game::Game,
    doc: &ddgame_engine::SweepDoc,
) -> Result<Vec<std::path::PathBuf>, CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::input(format!("--plot {}: {e}", dir.display())))?;
    let horizons: Vec<usize> = doc.horizons.iter().map(|h| h.horizon).collect();
    let offsets = game.input_offsets();
    let d0 = doc
        .horizons
        .first()
        .map(|h| h.k1.first().map(Vec::len).unwrap_or(0))
        .unwrap_or(0);
    let panels: Vec<plot::GainPanel> = game
        .players
        .iter()
        .enumerate()
        .map(|(i, pl)| {
            let rows = offsets[i]..offsets[i] + pl.inputs;
            let mut k_components = Vec::new();
            let mut k_labels = Vec::new();
            let mut l_components = Vec::new();
            let mut l_labels = Vec::new();
            for r in rows.clone() {
                for c in 0..d0 {
                    k_components.push(doc.horizons.iter().map(|h| h.k1[r][c]).collect());
                    k_labels.push(if pl.inputs == 1 {
                        format!("K[{}]", c + 1)
                    } else {
                        format!("K[{},{}]", r - offsets[i] + 1, c + 1)
                    });
                }
                l_components.push(doc.horizons.iter().map(|h| h.l1[r]).collect());
                l_labels.push(if pl.inputs == 1 {
                    "L".to_string()
                } else {
                    format!("L[{}]", r - offsets[i] + 1)
                });
            }
            plot::GainPanel {
                player: pl.name.clone(),
                horizons: horizons.clone(),
                k_components,
                k_labels,
                l_components,
                l_labels,
                selected_horizon: doc.selected_horizon,
            }
        })
        .collect();
    let mut written = plot::gains_figure(&dir.join("gains"), &panels)
        .map_err(|e| CliError::input(e.to_string()))?;
    let series: Vec<plot::CostSeries> = game
        .players
        .iter()
        .enumerate()
        .map(|(i, pl)| plot::CostSeries {
            player: pl.name.clone(),
            horizons: horizons.clone(),
            cost: doc.horizons.iter().map(|h| h.closed_loop_cost[i]).collect(),
            divergent: doc.horizons.iter().map(|h| h.divergent).collect(),
            known_cost: doc.known_cost.as_ref().and_then(|k| k[i]),
        })
        .collect();
    written.extend(
        plot::costs_figure(&dir.join("costs"), &series)
            .map_err(|e| CliError::input(e.to_string()))?,
    );
    Ok(written)
}
