use thiserror::Error;

/// What the data cannot give, with the numbers that show it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HankelError {
    /// Fewer Hankel columns than the rank Assumption 1 needs at this depth.
    #[error("not enough data at L = {depth}: H_L has {columns} columns but rank mL + n = {needed} is needed ({} more columns: as many more samples in one trajectory)", .needed - .columns)]
    NotEnoughData {
        /// L, the depth of the Hankel matrix.
        depth: usize,
        /// Columns the data give at this depth.
        columns: usize,
        /// Columns (rank) needed at this depth.
        needed: usize,
    },
    /// Enough columns, but the inputs do not excite the system: the rank falls short.
    #[error("data are not exciting enough at L = {depth}: rank {rank} < mL + n = {expected}")]
    NotExciting {
        /// L, the depth of the Hankel matrix.
        depth: usize,
        /// The numerical rank found.
        rank: usize,
        /// The rank expected, mL + n.
        expected: usize,
    },
    /// rank H_L − mL did not settle before the data ran out, or every depth had full rank.
    #[error("the order cannot be determined: {detail}")]
    OrderUndetermined {
        /// L, the depth of the Hankel matrix.
        depth: usize,
        /// What the ranks showed, and what to do about it.
        detail: String,
    },
    /// The inputs alone are not persistently exciting of order L (rank U_L < mL).
    #[error("the inputs are not persistently exciting of order L = {depth}: rank of the input Hankel matrix U_L is {rank} < mL = {needed}")]
    InputsNotExciting {
        /// L, the depth of the Hankel matrix.
        depth: usize,
        /// Rank of U_L.
        rank: usize,
        /// mL.
        needed: usize,
    },
    /// The data show more rank than an order-n system gives: noise, or a tolerance too tight.
    #[error("at L = {depth} the data matrix has rank {rank} > mL + n = {expected}: the data do not fit an order-n system at this rank tolerance (noisy data need a looser one)")]
    RankAboveOrder {
        /// L, the depth of the Hankel matrix.
        depth: usize,
        /// The rank counted.
        rank: usize,
        /// mL + n.
        expected: usize,
    },
    /// The initial window is shorter than the lag (Assumption 1, part 1).
    #[error("t_ini = {t_ini} is less than the lag {lag}: the initial window does not determine the state (Assumption 1)")]
    TIniBelowLag {
        /// T_ini.
        t_ini: usize,
        /// The lag of the data.
        lag: usize,
    },
    /// The horizon asks for deeper data matrices than the data support.
    #[error("horizon {horizon} exceeds what the data support: t_limit = {t_limit}")]
    HorizonBeyondLimit {
        /// The horizon T.
        horizon: usize,
        /// T_limit, the longest horizon the data support.
        t_limit: usize,
    },
    /// A size beyond the memory budget.
    #[error("{what}: {asked} elements asked, at most {allowed} allowed by the memory budget (--max-elements)")]
    Budget {
        /// What bounds the horizon.
        what: String,
        /// Elements asked for.
        asked: u128,
        /// Elements allowed.
        allowed: u128,
    },
    /// A pivot of the future-input block is too small: those inputs are not independent.
    #[error("future inputs are not independent of the past at stage t = {stage}: pivot {pivot:.3e} ≤ threshold {threshold:.3e}; the recorded inputs are not persistently exciting, or u and y are swapped (a strictly proper system's outputs follow from the past)")]
    DependentInputs {
        /// The stage t (1-based).
        stage: usize,
        /// The pivot found.
        pivot: f64,
        /// The threshold it was judged by.
        threshold: f64,
    },
    /// An argument out of range (names it).
    #[error("{0}")]
    Argument(String),
    /// The pseudo-inverse or SVD failed.
    #[error(transparent)]
    Pinv(#[from] ddgame_pinv::PinvError),
}
