//! Receding-horizon play with one horizon per player (Theorem 4).

use ddgame_game::{mat_to_rows, Costs, Rows};
use ddgame_hankel::Predictors;
use faer::{Col, ColRef, Mat};
use serde::{Deserialize, Serialize};

use crate::closed_loop::closed_loop;
use crate::gains::window_gains;
use crate::window::WindowDynamics;
use crate::HorizonError;

/// Inputs and outputs of a closed loop, one row per step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// u_1 … u_M, one row each.
    pub u: Rows,
    /// y_1 … y_M, one row each.
    pub y: Rows,
}

/// The result of [`play`] (interface.md names first).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Play {
    /// T_i per player.
    pub horizons: Vec<usize>,
    /// J̃^i per player (`null` when not finite).
    pub closed_loop_cost: Vec<Option<f64>>,
    /// The inputs and outputs played (cut short where a divergent loop left the f64 range).
    pub trajectory: Trajectory,
    /// The gains played: player i's rows are K^i_1(T_i), L^i_1(T_i).
    pub k: Rows,
    /// The constant part played.
    pub l: Vec<f64>,
    /// Spectral radius of the closed loop on B_{T_ini}.
    pub spectral_radius: f64,
    /// True when that radius is ≥ 1.
    pub divergent: bool,
}

/// The mixed strategy of Theorem 4: player i's rows of K_1(T_i), L_1(T_i).
fn mixed_gains(
    pred: &Predictors,
    costs: Costs<'_>,
    horizons: &[usize],
    max_condition: f64,
) -> Result<(Mat<f64>, Col<f64>), HorizonError> {
    if horizons.len() != costs.players.len() {
        return Err(HorizonError::Argument(format!(
            "horizons: {} given, one per player ({}) needed",
            horizons.len(),
            costs.players.len()
        )));
    }
    let t_max = horizons.iter().copied().max().unwrap_or(0);
    if horizons.contains(&0) || t_max > pred.t_max() {
        return Err(HorizonError::Argument(format!(
            "horizons: each must be between 1 and {}",
            pred.t_max()
        )));
    }
    let gains = window_gains(pred, costs, t_max, max_condition)?;
    let offsets = costs.input_offsets();
    let m = pred.m();
    let mut k = Mat::<f64>::zeros(m, pred.window_len());
    let mut l = Col::<f64>::zeros(m);
    for (i, pl) in costs.players.iter().enumerate() {
        let (o, t) = (offsets[i], horizons[i]);
        k.get_mut(o..o + pl.inputs, ..)
            .copy_from(gains.k(t).get(o..o + pl.inputs, ..));
        l.get_mut(o..o + pl.inputs)
            .copy_from(gains.l(t).get(o..o + pl.inputs));
    }
    Ok((k, l))
}

/// `steps` steps of receding-horizon play from the window `z0`, player i watching `horizons[i]`
/// steps, outputs from the data-driven one-step predictor G_1.
pub fn play(
    pred: &Predictors,
    costs: Costs<'_>,
    z0: ColRef<'_, f64>,
    horizons: &[usize],
    steps: usize,
    max_condition: f64,
) -> Result<Play, HorizonError> {
    let (k, l) = mixed_gains(pred, costs, horizons, max_condition)?;
    let w = WindowDynamics::new(pred);
    let (cl, traj) = closed_loop(&w, costs, k.as_ref(), l.as_ref(), z0, steps, true);
    let (u, y) = traj.expect("recorded");
    Ok(Play {
        horizons: horizons.to_vec(),
        closed_loop_cost: cl.cost,
        trajectory: Trajectory {
            u: mat_to_rows(u.as_ref()),
            y: mat_to_rows(y.as_ref()),
        },
        k: mat_to_rows(k.as_ref()),
        l: l.iter().copied().collect(),
        spectral_radius: cl.spectral_radius,
        divergent: cl.divergent,
    })
}

/// The receding-horizon strategy as a controller for a user's own simulation loop:
/// `let u = rh.action(); let y = plant(u); rh.observe(u, y);`.
#[derive(Clone, Debug)]
pub struct RecedingHorizon {
    window: WindowDynamics,
    k: Mat<f64>,
    l: Col<f64>,
    z: Col<f64>,
}

impl RecedingHorizon {
    /// Gains K^i_1(T_i), L^i_1(T_i) for each player, starting from the window `z0`.
    pub fn new(
        pred: &Predictors,
        costs: Costs<'_>,
        horizons: &[usize],
        z0: ColRef<'_, f64>,
    ) -> Result<RecedingHorizon, HorizonError> {
        if z0.nrows() != pred.window_len() {
            return Err(HorizonError::Argument(format!(
                "initial window has {} entries, expected {}",
                z0.nrows(),
                pred.window_len()
            )));
        }
        let (k, l) = mixed_gains(pred, costs, horizons, 1e12)?;
        Ok(RecedingHorizon {
            window: WindowDynamics::new(pred),
            k,
            l,
            z: z0.to_owned(),
        })
    }

    /// u_t = K U_0(t) + L for the current window.
    pub fn action(&self) -> Col<f64> {
        &self.k * &self.z + &self.l
    }

    /// Appends the applied input and the measured output to the window.
    pub fn observe(&mut self, u: ColRef<'_, f64>, y: ColRef<'_, f64>) {
        self.window.shift(&mut self.z, u, y);
    }

    /// One step against the data-driven predictor instead of a plant: returns (u_t, ŷ_t).
    pub fn step_predicted(&mut self) -> (Col<f64>, Col<f64>) {
        let u = self.action();
        let y = self.window.output(self.z.as_ref(), u.as_ref());
        self.observe(u.as_ref(), y.as_ref());
        (u, y)
    }

    /// The current window U_0(t).
    pub fn window(&self) -> ColRef<'_, f64> {
        self.z.as_ref()
    }

    /// The gains played (all players stacked).
    pub fn gains(&self) -> (&Mat<f64>, &Col<f64>) {
        (&self.k, &self.l)
    }
}
