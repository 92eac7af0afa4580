//! The games people bring: a maximizer is the minimizer of the negated payoff, and an
//! indefinite Q^i is solved whenever each player's own stage problem is convex.
//!
//! * The paper's game with player 1 written as a maximizer of −J¹ (weights negated,
//!   `"objective": "maximize"`) has bit-identical gains in `solve`, `known` and `sweep`, and
//!   player 1's values come back negated (its payoff), exactly.
//! * With an indefinite Q² (eigenvalues 6.5 and −0.5) the game is still convex in each
//!   player's own input; `solve` answers, and the certificate of `ddgame-verify` finds every
//!   player's regret below 1e-10·(1 + |J|) — the equilibrium is one.

use ddgame_engine::{known, solve, sweep, KnownDoc, KnownOptions, SolveOptions, SweepOptions};
use ddgame_game::problem::{ProblemFile, ReferenceSpec};
use ddgame_game::Game;
use ddgame_hankel::{predictors_for_horizon, RankOptions};
use ddgame_verify::{finite_regret, StageStrategy};
use std::path::Path;

fn paper_file() -> ProblemFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json");
    ProblemFile::read(&path).expect("the paper's problem file")
}

fn game(file: ProblemFile) -> Game {
    file.into_game(Path::new(".")).expect("a valid game")
}

fn negate(rows: &mut [Vec<f64>]) {
    rows.iter_mut().flatten().for_each(|x| *x = -*x);
}

#[test]
fn a_maximizer_of_the_negated_cost_plays_the_same_game() {
    let plain = game(paper_file());
    let mut file = paper_file();
    let p1 = &mut file.players[0];
    negate(&mut p1.q);
    p1.r.iter_mut().for_each(|r| negate(r));
    p1.objective = Some(ddgame_game::Objective::Maximize);
    assert!(matches!(p1.reference, ReferenceSpec::Constant(_)));
    let flipped = game(file);

    let opts = SolveOptions {
        horizon: 20,
        ..Default::default()
    };
    let (a, b) = (
        solve(&plain, &opts).unwrap(),
        solve(&flipped, &opts).unwrap(),
    );
    assert_eq!(
        a.stages, b.stages,
        "the gains do not depend on how the cost is written"
    );
    assert_eq!(b.cost[0], -a.cost[0], "a maximizer's value is its payoff");
    assert_eq!(b.cost[1], a.cost[1]);

    let kopts = KnownOptions {
        infinite: true,
        ..Default::default()
    };
    let (KnownDoc::Infinite(a), KnownDoc::Infinite(b)) = (
        known(&plain, &kopts).unwrap(),
        known(&flipped, &kopts).unwrap(),
    ) else {
        panic!("infinite-horizon documents");
    };
    assert_eq!((&a.k, &a.l), (&b.k, &b.l));
    let (ca, cb) = (a.cost.unwrap(), b.cost.unwrap());
    assert_eq!(cb[0], ca[0].map(|v| -v));

    let sopts = SweepOptions {
        t_max: 10,
        ..Default::default()
    };
    let (a, b) = (
        sweep(&plain, &sopts, None).unwrap(),
        sweep(&flipped, &sopts, None).unwrap(),
    );
    for (ha, hb) in a.horizons.iter().zip(&b.horizons) {
        assert_eq!((&ha.k1, &ha.l1), (&hb.k1, &hb.l1));
        assert_eq!(hb.closed_loop_cost[0], ha.closed_loop_cost[0].map(|v| -v));
    }
}

#[test]
fn an_indefinite_state_cost_is_solved_and_certified() {
    let mut file = paper_file();
    file.players[1].q = vec![vec![3.0, 3.5], vec![3.5, 3.0]];
    let g = game(file);
    let horizon = 30;
    let doc = solve(
        &g,
        &SolveOptions {
            horizon,
            ..Default::default()
        },
    )
    .expect("convex in each player's own input");
    let (pred, _) =
        predictors_for_horizon(&g.data, g.t_ini, horizon, &RankOptions::default()).unwrap();
    let stages: Vec<StageStrategy> = doc
        .stages
        .iter()
        .map(|s| StageStrategy::from_rows(&s.k, &s.l).unwrap())
        .collect();
    let cert = finite_regret(&pred, g.costs(), &stages, g.initial.stacked().as_ref()).unwrap();
    for (i, r) in cert.players.iter().enumerate() {
        let j = doc.cost[i];
        let regret = r.regret.unwrap();
        assert!(
            regret.abs() <= 1e-10 * (1.0 + j.abs()),
            "player {i}: regret {regret:e}, J = {j}"
        );
    }
}
