//! The accuracy side of `benches/estimators.rs`: the relative error ‖K_1 − K_1^exact‖_F /
//! ‖K_1^exact‖_F of Algorithm 1's first-stage gain at T = 20 with each estimator, on the paper's
//! system with output noise σ = 10⁻² (initial window exact), against the same record without
//! noise. Median and largest over five records per cell, printed as a markdown table.
//!
//! `cargo run --release -p ddgame-benches --example estimator_errors`

use ddgame_benches::ESTIMATORS;
use ddgame_engine::{solve, SolveOptions};
use ddgame_game::Game;
use ddgame_hankel::Estimator;
use ddgame_testkit::{noisy::with_output_noise, paper_game};

fn k1(game: &Game, estimator: Estimator) -> Vec<f64> {
    let mut opts = SolveOptions {
        horizon: 20,
        ..Default::default()
    };
    opts.data.estimator = estimator;
    let doc = solve(game, &opts).expect("the estimate answers");
    doc.stages[0].k.iter().flatten().copied().collect()
}

fn main() {
    println!(
        "| samples | {} |",
        ESTIMATORS
            .map(|e| format!("{e:?}").to_lowercase())
            .join(" | ")
    );
    println!("| --- |{}", " --- |".repeat(ESTIMATORS.len()));
    for samples in [1_000, 10_000, 100_000] {
        let mut errors = vec![Vec::new(); ESTIMATORS.len()];
        for seed in 1..=5 {
            let clean = paper_game(samples, seed);
            let exact = k1(&clean, Estimator::Cut);
            let norm = exact.iter().map(|x| x * x).sum::<f64>().sqrt();
            let (noisy, _) = with_output_noise(&clean, 1e-2, seed, false);
            for (e, errs) in ESTIMATORS.iter().zip(errors.iter_mut()) {
                let k = k1(&noisy, *e);
                let d = k
                    .iter()
                    .zip(&exact)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>();
                errs.push(d.sqrt() / norm);
            }
        }
        let cells: Vec<String> = errors
            .iter_mut()
            .map(|v| {
                v.sort_by(f64::total_cmp);
                format!("{:.1e} ({:.1e})", v[v.len() / 2], v[v.len() - 1])
            })
            .collect();
        println!("| {samples} | {} |", cells.join(" | "));
    }
}
