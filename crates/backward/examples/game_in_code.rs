//! A game built in code, without any file: two players, their costs, offline data simulated from
//! a system the solver never sees, and the T-stage feedback Nash equilibrium from those data.
//!
//! The system is then used once more, as a check only: the known-dynamics equilibrium of the
//! same game (the oracle) must give the same first move and the same costs (Theorem 1).
//!
//! Run with `cargo run --release -p ddgame-backward --example game_in_code`.

use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_game::{
    uniform_inputs, Game, InitialWindow, Objective, Player, Reference, System, Trajectory,
};
use ddgame_hankel::{predictors_for_horizon, RankOptions, RankReport};
use ddgame_oracle::{finite_horizon, Dynamics};
use faer::{mat, Col, Mat};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // x_{t+1} = A x_t + B u_t, y_t = C x_t + D u_t: n = 2 states, one input per player, p = 1.
    let system = System {
        a: mat![[0.7, 0.3], [-0.2, 0.9]],
        b: mat![[1.0, 0.0], [0.5, 1.0]],
        c: mat![[1.0, -0.5]],
        d: mat![[0.1, 0.0]],
        x1: None,
    };
    let (n, m) = (system.n(), system.m());

    // Player 1 wants y near +1, player 2 near −0.5; each pays for its own input and a little
    // for the other's.
    let players = vec![
        Player {
            name: "north".into(),
            inputs: 1,
            q: mat![[1.0]],
            r: vec![mat![[0.4]], mat![[0.05]]],
            discount: 0.95,
            reference: Reference::Constant(Col::from_fn(1, |_| 1.0)),
            objective: Objective::Minimize,
        },
        Player {
            name: "south".into(),
            inputs: 1,
            q: mat![[2.0]],
            r: vec![mat![[-0.05]], mat![[0.8]]],
            discount: 0.9,
            reference: Reference::Constant(Col::from_fn(1, |_| -0.5)),
            objective: Objective::Minimize,
        },
    ];

    // Offline data: 300 samples of uniformly random inputs from x = 0.
    let u = uniform_inputs(7, 300, m, 1.0);
    let (y, _) = system.simulate(Col::zeros(n).as_ref(), u.as_ref());

    // The initial window: T_ini = 2 steps from some state; x_1 is where it leaves the system.
    let t_ini = 2;
    let u_ini = Mat::from_fn(t_ini, m, |k, j| [[0.3, -0.2], [0.1, 0.4]][k][j]);
    let x_start = Col::from_fn(n, |k| [1.0, -1.0][k]);
    let (y_ini, x1) = system.simulate(x_start.as_ref(), u_ini.as_ref());

    // Game::new validates everything a problem file would be checked for.
    let game = Game::new(
        t_ini,
        players,
        vec![Trajectory::new(u, y)],
        InitialWindow { u: u_ini, y: y_ini },
        None, // the solver does not need the system
    )?;

    let opts = RankOptions::default();
    let report = RankReport::analyze(&game.data, game.t_ini, &opts)?;
    println!(
        "data: order n = {}, lag = {}, t_limit = {}",
        report.order, report.lag, report.t_limit
    );
    assert_eq!((report.order, report.lag), (n, 2));

    let horizon = 15;
    let (pred, _) = predictors_for_horizon(&game.data, game.t_ini, horizon, &opts)?;
    let z0 = game.initial.stacked();
    let check = pred.check_initial(z0.as_ref(), 1e-8);
    assert!(check.consistent, "residual {}", check.residual);

    let dims = Dims {
        inputs: vec![1, 1],
        outputs: game.p(),
        t_ini,
        t_max: horizon,
    };
    let mut solver = Solver::new(dims, SolverSettings::default());
    let info = solver.solve(&pred, game.costs(), horizon)?;
    let eq = solver.equilibrium(z0.as_ref());
    let u1 = eq.action(1, z0.as_ref());
    println!(
        "T = {horizon}: max κ₁(H̃_t) = {:.2e}; first move u_1 = [{:.6}, {:.6}]",
        info.max_condition, u1[0], u1[1]
    );
    for (pl, j) in game.players.iter().zip(&eq.cost) {
        println!("  {:<6} J* = {j:.6}", pl.name);
    }

    // The check: the same game with the dynamics known.
    let known = finite_horizon(
        Dynamics::from(&system),
        game.costs(),
        horizon,
        Some(x1.as_ref()),
        1e12,
    )?;
    let k1 = &known.stages[0];
    let known_u1: Vec<f64> = (0..m)
        .map(|r| k1.l[r] + (0..n).map(|c| k1.k[r][c] * x1[c]).sum::<f64>())
        .collect();
    let known_cost = known.cost.expect("x1 given");
    let mut worst: f64 = 0.0;
    for r in 0..m {
        worst = worst.max((u1[r] - known_u1[r]).abs() / known_u1[r].abs().max(1.0));
    }
    for (a, b) in eq.cost.iter().zip(&known_cost) {
        worst = worst.max((a - b).abs() / b.abs().max(1.0));
    }
    println!("known dynamics: largest relative difference in u_1 and J: {worst:.1e}");
    assert!(
        worst < 1e-8,
        "data-driven and known equilibria differ by {worst:e}"
    );
    Ok(())
}
