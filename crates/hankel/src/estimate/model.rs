//! A state-space model of the data and the predictors it implies.
//!
//! For x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k and the window z = col(u_ini, y_ini) of the
//! last T_ini inputs and outputs (oldest first, the layout of interface.md):
//!
//! * y_ini = O x_{−T_ini+1} + T u_ini with O = col(C, CA, …, CA^{T_ini−1}) and T the block
//!   lower-triangular Toeplitz matrix of (D, CB, CAB, …), so the behavior B_{T_ini} is the range
//!   of [[I, 0], [T, O]];
//! * x_1 = A^{T_ini} x_{−T_ini+1} + R u_ini with R = [A^{T_ini−1}B, …, AB, B], so on the behavior
//!   x_1 = Φ z with Φ = [R − A^{T_ini}O⁺T, A^{T_ini}O⁺];
//! * y_t = C A^{t−1} x_1 + Σ_{k<t} C A^{t−1−k} B u_k + D u_t, hence
//!   G_t = [C A^{t−1} Φ Π, C A^{t−2}B, …, CB, D] with Π the orthogonal projector onto the
//!   behavior: the canonical predictor (it vanishes on B_{T_ini}^⊥, as G_t = Y_ft M_t^† does).
//!
//! These are the predictors Theorem 1 says exact data give; built from one model they are
//! consistent across stages, so the one-pass window recursion on G_1 equals Algorithm 1 on
//! every G_t.

use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::predict::{PredictorInfo, Predictors};
use crate::HankelError;
use ddgame_game::{mat_to_rows, Rows};

/// A state-space model (A, B, C, D) of the data.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// A (n × n).
    pub a: Mat<f64>,
    /// B (n × m).
    pub b: Mat<f64>,
    /// C (p × n).
    pub c: Mat<f64>,
    /// D (p × m).
    pub d: Mat<f64>,
}

/// A model as plain serde data (lists of rows), for reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelDoc {
    /// A.
    pub a: Rows,
    /// B.
    pub b: Rows,
    /// C.
    pub c: Rows,
    /// D.
    pub d: Rows,
    /// Spectral radius of A.
    pub spectral_radius: f64,
}

impl Model {
    /// n.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// The model as plain data.
    pub fn doc(&self) -> ModelDoc {
        ModelDoc {
            a: mat_to_rows(self.a.as_ref()),
            b: mat_to_rows(self.b.as_ref()),
            c: mat_to_rows(self.c.as_ref()),
            d: mat_to_rows(self.d.as_ref()),
            spectral_radius: spectral_radius(self.a.as_ref()),
        }
    }

    /// O = col(C, CA, …, CA^{L−1}) (pL × n).
    pub fn observability(&self, depth: usize) -> Mat<f64> {
        let (n, p) = (self.n(), self.c.nrows());
        let mut o = Mat::zeros(p * depth, n);
        let mut cak = self.c.clone();
        for k in 0..depth {
            o.get_mut(k * p..(k + 1) * p, ..).copy_from(&cak);
            cak = &cak * &self.a;
        }
        o
    }

    /// The block lower-triangular Toeplitz matrix of (D, CB, CAB, …) of depth L (pL × mL).
    pub fn toeplitz(&self, depth: usize) -> Mat<f64> {
        let (m, p) = (self.b.ncols(), self.c.nrows());
        let markov = self.markov(depth);
        let mut t = Mat::zeros(p * depth, m * depth);
        for i in 0..depth {
            for j in 0..=i {
                t.get_mut(i * p..(i + 1) * p, j * m..(j + 1) * m)
                    .copy_from(&markov[i - j]);
            }
        }
        t
    }

    /// (D, CB, CAB, …, CA^{L−2}B): the first L Markov parameters.
    fn markov(&self, count: usize) -> Vec<Mat<f64>> {
        let mut out = Vec::with_capacity(count);
        out.push(self.d.clone());
        let mut akb = self.b.clone();
        for _ in 1..count {
            out.push(&self.c * &akb);
            akb = &self.a * &akb;
        }
        out
    }

    /// An orthonormal basis of the behavior B_{T_ini} (range of [[I, 0], [T, O]]) and the
    /// window-to-state map Φ Π (n × T_ini(m + p)), which vanishes on its complement.
    ///
    /// Errors when T_ini·p < n or O is rank deficient: the window does not determine the state.
    pub fn window_map(&self, t_ini: usize) -> Result<(Mat<f64>, Mat<f64>), HankelError> {
        let (n, m, p) = (self.n(), self.b.ncols(), self.c.nrows());
        let o = self.observability(t_ini);
        let t = self.toeplitz(t_ini);
        let (um, yp) = (t_ini * m, t_ini * p);
        let d0 = um + yp;
        // Basis of the range of [[I, 0], [T, O]] (d0 × (T_ini·m + n)).
        let gen = Mat::from_fn(d0, um + n, |i, j| match (i < um, j < um) {
            (true, true) => (i == j) as u8 as f64,
            (true, false) => 0.0,
            (false, true) => t[(i - um, j)],
            (false, false) => o[(i - um, j - um)],
        });
        let svd = gen
            .thin_svd()
            .map_err(|_| ddgame_pinv::PinvError::NoConvergence)?;
        let s = svd.S();
        let tol = d0 as f64 * f64::EPSILON * s[0];
        let rank = (0..s.dim()).filter(|&k| s[k] > tol).count();
        if yp < n || rank < um + n {
            return Err(HankelError::TIniBelowLag {
                t_ini,
                lag: observability_index(self),
            });
        }
        let basis = svd.U().get(.., ..rank).to_owned();
        let (o_pinv, _) = ddgame_pinv::pinv(o.as_ref(), ddgame_pinv::Tolerance::Default)?;
        let a_t = power(self.a.as_ref(), t_ini);
        let ao = &a_t * &o_pinv;
        // R = [A^{T_ini−1}B, …, AB, B], oldest input first.
        let mut r = Mat::<f64>::zeros(n, um);
        let mut akb = self.b.clone();
        for k in (0..t_ini).rev() {
            r.get_mut(.., k * m..(k + 1) * m).copy_from(&akb);
            akb = &self.a * &akb;
        }
        let mut phi = Mat::<f64>::zeros(n, d0);
        phi.get_mut(.., ..um).copy_from(&(&r - &ao * &t));
        phi.get_mut(.., um..).copy_from(&ao);
        let canonical = (&phi * &basis) * basis.transpose();
        Ok((basis, canonical))
    }

    /// The predictors G_1 … G_{T_max} of the model (module docs), with the model's behavior as
    /// the basis of B_{T_ini}. Cost O(T_max·(n² (m + p) + p·n·d_0) + p·m·T_max²).
    pub fn predictors(
        &self,
        t_ini: usize,
        t_max: usize,
        info: PredictorInfo,
    ) -> Result<Predictors, HankelError> {
        let (m, p) = (self.b.ncols(), self.c.nrows());
        let (basis, phi) = self.window_map(t_ini)?;
        let d0 = basis.nrows();
        let markov = self.markov(t_max);
        let mut g = Vec::with_capacity(t_max);
        let mut cak = self.c.clone();
        for t in 1..=t_max {
            // G_tᵀ: d_t × p, rows acting on col(z, u_1, …, u_t).
            let mut gt = Mat::<f64>::zeros(d0 + t * m, p);
            gt.get_mut(..d0, ..).copy_from((&cak * &phi).transpose());
            for k in 1..=t {
                gt.get_mut(d0 + (k - 1) * m..d0 + k * m, ..)
                    .copy_from(markov[t - k].transpose());
            }
            g.push(gt);
            cak = &cak * &self.a;
        }
        Ok(Predictors::from_parts(t_ini, m, p, basis, g, info))
    }
}

/// A^k.
fn power(a: MatRef<'_, f64>, k: usize) -> Mat<f64> {
    let mut out = Mat::<f64>::identity(a.nrows(), a.ncols());
    for _ in 0..k {
        out = &out * a;
    }
    out
}

/// The smallest L with rank O_L = n (n + 1 when none is found up to n).
fn observability_index(model: &Model) -> usize {
    let n = model.n();
    (1..=n)
        .find(|&l| {
            let o = model.observability(l);
            ddgame_pinv::numerical_rank(o.as_ref(), ddgame_pinv::Tolerance::Default)
                .is_ok_and(|r| r.rank == n)
        })
        .unwrap_or(n + 1)
}

/// max |λ(A)|.
pub(crate) fn spectral_radius(a: MatRef<'_, f64>) -> f64 {
    if a.nrows() == 0 {
        return 0.0;
    }
    a.eigenvalues()
        .map(|ev| ev.iter().map(|z| z.norm()).fold(0.0, f64::max))
        .unwrap_or(f64::NAN)
}
