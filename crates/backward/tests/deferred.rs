//! Gathered P updates (`SolverSettings::deferred_stages`): a block of b stages adds its updates
//! to the leading triangle in one product, and to the columns the block still reads at once.
//! Every entry of P^i_t gets the same terms as when each stage updates on its own (b = 1), in
//! another order, so every b from 1 to 8 and the default must give the solve of b = 1 up to
//! rounding: K_t and L_t of every stage and the value (P^i_1, S^i_1, w^i_1) of every player,
//! each b on one solver that solves T, ⌈T/2⌉ and T again (what a solver reused across the
//! horizons of a sweep sees).
//!
//! Random games (N 1–4, m_i 1–3, p 1–4, horizons 1–20, so that blocks end inside and at the end
//! of a solve) and, in a second test, the same games with every discount set to 1e-40, so that
//! the factor the stored triangle carries leaves [2^-500, 2^500] every few stages and is
//! absorbed with updates still pending.
//!
//! Tolerance. Reordering sums of at most T(p + 2m) + d_T terms changes each entry of P^i by
//! about (T(p + 2m) + d_T)·ε of the sum of its terms' magnitudes, and the stage solves pass
//! that on amplified by at most κ_H = max_t κ₁(H̃_t), once per stage. Compared at
//! tol = 16·(T(p + 2m) + d_T)·ε·κ_H relative to the larger magnitude of the two sides (entries of
//! P^i up to the largest entry of P^i); over 500 exploratory cases the largest ratio of the
//! error to (T(p + 2m) + d_T)·ε·κ_H was below 0.5.

mod common;

use common::{long_shapes, predictors, tiny_discount_game, EPS, MAX_GAIN};
use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_game::Game;
use ddgame_testkit::checks::{run_counted, same_solve, Case, SolveParts};
use ddgame_testkit::{game_shapes, random_game};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

fn solver(game: &Game, horizon: usize, deferred_stages: Option<usize>) -> Solver {
    let dims = Dims {
        inputs: game.players.iter().map(|p| p.inputs).collect(),
        outputs: game.p(),
        t_ini: game.t_ini,
        t_max: horizon,
    };
    Solver::new(
        dims,
        SolverSettings {
            deferred_stages,
            ..Default::default()
        },
    )
}

fn parts(s: &Solver) -> SolveParts {
    SolveParts {
        k: (1..=s.horizon()).map(|t| s.k(t).to_owned()).collect(),
        l: (1..=s.horizon()).map(|t| s.l(t).to_owned()).collect(),
        values: (0..s.dims().inputs.len()).map(|i| s.value(i)).collect(),
    }
}

/// Each block size against b = 1, on one solver per b that solves the horizons T, ⌈T/2⌉ and T
/// again (so that a solve after a shorter one, and after a partial block, is checked too).
fn compare_block_sizes(game: &Game, horizon: usize) -> Result<Case, TestCaseError> {
    let pred = match predictors(game, horizon) {
        Ok(p) => p,
        Err(why) => return Ok(Case::Skipped(why)),
    };
    let horizons = [horizon, horizon.div_ceil(2), horizon];
    let mut reference = Vec::new();
    let mut tol = 0.0f64;
    for &h in &horizons[..2] {
        let mut s = solver(game, horizon, Some(1));
        let info = match s.solve(&pred, game.costs(), h) {
            Ok(info) => info,
            Err(e) => return Ok(Case::Skipped(common::backward_reason(&e))),
        };
        if common::max_gain(&s) > MAX_GAIN {
            return Ok(Case::Skipped("gains above 1e6".into()));
        }
        let dims = s.dims();
        let terms = (h * (dims.outputs + 2 * dims.m()) + dims.d(h + 1)) as f64;
        tol = tol.max(16.0 * terms * EPS * info.max_condition.max(1.0));
        reference.push(parts(&s));
    }
    for b in (1..=8).map(Some).chain([None]) {
        let mut s = solver(game, horizon, b);
        for (n, &h) in horizons.iter().enumerate() {
            let got = s.solve(&pred, game.costs(), h);
            prop_assert!(got.is_ok(), "b = {:?}, T = {}: {:?}", b, h, got);
            let want = &reference[if n == 1 { 1 } else { 0 }];
            same_solve(&parts(&s), want, tol, &format!("b = {b:?}, T = {h}"))?;
        }
    }
    Ok(Case::Ran)
}

#[test]
fn every_block_size_gives_the_stage_by_stage_solve() {
    run_counted("deferred", 48, 0.5, game_shapes(20), |shape| {
        let rg = random_game(&shape);
        compare_block_sizes(&rg.game, rg.horizon)
    });
}

#[test]
fn tiny_discounts_absorb_the_stored_factor_inside_blocks() {
    run_counted("deferred, δ = 1e-40", 48, 0.5, long_shapes(), |shape| {
        let rg = tiny_discount_game(&shape);
        compare_block_sizes(&rg.game, rg.horizon)
    });
}
