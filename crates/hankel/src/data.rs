//! Block Hankel matrices of one or many trajectories (eq. 2.3), built transposed.

use ddgame_game::Trajectory;
use faer::reborrow::*;
use faer::{Mat, MatMut, MatRef};

/// Number of columns of the mosaic H_L(w^1, …, w^S): Σ_s max(0, len_s − L + 1).
pub fn columns(data: &[Trajectory], depth: usize) -> usize {
    data.iter()
        .map(|w| (w.len() + 1).saturating_sub(depth))
        .sum()
}

/// Order of the rows of a depth-L data matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowLayout {
    /// col(U_p, Y_p, U_f, Y_f) for a split at T_ini: the predictor layout (paper, §3).
    PastFuture {
        /// T_ini.
        t_ini: usize,
    },
    /// col(U_f, U_p, Y_p, Y_f) for a split at `past`: the layout of PO-MOESP, whose LQ factor
    /// holds the future outputs' projection on the past with the future inputs removed.
    FutureInputsFirst {
        /// The past's length.
        past: usize,
    },
    /// All inputs, then the outputs from time `skip` on: col(U_b, U_p, U_f, Y_p, Y_f) with the
    /// first `skip` input blocks as instruments (their outputs are left out).
    Instruments {
        /// Input blocks before the window.
        skip: usize,
    },
}

impl RowLayout {
    /// The rows, block by block: (input?, time offsets) in order.
    fn blocks(self, depth: usize) -> Vec<(bool, std::ops::Range<usize>)> {
        match self {
            RowLayout::PastFuture { t_ini } => {
                let t = t_ini.min(depth);
                vec![
                    (true, 0..t),
                    (false, 0..t),
                    (true, t..depth),
                    (false, t..depth),
                ]
            }
            RowLayout::FutureInputsFirst { past } => {
                let s = past.min(depth);
                vec![
                    (true, s..depth),
                    (true, 0..s),
                    (false, 0..s),
                    (false, s..depth),
                ]
            }
            RowLayout::Instruments { skip } => {
                vec![(true, 0..depth), (false, skip.min(depth)..depth)]
            }
        }
    }
}

/// H_Lᵀ of the mosaic of `data`, columns in `layout` order (rows of H_L become columns).
///
/// The transpose puts one time window per row, so every column is a contiguous slice of one
/// signal: one copy of the data, which the QR that follows overwrites in place.
/// Cost: columns × (m + p)L copies; allocates that one matrix.
pub fn hankel_transposed(data: &[Trajectory], depth: usize, layout: RowLayout) -> Mat<f64> {
    let (c, n) = hankel_shape(data, depth, layout);
    let mut xt = Mat::<f64>::zeros(c, n);
    fill_hankel_transposed(data, depth, layout, xt.as_mut());
    xt
}

/// [`hankel_transposed`], refused before anything is allocated when it would hold more than
/// `max_elements` entries (the budget `RankOptions::max_elements`, `--max-elements`).
pub(crate) fn hankel_transposed_within(
    data: &[Trajectory],
    depth: usize,
    layout: RowLayout,
    max_elements: usize,
) -> Result<Mat<f64>, crate::HankelError> {
    let (c, n) = hankel_shape(data, depth, layout);
    crate::rank::admit(max_elements, &format!("data matrix at L = {depth}"), c, n)?;
    Ok(hankel_transposed(data, depth, layout))
}

/// Rows and columns of H_Lᵀ: (columns of H_L, its rows in `layout`).
fn hankel_shape(data: &[Trajectory], depth: usize, layout: RowLayout) -> (usize, usize) {
    let (m, p) = (data[0].u.ncols(), data[0].y.ncols());
    let rows = layout
        .blocks(depth)
        .iter()
        .map(|(is_u, t)| t.len() * if *is_u { m } else { p })
        .sum();
    (columns(data, depth), rows)
}

/// Writes H_Lᵀ into `xt` (shaped by [`hankel_shape`]).
fn fill_hankel_transposed(
    data: &[Trajectory],
    depth: usize,
    layout: RowLayout,
    mut xt: MatMut<'_, f64>,
) {
    let m = data[0].u.ncols();
    let p = data[0].y.ncols();
    // (signal is an input?, component, time offset k within the window) for each column.
    let mut order = Vec::with_capacity((m + p) * depth);
    for (is_u, times) in layout.blocks(depth) {
        let width = if is_u { m } else { p };
        for k in times {
            order.extend((0..width).map(|j| (is_u, j, k)));
        }
    }
    for (col, &(is_u, comp, k)) in order.iter().enumerate() {
        let dst = column_mut(xt.rb_mut(), col);
        let mut at = 0;
        for w in data {
            let len = (w.len() + 1).saturating_sub(depth);
            if len == 0 {
                continue;
            }
            let src = if is_u {
                w.u.col_as_slice(comp)
            } else {
                w.y.col_as_slice(comp)
            };
            dst[at..at + len].copy_from_slice(&src[k..k + len]);
            at += len;
        }
    }
}

/// A zeroed column-major matrix for the data layer's largest, short-lived matrix, mapped on its
/// own with transparent huge pages asked for (Linux) once it spans [`HUGE_FROM`] bytes or
/// more, and an ordinary [`Mat`] otherwise or wherever the mapping is refused.
///
/// Why: a fresh 4 KiB page costs a page fault at its first touch and its release at exit, about
/// 3 µs in all on the machine of docs/benchmarks.md, and the depth-L data matrix is the largest
/// block of fresh memory of a command (182 pages at T_max = 50, 318 at T_max = 100). One 2 MiB
/// page is one fault and one zeroing (measured there in C: 182 pages touched in 600 µs with
/// 4 KiB pages, 145 µs with a huge page). Where no huge page is free, the kernel falls back to
/// 4 KiB pages; nothing else changes.
pub(crate) enum DataMatrix {
    Heap(Mat<f64>),
    /// The mapping, the offset of the first entry in it (its first 2 MiB boundary), and the
    /// shape.
    Mapped {
        map: memmap2::MmapMut,
        offset: usize,
        nrows: usize,
        ncols: usize,
    },
}

/// Size of a transparent huge page on x86-64 and aarch64 with 4 KiB base pages.
const HUGE_PAGE: usize = 2 << 20;

/// Smallest matrix, in bytes, mapped on its own (64 pages: beyond about 40 the huge page was
/// the faster in the measurement above).
const HUGE_FROM: usize = 256 << 10;

impl DataMatrix {
    /// A nrows × ncols matrix of zeros.
    pub(crate) fn zeros(nrows: usize, ncols: usize) -> DataMatrix {
        nrows
            .checked_mul(ncols)
            .and_then(|n| n.checked_mul(size_of::<f64>()))
            .filter(|&bytes| bytes >= HUGE_FROM)
            .and_then(map_huge)
            .map(|(map, offset)| DataMatrix::Mapped {
                map,
                offset,
                nrows,
                ncols,
            })
            .unwrap_or_else(|| DataMatrix::Heap(Mat::zeros(nrows, ncols)))
    }

    /// [`hankel_transposed`] in a [`DataMatrix`], for the factorizations that work in place.
    pub(crate) fn hankel_transposed(
        data: &[Trajectory],
        depth: usize,
        layout: RowLayout,
    ) -> DataMatrix {
        let (c, n) = hankel_shape(data, depth, layout);
        let mut xt = DataMatrix::zeros(c, n);
        fill_hankel_transposed(data, depth, layout, xt.as_mut());
        xt
    }

    pub(crate) fn as_ref(&self) -> MatRef<'_, f64> {
        match self {
            DataMatrix::Heap(m) => m.as_ref(),
            &DataMatrix::Mapped {
                ref map,
                offset,
                nrows,
                ncols,
            } => {
                let bytes = &map[offset..offset + nrows * ncols * size_of::<f64>()];
                MatRef::from_column_major_slice(bytemuck::cast_slice(bytes), nrows, ncols)
            }
        }
    }

    pub(crate) fn as_mut(&mut self) -> MatMut<'_, f64> {
        match self {
            DataMatrix::Heap(m) => m.as_mut(),
            &mut DataMatrix::Mapped {
                ref mut map,
                offset,
                nrows,
                ncols,
            } => {
                let bytes = &mut map[offset..offset + nrows * ncols * size_of::<f64>()];
                MatMut::from_column_major_slice_mut(bytemuck::cast_slice_mut(bytes), nrows, ncols)
            }
        }
    }
}

/// Column `c` of a matrix whose columns are contiguous (every column of a `Mat`).
pub(crate) fn column(a: MatRef<'_, f64>, c: usize) -> &[f64] {
    a.col(c)
        .try_as_col_major()
        .expect("contiguous column")
        .as_slice()
}

/// Column `c` of a matrix whose columns are contiguous, mutable.
pub(crate) fn column_mut(a: MatMut<'_, f64>, c: usize) -> &mut [f64] {
    a.col_mut(c)
        .try_as_col_major_mut()
        .expect("contiguous column")
        .as_slice_mut()
}

/// An anonymous mapping of `bytes` from a 2 MiB boundary (the offset returned), with huge
/// pages asked for; `None` where that is not available (then the caller uses the heap).
#[cfg(target_os = "linux")]
fn map_huge(bytes: usize) -> Option<(memmap2::MmapMut, usize)> {
    // Whole huge pages from a 2 MiB boundary, and room to reach that boundary: pages of the
    // mapping never touched cost nothing.
    let map = memmap2::MmapOptions::new()
        .len(
            bytes
                .checked_next_multiple_of(HUGE_PAGE)?
                .checked_add(HUGE_PAGE)?,
        )
        .map_anon()
        .ok()?;
    map.advise(memmap2::Advice::HugePage).ok()?;
    let offset = (map.as_ptr() as usize).next_multiple_of(HUGE_PAGE) - map.as_ptr() as usize;
    Some((map, offset))
}

#[cfg(not(target_os = "linux"))]
fn map_huge(_bytes: usize) -> Option<(memmap2::MmapMut, usize)> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj(len: usize, m: usize, p: usize, base: f64) -> Trajectory {
        Trajectory::new(
            Mat::from_fn(len, m, |k, j| base + (k * 10 + j) as f64),
            Mat::from_fn(len, p, |k, j| -(base + (k * 10 + j) as f64)),
        )
    }

    #[test]
    fn mosaic_skips_short_trajectories_and_orders_rows() {
        let data = vec![
            traj(5, 1, 1, 0.0),
            traj(2, 1, 1, 100.0),
            traj(4, 1, 1, 1000.0),
        ];
        // 3 windows of the first trajectory, none of the second (too short), 2 of the third.
        assert_eq!(columns(&data, 3), 5);
        let xt = hankel_transposed(&data, 3, RowLayout::PastFuture { t_ini: 1 });
        assert_eq!(xt.shape(), (5, 6));
        // Row order: u_0 | y_0 | u_1 u_2 | y_1 y_2; window j of trajectory 1 starts at time j.
        for j in 0..3 {
            assert_eq!(xt[(j, 0)], (10 * j) as f64);
            assert_eq!(xt[(j, 1)], -((10 * j) as f64));
            assert_eq!(xt[(j, 2)], (10 * (j + 1)) as f64);
            assert_eq!(xt[(j, 3)], (10 * (j + 2)) as f64);
            assert_eq!(xt[(j, 5)], -((10 * (j + 2)) as f64));
        }
        assert_eq!(xt[(3, 0)], 1000.0);
        assert_eq!(xt[(4, 3)], 1030.0);
    }

    #[test]
    fn data_matrix_is_zeroed_and_holds_the_hankel_matrix_on_either_memory() {
        // 300 windows of depth 40 with m = p = 1: 300 × 80 f64 = 187.5 KiB, below HUGE_FROM;
        // 1000 windows: 625 KiB, above it.
        for len in [339, 1039] {
            let data = vec![traj(len, 1, 1, 0.5)];
            let layout = RowLayout::PastFuture { t_ini: 3 };
            let (c, n) = hankel_shape(&data, 40, layout);
            let zeros = DataMatrix::zeros(c, n);
            assert!(zeros.as_ref().norm_max() == 0.0);
            let mapped = c * n * size_of::<f64>() >= HUGE_FROM;
            assert_eq!(
                matches!(zeros, DataMatrix::Mapped { .. }),
                mapped && cfg!(target_os = "linux"),
                "{len} samples"
            );
            let xt = DataMatrix::hankel_transposed(&data, 40, layout);
            assert_eq!(xt.as_ref(), hankel_transposed(&data, 40, layout).as_ref());
            if let DataMatrix::Mapped { map, offset, .. } = &xt {
                assert_eq!((map.as_ptr() as usize + offset) % HUGE_PAGE, 0);
                assert!(offset + c * n * size_of::<f64>() <= map.len());
            }
        }
    }
}
