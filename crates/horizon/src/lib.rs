//! # ddgame-horizon — Algorithm 2: many horizons, receding-horizon play
//!
//! Fourth layer of ddgame's data flow, above `backward`: the infinite-horizon game played the
//! paper's way, each player "watching T steps and moving one" with u^i_t = K^i_1(T) U_0(t) + L^i_1(T).
//!
//! * [`sweep`]: K_1(T), L_1(T) for T = 1..T_max, their convergence (Algorithm 2's test
//!   max_i ‖K^i_1(T) − K^i_1(T+1)‖₂ ≤ ε) and the closed-loop cost J̃^i(T) of every horizon.
//!   Two methods give the same numbers:
//!   - [`Method::Backward`]: Algorithm 1 per horizon, horizons in parallel on rayon, each worker
//!     owning one preallocated solver, the longest horizons first;
//!   - [`Method::Window`] (default): one backward pass of the coupled recursion on the window
//!     dynamics z_{t+1} = F z_t + E u_t, y_t = G_z z_t + G_u u_t (design notes §4), whose t-th
//!     step is the first-stage gain of the t-stage game, projected onto B_{T_ini} to give the
//!     canonical representative. Cost O(T_max), against O(T_max⁴) for the backward sweep.
//!     [`WindowRecursion`] runs it with the zeros and ones of F and E skipped.
//! * [`play`] and [`RecedingHorizon`]: individual horizons per player (Theorem 4), simulated on
//!   the data-driven one-step predictor, or stepped one action at a time inside a user's loop.

#![warn(missing_docs)]

mod closed_loop;
mod error;
mod gains;
mod play;
mod sweep;
mod window;
mod window_recursion;

pub use closed_loop::{closed_loop, closed_loops, ClosedLoop, InputsOutputs, LANES};
pub use error::HorizonError;
pub use gains::{backward_gains, window_gains, FirstStageGains};
pub use play::{play, Play, RecedingHorizon, Trajectory};
pub use sweep::{sweep, HorizonResult, Method, Sweep, SweepOptions};
pub use window::WindowDynamics;
pub use window_recursion::WindowRecursion;
