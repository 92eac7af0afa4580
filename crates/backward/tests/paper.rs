//! Algorithm 1 on the paper's Section 5 example against the printed table.

use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_hankel::{predictors_for_horizon, RankOptions};
use ddgame_testkit::{paper_game, PAPER_K, PAPER_L};

#[test]
fn stage_one_of_the_50_stage_game_matches_the_paper_table() {
    let game = paper_game(500, 1);
    let (pred, ol) =
        predictors_for_horizon(&game.data, game.t_ini, 50, &RankOptions::default()).unwrap();
    assert_eq!((ol.order, ol.lag), (3, 2));
    let dims = Dims {
        inputs: vec![1, 1],
        outputs: 2,
        t_ini: 2,
        t_max: 50,
    };
    let mut solver = Solver::new(dims, SolverSettings::default());
    solver.solve(&pred, game.costs(), 50).unwrap();
    let k1 = solver.k(1);
    let l1 = solver.l(1);
    eprintln!("K1 = {:?}\nL1 = {:?}", k1, l1);
    for i in 0..2 {
        for j in 0..8 {
            // Printed to three decimals: agree to half a unit of the last digit.
            assert!(
                (k1[(i, j)] - PAPER_K[i][j]).abs() <= 5e-4 + 1e-12,
                "K[{i}][{j}] = {} vs {}",
                k1[(i, j)],
                PAPER_K[i][j]
            );
        }
        assert!(
            (l1[i] - PAPER_L[i]).abs() <= 5e-4 + 1e-12,
            "L[{i}] = {} vs {}",
            l1[i],
            PAPER_L[i]
        );
    }
}
