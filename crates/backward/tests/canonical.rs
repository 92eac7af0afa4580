//! The K_t of Algorithm 1 is the canonical representative of interface.md: its block acting on
//! col(u_ini, y_ini) vanishes on the orthogonal complement of the restricted behavior B_{T_ini},
//!
//!   K_t[:, :d_0] (I − U Uᵀ) ≈ 0,  U = `pred.behavior_basis()` (orthonormal basis of B_{T_ini}),
//!
//! for every stage t of random games, and the same against B_{T_ini} computed independently from
//! the true system, as the range of [[I, 0], [T_{T_ini}, O_{T_ini}]] (`sysdata::behavior_matrix`).
//!
//! Tolerances (relative to ‖K_t[:, :d_0]‖_max).
//! * Against the predictors' own basis: the window block of G_t is formed as a product with Uᵀ,
//!   and every later term of K_t's window block (P^i_21, Ĝ, Z^i) inherits that row space up to
//!   rounding of about d_T·ε per product; the stage solve with H̃_t multiplies this by at most
//!   κ_H = max_t κ₁(H̃_t). Tolerance 64·d_T·ε·κ_H. Over 300 exploratory cases the largest ratio of
//!   the residual to d_T·ε·‖K_t[:, :d_0]‖ was 0.8.
//! * Against the true behavior: the data's basis and the system's differ by a rotation of about
//!   ε·κ, κ the larger of the data condition κ_data (theorem1.rs) and σ_1/σ_min of the system's
//!   behavior matrix; tolerance 64·d_T·ε·κ_H·κ. The largest observed ratio was 0.3.
//!
//! When T_ini·p = n the behavior is all of R^{d_0} and the property holds trivially; such cases
//! are counted apart and at least a third of the cases must have a nontrivial complement.

mod common;

use std::cell::Cell;

use common::{data_condition, solve, EPS, MAX_GAIN};
use ddgame_testkit::checks::{run_counted, Case};
use ddgame_testkit::sysdata::{behavior_matrix, range_projector, singular_values};
use ddgame_testkit::{game_shapes, random_game};
use faer::Mat;
use proptest::prelude::*;

#[test]
fn window_block_of_k_vanishes_off_the_behavior() {
    let nontrivial = Cell::new(0usize);
    let counts = run_counted("canonical", 48, 0.5, game_shapes(8), |shape| {
        let rg = random_game(&shape);
        let sys = rg
            .game
            .system
            .as_ref()
            .expect("random games carry the system");
        let s = match solve(&rg.game, rg.horizon) {
            Ok(s) => s,
            Err(why) => return Ok(Case::Skipped(why)),
        };
        if common::max_gain(&s.solver) > MAX_GAIN {
            return Ok(Case::Skipped("gains above 1e6".into()));
        }
        let d0 = s.pred.window_len();
        let basis = s.pred.behavior_basis();
        prop_assert_eq!(basis.nrows(), d0);
        prop_assert_eq!(basis.ncols(), rg.game.t_ini * rg.game.m() + sys.n());
        let w = behavior_matrix(sys, rg.game.t_ini);
        let sv = singular_values(w.as_ref());
        let kappa_w = sv[0] / sv[sv.len() - 1];
        // W has full column rank (T_ini ≥ lag); the cut 1e-13 keeps all of it while κ_W < 1e10.
        if kappa_w >= 1e10 {
            return Ok(Case::Skipped("behavior matrix ill-conditioned".into()));
        }
        if basis.ncols() < d0 {
            nontrivial.set(nontrivial.get() + 1);
        }
        let perp = Mat::<f64>::identity(d0, d0) - basis * basis.transpose();
        let true_perp = Mat::<f64>::identity(d0, d0) - range_projector(w.as_ref(), 1e-13);
        let d_t = s.solver.dims().d(rg.horizon + 1) as f64;
        let kappa_h = s.solver.info().max_condition.max(1.0);
        let tol_own = 64.0 * d_t * EPS * kappa_h;
        let tol_true = tol_own * data_condition(&s.pred).max(kappa_w);
        for t in 1..=rg.horizon {
            let kw = s.solver.k(t).get(.., ..d0);
            let scale = kw.norm_max();
            let err = (kw * &perp).norm_max();
            prop_assert!(
                err <= tol_own * scale,
                "t = {}: |K_t[:, :d0](I − UUᵀ)| = {:e} > {:e}",
                t,
                err,
                tol_own * scale
            );
            let err = (kw * &true_perp).norm_max();
            prop_assert!(
                err <= tol_true * scale,
                "t = {}: K_t[:, :d0] on the true complement of the behavior: {:e} > {:e}",
                t,
                err,
                tol_true * scale
            );
        }
        Ok(Case::Ran)
    });
    eprintln!(
        "canonical: {} of {} cases had B_Tini ≠ R^d0",
        nontrivial.get(),
        counts.ran
    );
    assert!(
        3 * nontrivial.get() >= counts.ran,
        "too few cases with a nontrivial complement"
    );
}
