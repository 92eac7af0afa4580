//! The noise report against the noise that was put in.
//!
//! * Exact data (the paper's record, random games of the test kit) are recognized as exact:
//!   every σ̂_j below 1e-10·RMS(y_j).
//! * White Gaussian output noise of std σ·RMS(y) on the paper's system: σ̂_j within
//!   4/√N relative of the truth (the information limit is 1/√(2N); the estimator reaches about
//!   1.1× that, so 4/√N is about 3.6 standard deviations), and n̂ = 3 with the weakest mode
//!   reported above the margin — for N = 500 … 10⁴ and σ = 10⁻³ … 0.1.
//! * The noise-aware rank of H_L is mL + n at shallow and deep depths alike, where a relative
//!   threshold would count the noise.

use ddgame_hankel::{noise_report, noisy_lag, noisy_rank, HankelError, RankOptions, EDGE_MARGIN};
use ddgame_testkit::noisy::with_output_noise;
use ddgame_testkit::paper_game;

/// The default budget of one data matrix.
fn budget() -> usize {
    RankOptions::default().max_elements
}

#[test]
fn exact_data_are_recognized_as_exact() {
    let game = paper_game(500, 1);
    let r = noise_report(&game.data, budget()).unwrap();
    assert!(r.exact, "σ̂ = {:?}, rms = {:?}", r.sigma, r.rms);
    assert!(r.order.is_none());
}

#[test]
fn sigma_and_order_match_the_noise_put_in() {
    for (samples, sigma, seed) in [
        (500, 1e-2, 1),
        (500, 0.1, 2),
        (2000, 1e-3, 3),
        (2000, 0.1, 4),
        (10_000, 1e-2, 5),
    ] {
        let (game, std) = with_output_noise(&paper_game(samples, seed), sigma, seed, true);
        let r = noise_report(&game.data, budget()).unwrap();
        assert!(!r.exact, "N = {samples}, σ = {sigma}: seen as exact");
        for (j, s) in r.sigma.iter().enumerate() {
            let err = (s / std - 1.0).abs();
            assert!(
                err <= 4.0 / (samples as f64).sqrt(),
                "N = {samples}, σ = {sigma}: σ̂_{j} = {s:.4e} vs {std:.4e} ({err:.3})"
            );
        }
        let order = r.order.as_ref().unwrap();
        assert_eq!(order.order, 3, "N = {samples}, σ = {sigma}: {order:?}");
        assert!(order.last_kept_ratio.unwrap() > EDGE_MARGIN);
        assert!(order.first_dropped_ratio.unwrap() < EDGE_MARGIN);
        assert_eq!(noisy_lag(&game.data, &r, 3, 10, budget()).unwrap(), Some(2));
        for depth in [3, 20, 52] {
            let nr = noisy_rank(&game.data, depth, &r, budget()).unwrap();
            assert_eq!(
                nr.rank,
                2 * depth + 3,
                "N = {samples}, σ = {sigma}, L = {depth}: {:?} vs threshold {:e}",
                &nr.singular_values[..5],
                nr.threshold
            );
        }
    }
}

#[test]
fn the_noise_report_keeps_to_the_memory_budget() {
    // 2000 samples: the shallowest matrix of the report is (m + p)L × ~2000, far above 1000.
    let (game, _) = with_output_noise(&paper_game(2000, 7), 1e-2, 7, true);
    match noise_report(&game.data, 1000) {
        Err(HankelError::Budget { asked, allowed, .. }) => {
            assert!(asked > 1000 && allowed == 1000, "{asked} of {allowed}")
        }
        other => panic!("expected the budget to refuse, got {other:?}"),
    }
}
