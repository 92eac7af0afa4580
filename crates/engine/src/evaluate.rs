//! The learned policies played on the true system, when the problem file carries it.
//!
//! J̃^i(T) of a sweep is played on the data-driven one-step predictor: under noise it can be far
//! from what the policy costs on the system that made the data, and its divergence flags are not
//! reliable. With `system` and `x1` known, each horizon's receding-horizon policy
//! u = K_1(T) z + L_1(T) is also played on the true system, from x_1 and the window the true
//! system gives there ([`ddgame_verify::consistent_window`]: the recorded inputs and noise-free
//! outputs), and certified there: each player's ε-Nash gap is what a full-information
//! deviation of that player saves while the others keep the learned policy
//! ([`ddgame_verify::infinite_regret`]).

use ddgame_game::{mat_from_rows, Game, System};
use ddgame_horizon::HorizonResult;
use ddgame_verify::{consistent_window, infinite_regret, window_on_system, Regret, VerifyError};
use faer::{Col, ColRef, Mat};
use serde::{Deserialize, Serialize};

use crate::options::own_optional_values;
use crate::Error;

/// The policies of a sweep on the true system.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrueSystemDoc {
    /// col(u_ini, y_ini) the play on the true system starts from (with x_1).
    pub window: Vec<f64>,
    /// One entry per horizon of the sweep.
    pub horizons: Vec<TrueHorizon>,
}

/// One horizon's policy on the true system.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrueHorizon {
    /// T.
    pub horizon: usize,
    /// Each player's infinite-horizon cost of everybody playing the policy (`null`: unbounded);
    /// a maximizer's is its payoff.
    pub cost: Vec<Option<f64>>,
    /// Each player's ε-Nash gap: what a best deviation saves (≥ 0 up to rounding).
    pub regret: Vec<Option<f64>>,
    /// regret / |cost|.
    pub relative_regret: Vec<Option<f64>>,
}

/// The policies of `horizons` on `game`'s true system, or `None` when the file gives no
/// system with x1, or the references vary (the infinite-horizon game needs constant ones).
pub fn true_system(
    game: &Game,
    horizons: &[HorizonResult],
) -> Result<Option<TrueSystemDoc>, Error> {
    let Some(sys) = &game.system else {
        return Ok(None);
    };
    let Some(x1) = &sys.x1 else {
        return Ok(None);
    };
    if game.costs().varying_reference().is_some() {
        return Ok(None);
    }
    let window = system_window(game, sys, x1.as_ref());
    let out = horizons
        .iter()
        .map(|h| {
            let k = mat_from_rows(&h.k1, window.nrows());
            let l = Col::from_fn(h.l1.len(), |i| h.l1[i]);
            let regrets = regret_on_system(game, sys, x1.as_ref(), &window, &k, &l)
                .map_err(|e| Error::numerical(format!("T = {}: {e}", h.horizon)))?;
            let mut cost: Vec<Option<f64>> = regrets.iter().map(|r| r.cost).collect();
            own_optional_values(game, &mut cost);
            Ok(TrueHorizon {
                horizon: h.horizon,
                cost,
                regret: regrets.iter().map(|r| r.regret).collect(),
                relative_regret: regrets.iter().map(|r| r.relative).collect(),
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(Some(TrueSystemDoc {
        window: window.iter().copied().collect(),
        horizons: out,
    }))
}

/// The window the true system gives at x1: the recorded inputs and their noise-free outputs.
pub(crate) fn system_window(game: &Game, sys: &System, x1: ColRef<'_, f64>) -> Col<f64> {
    consistent_window(
        sys,
        game.t_ini,
        x1,
        game.initial.u.as_ref(),
        game.initial.y.as_ref(),
    )
}

/// Each player's infinite-horizon regret of the window policy u = K z + L played on the true
/// system from x1 and `window` (minimization convention).
pub(crate) fn regret_on_system(
    game: &Game,
    sys: &System,
    x1: ColRef<'_, f64>,
    window: &Col<f64>,
    k: &Mat<f64>,
    l: &Col<f64>,
) -> Result<Vec<Regret>, VerifyError> {
    let joint = window_on_system(sys, game.t_ini, None);
    let xi1 = joint.start(x1, window.as_ref());
    infinite_regret(
        joint.dynamics(),
        game.costs(),
        joint.lift(k.as_ref()).as_ref(),
        l.as_ref(),
        xi1.as_ref(),
    )
}
