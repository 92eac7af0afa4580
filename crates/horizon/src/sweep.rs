//! Algorithm 2: the sweep over horizons, its convergence test and the closed-loop costs.

use ddgame_backward::SolverSettings;
use ddgame_game::{mat_to_rows, Costs, Rows};
use ddgame_hankel::Predictors;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::{ColRef, Mat, MatRef, Par};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::closed_loop::{closed_loops, LANES};
use crate::gains::{backward_gains, window_gains, FirstStageGains};
use crate::window::WindowDynamics;
use crate::HorizonError;

/// How the first-stage gains of every horizon are computed (both give the same numbers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// One pass of the window recursion for all horizons (design notes §4).
    #[default]
    Window,
    /// Algorithm 1 per horizon, in parallel (the paper's procedure).
    Backward,
}

/// Settings of a sweep, each with a documented default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepOptions {
    /// How the gains were computed.
    pub method: Method,
    /// Largest horizon swept (≤ T_limit).
    pub t_max: usize,
    /// ε of Algorithm 2's convergence test. Default 0.01.
    pub tol: f64,
    /// M, the closed-loop steps per horizon. Default 1000.
    pub steps: usize,
    /// Condition-number limit for H̃_t (and H̄ of the window recursion). Default 1e12.
    pub max_condition: f64,
}

impl SweepOptions {
    /// Defaults for a sweep up to `t_max`.
    pub fn new(t_max: usize) -> SweepOptions {
        SweepOptions {
            method: Method::Window,
            t_max,
            tol: 0.01,
            steps: 1000,
            max_condition: 1e12,
        }
    }
}

/// One horizon of the sweep (interface.md names first).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HorizonResult {
    /// T.
    pub horizon: usize,
    /// K_1(T) (m × T_ini(m + p)), all players stacked.
    pub k1: Rows,
    /// L_1(T).
    pub l1: Vec<f64>,
    /// J̃^i(T) per player (`null` when not finite).
    pub closed_loop_cost: Vec<Option<f64>>,
    /// Spectral radius of the closed loop on B_{T_ini}.
    pub spectral_radius: f64,
    /// True when that radius is ≥ 1.
    pub divergent: bool,
    /// max_i ‖K^i_1(T) − K^i_1(T+1)‖₂ (`null` at the last horizon).
    pub change: Option<f64>,
}

/// A whole sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// T = 1..T_max.
    pub horizons: Vec<HorizonResult>,
    /// The first T with max_i ‖K^i_1(T) − K^i_1(T+1)‖₂ ≤ ε, or `null`.
    pub selected_horizon: Option<usize>,
    /// The first T from which every later change within the sweep stays ≤ ε, or `null`.
    /// It differs from `selected_horizon` when the change dips below ε and rises again: a
    /// spurious early stop of Algorithm 2, which the message then points out.
    pub settled_horizon: Option<usize>,
    /// How the gains were computed.
    pub method: Method,
    /// ε of the convergence test.
    pub tol: f64,
    /// M, the closed-loop steps.
    pub steps: usize,
    /// A sentence on the outcome: where it converged, or that it did not.
    pub message: String,
}

/// Runs Algorithm 2 for T = 1..`opts.t_max` from the initial window `z0`.
///
/// The gains come from `opts.method`; the closed-loop costs of the horizons run in parallel.
/// `progress` is called once per horizon solved by the backward method.
pub fn sweep(
    pred: &Predictors,
    costs: Costs<'_>,
    z0: ColRef<'_, f64>,
    opts: &SweepOptions,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<Sweep, HorizonError> {
    if !(opts.tol.is_finite() && opts.tol > 0.0) {
        return Err(HorizonError::Argument(format!(
            "tol {}: must be a finite number > 0",
            opts.tol
        )));
    }
    if opts.t_max == 0 || opts.t_max > pred.t_max() {
        return Err(HorizonError::Argument(format!(
            "t-max {}: must be between 1 and {}",
            opts.t_max,
            pred.t_max()
        )));
    }
    let gains = match opts.method {
        Method::Window => window_gains(pred, costs, opts.t_max, opts.max_condition)?,
        Method::Backward => backward_gains(
            pred,
            costs,
            opts.t_max,
            SolverSettings {
                max_condition: opts.max_condition,
                ..Default::default()
            },
            progress,
        )?,
    };
    let w = WindowDynamics::new(pred);
    let offsets = costs.input_offsets();
    // In parallel, LANES horizons at a time: their closed loops side by side, and each one's
    // step of the convergence test.
    let horizons: Vec<HorizonResult> = (0..opts.t_max)
        .into_par_iter()
        .step_by(LANES)
        .flat_map_iter(|start| {
            let idxs = start..(start + LANES).min(opts.t_max);
            let batch: Vec<_> = idxs
                .clone()
                .map(|idx| (gains.k(idx + 1), gains.l(idx + 1)))
                .collect();
            let loops = closed_loops(&w, costs, &batch, z0, opts.steps);
            idxs.zip(loops)
                .map(|(idx, cl)| HorizonResult {
                    horizon: idx + 1,
                    k1: mat_to_rows(gains.k(idx + 1)),
                    l1: gains.l(idx + 1).iter().copied().collect(),
                    closed_loop_cost: cl.cost,
                    spectral_radius: cl.spectral_radius,
                    divergent: cl.divergent,
                    change: (idx + 1 < opts.t_max).then(|| change(&gains, costs, &offsets, idx)),
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let changes: Vec<f64> = horizons.iter().filter_map(|h| h.change).collect();
    let selected = changes.iter().position(|&c| c <= opts.tol).map(|i| i + 1);
    let settled = match changes.iter().rposition(|&c| c.is_nan() || c > opts.tol) {
        Some(last_above) if last_above + 1 < changes.len() => Some(last_above + 2),
        Some(_) => None,
        None => (!changes.is_empty()).then_some(1),
    };
    let mut message = match selected {
        Some(t) => format!(
            "converged at T = {t}: max_i ‖K^i_1(T) − K^i_1(T+1)‖₂ = {:.3e} ≤ ε = {}",
            changes[t - 1],
            opts.tol
        ),
        None => match changes.iter().rev().find(|c| !c.is_nan()) {
            Some(last) => format!(
                "not converged: the sweep reached T_max = {} with max_i ‖K^i_1(T) − K^i_1(T+1)‖₂ still above ε = {} (last {last:.3e})",
                opts.t_max, opts.tol
            ),
            None => format!(
                "not converged: T_max = {} leaves no two horizons to compare (the test needs T_max ≥ 2)",
                opts.t_max
            ),
        },
    };
    if let (Some(t), Some(u)) = (selected, settled) {
        if u != t {
            message.push_str(&format!(
                "; the change rises above ε again after T = {t} and stays below it only from T = {u} on"
            ));
        }
    } else if let (Some(t), None) = (selected, settled) {
        message.push_str(&format!(
            "; the change rises above ε again after T = {t} and is above it at T_max"
        ));
    }
    Ok(Sweep {
        horizons,
        selected_horizon: selected,
        settled_horizon: settled,
        method: opts.method,
        tol: opts.tol,
        steps: opts.steps,
        message,
    })
}

/// max_i ‖K^i_1(T) − K^i_1(T+1)‖₂ at T = idx + 1 (spectral norm of each player's rows).
/// `offsets`: where each player's rows start.
fn change(g: &FirstStageGains, costs: Costs<'_>, offsets: &[usize], idx: usize) -> f64 {
    let diff: Mat<f64> = g.k(idx + 1) - g.k(idx + 2);
    costs
        .players
        .iter()
        .enumerate()
        .map(|(i, pl)| spectral_norm(diff.get(offsets[i]..offsets[i] + pl.inputs, ..)))
        .fold(0.0, f64::max)
}

/// ‖a‖₂ through the pinv crate's singular values on one thread (`a` is m_i × d_0, and the
/// horizons already run side by side on the workers); NaN where they fail.
fn spectral_norm(a: MatRef<'_, f64>) -> f64 {
    let (rows, cols) = a.shape();
    let mut s = vec![0.0; rows.min(cols)];
    let mut mem = MemBuffer::new(ddgame_pinv::singular_values_scratch(rows, cols, Par::Seq));
    match ddgame_pinv::singular_values_into(a, &mut s, Par::Seq, MemStack::new(&mut mem)) {
        Ok(()) => s.first().copied().unwrap_or(f64::NAN),
        Err(_) => f64::NAN,
    }
}
