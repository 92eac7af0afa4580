//! Subspace identification: PO-MOESP for (A, C), then B, D and the initial states by least
//! squares on the whole record.
//!
//! 1. With the window length 2s (past s, future s), the LQ factor of col(U_f, U_p, Y_p, Y_f)
//!    holds in its block L₃₂ (rows of Y_f, columns of (U_p, Y_p)) the future outputs' part that
//!    the past explains once the future inputs are removed: L₃₂ = O_s X (+ noise that the past
//!    is uncorrelated with), so its leading left singular vectors span the extended
//!    observability matrix O_s = U_{:, :n} Σ^{1/2}: C = O_s's first block row,
//!    A = O_s[:−p]⁺ O_s[p:] (shift invariance). PO-MOESP is consistent for white noise on the
//!    outputs (Verhaegen 1994).
//! 2. y_k = C A^k x_0 + Σ_{j<k} C A^{k−1−j} B u_j + D u_k is linear in (B, D, x_0): the
//!    regressors of B come from the state sensitivities S_{k+1} = A S_k + [u_k(b) e_a]_{a,b},
//!    those of D are the inputs, and each trajectory has its own x_0. The least-squares problem
//!    (p·samples rows, n·m + p·m + n·S columns) is solved by a QR accumulated over chunks of
//!    rows, so its memory does not grow with the record. This output-error step is what makes
//!    the estimate near-efficient (a maximum-likelihood refinement changed nothing measurable).
//!
//! Cost: the LQ, 2·c·(2s(m + p))² flops, and the least squares, O(samples·(n²·n m + p·k²)) with
//! k the unknowns: linear in the record.

use ddgame_game::Trajectory;
use faer::{Col, Mat, MatRef, Par};

use crate::data::columns;
use crate::estimate::model::Model;
use crate::predict::qr_r;
use crate::HankelError;

/// The past (and future) length s of PO-MOESP when the order allows it.
pub const MOESP_PAST: usize = 10;

/// Rows per chunk of the accumulated least-squares QR.
const CHUNK_ROWS: usize = 512;

/// A model of order `order` from `data` (see the module docs). `past`: s, at least 10 and at
/// least ⌈(order + 1)/p⌉ + 1 so that O_s has more rows than columns. Its data matrix is refused
/// beyond `max_elements` entries.
pub fn identify(
    data: &[Trajectory],
    order: usize,
    max_elements: usize,
) -> Result<Model, HankelError> {
    let (m, p) = (data[0].u.ncols(), data[0].y.ncols());
    let past = MOESP_PAST.max((order + 1).div_ceil(p) + 1);
    let depth = 2 * past;
    let width = (m + p) * depth;
    let c = columns(data, depth);
    if c < 2 * width {
        let longest = data.iter().map(Trajectory::len).max().unwrap_or(0);
        return Err(HankelError::Argument(format!(
            "estimator ident needs at least {} windows of {depth} samples ({} samples in one trajectory), the data give {c} (longest trajectory {longest} samples)",
            2 * width,
            2 * width + depth - 1
        )));
    }
    let (a, cm) = moesp(data, order, past, (m, p), max_elements)?;
    let (b, d) = input_matrices(data, a.as_ref(), cm.as_ref())?;
    Ok(Model { a, b, c: cm, d })
}

/// PO-MOESP's L₃₂: the future outputs' part explained by the past once the future inputs are
/// removed (sp × s(m + p)).
fn l32(
    data: &[Trajectory],
    past: usize,
    (m, p): (usize, usize),
    max_elements: usize,
) -> Result<Mat<f64>, HankelError> {
    let (z, _) = crate::noise::past_future_factor(data, past, max_elements)?;
    let (sm, sp) = (past * m, past * p);
    let yf = sm + past * (m + p);
    Ok(z.get(yf..yf + sp, sm..sm + past * (m + p)).to_owned())
}

/// (A, C) by PO-MOESP with past length `past`.
fn moesp(
    data: &[Trajectory],
    order: usize,
    past: usize,
    (m, p): (usize, usize),
    max_elements: usize,
) -> Result<(Mat<f64>, Mat<f64>), HankelError> {
    let sp = past * p;
    let svd = l32(data, past, (m, p), max_elements)?
        .thin_svd()
        .map_err(|_| ddgame_pinv::PinvError::NoConvergence)?;
    if order > svd.S().dim() {
        return Err(HankelError::Argument(format!(
            "estimator ident: order {order} exceeds the {} directions of the past",
            svd.S().dim()
        )));
    }
    let os = Mat::from_fn(sp, order, |i, j| svd.U()[(i, j)] * svd.S()[j].sqrt());
    let cm = os.get(..p, ..).to_owned();
    let (upper_pinv, _) = ddgame_pinv::pinv(os.get(..sp - p, ..), ddgame_pinv::Tolerance::Default)?;
    let a = &upper_pinv * os.get(p.., ..);
    Ok((a, cm))
}

/// (B, D) by least squares over the whole record, with one initial state per trajectory.
fn input_matrices(
    data: &[Trajectory],
    a: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> Result<(Mat<f64>, Mat<f64>), HankelError> {
    let (n, m, p) = (a.nrows(), data[0].u.ncols(), data[0].y.ncols());
    // Trajectories too short to pin down their own x_0 add nothing but unknowns.
    let used: Vec<&Trajectory> = data.iter().filter(|w| w.len() > n + 1).collect();
    let unknowns = n * m + p * m + n * used.len();
    let mut acc = Accumulator::new(unknowns);
    let mut row = vec![0.0; unknowns + 1];
    for (q, w) in used.iter().enumerate() {
        let x0_at = n * m + p * m + n * q;
        let mut sens = Mat::<f64>::zeros(n, n * m); // S_k
        let mut cak = c.to_owned(); // C A^k
        for k in 0..w.len() {
            let cs = c * &sens; // p × nm
            for out in 0..p {
                row.fill(0.0);
                for (j, v) in row[..n * m].iter_mut().enumerate() {
                    *v = cs[(out, j)];
                }
                for b in 0..m {
                    row[n * m + out + p * b] = w.u[(k, b)];
                }
                for j in 0..n {
                    row[x0_at + j] = cak[(out, j)];
                }
                row[unknowns] = w.y[(k, out)];
                acc.push(&row);
            }
            // S_{k+1} = A S_k + [u_k(b) e_a]; C A^{k+1}.
            let mut next = a * &sens;
            for b in 0..m {
                let ub = w.u[(k, b)];
                for j in 0..n {
                    next[(j, j + n * b)] += ub;
                }
            }
            sens = next;
            cak = &cak * a;
        }
    }
    let theta = acc.solve()?;
    let b = Mat::from_fn(n, m, |i, j| theta[i + n * j]);
    let d = Mat::from_fn(p, m, |i, j| theta[n * m + i + p * j]);
    Ok((b, d))
}

/// A least-squares problem min ‖Φθ − y‖ whose rows [φ | y] arrive one at a time: the R factor
/// of [Φ | y] is kept and re-triangularized with each chunk of rows.
struct Accumulator {
    unknowns: usize,
    /// The current R on top (unknowns + 1 rows), then room for a chunk of rows.
    buf: Mat<f64>,
    /// Rows of the chunk waiting.
    pending: usize,
}

impl Accumulator {
    fn new(unknowns: usize) -> Accumulator {
        Accumulator {
            unknowns,
            buf: Mat::zeros(unknowns + 1 + CHUNK_ROWS, unknowns + 1),
            pending: 0,
        }
    }

    fn push(&mut self, row: &[f64]) {
        let at = self.unknowns + 1 + self.pending;
        for (j, &v) in row.iter().enumerate() {
            self.buf[(at, j)] = v;
        }
        self.pending += 1;
        if self.pending == CHUNK_ROWS {
            self.fold();
        }
    }

    fn fold(&mut self) {
        let k = self.unknowns + 1;
        let rows = k + self.pending;
        let r = qr_r(self.buf.get_mut(..rows, ..), Par::Seq).to_owned();
        self.buf.fill(0.0);
        self.buf.get_mut(..r.nrows(), ..).copy_from(&r);
        self.pending = 0;
    }

    /// θ from R θ = Qᵀy; an error when Φ is rank deficient (too little excitation).
    fn solve(mut self) -> Result<Col<f64>, HankelError> {
        self.fold();
        let k = self.unknowns;
        let r = self.buf.get(..k, ..k);
        let rhs = self.buf.get(..k, k);
        let diag_max = (0..k).map(|i| r[(i, i)].abs()).fold(0.0, f64::max);
        if (0..k).any(|i| r[(i, i)].abs() <= 1e3 * k as f64 * f64::EPSILON * diag_max) {
            return Err(HankelError::Argument(
                "estimator ident: the inputs do not excite the model enough to fit B and D".into(),
            ));
        }
        let mut theta = rhs.to_owned();
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(
            r,
            theta.as_mat_mut(),
            Par::Seq,
        );
        Ok(theta)
    }
}
