//! `--bootstrap B`: the spread it reports covers the error against the exact record, the bias
//! flag tells a biased estimator from a consistent one, and exact or short records behave.

mod common;

use common::noisy_paper;
use ddgame_engine::{solve, BootstrapOptions, ErrorKind, SolveDoc, SolveOptions};
use ddgame_hankel::Estimator;

fn solve_with(game: &ddgame_game::Game, horizon: usize, b: usize, e: Estimator) -> SolveDoc {
    let mut opts = SolveOptions {
        horizon,
        bootstrap: BootstrapOptions {
            bootstrap: b,
            ..Default::default()
        },
        ..Default::default()
    };
    opts.data.estimator = e;
    solve(game, &opts).unwrap()
}

fn k1(doc: &SolveDoc) -> Vec<f64> {
    doc.stages[0].k.iter().flatten().copied().collect()
}

/// At 2000 samples and σ = 10⁻², the default estimator's K_1 is within 4 bootstrap standard
/// deviations of the exact record's in every entry and within 2 in most (a normal error would
/// be within 2 in 95 %; the block bootstrap of 22 segments measured 62–100 % over eight
/// records, the largest deviation 3.4 sd).
#[test]
fn the_spread_covers_the_error_against_the_exact_record() {
    let (noisy, exact) = (noisy_paper(2000, 1e-2, 1), noisy_paper(2000, 0.0, 1));
    let doc = solve_with(&noisy, 20, 60, Estimator::Auto);
    let truth = solve_with(&exact, 20, 0, Estimator::Auto);
    let b = doc.bootstrap.as_ref().expect("asked for");
    assert_eq!((b.replicates, b.answered), (60, 60), "{:?}", b.failures);
    let sd: Vec<f64> = b.k1_sd.iter().flatten().copied().collect();
    let z: Vec<f64> = k1(&doc)
        .iter()
        .zip(k1(&truth))
        .zip(&sd)
        .map(|((a, t), s)| {
            assert!(s.is_finite() && *s > 0.0);
            (a - t).abs() / s
        })
        .collect();
    let within2 = z.iter().filter(|&&v| v <= 2.0).count() as f64 / z.len() as f64;
    assert!(z.iter().all(|&v| v <= 4.0), "{z:?}");
    assert!(within2 >= 0.5, "{within2} of the entries within 2 sd");
    for (c, spread) in doc.cost.iter().zip(&b.cost) {
        let s = spread.as_ref().expect("finite costs");
        assert!(s.interval[0] <= *c + 4.0 * s.sd && *c - 4.0 * s.sd <= s.interval[1]);
        assert!(s.interval[0] < s.interval[1] && s.sd > 0.0);
    }
    let r = b
        .reference
        .as_ref()
        .expect("a noisy record is cross-checked");
    assert_eq!(r.estimator, Estimator::Iv);
    assert!(!r.biased, "{r:?}");
}

/// `cut` on heavy noise is biased (its gains sit far from the exact record's, measured 15 sd
/// of the paired difference from `ident` at 10⁴ samples, σ = 0.1): the reference check says so.
#[test]
fn a_biased_estimator_is_flagged() {
    let noisy = noisy_paper(4000, 0.1, 1);
    let doc = solve_with(&noisy, 10, 30, Estimator::Cut);
    let r = doc.bootstrap.unwrap().reference.unwrap();
    assert_eq!(r.estimator, Estimator::Ident);
    assert!(r.biased && r.disagreement > r.threshold, "{r:?}");
}

/// Exact data: every resample gives the same gains to rounding, and there is no second
/// estimator to consult.
#[test]
fn exact_records_have_no_spread() {
    let doc = solve_with(&noisy_paper(2000, 0.0, 1), 20, 10, Estimator::Auto);
    let b = doc.bootstrap.as_ref().unwrap();
    assert!(b.reference.is_none());
    let scale = k1(&doc).iter().fold(0.0f64, |s, x| s.max(x.abs()));
    assert!(b.k1_sd.iter().flatten().all(|&s| s <= 1e-9 * scale));
}

#[test]
fn counts_the_record_cannot_support_are_refused() {
    let game = noisy_paper(500, 1e-2, 1);
    for (b, horizon, needle) in [
        (1, 10, "--bootstrap 1: must be between 2 and 10000"),
        (10_001, 10, "--bootstrap 10001: must be between 2 and 10000"),
        (
            20,
            40,
            "--bootstrap: the record (500 samples in 1 trajectories) gives 2 segments",
        ),
    ] {
        let opts = SolveOptions {
            horizon,
            bootstrap: BootstrapOptions {
                bootstrap: b,
                ..Default::default()
            },
            ..Default::default()
        };
        let e = solve(&game, &opts).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Input);
        assert!(e.message.contains(needle), "{}", e.message);
    }
}
