//! [`Signal`]: one recorded signal of a trajectory (samples × channels), shared and immutable.

use std::fmt;
use std::sync::Arc;

use faer::{Mat, MatRef};

/// Column-major storage of a [`Signal`]: an owned vector, or a buffer that belongs to someone
/// else (a numpy array kept alive by the Python package), read without a copy.
pub trait SignalBuffer: Send + Sync {
    /// The entries, column by column.
    fn as_slice(&self) -> &[f64];
}

impl SignalBuffer for Vec<f64> {
    fn as_slice(&self) -> &[f64] {
        self
    }
}

/// A `samples × channels` matrix of recorded values (row k is time step k + 1), stored column by
/// column so that each channel is one contiguous slice — the layout the Hankel matrices are
/// copied from. Cloning shares the storage.
#[derive(Clone)]
pub struct Signal {
    buf: Arc<dyn SignalBuffer>,
    nrows: usize,
    ncols: usize,
}

impl Signal {
    /// A signal over `buf`, which holds `nrows × ncols` entries column by column; `None` when the
    /// lengths disagree.
    pub fn from_buffer(buf: Arc<dyn SignalBuffer>, nrows: usize, ncols: usize) -> Option<Signal> {
        (nrows.checked_mul(ncols) == Some(buf.as_slice().len())).then_some(Signal {
            buf,
            nrows,
            ncols,
        })
    }

    /// A copy of `m`.
    pub fn from_mat(m: MatRef<'_, f64>) -> Signal {
        let mut v = Vec::with_capacity(m.nrows() * m.ncols());
        for j in 0..m.ncols() {
            v.extend(m.col(j).iter().copied());
        }
        Signal {
            buf: Arc::new(v),
            nrows: m.nrows(),
            ncols: m.ncols(),
        }
    }

    /// Time steps (rows).
    pub fn nrows(&self) -> usize {
        self.nrows
    }

    /// Channels (columns).
    pub fn ncols(&self) -> usize {
        self.ncols
    }

    /// (time steps, channels).
    pub fn shape(&self) -> (usize, usize) {
        (self.nrows, self.ncols)
    }

    /// A view as a column-major matrix.
    pub fn as_ref(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(self.buf.as_slice(), self.nrows, self.ncols)
    }

    /// Channel `j`, all time steps.
    pub fn col_as_slice(&self, j: usize) -> &[f64] {
        &self.buf.as_slice()[j * self.nrows..(j + 1) * self.nrows]
    }

    /// An owned copy as a matrix.
    pub fn to_mat(&self) -> Mat<f64> {
        self.as_ref().to_owned()
    }
}

impl From<Mat<f64>> for Signal {
    fn from(m: Mat<f64>) -> Signal {
        Signal::from_mat(m.as_ref())
    }
}

impl From<MatRef<'_, f64>> for Signal {
    fn from(m: MatRef<'_, f64>) -> Signal {
        Signal::from_mat(m)
    }
}

impl std::ops::Index<(usize, usize)> for Signal {
    type Output = f64;
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        assert!(i < self.nrows && j < self.ncols, "index out of bounds");
        &self.buf.as_slice()[j * self.nrows + i]
    }
}

impl fmt::Debug for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&self.as_ref(), f)
    }
}

impl PartialEq for Signal {
    fn eq(&self, other: &Signal) -> bool {
        self.as_ref() == other.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_signal_is_its_matrix_column_by_column() {
        let m = Mat::from_fn(3, 2, |i, j| (10 * i + j) as f64);
        let s = Signal::from(m.clone());
        assert_eq!((s.nrows(), s.ncols()), (3, 2));
        assert_eq!(s.col_as_slice(1), &[1.0, 11.0, 21.0]);
        assert_eq!(s[(2, 0)], 20.0);
        assert_eq!(s.as_ref(), m.as_ref());
        assert_eq!(s.to_mat(), m);
        let shared = Signal::from_buffer(Arc::new(vec![1.0, 2.0, 3.0, 4.0]), 2, 2).unwrap();
        assert_eq!(shared.as_ref(), faer::mat![[1.0, 3.0], [2.0, 4.0]].as_ref());
        assert!(Signal::from_buffer(Arc::new(vec![1.0; 3]), 2, 2).is_none());
    }
}
