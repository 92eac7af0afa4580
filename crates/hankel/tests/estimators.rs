//! The estimators of G_t against the system that made the data.
//!
//! * The predictors of the true model ([`Model::predictors`]) are the data-driven ones on exact
//!   data (Theorem 1), to 1e-9 of ‖G_t‖ (the two routes differ by the conditioning of the data
//!   matrix, about 1e4 on the paper's record, times rounding).
//! * Every estimator reduces to the exact predictors on noise-free data: each forced on the
//!   paper's exact record gives `cut`'s G_t to 1e-8 of ‖G_t‖.
//! * On noisy records each estimator's G_1 (on the behavior) is within 25·σ/√N of the true one,
//!   relative to ‖G_1‖ (about 10 times the spread measured for ident, bcls and iv), plus σ/2 for
//!   cut and ls, whose errors-in-variables bias does not shrink with N; `auto` picks `ident`.

use ddgame_hankel::{estimate, EstimateOptions, Estimator, Model, Predictors, RankOptions};
use ddgame_testkit::noisy::with_output_noise;
use ddgame_testkit::{paper_game, paper_system};
use faer::Mat;

fn rel(a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) -> f64 {
    (a - b).norm_l2() / b.norm_l2()
}

fn true_model() -> Model {
    let s = paper_system();
    Model {
        a: s.a,
        b: s.b,
        c: s.c,
        d: s.d,
    }
}

#[test]
fn the_true_models_predictors_are_the_data_predictors() {
    let game = paper_game(500, 1);
    let data = Predictors::new(&game.data, 2, 20, &RankOptions::default()).unwrap();
    let info = data.info().clone();
    let model = true_model().predictors(2, 20, info).unwrap();
    for t in 1..=20 {
        let e = rel(model.g(t), data.g(t));
        assert!(e <= 1e-9, "t = {t}: ‖G_model − G_data‖/‖G‖ = {e:e}");
    }
}

#[test]
fn every_estimator_reduces_to_the_exact_predictors() {
    let game = paper_game(500, 1);
    let exact = Predictors::new(&game.data, 2, 20, &RankOptions::default()).unwrap();
    for estimator in [
        Estimator::Cut,
        Estimator::Ls,
        Estimator::Bcls,
        Estimator::Iv,
        Estimator::Ident,
    ] {
        let opts = EstimateOptions {
            estimator,
            ..Default::default()
        };
        let est =
            estimate(&game.data, 2, 20, &opts).unwrap_or_else(|e| panic!("{estimator:?}: {e}"));
        assert!(est.noise.exact);
        assert_eq!(est.estimator, estimator);
        for t in 1..=20 {
            let e = rel(est.predictors.g(t), exact.g(t));
            assert!(e <= 1e-8, "{estimator:?}, t = {t}: {e:e}");
        }
    }
}

#[test]
fn noisy_estimates_are_within_the_noise_of_the_true_predictors() {
    let truth = {
        let game = paper_game(500, 1);
        Predictors::new(&game.data, 2, 10, &RankOptions::default()).unwrap()
    };
    let proj = {
        let b = truth.behavior_basis();
        let d0 = b.nrows();
        let pi = b * b.transpose();
        move |g: faer::MatRef<'_, f64>| -> Mat<f64> {
            let mut out = g.to_owned();
            let past = g.get(.., ..d0) * &pi;
            out.get_mut(.., ..d0).copy_from(&past);
            out
        }
    };
    for (samples, sigma, seed) in [(2000, 1e-2, 11), (10_000, 1e-2, 12), (2000, 1e-3, 13)] {
        let (game, _) = with_output_noise(&paper_game(samples, seed), sigma, seed, true);
        let variance = 25.0 * sigma / (samples as f64).sqrt();
        for estimator in [
            Estimator::Auto,
            Estimator::Cut,
            Estimator::Ls,
            Estimator::Bcls,
            Estimator::Iv,
            Estimator::Ident,
        ] {
            let opts = EstimateOptions {
                estimator,
                ..Default::default()
            };
            let est = estimate(&game.data, 2, 10, &opts).unwrap();
            assert!(!est.noise.exact);
            if estimator == Estimator::Auto {
                assert_eq!(est.estimator, Estimator::Ident);
                assert!(est.consistent_predictors());
            }
            // cut and ls carry the errors-in-variables bias of the noisy past outputs, which
            // does not shrink with N.
            let bias = if matches!(estimator, Estimator::Cut | Estimator::Ls) {
                0.5 * sigma
            } else {
                0.0
            };
            let bound = variance + bias;
            let e = rel(proj(est.predictors.g(1)).as_ref(), truth.g(1));
            eprintln!(
                "N = {samples}, σ = {sigma}, {estimator:?}: G_1 error {e:.2e} (bound {bound:.2e})"
            );
            assert!(
                e <= bound,
                "N = {samples}, σ = {sigma}, {estimator:?}: {e:e} > {bound:e}"
            );
        }
    }
}
