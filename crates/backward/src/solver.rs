//! Algorithm 1: the backward recursion (1-1)–(1-5), allocation-free per solve.

use ddgame_game::{mat_to_rows, Costs};
use ddgame_hankel::Predictors;
use ddgame_pinv::StageInverse;
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::reborrow::*;
use faer::{unzip, zip, Accum, Col, ColRef, Mat, MatMut, MatRef, Par};
use serde::{Deserialize, Serialize};

use crate::equilibrium::{stage, Equilibrium, PlayerValue};
use crate::BackwardError;

/// The sizes a [`Solver`] is built for.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Dims {
    /// m_i for each player.
    pub inputs: Vec<usize>,
    /// p, the number of outputs.
    pub outputs: usize,
    /// T_ini.
    pub t_ini: usize,
    /// The longest horizon the solver can take.
    pub t_max: usize,
}

impl Dims {
    /// m = Σ m_i.
    pub fn m(&self) -> usize {
        self.inputs.iter().sum()
    }

    /// d_{t−1} = T_ini(m + p) + (t − 1)m, the length of U_{t−1}.
    pub fn d(&self, t: usize) -> usize {
        self.t_ini * (self.m() + self.outputs) + (t - 1) * self.m()
    }

    /// The f64 elements a [`Solver`] of these sizes holds: N·d_max² for the P^i, the gains
    /// m·Σ_t d_{t−1}, and O((p + m)·d_max) scratch. Computed without overflow, so that a caller
    /// can refuse absurd sizes before [`Solver::new`] allocates them.
    pub fn elements(&self) -> u128 {
        let (m, p, n) = (
            self.m() as u128,
            self.outputs as u128,
            self.inputs.len() as u128,
        );
        let d0 = self.t_ini as u128 * (m + p);
        let t = self.t_max as u128;
        let d_max = d0 + t * m;
        let gains = m * (t * d0 + m * t * t.saturating_sub(1) / 2);
        n * d_max * d_max + gains + (2 * (p + 2 * m) + n + 2 * m + 4) * (d_max + 1)
    }
}

/// Settings of Algorithm 1, each with a documented default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverSettings {
    /// H̃_t counts as singular when its 1-norm condition number κ₁ = ‖H̃_t‖₁‖H̃_t^{-1}‖₁ exceeds
    /// this (or is not finite). Default 1e12: at most 12 of the 16 digits are lost in K_t, L_t.
    pub max_condition: f64,
    /// Parallelism of the dense kernels inside one solve. Default sequential, which is right
    /// when horizons run in parallel; a single large game may use `Par::rayon(0)`.
    #[serde(skip, default = "seq")]
    pub par: Par,
}

fn seq() -> Par {
    Par::Seq
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            max_condition: 1e12,
            par: Par::Seq,
        }
    }
}

/// What a solve saw, besides the equilibrium itself.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolveInfo {
    /// T, the number of stages solved.
    pub horizon: usize,
    /// max_t κ₁(H̃_t).
    pub max_condition: f64,
    /// The stage at which that maximum occurred.
    pub worst_stage: usize,
}

/// Flop count of one solve of horizon `t` (multiply-adds counted as 2), the figure behind the
/// benchmarks' GFLOP/s. Per stage with d = d_{t−1}: N players × [(p + 2m)d² for the lower
/// triangle of P^i_t, 2p²d for Q^iĜ, 2m²d for Z^i] + 2mp·d_t for the rows G_{u}ᵀQG + 2pmd for Ĝ
/// + 2m²(d + 1) for [K_t | L_t] + O(m³).
pub fn solve_flops(dims: &Dims, horizon: usize) -> f64 {
    let (m, p, n) = (
        dims.m() as f64,
        dims.outputs as f64,
        dims.inputs.len() as f64,
    );
    (1..=horizon)
        .map(|t| {
            let d = dims.d(t) as f64;
            n * ((p + 2.0 * m) * d * d + 2.0 * p * p * d + 2.0 * m * m * d)
                + 2.0 * m * p * (d + m)
                + 2.0 * p * m * d
                + 2.0 * m * m * (d + 1.0)
                + 4.0 * m * m * m
        })
        .sum()
}

/// Algorithm 1 with every buffer owned and sized once.
///
/// Stage t of a solve (d = d_{t−1}), exploiting the structure of design notes §2:
/// 1. V = [G_{t,u^i}ᵀ Q^i]_i (m × p) and V G_t give the rows of G_tᵀ Q^i G_t that H̃_t, g̃_t need;
///    H̃_t = V G_{t,u} + [δ_i (P^i_{t+1})_{u^i,u}]_i + diag(R^{ii}) (eq. 2-1-1).
///    Each player's block (H̃_t)_{u^i,u^i} must be positive definite (checked by Cholesky), or the
///    stationary point is not a best response and the stage is reported as not convex.
/// 2. H̃_t is factored once (LU) and inverted explicitly (it is m × m); κ₁(H̃_t) is checked
///    before [K_t | L_t] = H̃_t^{-1} [g̃_t | g̃'_t] is trusted.
/// 3. Ĝ = G_t 𝐊_t = G_{t,I} + G_{t,u} K_t, never multiplying by the identity block of 𝐊_t.
/// 4. Per player, with M^i = R^i + δ_i P^i_22 (R^i = blockdiag_j R^{ij}) and
///    Z^i = ½ M^i K_t + δ_i P^i_21:
///    P^i_t = δ_i P^i_11 + Ĝᵀ Q^i Ĝ + K_tᵀ Z^i + Z^{iᵀ} K_t (eq. 1-3), only its lower triangle,
///    in place over P^i_11 (one triangular product of inner size p + 2m);
///    S^i_t = δ_i(S^i_1 + P^i_12 L_t) + Ĝᵀ Q^i e^i + K_tᵀ (M^i L_t + δ_i S^i_2) (eq. 1-4);
///    w^i_t = ½ e^{iᵀ}Q^i e^i + ½ L_tᵀ M^i L_t + δ_i L_tᵀ S^i_2 + δ_i w^i_{t+1} (eq. 1-5),
///    with e^i = G_{t,u} L_t − l^i_t.
///
/// Cost per stage: N(p + 2m)d² + O(N(p² + m²)d) flops ([`solve_flops`]), so O(N(p+m)T³m²)
/// per solve. Memory: one d_max × d_max matrix per player (P is updated in place, so no second
/// buffer is needed), the gains of every stage, and O((p + m)d_max) scratch. Nothing of size
/// T² × d² is ever held.
pub struct Solver {
    dims: Dims,
    offsets: Vec<usize>,
    settings: SolverSettings,
    /// Lower triangle of P^i up to a factor: P^i = scale_i · p[i] (the leading d_t × d_t block
    /// is live). The factor carries the discount δ_i of each stage, so that the update
    /// P^i_t = δ_i P^i_11 + (product) never needs a separate pass over the triangle.
    p: Vec<Mat<f64>>,
    scale: Vec<f64>,
    s: Vec<Col<f64>>,
    w: Vec<f64>,
    /// K_t for t = 1..T_max (m × d_{t−1} each) and L_t as the columns of `l`.
    k: Vec<Mat<f64>>,
    l: Mat<f64>,
    /// Stage scratch.
    v: Mat<f64>,
    vg: Mat<f64>,
    h: Mat<f64>,
    /// H̃_t^{-1}, κ₁(H̃_t) and the own-block test.
    inv: StageInverse,
    rhs: Mat<f64>,
    /// [Ĝ; K; Z] and [QĜ; Z; K] ((p + 2m) × d_max): the factors of the P update.
    lhs: Mat<f64>,
    rhs_p: Mat<f64>,
    m_i: Mat<f64>,
    gul: Col<f64>,
    e: Col<f64>,
    qe: Col<f64>,
    a: Col<f64>,
    /// Horizon of the last successful solve (0: none).
    solved: usize,
    info: SolveInfo,
}

impl Solver {
    /// Allocates every buffer for games of these sizes. Memory: N·d_max² + m·Σ_t d_{t−1} + O((p+m)d_max) f64.
    pub fn new(dims: Dims, settings: SolverSettings) -> Solver {
        let m = dims.m();
        let p = dims.outputs;
        let n = dims.inputs.len();
        let d_max = dims.d(dims.t_max + 1);
        let mut acc = 0;
        let offsets = dims
            .inputs
            .iter()
            .map(|&mi| {
                let o = acc;
                acc += mi;
                o
            })
            .collect();

        Solver {
            offsets,
            settings,
            p: (0..n).map(|_| Mat::zeros(d_max, d_max)).collect(),
            scale: vec![1.0; n],
            s: (0..n).map(|_| Col::zeros(d_max)).collect(),
            w: vec![0.0; n],
            k: (1..=dims.t_max).map(|t| Mat::zeros(m, dims.d(t))).collect(),
            l: Mat::zeros(m, dims.t_max),
            v: Mat::zeros(m, p),
            vg: Mat::zeros(m, d_max),
            h: Mat::zeros(m, m),
            inv: StageInverse::new(m),
            rhs: Mat::zeros(m, d_max + 1),
            lhs: Mat::zeros(p + 2 * m, d_max),
            rhs_p: Mat::zeros(p + 2 * m, d_max),
            m_i: Mat::zeros(m, m),
            gul: Col::zeros(p),
            e: Col::zeros(p),
            qe: Col::zeros(p),
            a: Col::zeros(m),
            solved: 0,
            info: SolveInfo {
                horizon: 0,
                max_condition: 0.0,
                worst_stage: 0,
            },
            dims,
        }
    }

    /// The sizes this solver was built for.
    pub fn dims(&self) -> &Dims {
        &self.dims
    }

    /// Runs Algorithm 1 for `horizon` stages. Allocates nothing.
    ///
    /// Errors: a horizon beyond the solver's or the predictors' T_max, a per-stage reference
    /// shorter than the horizon, mismatched sizes, or a singular H̃_t (naming t).
    pub fn solve(
        &mut self,
        pred: &Predictors,
        costs: Costs<'_>,
        horizon: usize,
    ) -> Result<SolveInfo, BackwardError> {
        self.solved = 0;
        self.check(pred, costs, horizon)?;
        let mut info = SolveInfo {
            horizon,
            max_condition: 0.0,
            worst_stage: horizon,
        };
        for t in (1..=horizon).rev() {
            let kappa = self.stage(pred, costs, t, t == horizon)?;
            if kappa > info.max_condition {
                info.max_condition = kappa;
                info.worst_stage = t;
            }
        }
        self.solved = horizon;
        self.info = info;
        Ok(info)
    }

    fn check(
        &self,
        pred: &Predictors,
        costs: Costs<'_>,
        horizon: usize,
    ) -> Result<(), BackwardError> {
        let dims = &self.dims;
        if horizon == 0 {
            return Err(BackwardError::Dimensions(
                "the horizon must be at least 1".into(),
            ));
        }
        if horizon > dims.t_max {
            return Err(BackwardError::HorizonTooLong {
                horizon,
                available: dims.t_max,
                what: "solver's T_max",
            });
        }
        if horizon > pred.t_max() {
            return Err(BackwardError::HorizonTooLong {
                horizon,
                available: pred.t_max(),
                what: "predictors' T_max",
            });
        }
        let same_inputs = costs
            .players
            .iter()
            .map(|p| p.inputs)
            .eq(dims.inputs.iter().copied());
        if !same_inputs
            || pred.m() != dims.m()
            || pred.p() != dims.outputs
            || pred.t_ini() != dims.t_ini
        {
            let inputs: Vec<usize> = costs.players.iter().map(|p| p.inputs).collect();
            return Err(BackwardError::Dimensions(format!(
                "solver built for inputs {:?}, p = {}, t_ini = {}; got inputs {:?}, p = {}, t_ini = {}",
                dims.inputs,
                dims.outputs,
                dims.t_ini,
                inputs,
                pred.p(),
                pred.t_ini()
            )));
        }
        for (i, pl) in costs.players.iter().enumerate() {
            if let Some(stages) = pl.reference.stages() {
                if stages < horizon {
                    return Err(BackwardError::ReferenceTooShort {
                        player: i,
                        stages,
                        horizon,
                    });
                }
            }
        }
        Ok(())
    }

    /// One stage of the recursion; returns κ₁(H̃_t). `last` marks t = T (P, S, w at T+1 are 0).
    fn stage(
        &mut self,
        pred: &Predictors,
        costs: Costs<'_>,
        t: usize,
        last: bool,
    ) -> Result<f64, BackwardError> {
        let par = self.settings.par;
        let m = self.dims.m();
        let p = self.dims.outputs;
        let d = self.dims.d(t);
        let dt = d + m;
        let g = pred.g(t);
        let (g_i, g_u) = (g.get(.., ..d), g.get(.., d..));

        // 1. V = [G_{u^i}ᵀ Q^i]_i, VG, H̃_t and the right-hand sides [g̃ | g̃'].
        for (i, pl) in costs.players.iter().enumerate() {
            let (o, mi) = (self.offsets[i], pl.inputs);
            matmul(
                self.v.get_mut(o..o + mi, ..),
                Accum::Replace,
                g_u.get(.., o..o + mi).transpose(),
                &pl.q,
                1.0,
                par,
            );
        }
        let mut vg = self.vg.get_mut(.., ..dt);
        matmul(vg.rb_mut(), Accum::Replace, &self.v, g, 1.0, par);
        for (i, pl) in costs.players.iter().enumerate() {
            let (o, mi, delta) = (self.offsets[i], pl.inputs, pl.discount);
            let pi = self.p[i].as_ref();
            // δ_i P^i_{t+1} = δ_i scale_i · (stored triangle).
            let dp = delta * self.scale[i];
            let l_t = pl.reference.at(t).expect("reference length checked");
            // g̃ rows: −(G_tᵀQ^iG_t)_{u^i, ..d} − δ (P^i_{t+1})_{u^i, ..d}, column by column.
            let rhs_i = self.rhs.get_mut(o..o + mi, ..d);
            if last {
                zip!(rhs_i, vg.rb().get(o..o + mi, ..d)).for_each(|unzip!(r, v)| *r = -*v);
            } else {
                zip!(
                    rhs_i,
                    vg.rb().get(o..o + mi, ..d),
                    pi.get(d + o..d + o + mi, ..d)
                )
                .for_each(|unzip!(r, v, q)| *r = -*v - dp * *q);
            }
            for r in o..o + mi {
                for c in 0..m {
                    let p22 = if last { 0.0 } else { sym(pi, d + r, d + c) };
                    self.h[(r, c)] = vg[(r, d + c)] + dp * p22;
                }
                let s2 = if last { 0.0 } else { self.s[i][d + r] };
                let vl: f64 = (0..p).map(|k| self.v[(r, k)] * l_t[k]).sum();
                self.rhs[(r, d)] = vl - delta * s2;
            }
            let rii = &pl.r[i];
            for r in 0..mi {
                for c in 0..mi {
                    self.h[(o + r, o + c)] += rii[(r, c)];
                }
            }
        }

        // Each player's stage problem must be strictly convex in their own input, or the
        // stationary point is no best response: the (i, i) block of H̃_t must be positive definite.
        for (i, pl) in costs.players.iter().enumerate() {
            let (o, mi) = (self.offsets[i], pl.inputs);
            if !self
                .inv
                .block_is_positive_definite(self.h.as_ref(), o..o + mi)
            {
                return Err(BackwardError::NotConvex {
                    stage: t,
                    player: i,
                });
            }
        }

        // 2. Factor H̃_t once, judge it, and solve for K_t and L_t together.
        let kappa = self.inv.invert(self.h.as_ref());
        if !(kappa.is_finite() && kappa <= self.settings.max_condition) {
            return Err(BackwardError::Singular {
                stage: t,
                condition: kappa,
                limit: self.settings.max_condition,
            });
        }
        let k_t = &mut self.k[t - 1];
        matmul(
            k_t.as_mut(),
            Accum::Replace,
            self.inv.inverse(),
            self.rhs.get(.., ..d),
            1.0,
            par,
        );
        matmul(
            self.l.col_mut(t - 1).as_mat_mut(),
            Accum::Replace,
            self.inv.inverse(),
            self.rhs.get(.., d..d + 1),
            1.0,
            par,
        );
        let k_t = self.k[t - 1].as_ref();
        let l_t = self.l.col(t - 1);

        // 3. Ĝ = G_I + G_u K into the first p rows of the left factor; K into both factors.
        let (mut ghat, mut rest) = self.lhs.get_mut(.., ..d).split_at_row_mut(p);
        ghat.copy_from(g_i);
        matmul(ghat.rb_mut(), Accum::Add, g_u, k_t, 1.0, par);
        rest.rb_mut().get_mut(..m, ..).copy_from(k_t);
        self.rhs_p.get_mut(p + m..p + 2 * m, ..d).copy_from(k_t);
        matmul(
            self.gul.as_mat_mut(),
            Accum::Replace,
            g_u,
            l_t.as_mat(),
            1.0,
            par,
        );

        // 4. Value updates per player.
        for (i, pl) in costs.players.iter().enumerate() {
            let delta = pl.discount;
            let dp = delta * self.scale[i];
            let l_ref = pl.reference.at(t).expect("reference length checked");
            // M^i = R^i + δ P^i_22 (full, symmetric).
            for r in 0..m {
                for c in 0..m {
                    let p22 = if last {
                        0.0
                    } else {
                        sym(self.p[i].as_ref(), d + r, d + c)
                    };
                    self.m_i[(r, c)] = dp * p22;
                }
            }
            for (j, rij) in pl.r.iter().enumerate() {
                let oj = self.offsets[j];
                for r in 0..rij.nrows() {
                    for c in 0..rij.ncols() {
                        self.m_i[(oj + r, oj + c)] += rij[(r, c)];
                    }
                }
            }
            // e = G_u L − l, Qe, a = M L + δ S_2.
            for k in 0..p {
                self.e[k] = self.gul[k] - l_ref[k];
            }
            matmul(
                self.qe.as_mat_mut(),
                Accum::Replace,
                &pl.q,
                self.e.as_mat(),
                1.0,
                par,
            );
            matmul(
                self.a.as_mat_mut(),
                Accum::Replace,
                &self.m_i,
                l_t.as_mat(),
                1.0,
                par,
            );
            let half_lml = 0.5 * dot(l_t, self.a.as_ref());
            let mut s2_l = 0.0;
            if !last {
                for r in 0..m {
                    self.a[r] += delta * self.s[i][d + r];
                    s2_l += l_t[r] * self.s[i][d + r];
                }
            }
            // w^i_t (eq. 1-5).
            let w_next = if last { 0.0 } else { self.w[i] };
            self.w[i] =
                0.5 * dot(self.e.as_ref(), self.qe.as_ref()) + half_lml + delta * (s2_l + w_next);

            // S^i_t (eq. 1-4), in place over S^i_1: δ(S_1 + P_21ᵀ L) + Ĝᵀ Qe + Kᵀ a.
            {
                let qe = contiguous(self.qe.as_ref());
                let a = contiguous(self.a.as_ref());
                let l = contiguous(l_t);
                let (lhs, pi, kt) = (&self.lhs, &self.p[i], &self.k[t - 1]);
                let s = self.s[i]
                    .as_mut()
                    .try_as_col_major_mut()
                    .expect("contiguous")
                    .as_slice_mut();
                for (c, sc) in s[..d].iter_mut().enumerate() {
                    let mut acc = dot_slices(&lhs.col_as_slice(c)[..p], qe);
                    acc += dot_slices(kt.col_as_slice(c), a);
                    if !last {
                        let p12l = dot_slices(&pi.col_as_slice(c)[d..d + m], l);
                        acc += delta * *sc + dp * p12l;
                    }
                    *sc = acc;
                }
            }

            // Z = ½ M K + δ P_21 into the last m rows of the left factor and the middle rows of
            // the right one; QĜ into the first p rows of the right one.
            {
                let (top, mut z) = self.lhs.get_mut(.., ..d).split_at_row_mut(p + m);
                matmul(z.rb_mut(), Accum::Replace, &self.m_i, k_t, 0.5, par);
                if !last {
                    let p21 = self.p[i].get(d..d + m, ..d);
                    zip!(z.rb_mut(), p21).for_each(|unzip!(z, q)| *z += dp * *q);
                }
                self.rhs_p.get_mut(p..p + m, ..d).copy_from(z.rb());
                matmul(
                    self.rhs_p.get_mut(..p, ..d),
                    Accum::Replace,
                    &pl.q,
                    top.rb().get(..p, ..),
                    1.0,
                    par,
                );
            }

            // P^i_t = δ P_11 + lower([Ĝ; K; Z]ᵀ [QĜ; Z; K]) (eq. 1-3), in place. With
            // P^i_{t+1} = scale · stored, P^i_t = (δ scale) · (stored_11 + product / (δ scale)):
            // one triangular product accumulates into the stored triangle and the factor takes
            // δ, so the triangle is never rescaled in a separate pass. At t = T (P_{T+1} = 0)
            // the product replaces the triangle. Should the factor leave [2^-500, 2^500], the
            // triangle absorbs it once.
            let mut p11 = self.p[i].get_mut(..d, ..d);
            let (accum, alpha) = if last {
                self.scale[i] = 1.0;
                (Accum::Replace, 1.0)
            } else if (SCALE_MIN..=SCALE_MAX).contains(&dp) {
                self.scale[i] = dp;
                (Accum::Add, 1.0 / dp)
            } else {
                scale_lower(p11.rb_mut(), dp);
                self.scale[i] = 1.0;
                (Accum::Add, 1.0)
            };
            triangular::matmul(
                p11,
                BlockStructure::TriangularLower,
                accum,
                self.lhs.get(.., ..d).transpose(),
                BlockStructure::Rectangular,
                self.rhs_p.get(.., ..d),
                BlockStructure::Rectangular,
                alpha,
                par,
            );
        }
        Ok(kappa)
    }

    /// Facts of the last solve.
    pub fn info(&self) -> SolveInfo {
        self.info
    }

    /// Horizon of the last successful solve, or 0.
    pub fn horizon(&self) -> usize {
        self.solved
    }

    /// K_t of the last solve (m × d_{t−1}).
    pub fn k(&self, t: usize) -> MatRef<'_, f64> {
        assert!(
            t >= 1 && t <= self.solved,
            "stage {t} outside the last solve (horizon {})",
            self.solved
        );
        self.k[t - 1].as_ref()
    }

    /// L_t of the last solve (m entries).
    pub fn l(&self, t: usize) -> ColRef<'_, f64> {
        assert!(
            t >= 1 && t <= self.solved,
            "stage {t} outside the last solve (horizon {})",
            self.solved
        );
        self.l.col(t - 1)
    }

    /// J^{i*} = ½ U_0ᵀ P^i_1 U_0 + (S^i_1)ᵀ U_0 + w^i_1 (Theorem 2) at the window `u0`.
    pub fn cost(&self, player: usize, u0: ColRef<'_, f64>) -> f64 {
        let d = self.dims.d(1);
        let (p, s) = (self.p[player].as_ref(), &self.s[player]);
        let mut quad = 0.0;
        for c in 0..d {
            quad += p[(c, c)] * u0[c] * u0[c];
            for r in c + 1..d {
                quad += 2.0 * p[(r, c)] * u0[r] * u0[c];
            }
        }
        0.5 * self.scale[player] * quad + (0..d).map(|c| s[c] * u0[c]).sum::<f64>() + self.w[player]
    }

    /// P^i_1 (full, symmetric), S^i_1, w^i_1 of the last solve.
    pub fn value(&self, player: usize) -> (Mat<f64>, Col<f64>, f64) {
        let d = self.dims.d(1);
        let p = self.p[player].as_ref();
        let scale = self.scale[player];
        let full = Mat::from_fn(d, d, |r, c| scale * sym(p, r, c));
        (full, self.s[player].get(..d).to_owned(), self.w[player])
    }

    /// The last solve as plain serde data, with costs at the window `u0`. Allocates.
    pub fn equilibrium(&self, u0: ColRef<'_, f64>) -> Equilibrium {
        let n = self.dims.inputs.len();
        Equilibrium {
            horizon: self.solved,
            stages: (1..=self.solved)
                .map(|t| stage(t, self.k(t), self.l(t)))
                .collect(),
            cost: (0..n).map(|i| self.cost(i, u0)).collect(),
            value: (0..n)
                .map(|i| {
                    let (p, s, w) = self.value(i);
                    PlayerValue {
                        p: mat_to_rows(p.as_ref()),
                        s: s.iter().copied().collect(),
                        w,
                    }
                })
                .collect(),
            max_condition: self.info.max_condition,
        }
    }
}

/// Entry (r, c) of a symmetric matrix kept as its lower triangle.
#[inline]
fn sym(a: MatRef<'_, f64>, r: usize, c: usize) -> f64 {
    if r >= c {
        a[(r, c)]
    } else {
        a[(c, r)]
    }
}

/// Range of the factor `scale_i` of the stored P^i (2^-500 … 2^500): far from under- and
/// overflow of f64 for anything the triangle holds.
const SCALE_MIN: f64 = 3.054936363499605e-151;
const SCALE_MAX: f64 = 3.273390607896142e150;

/// Multiplies the lower triangle by `by`.
fn scale_lower(mut a: MatMut<'_, f64>, by: f64) {
    let n = a.nrows();
    for c in 0..a.ncols() {
        let col = a.rb_mut().col_mut(c).subrows_mut(c, n - c);
        for x in col.iter_mut() {
            *x *= by;
        }
    }
}

/// The entries of a column with unit stride (every column of a `Mat`, and `Col`s, have it).
fn contiguous(a: ColRef<'_, f64>) -> &[f64] {
    a.try_as_col_major().expect("contiguous column").as_slice()
}

/// Σ a_k b_k over the shorter of the two, in order.
#[inline]
fn dot_slices(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |acc, (x, y)| acc + x * y)
}

fn dot(a: ColRef<'_, f64>, b: ColRef<'_, f64>) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| x * y).sum()
}
