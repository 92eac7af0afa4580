//! SVD-based Moore–Penrose pseudo-inverse and numerical rank, with an explicit
//! tolerance policy and a report of what each rank decision saw.
//!
//! # Where this crate sits
//!
//! `ddgame-pinv` is a leaf of the workspace: it depends only on `faer`. The
//! `hankel` crate sits directly above it and uses it for the data-driven
//! predictors (pseudo-inverses of Hankel blocks) and for rank tests
//! (persistency of excitation, numerical rank of data matrices). Every rank
//! decision comes back as a [`RankInfo`], plain serde data, so callers can
//! report how clear-cut the cut was instead of logging it.
//!
//! [`StageInverse`] (module `stage`) inverts the small m × m stage matrix of a game with its
//! condition number and tests the players' own blocks; `backward` and `oracle` share it.
//!
//! # Tolerance policy
//!
//! Let `A` be `rows × cols`, with singular values `σ_1 ≥ σ_2 ≥ … ≥ σ_k ≥ 0`,
//! `k = min(rows, cols)`. A [`Tolerance`] gives a threshold `τ ≥ 0`, and
//! singular value `σ_i` is **kept** (counts towards the rank) iff `σ_i > τ`.
//! The numerical rank `r` is the number of kept singular values; as they are
//! sorted, they are `σ_1, …, σ_r`.
//!
//! | variant | threshold `τ` |
//! |---|---|
//! | [`Tolerance::Default`] | `max(rows, cols) · ε · σ_1` (the LAPACK / NumPy / MATLAB rule, `ε = f64::EPSILON`) |
//! | [`Tolerance::Relative(t)`](Tolerance::Relative) | `t · σ_1` |
//! | [`Tolerance::Absolute(t)`](Tolerance::Absolute) | `t` |
//!
//! Consequences worth knowing:
//!
//! * the comparison is strict, so an exact zero singular value is never kept,
//!   whatever the tolerance (`Relative(0.0)` and `Absolute(0.0)` keep exactly
//!   the nonzero singular values);
//! * the default threshold grows with the shape: a singular value of `1e-14·σ_1`
//!   is kept in a `3 × 3` matrix (`τ ≈ 6.7e-16·σ_1`) but dropped in a
//!   `60 × 50` one (`τ ≈ 1.3e-14·σ_1`);
//! * the zero matrix and empty matrices (0 rows or 0 columns) have rank 0;
//! * tolerance parameters must be non-negative and not NaN (`+∞` is allowed and
//!   gives rank 0). The fallible routines reject anything else with
//!   [`PinvError::InvalidTolerance`]; the infallible [`Tolerance::threshold`]
//!   and [`rank_of_singular_values`] clamp an invalid threshold to `0`.
//!
//! The pseudo-inverse is the one of the rank-`r` truncation:
//! `A⁺ = V_r Σ_r⁻¹ U_rᵀ`, where `U_r`, `V_r` hold the first `r` left and right
//! singular vectors.
//!
//! # Cost and allocations
//!
//! With `k = min(rows, cols)`:
//!
//! | routine | flops | allocations |
//! |---|---|---|
//! | [`singular_values_into`] | `O(rows·cols·k)` (SVD without vectors) | none; scratch from [`singular_values_scratch`] |
//! | [`numerical_rank_with_stack`] | `O(rows·cols·k)` | none; scratch from [`numerical_rank_scratch`] |
//! | [`pinv_into`] | `O(rows·cols·k)` (thin SVD with vectors, plus an `O(rows·cols·r)` product) | none; scratch from [`pinv_scratch`] |
//! | [`singular_values`], [`numerical_rank`] | as above | the scratch buffer and the returned vector |
//! | [`pinv`] | as above | the scratch buffer and the returned matrix |
//! | [`Pinv`] methods | as above | none once the owned buffer is large enough (see [`Pinv`]) |
//!
//! Every routine first scans the input for non-finite entries (`O(rows·cols)`)
//! and returns [`PinvError::NonFinite`] rather than panicking. The one
//! allocation outside this crate's control is faer's matrix product, which
//! allocates once per thread on its first call in that thread and never after.
//! Wrong buffer shapes and too-small scratch are typed errors as well
//! ([`PinvError::ShapeMismatch`], [`PinvError::ScratchTooSmall`]).
//!
//! # Numerical notes
//!
//! * The SVD always bidiagonalizes `A` itself: faer's QR pre-factorization of
//!   strongly rectangular inputs is switched off, because its rank-revealing
//!   shortcut leaves a backward error above the default rank threshold on
//!   rank-deficient matrices (spurious `σ_{r+1} ≈ 10·max(m, n)·ε·σ_1`). This
//!   costs up to twice the flops for very tall or wide inputs and keeps
//!   `|σ̂_i − σ_i| ≲ max(m, n)·ε·σ_1`.
//! * Inputs whose largest entry lies outside `[2^-100, 2^100]` are copied and
//!   scaled by an exact power of two before the SVD (faer's SVD would
//!   otherwise overflow above about `1e150` and lose accuracy below about
//!   `1e-150`); results are scaled back, so [`Tolerance::Absolute`] stays in
//!   the units of `A`. A result that is not representable in `f64` is
//!   [`PinvError::Overflow`], never an `inf` in the output.
//!
//! # Example
//!
//! ```
//! use ddgame_pinv::{pinv, Tolerance};
//! use faer::mat;
//!
//! let a = mat![[1.0, 2.0], [2.0, 4.0], [0.0, 0.0]]; // rank 1
//! let (a_pinv, info) = pinv(a.as_ref(), Tolerance::Default).unwrap();
//! assert_eq!(info.rank, 1);
//! assert_eq!(a_pinv.shape(), (2, 3));
//! assert!((a_pinv[(0, 0)] - 1.0 / 25.0).abs() < 1e-15);
//! ```

#![warn(missing_docs)]

mod stage;
pub use stage::StageInverse;

use faer::diag::DiagMut;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::matmul::matmul;
use faer::linalg::svd::{svd, svd_scratch, ComputeSvdVectors, SvdParams};
use faer::linalg::{temp_mat_scratch, temp_mat_zeroed};
use faer::mat::AsMatMut;
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{Accum, Auto, Mat, MatMut, MatRef, Par, Spec};
use serde::{Deserialize, Serialize};

/// Which singular values count as zero.
///
/// A singular value `σ` is kept iff `σ > threshold`, with the threshold given
/// by [`Tolerance::threshold`]. Default: `σ ≤ max(rows, cols)·ε·σ_1` counts as
/// zero (the LAPACK rule).
///
/// Serialized in one shape whatever the variant, `{"kind": "default" | "relative" | "absolute",
/// "value": null | t}`, so a reader of a result looks in one place.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(into = "ToleranceDoc", try_from = "ToleranceDoc")]
pub enum Tolerance {
    /// Threshold `max(rows, cols) · f64::EPSILON · σ_1`.
    #[default]
    Default,
    /// Threshold `t · σ_1`, with `t ≥ 0` (dimensionless).
    Relative(f64),
    /// Threshold `t`, with `t ≥ 0` (in the units of the matrix entries).
    Absolute(f64),
}

/// The serialized form of a [`Tolerance`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ToleranceDoc {
    /// Which rule.
    pub kind: ToleranceKind,
    /// Its parameter `t` (`None` for the default rule).
    pub value: Option<f64>,
}

/// The rules of [`Tolerance`], by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ToleranceKind {
    /// [`Tolerance::Default`].
    Default,
    /// [`Tolerance::Relative`].
    Relative,
    /// [`Tolerance::Absolute`].
    Absolute,
}

impl From<Tolerance> for ToleranceDoc {
    fn from(t: Tolerance) -> Self {
        let (kind, value) = match t {
            Tolerance::Default => (ToleranceKind::Default, None),
            Tolerance::Relative(t) => (ToleranceKind::Relative, Some(t)),
            Tolerance::Absolute(t) => (ToleranceKind::Absolute, Some(t)),
        };
        ToleranceDoc { kind, value }
    }
}

impl TryFrom<ToleranceDoc> for Tolerance {
    type Error = String;

    fn try_from(doc: ToleranceDoc) -> Result<Self, String> {
        match (doc.kind, doc.value) {
            (ToleranceKind::Default, None) => Ok(Tolerance::Default),
            (ToleranceKind::Relative, Some(t)) => Ok(Tolerance::Relative(t)),
            (ToleranceKind::Absolute, Some(t)) => Ok(Tolerance::Absolute(t)),
            (ToleranceKind::Default, Some(_)) => {
                Err("the default rank tolerance takes no \"value\"".into())
            }
            (_, None) => Err("a relative or absolute rank tolerance needs a \"value\"".into()),
        }
    }
}

impl Tolerance {
    /// The threshold: `σ` is kept iff `σ > threshold`.
    ///
    /// `sigma_max` is the largest singular value `σ_1` (`0` for an empty
    /// matrix). The result is never negative or NaN: an invalid parameter
    /// (negative or NaN, see [`Tolerance::validate`]) and the indeterminate
    /// `Relative(+∞) · 0` both give `0`, so exact zeros are still dropped.
    pub fn threshold(&self, rows: usize, cols: usize, sigma_max: f64) -> f64 {
        let t = match *self {
            Tolerance::Default => rows.max(cols) as f64 * f64::EPSILON * sigma_max,
            Tolerance::Relative(t) => t * sigma_max,
            Tolerance::Absolute(t) => t,
        };
        // `f64::max` returns the non-NaN operand, so NaN also maps to 0.
        t.max(0.0)
    }

    /// Checks the tolerance parameter: `Relative(t)` and `Absolute(t)` need
    /// `t ≥ 0` and `t` not NaN (`+∞` is allowed).
    pub fn validate(&self) -> Result<(), PinvError> {
        match *self {
            Tolerance::Default => Ok(()),
            Tolerance::Relative(t) | Tolerance::Absolute(t) => {
                if t >= 0.0 {
                    Ok(())
                } else {
                    Err(PinvError::InvalidTolerance(t))
                }
            }
        }
    }
}

/// What a rank decision saw: plain serde data, so callers can report the gap.
///
/// Note for JSON users: `serde_json` writes a `+∞` [`gap_ratio`](Self::gap_ratio)
/// as `null`, which reads back as `None`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RankInfo {
    /// Numerical rank `r`: the number of singular values `> threshold`.
    pub rank: usize,
    /// The threshold `τ` used (see [`Tolerance::threshold`]).
    pub threshold: f64,
    /// Largest singular value `σ_1` (`0` for an empty matrix).
    pub sigma_max: f64,
    /// `σ_r`, the smallest kept singular value (`None` if `r = 0`).
    pub sigma_last_kept: Option<f64>,
    /// `σ_{r+1}`, the largest dropped singular value (`None` if `r = min(rows, cols)`).
    pub sigma_first_dropped: Option<f64>,
    /// `σ_r / σ_{r+1}`: `None` if either is missing, `+∞` if `σ_{r+1} = 0`.
    pub gap_ratio: Option<f64>,
}

/// Errors of the pseudo-inverse and rank routines.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum PinvError {
    /// The input has a NaN or infinite entry; `(row, col)` is the first one in
    /// column-major order.
    #[error("non-finite matrix entry at ({row}, {col})")]
    NonFinite {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
    },
    /// The SVD iteration did not converge.
    #[error("the SVD did not converge")]
    NoConvergence,
    /// A tolerance parameter was negative or NaN.
    #[error("invalid tolerance parameter {0} (must be non-negative and not NaN)")]
    InvalidTolerance(f64),
    /// An output or input buffer has the wrong shape.
    #[error("{what}: expected shape {expected:?}, got {got:?}")]
    ShapeMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected `(rows, cols)`.
        expected: (usize, usize),
        /// Actual `(rows, cols)`.
        got: (usize, usize),
    },
    /// The memory stack passed in is smaller than the matching `_scratch`
    /// routine asks for.
    #[error("scratch space too small: {required} bytes required, {available} available")]
    ScratchTooSmall {
        /// Bytes asked for by the `_scratch` routine (before alignment).
        required: usize,
        /// Bytes in the stack passed in.
        available: usize,
    },
    /// The result is not representable in `f64`: the SVD of a finite input
    /// produced non-finite singular values, or the pseudo-inverse overflowed
    /// because a kept singular value is below about `1/f64::MAX` (possible
    /// only for matrices of tiny scale or with very small explicit tolerances).
    #[error("the result overflows f64")]
    Overflow,
}

/// Rank decision from singular values sorted in non-increasing order, for a
/// `rows × cols` matrix.
///
/// `s` would normally have `min(rows, cols)` entries; `σ_1` is taken as the
/// largest entry of `s` and the rank as the number of leading entries
/// `> threshold`. An invalid tolerance is clamped as in [`Tolerance::threshold`];
/// use [`Tolerance::validate`] to reject it instead.
pub fn rank_of_singular_values(s: &[f64], rows: usize, cols: usize, tol: Tolerance) -> RankInfo {
    let sigma_max = s.iter().copied().fold(0.0_f64, f64::max);
    let threshold = tol.threshold(rows, cols, sigma_max);
    let rank = s.iter().take_while(|&&x| x > threshold).count();
    let sigma_last_kept = rank.checked_sub(1).map(|i| s[i]);
    let sigma_first_dropped = s.get(rank).copied();
    let gap_ratio = match (sigma_last_kept, sigma_first_dropped) {
        // σ_r > τ ≥ 0, so a zero σ_{r+1} gives +∞ here.
        (Some(kept), Some(dropped)) => Some(kept / dropped),
        _ => None,
    };
    RankInfo {
        rank,
        threshold,
        sigma_max,
        sigma_last_kept,
        sigma_first_dropped,
        gap_ratio,
    }
}

/// Largest absolute entry of `a`, or the first non-finite entry in
/// column-major order as an error.
fn max_abs_finite(a: MatRef<'_, f64>) -> Result<f64, PinvError> {
    let mut amax = 0.0_f64;
    for col in 0..a.ncols() {
        for (row, &x) in a.col(col).iter().enumerate() {
            if !x.is_finite() {
                return Err(PinvError::NonFinite { row, col });
            }
            amax = amax.max(x.abs());
        }
    }
    Ok(amax)
}

/// Exact power-of-two scaling that brings the largest entry to about `[0.5, 1)`.
///
/// faer's SVD forms sums of squares without rescaling: entries much beyond
/// `1e150` overflow into `NoConvergence`, entries much below `1e-150` lose
/// accuracy silently and subnormal ones give zero singular values. Inputs
/// whose largest entry lies outside `[2^-100, 2^100]` are therefore copied
/// and scaled by `c = 2^-e` before the SVD; singular values are scaled back
/// by `1/c`. The factor is kept as two halves so that `c` itself never needs
/// to be representable.
#[derive(Clone, Copy)]
struct Scale {
    c1: f64,
    c2: f64,
}

impl Scale {
    const SAFE_MIN: f64 = 7.888609052210118e-31; // 2^-100
    const SAFE_MAX: f64 = 1.2676506002282294e30; // 2^100

    fn for_max_abs(amax: f64) -> Option<Self> {
        if amax == 0.0 || (Self::SAFE_MIN..=Self::SAFE_MAX).contains(&amax) {
            return None;
        }
        // amax = m · 2^e with m in [0.5, 1); log2 is exact enough to find e
        // up to one, and the result only needs to land near 1.
        let e = amax.log2().floor() as i32 + 1;
        let h = -e / 2;
        Some(Self {
            c1: 2.0_f64.powi(h),
            c2: 2.0_f64.powi(-e - h),
        })
    }

    fn apply(self, x: f64) -> f64 {
        x * self.c1 * self.c2
    }

    fn unapply(self, x: f64) -> f64 {
        x / self.c1 / self.c2
    }
}

/// Runs `f` on `a`, or on a scaled copy of it in `stack` when `a` is badly
/// scaled (see [`Scale`]), and hands over the scale used.
fn with_scaled<R>(
    a: MatRef<'_, f64>,
    amax: f64,
    stack: &mut MemStack,
    f: impl FnOnce(MatRef<'_, f64>, Option<Scale>, &mut MemStack) -> R,
) -> R {
    match Scale::for_max_abs(amax) {
        None => f(a, None, stack),
        Some(scale) => {
            let (mut copy, stack) = temp_mat_zeroed::<f64, _, _>(a.nrows(), a.ncols(), stack);
            let mut copy = copy.as_mat_mut();
            for j in 0..a.ncols() {
                for (dst, &src) in copy.rb_mut().col_mut(j).iter_mut().zip(a.col(j).iter()) {
                    *dst = scale.apply(src);
                }
            }
            f(copy.rb(), Some(scale), stack)
        }
    }
}

/// Undoes the input scaling on computed singular values.
fn unscale_sigma(s: &mut [f64], scale: Option<Scale>) -> Result<(), PinvError> {
    if let Some(scale) = scale {
        for x in s.iter_mut() {
            *x = scale.unapply(*x);
        }
    }
    if s.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(PinvError::Overflow)
    }
}

fn check_stack(stack: &MemStack, req: StackReq) -> Result<(), PinvError> {
    if stack.can_hold(req) {
        Ok(())
    } else {
        Err(PinvError::ScratchTooSmall {
            required: req.size_bytes(),
            available: stack.len_bytes(),
        })
    }
}

/// SVD parameters: faer's defaults, except that the QR pre-factorization of
/// strongly rectangular inputs (`max/min > 11/6`) is switched off.
///
/// faer 0.24's Householder QR is "rank revealing": it skips a reflector when
/// the remaining column norm is below `16·(m − k)·ε·‖column‖`, and the SVD then
/// reads the triangle of that staircase factor as `R`. On rank-deficient
/// input this leaves a backward error of up to about `16·m·ε·‖A‖`, above the
/// default rank threshold `max(m, n)·ε·σ_1`, and spurious singular values of
/// order `10·m·ε·σ_1` appear (an exactly rank-6 `35 × 18` product `X·Y` came
/// out with `σ_7 ≈ 1.3e-14·σ_1`). Bidiagonalizing `A` directly stays within
/// about `max(m, n)·ε·σ_1`, at up to twice the flops for very tall or wide
/// inputs.
fn svd_params() -> Spec<SvdParams, f64> {
    Spec::new(SvdParams {
        qr_ratio_threshold: f64::INFINITY,
        ..<SvdParams as Auto<f64>>::auto()
    })
}

/// Scratch for an SVD of a `rows × cols` matrix, plus the scaled copy of the
/// input that badly scaled matrices need (see [`Scale`]).
fn svd_with_copy_scratch(
    rows: usize,
    cols: usize,
    vectors: ComputeSvdVectors,
    par: Par,
) -> StackReq {
    temp_mat_scratch::<f64>(rows, cols).and(svd_scratch::<f64>(
        rows,
        cols,
        vectors,
        vectors,
        par,
        svd_params(),
    ))
}

/// Scratch space for [`singular_values_into`] on a `rows × cols` matrix.
pub fn singular_values_scratch(rows: usize, cols: usize, par: Par) -> StackReq {
    svd_with_copy_scratch(rows, cols, ComputeSvdVectors::No, par)
}

/// Singular values of `a` (non-increasing) into `s` (len `min(rows, cols)`);
/// no allocation.
///
/// `stack` must hold [`singular_values_scratch`]`(rows, cols, par)`.
/// Cost: `O(rows·cols·min(rows, cols))` flops.
pub fn singular_values_into(
    a: MatRef<'_, f64>,
    s: &mut [f64],
    par: Par,
    stack: &mut MemStack,
) -> Result<(), PinvError> {
    let (rows, cols) = a.shape();
    let k = rows.min(cols);
    if s.len() != k {
        return Err(PinvError::ShapeMismatch {
            what: "singular values",
            expected: (k, 1),
            got: (s.len(), 1),
        });
    }
    check_stack(stack, singular_values_scratch(rows, cols, par))?;
    let amax = max_abs_finite(a)?;
    svd_values_unchecked(a, amax, s, par, stack)
}

/// Singular values of validated input with largest absolute entry `amax`.
fn svd_values_unchecked(
    a: MatRef<'_, f64>,
    amax: f64,
    s: &mut [f64],
    par: Par,
    stack: &mut MemStack,
) -> Result<(), PinvError> {
    if amax == 0.0 {
        // Zero or empty matrix; also keeps faer away from `0 × n` inputs.
        s.fill(0.0);
        return Ok(());
    }
    let scale = with_scaled(a, amax, stack, |a, scale, stack| {
        svd(
            a,
            DiagMut::from_slice_mut(&mut *s),
            None,
            None,
            par,
            stack,
            svd_params(),
        )
        .map(|()| scale)
        .map_err(|_| PinvError::NoConvergence)
    })?;
    unscale_sigma(s, scale)
}

/// Scratch space for [`numerical_rank_with_stack`] on a `rows × cols` matrix.
pub fn numerical_rank_scratch(rows: usize, cols: usize, par: Par) -> StackReq {
    StackReq::new::<f64>(rows.min(cols)).and(singular_values_scratch(rows, cols, par))
}

/// Numerical rank of `a` under `tol`; no allocation.
///
/// `stack` must hold [`numerical_rank_scratch`]`(rows, cols, par)`.
/// Cost: `O(rows·cols·min(rows, cols))` flops.
pub fn numerical_rank_with_stack(
    a: MatRef<'_, f64>,
    tol: Tolerance,
    par: Par,
    stack: &mut MemStack,
) -> Result<RankInfo, PinvError> {
    tol.validate()?;
    let (rows, cols) = a.shape();
    check_stack(stack, numerical_rank_scratch(rows, cols, par))?;
    let amax = max_abs_finite(a)?;
    let (mut s, stack) = stack.make_with(rows.min(cols), |_| 0.0_f64);
    svd_values_unchecked(a, amax, &mut s, par, stack)?;
    Ok(rank_of_singular_values(&s, rows, cols, tol))
}

/// Scratch space for [`pinv_into`] on a `rows × cols` matrix.
pub fn pinv_scratch(rows: usize, cols: usize, par: Par) -> StackReq {
    let k = rows.min(cols);
    StackReq::all_of(&[
        StackReq::new::<f64>(k),
        temp_mat_scratch::<f64>(rows, k),
        temp_mat_scratch::<f64>(cols, k),
        svd_with_copy_scratch(rows, cols, ComputeSvdVectors::Thin, par),
    ])
}

/// Moore–Penrose pseudo-inverse of `a` (`rows × cols`) into `out`
/// (`cols × rows`); no allocation.
///
/// Singular values are kept or dropped as described by `tol` (see the
/// [crate docs](crate#tolerance-policy)), and `out = V_r Σ_r⁻¹ U_rᵀ`; the
/// returned [`RankInfo`] describes that decision. On success every entry of
/// `out` is finite; on error `out` is unspecified.
///
/// `stack` must hold [`pinv_scratch`]`(rows, cols, par)`.
/// Cost: `O(rows·cols·min(rows, cols))` flops.
pub fn pinv_into(
    out: MatMut<'_, f64>,
    a: MatRef<'_, f64>,
    tol: Tolerance,
    par: Par,
    stack: &mut MemStack,
) -> Result<RankInfo, PinvError> {
    let mut out = out;
    tol.validate()?;
    let (rows, cols) = a.shape();
    if out.shape() != (cols, rows) {
        return Err(PinvError::ShapeMismatch {
            what: "pseudo-inverse output",
            expected: (cols, rows),
            got: out.shape(),
        });
    }
    check_stack(stack, pinv_scratch(rows, cols, par))?;
    let amax = max_abs_finite(a)?;

    let k = rows.min(cols);
    let (mut s, stack) = stack.make_with(k, |_| 0.0_f64);
    if amax == 0.0 {
        // Zero or empty matrix: all singular values are 0, rank 0, A⁺ = 0.
        out.fill(0.0);
        return Ok(rank_of_singular_values(&s, rows, cols, tol));
    }
    let (mut u, stack) = temp_mat_zeroed::<f64, _, _>(rows, k, stack);
    let mut u = u.as_mat_mut();
    let (mut v, stack) = temp_mat_zeroed::<f64, _, _>(cols, k, stack);
    let mut v = v.as_mat_mut();
    let scale = with_scaled(a, amax, stack, |a, scale, stack| {
        svd(
            a,
            DiagMut::from_slice_mut(&mut s[..]),
            Some(u.rb_mut()),
            Some(v.rb_mut()),
            par,
            stack,
            svd_params(),
        )
        .map(|()| scale)
        .map_err(|_| PinvError::NoConvergence)
    })?;
    unscale_sigma(&mut s, scale)?;

    let info = rank_of_singular_values(&s, rows, cols, tol);
    let r = info.rank;
    if r == 0 {
        out.fill(0.0);
        return Ok(info);
    }
    // V_r Σ_r⁻¹, in place (σ here are those of `a` itself, unscaled).
    for (j, &sigma) in s.iter().take(r).enumerate() {
        let inv = sigma.recip();
        for x in v.rb_mut().col_mut(j).iter_mut() {
            *x *= inv;
        }
    }
    matmul(
        out.rb_mut(),
        Accum::Replace,
        v.rb().subcols(0, r),
        u.rb().subcols(0, r).transpose(),
        1.0,
        par,
    );
    max_abs_finite(out.rb()).map_err(|_| PinvError::Overflow)?;
    Ok(info)
}

/// Moore–Penrose pseudo-inverse of `a`, owned (allocates the result and the
/// scratch). Uses faer's global parallelism.
pub fn pinv(a: MatRef<'_, f64>, tol: Tolerance) -> Result<(Mat<f64>, RankInfo), PinvError> {
    let (rows, cols) = a.shape();
    let par = faer::get_global_parallelism();
    let mut out = Mat::zeros(cols, rows);
    let mut buf = MemBuffer::new(pinv_scratch(rows, cols, par));
    let info = pinv_into(out.as_mut(), a, tol, par, MemStack::new(&mut buf))?;
    Ok((out, info))
}

/// Numerical rank of `a` under `tol` (allocates the scratch). Uses faer's
/// global parallelism.
pub fn numerical_rank(a: MatRef<'_, f64>, tol: Tolerance) -> Result<RankInfo, PinvError> {
    let (rows, cols) = a.shape();
    let par = faer::get_global_parallelism();
    let mut buf = MemBuffer::new(numerical_rank_scratch(rows, cols, par));
    numerical_rank_with_stack(a, tol, par, MemStack::new(&mut buf))
}

/// Singular values of `a`, non-increasing, owned (allocates the result and
/// the scratch). Uses faer's global parallelism.
pub fn singular_values(a: MatRef<'_, f64>) -> Result<Vec<f64>, PinvError> {
    let (rows, cols) = a.shape();
    let par = faer::get_global_parallelism();
    let mut s = vec![0.0; rows.min(cols)];
    let mut buf = MemBuffer::new(singular_values_scratch(rows, cols, par));
    singular_values_into(a, &mut s, par, MemStack::new(&mut buf))?;
    Ok(s)
}

/// Reusable workspace for repeated pseudo-inverses and rank decisions.
///
/// Owns one scratch buffer, sized in [`Pinv::new`] for a maximal shape and
/// reused by every call. faer's scratch requirement is not monotone in the
/// shape (a tall matrix may take a QR-first path that a square one does not),
/// so a call whose shape needs more than the buffer holds grows it once;
/// calls that fit allocate nothing (beyond the owned results of
/// [`Pinv::pinv`]). [`Pinv::reserve`] sizes ahead for another shape.
pub struct Pinv {
    par: Par,
    req: StackReq,
    buf: MemBuffer,
}

impl core::fmt::Debug for Pinv {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Pinv")
            .field("par", &self.par)
            .field("scratch_bytes", &self.req.size_bytes())
            .finish()
    }
}

impl Pinv {
    /// Workspace for matrices up to `max_rows × max_cols`, all routines.
    pub fn new(max_rows: usize, max_cols: usize, par: Par) -> Self {
        let req = Self::requirement(max_rows, max_cols, par);
        Self {
            par,
            req,
            buf: MemBuffer::new(req),
        }
    }

    fn requirement(rows: usize, cols: usize, par: Par) -> StackReq {
        pinv_scratch(rows, cols, par).or(numerical_rank_scratch(rows, cols, par))
    }

    /// The parallelism passed to faer.
    pub fn par(&self) -> Par {
        self.par
    }

    /// Makes sure a `rows × cols` input fits without growing the buffer
    /// later (allocates only if it does not fit yet).
    pub fn reserve(&mut self, rows: usize, cols: usize) {
        let req = self.req.or(Self::requirement(rows, cols, self.par));
        if req != self.req {
            self.req = req;
            self.buf = MemBuffer::new(req);
        }
    }

    fn stack(&mut self, rows: usize, cols: usize) -> &mut MemStack {
        self.reserve(rows, cols);
        MemStack::new(&mut self.buf)
    }

    /// [`pinv_into`] with the owned workspace.
    pub fn pinv_into(
        &mut self,
        out: MatMut<'_, f64>,
        a: MatRef<'_, f64>,
        tol: Tolerance,
    ) -> Result<RankInfo, PinvError> {
        let par = self.par;
        pinv_into(out, a, tol, par, self.stack(a.nrows(), a.ncols()))
    }

    /// [`pinv`] with the owned workspace (allocates the returned matrix).
    pub fn pinv(
        &mut self,
        a: MatRef<'_, f64>,
        tol: Tolerance,
    ) -> Result<(Mat<f64>, RankInfo), PinvError> {
        let mut out = Mat::zeros(a.ncols(), a.nrows());
        let info = self.pinv_into(out.as_mut(), a, tol)?;
        Ok((out, info))
    }

    /// [`singular_values_into`] with the owned workspace.
    pub fn singular_values_into(
        &mut self,
        a: MatRef<'_, f64>,
        s: &mut [f64],
    ) -> Result<(), PinvError> {
        let par = self.par;
        singular_values_into(a, s, par, self.stack(a.nrows(), a.ncols()))
    }

    /// [`numerical_rank_with_stack`] with the owned workspace.
    pub fn numerical_rank(
        &mut self,
        a: MatRef<'_, f64>,
        tol: Tolerance,
    ) -> Result<RankInfo, PinvError> {
        let par = self.par;
        numerical_rank_with_stack(a, tol, par, self.stack(a.nrows(), a.ncols()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    const EPS: f64 = f64::EPSILON;

    /// Householder reflector `I − 2wwᵀ/‖w‖²`: exactly orthogonal up to rounding.
    fn reflector(w: &[f64]) -> Mat<f64> {
        let n = w.len();
        let nrm2: f64 = w.iter().map(|x| x * x).sum();
        Mat::from_fn(n, n, |i, j| {
            f64::from(u8::from(i == j)) - 2.0 * w[i] * w[j] / nrm2
        })
    }

    /// `U · diag(sigma) · Vᵀ` (`rows × cols`) with `U`, `V` products of two
    /// reflectors each, so the singular values are `sigma` up to `O(ε·σ_1)`.
    fn with_singular_values(rows: usize, cols: usize, sigma: &[f64]) -> Mat<f64> {
        let w = |n: usize, a: f64, b: f64| -> Vec<f64> {
            (0..n).map(|i| (a * (i as f64 + 1.0)).sin() + b).collect()
        };
        let u = reflector(&w(rows, 0.7, 0.3)) * reflector(&w(rows, 1.9, -0.2));
        let v = reflector(&w(cols, 1.3, 0.1)) * reflector(&w(cols, 2.3, 0.4));
        let d = Mat::from_fn(rows, cols, |i, j| {
            if i == j {
                sigma.get(i).copied().unwrap_or(0.0)
            } else {
                0.0
            }
        });
        &u * &d * v.transpose()
    }

    fn stack_for(req: StackReq) -> MemBuffer {
        MemBuffer::new(req)
    }

    fn rel_close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    #[test]
    fn threshold_follows_the_documented_rules() {
        assert_eq!(Tolerance::default(), Tolerance::Default);
        assert_eq!(Tolerance::Default.threshold(7, 3, 2.0), 7.0 * EPS * 2.0);
        assert_eq!(Tolerance::Default.threshold(3, 7, 2.0), 7.0 * EPS * 2.0);
        assert_eq!(Tolerance::Relative(1e-6).threshold(7, 3, 2.0), 2e-6);
        assert_eq!(Tolerance::Absolute(0.5).threshold(7, 3, 2.0), 0.5);
        assert_eq!(Tolerance::Default.threshold(0, 0, 0.0), 0.0);
        // Invalid or indeterminate parameters clamp to 0.
        assert_eq!(Tolerance::Relative(-1.0).threshold(3, 3, 1.0), 0.0);
        assert_eq!(Tolerance::Absolute(f64::NAN).threshold(3, 3, 1.0), 0.0);
        assert_eq!(Tolerance::Relative(f64::INFINITY).threshold(3, 3, 0.0), 0.0);
        assert_eq!(
            Tolerance::Relative(f64::INFINITY).threshold(3, 3, 1.0),
            f64::INFINITY
        );
    }

    #[test]
    fn validate_rejects_negative_and_nan() {
        assert!(Tolerance::Default.validate().is_ok());
        assert!(Tolerance::Relative(0.0).validate().is_ok());
        assert!(Tolerance::Absolute(f64::INFINITY).validate().is_ok());
        assert_eq!(
            Tolerance::Relative(-1e-3).validate(),
            Err(PinvError::InvalidTolerance(-1e-3))
        );
        assert!(matches!(
            Tolerance::Absolute(f64::NAN).validate(),
            Err(PinvError::InvalidTolerance(t)) if t.is_nan()
        ));
        assert!(matches!(Tolerance::Absolute(-0.0).validate(), Ok(())));
    }

    #[test]
    fn rank_of_singular_values_reports_the_cut() {
        let s = [3.0, 1.0, 1e-20, 0.0];
        let info = rank_of_singular_values(&s, 5, 4, Tolerance::Default);
        assert_eq!(
            info,
            RankInfo {
                rank: 2,
                threshold: 5.0 * EPS * 3.0,
                sigma_max: 3.0,
                sigma_last_kept: Some(1.0),
                sigma_first_dropped: Some(1e-20),
                gap_ratio: Some(1e20),
            }
        );
        // Relative(0) keeps exactly the nonzero values; the next one is 0, so
        // the gap is +inf.
        let info = rank_of_singular_values(&s, 5, 4, Tolerance::Relative(0.0));
        assert_eq!(info.rank, 3);
        assert_eq!(info.sigma_first_dropped, Some(0.0));
        assert_eq!(info.gap_ratio, Some(f64::INFINITY));
        // Everything kept: no σ_{r+1}, no gap.
        let info = rank_of_singular_values(&[2.0, 1.0], 2, 2, Tolerance::Default);
        assert_eq!(
            (
                info.rank,
                info.sigma_last_kept,
                info.sigma_first_dropped,
                info.gap_ratio
            ),
            (2, Some(1.0), None, None)
        );
        // Nothing kept: no σ_r, no gap.
        let info = rank_of_singular_values(&[2.0, 1.0], 2, 2, Tolerance::Absolute(2.0));
        assert_eq!(
            (
                info.rank,
                info.sigma_last_kept,
                info.sigma_first_dropped,
                info.gap_ratio
            ),
            (0, None, Some(2.0), None)
        );
        // The comparison is strict.
        assert_eq!(
            rank_of_singular_values(&[2.0, 1.0], 2, 2, Tolerance::Absolute(1.0)).rank,
            1
        );
        // Empty and all-zero spectra.
        let info = rank_of_singular_values(&[], 0, 3, Tolerance::Default);
        assert_eq!(
            info,
            RankInfo {
                rank: 0,
                threshold: 0.0,
                sigma_max: 0.0,
                sigma_last_kept: None,
                sigma_first_dropped: None,
                gap_ratio: None
            }
        );
        let info = rank_of_singular_values(&[0.0, 0.0], 2, 2, Tolerance::Relative(0.0));
        assert_eq!((info.rank, info.sigma_first_dropped), (0, Some(0.0)));
    }

    #[test]
    fn small_example_matches_closed_form() {
        // [[1, 2], [2, 4], [0, 0]] = 5·(u vᵀ) with u = (1, 2, 0)/√5, v = (1, 2)/√5,
        // σ_1 = 5, so A⁺ = Aᵀ / 25.
        let a = mat![[1.0, 2.0], [2.0, 4.0], [0.0, 0.0]];
        let (p, info) = pinv(a.as_ref(), Tolerance::Default).unwrap();
        assert_eq!(info.rank, 1);
        assert!(rel_close(info.sigma_max, 5.0, 4.0 * EPS));
        assert!(info.sigma_first_dropped.unwrap() <= info.threshold);
        for i in 0..2 {
            for j in 0..3 {
                assert!(
                    (p[(i, j)] - a[(j, i)] / 25.0).abs() <= 8.0 * EPS,
                    "({i}, {j})"
                );
            }
        }
        // A nonsingular square matrix: the pseudo-inverse is the inverse.
        let b = mat![[2.0, 1.0], [1.0, 3.0]];
        let (p, info) = pinv(b.as_ref(), Tolerance::Default).unwrap();
        assert_eq!(info.rank, 2);
        let inv = mat![[0.6, -0.2], [-0.2, 0.4]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((p[(i, j)] - inv[(i, j)]).abs() <= 8.0 * EPS);
            }
        }
    }

    #[test]
    fn known_gap_is_reported_and_overrides_move_the_cut() {
        // Singular values 1, 1e-3, 1e-14 in a rotated 3×3 matrix. Forming it
        // and the SVD each perturb σ by O(ε·σ_1) ≈ 1e-16, so σ_3 is known to
        // about 1 %; the checks below allow 5 %.
        let sigma = [1.0, 1e-3, 1e-14];
        let a = with_singular_values(3, 3, &sigma);
        let s = singular_values(a.as_ref()).unwrap();
        for (got, want) in s.iter().zip(sigma) {
            assert!(rel_close(*got, want, 0.05), "{got} vs {want}");
        }

        // Default: τ = 3·ε·σ_1 ≈ 6.7e-16 < 1e-14, so all three are kept.
        let info = numerical_rank(a.as_ref(), Tolerance::Default).unwrap();
        assert_eq!(info.rank, 3);
        assert!(rel_close(info.threshold, 3.0 * EPS, 1e-12));
        assert!(rel_close(info.sigma_last_kept.unwrap(), 1e-14, 0.05));
        assert_eq!((info.sigma_first_dropped, info.gap_ratio), (None, None));

        // Relative(1e-10): τ = 1e-10, cut between 1e-3 and 1e-14.
        let info = numerical_rank(a.as_ref(), Tolerance::Relative(1e-10)).unwrap();
        assert_eq!(info.rank, 2);
        assert!(rel_close(info.threshold, 1e-10, 1e-12));
        assert!(rel_close(info.sigma_last_kept.unwrap(), 1e-3, 1e-10));
        assert!(rel_close(info.sigma_first_dropped.unwrap(), 1e-14, 0.05));
        assert!(rel_close(info.gap_ratio.unwrap(), 1e11, 0.06));

        // Absolute(1e-2): cut between 1 and 1e-3.
        let info = numerical_rank(a.as_ref(), Tolerance::Absolute(1e-2)).unwrap();
        assert_eq!(info.rank, 1);
        assert_eq!(info.threshold, 1e-2);
        assert!(rel_close(info.gap_ratio.unwrap(), 1e3, 1e-10));

        // Absolute(2): nothing kept, and A⁺ = 0.
        let (p, info) = pinv(a.as_ref(), Tolerance::Absolute(2.0)).unwrap();
        assert_eq!(
            (info.rank, info.sigma_last_kept, info.gap_ratio),
            (0, None, None)
        );
        assert!(rel_close(info.sigma_first_dropped.unwrap(), 1.0, 1e-12));
        assert!(p.col_iter().all(|c| c.iter().all(|&x| x == 0.0)));

        // pinv_into reports the same decision as numerical_rank.
        let (_, info_p) = pinv(a.as_ref(), Tolerance::Relative(1e-10)).unwrap();
        assert_eq!(info_p.rank, 2);
        assert!(rel_close(info_p.gap_ratio.unwrap(), 1e11, 0.06));
    }

    #[test]
    fn default_threshold_grows_with_the_shape() {
        // Same spectrum in a 60×50 matrix: τ = 60·ε·σ_1 ≈ 1.3e-14 > 1e-14, so the
        // default now drops σ_3; the exact zeros σ_4… sit at rounding level
        // O(ε) ≪ τ.
        let a = with_singular_values(60, 50, &[1.0, 1e-3, 1e-14]);
        let info = numerical_rank(a.as_ref(), Tolerance::Default).unwrap();
        assert_eq!(info.rank, 2);
        assert!(rel_close(info.threshold, 60.0 * EPS, 1e-12));
        assert!(rel_close(info.sigma_first_dropped.unwrap(), 1e-14, 0.3));
        assert!(rel_close(info.gap_ratio.unwrap(), 1e11, 0.3));
        // Relative(1e-15) keeps σ_3 again but not the rounding-level rest.
        let info = numerical_rank(a.as_ref(), Tolerance::Relative(1e-15)).unwrap();
        assert_eq!(info.rank, 3);
        assert!(info.gap_ratio.unwrap() > 5.0);
    }

    #[test]
    fn non_finite_input_is_a_typed_error() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut a = Mat::<f64>::from_fn(4, 3, |i, j| (i + 2 * j) as f64);
            a[(2, 1)] = bad;
            a[(3, 2)] = bad;
            let want = PinvError::NonFinite { row: 2, col: 1 };
            assert_eq!(pinv(a.as_ref(), Tolerance::Default).unwrap_err(), want);
            assert_eq!(
                numerical_rank(a.as_ref(), Tolerance::Default).unwrap_err(),
                want
            );
            assert_eq!(singular_values(a.as_ref()).unwrap_err(), want);
        }
    }

    #[test]
    fn invalid_tolerance_is_a_typed_error() {
        let a = mat![[1.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            pinv(a.as_ref(), Tolerance::Relative(-1.0)).map(|x| x.1),
            Err(PinvError::InvalidTolerance(-1.0))
        );
        assert!(
            matches!(numerical_rank(a.as_ref(), Tolerance::Absolute(f64::NAN)), Err(PinvError::InvalidTolerance(t)) if t.is_nan())
        );
    }

    #[test]
    fn wrong_shapes_are_typed_errors() {
        let a = Mat::<f64>::from_fn(4, 3, |i, j| (i * j) as f64 + 1.0);
        let par = Par::Seq;
        let mut buf = stack_for(pinv_scratch(4, 3, par).or(singular_values_scratch(4, 3, par)));
        let stack = MemStack::new(&mut buf);
        let mut out = Mat::<f64>::zeros(4, 3); // should be 3×4
        assert_eq!(
            pinv_into(out.as_mut(), a.as_ref(), Tolerance::Default, par, stack),
            Err(PinvError::ShapeMismatch {
                what: "pseudo-inverse output",
                expected: (3, 4),
                got: (4, 3)
            })
        );
        let mut s = [0.0; 4]; // should be 3
        assert_eq!(
            singular_values_into(a.as_ref(), &mut s, par, stack),
            Err(PinvError::ShapeMismatch {
                what: "singular values",
                expected: (3, 1),
                got: (4, 1)
            })
        );
    }

    #[test]
    fn small_scratch_is_a_typed_error() {
        let a = Mat::<f64>::from_fn(6, 5, |i, j| ((i + 1) * (j + 2)) as f64);
        let mut out = Mat::<f64>::zeros(5, 6);
        let mut buf = MemBuffer::new(StackReq::new::<f64>(3));
        let stack = MemStack::new(&mut buf);
        assert!(matches!(
            pinv_into(
                out.as_mut(),
                a.as_ref(),
                Tolerance::Default,
                Par::Seq,
                stack
            ),
            Err(PinvError::ScratchTooSmall { .. })
        ));
        assert!(matches!(
            numerical_rank_with_stack(a.as_ref(), Tolerance::Default, Par::Seq, stack),
            Err(PinvError::ScratchTooSmall { .. })
        ));
    }

    #[test]
    fn empty_and_zero_matrices_have_rank_zero() {
        for (rows, cols) in [(0, 0), (0, 5), (5, 0), (3, 4), (4, 3)] {
            let a = Mat::<f64>::zeros(rows, cols);
            let (p, info) = pinv(a.as_ref(), Tolerance::Default).unwrap();
            assert_eq!(p.shape(), (cols, rows));
            assert!(p.col_iter().all(|c| c.iter().all(|&x| x == 0.0)));
            assert_eq!(info.rank, 0);
            assert_eq!(
                (
                    info.threshold,
                    info.sigma_max,
                    info.sigma_last_kept,
                    info.gap_ratio
                ),
                (0.0, 0.0, None, None)
            );
            let k = rows.min(cols);
            assert_eq!(info.sigma_first_dropped, (k > 0).then_some(0.0));
            assert_eq!(
                numerical_rank(a.as_ref(), Tolerance::Relative(0.0)).unwrap(),
                info
            );
            assert_eq!(singular_values(a.as_ref()).unwrap(), vec![0.0; k]);
        }
        // Absolute tolerance on a zero matrix keeps its threshold.
        let info =
            numerical_rank(Mat::<f64>::zeros(2, 2).as_ref(), Tolerance::Absolute(0.1)).unwrap();
        assert_eq!((info.rank, info.threshold), (0, 0.1));
    }

    #[test]
    fn extreme_scales_are_handled() {
        // A fixed full-rank 5×3 matrix, scaled by 2^k: σ and A⁺ scale exactly
        // (up to rounding) by 2^k and 2^-k, rank stays 3.
        let base = Mat::from_fn(5, 3, |i, j| {
            ((i * 3 + j) as f64 * 0.37).sin() + if i == j { 0.1 } else { 0.0 }
        });
        let s0 = singular_values(base.as_ref()).unwrap();
        let (p0, _) = pinv(base.as_ref(), Tolerance::Default).unwrap();
        for k in [-1040, -1000, -700, -300, -101, 101, 300, 700, 1000, 1020] {
            let c = 2.0_f64.powi(k / 2) * 2.0_f64.powi(k - k / 2);
            let a = Mat::from_fn(5, 3, |i, j| {
                base[(i, j)] * 2.0_f64.powi(k / 2) * 2.0_f64.powi(k - k / 2)
            });
            let s = singular_values(a.as_ref()).unwrap();
            // Subnormal entries and σ (k = -1040) keep only about 30 significant bits.
            let rel = if k < -1022 { 1e-8 } else { 1e-13 };
            for (x, y) in s.iter().zip(&s0) {
                assert!(rel_close(*x / c, *y, rel), "k = {k}: {x:e} vs {y:e}·{c:e}");
            }
            assert_eq!(
                numerical_rank(a.as_ref(), Tolerance::Default).unwrap().rank,
                3,
                "k = {k}"
            );
            match pinv(a.as_ref(), Tolerance::Default) {
                Ok((p, info)) => {
                    assert_eq!(info.rank, 3);
                    for j in 0..5 {
                        for i in 0..3 {
                            assert!((p[(i, j)] * c - p0[(i, j)]).abs() <= 1e-12, "k = {k}");
                        }
                    }
                }
                // |A⁺| ≈ 2^-k·|A0⁺| is beyond f64 for k ≲ -1020.
                Err(e) => {
                    assert!(k < -1000, "k = {k}: {e}");
                    assert_eq!(e, PinvError::Overflow);
                }
            }
        }
    }

    #[test]
    fn tiny_kept_singular_value_overflows_cleanly() {
        // σ = (1e-300, 1e-310): both kept by the default rule (ratio 1e-10),
        // and 1/σ_2 = 1e310 is beyond f64.
        let a = mat![[1e-300, 0.0], [0.0, 1e-310]];
        assert_eq!(
            pinv(a.as_ref(), Tolerance::Default).unwrap_err(),
            PinvError::Overflow
        );
        assert_eq!(
            numerical_rank(a.as_ref(), Tolerance::Default).unwrap().rank,
            2
        );
        // Dropping σ_2 gives a representable pseudo-inverse.
        let (p, info) = pinv(a.as_ref(), Tolerance::Relative(1e-5)).unwrap();
        assert_eq!(info.rank, 1);
        assert!(rel_close(p[(0, 0)], 1e300, 1e-15));
        assert_eq!((p[(0, 1)], p[(1, 0)], p[(1, 1)]), (0.0, 0.0, 0.0));
    }

    #[test]
    fn strided_views_work() {
        // Transposed and sub-matrix views (non-unit strides) in and out.
        let big = Mat::from_fn(9, 8, |i, j| ((i * 8 + j) as f64 * 0.91).cos());
        let a = big.as_ref().submatrix(1, 2, 5, 4).transpose(); // 4×5, row-major
        let a_owned = a.to_owned();
        let (p_ref, info_ref) = pinv(a_owned.as_ref(), Tolerance::Default).unwrap();
        let mut out_big = Mat::<f64>::zeros(7, 9);
        let par = Par::Seq;
        let mut buf = stack_for(pinv_scratch(4, 5, par));
        let out = out_big.as_mut().submatrix_mut(1, 2, 5, 4);
        let info = pinv_into(out, a, Tolerance::Default, par, MemStack::new(&mut buf)).unwrap();
        assert_eq!(info.rank, info_ref.rank);
        for i in 0..5 {
            for j in 0..4 {
                assert!((out_big[(1 + i, 2 + j)] - p_ref[(i, j)]).abs() <= 1e-13);
            }
        }
    }

    #[test]
    fn owned_workspace_matches_free_functions_and_grows() {
        let mut ws = Pinv::new(6, 6, Par::Seq);
        assert_eq!(ws.par(), Par::Seq);
        let a = Mat::from_fn(6, 4, |i, j| ((i * 4 + j) as f64 * 0.53).sin());
        let (p, info) = ws.pinv(a.as_ref(), Tolerance::Default).unwrap();
        let (q, info_q) = pinv(a.as_ref(), Tolerance::Default).unwrap();
        assert_eq!(info, info_q);
        assert!((&p - &q).norm_max() <= 1e-13);
        assert_eq!(
            ws.numerical_rank(a.as_ref(), Tolerance::Default).unwrap(),
            info
        );
        let mut s = [0.0; 4];
        ws.singular_values_into(a.as_ref(), &mut s).unwrap();
        assert_eq!(s.to_vec(), singular_values(a.as_ref()).unwrap());
        // Beyond the initial shape: grows instead of failing.
        let b = Mat::from_fn(30, 12, |i, j| ((i * 12 + j) as f64 * 0.17).cos());
        let (p, _) = ws.pinv(b.as_ref(), Tolerance::Default).unwrap();
        let (q, _) = pinv(b.as_ref(), Tolerance::Default).unwrap();
        assert!((&p - &q).norm_max() <= 1e-12);
        assert!(format!("{ws:?}").starts_with("Pinv"));
    }

    #[test]
    fn errors_display() {
        let e = PinvError::NonFinite { row: 1, col: 2 };
        assert_eq!(e.to_string(), "non-finite matrix entry at (1, 2)");
        let e = PinvError::ShapeMismatch {
            what: "x",
            expected: (1, 2),
            got: (3, 4),
        };
        assert_eq!(e.to_string(), "x: expected shape (1, 2), got (3, 4)");
    }
}
