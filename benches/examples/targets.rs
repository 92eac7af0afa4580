//! The benchmark targets measured in one process, as ratios: the two sides of each comparison
//! run in alternating rounds and the fastest round of each side counts (the machine is shared;
//! the minimum is the least disturbed run). Prints one JSON object per line.
//!
//! `cargo run --release -p ddgame-benches --example targets [-- --quick]`

use std::hint::black_box;
use std::time::Instant;

use ddgame_backward::{solve_flops, SolverSettings};
use ddgame_benches::{
    full_product, full_product_flops, paper, paper_data, product_factors, shaped, thin_qr,
    triangle_product_flops, upper_product, LARGE,
};
use ddgame_hankel::{hankel_transposed, Predictors, RankOptions, RowLayout, Tolerance};
use faer::{Mat, Par};

/// Seconds of one call of `f`, averaged over `reps` calls.
fn time<R>(reps: usize, mut f: impl FnMut() -> R) -> f64 {
    let start = Instant::now();
    for _ in 0..reps {
        black_box(f());
    }
    start.elapsed().as_secs_f64() / reps as f64
}

/// Fastest round of each of two sides, run alternately for `rounds` rounds.
fn pair<A, B>(
    rounds: usize,
    reps: (usize, usize),
    mut a: impl FnMut() -> A,
    mut b: impl FnMut() -> B,
) -> (f64, f64) {
    let (mut ta, mut tb) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..rounds {
        ta = ta.min(time(reps.0, &mut a));
        tb = tb.min(time(reps.1, &mut b));
    }
    (ta, tb)
}

/// Idle CPUs (0 … number of cores) over `ms` milliseconds, from /proc/stat.
fn idle_cores(ms: u64) -> f64 {
    fn read() -> Option<(u64, u64, usize)> {
        let stat = std::fs::read_to_string("/proc/stat").ok()?;
        let cores = stat
            .lines()
            .filter(|l| l.starts_with("cpu") && !l.starts_with("cpu "))
            .count();
        let f: Vec<u64> = stat
            .lines()
            .next()?
            .split_whitespace()
            .skip(1)
            .filter_map(|x| x.parse().ok())
            .collect();
        let idle = f.get(3)? + f.get(4).copied().unwrap_or(0);
        Some((idle, f.iter().take(8).sum(), cores))
    }
    let Some((i0, t0, n)) = read() else {
        return f64::NAN;
    };
    std::thread::sleep(std::time::Duration::from_millis(ms));
    let Some((i1, t1, _)) = read() else {
        return f64::NAN;
    };
    if t1 == t0 {
        return f64::NAN;
    }
    n as f64 * (i1 - i0) as f64 / (t1 - t0) as f64
}

/// Waits (up to `max_s` seconds) until at least 1.8 cores are idle; returns the idle cores seen last.
fn wait_quiet(max_s: u64) -> f64 {
    let start = Instant::now();
    loop {
        let idle = idle_cores(250);
        if idle.is_nan() || idle >= 1.8 || start.elapsed().as_secs() >= max_s {
            return idle;
        }
    }
}

/// CPU time (ns) of every thread of this process, from /proc/self/task/*/schedstat.
fn thread_cpu() -> std::collections::HashMap<String, u64> {
    let mut out = std::collections::HashMap::new();
    if let Ok(dir) = std::fs::read_dir("/proc/self/task") {
        for e in dir.flatten() {
            let tid = e.file_name().to_string_lossy().into_owned();
            if let Ok(s) = std::fs::read_to_string(e.path().join("schedstat")) {
                if let Some(ns) = s.split_whitespace().next().and_then(|x| x.parse().ok()) {
                    out.insert(tid, ns);
                }
            }
        }
    }
    out
}

/// Runs `f` and returns (wall s, total CPU s, largest CPU s of one thread).
fn cpu_timed<R>(f: impl FnOnce() -> R) -> (f64, f64, f64) {
    let before = thread_cpu();
    let start = Instant::now();
    black_box(f());
    let wall = start.elapsed().as_secs_f64();
    let after = thread_cpu();
    let deltas: Vec<f64> = after
        .iter()
        .map(|(tid, &ns)| (ns - before.get(tid).copied().unwrap_or(0)) as f64 * 1e-9)
        .collect();
    (
        wall,
        deltas.iter().sum(),
        deltas.iter().cloned().fold(0.0, f64::max),
    )
}

fn report(name: &str, what: &str, a: f64, b: f64, ratio: f64, target: &str, pass: bool) {
    println!(
        "{{\"name\":\"{name}\",\"what\":\"{what}\",\"a\":{a:e},\"b\":{b:e},\"ratio\":{ratio:.4},\"target\":\"{target}\",\"pass\":{pass}}}"
    );
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let rounds = if quick { 2 } else { 5 };
    let opts = RankOptions::default();

    // 1. One QR against one SVD per stage, paper data, T_max = 100.
    {
        let data = paper_data(500);
        let (new, svd) = pair(
            rounds,
            (20, 2),
            || Predictors::new(&data, 2, 100, &opts).unwrap(),
            || Predictors::per_stage_svd(&data, 2, 100, Tolerance::Default).unwrap(),
        );
        report(
            "predictors_one_qr_vs_svd_per_stage",
            "Predictors::new vs per_stage_svd, paper data (500 samples), T_max = 100: a = new [s], b = per-stage SVD [s], ratio = b/a",
            new,
            svd,
            svd / new,
            "report",
            true,
        );
    }

    // 2. 10⁶ samples, L = 50: predictors within 3× of one thin QR of the same matrix, with faer's
    // default parallelism (rayon, every core) and sequential.
    {
        let data = paper_data(1_000_000);
        let default_par = faer::get_global_parallelism();
        for (label, par) in [("par", default_par), ("seq", Par::Seq)] {
            faer::set_global_parallelism(par);
            let (mut tp, mut tq) = (f64::INFINITY, f64::INFINITY);
            let mut idle = f64::INFINITY;
            for _ in 0..rounds.min(2) {
                idle = idle.min(wait_quiet(10));
                tp = tp.min(time(1, || Predictors::new(&data, 2, 48, &opts).unwrap()));
                let xt = hankel_transposed(&data, 50, RowLayout::PastFuture { t_ini: 2 });
                tq = tq.min(time(1, || thin_qr(xt.clone(), par)));
            }
            report(
                &format!("predictors_1e6_vs_thin_qr_{label}"),
                &format!("Predictors::new (Hankel + QR + predictors) vs faer qr_in_place of the same 999951 x 200 Hankel matrix, faer parallelism {par:?}: a = predictors [s], b = QR [s], ratio = a/b; fewest idle cores seen {idle:.2}"),
                tp,
                tq,
                tp / tq,
                "<= 3",
                tp / tq <= 3.0,
            );
        }
        faer::set_global_parallelism(default_par);
    }

    // 3. Large game: GFLOP/s of one solve against faer's matmul at the P-update shape.
    {
        let (prep, _) = shaped(LARGE, 1);
        let t = LARGE.horizon;
        let k = LARGE.outputs + 2 * LARGE.m();
        let d = prep.dims(t).d(t + 1);
        let (left, right) = product_factors(d, k);
        let mut dst = Mat::<f64>::zeros(d, d);
        for (label, par) in [("seq", Par::Seq), ("rayon2", Par::rayon(2))] {
            let mut solver = prep.solver(
                t,
                SolverSettings {
                    par,
                    ..Default::default()
                },
            );
            let flops = solve_flops(solver.dims(), t);
            let mut ts = f64::INFINITY;
            let (mut tl, mut tf) = (f64::INFINITY, f64::INFINITY);
            let mut idle = f64::INFINITY;
            for _ in 0..rounds.min(3) {
                idle = idle.min(wait_quiet(10));
                ts = ts.min(time(1, || {
                    solver.solve(&prep.pred, prep.costs(), t).unwrap()
                }));
                tl = tl.min(time(20, || upper_product(&mut dst, &left, &right, par)));
                tf = tf.min(time(20, || full_product(&mut dst, &left, &right, par)));
            }
            let gs = flops / ts * 1e-9;
            let gl = triangle_product_flops(d, k) / tl * 1e-9;
            let gf = full_product_flops(d, k) / tf * 1e-9;
            report(
                &format!("large_solve_vs_matmul_{label}"),
                &format!("large game (N=8, m_i=1, p=4, T_ini=3, T=200) solve GFLOP/s (a) vs faer matmul {d}x{k}x{d} GFLOP/s (b), {label}; ratio = a/b; fewest idle cores seen {idle:.2}"),
                gs,
                gf,
                gs / gf,
                ">= 0.30",
                gs / gf >= 0.30,
            );
            report(
                &format!("large_solve_vs_upper_matmul_{label}"),
                &format!("large game solve GFLOP/s (a) vs faer triangular (upper) matmul {d}x{k}x{d} GFLOP/s (b), {label}; ratio = a/b"),
                gs,
                gl,
                gs / gl,
                "report",
                true,
            );
        }
    }

    // 4. Window recursion against Algorithm 1 per horizon, and thread scaling.
    {
        let short = paper(500, 164);
        let long = paper(2000, 400);
        let set = SolverSettings::default();
        for t_max in [50, 150] {
            wait_quiet(10);
            let (tw, tb) = pair(
                rounds,
                (200, 1),
                || ddgame_horizon::window_gains(&short.pred, short.costs(), t_max, 1e12).unwrap(),
                || {
                    ddgame_horizon::backward_gains(&short.pred, short.costs(), t_max, set, None)
                        .unwrap()
                },
            );
            let target = 100.0;
            report(
                &format!("window_vs_backward_{t_max}"),
                &format!("backward_gains (a, 2 threads) vs window_gains (b), T = 1..{t_max}, 500 samples; ratio = a/b"),
                tb,
                tw,
                tb / tw,
                ">= 100",
                tb / tw >= target,
            );
        }
        let tw = (0..rounds)
            .map(|_| {
                time(200, || {
                    ddgame_horizon::window_gains(&short.pred, short.costs(), 164, 1e12).unwrap()
                })
            })
            .fold(f64::INFINITY, f64::min);
        report(
            "window_164",
            "window_gains T = 1..164 (t_limit of the 500 samples) [s]",
            tw,
            1e-3,
            tw / 1e-3,
            "< 1 ms",
            tw < 1e-3,
        );
        let tw = (0..rounds)
            .map(|_| {
                time(100, || {
                    ddgame_horizon::window_gains(&long.pred, long.costs(), 400, 1e12).unwrap()
                })
            })
            .fold(f64::INFINITY, f64::min);
        let tb = time(1, || {
            ddgame_horizon::backward_gains(&long.pred, long.costs(), 400, set, None).unwrap()
        });
        report(
            "window_vs_backward_400",
            "backward_gains (a, 2 threads, one run) vs window_gains (b), T = 1..400, 2000 samples; ratio = a/b",
            tb,
            tw,
            tb / tw,
            ">= 1000",
            tb / tw >= 1000.0,
        );

        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        for (t_max, target) in [(150, 1.8), (50, 1.7)] {
            let reps = if t_max == 50 { 40 } else { 2 };
            let run = |pool: &rayon::ThreadPool| {
                cpu_timed(|| {
                    for _ in 0..reps {
                        black_box(pool.install(|| {
                            ddgame_horizon::backward_gains(
                                &short.pred,
                                short.costs(),
                                t_max,
                                set,
                                None,
                            )
                            .unwrap()
                        }));
                    }
                })
            };
            let (mut t1, mut t2, mut c1, mut c2, mut max2) =
                (f64::INFINITY, f64::INFINITY, 0.0, 0.0, 0.0);
            let mut idle = f64::INFINITY;
            // A 2-thread round of T = 1..50 lasts about 0.1 s, short enough for one tenant's
            // burst to spoil it: more rounds for the short sweep.
            let sweep_rounds = if t_max == 50 {
                3 * rounds + 2
            } else {
                rounds + 2
            };
            for _ in 0..sweep_rounds {
                idle = idle.min(wait_quiet(5));
                let (w, c, _) = run(&one);
                if w < t1 {
                    (t1, c1) = (w, c);
                }
                let (w, c, mx) = run(&two);
                if w < t2 {
                    (t2, c2, max2) = (w, c, mx);
                }
            }
            let (t1, t2) = (t1 / reps as f64, t2 / reps as f64);
            report(
                &format!("threads_backward_{t_max}"),
                &format!(
                    "backward_gains T = 1..{t_max} on 1 thread (a) vs 2 threads (b), ratio = a/b; fewest idle cores seen before a round {idle:.2}; CPU time of the 2-thread run / 1-thread run {:.3}; 1-thread CPU / busiest thread of the 2-thread run {:.2} (the speedup on two free cores)",
                    c2 / c1,
                    c1 / max2
                ),
                t1,
                t2,
                t1 / t2,
                &format!(">= {target}"),
                t1 / t2 >= target,
            );
        }
    }
}
