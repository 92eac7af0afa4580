//! The estimators of the predictors on noisy records: `ddgame_hankel::estimate` (noise report,
//! order, lag, rank test, predictors G_1..G_20) for each estimator at 10³, 10⁴ and 10⁵ samples of
//! the paper's system with output noise σ = 10⁻². The accuracy of each is printed by
//! `cargo run --release -p ddgame-benches --example estimator_errors`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use ddgame_benches::ESTIMATORS;
use ddgame_hankel::{estimate, EstimateOptions};
use ddgame_testkit::{noisy::with_output_noise, paper_game};

const T_MAX: usize = 20;

fn estimators(c: &mut Criterion) {
    let mut g = c.benchmark_group("estimate_noisy_T20");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(3));
    for samples in [1_000, 10_000, 100_000] {
        let (game, _) = with_output_noise(&paper_game(samples, 1), 1e-2, 1, false);
        g.throughput(Throughput::Elements(samples as u64));
        for e in ESTIMATORS {
            let opts = EstimateOptions {
                estimator: e,
                ..Default::default()
            };
            g.bench_function(
                BenchmarkId::new(format!("{e:?}").to_lowercase(), samples),
                |b| b.iter(|| estimate(black_box(&game.data), game.t_ini, T_MAX, &opts).unwrap()),
            );
        }
    }
    g.finish();
}

criterion_group!(benches, estimators);
criterion_main!(benches);
