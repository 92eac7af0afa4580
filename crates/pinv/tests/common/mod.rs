//! Random test matrices and norms shared by the integration tests.
#![allow(dead_code)]

use faer::{Mat, MatRef};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Entries uniform in [-1, 1].
pub fn uniform(rows: usize, cols: usize, rng: &mut ChaCha8Rng) -> Mat<f64> {
    Mat::from_fn(rows, cols, |_, _| rng.random_range(-1.0..=1.0))
}

/// `X·Y` with `X` rows×r and `Y` r×cols uniform: rank exactly `r` with
/// probability 1 (`r ≤ min(rows, cols)`), up to the rounding of the product.
pub fn low_rank(rows: usize, cols: usize, r: usize, rng: &mut ChaCha8Rng) -> Mat<f64> {
    let x = uniform(rows, r, rng);
    let y = uniform(r, cols, rng);
    &x * &y
}

/// Scaled variants of a test matrix: `10^exp · A · D`, with `D` the identity or,
/// if `col_scaling`, a diagonal of `10^u`, `u` uniform in [-3, 3] per column.
/// Column scaling raises κ by up to 1e6 and leaves the rank unchanged.
pub fn scaled(a: &Mat<f64>, exp: i32, col_scaling: bool, rng: &mut ChaCha8Rng) -> Mat<f64> {
    let d: Vec<f64> = (0..a.ncols())
        .map(|_| {
            if col_scaling {
                10f64.powf(rng.random_range(-3.0..=3.0))
            } else {
                1.0
            }
        })
        .collect();
    let c = 10f64.powi(exp);
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| c * a[(i, j)] * d[j])
}

/// Frobenius norm, computed with scaling so that it neither overflows nor
/// underflows for entries anywhere in the f64 range.
pub fn fro(a: MatRef<'_, f64>) -> f64 {
    let amax = a.norm_max();
    if amax == 0.0 || !amax.is_finite() {
        return amax;
    }
    let mut sum = 0.0;
    for j in 0..a.ncols() {
        for &x in a.col(j).iter() {
            let y = x / amax;
            sum += y * y;
        }
    }
    amax * sum.sqrt()
}

pub fn dot(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for (x, y) in a.col(j).iter().zip(b.col(j).iter()) {
            s += x * y;
        }
    }
    s
}
