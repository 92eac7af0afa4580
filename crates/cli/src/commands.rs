//! The subcommands: argument definitions and what each one computes.

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};
use ddgame_game::problem::ProblemFile;
use ddgame_game::Game;
use serde::Serialize;

use crate::error::{CliError, ErrorFormat};
use crate::output::{emit, Format};

pub mod check;
pub mod init;
pub mod known;
pub mod play;
pub mod plots;
pub mod report;
pub mod show;
pub mod simulate;
pub mod solve;
pub mod sweep;
pub mod verify;

/// Feedback Nash equilibria of LQ games with unknown dynamics, from offline input/output data.
#[derive(Parser, Debug)]
#[command(name = "ddgame", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    /// The subcommand.
    pub command: Command,
    /// Print nothing but the result (and errors).
    #[arg(long, global = true, help_heading = "Global options")]
    pub quiet: bool,
    /// Print errors on stderr as JSON (`--error-format json`); `--format json` of a command does
    /// the same.
    #[arg(
        long,
        global = true,
        value_enum,
        default_value = "text",
        help_heading = "Global options"
    )]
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
            Command::Verify(a) => a.out.format == Some(Format::Json),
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
    /// A problem file from a recorded u and y: the data referenced, T_ini from the lag, the last
    /// T_ini samples as the initial window, placeholder costs to replace.
    Init(init::InitArgs),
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
    /// The Nash certificate: each player's regret against a profile (Algorithm 1's equilibrium,
    /// the receding-horizon profile, or a profile file).
    Verify(verify::VerifyArgs),
    /// The main job: check, sweep, known costs, figures and a JSON report, with a summary.
    Report(report::ReportArgs),
    /// Print a bincode result file as JSON.
    Show(show::ShowArgs),
}

impl Command {
    /// The input problem file and where the result goes, for the commands that write one.
    fn input_and_output(&self) -> Option<(&Path, &OutputArgs)> {
        match self {
            Command::Check(a) => Some((&a.file, &a.out)),
            Command::Simulate(a) => Some((&a.file, &a.out)),
            Command::Solve(a) => Some((&a.file, &a.out)),
            Command::Known(a) => Some((&a.file, &a.out)),
            Command::Sweep(a) => Some((&a.file, &a.out)),
            Command::Play(a) => Some((&a.file, &a.out)),
            Command::Verify(a) => Some((&a.file, &a.out)),
            Command::Init(_) | Command::Report(_) | Command::Show(_) => None,
        }
    }
}

/// Runs the command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    // Before any work: `--output` must not name the input (`report` checks its own files).
    if let Some((input, out)) = cli.command.input_and_output() {
        if let Some(path) = &out.output {
            crate::output::refuse_overwrite(input, path, "--output")?;
        }
    }
    match cli.command {
        Command::Init(a) => init::run(a, cli.quiet),
        Command::Check(a) => check::run(a, cli.quiet),
        Command::Simulate(a) => simulate::run(a),
        Command::Solve(a) => solve::run(a),
        Command::Known(a) => known::run(a),
        Command::Sweep(a) => sweep::run(a, cli.quiet),
        Command::Play(a) => play::run(a),
        Command::Verify(a) => verify::run(a, cli.quiet),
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
    /// Result format: json (default), bincode (needs --output), or csv (the gains and costs of
    /// solve and sweep as a table).
    #[arg(long, value_enum)]
    pub format: Option<Format>,
}

impl OutputArgs {
    /// Writes `value`, or with `--format csv` the table `table` makes of it.
    pub fn emit_tabular<T: Serialize>(
        &self,
        kind: &str,
        value: &T,
        table: impl FnOnce() -> crate::table::Table,
    ) -> Result<(), CliError> {
        match self.format {
            Some(Format::Csv) => {
                crate::output::write_out(&table().to_csv()?, self.output.as_deref())
            }
            _ => self.emit(kind, value),
        }
    }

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

/// Reads and validates a problem file.
pub fn load(path: &Path) -> Result<Game, CliError> {
    let game = ProblemFile::load(path)?;
    release_freed_memory();
    Ok(game)
}

/// Returns the heap the file's text and its parse freed to the system (the allocator keeps up to
/// 256 MiB otherwise, see `main.rs`), so that it does not sit under the data matrices for the
/// rest of the command.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn release_freed_memory() {
    // SAFETY: malloc_trim only returns free heap pages; it is thread-safe.
    unsafe {
        libc::malloc_trim(0);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn release_freed_memory() {}

/// Decodes a bincode payload of the given result kind into JSON.
pub fn decode_any(kind: &str, payload: &[u8]) -> Result<serde_json::Value, CliError> {
    fn as_json<T: serde::de::DeserializeOwned + Serialize>(
        payload: &[u8],
    ) -> Result<serde_json::Value, CliError> {
        let v: T = crate::output::from_bincode(payload)?;
        serde_json::to_value(v).map_err(|e| CliError::input(format!("cannot convert to JSON: {e}")))
    }
    match kind {
        "check" => as_json::<ddgame_engine::CheckDoc>(payload),
        "solve" => as_json::<ddgame_engine::SolveDoc>(payload),
        "known" => as_json::<ddgame_oracle::KnownFinite>(payload),
        "known-infinite" => as_json::<ddgame_oracle::KnownInfinite>(payload),
        "sweep" => as_json::<ddgame_engine::SweepDoc>(payload),
        "play" => as_json::<ddgame_horizon::Play>(payload),
        "verify" => as_json::<ddgame_engine::VerifyDoc>(payload),
        "report" => as_json::<ddgame_engine::ReportDoc>(payload),
        other => Err(CliError::input(format!("unknown result kind {other:?}"))),
    }
}
