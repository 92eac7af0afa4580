//! Theorem 1 and the remark after it: for initial data matched with x_1, the data-driven
//! equilibrium of Algorithm 1 and the known-dynamics equilibrium of the oracle (run on the true
//! system) are the same strategies,
//!
//!   (K_t)_{:,u_k} = K̄_t A^{t−k−1} B (k < t),  K_t col(u_ini, y_ini) = K̄_t A^{t−1} x_1,
//!   L_t = L̄_t,  J^{i*} = J^i(x_1),
//!
//! on random games (N 1–4, m_i 1–3, p 1–4, n 1–6, 1–3 trajectories, δ_i < 1 and = 1), with
//! constant and with time-varying references: the K-relations do not involve the references,
//! and L_t = L̄_t holds in general because the zero window (x_1 = 0) lies on the behavior, where
//! both strategies reduce to their constant parts (checked numerically, then tested here).
//!
//! Tolerances. Both sides are computed in floating point from different inputs (offline data
//! vs. (A, B, C, D)). The predictors carry a relative error of about κ_data·ε, where κ_data is
//! the conditioning of the factored data matrix (the larger of σ_1/σ_r of col(U_p, Y_p) on its
//! range and ‖H_L‖/(smallest future-input pivot), both in `PredictorInfo`); the stage solves
//! amplify it by at most κ_H = max_t κ₁(H̃_t) (`SolveInfo`), and each product of inner size
//! ≤ d_T adds γ_{d_T} ≈ d_T·ε. So every comparison is made at
//!   tol = 64 · d_T · ε · κ_data · κ_H · (1 + g),
//! relative to the scale of the compared quantity (g: the largest |entry| of the gains). Over
//! 300 exploratory cases the largest error was about 2·ε·κ_data·κ_H·(1 + g), so this leaves a
//! margin above 100 while a wrong gain (errors of order 1e-3 or more) is still caught.

mod common;

use std::cell::Cell;

use common::{
    data_condition, long_shapes, oracle_reason, predictors, solve, solve_with, tiny_discount_game,
    EPS, MAX_GAIN,
};
use ddgame_backward::BackwardError;
use ddgame_game::{mat_from_rows, Game, InitialWindow, Objective, Player, Reference, Trajectory};
use ddgame_oracle::{finite_horizon, infinite_horizon, Dynamics, InfiniteOptions, OracleError};
use ddgame_testkit::checks::{mat_pow, run_counted, Case};
use ddgame_testkit::sysdata::{random_col, rng, simulate_data};
use ddgame_testkit::{game_shapes, random_game, random_system};
use faer::{Col, Mat};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Theorem 1's relations between Algorithm 1 on the data of `game` and the oracle on its true
/// system, for the given horizon. Cases the oracle or the solver refuse, or with gains beyond
/// 1e6, are skipped.
fn compare_with_oracle(game: &Game, horizon: usize) -> Result<Case, TestCaseError> {
    let sys = game.system.as_ref().expect("random games carry the system");
    let x1 = sys.x1.as_ref().expect("and x1");
    let known = match finite_horizon(
        Dynamics::from(sys),
        game.costs(),
        horizon,
        Some(x1.as_ref()),
        1e12,
    ) {
        Ok(k) => k,
        Err(e) => return Ok(Case::Skipped(oracle_reason(&e))),
    };
    let s = match solve(game, horizon) {
        Ok(s) => s,
        Err(why) => return Ok(Case::Skipped(why)),
    };
    let (m, n) = (game.m(), sys.n());
    let k_bar: Vec<Mat<f64>> = known
        .stages
        .iter()
        .map(|st| mat_from_rows(&st.k, n))
        .collect();
    let l_bar: Vec<Col<f64>> = known
        .stages
        .iter()
        .map(|st| Col::from_fn(m, |i| st.l[i]))
        .collect();
    let g = common::max_gain(&s.solver)
        .max(k_bar.iter().map(|k| k.norm_max()).fold(0.0, f64::max))
        .max(l_bar.iter().map(|l| l.norm_max()).fold(0.0, f64::max));
    if g > MAX_GAIN {
        return Ok(Case::Skipped("gains above 1e6".into()));
    }
    let d_t = s.solver.dims().d(horizon + 1) as f64;
    let kappa_h = s.solver.info().max_condition.max(1.0);
    let tol = 64.0 * d_t * EPS * data_condition(&s.pred) * kappa_h * (1.0 + g);
    let d0 = s.pred.window_len();
    let z0 = &s.z0;
    for t in 1..=horizon {
        let k_t = s.solver.k(t);
        prop_assert_eq!(k_t.shape(), (m, d0 + (t - 1) * m));
        // (K_t)_{:,u_k} = K̄_t A^{t−k−1} B.
        for k in 1..t {
            let want = &k_bar[t - 1] * mat_pow(sys.a.as_ref(), t - k - 1) * &sys.b;
            let got = k_t.get(.., d0 + (k - 1) * m..d0 + k * m);
            let err = (got - &want).norm_max();
            prop_assert!(
                err <= tol * (1.0 + want.norm_max()),
                "t = {}, k = {}: |K_t u_k-block − K̄_t A^(t−k−1) B| = {:e} > {:e}",
                t,
                k,
                err,
                tol
            );
        }
        // K_t col(u_ini, y_ini) = K̄_t A^{t−1} x_1.
        let want = &k_bar[t - 1] * mat_pow(sys.a.as_ref(), t - 1) * x1;
        let got = k_t.get(.., ..d0) * z0;
        let scale = 1.0 + want.norm_max() + g * z0.norm_max();
        let err = (&got - &want).norm_max();
        prop_assert!(
            err <= tol * scale,
            "t = {}: |K_t z0 − K̄_t A^(t−1) x1| = {:e} > {:e}",
            t,
            err,
            tol * scale
        );
        // L_t = L̄_t (constant and time-varying references alike).
        let err = (s.solver.l(t) - &l_bar[t - 1]).norm_max();
        prop_assert!(
            err <= tol * (1.0 + l_bar[t - 1].norm_max()),
            "t = {}: |L_t − L̄_t| = {:e} > {:e} (varying reference: {})",
            t,
            err,
            tol,
            !game.costs().constant_references()
        );
    }
    // J^{i*} (Theorem 2's quadratic form at z0) = J^i(x_1) of the known game.
    let cost = known.cost.as_ref().expect("x1 given");
    for (i, &c) in cost.iter().enumerate() {
        let got = s.solver.cost(i, z0.as_ref());
        prop_assert!(
            (got - c).abs() <= tol * (1.0 + c.abs()),
            "player {}: J* = {} from data, {} known (tol {:e})",
            i,
            got,
            c,
            tol
        );
    }
    Ok(Case::Ran)
}

#[test]
fn data_driven_and_known_equilibria_coincide() {
    // Cases that ran with a time-varying reference, and with some δ_i < 1.
    let (varying, discounted) = (Cell::new(0usize), Cell::new(0usize));
    let counts = run_counted("theorem1", 48, 0.5, game_shapes(8), |shape| {
        let rg = random_game(&shape);
        let case = compare_with_oracle(&rg.game, rg.horizon)?;
        if case == Case::Ran {
            varying.set(varying.get() + usize::from(shape.varying_reference));
            discounted.set(discounted.get() + usize::from(!shape.unit_discount));
        }
        Ok(case)
    });
    eprintln!(
        "theorem1: of {} cases, {} with time-varying references, {} with δ_i < 1",
        counts.ran,
        varying.get(),
        discounted.get()
    );
    assert!(4 * varying.get() >= counts.ran && 4 * (counts.ran - varying.get()) >= counts.ran);
    assert!(
        4 * discounted.get() >= counts.ran && 4 * (counts.ran - discounted.get()) >= counts.ran
    );
}

/// The same relations with every discount 1e-40 and horizons 6–20 (`tiny_discount_game`).
#[test]
fn tiny_discounts_give_the_known_equilibrium() {
    run_counted("theorem1, δ = 1e-40", 48, 0.5, long_shapes(), |shape| {
        let rg = tiny_discount_game(&shape);
        compare_with_oracle(&rg.game, rg.horizon)
    });
}

/// Theorem 1 (i) includes "the same set of FNEs, including when it is empty": with the cross
/// weights R^{ij} (i ≠ j) of random games scaled by 30–300, a player's stage problem often
/// becomes non-convex in their own input. The data-driven solver and the oracle must then refuse
/// at the same stage for the same player, and agree on the gains whenever both succeed. (H̃_t and
/// H̄_t are the same matrix in different coordinates, and both are checked stage by stage from
/// t = T down, players in order, so the first refusal is the same.) Both outcomes must occur.
#[test]
fn solver_and_oracle_refuse_the_same_non_convex_games() {
    let refused = Cell::new(0usize);
    let shapes = (
        game_shapes(6),
        prop::sample::select(vec![30.0, 100.0, 300.0]),
    )
        .prop_filter("two or more players", |(s, _)| s.inputs.len() >= 2);
    let counts = run_counted(
        "theorem1 (strong cross weights)",
        48,
        0.5,
        shapes,
        |(shape, factor)| {
            let mut rg = random_game(&shape);
            let n_players = rg.game.n_players();
            for i in 0..n_players {
                for j in (0..n_players).filter(|&j| j != i) {
                    let scaled = &rg.game.players[i].r[j] * faer::Scale(factor);
                    rg.game.players[i].r[j] = scaled;
                }
            }
            let game = &rg.game;
            let sys = game.system.as_ref().expect("random games carry the system");
            let known = finite_horizon(Dynamics::from(sys), game.costs(), rg.horizon, None, 1e12);
            let pred = match predictors(game, rg.horizon) {
                Ok(p) => p,
                Err(why) => return Ok(Case::Skipped(why)),
            };
            match (known, solve_with(game, pred, rg.horizon)) {
                (Ok(_), Ok(_)) => compare_with_oracle(game, rg.horizon),
                (
                    Err(OracleError::NotConvex { at, player }),
                    Err(BackwardError::NotConvex { stage, player: p }),
                ) => {
                    prop_assert_eq!(at, format!("at stage t = {stage}"));
                    prop_assert_eq!(player, p);
                    refused.set(refused.get() + 1);
                    Ok(Case::Ran)
                }
                (Err(OracleError::Singular { .. }), Err(BackwardError::Singular { .. })) => {
                    Ok(Case::Skipped("both singular".into()))
                }
                (known, solved) => Err(TestCaseError::fail(format!(
                    "oracle and solver disagree: oracle {:?}, solver {:?}",
                    known.map(|_| ()),
                    solved.map(|_| ())
                ))),
            }
        },
    );
    eprintln!(
        "theorem1 (strong cross weights): {} of {} refused by both",
        refused.get(),
        counts.ran
    );
    assert!(
        refused.get() >= 4 && counts.ran - refused.get() >= 4,
        "both outcomes must occur"
    );
}

/// N = 1, C = I, D = 0, zero reference, δ = 1 (plain LQR) with T_ini = 1: the window (u_0, y_0)
/// = (u_0, x_0) spans all of R^{m+n}, so Theorem 1 fixes the whole first-stage gain,
/// K_1(T) = K̄_1(T) [B, A]; and K̄_1(T) → K̄ (the DARE gain) as T grows, so on a long horizon
/// K_1(T) z0 ≈ K̄ x_1.
///
/// Tolerances: the exact relation at 64·d·ε·κ_data·κ_H·(1 + g) as above; the limit at 1e-10,
/// for T = 60 with the closed loop contracting (ρ(A + BK̄) < 0.7 is required, else the seed is
/// passed over), so ‖K̄_1(T) − K̄‖ ~ ρ^{2T} ≪ 1e-10 (the oracle itself stops at a relative change of 1e-12).
#[test]
fn long_horizon_single_player_gain_from_data_is_the_lqr_gain() {
    let horizon = 60;
    let mut checked = 0;
    for seed in 0..40u64 {
        if checked == 6 {
            break;
        }
        let mut r = rng(1000 + seed);
        let n = 1 + (seed as usize % 4);
        let m = 1 + (seed as usize % 2);
        let mut sys = random_system(&mut r, n, m, n, 0.9);
        sys.c = Mat::identity(n, n);
        sys.d = Mat::zeros(n, m);
        let x0 = random_col(&mut r, n, 1.0);
        let u0 = Mat::from_fn(1, m, |_, j| 0.3 * (j as f64 + 1.0));
        let (y_ini, x1) = sys.simulate(x0.as_ref(), u0.as_ref());
        sys.x1 = Some(x1.clone());
        let len = m * (1 + horizon) + n + 20 + horizon;
        let data: Vec<Trajectory> = simulate_data(&sys, &mut r, seed, &[len], 1.0);
        let player = Player {
            name: "lqr".into(),
            inputs: m,
            q: Mat::identity(n, n),
            r: vec![Mat::<f64>::identity(m, m) * faer::Scale(0.5)],
            discount: 1.0,
            reference: Reference::Constant(Col::zeros(n)),
            objective: Objective::Minimize,
        };
        let game = Game::new(
            1,
            vec![player],
            data,
            InitialWindow { u: u0, y: y_ini },
            Some(sys.clone()),
        )
        .expect("valid game");
        let inf = infinite_horizon(
            Dynamics::from(&sys),
            game.costs(),
            None,
            InfiniteOptions::default(),
        )
        .expect("LQR converges");
        let k_inf = mat_from_rows(&inf.k, n);
        let rho = ddgame_testkit::spectral_radius(&(&sys.a + &sys.b * &k_inf));
        if rho >= 0.7 {
            continue;
        }
        let s = solve(&game, horizon).expect("LQR from data");
        let known =
            finite_horizon(Dynamics::from(&sys), game.costs(), horizon, None, 1e12).unwrap();
        let k_bar_1 = mat_from_rows(&known.stages[0].k, n);
        let mut ba = Mat::zeros(n, m + n);
        ba.get_mut(.., ..m).copy_from(&sys.b);
        ba.get_mut(.., m..).copy_from(&sys.a);
        let k1 = s.solver.k(1);
        let g = k1.norm_max().max(1.0);
        let tol = 64.0
            * s.solver.dims().d(horizon + 1) as f64
            * EPS
            * data_condition(&s.pred)
            * s.solver.info().max_condition.max(1.0)
            * (1.0 + g);
        let err_exact = (k1 - &k_bar_1 * &ba).norm_max();
        assert!(
            err_exact <= tol * (1.0 + (&k_bar_1 * &ba).norm_max()),
            "seed {seed}: K_1(T) vs K̄_1(T)[B A]: {err_exact:e} > {tol:e}"
        );
        let err_limit = (k1 * &s.z0 - &k_inf * &x1).norm_max();
        assert!(
            err_limit <= 1e-10 * (1.0 + x1.norm_max()),
            "seed {seed}: K_1(T) z0 vs K̄ x1: {err_limit:e}"
        );
        eprintln!("seed {seed}: n = {n}, m = {m}, ρ(A + BK̄) = {rho:.2}, exact {err_exact:.1e} (tol {tol:.1e}), limit {err_limit:.1e}");
        checked += 1;
    }
    assert_eq!(checked, 6, "too few systems with a contracting closed loop");
}
