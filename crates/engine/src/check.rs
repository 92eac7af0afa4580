//! `check`: what the data say (Assumption 1) and whether the initial data fit them.

use ddgame_game::Game;
use ddgame_hankel::{noise_report, EstimateDoc, InitialAssessment, NoiseReport, RankReport};
use serde::{Deserialize, Serialize};

use crate::{DataOptions, Error};

/// Options of `check`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct CheckOptions {
    /// How the data are judged.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub data: DataOptions,
    /// Deepest L probed for t_limit.
    #[cfg_attr(feature = "clap", arg(long, value_name = "L"))]
    pub l_max: Option<usize>,
    /// Search t_limit as deep as the columns allow, whatever a probe costs (by default a probe
    /// may cost 2e9 flops, and t_limit is a lower bound beyond that).
    #[cfg_attr(feature = "clap", arg(long))]
    pub full_t_limit: bool,
}

/// One probed depth, as printed.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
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
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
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
    /// The noise of the outputs (σ̂ per output, SNR) and, for noisy data, the order's evidence
    /// against the noise edge.
    pub noise: NoiseReport,
    /// The initial window's residual off the behavior in units of the noise, and what the
    /// data-driven commands do with it.
    pub initial: InitialAssessment,
    /// How `solve` and `sweep` would estimate the predictors with these options.
    pub estimate: EstimateDoc,
}

/// The `check` document and the rank report behind it (its singular values feed the figures).
pub fn check(game: &Game, opts: &CheckOptions) -> Result<(CheckDoc, RankReport), Error> {
    crate::DataOptions::no_exogenous(game, "check")?;
    let data = &opts.data;
    let mut rank_opts = data.rank_options()?;
    rank_opts.max_depth = opts.l_max;
    if opts.full_t_limit {
        rank_opts.probe_flops = None;
    }
    if game.data.is_empty() {
        return Err(Error::input(
            "data: at least one offline trajectory is needed",
        ));
    }
    let noise = noise_report(&game.data, rank_opts.max_elements)?;
    let report = if rank_opts.decided_by_tolerance(&noise) {
        RankReport::analyze(&game.data, game.t_ini, &rank_opts)?
    } else {
        RankReport::analyze_noisy(&game.data, game.t_ini, &rank_opts, &noise)?
    };
    let mut warnings = report.warnings.clone();
    // The window is judged against the behavior the solvers would use; where they cannot run
    // (T_ini below the lag, say: reported above), against the data's own past block.
    let (initial, estimate) = match data.prepare(game, 1, "check") {
        Ok(prep) => {
            warnings.extend(prep.estimate.warnings.iter().cloned());
            (prep.initial, prep.estimate.doc())
        }
        Err(e) => {
            warnings.push(format!(
                "solve and sweep would refuse these data: {}",
                e.message
            ));
            let past = (!noise.exact).then(|| game.t_ini * game.m() + report.order);
            let pred = ddgame_hankel::Predictors::with_past_rank(
                &game.data, game.t_ini, 1, &rank_opts, past,
            )?;
            let z = game.initial.stacked();
            let initial = pred.assess_initial(z.as_ref(), &noise, data.initial_tol);
            let estimate = EstimateDoc {
                estimator: ddgame_hankel::Estimator::Cut,
                order: report.order,
                lag: report.lag,
                noise: noise.clone(),
                model: None,
                warnings: Vec::new(),
            };
            (initial, estimate)
        }
    };
    match initial.verdict {
        ddgame_hankel::InitialVerdict::Inconsistent => warnings.push(format!(
            "the initial data lie off the behavior of the offline data: relative residual {:.3e} > {:.1e}{}",
            initial.residual,
            initial.tolerance,
            initial
                .noise_units
                .map(|u| format!(" ({u:.1} noise standard deviations)"))
                .unwrap_or_default()
        )),
        ddgame_hankel::InitialVerdict::Rounding | ddgame_hankel::InitialVerdict::Noise => {
            warnings.push(format!(
                "the initial window is off the behavior by a relative {:.3e}{}, which {} explains: it is projected onto the behavior along the outputs",
                initial.residual,
                initial
                    .noise_units
                    .map(|u| format!(" ({u:.1} noise standard deviations)"))
                    .unwrap_or_default(),
                if initial.verdict == ddgame_hankel::InitialVerdict::Noise { "the noise of the record" } else { "rounding" }
            ))
        }
        ddgame_hankel::InitialVerdict::Consistent => {}
    }
    let doc = CheckDoc {
        order: report.order,
        lag: report.lag,
        t_limit: report.t_limit,
        initial_consistent: initial.accepted(),
        initial_residual: initial.residual,
        initial_tolerance: initial.tolerance,
        t_ini: game.t_ini,
        t_ini_sufficient: game.t_ini >= report.lag,
        t_limit_capped: report.t_limit_capped,
        limit_reason: report.limit_reason.clone(),
        rank_tolerance: rank_opts.tol,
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
        noise,
        estimate,
        initial,
    };
    crate::finite::ensure("check", &doc)?;
    Ok((doc, report))
}
