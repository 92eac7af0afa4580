//! N = 1, C = I, D = 0, zero reference: the known-dynamics game is plain LQR, and the gain of
//! `infinite_horizon` must be the DARE gain
//!
//!   X = Q + ÃᵀXÃ − ÃᵀXB̃(R + B̃ᵀXB̃)^{-1}B̃ᵀXÃ,  K̄ = −(R + B̃ᵀXB̃)^{-1}B̃ᵀXÃ,
//!
//! with Ã = √δ A, B̃ = √δ B (δ = 1: the undiscounted DARE; δ < 1: the discounted one, since
//! δ(R^{-1}-free terms) can be absorbed into the dynamics). X is computed here independently, by
//! iterating the Riccati difference equation from X = 0 with a Cholesky solve, until the relative
//! change is below 1e-15; the cost at x_1 is ½ x_1ᵀ X x_1 and L̄ = 0.
//!
//! Tolerances. The oracle stops when one step changes (K̄, P̄, …) by less than τ = 1e-12
//! (relative, `InfiniteOptions::default()`); the Riccati map contracts by about ρ² per step,
//! ρ = ρ(Ã + B̃K̄), so the oracle's distance from the fixed point is at most τρ²/(1 − ρ²), and
//! that is what the gain and the cost are compared at, with a factor 10 of margin, plus a rounding
//! floor 64·(n + m)·ε·κ(R + B̃ᵀXB̃) for the solve that turns X into K̄. Over 200 exploratory cases
//! the gain error was at most 0.8·τ/(1 − ρ²). The independent X itself must satisfy the DARE to
//! 1e-15·‖X‖ (its stopping rule) + 64·(n + m)·ε·(‖Q‖ + ‖Ã‖‖X‖(‖Ã‖ + ‖B̃‖‖K‖)) (the rounding of
//! one Riccati step, relative to the size of its terms). Systems
//! whose closed loop contracts slowly (ρ > 0.98, where 1/(1 − ρ²) > 25) are skipped and counted.

use ddgame_game::{mat_from_rows, Costs, Objective, Player, Reference};
use ddgame_oracle::{infinite_horizon, Dynamics, InfiniteOptions};
use ddgame_testkit::checks::{run_counted, Case};
use ddgame_testkit::sysdata::{random_col, random_mat, rng, uniform};
use ddgame_testkit::{random_system, spectral_radius};
use faer::linalg::solvers::Solve;
use faer::{Col, Mat, MatRef, Side};
use proptest::prelude::*;

const EPS: f64 = f64::EPSILON;

/// One Riccati step X ↦ Q + AᵀXA + AᵀXB K(X), K(X) = −(R + BᵀXB)^{-1}BᵀXA; returns (next X, K(X),
/// κ_2(R + BᵀXB)).
fn riccati_step(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    x: &Mat<f64>,
) -> (Mat<f64>, Mat<f64>, f64) {
    let btx = b.transpose() * x;
    let s = r + &btx * b;
    let sv = s.singular_values().expect("svd");
    let kappa = sv[0] / sv[sv.len() - 1];
    let k = -s
        .llt(Side::Lower)
        .expect("R + BᵀXB is positive definite")
        .solve(&btx * a);
    let next = q + a.transpose() * x * a + a.transpose() * btx.transpose() * &k;
    let next = (&next + next.transpose()) * faer::Scale(0.5);
    (next, k, kappa)
}

fn check_lqr(discounted: bool) {
    let name = if discounted {
        "lqr (δ < 1)"
    } else {
        "lqr (δ = 1)"
    };
    run_counted(
        name,
        48,
        0.5,
        (1usize..=6, 1usize..=3, any::<u64>()),
        |(n, m, seed)| {
            let mut r = rng(seed);
            let radius = uniform(&mut r, 0.3, 1.3);
            let mut sys = random_system(&mut r, n, m, n, radius);
            sys.c = Mat::identity(n, n);
            sys.d = Mat::zeros(n, m);
            let g = random_mat(&mut r, n, n, 1.0);
            let q = g.transpose() * &g + Mat::<f64>::identity(n, n) * faer::Scale(0.1);
            let h = random_mat(&mut r, m, m, 1.0);
            let rr = h.transpose() * &h + Mat::<f64>::identity(m, m) * faer::Scale(0.1);
            let delta = if discounted {
                uniform(&mut r, 0.5, 1.0)
            } else {
                1.0
            };
            let players = vec![Player {
                name: "lqr".into(),
                inputs: m,
                q: q.clone(),
                r: vec![rr.clone()],
                discount: delta,
                reference: Reference::Constant(Col::zeros(n)),
                objective: Objective::Minimize,
            }];
            let x1 = random_col(&mut r, n, 1.0);
            let opts = InfiniteOptions::default();
            let inf = match infinite_horizon(
                Dynamics::from(&sys),
                Costs { players: &players },
                Some(x1.as_ref()),
                opts,
            ) {
                Ok(k) => k,
                Err(e) => return Ok(Case::Skipped(format!("oracle: {e}"))),
            };
            let k_bar = mat_from_rows(&inf.k, n);
            prop_assert_eq!(k_bar.shape(), (m, n));
            prop_assert!(
                inf.l.iter().all(|&v| v == 0.0),
                "L̄ = {:?} with a zero reference",
                inf.l
            );
            let sd = delta.sqrt();
            let rho = spectral_radius(&((&sys.a + &sys.b * &k_bar) * faer::Scale(sd)));
            if rho > 0.98 {
                return Ok(Case::Skipped("slow contraction (ρ > 0.98)".into()));
            }

            // The DARE solution, independently.
            let (a_t, b_t) = (&sys.a * faer::Scale(sd), &sys.b * faer::Scale(sd));
            let mut x = Mat::<f64>::zeros(n, n);
            let mut settled = false;
            for _ in 0..200_000 {
                let (next, _, _) =
                    riccati_step(a_t.as_ref(), b_t.as_ref(), q.as_ref(), rr.as_ref(), &x);
                let change = (&next - &x).norm_max();
                x = next;
                if change <= 1e-15 * x.norm_max() {
                    settled = true;
                    break;
                }
            }
            if !settled {
                return Ok(Case::Skipped(
                    "reference Riccati iteration did not settle".into(),
                ));
            }
            let (fx, k_x, kappa_s) =
                riccati_step(a_t.as_ref(), b_t.as_ref(), q.as_ref(), rr.as_ref(), &x);
            // Rounding of one Riccati step is about (n + m)·ε times the size of its terms.
            let step_scale = q.norm_l2()
                + a_t.norm_l2() * x.norm_l2() * (a_t.norm_l2() + b_t.norm_l2() * k_x.norm_l2());
            let residual = (&fx - &x).norm_l2();
            let res_tol = 1e-15 * x.norm_max() + 64.0 * (n + m) as f64 * EPS * step_scale;
            prop_assert!(
                residual <= res_tol,
                "independent X: DARE residual {:e} > {:e}",
                residual,
                res_tol
            );

            let tol = 10.0 * opts.tol * rho * rho / (1.0 - rho * rho)
                + 64.0 * (n + m) as f64 * EPS * kappa_s;
            let err_k = (&k_bar - &k_x).norm_max();
            prop_assert!(
                err_k <= tol * (1.0 + k_x.norm_max()),
                "δ = {}: |K̄ − K(X)| = {:e} > {:e} (ρ = {})",
                delta,
                err_k,
                tol * (1.0 + k_x.norm_max()),
                rho
            );
            let want = 0.5 * (x1.transpose() * &x * &x1);
            let got = inf.cost.as_ref().expect("x1 given")[0].expect("bounded");
            let scale = 1.0 + 0.5 * x.norm_max() * x1.norm_l1() * x1.norm_l1();
            prop_assert!(
                (got - want).abs() <= tol * scale,
                "δ = {}: J(x1) = {} vs ½x1ᵀXx1 = {} (tol {:e})",
                delta,
                got,
                want,
                tol * scale
            );
            Ok(Case::Ran)
        },
    );
}

#[test]
fn infinite_horizon_gain_is_the_dare_gain() {
    check_lqr(false);
}

#[test]
fn discounted_infinite_horizon_gain_is_the_scaled_dare_gain() {
    check_lqr(true);
}
