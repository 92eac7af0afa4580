//! Closed-loop play on the data-driven one-step predictor, and its costs (interface.md).

use ddgame_game::Costs;
use faer::{Col, ColRef, Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::window::WindowDynamics;

/// The outcome of M steps of u_k = K U_0(k) + L, y_k = G_1 col(U_0(k), u_k).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoop {
    /// J̃^i = ½ Σ_{k=1}^{M} δ_i^{k−1} [(y_k − l^i)ᵀ Q^i (y_k − l^i) + Σ_j (u^j_k)ᵀ R^{ij} u^j_k];
    /// `None` where it is not a finite number.
    pub cost: Vec<Option<f64>>,
    /// Spectral radius of the closed-loop window dynamics F + E K on B_{T_ini}.
    pub spectral_radius: f64,
    /// True when that radius is ≥ 1: the closed loop diverges.
    pub divergent: bool,
    /// Steps simulated: fewer than asked when the costs overflowed (without recording) or the
    /// inputs or outputs left the floating-point range.
    pub steps: usize,
}

/// A recorded closed loop: inputs (steps × m) and outputs (steps × p).
pub type InputsOutputs = (Mat<f64>, Mat<f64>);

/// Simulates `steps` steps from the window `z0` with the stacked gains (K, L), all players
/// together (rows in player order), and returns the costs; with `record`, also the inputs
/// (steps × m) and outputs (steps × p), cut at the last finite step. Cost: O(steps · d_0 (m + p)) plus one d_0 × d_0
/// eigenvalue problem.
pub fn closed_loop(
    w: &WindowDynamics,
    costs: Costs<'_>,
    k: MatRef<'_, f64>,
    l: ColRef<'_, f64>,
    z0: ColRef<'_, f64>,
    steps: usize,
    record: bool,
) -> (ClosedLoop, Option<InputsOutputs>) {
    let (m, p) = (w.m, w.p);
    let offsets = costs.input_offsets();
    let n = costs.players.len();
    let mut z = z0.to_owned();
    let mut acc = vec![0.0; n];
    let mut disc = vec![1.0; n];
    let mut traj = record.then(|| (Mat::<f64>::zeros(steps, m), Mat::<f64>::zeros(steps, p)));
    let mut u = Col::<f64>::zeros(m);
    let mut y = Col::<f64>::zeros(p);
    let mut done = 0;
    for step in 0..steps {
        for r in 0..m {
            u[r] = l[r] + (0..z.nrows()).map(|c| k[(r, c)] * z[c]).sum::<f64>();
        }
        for r in 0..p {
            y[r] = (0..z.nrows()).map(|c| w.g_z[(r, c)] * z[c]).sum::<f64>()
                + (0..m).map(|c| w.g_u[(r, c)] * u[c]).sum::<f64>();
        }
        // A closed loop that has left the floating-point range has no more steps to show.
        if !(u.iter().all(|x| x.is_finite()) && y.iter().all(|x| x.is_finite())) {
            acc.iter_mut().for_each(|c| *c = f64::INFINITY);
            break;
        }
        for (i, pl) in costs.players.iter().enumerate() {
            let lref = pl.reference.constant().expect("constant reference");
            let mut stage = 0.0;
            for a in 0..p {
                for b in 0..p {
                    stage += (y[a] - lref[a]) * pl.q[(a, b)] * (y[b] - lref[b]);
                }
            }
            for (j, rij) in pl.r.iter().enumerate() {
                let o = offsets[j];
                for a in 0..rij.nrows() {
                    for b in 0..rij.ncols() {
                        stage += u[o + a] * rij[(a, b)] * u[o + b];
                    }
                }
            }
            acc[i] += 0.5 * disc[i] * stage;
            disc[i] *= pl.discount;
        }
        if let Some((tu, ty)) = traj.as_mut() {
            tu.row_mut(step).copy_from(u.transpose());
            ty.row_mut(step).copy_from(y.transpose());
        }
        w.shift(&mut z, u.as_ref(), y.as_ref());
        done = step + 1;
        if !acc.iter().all(|c| c.is_finite()) && !record {
            break;
        }
    }
    let traj = traj.map(|(tu, ty)| (tu.get(..done, ..).to_owned(), ty.get(..done, ..).to_owned()));
    let rho = spectral_radius(w, k);
    let result = ClosedLoop {
        cost: acc.iter().map(|&c| c.is_finite().then_some(c)).collect(),
        spectral_radius: rho,
        // A NaN radius (failed eigenvalues) counts as divergent too.
        divergent: rho.is_nan() || rho >= 1.0,
        steps: done,
    };
    (result, traj)
}

/// ρ(Uᵀ (F + E K) U): the closed loop restricted to B_{T_ini}, which it leaves invariant.
fn spectral_radius(w: &WindowDynamics, k: MatRef<'_, f64>) -> f64 {
    let a_cl = &w.f + &w.e * k;
    let restricted = w.basis.transpose() * (&a_cl * &w.basis);
    if restricted.nrows() == 0 {
        return 0.0;
    }
    match restricted.eigenvalues() {
        Ok(ev) => ev.iter().map(|z| z.norm()).fold(0.0, f64::max),
        Err(_) => f64::NAN,
    }
}
