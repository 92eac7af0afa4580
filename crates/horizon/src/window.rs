//! The window dynamics: the last T_ini inputs and outputs as a (non-minimal) state (notes §4).

use ddgame_hankel::Predictors;
use faer::{Col, ColRef, Mat, MatRef};

use crate::error::HorizonError;

/// z_{t+1} = F z_t + E u_t, y_t = G_z z_t + G_u u_t for the window
/// z_t = U_0(t) = col(u_{t−T_ini}, …, u_{t−1}, y_{t−T_ini}, …, y_{t−1}) (oldest first), with
/// G_1 = [G_z, G_u] the data-driven one-step predictor.
#[derive(Clone, Debug)]
pub struct WindowDynamics {
    /// T_ini.
    pub t_ini: usize,
    /// m.
    pub m: usize,
    /// p.
    pub p: usize,
    /// F (d_0 × d_0).
    pub f: Mat<f64>,
    /// E (d_0 × m).
    pub e: Mat<f64>,
    /// G_z (p × d_0).
    pub g_z: Mat<f64>,
    /// G_u (p × m).
    pub g_u: Mat<f64>,
    /// Orthonormal basis U of B_{T_ini}; Π = U Uᵀ.
    pub basis: Mat<f64>,
}

impl WindowDynamics {
    /// Builds F, E from G_1 of the predictors.
    pub fn new(pred: &Predictors) -> WindowDynamics {
        Self::from_one_step_predictor(
            pred.t_ini(),
            pred.m(),
            pred.g(1),
            pred.behavior_basis().to_owned(),
        )
        .expect("the predictors' G_1 fits their T_ini, m and p")
    }

    /// The window dynamics of any one-step predictor G_1 = [G_z, G_u] (p × (T_ini(m + p) + m)),
    /// with `basis` an orthonormal basis of B_{T_ini} (T_ini(m + p) rows); an error names the
    /// size that does not fit.
    pub fn from_one_step_predictor(
        t_ini: usize,
        m: usize,
        g1: MatRef<'_, f64>,
        basis: Mat<f64>,
    ) -> Result<WindowDynamics, HorizonError> {
        let p = g1.nrows();
        let d0 = t_ini * (m + p);
        if t_ini == 0 || m == 0 || p == 0 || g1.ncols() != d0 + m || basis.nrows() != d0 {
            return Err(HorizonError::Argument(format!(
                "one-step predictor {} × {} and basis {} × {} do not fit T_ini = {t_ini}, m = {m} \
                 (expected p × {}, {} rows, all sizes at least 1)",
                g1.nrows(),
                g1.ncols(),
                basis.nrows(),
                basis.ncols(),
                d0 + m,
                d0
            )));
        }
        let g_z = g1.get(.., ..d0).to_owned();
        let g_u = g1.get(.., d0..).to_owned();
        let mut f = Mat::<f64>::zeros(d0, d0);
        let mut e = Mat::<f64>::zeros(d0, m);
        let (um, yo) = (t_ini * m, t_ini * m);
        // Inputs shift up by one block; u_t enters the last input block.
        for r in 0..(t_ini - 1) * m {
            f[(r, r + m)] = 1.0;
        }
        for j in 0..m {
            e[(um - m + j, j)] = 1.0;
        }
        // Outputs shift up by one block; y_t = G_z z + G_u u enters the last output block.
        for r in 0..(t_ini - 1) * p {
            f[(yo + r, yo + r + p)] = 1.0;
        }
        f.get_mut(d0 - p.., ..).copy_from(&g_z);
        e.get_mut(d0 - p.., ..).copy_from(&g_u);
        Ok(WindowDynamics {
            t_ini,
            m,
            p,
            f,
            e,
            g_z,
            g_u,
            basis,
        })
    }

    /// d_0 = T_ini(m + p).
    pub fn len(&self) -> usize {
        self.f.nrows()
    }

    /// True for an empty window (never for a valid game).
    pub fn is_empty(&self) -> bool {
        self.f.nrows() == 0
    }

    /// K Π: the representative of a window gain that vanishes on B_{T_ini}^⊥ (interface.md).
    pub fn canonical(&self, k: MatRef<'_, f64>) -> Mat<f64> {
        (k * &self.basis) * self.basis.transpose()
    }

    /// y = G_z z + G_u u.
    pub fn output(&self, z: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
        &self.g_z * z + &self.g_u * u
    }

    /// Shifts the window in place: drop the oldest (u, y), append the newest.
    pub fn shift(&self, z: &mut Col<f64>, u: ColRef<'_, f64>, y: ColRef<'_, f64>) {
        let (m, p, t_ini) = (self.m, self.p, self.t_ini);
        let um = t_ini * m;
        let zs = z
            .as_mut()
            .try_as_col_major_mut()
            .expect("contiguous")
            .as_slice_mut();
        zs.copy_within(m..um, 0);
        for j in 0..m {
            zs[um - m + j] = u[j];
        }
        zs.copy_within(um + p..um + t_ini * p, um);
        for j in 0..p {
            zs[um + (t_ini - 1) * p + j] = y[j];
        }
    }
}
