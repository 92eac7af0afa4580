//! Matrices as lists of rows, the layout of the problem file and of every result.

use faer::{Mat, MatRef};

/// A matrix as a list of rows: the plain serde form of every matrix ddgame reads or writes.
pub type Rows = Vec<Vec<f64>>;

/// Copies a matrix into a list of rows.
pub fn mat_to_rows(m: MatRef<'_, f64>) -> Rows {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// Builds a matrix from rows of equal length `ncols` (the caller has checked the lengths).
pub fn mat_from_rows(rows: &[Vec<f64>], ncols: usize) -> Mat<f64> {
    Mat::from_fn(rows.len(), ncols, |i, j| rows[i][j])
}
