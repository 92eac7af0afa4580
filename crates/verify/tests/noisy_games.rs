//! Noisy records of random games of the test kit, with output and process noise: the default
//! estimate (`ident`) learns the equilibrium to within the noise.
//!
//! For each game (N 2–3 players, m_i 1–2, n 2–4, p 1–3, δ_i < 1, constant references, a stable
//! system) and one
//! record of N = 4000 samples with measurement noise σ·RMS(y) and process noise of standard
//! deviation 0.3σ through a fixed channel, at σ = 10⁻³ and 10⁻² on the same noise draws:
//! * the noise report finds the order n;
//! * the learned first-stage gain K_1(T) (T = 20) is within 5·σ·√(4000/N) of the exact data's,
//!   relative and on the behavior (the estimate's error is first order in σ and falls like
//!   1/√N; measured 0.1–0.6·σ here);
//! * the learned policy's relative ε-Nash gap on the true system is at most 0.5·σ²·4000/N plus
//!   the gap of the exact data's policy (the horizon's own truncation) — it is second order in
//!   the gain error, measured 0.01–0.02·σ² — and grows like σ²: from σ = 10⁻³ to 10⁻² by a
//!   factor between 10 and 1000 (100 expected) where it is above that floor.

use ddgame_hankel::{estimate, EstimateOptions, Estimator, Predictors, RankOptions};
use ddgame_horizon::window_gains;
use ddgame_testkit::noisy::noisy_record;
use ddgame_testkit::{random_game, spectral_radius, GameShape};
use ddgame_verify::{infinite_regret, window_on_system};

fn shape(inputs: Vec<usize>, outputs: usize, states: usize, seed: u64) -> GameShape {
    GameShape {
        inputs,
        outputs,
        states,
        horizon: 20,
        extra_t_ini: 0,
        trajectories: 1,
        varying_reference: false,
        unit_discount: false,
        seed,
    }
}

#[test]
fn noisy_random_games_learn_the_equilibrium_within_the_noise() {
    // Six shapes, each with the first seed from 100 on whose system is stable (a record of 4000
    // samples from an unstable one leaves the floating-point range).
    let shapes: Vec<GameShape> = [
        (vec![1, 1], 2, 3),
        (vec![2, 1], 2, 4),
        (vec![1, 1, 1], 3, 3),
        (vec![1, 2], 1, 2),
        (vec![1, 1], 3, 4),
        (vec![2, 2], 2, 3),
    ]
    .into_iter()
    .map(|(inputs, outputs, states)| {
        (100..)
            .map(|seed| shape(inputs.clone(), outputs, states, seed))
            .find(|sh| {
                let sys = random_game(sh).game.system.unwrap();
                spectral_radius(&sys.a) < 0.95
            })
            .unwrap()
    })
    .collect();
    let t = 20;
    let mut ran = 0;
    for sh in &shapes {
        let rg = random_game(sh);
        let game = &rg.game;
        let sys = game.system.as_ref().unwrap();
        let x1 = sys.x1.as_ref().unwrap();
        let n = sys.n();
        let mut gaps = Vec::new();
        let samples = 4000;
        let scale = 4000.0 / samples as f64;
        for sigma in [1e-3, 1e-2] {
            let (noisy, clean) = noisy_record(game, samples, sigma, 0.3 * sigma, sh.seed);
            let exact = Predictors::new(&clean.data, game.t_ini, t, &RankOptions::default())
                .unwrap_or_else(|e| panic!("seed {}: exact predictors: {e}", sh.seed));
            let est = estimate(&noisy.data, game.t_ini, t, &EstimateOptions::default())
                .unwrap_or_else(|e| panic!("seed {}: σ = {sigma}: {e}", sh.seed));
            assert_eq!(est.estimator, Estimator::Ident);
            assert_eq!(est.order.order, n, "seed {}: σ = {sigma}: order", sh.seed);
            let learned = window_gains(&est.predictors, noisy.costs(), t, 1e12).unwrap();
            let truth = window_gains(&exact, clean.costs(), t, 1e12).unwrap();
            let b = exact.behavior_basis();
            let pi = b * b.transpose();
            let err = ((learned.k(t) - truth.k(t)) * &pi).norm_l2() / truth.k(t).norm_l2();
            let joint = window_on_system(sys, game.t_ini, None);
            let z0 = game.initial.stacked();
            let xi1 = joint.start(x1.as_ref(), z0.as_ref());
            let gap = |k: faer::MatRef<'_, f64>, l: faer::ColRef<'_, f64>| {
                infinite_regret(
                    joint.dynamics(),
                    game.costs(),
                    joint.lift(k).as_ref(),
                    l,
                    xi1.as_ref(),
                )
                .unwrap()
                .iter()
                .map(|r| r.relative.unwrap_or(f64::INFINITY))
                .fold(0.0, f64::max)
            };
            let floor = gap(truth.k(t), truth.l(t));
            let g = gap(learned.k(t), learned.l(t));
            eprintln!(
                "seed {}: σ = {sigma}: gain error {err:.2e} ({:.1}σ), gap {g:.2e} (floor {floor:.2e})",
                sh.seed,
                err / sigma
            );
            assert!(
                err <= 5.0 * sigma * scale.sqrt(),
                "seed {}: σ = {sigma}: gain error {err:e}",
                sh.seed
            );
            assert!(
                g <= 0.5 * sigma * sigma * scale + floor,
                "seed {}: σ = {sigma}: gap {g:e}",
                sh.seed
            );
            gaps.push((g, floor));
        }
        let ((g3, f3), (g2, _)) = (gaps[0], gaps[1]);
        if g3 > 10.0 * f3 {
            let ratio = g2 / g3;
            assert!(
                (10.0..=1000.0).contains(&ratio),
                "seed {}: gap ratio {ratio}",
                sh.seed
            );
        }
        ran += 1;
    }
    assert_eq!(ran, shapes.len());
}
