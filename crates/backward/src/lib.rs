//! # ddgame-backward — Algorithm 1 on preallocated buffers
//!
//! Third layer of ddgame's data flow: given the predictors G_t of `ddgame-hankel` and the costs
//! of `ddgame-game`, [`Solver`] runs the paper's backward recursion (1-1)–(1-5) for the feedback
//! Nash equilibrium u^i_t = K^i_t U_{t−1} + L^i_t of the T-stage game (Theorem 3), and
//! [`Equilibrium`] carries the result as plain serde data.
//!
//! The solver is sized once for (N, m_i, p, T_ini, T_max); [`Solver::solve`] for any T ≤ T_max
//! then allocates nothing. See [`Solver`] for the per-stage work and its cost.

#![warn(missing_docs)]

mod equilibrium;
mod error;
mod solver;

pub use equilibrium::{Equilibrium, PlayerValue, StageGains};
pub use error::BackwardError;
pub use solver::{solve_flops, Dims, SolveInfo, Solver, SolverSettings};
