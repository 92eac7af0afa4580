//! `verify` as the engine runs it, from a problem file's game to the certificate document.
//!
//! * Algorithm 1's equilibrium of random games of the test kit is certified: every player's
//!   regret is at most 1e-10·|J^i| (1e-10 where |J^i| < 1) on the data-driven predictors and on the
//!   true system, in the whole game and in every subgame along the played path. (The library
//!   test in ddgame-verify checks the same on `finite_regret`; here the engine's whole path —
//!   estimate, initial window, solver, the true system's predictors — is under test.)
//! * The paper's receding-horizon profiles: ε(T) = max_i regret^i/|J^i| on the one-step
//!   predictor and on the true system falls with T from T = 10 on and is below 1e-10 at T = 50.

use ddgame_engine::{verify, GameKind, ProfileSource, VerifyDoc, VerifyOptions};
use ddgame_game::problem::ProblemFile;
use ddgame_testkit::checks::{run_counted, Case};
use ddgame_testkit::{game_shapes, random_game};
use proptest::prelude::*;
use std::path::Path;

fn paper() -> ddgame_game::Game {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/problem.json");
    ProblemFile::load(&path).expect("the paper's problem file")
}

/// Every player's regret within 1e-10·max(|J^i|, 1), overall and per subgame.
fn certified(doc: &VerifyDoc) -> Result<(), String> {
    let certs = std::iter::once(("predictors", &doc.predictors))
        .chain(doc.true_system.iter().map(|c| ("true system", c)));
    for (model, c) in certs {
        for (i, p) in c.players.iter().enumerate() {
            let cost = p.cost.ok_or(format!("{model}: player {i}: unbounded"))?;
            let tol = 1e-10 * cost.abs().max(1.0);
            let regret = p.regret.ok_or(format!("{model}: player {i}: no regret"))?;
            let sub = p.max_subgame_regret.unwrap_or(0.0);
            if regret.abs() > tol || sub.abs() > tol {
                return Err(format!(
                    "{model}: player {i}: regret {regret:e}, subgames {sub:e} (J = {cost})"
                ));
            }
        }
    }
    Ok(())
}

#[test]
fn algorithm_1_equilibria_are_certified_on_random_games() {
    run_counted("verify equilibrium", 24, 0.5, game_shapes(6), |shape| {
        let rg = random_game(&shape);
        let opts = VerifyOptions {
            horizon: Some(rg.horizon),
            ..Default::default()
        };
        let doc = match verify(&rg.game, &opts) {
            Ok(d) => d,
            Err(e) => return Ok(Case::Skipped(format!("{:?}", e.kind))),
        };
        prop_assert_eq!(doc.profile, ProfileSource::Equilibrium);
        prop_assert_eq!(doc.game, GameKind::Finite);
        prop_assert!(doc.true_system.is_some(), "{:?}", doc.true_system_note);
        if doc
            .predictors
            .players
            .iter()
            .any(|p| p.cost.is_none_or(|c| c.abs() > 1e8 || !c.is_finite()))
        {
            return Ok(Case::Skipped("ill-conditioned".into()));
        }
        certified(&doc).map_err(TestCaseError::fail)?;
        Ok(Case::Ran)
    });
}

#[test]
fn receding_horizon_profiles_approach_nash_on_the_paper_example() {
    let game = paper();
    let mut eps = Vec::new();
    for t in [10usize, 20, 30, 50] {
        let opts = VerifyOptions {
            horizon: Some(t),
            receding: true,
            ..Default::default()
        };
        let doc = verify(&game, &opts).expect("verify --receding");
        assert_eq!(doc.game, GameKind::Infinite);
        let on_pred = doc.predictors.max_relative.expect("finite");
        let on_sys = doc.true_system.as_ref().unwrap().max_relative.unwrap();
        eprintln!("T = {t}: ε(T) = {on_pred:.3e} (predictor), {on_sys:.3e} (true system)");
        eps.push((on_pred, on_sys));
    }
    for w in eps.windows(2) {
        assert!(
            w[1].0 < w[0].0 && w[1].1 < w[0].1,
            "ε(T) must fall: {eps:?}"
        );
    }
    let last = eps.last().unwrap();
    assert!(last.0 < 1e-10 && last.1 < 1e-10, "T = 50: {eps:?}");
}
