//! The known-dynamics oracle against direct simulation, and its refusals.
//!
//! * `finite_horizon`'s J^i(x_1) is the cost of playing u_t = K̄_t x_t + L̄_t on the true system
//!   from x_1, summed directly by eq. (2.2) — on random games with constant and per-stage
//!   references and δ_i < 1 and = 1.
//! * `infinite_horizon` reports `NotConverged` when it is allowed 3 (or 1) steps, and
//!   `VaryingReference(i)` for a per-stage reference (which `finite_horizon` accepts).
//! * A scalar game whose player 1 has a concave stage problem (checked by hand and by direct
//!   simulation) gets `NotConvex`, not a stationary point passed off as an equilibrium.
//! * A scalar game whose P̄ leaves the floating-point range at the third step gets
//!   `Diverged(3)` in both horizons.
//!
//! Tolerance of the cost comparison: the value recursion evaluates exactly the closed loop of
//! the gains it computed (P̄^i_t = C_clᵀQ^iC_cl + K̄ᵀR^iK̄ + δ_iA_clᵀP̄^i_{t+1}A_cl, and s̄, w̄
//! likewise), so the conditioning of H̄ does not enter; only rounding does, about (n + m + p)·ε
//! per product and stage, relative to the size M of the cost's terms (Σ of |terms|,
//! `DirectCost::magnitude`): tol = 64·(n + m + p)·T·ε·(1 + M).

use ddgame_game::{mat_from_rows, Costs, Player, Reference, System};
use ddgame_oracle::{finite_horizon, infinite_horizon, Dynamics, InfiniteOptions, OracleError};
use ddgame_testkit::checks::{direct_costs, run_counted, Case};
use ddgame_testkit::{
    col, game_shapes, mat, paper_players, paper_system, random_game, scalar_player,
};
use faer::{Col, Mat};
use proptest::prelude::*;

const EPS: f64 = f64::EPSILON;

#[test]
fn finite_horizon_cost_is_the_cost_of_its_strategies() {
    run_counted("known cost", 48, 0.5, game_shapes(10), |shape| {
        let rg = random_game(&shape);
        let game = &rg.game;
        let sys = game.system.as_ref().expect("random games carry the system");
        let x1 = sys.x1.as_ref().expect("and x1");
        let horizon = rg.horizon;
        let known = match finite_horizon(
            Dynamics::from(sys),
            game.costs(),
            horizon,
            Some(x1.as_ref()),
            1e12,
        ) {
            Ok(k) => k,
            Err(e) => return Ok(Case::Skipped(format!("oracle: {e}"))),
        };
        let (n, m, p) = (sys.n(), sys.m(), sys.p());
        prop_assert_eq!(known.stages.len(), horizon);
        let mut x = x1.clone();
        let mut u_all = Mat::zeros(horizon, m);
        let mut y_all = Mat::zeros(horizon, p);
        for (t, st) in known.stages.iter().enumerate() {
            prop_assert_eq!(st.stage, t + 1);
            let u = mat_from_rows(&st.k, n) * &x + Col::from_fn(m, |i| st.l[i]);
            let y = &sys.c * &x + &sys.d * &u;
            x = &sys.a * &x + &sys.b * &u;
            u_all.row_mut(t).copy_from(u.transpose());
            y_all.row_mut(t).copy_from(y.transpose());
        }
        let direct = direct_costs(&game.players, u_all.as_ref(), y_all.as_ref());
        let cost = known.cost.as_ref().expect("x1 given");
        for (i, d) in direct.iter().enumerate() {
            let tol = 64.0 * (n + m + p) as f64 * horizon as f64 * EPS * (1.0 + d.magnitude);
            prop_assert!(
                (cost[i] - d.value).abs() <= tol,
                "player {}: J(x1) = {} vs direct {} (tol {:e}, varying reference: {})",
                i,
                cost[i],
                d.value,
                tol,
                shape.varying_reference
            );
        }
        Ok(Case::Ran)
    });
}

#[test]
fn infinite_horizon_that_cannot_settle_says_not_converged() {
    let sys = paper_system();
    let players = paper_players();
    let costs = Costs { players: &players };
    for max_iter in [1, 3] {
        let opts = InfiniteOptions {
            max_iter,
            ..InfiniteOptions::default()
        };
        match infinite_horizon(Dynamics::from(&sys), costs, None, opts) {
            Err(OracleError::NotConverged {
                iterations,
                change,
                tol,
            }) => {
                assert_eq!(iterations, max_iter);
                assert_eq!(tol, opts.tol);
                assert!(
                    change > tol,
                    "max_iter = {max_iter}: change {change} ≤ tol {tol}"
                );
            }
            other => panic!("max_iter = {max_iter}: expected NotConverged, got {other:?}"),
        }
    }
    // With the default budget the same game settles.
    let inf = infinite_horizon(
        Dynamics::from(&sys),
        costs,
        None,
        InfiniteOptions::default(),
    )
    .expect("the paper's game converges");
    assert!(inf.iterations > 3 && inf.change <= InfiniteOptions::default().tol);
}

#[test]
fn infinite_horizon_refuses_a_per_stage_reference() {
    let sys = paper_system();
    let mut players = paper_players();
    players[1].reference = Reference::PerStage(mat(&[&[0.4, 0.1, -0.2], &[-0.3, 0.0, 0.5]]));
    let costs = Costs { players: &players };
    assert_eq!(
        infinite_horizon(
            Dynamics::from(&sys),
            costs,
            None,
            InfiniteOptions::default()
        )
        .unwrap_err(),
        OracleError::VaryingReference(1)
    );
    // The finite-horizon game takes it for up to 3 stages, and says when it is too short.
    finite_horizon(Dynamics::from(&sys), costs, 3, None, 1e12).expect("3 stages are covered");
    assert_eq!(
        finite_horizon(Dynamics::from(&sys), costs, 4, None, 1e12).unwrap_err(),
        OracleError::ReferenceTooShort {
            player: 1,
            stages: 3,
            horizon: 4
        }
    );
}

/// Scalar two-player game: x⁺ = a x + b_1 u^1 + b_2 u^2, y = x + d_1 u^1 + d_2 u^2, δ = 1, zero
/// references. Player 2 reacts strongly at the last stage (q² = 10, d_2 = 1) and player 1 profits
/// from player 2's input (R^{12} = −5), so P̄^1 at the last stage is negative, and with b_1 = 2
/// player 1's problem one stage earlier is concave in u^1.
fn concave_game() -> (System, Vec<Player>) {
    let sys = System {
        a: mat(&[&[0.5]]),
        b: mat(&[&[2.0, 0.5]]),
        c: mat(&[&[1.0]]),
        d: mat(&[&[0.1, 1.0]]),
        x1: Some(col(&[1.0])),
    };
    (
        sys,
        vec![
            scalar_player("", 1.0, &[1.0, -5.0]),
            scalar_player("", 10.0, &[0.0, 1.0]),
        ],
    )
}

#[test]
fn a_concave_own_problem_is_reported_as_not_convex() {
    let (sys, players) = concave_game();
    let costs = Costs { players: &players };
    let dyns = Dynamics::from(&sys);
    // The last stage alone is convex (R^{ii} > 0 and nothing follows).
    let last = finite_horizon(dyns, costs, 1, None, 1e12).expect("T = 1 is convex");
    let k_last = mat_from_rows(&last.stages[0].k, 1);

    // By hand: (H̄_1)_{11} = d_1² q¹ + R^{11} + b_1² P̄^1_2 with P̄^1_2 from the last stage's gains.
    let (k1, k2) = (k_last[(0, 0)], k_last[(1, 0)]);
    let c_cl = 1.0 + 0.1 * k1 + 1.0 * k2;
    let p1 = c_cl * c_cl + k1 * k1 - 5.0 * k2 * k2;
    let h11 = 0.01 + 1.0 + 4.0 * p1;
    assert!(
        h11 < -10.0,
        "the construction: P̄^1_2 = {p1}, (H̄_1)_11 = {h11}"
    );

    // By simulation: player 1's two-stage cost is concave in u^1_1 (u^2_1 = 0, both players on
    // the last stage's equilibrium at t = 2), so no stationary point is a best response.
    let cost = |u11: f64| {
        let x1 = 1.0;
        let u1 = col(&[u11, 0.0]);
        let x2 = 0.5 * x1 + 2.0 * u11;
        let u2 = &k_last * col(&[x2]);
        let u = Mat::from_fn(2, 2, |t, j| if t == 0 { u1[j] } else { u2[j] });
        let y = Mat::from_fn(2, 1, |t, _| {
            let x = if t == 0 { x1 } else { x2 };
            x + 0.1 * u[(t, 0)] + 1.0 * u[(t, 1)]
        });
        direct_costs(&players, u.as_ref(), y.as_ref())[0].value
    };
    let curvature = cost(1.0) + cost(-1.0) - 2.0 * cost(0.0);
    assert!(
        (curvature - h11).abs() <= 1e-12 * h11.abs(),
        "second difference {curvature} vs (H̄_1)_11 = {h11}"
    );

    match finite_horizon(dyns, costs, 2, Some(col(&[1.0]).as_ref()), 1e12) {
        Err(OracleError::NotConvex { at, player }) => {
            assert_eq!(player, 0);
            assert_eq!(at, "at stage t = 1");
        }
        other => panic!("expected NotConvex at t = 1, got {other:?}"),
    }
    match infinite_horizon(dyns, costs, None, InfiniteOptions::default()) {
        Err(OracleError::NotConvex { player, .. }) => assert_eq!(player, 0),
        other => panic!("expected NotConvex, got {other:?}"),
    }
}

#[test]
/// x⁺ = 10¹⁰⁰ x with inputs that have no effect: P̄ grows by 10²⁰⁰ a step (1, 1 + 10²⁰⁰, then
/// past the largest f64) and the recursion stops at that third step with `Diverged`, in both
/// the finite and the infinite horizon, instead of carrying inf or NaN on.
fn a_value_that_leaves_the_floating_point_range_is_reported_as_diverged() {
    let sys = System {
        a: mat(&[&[1e100]]),
        b: mat(&[&[0.0]]),
        c: mat(&[&[1.0]]),
        d: mat(&[&[0.0]]),
        x1: Some(col(&[1.0])),
    };
    let players = vec![scalar_player("", 1.0, &[1.0])];
    let costs = Costs { players: &players };
    let dyns = Dynamics::from(&sys);
    match finite_horizon(dyns, costs, 5, None, 1e12) {
        Err(OracleError::Diverged(step)) => assert_eq!(step, 3),
        other => panic!("finite horizon: expected Diverged, got {other:?}"),
    }
    match infinite_horizon(dyns, costs, None, InfiniteOptions::default()) {
        Err(OracleError::Diverged(step)) => assert_eq!(step, 3),
        other => panic!("infinite horizon: expected Diverged, got {other:?}"),
    }
}
