//! `verify`: the Nash certificate of a strategy profile — each player's best response to the
//! others' fixed strategies and the regret, what that player could save by deviating.
//!
//! Three sources of the profile:
//!
//! * Algorithm 1's equilibrium of the T-stage game (the default, as `solve` computes it),
//!   certified in the T-stage game ([`ddgame_verify::finite_regret`]): per player over the
//!   whole game and in every subgame along the played path.
//! * `--receding`: the receding-horizon profile u = K_1(T) U_0(t) + L_1(T) that `sweep` and
//!   `play` use, certified in the infinite-horizon game ([`ddgame_verify::infinite_regret`]):
//!   the ε of an ε-Nash equilibrium.
//! * `--profile PATH`: a profile from a JSON file ([`Profile`]), time-varying (certified in the
//!   T-stage game) or stationary (in the infinite-horizon game).
//!
//! Each certificate is computed on the data-driven predictors (the game the data define) and,
//! when the problem file gives `system`, on the true system too: the finite game on the
//! system's own predictors from the window the system gives at `x1` (from `initial` without
//! `x1`), the infinite game on the system with the window carried along, from `x1`.

use std::path::PathBuf;

use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_game::{mat_from_rows, Game};
use ddgame_hankel::{EstimateDoc, InitialAssessment, Model, Predictors};
use ddgame_horizon::{window_gains, Method, WindowDynamics};
use ddgame_oracle::Dynamics;
use ddgame_verify::{
    finite_regret, infinite_regret, FiniteRegret, Regret, StageStrategy, VerifyError,
};
use faer::{Col, ColRef, Mat};
use serde::{Deserialize, Serialize};

use crate::evaluate::{regret_on_system, system_window};
use crate::options::positive;
use crate::solve::DEFAULT_MAX_CONDITION;
use crate::sweep::SweepMethod;
use crate::{DataOptions, Error};

/// Options of `verify`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct VerifyOptions {
    /// T: the T-stage game whose equilibrium is certified, or with --receding the horizon of
    /// the receding-horizon profile; with --profile optional (a time-varying profile's own
    /// number of stages).
    #[cfg_attr(feature = "clap", arg(long))]
    pub horizon: Option<usize>,
    /// Certify the receding-horizon profile u = K_1(T) U_0(t) + L_1(T) of `sweep` and `play` in
    /// the infinite-horizon game.
    #[cfg_attr(feature = "clap", arg(long, conflicts_with = "profile"))]
    pub receding: bool,
    /// Certify the profile in this JSON file: `stages` (a list of {k, l}, the layout of `solve`'s
    /// output) or `k` and `l` (a stationary window profile), docs/problem-file.md.
    #[cfg_attr(feature = "clap", arg(long, value_name = "PATH"))]
    pub profile: Option<PathBuf>,
    /// How K_1(T), L_1(T) of --receding are computed (as `sweep --method`).
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value = "auto"))]
    pub method: SweepMethod,
    /// H̃_t counts as singular above this condition number κ₁.
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = DEFAULT_MAX_CONDITION, allow_negative_numbers = true)
    )]
    pub max_condition: f64,
    /// How the data are judged.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub data: DataOptions,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            horizon: None,
            receding: false,
            profile: None,
            method: SweepMethod::Auto,
            max_condition: DEFAULT_MAX_CONDITION,
            data: DataOptions::default(),
        }
    }
}

/// One stage of a time-varying profile in a profile file: K_t (m × d_{t−1}, rows) and L_t.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileStage {
    /// K_t as a list of m rows of d_{t−1} entries.
    pub k: Vec<Vec<f64>>,
    /// L_t, m entries.
    pub l: Vec<f64>,
}

/// A strategy profile as a file gives it (other fields, such as the rest of a `solve` document,
/// are ignored).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// u_t = K_t U_{t−1} + L_t for t = 1..T (the layout of `solve`'s `stages`).
    #[serde(default)]
    pub stages: Option<Vec<ProfileStage>>,
    /// A stationary profile u_t = K U_0(t) + L: K (m × T_ini(m + p), rows).
    #[serde(default)]
    pub k: Option<Vec<Vec<f64>>>,
    /// L of the stationary profile, m entries.
    #[serde(default)]
    pub l: Option<Vec<f64>>,
}

/// Where the certified profile came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProfileSource {
    /// Algorithm 1's equilibrium of the T-stage game.
    Equilibrium,
    /// The receding-horizon profile of horizon T.
    Receding,
    /// A profile file.
    File,
}

/// Which game the profile is certified in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GameKind {
    /// The T-stage game.
    Finite,
    /// The discounted infinite-horizon game.
    Infinite,
}

/// One player's certificate, in the player's own convention (a maximizer's values are payoffs;
/// its regret is the payoff it could gain, ≥ 0 like a minimizer's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlayerRegret {
    /// The player's name.
    pub name: String,
    /// The profile's value J^i from the initial window (`null`: unbounded).
    pub cost: Option<f64>,
    /// The best value a deviation of this player alone reaches (`null`: unbounded).
    pub best_response: Option<f64>,
    /// What the deviation saves (≥ 0 up to rounding; `null` when a value is unbounded).
    pub regret: Option<f64>,
    /// regret / |cost|.
    pub relative: Option<f64>,
    /// The largest regret over the subgames from stage t = 1..T on, at the histories the profile
    /// plays into (finite game; `null` for the infinite game).
    pub max_subgame_regret: Option<f64>,
    /// The profile's cost is unbounded while a deviation keeps it finite.
    pub unbounded: bool,
}

/// A certificate on one model of the game (the data-driven predictors or the true system).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// One entry per player.
    pub players: Vec<PlayerRegret>,
    /// max_i regret^i (`null` when some regret is undefined).
    pub max_regret: Option<f64>,
    /// max_i regret^i / |J^i|.
    pub max_relative: Option<f64>,
    /// Finite game: `stages[t − 1][i]`, player i's regret in the subgame from stage t on.
    pub stages: Option<Vec<Vec<f64>>>,
    /// col(u_ini, y_ini) the certificate starts from.
    pub window: Vec<f64>,
}

/// The `verify` document.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerifyDoc {
    /// `equilibrium`, `receding` or `file`.
    pub profile: ProfileSource,
    /// `finite` or `infinite`.
    pub game: GameKind,
    /// T (`null` for a stationary profile from a file).
    pub horizon: Option<usize>,
    /// On the data-driven predictors (the one-step predictor G_1 for the infinite game).
    pub predictors: Certificate,
    /// On the true system, when the file gives `system` (and `x1` for the infinite game).
    pub true_system: Option<Certificate>,
    /// Why there is no true-system certificate although the file gives `system`.
    pub true_system_note: Option<String>,
    /// The initial window's residual off the behavior, and whether it was projected.
    pub initial: InitialAssessment,
    /// How the predictors were estimated.
    pub estimate: EstimateDoc,
}

/// A profile as the certificates take it.
enum Strategies {
    Stages(Vec<StageStrategy>),
    Stationary(Mat<f64>, Col<f64>),
}

/// Reads a profile file (`--profile PATH`).
pub fn read_profile(path: &std::path::Path) -> Result<Profile, Error> {
    let name = format!("--profile {}", path.display());
    // A profile is a few gains: 256 MiB is far beyond any, and bounds a hostile file's read.
    let bytes = ddgame_game::source::read_input(path, 256 << 20)
        .map_err(|e| Error::input(format!("{name}: {e}")))?;
    serde_json::from_slice(&bytes).map_err(|e| Error::input(format!("{name}: {e}")))
}

/// The certificate `opts` ask for on `game` (the profile file read from `opts.profile`).
pub fn verify(game: &Game, opts: &VerifyOptions) -> Result<VerifyDoc, Error> {
    let profile = match &opts.profile {
        Some(p) => Some(read_profile(p)?),
        None => None,
    };
    verify_profile(game, opts, profile.as_ref())
}

/// [`verify`] with the profile given rather than read (`opts.profile` only names it in errors).
pub fn verify_profile(
    game: &Game,
    opts: &VerifyOptions,
    profile: Option<&Profile>,
) -> Result<VerifyDoc, Error> {
    positive("--max-condition", opts.max_condition)?;
    if opts.receding && profile.is_some() {
        return Err(Error::input(
            "--receding and --profile: give one source of the profile, not both",
        ));
    }
    if opts.horizon == Some(0) {
        return Err(Error::input("--horizon 0: must be at least 1"));
    }
    let flag = match &opts.profile {
        Some(p) => format!("--profile {}", p.display()),
        None => "--profile".to_string(),
    };
    let (m, d0) = (game.m(), game.t_ini * (game.m() + game.p()));
    // The profile file's shape, before anything is computed.
    let given = profile
        .map(|p| parse_profile(p, opts.horizon, m, d0, &flag))
        .transpose()?;
    let horizon = match &given {
        Some(Strategies::Stages(s)) => Some(s.len()),
        Some(Strategies::Stationary(..)) => opts.horizon,
        None => Some(opts.horizon.ok_or_else(|| {
            Error::input("--horizon: the T-stage game (or --receding's horizon) is needed")
        })?),
    };
    let t_pred = horizon.unwrap_or(1);
    let arg = match horizon {
        Some(t) => format!("--horizon {t}"),
        None => flag.clone(),
    };
    let prep = opts.data.prepare(game, t_pred, &arg)?;
    let (pred, z0) = (&prep.estimate.predictors, &prep.z0);
    let (source, strategies) = match given {
        Some(s) => (ProfileSource::File, s),
        None if opts.receding => {
            let t = t_pred;
            let method = opts.method.resolve(prep.estimate.consistent_predictors());
            let (k, l) = receding_gains(game, pred, t, method, opts)?;
            (ProfileSource::Receding, Strategies::Stationary(k, l))
        }
        None => (
            ProfileSource::Equilibrium,
            Strategies::Stages(equilibrium(game, pred, t_pred, opts)?),
        ),
    };
    let (game_kind, predictors, (true_system, note)) = match &strategies {
        Strategies::Stages(stages) => (
            GameKind::Finite,
            finite_certificate(game, pred, stages, z0.as_ref())?,
            finite_on_system(game, pred, stages, z0.as_ref())?,
        ),
        Strategies::Stationary(k, l) => {
            let w = WindowDynamics::new(pred);
            let dyns = Dynamics {
                a: w.f.as_ref(),
                b: w.e.as_ref(),
                c: w.g_z.as_ref(),
                d: w.g_u.as_ref(),
                offsets: None,
            };
            let regrets = infinite_regret(dyns, game.costs(), k.as_ref(), l.as_ref(), z0.as_ref())
                .map_err(from_verify)?;
            (
                GameKind::Infinite,
                certificate(game, &regrets, None, z0.as_ref()),
                infinite_on_system(game, k, l)?,
            )
        }
    };
    Ok(VerifyDoc {
        profile: source,
        game: game_kind,
        horizon,
        predictors,
        true_system,
        true_system_note: note,
        initial: prep.initial.clone(),
        estimate: prep.estimate.doc(),
    })
}

/// A certificate's failure: sizes that do not fit and a player without a best response are the
/// input's fault, a best response that cannot be computed is numerical.
fn from_verify(e: VerifyError) -> Error {
    match e {
        VerifyError::BestResponse { .. } => Error::numerical(e.to_string()),
        _ => Error::input(e.to_string()),
    }
}

fn parse_profile(
    p: &Profile,
    horizon: Option<usize>,
    m: usize,
    d0: usize,
    flag: &str,
) -> Result<Strategies, Error> {
    let check = |field: &str, k: &[Vec<f64>], l: &[f64], cols: usize| -> Result<(), Error> {
        let bad_row = k.iter().position(|r| r.len() != cols);
        if k.len() != m || bad_row.is_some() || l.len() != m {
            let found = match bad_row {
                Some(r) if k.len() == m => format!("row {r} has {} entries", k[r].len()),
                _ => format!("k has {} rows and l {} entries", k.len(), l.len()),
            };
            return Err(Error::input(format!(
                "{flag}: {field}: expected k {m} × {cols} and l {m} entries (m = {m} inputs); {found}"
            )));
        }
        if k.iter().flatten().chain(l).any(|x| !x.is_finite()) {
            return Err(Error::input(format!(
                "{flag}: {field}: every entry must be finite"
            )));
        }
        Ok(())
    };
    match (&p.stages, &p.k, &p.l) {
        (Some(stages), None, None) => {
            if stages.is_empty() {
                return Err(Error::input(format!(
                    "{flag}: stages: expected at least one stage"
                )));
            }
            if let Some(t) = horizon.filter(|&t| t != stages.len()) {
                return Err(Error::input(format!(
                    "{flag}: stages: {} stages, but --horizon {t}",
                    stages.len()
                )));
            }
            stages
                .iter()
                .enumerate()
                .map(|(t, s)| {
                    let cols = d0 + t * m;
                    check(&format!("stages[{t}]"), &s.k, &s.l, cols)?;
                    Ok(StageStrategy::from_rows(&s.k, &s.l).expect("shapes checked"))
                })
                .collect::<Result<Vec<_>, Error>>()
                .map(Strategies::Stages)
        }
        (None, Some(k), Some(l)) => {
            check("k", k, l, d0)?;
            Ok(Strategies::Stationary(
                mat_from_rows(k, d0),
                Col::from_fn(m, |i| l[i]),
            ))
        }
        _ => Err(Error::input(format!(
            "{flag}: expected `stages` (a list of {{\"k\", \"l\"}}, as `solve` prints) or `k` and `l` (a stationary profile), not both"
        ))),
    }
}

/// Algorithm 1's equilibrium of the T-stage game, as `solve` computes it.
fn equilibrium(
    game: &Game,
    pred: &Predictors,
    horizon: usize,
    opts: &VerifyOptions,
) -> Result<Vec<StageStrategy>, Error> {
    let dims = Dims::for_game(game, horizon);
    opts.data.admit_solver(&dims, 1)?;
    let settings = SolverSettings {
        max_condition: opts.max_condition,
        ..Default::default()
    };
    let mut solver = Solver::new(dims, settings);
    solver.solve(pred, game.costs(), horizon)?;
    Ok((1..=horizon)
        .map(|t| StageStrategy {
            k: solver.k(t).to_owned(),
            l: solver.l(t).to_owned(),
        })
        .collect())
}

/// K_1(T), L_1(T): the receding-horizon profile of horizon T, by `method` as `sweep` has it.
fn receding_gains(
    game: &Game,
    pred: &Predictors,
    horizon: usize,
    method: Method,
    opts: &VerifyOptions,
) -> Result<(Mat<f64>, Col<f64>), Error> {
    if let Some(i) = game.costs().varying_reference() {
        return Err(Error::input(format!(
            "players[{i}].reference varies with the stage; --receding needs a constant reference"
        )));
    }
    match method {
        Method::Window => {
            let g = window_gains(pred, game.costs(), horizon, opts.max_condition)?;
            Ok((g.k(horizon).to_owned(), g.l(horizon).to_owned()))
        }
        Method::Backward => {
            let s = equilibrium(game, pred, horizon, opts)?;
            let first = s.into_iter().next().expect("horizon ≥ 1");
            Ok((first.k, first.l))
        }
    }
}

/// The finite-game certificate of `stages` on `pred` from `z0`.
fn finite_certificate(
    game: &Game,
    pred: &Predictors,
    stages: &[StageStrategy],
    z0: ColRef<'_, f64>,
) -> Result<Certificate, Error> {
    let FiniteRegret {
        players,
        stages: per_stage,
        ..
    } = finite_regret(pred, game.costs(), stages, z0).map_err(from_verify)?;
    Ok(certificate(game, &players, Some(per_stage), z0))
}

/// The finite game on the true system's own predictors, from the window it gives at `x1`.
fn finite_on_system(
    game: &Game,
    pred: &Predictors,
    stages: &[StageStrategy],
    z0: ColRef<'_, f64>,
) -> Result<(Option<Certificate>, Option<String>), Error> {
    let Some(sys) = &game.system else {
        return Ok((None, None));
    };
    let model = Model {
        a: sys.a.clone(),
        b: sys.b.clone(),
        c: sys.c.clone(),
        d: sys.d.clone(),
    };
    let truth = match model.predictors(game.t_ini, stages.len(), pred.info().clone()) {
        Ok(t) => t,
        Err(e) => return Ok((None, Some(format!("system: {e}")))),
    };
    let window = match &sys.x1 {
        Some(x1) => system_window(game, sys, x1.as_ref()),
        None => z0.to_owned(),
    };
    let cert = finite_certificate(game, &truth, stages, window.as_ref())?;
    Ok((Some(cert), None))
}

/// The stationary window profile u = K z + L played on the true system from x1.
fn infinite_on_system(
    game: &Game,
    k: &Mat<f64>,
    l: &Col<f64>,
) -> Result<(Option<Certificate>, Option<String>), Error> {
    let Some(sys) = &game.system else {
        return Ok((None, None));
    };
    let Some(x1) = &sys.x1 else {
        return Ok((
            None,
            Some("system.x1: the infinite game on the true system starts from x1".into()),
        ));
    };
    let window = system_window(game, sys, x1.as_ref());
    let regrets = regret_on_system(game, sys, x1.as_ref(), &window, k, l).map_err(from_verify)?;
    Ok((
        Some(certificate(game, &regrets, None, window.as_ref())),
        None,
    ))
}

/// The document's certificate from the library's, in each player's own convention.
fn certificate(
    game: &Game,
    regrets: &[Regret],
    stages: Option<Vec<Vec<f64>>>,
    window: ColRef<'_, f64>,
) -> Certificate {
    let players: Vec<PlayerRegret> = regrets
        .iter()
        .zip(&game.players)
        .enumerate()
        .map(|(i, (r, pl))| {
            let sign = pl.objective.sign();
            PlayerRegret {
                name: pl.name.clone(),
                cost: r.cost.map(|c| sign * c),
                best_response: r.best_response.map(|c| sign * c),
                regret: r.regret,
                relative: r.relative,
                max_subgame_regret: stages
                    .as_ref()
                    .map(|s| s.iter().map(|st| st[i]).fold(f64::NEG_INFINITY, f64::max)),
                unbounded: r.unbounded,
            }
        })
        .collect();
    let worst = |f: fn(&PlayerRegret) -> Option<f64>| {
        players
            .iter()
            .map(f)
            .try_fold(f64::NEG_INFINITY, |acc, v| v.map(|v| acc.max(v)))
    };
    Certificate {
        max_regret: worst(|p| p.regret),
        max_relative: worst(|p| p.relative),
        players,
        stages,
        window: window.iter().copied().collect(),
    }
}
