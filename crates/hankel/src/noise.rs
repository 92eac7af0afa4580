//! The noise level of the outputs, and the order and ranks decided against it.
//!
//! Measurement noise puts every singular value of a data matrix above any relative threshold,
//! so on noisy records ranks are decided against the noise instead, in three steps:
//!
//! 1. **σ̂ per output** from the trailing singular directions of a shallow Hankel matrix
//!    H = col(U_L, Y_L) (L = [`NOISE_DEPTH`]): with Z the lower factor of H = ZQᵀ and
//!    Z = U diag(s) Vᵀ, the k trailing directions W = U_{:, r:} hold noise only, so
//!    diag(s²_{r+1…})/(c − r) ≈ Σ_j σ_j² W_jᵀW_j (W_j: the rows of W that belong to output j,
//!    c − r the degrees of freedom the signal leaves), solved for the σ_j² by least squares over
//!    all k × k entries. A first pass takes k = pL − ⌊pL/2⌋ (the order is not known yet), the
//!    second k = pL − n̂. The data count as exact when every σ̂_j < [`EXACT_RELATIVE`]·RMS(y_j);
//!    then every decision is the rounding-level one of exact data, unchanged.
//! 2. **Order**: the future outputs' part that the past explains once the future inputs are
//!    removed — L₃₂ of the LQ factor of col(U_f, U_p, Y_p, Y_f), past and future of length
//!    s = [`ORDER_DEPTH`] — is O_s X plus, for finite data, a random projection of what neither
//!    past nor future inputs explain (measurement and process noise alike). Whitened by that
//!    residual's covariance Σ̂ (estimated from L₃₃ over its c − s(2m + p) degrees of freedom),
//!    the noise part is a standard Gaussian sp × s(m + p) matrix, whose singular values stay
//!    below √(sp) + √(s(m + p)) (the Marchenko–Pastur edge of that shape) up to Tracy–Widom
//!    fluctuations; n̂ counts the singular values of Σ̂^{-1/2}L₃₂ above [`EDGE_MARGIN`] times that
//!    edge. Measured on the paper's system (10 data sets per cell, 500 to 10⁴ samples, σ = 10⁻²
//!    and 0.1): noise at most 1.04 of the edge, the weakest mode at least 3.3 times it; the
//!    outputs' input-projected block of col(U_L, Y_L) against its own edge separated them less
//!    (weakest mode 1.6) and counted process noise as modes.
//! 3. **Rank at any depth L**: rank H_L = rank U_L + #{s_k(Z₂₂⁽ᴸ⁾) > κσ̂_max(√(c − mL) + √(pL))},
//!    κ = [`EDGE_MARGIN`], the outputs' noise equalized to σ̂_max (row j scaled by σ̂_max/σ̂_j).
//!    Only the output block carries noise; judging it after the inputs are projected out keeps
//!    weak modes that a threshold on the raw singular values of H_L would drop.
//!
//! Cost: two QRs of c × (m + p)L matrices (L = 6 and 10), O(c·(m + p)²·L²), linear in the record.

use ddgame_game::Trajectory;
use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::data::{columns, hankel_transposed_within, RowLayout};
use crate::predict::qr_r;
use crate::HankelError;

/// Below this fraction of an output's RMS its noise level is rounding: the data are exact.
pub const EXACT_RELATIVE: f64 = 1e-10;
/// Depth of the Hankel matrix σ̂ is read from.
pub const NOISE_DEPTH: usize = 6;
/// Past (and future) length s of the projection the order is read from (longer when the order
/// nears sp/2).
pub const ORDER_DEPTH: usize = 10;
/// Noise singular values count up to this multiple of their edge.
pub const EDGE_MARGIN: f64 = 1.3;
/// A kept mode below this multiple of the edge is weak: warned about.
pub const WEAK_MODE: f64 = 2.0;

/// What the data say about their noise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseReport {
    /// σ̂_j, the estimated standard deviation of the noise on each output.
    pub sigma: Vec<f64>,
    /// RMS of each output over the record.
    pub rms: Vec<f64>,
    /// 20·log₁₀(RMS_j/σ̂_j) per output; `null` for exact data.
    pub snr_db: Vec<Option<f64>>,
    /// True when every σ̂_j is rounding (below `EXACT_RELATIVE`·RMS_j): exact data, decided as
    /// such.
    pub exact: bool,
    /// L of the Hankel matrix σ̂ was read from.
    pub depth: usize,
    /// The order decision against the noise edge; `null` for exact data.
    pub order: Option<OrderEvidence>,
}

/// The order as the noise edge decides it, with the numbers that decided it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrderEvidence {
    /// s, the past and future length.
    pub depth: usize,
    /// Columns (windows of length 2s) of the data matrix.
    pub columns: usize,
    /// Singular values of the whitened projection Σ̂^{-1/2}L₃₂, non-increasing.
    pub singular_values: Vec<f64>,
    /// The edge √(sp) + √(s(m + p)) of its noise part.
    pub edge: f64,
    /// Singular values above `margin`·`edge` count.
    pub margin: f64,
    /// n̂.
    pub order: usize,
    /// σ_n̂ / edge; `null` when n̂ = 0.
    pub last_kept_ratio: Option<f64>,
    /// σ_{n̂+1} / edge; `null` when every direction was kept.
    pub first_dropped_ratio: Option<f64>,
    /// The weakest kept mode is within `WEAK_MODE` of the edge: the order is in doubt.
    pub weak: bool,
}

/// The noise report of `data` (see the module docs). Errors only when the data are too short
/// for even the shallowest Hankel matrix.
///
/// Every Hankel matrix it factors is refused beyond `max_elements` entries.
pub fn noise_report(data: &[Trajectory], max_elements: usize) -> Result<NoiseReport, HankelError> {
    let (m, p) = dims(data)?;
    let rms = output_rms(data, p);
    let depth = fitting_depth(data, NOISE_DEPTH, m + p).ok_or_else(|| too_short(data, m + p))?;
    let first = sigma_fit(data, depth, (m, p), p * depth - p * depth / 2, max_elements)?;
    let exact = first
        .iter()
        .zip(&rms)
        .all(|(s, r)| *s < EXACT_RELATIVE * r.max(f64::MIN_POSITIVE));
    if exact {
        return Ok(NoiseReport {
            snr_db: vec![None; p],
            sigma: first,
            rms,
            exact,
            depth,
            order: None,
        });
    }
    let mut past = fitting_depth(data, 2 * ORDER_DEPTH, m + p)
        .map(|l| (l / 2).max(1))
        .unwrap_or(1);
    let mut order = order_from_past(data, past, (m, p), max_elements)?;
    // An order near sp/2 may be capped by the length: look longer while the data allow it.
    while 2 * order.order >= p * past {
        match fitting_depth(data, 4 * past, m + p).map(|l| l / 2) {
            Some(longer) if longer > past => {
                past = longer;
                order = order_from_past(data, past, (m, p), max_elements)?;
            }
            _ => break,
        }
    }
    // The second pass: the noise directions are the pL − n̂ beyond the signal.
    let mut sigma_depth = depth.max((2 * order.order).div_ceil(p) + 1);
    sigma_depth = fitting_depth(data, sigma_depth, m + p).unwrap_or(depth);
    let sigma = if p * sigma_depth > order.order {
        sigma_fit(
            data,
            sigma_depth,
            (m, p),
            p * sigma_depth - order.order,
            max_elements,
        )?
    } else {
        first
    };
    let snr_db = sigma
        .iter()
        .zip(&rms)
        .map(|(s, r)| (*s > 0.0).then(|| 20.0 * (r / s).log10()))
        .collect();
    Ok(NoiseReport {
        sigma,
        rms,
        snr_db,
        exact,
        depth: sigma_depth,
        order: Some(order),
    })
}

impl NoiseReport {
    /// σ̂_max, the largest noise level of the outputs.
    pub fn sigma_max(&self) -> f64 {
        self.sigma.iter().copied().fold(0.0, f64::max)
    }

    /// σ̂_j floored at the rounding level, safe to divide by.
    pub fn sigma_floored(&self) -> Vec<f64> {
        self.sigma
            .iter()
            .zip(&self.rms)
            .map(|(s, r)| s.max(EXACT_RELATIVE * r).max(f64::MIN_POSITIVE))
            .collect()
    }
}

/// The rank of H_L decided against the noise (step 3 of the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoisyRank {
    /// L.
    pub depth: usize,
    /// Columns of H_L used.
    pub columns: usize,
    /// rank U_L (the inputs are exact: rounding-level tolerance).
    pub input_rank: usize,
    /// Singular values of the noise-equalized outputs with the inputs projected out.
    pub singular_values: Vec<f64>,
    /// κσ̂_max(√(c − mL) + √(pL)).
    pub threshold: f64,
    /// rank U_L + #{singular values above the threshold}.
    pub rank: usize,
}

/// rank H_L at `depth` against the noise of `noise` (not exact).
pub fn noisy_rank(
    data: &[Trajectory],
    depth: usize,
    noise: &NoiseReport,
    max_elements: usize,
) -> Result<NoisyRank, HankelError> {
    let (m, p) = dims(data)?;
    let sigma = noise.sigma_floored();
    let smax = sigma.iter().copied().fold(0.0, f64::max);
    let scale: Vec<f64> = sigma.iter().map(|s| smax / s).collect();
    let block = projected_outputs(data, depth, (m, p), &scale, max_elements)?;
    let cp = block.columns.saturating_sub(m * depth) as f64;
    let threshold = EDGE_MARGIN * smax * (cp.sqrt() + ((p * depth) as f64).sqrt());
    let kept = block
        .singular_values
        .iter()
        .filter(|&&s| s > threshold.max(block.rounding))
        .count();
    Ok(NoisyRank {
        depth,
        columns: block.columns,
        input_rank: block.input_rank,
        rank: block.input_rank + kept,
        threshold,
        singular_values: block.singular_values,
    })
}

fn dims(data: &[Trajectory]) -> Result<(usize, usize), HankelError> {
    let w = data
        .first()
        .ok_or_else(|| HankelError::Argument("no offline data".into()))?;
    Ok((w.u.ncols(), w.y.ncols()))
}

fn too_short(data: &[Trajectory], width: usize) -> HankelError {
    HankelError::NotEnoughData {
        depth: 1,
        columns: columns(data, 1),
        needed: 2 * width,
    }
}

fn output_rms(data: &[Trajectory], p: usize) -> Vec<f64> {
    (0..p)
        .map(|j| {
            let (mut s, mut k) = (0.0, 0usize);
            for w in data {
                s += w.y.col_as_slice(j).iter().map(|x| x * x).sum::<f64>();
                k += w.len();
            }
            (s / k.max(1) as f64).sqrt()
        })
        .collect()
}

/// The deepest L ≤ `want` whose Hankel matrix has at least twice as many columns as rows
/// ((m + p)L = `width`·L), so that the noise directions are well sampled.
fn fitting_depth(data: &[Trajectory], want: usize, width: usize) -> Option<usize> {
    (1..=want.max(1))
        .rev()
        .find(|&l| columns(data, l) >= 2 * width * l)
}

/// The lower factor Z of H_L = col(U_L, Y_L) = Z Qᵀ with output row j scaled by `scale[j]`,
/// and the number of columns. Allocates Hᵀ (columns × (m + p)L).
fn lower_factor(
    data: &[Trajectory],
    depth: usize,
    (m, p): (usize, usize),
    scale: &[f64],
    max_elements: usize,
) -> Result<(Mat<f64>, usize), HankelError> {
    let mut ht = hankel_transposed_within(
        data,
        depth,
        RowLayout::PastFuture { t_ini: depth },
        max_elements,
    )?;
    for l in 0..depth {
        for (j, &s) in scale.iter().enumerate() {
            if s != 1.0 {
                ht.col_mut(m * depth + l * p + j)
                    .iter_mut()
                    .for_each(|x| *x *= s);
            }
        }
    }
    let c = ht.nrows();
    let r = qr_r(ht.as_mut(), faer::Par::Seq).transpose().to_owned();
    // Rows beyond the columns are zero rows of Z when c < (m + p)L.
    let rows = (m + p) * depth;
    let z = Mat::from_fn(rows, rows, |i, j| {
        if i < r.nrows() && j < r.ncols() {
            r[(i, j)]
        } else {
            0.0
        }
    });
    Ok((z, c))
}

/// σ̂_j from the `k` trailing singular directions of col(U_L, Y_L) (step 1 of the module docs).
fn sigma_fit(
    data: &[Trajectory],
    depth: usize,
    (m, p): (usize, usize),
    k: usize,
    max_elements: usize,
) -> Result<Vec<f64>, HankelError> {
    let (z, c) = lower_factor(data, depth, (m, p), &vec![1.0; p], max_elements)?;
    let rows = z.nrows();
    let k = k.min(rows);
    let r = rows - k;
    let svd = z
        .thin_svd()
        .map_err(|_| ddgame_pinv::PinvError::NoConvergence)?;
    let u = svd.U();
    let s = svd.S();
    let dof = c.saturating_sub(r).max(1) as f64;
    let w = u.get(.., r..);
    // The k × k Gram of each output's rows of W, and the target diag(s²)/(c − r).
    let grams: Vec<Mat<f64>> = (0..p)
        .map(|j| {
            let rows_j: Vec<usize> = (0..depth).map(|l| m * depth + l * p + j).collect();
            let wj = Mat::from_fn(rows_j.len(), k, |a, b| w[(rows_j[a], b)]);
            wj.transpose() * &wj
        })
        .collect();
    let target = Mat::from_fn(k, k, |a, b| {
        if a == b {
            s[r + a] * s[r + a] / dof
        } else {
            0.0
        }
    });
    Ok(least_squares_levels(&grams, target.as_ref())
        .into_iter()
        .map(|v| v.max(0.0).sqrt())
        .collect())
}

/// argmin over x of ‖target − Σ_j x_j grams[j]‖_F by the normal equations (p × p).
fn least_squares_levels(grams: &[Mat<f64>], target: MatRef<'_, f64>) -> Vec<f64> {
    let p = grams.len();
    let inner = |a: MatRef<'_, f64>, b: MatRef<'_, f64>| -> f64 {
        (0..a.ncols())
            .map(|j| a.col(j).transpose() * b.col(j))
            .sum::<f64>()
    };
    let normal = Mat::from_fn(p, p, |i, j| inner(grams[i].as_ref(), grams[j].as_ref()));
    let rhs = faer::Col::from_fn(p, |i| inner(grams[i].as_ref(), target));
    let lu = normal.full_piv_lu();
    let x = faer::linalg::solvers::Solve::solve(&lu, &rhs);
    (0..p)
        .map(|i| if x[i].is_finite() { x[i] } else { 0.0 })
        .collect()
}

/// The output block of the lower factor of col(U_L, scale·Y_L): its singular values, the
/// columns, the rank of the input rows and the rounding floor of the block.
struct ProjectedOutputs {
    singular_values: Vec<f64>,
    columns: usize,
    input_rank: usize,
    rounding: f64,
}

fn projected_outputs(
    data: &[Trajectory],
    depth: usize,
    (m, p): (usize, usize),
    scale: &[f64],
    max_elements: usize,
) -> Result<ProjectedOutputs, HankelError> {
    if columns(data, depth) == 0 {
        return Err(too_short(data, m + p));
    }
    let (z, c) = lower_factor(data, depth, (m, p), scale, max_elements)?;
    let mu = m * depth;
    let inputs = z.get(..mu, ..mu);
    let input_sv = ddgame_pinv::singular_values(inputs)?;
    let input_rank =
        ddgame_pinv::rank_of_singular_values(&input_sv, mu, c, ddgame_pinv::Tolerance::Default)
            .rank;
    let block = z.get(mu.., mu..);
    let singular_values = ddgame_pinv::singular_values(block)?;
    // ‖Z‖_F bounds σ_1 from above: a rounding floor no lower than the exact one.
    let rounding = (p * depth).max(c) as f64 * f64::EPSILON * z.norm_l2();
    Ok(ProjectedOutputs {
        singular_values,
        columns: c,
        input_rank,
        rounding,
    })
}

/// The count of the whitened, input-projected outputs of col(U_L, Y_L) above their
/// Marchenko–Pastur edge √c′(1 + √(pL/c′)) (c′ = c − mL), the outputs whitened by `sigma`:
/// how many state directions the depth L shows, which gives the lag.
fn order_edge(
    data: &[Trajectory],
    depth: usize,
    (m, p): (usize, usize),
    sigma: &[f64],
    max_elements: usize,
) -> Result<OrderEvidence, HankelError> {
    let scale: Vec<f64> = sigma.iter().map(|s| 1.0 / s).collect();
    let block = projected_outputs(data, depth, (m, p), &scale, max_elements)?;
    let cp = block.columns.saturating_sub(m * depth).max(1);
    let gamma = (p * depth) as f64 / cp as f64;
    let edge = (cp as f64).sqrt() * (1.0 + gamma.sqrt());
    Ok(OrderEvidence::above_edge(
        depth,
        cp,
        edge,
        block.rounding,
        block.singular_values,
    ))
}

impl OrderEvidence {
    /// The order counted as the singular values above `EDGE_MARGIN`·`edge` (and above `floor`),
    /// with the ratios that say how clear the cut is.
    fn above_edge(
        depth: usize,
        columns: usize,
        edge: f64,
        floor: f64,
        singular_values: Vec<f64>,
    ) -> Self {
        let order = singular_values
            .iter()
            .take_while(|&&s| s > EDGE_MARGIN * edge && s > floor)
            .count();
        let ratio = |k: usize| singular_values.get(k).map(|s| s / edge);
        let last_kept_ratio = order.checked_sub(1).and_then(ratio);
        OrderEvidence {
            depth,
            columns,
            edge,
            margin: EDGE_MARGIN,
            order,
            last_kept_ratio,
            first_dropped_ratio: ratio(order),
            weak: last_kept_ratio.is_some_and(|r| r < WEAK_MODE),
            singular_values,
        }
    }
}

/// PO-MOESP's factor: the lower factor Z = Rᵀ of the data matrix with past and future length
/// `past`, rows in [`RowLayout::FutureInputsFirst`] order, and its number of columns. Cost: one
/// QR of a columns × 2s(m + p) matrix (threaded when large), refused beyond `max_elements`.
pub(crate) fn past_future_factor(
    data: &[Trajectory],
    past: usize,
    max_elements: usize,
) -> Result<(Mat<f64>, usize), HankelError> {
    let mut ht = hankel_transposed_within(
        data,
        2 * past,
        RowLayout::FutureInputsFirst { past },
        max_elements,
    )?;
    let (c, rows) = ht.shape();
    let par = if c * rows * rows > 50_000_000 {
        faer::get_global_parallelism()
    } else {
        faer::Par::Seq
    };
    Ok((qr_r(ht.as_mut(), par).transpose().to_owned(), c))
}

/// The order from the whitened past projection at past length `past` (step 2 of the module
/// docs). Cost: one QR of a columns × 2s(m + p) matrix and small decompositions.
fn order_from_past(
    data: &[Trajectory],
    past: usize,
    (m, p): (usize, usize),
    max_elements: usize,
) -> Result<OrderEvidence, HankelError> {
    let (z, c) = past_future_factor(data, past, max_elements)?;
    let z = z.as_ref();
    let (sm, sp, k) = (past * m, past * p, past * (m + p));
    let yf = sm + k;
    let l32 = z.get(yf..yf + sp, sm..sm + k).to_owned();
    let l33 = z.get(yf..yf + sp, yf..yf + sp);
    let dof = c.saturating_sub(yf).max(1) as f64;
    let mut cov = (l33 * l33.transpose()) * faer::Scale(1.0 / dof);
    // A rounding floor keeps the whitening finite where some output combination is noise-free.
    let trace = (0..sp).map(|i| cov[(i, i)]).sum::<f64>() / sp as f64;
    for i in 0..sp {
        cov[(i, i)] += EXACT_RELATIVE * trace + f64::MIN_POSITIVE;
    }
    let chol = cov
        .llt(faer::Side::Lower)
        .map_err(|_| ddgame_pinv::PinvError::NoConvergence)?;
    let mut white = l32;
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        chol.L(),
        white.as_mut(),
        faer::Par::Seq,
    );
    let singular_values = ddgame_pinv::singular_values(white.as_ref())?;
    let edge = (sp as f64).sqrt() + (k as f64).sqrt();
    Ok(OrderEvidence::above_edge(
        past,
        c,
        edge,
        0.0,
        singular_values,
    ))
}

/// The order n̂ the noise report decided and the lag: the shallowest depth, at most
/// max(s, T_ini), at which the noise edge finds n̂ ([`noisy_lag`]).
pub(crate) fn order_and_lag_of(
    data: &[Trajectory],
    noise: &NoiseReport,
    t_ini: usize,
    max_elements: usize,
) -> Result<(usize, usize), HankelError> {
    let ev = noise
        .order
        .as_ref()
        .ok_or_else(|| HankelError::Argument("exact data have no noise edge".into()))?;
    let n = ev.order;
    let lag = noisy_lag(data, noise, n, ev.depth.max(t_ini), max_elements)?.ok_or_else(|| {
        HankelError::OrderUndetermined {
            depth: ev.depth,
            detail: format!(
                "the noise edge finds order {n} at L = {} but no shallower depth reaches it",
                ev.depth
            ),
        }
    })?;
    Ok((n, lag))
}

/// The order the noise edge finds at each depth L = 1, 2, … up to `max_depth`, stopping at the
/// first that reaches `order`: the lag of noisy data.
pub fn noisy_lag(
    data: &[Trajectory],
    noise: &NoiseReport,
    order: usize,
    max_depth: usize,
    max_elements: usize,
) -> Result<Option<usize>, HankelError> {
    let (m, p) = dims(data)?;
    let sigma = noise.sigma_floored();
    for depth in 1..=max_depth {
        if columns(data, depth) < 2 * (m + p) * depth {
            return Ok(None);
        }
        if order_edge(data, depth, (m, p), &sigma, max_elements)?.order >= order {
            return Ok(Some(depth));
        }
    }
    Ok(None)
}
