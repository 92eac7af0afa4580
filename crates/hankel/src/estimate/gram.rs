//! Estimators of G_t from the Gram matrix of the data: bias-compensated least squares and
//! instrumental variables.
//!
//! With X = Z Qᵀ the lower factor of a data matrix, every Gram product is one of Z's rows:
//! X_a X_bᵀ = Z_a Z_bᵀ. Noise on the past outputs inflates M_t M_tᵀ by c·Σ (Σ: σ̂_j² on the
//! rows of Y_p, zero elsewhere), which biases G_t = Y_t M_tᵀ(M_t M_tᵀ)^{-1} towards zero
//! (errors in variables). Both estimators remove it, and then cut the Gram matrix to the rank
//! the system gives, k_t = T_ini·m + n̂ + t·m, by a symmetric eigendecomposition:
//! G_t = (Y M̂ᵀ) V_k Λ_k^{-1} V_kᵀ with Γ = V Λ Vᵀ.
//!
//! * `bcls`: Γ = M_t M_tᵀ − c·Σ (the future outputs' noise is independent of the past's, so the
//!   cross term Y_t M_tᵀ needs no correction). Consistent for white output noise.
//! * `iv`: the rows projected on the instruments Ψ_t = col(U_b, U_p, (U_f)_{1:t}) — inputs only,
//!   uncorrelated with the output noise — with U_b the `IV_BLOCKS` input blocks before the
//!   window: in the layout col(U_b, U_p, U_f, Y_p, Y_f) Ψ_t is a leading block of q_t rows, so
//!   the projection keeps the first q_t columns of Z. Needs no σ̂.
//!
//! Cost: one QR of the data matrix (2·c·rows² flops) and T_max eigendecompositions of at most
//! (d_0 + T_max·m)² entries.

use ddgame_game::Trajectory;
use faer::{Mat, MatRef, Par, Side};

use crate::data::{columns, hankel_transposed_within, RowLayout};
use crate::predict::qr_r;
use crate::HankelError;

/// Input blocks before the window used as instruments by `iv`.
pub const IV_BLOCKS: usize = 5;

/// G_tᵀ (d_t × p) for t = 1..t_max by bias-compensated least squares; `sigma`: σ̂_j.
pub fn bcls(
    data: &[Trajectory],
    t_ini: usize,
    t_max: usize,
    order: usize,
    sigma: &[f64],
    max_elements: usize,
) -> Result<Vec<Mat<f64>>, HankelError> {
    let (m, p) = (data[0].u.ncols(), data[0].y.ncols());
    let depth = t_ini + t_max;
    let (z, c) = lower_factor(data, depth, RowLayout::PastFuture { t_ini }, max_elements)?;
    let d0 = t_ini * (m + p);
    let fut_y = d0 + t_max * m;
    (1..=t_max)
        .map(|t| {
            let rows = d0 + t * m;
            let mt = z.get(..rows, ..);
            let mut gram = mt * mt.transpose();
            for l in 0..t_ini {
                for (j, s) in sigma.iter().enumerate() {
                    let r = t_ini * m + l * p + j;
                    gram[(r, r)] -= c as f64 * s * s;
                }
            }
            let y = z.get(fut_y + (t - 1) * p..fut_y + t * p, ..);
            let cross = y * mt.transpose();
            cut_solve(gram.as_ref(), cross.as_ref(), t_ini * m + order + t * m)
        })
        .collect()
}

/// G_tᵀ for t = 1..t_max by instrumental variables (module docs).
pub fn iv(
    data: &[Trajectory],
    t_ini: usize,
    t_max: usize,
    order: usize,
    max_elements: usize,
) -> Result<Vec<Mat<f64>>, HankelError> {
    let (m, p) = (data[0].u.ncols(), data[0].y.ncols());
    let depth = IV_BLOCKS + t_ini + t_max;
    let (z, _) = lower_factor(
        data,
        depth,
        RowLayout::Instruments { skip: IV_BLOCKS },
        max_elements,
    )?;
    let (up, uf) = (IV_BLOCKS * m, (IV_BLOCKS + t_ini) * m);
    let yp = depth * m;
    (1..=t_max)
        .map(|t| {
            let q = (IV_BLOCKS + t_ini + t) * m;
            // M_t's rows in the predictor order [U_p; Y_p; (U_f)_{1:t}], on the instruments.
            let rows: Vec<usize> = (up..uf)
                .chain(yp..yp + t_ini * p)
                .chain(uf..uf + t * m)
                .collect();
            let mt = Mat::from_fn(rows.len(), q, |i, j| z[(rows[i], j)]);
            let yrow = yp + t_ini * p + (t - 1) * p;
            let y = z.get(yrow..yrow + p, ..q);
            let gram = &mt * mt.transpose();
            let cross = y * mt.transpose();
            cut_solve(gram.as_ref(), cross.as_ref(), t_ini * m + order + t * m)
        })
        .collect()
}

/// The lower factor Z of the data matrix X = Z Qᵀ in `layout` and its number of columns.
fn lower_factor(
    data: &[Trajectory],
    depth: usize,
    layout: RowLayout,
    max_elements: usize,
) -> Result<(Mat<f64>, usize), HankelError> {
    let c = columns(data, depth);
    let mut xt = hankel_transposed_within(data, depth, layout, max_elements)?;
    let rows = xt.ncols();
    if c < rows {
        return Err(HankelError::NotEnoughData {
            depth,
            columns: c,
            needed: rows,
        });
    }
    let par = if 2.0 * (c * rows * rows) as f64 > 1e10 {
        faer::get_global_parallelism()
    } else {
        Par::Seq
    };
    let r = qr_r(xt.as_mut(), par);
    Ok((r.transpose().to_owned(), c))
}

/// Gᵀ = (cross · V_k Λ_k^{-1} V_kᵀ)ᵀ with Γ = V Λ Vᵀ cut to its `keep` largest eigenvalues.
fn cut_solve(
    gram: MatRef<'_, f64>,
    cross: MatRef<'_, f64>,
    keep: usize,
) -> Result<Mat<f64>, HankelError> {
    let eig = gram
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| ddgame_pinv::PinvError::NoConvergence)?;
    let (v, s) = (eig.U(), eig.S());
    let n = s.dim();
    let keep = keep.min(n);
    // faer sorts the eigenvalues in non-decreasing order: the largest are the last.
    let mut scaled = Mat::<f64>::zeros(n, keep);
    for (j, col) in (n - keep..n).enumerate() {
        let lambda = s[col];
        if lambda.is_nan() || lambda <= 0.0 {
            return Err(HankelError::Argument(
                "the bias-compensated Gram matrix is not positive on the kept directions: the noise level is overestimated or the data are too short".into(),
            ));
        }
        for i in 0..n {
            scaled[(i, j)] = v[(i, col)] / lambda;
        }
    }
    let kept = v.get(.., n - keep..);
    let g = (cross * &scaled) * kept.transpose();
    Ok(g.transpose().to_owned())
}
