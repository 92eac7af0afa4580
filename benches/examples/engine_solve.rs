//! `ddgame_engine::solve` of a problem file timed in this process: the Rust side of the Python
//! package's overhead benchmark (python/benches/overhead.py), which runs this binary and
//! `Problem.solve` in alternating rounds.
//!
//! `engine_solve FILE HORIZON REPS` loads FILE once, solves it a few times to warm up, then
//! REPS times, and prints the seconds of every timed solve on one line, space separated.

use std::hint::black_box;
use std::time::Instant;

use ddgame_engine::{solve, SolveOptions};
use ddgame_game::problem::ProblemFile;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [file, horizon, reps] = args.as_slice() else {
        eprintln!("usage: engine_solve FILE HORIZON REPS");
        std::process::exit(2);
    };
    let horizon: usize = horizon.parse().expect("HORIZON: an integer");
    let reps: usize = reps.parse().expect("REPS: an integer");
    let game = ProblemFile::load(file.as_ref()).expect("a valid problem file");
    let opts = SolveOptions {
        horizon,
        ..Default::default()
    };
    for _ in 0..3 {
        black_box(solve(&game, &opts).expect("the solve succeeds"));
    }
    let times: Vec<String> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            black_box(solve(black_box(&game), &opts).expect("the solve succeeds"));
            format!("{:.9}", t.elapsed().as_secs_f64())
        })
        .collect();
    println!("{}", times.join(" "));
}
