//! # ddgame-game — the game definition
//!
//! The bottom of ddgame's data flow: everything above it (`hankel`, `backward`, `oracle`,
//! `horizon`, the CLI) reads a validated [`Game`].
//!
//! A game of the paper (eq. 2.1–2.2) has N players; player i controls `m_i` inputs and pays
//!
//! J^i = ½ Σ_{t=1}^{T} δ_i^{t−1} [ (y_t − l^i_t)ᵀ Q^i (y_t − l^i_t) + Σ_j (u^j_t)ᵀ R^{ij} u^j_t ].
//!
//! The dynamics are unknown; what is known are offline input/output trajectories
//! ([`Trajectory`]) and the initial window (u_ini, y_ini) ([`InitialWindow`]). A known system
//! ([`System`]) may be attached for comparisons and for generating data.
//!
//! [`problem`] reads the JSON problem file of `interface.md` and validates it into a [`Game`];
//! every rule broken is a [`GameError`] that names the field and what is wrong with it.

#![warn(missing_docs)]

mod error;
mod exogenous;
mod matrix;
pub mod problem;
mod signal;
pub mod source;
mod system;
mod validate;

pub use error::GameError;
pub use exogenous::{Exogenous, Future};
pub use matrix::{mat_from_rows, mat_to_rows, Rows};
pub use signal::{Signal, SignalBuffer};
pub use source::{read_csv, read_npy, DataFile};
pub use system::{gaussian_noise, uniform_inputs, System};

use faer::{Col, Mat};

/// Output reference l^i_t of one player.
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    /// The same p-vector at every stage.
    Constant(Col<f64>),
    /// One p-vector per stage t = 1..len (column t−1 of a p × len matrix).
    PerStage(Mat<f64>),
}

impl Reference {
    /// l_t for stage `t` (1-based), or `None` when a per-stage reference is shorter than `t`.
    pub fn at(&self, t: usize) -> Option<faer::ColRef<'_, f64>> {
        match self {
            Reference::Constant(l) => Some(l.as_ref()),
            Reference::PerStage(l) => (t >= 1 && t <= l.ncols()).then(|| l.col(t - 1)),
        }
    }

    /// Number of stages a per-stage reference covers (`None` for a constant one).
    pub fn stages(&self) -> Option<usize> {
        match self {
            Reference::Constant(_) => None,
            Reference::PerStage(l) => Some(l.ncols()),
        }
    }

    /// The constant reference, or `None` when it varies with the stage.
    pub fn constant(&self) -> Option<faer::ColRef<'_, f64>> {
        match self {
            Reference::Constant(l) => Some(l.as_ref()),
            Reference::PerStage(_) => None,
        }
    }
}

/// Whether a player minimizes a cost or maximizes a payoff.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// The player minimizes J^i (the paper's convention).
    #[default]
    Minimize,
    /// The player maximizes its payoff Π^i = ½ Σ δ_i^{t−1}[(y_t − l^i)ᵀQ^i(y_t − l^i) + Σ_j u_jᵀR^{ij}u_j]
    /// with the weights as written (typically negative definite): the same game as minimizing
    /// J^i = −Π^i.
    Maximize,
}

impl Objective {
    /// +1 for a minimizer, −1 for a maximizer: what turns a cost of the solvers (always in the
    /// minimization convention) into the player's own value.
    pub fn sign(self) -> f64 {
        match self {
            Objective::Minimize => 1.0,
            Objective::Maximize => -1.0,
        }
    }
}

/// One player's cost: Q^i, R^{ij} for every j, δ_i and l^i.
///
/// `q` and `r` are in the minimization convention the solvers use: a maximizer's are the
/// negated weights of its payoff ([`Objective::Maximize`]).
#[derive(Clone, Debug)]
pub struct Player {
    /// Label in reports and plots.
    pub name: String,
    /// m_i, the number of inputs this player controls.
    pub inputs: usize,
    /// Q^i (p × p, symmetric; it may be indefinite).
    pub q: Mat<f64>,
    /// R^{ij} for j = 1..N (m_j × m_j, symmetric; R^{ii} positive definite).
    pub r: Vec<Mat<f64>>,
    /// δ_i ∈ (0, 1].
    pub discount: f64,
    /// l^i_t.
    pub reference: Reference,
    /// Minimize (the default) or maximize.
    pub objective: Objective,
}

/// One offline trajectory: `u` is len × m, `y` is len × p (row k is time step k + 1).
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Inputs, one row per time step (m columns, players in order).
    pub u: Signal,
    /// Outputs, one row per time step (p columns).
    pub y: Signal,
}

impl Trajectory {
    /// A trajectory of copies of `u` and `y`.
    pub fn new(u: impl Into<Signal>, y: impl Into<Signal>) -> Trajectory {
        Trajectory {
            u: u.into(),
            y: y.into(),
        }
    }

    /// Number of time steps.
    pub fn len(&self) -> usize {
        self.u.nrows()
    }

    /// True when the trajectory has no samples.
    pub fn is_empty(&self) -> bool {
        self.u.nrows() == 0
    }

    /// The samples `rows` (within `0..len()`) as a trajectory of their own.
    pub fn segment(&self, rows: std::ops::Range<usize>) -> Trajectory {
        let len = rows.end - rows.start;
        Trajectory::new(
            self.u.as_ref().subrows(rows.start, len),
            self.y.as_ref().subrows(rows.start, len),
        )
    }
}

/// The initial window: T_ini rows of inputs and outputs, oldest first (u_{−T_ini+1} … u_0).
#[derive(Clone, Debug)]
pub struct InitialWindow {
    /// Inputs, one row per time step (m columns, players in order).
    pub u: Mat<f64>,
    /// Outputs, one row per time step (p columns).
    pub y: Mat<f64>,
}

impl InitialWindow {
    /// col(u_ini, y_ini) in the layout of `interface.md`: all inputs oldest first, then all outputs.
    pub fn stacked(&self) -> Col<f64> {
        let (t_ini, m, p) = (self.u.nrows(), self.u.ncols(), self.y.ncols());
        Col::from_fn(t_ini * (m + p), |k| {
            if k < t_ini * m {
                self.u[(k / m, k % m)]
            } else {
                let k = k - t_ini * m;
                self.y[(k / p, k % p)]
            }
        })
    }
}

/// A validated N-player linear-quadratic game with unknown dynamics.
#[derive(Clone, Debug)]
pub struct Game {
    /// T_ini ≥ 1: the length of the initial window.
    pub t_ini: usize,
    /// The N players, in order.
    pub players: Vec<Player>,
    /// The offline trajectories w^1 … w^S.
    pub data: Vec<Trajectory>,
    /// The initial window (u_ini, y_ini).
    pub initial: InitialWindow,
    /// The true system, when it is known (for `known`, comparisons and `simulate`).
    pub system: Option<System>,
    /// Signals no player controls (none unless [`Game::with_exogenous`] adds them).
    pub exogenous: Exogenous,
}

impl Game {
    /// Validates the parts into a game; every broken rule is a [`GameError`] naming the field.
    pub fn new(
        t_ini: usize,
        players: Vec<Player>,
        data: Vec<Trajectory>,
        initial: InitialWindow,
        system: Option<System>,
    ) -> Result<Game, GameError> {
        let game = Game {
            t_ini,
            players,
            data,
            initial,
            system,
            exogenous: Exogenous::default(),
        };
        validate::validate(&game)?;
        Ok(game)
    }

    /// The game with exogenous signals; their records, initial window and future are checked
    /// against the game's trajectories and T_ini, each broken rule naming the field.
    pub fn with_exogenous(mut self, exogenous: Exogenous) -> Result<Game, GameError> {
        validate::exogenous(&self, &exogenous)?;
        self.exogenous = exogenous;
        Ok(self)
    }

    /// m + m_w: the width of the stage input ũ_t = col(u^1_t, …, u^N_t, w_t) that the data layers
    /// see (m when there is no exogenous signal).
    pub fn m_total(&self) -> usize {
        self.m() + self.exogenous.channels()
    }

    /// The offline trajectories with the exogenous records appended to the inputs (ũ = [u | w],
    /// len × (m + m_w)): what the Hankel matrices are built from. Borrowed when there is no
    /// exogenous signal.
    pub fn input_data(&self) -> std::borrow::Cow<'_, [Trajectory]> {
        if self.exogenous.is_empty() {
            return std::borrow::Cow::Borrowed(&self.data);
        }
        std::borrow::Cow::Owned(
            self.data
                .iter()
                .zip(&self.exogenous.records)
                .map(|(traj, w)| Trajectory {
                    u: Signal::from_mat(append_columns(traj.u.as_ref(), w.as_ref()).as_ref()),
                    y: traj.y.clone(),
                })
                .collect(),
        )
    }

    /// The initial window with the exogenous values appended to the inputs (ũ_ini = [u_ini | w_ini]).
    pub fn input_initial(&self) -> InitialWindow {
        InitialWindow {
            u: append_columns(self.initial.u.as_ref(), self.exogenous.initial.as_ref()),
            y: self.initial.y.clone(),
        }
    }
}

/// [a | b] for matrices of the same number of rows (b may have no columns).
fn append_columns(a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) -> Mat<f64> {
    let ma = a.ncols();
    Mat::from_fn(a.nrows(), ma + b.ncols(), |r, c| {
        if c < ma {
            a[(r, c)]
        } else {
            b[(r, c - ma)]
        }
    })
}

impl Game {
    /// N, the number of players.
    pub fn n_players(&self) -> usize {
        self.players.len()
    }

    /// m = Σ m_i, the total number of inputs.
    pub fn m(&self) -> usize {
        self.players.iter().map(|p| p.inputs).sum()
    }

    /// p, the number of outputs.
    pub fn p(&self) -> usize {
        self.players[0].q.nrows()
    }

    /// Offset of each player's inputs within u_t (player order).
    pub fn input_offsets(&self) -> Vec<usize> {
        input_offsets(self.players.iter().map(|p| p.inputs))
    }

    /// The cost part of the game, shared by the data-driven solver and the oracle.
    pub fn costs(&self) -> Costs<'_> {
        Costs {
            players: &self.players,
        }
    }
}

/// Borrowed view of the players' costs (what `backward` and `oracle` need besides dynamics).
#[derive(Clone, Copy, Debug)]
pub struct Costs<'a> {
    /// The players, in order.
    pub players: &'a [Player],
}

impl Costs<'_> {
    /// Σ m_i.
    pub fn m(&self) -> usize {
        self.players.iter().map(|p| p.inputs).sum()
    }

    /// Offset of each player's inputs within u_t.
    pub fn input_offsets(&self) -> Vec<usize> {
        input_offsets(self.players.iter().map(|p| p.inputs))
    }

    /// The first player whose per-stage reference covers fewer than `horizon` stages, as
    /// (player, stages it covers); `None` when every reference reaches the horizon.
    pub fn short_reference(&self, horizon: usize) -> Option<(usize, usize)> {
        self.players.iter().enumerate().find_map(|(i, p)| {
            p.reference
                .stages()
                .filter(|&stages| stages < horizon)
                .map(|stages| (i, stages))
        })
    }

    /// The first player whose reference varies with the stage; `None` when all are constant.
    pub fn varying_reference(&self) -> Option<usize> {
        self.players
            .iter()
            .position(|p| p.reference.constant().is_none())
    }

    /// True when every reference is constant.
    pub fn constant_references(&self) -> bool {
        self.varying_reference().is_none()
    }
}

/// Offset of each player's inputs within u_t, from the players' input counts m_i in order:
/// (0, m_1, m_1 + m_2, …).
pub fn input_offsets(inputs: impl IntoIterator<Item = usize>) -> Vec<usize> {
    let mut acc = 0;
    inputs
        .into_iter()
        .map(|s| {
            let o = acc;
            acc += s;
            o
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn player(inputs: usize, reference: Reference) -> Player {
        Player {
            name: String::new(),
            inputs,
            q: Mat::identity(1, 1),
            r: vec![Mat::identity(1, 1)],
            discount: 1.0,
            reference,
            objective: Objective::Minimize,
        }
    }

    #[test]
    fn offsets_follow_the_players_input_counts() {
        assert_eq!(input_offsets([2, 1, 3]), vec![0, 2, 3]);
        assert_eq!(input_offsets([]), Vec::<usize>::new());
        let players = [
            player(2, Reference::Constant(Col::zeros(1))),
            player(1, Reference::Constant(Col::zeros(1))),
        ];
        assert_eq!(Costs { players: &players }.input_offsets(), vec![0, 2]);
    }

    #[test]
    fn short_reference_names_the_first_player_that_ends_before_the_horizon() {
        let players = [
            player(1, Reference::Constant(Col::zeros(1))),
            player(1, Reference::PerStage(Mat::zeros(1, 5))),
            player(1, Reference::PerStage(Mat::zeros(1, 3))),
        ];
        let costs = Costs { players: &players };
        assert_eq!(costs.short_reference(3), None);
        assert_eq!(costs.short_reference(4), Some((2, 3)));
        assert_eq!(costs.short_reference(6), Some((1, 5)));
        assert_eq!(costs.varying_reference(), Some(1));
        assert!(!costs.constant_references());
        assert_eq!(
            Costs {
                players: &players[..1]
            }
            .varying_reference(),
            None
        );
    }
}
