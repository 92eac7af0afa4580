//! # ddgame-verify — the Nash certificate
//!
//! Beside the solvers in ddgame's data flow: given a strategy profile, each player's best
//! response to the others' fixed strategies and the **regret** — what that player could save
//! by deviating, J^i(profile) − min over player i's strategies with the others fixed. A
//! profile is a Nash equilibrium exactly when every regret is zero, and an ε-Nash
//! equilibrium when every regret is at most ε.
//!
//! * [`finite_regret`]: the T-stage game on the data-driven predictors G_t (Algorithm 1's
//!   setting). The profile u_t = K_t U_{t−1} + L_t is evaluated and each player's best response
//!   found by the same backward recursion on the history U_{t−1} (a one-player LQ problem per
//!   player, O(T·d²·(m + p)) per player). It reports the regret of the whole game and of each
//!   subgame along the played path; for Algorithm 1's equilibrium all of them vanish to
//!   rounding (Theorem 3).
//! * [`infinite_regret`]: a stationary profile u = K ξ + L on known affine dynamics
//!   ξ_{t+1} = A ξ + B u + c, y = C ξ + D u + e, with the discounted infinite-horizon costs:
//!   the profile's value from a discounted Stein equation, each best response from the
//!   known-dynamics recursion (`ddgame-oracle`) on the system the others' strategies leave. With
//!   ξ the window z of the data-driven one-step predictor it certifies a receding-horizon
//!   profile on the predictor; with ξ = (x, z) from [`window_on_system`] it certifies it on the
//!   true system (the ε-Nash gap of a learned policy).
//!
//! All values are in the minimization convention of the solvers; a regret is the same number
//! for a maximizer (the payoff it could gain).

#![warn(missing_docs)]

mod error;
mod evaluate;
mod finite;
mod infinite;
mod joint;

pub use error::VerifyError;
pub use evaluate::{profile_value, ProfileValue};
pub use finite::{finite_regret, FiniteRegret, StageStrategy};
pub use infinite::{infinite_regret, Regret};
pub use joint::{consistent_window, window_on_system, JointSystem};
