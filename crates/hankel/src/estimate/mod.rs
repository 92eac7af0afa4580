//! Estimators of the predictors G_t, chosen by the evidence of the noise report.
//!
//! | estimator | G_t | when |
//! | --- | --- | --- |
//! | `cut` | Y_ft M_t^† with the past block cut to its T_ini·m + n̂ leading directions (today's) | exact data |
//! | `ls` | full-rank least squares, no cut | few samples and high noise; needs no order |
//! | `bcls` | bias-compensated least squares ([`gram`]) | white output noise |
//! | `iv` | instrumental variables, earlier inputs as instruments ([`gram`]) | needs no σ̂ |
//! | `ident` | the predictors of a PO-MOESP model ([`ident`], [`model`]) | noisy data (the default) |
//!
//! `auto` (the default) takes `cut` for exact data, exactly as before, and `ident` for noisy
//! data: measured on the paper's system it has the lowest gain error and ε-Nash gap in every
//! noisy cell (0.45–0.7× of `cut`'s gain error at σ ≤ 10⁻², 3–9× lower at σ = 0.1, where
//! `cut` and `ls` are biased by the noise on the past outputs). Its predictors come from one
//! model, so they are consistent across stages. Every data-based estimator's G_t is made to
//! vanish on B̂_{T_ini}^⊥ × {0} (the past columns projected on the behavior), so that the gains
//! are the canonical representatives of interface.md whatever the estimator.

pub mod gram;
pub mod ident;
pub mod model;

use ddgame_game::Trajectory;
use faer::Mat;
use serde::{Deserialize, Serialize};

use crate::data::{columns, hankel_transposed_within, RowLayout};
use crate::noise::{noise_report, noisy_rank, NoiseReport};
use crate::predict::{forced_rank, qr_r, PredictorInfo, Predictors};
use crate::rank::{OrderLag, RankOptions};
use crate::{predictors_for_horizon, HankelError, Tolerance};
use model::{Model, ModelDoc};

/// Relative tolerance of `ls` on the past block: only rounding is cut.
const LS_RELATIVE: f64 = 1e-10;

/// How the predictors are estimated (`--estimator`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Estimator {
    /// `cut` for exact data, `ident` for noisy data.
    #[default]
    Auto,
    /// The past block cut at T_ini·m + n̂ (the paper's pseudo-inverse).
    Cut,
    /// Full-rank least squares, no cut.
    Ls,
    /// Bias-compensated least squares.
    Bcls,
    /// Instrumental variables.
    Iv,
    /// Subspace identification (PO-MOESP), then the model's predictors.
    Ident,
}

/// How the data are turned into predictors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EstimateOptions {
    /// Rank tolerance and memory budget. An explicit tolerance (not `Tolerance::Default`)
    /// decides every rank by it, as before the noise report existed.
    pub rank: RankOptions,
    /// The estimator.
    pub estimator: Estimator,
    /// The order n̂ and lag taken as known instead of read off the noise edge (noisy data
    /// only): a bootstrap's resamples repeat segments, which colours their noise, so they keep
    /// the full record's structure.
    pub order_lag: Option<(usize, usize)>,
}

/// The predictors and the evidence behind them.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// G_1 … G_{T_max}.
    pub predictors: Predictors,
    /// Order and lag (with the probes that decided them, for exact data).
    pub order: OrderLag,
    /// The noise report.
    pub noise: NoiseReport,
    /// The estimator used (never `Auto`).
    pub estimator: Estimator,
    /// The identified model, for `ident`.
    pub model: Option<Model>,
    /// Things worth a look (a weak mode near the noise edge, …).
    pub warnings: Vec<String>,
}

/// What the estimate was, as plain data for reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EstimateDoc {
    /// The estimator used.
    pub estimator: Estimator,
    /// n̂.
    pub order: usize,
    /// The lag.
    pub lag: usize,
    /// The noise report: σ̂ per output, SNR, and the order's evidence.
    pub noise: NoiseReport,
    /// The identified model, for `ident`.
    pub model: Option<ModelDoc>,
    /// Things worth a look.
    pub warnings: Vec<String>,
}

impl Estimate {
    /// True when every G_t comes from one model or from exact data, so that the one-pass
    /// window recursion on G_1 equals Algorithm 1 on every G_t; with data-based estimators on
    /// noisy data the window recursion iterates G_1's error and Algorithm 1 is the more accurate.
    pub fn consistent_predictors(&self) -> bool {
        self.model.is_some() || self.noise.exact
    }

    /// The report's part about the estimate.
    pub fn doc(&self) -> EstimateDoc {
        EstimateDoc {
            estimator: self.estimator,
            order: self.order.order,
            lag: self.order.lag,
            noise: self.noise.clone(),
            model: self.model.as_ref().map(Model::doc),
            warnings: self.warnings.clone(),
        }
    }
}

/// The predictors for horizons up to `t_max` (see the module docs).
///
/// Exact data, or an explicit rank tolerance, take the path of [`predictors_for_horizon`]
/// (with `cut`, bit for bit as before). Noisy data take the order and lag from the noise edge,
/// check T_ini ≥ lag and, for the data-based estimators, rank H_L = mL + n̂ at L = T_ini + t_max
/// against the noise; `ident` needs no depth beyond its own 2s-block Hankel matrix.
pub fn estimate(
    data: &[Trajectory],
    t_ini: usize,
    t_max: usize,
    opts: &EstimateOptions,
) -> Result<Estimate, HankelError> {
    if data.is_empty() {
        return Err(HankelError::Argument("no offline data".into()));
    }
    if t_max == 0 {
        return Err(HankelError::Argument(
            "the horizon must be at least 1".into(),
        ));
    }
    let noise = noise_report(data, opts.rank.max_elements)?;
    if opts.rank.decided_by_tolerance(&noise) {
        return exact_estimate(data, t_ini, t_max, opts, noise);
    }
    noisy_estimate(data, t_ini, t_max, opts, noise)
}

fn exact_estimate(
    data: &[Trajectory],
    t_ini: usize,
    t_max: usize,
    opts: &EstimateOptions,
    noise: NoiseReport,
) -> Result<Estimate, HankelError> {
    let (pred, order) = predictors_for_horizon(data, t_ini, t_max, &opts.rank)?;
    let estimator = match opts.estimator {
        Estimator::Auto => Estimator::Cut,
        e => e,
    };
    let n = order.order;
    let (predictors, model) = match estimator {
        Estimator::Cut | Estimator::Auto => (pred, None),
        other => data_or_model(
            data,
            t_ini,
            t_max,
            n,
            other,
            &noise,
            Some(&pred),
            &opts.rank,
        )?,
    };
    Ok(Estimate {
        predictors,
        order,
        noise,
        estimator,
        model,
        warnings: Vec::new(),
    })
}

fn noisy_estimate(
    data: &[Trajectory],
    t_ini: usize,
    t_max: usize,
    opts: &EstimateOptions,
    noise: NoiseReport,
) -> Result<Estimate, HankelError> {
    let (m, p) = (data[0].u.ncols(), data[0].y.ncols());
    let mut warnings = Vec::new();
    let (n, lag) = match opts.order_lag {
        Some(given) => given,
        None => order_and_lag(data, t_ini, &noise, &mut warnings, opts.rank.max_elements)?,
    };
    if t_ini < lag {
        return Err(HankelError::TIniBelowLag { t_ini, lag });
    }
    let estimator = match opts.estimator {
        Estimator::Auto => Estimator::Ident,
        e => e,
    };
    if estimator != Estimator::Ident {
        // Assumption 1 at the depth the data-based predictors are read from, against the noise.
        let depth = t_ini + t_max;
        let needed = m * depth + n;
        let cols = columns(data, depth);
        if cols < needed {
            return Err(HankelError::NotEnoughData {
                depth,
                columns: cols,
                needed,
            });
        }
        opts.rank.admit(
            &format!("data matrix at L = {depth}"),
            (m + p) * depth,
            cols,
        )?;
        let nr = noisy_rank(data, depth, &noise, opts.rank.max_elements)?;
        if nr.rank < needed {
            return Err(HankelError::NotExciting {
                depth,
                rank: nr.rank,
                expected: needed,
            });
        }
    }
    let (predictors, model) =
        data_or_model(data, t_ini, t_max, n, estimator, &noise, None, &opts.rank)?;
    Ok(Estimate {
        predictors,
        order: OrderLag {
            order: n,
            lag,
            probes: Vec::new(),
        },
        noise,
        estimator,
        model,
        warnings,
    })
}

/// The order n̂ from the noise edge (with a warning when its weakest mode sits near the edge)
/// and the lag: the shallowest depth at which the edge finds n̂.
fn order_and_lag(
    data: &[Trajectory],
    t_ini: usize,
    noise: &NoiseReport,
    warnings: &mut Vec<String>,
    max_elements: usize,
) -> Result<(usize, usize), HankelError> {
    let (n, lag) = crate::noise::order_and_lag_of(data, noise, t_ini, max_elements)?;
    if let Some(evidence) = noise.order.as_ref().filter(|e| e.weak) {
        warnings.push(format!(
            "weak mode: the order n̂ = {n} rests on a singular value only {:.2}× the noise edge (margin {}); with fewer samples or more noise it would be read as {}",
            evidence.last_kept_ratio.unwrap_or(0.0),
            evidence.margin,
            n.saturating_sub(1)
        ));
    }
    Ok((n, lag))
}

/// The predictors of a non-default estimator of order `n`. `cut`: the predictors already made
/// for exact data (or made here with the past block cut at T_ini·m + n for noisy data).
#[allow(clippy::too_many_arguments)]
fn data_or_model(
    data: &[Trajectory],
    t_ini: usize,
    t_max: usize,
    n: usize,
    estimator: Estimator,
    noise: &NoiseReport,
    exact_cut: Option<&Predictors>,
    rank: &RankOptions,
) -> Result<(Predictors, Option<Model>), HankelError> {
    let (m, p) = (data[0].u.ncols(), data[0].y.ncols());
    let r0 = t_ini * m + n;
    let depth = t_ini + t_max;
    let summary = |rank_total: usize, past: crate::RankInfo| {
        PredictorInfo::summary(depth, columns(data, depth), past, rank_total)
    };
    match estimator {
        Estimator::Ident => {
            let model = ident::identify(data, n, rank.max_elements)?;
            let (_, past) = past_basis(data, t_ini, r0, rank.max_elements)?;
            let info = summary(m * depth + n, past);
            Ok((model.predictors(t_ini, t_max, info)?, Some(model)))
        }
        Estimator::Cut | Estimator::Auto => match exact_cut {
            Some(pred) => Ok((pred.clone(), None)),
            None => Ok((
                Predictors::with_past_rank(data, t_ini, t_max, rank, Some(r0))?,
                None,
            )),
        },
        Estimator::Ls => {
            // No cut beyond rounding: the past block's full rank for noisy data, its exact
            // rank for exact data.
            let ls = RankOptions {
                tol: Tolerance::Relative(LS_RELATIVE),
                ..*rank
            };
            let mut pred = Predictors::new(data, t_ini, t_max, &ls)?;
            let (basis, _) = past_basis(data, t_ini, r0, rank.max_elements)?;
            pred.restrict_to_behavior(basis);
            Ok((pred, None))
        }
        Estimator::Bcls | Estimator::Iv => {
            let g = if estimator == Estimator::Bcls {
                gram::bcls(data, t_ini, t_max, n, &noise.sigma, rank.max_elements)?
            } else {
                gram::iv(data, t_ini, t_max, n, rank.max_elements)?
            };
            let (basis, past) = past_basis(data, t_ini, r0, rank.max_elements)?;
            let mut pred =
                Predictors::from_parts(t_ini, m, p, basis.clone(), g, summary(m * depth + n, past));
            pred.restrict_to_behavior(basis);
            Ok((pred, None))
        }
    }
}

/// The leading `rank` left singular directions of the past block col(U_p, Y_p) of all windows
/// of length T_ini (an orthonormal basis of B̂_{T_ini}) and the rank decision behind it.
fn past_basis(
    data: &[Trajectory],
    t_ini: usize,
    rank: usize,
    max_elements: usize,
) -> Result<(Mat<f64>, crate::RankInfo), HankelError> {
    let mut xt =
        hankel_transposed_within(data, t_ini, RowLayout::PastFuture { t_ini }, max_elements)?;
    let (c, d0) = xt.shape();
    let r = qr_r(xt.as_mut(), faer::Par::Seq).transpose().to_owned();
    let svd = r
        .thin_svd()
        .map_err(|_| ddgame_pinv::PinvError::NoConvergence)?;
    let s: Vec<f64> = (0..svd.S().dim()).map(|k| svd.S()[k]).collect();
    let rank = rank.min(d0);
    Ok((
        svd.U().get(.., ..rank).to_owned(),
        forced_rank(&s, d0, c, rank),
    ))
}
