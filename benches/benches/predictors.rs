//! The data layer: predictors from one factorization against one SVD per stage, the scaling of
//! Hankel matrix + factorization + predictors with the data length and depth, the 10⁶-sample
//! predictors against a single thin QR of the same matrix, and the rank report.

use std::hint::black_box;
use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{
    criterion_group, criterion_main, BatchSize, BenchmarkGroup, BenchmarkId, Criterion, Throughput,
};
use ddgame_benches::{paper_data, qr_flops, thin_qr};
use ddgame_game::Trajectory;
use ddgame_hankel::{
    columns, hankel_transposed, Predictors, RankOptions, RankReport, RowLayout, Tolerance,
};

const T_INI: usize = 2;
/// m + p of the paper's system.
const WIDTH: usize = 4;

/// Predictors::new against Predictors::per_stage_svd on the paper's data, T_max = 100.
fn one_qr_vs_svd_per_stage(c: &mut Criterion) {
    let data = paper_data(500);
    let opts = RankOptions::default();
    let mut g = c.benchmark_group("predictors_paper_T100");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    g.bench_function("new_one_qr", |b| {
        b.iter(|| Predictors::new(black_box(&data), T_INI, 100, &opts).unwrap())
    });
    g.bench_function("per_stage_svd", |b| {
        b.iter(|| {
            Predictors::per_stage_svd(black_box(&data), T_INI, 100, Tolerance::Default).unwrap()
        })
    });
    g.finish();
}

/// Predictors::new (throughput: the flops of the thin QR of the columns × 4L matrix) and the
/// Hankel matrix alone (throughput: its entries) at depth L = `depth`, under the two `ids`.
fn predictors_and_hankel(
    g: &mut BenchmarkGroup<'_, WallTime>,
    [predictors_id, hankel_id]: [BenchmarkId; 2],
    data: &[Trajectory],
    depth: usize,
) {
    let opts = RankOptions::default();
    let cols = columns(data, depth);
    g.throughput(Throughput::Elements(qr_flops(cols, WIDTH * depth) as u64));
    g.bench_function(predictors_id, |b| {
        b.iter(|| Predictors::new(black_box(data), T_INI, depth - T_INI, &opts).unwrap())
    });
    g.throughput(Throughput::Elements((cols * WIDTH * depth) as u64));
    g.bench_function(hankel_id, |b| {
        b.iter(|| {
            hankel_transposed(
                black_box(data),
                depth,
                RowLayout::PastFuture { t_ini: T_INI },
            )
        })
    });
}

/// Hankel matrix alone and Predictors::new (Hankel + QR + predictors) for lengths 10³…10⁶ and
/// depths L = 10, 50, 200. Throughput: the flops of the thin QR of the columns × 4L matrix.
fn data_layer_scaling(c: &mut Criterion) {
    let grid: &[(usize, &[usize])] = &[
        (1_000, &[10, 50, 200]),
        (10_000, &[10, 50, 200]),
        (100_000, &[10, 50]),
    ];
    let mut g = c.benchmark_group("data_layer");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    for &(len, depths) in grid {
        let data = paper_data(len);
        for &depth in depths {
            let id = format!("len{len}_L{depth}");
            predictors_and_hankel(
                &mut g,
                [
                    BenchmarkId::new("predictors", &id),
                    BenchmarkId::new("hankel", &id),
                ],
                &data,
                depth,
            );
        }
    }
    g.finish();
}

/// 10⁶ samples, L = 50: the whole predictors against one thin QR of the same Hankel matrix
/// (both at faer's global parallelism, rayon on every core).
///
/// Each iteration takes seconds, so criterion's ten samples of each side take minutes: the group
/// runs only with `DDGAME_BENCH_1E6=1`. The `targets` example measures the same ratio in
/// alternating rounds, and `benches/report.py` reports that.
fn million_samples(c: &mut Criterion) {
    if std::env::var_os("DDGAME_BENCH_1E6").is_none() {
        return;
    }
    let len = 1_000_000;
    let depth = 50;
    let data = paper_data(len);
    let flops = qr_flops(columns(&data, depth), WIDTH * depth);
    let par = faer::get_global_parallelism();
    let mut g = c.benchmark_group("data_layer_1e6_L50");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(5))
        .throughput(Throughput::Elements(flops as u64));
    g.bench_function("thin_qr", |b| {
        b.iter_batched(
            || hankel_transposed(&data, depth, RowLayout::PastFuture { t_ini: T_INI }),
            |a| thin_qr(a, par),
            BatchSize::PerIteration,
        )
    });
    let ids = ["predictors", "hankel"].map(BenchmarkId::from_parameter);
    predictors_and_hankel(&mut g, ids, &data, depth);
    g.finish();
}

/// RankReport::analyze (order, lag, T_limit by bisection) for increasing data length.
fn rank_report(c: &mut Criterion) {
    let opts = RankOptions::default();
    let mut g = c.benchmark_group("rank_report");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_secs(1));
    for len in [250, 500, 1000, 2000] {
        let data = paper_data(len);
        g.bench_with_input(BenchmarkId::from_parameter(len), &data, |b, data| {
            b.iter(|| RankReport::analyze(black_box(data), T_INI, &opts).unwrap())
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    one_qr_vs_svd_per_stage,
    data_layer_scaling,
    million_samples,
    rank_report
);
criterion_main!(benches);
