//! Exogenous inputs: signals that enter the dynamics like inputs but that no player controls.
//!
//! A game may declare m_w exogenous channels w_t ∈ R^{m_w}. They are recorded with every offline
//! trajectory and in the initial window, as the players' inputs are, and their future values
//! w_1, w_2, … are known to every player (a forecast, a schedule, a measured disturbance). The
//! data-driven layers treat them as inputs appended after the players' ones: the stage input is
//! ũ_t = col(u^1_t, …, u^N_t, w_t) ∈ R^{m + m_w}, so the Hankel matrices, the predictors G_t and
//! the window U_{t−1} are those of a game with m + m_w inputs, whose last m_w are fixed.
//!
//! The constant signal w ≡ 1 gives affine dynamics x_{t+1} = A x_t + B u_t + c,
//! y_t = C x_t + D u_t + e ([`Exogenous::affine`]). It is not persistently exciting: in the
//! Hankel matrix H_L its L block rows are one and the same row of ones, so it adds 1 to the rank,
//! not L. It acts as one more state (x, 1) of eigenvalue 1 rather than as an input, and the data
//! are judged by rank H_L = mL + (n + 1) for the m inputs that vary (Assumption 1 for the
//! augmented system).

use faer::{Col, ColRef, Mat};

/// The future of the exogenous signals for solve, sweep and play.
#[derive(Clone, Debug, PartialEq)]
pub enum Future {
    /// w_t = w for every t ≥ 1.
    Constant(Col<f64>),
    /// w_t for t = 1..len: column t − 1 of an m_w × len matrix.
    PerStep(Mat<f64>),
}

/// The exogenous signals of a game (none by default).
#[derive(Clone, Debug, PartialEq)]
pub struct Exogenous {
    /// One name per channel, in order; with `affine` the last is `"1"`, the constant.
    pub names: Vec<String>,
    /// The recorded values with each offline trajectory (len × m_w, the trajectory's len),
    /// in the order of [`Game::data`](crate::Game::data).
    pub records: Vec<Mat<f64>>,
    /// w_{−T_ini+1} … w_0, one row each (T_ini × m_w).
    pub initial: Mat<f64>,
    /// w_1, w_2, … (the constant channel, if any, held at 1).
    pub future: Future,
    /// True when the last channel is the constant 1 (`"affine": true`).
    pub affine: bool,
}

impl Default for Exogenous {
    fn default() -> Self {
        Exogenous {
            names: Vec::new(),
            records: Vec::new(),
            initial: Mat::zeros(0, 0),
            future: Future::Constant(Col::zeros(0)),
            affine: false,
        }
    }
}

impl Exogenous {
    /// m_w, the number of channels (the constant counted).
    pub fn channels(&self) -> usize {
        self.names.len()
    }

    /// True when the game has no exogenous signal.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// w_t for stage `t` (1-based), or `None` beyond a per-step future.
    pub fn at(&self, t: usize) -> Option<ColRef<'_, f64>> {
        match &self.future {
            Future::Constant(w) => Some(w.as_ref()),
            Future::PerStep(w) => (t >= 1 && t <= w.ncols()).then(|| w.col(t - 1)),
        }
    }

    /// Number of steps a per-step future covers (`None` when it is held constant).
    pub fn steps(&self) -> Option<usize> {
        match &self.future {
            Future::Constant(_) => None,
            Future::PerStep(w) => Some(w.ncols()),
        }
    }

    /// w_1 … w_T as the columns of an m_w × T matrix, or `None` when a per-step future is
    /// shorter than T.
    pub fn horizon(&self, t: usize) -> Option<Mat<f64>> {
        if self.steps().is_some_and(|s| s < t) {
            return None;
        }
        let mw = self.channels();
        Some(Mat::from_fn(mw, t, |r, c| {
            self.at(c + 1).expect("length checked")[r]
        }))
    }

    /// The constant future value, or `None` when it varies with the step.
    pub fn constant(&self) -> Option<ColRef<'_, f64>> {
        match &self.future {
            Future::Constant(w) => Some(w.as_ref()),
            Future::PerStep(_) => None,
        }
    }
}
