//! One error vocabulary for the command line: every library error maps to exit status 2
//! (bad input) or 1 (numerical failure).

use ddgame_backward::BackwardError;
use ddgame_game::GameError;
use ddgame_hankel::HankelError;
use ddgame_oracle::OracleError;
use serde::Serialize;

/// How errors are printed on stderr.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorFormat {
    /// One line of text.
    Text,
    /// A JSON document.
    Json,
}

/// A command's failure.
#[derive(Debug)]
pub struct CliError {
    /// "input" (exit 2) or "numerical" (exit 1).
    pub kind: &'static str,
    /// What went wrong.
    pub message: String,
}

#[derive(Serialize)]
struct ErrorDoc<'a> {
    error: ErrorBody<'a>,
}

#[derive(Serialize)]
struct ErrorBody<'a> {
    kind: &'a str,
    exit_status: u8,
    message: &'a str,
}

impl CliError {
    /// Bad input: a file, a field or an argument (exit status 2).
    pub fn input(message: impl Into<String>) -> CliError {
        CliError {
            kind: "input",
            message: message.into(),
        }
    }

    /// The computation failed on valid input (exit status 1).
    pub fn numerical(message: impl Into<String>) -> CliError {
        CliError {
            kind: "numerical",
            message: message.into(),
        }
    }

    /// 2 for bad input, 1 for numerical failure.
    pub fn exit_code(&self) -> u8 {
        if self.kind == "numerical" {
            1
        } else {
            2
        }
    }

    /// Prints the error on stderr (even with --quiet: a failure is never silent).
    pub fn report(&self, format: ErrorFormat, _quiet: bool) {
        match format {
            ErrorFormat::Text => eprintln!("error: {}", self.message),
            ErrorFormat::Json => {
                let doc = ErrorDoc {
                    error: ErrorBody {
                        kind: self.kind,
                        exit_status: self.exit_code(),
                        message: &self.message,
                    },
                };
                eprintln!(
                    "{}",
                    serde_json::to_string(&doc).unwrap_or_else(|_| self.message.clone())
                );
            }
        }
    }
}

impl From<GameError> for CliError {
    fn from(e: GameError) -> Self {
        CliError::input(e.to_string())
    }
}

impl From<HankelError> for CliError {
    fn from(e: HankelError) -> Self {
        match e {
            HankelError::Pinv(_) => CliError::numerical(e.to_string()),
            _ => CliError::input(e.to_string()),
        }
    }
}

impl From<BackwardError> for CliError {
    fn from(e: BackwardError) -> Self {
        match e {
            BackwardError::Singular { .. } | BackwardError::NotConvex { .. } => {
                CliError::numerical(e.to_string())
            }
            _ => CliError::input(e.to_string()),
        }
    }
}

impl From<OracleError> for CliError {
    fn from(e: OracleError) -> Self {
        match e {
            OracleError::Singular { .. }
            | OracleError::NotConvex { .. }
            | OracleError::NotConverged { .. }
            | OracleError::Diverged(_) => CliError::numerical(e.to_string()),
            _ => CliError::input(e.to_string()),
        }
    }
}
