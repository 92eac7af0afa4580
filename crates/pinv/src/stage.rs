//! The m × m stage matrix of a game: inverted once with its condition number, and each
//! player's own diagonal block tested for positive definiteness.

use std::ops::Range;

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor as cholesky;
use faer::linalg::lu::partial_pivoting as lu;
use faer::{Mat, MatRef, Par};

/// Buffers for inverting a small square matrix H (the H̃_t of Algorithm 1, or H̄ of the
/// known-dynamics recursion) and judging it, sized once; no call allocates.
///
/// faer's partial-pivoting LU never reports a singular matrix, so [`StageInverse::invert`]
/// returns the 1-norm condition number κ₁ = ‖H‖₁‖H^{-1}‖₁ of the explicit inverse for the
/// caller to judge: +∞ when H is singular (the inverse is not finite). Cost: O(m³).
pub struct StageInverse {
    lu: Mat<f64>,
    inv: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
}

impl StageInverse {
    /// Buffers for m × m matrices.
    pub fn new(m: usize) -> StageInverse {
        let mem = MemBuffer::new(StackReq::any_of(&[
            lu::factor::lu_in_place_scratch::<usize, f64>(m, m, Par::Seq, Default::default()),
            lu::inverse::inverse_scratch::<usize, f64>(m, Par::Seq),
            cholesky::cholesky_in_place_scratch::<f64>(m, Par::Seq, Default::default()),
        ]));
        StageInverse {
            lu: Mat::zeros(m, m),
            inv: Mat::zeros(m, m),
            perm: vec![0; m],
            perm_inv: vec![0; m],
            mem,
        }
    }

    /// Whether the diagonal block `range × range` of `h` is positive definite (Cholesky). A 1 × 1
    /// block is tested directly, finite and > 0, which is what the Cholesky factorization decides
    /// for it, without faer's set-up that costs more than the test.
    pub fn block_is_positive_definite(&mut self, h: MatRef<'_, f64>, range: Range<usize>) -> bool {
        if range.len() == 1 {
            let d = h[(range.start, range.start)];
            return d > 0.0 && d.is_finite();
        }
        self.cholesky_succeeds(h, range)
    }

    fn cholesky_succeeds(&mut self, h: MatRef<'_, f64>, range: Range<usize>) -> bool {
        let k = range.len();
        let mut block = self.lu.get_mut(..k, ..k);
        block.copy_from(h.get(range.clone(), range));
        let stack = MemStack::new(&mut self.mem);
        cholesky::cholesky_in_place(
            block,
            Default::default(),
            Par::Seq,
            stack,
            Default::default(),
        )
        .is_ok()
    }

    /// H^{-1} into the buffer read by [`StageInverse::inverse`]; returns κ₁(H), +∞ when H is
    /// singular. Up to [`SMALL`] rows by [`invert_small`], beyond by faer's LU.
    pub fn invert(&mut self, h: MatRef<'_, f64>) -> f64 {
        if h.nrows() <= SMALL {
            invert_small(h, self.inv.as_mut());
        } else {
            self.invert_by_faer(h);
        }
        let kappa = norm_1(h) * norm_1(self.inv.as_ref());
        if kappa.is_nan() {
            f64::INFINITY
        } else {
            kappa
        }
    }

    fn invert_by_faer(&mut self, h: MatRef<'_, f64>) {
        self.lu.copy_from(h);
        let stack = MemStack::new(&mut self.mem);
        let (_, perm) = lu::factor::lu_in_place(
            self.lu.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            stack,
            Default::default(),
        );
        let stack = MemStack::new(&mut self.mem);
        lu::inverse::inverse(
            self.inv.as_mut(),
            self.lu.as_ref(),
            self.lu.as_ref(),
            perm,
            Par::Seq,
            stack,
        );
    }

    /// The inverse computed by the last [`StageInverse::invert`].
    pub fn inverse(&self) -> MatRef<'_, f64> {
        self.inv.as_ref()
    }
}

/// Largest m inverted by [`invert_small`]. faer's LU and inverse cost about 3300 instructions
/// on a 2 × 2 matrix, most of it set-up (callgrind, `kernels backward-20-1t`); every stage of
/// Algorithm 1 inverts one H̃_t.
const SMALL: usize = 8;

/// H^{-1} (m ≤ [`SMALL`]) by the LU factorization with partial pivoting that faer computes
/// (at each step the row of largest magnitude in the pivot column), then the m unit vectors
/// solved through it: O(m³) flops on the stack, no set-up, no allocation. A zero pivot leaves
/// infinities or NaN in the inverse, which the caller's κ₁ turns into +∞.
fn invert_small(h: MatRef<'_, f64>, mut inv: faer::MatMut<'_, f64>) {
    let m = h.nrows();
    debug_assert!(m <= SMALL && h.ncols() == m && inv.nrows() == m && inv.ncols() == m);
    // a[r][c]: L below the diagonal (unit diagonal implied) and U on and above it, of P H.
    let mut a = [[0.0; SMALL]; SMALL];
    let mut perm = [0usize; SMALL];
    for (r, row) in a.iter_mut().enumerate().take(m) {
        perm[r] = r;
        for (c, v) in row.iter_mut().enumerate().take(m) {
            *v = h[(r, c)];
        }
    }
    for k in 0..m {
        let mut pivot = k;
        for r in k + 1..m {
            if a[r][k].abs() > a[pivot][k].abs() {
                pivot = r;
            }
        }
        a.swap(k, pivot);
        perm.swap(k, pivot);
        let (top, rest) = a.split_at_mut(k + 1);
        let pivot_row = &top[k];
        for row in rest.iter_mut().take(m - k - 1) {
            let l = row[k] / pivot_row[k];
            row[k] = l;
            for c in k + 1..m {
                row[c] -= l * pivot_row[c];
            }
        }
    }
    // Column j of H^{-1} solves L U x = P e_j.
    for j in 0..m {
        let mut x = [0.0; SMALL];
        for r in 0..m {
            let mut s = if perm[r] == j { 1.0 } else { 0.0 };
            for c in 0..r {
                s -= a[r][c] * x[c];
            }
            x[r] = s;
        }
        for r in (0..m).rev() {
            let mut s = x[r];
            for c in r + 1..m {
                s -= a[r][c] * x[c];
            }
            x[r] = s / a[r][r];
        }
        for (r, &v) in x.iter().enumerate().take(m) {
            inv[(r, j)] = v;
        }
    }
}

/// ‖A‖₁, the largest column sum; NaN when any entry is NaN (f64::max would drop it).
fn norm_1(a: MatRef<'_, f64>) -> f64 {
    (0..a.ncols())
        .map(|c| a.col(c).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, |acc, s| {
            if acc.is_nan() || s.is_nan() {
                f64::NAN
            } else {
                acc.max(s)
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_condition_and_blocks() {
        let h = Mat::from_fn(2, 2, |i, j| [[2.0, 1.0], [1.0, 3.0]][i][j]);
        let mut s = StageInverse::new(2);
        let kappa = s.invert(h.as_ref());
        let id = &h * s.inverse();
        assert!((&id - Mat::<f64>::identity(2, 2)).norm_max() < 1e-15);
        // ‖H‖₁ = 4, ‖H^{-1}‖₁ = (1 + 3)/5.
        assert!((kappa - 4.0 * 0.8).abs() < 1e-14);
        assert!(s.block_is_positive_definite(h.as_ref(), 0..2));
        let singular = Mat::from_fn(2, 2, |i, j| [[1.0, 2.0], [2.0, 4.0]][i][j]);
        assert_eq!(s.invert(singular.as_ref()), f64::INFINITY);
        let indefinite = Mat::from_fn(2, 2, |i, j| [[1.0, 0.0], [0.0, -1.0]][i][j]);
        assert!(s.block_is_positive_definite(indefinite.as_ref(), 0..1));
        assert!(!s.block_is_positive_definite(indefinite.as_ref(), 1..2));
    }

    /// The small path against faer's LU, on random matrices of every size it takes (and
    /// graded ones, κ up to about 1e12), and both against the definition: ‖H H^{-1} − I‖_max ≤
    /// 8·m·ε·κ₁(H), the bound of an LU with partial pivoting (growth is at most 2^{m−1} ≤ 128
    /// here and far smaller in practice); the two inverses agree to 8·m·ε·κ₁ relative to
    /// ‖H^{-1}‖_max, and so do their κ₁. A matrix with a zero column, and one with two equal
    /// rows, are singular for both.
    #[test]
    fn small_inverse_agrees_with_faer_lu() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for m in 1..=SMALL {
            for trial in 0..200 {
                let grade = if trial % 2 == 0 { 0.0 } else { 12.0 / m as f64 };
                let h = Mat::from_fn(m, m, |_, j| {
                    rng.random_range(-1.0..1.0) * 10f64.powf(-grade * j as f64)
                });
                let mut small = StageInverse::new(m);
                let kappa = small.invert(h.as_ref());
                let mut faer_lu = StageInverse::new(m);
                faer_lu.invert_by_faer(h.as_ref());
                let reference = faer_lu.inverse();
                let kappa_ref = norm_1(h.as_ref()) * norm_1(reference);
                let tol = 8.0 * m as f64 * f64::EPSILON * kappa_ref;
                let id = &h * small.inverse();
                let residual = (&id - Mat::<f64>::identity(m, m)).norm_max();
                assert!(residual <= tol, "m = {m}: residual {residual:e} > {tol:e}");
                let gap = (small.inverse() - reference).norm_max() / reference.norm_max();
                assert!(gap <= tol, "m = {m}: gap {gap:e} > {tol:e}");
                assert!((kappa - kappa_ref).abs() <= tol * kappa_ref, "m = {m}");
            }
            if m > 1 {
                let mut s = StageInverse::new(m);
                let zero_column = Mat::from_fn(m, m, |i, j| {
                    if j == 1 {
                        0.0
                    } else {
                        (i + 2 * j) as f64 + 1.0
                    }
                });
                assert_eq!(s.invert(zero_column.as_ref()), f64::INFINITY, "m = {m}");
                let equal_rows =
                    Mat::from_fn(m, m, |i, j| (i.max(1) * (j + 1)) as f64 + (j * j) as f64);
                assert_eq!(s.invert(equal_rows.as_ref()), f64::INFINITY, "m = {m}");
            }
        }
        // Above SMALL faer's LU still runs.
        let m = SMALL + 1;
        let h = Mat::from_fn(m, m, |i, j| {
            if i == j {
                2.0
            } else {
                1.0 / (1 + i + j) as f64
            }
        });
        let mut s = StageInverse::new(m);
        assert!(s.invert(h.as_ref()).is_finite());
        let id = &h * s.inverse();
        assert!((&id - Mat::<f64>::identity(m, m)).norm_max() < 1e-14);
    }

    #[test]
    fn one_by_one_test_decides_as_cholesky_does() {
        let mut s = StageInverse::new(1);
        let values = [
            1.0,
            1e-300,
            f64::MIN_POSITIVE / 4.0,
            0.0,
            -0.0,
            -1e-300,
            -2.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for v in values {
            let h = Mat::from_fn(1, 1, |_, _| v);
            assert_eq!(
                s.block_is_positive_definite(h.as_ref(), 0..1),
                s.cholesky_succeeds(h.as_ref(), 0..1),
                "entry {v:e}"
            );
        }
    }
}
