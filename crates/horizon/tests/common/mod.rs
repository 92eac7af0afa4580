//! What the property tests of this directory share: the runner, the predictors with refused
//! rich data counted, and the end of a property's report.

use std::sync::atomic::{AtomicUsize, Ordering};

use ddgame_game::Game;
use ddgame_hankel::{predictors_for_horizon, Predictors, RankOptions};
use ddgame_testkit::{game_shapes, GameShape};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestError, TestRunner};

/// Random game shapes (N 1–4, m_i 1–3, p 1–4, n 1–6, T_max 1–`max_horizon`) with constant
/// references, as the sweep and `play` require.
pub fn constant_shapes(max_horizon: usize) -> impl Strategy<Value = GameShape> {
    game_shapes(max_horizon).prop_map(|mut s| {
        s.varying_reference = false;
        s
    })
}

/// A runner of `cases` cases without failure persistence, which gives up when more than `cases`
/// are rejected.
pub fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        max_global_rejects: cases,
        failure_persistence: None,
        ..Config::default()
    })
}

/// Rich data refused by `predictors_for_horizon` (a data-layer bug, see the report): counted
/// and skipped, so that it does not hide what a test file tests. One count per test binary.
static REFUSED: AtomicUsize = AtomicUsize::new(0);

/// The predictors of `game` up to `t_max`; data they refuse reject the case and are counted.
pub fn predictors(game: &Game, t_max: usize) -> Result<Predictors, TestCaseError> {
    predictors_for_horizon(&game.data, game.t_ini, t_max, &RankOptions::default())
        .map(|(p, _)| p)
        .map_err(|e| {
            REFUSED.fetch_add(1, Ordering::Relaxed);
            TestCaseError::reject(format!("rich data refused: {e}"))
        })
}

/// Ends a property: prints how much rich data the file has seen refused so far, then fails with
/// the runner's error, if any.
pub fn finish<T: std::fmt::Debug>(result: Result<(), TestError<T>>) {
    eprintln!(
        "  rich data refused by predictors_for_horizon (this file so far): {}",
        REFUSED.load(Ordering::Relaxed)
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}
