//! One of the largest cases per run, for peak resident memory (`/usr/bin/time -v`):
//!
//! `peak_memory fixture-large | large-solve | backward-150 | predictors-1e6 | data-1e6`
//!
//! `fixture-large` and `data-1e6` build only the inputs of `large-solve` and `predictors-1e6`,
//! so that the difference is what the computation itself adds.

use ddgame_backward::SolverSettings;
use ddgame_benches::{paper, paper_data, shaped, LARGE};
use ddgame_hankel::{Predictors, RankOptions};

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_default();
    match mode.as_str() {
        "fixture-large" => {
            let (prep, _) = shaped(LARGE, 1);
            std::hint::black_box(&prep);
        }
        "large-solve" => {
            let (prep, _) = shaped(LARGE, 1);
            let mut solver = prep.solver(LARGE.horizon, SolverSettings::default());
            solver
                .solve(&prep.pred, prep.costs(), LARGE.horizon)
                .unwrap();
            println!("K_1 norm {:.6e}", solver.k(1).norm_l2());
        }
        "backward-150" => {
            let prep = paper(500, 150);
            let g = ddgame_horizon::backward_gains(
                &prep.pred,
                prep.costs(),
                150,
                SolverSettings::default(),
                None,
            )
            .unwrap();
            println!("K_1(150) norm {:.6e}", g.k(150).norm_l2());
        }
        "data-1e6" => {
            let data = paper_data(1_000_000);
            std::hint::black_box(&data);
        }
        "predictors-1e6" => {
            let data = paper_data(1_000_000);
            let pred = Predictors::new(&data, 2, 48, &RankOptions::default()).unwrap();
            println!("G_48 norm {:.6e}", pred.g(48).norm_l2());
        }
        _ => {
            eprintln!(
                "usage: peak_memory fixture-large|large-solve|backward-150|data-1e6|predictors-1e6"
            );
            std::process::exit(2);
        }
    }
}
