//! Algorithm 2 on the paper's Section 5 example: Figures 1 and 2, and window = backward.

use ddgame_backward::SolverSettings;
use ddgame_hankel::{predictors_for_horizon, RankOptions};
use ddgame_horizon::{backward_gains, sweep, window_gains, Method, SweepOptions};
use ddgame_oracle::{infinite_horizon, Dynamics, InfiniteOptions};
use ddgame_testkit::{paper_game, PAPER_K, PAPER_L};

#[test]
fn window_recursion_equals_backward_sweep_on_the_paper_data() {
    let game = paper_game(500, 1);
    let t_max = 164;
    let (pred, _) =
        predictors_for_horizon(&game.data, game.t_ini, t_max, &RankOptions::default()).unwrap();
    let w = window_gains(&pred, game.costs(), t_max, 1e12).unwrap();
    let b = backward_gains(&pred, game.costs(), t_max, SolverSettings::default(), None).unwrap();
    let mut worst: f64 = 0.0;
    for t in 0..t_max {
        let dk = (w.k(t + 1) - b.k(t + 1)).norm_max();
        let dl = (w.l(t + 1) - b.l(t + 1)).norm_max();
        worst = worst.max(dk).max(dl);
        assert!(
            dk <= 1e-9 && dl <= 1e-9,
            "T = {}: |ΔK| = {dk:.3e}, |ΔL| = {dl:.3e}",
            t + 1
        );
    }
    eprintln!("largest window/backward difference over T = 1..{t_max}: {worst:.3e}");
}

#[test]
fn sweep_reproduces_figures_1_and_2() {
    let game = paper_game(500, 1);
    let (pred, _) =
        predictors_for_horizon(&game.data, game.t_ini, 50, &RankOptions::default()).unwrap();
    let z0 = game.initial.stacked();
    let s = sweep(
        &pred,
        game.costs(),
        z0.as_ref(),
        &SweepOptions::new(50),
        None,
    )
    .unwrap();
    // Figure 1: K_1(T), L_1(T) settle on the printed K*, L*.
    let last = &s.horizons[49];
    for i in 0..2 {
        for (j, printed) in PAPER_K[i].iter().enumerate() {
            // Printed to three decimals: agree to half a unit of the last digit.
            assert!(
                (last.k1[i][j] - printed).abs() <= 5e-4 + 1e-12,
                "K[{i}][{j}]"
            );
        }
        assert!((last.l1[i] - PAPER_L[i]).abs() <= 5e-4 + 1e-12);
    }
    let t_star = s.selected_horizon.expect("converges");
    eprintln!("selected horizon {t_star}: {}", s.message);
    assert!(t_star <= 30, "the paper sees convergence around T = 20");
    // T = 1 diverges; the converged horizons do not.
    assert!(
        s.horizons[0].divergent,
        "T = 1: spectral radius {}",
        s.horizons[0].spectral_radius
    );
    assert!(!last.divergent);
    // Figure 2: J̃^i(T) approaches J^i(x1) of the infinite-horizon known game.
    let sys = game.system.as_ref().unwrap();
    let known = infinite_horizon(
        Dynamics::from(sys),
        game.costs(),
        sys.x1.as_ref().map(|x| x.as_ref()),
        InfiniteOptions::default(),
    )
    .unwrap();
    let known: Vec<f64> = known
        .cost
        .unwrap()
        .into_iter()
        .map(|c| c.expect("bounded"))
        .collect();
    for (i, &known_i) in known.iter().enumerate() {
        let j = last.closed_loop_cost[i].unwrap();
        eprintln!("player {}: J̃(50) = {j:.6}, J(x1) = {:.6}", i + 1, known_i);
        // K_1(50) is within ~1e-6 of its limit; the cost gap shrinks with it (Theorem 4).
        assert!(
            (j - known_i).abs() <= 1e-4 * known_i.abs().max(1.0),
            "player {}: {j} vs {}",
            i + 1,
            known_i
        );
        let j20 = s.horizons[19].closed_loop_cost[i].unwrap();
        assert!(
            (j20 - known_i).abs() <= 0.02 * known_i.abs().max(1.0),
            "T = 20 is already close: {j20} vs {}",
            known_i
        );
    }
    // The backward method gives the same sweep.
    let sb = sweep(
        &pred,
        game.costs(),
        z0.as_ref(),
        &SweepOptions {
            method: Method::Backward,
            ..SweepOptions::new(50)
        },
        None,
    )
    .unwrap();
    assert_eq!(sb.selected_horizon, s.selected_horizon);
}
