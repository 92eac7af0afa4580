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
    // the outputs of a step no longer wait for its inputs, and [u_k; y_k] = C z_k + c with
    // C = [K; G_z + G_u K], c = [L; G_u L].
    let a_y = &w.g_z + &w.g_u * k;
    let map = StepMap {
        columns: (0..d0)
            .flat_map(|j| {
                let a_y = &a_y;
                (0..m)
                    .map(move |r| k[(r, j)])
                    .chain((0..p).map(move |r| a_y[(r, j)]))
            })
            .collect(),
        offset: (0..m)
            .map(|r| l[r])
            .chain((0..p).map(|r| (0..m).map(|c| w.g_u[(r, c)] * l[c]).sum()))
            .collect(),
    };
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
    let inputs: Vec<usize> = costs.players.iter().map(|pl| pl.inputs).collect();
    let discounts: Vec<f64> = costs.players.iter().map(|pl| pl.discount).collect();
    let mut z: Vec<f64> = (0..d0).map(|c| z0[c]).collect();
    let mut acc = vec![0.0; n];
    let mut disc = vec![1.0; n];
    let mut traj = record.then(|| (Mat::<f64>::zeros(steps, m), Mat::<f64>::zeros(steps, p)));
    // Two passes per chunk of steps: first the recursion itself (u and y of each step wait only
    // for the window), then the stage costs of all the chunk's steps at once, term by term
    // across steps (each step's sum in the same order as before, but vectorized over steps),
    // and last the discounted running sums. The chunk keeps the buffers small for any M.
    // `vars[v]` holds variable v of [u; y] for each step of the chunk, `e[a]` output a − l^i_a.
    let mut vars = vec![[0.0; CHUNK]; m + p];
    let mut e = vec![[0.0; CHUNK]; p];
    let mut stage = vec![[0.0; CHUNK]; n];
    let mut uy = vec![0.0; m + p];
    let mut done = 0;
    let (mut left_range, mut costs_overflowed) = (false, false);
    while done < steps && !left_range && !costs_overflowed {
        let len = CHUNK.min(steps - done);
        let mut simulated = 0;
        for k in 0..len {
            map.apply(&z, &mut uy);
            // A closed loop that has left the floating-point range has no more steps to show.
            if !uy.iter().all(|x| x.is_finite()) {
                left_range = true;
                break;
            }
            for (v, &x) in vars.iter_mut().zip(&uy) {
                v[k] = x;
            }
            let (u, y) = uy.split_at(m);
            w.shift_slice(&mut z, u, y);
            simulated += 1;
        }
        let (us, ys) = vars.split_at(m);
        for (i, st) in stage.iter_mut().enumerate() {
            let st = &mut st[..simulated];
            st.fill(0.0);
            for (ea, (ya, la)) in e.iter_mut().zip(ys.iter().zip(&refs[i])) {
                for (ek, yk) in ea.iter_mut().zip(&ya[..simulated]) {
                    *ek = yk - la;
                }
            }
            let q = &qs[i];
            for a in 0..p {
                for b in 0..p {
                    let (ea, eb, qab) = (&e[a][..simulated], &e[b][..simulated], q[a * p + b]);
                    for ((s, x), y) in st.iter_mut().zip(ea).zip(eb) {
                        *s += x * qab * y;
                    }
                }
            }
            for (j, rij) in rs[i].iter().enumerate() {
                let (o, mj) = (offsets[j], inputs[j]);
                for a in 0..mj {
                    for b in 0..mj {
                        let (ua, ub) = (&us[o + a][..simulated], &us[o + b][..simulated]);
                        let rab = rij[a * mj + b];
                        for ((s, x), y) in st.iter_mut().zip(ua).zip(ub) {
                            *s += x * rab * y;
                        }
                    }
                }
            }
        }
        for k in 0..simulated {
            for i in 0..n {
                acc[i] += 0.5 * disc[i] * stage[i][k];
                disc[i] *= discounts[i];
            }
            if let Some((tu, ty)) = traj.as_mut() {
                for r in 0..m {
                    tu[(done + k, r)] = us[r][k];
                }
                for r in 0..p {
                    ty[(done + k, r)] = ys[r][k];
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

/// [u_k; y_k] = C z_k + c, with C (m + p) × d_0 kept column by column.
struct StepMap {
    columns: Vec<f64>,
    offset: Vec<f64>,
}

impl StepMap {
    /// out = C z + c, each entry c_r + Σ_j C_rj z_j with the sum in order of j (as a dot
    /// product of row r would add it), all rows at once. For the small widths of real games
    /// the width is a constant in the loop, so that the rows live in registers.
    #[inline]
    fn apply(&self, z: &[f64], out: &mut [f64]) {
        match out.len() {
            2 => self.apply_width::<2>(z, out),
            3 => self.apply_width::<3>(z, out),
            4 => self.apply_width::<4>(z, out),
            5 => self.apply_width::<5>(z, out),
            6 => self.apply_width::<6>(z, out),
            7 => self.apply_width::<7>(z, out),
            8 => self.apply_width::<8>(z, out),
            _ => self.accumulate(z, out),
        }
    }

    #[inline(always)]
    fn apply_width<const W: usize>(&self, z: &[f64], out: &mut [f64]) {
        let mut acc = [0.0; W];
        self.accumulate(z, &mut acc);
        out.copy_from_slice(&acc);
    }

    /// acc = C z + c for acc of any width (its entries are overwritten).
    #[inline(always)]
    fn accumulate(&self, z: &[f64], acc: &mut [f64]) {
        acc.fill(0.0);
        for (zj, cj) in z.iter().zip(self.columns.chunks_exact(acc.len())) {
            for (a, c) in acc.iter_mut().zip(cj) {
                *a += c * zj;
            }
        }
        for (a, c) in acc.iter_mut().zip(&self.offset) {
            *a += c;
        }
    }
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

#[cfg(test)]
mod tests {
    use super::StepMap;

    /// Every width, the constant ones and the general one, adds each row in the order of a
    /// dot product of that row: the results agree to the bit.
    #[test]
    fn step_map_adds_like_a_dot_product_per_row() {
        let d0 = 11;
        for width in 1..=12 {
            let entry = |r: usize, j: usize| ((r * 31 + j * 17) % 23) as f64 / 7.0 - 1.3;
            let map = StepMap {
                columns: (0..d0)
                    .flat_map(|j| (0..width).map(move |r| entry(r, j)))
                    .collect(),
                offset: (0..width).map(|r| 0.1 * r as f64 - 0.35).collect(),
            };
            let z: Vec<f64> = (0..d0).map(|j| (j as f64 * 0.77).sin() * 1e3).collect();
            let mut out = vec![f64::NAN; width];
            map.apply(&z, &mut out);
            for (r, o) in out.iter().enumerate() {
                let dot: f64 = (0..d0).map(|j| entry(r, j) * z[j]).sum();
                assert_eq!(
                    o.to_bits(),
                    (map.offset[r] + dot).to_bits(),
                    "width {width}, row {r}"
                );
            }
        }
    }
}
