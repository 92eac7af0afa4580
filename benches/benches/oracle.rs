//! The known-dynamics coupled Riccati recursion on the paper's system: finite horizons and the
//! infinite-horizon limit.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use ddgame_benches::paper_game;
use ddgame_oracle::{finite_horizon, infinite_horizon, Dynamics, InfiniteOptions};

fn oracle(c: &mut Criterion) {
    let game = paper_game(500, 1);
    let sys = game.system.as_ref().expect("the paper's system");
    let x1 = sys.x1.as_ref().map(|x| x.as_ref());
    let mut g = c.benchmark_group("oracle");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_millis(500));
    for t in [50, 400] {
        g.bench_function(BenchmarkId::new("finite", t), |b| {
            b.iter(|| {
                finite_horizon(Dynamics::from(black_box(sys)), game.costs(), t, x1, 1e12).unwrap()
            })
        });
    }
    g.bench_function("infinite", |b| {
        b.iter(|| {
            infinite_horizon(
                Dynamics::from(black_box(sys)),
                game.costs(),
                x1,
                InfiniteOptions::default(),
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, oracle);
criterion_main!(benches);
