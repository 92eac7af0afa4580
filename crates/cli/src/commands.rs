//! The subcommands: argument definitions and what each one computes.

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};
use ddgame_game::problem::ProblemFile;
use ddgame_game::Game;
use ddgame_hankel::{RankOptions, Tolerance};
use serde::Serialize;

use crate::error::{CliError, ErrorFormat};
use crate::output::{emit, Format};

pub mod check;
pub mod known;
pub mod play;
pub mod plots;
pub mod report;
pub mod show;
pub mod simulate;
pub mod solve;
pub mod sweep;

/// Feedback Nash equilibria of LQ games with unknown dynamics, from offline input/output data.
#[derive(Parser, Debug)]
#[command(name = "ddgame", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    /// The subcommand.
    pub command: Command,
    /// Print nothing but the result (and errors).
    #[arg(long, global = true)]
    pub quiet: bool,
    /// Print errors on stderr as JSON (`--error-format json`); `--format json` of a command does
    /// the same.
    #[arg(long, global = true, value_enum, default_value = "text")]
    pub error_format: ErrorFormatArg,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
/// How errors are printed (`--error-format`).
pub enum ErrorFormatArg {
    /// One line of text.
    Text,
    /// A JSON document.
    Json,
}

impl Cli {
    /// JSON errors when asked for, or when the command's result format is JSON.
    pub fn error_format(&self) -> ErrorFormat {
        let json_output = match &self.command {
            Command::Check(a) => a.out.format == Some(Format::Json),
            Command::Solve(a) => a.out.format == Some(Format::Json),
            Command::Known(a) => a.out.format == Some(Format::Json),
            Command::Sweep(a) => a.out.format == Some(Format::Json),
            Command::Play(a) => a.out.format == Some(Format::Json),
            _ => false,
        };
        if json_output || self.error_format == ErrorFormatArg::Json {
            ErrorFormat::Json
        } else {
            ErrorFormat::Text
        }
    }
}

#[derive(Subcommand, Debug)]
/// The subcommands.
pub enum Command {
    /// Rank diagnostics of the data (order, lag, t_limit) and the consistency of the initial data.
    Check(check::CheckArgs),
    /// Generate offline data and matched initial data from the file's known system.
    Simulate(simulate::SimulateArgs),
    /// The feedback Nash equilibrium of the T-stage game from data (Algorithm 1).
    Solve(solve::SolveArgs),
    /// The known-dynamics equilibrium (finite or infinite horizon) from the file's system.
    Known(known::KnownArgs),
    /// Algorithm 2: sweep horizons T = 1..t-max, convergence and closed-loop costs.
    Sweep(sweep::SweepArgs),
    /// Receding-horizon play with one horizon per player.
    Play(play::PlayArgs),
    /// The main job: check, sweep, known costs, figures and a JSON report, with a summary.
    Report(report::ReportArgs),
    /// Print a bincode result file as JSON.
    Show(show::ShowArgs),
}

/// Runs the command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Check(a) => check::run(a, cli.quiet),
        Command::Simulate(a) => simulate::run(a),
        Command::Solve(a) => solve::run(a),
        Command::Known(a) => known::run(a),
        Command::Sweep(a) => sweep::run(a, cli.quiet),
        Command::Play(a) => play::run(a),
        Command::Report(a) => report::run(a, cli.quiet),
        Command::Show(a) => show::run(a),
    }
}

/// Where and how a result is written.
#[derive(Args, Debug, Clone)]
pub struct OutputArgs {
    /// Write the result to this file instead of stdout.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// Result format: json (default) or bincode (needs --output).
    #[arg(long, value_enum)]
    pub format: Option<Format>,
}

impl OutputArgs {
    /// Writes `value` where and how these arguments say.
    pub fn emit<T: Serialize>(&self, kind: &str, value: &T) -> Result<(), CliError> {
        emit(
            kind,
            value,
            self.output.as_deref(),
            self.format.unwrap_or(Format::Json),
        )
    }
}

/// How the data are judged.
#[derive(Args, Debug, Clone)]
pub struct DataArgs {
    /// Relative rank tolerance: σ counts as zero when σ ≤ TOL·σ_1 (default max(rows, cols)·ε).
    #[arg(
        long,
        value_name = "TOL",
        conflicts_with = "rank_abs_tol",
        allow_negative_numbers = true
    )]
    pub rank_tol: Option<f64>,
    /// Absolute rank tolerance: σ counts as zero when σ ≤ TOL.
    #[arg(long, value_name = "TOL", allow_negative_numbers = true)]
    pub rank_abs_tol: Option<f64>,
    /// Largest relative residual of col(u_ini, y_ini) off the behavior of the data.
    #[arg(
        long,
        value_name = "TOL",
        default_value_t = 1e-6,
        allow_negative_numbers = true
    )]
    pub initial_tol: f64,
    /// Project inconsistent initial data onto the behavior instead of refusing them.
    #[arg(long)]
    pub project_initial: bool,
    /// Memory budget for one data matrix, in f64 elements.
    #[arg(long, value_name = "N", default_value_t = 1 << 28)]
    pub max_elements: usize,
}

impl DataArgs {
    /// The rank options these arguments ask for, validated.
    pub fn rank_options(&self) -> Result<RankOptions, CliError> {
        let tol = match (self.rank_tol, self.rank_abs_tol) {
            (Some(r), _) => {
                non_negative("--rank-tol", r)?;
                Tolerance::Relative(r)
            }
            (None, Some(a)) => {
                non_negative("--rank-abs-tol", a)?;
                Tolerance::Absolute(a)
            }
            (None, None) => Tolerance::Default,
        };
        if !(self.initial_tol.is_finite() && self.initial_tol >= 0.0) {
            return Err(CliError::input(format!(
                "--initial-tol {}: must be a finite number ≥ 0",
                self.initial_tol
            )));
        }
        if self.max_elements == 0 {
            return Err(CliError::input("--max-elements: must be at least 1"));
        }
        Ok(RankOptions {
            tol,
            max_elements: self.max_elements,
            max_depth: None,
        })
    }
}

/// Checks that argument `name` is a finite number ≥ 0.
pub fn non_negative(name: &str, v: f64) -> Result<(), CliError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(CliError::input(format!(
            "{name} {v}: must be a finite number ≥ 0"
        )))
    }
}

/// Checks that argument `name` is a finite number > 0.
pub fn positive(name: &str, v: f64) -> Result<(), CliError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(CliError::input(format!(
            "{name} {v}: must be a finite number > 0"
        )))
    }
}

/// Reads and validates a problem file.
pub fn load(path: &Path) -> Result<Game, CliError> {
    Ok(ProblemFile::load(path)?)
}

/// The initial window as used by the solvers: as given when consistent, projected when asked,
/// an error otherwise. Returns the window and the residual.
pub fn initial_window(
    game: &Game,
    pred: &ddgame_hankel::Predictors,
    data: &DataArgs,
) -> Result<(faer::Col<f64>, f64), CliError> {
    let z = game.initial.stacked();
    let check = pred.check_initial(z.as_ref(), data.initial_tol);
    if check.consistent {
        Ok((z, check.residual))
    } else if data.project_initial {
        Ok((pred.project(z.as_ref()), check.residual))
    } else {
        Err(CliError::input(format!(
            "initial: col(u_ini, y_ini) lies off the behavior of the offline data (relative residual {:.3e} > --initial-tol {:.1e}); check the initial data, or pass --project-initial to project them",
            check.residual, check.tolerance
        )))
    }
}

/// Decodes a bincode payload of the given result kind into JSON.
pub fn decode_any(kind: &str, payload: &[u8]) -> Result<serde_json::Value, CliError> {
    fn as_json<T: serde::de::DeserializeOwned + Serialize>(
        payload: &[u8],
    ) -> Result<serde_json::Value, CliError> {
        let v: T = crate::output::from_bincode(payload)?;
        serde_json::to_value(v).map_err(|e| CliError::input(format!("cannot convert to JSON: {e}")))
    }
    match kind {
        "check" => as_json::<check::CheckDoc>(payload),
        "solve" => as_json::<solve::SolveDoc>(payload),
        "known" => as_json::<ddgame_oracle::KnownFinite>(payload),
        "known-infinite" => as_json::<ddgame_oracle::KnownInfinite>(payload),
        "sweep" => as_json::<sweep::SweepDoc>(payload),
        "play" => as_json::<ddgame_horizon::Play>(payload),
        "report" => as_json::<report::ReportDoc>(payload),
        other => Err(CliError::input(format!("unknown result kind {other:?}"))),
    }
}

/// An error of the data layer about a horizon, prefixed with the argument that asked for it.
pub fn horizon_arg(arg: &str, e: ddgame_hankel::HankelError) -> CliError {
    let e = CliError::from(e);
    CliError {
        kind: e.kind,
        message: format!("{arg}: {}", e.message),
    }
}

/// Refuses a solver larger than the memory budget before it is allocated.
pub fn admit_solver(
    dims: &ddgame_backward::Dims,
    workers: usize,
    data: &DataArgs,
) -> Result<(), CliError> {
    let settings = ddgame_backward::SolverSettings::default();
    let asked = dims.elements(&settings).saturating_mul(workers as u128);
    if asked > data.max_elements as u128 {
        return Err(CliError::input(format!(
            "horizon {}: Algorithm 1 would hold {asked} f64 elements ({} solver(s)), more than --max-elements {} allows",
            dims.t_max, workers, data.max_elements
        )));
    }
    Ok(())
}
