//! Eigenvalues and singular values of the sweep's small matrices (d_0 × d_0 and m_i × d_0).
//!
//! faer's convenience methods run on its global parallelism, which is all of rayon's threads by
//! default; these matrices are a few rows wide and are factored one per horizon while the
//! horizons already run side by side on the workers, so here faer runs on one thread, with the
//! same algorithms (the same bits).

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::linalg::svd::{self, ComputeSvdVectors};
use faer::{Mat, MatRef, Par};

/// max |λ| over the eigenvalues of the square `a` (0 when it is empty), NaN where the EVD fails.
/// Allocates the eigenvalues and faer's scratch.
pub(crate) fn spectral_radius(a: Mat<f64>) -> f64 {
    let n = a.nrows();
    if n == 0 {
        return 0.0;
    }
    let (mut re, mut im) = (Diag::<f64>::zeros(n), Diag::<f64>::zeros(n));
    let no = ComputeEigenvectors::No;
    let mut mem = MemBuffer::new(evd::evd_scratch::<f64>(
        n,
        no,
        no,
        Par::Seq,
        Default::default(),
    ));
    let stack = MemStack::new(&mut mem);
    let found = evd::evd_real(
        a.as_ref(),
        re.as_mut(),
        im.as_mut(),
        None,
        None,
        Par::Seq,
        stack,
        Default::default(),
    );
    match found {
        Ok(()) => (0..n).map(|j| re[j].hypot(im[j])).fold(0.0, f64::max),
        Err(_) => f64::NAN,
    }
}

/// σ_max(a), NaN where the SVD fails or `a` is empty. Allocates the singular values and
/// faer's scratch.
pub(crate) fn largest_singular_value(a: MatRef<'_, f64>) -> f64 {
    let (m, n) = a.shape();
    let mut s = Diag::<f64>::zeros(m.min(n));
    let no = ComputeSvdVectors::No;
    let mut mem = MemBuffer::new(svd::svd_scratch::<f64>(
        m,
        n,
        no,
        no,
        Par::Seq,
        Default::default(),
    ));
    let stack = MemStack::new(&mut mem);
    match svd::svd(
        a,
        s.as_mut(),
        None,
        None,
        Par::Seq,
        stack,
        Default::default(),
    ) {
        Ok(()) if m.min(n) > 0 => s[0],
        _ => f64::NAN,
    }
}
