//! Peer tests: published equilibria of two-player LQ games, solved through the problem files
//! of `testdata/peers/` (written by `testdata/peers/generate.py`, whose docstring gives the
//! mapping to nnash's conventions: nnash plays u_i = −F_i x and sums its loss without ½, so
//! ddgame's K is −F, its weights are twice nnash's, and β is δ).
//!
//! * The duopoly of QuantEcon's lecture "Markov Perfect Equilibrium" (a0 = 10, a1 = 2,
//!   β = 0.96, γ = 12; C = I, D = 0, the constant kept as the state x_1 = 1, Q indefinite, both
//!   firms maximizing profit). The lecture prints F1 = [−0.66846615, 0.29512482, 0.07584666] and
//!   F2 with q1, q2 swapped (8 digits); F below is nnash's iteration run to convergence in
//!   double precision (it agrees with the printed digits to 1.7e-8), and PAYOFF each firm's exact
//!   discounted profit of playing it from x1 = (1, 1, 1.5) (the Stein equation of the closed loop,
//!   solved directly). `known --infinite` and the data-driven receding-horizon gains at T = 100
//!   (`sweep`, on the one-step predictor: the window gain [−F B, −F] on (u_{t−1}, y_{t−1})) equal
//!   them to 1e-10; the costs (known, closed-loop on the predictor, on the true system) equal the
//!   exact profit to 1e-9 relative.
//! * The Judd (1990) inventory game of QuantEcon's test suite (test_lqnash.py, test_nnash, the
//!   MATLAB reference f1_ml, f2_ml given to 15 decimals): β = 1 and the constant kept as a state,
//!   a cross term between the firms' inputs and between state and input (as outputs
//!   y = (x, u_1, u_2), D ≠ 0). `known --infinite` returns the reference gains to 1e-10 (measured
//!   1.2e-11, the iteration's default tolerance) and flags both firms' costs unbounded.

use ddgame_engine::{known, sweep, KnownDoc, KnownOptions, SweepOptions};
use ddgame_game::problem::ProblemFile;
use ddgame_game::Game;
use std::path::Path;

fn peer(name: &str) -> Game {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../testdata/peers")
        .join(name);
    ProblemFile::load(&path).expect("a peer problem file")
}

fn infinite(game: &Game) -> ddgame_oracle::KnownInfinite {
    let opts = KnownOptions {
        infinite: true,
        ..Default::default()
    };
    match known(game, &opts).expect("known --infinite") {
        KnownDoc::Infinite(r) => r,
        KnownDoc::Finite(_) => unreachable!("asked for the infinite game"),
    }
}

fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// nnash's F of the duopoly, to convergence (the lecture prints its first 8 digits).
const DUOPOLY_F: [[f64; 3]; 2] = [
    [-0.6684661332906039, 0.2951248179679077, 0.07584666286255873],
    [-0.6684661332906039, 0.07584666286255874, 0.2951248179679078],
];
/// The lecture's printed F1 and F2.
const DUOPOLY_PRINTED: [[f64; 3]; 2] = [
    [-0.66846615, 0.29512482, 0.07584666],
    [-0.66846615, 0.07584666, 0.29512482],
];
/// Each firm's exact discounted profit of playing F from x1 = (1, 1, 1.5).
const DUOPOLY_PAYOFF: [f64; 2] = [124.73542181604122, 133.41648261735406];

fn minus(f: &[[f64; 3]]) -> Vec<Vec<f64>> {
    f.iter().map(|r| r.iter().map(|x| -x).collect()).collect()
}

#[test]
fn the_duopoly_of_the_markov_perfect_equilibrium_lecture() {
    let game = peer("duopoly.json");
    let want = minus(&DUOPOLY_F);
    assert!(max_diff(&want, &minus(&DUOPOLY_PRINTED)) < 2e-8);
    let r = infinite(&game);
    let dk = max_diff(&r.k, &want);
    let dl = r.l.iter().map(|x| x.abs()).fold(0.0, f64::max);
    eprintln!("duopoly, known --infinite: |K − (−F)| = {dk:.2e}, |L| = {dl:.2e}");
    assert!(dk <= 1e-10 && dl <= 1e-10, "K {:?}, L {:?}", r.k, r.l);
    assert_eq!(r.unbounded, vec![false, false]);
    let cost = r.cost.expect("x1 given");
    for i in 0..2 {
        let c = cost[i].expect("bounded");
        let rel = (c - DUOPOLY_PAYOFF[i]).abs() / DUOPOLY_PAYOFF[i];
        eprintln!(
            "duopoly, known --infinite: firm {} payoff {c} ({rel:.2e} off)",
            i + 1
        );
        assert!(rel <= 1e-9, "firm {}: {c} vs {}", i + 1, DUOPOLY_PAYOFF[i]);
    }

    // Data-driven: the receding-horizon gains at T = 100 on the window (u_{t−1}, y_{t−1}).
    let t = 100;
    let doc = sweep(
        &game,
        &SweepOptions {
            t_max: t,
            ..Default::default()
        },
        None,
    )
    .expect("sweep");
    let h = &doc.horizons[t - 1];
    // u_t = −F x_t = −F (y_{t−1} + B u_{t−1}), B = [0 0; 1 0; 0 1]: the u_{t−1} columns are −F B.
    let window: Vec<Vec<f64>> = want
        .iter()
        .map(|k| vec![k[1], k[2], k[0], k[1], k[2]])
        .collect();
    let dk = max_diff(&h.k1, &window);
    let dl = h.l1.iter().map(|x| x.abs()).fold(0.0, f64::max);
    eprintln!("duopoly, sweep T = {t}: |K_1(T) − [−FB, −F]| = {dk:.2e}, |L_1(T)| = {dl:.2e}");
    assert!(dk <= 1e-10 && dl <= 1e-10, "K_1 {:?}, L_1 {:?}", h.k1, h.l1);
    let on_system = &doc.true_system.as_ref().expect("system with x1").horizons[t - 1];
    for (i, want) in DUOPOLY_PAYOFF.into_iter().enumerate() {
        for (what, c) in [
            ("closed loop on the predictor", h.closed_loop_cost[i]),
            ("on the true system", on_system.cost[i]),
        ] {
            let c = c.expect("bounded");
            let rel = (c - want).abs() / want;
            eprintln!(
                "duopoly, sweep T = {t}, {what}: firm {} {c} ({rel:.2e} off)",
                i + 1
            );
            assert!(rel <= 1e-9, "firm {} {what}: {c}", i + 1);
        }
    }
}

/// judd.m's (MATLAB) F1 and F2, from QuantEcon's test_lqnash.py, every digit as printed there.
#[allow(clippy::excessive_precision)]
const JUDD_F: [[f64; 3]; 4] = [
    [0.243666582208565, 0.027236062661951, -6.827882928738190],
    [0.392370733875639, 0.139696450885998, -37.734107291009138],
    [0.027236062661951, 0.243666582208565, -6.827882928738186],
    [0.139696450885998, 0.392370733875639, -37.734107291009131],
];

#[test]
fn the_judd_inventory_game_of_quantecons_tests() {
    let game = peer("judd.json");
    let r = infinite(&game);
    let want = minus(&JUDD_F);
    let dk = max_diff(&r.k, &want);
    let rel =
        r.k.iter()
            .flatten()
            .zip(want.iter().flatten())
            .map(|(x, y)| (x - y).abs() / y.abs())
            .fold(0.0, f64::max);
    eprintln!("judd, known --infinite: |K − (−F_ml)| = {dk:.2e} (relative {rel:.2e})");
    // Measured: 1.2e-11 (1.7e-12 relative) at the default --tol 1e-12 of the iteration.
    assert!(dk <= 1e-10, "K {:?}", r.k);
    assert!(r.l.iter().all(|x| x.abs() <= 1e-10), "L {:?}", r.l);
    assert_eq!(r.unbounded, vec![true, true]);
    assert_eq!(r.cost, Some(vec![None, None]));
}
