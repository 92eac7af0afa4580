//! Block Hankel matrices of one or many trajectories (eq. 2.3), built transposed.

use ddgame_game::Trajectory;
use faer::Mat;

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
}

/// H_Lᵀ of the mosaic of `data`, columns in `layout` order (rows of H_L become columns).
///
/// The transpose puts one time window per row, so every column is a contiguous slice of one
/// signal: one copy of the data, which the QR that follows overwrites in place.
/// Cost: columns × (m + p)L copies; allocates that one matrix.
pub fn hankel_transposed(data: &[Trajectory], depth: usize, layout: RowLayout) -> Mat<f64> {
    let RowLayout::PastFuture { t_ini } = layout;
    let m = data[0].u.ncols();
    let p = data[0].y.ncols();
    let c = columns(data, depth);
    let mut xt = Mat::<f64>::zeros(c, (m + p) * depth);
    // (signal is an input?, component, time offset k within the window) for each column.
    let t_f = depth.saturating_sub(t_ini);
    let mut order = Vec::with_capacity((m + p) * depth);
    for k in 0..t_ini.min(depth) {
        order.extend((0..m).map(|j| (true, j, k)));
    }
    for k in 0..t_ini.min(depth) {
        order.extend((0..p).map(|j| (false, j, k)));
    }
    for k in 0..t_f {
        order.extend((0..m).map(|j| (true, j, t_ini + k)));
    }
    for k in 0..t_f {
        order.extend((0..p).map(|j| (false, j, t_ini + k)));
    }
    for (col, &(is_u, comp, k)) in order.iter().enumerate() {
        let dst = xt.col_as_slice_mut(col);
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
    xt
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj(len: usize, m: usize, p: usize, base: f64) -> Trajectory {
        Trajectory {
            u: Mat::from_fn(len, m, |k, j| base + (k * 10 + j) as f64),
            y: Mat::from_fn(len, p, |k, j| -(base + (k * 10 + j) as f64)),
        }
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
}
