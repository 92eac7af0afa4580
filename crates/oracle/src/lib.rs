//! # ddgame-oracle — the known-dynamics game
//!
//! Beside `backward` in ddgame's data flow: for known (A, B, C, D) and the same costs
//! (`ddgame-game`), the feedback Nash equilibrium u^i_t = K̄^i_t x_t + L̄^i_t comes from the
//! coupled recursion of design notes §3 with V^i_t(x) = ½ xᵀ P̄^i_t x + s̄^{iᵀ}_t x + w̄^i_t:
//!
//! * player i's first-order condition
//!   D_iᵀ Q^i (C x + D u − l^i_t) + R^{ii} u^i + δ_i B_iᵀ (P̄^i_{t+1}(A x + B u) + s̄^i_{t+1}) = 0,
//!   stacked over i: H̄ u = −Ḡ x + ḡ, so K̄ = −H̄^{-1} Ḡ and L̄ = H̄^{-1} ḡ;
//! * with A_cl = A + B K̄, C_cl = C + D K̄, e^i = D L̄ − l^i_t, f = B L̄:
//!   P̄^i_t = C_clᵀ Q^i C_cl + K̄ᵀ R^i K̄ + δ_i A_clᵀ P̄^i_{t+1} A_cl,
//!   s̄^i_t = C_clᵀ Q^i e^i + K̄ᵀ R^i L̄ + δ_i A_clᵀ (P̄^i_{t+1} f + s̄^i_{t+1}),
//!   w̄^i_t = ½ e^{iᵀ} Q^i e^i + ½ L̄ᵀ R^i L̄ + δ_i (½ fᵀ P̄^i_{t+1} f + s̄^{iᵀ}_{t+1} f + w̄^i_{t+1}),
//!   where R^i = blockdiag_j R^{ij}.
//!
//! It is the independent check of Algorithm 1 (Theorem 1), the limit the receding-horizon costs
//! approach (Theorem 4), and — run on the window dynamics — the reference that `horizon`'s
//! structured all-horizons-at-once recursion is tested against. [`Recursion`] is the
//! allocation-free stepping core;
//! [`finite_horizon`] and [`infinite_horizon`] are the owned-result entry points.

#![warn(missing_docs)]

mod recursion;

pub use recursion::{
    finite_horizon, infinite_horizon, Dynamics, InfiniteOptions, KnownFinite, KnownInfinite,
    KnownStage, Offsets, OracleError, Recursion,
};
