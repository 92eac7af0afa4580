//! `known`: the known-dynamics equilibrium from the game's system (the oracle).

use ddgame_game::Game;
use ddgame_oracle::{
    finite_horizon, infinite_horizon, Dynamics, InfiniteOptions, KnownFinite, KnownInfinite,
};
use serde::{Deserialize, Serialize};

use crate::options::{own_optional_values, own_values, positive};
use crate::solve::DEFAULT_MAX_CONDITION;
use crate::Error;

/// Options of `known`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[cfg_attr(
    feature = "clap",
    command(group(clap::ArgGroup::new("span").required(true).args(["horizon", "infinite"])))
)]
#[serde(default)]
pub struct KnownOptions {
    /// T, the number of stages.
    #[cfg_attr(feature = "clap", arg(long, conflicts_with = "infinite"))]
    pub horizon: Option<usize>,
    /// The infinite-horizon equilibrium associated with the limiting matrices.
    #[cfg_attr(feature = "clap", arg(long))]
    pub infinite: bool,
    /// Convergence tolerance of the infinite-horizon iteration.
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value = "1e-12", allow_negative_numbers = true)
    )]
    pub tol: f64,
    /// Iteration limit of the infinite-horizon iteration.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 100_000))]
    pub max_iter: usize,
    /// Largest horizon accepted.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 1_000_000))]
    pub max_horizon: usize,
}

impl Default for KnownOptions {
    fn default() -> Self {
        let infinite = InfiniteOptions::default();
        KnownOptions {
            horizon: None,
            infinite: false,
            tol: infinite.tol,
            max_iter: infinite.max_iter,
            max_horizon: 1_000_000,
        }
    }
}

/// The `known` document: the finite-horizon equilibrium, or the infinite-horizon one.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(untagged)]
pub enum KnownDoc {
    /// `--horizon T`.
    Finite(KnownFinite),
    /// `--infinite`.
    Infinite(KnownInfinite),
}

impl KnownDoc {
    /// The result kind of a bincode file: `known` or `known-infinite`.
    pub fn kind(&self) -> &'static str {
        match self {
            KnownDoc::Finite(_) => "known",
            KnownDoc::Infinite(_) => "known-infinite",
        }
    }
}

/// The known-dynamics equilibrium of `game`'s system.
pub fn known(game: &Game, opts: &KnownOptions) -> Result<KnownDoc, Error> {
    crate::DataOptions::no_exogenous(game, "known")?;
    let sys = game
        .system
        .as_ref()
        .ok_or_else(|| Error::input("system: `known` needs the known system (A, B, C, D)"))?;
    let x1 = sys.x1.as_ref().map(|x| x.as_ref());
    match (opts.infinite, opts.horizon) {
        (true, Some(_)) => Err(Error::input(
            "--horizon and --infinite: give one of the two, not both",
        )),
        (true, None) => {
            positive("--tol", opts.tol)?;
            let iopts = InfiniteOptions {
                tol: opts.tol,
                max_iter: opts.max_iter,
                ..Default::default()
            };
            let mut r = infinite_horizon(Dynamics::from(sys), game.costs(), x1, iopts)?;
            if let Some(c) = r.cost.as_mut() {
                own_optional_values(game, c);
            }
            let doc = KnownDoc::Infinite(r);
            crate::finite::ensure("known --infinite", &doc)?;
            Ok(doc)
        }
        (false, horizon) => {
            let horizon = horizon.ok_or_else(|| {
                Error::input("--horizon or --infinite: say which game (a horizon T, or the infinite-horizon game)")
            })?;
            if horizon == 0 || horizon > opts.max_horizon {
                return Err(Error::input(format!(
                    "--horizon {horizon}: must be between 1 and --max-horizon {}",
                    opts.max_horizon
                )));
            }
            let mut r = finite_horizon(
                Dynamics::from(sys),
                game.costs(),
                horizon,
                x1,
                DEFAULT_MAX_CONDITION,
            )?;
            if let Some(c) = r.cost.as_mut() {
                own_values(game, c);
            }
            let doc = KnownDoc::Finite(r);
            crate::finite::ensure(&format!("known --horizon {horizon}"), &doc)?;
            Ok(doc)
        }
    }
}
