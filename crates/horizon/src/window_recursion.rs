//! The coupled recursion of design notes §3 on the window dynamics, written for their structure.
//!
//! F and E of [`WindowDynamics`] are mostly zeros and ones: F shifts the window by one step
//! and only its last p rows (G_z) are dense, E is zero but for the identity in the newest input
//! block and G_u in the newest output block. With I the q = m + p indices of those two blocks,
//! J the n × q matrix that places rows at I, and S the shift (F with its rows at I zeroed):
//!
//!   F = S + J F̂,  E = J Ê,  F̂ = [0; G_z],  Ê = [I_m; G_u],
//!   A_cl = F + E K̄ = S + J W,  W = [K̄; C_cl]  (C_cl = G_z + G_u K̄),
//!
//! so the general recursion's P̄F, P̄A_cl and A_clᵀP̄A_cl (O(n²(m + n)) each) reduce to copies
//! of shifted blocks of P̄ and products with the q × n matrix W:
//!
//!   P̄^i ← δ_i SᵀP̄^iS + Y W + WᵀYᵀ,  Y = δ_i SᵀP̄^i J + ½ Wᵀ M^i,
//!   M^i = blockdiag(R^i, Q^i) + δ_i P̄^i[I, I],
//!
//! which is C_clᵀQ^iC_cl + K̄ᵀR^iK̄ + δ_i A_clᵀP̄^iA_cl with Q^i and R^i symmetrized, as the
//! general recursion's symmetrized update has them. The numbers are those of
//! `ddgame_oracle::Recursion` on (F, E, G_z, G_u) up to rounding.

use ddgame_game::Costs;
use ddgame_oracle::OracleError;
use ddgame_pinv::StageInverse;
use faer::reborrow::*;
use faer::{Col, ColMut, ColRef, Mat, MatRef};

use crate::error::HorizonError;
use crate::window::WindowDynamics;

/// One player's constant terms and value function.
struct PlayerTerms {
    inputs: usize,
    offset: usize,
    discount: f64,
    /// blockdiag(R^i, Q^i) with R^i = blockdiag_j R^{ij} (q × q).
    weights: Mat<f64>,
    /// l^i (p).
    reference: Col<f64>,
    /// (D_iᵀ Q^i [G_u G_z])ᵀ ((m + n) × m_i): the stage-cost part of the first-order conditions.
    stage_cols: Mat<f64>,
    /// D_iᵀ Q^{iᵀ} l^i (m_i), as the general recursion forms it (Q^i is symmetric to the
    /// validation's tolerance, not always to the bit).
    stage_rhs: Col<f64>,
    /// P̄^i, s̄^i, w̄^i of the stage after the one being computed, and the buffers of the next.
    pbar: Mat<f64>,
    pbar_next: Mat<f64>,
    sbar: Col<f64>,
    sbar_next: Col<f64>,
    wbar: f64,
}

/// The coupled recursion on the window dynamics from P̄ = 0, s̄ = 0, w̄ = 0: step T gives the
/// window gain and L̄ of the first stage of the T-stage game (design notes §4).
///
/// Cost per step, with n = T_ini(m + p) and q = m + p: N·(2n²q + nq² + O(nq)) multiply-adds
/// plus the m × m inverse, against N·n²(3n + 2m + p) for the general recursion (on the paper's
/// window, n = 8 and q = 4: about 1700 against 4600); the O(n²) loops run over contiguous
/// columns. Allocates nothing.
pub struct WindowRecursion {
    n: usize,
    m: usize,
    max_condition: f64,
    /// I: the newest input block, then the newest output block.
    dense: Vec<usize>,
    /// The ones of S, as two diagonal runs.
    shift: Shift,
    /// For each column c of S, the row r with S[r, c] = 1, if any.
    row_of_col: Vec<Option<usize>>,
    /// G_zᵀ (n × p).
    g_zt: Mat<f64>,
    /// Ê = [I_m; G_u] (q × m).
    e_hat: Mat<f64>,
    players: Vec<PlayerTerms>,
    /// Wᵀ = [K̄ᵀ C_clᵀ] (n × q) of the last step: columns are what the updates combine.
    wt: Mat<f64>,
    /// L̄ of the last step.
    l: Col<f64>,
    // Scratch.
    /// H̄ (m × m), and Ḡᵀ (n × m) with ḡ (m) of H̄ u = −Ḡ x + ḡ.
    h: Mat<f64>,
    gbar_xt: Mat<f64>,
    gbar: Col<f64>,
    inv: StageInverse,
    /// One row of V_i = Ê_iᵀ P̄^i[I, :] (n), and its entries at I (q).
    v: Vec<f64>,
    v_dense: Vec<f64>,
    /// f̂ = Ê L̄ (q): f = E L̄ = J f̂.
    f_hat: Vec<f64>,
    /// M^i (q × q), Y (n × q).
    mq: Mat<f64>,
    y: Mat<f64>,
    /// P̄f + s̄ (n), and the right-hand side of the s̄ update (q).
    pf: Vec<f64>,
    rhs: Vec<f64>,
    steps: usize,
}

impl WindowRecursion {
    /// The recursion of `window` for `costs`, from P̄ = 0, s̄ = 0, w̄ = 0.
    ///
    /// # Errors
    /// [`HorizonError::VaryingReference`] for a reference that varies with the stage, and
    /// [`HorizonError::Argument`] when the players' inputs or Q^i do not fit the window's m and p.
    pub fn new(
        window: &WindowDynamics,
        costs: Costs<'_>,
        max_condition: f64,
    ) -> Result<WindowRecursion, HorizonError> {
        let (t_ini, m, p) = (window.t_ini, window.m, window.p);
        let n = window.len();
        let q = m + p;
        let um = t_ini * m;
        let dense: Vec<usize> = ((um - m)..um).chain((n - p)..n).collect();
        // (Sz)[r] = z[r + m] in the input blocks, z[r + p] in the output blocks.
        let shift = Shift([(0, m, um - m), (um, um + p, n - um - p)]);
        let mut row_of_col = vec![None; n];
        for &(row, col, len) in &shift.0 {
            for k in 0..len {
                row_of_col[col + k] = Some(row + k);
            }
        }
        // Ê = E[I, :]: E is zero off the rows at I.
        let e_hat = Mat::from_fn(q, m, |k, j| window.e[(dense[k], j)]);
        let g1 = faer::concat![[window.g_u, window.g_z]];
        let offsets = costs.input_offsets();
        if costs.m() != m {
            return Err(HorizonError::Argument(format!(
                "the players have {} inputs in all, the window m = {m}",
                costs.m()
            )));
        }
        let mut players = Vec::with_capacity(costs.players.len());
        for (i, pl) in costs.players.iter().enumerate() {
            let reference = pl
                .reference
                .constant()
                .ok_or(HorizonError::VaryingReference(i))?
                .to_owned();
            let sizes = costs.players.iter().map(|pj| (pj.inputs, pj.inputs));
            let fits = pl.q.shape() == (p, p)
                && reference.nrows() == p
                && pl.r.len() == costs.players.len()
                && pl.r.iter().map(|r| r.shape()).eq(sizes);
            if !fits {
                return Err(HorizonError::Argument(format!(
                    "players[{i}]: q, r or reference does not fit p = {p} and the players' inputs"
                )));
            }
            let (o, mi) = (offsets[i], pl.inputs);
            let mut weights = Mat::<f64>::zeros(q, q);
            for (j, rij) in pl.r.iter().enumerate() {
                let oj = offsets[j];
                weights
                    .get_mut(oj..oj + rij.nrows(), oj..oj + rij.ncols())
                    .copy_from(rij);
            }
            weights.get_mut(m.., m..).copy_from(&pl.q);
            let g_ui = window.g_u.get(.., o..o + mi);
            players.push(PlayerTerms {
                inputs: mi,
                offset: o,
                discount: pl.discount,
                weights,
                stage_cols: g1.transpose() * pl.q.transpose() * g_ui,
                stage_rhs: g_ui.transpose() * pl.q.transpose() * &reference,
                reference,
                pbar: Mat::zeros(n, n),
                pbar_next: Mat::zeros(n, n),
                sbar: Col::zeros(n),
                sbar_next: Col::zeros(n),
                wbar: 0.0,
            });
        }
        Ok(WindowRecursion {
            n,
            m,
            max_condition,
            dense,
            shift,
            row_of_col,
            g_zt: window.g_z.transpose().to_owned(),
            e_hat,
            players,
            wt: Mat::zeros(n, q),
            l: Col::zeros(m),
            h: Mat::zeros(m, m),
            gbar_xt: Mat::zeros(n, m),
            gbar: Col::zeros(m),
            inv: StageInverse::new(m),
            v: vec![0.0; n],
            v_dense: vec![0.0; q],
            f_hat: vec![0.0; q],
            mq: Mat::zeros(q, q),
            y: Mat::zeros(n, q),
            pf: vec![0.0; n],
            rhs: vec![0.0; q],
            steps: 0,
        })
    }

    /// One backward step; returns κ₁(H̄).
    ///
    /// # Errors
    /// As the general recursion's step: [`OracleError::NotConvex`] when a player's own block
    /// of H̄ is not positive definite, [`OracleError::Singular`] when κ₁(H̄) is not finite or
    /// above the limit, [`OracleError::Diverged`] when P̄ or w̄ leave the floating-point range.
    pub fn step(&mut self) -> Result<f64, OracleError> {
        self.first_order_conditions();
        let at = |steps: usize| format!("{} steps before the end", steps + 1);
        for (i, pl) in self.players.iter().enumerate() {
            let range = pl.offset..pl.offset + pl.inputs;
            if !self.inv.block_is_positive_definite(self.h.as_ref(), range) {
                return Err(OracleError::NotConvex {
                    at: at(self.steps),
                    player: i,
                });
            }
        }
        let kappa = self.inv.invert(self.h.as_ref());
        if !(kappa.is_finite() && kappa <= self.max_condition) {
            return Err(OracleError::Singular {
                at: at(self.steps),
                condition: kappa,
                limit: self.max_condition,
            });
        }
        self.gains();
        let mut finite = true;
        for i in 0..self.players.len() {
            finite &= self.update_value(i);
        }
        self.steps += 1;
        if !finite {
            return Err(OracleError::Diverged(self.steps));
        }
        Ok(kappa)
    }

    /// H̄, Ḡᵀ, ḡ. Player i's rows are D_iᵀQ^i[D C] + δ_i E_iᵀP̄^i[E F], with
    /// E_iᵀP̄^i = Ê_iᵀP̄^i[I, :] =: V_i and V_i[E F] = [V_i[:, I] Ê, V_i S + V_i[:, I] F̂];
    /// ḡ_i = D_iᵀQ^i l^i − δ_i Ê_iᵀ s̄^i[I]. Then R^{ii} joins the diagonal of H̄.
    fn first_order_conditions(&mut self) {
        let m = self.m;
        for pl in &self.players {
            let delta = pl.discount;
            for r in 0..pl.inputs {
                let row = pl.offset + r;
                let e_i = self.e_hat.col_as_slice(row);
                // V_i row r = Σ_j Ê[j, row] P̄[:, I_j] (P̄ symmetric: its columns at I).
                self.v.fill(0.0);
                for (&ej, &dj) in e_i.iter().zip(&self.dense) {
                    axpy(&mut self.v, ej, pl.pbar.col_as_slice(dj));
                }
                for (vk, &dk) in self.v_dense.iter_mut().zip(&self.dense) {
                    *vk = self.v[dk];
                }
                let stage = pl.stage_cols.col_as_slice(r);
                for (c, &sc) in stage[..m].iter().enumerate() {
                    let acc = dot(&self.v_dense, self.e_hat.col_as_slice(c));
                    self.h[(row, c)] = sc + delta * acc;
                }
                // Ḡᵀ column: stage part, then δ(F̂ᵀ V[:, I]ᵀ + Sᵀ V row).
                let gx = self.gbar_xt.col_as_slice_mut(row);
                gx.copy_from_slice(&stage[m..]);
                for (k, &vk) in self.v_dense[m..].iter().enumerate() {
                    axpy(gx, delta * vk, self.g_zt.col_as_slice(k));
                }
                self.shift.add(gx, delta, &self.v);
                let s_dense = self.dense.iter().map(|&dj| pl.sbar[dj]);
                let acc: f64 = e_i.iter().zip(s_dense).map(|(e, s)| e * s).sum();
                self.gbar[row] = pl.stage_rhs[r] - delta * acc;
            }
            let own = pl.offset..pl.offset + pl.inputs;
            let mut block = self.h.get_mut(own.clone(), own.clone());
            block += pl.weights.get(own.clone(), own);
        }
    }

    /// K̄ᵀ = −Ḡᵀ H̄^{-ᵀ} and C_clᵀ = G_zᵀ + K̄ᵀ G_uᵀ into Wᵀ, L̄ = H̄^{-1} ḡ, f̂ = Ê L̄.
    fn gains(&mut self) {
        let m = self.m;
        let h_inv = self.inv.inverse();
        let (mut k_t, mut c_t) = self.wt.as_mut().split_at_col_mut(m);
        for r in 0..m {
            let kr = contiguous(k_t.rb_mut().col_mut(r));
            kr.fill(0.0);
            for k in 0..m {
                axpy(kr, -h_inv[(r, k)], self.gbar_xt.col_as_slice(k));
            }
        }
        for r in 0..self.g_zt.ncols() {
            let cr = contiguous(c_t.rb_mut().col_mut(r));
            cr.copy_from_slice(self.g_zt.col_as_slice(r));
            for j in 0..m {
                axpy(cr, self.e_hat[(m + r, j)], contiguous_ref(k_t.rb().col(j)));
            }
        }
        for r in 0..m {
            self.l[r] = (0..m).map(|k| h_inv[(r, k)] * self.gbar[k]).sum();
        }
        for (r, fr) in self.f_hat.iter_mut().enumerate() {
            *fr = (0..m).map(|k| self.e_hat[(r, k)] * self.l[k]).sum();
        }
    }

    /// Player i's P̄, s̄, w̄ of the stage just solved; false when they are not finite.
    ///
    /// P̄ ← δ SᵀP̄S + Y W + WᵀYᵀ, Y = δ SᵀP̄ J + ½ Wᵀ M^i, M^i = blockdiag(R^i, Q^i) + δ P̄[I, I];
    /// s̄ ← δ Sᵀ(P̄f + s̄) + Wᵀ(δ (P̄f + s̄)[I] + [R^i L̄; Q^i e]), e = G_u L̄ − l^i;
    /// w̄ ← ½eᵀQ^ie + ½L̄ᵀR^iL̄ + δ(½fᵀP̄f + s̄ᵀf + w̄).
    fn update_value(&mut self, player: usize) -> bool {
        let (n, m) = (self.n, self.m);
        let pl = &mut self.players[player];
        let delta = pl.discount;
        let pb = &pl.pbar;
        for (k, &dk) in self.dense.iter().enumerate() {
            let mk = self.mq.col_as_slice_mut(k);
            let wk = pl.weights.col_as_slice(k);
            let pk = pb.col_as_slice(dk);
            for ((mjk, &dj), wjk) in mk.iter_mut().zip(&self.dense).zip(wk) {
                *mjk = wjk + delta * pk[dj];
            }
        }
        // Y[:, k] = ½ Σ_j Wᵀ[:, j] M[j, k] + δ (SᵀP̄)[:, I_k].
        for (k, &dk) in self.dense.iter().enumerate() {
            let yk = self.y.col_as_slice_mut(k);
            yk.fill(0.0);
            for (j, &mjk) in self.mq.col_as_slice(k).iter().enumerate() {
                axpy(yk, 0.5 * mjk, self.wt.col_as_slice(j));
            }
            self.shift.add(yk, delta, pb.col_as_slice(dk));
        }
        // x = f̂ − [0; l^i] = [L̄; e]; [R^i L̄; Q^i e] = blockdiag(R^i, Q^i) x, and xᵀ of it.
        let mut quad = 0.0;
        for (r, rhs) in self.rhs.iter_mut().enumerate() {
            let wr = pl.weights.as_ref().row(r);
            let x = |k: usize| self.f_hat[k] - if k < m { 0.0 } else { pl.reference[k - m] };
            *rhs = (0..wr.ncols()).map(|k| wr[k] * x(k)).sum();
            quad += x(r) * *rhs;
        }
        // P̄f + s̄ = P̄[:, I] f̂ + s̄; fᵀP̄f and s̄ᵀf from its entries at I.
        for (pf, s) in self.pf.iter_mut().zip(pl.sbar.iter()) {
            *pf = *s;
        }
        for (&fk, &dk) in self.f_hat.iter().zip(&self.dense) {
            axpy(&mut self.pf, fk, pb.col_as_slice(dk));
        }
        let mut fpf_sf = 0.0;
        for (&fk, &dk) in self.f_hat.iter().zip(&self.dense) {
            fpf_sf += fk * (0.5 * self.pf[dk] + 0.5 * pl.sbar[dk]);
        }
        pl.wbar = 0.5 * quad + delta * (fpf_sf + pl.wbar);
        for (rk, &dk) in self.rhs.iter_mut().zip(&self.dense) {
            *rk += delta * self.pf[dk];
        }
        let s_next = contiguous(pl.sbar_next.as_mut());
        s_next.fill(0.0);
        for (k, &rk) in self.rhs.iter().enumerate() {
            axpy(s_next, rk, self.wt.col_as_slice(k));
        }
        self.shift.add(s_next, delta, &self.pf);
        // Column c of δ SᵀP̄S + Y W + WᵀYᵀ is δ S-shifted P̄[:, σ⁻¹(c)] plus
        // Σ_k (W[k, c] Y[:, k] + Y[c, k] Wᵀ[:, k]); entries (r, c) and (c, r) add the same two
        // products in each term in the same order, so the result is exactly symmetric.
        let mut probe = pl.wbar * 0.0;
        for c in 0..n {
            let next = pl.pbar_next.col_as_slice_mut(c);
            next.fill(0.0);
            if let Some(sc) = self.row_of_col[c] {
                self.shift.add(next, delta, pb.col_as_slice(sc));
            }
            for k in 0..self.dense.len() {
                let (wt_k, y_k) = (self.wt.col_as_slice(k), self.y.col_as_slice(k));
                let (a, b) = (wt_k[c], y_k[c]);
                for ((x, &y), &w) in next.iter_mut().zip(y_k).zip(wt_k) {
                    *x += a * y + b * w;
                }
            }
            // x·0 is 0 exactly where x is finite.
            probe += next.iter().map(|x| x * 0.0).sum::<f64>();
        }
        std::mem::swap(&mut pl.pbar, &mut pl.pbar_next);
        std::mem::swap(&mut pl.sbar, &mut pl.sbar_next);
        probe == 0.0
    }

    /// K̄ of the last step (m × n).
    pub fn k(&self) -> MatRef<'_, f64> {
        self.wt.get(.., ..self.m).transpose()
    }

    /// L̄ of the last step.
    pub fn l(&self) -> ColRef<'_, f64> {
        self.l.as_ref()
    }

    /// P̄^i, s̄^i, w̄^i of the stage just computed.
    pub fn value(&self, player: usize) -> (MatRef<'_, f64>, ColRef<'_, f64>, f64) {
        let pl = &self.players[player];
        (pl.pbar.as_ref(), pl.sbar.as_ref(), pl.wbar)
    }
}

/// The shift S of the window: runs (row, col, len) with S[row + k, col + k] = 1 for k < len,
/// zero elsewhere.
struct Shift([(usize, usize, usize); 2]);

impl Shift {
    /// dst += alpha·Sᵀ src: dst[col + k] += alpha·src[row + k].
    fn add(&self, dst: &mut [f64], alpha: f64, src: &[f64]) {
        for &(row, col, len) in &self.0 {
            axpy(&mut dst[col..col + len], alpha, &src[row..row + len]);
        }
    }
}

/// The entries of a column of a faer matrix (always contiguous) as a slice.
fn contiguous(col: ColMut<'_, f64>) -> &mut [f64] {
    col.try_as_col_major_mut()
        .expect("faer columns are contiguous")
        .as_slice_mut()
}

/// [`contiguous`], read-only.
fn contiguous_ref(col: ColRef<'_, f64>) -> &[f64] {
    col.try_as_col_major()
        .expect("faer columns are contiguous")
        .as_slice()
}

/// Σ a_k b_k over the shorter of the two.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// y += alpha·x.
fn axpy(y: &mut [f64], alpha: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}
