use ddgame_backward::BackwardError;
use ddgame_oracle::OracleError;
use thiserror::Error;

/// Why a sweep or a play could not be computed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HorizonError {
    /// Algorithm 1 failed for one horizon.
    #[error("horizon T = {horizon}: {source}")]
    Backward {
        /// The horizon T.
        horizon: usize,
        /// The error of Algorithm 1.
        source: BackwardError,
    },
    /// The window recursion failed at the step that is the first stage of this horizon.
    #[error("horizon T = {horizon} (window recursion): {source}")]
    Window {
        /// The horizon T whose first stage failed.
        horizon: usize,
        /// The error of the coupled recursion.
        source: OracleError,
    },
    /// Section 4 treats constant references only.
    #[error("players[{0}].reference varies with the stage; sweep and play need a constant reference (Section 4)")]
    VaryingReference(usize),
    /// A bad argument, named.
    #[error("{0}")]
    Argument(String),
}
