//! The coupled Riccati recursion of the known-dynamics game (design notes §3).

use ddgame_game::{input_offsets, mat_to_rows, Costs, Rows, System};
use ddgame_pinv::StageInverse;
use faer::linalg::matmul::matmul;
use faer::reborrow::*;
use faer::{Accum, Col, ColRef, Mat, MatMut, MatRef, Par};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why the known-dynamics game has no (computable) equilibrium.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum OracleError {
    /// H̄_t is singular or too ill-conditioned (condition number κ₁ above the limit).
    #[error("H̄ is singular or near-singular {at}: condition number κ₁ ≈ {condition:.3e} exceeds {limit:.1e}")]
    Singular {
        /// Where in the recursion.
        at: String,
        /// The condition number estimate κ₁.
        condition: f64,
        /// The largest condition number accepted.
        limit: f64,
    },
    /// A player's stage problem is not convex in their own input ((H̄)_{u^i,u^i} not positive definite).
    #[error("players[{player}]'s problem {at} is not convex in their own input: the stationary point is no equilibrium")]
    NotConvex {
        /// Where in the recursion.
        at: String,
        /// The player (0-based index into `players`).
        player: usize,
    },
    /// The infinite-horizon iteration did not settle.
    #[error("the finite-horizon gains did not settle within {iterations} iterations (last change {change:.3e} > tolerance {tol:.1e})")]
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// The last relative change.
        change: f64,
        /// The tolerance.
        tol: f64,
    },
    /// The recursion produced non-finite values (the game has no finite value).
    #[error("the recursion diverged at iteration {0}: non-finite values")]
    Diverged(usize),
    /// The infinite-horizon game needs constant references.
    #[error("players[{0}].reference varies with the stage; the infinite-horizon game needs a constant reference")]
    VaryingReference(usize),
    /// A per-stage reference shorter than the horizon.
    #[error("players[{player}].reference has {stages} stages but the horizon is {horizon}")]
    ReferenceTooShort {
        /// The player (0-based index into `players`).
        player: usize,
        /// The number of stages the reference covers.
        stages: usize,
        /// The horizon T.
        horizon: usize,
    },
    /// Sizes that do not fit together, or a missing x1.
    #[error("{0}")]
    Dimensions(String),
}

/// Borrowed (A, B, C, D) and the constant terms of affine dynamics
/// x_{t+1} = A x_t + B u_t + c_t, y_t = C x_t + D u_t + e_t: the true system, a model of it, or
/// the window dynamics in `horizon`'s tests.
#[derive(Clone, Copy, Debug)]
pub struct Dynamics<'a> {
    /// A (n × n).
    pub a: MatRef<'a, f64>,
    /// B (n × m).
    pub b: MatRef<'a, f64>,
    /// C (p × n).
    pub c: MatRef<'a, f64>,
    /// D (p × m).
    pub d: MatRef<'a, f64>,
    /// c_t and e_t (known exogenous signals through their channels, or a constant); `None` for
    /// linear dynamics.
    pub offsets: Option<Offsets<'a>>,
}

/// The constant terms c_t (state) and e_t (output) of affine dynamics, as matrices with one
/// column per stage t = 1, 2, … or a single column for every stage (as a [`Reference`]).
///
/// [`Reference`]: ddgame_game::Reference
#[derive(Clone, Copy, Debug)]
pub struct Offsets<'a> {
    /// c_t, n × 1 or n × (stages).
    pub state: MatRef<'a, f64>,
    /// e_t, p × 1 or p × (stages).
    pub output: MatRef<'a, f64>,
}

impl<'a> Offsets<'a> {
    /// (c_t, e_t) at stage `t` (1-based); `None` when the offsets end before `t`.
    pub fn at(&self, t: usize) -> Option<(ColRef<'a, f64>, ColRef<'a, f64>)> {
        let col = |m: MatRef<'a, f64>| match m.ncols() {
            1 => Some(m.col(0)),
            k if t >= 1 && t <= k => Some(m.col(t - 1)),
            _ => None,
        };
        Some((col(self.state)?, col(self.output)?))
    }

    /// Stages covered: `None` for constant offsets (one column each).
    pub fn stages(&self) -> Option<usize> {
        match (self.state.ncols(), self.output.ncols()) {
            (1, 1) => None,
            (a, b) => Some(if a == 1 {
                b
            } else if b == 1 {
                a
            } else {
                a.min(b)
            }),
        }
    }
}

impl<'a> From<&'a System> for Dynamics<'a> {
    fn from(s: &'a System) -> Self {
        Dynamics {
            a: s.a.as_ref(),
            b: s.b.as_ref(),
            c: s.c.as_ref(),
            d: s.d.as_ref(),
            offsets: None,
        }
    }
}

/// The coupled recursion of one system (A, B, C, D), kept as [B A] and [D C], with its buffers:
/// one [`Recursion::step`] goes from stage t + 1 to t.
///
/// Cost per step: N·(2n²(m + n) + 2(p + m + n)n² + O(p(m+n)²)) flops; allocates nothing.
pub struct Recursion {
    n: usize,
    m: usize,
    p: usize,
    offsets: Vec<usize>,
    max_condition: f64,
    /// P̄^i, s̄^i, w̄^i of the stage after the one being computed.
    pub(crate) pbar: Vec<Mat<f64>>,
    pub(crate) sbar: Vec<Col<f64>>,
    pub(crate) wbar: Vec<f64>,
    /// K̄, L̄ of the last step.
    k: Mat<f64>,
    l: Col<f64>,
    // Scratch.
    ba: Mat<f64>,
    dc: Mat<f64>,
    qdc: Mat<f64>,
    pba: Mat<f64>,
    rows: Mat<f64>,
    gbar: Col<f64>,
    h: Mat<f64>,
    /// H̄^{-1}, κ₁(H̄) and the own-block test.
    inv: StageInverse,
    cl: Mat<f64>,
    ccl: Mat<f64>,
    f: Col<f64>,
    e: Col<f64>,
    qe: Col<f64>,
    left: Mat<f64>,
    right: Mat<f64>,
    tmp_n: Col<f64>,
    tmp_m: Col<f64>,
    new_p: Mat<f64>,
    /// c_t and e_t of the next step (zero for linear dynamics).
    offset_state: Col<f64>,
    offset_output: Col<f64>,
    steps: usize,
}

impl Recursion {
    /// The recursion of the system `sys` for the players' input sizes (which sum to the
    /// columns of B), with its buffers; P̄ = 0, s̄ = 0, w̄ = 0.
    pub fn new(sys: Dynamics<'_>, inputs: &[usize], max_condition: f64) -> Recursion {
        let (n, p) = (sys.a.nrows(), sys.c.nrows());
        let m: usize = inputs.iter().sum();
        let np = inputs.len();
        let offsets = input_offsets(inputs.iter().copied());

        Recursion {
            n,
            m,
            p,
            offsets,
            max_condition,
            pbar: (0..np).map(|_| Mat::zeros(n, n)).collect(),
            sbar: (0..np).map(|_| Col::zeros(n)).collect(),
            wbar: vec![0.0; np],
            k: Mat::zeros(m, n),
            l: Col::zeros(m),
            ba: faer::concat![[sys.b, sys.a]],
            dc: faer::concat![[sys.d, sys.c]],
            qdc: Mat::zeros(p, m + n),
            pba: Mat::zeros(n, m + n),
            rows: Mat::zeros(m, m + n),
            gbar: Col::zeros(m),
            h: Mat::zeros(m, m),
            inv: StageInverse::new(m),
            cl: Mat::zeros(n, n),
            ccl: Mat::zeros(p, n),
            f: Col::zeros(n),
            e: Col::zeros(p),
            qe: Col::zeros(p),
            left: Mat::zeros(p + m + n, n),
            right: Mat::zeros(p + m + n, n),
            tmp_n: Col::zeros(n),
            tmp_m: Col::zeros(m),
            new_p: Mat::zeros(n, n),
            offset_state: Col::zeros(n),
            offset_output: Col::zeros(p),
            steps: 0,
        }
    }

    /// Back to P̄ = s̄ = w̄ = 0 (the stage after the last one).
    pub fn reset(&mut self) {
        for i in 0..self.pbar.len() {
            self.pbar[i].fill(0.0);
            self.sbar[i].fill(0.0);
            self.wbar[i] = 0.0;
        }
        self.steps = 0;
    }

    /// The constant terms c_t, e_t of the steps that follow (until set again).
    pub fn set_offsets(&mut self, state: ColRef<'_, f64>, output: ColRef<'_, f64>) {
        self.offset_state.copy_from(state);
        self.offset_output.copy_from(output);
    }

    /// One backward step with references `l^i = refs(i)`; returns κ₁(H̄).
    ///
    /// With constant terms (x_{t+1} = A x + B u + c_t, y_t = C x + D u + e_t,
    /// [`Recursion::set_offsets`]) the output offset shifts every reference to l^i − e_t and
    /// the state offset enters as s̄^i + P̄^i c_t in ḡ and as f = B L̄ + c_t below.
    pub fn step<'r>(
        &mut self,
        costs: Costs<'_>,
        refs: impl Fn(usize) -> ColRef<'r, f64>,
    ) -> Result<f64, OracleError> {
        let (n, m, p) = (self.n, self.m, self.p);
        // The system, as views of its stacked copies [B A] and [D C].
        let (ba, dc) = (self.ba.as_ref(), self.dc.as_ref());
        let sys = Dynamics {
            a: ba.subcols(m, n),
            b: ba.subcols(0, m),
            c: dc.subcols(m, n),
            d: dc.subcols(0, m),
            offsets: None,
        };
        // Stacked first-order conditions: rows_i = D_iᵀ Q^i [D C] + δ_i B_iᵀ P̄^i [B A].
        for (i, pl) in costs.players.iter().enumerate() {
            let (o, mi, delta) = (self.offsets[i], pl.inputs, pl.discount);
            let l = refs(i);
            product(
                self.qdc.as_mut(),
                Accum::Replace,
                pl.q.as_ref(),
                self.dc.as_ref(),
                1.0,
            );
            product(
                self.pba.as_mut(),
                Accum::Replace,
                self.pbar[i].as_ref(),
                self.ba.as_ref(),
                1.0,
            );
            let mut rows = self.rows.get_mut(o..o + mi, ..);
            product(
                rows.rb_mut(),
                Accum::Replace,
                sys.d.get(.., o..o + mi).transpose(),
                self.qdc.as_ref(),
                1.0,
            );
            product(
                rows.rb_mut(),
                Accum::Add,
                sys.b.get(.., o..o + mi).transpose(),
                self.pba.as_ref(),
                delta,
            );
            // ḡ_i = D_iᵀ Q^i (l − e_t) − δ_i B_iᵀ (s̄^i + P̄^i c_t).
            product(
                self.tmp_n.as_mat_mut(),
                Accum::Replace,
                self.pbar[i].as_ref(),
                self.offset_state.as_mat(),
                1.0,
            );
            for r in 0..mi {
                let mut acc = 0.0;
                for k in 0..p {
                    acc += self.qdc[(k, o + r)] * (l[k] - self.offset_output[k]);
                }
                for k in 0..n {
                    acc -= delta * sys.b[(k, o + r)] * (self.sbar[i][k] + self.tmp_n[k]);
                }
                self.gbar[o + r] = acc;
            }
        }
        self.h.copy_from(self.rows.get(.., ..m));
        for (i, pl) in costs.players.iter().enumerate() {
            let o = self.offsets[i];
            let rii = &pl.r[i];
            for r in 0..pl.inputs {
                for c in 0..pl.inputs {
                    self.h[(o + r, o + c)] += rii[(r, c)];
                }
            }
        }
        for (i, pl) in costs.players.iter().enumerate() {
            let (o, mi) = (self.offsets[i], pl.inputs);
            if !self
                .inv
                .block_is_positive_definite(self.h.as_ref(), o..o + mi)
            {
                return Err(OracleError::NotConvex {
                    at: format!("{} steps before the end", self.steps + 1),
                    player: i,
                });
            }
        }
        let kappa = self.inv.invert(self.h.as_ref());
        if !(kappa.is_finite() && kappa <= self.max_condition) {
            return Err(OracleError::Singular {
                at: format!("{} steps before the end", self.steps + 1),
                condition: kappa,
                limit: self.max_condition,
            });
        }
        // K̄ = −H̄^{-1} Ḡ, L̄ = H̄^{-1} ḡ.
        product(
            self.k.as_mut(),
            Accum::Replace,
            self.inv.inverse(),
            self.rows.get(.., m..),
            -1.0,
        );
        product(
            self.l.as_mat_mut(),
            Accum::Replace,
            self.inv.inverse(),
            self.gbar.as_mat(),
            1.0,
        );
        // A_cl = A + B K̄, C_cl = C + D K̄, f = B L̄ + c_t.
        self.cl.copy_from(sys.a);
        product(self.cl.as_mut(), Accum::Add, sys.b, self.k.as_ref(), 1.0);
        self.ccl.copy_from(sys.c);
        product(self.ccl.as_mut(), Accum::Add, sys.d, self.k.as_ref(), 1.0);
        product(
            self.f.as_mat_mut(),
            Accum::Replace,
            sys.b,
            self.l.as_mat(),
            1.0,
        );
        for k in 0..n {
            self.f[k] += self.offset_state[k];
        }
        // The left factor of every player's P̄ update: [C_cl; K̄; A_cl].
        self.left.get_mut(..p, ..).copy_from(&self.ccl);
        self.left.get_mut(p..p + m, ..).copy_from(&self.k);
        self.left.get_mut(p + m.., ..).copy_from(&self.cl);
        let mut probe = 0.0f64;
        for (i, pl) in costs.players.iter().enumerate() {
            let delta = pl.discount;
            let lref = refs(i);
            product(
                self.e.as_mat_mut(),
                Accum::Replace,
                sys.d,
                self.l.as_mat(),
                1.0,
            );
            for k in 0..p {
                self.e[k] += self.offset_output[k] - lref[k];
            }
            // R^i K̄ and R^i L̄ (R^i block diagonal).
            let (mut rk, mut rest) = self.right.get_mut(p..p + m + n, ..).split_at_row_mut(m);
            self.tmp_m.fill(0.0);
            for (j, rij) in pl.r.iter().enumerate() {
                let oj = self.offsets[j];
                let mj = rij.nrows();
                product(
                    rk.rb_mut().get_mut(oj..oj + mj, ..),
                    Accum::Replace,
                    rij.as_ref(),
                    self.k.get(oj..oj + mj, ..),
                    1.0,
                );
                product(
                    self.tmp_m.get_mut(oj..oj + mj).as_mat_mut(),
                    Accum::Replace,
                    rij.as_ref(),
                    self.l.get(oj..oj + mj).as_mat(),
                    1.0,
                );
            }
            product(
                rest.rb_mut(),
                Accum::Replace,
                self.pbar[i].as_ref(),
                self.cl.as_ref(),
                delta,
            );
            product(
                self.right.get_mut(..p, ..),
                Accum::Replace,
                pl.q.as_ref(),
                self.ccl.as_ref(),
                1.0,
            );
            // w̄ before P̄ and s̄ change: ½eᵀQe + ½L̄ᵀR L̄ + δ(½fᵀP̄f + s̄ᵀf + w̄).
            product(
                self.tmp_n.as_mat_mut(),
                Accum::Replace,
                self.pbar[i].as_ref(),
                self.f.as_mat(),
                1.0,
            );
            let eqe = quad(pl.q.as_ref(), self.e.as_ref());
            let lrl = dot(self.l.as_ref(), self.tmp_m.as_ref());
            let fpf = dot(self.f.as_ref(), self.tmp_n.as_ref());
            let sf = dot(self.sbar[i].as_ref(), self.f.as_ref());
            self.wbar[i] = 0.5 * eqe + 0.5 * lrl + delta * (0.5 * fpf + sf + self.wbar[i]);
            // s̄ ← C_clᵀ Q e + K̄ᵀ R L̄ + δ A_clᵀ (P̄ f + s̄).
            for k in 0..n {
                self.tmp_n[k] = delta * (self.tmp_n[k] + self.sbar[i][k]);
            }
            let mut s_new = self.sbar[i].as_mut();
            product(
                s_new.rb_mut().as_mat_mut(),
                Accum::Replace,
                self.cl.transpose(),
                self.tmp_n.as_mat(),
                1.0,
            );
            product(
                self.qe.as_mat_mut(),
                Accum::Replace,
                pl.q.as_ref(),
                self.e.as_mat(),
                1.0,
            );
            for k in 0..n {
                let mut acc = 0.0;
                for r in 0..p {
                    acc += self.ccl[(r, k)] * self.qe[r];
                }
                for r in 0..m {
                    acc += self.k[(r, k)] * self.tmp_m[r];
                }
                s_new[k] += acc;
            }
            // P̄ ← [C_cl; K̄; A_cl]ᵀ [Q C_cl; R K̄; δ P̄ A_cl], symmetrized.
            product(
                self.new_p.as_mut(),
                Accum::Replace,
                self.left.transpose(),
                self.right.as_ref(),
                1.0,
            );
            // Each pair once (a + b and b + a are the same number); x·0 is 0 exactly where x
            // is finite, so `probe` stays 0 while P̄ does.
            let pb = &mut self.pbar[i];
            for c in 0..n {
                for r in 0..=c {
                    let v = 0.5 * (self.new_p[(r, c)] + self.new_p[(c, r)]);
                    pb[(r, c)] = v;
                    pb[(c, r)] = v;
                    probe += v * 0.0;
                }
            }
        }
        self.steps += 1;
        if probe != 0.0 || !self.wbar.iter().all(|w| w.is_finite()) {
            return Err(OracleError::Diverged(self.steps));
        }
        Ok(kappa)
    }

    /// K̄ of the last step (m × n).
    pub fn k(&self) -> MatRef<'_, f64> {
        self.k.as_ref()
    }

    /// L̄ of the last step.
    pub fn l(&self) -> ColRef<'_, f64> {
        self.l.as_ref()
    }

    /// Number of steps taken since the last reset.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// V^i(x) = ½ xᵀ P̄^i x + s̄^{iᵀ} x + w̄^i of the stage just computed.
    pub fn value_at(&self, player: usize, x: ColRef<'_, f64>) -> f64 {
        0.5 * quad(self.pbar[player].as_ref(), x)
            + dot(self.sbar[player].as_ref(), x)
            + self.wbar[player]
    }

    /// P̄^i, s̄^i, w̄^i of the stage just computed.
    pub fn value(&self, player: usize) -> (MatRef<'_, f64>, ColRef<'_, f64>, f64) {
        (
            self.pbar[player].as_ref(),
            self.sbar[player].as_ref(),
            self.wbar[player],
        )
    }
}

/// One stage of the known-dynamics equilibrium: u_t = K̄_t x_t + L̄_t.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KnownStage {
    /// t (1-based).
    pub stage: usize,
    /// K̄_t, m × n.
    pub k: Rows,
    /// L̄ (m entries).
    pub l: Vec<f64>,
}

/// The finite-horizon known-dynamics equilibrium.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KnownFinite {
    /// T.
    pub horizon: usize,
    /// K̄_t, L̄_t for t = 1..T.
    pub stages: Vec<KnownStage>,
    /// J^i(x_1) per player, when x_1 is known.
    pub cost: Option<Vec<f64>>,
}

/// The infinite-horizon equilibrium associated with the limiting matrices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KnownInfinite {
    /// K̄ (m × n).
    pub k: Rows,
    /// L̄ (m entries).
    pub l: Vec<f64>,
    /// J^i(x_1) per player when x_1 is known; `null` for a player whose cost is unbounded.
    pub cost: Option<Vec<Option<f64>>>,
    /// Players whose cost is unbounded: δ_i = 1 and a nonzero stage cost at the rest point
    /// (a constant reference the closed loop cannot reach, or a mode no player can move).
    pub unbounded: Vec<bool>,
    /// Steps of the finite-horizon recursion until it settled.
    pub iterations: usize,
    /// Last relative change of (K̄, L̄, P̄, s̄, w̄).
    pub change: f64,
}

/// Settings of [`infinite_horizon`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InfiniteOptions {
    /// Stop when the relative change of K̄, L̄, P̄, s̄ and w̄ in one step is below this. Default 1e-12.
    pub tol: f64,
    /// Give up after this many steps. Default 100 000.
    pub max_iter: usize,
    /// Condition-number limit for H̄ (as in Algorithm 1). Default 1e12.
    pub max_condition: f64,
}

impl Default for InfiniteOptions {
    fn default() -> Self {
        InfiniteOptions {
            tol: 1e-12,
            max_iter: 100_000,
            max_condition: 1e12,
        }
    }
}

fn check(sys: Dynamics<'_>, costs: Costs<'_>) -> Result<(), OracleError> {
    let (n, m, p) = (sys.a.nrows(), costs.m(), sys.c.nrows());
    let ok = sys.a.ncols() == n
        && sys.b.shape() == (n, m)
        && sys.c.ncols() == n
        && sys.d.shape() == (p, m)
        && costs.players.iter().all(|pl| pl.q.nrows() == p);
    if !ok {
        return Err(OracleError::Dimensions(format!(
            "system (A {:?}, B {:?}, C {:?}, D {:?}) does not fit m = {m}, p = {}",
            sys.a.shape(),
            sys.b.shape(),
            sys.c.shape(),
            sys.d.shape(),
            costs.players[0].q.nrows()
        )));
    }
    if let Some(off) = sys.offsets {
        if off.state.nrows() != n
            || off.output.nrows() != p
            || off.state.ncols() == 0
            || off.output.ncols() == 0
        {
            return Err(OracleError::Dimensions(format!(
                "offsets (state {:?}, output {:?}) do not fit n = {n}, p = {p}",
                off.state.shape(),
                off.output.shape()
            )));
        }
    }
    Ok(())
}

/// Sets the recursion's constant terms for stage `t` from `sys.offsets`.
fn set_stage_offsets(rec: &mut Recursion, sys: Dynamics<'_>, t: usize) -> Result<(), OracleError> {
    if let Some(off) = sys.offsets {
        let (c, e) = off.at(t).ok_or_else(|| {
            OracleError::Dimensions(format!(
                "the offsets cover {} stages but stage {t} needs one",
                off.stages().unwrap_or(1)
            ))
        })?;
        rec.set_offsets(c, e);
    }
    Ok(())
}

/// The T-stage known-dynamics equilibrium; costs at `x1` when given.
pub fn finite_horizon(
    sys: Dynamics<'_>,
    costs: Costs<'_>,
    horizon: usize,
    x1: Option<ColRef<'_, f64>>,
    max_condition: f64,
) -> Result<KnownFinite, OracleError> {
    check(sys, costs)?;
    if let Some((player, stages)) = costs.short_reference(horizon) {
        return Err(OracleError::ReferenceTooShort {
            player,
            stages,
            horizon,
        });
    }
    let inputs: Vec<usize> = costs.players.iter().map(|pl| pl.inputs).collect();
    let mut rec = Recursion::new(sys, &inputs, max_condition);
    let mut stages = Vec::with_capacity(horizon);
    for t in (1..=horizon).rev() {
        set_stage_offsets(&mut rec, sys, t)?;
        rec.step(costs, |i| {
            costs.players[i].reference.at(t).expect("checked")
        })
        .map_err(|e| match e {
            OracleError::Singular {
                condition, limit, ..
            } => OracleError::Singular {
                at: format!("at stage t = {t}"),
                condition,
                limit,
            },
            OracleError::NotConvex { player, .. } => OracleError::NotConvex {
                at: format!("at stage t = {t}"),
                player,
            },
            e => e,
        })?;
        stages.push(KnownStage {
            stage: t,
            k: mat_to_rows(rec.k()),
            l: rec.l().iter().copied().collect(),
        });
    }
    stages.reverse();
    let cost = x1.map(|x| (0..inputs.len()).map(|i| rec.value_at(i, x)).collect());
    Ok(KnownFinite {
        horizon,
        stages,
        cost,
    })
}

/// The infinite-horizon equilibrium associated with the limiting matrices: the finite-horizon
/// recursion iterated until K̄, L̄ settle and so does the value; costs at `x1` when given.
///
/// What is checked at every step: each player's own block of H̄ is positive definite (the
/// stage problem is strictly convex in the player's own input; Q^i itself may be indefinite)
/// and κ₁(H̄) stays within `opts.max_condition`.
///
/// The value V^i = ½ xᵀP̄^i x + s̄^{iᵀ}x + w̄^i settles for δ_i < 1. For δ_i = 1 it may instead grow
/// by a fixed amount each step: the stage cost at the closed loop's rest point is not zero (a
/// constant reference the loop cannot reach, or a marginally stable mode the players cannot
/// move, such as a constant kept as a state). Then what must settle is the increment of
/// (P̄^i, s̄^i, w̄^i) per step, the gains are returned, and the player's cost is unbounded
/// (`unbounded[i]`, `cost[i] = null`).
pub fn infinite_horizon(
    sys: Dynamics<'_>,
    costs: Costs<'_>,
    x1: Option<ColRef<'_, f64>>,
    opts: InfiniteOptions,
) -> Result<KnownInfinite, OracleError> {
    check(sys, costs)?;
    if let Some(i) = costs.varying_reference() {
        return Err(OracleError::VaryingReference(i));
    }
    if sys.offsets.and_then(|o| o.stages()).is_some() {
        return Err(OracleError::Dimensions(
            "the infinite-horizon game needs constant offsets (exogenous signals held constant)"
                .into(),
        ));
    }
    let inputs: Vec<usize> = costs.players.iter().map(|pl| pl.inputs).collect();
    let n_players = inputs.len();
    let mut rec = Recursion::new(sys, &inputs, opts.max_condition);
    set_stage_offsets(&mut rec, sys, 1)?;
    let refs = |i: usize| costs.players[i].reference.constant().expect("checked");
    rec.step(costs, refs)?;
    let undiscounted: Vec<bool> = costs.players.iter().map(|pl| pl.discount >= 1.0).collect();
    let mut change = f64::INFINITY;
    // The previous iterate and, for δ_i = 1, the previous increment, in buffers of their own:
    // no allocation per iteration.
    let (mut k0, mut l0) = (rec.k().to_owned(), rec.l().to_owned());
    let (mut p0, mut s0, mut w0) = (rec.pbar.clone(), rec.sbar.clone(), rec.wbar.clone());
    let (mut dp, mut ds, mut dw) = (rec.pbar.clone(), rec.sbar.clone(), rec.wbar.clone());
    let mut first_increment = true;
    for it in 2..=opts.max_iter {
        k0.copy_from(rec.k());
        l0.copy_from(rec.l());
        for i in 0..n_players {
            p0[i].copy_from(&rec.pbar[i]);
            s0[i].copy_from(&rec.sbar[i]);
        }
        w0.copy_from_slice(&rec.wbar);
        rec.step(costs, refs)?;
        change = rel(k0.as_ref(), rec.k()).max(rel(l0.as_mat(), rec.l().as_mat()));
        for i in 0..n_players {
            if !undiscounted[i] {
                change = change
                    .max(rel(p0[i].as_ref(), rec.pbar[i].as_ref()))
                    .max(rel(s0[i].as_mat(), rec.sbar[i].as_mat()))
                    .max((rec.wbar[i] - w0[i]).abs() / rec.wbar[i].abs().max(1.0));
                continue;
            }
            // δ_i = 1: the increment of this step against the previous one.
            let new_dp: Mat<f64> = &rec.pbar[i] - &p0[i];
            let new_ds: Col<f64> = &rec.sbar[i] - &s0[i];
            let new_dw = rec.wbar[i] - w0[i];
            if first_increment {
                change = f64::INFINITY;
            } else {
                change = change
                    .max(rel(dp[i].as_ref(), new_dp.as_ref()))
                    .max(rel(ds[i].as_mat(), new_ds.as_mat()))
                    .max((new_dw - dw[i]).abs() / new_dw.abs().max(1.0));
            }
            dp[i].copy_from(&new_dp);
            ds[i].copy_from(&new_ds);
            dw[i] = new_dw;
        }
        first_increment = false;
        if change <= opts.tol {
            // Unbounded: the value still moves by more than the tolerance per step.
            let unbounded: Vec<bool> = (0..n_players)
                .map(|i| {
                    let scale = |x: f64| opts.tol * x.max(1.0);
                    undiscounted[i]
                        && (dw[i].abs() > scale(rec.wbar[i].abs())
                            || dp[i].norm_max() > scale(rec.pbar[i].norm_max())
                            || ds[i].norm_max() > scale(rec.sbar[i].norm_max()))
                })
                .collect();
            let cost = x1.map(|x| {
                (0..n_players)
                    .map(|i| (!unbounded[i]).then(|| rec.value_at(i, x)))
                    .collect()
            });
            return Ok(KnownInfinite {
                k: mat_to_rows(rec.k()),
                l: rec.l().iter().copied().collect(),
                cost,
                unbounded,
                iterations: it,
                change,
            });
        }
    }
    Err(OracleError::NotConverged {
        iterations: opts.max_iter,
        change,
        tol: opts.tol,
    })
}

/// Products of at most this many multiply-adds run as plain loops: below it faer's `matmul`
/// spends more on its set-up (about 0.1 µs a call) than on the arithmetic. The oracle's
/// products are mostly of this size (n, m, p of a few).
const SMALL_PRODUCT: usize = 64;

/// dst = alpha·a·b (`Accum::Replace`) or dst += alpha·a·b (`Accum::Add`); each entry a dot
/// product in order of the inner index for a small product, faer's `matmul` otherwise.
fn product(
    mut dst: MatMut<'_, f64>,
    accum: Accum,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    alpha: f64,
) {
    let (rows, inner, cols) = (a.nrows(), a.ncols(), b.ncols());
    if rows * inner * cols > SMALL_PRODUCT {
        matmul(dst, accum, a, b, alpha, Par::Seq);
        return;
    }
    for j in 0..cols {
        for i in 0..rows {
            let mut acc = 0.0;
            for l in 0..inner {
                acc += a[(i, l)] * b[(l, j)];
            }
            dst[(i, j)] = match accum {
                Accum::Replace => alpha * acc,
                Accum::Add => dst[(i, j)] + alpha * acc,
            };
        }
    }
}

/// max |a − b| / max(max |b|, 1), entry by entry without a temporary; a NaN difference
/// propagates (no convergence).
fn rel(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    let (mut diff, mut size) = (0.0f64, 0.0f64);
    for j in 0..b.ncols() {
        for i in 0..b.nrows() {
            let d = (a[(i, j)] - b[(i, j)]).abs();
            if d > diff || d.is_nan() {
                diff = d;
            }
            size = size.max(b[(i, j)].abs());
        }
    }
    diff / size.max(1.0)
}

fn quad(a: MatRef<'_, f64>, x: ColRef<'_, f64>) -> f64 {
    let mut s = 0.0;
    for c in 0..a.ncols() {
        for r in 0..a.nrows() {
            s += x[r] * a[(r, c)] * x[c];
        }
    }
    s
}

fn dot(a: ColRef<'_, f64>, b: ColRef<'_, f64>) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| x * y).sum()
}
