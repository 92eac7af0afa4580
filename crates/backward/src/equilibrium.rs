//! The equilibrium of one T-stage game as plain serde data (interface.md layout).

use ddgame_game::{mat_to_rows, Rows};
use faer::{Col, ColRef, Mat, MatRef};
use serde::{Deserialize, Serialize};

/// K_t and L_t of one stage, all players stacked in player order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageGains {
    /// t, 1-based.
    pub stage: usize,
    /// K_t: m × d_{t−1}, columns acting on U_{t−1} = col(u_ini, y_ini, u_1, …, u_{t−1}).
    pub k: Rows,
    /// L_t: m entries.
    pub l: Vec<f64>,
}

/// V^i_1(U_0) = ½ U_0ᵀ P^i_1 U_0 + (S^i_1)ᵀ U_0 + w^i_1 of one player (Theorem 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlayerValue {
    /// P^i_1 (d_0 × d_0, symmetric).
    pub p: Rows,
    /// S^i_1 (d_0 entries).
    pub s: Vec<f64>,
    /// w^i_1.
    pub w: f64,
}

/// The feedback Nash equilibrium of a T-stage game (Algorithm 1's output).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Equilibrium {
    /// T, the number of stages.
    pub horizon: usize,
    /// K_t, L_t for t = 1..T.
    pub stages: Vec<StageGains>,
    /// J^{i*} at the given initial data, one per player.
    pub cost: Vec<f64>,
    /// P^i_1, S^i_1, w^i_1 per player.
    pub value: Vec<PlayerValue>,
    /// Largest condition number κ₁(H̃_t) met over the stages.
    pub max_condition: f64,
}

impl Equilibrium {
    /// The strategy at stage `t` (1-based): u_t = K_t U_{t−1} + L_t for U_{t−1} of length d_{t−1}.
    pub fn action(&self, t: usize, history: ColRef<'_, f64>) -> Col<f64> {
        let s = &self.stages[t - 1];
        Col::from_fn(s.l.len(), |i| {
            s.l[i]
                + s.k[i]
                    .iter()
                    .zip(history.iter())
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
        })
    }

    /// K_t as a matrix.
    pub fn k(&self, t: usize) -> Mat<f64> {
        let k = &self.stages[t - 1].k;
        let cols = k.first().map(Vec::len).unwrap_or(0);
        Mat::from_fn(k.len(), cols, |i, j| k[i][j])
    }

    /// L_t as a column.
    pub fn l(&self, t: usize) -> Col<f64> {
        let l = &self.stages[t - 1].l;
        Col::from_fn(l.len(), |i| l[i])
    }
}

pub(crate) fn stage(t: usize, k: MatRef<'_, f64>, l: ColRef<'_, f64>) -> StageGains {
    StageGains {
        stage: t,
        k: mat_to_rows(k),
        l: l.iter().copied().collect(),
    }
}
