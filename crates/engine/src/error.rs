//! One error vocabulary for every command: each library error is either bad input or a
//! numerical failure, with a message that names the field, flag or stage.

use ddgame_backward::BackwardError;
use ddgame_game::GameError;
use ddgame_hankel::HankelError;
use ddgame_horizon::HorizonError;
use ddgame_oracle::OracleError;
use serde::{Deserialize, Serialize};

/// Whether a failure is the input's fault or the computation's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ErrorKind {
    /// A file, a field or an option is wrong (the command line exits with status 2).
    Input,
    /// The computation failed on valid input (exit status 1).
    Numerical,
}

impl ErrorKind {
    /// `"input"` or `"numerical"`.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorKind::Input => "input",
            ErrorKind::Numerical => "numerical",
        }
    }
}

/// A command's failure.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct Error {
    /// Input or numerical.
    pub kind: ErrorKind,
    /// What went wrong, naming the field, option or stage.
    pub message: String,
}

impl Error {
    /// Bad input: a file, a field or an option.
    pub fn input(message: impl Into<String>) -> Error {
        Error {
            kind: ErrorKind::Input,
            message: message.into(),
        }
    }

    /// The computation failed on valid input.
    pub fn numerical(message: impl Into<String>) -> Error {
        Error {
            kind: ErrorKind::Numerical,
            message: message.into(),
        }
    }

    /// The command line's exit status: 2 for bad input, 1 for a numerical failure.
    pub fn exit_code(&self) -> u8 {
        match self.kind {
            ErrorKind::Input => 2,
            ErrorKind::Numerical => 1,
        }
    }

    /// The same error with `prefix: ` before its message (the option that asked for it).
    pub fn prefixed(self, prefix: &str) -> Error {
        Error {
            kind: self.kind,
            message: format!("{prefix}: {}", self.message),
        }
    }
}

impl From<GameError> for Error {
    fn from(e: GameError) -> Self {
        Error::input(e.to_string())
    }
}

impl From<HankelError> for Error {
    fn from(e: HankelError) -> Self {
        match e {
            HankelError::Pinv(_) => Error::numerical(e.to_string()),
            _ => Error::input(e.to_string()),
        }
    }
}

// A stage problem that is not convex in a player's own input is a property of the game as
// given (its Q^i and R^{ij}), so it is bad input; a singular H̃_t is numerical trouble.
impl From<BackwardError> for Error {
    fn from(e: BackwardError) -> Self {
        match e {
            BackwardError::Singular { .. } => Error::numerical(e.to_string()),
            _ => Error::input(e.to_string()),
        }
    }
}

impl From<OracleError> for Error {
    fn from(e: OracleError) -> Self {
        match e {
            OracleError::Singular { .. }
            | OracleError::NotConverged { .. }
            | OracleError::Diverged(_) => Error::numerical(e.to_string()),
            _ => Error::input(e.to_string()),
        }
    }
}

impl From<HorizonError> for Error {
    fn from(e: HorizonError) -> Self {
        match e {
            HorizonError::Backward {
                source: BackwardError::Singular { .. },
                ..
            }
            | HorizonError::Window {
                source:
                    OracleError::Singular { .. }
                    | OracleError::NotConverged { .. }
                    | OracleError::Diverged(_),
                ..
            } => Error::numerical(e.to_string()),
            _ => Error::input(e.to_string()),
        }
    }
}
