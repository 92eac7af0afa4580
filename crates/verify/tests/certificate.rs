//! The Nash certificate against what it must find.
//!
//! * Algorithm 1's equilibrium of random games of the test kit has regret 0 for every player,
//!   over the whole game and in every subgame on the played path, to 1e-10·(1 + |J^i|), and the
//!   profile's value is Theorem 2's J^{i*} (the solver's cost) to the same tolerance. Why that
//!   tolerance: the certificate and the solver evaluate the same quadratic forms by different
//!   products; with gains below 1e6 (larger ones are skipped as ill-conditioned games, and
//!   counted) rounding stays far below it.
//! * A profile that is not Nash — one player's K_1, L_1 perturbed by 1 % — gets a clearly
//!   positive regret for that player: above 1e3 times the tolerance that Nash profiles meet.
//! * The infinite-horizon known equilibrium u = K̄x + L̄ on the true system has regret 0
//!   (1e-8 relative, the tolerance of the oracle's iteration) and its cost is the oracle's
//!   J^i(x_1).
//! * The paper's receding-horizon profiles played on the true system: ε(T) is visible at short
//!   horizons (T = 3 is the one whose closed-loop cost is 664 for player 2) and falls with T from
//!   T = 10 on, to below 1e-10·|J| at T = 50.

use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_hankel::{predictors_for_horizon, RankOptions};
use ddgame_horizon::window_gains;
use ddgame_oracle::{infinite_horizon, Dynamics, InfiniteOptions};
use ddgame_testkit::checks::{run_counted, Case};
use ddgame_testkit::{game_shapes, paper_game, random_game};
use ddgame_verify::{finite_regret, infinite_regret, window_on_system, StageStrategy};
use faer::Col;
use proptest::prelude::*;

#[test]
fn algorithm_1_equilibria_have_zero_regret_and_perturbed_ones_do_not() {
    run_counted("finite regret", 32, 0.5, game_shapes(8), |shape| {
        let rg = random_game(&shape);
        let game = &rg.game;
        let horizon = rg.horizon;
        let Ok((pred, _)) =
            predictors_for_horizon(&game.data, game.t_ini, horizon, &RankOptions::default())
        else {
            return Ok(Case::Skipped("predictors".into()));
        };
        let mut solver = Solver::new(Dims::for_game(game, horizon), SolverSettings::default());
        if solver.solve(&pred, game.costs(), horizon).is_err() {
            return Ok(Case::Skipped("solver".into()));
        }
        let gains = (1..=horizon)
            .map(|t| solver.k(t).norm_max().max(solver.l(t).norm_max()))
            .fold(0.0, f64::max);
        if gains > 1e6 {
            return Ok(Case::Skipped("ill-conditioned".into()));
        }
        let z0 = game.initial.stacked();
        let stages: Vec<StageStrategy> = (1..=horizon)
            .map(|t| StageStrategy {
                k: solver.k(t).to_owned(),
                l: solver.l(t).to_owned(),
            })
            .collect();
        let cert = finite_regret(&pred, game.costs(), &stages, z0.as_ref())
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        for (i, r) in cert.players.iter().enumerate() {
            let j = solver.cost(i, z0.as_ref());
            let tol = 1e-10 * (1.0 + j.abs());
            let cost = r.cost.expect("finite");
            prop_assert!(
                (cost - j).abs() <= tol,
                "player {i}: value {cost} vs J* {j}"
            );
            let regret = r.regret.expect("finite");
            prop_assert!(
                regret.abs() <= tol,
                "player {i}: regret {regret:e} (J = {j})"
            );
            for (t, stage) in cert.stages.iter().enumerate() {
                prop_assert!(
                    stage[i].abs() <= tol,
                    "player {i}, stage {}: {:e}",
                    t + 1,
                    stage[i]
                );
            }
        }
        // Player 0's first-stage gains off by 1 %: a deviation pays.
        let mut k1 = stages[0].k.clone();
        let rows = game.players[0].inputs;
        for r in 0..rows {
            for c in 0..k1.ncols() {
                k1[(r, c)] *= 1.01;
            }
        }
        let mut l1 = stages[0].l.clone();
        for r in 0..rows {
            l1[r] = 1.01 * l1[r] + 0.01;
        }
        let moved = (&k1 - &stages[0].k).norm_l2() + (&l1 - &stages[0].l).norm_l2();
        let mut perturbed = stages.clone();
        perturbed[0] = StageStrategy { k: k1, l: l1 };
        let cert = finite_regret(&pred, game.costs(), &perturbed, z0.as_ref())
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let r = &cert.players[0];
        let (cost, regret) = (r.cost.unwrap(), r.regret.unwrap());
        if moved > 1e-6 {
            // Far above the rounding level that Nash profiles show.
            let floor = 1e3 * 1e-10 * (1.0 + cost.abs());
            prop_assert!(
                regret > floor,
                "perturbed profile: regret {regret:e} (J = {cost})"
            );
        }
        Ok(Case::Ran)
    });
}

#[test]
fn the_known_infinite_equilibrium_has_zero_regret_on_its_system() {
    run_counted("infinite regret", 32, 0.5, game_shapes(4), |mut shape| {
        // Discounted, with constant references: the infinite-horizon costs are finite.
        shape.unit_discount = false;
        shape.varying_reference = false;
        let rg = random_game(&shape);
        let game = &rg.game;
        let sys = game.system.as_ref().unwrap();
        let x1 = sys.x1.as_ref().unwrap();
        let Ok(fne) = infinite_horizon(
            Dynamics::from(sys),
            game.costs(),
            Some(x1.as_ref()),
            InfiniteOptions::default(),
        ) else {
            return Ok(Case::Skipped("oracle".into()));
        };
        let k = ddgame_game::mat_from_rows(&fne.k, sys.n());
        let l = Col::from_fn(fne.l.len(), |i| fne.l[i]);
        let regrets = infinite_regret(
            Dynamics::from(sys),
            game.costs(),
            k.as_ref(),
            l.as_ref(),
            x1.as_ref(),
        )
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
        for (i, r) in regrets.iter().enumerate() {
            let want = fne.cost.as_ref().unwrap()[i].unwrap();
            let tol = 1e-8 * (1.0 + want.abs());
            let Some(cost) = r.cost else {
                return Ok(Case::Skipped("unstable equilibrium".into()));
            };
            prop_assert!(
                (cost - want).abs() <= tol,
                "player {i}: {cost} vs oracle {want}"
            );
            let regret = r.regret.unwrap();
            prop_assert!(regret.abs() <= tol, "player {i}: regret {regret:e}");
        }
        Ok(Case::Ran)
    });
}

#[test]
fn receding_horizon_profiles_approach_nash_on_the_true_system() {
    let game = paper_game(500, 1);
    let sys = game.system.as_ref().unwrap();
    let x1 = sys.x1.as_ref().unwrap();
    let (pred, _) =
        predictors_for_horizon(&game.data, game.t_ini, 50, &RankOptions::default()).unwrap();
    let gains = window_gains(&pred, game.costs(), 50, 1e12).unwrap();
    let joint = window_on_system(sys, game.t_ini, None);
    let z0 = game.initial.stacked();
    let xi1 = joint.start(x1.as_ref(), z0.as_ref());
    let mut eps = Vec::new();
    for t in [3usize, 10, 20, 30, 50] {
        let k = joint.lift(gains.k(t));
        let r = infinite_regret(
            joint.dynamics(),
            game.costs(),
            k.as_ref(),
            gains.l(t),
            xi1.as_ref(),
        )
        .unwrap();
        let worst = r
            .iter()
            .map(|r| r.relative.unwrap_or(f64::INFINITY))
            .fold(0.0, f64::max);
        eprintln!("T = {t}: max_i regret/|J| = {worst:.3e}");
        eps.push(worst);
    }
    assert!(eps[0] > 1e-2, "T = 3 is far from Nash: {:e}", eps[0]);
    for w in eps.windows(2) {
        assert!(w[1] < w[0], "ε(T) must fall from T = 10 on: {eps:?}");
    }
    assert!(*eps.last().unwrap() < 1e-10, "T = 50: {eps:?}");
}
