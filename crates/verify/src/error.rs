use ddgame_oracle::OracleError;
use thiserror::Error;

/// Why a certificate could not be computed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum VerifyError {
    /// Sizes of the profile, the predictors, the system or the window that do not fit.
    #[error("{0}")]
    Dimensions(String),
    /// A player's problem against the others' strategies is not convex in their own input at
    /// this stage: no best response exists (the player could gain without bound).
    #[error("players[{player}]'s best response {at}: the problem is not convex in their own input, so no best response exists")]
    NotConvex {
        /// The player (0-based).
        player: usize,
        /// Where: the stage, or the step of the infinite-horizon iteration.
        at: String,
    },
    /// The known-dynamics recursion of a best response failed.
    #[error("players[{player}]'s best response: {source}")]
    BestResponse {
        /// The player (0-based).
        player: usize,
        /// What the recursion reported.
        source: OracleError,
    },
}
