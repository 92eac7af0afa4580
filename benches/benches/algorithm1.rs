//! Algorithm 1: one solve on the paper's example for T = 10…400, a grid over (N, m_i, p, T_ini),
//! and the large game against faer's own matmul rate at the shapes the solver uses.
//!
//! Throughput is `ddgame_backward::solve_flops` (multiply-adds counted as 2), so criterion's
//! "elem/s" reads as flop/s.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use ddgame_backward::{solve_flops, SolverSettings};
use ddgame_benches::{
    full_product, full_product_flops, paper, product_factors, shaped, triangle_product_flops,
    upper_product, Shape, LARGE,
};
use faer::{Mat, Par};

/// Horizon of the (N, m_i, p, T_ini) grid.
pub const GRID_T: usize = 25;

fn paper_horizons(c: &mut Criterion) {
    let prep = paper(2000, 400);
    let mut g = c.benchmark_group("solve_paper");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    for t in [10, 50, 150, 400] {
        let mut solver = prep.solver(t, SolverSettings::default());
        g.throughput(Throughput::Elements(solve_flops(solver.dims(), t) as u64));
        g.bench_function(BenchmarkId::from_parameter(t), |b| {
            b.iter(|| {
                solver
                    .solve(black_box(&prep.pred), prep.costs(), t)
                    .unwrap()
            })
        });
    }
    g.finish();
}

fn shape_grid(c: &mut Criterion) {
    let mut g = c.benchmark_group("solve_grid_T25");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_millis(500));
    for n in [2, 4, 8, 16] {
        for mi in [1, 2] {
            for p in [2, 8] {
                for t_ini in [2, 4] {
                    let shape = Shape::grid(n, mi, p, t_ini, GRID_T);
                    let (prep, _) = shaped(shape, 1);
                    let mut solver = prep.solver(GRID_T, SolverSettings::default());
                    g.throughput(Throughput::Elements(
                        solve_flops(solver.dims(), GRID_T) as u64
                    ));
                    g.bench_function(BenchmarkId::from_parameter(shape.label()), |b| {
                        b.iter(|| {
                            solver
                                .solve(black_box(&prep.pred), prep.costs(), GRID_T)
                                .unwrap()
                        })
                    });
                }
            }
        }
    }
    g.finish();
}

/// The large game (N = 8, m_i = 1, p = 4, n = 6, T_ini = 3, T = 200) sequential and on two
/// threads, and faer's matmul at the solver's P-update shape: the upper triangle of
/// d × (p + 2m) × d with d = d_{T+1} = 1636 and d = 818 (half way), both factors stored as
/// d × (p + 2m) columns as in the solver; plus the full rectangular product of the same shape.
fn large_game(c: &mut Criterion) {
    let (prep, _) = shaped(LARGE, 1);
    let t = LARGE.horizon;
    let mut g = c.benchmark_group("solve_large");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(5));
    for (name, par) in [("seq", Par::Seq), ("rayon2", Par::rayon(2))] {
        let mut solver = prep.solver(
            t,
            SolverSettings {
                par,
                ..Default::default()
            },
        );
        g.throughput(Throughput::Elements(solve_flops(solver.dims(), t) as u64));
        g.bench_function(name, |b| {
            b.iter(|| {
                solver
                    .solve(black_box(&prep.pred), prep.costs(), t)
                    .unwrap()
            })
        });
    }
    g.finish();

    let k = LARGE.outputs + 2 * LARGE.m();
    let mut g = c.benchmark_group("matmul_ref");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_secs(1));
    for d in [1636, 818] {
        let (left, right) = product_factors(d, k);
        let mut dst = Mat::<f64>::zeros(d, d);
        for (name, par) in [("seq", Par::Seq), ("rayon2", Par::rayon(2))] {
            g.throughput(Throughput::Elements(triangle_product_flops(d, k) as u64));
            g.bench_function(BenchmarkId::new(format!("upper_{name}"), d), |b| {
                b.iter(|| upper_product(&mut dst, &left, &right, par))
            });
            g.throughput(Throughput::Elements(full_product_flops(d, k) as u64));
            g.bench_function(BenchmarkId::new(format!("full_{name}"), d), |b| {
                b.iter(|| full_product(&mut dst, &left, &right, par))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, paper_horizons, shape_grid, large_game);
criterion_main!(benches);
