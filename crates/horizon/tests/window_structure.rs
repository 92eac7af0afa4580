//! The structured window recursion (`WindowRecursion`) against the general coupled recursion
//! of the oracle (`ddgame_oracle::Recursion`) run on the window dynamics (F, E, G_z, G_u).
//!
//! Both are the recursion of design notes §3 on the same system; the structured one only skips
//! the zeros and ones of F and E, so step by step K̄, L̄, P̄^i, s̄^i, w̄^i agree to rounding. Each
//! step's rounding is amplified by the condition of H̄, it accumulates over the steps, and the
//! first-order conditions behind K̄ and L̄ are sums of terms the size of P̄ that may cancel. So
//! the tolerance after t steps is [`FACTOR`]·ε·κ·t·max(1, ‖P̄‖), κ the largest κ₁(H̄) and ‖P̄‖
//! the largest entry of any P̄^i so far, relative to max(1, largest entry) of each quantity.

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};

use ddgame_game::{Costs, Game};
use ddgame_hankel::Predictors;
use ddgame_horizon::{HorizonError, WindowDynamics, WindowRecursion};
use ddgame_oracle::{Dynamics, OracleError, Recursion};
use ddgame_testkit::{mat, paper_game, random_game, scalar_player, GameShape};
use faer::{ColRef, Mat, MatRef};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

use common::{constant_shapes, finish, predictors, runner};

/// With `CASES` raised to 2 000 (random shapes of 60 steps), the largest difference was
/// 3.7 ε·κ·t·max(1, ‖P̄‖); this leaves a factor 27. The random games' weights are of order 1,
/// so ‖P̄‖ measures the cost accumulated over the steps, not a choice of units.
const FACTOR: f64 = 100.0;
/// Steps per random game: well past the settling of most gains.
const STEPS: usize = 60;
const CASES: u32 = 64;
const MAX_CONDITION: f64 = 1e12;

/// max |a − b| / max(1, max |b|); NaN when any difference is NaN, so that it fails every bound.
fn rel(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    let mut d = 0.0f64;
    for j in 0..b.ncols() {
        for i in 0..b.nrows() {
            let x = (a[(i, j)] - b[(i, j)]).abs();
            if x.is_nan() {
                return f64::NAN;
            }
            d = d.max(x);
        }
    }
    d / b.norm_max().max(1.0)
}

fn rel_col(a: ColRef<'_, f64>, b: ColRef<'_, f64>) -> f64 {
    rel(a.as_mat(), b.as_mat())
}

/// How far two recursions ran side by side.
struct Compared {
    /// The largest difference in units of ε·κ·t·max(1, ‖P̄‖).
    worst: f64,
    /// Steps compared, and the error both stopped with, if any.
    steps: usize,
    stopped: Option<OracleError>,
}

/// Runs the general and the structured recursion of `window` for `steps` steps and compares
/// them after each. Both must stop at the same step with the same error; a case where only
/// one refuses is rejected (and counted) when the κ₁(H̄) of the other is within a factor 2 of
/// the limit, and fails otherwise.
fn compare(
    window: &WindowDynamics,
    costs: Costs<'_>,
    steps: usize,
    skipped: &AtomicUsize,
) -> Result<Compared, TestCaseError> {
    let inputs: Vec<usize> = costs.players.iter().map(|p| p.inputs).collect();
    let sys = Dynamics {
        a: window.f.as_ref(),
        b: window.e.as_ref(),
        c: window.g_z.as_ref(),
        d: window.g_u.as_ref(),
        offsets: None,
    };
    let mut general = Recursion::new(sys, &inputs, MAX_CONDITION);
    let mut structured =
        WindowRecursion::new(window, costs, MAX_CONDITION).expect("constant references");
    let refs = |i: usize| costs.players[i].reference.constant().expect("constant");
    let (mut kappa_max, mut size): (f64, f64) = (1.0, 1.0);
    let mut worst: f64 = 0.0;
    for t in 1..=steps {
        let (kg, ks) = match (general.step(costs, refs), structured.step()) {
            (Ok(kg), Ok(ks)) => (kg, ks),
            (Err(eg), Err(es)) => {
                let same = match (&eg, &es) {
                    (
                        OracleError::Singular {
                            at: ag,
                            condition: cg,
                            ..
                        },
                        OracleError::Singular {
                            at: as_,
                            condition: cs,
                            ..
                        },
                    ) => ag == as_ && (cg == cs || (cg - cs).abs() <= 0.5 * cg),
                    _ => eg == es,
                };
                prop_assert!(same, "step {t}: {eg} against {es}");
                return Ok(Compared {
                    worst,
                    steps: t - 1,
                    stopped: Some(eg),
                });
            }
            (g, s) => {
                let near_limit =
                    |r: &Result<f64, OracleError>| matches!(r, Ok(k) if *k >= 0.5 * MAX_CONDITION);
                let singular =
                    |r: &Result<f64, OracleError>| matches!(r, Err(OracleError::Singular { .. }));
                let borderline =
                    (near_limit(&g) && singular(&s)) || (singular(&g) && near_limit(&s));
                prop_assert!(borderline, "step {t}: {g:?} against {s:?}");
                skipped.fetch_add(1, Ordering::Relaxed);
                return Err(TestCaseError::reject(format!(
                    "step {t}: κ₁(H̄) at the limit: {g:?} against {s:?}"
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
        prop_assert!(
            d <= FACTOR * unit,
            "step {t}: relative difference {d:.3e} > {:.3e} (κ {kappa_max:.2e}, ‖P̄‖ {size:.2e})",
            FACTOR * unit
        );
        // κ₁ = ‖H̄‖₁‖H̄^{-1}‖₁ moves by up to about κ times the relative change of H̄; where
        // that bound passes 1/2 the two need only agree within a factor 2.
        let kappa_tol = (FACTOR * unit * kg).min(0.5);
        prop_assert!(
            (kg - ks).abs() <= kappa_tol * kg,
            "step {t}: κ₁(H̄) {kg:e} against {ks:e}"
        );
    }
    Ok(Compared {
        worst,
        steps,
        stopped: None,
    })
}

fn compare_on_data(
    game: &Game,
    pred: &Predictors,
    steps: usize,
    skipped: &AtomicUsize,
) -> Result<Compared, TestCaseError> {
    compare(&WindowDynamics::new(pred), game.costs(), steps, skipped)
}

#[test]
fn structured_window_recursion_equals_the_general_one_on_random_games() {
    let skipped = AtomicUsize::new(0);
    let worst = std::sync::Mutex::new(0.0_f64);
    let result = runner(CASES).run(&constant_shapes(4), |shape| {
        let rg = random_game(&shape);
        let pred = predictors(&rg.game, 1)?;
        let c = compare_on_data(&rg.game, &pred, STEPS, &skipped)?;
        let mut w = worst.lock().unwrap();
        *w = w.max(c.worst);
        Ok(())
    });
    eprintln!(
        "largest difference {:.1} ε·κ·t·max(1, ‖P̄‖); {} cases where one recursion refused",
        worst.lock().unwrap(),
        skipped.load(Ordering::Relaxed)
    );
    finish(result);
}

/// Shapes the random strategy reaches only by chance: T_ini = 1 (no shift at all), one output,
/// one player, several inputs per player.
#[test]
fn structured_window_recursion_equals_the_general_one_on_edge_shapes() {
    let shape = |inputs: Vec<usize>, outputs: usize, states: usize, seed: u64| GameShape {
        inputs,
        outputs,
        states,
        horizon: 1,
        extra_t_ini: 0,
        trajectories: 1,
        varying_reference: false,
        unit_discount: false,
        seed,
    };
    let skipped = AtomicUsize::new(0);
    let mut t_ini_one = 0;
    for seed in 0..8 {
        for s in [
            shape(vec![2], 1, 1, seed),
            shape(vec![3], 2, 2, seed),
            shape(vec![2, 1], 1, 2, seed),
            shape(vec![1, 2, 2], 3, 3, seed),
        ] {
            let rg = random_game(&s);
            let pred = predictors(&rg.game, 1).expect("rich data");
            t_ini_one += usize::from(rg.game.t_ini == 1);
            let c = compare_on_data(&rg.game, &pred, STEPS, &skipped)
                .unwrap_or_else(|e| panic!("{s:?}: {e}"));
            assert_eq!((c.steps, c.stopped), (STEPS, None), "{s:?}");
        }
    }
    assert!(t_ini_one > 0, "no shape had T_ini = 1");
}

#[test]
fn structured_window_recursion_equals_the_general_one_on_the_paper_data() {
    let game = paper_game(500, 1);
    let pred = predictors(&game, 1).expect("the paper's data are rich");
    let skipped = AtomicUsize::new(0);
    let c = compare_on_data(&game, &pred, 164, &skipped).expect("agree on every step");
    assert_eq!((c.steps, c.stopped), (164, None));
}

/// The window of x⁺ = a x + b_1 u^1 + b_2 u^2, y = x + d_1 u^1 + d_2 u^2 with T_ini = 1:
/// x = y − d u one step back, so y_t = (b − a d) u_{t−1} + a y_{t−1} + d u_t.
fn scalar_window(a: f64, b: [f64; 2], d: [f64; 2]) -> WindowDynamics {
    let g1 = mat(&[&[b[0] - a * d[0], b[1] - a * d[1], a, d[0], d[1]]]);
    WindowDynamics::from_one_step_predictor(1, 2, g1.as_ref(), Mat::identity(3, 3))
        .expect("sizes fit")
}

/// The concave game of the oracle's tests (oracle/tests/known.rs) on its window: player 1's
/// problem one stage before the end is concave, and both recursions say so at that step.
#[test]
fn both_recursions_report_the_concave_stage() {
    let window = scalar_window(0.5, [2.0, 0.5], [0.1, 1.0]);
    let players = vec![
        scalar_player("", 1.0, &[1.0, -5.0]),
        scalar_player("", 10.0, &[0.0, 1.0]),
    ];
    let skipped = AtomicUsize::new(0);
    let c = compare(&window, Costs { players: &players }, 5, &skipped).expect("same error");
    assert_eq!(c.steps, 1);
    assert_eq!(
        c.stopped,
        Some(OracleError::NotConvex {
            at: "2 steps before the end".into(),
            player: 0
        })
    );
}

/// y⁺ = 10¹⁰⁰ y with inputs that have no effect: in the window's coordinates the last stage's
/// cost is already 10²⁰⁰ y_{t−1}², so P̄ leaves the floating-point range at the second step,
/// and both recursions stop there with `Diverged`.
#[test]
fn both_recursions_report_divergence_at_the_same_step() {
    let window = scalar_window(1e100, [0.0, 0.0], [0.0, 0.0]);
    let players = vec![
        scalar_player("", 1.0, &[1.0, 0.0]),
        scalar_player("", 1.0, &[0.0, 1.0]),
    ];
    let skipped = AtomicUsize::new(0);
    let c = compare(&window, Costs { players: &players }, 6, &skipped).expect("same error");
    assert_eq!(c.steps, 1);
    assert_eq!(c.stopped, Some(OracleError::Diverged(2)));
}

/// Costs that do not fit the window are an argument error naming what does not fit, not a
/// panic inside the first step.
#[test]
fn costs_that_do_not_fit_the_window_are_refused() {
    let window = scalar_window(0.5, [2.0, 0.5], [0.1, 1.0]);
    let refused = |players: &[ddgame_game::Player]| match WindowRecursion::new(
        &window,
        Costs { players },
        MAX_CONDITION,
    ) {
        Err(HorizonError::Argument(message)) => message,
        Err(e) => panic!("another error: {e}"),
        Ok(_) => panic!("accepted"),
    };
    let mut wide_q = scalar_player("", 1.0, &[1.0, 0.0]);
    wide_q.q = Mat::identity(2, 2);
    let message = refused(&[wide_q, scalar_player("", 1.0, &[0.0, 1.0])]);
    assert!(message.starts_with("players[0]"), "{message}");
    let message = refused(&[scalar_player("", 1.0, &[1.0])]);
    assert!(message.contains("window m = 2"), "{message}");
}
