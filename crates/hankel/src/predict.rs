//! Data-driven predictors G_t = Y_ft M_t^†, t = 1..T_max, from one factorization (notes §1).
//!
//! With X = col(U_p, Y_p, U_f, Y_f) the depth-L data matrix (L = T_ini + T_max), one thin QR of
//! Xᵀ gives X = Z Qᵀ with Z lower trapezoidal and Q orthonormal, so M_t^† = Q Z_{M_t}^† and
//! G_t = Z_{Y_ft} Z_{M_t}^†: everything after the QR works on the small triangle Z.
//!
//! The rows of col(U_p, Y_p) are rank deficient (rank T_ini·m + n < T_ini(m + p)); their block
//! of Z is compressed once by an SVD to an orthonormal basis U of its range, the behavior
//! B_{T_ini}, with the rank cut stated in [`PredictorInfo`]. The rows that follow are
//! re-triangularized against that basis (an LQ that folds the few columns the rotation filled into
//! the triangle the QR left, O(q·fut²) rather than a second factorization), which leaves
//!
//! M_t = [[U Σ, 0], [C_t, L_t]],  L_t lower triangular (tm × tm),
//!
//! so that, with Y_ft = [Y_a, Y_b] in the same coordinates, X_t = Y_b L_t^{-1} and
//! G_t = [(Y_a − X_t C_t) Σ^{-1} Uᵀ,  X_t]: a triangular solve per t, no further SVD.
//! The first block vanishes on B_{T_ini}^⊥, which makes every K_t of Algorithm 1 the canonical
//! representative of interface.md.

use ddgame_game::Trajectory;
use ddgame_pinv::{rank_of_singular_values, RankInfo, Tolerance};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::qr::no_pivoting::factor as qr;
use faer::reborrow::*;
use faer::{Col, ColRef, Mat, MatMut, MatRef, Par};
use serde::{Deserialize, Serialize};

use crate::data::{column, column_mut, columns, hankel_transposed, DataMatrix, RowLayout};
use crate::rank::RankOptions;
use crate::HankelError;

/// The rank decisions behind the predictors, for reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PredictorInfo {
    /// L = T_ini + T_max, the depth of the factored data matrix.
    pub depth: usize,
    /// Its number of columns.
    pub columns: usize,
    /// Rank decision of col(U_p, Y_p): its rank is T_ini·m + n for rich data.
    pub past_rank: RankInfo,
    /// Smallest pivot of the future-input rows (their distance from all rows before them).
    pub min_input_pivot: f64,
    /// Threshold the pivots and the output residual are judged by (the tolerance applied to
    /// ‖H_L‖_F, an upper bound of σ_1).
    pub threshold: f64,
    /// ‖part of Y_f outside the span of col(U_p, Y_p, U_f)‖_F / ‖H_L‖_F: zero for exact data.
    /// An upper bound of it when `output_residual_is_bound`.
    pub output_residual: f64,
    /// Whether `output_residual` is the bound by which the factorization stopped at each
    /// stage group's reflectors (the outputs' distance from the span of the reflectors applied
    /// to them, at least their distance from the rows of M, and at most half of
    /// `output_threshold`: rounding, for exact data), rather than the distance itself.
    pub output_residual_is_bound: bool,
    /// Threshold the output pivots are judged by: `threshold` times the condition number
    /// σ_1/σ_r of the past block, the error an unpivoted QR leaves in them.
    pub output_threshold: f64,
    /// rank H_L as these pivots count it.
    pub rank: usize,
}

impl PredictorInfo {
    /// The facts an estimator other than `cut` reports: the depth and columns of its data
    /// matrix, the rank decision of its behavior and the rank it counts; what it does not
    /// measure (pivots, residuals, thresholds) is NaN.
    pub(crate) fn summary(depth: usize, columns: usize, past_rank: RankInfo, rank: usize) -> Self {
        PredictorInfo {
            depth,
            columns,
            past_rank,
            min_input_pivot: f64::NAN,
            threshold: f64::NAN,
            output_residual: f64::NAN,
            output_residual_is_bound: false,
            output_threshold: f64::NAN,
            rank,
        }
    }
}

/// A rank decision that keeps the `rank` largest of the singular values `s` (non-increasing)
/// of a rows × cols matrix, reported as [`rank_of_singular_values`] reports a threshold's:
/// the threshold is taken midway (geometrically) between the last kept and the first dropped.
pub(crate) fn forced_rank(s: &[f64], rows: usize, cols: usize, rank: usize) -> RankInfo {
    let kept = rank.checked_sub(1).map(|i| s[i]);
    let dropped = s.get(rank).copied();
    let threshold = match (kept, dropped) {
        (Some(a), Some(b)) => (a * b.max(0.0)).sqrt(),
        (Some(a), None) => 0.5 * a,
        (None, _) => s.first().copied().unwrap_or(0.0),
    };
    let mut info = rank_of_singular_values(s, rows, cols, Tolerance::Absolute(threshold));
    info.rank = rank;
    info.sigma_last_kept = kept;
    info.sigma_first_dropped = dropped;
    info.gap_ratio = kept.zip(dropped).map(|(a, b)| a / b);
    info
}

/// Is the initial window on the behavior B_{T_ini} of the data?
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InitialCheck {
    /// ‖z − Π z‖ / ‖z‖ for z = col(u_ini, y_ini), Π the orthogonal projector onto B_{T_ini}.
    pub residual: f64,
    /// The largest residual accepted.
    pub tolerance: f64,
    /// residual ≤ tolerance.
    pub consistent: bool,
}

/// G_1 … G_{T_max} and the basis of B_{T_ini}; shared read-only by every horizon.
#[derive(Clone, Debug)]
pub struct Predictors {
    t_ini: usize,
    m: usize,
    p: usize,
    basis: Mat<f64>,
    /// G_tᵀ for t = 1..T_max.
    g: Vec<Mat<f64>>,
    info: PredictorInfo,
}

impl Predictors {
    /// Factors the depth-(T_ini + T_max) data matrix once and forms every G_t.
    ///
    /// Cost: one thin QR of the columns × (m+p)L matrix Xᵀ (2·columns·((m+p)L)² flops), of
    /// which the future outputs take only their own stages' part when they lie in the rows of
    /// M (exact data; [`CausalQr`]), and an SVD of its past block (columns × T_ini(m+p)), then
    /// O(q((m+p)L)²) on the triangle (q = T_ini(m+p) − rank of the past block) and
    /// O(p m² T_max³) for the triangular solves. Allocates Xᵀ (refused beyond
    /// `opts.max_elements`; mapped on huge pages where the system offers them, as it is the
    /// largest block of fresh memory; the QR works in it, and the triangle is read in place),
    /// the re-triangularized future rows (zeroed on another rayon worker while the QR runs), and
    /// the G_t themselves.
    pub fn new(
        data: &[Trajectory],
        t_ini: usize,
        t_max: usize,
        opts: &RankOptions,
    ) -> Result<Predictors, HankelError> {
        Predictors::with_past_rank(data, t_ini, t_max, opts, None)
    }

    /// [`Predictors::new`] with the rank of the past block col(U_p, Y_p) given rather than
    /// decided by `opts.tol`: T_ini·m + n̂ for noisy data, whose past block has full rank (the
    /// `cut` estimator), or T_ini(m + p), no cut (`ls`). The other rank decisions (the future
    /// inputs' pivots) keep `opts.tol`.
    pub fn with_past_rank(
        data: &[Trajectory],
        t_ini: usize,
        t_max: usize,
        opts: &RankOptions,
        past_rank: Option<usize>,
    ) -> Result<Predictors, HankelError> {
        if data.is_empty() {
            return Err(HankelError::Argument("no offline data".into()));
        }
        if t_ini == 0 || t_max == 0 {
            return Err(HankelError::Argument(format!(
                "t_ini = {t_ini} and T_max = {t_max} must both be at least 1"
            )));
        }
        let (m, p) = (data[0].u.ncols(), data[0].y.ncols());
        let depth = t_ini
            .checked_add(t_max)
            .ok_or_else(|| HankelError::Argument("horizon too large".into()))?;
        let n_rows = (m + p)
            .checked_mul(depth)
            .ok_or_else(|| HankelError::Argument("horizon too large".into()))?;
        let c = columns(data, depth);
        let r0_rows = t_ini * (m + p);
        // The future inputs alone need t_max·m independent columns beyond the past block.
        let needed = t_ini * m + t_max * m;
        if c < needed {
            return Err(HankelError::NotEnoughData {
                depth,
                columns: c,
                needed,
            });
        }
        opts.admit(&format!("data matrix at L = {depth}"), n_rows, c)?;

        let mut xt = DataMatrix::hankel_transposed(data, depth, RowLayout::PastFuture { t_ini });
        // The past block's rank is decided on its own singular values, as
        // [`crate::RankReport`] decides it, not on the triangle's: where that block is rank
        // deficient, the unpivoted QR leaves its rounding in the dropped part (seen: 37ε·σ_1 in
        // a 15 × 20 case whose own SVD shows 0.07ε·σ_1), above the default threshold.
        let past_sv = ddgame_pinv::singular_values(xt.as_ref().get(.., ..r0_rows))?;
        let past_rank = match past_rank {
            Some(r) => forced_rank(&past_sv, r0_rows, c, r.min(past_sv.len())),
            None => rank_of_singular_values(&past_sv, r0_rows, c, opts.tol),
        };
        let r0 = past_rank.rank;
        let k = c.min(n_rows);
        let fut = n_rows - r0_rows;
        let tm_max = t_max * m;
        let mcols = r0_rows + tm_max;
        // ‖H_L‖_F, taken before the QR: the factored matrix holds reflectors below R, and the
        // outputs' part beyond their stage's reflectors unfactored (see [`CausalQr`]).
        let z_norm = xt.as_ref().norm_l2();
        let threshold = opts.tol.threshold(n_rows, c, z_norm);
        // Z = Rᵀ is read as a transposed view of the factored Xᵀ, not copied; the factor of
        // `retriangularize` is zeroed on another worker while the QR runs. In a fresh process
        // every page of a new matrix costs a page fault (2–5 µs on the machine of
        // docs/benchmarks.md), and R, Rᵀ and that factor are each about the size of Xᵀ at
        // T_max = 100.
        let (mut qr, lower) = rayon::join(
            || CausalQr::new(xt.as_mut(), mcols, (m, p), t_max, qr_parallelism(c, n_rows)),
            || Mat::<f64>::zeros(fut, (k - r0).min(fut)),
        );

        // Compress the past block col(U_p, Y_p) to a basis of its range: the SVD of its rows
        // of Z (R's past columns above their diagonal; below it lie reflectors still needed).
        let kw = r0_rows.min(k);
        let factored = xt.as_ref();
        let zw = Mat::from_fn(
            r0_rows,
            kw,
            |i, j| if j <= i { factored[(j, i)] } else { 0.0 },
        );
        let svd = zw
            .thin_svd()
            .map_err(|_| ddgame_pinv::PinvError::NoConvergence)?;
        let s: Vec<f64> = (0..kw).map(|j| svd.S()[j]).collect();
        let basis = svd.U().get(.., ..r0).to_owned();
        let sigma = &s[..r0];
        let kappa_past = if r0 > 0 {
            sigma[0] / sigma[r0 - 1]
        } else {
            1.0
        };
        let output_threshold = threshold * kappa_past.max(1.0);

        // The outputs' distance from the rows of M decides whether the rest of Qᵀ is needed:
        // every pivot of the output rows is at most that distance. The rows of M as the
        // predictors see them (the compressed past block and the future inputs, independent by
        // the pivot check below) lie in the span of the QR's reflectors; when the reflectors are
        // as many (r0 + T_max·m) the two spaces are one, and the bound holds the distance from
        // either. Half the threshold leaves room for the rounding of the two ways of measuring.
        let unexplained = qr.unexplained(xt.as_ref());
        let exact_outputs = qr.reflectors == r0 + tm_max && unexplained <= 0.5 * output_threshold;
        if !exact_outputs {
            qr.complete(xt.as_mut());
        }
        let r = qr.triangle(xt.as_mut(), k);
        let z = r.transpose();

        // Future rows in the rotated coordinates: [C1 | C2 | rest]; re-triangularize [C2 | rest].
        let rotated = z.get(r0_rows.., ..kw) * svd.V();
        let c1 = rotated.get(.., ..r0).to_owned();
        let lower = retriangularize(z.get(r0_rows.., kw..), rotated.get(.., r0..), lower);
        // Xᵀ (columns × rows, the largest matrix of the data layer) is not needed from here on.
        drop(xt);
        let k2 = lower.ncols();
        if k2 < tm_max {
            return Err(HankelError::NotEnoughData {
                depth,
                columns: c,
                needed: r0 + tm_max,
            });
        }
        let mut min_input_pivot = f64::INFINITY;
        for j in 0..tm_max {
            let piv = lower[(j, j)].abs();
            min_input_pivot = min_input_pivot.min(piv);
            if piv <= threshold {
                return Err(HankelError::DependentInputs {
                    stage: j / m + 1,
                    pivot: piv,
                    threshold,
                });
            }
        }
        let relative = |norm: f64| if z_norm > 0.0 { norm / z_norm } else { 0.0 };
        let (output_residual, extra) = if qr.completed {
            let resid = lower.get(tm_max.., tm_max..);
            let extra = (tm_max..k2)
                .filter(|&j| lower[(j, j)].abs() > output_threshold)
                .count();
            (relative(resid.norm_l2()), extra)
        } else {
            (relative(unexplained), 0)
        };
        let info = PredictorInfo {
            depth,
            columns: c,
            past_rank,
            min_input_pivot,
            threshold,
            output_residual,
            output_residual_is_bound: !qr.completed,
            output_threshold,
            rank: r0 + tm_max + extra,
        };

        // G_t = [(Y_a − X_t C_t) Σ^{-1} Uᵀ, X_t], X_t = Y_b L_t^{-1}, a group of stages at a time.
        let mut g = Vec::with_capacity(t_max);
        for (first, last) in stage_groups(t_max) {
            g.extend(predictor_group(
                &lower,
                &c1,
                &basis,
                sigma,
                (m, p, tm_max),
                first..=last,
            ));
        }
        Ok(Predictors {
            t_ini,
            m,
            p,
            basis,
            g,
            info,
        })
    }

    /// The same G_t by a fresh SVD pseudo-inverse of M_t for each t (the paper's formula,
    /// as a numpy transcription would compute it), from the same depth-L data matrix.
    /// A reference for tests and for the benchmark of [`Predictors::new`]; O(T_max) SVDs.
    pub fn per_stage_svd(
        data: &[Trajectory],
        t_ini: usize,
        t_max: usize,
        tol: Tolerance,
    ) -> Result<Vec<Mat<f64>>, HankelError> {
        let (m, p) = (data[0].u.ncols(), data[0].y.ncols());
        let depth = t_ini + t_max;
        let xt = hankel_transposed(data, depth, RowLayout::PastFuture { t_ini });
        let r0 = t_ini * (m + p);
        let mut out = Vec::with_capacity(t_max);
        for t in 1..=t_max {
            let mt = xt.get(.., ..r0 + t * m).transpose();
            let (pinv, _) = ddgame_pinv::pinv(mt, tol)?;
            let y_cols = r0 + t_max * m + (t - 1) * p;
            let yft = xt.get(.., y_cols..y_cols + p).transpose();
            out.push(yft * pinv);
        }
        Ok(out)
    }

    /// Predictors from their parts: `g` holds G_tᵀ for t = 1..T_max (d_t × p), `basis` an
    /// orthonormal basis of B_{T_ini} (the estimators other than `cut` build them so).
    pub(crate) fn from_parts(
        t_ini: usize,
        m: usize,
        p: usize,
        basis: Mat<f64>,
        g: Vec<Mat<f64>>,
        info: PredictorInfo,
    ) -> Predictors {
        Predictors {
            t_ini,
            m,
            p,
            basis,
            g,
            info,
        }
    }

    /// Makes `basis` (orthonormal, d_0 × r) the basis of B_{T_ini} and every G_t vanish on its
    /// complement: the past columns of G_t are multiplied by Π = basis·basisᵀ. For estimators
    /// whose G_t also act on B^⊥ (where they fit only noise), so that the gains of every
    /// estimator are the canonical representatives.
    pub(crate) fn restrict_to_behavior(&mut self, basis: Mat<f64>) {
        let d0 = self.window_len();
        for gt in self.g.iter_mut() {
            let past = gt.get(..d0, ..).to_owned();
            let projected = &basis * (basis.transpose() * &past);
            gt.get_mut(..d0, ..).copy_from(&projected);
        }
        self.basis = basis;
    }

    /// G_t (p × (T_ini(m+p) + t·m)), acting on col(u_ini, y_ini, u_1, …, u_t); `t` is 1-based.
    ///
    /// A row-major view: G_t is stored as G_tᵀ, so `g(t).transpose()` is column-major with
    /// contiguous rows of G_t, which is how Algorithm 1 reads it.
    pub fn g(&self, t: usize) -> MatRef<'_, f64> {
        self.g[t - 1].transpose()
    }

    /// T_max, the deepest stage available.
    pub fn t_max(&self) -> usize {
        self.g.len()
    }

    /// T_ini.
    pub fn t_ini(&self) -> usize {
        self.t_ini
    }

    /// m, the number of inputs.
    pub fn m(&self) -> usize {
        self.m
    }

    /// p, the number of outputs.
    pub fn p(&self) -> usize {
        self.p
    }

    /// d_0 = T_ini(m + p), the length of col(u_ini, y_ini).
    pub fn window_len(&self) -> usize {
        self.t_ini * (self.m + self.p)
    }

    /// Orthonormal basis (d_0 × (T_ini·m + n)) of B_{T_ini}, the range of col(U_p, Y_p).
    pub fn behavior_basis(&self) -> MatRef<'_, f64> {
        self.basis.as_ref()
    }

    /// The state dimension the past block shows: rank col(U_p, Y_p) − T_ini·m.
    pub fn order(&self) -> usize {
        self.basis.ncols().saturating_sub(self.t_ini * self.m)
    }

    /// The rank decisions behind these predictors.
    pub fn info(&self) -> &PredictorInfo {
        &self.info
    }

    /// Π z, the orthogonal projection of a window onto B_{T_ini}.
    pub fn project(&self, z: ColRef<'_, f64>) -> Col<f64> {
        let coef = self.basis.transpose() * z;
        &self.basis * coef
    }

    /// Relative distance of the window z = col(u_ini, y_ini) from B_{T_ini}.
    pub fn check_initial(&self, z: ColRef<'_, f64>, tolerance: f64) -> InitialCheck {
        let norm = z.norm_l2();
        let residual = if norm == 0.0 {
            0.0
        } else {
            (z - self.project(z)).norm_l2() / norm
        };
        InitialCheck {
            residual,
            tolerance,
            consistent: residual <= tolerance,
        }
    }
}

/// Groups of stages per call of [`predictor_group`] (and per application of Qᵀ to the future
/// outputs in [`CausalQr`]). Each group solves against the leading block of L that
/// its last stage needs, so eight equal groups do Σg²/8³ = 0.40 of the flops of one solve of all
/// stages against the whole of L; one stage at a time does 1/3, but with only p right-hand sides
/// per solve and a product per stage. Measured on the paper's data (`benches/ab.sh`,
/// predictors-500-100): 8 and 16 groups alike, 0.83–0.85× of one stage at a time; 4 groups
/// were slower than either.
const STAGE_GROUPS: usize = 8;

/// The stage groups (first, last) of T_max stages: `STAGE_GROUPS` of them, as equal as they come.
fn stage_groups(t_max: usize) -> impl Iterator<Item = (usize, usize)> {
    let groups = STAGE_GROUPS.min(t_max);
    (0..groups).map(move |g| (g * t_max / groups + 1, (g + 1) * t_max / groups))
}

/// G_tᵀ for the stages `stages` = s..=e, from the lower triangle of the future rows, C1, U and Σ
/// of the past block (see [`Predictors::new`]).
///
/// X_t = Y_b L_t^{-1} with L_t the leading tm × tm block of L, so [Y_b, 0] L_e^{-1} =
/// [Y_b L_t^{-1}, 0]: the stages' rows, zero-padded to e·m columns, take one triangular solve
/// with (e − s + 1)·p right-hand sides, and the padding stays exactly zero. Y_a − X C and the
/// rotation back by U are then one product each. Cost: (em)²(e − s + 1)p + O(em·r·(e − s + 1)p)
/// flops; allocates the stacked X_tᵀ, the products and the G_tᵀ.
fn predictor_group(
    lower: &Mat<f64>,
    c1: &Mat<f64>,
    basis: &Mat<f64>,
    sigma: &[f64],
    (m, p, tm_max): (usize, usize, usize),
    stages: std::ops::RangeInclusive<usize>,
) -> Vec<Mat<f64>> {
    let (s, e) = (*stages.start(), *stages.end());
    let (tm_e, width) = (e * m, (e + 1 - s) * p);
    let out_rows = tm_max + (s - 1) * p..tm_max + e * p;
    let mut xt = Mat::<f64>::zeros(tm_e, width);
    for t in stages.clone() {
        let (tm, row) = (t * m, tm_max + (t - 1) * p);
        xt.get_mut(..tm, (t - s) * p..(t + 1 - s) * p)
            .copy_from(lower.get(row..row + p, ..tm).transpose());
    }
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(
        lower.get(..tm_e, ..tm_e).transpose(),
        xt.as_mut(),
        Par::Seq,
    );
    let mut a = c1.get(out_rows, ..) - xt.transpose() * c1.get(..tm_e, ..);
    for (j, &sj) in sigma.iter().enumerate() {
        let inv = 1.0 / sj;
        a.col_mut(j).iter_mut().for_each(|v| *v *= inv);
    }
    let past_part = basis * a.transpose();
    let r0_rows = basis.nrows();
    // Kept as G_tᵀ: the backward pass reads G_t by rows of length d_t (see `Predictors::g`).
    stages
        .map(|t| {
            let (tm, cols) = (t * m, (t - s) * p..(t + 1 - s) * p);
            let mut gt = Mat::<f64>::zeros(r0_rows + tm, p);
            gt.get_mut(..r0_rows, ..)
                .copy_from(past_part.get(.., cols.clone()));
            gt.get_mut(r0_rows.., ..).copy_from(xt.get(..tm, cols));
            gt
        })
        .collect()
}

/// Below this many flops the QR runs on one thread. On two cores faer's parallel blocked QR
/// gained nothing up to 2·10¹⁰ flops (20 000 × 760: 0.336 s either way), lost 1.5–3.6× below
/// 10⁹ (paper data at T_max = 100, 399 × 510: 6.9 ms on one thread, 17 ms on two) where each
/// panel step is too small to pay for waking the other thread, and it stalls at every panel
/// barrier when another process holds a core. Measured with `benches/ab.sh` on the
/// `predictors-SAMPLES-TMAX` cases of `benches/examples/kernels.rs`.
const PARALLEL_QR_FLOPS: f64 = 1e10;

/// faer's global parallelism for a large QR of a rows × cols matrix, sequential for a small one.
fn qr_parallelism(rows: usize, cols: usize) -> Par {
    let k = rows.min(cols) as f64;
    if 2.0 * rows as f64 * cols as f64 * k < PARALLEL_QR_FLOPS {
        Par::Seq
    } else {
        faer::get_global_parallelism()
    }
}

/// The data matrix Xᵀ = [Mᵀ | Y_fᵀ] with M = M_{T_max}, factored in place as far as the
/// predictors read it.
///
/// The columns of M (the past block and the future inputs) get a Householder QR, Mᵀ = Q R_M.
/// Qᵀ is then applied to the future outputs stage group by stage group, and to the outputs of
/// stages s..=e only through the first T_ini(m + p) + e·m reflectors (those of M_e's columns,
/// and where faer skipped dependent columns of the past block, as many of the next stages'):
/// G_t reads the outputs of stage t only in the coordinates of M_t's rows. Below those
/// coordinates each group's columns hold the part of its outputs outside the span of the
/// reflectors applied to it, whose norm ([`CausalQr::unexplained`]) bounds the outputs'
/// distance from the rows of M. When that is rounding, as it is for exact data, the outputs
/// need nothing more: the rest of Qᵀ (about a quarter of the flops of a full QR at T_max = 100 on
/// the paper's data) is skipped. Otherwise [`CausalQr::complete`] applies it and factors the
/// rows below M's, which leaves R as one QR of the whole of Xᵀ would.
///
/// Reflector j is stored, as faer leaves it, below the diagonal of column j, and faer's
/// triangular block factors (`factor`, block size × reflectors; every block but the last holds
/// a full block of reflectors, skipped columns or not, so blocks start at multiples of the block
/// size) serve any run of consecutive reflectors through a principal submatrix: faer's factor
/// holds τ on its diagonal and the reflectors' inner products above it.
struct CausalQr {
    factor: Mat<f64>,
    /// The reflectors of M, as many as faer's QR advanced (its rank count).
    reflectors: usize,
    /// Columns of M.
    mcols: usize,
    /// Per stage group, its output columns and the reflectors its predictors read (applied
    /// to them by `new`; all of them once `completed`).
    groups: Vec<(std::ops::Range<usize>, usize)>,
    par: Par,
    /// Whether Qᵀ reached every output column in full and the rows below M's were factored.
    completed: bool,
}

impl CausalQr {
    /// Factors M's columns of `xt` and applies each group's part of Qᵀ to its outputs, the
    /// groups side by side on the rayon pool (one after the other where faer's global
    /// parallelism is `Par::Seq`).
    fn new(
        mut xt: MatMut<'_, f64>,
        mcols: usize,
        (m, p): (usize, usize),
        t_max: usize,
        par: Par,
    ) -> CausalQr {
        let rows = xt.nrows();
        let r0_rows = mcols - t_max * m;
        let size = rows.min(mcols);
        // The block size faer recommends for the whole matrix, as its QR of all of it used.
        let bs = qr::recommended_block_size::<f64>(rows, xt.ncols());
        let mut factor = Mat::<f64>::zeros(bs, size.max(1));
        let mut reflectors = 0;
        if size > 0 {
            let mut mem = MemBuffer::new(qr::qr_in_place_scratch::<f64>(
                rows,
                mcols,
                bs,
                par,
                Default::default(),
            ));
            reflectors = qr::qr_in_place(
                xt.rb_mut().get_mut(.., ..mcols),
                factor.as_mut().get_mut(.., ..size),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .rank;
        }
        let groups = stage_groups(t_max)
            .map(|(s, e)| {
                (
                    mcols + (s - 1) * p..mcols + e * p,
                    (r0_rows + e * m).min(reflectors),
                )
            })
            .collect();
        let qr = CausalQr {
            factor,
            reflectors,
            mcols,
            groups,
            par,
            completed: false,
        };
        qr.apply_to_outputs(xt, |reads| 0..reads);
        qr
    }

    /// Applies the reflectors `range(reads)` to the outputs of each group (`reads`: the
    /// reflectors its predictors read), block by block of faer's factor. Allocates one scratch
    /// of block size × group width per group.
    fn apply_to_outputs(
        &self,
        xt: MatMut<'_, f64>,
        range: impl Fn(usize) -> std::ops::Range<usize> + Sync,
    ) {
        use rayon::prelude::*;
        let rows = xt.nrows();
        let bs = self.factor.nrows();
        let (m_part, mut outputs) = xt.split_at_col_mut(self.mcols);
        let (m_part, factor, par) = (m_part.rb(), self.factor.as_ref(), self.par);
        let mut targets = Vec::with_capacity(self.groups.len());
        for (cols, _) in &self.groups {
            let (target, rest) = outputs.split_at_col_mut(cols.len());
            targets.push(target);
            outputs = rest;
        }
        let apply = |((cols, reads), target): (
            &(std::ops::Range<usize>, usize),
            MatMut<'_, f64>,
        )| {
            let mut mem = MemBuffer::new(
                faer::linalg::householder::apply_block_householder_transpose_on_the_left_in_place_scratch::<
                    f64,
                >(rows, bs, cols.len()),
            );
            apply_reflectors(
                m_part,
                factor,
                range(*reads),
                target,
                par,
                MemStack::new(&mut mem),
            );
        };
        // The groups are independent: side by side on the rayon pool unless faer is asked to
        // run on one thread, the costliest (the deepest stages, with the most reflectors) handed
        // out first.
        if matches!(faer::get_global_parallelism(), Par::Seq) {
            self.groups.iter().zip(targets).rev().for_each(apply);
        } else {
            self.groups.par_iter().zip(targets).rev().for_each(apply);
        }
    }

    /// ‖each group's outputs below the coordinates of the reflectors applied to it‖_F, before
    /// completion: at least the distance of the future outputs from the rows of M (a
    /// projection onto fewer of M's directions leaves more out).
    fn unexplained(&self, xt: MatRef<'_, f64>) -> f64 {
        self.groups
            .iter()
            .map(|(cols, reads)| xt.get(*reads.., cols.clone()).squared_norm_l2())
            .sum::<f64>()
            .sqrt()
    }

    /// The rest of Qᵀ on every output column, then the QR of the rows below M's coordinates.
    fn complete(&mut self, mut xt: MatMut<'_, f64>) {
        let reflectors = self.reflectors;
        self.apply_to_outputs(xt.rb_mut(), |reads| reads..reflectors);
        let mcols = self.mcols;
        qr_r(xt.get_mut(reflectors.., mcols..), self.par);
        self.completed = true;
    }

    /// R (the leading `k` rows) with exact zeros below its diagonal, as a view of `xt`: M's
    /// reflectors are cleared from under R_M, and once complete, those of the rows below M's
    /// coordinates from under the output columns' triangle, which starts at row `reflectors`.
    /// Before completion each group's outputs are cleared below their applied reflectors: what
    /// lay there is at most the bound that let the factorization stop (rounding), and the
    /// predictors read those rows only where a skipped column of M left a coordinate that
    /// enters G_t with weight zero (the fold of `retriangularize` with T_jj = 0).
    fn triangle<'a>(&self, mut xt: MatMut<'a, f64>, k: usize) -> MatRef<'a, f64> {
        for j in 0..self.mcols.min(k) {
            xt.rb_mut().get_mut(j + 1..k, j).fill(0.0);
        }
        for (cols, reads) in &self.groups {
            for j in cols.clone() {
                let below = if self.completed {
                    self.reflectors + j - self.mcols + 1
                } else {
                    *reads
                };
                xt.rb_mut().get_mut(below.min(k)..k, j).fill(0.0);
            }
        }
        xt.into_const().get(..k, ..)
    }
}

/// Qᵀ for the reflectors `range` of a QR that faer left in `basis` (reflector j below the
/// diagonal of column j) with block factors `factor` (block size × reflectors), applied to
/// `target` from the left, one block (or part of one) at a time. Allocates nothing (scratch in
/// `stack`: block size × target columns).
fn apply_reflectors(
    basis: MatRef<'_, f64>,
    factor: MatRef<'_, f64>,
    range: std::ops::Range<usize>,
    mut target: MatMut<'_, f64>,
    par: Par,
    stack: &mut MemStack,
) {
    let bs = factor.nrows();
    let mut lo = range.start;
    while lo < range.end {
        let start = lo / bs * bs;
        let hi = (start + bs).min(range.end);
        faer::linalg::householder::apply_block_householder_transpose_on_the_left_in_place_with_conj(
            basis.get(lo.., lo..hi),
            factor.get(lo - start..hi - start, lo..hi),
            faer::Conj::Yes,
            target.rb_mut().get_mut(lo.., ..),
            par,
            stack,
        );
        lo = hi;
    }
}

/// In-place Householder QR of `a`: R (min(rows, cols) × cols, upper trapezoidal) is left in
/// the leading rows, with the reflectors below its diagonal overwritten by zeros, and returned
/// as a view of them.
pub(crate) fn qr_r(mut a: faer::MatMut<'_, f64>, par: Par) -> MatRef<'_, f64> {
    let (rows, cols) = a.shape();
    let k = rows.min(cols);
    if k > 0 {
        let bs = qr::recommended_block_size::<f64>(rows, cols);
        let mut hh = Mat::<f64>::zeros(bs, k);
        let mut mem = MemBuffer::new(qr::qr_in_place_scratch::<f64>(
            rows,
            cols,
            bs,
            par,
            Default::default(),
        ));
        qr::qr_in_place(
            a.rb_mut(),
            hh.as_mut(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        );
        for j in 0..k {
            a.rb_mut().get_mut(j + 1..k, j).fill(0.0);
        }
    }
    a.into_const().get(..k, ..)
}

/// L of an LQ factorization [T | D] = L Q₂ᵀ (fut × min(r + q, fut), lower trapezoidal) of
/// the future rows after the past block's compression: T (fut × r) is the lower trapezoidal
/// part of Z that the compression left alone, D (fut × q) the q = T_ini(m + p) − rank columns
/// the rotation filled.
///
/// A general LQ would cost O(fut³); this one keeps T and folds D into it. Step j is a
/// Householder reflection of the row entries (T_jj, D_j,:) onto T_jj, applied to the rows
/// below: O(q·(fut − j)) flops, O(q·fut²) in all, with whole columns as the unit of work.
/// When T has fewer columns than rows, the rows of D below T's last pivot are what remains,
/// and a small QR of that (fut − r) × q block ends the factorization. With rich exact data
/// q = T_ini·p − n (1 on the paper's game); with noisy data the past block has full rank and
/// q = 0: T is already the factor. Writes the factor into `lower` (zeros, fut × min(r + q,
/// fut)) and returns it; allocates a copy of D.
fn retriangularize(t: MatRef<'_, f64>, d: MatRef<'_, f64>, mut lower: Mat<f64>) -> Mat<f64> {
    let (fut, r) = t.shape();
    let q = d.ncols();
    let width = (r + q).min(fut);
    debug_assert_eq!(lower.shape(), (fut, width));
    lower.get_mut(.., ..r).copy_from(t);
    let mut dense = d.to_owned();
    let mut w = vec![0.0; fut];
    let mut v = vec![0.0; q];
    for j in 0..r {
        // Reflection H = I − τ [1; v][1; v]ᵀ with (T_jj, D_j,:) H = (β, 0).
        let alpha = lower[(j, j)];
        let tail: f64 = (0..q).map(|l| dense[(j, l)] * dense[(j, l)]).sum();
        if tail == 0.0 {
            continue;
        }
        let norm = (alpha * alpha + tail).sqrt();
        let beta = if alpha >= 0.0 { -norm } else { norm };
        let tau = (beta - alpha) / beta;
        for (l, vl) in v.iter_mut().enumerate() {
            *vl = dense[(j, l)] / (alpha - beta);
        }
        lower[(j, j)] = beta;
        for l in 0..q {
            dense[(j, l)] = 0.0;
        }
        // Rows below j: w = T_:,j + D v, then T_:,j −= τ w, D_:,l −= τ v_l w.
        let rows = j + 1..fut;
        let w = &mut w[rows.clone()];
        w.copy_from_slice(&column(lower.as_ref(), j)[rows.clone()]);
        for (l, &vl) in v.iter().enumerate() {
            for (wi, di) in w.iter_mut().zip(&column(dense.as_ref(), l)[rows.clone()]) {
                *wi += vl * di;
            }
        }
        for (ti, wi) in column_mut(lower.as_mut(), j)[rows.clone()]
            .iter_mut()
            .zip(&*w)
        {
            *ti -= tau * wi;
        }
        for (l, &vl) in v.iter().enumerate() {
            let f = tau * vl;
            for (di, wi) in column_mut(dense.as_mut(), l)[rows.clone()]
                .iter_mut()
                .zip(&*w)
            {
                *di -= f * wi;
            }
        }
    }
    if r < fut && q > 0 {
        let mut rest = dense.get(r.., ..).transpose().to_owned();
        let l_rest = qr_r(rest.as_mut(), Par::Seq);
        lower
            .get_mut(r.., r..)
            .copy_from(l_rest.transpose().get(.., ..width - r));
    }
    lower
}

/// Predictors for horizons up to `t_max` after checking Assumption 1 at depth T_ini + t_max:
/// T_ini ≥ lag, and rank H_L = mL + n as the factorization counts it. A horizon the data do not
/// support is refused before the depth-L matrix is built when the column count already rules
/// it out, and the error states T_limit.
///
/// The order/lag probe and the factorization do not depend on each other, so they run side by
/// side on the current rayon pool; the checks then run in the order above, so the error
/// reported is the same as if they had run one after the other.
pub fn predictors_for_horizon(
    data: &[Trajectory],
    t_ini: usize,
    t_max: usize,
    opts: &RankOptions,
) -> Result<(Predictors, crate::rank::OrderLag), HankelError> {
    let m = data.first().map_or(0, |w| w.u.ncols());
    let depth = t_ini.saturating_add(t_max);
    let cols = columns(data, depth.min(usize::MAX - 1)) as u128;
    // Fewer than mL columns rule the horizon out whatever the order: do not build the matrix.
    let factor_now = t_max > 0 && !data.is_empty() && cols >= (m as u128) * depth as u128;
    // The factorization is the longer task: it starts at once on this worker, and the probe
    // waits for another one to take it.
    let (pred, ol) = rayon::join(
        || factor_now.then(|| Predictors::new(data, t_ini, t_max, opts)),
        || crate::rank::OrderLag::analyze(data, opts),
    );
    let ol = ol?;
    if t_ini < ol.lag {
        return Err(HankelError::TIniBelowLag { t_ini, lag: ol.lag });
    }
    if t_max == 0 {
        return Err(HankelError::Argument(
            "the horizon must be at least 1".into(),
        ));
    }
    let beyond = |opts: &RankOptions| -> HankelError {
        match crate::rank::RankReport::analyze(data, t_ini, opts) {
            Ok(r) => HankelError::HorizonBeyondLimit {
                horizon: t_max,
                t_limit: r.t_limit,
            },
            Err(e) => e,
        }
    };
    let needed = (m as u128) * depth as u128 + ol.order as u128;
    let Some(pred) = pred.filter(|_| cols >= needed) else {
        return Err(beyond(opts));
    };
    // When the factorization disagrees with Assumption 1, say whether the horizon is simply
    // beyond what the data support, or what else is wrong.
    let explain = |e: HankelError| -> HankelError {
        match crate::rank::RankReport::analyze(data, t_ini, opts) {
            Ok(r) if t_max > r.t_limit => HankelError::HorizonBeyondLimit {
                horizon: t_max,
                t_limit: r.t_limit,
            },
            Ok(_) => e,
            Err(report_error) => report_error,
        }
    };
    let pred = match pred {
        Ok(pr) => pr,
        Err(e @ (HankelError::NotEnoughData { .. } | HankelError::DependentInputs { .. })) => {
            return Err(explain(e))
        }
        Err(e) => return Err(e),
    };
    let expected = m * depth + ol.order;
    let rank = pred.info().rank;
    if rank < expected || pred.order() < ol.order {
        return Err(explain(HankelError::NotExciting {
            depth,
            rank,
            expected,
        }));
    }
    if rank > expected || pred.order() > ol.order {
        return Err(explain(HankelError::RankAboveOrder {
            depth,
            rank,
            expected,
        }));
    }
    Ok((pred, ol))
}

#[cfg(test)]
mod tests {
    use super::{qr_r, retriangularize, stage_groups, CausalQr};
    use ddgame_testkit::sysdata::{random_mat, rng};
    use faer::{Mat, Par};

    /// `qr_r` leaves R in place with exact zeros below its diagonal and RᵀR = AᵀA, for tall,
    /// square and wide A. Tolerance: 8·rows·ε·‖A‖², the Householder QR's backward error.
    #[test]
    fn qr_r_leaves_the_triangle_with_zeros_below() {
        for (rows, cols) in [(9, 4), (6, 6), (4, 9), (1, 3)] {
            let a = Mat::from_fn(rows, cols, |i, j| {
                (((i * 13 + j * 5) % 17) as f64 - 8.0) / 3.0
            });
            let mut f = a.clone();
            let r = qr_r(f.as_mut(), Par::Seq);
            let k = rows.min(cols);
            assert_eq!(r.shape(), (k, cols));
            for j in 0..cols {
                for i in j + 1..k {
                    assert_eq!(
                        r[(i, j)],
                        0.0,
                        "({rows}, {cols}): R below its diagonal at ({i}, {j})"
                    );
                }
            }
            let gap = (r.transpose() * r - a.transpose() * &a).norm_max();
            let tol = 8.0 * rows as f64 * f64::EPSILON * a.norm_l2().powi(2);
            assert!(
                gap <= tol,
                "({rows}, {cols}): |RᵀR − AᵀA| = {gap:e} > {tol:e}"
            );
        }
    }

    /// [`CausalQr`] on dense random matrices, with M of full rank or with one past column the
    /// sum of two others (which faer's QR skips, as it skips the dependent past columns of
    /// exact data): each group's coordinates within its applied reflectors are those of faer's
    /// QR of the whole matrix, what lies below them bounds the outputs' distance from the rows
    /// of M (strictly, where M has fewer columns than rows), and completion leaves R with zeros
    /// below its diagonal and RᵀR = AᵀA, the distance being then ‖Y − Y M⁺M‖_F (least squares
    /// by faer's SVD). Tolerances: 8·rows·ε·‖A‖² for the Gram matrix, 8·rows·ε·‖A‖ for
    /// coordinates and distances.
    #[test]
    fn causal_qr_applies_each_stage_group_its_own_reflectors() {
        // (rows, t_ini, t_max, m, p, dependent past column): tall, with fewer rows than M and
        // the outputs, short, and with fewer rows than M.
        for (rows, t_ini, t_max, m, p, dependent) in [
            (60, 2, 9, 2, 1, false),
            (60, 2, 9, 2, 1, true),
            (30, 1, 10, 1, 2, false),
            (30, 1, 10, 1, 2, true),
            (14, 1, 6, 1, 1, false),
            (10, 1, 12, 1, 1, false),
        ] {
            let case = format!("({rows}, {t_max}, dependent {dependent})");
            let (r0_rows, mcols) = (t_ini * (m + p), t_ini * (m + p) + t_max * m);
            let cols = mcols + t_max * p;
            let mut a = random_mat(&mut rng(rows as u64), rows, cols, 1.0);
            if dependent {
                for i in 0..rows {
                    a[(i, r0_rows - 1)] = a[(i, 0)] + a[(i, 1)];
                }
            }
            let mut whole = a.clone();
            let r_whole = qr_r(whole.as_mut(), Par::Seq).to_owned();

            let mut f = a.clone();
            let mut qr = CausalQr::new(f.as_mut(), mcols, (m, p), t_max, Par::Seq);
            assert_eq!(
                qr.reflectors,
                rows.min(mcols) - dependent as usize,
                "{case}"
            );
            let partial = f.clone();
            let bound = qr.unexplained(f.as_ref());
            let applied: Vec<_> = qr.groups.clone();
            let scale = a.norm_l2();
            let tol = 8.0 * rows as f64 * f64::EPSILON;
            for (g, (s, e)) in stage_groups(t_max).enumerate() {
                let (cols_g, k_g) = &applied[g];
                assert_eq!(*cols_g, mcols + (s - 1) * p..mcols + e * p);
                assert_eq!(*k_g, (r0_rows + e * m).min(qr.reflectors));
                let gap = (partial.get(..*k_g, cols_g.clone())
                    - r_whole.get(..*k_g, cols_g.clone()))
                .norm_max();
                assert!(gap <= tol * scale, "{case}: coordinates off by {gap:e}");
            }
            qr.complete(f.as_mut());
            let k = rows.min(cols);
            let r = qr.triangle(f.as_mut(), k).to_owned();
            let exact = r.get(qr.reflectors.., mcols..).norm_l2();
            assert!(
                bound >= exact - tol * scale,
                "{case}: bound {bound:e} < distance {exact:e}"
            );
            let mt = a.get(.., ..mcols);
            let y = a.get(.., mcols..);
            let (pinv, _) = ddgame_pinv::pinv(mt, ddgame_pinv::Tolerance::Default).unwrap();
            let dist = (y - mt * (&pinv * y)).norm_l2();
            assert!(
                (exact - dist).abs() <= tol * scale,
                "{case}: distance {exact:e}, by SVD {dist:e}"
            );
            if rows > mcols {
                assert!(
                    bound > exact * (1.0 + 1e-3),
                    "{case}: nothing left to bound: {bound:e}"
                );
            }
            for j in 0..cols {
                let below = if j < mcols {
                    j + 1
                } else {
                    qr.reflectors + j - mcols + 1
                };
                for i in below.min(k)..k {
                    assert_eq!(r[(i, j)], 0.0, "{case}: R below its diagonal at ({i}, {j})");
                }
            }
            let gram = (r.transpose() * &r - a.transpose() * &a).norm_max();
            assert!(
                gram <= tol * scale * scale,
                "{case}: |RᵀR − AᵀA| = {gram:e}"
            );
        }
    }

    /// [T | D] = L Q₂ᵀ: L is lower trapezoidal and L Lᵀ = [T | D][T | D]ᵀ to within
    /// 20·fut·ε·‖[T | D]‖², for square and trapezoidal T, no D, and D wider than the rows
    /// below T's last pivot.
    #[test]
    fn retriangularize_is_an_lq_of_the_triangle_and_the_columns() {
        let entry =
            |i: usize, j: usize, s: usize| (((i * 37 + j * 11 + s * 7) % 29) as f64 - 14.0) / 9.0;
        for (fut, r, q) in [
            (9, 9, 1),
            (9, 9, 0),
            (12, 7, 2),
            (10, 4, 9),
            (6, 0, 3),
            (1, 1, 1),
            (15, 15, 4),
        ] {
            let t = Mat::from_fn(fut, r, |i, j| if j <= i { entry(i, j, 1) } else { 0.0 });
            let d = Mat::from_fn(fut, q, |i, j| entry(i, j, 2));
            let l = retriangularize(t.as_ref(), d.as_ref(), Mat::zeros(fut, (r + q).min(fut)));
            assert_eq!(l.shape(), (fut, (r + q).min(fut)));
            for j in 0..l.ncols() {
                for i in 0..j {
                    assert_eq!(
                        l[(i, j)],
                        0.0,
                        "({fut}, {r}, {q}): L above its diagonal at ({i}, {j})"
                    );
                }
            }
            let b = Mat::from_fn(
                fut,
                r + q,
                |i, j| if j < r { t[(i, j)] } else { d[(i, j - r)] },
            );
            let gram = &b * b.transpose();
            let err = (&l * l.transpose() - &gram).norm_max();
            let tol = 20.0 * fut as f64 * f64::EPSILON * b.norm_l2().powi(2);
            assert!(
                err <= tol,
                "({fut}, {r}, {q}): ‖LLᵀ − BBᵀ‖ = {err:.2e} > {tol:.2e}"
            );
        }
    }
}
