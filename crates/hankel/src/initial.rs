//! Is the initial window on the behavior — and if not, is that noise, rounding, or a mismatch?
//!
//! With W⊥ an orthonormal basis of B̂_{T_ini}^⊥ (d_0 − r columns, r = T_ini·m + n̂), the residual
//! r = W⊥ᵀz of z = col(u_ini, y_ini) is, for a window measured with white output noise of
//! standard deviations σ̂_j, Gaussian with covariance W⊥ᵀΣ_zW⊥ (Σ_z: σ̂_j² on the output
//! coordinates, zero on the exact inputs). So q = rᵀ(W⊥ᵀΣ_zW⊥)^{-1}r follows χ² with
//! k = d_0 − r = T_ini·p − n̂ degrees of freedom, and √q is the residual in units of the noise.
//!
//! Verdicts, in order: `consistent` when the relative residual ‖(I − Π)z‖/‖z‖ is within the
//! tolerance (1e-6 by default, today's test); `rounding` when it is within [`ROUNDING_RESIDUAL`]
//! (printed data: the paper's three-decimal y_ini is 1.8e-5 off); `noise` when q ≤ χ²_k(1 − α)
//! with α = [`NOISE_ALPHA`]; `inconsistent` otherwise. Measured on the paper's system: every
//! noisy exact window passes (q/k averaged 1.24 over 180 runs), and the misprinted D
//! (relative residual 0.13) is refused at every σ ≤ 10⁻², where it is 20σ̂ or more; at σ = 0.1 it
//! is within 2σ̂, and no test on a 2-sample window can tell it from noise.
//!
//! A window accepted as rounding or noise is projected onto the behavior along the outputs only
//! ([`Predictors::project_outputs`]): the inputs, which are exact, are kept.

use faer::{Col, ColRef, Mat};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::noise::NoiseReport;
use crate::predict::Predictors;

/// Relative residuals up to this are rounding of the window (printed to a few decimals).
pub const ROUNDING_RESIDUAL: f64 = 1e-4;
/// Significance of the χ² test: a window of pure noise is refused with this probability.
pub const NOISE_ALPHA: f64 = 1e-3;

/// What the initial window's residual off the behavior is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InitialVerdict {
    /// Within the tolerance: used as given.
    Consistent,
    /// Beyond the tolerance but within rounding: projected.
    Rounding,
    /// Explained by the output noise (χ² test): projected.
    Noise,
    /// Beyond what rounding and noise explain: refused.
    Inconsistent,
}

/// The initial window judged against the behavior and the noise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InitialAssessment {
    /// ‖z − Πz‖/‖z‖.
    pub residual: f64,
    /// The tolerance of `consistent`.
    pub tolerance: f64,
    /// q, the χ² statistic of the residual against the noise; `null` for exact data, or when
    /// the behavior is all of R^{d_0} (k = 0: no residual can show).
    pub statistic: Option<f64>,
    /// k = d_0 − dim B̂_{T_ini}.
    pub dof: usize,
    /// χ²_k(1 − α).
    pub threshold: Option<f64>,
    /// √q: the residual in units of the noise.
    pub noise_units: Option<f64>,
    /// The verdict.
    pub verdict: InitialVerdict,
}

impl InitialAssessment {
    /// True unless the verdict is `inconsistent`.
    pub fn accepted(&self) -> bool {
        self.verdict != InitialVerdict::Inconsistent
    }

    /// True when the window is used projected onto the behavior.
    pub fn projected(&self) -> bool {
        matches!(
            self.verdict,
            InitialVerdict::Rounding | InitialVerdict::Noise
        )
    }
}

impl Predictors {
    /// The verdict on the window `z` (module docs); `tolerance` decides `consistent`.
    pub fn assess_initial(
        &self,
        z: ColRef<'_, f64>,
        noise: &NoiseReport,
        tolerance: f64,
    ) -> InitialAssessment {
        let check = self.check_initial(z, tolerance);
        let residual = check.residual;
        let d0 = self.window_len();
        let dof = d0 - self.behavior_basis().ncols();
        let (statistic, threshold) = if noise.exact || dof == 0 {
            (None, None)
        } else {
            let q = self.noise_statistic(z, noise);
            let chi = ChiSquared::new(dof as f64)
                .map(|d| d.inverse_cdf(1.0 - NOISE_ALPHA))
                .ok();
            (q, chi)
        };
        let verdict = if check.consistent {
            InitialVerdict::Consistent
        } else if residual <= ROUNDING_RESIDUAL {
            InitialVerdict::Rounding
        } else if statistic.zip(threshold).is_some_and(|(q, t)| q <= t) {
            InitialVerdict::Noise
        } else {
            InitialVerdict::Inconsistent
        };
        InitialAssessment {
            residual,
            tolerance,
            statistic,
            dof,
            threshold,
            noise_units: statistic.map(f64::sqrt),
            verdict,
        }
    }

    /// q = rᵀ(W⊥ᵀΣ_zW⊥)^{-1}r, r = W⊥ᵀz (module docs); `None` when W⊥ᵀΣ_zW⊥ is singular.
    fn noise_statistic(&self, z: ColRef<'_, f64>, noise: &NoiseReport) -> Option<f64> {
        let complement = self.behavior_complement();
        let r = complement.transpose() * z;
        let weights = self.output_variances(noise);
        let cov = Mat::from_fn(complement.ncols(), complement.ncols(), |a, b| {
            (0..complement.nrows())
                .map(|i| complement[(i, a)] * weights[i] * complement[(i, b)])
                .sum::<f64>()
        });
        let llt = cov.llt(faer::Side::Lower).ok()?;
        let x = faer::linalg::solvers::Solve::solve(&llt, &r);
        let q = r.transpose() * &x;
        q.is_finite().then_some(q)
    }

    /// Σ_z's diagonal: σ̂_j² on each output coordinate of the window, zero on the inputs.
    fn output_variances(&self, noise: &NoiseReport) -> Vec<f64> {
        let (t_ini, m, p) = (self.t_ini(), self.m(), self.p());
        let sigma = noise.sigma_floored();
        (0..self.window_len())
            .map(|i| {
                if i < t_ini * m {
                    0.0
                } else {
                    let s = sigma[(i - t_ini * m) % p];
                    s * s
                }
            })
            .collect()
    }

    /// An orthonormal basis of B̂_{T_ini}^⊥.
    fn behavior_complement(&self) -> Mat<f64> {
        let basis = self.behavior_basis();
        let (d0, r) = basis.shape();
        let full = basis.to_owned().qr().compute_Q().get(.., ..d0).to_owned();
        full.get(.., r..).to_owned()
    }

    /// The window moved onto the behavior along the outputs only: z* = [B_u; B_y]a with
    /// a = B_u⁺u_ini + N_u b (N_u: the null space of B_u, so that the exact inputs are kept)
    /// and b minimizing the noise-weighted distance ‖Σ^{-1/2}(B_y a − y_ini)‖. For exact data the
    /// weights are equal.
    pub fn project_outputs(&self, z: ColRef<'_, f64>, noise: &NoiseReport) -> Col<f64> {
        let (t_ini, m) = (self.t_ini(), self.m());
        let um = t_ini * m;
        let basis = self.behavior_basis();
        let (bu, by) = (basis.get(..um, ..), basis.get(um.., ..));
        let (u, y) = (z.get(..um), z.get(um..));
        let svd = match bu.thin_svd() {
            Ok(s) => s,
            Err(_) => return self.project(z),
        };
        let s = svd.S();
        let tol = basis.nrows() as f64 * f64::EPSILON * s[0].max(f64::MIN_POSITIVE);
        let rank = (0..s.dim()).filter(|&k| s[k] > tol).count();
        // a₀ = B_u⁺u, and the null space of B_u.
        let v = svd.V();
        let ut = svd.U().get(.., ..rank).transpose() * u;
        let a0 = Col::from_fn(basis.ncols(), |i| {
            (0..rank).map(|k| v[(i, k)] * ut[k] / s[k]).sum::<f64>()
        });
        let full_v = bu.transpose().to_owned().qr().compute_Q();
        let null = full_v.get(.., rank..).to_owned();
        if null.ncols() == 0 {
            return basis * &a0;
        }
        let weights: Vec<f64> = if noise.exact {
            vec![1.0; by.nrows()]
        } else {
            self.output_variances(noise)[um..]
                .iter()
                .map(|v| 1.0 / v.sqrt())
                .collect()
        };
        let wy = Mat::from_fn(by.nrows(), null.ncols(), |i, j| {
            weights[i] * (by.row(i) * null.col(j))
        });
        let rhs = Col::from_fn(by.nrows(), |i| weights[i] * (y[i] - by.row(i) * &a0));
        let (wy_pinv, _) = match ddgame_pinv::pinv(wy.as_ref(), ddgame_pinv::Tolerance::Default) {
            Ok(x) => x,
            Err(_) => return self.project(z),
        };
        let b = &wy_pinv * &rhs;
        let a = &a0 + &null * &b;
        basis * &a
    }
}
