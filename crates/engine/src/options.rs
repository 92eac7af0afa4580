//! The options every data-driven command shares, and the checks of single values.

use ddgame_game::Game;
use ddgame_hankel::{
    Estimate, EstimateOptions, Estimator, InitialAssessment, InitialVerdict, RankOptions, Tolerance,
};
use faer::Col;
use serde::{Deserialize, Serialize};

use crate::Error;

/// Default `initial_tol`: the largest relative residual of col(u_ini, y_ini) off the behavior.
pub const DEFAULT_INITIAL_TOL: f64 = 1e-6;
/// Default `max_elements`: the memory budget of one data matrix, in f64 elements (2 GiB).
pub const DEFAULT_MAX_ELEMENTS: usize = 1 << 28;

/// How the data are judged: shared by `check`, `solve`, `sweep`, `play` and `report`.
/// The field names are the command line's flags (`rank_tol` is `--rank-tol`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct DataOptions {
    /// Relative rank tolerance: σ counts as zero when σ ≤ TOL·σ_1 (default max(rows, cols)·ε).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "TOL",
            conflicts_with = "rank_abs_tol",
            allow_negative_numbers = true
        )
    )]
    pub rank_tol: Option<f64>,
    /// Absolute rank tolerance: σ counts as zero when σ ≤ TOL.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "TOL", allow_negative_numbers = true)
    )]
    pub rank_abs_tol: Option<f64>,
    /// Largest relative residual of col(u_ini, y_ini) off the behavior of the data.
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "TOL",
            default_value = "1e-6",
            allow_negative_numbers = true
        )
    )]
    pub initial_tol: f64,
    /// Project inconsistent initial data onto the behavior instead of refusing them.
    #[cfg_attr(feature = "clap", arg(long))]
    pub project_initial: bool,
    /// Memory budget for one data matrix, in f64 elements.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "N", default_value_t = DEFAULT_MAX_ELEMENTS)
    )]
    pub max_elements: usize,
    /// How the predictors G_t are estimated: auto (cut for exact data, ident for noisy data),
    /// cut, ls, bcls, iv or ident (docs/noisy-data.md says which to choose when).
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value = "auto"))]
    pub estimator: Estimator,
    /// Judge the initial window by --initial-tol alone, as for exact data: a residual above it
    /// is refused (or projected with --project-initial) even where rounding or the noise of
    /// the record explain it.
    #[cfg_attr(feature = "clap", arg(long))]
    pub strict_initial: bool,
    /// The order n̂ and lag taken as known instead of read off the noise edge of noisy data
    /// (a bootstrap's resamples keep the full record's); not a command-line flag.
    #[cfg_attr(feature = "clap", arg(skip))]
    #[serde(skip)]
    pub order_lag: Option<(usize, usize)>,
}

/// The predictors and the initial window a data-driven command plays from.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The predictors and the evidence behind them.
    pub estimate: Estimate,
    /// col(u_ini, y_ini) as the solvers use it (projected where the assessment says so).
    pub z0: Col<f64>,
    /// What the initial window's residual was, and what was done with it.
    pub initial: InitialAssessment,
}

impl Default for DataOptions {
    fn default() -> Self {
        DataOptions {
            rank_tol: None,
            rank_abs_tol: None,
            initial_tol: DEFAULT_INITIAL_TOL,
            project_initial: false,
            max_elements: DEFAULT_MAX_ELEMENTS,
            estimator: Estimator::Auto,
            strict_initial: false,
            order_lag: None,
        }
    }
}

impl DataOptions {
    /// The rank options these options ask for, validated.
    pub fn rank_options(&self) -> Result<RankOptions, Error> {
        let tol = match (self.rank_tol, self.rank_abs_tol) {
            (Some(_), Some(_)) => {
                return Err(Error::input(
                    "--rank-tol and --rank-abs-tol: give one of the two, not both",
                ))
            }
            (Some(r), None) => {
                non_negative("--rank-tol", r)?;
                Tolerance::Relative(r)
            }
            (None, Some(a)) => {
                non_negative("--rank-abs-tol", a)?;
                Tolerance::Absolute(a)
            }
            (None, None) => Tolerance::Default,
        };
        non_negative("--initial-tol", self.initial_tol)?;
        if self.max_elements == 0 {
            return Err(Error::input("--max-elements: must be at least 1"));
        }
        Ok(RankOptions {
            tol,
            max_elements: self.max_elements,
            ..RankOptions::default()
        })
    }

    /// The predictors for horizons up to `t_max` and the initial window judged against them;
    /// `arg` names the option that asked for the horizon (e.g. `--horizon 50`).
    pub fn prepare(&self, game: &Game, t_max: usize, arg: &str) -> Result<Prepared, Error> {
        let opts = EstimateOptions {
            rank: self.rank_options()?,
            estimator: self.estimator,
            order_lag: self.order_lag,
        };
        let estimate = ddgame_hankel::estimate(&game.input_data(), game.t_ini, t_max, &opts)
            .map_err(|e| Error::from(e).prefixed(arg))?;
        let (z0, initial) = self.initial_window(game, &estimate)?;
        Ok(Prepared {
            estimate,
            z0,
            initial,
        })
    }

    /// The initial window as the solvers use it: as given when its residual off the behavior is
    /// within --initial-tol; projected along the outputs when rounding (a relative residual up
    /// to 1e-4) or the noise of the record (a χ² test) explain it; refused otherwise, unless
    /// --project-initial. With --strict-initial only --initial-tol decides.
    pub fn initial_window(
        &self,
        game: &Game,
        est: &Estimate,
    ) -> Result<(Col<f64>, InitialAssessment), Error> {
        let pred = &est.predictors;
        let z = game.input_initial().stacked();
        let mut a = pred.assess_initial(z.as_ref(), &est.noise, self.initial_tol);
        if self.strict_initial && a.verdict != InitialVerdict::Consistent {
            a.verdict = InitialVerdict::Inconsistent;
        }
        match a.verdict {
            InitialVerdict::Consistent => Ok((z, a)),
            InitialVerdict::Rounding | InitialVerdict::Noise => {
                Ok((pred.project_outputs(z.as_ref(), &est.noise), a))
            }
            InitialVerdict::Inconsistent if self.project_initial => {
                Ok((pred.project(z.as_ref()), a))
            }
            InitialVerdict::Inconsistent => {
                let noise = match (a.noise_units, a.threshold) {
                    (Some(units), Some(t)) => format!(
                        "; that is {units:.1} noise standard deviations, beyond the {:.1} that the record's noise explains",
                        t.sqrt()
                    ),
                    _ => String::new(),
                };
                Err(Error::input(format!(
                    "initial: col(u_ini, y_ini) lies off the behavior of the offline data (relative residual {:.3e} > --initial-tol {:.1e}{noise}); check the initial data, or pass --project-initial to project them",
                    a.residual, a.tolerance
                )))
            }
        }
    }

    /// Refuses a game with exogenous signals in a command that does not take them yet.
    pub fn no_exogenous(game: &Game, command: &str) -> Result<(), Error> {
        if game.exogenous.is_empty() {
            return Ok(());
        }
        Err(Error::input(format!(
            "exogenous: `{command}` does not take exogenous signals or \"affine\" yet (`solve` does)"
        )))
    }

    /// Refuses a solver larger than the memory budget before it is allocated.
    pub fn admit_solver(&self, dims: &ddgame_backward::Dims, workers: usize) -> Result<(), Error> {
        let settings = ddgame_backward::SolverSettings::default();
        let asked = dims.elements(&settings).saturating_mul(workers as u128);
        if asked > self.max_elements as u128 {
            return Err(Error::input(format!(
                "horizon {}: Algorithm 1 would hold {asked} f64 elements ({} solver(s)), more than --max-elements {} allows",
                dims.t_max, workers, self.max_elements
            )));
        }
        Ok(())
    }
}

/// Checks that option `name` is a finite number ≥ 0.
pub fn non_negative(name: &str, v: f64) -> Result<(), Error> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::input(format!(
            "{name} {v}: must be a finite number ≥ 0"
        )))
    }
}

/// Checks that option `name` is a finite number > 0.
pub fn positive(name: &str, v: f64) -> Result<(), Error> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::input(format!(
            "{name} {v}: must be a finite number > 0"
        )))
    }
}

/// Each player's cost of the solvers (minimization convention) in the player's own convention:
/// a maximizer's value is its payoff.
pub(crate) fn own_values(game: &Game, values: &mut [f64]) {
    for (v, pl) in values.iter_mut().zip(&game.players) {
        *v *= pl.objective.sign();
    }
}

/// [`own_values`] where some values may be missing.
pub(crate) fn own_optional_values(game: &Game, values: &mut [Option<f64>]) {
    for (v, pl) in values.iter_mut().zip(&game.players) {
        if let Some(v) = v {
            *v *= pl.objective.sign();
        }
    }
}
