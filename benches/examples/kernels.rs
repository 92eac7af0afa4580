//! Named kernels timed in a loop, for before/after comparisons of library changes: build this
//! example before and after a change, then run the two binaries alternately
//! (`benches/ab.sh OLD NEW CASE…`). Prints `CASE seconds` (fastest of `--rounds`).
//!
//! Cases: solve-paper-50, solve-paper-150, solve-paper-400, solve-large, solve-large-par,
//! solve-grid-16, backward-TMAX and backward-TMAX-1t (e.g. backward-50, backward-150-1t),
//! window-164, sweep-window-50,
//! sweep-backward-50, sweep-backward-100 (Algorithm 2 with closed loops, as `ddgame sweep` runs it),
//! closed-loop-1000 (one closed loop of M = 1000 steps, paper gains at T = 50),
//! predictors-paper (= predictors-500-100), predictors-SAMPLES-TMAX,
//! oracle-infinite.

use std::hint::black_box;
use std::time::Instant;

use ddgame_backward::SolverSettings;
use ddgame_benches::{paper, paper_game, shaped, Shape, LARGE};
use ddgame_hankel::{Predictors, RankOptions};
use ddgame_oracle::{infinite_horizon, Dynamics, InfiniteOptions};
use faer::Par;

fn best(rounds: usize, reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t = f64::INFINITY;
    for _ in 0..rounds {
        let s = Instant::now();
        for _ in 0..reps {
            f();
        }
        t = t.min(s.elapsed().as_secs_f64() / reps as f64);
    }
    t
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rounds = args
        .iter()
        .position(|a| a == "--rounds")
        .map(|i| args[i + 1].parse().unwrap())
        .unwrap_or(3);
    for case in args
        .iter()
        .filter(|a| !a.starts_with("--") && a.parse::<usize>().is_err())
    {
        let t = match case.as_str() {
            "solve-paper-50" | "solve-paper-150" | "solve-paper-400" => {
                let t: usize = case.rsplit('-').next().unwrap().parse().unwrap();
                let prep = if t > 164 {
                    paper(2000, 400)
                } else {
                    paper(500, 164)
                };
                let mut s = prep.solver(t, SolverSettings::default());
                let reps = (400_000 / (t * t)).max(1);
                best(rounds, reps, || {
                    black_box(s.solve(&prep.pred, prep.costs(), t).unwrap());
                })
            }
            "solve-large" | "solve-large-par" => {
                let (prep, _) = shaped(LARGE, 1);
                let par = if case.ends_with("par") {
                    Par::rayon(2)
                } else {
                    Par::Seq
                };
                let mut s = prep.solver(
                    LARGE.horizon,
                    SolverSettings {
                        par,
                        ..Default::default()
                    },
                );
                best(rounds, 1, || {
                    black_box(s.solve(&prep.pred, prep.costs(), LARGE.horizon).unwrap());
                })
            }
            "solve-grid-16" => {
                let shape = Shape::grid(16, 1, 2, 2, 25);
                let (prep, _) = shaped(shape, 1);
                let mut s = prep.solver(25, SolverSettings::default());
                best(rounds, 3, || {
                    black_box(s.solve(&prep.pred, prep.costs(), 25).unwrap());
                })
            }
            c if c.starts_with("backward-") => {
                let t: usize = case.split('-').nth(1).unwrap().parse().unwrap();
                let k = if case.ends_with("1t") { 1 } else { 2 };
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(k)
                    .build()
                    .unwrap();
                let prep = paper(500, 164);
                let reps = if t == 50 { 20 } else { 1 };
                best(rounds, reps, || {
                    pool.install(|| {
                        black_box(
                            ddgame_horizon::backward_gains(
                                &prep.pred,
                                prep.costs(),
                                t,
                                SolverSettings::default(),
                                None,
                            )
                            .unwrap(),
                        );
                    })
                })
            }
            "sweep-window-50" | "sweep-backward-50" | "sweep-backward-100" => {
                let prep = paper(500, 164);
                let z0 = prep.z0.clone().unwrap();
                let t_max: usize = case.rsplit('-').next().unwrap().parse().unwrap();
                let mut opts = ddgame_horizon::SweepOptions::new(t_max);
                if case.contains("backward") {
                    opts.method = ddgame_horizon::Method::Backward;
                }
                best(rounds, 5, || {
                    black_box(
                        ddgame_horizon::sweep(&prep.pred, prep.costs(), z0.as_ref(), &opts, None)
                            .unwrap(),
                    );
                })
            }
            "closed-loop-1000" => {
                let prep = paper(500, 164);
                let z0 = prep.z0.clone().unwrap();
                let gains =
                    ddgame_horizon::window_gains(&prep.pred, prep.costs(), 50, 1e12).unwrap();
                let w = ddgame_horizon::WindowDynamics::new(&prep.pred);
                best(rounds, 100, || {
                    black_box(ddgame_horizon::closed_loop(
                        &w,
                        prep.costs(),
                        gains.k(50),
                        gains.l(50),
                        z0.as_ref(),
                        1000,
                        false,
                    ));
                })
            }
            "window-164" => {
                let prep = paper(500, 164);
                best(rounds, 200, || {
                    black_box(
                        ddgame_horizon::window_gains(&prep.pred, prep.costs(), 164, 1e12).unwrap(),
                    );
                })
            }
            // predictors-paper = predictors-500-100: paper data of that many samples, T_max.
            c if c.starts_with("predictors-") => {
                let sizes: Vec<usize> = c.split('-').filter_map(|s| s.parse().ok()).collect();
                let (samples, t_max) = match sizes[..] {
                    [s, t] => (s, t),
                    _ => (500, 100),
                };
                let data = paper_game(samples, 1).data;
                let reps = (10_000 / samples).max(1);
                best(rounds, reps, || {
                    black_box(Predictors::new(&data, 2, t_max, &RankOptions::default()).unwrap());
                })
            }
            "oracle-infinite" => {
                let game = paper_game(500, 1);
                let sys = game.system.as_ref().unwrap();
                let x1 = sys.x1.as_ref().map(|x| x.as_ref());
                best(rounds, 20, || {
                    black_box(
                        infinite_horizon(
                            Dynamics::from(sys),
                            game.costs(),
                            x1,
                            InfiniteOptions::default(),
                        )
                        .unwrap(),
                    );
                })
            }
            other => panic!("unknown case {other}"),
        };
        println!("{case} {t:.6e}");
    }
}
