//! Closed-loop play on the data-driven one-step predictor, and its costs (interface.md).

use ddgame_game::Costs;
use faer::{ColRef, Mat, MatRef};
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

/// Steps simulated before their costs are added up (a buffer of CHUNK·(m + p) entries).
const CHUNK: usize = 256;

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
    let d0 = z0.nrows();
    // Row-major copies of the small matrices, so that the products of every step run over
    // contiguous memory (the same sums in the same order as indexing entry by entry).
    let rows = |a: MatRef<'_, f64>| -> Vec<f64> {
        (0..a.nrows())
            .flat_map(|r| (0..a.ncols()).map(move |c| a[(r, c)]))
            .collect()
    };
    // y_k = G_z z + G_u (K z + L) = (G_z + G_u K) z + G_u L: with the closed-loop output map
    // the outputs of a step no longer wait for its inputs.
    let (kr, ayr) = (rows(k), rows((&w.g_z + &w.g_u * k).as_ref()));
    let by: Vec<f64> = (0..p)
        .map(|r| (0..m).map(|c| w.g_u[(r, c)] * l[c]).sum())
        .collect();
    let qs: Vec<Vec<f64>> = costs.players.iter().map(|pl| rows(pl.q.as_ref())).collect();
    let rs: Vec<Vec<Vec<f64>>> = costs
        .players
        .iter()
        .map(|pl| pl.r.iter().map(|rij| rows(rij.as_ref())).collect())
        .collect();
    let refs: Vec<Vec<f64>> = costs
        .players
        .iter()
        .map(|pl| {
            let lref = pl.reference.constant().expect("constant reference");
            (0..p).map(|a| lref[a]).collect()
        })
        .collect();
    let lv: Vec<f64> = (0..m).map(|r| l[r]).collect();
    let inputs: Vec<usize> = costs.players.iter().map(|pl| pl.inputs).collect();
    let discounts: Vec<f64> = costs.players.iter().map(|pl| pl.discount).collect();
    let mut e = vec![0.0; p];
    let mut z: Vec<f64> = (0..d0).map(|c| z0[c]).collect();
    let mut acc = vec![0.0; n];
    let mut disc = vec![1.0; n];
    let mut traj = record.then(|| (Mat::<f64>::zeros(steps, m), Mat::<f64>::zeros(steps, p)));
    // Two passes per chunk of steps: first the recursion itself (u and y of each step wait only
    // for the window), then the costs of the chunk's steps, which nothing waits for. The chunk
    // keeps the buffer small for any M.
    let width = m + p;
    let mut chunk = vec![0.0; CHUNK * width];
    let mut done = 0;
    let (mut left_range, mut costs_overflowed) = (false, false);
    while done < steps && !left_range && !costs_overflowed {
        let len = CHUNK.min(steps - done);
        let mut simulated = 0;
        for uy in chunk.chunks_exact_mut(width).take(len) {
            let (u, y) = uy.split_at_mut(m);
            for (r, u) in u.iter_mut().enumerate() {
                *u = lv[r] + dot(&kr[r * d0..(r + 1) * d0], &z);
            }
            for (r, y) in y.iter_mut().enumerate() {
                *y = by[r] + dot(&ayr[r * d0..(r + 1) * d0], &z);
            }
            // A closed loop that has left the floating-point range has no more steps to show.
            if !uy.iter().all(|x| x.is_finite()) {
                left_range = true;
                break;
            }
            let (u, y) = uy.split_at(m);
            w.shift_slice(&mut z, u, y);
            simulated += 1;
        }
        for (k, uy) in chunk.chunks_exact(width).take(simulated).enumerate() {
            let (u, y) = uy.split_at(m);
            for i in 0..n {
                for (ea, (ya, la)) in e.iter_mut().zip(y.iter().zip(&refs[i])) {
                    *ea = ya - la;
                }
                let q = &qs[i];
                let mut stage = 0.0;
                for a in 0..p {
                    for b in 0..p {
                        stage += e[a] * q[a * p + b] * e[b];
                    }
                }
                for (j, rij) in rs[i].iter().enumerate() {
                    let (o, mj) = (offsets[j], inputs[j]);
                    for a in 0..mj {
                        for b in 0..mj {
                            stage += u[o + a] * rij[a * mj + b] * u[o + b];
                        }
                    }
                }
                acc[i] += 0.5 * disc[i] * stage;
                disc[i] *= discounts[i];
            }
            if let Some((tu, ty)) = traj.as_mut() {
                for (r, &x) in u.iter().enumerate() {
                    tu[(done + k, r)] = x;
                }
                for (r, &x) in y.iter().enumerate() {
                    ty[(done + k, r)] = x;
                }
            }
            if !record && !acc.iter().all(|c| c.is_finite()) {
                // The costs overflowed: further steps cannot change them.
                costs_overflowed = true;
                simulated = k + 1;
                break;
            }
        }
        done += simulated;
    }
    if left_range && !costs_overflowed {
        acc.iter_mut().for_each(|c| *c = f64::INFINITY);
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

/// Σ a_k b_k in order (as `Iterator::sum` adds them).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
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
