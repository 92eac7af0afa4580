//! The README's embedding example as a whole program: the paper's problem file read, the
//! predictors of its data built, and the 50-stage feedback Nash equilibrium solved on buffers
//! sized once from the game.
//!
//! Run from anywhere in the workspace with
//! `cargo run --release -p ddgame-backward --example paper_equilibrium`.

use std::path::Path;

use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_game::problem::ProblemFile;
use ddgame_hankel::{predictors_for_horizon, RankOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The file's path from this crate, so the example runs whatever the working folder.
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json");
    let game = ProblemFile::load(&file)?;
    let horizon = 50;
    let (pred, _) =
        predictors_for_horizon(&game.data, game.t_ini, horizon, &RankOptions::default())?;
    let mut solver = Solver::new(Dims::for_game(&game, horizon), SolverSettings::default());
    solver.solve(&pred, game.costs(), horizon)?; // allocates nothing
    let k1 = solver.k(1); // K^*_1 of the 50-stage game: u_1 = K^*_1 col(u_ini, y_ini) + L^*_1
    println!("K*_1 ({} × {}):", k1.nrows(), k1.ncols());
    for i in 0..k1.nrows() {
        let row: Vec<String> = (0..k1.ncols())
            .map(|j| format!("{:9.5}", k1[(i, j)]))
            .collect();
        println!("  [{}]", row.join(", "));
    }
    Ok(())
}
