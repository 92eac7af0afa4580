//! # ddgame-hankel — data matrices and what they say about the system
//!
//! Second layer of ddgame's data flow: offline trajectories (from `ddgame-game`) come in; out go
//! the rank diagnostics of Assumption 1 ([`RankReport`]: order n, lag, T_limit) and the
//! data-driven predictors G_t = Y_ft M_t^† ([`Predictors`]) that `backward` and `horizon` use.
//!
//! * [`columns`], [`hankel_transposed`]: the block Hankel matrix H_L(w^1, …, w^S) of several
//!   trajectories of different lengths (eq. 2.3; a trajectory shorter than L adds no columns).
//! * [`RankReport`]: rank H_L − mL for increasing L gives the order and the lag; the largest L
//!   with rank H_L = mL + n gives T_limit = L − T_ini (design notes §5).
//! * [`Predictors`]: every G_t, t = 1..T_max, from one thin QR of the deepest data matrix
//!   (design notes §1), with the rank cut of the initial block stated in [`PredictorInfo`].

#![warn(missing_docs)]

mod data;
mod error;
mod estimate;
mod initial;
mod noise;
mod predict;
mod rank;

pub use data::{columns, hankel_transposed, RowLayout};
pub use error::HankelError;
pub use estimate::model::{Model, ModelDoc};
pub use estimate::{estimate, Estimate, EstimateDoc, EstimateOptions, Estimator};
pub use estimate::{gram::IV_BLOCKS, ident::MOESP_PAST};
pub use initial::{InitialAssessment, InitialVerdict, NOISE_ALPHA, ROUNDING_RESIDUAL};
pub use noise::{
    noise_report, noisy_lag, noisy_rank, NoiseReport, NoisyRank, OrderEvidence, EDGE_MARGIN,
    EXACT_RELATIVE, NOISE_DEPTH, ORDER_DEPTH, WEAK_MODE,
};
pub use predict::{predictors_for_horizon, InitialCheck, PredictorInfo, Predictors};
pub use rank::{probe_flops, DepthRank, OrderLag, RankOptions, RankReport, DEFAULT_PROBE_FLOPS};

pub use ddgame_pinv::{RankInfo, Tolerance};
