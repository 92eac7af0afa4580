//! The receding-horizon strategy of Theorem 4 as a controller inside your own simulation loop:
//! each step, ask it for the players' inputs, apply them to the plant, and feed back what the
//! plant measured.
//!
//! The plant here is the paper's true system (the problem file's `system`, which the strategy
//! never sees); player 1 looks 10 steps ahead, player 2 looks 25. The cost each player pays on
//! the plant must equal the one `ddgame_horizon::play` predicts from the data alone, since the
//! data-driven one-step predictor is exact for noise-free data.
//!
//! Run with `cargo run --release -p ddgame-horizon --example receding_horizon_loop`.

use std::path::Path;

use ddgame_game::problem::ProblemFile;
use ddgame_hankel::{predictors_for_horizon, RankOptions};
use ddgame_horizon::{play, RecedingHorizon};
use faer::Col;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json");
    let game = ProblemFile::load(&file)?;
    let horizons = [10, 25];
    let steps = 300;

    let (pred, _) = predictors_for_horizon(
        &game.data,
        game.t_ini,
        *horizons.iter().max().unwrap(),
        &RankOptions::default(),
    )?;
    let z0 = game.initial.stacked();
    let mut controller = RecedingHorizon::new(&pred, game.costs(), &horizons, z0.as_ref())?;

    // The user's plant and loop.
    let plant = game
        .system
        .as_ref()
        .expect("the file gives the true system");
    let mut x: Col<f64> = plant.x1.clone().expect("and x1");
    let mut cost = vec![0.0; game.n_players()];
    let mut weight = vec![1.0; game.n_players()];
    let offsets = game.input_offsets();
    for k in 0..steps {
        let u = controller.action();
        let y = &plant.c * &x + &plant.d * &u;
        x = &plant.a * &x + &plant.b * &u;
        controller.observe(u.as_ref(), y.as_ref());

        // J̃^i = ½ Σ_k δ_i^{k−1} [(y_k − l^i)ᵀ Q^i (y_k − l^i) + Σ_j (u^j_k)ᵀ R^{ij} u^j_k].
        for (i, pl) in game.players.iter().enumerate() {
            let e = &y - pl.reference.constant().expect("constant reference");
            let mut stage: f64 = e.transpose() * &pl.q * &e;
            for (j, rij) in pl.r.iter().enumerate() {
                let uj = u.get(offsets[j]..offsets[j] + rij.nrows());
                stage += uj.transpose() * rij * uj;
            }
            cost[i] += 0.5 * weight[i] * stage;
            weight[i] *= pl.discount;
        }
        if k % 100 == 0 || k + 1 == steps {
            println!(
                "step {:3}: u = [{:8.4}, {:8.4}]  y = [{:8.4}, {:8.4}]",
                k + 1,
                u[0],
                u[1],
                y[0],
                y[1]
            );
        }
    }

    // The same play on the data-driven predictor alone.
    let predicted = play(&pred, game.costs(), z0.as_ref(), &horizons, steps, 1e12)?;
    println!(
        "closed loop: spectral radius {:.4} ({})",
        predicted.spectral_radius,
        if predicted.divergent {
            "divergent"
        } else {
            "stable"
        }
    );
    assert!(!predicted.divergent);
    let mut worst: f64 = 0.0;
    for (i, pl) in game.players.iter().enumerate() {
        let on_data = predicted.closed_loop_cost[i].expect("finite cost");
        println!(
            "  {:<9} T_i = {:2}: cost on the plant {:.6}, predicted from data {:.6}",
            pl.name, horizons[i], cost[i], on_data
        );
        worst = worst.max((cost[i] - on_data).abs() / on_data.abs().max(1.0));
    }
    assert!(worst < 1e-8, "plant and predictor disagree by {worst:e}");
    Ok(())
}
