//! Algorithm 1: the backward recursion (1-1)–(1-5), allocation-free per solve.

use ddgame_game::{input_offsets, mat_to_rows, Costs};
use ddgame_hankel::Predictors;
use ddgame_pinv::StageInverse;
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::reborrow::*;
use faer::{Accum, Col, ColRef, Mat, MatMut, MatRef, Par};
use multiversion::multiversion;
use serde::{Deserialize, Serialize};

use crate::equilibrium::{stage, Equilibrium, PlayerValue};
use crate::BackwardError;

/// The sizes a [`Solver`] is built for.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Dims {
    /// m_i for each player; one entry more than the game has players is the block of m_w
    /// exogenous channels that follow the players' inputs in ũ_t = col(u^1_t, …, u^N_t, w_t),
    /// whose values [`Solver::solve_exogenous`] is given.
    pub inputs: Vec<usize>,
    /// p, the number of outputs.
    pub outputs: usize,
    /// T_ini.
    pub t_ini: usize,
    /// The longest horizon the solver can take.
    pub t_max: usize,
}

impl Dims {
    /// The sizes of `game` for horizons up to `t_max`.
    pub fn for_game(game: &ddgame_game::Game, t_max: usize) -> Dims {
        let exogenous = game.exogenous.channels();
        Dims {
            inputs: game
                .players
                .iter()
                .map(|p| p.inputs)
                .chain((exogenous > 0).then_some(exogenous))
                .collect(),
            outputs: game.p(),
            t_ini: game.t_ini,
            t_max,
        }
    }

    /// m = Σ m_i.
    pub fn m(&self) -> usize {
        self.inputs.iter().sum()
    }

    /// d_{t−1} = T_ini(m + p) + (t − 1)m, the length of U_{t−1}.
    pub fn d(&self, t: usize) -> usize {
        self.t_ini * (self.m() + self.outputs) + (t - 1) * self.m()
    }

    /// The f64 elements a [`Solver`] of these sizes and settings holds: N·d_max² for the P^i,
    /// the gains m·Σ_t d_{t−1}, the gathered factors 2N·b(p + 2m)·d_max
    /// ([`SolverSettings::deferred_stages`]), and O((p + m)·d_max) scratch. Computed without
    /// overflow, so that a caller can refuse absurd sizes before [`Solver::new`] allocates them.
    pub fn elements(&self, settings: &SolverSettings) -> u128 {
        let (m, p, n) = (
            self.m() as u128,
            self.outputs as u128,
            self.inputs.len() as u128,
        );
        let d0 = self.t_ini as u128 * (m + p);
        let t = self.t_max as u128;
        let d_max = d0 + t * m;
        let gains = m * (t * d0 + m * t * t.saturating_sub(1) / 2);
        let k = p + 2 * m;
        let b = deferred_stages(settings.deferred_stages, k as usize, self.t_max) as u128;
        let gathered = (2 * n * b).saturating_mul(k).saturating_mul(d_max);
        n.saturating_mul(d_max)
            .saturating_mul(d_max)
            .saturating_add(gains)
            .saturating_add(gathered)
            .saturating_add((2 * k + n + 2 * m + 4).saturating_mul(d_max + 1))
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
    /// Stages whose P^i updates are gathered into one product (see [`Solver`]); `None` picks
    /// ⌊48 / (p + 2m)⌋, so that the gathered product has inner size up to 48; 1 updates every
    /// stage on its own. Either way clamped to 1…min(8, T_max).
    #[serde(default)]
    pub deferred_stages: Option<usize>,
}

fn seq() -> Par {
    Par::Seq
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            max_condition: 1e12,
            par: Par::Seq,
            deferred_stages: None,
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
/// benchmarks' GFLOP/s. Per stage with d = d_{t−1}: N players × [(p + 2m)d² for the upper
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
/// 1. V = [G_{t,u^i}ᵀ Q^i]_i (m × p) and (V G_t)ᵀ give the rows of G_tᵀ Q^i G_t that H̃_t, g̃_t
///    need; H̃_t = V G_{t,u} + [δ_i (P^i_{t+1})_{u^i,u}]_i + diag(R^{ii}) (eq. 2-1-1).
///    Each player's block (H̃_t)_{u^i,u^i} must be positive definite (checked by Cholesky), or the
///    stationary point is not a best response and the stage is reported as not convex.
/// 2. H̃_t is factored once (LU) and inverted explicitly (it is m × m); κ₁(H̃_t) is checked
///    before [K_t | L_t] = H̃_t^{-1} [g̃_t | g̃'_t] is trusted.
/// 3. Ĝ = G_t 𝐊_t = G_{t,I} + G_{t,u} K_t, never multiplying by the identity block of 𝐊_t.
/// 4. Per player, with M^i = R^i + δ_i P^i_22 (R^i = blockdiag_j R^{ij}) and
///    Z^i = ½ M^i K_t + δ_i P^i_21:
///    P^i_t = δ_i P^i_11 + Ĝᵀ Q^i Ĝ + K_tᵀ Z^i + Z^{iᵀ} K_t (eq. 1-3), only its upper triangle,
///    in place over P^i_11 (a product of inner size p + 2m, gathered over a few stages: below);
///    S^i_t = δ_i(S^i_1 + P^i_12 L_t) + Ĝᵀ Q^i e^i + K_tᵀ (M^i L_t + δ_i S^i_2) (eq. 1-4);
///    w^i_t = ½ e^{iᵀ}Q^i e^i + ½ L_tᵀ M^i L_t + δ_i L_tᵀ S^i_2 + δ_i w^i_{t+1} (eq. 1-5),
///    with e^i = G_{t,u} L_t − l^i_t.
///
/// Layout: everything a stage reads or writes in O(d) is a contiguous column of length d. P^i is
/// kept as its upper triangle, so P^i_12 = (P^i_21)ᵀ is m whole columns; K_t is stored as K_tᵀ
/// (d × m); the factors of the P update are [Ĝᵀ | K_tᵀ | Zᵀ] and α[(Q^iĜ)ᵀ | Zᵀ | K_tᵀ]
/// (d × (p + 2m), α = 1/(δ_i scale_i)); G_t comes as G_tᵀ from the predictors.
///
/// Gathered updates: a stage reads only the last m columns of P^i_{t+1}, so the updates of a
/// block of b consecutive stages (b = ⌊48 / (p + 2m)⌋, at most 8, or
/// [`SolverSettings::deferred_stages`]) reach the columns the block still reads at once and the
/// rest of the triangle in one product of inner size b(p + 2m) at the block's end: the same flops
/// (but for the full diagonal blocks of those columns, (p + 2m)((b − 1)m)² per stage at most),
/// with the triangle read and written once per block instead of once per stage (`Deferred`).
///
/// Cost per stage: N(p + 2m)d² + O(N(p² + m²)d) flops ([`solve_flops`]), so O(N(p+m)T³m²)
/// per solve. Memory: one d_max × d_max matrix per player (P is updated in place, so no second
/// buffer is needed), the gains of every stage, 2b(p + 2m)·d_max per player for the gathered
/// factors, and O((p + m)d_max) scratch. Nothing of size T² × d² is ever held.
pub struct Solver {
    dims: Dims,
    offsets: Vec<usize>,
    settings: SolverSettings,
    /// Upper triangle of P^i up to a factor: P^i = scale_i · p[i] (the leading d_t × d_t block
    /// is live, with updates of the current block pending in `deferred`; entries below the
    /// diagonal are scratch). The factor carries the discount δ_i of each stage, so that the
    /// update P^i_t = δ_i P^i_11 + (product) never needs a separate pass over the triangle.
    p: Vec<Mat<f64>>,
    scale: Vec<f64>,
    /// Where `scale` may go before the stored values absorb it: [2^-500, 2^500] (narrowed in
    /// the unit tests, so that absorption happens within a few stages).
    scale_range: std::ops::RangeInclusive<f64>,
    /// Absorptions of the factor in the last solve (unit tests only).
    #[cfg(test)]
    absorptions: usize,
    s: Vec<Col<f64>>,
    w: Vec<f64>,
    /// K_tᵀ for t = 1..T_max (d_{t−1} × m each) and L_t as the columns of `l`.
    kt: Vec<Mat<f64>>,
    l: Mat<f64>,
    /// Stage scratch: V (m × p), (V G_t)ᵀ (d_t × m), H̃_t.
    v: Mat<f64>,
    vgt: Mat<f64>,
    h: Mat<f64>,
    /// H̃_t^{-1}, κ₁(H̃_t) and the own-block test.
    inv: StageInverse,
    /// g̃_tᵀ (d × m) and g̃'_t.
    rhs_k: Mat<f64>,
    rhs_l: Col<f64>,
    /// [Ĝᵀ | K_tᵀ] (d_max × (p + m)), shared by the players' factors of the P update, and
    /// αQ^i (p × p) for the right one.
    left: Mat<f64>,
    qa: Mat<f64>,
    /// The P^i updates of the current block of stages, gathered.
    deferred: Deferred,
    m_i: Mat<f64>,
    gul: Col<f64>,
    e: Col<f64>,
    qe: Col<f64>,
    a: Col<f64>,
    /// Horizon of the last successful solve (0: none).
    solved: usize,
    /// N, the players of the last solve's costs (the entries of `dims.inputs` beyond them are
    /// exogenous).
    players: usize,
    info: SolveInfo,
}

impl Solver {
    /// Allocates every buffer for games of these sizes: [`Dims::elements`] f64.
    pub fn new(dims: Dims, settings: SolverSettings) -> Solver {
        let m = dims.m();
        let p = dims.outputs;
        let n = dims.inputs.len();
        let d_max = dims.d(dims.t_max + 1);
        let offsets = input_offsets(dims.inputs.iter().copied());
        let k = p + 2 * m;

        Solver {
            offsets,
            settings,
            p: (0..n).map(|_| Mat::zeros(d_max, d_max)).collect(),
            scale: vec![1.0; n],
            scale_range: SCALE_MIN..=SCALE_MAX,
            #[cfg(test)]
            absorptions: 0,
            s: (0..n).map(|_| Col::zeros(d_max)).collect(),
            w: vec![0.0; n],
            kt: (1..=dims.t_max).map(|t| Mat::zeros(dims.d(t), m)).collect(),
            l: Mat::zeros(m, dims.t_max),
            v: Mat::zeros(m, p),
            vgt: Mat::zeros(d_max, m),
            h: Mat::zeros(m, m),
            inv: StageInverse::new(m),
            rhs_k: Mat::zeros(d_max, m),
            rhs_l: Col::zeros(m),
            left: Mat::zeros(d_max, p + m),
            qa: Mat::zeros(p, p),
            deferred: Deferred::new(
                n,
                d_max,
                k,
                deferred_stages(settings.deferred_stages, k, dims.t_max),
            ),
            m_i: Mat::zeros(m, m),
            gul: Col::zeros(p),
            e: Col::zeros(p),
            qe: Col::zeros(p),
            a: Col::zeros(m),
            solved: 0,
            players: n,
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
        self.solve_inner(pred, costs, horizon, None)
    }

    /// Algorithm 1 with exogenous channels: `dims.inputs` has one entry m_w beyond the players of
    /// `costs`, and `w` (m_w × T or more) holds w_1 … w_T, the known future of those channels.
    ///
    /// The channels are the inputs of a pseudo-player who does not optimize: at stage t the rows
    /// of H̃_t ũ_t = g̃_t U_{t−1} + g̃'_t that belong to w are replaced by w_t = w_t, so that
    /// (eq. 2-1-1 for the players' rows)
    ///
    /// H̃_{vv} u_t = g̃_v U_{t−1} + g̃'_v − H̃_{vw} w_t,
    ///
    /// i.e. 𝐊_t = [I; K_t; 0] and 𝐋_t = [0; L_t; w_t] in (1-3)–(1-5): the players' K_t is
    /// unchanged in form, their L_t takes the term −H̃_{vv}^{-1} H̃_{vw} w_t, and through P^i, S^i
    /// of later stages every w_s with s ≥ t. The windows U_{t−1} hold past w like past u. The
    /// gains returned ([`Solver::k`], [`Solver::l`]) have the m + m_w rows of ũ_t: the last m_w
    /// rows of K_t are 0, those of L_t are w_t. The pseudo-player pays nothing and no convexity
    /// is asked of it; κ₁ is that of the whole m + m_w matrix.
    pub fn solve_exogenous(
        &mut self,
        pred: &Predictors,
        costs: Costs<'_>,
        horizon: usize,
        w: MatRef<'_, f64>,
    ) -> Result<SolveInfo, BackwardError> {
        self.solve_inner(pred, costs, horizon, Some(w))
    }

    fn solve_inner(
        &mut self,
        pred: &Predictors,
        costs: Costs<'_>,
        horizon: usize,
        w: Option<MatRef<'_, f64>>,
    ) -> Result<SolveInfo, BackwardError> {
        self.solved = 0;
        self.check(pred, costs, horizon, w)?;
        self.players = costs.players.len();
        let mut info = SolveInfo {
            horizon,
            max_condition: 0.0,
            worst_stage: horizon,
        };
        self.deferred.restart();
        #[cfg(test)]
        {
            self.absorptions = 0;
        }
        for t in (1..=horizon).rev() {
            self.deferred.enter_stage(&self.dims, t, horizon);
            let w_t = w.map(|w| w.col(t - 1));
            let kappa = run_stage(self, pred, costs, t, t == horizon, w_t)?;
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
        w: Option<MatRef<'_, f64>>,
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
        let n = costs.players.len();
        let same_inputs = costs.players.iter().map(|p| p.inputs).eq(dims
            .inputs
            .iter()
            .copied()
            .take(n));
        let exogenous = dims.inputs.get(n..).unwrap_or(&[]);
        match (exogenous, w) {
            ([], None) => {}
            (&[mw], Some(w)) if w.nrows() == mw && w.ncols() >= horizon => {}
            (&[mw], Some(w)) => {
                return Err(BackwardError::Dimensions(format!(
                    "the exogenous future is {}×{}, expected m_w = {mw} rows and at least T = {horizon} columns",
                    w.nrows(),
                    w.ncols()
                )))
            }
            _ => {
                return Err(BackwardError::Dimensions(format!(
                    "solver built for inputs {:?}: {} players and {} exogenous blocks, {} future given",
                    dims.inputs,
                    n,
                    exogenous.len(),
                    if w.is_some() { "a" } else { "no" }
                )))
            }
        }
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
        if let Some((player, stages)) = costs.short_reference(horizon) {
            return Err(BackwardError::ReferenceTooShort {
                player,
                stages,
                horizon,
            });
        }
        Ok(())
    }

    /// Facts of the last solve.
    pub fn info(&self) -> SolveInfo {
        self.info
    }

    /// Horizon of the last successful solve, or 0.
    pub fn horizon(&self) -> usize {
        self.solved
    }

    fn assert_solved(&self) {
        assert!(
            self.solved > 0,
            "no successful solve: the last one failed or none ran"
        );
    }

    /// K_t of the last solve (m × d_{t−1}; a row-major view, K_tᵀ is what is stored).
    pub fn k(&self, t: usize) -> MatRef<'_, f64> {
        assert!(
            t >= 1 && t <= self.solved,
            "stage {t} outside the last solve (horizon {})",
            self.solved
        );
        self.kt[t - 1].transpose()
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

    /// J^{i*} = ½ U_0ᵀ P^i_1 U_0 + (S^i_1)ᵀ U_0 + w^i_1 (Theorem 2) at the window `u0` (d_0
    /// entries) after the last successful solve. Panics without one, as [`Solver::k`] does: the
    /// buffers of a failed solve hold a partial recursion, not a value.
    pub fn cost(&self, player: usize, u0: ColRef<'_, f64>) -> f64 {
        self.assert_solved();
        let d = self.dims.d(1);
        assert_eq!(
            u0.nrows(),
            d,
            "the window has {} entries, d_0 = {d}",
            u0.nrows()
        );
        let (p, s) = (self.p[player].as_ref(), &self.s[player]);
        let mut quad = 0.0;
        for c in 0..d {
            quad += p[(c, c)] * u0[c] * u0[c];
            for r in 0..c {
                quad += 2.0 * p[(r, c)] * u0[r] * u0[c];
            }
        }
        0.5 * self.scale[player] * quad + (0..d).map(|c| s[c] * u0[c]).sum::<f64>() + self.w[player]
    }

    /// P^i_1 (full, symmetric), S^i_1, w^i_1 of the last successful solve (panics without one).
    pub fn value(&self, player: usize) -> (Mat<f64>, Col<f64>, f64) {
        self.assert_solved();
        let d = self.dims.d(1);
        let p = self.p[player].as_ref();
        let scale = self.scale[player];
        let full = Mat::from_fn(d, d, |r, c| scale * sym(p, r, c));
        (full, self.s[player].get(..d).to_owned(), self.w[player])
    }

    /// The last solve as plain serde data, with costs at the window `u0`. Allocates.
    pub fn equilibrium(&self, u0: ColRef<'_, f64>) -> Equilibrium {
        let n = self.players;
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

/// One stage of the recursion on the solver's buffers; returns κ₁(H̃_t). `last` marks t = T (P, S,
/// w at T+1 are 0). Compiled for AVX-512, AVX2 and the baseline, the best chosen at run time, so
/// that the O(d) column loops of a stage run on wide vectors. `multiversion` builds its AVX-512
/// version for Ice Lake's set (VBMI, IFMA, GFNI, …) unless compiled with
/// `--cfg multiversion_allow_slow_avx512`; on CPUs with AVX-512 F/CD/BW/DQ/VL only, such as the
/// Xeon of the benchmark runs before 2026-12-17, the AVX2 version runs (forced to AVX-512 there:
/// backward sweeps 0.96–0.98×); the AMD host since has no AVX-512. Rust never fuses or reorders
/// floating-point operations, so every version gives the same bits.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
fn run_stage(
    solver: &mut Solver,
    pred: &Predictors,
    costs: Costs<'_>,
    t: usize,
    last: bool,
    w_t: Option<ColRef<'_, f64>>,
) -> Result<f64, BackwardError> {
    let par = solver.settings.par;
    let m = solver.dims.m();
    let p = solver.dims.outputs;
    let d = solver.dims.d(t);
    let dt = d + m;
    // G_tᵀ (d_t × p), column-major: its first d rows are G_{t,I}ᵀ, the last m are G_{t,u}ᵀ.
    let gt = pred.g(t).transpose();
    let (g_it, g_ut) = (gt.get(..d, ..), gt.get(d.., ..));

    // 1. V = [G_{u^i}ᵀ Q^i]_i, (VG)ᵀ, H̃_t and the right-hand sides [g̃ | g̃'].
    for (i, pl) in costs.players.iter().enumerate() {
        let o = solver.offsets[i];
        for r in o..o + pl.inputs {
            for k in 0..p {
                solver.v[(r, k)] = (0..p).map(|a| g_ut[(r, a)] * pl.q[(a, k)]).sum();
            }
        }
    }
    combine_columns(
        solver.vgt.get_mut(..dt, ..),
        gt,
        solver.v.transpose(),
        false,
    );
    let vgt = solver.vgt.get(..dt, ..);
    for (i, pl) in costs.players.iter().enumerate() {
        let (o, mi, delta) = (solver.offsets[i], pl.inputs, pl.discount);
        let pi = solver.p[i].as_ref();
        // δ_i P^i_{t+1} = δ_i scale_i · (stored triangle).
        let dp = delta * solver.scale[i];
        let l_t = pl.reference.at(t).expect("reference length checked");
        for r in o..o + mi {
            // g̃ column: −(G_tᵀQ^iG_t)_{..d, u^i} − δ (P^i_{t+1})_{..d, u^i}.
            let rhs = col_slice_mut(solver.rhs_k.as_mut(), r, d);
            let vg = col_slice(vgt, r, d);
            if last {
                rhs.iter_mut().zip(vg).for_each(|(y, v)| *y = -v);
            } else {
                let p12 = col_slice(pi, d + r, d);
                for ((y, v), q) in rhs.iter_mut().zip(vg).zip(p12) {
                    *y = -v - dp * q;
                }
            }
            for c in 0..m {
                let p22 = if last { 0.0 } else { sym(pi, d + r, d + c) };
                solver.h[(r, c)] = vgt[(d + c, r)] + dp * p22;
            }
            let s2 = if last { 0.0 } else { solver.s[i][d + r] };
            let vl: f64 = (0..p).map(|k| solver.v[(r, k)] * l_t[k]).sum();
            solver.rhs_l[r] = vl - delta * s2;
        }
        let rii = &pl.r[i];
        for r in 0..mi {
            for c in 0..mi {
                solver.h[(o + r, o + c)] += rii[(r, c)];
            }
        }
    }

    // The exogenous rows: w_t = w_t (K rows 0, L rows w_t), the pseudo-player's fixed input.
    if let Some(w_t) = w_t {
        let mv = m - w_t.nrows();
        for r in mv..m {
            col_slice_mut(solver.rhs_k.as_mut(), r, d).fill(0.0);
            for c in 0..m {
                solver.h[(r, c)] = if r == c { 1.0 } else { 0.0 };
            }
            solver.rhs_l[r] = w_t[r - mv];
        }
    }

    // Each player's stage problem must be strictly convex in their own input, or the
    // stationary point is no best response: the (i, i) block of H̃_t must be positive definite.
    for (i, pl) in costs.players.iter().enumerate() {
        let (o, mi) = (solver.offsets[i], pl.inputs);
        if !solver
            .inv
            .block_is_positive_definite(solver.h.as_ref(), o..o + mi)
        {
            return Err(BackwardError::NotConvex {
                stage: t,
                player: i,
            });
        }
    }

    // 2. Factor H̃_t once, judge it, and solve for K_t and L_t together:
    // K_tᵀ = g̃ᵀ H̃_t^{-ᵀ} straight into the left factor, L_t = H̃_t^{-1} g̃'.
    let kappa = solver.inv.invert(solver.h.as_ref());
    if !(kappa.is_finite() && kappa <= solver.settings.max_condition) {
        return Err(BackwardError::Singular {
            stage: t,
            condition: kappa,
            limit: solver.settings.max_condition,
        });
    }
    let (mut ghat_t, mut k_left) = solver.left.get_mut(..d, ..).split_at_col_mut(p);
    let inv = solver.inv.inverse();
    combine_columns(
        k_left.rb_mut(),
        solver.rhs_k.get(..d, ..),
        inv.transpose(),
        false,
    );
    for r in 0..m {
        solver.l[(r, t - 1)] = (0..m).map(|c| inv[(r, c)] * solver.rhs_l[c]).sum();
    }
    copy_columns(solver.kt[t - 1].as_mut(), k_left.rb());
    let l_t = solver.l.col(t - 1);

    // 3. Ĝᵀ = G_Iᵀ + K_tᵀ G_uᵀ into the first p columns of the left factor; G_u L_t.
    copy_columns(ghat_t.rb_mut(), g_it);
    combine_columns(ghat_t, k_left.rb(), g_ut, true);
    for k in 0..p {
        solver.gul[k] = (0..m).map(|r| g_ut[(r, k)] * l_t[r]).sum();
    }

    // 4. Value updates per player.
    for (i, pl) in costs.players.iter().enumerate() {
        let delta = pl.discount;
        let dp = delta * solver.scale[i];
        let l_ref = pl.reference.at(t).expect("reference length checked");
        // M^i = R^i + δ P^i_22 (full, symmetric).
        for r in 0..m {
            for c in 0..m {
                let p22 = if last {
                    0.0
                } else {
                    sym(solver.p[i].as_ref(), d + r, d + c)
                };
                solver.m_i[(r, c)] = dp * p22;
            }
        }
        for (j, rij) in pl.r.iter().enumerate() {
            let oj = solver.offsets[j];
            for r in 0..rij.nrows() {
                for c in 0..rij.ncols() {
                    solver.m_i[(oj + r, oj + c)] += rij[(r, c)];
                }
            }
        }
        // e = G_u L − l, Qe, a = M L + δ S_2.
        for k in 0..p {
            solver.e[k] = solver.gul[k] - l_ref[k];
        }
        for a in 0..p {
            solver.qe[a] = (0..p).map(|b| pl.q[(a, b)] * solver.e[b]).sum();
        }
        for r in 0..m {
            solver.a[r] = (0..m).map(|c| solver.m_i[(r, c)] * l_t[c]).sum();
        }
        let half_lml = 0.5 * dot(l_t, solver.a.as_ref());
        let mut s2_l = 0.0;
        if !last {
            for r in 0..m {
                solver.a[r] += delta * solver.s[i][d + r];
                s2_l += l_t[r] * solver.s[i][d + r];
            }
        }
        // w^i_t (eq. 1-5).
        let w_next = if last { 0.0 } else { solver.w[i] };
        solver.w[i] =
            0.5 * dot(solver.e.as_ref(), solver.qe.as_ref()) + half_lml + delta * (s2_l + w_next);

        // S^i_t (eq. 1-4), in place over S^i_1: δ(S_1 + P_12 L) + Ĝᵀ Qe + Kᵀ a, as axpys
        // over whole columns.
        {
            let (left, pi) = (solver.left.as_ref(), solver.p[i].as_ref());
            let si = col_slice_mut(solver.s[i].as_mut().as_mat_mut(), 0, d);
            if last {
                si.fill(0.0);
            } else {
                scale_in_place(si, delta);
                for r in 0..m {
                    axpy(si, dp * l_t[r], col_slice(pi, d + r, d));
                }
            }
            for k in 0..p {
                axpy(si, solver.qe[k], col_slice(left, k, d));
            }
            for r in 0..m {
                axpy(si, solver.a[r], col_slice(left, p + r, d));
            }
        }

        // P^i_t = δ P_11 + upper([Ĝᵀ | Kᵀ | Zᵀ] [(QĜ)ᵀ | Zᵀ | Kᵀ]ᵀ) (eq. 1-3), in place.
        // With P^i_{t+1} = scale · stored, P^i_t = (δ scale) · (stored_11 + product /
        // (δ scale)): the right factor takes 1/(δ scale) and the factor takes δ, so the
        // triangle is never rescaled in a separate pass. At t = T (P_{T+1} = 0) the product
        // replaces the triangle. Should the factor leave [2^-500, 2^500], the stored values
        // absorb it once (after Z has read P_12).
        let (alpha, absorb);
        (alpha, solver.scale[i], absorb) = if last {
            (1.0, 1.0, false)
        } else if solver.scale_range.contains(&dp) {
            (1.0 / dp, dp, false)
        } else {
            (1.0, 1.0, true)
        };
        // The factors go straight into the block's slot: [Ĝᵀ | Kᵀ] and
        // Zᵀ = ½ Kᵀ M + δ P_12 on the left; α(QĜ)ᵀ, αZᵀ, αKᵀ on the right.
        {
            let head = solver.left.get(..d, ..);
            let (mut left, mut right) = solver.deferred.slot(i, d);
            copy_columns(left.rb_mut().get_mut(.., ..p + m), head);
            for c in 0..m {
                let z = col_slice_mut(left.rb_mut(), p + m + c, d);
                if last {
                    z.fill(0.0);
                } else {
                    scaled_copy(z, dp, col_slice(solver.p[i].as_ref(), d + c, d));
                }
                for r in 0..m {
                    axpy(z, 0.5 * solver.m_i[(r, c)], col_slice(head, p + r, d));
                }
                scaled_copy(
                    col_slice_mut(right.rb_mut(), p + c, d),
                    alpha,
                    col_slice(left.rb(), p + m + c, d),
                );
                scaled_copy(
                    col_slice_mut(right.rb_mut(), p + m + c, d),
                    alpha,
                    col_slice(head, p + c, d),
                );
            }
            for b in 0..p {
                for a in 0..p {
                    solver.qa[(a, b)] = alpha * pl.q[(a, b)];
                }
            }
            combine_columns(
                right.get_mut(.., ..p),
                head.get(.., ..p),
                solver.qa.as_ref(),
                false,
            );
        }
        if absorb {
            solver.deferred.absorb(i, solver.p[i].as_mut(), d, dp);
            #[cfg(test)]
            {
                solver.absorptions += 1;
            }
        }
        solver
            .deferred
            .update(i, solver.p[i].as_mut(), d, t, last, par);
    }
    Ok(kappa)
}

/// The P^i updates of a block of consecutive stages, gathered into one product.
///
/// Stage t's update U^i_t = [Ĝᵀ | Kᵀ | Zᵀ][(QĜ)ᵀ | Zᵀ | Kᵀ]ᵀ has inner size k = p + 2m, and
/// a triangular product of inner size 6 reads and writes the whole triangle for few flops. For a
/// block of stages t0 ≥ t ≥ t_end, only the columns d_{t_end−1}..d_{t0} of P^i are read inside
/// the block (the last m columns of each P^i_{t+1}), so each stage updates those columns at once
/// (a d × k × (d − a_dim) product) and keeps its factors; the block's last stage then adds the
/// updates of all its stages to the leading a_dim = d_{t_end−1} triangle in one triangular
/// product of inner size (stages)·k. Every entry gets the same terms as stage by stage, in
/// another order (and the strip's diagonal block in full, whose lower half is scratch). Memory:
/// 2·d_max·(stages)·k f64 per player.
struct Deferred {
    /// Per player, the factors of the block's stages so far, side by side (d_max × stages·k);
    /// the right ones carry their stage's 1/(δ scale).
    lcat: Vec<Mat<f64>>,
    rcat: Vec<Mat<f64>>,
    /// Per player, the block's stages whose update of the leading triangle is pending, and
    /// whether that triangle holds values yet (not before the solve's first block is added).
    pending: Vec<usize>,
    fresh: Vec<bool>,
    /// k = p + 2m, the columns of one stage's factors.
    k: usize,
    /// Stages per block, the current block's last stage, and d_{block_end − 1}.
    block: usize,
    block_end: usize,
    a_dim: usize,
}

impl Deferred {
    fn new(players: usize, d_max: usize, k: usize, block: usize) -> Deferred {
        Deferred {
            lcat: (0..players).map(|_| Mat::zeros(d_max, block * k)).collect(),
            rcat: (0..players).map(|_| Mat::zeros(d_max, block * k)).collect(),
            pending: vec![0; players],
            fresh: vec![true; players],
            k,
            block,
            block_end: 0,
            a_dim: 0,
        }
    }

    /// A new solve: nothing pending, no triangle yet.
    fn restart(&mut self) {
        self.pending.fill(0);
        self.fresh.fill(true);
    }

    /// Opens a block at t = T and after each block's last stage.
    fn enter_stage(&mut self, dims: &Dims, t: usize, horizon: usize) {
        if t == horizon || t + 1 == self.block_end {
            self.block_end = (t + 1).saturating_sub(self.block).max(1);
            self.a_dim = dims.d(self.block_end);
        }
    }

    /// Where stage t puts player i's factors of its update (d = d_{t−1}): the block's next
    /// slot of `lcat[i]` and `rcat[i]`, d × k each.
    fn slot(&mut self, i: usize, d: usize) -> (MatMut<'_, f64>, MatMut<'_, f64>) {
        let k = self.k;
        let cols = self.pending[i] * k..(self.pending[i] + 1) * k;
        (
            self.lcat[i].get_mut(..d, cols.clone()),
            self.rcat[i].get_mut(..d, cols),
        )
    }

    /// Stage t's update of player i's P^i (d = d_{t−1}) from the factors in its slot. At t = T
    /// the columns a_dim..d are replaced, and the leading triangle is replaced at the end of the
    /// solve's first block (`fresh`). Allocates nothing.
    fn update(
        &mut self,
        i: usize,
        mut p: MatMut<'_, f64>,
        d: usize,
        t: usize,
        last: bool,
        par: Par,
    ) {
        let (k, a_dim, slot) = (self.k, self.a_dim, self.pending[i]);
        let cols = slot * k..(slot + 1) * k;
        if d > a_dim {
            add_strip(
                p.rb_mut().get_mut(..d, a_dim..d),
                self.lcat[i].get(..d, cols.clone()),
                self.rcat[i].get(a_dim..d, cols),
                last,
                par,
            );
        }
        if t == self.block_end {
            let n = (slot + 1) * k;
            triangular::matmul(
                p.get_mut(..a_dim, ..a_dim),
                BlockStructure::TriangularUpper,
                if self.fresh[i] {
                    Accum::Replace
                } else {
                    Accum::Add
                },
                self.lcat[i].get(..a_dim, ..n),
                BlockStructure::Rectangular,
                self.rcat[i].get(..a_dim, ..n).transpose(),
                BlockStructure::Rectangular,
                1.0,
                par,
            );
            self.pending[i] = 0;
            self.fresh[i] = false;
        } else {
            self.pending[i] = slot + 1;
        }
    }

    /// Multiplies what player i's P^i_{t+1} is stored as, before stage t's update (d = d_{t−1}),
    /// by `by`: the live upper triangle (rows ..=c of the columns c < d, the leading a_dim
    /// columns only once they hold values) and the right factors still pending.
    fn absorb(&mut self, i: usize, mut p: MatMut<'_, f64>, d: usize, by: f64) {
        let from = if self.fresh[i] { self.a_dim } else { 0 };
        for c in from..d {
            scale_in_place(col_slice_mut(p.rb_mut(), c, c + 1), by);
        }
        for c in 0..self.pending[i] * self.k {
            scale_in_place(col_slice_mut(self.rcat[i].as_mut(), c, self.a_dim), by);
        }
    }
}

/// out = l·rᵀ (`replace`) or out += l·rᵀ: a stage's update of the strip of columns its block
/// still reads (d × w, w ≤ bm, inner size k = p + 2m). For k ≤ 8 two columns of `out` at a
/// time take all k terms in one pass (k loads of l per row for 2k products): at these sizes
/// (w ≤ 16, k = 6 on the paper's game) faer's `matmul` spent about 3600 instructions a call on
/// its set-up (callgrind, `kernels backward-100-1t`), more than the product. A larger k, whose
/// product pays for the set-up, stays with faer's `matmul` on `par`, as the triangle's product
/// does. Compiled like [`run_stage`]. Allocates nothing.
#[multiversion(targets("x86_64+avx512f+avx512vl+avx2+fma", "x86_64+avx2+fma"))]
fn add_strip(
    mut out: MatMut<'_, f64>,
    l: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    replace: bool,
    par: Par,
) {
    let d = out.nrows();
    debug_assert_eq!(
        (l.nrows(), r.nrows(), r.ncols()),
        (d, out.ncols(), l.ncols())
    );
    if replace {
        for c in 0..out.ncols() {
            col_slice_mut(out.rb_mut(), c, d).fill(0.0);
        }
    }
    match l.ncols() {
        1 => strip_terms::<1>(out, l, r),
        2 => strip_terms::<2>(out, l, r),
        3 => strip_terms::<3>(out, l, r),
        4 => strip_terms::<4>(out, l, r),
        5 => strip_terms::<5>(out, l, r),
        6 => strip_terms::<6>(out, l, r),
        7 => strip_terms::<7>(out, l, r),
        8 => strip_terms::<8>(out, l, r),
        _ => matmul(out, Accum::Add, l, r.transpose(), 1.0, par),
    }
}

/// out += l·rᵀ with K = l.ncols() terms per entry, two columns of `out` per pass; each entry's
/// terms are added left to right and then to the entry.
#[inline(always)]
fn strip_terms<const K: usize>(mut out: MatMut<'_, f64>, l: MatRef<'_, f64>, r: MatRef<'_, f64>) {
    let (d, w) = out.shape();
    let x: [&[f64]; K] = std::array::from_fn(|t| col_slice(l, t, d));
    let row = |c: usize| -> [f64; K] { std::array::from_fn(|t| r[(c, t)]) };
    let sum = |i: usize, b: &[f64; K]| {
        let mut s = x[0][i] * b[0];
        for t in 1..K {
            s += x[t][i] * b[t];
        }
        s
    };
    let mut c = 0;
    while c + 1 < w {
        let (b0, b1) = (row(c), row(c + 1));
        let (y0, y1) = out.rb_mut().get_mut(.., c..c + 2).split_at_col_mut(1);
        let (y0, y1) = (col_slice_mut(y0, 0, d), col_slice_mut(y1, 0, d));
        for i in 0..d {
            y0[i] += sum(i, &b0);
            y1[i] += sum(i, &b1);
        }
        c += 2;
    }
    if c < w {
        let b = row(c);
        for (i, y) in col_slice_mut(out.rb_mut(), c, d).iter_mut().enumerate() {
            *y += sum(i, &b);
        }
    }
}

/// Entry (r, c) of a symmetric matrix kept as its upper triangle.
#[inline(always)]
fn sym(a: MatRef<'_, f64>, r: usize, c: usize) -> f64 {
    if r <= c {
        a[(r, c)]
    } else {
        a[(c, r)]
    }
}

/// Stages per deferred block: as asked, or ⌊[`DEFERRED_INNER`] / k⌋ for updates of inner size
/// k = p + 2m; either way 1…min([`MAX_DEFERRED`], T_max).
fn deferred_stages(asked: Option<usize>, k: usize, t_max: usize) -> usize {
    asked
        .unwrap_or(DEFERRED_INNER / k.max(1))
        .clamp(1, MAX_DEFERRED.min(t_max.max(1)))
}

/// Inner size the gathered product of a block aims at. Per flop, faer's triangular product
/// d × k × d runs about 1.5, 2.0 and 2.3 times as fast at k = 12, 24 and 48 as at k = 6
/// (d = 120…200, one core, benchmarks of 2026-12-17), the triangle being read and written once
/// per product. On whole solves the paper's game (k = 6) is fastest at 6–8 stages per block, the
/// large game (k = 20) at 2–3, the N = 16 grid game (k = 34) at 1 (2 is 1.11× slower).
const DEFERRED_INNER: usize = 48;
const MAX_DEFERRED: usize = 8;

/// Range of the factor `scale_i` of the stored P^i (2^-500 … 2^500): far from under- and
/// overflow of f64 for anything the triangle holds.
const SCALE_MIN: f64 = 3.054936363499605e-151;
const SCALE_MAX: f64 = 3.273390607896142e150;

/// The first `len` entries of column `c` (every column of a `Mat` has unit stride).
#[inline(always)]
fn col_slice(a: MatRef<'_, f64>, c: usize, len: usize) -> &[f64] {
    &a.col(c)
        .try_as_col_major()
        .expect("contiguous column")
        .as_slice()[..len]
}

/// The first `len` entries of column `c`, mutable.
#[inline(always)]
fn col_slice_mut(a: MatMut<'_, f64>, c: usize, len: usize) -> &mut [f64] {
    &mut a
        .col_mut(c)
        .try_as_col_major_mut()
        .expect("contiguous column")
        .as_slice_mut()[..len]
}

/// out = x·c, or out += x·c with `accumulate`: each column of `out` a sum of whole columns of
/// `x` (d × b, contiguous columns) weighted by a column of the small b × a matrix `c`. For the
/// tall, thin products of a stage (d × ≤ p + m times ≤ p + m × ≤ p) this beats a general
/// matmul, whose set-up costs more than the O(d·a·b) work. Allocates nothing.
#[inline(always)]
fn combine_columns(
    mut out: MatMut<'_, f64>,
    x: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    accumulate: bool,
) {
    let d = out.nrows();
    debug_assert_eq!(
        (x.nrows(), x.ncols(), c.ncols()),
        (d, c.nrows(), out.ncols())
    );
    for j in 0..out.ncols() {
        let o = col_slice_mut(out.rb_mut(), j, d);
        let mut terms = 0..x.ncols();
        if !accumulate {
            // 0 + c·x in one pass: the bits of clearing the column and adding the first term.
            match terms.next() {
                Some(k) => {
                    let ck = c[(k, j)];
                    o.iter_mut()
                        .zip(col_slice(x, k, d))
                        .for_each(|(y, x)| *y = 0.0 + ck * x);
                }
                None => o.fill(0.0),
            }
        }
        for k in terms {
            axpy(o, c[(k, j)], col_slice(x, k, d));
        }
    }
}

/// dst = src, column by column (both with contiguous columns, as every `Mat` and its column
/// ranges have): a slice copy per column instead of faer's general `copy_from`, whose set-up
/// outweighs the copy of a few columns of length d.
#[inline(always)]
fn copy_columns(mut dst: MatMut<'_, f64>, src: MatRef<'_, f64>) {
    let d = dst.nrows();
    debug_assert_eq!(dst.shape(), src.shape());
    for j in 0..dst.ncols() {
        col_slice_mut(dst.rb_mut(), j, d).copy_from_slice(col_slice(src, j, d));
    }
}

/// y = a·x over the shorter of the two.
#[inline(always)]
fn scaled_copy(y: &mut [f64], a: f64, x: &[f64]) {
    y.iter_mut().zip(x).for_each(|(y, x)| *y = a * x);
}

/// x = a·x.
#[inline(always)]
fn scale_in_place(x: &mut [f64], a: f64) {
    x.iter_mut().for_each(|x| *x *= a);
}

/// y += a·x over the shorter of the two.
#[inline(always)]
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    y.iter_mut().zip(x).for_each(|(y, x)| *y += a * x);
}

#[inline(always)]
fn dot(a: ColRef<'_, f64>, b: ColRef<'_, f64>) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    //! Absorbing the factor `scale` into the stored values with every term of P counting: with
    //! `scale_range` narrowed to [0.75, 4/3], discounts δ_i < 1 make the factor leave it every
    //! few stages, with updates of a block pending or not, while the default range is never left
    //! within these horizons (δ_i ≥ 0.5, T ≤ 20). Both solves must agree for every block size b.
    //! Tolerance: the absorbed and the carried factor differ by a few roundings per entry and
    //! absorption, passed on by the stage solves (κ_H); compared at 16·(T(p + 2m) + d_T)·ε·κ_H
    //! relative to the larger side, as in tests/deferred.rs.

    use std::cell::Cell;

    use super::*;
    use ddgame_hankel::{predictors_for_horizon, RankOptions};
    use ddgame_testkit::checks::{run_counted, same_solve, Case, SolveParts};
    use ddgame_testkit::{game_shapes, random_game};
    use proptest::prelude::*;

    fn parts(s: &Solver) -> SolveParts {
        SolveParts {
            k: (1..=s.horizon()).map(|t| s.k(t).to_owned()).collect(),
            l: (1..=s.horizon()).map(|t| s.l(t).to_owned()).collect(),
            values: (0..s.dims.inputs.len()).map(|i| s.value(i)).collect(),
        }
    }

    /// The value and the cost exist only after a successful solve; before one (or after a
    /// failed one, which resets the count first) they panic instead of reading the buffers.
    #[test]
    #[should_panic(expected = "no successful solve")]
    fn cost_needs_a_successful_solve() {
        let dims = Dims {
            inputs: vec![1, 1],
            outputs: 2,
            t_ini: 2,
            t_max: 3,
        };
        let s = Solver::new(dims.clone(), SolverSettings::default());
        s.cost(0, Col::<f64>::zeros(dims.d(1)).as_ref());
    }

    #[test]
    #[should_panic(expected = "no successful solve")]
    fn value_needs_a_successful_solve() {
        let dims = Dims {
            inputs: vec![1],
            outputs: 1,
            t_ini: 1,
            t_max: 2,
        };
        Solver::new(dims, SolverSettings::default()).value(0);
    }

    /// `add_strip` against faer's matmul for every inner size it specializes and one beyond,
    /// odd and even strip widths, added and replacing. Tolerance: k·ε times the sum of the
    /// magnitudes of an entry's terms (each side rounds its k products and sums once each).
    #[test]
    fn strip_update_is_the_product() {
        let f = |i: usize, j: usize, s: usize| ((i * 7 + j * 13 + s) % 17) as f64 / 8.5 - 1.0;
        for k in 1..=10 {
            for w in [1, 2, 5, 16] {
                for replace in [false, true] {
                    let d = 37;
                    let l = Mat::from_fn(d, k, |i, j| f(i, j, 1));
                    let r = Mat::from_fn(w, k, |i, j| f(i, j, 2) * 1e3);
                    let start = Mat::from_fn(d, w, |i, j| f(i, j, 3));
                    let mut ours = start.clone();
                    add_strip(ours.as_mut(), l.as_ref(), r.as_ref(), replace, Par::Seq);
                    let base = if replace { Mat::zeros(d, w) } else { start };
                    let reference = &base + &l * r.transpose();
                    let bound = base.norm_max() + l.norm_max() * r.norm_max() * k as f64;
                    let gap = (&ours - &reference).norm_max();
                    assert!(
                        gap <= (k + 1) as f64 * f64::EPSILON * bound,
                        "k = {k}, w = {w}, replace = {replace}: {gap:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn absorbing_the_factor_changes_nothing() {
        let absorbing = Cell::new(0usize);
        let counts = run_counted("absorption", 48, 0.5, game_shapes(20), |shape| {
            let rg = random_game(&shape);
            let (game, horizon) = (&rg.game, rg.horizon);
            let Ok((pred, _)) =
                predictors_for_horizon(&game.data, game.t_ini, horizon, &RankOptions::default())
            else {
                return Ok(Case::Skipped("predictors".into()));
            };
            let dims = Dims {
                inputs: game.players.iter().map(|p| p.inputs).collect(),
                outputs: game.p(),
                t_ini: game.t_ini,
                t_max: horizon,
            };
            let mut absorbed = 0;
            for b in 1..=8 {
                let settings = SolverSettings {
                    deferred_stages: Some(b),
                    ..Default::default()
                };
                let mut carried = Solver::new(dims.clone(), settings);
                let info = match carried.solve(&pred, game.costs(), horizon) {
                    Ok(info) => info,
                    Err(_) => return Ok(Case::Skipped("solver refused".into())),
                };
                prop_assert_eq!(carried.absorptions, 0);
                let mut narrow = Solver::new(dims.clone(), settings);
                narrow.scale_range = 0.75..=4.0 / 3.0;
                let got = narrow.solve(&pred, game.costs(), horizon);
                prop_assert!(got.is_ok(), "b = {}: {:?}", b, got);
                absorbed += narrow.absorptions;
                let k = dims.outputs + 2 * dims.m();
                let terms = (horizon * k + dims.d(horizon + 1)) as f64;
                let tol = 16.0 * terms * f64::EPSILON * info.max_condition.max(1.0);
                same_solve(&parts(&narrow), &parts(&carried), tol, &format!("b = {b}"))?;
            }
            absorbing.set(absorbing.get() + usize::from(absorbed > 0));
            Ok(Case::Ran)
        });
        // Games with δ_i < 1 (about half) absorb; the check must not pass vacuously.
        assert!(
            3 * absorbing.get() >= counts.ran,
            "only {} of {} cases absorbed",
            absorbing.get(),
            counts.ran
        );
    }
}
