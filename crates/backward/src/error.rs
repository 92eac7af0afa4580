use thiserror::Error;

/// Why Algorithm 1 could not finish.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BackwardError {
    /// H̃_t is singular or too ill-conditioned to trust (Theorem 3's invertibility condition).
    #[error("H̃_t is singular or near-singular at stage t = {stage}: condition number κ₁ ≈ {condition:.3e} exceeds the limit {limit:.1e}")]
    Singular {
        /// The stage t (1-based).
        stage: usize,
        /// The condition number estimate κ₁.
        condition: f64,
        /// The largest condition number accepted.
        limit: f64,
    },
    /// A player's stage problem is not strictly convex in their own input: (H̃_t)_{u^i,u^i} is not
    /// positive definite, so the stationary point of (1-1) is not a best response.
    #[error("players[{player}]'s problem at stage t = {stage} is not convex in their own input ((H̃_t)_(u^i,u^i) is not positive definite): the stationary point is no equilibrium")]
    NotConvex {
        /// The stage t (1-based).
        stage: usize,
        /// The player (0-based index into `players`).
        player: usize,
    },
    /// The horizon is longer than the solver (or the predictors) were sized for.
    #[error("horizon {horizon} exceeds the {what} {available}")]
    HorizonTooLong {
        /// The horizon T.
        horizon: usize,
        /// The largest horizon available.
        available: usize,
        /// What bounds the horizon.
        what: &'static str,
    },
    /// A per-stage reference has fewer stages than the horizon.
    #[error("players[{player}].reference has {stages} stages but the horizon is {horizon}")]
    ReferenceTooShort {
        /// The player (0-based index into `players`).
        player: usize,
        /// The number of stages the reference covers.
        stages: usize,
        /// The horizon T.
        horizon: usize,
    },
    /// The game, predictors and solver disagree in size.
    #[error("dimension mismatch: {0}")]
    Dimensions(String),
}
