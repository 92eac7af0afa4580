//! The output of Algorithm 1 is a feedback Nash equilibrium of the true game.
//!
//! Every player following u_t = K_t U_{t−1} + L_t on the TRUE system from x_1 (U_{t−1} built
//! from the actual u_ini, y_ini, u_1, …, u_{t−1}) pays, by direct summation of eq. (2.2), the
//! J^{i*} = ½ U_0ᵀ P^i_1 U_0 + (S^i_1)ᵀ U_0 + w^i_1 the solver reports; and when one player adds
//! δu to their input at one stage s while everybody keeps their feedback strategy (so the other
//! players' later inputs react to it through U), that player's cost does not go down. Since the
//! continuation is affine in δu and the own block of H̃_s is positive definite, the change is
//! exactly ½ δ_i^{s−1} δuᵀ (H̃_s)_{u^i,u^i} δu: even in δu (no first-order term — the
//! stationarity that makes it an equilibrium) and strictly positive. Both are checked.
//!
//! ΔJ is computed two ways: as the difference of the two direct sums (the literal check), and
//! from the deviation's own response (Δu, Δy), which propagates linearly through the closed loop,
//! as ½ Σ δ_i^{t−1}[Δyᵀ Q^i (2e + Δy) + Σ_j Δu^jᵀ R^{ij}(2u^j + Δu^j)], e = y − l^i. The second
//! avoids the cancellation of two large costs (games with |J| ~ 1e9 occur once the cross
//! weights are scaled up), so it is the one that can resolve a small strict increase.
//!
//! Tolerances.
//! * Cost equality: the gains carry the error tol_K = 64·d_T·ε·κ_data·κ_H·(1 + g) of theorem1.rs
//!   (κ_data: conditioning of the data factorization, κ_H: max_t κ₁(H̃_t), g: largest gain); a
//!   relative error η in the inputs changes a quadratic cost by about η times its size, so
//!   |J_direct − J*| ≤ tol_K·(1 + M), with M the cost's magnitude (Σ of |terms|, which also
//!   bounds the rounding of the direct sum).
//! * Rounding of a sum of T stages of (p + m)² products is at most 8·(p + m)²·T·ε times the
//!   magnitude of its terms: `round` = that for M + M' (the two direct sums), `round_lin` for the
//!   terms of the response formula. Inexact gains leave a first-order term of at most
//!   `allow` = tol_K·(1 + M)·|δu|.
//! * "Never decreases": ΔJ_direct ≥ −(round + allow) and ΔJ_response ≥ −(round_lin + allow), for
//!   |δu| = 1e-6 (ΔJ near the rounding floor), 1e-2 and 1, both signs.
//! * The two agree: |ΔJ_direct − ΔJ_response| ≤ round + round_lin.
//! * "Strictly increases" for |δu| = 1e-2: ΔJ_response(±δu) > round_lin (ΔJ is of order
//!   1e-4·δ_i^{s−1}·λ_min((H̃_s)_{u^i,u^i}); `allow` is left out because it is a worst-case bound
//!   that can exceed this when κ_data·κ_H is large, while the first-order term actually measured
//!   stays near 1e-14).
//! * Even in δu: |ΔJ_response(δu) − ΔJ_response(−δu)| ≤ 2·(round_lin + allow).

mod common;

use common::{closed_loop, data_condition, deviation_response, solve, Deviation, EPS, MAX_GAIN};
use ddgame_backward::{BackwardError, Dims, Solver, SolverSettings};
use ddgame_game::{uniform_inputs, Game, InitialWindow, System, Trajectory};
use ddgame_hankel::{predictors_for_horizon, RankOptions};
use ddgame_testkit::checks::{direct_costs, run_counted, Case, DirectCost};
use ddgame_testkit::sysdata::{random_col, rng};
use ddgame_testkit::{col, game_shapes, mat, random_game, scalar_player};
use faer::{Col, MatRef};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// J^i(u + Δu, y + Δy) − J^i(u, y) of player `i`, summed term by term as
/// ½ Σ_t δ_i^{t−1} [Δy_tᵀ Q^i (2(y_t − l^i_t) + Δy_t) + Σ_j Δu^jᵀ R^{ij} (2u^j_t + Δu^j_t)],
/// with the magnitude of its terms (as in `DirectCost`).
fn cost_change(
    game: &Game,
    i: usize,
    (u, y): (MatRef<'_, f64>, MatRef<'_, f64>),
    (du, dy): (MatRef<'_, f64>, MatRef<'_, f64>),
) -> DirectCost {
    let pl = &game.players[i];
    let offsets = game.input_offsets();
    let p = game.p();
    let (mut value, mut magnitude, mut weight) = (0.0, 0.0, 1.0);
    for t in 1..=u.nrows() {
        let l = pl.reference.at(t).expect("reference covers the horizon");
        let (mut v, mut mag) = (0.0, 0.0);
        for r in 0..p {
            for c in 0..p {
                let term =
                    dy[(t - 1, r)] * pl.q[(r, c)] * (2.0 * (y[(t - 1, c)] - l[c]) + dy[(t - 1, c)]);
                v += term;
                mag += term.abs();
            }
        }
        for (j, rij) in pl.r.iter().enumerate() {
            let o = offsets[j];
            for r in 0..rij.nrows() {
                for c in 0..rij.ncols() {
                    let term = du[(t - 1, o + r)]
                        * rij[(r, c)]
                        * (2.0 * u[(t - 1, o + c)] + du[(t - 1, o + c)]);
                    v += term;
                    mag += term.abs();
                }
            }
        }
        value += 0.5 * weight * v;
        magnitude += 0.5 * weight * mag;
        weight *= pl.discount;
    }
    DirectCost { value, magnitude }
}

/// Checks that Algorithm 1's strategies are a feedback Nash equilibrium of `game`'s true system
/// (see the module comment); deviation directions are drawn from `seed`.
fn check_nash(game: &Game, horizon: usize, seed: u64) -> Result<Case, TestCaseError> {
    let sys = game.system.as_ref().expect("random games carry the system");
    let s = match solve(game, horizon) {
        Ok(s) => s,
        Err(why) => return Ok(Case::Skipped(why)),
    };
    let g = common::max_gain(&s.solver);
    if g > MAX_GAIN {
        return Ok(Case::Skipped("gains above 1e6".into()));
    }
    let (m, p) = (game.m(), game.p());
    let tol_k = 64.0
        * s.solver.dims().d(horizon + 1) as f64
        * EPS
        * data_condition(&s.pred)
        * s.solver.info().max_condition.max(1.0)
        * (1.0 + g);
    let z0 = s.z0.as_ref();

    // Everybody on the equilibrium: direct cost = J^{i*}.
    let (u, y) = closed_loop(sys, &s.solver, z0, None);
    let base = direct_costs(&game.players, u.as_ref(), y.as_ref());
    for (i, c) in base.iter().enumerate() {
        let j_star = s.solver.cost(i, z0);
        prop_assert!(
            (j_star - c.value).abs() <= tol_k * (1.0 + c.magnitude),
            "player {}: direct cost {} vs J* {} (tol {:e})",
            i,
            c.value,
            j_star,
            tol_k * (1.0 + c.magnitude)
        );
    }

    // One player deviates at one stage; the others keep their feedback strategies.
    let mut r = rng(seed ^ 0x5eed_0fda);
    let offsets = game.input_offsets();
    let rounding = 8.0 * ((p + m) * (p + m) * horizon) as f64 * EPS;
    for (i, pl) in game.players.iter().enumerate() {
        for stage in 1..=horizon {
            let dir = random_col(&mut r, pl.inputs, 1.0);
            let dir = &dir * faer::Scale(1.0 / dir.norm_l2().max(1e-300));
            for &h in &[1e-6, 1e-2, 1.0] {
                // ΔJ as the difference of two direct sums, and from the deviation's response.
                let (mut dj, mut dl) = ([0.0; 2], [0.0; 2]);
                let (mut round, mut round_lin) = (0.0f64, 0.0f64);
                let allow = tol_k * (1.0 + base[i].magnitude) * h;
                for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
                    let delta: Col<f64> = &dir * faer::Scale(sign * h);
                    let dev = Deviation {
                        stage,
                        offset: offsets[i],
                        delta: delta.as_ref(),
                    };
                    let (u2, y2) = closed_loop(sys, &s.solver, z0, Some(&dev));
                    let c2 = direct_costs(&game.players, u2.as_ref(), y2.as_ref())[i];
                    dj[k] = c2.value - base[i].value;
                    let (du, dy) = deviation_response(sys, &s.solver, z0.nrows(), &dev);
                    let lin = cost_change(
                        game,
                        i,
                        (u.as_ref(), y.as_ref()),
                        (du.as_ref(), dy.as_ref()),
                    );
                    dl[k] = lin.value;
                    round = round.max(rounding * (base[i].magnitude + c2.magnitude));
                    round_lin = round_lin.max(rounding * lin.magnitude);
                    prop_assert!(
                        dj[k] >= -(round + allow) && dl[k] >= -(round_lin + allow),
                        "player {} gains {:e} (direct) / {:e} (response) by deviating {:e} at stage {} (tol {:e} / {:e})",
                        i, -dj[k], -dl[k], sign * h, stage, round + allow, round_lin + allow
                    );
                    prop_assert!(
                        (dj[k] - dl[k]).abs() <= round + round_lin,
                        "player {}, stage {}, δu = {:e}: ΔJ direct {:e} vs from the response {:e}",
                        i,
                        stage,
                        sign * h,
                        dj[k],
                        dl[k]
                    );
                }
                if h == 1e-2 {
                    prop_assert!(
                        dl[0] > round_lin && dl[1] > round_lin,
                        "player {}, stage {}: a deviation of 1e-2 changes the cost by only {:e}, {:e} (rounding {:e})",
                        i, stage, dl[0], dl[1], round_lin
                    );
                }
                prop_assert!(
                    (dl[0] - dl[1]).abs() <= 2.0 * (round_lin + allow),
                    "player {}, stage {}, |δu| = {:e}: first-order term {:e} (tol {:e})",
                    i,
                    stage,
                    h,
                    (dl[0] - dl[1]) / 2.0,
                    round_lin + allow
                );
            }
        }
    }
    Ok(Case::Ran)
}

#[test]
fn algorithm_1_is_a_feedback_nash_equilibrium_of_the_true_game() {
    run_counted("nash", 32, 0.5, game_shapes(8), |shape| {
        let rg = random_game(&shape);
        check_nash(&rg.game, rg.horizon, shape.seed)
    });
}

/// The same with the cross weights R^{ij} (i ≠ j) scaled by 30–300, so that they are strongly
/// indefinite: whenever the solver does not refuse the game (every own block of H̃_t positive
/// definite), its answer is still an equilibrium. About 40 % of these games are refused
/// (`NotConvex`, see theorem1.rs), so only 30 % of the cases are required to run.
#[test]
fn with_indefinite_cross_weights_an_accepted_game_is_an_equilibrium() {
    let shapes = (
        game_shapes(6),
        prop::sample::select(vec![30.0, 100.0, 300.0]),
    )
        .prop_filter("two or more players", |(s, _)| s.inputs.len() >= 2);
    run_counted(
        "nash (strong cross weights)",
        32,
        0.3,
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
            check_nash(&rg.game, rg.horizon, shape.seed)
        },
    );
}

/// A scalar two-player game (n = p = 1, m_1 = m_2 = 1, T = 2, δ = 1, zero references)
/// built so that player 1's second stage value is concave: player 2 reacts strongly at t = 2
/// (q² = 10, d_2 = 1), and player 1 gains from player 2's input (R^{12} = −5), so P^1_2 < 0 and
/// with b_1 = 2 player 1's stage-1 problem is concave in u^1_1. Worked out by hand below; the
/// solver must refuse it rather than return the stationary point.
#[test]
fn a_stage_problem_concave_in_the_own_input_is_refused() {
    let (a, b1, b2, d1, d2) = (0.5, 2.0, 0.5, 0.1, 1.0);
    let (q1, q2, r11, r12, r22) = (1.0, 10.0, 1.0, -5.0, 1.0);
    // Stage 2: H u = −G x with H = [[d1²q1 + r11, d1 d2 q1], [d1 d2 q2, d2²q2 + r22]], G = [d1 q1; d2 q2].
    let h = [
        [d1 * d1 * q1 + r11, d1 * d2 * q1],
        [d1 * d2 * q2, d2 * d2 * q2 + r22],
    ];
    let det = h[0][0] * h[1][1] - h[0][1] * h[1][0];
    let k1 = -(h[1][1] * d1 * q1 - h[0][1] * d2 * q2) / det;
    let k2 = -(h[0][0] * d2 * q2 - h[1][0] * d1 * q1) / det;
    let c_cl = 1.0 + d1 * k1 + d2 * k2;
    let p1_2 = q1 * c_cl * c_cl + r11 * k1 * k1 + r12 * k2 * k2;
    // Player 1's own block at stage 1: d1² q1 + r11 + b1² P^1_2.
    let h11 = d1 * d1 * q1 + r11 + b1 * b1 * p1_2;
    assert!(
        p1_2 < 0.0 && h11 < -10.0,
        "the construction: P^1_2 = {p1_2}, (H̃_1)_11 = {h11}"
    );

    let mut sys = System {
        a: mat(&[&[a]]),
        b: mat(&[&[b1, b2]]),
        c: mat(&[&[1.0]]),
        d: mat(&[&[d1, d2]]),
        x1: None,
    };
    let u = uniform_inputs(7, 60, 2, 1.0);
    let (y, _) = sys.simulate(col(&[0.3]).as_ref(), u.as_ref());
    let u_ini = mat(&[&[0.2, -0.4]]);
    let (y_ini, x1) = sys.simulate(col(&[1.0]).as_ref(), u_ini.as_ref());
    sys.x1 = Some(x1);
    let game = Game::new(
        1,
        vec![
            scalar_player("1", q1, &[r11, r12]),
            scalar_player("2", q2, &[0.0, r22]),
        ],
        vec![Trajectory::new(u, y)],
        InitialWindow { u: u_ini, y: y_ini },
        Some(sys),
    )
    .expect("valid game");
    let (pred, _) = predictors_for_horizon(&game.data, 1, 2, &RankOptions::default()).unwrap();
    let mut solver = Solver::new(
        Dims {
            inputs: vec![1, 1],
            outputs: 1,
            t_ini: 1,
            t_max: 2,
        },
        SolverSettings::default(),
    );
    // The one-stage game is convex (R^{ii} > 0 and nothing follows).
    solver
        .solve(&pred, game.costs(), 1)
        .expect("T = 1 is convex");
    assert_eq!(
        solver.solve(&pred, game.costs(), 2),
        Err(BackwardError::NotConvex {
            stage: 1,
            player: 0
        })
    );
    assert_eq!(
        solver.horizon(),
        0,
        "no gains are left to read after a refusal"
    );
}
