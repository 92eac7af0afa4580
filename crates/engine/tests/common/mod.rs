//! Records for the engine's tests.

use std::path::Path;

use ddgame_engine::{simulate, SimulateOptions};
use ddgame_game::problem::ProblemFile;

/// The paper's system simulated as `simulate testdata/paper/system.json --lengths N --seed S
/// --range 5 --initial-state=-1,-1,-1 --keep-initial-inputs --output-noise σ` makes it: one
/// record of `samples` steps with measurement noise σ·RMS(clean outputs) on every output and on
/// the initial window's outputs (σ = 0: exact data).
pub fn noisy_paper(samples: usize, sigma: f64, seed: u64) -> ddgame_game::Game {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/system.json");
    let file = ProblemFile::read(&path).unwrap();
    let opts = SimulateOptions {
        lengths: vec![samples],
        seed,
        initial_state: Some(vec![-1.0, -1.0, -1.0]),
        keep_initial_inputs: true,
        output_noise: sigma,
        ..Default::default()
    };
    simulate(file, &opts)
        .unwrap()
        .into_game(Path::new("."))
        .unwrap()
}
