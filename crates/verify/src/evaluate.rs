//! The value of a stationary profile on known affine dynamics (policy evaluation).

use ddgame_game::{Costs, Player};
use ddgame_oracle::Dynamics;
use faer::{Col, ColRef, Mat, MatRef, Side};

/// One player's value of a stationary profile: V(ξ) = ½ ξᵀPξ + sᵀξ + w, or unbounded.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileValue {
    /// P (symmetric).
    pub p: Mat<f64>,
    /// s.
    pub s: Col<f64>,
    /// w.
    pub w: f64,
    /// True when the discounted cost is infinite: the closed loop grows faster than the
    /// discount shrinks it in a direction that costs, or δ = 1 with a nonzero stage cost at the
    /// closed loop's rest point. P, s, w are then meaningless.
    pub unbounded: bool,
}

impl ProfileValue {
    /// V(ξ), or `None` when unbounded.
    pub fn at(&self, xi: ColRef<'_, f64>) -> Option<f64> {
        (!self.unbounded)
            .then(|| 0.5 * (xi.transpose() * &self.p * xi) + self.s.transpose() * xi + self.w)
    }

    fn unbounded(n: usize) -> ProfileValue {
        ProfileValue {
            p: Mat::zeros(n, n),
            s: Col::zeros(n),
            w: f64::INFINITY,
            unbounded: true,
        }
    }
}

/// Player `i`'s discounted cost ½ Σ_{t≥1} δ_i^{t−1} [(y_t − l^i)ᵀQ^i(y_t − l^i) + Σ_j u_jᵀR^{ij}u_j]
/// of everybody playing u = K ξ + L on `sys` (constant offsets only), as a function of ξ_1.
///
/// With A_cl = A + BK, f = BL + c, C_cl = C + DK, e_cl = DL + e − l^i, the stage cost is
/// ℓ(ξ) = ½ξᵀMξ + rᵀξ + ℓ_0 with M = C_clᵀQC_cl + Σ_j K_jᵀR^{ij}K_j, r = C_clᵀQe_cl +
/// Σ_j K_jᵀR^{ij}L_j, and V(ξ) = ℓ(ξ) + δV(A_clξ + f) gives the discounted Stein equation
/// P = M + δA_clᵀPA_cl (solved by doubling, O(n³ log k) for k terms), then
/// (I − δA_clᵀ)s = r + δA_clᵀPf and, for δ < 1, w = (ℓ_0 + δ(½fᵀPf + sᵀf))/(1 − δ). For δ = 1
/// the value is finite only when the stage cost at the rest point ξ* = (I − A_cl)^{-1}f
/// vanishes; V(ξ) = ½ΔᵀPΔ + gᵀ(I − A_cl)^{-1}Δ with Δ = ξ − ξ*, g = Mξ* + r.
pub fn profile_value(
    sys: Dynamics<'_>,
    costs: Costs<'_>,
    i: usize,
    k: MatRef<'_, f64>,
    l: ColRef<'_, f64>,
) -> ProfileValue {
    let pl: &Player = &costs.players[i];
    let n = sys.a.nrows();
    let (c, e) = constant_offsets(sys);
    let a_cl = sys.a + sys.b * k;
    let c_cl = sys.c + sys.d * k;
    let f = sys.b * l + &c;
    let lref = pl
        .reference
        .constant()
        .expect("a stationary game has a constant reference");
    let e_cl = sys.d * l + &e - lref;
    let offsets = costs.input_offsets();
    let mut m = c_cl.transpose() * &pl.q * &c_cl;
    let mut r = c_cl.transpose() * (&pl.q * &e_cl);
    let mut l0 = 0.5 * (e_cl.transpose() * &pl.q * &e_cl);
    for (j, rij) in pl.r.iter().enumerate() {
        let rows = offsets[j]..offsets[j] + rij.nrows();
        let kj = k.get(rows.clone(), ..);
        let lj = l.get(rows);
        m += kj.transpose() * rij * kj;
        r += kj.transpose() * (rij * lj);
        l0 += 0.5 * (lj.transpose() * rij * lj);
    }
    let delta = pl.discount;
    let Some(p) = stein(&m, &a_cl, delta) else {
        return ProfileValue::unbounded(n);
    };
    let pf = &p * &f;
    let id = Mat::<f64>::identity(n, n);
    if delta < 1.0 {
        let lhs = &id - faer::Scale(delta) * a_cl.transpose();
        let rhs = &r + faer::Scale(delta) * (a_cl.transpose() * &pf);
        let Some(s) = solve(&lhs, &rhs) else {
            return ProfileValue::unbounded(n);
        };
        let w = (l0 + delta * (0.5 * (f.transpose() * &pf) + s.transpose() * &f)) / (1.0 - delta);
        return finite_or_unbounded(p, s, w);
    }
    // δ = 1: about the rest point.
    let Some(rest) = solve(&(&id - &a_cl), &f) else {
        return ProfileValue::unbounded(n);
    };
    let grad = &m * &rest + &r;
    let at_rest = 0.5 * (rest.transpose() * &m * &rest) + r.transpose() * &rest + l0;
    let scale = l0.abs() + (r.transpose() * &rest).abs() + (rest.transpose() * &m * &rest).abs();
    if at_rest.abs() > 1e-10 * scale.max(1e-300) {
        return ProfileValue::unbounded(n);
    }
    let Some(h) = solve(&(&id - a_cl.transpose()), &grad) else {
        return ProfileValue::unbounded(n);
    };
    // ½(ξ − ξ*)ᵀP(ξ − ξ*) + hᵀ(ξ − ξ*), h = (I − A_cl)^{-ᵀ}g, in the form ½ξᵀPξ + sᵀξ + w.
    let s = &h - &p * &rest;
    let w = 0.5 * (rest.transpose() * &p * &rest) - h.transpose() * &rest;
    finite_or_unbounded(p, s, w)
}

fn finite_or_unbounded(p: Mat<f64>, s: Col<f64>, w: f64) -> ProfileValue {
    let finite = w.is_finite()
        && s.iter().all(|x| x.is_finite())
        && (0..p.ncols()).all(|j| p.col(j).iter().all(|x| x.is_finite()));
    if !finite {
        return ProfileValue::unbounded(p.nrows());
    }
    ProfileValue {
        p,
        s,
        w,
        unbounded: false,
    }
}

/// The constant offsets (c, e) of `sys`, zero when it has none.
pub(crate) fn constant_offsets(sys: Dynamics<'_>) -> (Col<f64>, Col<f64>) {
    let (n, p) = (sys.a.nrows(), sys.c.nrows());
    match sys.offsets {
        Some(o) => (o.state.col(0).to_owned(), o.output.col(0).to_owned()),
        None => (Col::zeros(n), Col::zeros(p)),
    }
}

/// P = Σ_{k≥0} δ^k (Aᵀ)^k M A^k by doubling: X ← X + ÃᵀXÃ, Ã ← Ã² with Ã = √δ A, until the
/// term added is below rounding of X; `None` when the series does not converge (the cost is
/// unbounded). The result is symmetrized.
fn stein(m: &Mat<f64>, a: &Mat<f64>, delta: f64) -> Option<Mat<f64>> {
    let mut x = m.clone();
    let mut at = a * faer::Scale(delta.sqrt());
    for _ in 0..64 {
        let term = at.transpose() * &x * &at;
        x += &term;
        let size = x.norm_max();
        if !size.is_finite() {
            return None;
        }
        if term.norm_max() <= 4.0 * f64::EPSILON * size {
            let sym = faer::Scale(0.5) * (&x + x.transpose());
            return Some(sym);
        }
        at = &at * &at;
        if !at.norm_max().is_finite() {
            return None;
        }
    }
    None
}

/// x with a x = b by a column-pivoted LU; `None` when a is singular to working precision.
pub(crate) fn solve(a: &Mat<f64>, b: &Col<f64>) -> Option<Col<f64>> {
    let lu = a.full_piv_lu();
    let x = faer::linalg::solvers::Solve::solve(&lu, b);
    let resid = (a * &x - b).norm_l2();
    let ok = x.iter().all(|v| v.is_finite())
        && resid <= 1e-8 * (a.norm_l2() * x.norm_l2() + b.norm_l2()).max(f64::MIN_POSITIVE);
    ok.then_some(x)
}

/// Whether the symmetric `h` is positive definite (Cholesky).
pub(crate) fn positive_definite(h: MatRef<'_, f64>) -> bool {
    h.llt(Side::Lower).is_ok()
}
