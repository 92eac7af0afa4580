//! The window recursion (design notes §4) against Algorithm 1 per horizon, on random games.
//!
//! Both compute the first-stage gains K_1(T), L_1(T) of the T-stage game for T = 1..T_max from
//! the same predictors; they are exactly equal in exact arithmetic, so the difference is rounding
//! of two different backward passes. The window recursion runs in the coordinates of the window
//! z and projects onto B_{T_ini} at the end, so its rounding grows with the condition number
//! κ_past = σ_1/σ_r of the past block col(U_p, Y_p) (the map from z to the state) and with the
//! size of the gains: the tolerance is [`GAIN_FACTOR`]·ε·κ_past·max(1, ‖K‖, ‖L‖), relative to
//! max(1, ‖K‖) and max(1, ‖L‖). Cases the solvers refuse as ill-conditioned are skipped rather
//! than compared.

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};

use ddgame_backward::SolverSettings;
use ddgame_game::Reference;
use ddgame_horizon::{
    backward_gains, play, sweep, window_gains, HorizonError, Method, RecedingHorizon, SweepOptions,
};
use ddgame_testkit::{game_shapes, random_game, GameShape};
use faer::{Col, ColRef};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

use common::{constant_shapes, finish, predictors, runner};

/// Gains of the two methods agree to GAIN_FACTOR·ε·κ_past·max(1, ‖K‖, ‖L‖) (entrywise maxima),
/// relative to max(1, largest entry). Over 20 000 random shapes (about 90 000 horizons) the
/// largest ratio of difference to ε·κ_past·max(1, ‖K‖, ‖L‖) was 139, so this leaves a factor 14.
/// A fixed 1e-9 does not scale: with κ_past ≈ 4·10⁴ and ‖K‖ ≈ 500, the two differ by 2·10⁻⁸
/// relative, while on the paper's data (κ_past ≈ 17) they agree to 7e-15 (tests/paper.rs holds them
/// to 1e-9).
const GAIN_FACTOR: f64 = 2000.0;
/// Closed-loop costs of stable horizons agree to this, relative to max(1, |J|): J is a smooth
/// function of (K, L), so a 1e-9 change of the gains moves it by ~1e-9 times the loop's
/// sensitivity 1/(1 − ρ); 1e-6 allows ρ up to ~0.999.
const COST_TOL: f64 = 1e-6;
/// Cases per property, and the skips allowed: the test fails when more cases skip than pass.
const CASES: u32 = 32;

fn max_abs_col(c: ColRef<'_, f64>) -> f64 {
    c.iter().fold(0.0_f64, |a, &x| a.max(x.abs()))
}

/// Both methods' results, or the case rejected and counted as skipped when either refused it.
fn both_or_skip<W, B, E: std::fmt::Debug>(
    window: Result<W, E>,
    backward: Result<B, E>,
    skipped: &AtomicUsize,
) -> Result<(W, B), TestCaseError> {
    match (window, backward) {
        (Ok(w), Ok(b)) => Ok((w, b)),
        (w, b) => {
            skipped.fetch_add(1, Ordering::Relaxed);
            Err(TestCaseError::reject(format!(
                "ill-conditioned: window {:?}, backward {:?}",
                w.err(),
                b.err()
            )))
        }
    }
}

/// Compares the two methods' gains on one random game; returns the largest difference in units
/// of ε·κ_past·max(1, ‖K‖, ‖L‖), or rejects the case when a solver refuses it.
fn compare_gains(shape: &GameShape, skipped: &AtomicUsize) -> Result<f64, TestCaseError> {
    let rg = random_game(shape);
    let (game, t_max) = (&rg.game, rg.horizon);
    let pred = predictors(game, t_max)?;
    let w = window_gains(&pred, game.costs(), t_max, 1e12);
    let b = backward_gains(&pred, game.costs(), t_max, SolverSettings::default(), None);
    let (w, b) = both_or_skip(w, b, skipped)?;
    prop_assert_eq!(w.horizons(), t_max);
    prop_assert_eq!(b.horizons(), t_max);
    let past = &pred.info().past_rank;
    let kappa_past = past.sigma_max / past.sigma_last_kept.expect("rich data: rank ≥ 1");
    let mut worst: f64 = 0.0;
    for t in 0..t_max {
        prop_assert_eq!(w.k(t + 1).shape(), (game.m(), pred.window_len()));
        let (size_k, size_l) = (b.k(t + 1).norm_max(), max_abs_col(b.l(t + 1)));
        let dk = (w.k(t + 1) - b.k(t + 1)).norm_max() / size_k.max(1.0);
        let dl = max_abs_col((w.l(t + 1) - b.l(t + 1)).as_ref()) / size_l.max(1.0);
        let unit = f64::EPSILON * kappa_past * size_k.max(size_l).max(1.0);
        worst = worst.max(dk.max(dl) / unit);
        prop_assert!(
            dk <= GAIN_FACTOR * unit && dl <= GAIN_FACTOR * unit,
            "T = {}: relative |ΔK| = {dk:.3e}, |ΔL| = {dl:.3e} > {:.3e} (κ_past {kappa_past:.2e}, κ window {:.2e}, backward {:.2e}); seed {}",
            t + 1,
            GAIN_FACTOR * unit,
            w.condition(t + 1),
            b.condition(t + 1),
            shape.seed
        );
    }
    Ok(worst)
}

#[test]
fn window_gains_equal_backward_gains_for_every_horizon() {
    let skipped = AtomicUsize::new(0);
    let worst = std::sync::Mutex::new(0.0_f64);
    let result = runner(CASES).run(&constant_shapes(8), |shape| {
        let ratio = compare_gains(&shape, &skipped)?;
        let mut g = worst.lock().unwrap();
        *g = g.max(ratio);
        Ok(())
    });
    eprintln!(
        "window = backward: {} cases, {} skipped as ill-conditioned, largest difference {:.1} ε·κ_past·max(1, ‖K‖, ‖L‖) (limit {GAIN_FACTOR})",
        CASES,
        skipped.load(Ordering::Relaxed),
        *worst.lock().unwrap()
    );
    finish(result);
}

/// A game whose past block has κ_past ≈ 4700 and gains of size ≈ 130: the methods differ by
/// 1.0e-9 relative at T = 3, beyond a fixed 1e-9 and within the scaled tolerance (7.4 units).
#[test]
fn ill_conditioned_past_block_stays_within_the_scaled_tolerance() {
    let shape = GameShape {
        inputs: vec![2, 3, 3],
        outputs: 3,
        states: 3,
        horizon: 3,
        extra_t_ini: 0,
        trajectories: 1,
        varying_reference: false,
        unit_discount: true,
        seed: 18058203510809402853,
    };
    let ratio = compare_gains(&shape, &AtomicUsize::new(0)).expect("within tolerance");
    assert!(
        ratio > 1.0,
        "the case is no longer ill-conditioned: {ratio:.2} units"
    );
}

#[test]
fn sweep_by_window_and_by_backward_agree() {
    let skipped = AtomicUsize::new(0);
    let (stable, selected) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let result = runner(CASES).run(&constant_shapes(8), |shape| {
        let rg = random_game(&shape);
        let (game, t_max) = (&rg.game, rg.horizon);
        let pred = predictors(game, t_max)?;
        let z0 = game.initial.stacked();
        let opts = SweepOptions {
            steps: 300,
            ..SweepOptions::new(t_max)
        };
        let sw = sweep(&pred, game.costs(), z0.as_ref(), &opts, None);
        let sb = sweep(
            &pred,
            game.costs(),
            z0.as_ref(),
            &SweepOptions {
                method: Method::Backward,
                ..opts
            },
            None,
        );
        let (sw, sb) = both_or_skip(sw, sb, &skipped)?;
        prop_assert_eq!(sw.method, Method::Window);
        prop_assert_eq!(sb.method, Method::Backward);
        prop_assert_eq!(sw.horizons.len(), t_max);
        // The selection compares a change with ε; only a change within rounding of ε could flip it.
        let near_tol = sw
            .horizons
            .iter()
            .filter_map(|h| h.change)
            .any(|c| (c - opts.tol).abs() <= 1e-6 * opts.tol);
        if !near_tol {
            prop_assert_eq!(sw.selected_horizon, sb.selected_horizon);
        }
        if sw.selected_horizon.is_some() {
            selected.fetch_add(1, Ordering::Relaxed);
        }
        for (hw, hb) in sw.horizons.iter().zip(&sb.horizons) {
            prop_assert_eq!(hw.horizon, hb.horizon);
            // The closed loops' spectral radii are continuous in K: equal to rounding.
            prop_assert!(
                (hw.spectral_radius - hb.spectral_radius).abs()
                    <= 1e-6 * hw.spectral_radius.max(1.0),
                "T = {}: ρ {} vs {}",
                hw.horizon,
                hw.spectral_radius,
                hb.spectral_radius
            );
            if (hw.spectral_radius - 1.0).abs() > 1e-6 {
                prop_assert_eq!(hw.divergent, hb.divergent);
            }
            if hw.spectral_radius < 0.999 {
                stable.fetch_add(1, Ordering::Relaxed);
                for (jw, jb) in hw.closed_loop_cost.iter().zip(&hb.closed_loop_cost) {
                    let (jw, jb) = (jw.expect("stable loop, finite cost"), jb.expect("finite"));
                    prop_assert!(
                        (jw - jb).abs() <= COST_TOL * jw.abs().max(1.0),
                        "T = {}: J {jw} vs {jb}",
                        hw.horizon
                    );
                }
            }
        }
        Ok(())
    });
    eprintln!(
        "sweep window vs backward: {} cases, {} skipped as ill-conditioned, {} converged, {} stable horizons' costs compared",
        CASES,
        skipped.load(Ordering::Relaxed),
        selected.load(Ordering::Relaxed),
        stable.load(Ordering::Relaxed)
    );
    finish(result);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Section 4 treats constant references only: every entry point refuses a varying one and
    /// names the first player whose reference varies.
    #[test]
    fn varying_reference_is_refused(shape in game_shapes(4), first_constant in any::<bool>()) {
        let mut shape = shape;
        shape.varying_reference = true;
        let rg = random_game(&shape);
        let mut game = rg.game.clone();
        let n_players = game.n_players();
        let mut expected = 0;
        if first_constant && n_players > 1 {
            game.players[0].reference = Reference::Constant(Col::zeros(game.p()));
            expected = 1;
        }
        let t_max = rg.horizon;
        let pred = predictors(&game, t_max)?;
        let costs = game.costs();
        let z0 = game.initial.stacked();
        let refused = |r: Result<(), HorizonError>| matches!(r, Err(HorizonError::VaryingReference(i)) if i == expected);
        prop_assert!(refused(window_gains(&pred, costs, t_max, 1e12).map(|_| ())));
        prop_assert!(refused(backward_gains(&pred, costs, t_max, SolverSettings::default(), None).map(|_| ())));
        for method in [Method::Window, Method::Backward] {
            let opts = SweepOptions { method, steps: 10, ..SweepOptions::new(t_max) };
            prop_assert!(refused(sweep(&pred, costs, z0.as_ref(), &opts, None).map(|_| ())));
        }
        let horizons = vec![1; n_players];
        prop_assert!(refused(play(&pred, costs, z0.as_ref(), &horizons, 10, 1e12).map(|_| ())));
        prop_assert!(refused(RecedingHorizon::new(&pred, costs, &horizons, z0.as_ref()).map(|_| ())));
    }
}
