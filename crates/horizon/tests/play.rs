//! Receding-horizon play (Theorem 4): `play`, `RecedingHorizon` and the sweep's closed loops
//! agree with each other, and with the true system driven by the same controller.
//!
//! Tolerances, each relative to the running scale s_k = max(1, ‖z_0‖∞, max_{j≤k} ‖(u_j, y_j)‖∞):
//! - same gains, same predictor, different code paths (explicit loops vs matrix products):
//!   only the order of the sums differs: u = K z + L and y = G_1 col(z, u) carry rounding
//!   d_0 · ε · γ · s_k with γ = max(1, ‖K‖∞) · max(1, ‖G_1‖∞) (row-sum norms), so the bound
//!   is C · d_0 · ε · γ per step, accumulated over k steps;
//! - the true system instead of the predictor: G_1 is exact on consistent windows to
//!   C · size · ε · κ (κ = σ_1/σ_r of the data matrix, size its row count), times γ and
//!   accumulated likewise.
//!   Only stable loops are compared over many steps: on a divergent loop any rounding grows
//!   like ρ^k relative to the bounded modes.

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};

use ddgame_game::{Game, System};
use ddgame_hankel::{hankel_transposed, Predictors, RowLayout};
use ddgame_horizon::{play, sweep, HorizonError, Play, RecedingHorizon, SweepOptions};
use ddgame_testkit::{paper_game, random_game, GameShape};
use faer::{Col, ColRef};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

use common::{constant_shapes, finish, predictors, runner};

/// Cases per property, and the rejections allowed.
const CASES: u32 = 32;
const EPS: f64 = f64::EPSILON;
/// Constant in front of the `size · ε` bounds (small factors of the rounding bounds).
const C: f64 = 10.0;
/// Steps compared step by step.
const STEPS: usize = 60;

/// σ_1/σ_r of the depth-(T_ini + T_max) data matrix behind the predictors (r = its rank).
fn data_kappa(game: &Game, pred: &Predictors) -> f64 {
    let depth = pred.t_ini() + pred.t_max();
    let xt = hankel_transposed(
        &game.data,
        depth,
        RowLayout::PastFuture {
            t_ini: pred.t_ini(),
        },
    );
    let s = xt.singular_values().expect("svd");
    s[0] / s[pred.info().rank - 1]
}

/// γ = max(1, ‖K‖∞) · max(1, ‖G_1‖∞): how much one step's products magnify their rounding.
fn gain_factor(pl: &Play, pred: &Predictors) -> f64 {
    let k = pl.k.iter().map(|r| row_inf_sum(r)).fold(0.0_f64, f64::max);
    let g = pred.g(1);
    let g1 = (0..g.nrows())
        .map(|i| g.row(i).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0_f64, f64::max);
    k.max(1.0) * g1.max(1.0)
}

fn row_inf_sum(r: &[f64]) -> f64 {
    r.iter().map(|x| x.abs()).sum()
}

fn norm_inf(v: ColRef<'_, f64>) -> f64 {
    v.iter().fold(0.0_f64, |a, &x| a.max(x.abs()))
}

fn row_inf(r: &[f64]) -> f64 {
    r.iter().fold(0.0_f64, |a, &x| a.max(x.abs()))
}

fn max_diff(a: ColRef<'_, f64>, b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0_f64, |acc, (x, y)| acc.max((x - y).abs()))
}

/// Random per-player horizons in 1..=t_max, from the shape's seed.
fn mixed_horizons(shape: &GameShape, t_max: usize) -> Vec<usize> {
    (0..shape.inputs.len())
        .map(|i| 1 + (shape.seed.rotate_left(7 * i as u32) as usize) % t_max)
        .collect()
}

/// Step-by-step comparison of a controller's trajectory with `play`'s, with the bound
/// `per_step · (k + 1) · s_k` at step k.
fn compare_steps(
    reference: &Play,
    mut next: impl FnMut() -> (Col<f64>, Col<f64>),
    z0: ColRef<'_, f64>,
    per_step: f64,
) -> Result<f64, TestCaseError> {
    let mut scale = norm_inf(z0).max(1.0);
    let mut worst = 0.0_f64;
    for k in 0..reference.trajectory.u.len() {
        let (u, y) = next();
        let (ur, yr) = (&reference.trajectory.u[k], &reference.trajectory.y[k]);
        scale = scale.max(row_inf(ur)).max(row_inf(yr));
        let tol = per_step * (k + 1) as f64 * scale;
        let d = max_diff(u.as_ref(), ur).max(max_diff(y.as_ref(), yr));
        worst = worst.max(d / (per_step * (k + 1) as f64 * scale));
        prop_assert!(d <= tol, "step {}: difference {d:.3e} > {tol:.3e}", k + 1);
    }
    Ok(worst)
}

#[test]
fn play_with_equal_horizons_gives_the_sweeps_costs() {
    let skipped = AtomicUsize::new(0);
    let result = runner(CASES).run(&constant_shapes(6), |shape| {
        let rg = random_game(&shape);
        let (game, t_max) = (&rg.game, rg.horizon);
        let pred = predictors(game, t_max)?;
        let z0 = game.initial.stacked();
        let opts = SweepOptions {
            steps: 200,
            ..SweepOptions::new(t_max)
        };
        let s = match sweep(&pred, game.costs(), z0.as_ref(), &opts, None) {
            Ok(s) => s,
            Err(e) => {
                skipped.fetch_add(1, Ordering::Relaxed);
                return Err(TestCaseError::reject(format!("sweep: {e}")));
            }
        };
        for h in &s.horizons {
            let horizons = vec![h.horizon; game.n_players()];
            let pl = play(
                &pred,
                game.costs(),
                z0.as_ref(),
                &horizons,
                opts.steps,
                1e12,
            )
            .map_err(|e| TestCaseError::fail(format!("play: {e}")))?;
            // Identical gains and the same simulation: equal up to a reordering of sums.
            prop_assert_eq!(&pl.k, &h.k1);
            prop_assert_eq!(&pl.l, &h.l1);
            prop_assert_eq!(pl.divergent, h.divergent);
            prop_assert!(
                (pl.spectral_radius - h.spectral_radius).abs()
                    <= 16.0 * EPS * h.spectral_radius.max(1.0)
            );
            for (a, b) in pl.closed_loop_cost.iter().zip(&h.closed_loop_cost) {
                match (a, b) {
                    (Some(a), Some(b)) => prop_assert!(
                        (a - b).abs() <= 16.0 * EPS * a.abs().max(1.0),
                        "T = {}: {a} vs {b}",
                        h.horizon
                    ),
                    (None, None) => {}
                    _ => prop_assert!(false, "T = {}: {a:?} vs {b:?}", h.horizon),
                }
            }
            prop_assert_eq!(pl.trajectory.u.len(), opts.steps);
            prop_assert_eq!(pl.trajectory.y.len(), opts.steps);
        }
        Ok(())
    });
    eprintln!(
        "play = sweep: {CASES} cases, {} skipped",
        skipped.load(Ordering::Relaxed)
    );
    finish(result);
}

#[test]
fn receding_horizon_steps_reproduce_play() {
    let skipped = AtomicUsize::new(0);
    let worst = std::sync::Mutex::new(0.0_f64);
    let result = runner(CASES).run(&constant_shapes(6), |shape| {
        let rg = random_game(&shape);
        let (game, t_max) = (&rg.game, rg.horizon);
        let pred = predictors(game, t_max)?;
        let z0 = game.initial.stacked();
        let horizons = mixed_horizons(&shape, t_max);
        let pl = match play(&pred, game.costs(), z0.as_ref(), &horizons, STEPS, 1e12) {
            Ok(p) => p,
            Err(e) => {
                skipped.fetch_add(1, Ordering::Relaxed);
                return Err(TestCaseError::reject(format!("play: {e}")));
            }
        };
        let mut rh = RecedingHorizon::new(&pred, game.costs(), &horizons, z0.as_ref())
            .map_err(|e| TestCaseError::fail(format!("receding horizon: {e}")))?;
        let (k, l) = rh.gains();
        prop_assert_eq!(&ddgame_game::mat_to_rows(k.as_ref()), &pl.k);
        prop_assert_eq!(&l.iter().copied().collect::<Vec<_>>(), &pl.l);
        let per_step = C * pred.window_len() as f64 * EPS * gain_factor(&pl, &pred);
        let w = compare_steps(&pl, || rh.step_predicted(), z0.as_ref(), per_step)?;
        let mut g = worst.lock().unwrap();
        *g = g.max(w);
        Ok(())
    });
    eprintln!(
        "step_predicted = play: {CASES} cases, {} skipped, largest difference {:.3e} of its bound",
        skipped.load(Ordering::Relaxed),
        *worst.lock().unwrap()
    );
    finish(result);
}

/// One step of the true system: y = C x + D u, x ← A x + B u.
fn plant_step(sys: &System, x: &mut Col<f64>, u: &Col<f64>) -> Col<f64> {
    let y = &sys.c * &*x + &sys.d * u;
    *x = &sys.a * &*x + &sys.b * u;
    y
}

#[test]
fn the_true_system_under_the_controller_follows_the_predicted_trajectory() {
    let (skipped, unstable) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let worst = std::sync::Mutex::new(0.0_f64);
    let result = runner(CASES).run(&constant_shapes(6), |shape| {
        let rg = random_game(&shape);
        let (game, t_max) = (&rg.game, rg.horizon);
        let sys = game
            .system
            .as_ref()
            .expect("random games carry their system");
        let pred = predictors(game, t_max)?;
        let z0 = game.initial.stacked();
        let horizons = mixed_horizons(&shape, t_max);
        let pl = match play(&pred, game.costs(), z0.as_ref(), &horizons, STEPS, 1e12) {
            Ok(p) => p,
            Err(e) => {
                skipped.fetch_add(1, Ordering::Relaxed);
                return Err(TestCaseError::reject(format!("play: {e}")));
            }
        };
        // Over many steps only a stable loop keeps the two trajectories comparable (see top).
        let pl = if pl.divergent {
            unstable.fetch_add(1, Ordering::Relaxed);
            play(&pred, game.costs(), z0.as_ref(), &horizons, 8, 1e12).expect("same gains")
        } else {
            pl
        };
        let mut rh = RecedingHorizon::new(&pred, game.costs(), &horizons, z0.as_ref())
            .map_err(|e| TestCaseError::fail(format!("receding horizon: {e}")))?;
        let mut x = sys.x1.clone().expect("matched x1");
        let rows = (pred.m() + pred.p()) * (pred.t_ini() + pred.t_max());
        let per_step = C * rows as f64 * EPS * data_kappa(game, &pred) * gain_factor(&pl, &pred);
        let w = compare_steps(
            &pl,
            || {
                let u = rh.action();
                let y = plant_step(sys, &mut x, &u);
                rh.observe(u.as_ref(), y.as_ref());
                (u, y)
            },
            z0.as_ref(),
            per_step,
        )?;
        let mut g = worst.lock().unwrap();
        *g = g.max(w);
        Ok(())
    });
    eprintln!(
        "true system = predictor: {CASES} cases, {} skipped, {} divergent (compared over 8 steps), largest difference {:.3e} of its bound",
        skipped.load(Ordering::Relaxed),
        unstable.load(Ordering::Relaxed),
        *worst.lock().unwrap()
    );
    finish(result);
}

#[test]
fn a_divergent_closed_loop_is_reported_without_panicking() {
    // The paper's example: the T = 1 closed loop diverges (Figure 2 starts above the plot).
    let game = paper_game(500, 1);
    let pred = predictors(&game, 3).expect("the paper's data are rich");
    let z0 = game.initial.stacked();
    for steps in [10, 1000, 5000] {
        let pl = play(&pred, game.costs(), z0.as_ref(), &[1, 1], steps, 1e12).expect("play");
        assert!(
            pl.divergent,
            "T = 1: spectral radius {}",
            pl.spectral_radius
        );
        assert!(pl.spectral_radius >= 1.0);
        assert_eq!(pl.trajectory.u.len(), steps);
        assert_eq!(pl.trajectory.y.len(), steps);
        // A cost is `None` when it is not finite (cross weights R^{12}, R^{21} < 0: any sign).
        for c in pl.closed_loop_cost.iter().flatten() {
            assert!(c.is_finite(), "cost {c}");
        }
        eprintln!(
            "paper T = 1, {steps} steps: ρ = {:.4}, costs {:?}",
            pl.spectral_radius, pl.closed_loop_cost
        );
    }
    // The same divergent loop through the stepping interface: no panic, however large it gets.
    let mut rh = RecedingHorizon::new(&pred, game.costs(), &[1, 1], z0.as_ref()).unwrap();
    for _ in 0..5000 {
        let _ = rh.step_predicted();
    }
    // Mixed horizons and the sweep report the same radius for T = 1.
    let s = sweep(
        &pred,
        game.costs(),
        z0.as_ref(),
        &SweepOptions::new(3),
        None,
    )
    .unwrap();
    let pl = play(&pred, game.costs(), z0.as_ref(), &[1, 1], 1000, 1e12).unwrap();
    assert!(s.horizons[0].divergent);
    assert_eq!(s.horizons[0].spectral_radius, pl.spectral_radius);
    assert_eq!(s.horizons[0].closed_loop_cost, pl.closed_loop_cost);
}

#[test]
fn bad_horizons_and_windows_are_named_errors() {
    let game = paper_game(500, 1);
    let pred = predictors(&game, 3).expect("the paper's data are rich");
    let z0 = game.initial.stacked();
    let costs = game.costs();
    for horizons in [vec![1], vec![1, 1, 1], vec![0, 1], vec![1, 4]] {
        let r = play(&pred, costs, z0.as_ref(), &horizons, 10, 1e12);
        assert!(
            matches!(r, Err(HorizonError::Argument(ref s)) if s.contains("horizons")),
            "{horizons:?}: {:?}",
            r.err()
        );
        assert!(RecedingHorizon::new(&pred, costs, &horizons, z0.as_ref()).is_err());
    }
    let short = Col::<f64>::zeros(z0.nrows() - 1);
    let r = RecedingHorizon::new(&pred, costs, &[1, 1], short.as_ref());
    assert!(
        matches!(r, Err(HorizonError::Argument(ref s)) if s.contains("initial window")),
        "{:?}",
        r.err()
    );
}
