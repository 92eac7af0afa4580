//! Algorithm 2's gains for every horizon: Algorithm 1 per horizon (`backward_gains`) against the
//! window recursion (`window_gains`), the full sweep with closed-loop costs, and the backward
//! sweep on one and two worker threads.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use ddgame_backward::{solve_flops, SolverSettings};
use ddgame_benches::{paper, Prepared};
use ddgame_horizon::{backward_gains, sweep, window_gains, Method, SweepOptions};

/// Σ_{T=1}^{t_max} solve_flops(T): the flops of a backward sweep.
fn sweep_flops(prep: &Prepared, t_max: usize) -> u64 {
    let dims = prep.dims(t_max);
    (1..=t_max).map(|t| solve_flops(&dims, t)).sum::<f64>() as u64
}

fn gains(c: &mut Criterion) {
    let short = paper(500, 164);
    let long = paper(2000, 400);
    let mut g = c.benchmark_group("gains");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for t_max in [25, 50, 100, 150] {
        g.throughput(Throughput::Elements(sweep_flops(&short, t_max)));
        g.bench_function(BenchmarkId::new("backward", t_max), |b| {
            b.iter(|| {
                backward_gains(
                    black_box(&short.pred),
                    short.costs(),
                    t_max,
                    SolverSettings::default(),
                    None,
                )
                .unwrap()
            })
        });
    }
    g.finish();
    // Throughput of the window recursion: horizons per second.
    let mut g = c.benchmark_group("window");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_millis(500));
    for (prep, t_max) in [
        (&short, 25),
        (&short, 50),
        (&short, 100),
        (&short, 150),
        (&short, 164),
        (&long, 400),
    ] {
        g.throughput(Throughput::Elements(t_max as u64));
        g.bench_function(BenchmarkId::from_parameter(t_max), |b| {
            b.iter(|| window_gains(black_box(&prep.pred), prep.costs(), t_max, 1e12).unwrap())
        });
    }
    g.finish();
}

fn full_sweep(c: &mut Criterion) {
    let prep = paper(500, 164);
    let z0 = prep.z0.clone().expect("paper window");
    let mut g = c.benchmark_group("sweep_full");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for t_max in [50, 150] {
        for (name, method) in [("window", Method::Window), ("backward", Method::Backward)] {
            let opts = SweepOptions {
                method,
                ..SweepOptions::new(t_max)
            };
            g.bench_function(BenchmarkId::new(name, t_max), |b| {
                b.iter(|| {
                    sweep(
                        black_box(&prep.pred),
                        prep.costs(),
                        z0.as_ref(),
                        &opts,
                        None,
                    )
                    .unwrap()
                })
            });
        }
    }
    g.finish();
}

fn threads(c: &mut Criterion) {
    let prep = paper(500, 164);
    let pools: Vec<_> = [1, 2]
        .iter()
        .map(|&k| {
            (
                k,
                rayon::ThreadPoolBuilder::new()
                    .num_threads(k)
                    .build()
                    .unwrap(),
            )
        })
        .collect();
    let mut g = c.benchmark_group("backward_threads");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for t_max in [50, 150] {
        g.throughput(Throughput::Elements(sweep_flops(&prep, t_max)));
        for (k, pool) in &pools {
            g.bench_function(BenchmarkId::new(format!("{k}thread"), t_max), |b| {
                b.iter(|| {
                    pool.install(|| {
                        backward_gains(
                            black_box(&prep.pred),
                            prep.costs(),
                            t_max,
                            SolverSettings::default(),
                            None,
                        )
                        .unwrap()
                    })
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, gains, full_sweep, threads);
criterion_main!(benches);
