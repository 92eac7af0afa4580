//! Offline data read from files: CSV and numpy `.npy`.

use std::path::Path;

use faer::Mat;

use crate::problem::ColumnsSpec;
use crate::GameError;

/// A data file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataFile {
    Csv,
    Npy,
}

/// Reads a whole CSV file as a matrix (one row per time step).
pub fn read_csv(path: &Path, name: &str) -> Result<(Mat<f64>, Option<Vec<String>>), GameError> {
    Err(GameError::DataFile {
        file: name.into(),
        row: None,
        column: None,
        message: format!("CSV reading of {} is not available", path.display()),
    })
}

/// Reads a 2-D f64 `.npy` array.
pub fn read_npy(path: &Path, name: &str) -> Result<Mat<f64>, GameError> {
    Err(GameError::DataFile {
        file: name.into(),
        row: None,
        column: None,
        message: format!(".npy reading of {} is not available", path.display()),
    })
}

pub(crate) fn read_matrix(path: &Path, name: &str, _ncols: usize) -> Result<Mat<f64>, GameError> {
    read_npy(path, name)
}

pub(crate) fn read_columns(
    path: &Path,
    name: &str,
    _u: &ColumnsSpec,
    _y: &ColumnsSpec,
    _m: usize,
    _p: usize,
) -> Result<(Mat<f64>, Mat<f64>), GameError> {
    read_npy(path, name).map(|a| (a.clone(), a))
}
