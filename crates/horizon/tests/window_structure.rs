//! The structured window recursion (`WindowRecursion`) against the general coupled recursion
//! of the oracle (`ddgame_oracle::Recursion`) run on the window dynamics (F, E, G_z, G_u).
//!
//! Both are the recursion of design notes §3 on the same system; the structured one only skips
//! the zeros and ones of F and E, so step by step K̄, L̄, P̄^i, s̄^i, w̄^i agree to rounding. Each
//! step's rounding is amplified by the condition of H̄, it accumulates over the steps, and the
//! first-order conditions behind K̄ and L̄ are sums of terms the size of P̄ that may cancel. So
//! the tolerance after t steps is [`FACTOR`]·ε·κ·t·max(1, ‖P̄‖), κ the largest κ₁(H̄) and ‖P̄‖
//! the largest entry of any P̄^i so far, relative to max(1, largest entry) of each quantity.

use std::sync::atomic::{AtomicUsize, Ordering};

use ddgame_game::Game;
use ddgame_hankel::{predictors_for_horizon, Predictors, RankOptions};
use ddgame_horizon::{WindowDynamics, WindowRecursion};
use ddgame_oracle::{Dynamics, Recursion};
use ddgame_testkit::{game_shapes, paper_game, random_game, GameShape};
use faer::{ColRef, MatRef};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

/// Over 2 000 random shapes of 60 steps the largest difference was 3.7 ε·κ·t·max(1, ‖P̄‖);
/// this leaves a factor 27.
const FACTOR: f64 = 100.0;
/// Steps per random game: well past the settling of most gains.
const STEPS: usize = 60;
const CASES: u32 = 64;

fn rel(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    let size = b.norm_max().max(1.0);
    let mut d = 0.0f64;
    for j in 0..b.ncols() {
        for i in 0..b.nrows() {
            d = d.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    d / size
}

fn rel_col(a: ColRef<'_, f64>, b: ColRef<'_, f64>) -> f64 {
    rel(a.as_mat(), b.as_mat())
}

/// Runs both recursions `steps` steps; returns the largest difference in units of
/// ε·κ·t·max(1, ‖P̄‖), or
/// the step at which both stopped with the same error. A case where only one of them refuses
/// (κ at the limit) is rejected and counted.
fn compare(
    game: &Game,
    pred: &Predictors,
    steps: usize,
    skipped: &AtomicUsize,
) -> Result<f64, TestCaseError> {
    let costs = game.costs();
    let window = WindowDynamics::new(pred);
    let inputs: Vec<usize> = costs.players.iter().map(|p| p.inputs).collect();
    let sys = Dynamics {
        a: window.f.as_ref(),
        b: window.e.as_ref(),
        c: window.g_z.as_ref(),
        d: window.g_u.as_ref(),
    };
    let mut general = Recursion::new(sys, &inputs, 1e12);
    let mut structured = WindowRecursion::new(&window, costs, 1e12).expect("constant references");
    let refs = |i: usize| costs.players[i].reference.constant().expect("constant");
    let (mut kappa_max, mut size): (f64, f64) = (1.0, 1.0);
    let mut worst: f64 = 0.0;
    for t in 1..=steps {
        let (kg, ks) = match (general.step(costs, refs), structured.step()) {
            (Ok(kg), Ok(ks)) => (kg, ks),
            (Err(eg), Err(es)) => {
                prop_assert_eq!(
                    std::mem::discriminant(&eg),
                    std::mem::discriminant(&es),
                    "step {}: {} against {}",
                    t,
                    eg,
                    es
                );
                return Ok(worst);
            }
            (g, s) => {
                skipped.fetch_add(1, Ordering::Relaxed);
                return Err(TestCaseError::reject(format!(
                    "step {t}: one refuses: {:?} against {:?}",
                    g.err(),
                    s.err()
                )));
            }
        };
        kappa_max = kappa_max.max(kg);
        let mut d = rel(structured.k(), general.k()).max(rel_col(structured.l(), general.l()));
        for i in 0..inputs.len() {
            let (ps, ss, ws) = structured.value(i);
            let (pg, sg, wg) = general.value(i);
            size = size.max(pg.norm_max());
            d = d
                .max(rel(ps, pg))
                .max(rel_col(ss, sg))
                .max((ws - wg).abs() / wg.abs().max(1.0));
        }
        let unit = f64::EPSILON * kappa_max * t as f64 * size;
        worst = worst.max(d / unit);
        // κ₁ = ‖H̄‖₁‖H̄^{-1}‖₁ moves by up to κ times the relative change of H̄.
        prop_assert!(
            (kg - ks).abs() <= FACTOR * unit * kg * kg,
            "step {t}: κ₁(H̄) {kg:e} against {ks:e}"
        );
        prop_assert!(
            d <= FACTOR * unit,
            "step {t}: relative difference {d:.3e} > {:.3e} (κ {kappa_max:.2e}, ‖P̄‖ {size:.2e})",
            FACTOR * unit
        );
    }
    Ok(worst)
}

#[test]
fn structured_window_recursion_equals_the_general_one_on_random_games() {
    let skipped = AtomicUsize::new(0);
    let worst = std::sync::Mutex::new(0.0_f64);
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        max_global_rejects: CASES,
        failure_persistence: None,
        ..Config::default()
    });
    let shapes = game_shapes(4).prop_map(|mut s: GameShape| {
        s.varying_reference = false;
        s
    });
    let result = runner.run(&shapes, |shape| {
        let rg = random_game(&shape);
        let pred = predictors_for_horizon(&rg.game.data, rg.game.t_ini, 1, &RankOptions::default())
            .map_err(|e| TestCaseError::reject(format!("data refused: {e}")))?
            .0;
        let ratio = compare(&rg.game, &pred, STEPS, &skipped)?;
        let mut w = worst.lock().unwrap();
        *w = w.max(ratio);
        Ok(())
    });
    eprintln!(
        "largest difference {:.1} ε·κ·t·max(1, ‖P̄‖); {} cases where one recursion refused",
        worst.lock().unwrap(),
        skipped.load(Ordering::Relaxed)
    );
    result.unwrap();
}

#[test]
fn structured_window_recursion_equals_the_general_one_on_the_paper_data() {
    let game = paper_game(500, 1);
    let (pred, _) = predictors_for_horizon(&game.data, game.t_ini, 1, &RankOptions::default())
        .expect("the paper's data are rich");
    let skipped = AtomicUsize::new(0);
    let worst = compare(&game, &pred, 164, &skipped).expect("agree on every step");
    assert!(worst <= FACTOR);
}
