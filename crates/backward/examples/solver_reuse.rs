//! One `Solver` for many games: the same sizes (players, inputs, outputs, T_ini, T_max) with
//! different costs and references, one set of predictors from one data set, and no buffer
//! reallocated between games.
//!
//! Each game is checked against the known-dynamics equilibrium (Theorem 1): same costs.
//!
//! Run with `cargo run --release -p ddgame-backward --example solver_reuse`.

use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_game::{uniform_inputs, Costs, Objective, Player, Reference, System, Trajectory};
use ddgame_hankel::{predictors_for_horizon, RankOptions};
use ddgame_oracle::{finite_horizon, Dynamics};
use faer::{mat, Col, Mat};

/// The two players of game number `g`: weights and references vary from game to game.
fn players(g: usize) -> Vec<Player> {
    let s = g as f64;
    let w = 1.0 + 0.25 * (s * 0.7).sin();
    vec![
        Player {
            name: "player 1".into(),
            inputs: 1,
            q: mat![[2.0 * w, 0.2], [0.2, 2.0]],
            r: vec![mat![[0.5 + 0.05 * s]], mat![[-0.1]]],
            discount: 0.8,
            reference: Reference::Constant(Col::from_fn(2, |k| [-1.0, 0.3][k] * w)),
            objective: Objective::Minimize,
        },
        Player {
            name: "player 2".into(),
            inputs: 1,
            q: mat![[3.0, 0.5], [0.5, 3.0 / w]],
            r: vec![mat![[-0.3]], mat![[1.0]]],
            discount: 0.9 + 0.005 * s,
            // Every third game follows a reference that changes with the stage.
            reference: if g % 3 == 2 {
                Reference::PerStage(Mat::from_fn(2, 20, |k, t| {
                    [0.4, -0.3][k] + 0.1 * (t as f64 * 0.5).cos()
                }))
            } else {
                Reference::Constant(Col::from_fn(2, |k| [0.4, -0.3][k] + 0.1 * s))
            },
            objective: Objective::Minimize,
        },
    ]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The paper's system (Section 5); only its data reach the solver.
    let system = System {
        a: mat![[0.9, 0.2, -0.6], [-0.4, 0.8, 0.2], [0.5, 0.3, 0.1]],
        b: mat![[1.0, -0.3], [-2.0, 0.5], [-0.3, 0.3]],
        c: mat![[-1.0, 0.3, -0.2], [-0.1, 0.5, 1.0]],
        d: mat![[0.1, 0.5], [-0.4, 1.0]],
        x1: None,
    };
    let (n, m) = (system.n(), system.m());
    let u = uniform_inputs(1, 500, m, 5.0);
    let (y, _) = system.simulate(Col::zeros(n).as_ref(), u.as_ref());
    let data = vec![Trajectory::new(u, y)];

    let (t_ini, horizon) = (2, 20);
    let u_ini = Mat::from_fn(t_ini, m, |k, j| [[-0.640, -4.741], [0.497, -0.647]][k][j]);
    let (y_ini, x1) = system.simulate(Col::from_fn(n, |_| -1.0).as_ref(), u_ini.as_ref());
    let z0 = ddgame_game::InitialWindow { u: u_ini, y: y_ini }.stacked();

    // The data layer once, for every game.
    let (pred, _) = predictors_for_horizon(&data, t_ini, horizon, &RankOptions::default())?;
    // The solver once: every buffer is allocated here.
    let dims = Dims {
        inputs: vec![1, 1],
        outputs: 2,
        t_ini,
        t_max: horizon,
    };
    let mut solver = Solver::new(dims, SolverSettings::default());

    let games = 12;
    let mut first_buffer = None;
    let mut worst: f64 = 0.0;
    for g in 0..games {
        let players = players(g);
        let costs = Costs { players: &players };
        // Horizons vary too, up to the T_max the solver was built for.
        let t = horizon - g % 4;
        solver.solve(&pred, costs, t)?;
        // The gains live in the same buffers game after game.
        let buffer = solver.k(1).as_ptr();
        assert_eq!(*first_buffer.get_or_insert(buffer), buffer, "K_1 moved");
        let cost: Vec<f64> = (0..2).map(|i| solver.cost(i, z0.as_ref())).collect();

        let known = finite_horizon(Dynamics::from(&system), costs, t, Some(x1.as_ref()), 1e12)?;
        let known = known.cost.expect("x1 given");
        let diff = cost
            .iter()
            .zip(&known)
            .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
            .fold(0.0, f64::max);
        worst = worst.max(diff);
        println!(
            "game {g:2}: T = {t}, J* = [{:9.5}, {:9.5}], known game [{:9.5}, {:9.5}]",
            cost[0], cost[1], known[0], known[1]
        );
    }
    println!("{games} games on one solver; largest relative cost difference {worst:.1e}");
    assert!(
        worst < 1e-6,
        "data-driven and known costs differ by {worst:e}"
    );
    Ok(())
}
