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
    /// singular.
    pub fn invert(&mut self, h: MatRef<'_, f64>) -> f64 {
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
        let kappa = norm_1(h) * norm_1(self.inv.as_ref());
        if kappa.is_nan() {
            f64::INFINITY
        } else {
            kappa
        }
    }

    /// The inverse computed by the last [`StageInverse::invert`].
    pub fn inverse(&self) -> MatRef<'_, f64> {
        self.inv.as_ref()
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
