//! A window policy played on a known system: the joint state (x, z).

use ddgame_game::System;
use ddgame_oracle::{Dynamics, Offsets};
use faer::linalg::solvers::SolveLstsq;
use faer::{Col, ColRef, Mat, MatRef};

/// The true system x_{t+1} = A x + B u, y = C x + D u with the window z_t = U_0(t) of the last
/// T_ini inputs and outputs carried along: ξ = (x, z),
/// ξ_{t+1} = [[A, 0], [E_y C, F_0]] ξ + [B; E_u + E_y D] u, y = [C, 0] ξ + D u, where F_0 shifts
/// the window by one step and E_u, E_y put u_t, y_t into its newest blocks. A window profile
/// u = K z + L is the profile [0, K] ξ + L on it.
#[derive(Clone, Debug)]
pub struct JointSystem {
    /// A_ξ ((n + d_0) × (n + d_0)).
    pub a: Mat<f64>,
    /// B_ξ.
    pub b: Mat<f64>,
    /// C_ξ.
    pub c: Mat<f64>,
    /// D_ξ = D.
    pub d: Mat<f64>,
    /// The state offset [c; E_y e] and the output offset e, when the system is affine.
    pub offsets: Option<(Col<f64>, Col<f64>)>,
    /// n, the true state's dimension.
    pub n: usize,
}

impl JointSystem {
    /// The dynamics as the solvers borrow them.
    pub fn dynamics(&self) -> Dynamics<'_> {
        Dynamics {
            a: self.a.as_ref(),
            b: self.b.as_ref(),
            c: self.c.as_ref(),
            d: self.d.as_ref(),
            offsets: self.offsets.as_ref().map(|(c, e)| Offsets {
                state: c.as_mat(),
                output: e.as_mat(),
            }),
        }
    }

    /// [0, K]: the window gain K (m × d_0) as a gain on ξ.
    pub fn lift(&self, k: MatRef<'_, f64>) -> Mat<f64> {
        let n = self.n;
        Mat::from_fn(k.nrows(), n + k.ncols(), |r, j| {
            if j < n {
                0.0
            } else {
                k[(r, j - n)]
            }
        })
    }

    /// ξ_1 = (x_1, z_0).
    pub fn start(&self, x1: ColRef<'_, f64>, z0: ColRef<'_, f64>) -> Col<f64> {
        let n = self.n;
        Col::from_fn(n + z0.nrows(), |r| if r < n { x1[r] } else { z0[r - n] })
    }
}

/// The joint system of `sys` and the window of length T_ini (inputs oldest first, then
/// outputs oldest first, the layout of interface.md); `offsets`: the constant terms (c, e) of
/// affine dynamics, if any.
pub fn window_on_system(
    sys: &System,
    t_ini: usize,
    offsets: Option<(ColRef<'_, f64>, ColRef<'_, f64>)>,
) -> JointSystem {
    let (n, m, p) = (sys.n(), sys.m(), sys.p());
    let d0 = t_ini * (m + p);
    let um = t_ini * m;
    let total = n + d0;
    let mut a = Mat::<f64>::zeros(total, total);
    a.get_mut(..n, ..n).copy_from(&sys.a);
    // F_0: each input block moves one block up, each output block too.
    for r in 0..(t_ini - 1) * m {
        a[(n + r, n + r + m)] = 1.0;
    }
    for r in 0..(t_ini - 1) * p {
        a[(n + um + r, n + um + r + p)] = 1.0;
    }
    // E_y C: the newest output block is y_t = C x_t + D u_t.
    let newest_y = n + um + (t_ini - 1) * p;
    a.get_mut(newest_y..newest_y + p, ..n).copy_from(&sys.c);
    let mut b = Mat::<f64>::zeros(total, m);
    b.get_mut(..n, ..).copy_from(&sys.b);
    let newest_u = n + um - m;
    for j in 0..m {
        b[(newest_u + j, j)] = 1.0;
    }
    b.get_mut(newest_y..newest_y + p, ..).copy_from(&sys.d);
    let c = Mat::from_fn(p, total, |r, j| if j < n { sys.c[(r, j)] } else { 0.0 });
    let offsets = offsets.map(|(cx, ey)| {
        let state = Col::from_fn(total, |r| {
            if r < n {
                cx[r]
            } else if r >= newest_y {
                ey[r - newest_y]
            } else {
                0.0
            }
        });
        (state, ey.to_owned())
    });
    JointSystem {
        a,
        b,
        c,
        d: sys.d.clone(),
        offsets,
        n,
    }
}

/// The window the true system gives from x_1: the recorded inputs u_ini and the noise-free
/// outputs y = O x_{−T_ini+1} + T u_ini, with x_{−T_ini+1} the state that reaches x_1 through
/// those inputs (A^{T_ini} x_{−T_ini+1} = x_1 − R u_ini) — where A^{T_ini} is singular, the one of
/// those states whose outputs are nearest the recorded `y_ini`. This is the window a play on
/// the true system starts from when the recorded one is noisy. Layout of interface.md.
pub fn consistent_window(
    sys: &System,
    t_ini: usize,
    x1: ColRef<'_, f64>,
    u_ini: MatRef<'_, f64>,
    y_ini: MatRef<'_, f64>,
) -> Col<f64> {
    let (n, m, p) = (sys.n(), sys.m(), sys.p());
    let model = ddgame_hankel::Model {
        a: sys.a.clone(),
        b: sys.b.clone(),
        c: sys.c.clone(),
        d: sys.d.clone(),
    };
    let o = model.observability(t_ini);
    let t = model.toeplitz(t_ini);
    let u = Col::from_fn(t_ini * m, |i| u_ini[(i / m, i % m)]);
    let y = Col::from_fn(t_ini * p, |i| y_ini[(i / p, i % p)]);
    // R u_ini = Σ_k A^{T_ini−1−k} B u_k, and A^{T_ini}.
    let mut reach = Col::<f64>::zeros(n);
    let mut a_pow = Mat::<f64>::identity(n, n);
    for k in (0..t_ini).rev() {
        reach += &a_pow * (&sys.b * u.get(k * m..(k + 1) * m));
        a_pow = &sys.a * &a_pow;
    }
    let target = x1 - &reach;
    let svd = a_pow.thin_svd().expect("SVD of an n × n matrix");
    let s = svd.S();
    let tol = n as f64 * f64::EPSILON * s[0].max(f64::MIN_POSITIVE);
    let rank = (0..n).filter(|&k| s[k] > tol).count();
    let ut = svd.U().get(.., ..rank).transpose() * &target;
    let v = svd.V();
    let x_part = Col::from_fn(n, |i| {
        (0..rank).map(|k| v[(i, k)] * ut[k] / s[k]).sum::<f64>()
    });
    let null = v.get(.., rank..).to_owned();
    let x0 = if null.ncols() == 0 {
        x_part
    } else {
        let on = &o * &null;
        let rhs = &y - &t * &u - &o * &x_part;
        let w = on.qr().solve_lstsq(&rhs);
        &x_part + &null * w
    };
    let y_true = &o * &x0 + &t * &u;
    Col::from_fn(t_ini * (m + p), |i| {
        if i < t_ini * m {
            u[i]
        } else {
            y_true[i - t_ini * m]
        }
    })
}
