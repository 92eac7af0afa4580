//! Writes the library-typed seeds of the `bincode_results` target (`report.bin`,
//! `rank-report.bin`, `equilibrium.bin`, `sweep-library.bin`) from the paper's problem. Run from
//! this folder after a result type changes: `cargo run --release --example bincode_seeds`.

use std::path::Path;

use ddgame_cli::output::to_bincode;
use ddgame_engine::{report, DataOptions, ReportOptions};
use ddgame_game::problem::ProblemFile;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("seeds/bincode_results");
    let game = ProblemFile::load(&root.join("../testdata/paper/problem.json")).expect("the paper");
    let write = |name: &str, bytes: Vec<u8>| std::fs::write(dir.join(name), bytes).expect(name);

    let opts = ReportOptions {
        t_max: 3,
        ..Default::default()
    };
    let (doc, rank) = report(&game, &opts, None).expect("the report");
    write("report.bin", to_bincode("report", &doc).unwrap());
    // The library types carry no result kind of `show`: the target decodes them from the payload.
    write("rank-report.bin", to_bincode("rank", &rank).unwrap());

    let prep = DataOptions::default()
        .prepare(&game, 2, "T = 2")
        .expect("predictors");
    let dims = ddgame_backward::Dims::for_game(&game, 2);
    let mut solver = ddgame_backward::Solver::new(dims, Default::default());
    solver
        .solve(&prep.estimate.predictors, game.costs(), 2)
        .expect("T = 2");
    let eq = solver.equilibrium(prep.z0.as_ref());
    write("equilibrium.bin", to_bincode("equilibrium", &eq).unwrap());

    let sweep_opts = ddgame_horizon::SweepOptions {
        steps: 20,
        ..ddgame_horizon::SweepOptions::new(2)
    };
    let sweep = ddgame_horizon::sweep(
        &prep.estimate.predictors,
        game.costs(),
        prep.z0.as_ref(),
        &sweep_opts,
        None,
    )
    .expect("T ≤ 2");
    write(
        "sweep-library.bin",
        to_bincode("sweep-library", &sweep).unwrap(),
    );
}
