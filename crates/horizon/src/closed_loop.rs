//! Closed-loop play on the data-driven one-step predictor, and its costs (interface.md).

use ddgame_game::Costs;
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{ColRef, Mat, MatRef, Par};
use multiversion::multiversion;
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
    /// Steps whose costs are in the sums (simulated, or repeating earlier ones to the bit):
    /// fewer than asked when the costs overflowed (without recording) or the inputs or outputs
    /// left the floating-point range.
    pub steps: usize,
}

/// Closed loops simulated side by side, one per lane. Each step of one loop waits for the step
/// before it, so a single loop runs at the latency of its sums; eight independent loops fill
/// the same time with eight times the work, and their sums vectorize across lanes.
pub const LANES: usize = 8;

/// Steps simulated before their costs are added up (buffers of CHUNK·(m + p)·LANES entries).
const CHUNK: usize = 128;

/// One number per lane.
type Lane = [f64; LANES];

/// A recorded closed loop: inputs (steps × m) and outputs (steps × p).
pub type InputsOutputs = (Mat<f64>, Mat<f64>);

/// Simulates `steps` steps from the window `z0` with the stacked gains (K, L), all players
/// together (rows in player order), and returns the costs; with `record`, also the inputs
/// (steps × m) and outputs (steps × p), cut at the last finite step. Cost: O(steps · d_0 (m + p))
/// plus one d_0 × d_0 eigenvalue problem, and only O(N) per step once the loop repeats itself
/// (see `simulate`); the loop runs as a batch of [`LANES`] whose other lanes repeat it, so
/// [`closed_loops`] is the call for several gains.
pub fn closed_loop(
    w: &WindowDynamics,
    costs: Costs<'_>,
    k: MatRef<'_, f64>,
    l: ColRef<'_, f64>,
    z0: ColRef<'_, f64>,
    steps: usize,
    record: bool,
) -> (ClosedLoop, Option<InputsOutputs>) {
    let (mut loops, traj) = simulate(w, costs, &[(k, l)], z0, steps, record, true);
    (loops.remove(0), traj)
}

/// [`closed_loop`] without recording for several gains (K, L) at once, [`LANES`] of them side
/// by side: each result is the one [`closed_loop`] gives for those gains, to the bit.
pub fn closed_loops(
    w: &WindowDynamics,
    costs: Costs<'_>,
    gains: &[(MatRef<'_, f64>, ColRef<'_, f64>)],
    z0: ColRef<'_, f64>,
    steps: usize,
) -> Vec<ClosedLoop> {
    gains
        .chunks(LANES)
        .flat_map(|batch| simulate(w, costs, batch, z0, steps, false, true).0)
        .collect()
}

/// Per lane: where its loop stands.
#[derive(Clone, Copy, Default)]
struct LaneState {
    /// Steps whose costs are in the running sums.
    done: usize,
    /// The inputs or outputs left the floating-point range.
    left_range: bool,
    /// The costs overflowed: further steps cannot change them.
    overflowed: bool,
    /// The loop repeats itself, and the costs of all its steps are in the sums.
    settled: bool,
}

impl LaneState {
    fn running(&self) -> bool {
        !(self.left_range || self.overflowed || self.settled)
    }
}

/// The closed loops of up to [`LANES`] gains, each lane as a loop of its own would run; with
/// `record` (one gain only), also its inputs and outputs.
///
/// With `settle`, a lane that repeats itself at the end of a chunk ([`repeats_after`]: its
/// next window is, to the bit, the window P steps before) is simulated no further: every later
/// step repeats the step P before it, so only the discounted sums move, and
/// [`finish_periodic`] adds them up with the operations of [`add_chunk_costs`]. The results
/// are the same bits as without `settle`. Each step depends only on its window, so this is
/// exact whatever the dynamics. In the paper's sweep T = 1..50, 50 of the 56 lanes repeat at the
/// end of the first chunk of 128 steps, with periods of 1 to 10 steps.
fn simulate(
    w: &WindowDynamics,
    costs: Costs<'_>,
    gains: &[(MatRef<'_, f64>, ColRef<'_, f64>)],
    z0: ColRef<'_, f64>,
    steps: usize,
    record: bool,
    settle: bool,
) -> (Vec<ClosedLoop>, Option<InputsOutputs>) {
    let lanes = gains.len();
    assert!((1..=LANES).contains(&lanes), "1 to {LANES} gains per batch");
    assert!(!record || lanes == 1, "only a single loop is recorded");
    let (m, p, t_ini) = (w.m, w.p, w.t_ini);
    let um = t_ini * m;
    // Lanes beyond the gains given repeat the last one; their results are dropped.
    let maps: Vec<StepMap> = (0..LANES)
        .map(|lane| {
            let (k, l) = gains[lane.min(lanes - 1)];
            StepMap::new(w, k, l)
        })
        .collect();
    let map = StepLanes::interleave(&maps);
    let terms = CostTerms::new(costs, p);
    let n = terms.output.len();
    // The windows of a chunk's steps, as a history of [u; y] per step: step k of the chunk
    // sees the T_ini steps before it and writes its own [u; y] after them, so that no window
    // is ever shifted.
    let mut hist = History {
        t_ini,
        m,
        p,
        uy: vec![[0.0; LANES]; (t_ini + CHUNK) * (m + p)],
    };
    for s in 0..t_ini {
        for c in 0..m {
            hist.uy[s * (m + p) + c] = [z0[s * m + c]; LANES];
        }
        for c in 0..p {
            hist.uy[s * (m + p) + m + c] = [z0[um + s * p + c]; LANES];
        }
    }
    let mut sums = RunningSums {
        acc: vec![[0.0; LANES]; n],
        disc: vec![[1.0; LANES]; n],
    };
    let mut state = [LaneState::default(); LANES];
    let mut traj = record.then(|| (Mat::<f64>::zeros(steps, m), Mat::<f64>::zeros(steps, p)));
    // Two passes per chunk of steps: first the recursions themselves (u and y of a step wait
    // only for the window), then the stage costs of the chunk's steps and the discounted
    // running sums, each lane's sums in the order a loop of its own would add them.
    let mut chunk_start = 0;
    while chunk_start < steps && state[..lanes].iter().any(LaneState::running) {
        let chunk = CHUNK.min(steps - chunk_start);
        // Steps of the chunk each lane takes: all of them while it runs.
        let mut len: [usize; LANES] =
            std::array::from_fn(|lane| if state[lane].running() { chunk } else { 0 });
        simulate_chunk(&map, &mut hist, chunk, &mut len);
        let left: [bool; LANES] =
            std::array::from_fn(|lane| state[lane].running() && len[lane] < chunk);
        let overflowed = add_chunk_costs(&terms, &hist, &mut sums, &mut len, !record);
        for (lane, st) in state.iter_mut().enumerate() {
            st.done += len[lane];
            st.left_range |= left[lane];
            st.overflowed |= overflowed[lane];
        }
        if let Some(traj) = traj.as_mut() {
            for k in 0..len[0] {
                record_step(traj, chunk_start + k, hist.step(t_ini + k), 0);
            }
        }
        if settle && chunk_start + chunk < steps {
            let last = t_ini + chunk - 1;
            let period: [Option<usize>; LANES] = std::array::from_fn(|lane| {
                (state[lane].running() && len[lane] == chunk)
                    .then(|| repeats_after(&hist, last, lane))
                    .flatten()
            });
            if let Some(longest) = period.iter().flatten().max().copied() {
                // Stage costs of the steps `back` = 0..longest before the last, every lane.
                let mut e = vec![[0.0; LANES]; p];
                let stage: Vec<Vec<Lane>> = (0..longest)
                    .map(|back| {
                        let (us, ys) = hist.step(last - back).split_at(m);
                        (0..n)
                            .map(|i| stage_cost(&terms, i, us, ys, &mut e))
                            .collect()
                    })
                    .collect();
                for (lane, st) in state.iter_mut().enumerate() {
                    let Some(period) = period[lane] else { continue };
                    let from = st.done;
                    (st.done, st.overflowed) = finish_periodic(
                        &terms,
                        &mut sums,
                        &stage[..period],
                        lane,
                        from..steps,
                        !record,
                    );
                    st.settled = true;
                    if let Some(traj) = traj.as_mut() {
                        for k in from..st.done {
                            let back = back_in_period(k - from, period);
                            record_step(traj, k, hist.step(last - back), lane);
                        }
                    }
                }
            }
        }
        // The last T_ini steps are the window of the next chunk's first step.
        hist.uy
            .copy_within(chunk * (m + p)..(chunk + t_ini) * (m + p), 0);
        chunk_start += chunk;
    }
    let traj = traj.map(|(tu, ty)| {
        let done = state[0].done;
        (tu.get(..done, ..).to_owned(), ty.get(..done, ..).to_owned())
    });
    let loops = (0..lanes)
        .map(|lane| {
            let st = state[lane];
            let cost = sums
                .acc
                .iter()
                .map(|c| {
                    // A loop that left the floating-point range has an infinite cost.
                    let c = if st.left_range && !st.overflowed {
                        f64::INFINITY
                    } else {
                        c[lane]
                    };
                    c.is_finite().then_some(c)
                })
                .collect();
            let rho = spectral_radius(w, gains[lane].0);
            ClosedLoop {
                cost,
                spectral_radius: rho,
                // A NaN radius (failed eigenvalues) counts as divergent too.
                divergent: rho.is_nan() || rho >= 1.0,
                steps: st.done,
            }
        })
        .collect();
    (loops, traj)
}

/// Writes lane `lane` of a step's [u; y] (`uy`, m + p entries) as step `k` of the recording.
fn record_step((tu, ty): &mut InputsOutputs, k: usize, uy: &[Lane], lane: usize) {
    let m = tu.ncols();
    for r in 0..m {
        tu[(k, r)] = uy[r][lane];
    }
    for r in 0..ty.ncols() {
        ty[(k, r)] = uy[m + r][lane];
    }
}

/// Inputs and outputs of the steps of a chunk, after the T_ini steps before it.
struct History {
    t_ini: usize,
    m: usize,
    p: usize,
    /// [u; y] of each step, m + p entries per step.
    uy: Vec<Lane>,
}

impl History {
    /// [u; y] of step `at` of the history (the chunk's step k is at T_ini + k).
    fn step(&self, at: usize) -> &[Lane] {
        let w = self.m + self.p;
        &self.uy[at * w..(at + 1) * w]
    }
}

/// The players' stage costs as lists of terms x_a·c·x_b, in the order of
/// (y − l^i)ᵀ Q^i (y − l^i) + Σ_j (u^j)ᵀ R^{ij} u^j written out entry by entry.
struct CostTerms {
    /// Per player: (a, b, Q^i_ab) on the output errors e = y − l^i.
    output: Vec<Vec<(usize, usize, f64)>>,
    /// Per player: (a, b, R^{ij}_ab) on the inputs u (indices into all m of them).
    input: Vec<Vec<(usize, usize, f64)>>,
    reference: Vec<Vec<f64>>,
    discount: Vec<f64>,
}

impl CostTerms {
    fn new(costs: Costs<'_>, p: usize) -> CostTerms {
        let players = costs.players;
        let offsets = costs.input_offsets();
        let entries = |a: MatRef<'_, f64>, o: usize| -> Vec<(usize, usize, f64)> {
            (0..a.nrows())
                .flat_map(|r| (0..a.ncols()).map(move |c| (o + r, o + c, a[(r, c)])))
                .collect()
        };
        CostTerms {
            output: players.iter().map(|pl| entries(pl.q.as_ref(), 0)).collect(),
            input: players
                .iter()
                .map(|pl| {
                    pl.r.iter()
                        .zip(&offsets)
                        .flat_map(|(rij, &o)| entries(rij.as_ref(), o))
                        .collect()
                })
                .collect(),
            reference: players
                .iter()
                .map(|pl| {
                    let lref = pl.reference.constant().expect("constant reference");
                    (0..p).map(|a| lref[a]).collect()
                })
                .collect(),
            discount: players.iter().map(|pl| pl.discount).collect(),
        }
    }
}

/// Σ_k ½ δ_i^{k−1} × stage cost, and δ_i^k, per player and lane.
struct RunningSums {
    acc: Vec<Lane>,
    disc: Vec<Lane>,
}

/// Adds the stage costs of the chunk's steps 0..`len[lane]` to the running sums of each lane.
/// With `stop_on_overflow`, a lane whose sums stop being finite at step k stops there
/// (`len[lane]` becomes k + 1, its sums stay as they are at that step) and is returned as
/// overflowed. Compiled for AVX2 and the baseline (the same bits in each); see
/// [`simulate_chunk`] for why not AVX-512.
#[multiversion(targets("x86_64+avx2+fma"))]
fn add_chunk_costs(
    terms: &CostTerms,
    hist: &History,
    sums: &mut RunningSums,
    len: &mut [usize; LANES],
    stop_on_overflow: bool,
) -> [bool; LANES] {
    let mut overflowed = [false; LANES];
    // Every lane takes the steps before `all_on`; only a lane that stopped within the chunk
    // needs the masked update after that.
    let mut all_on = len.iter().copied().min().unwrap_or(0);
    let longest = len.iter().copied().max().unwrap_or(0);
    let mut e = vec![[0.0; LANES]; hist.p];
    for k in 0..longest {
        let (us, ys) = hist.step(hist.t_ini + k).split_at(hist.m);
        let on: [bool; LANES] = std::array::from_fn(|lane| k < len[lane]);
        for i in 0..terms.output.len() {
            let s = stage_cost(terms, i, us, ys, &mut e);
            let (acc, disc, delta) = (&mut sums.acc[i], &mut sums.disc[i], terms.discount[i]);
            if k < all_on {
                *acc = std::array::from_fn(|lane| acc[lane] + 0.5 * disc[lane] * s[lane]);
                *disc = std::array::from_fn(|lane| disc[lane] * delta);
            } else {
                for lane in 0..LANES {
                    if on[lane] {
                        acc[lane] += 0.5 * disc[lane] * s[lane];
                        disc[lane] *= delta;
                    }
                }
            }
        }
        if stop_on_overflow {
            // Lanes not taking this step add nothing.
            let mut probe = [0.0; LANES];
            for c in &sums.acc {
                let next = probe_finite(probe, c);
                probe = std::array::from_fn(|lane| if on[lane] { next[lane] } else { probe[lane] });
            }
            if probe.iter().sum::<f64>() != 0.0 {
                for lane in 0..LANES {
                    if probe[lane] != 0.0 {
                        overflowed[lane] = true;
                        len[lane] = k + 1;
                    }
                }
                all_on = all_on.min(k + 1);
            }
        }
    }
    overflowed
}

/// Player i's stage cost in every lane, (y − l^i)ᵀ Q^i (y − l^i) + Σ_j (u^j)ᵀ R^{ij} u^j term
/// by term in the order of [`CostTerms`]; the ½ comes with the discount. `e`: p lanes of scratch.
#[inline(always)]
fn stage_cost(terms: &CostTerms, i: usize, us: &[Lane], ys: &[Lane], e: &mut [Lane]) -> Lane {
    for (ea, (ya, la)) in e.iter_mut().zip(ys.iter().zip(&terms.reference[i])) {
        *ea = std::array::from_fn(|lane| ya[lane] - la);
    }
    let mut s = [0.0; LANES];
    for &(a, b, q) in &terms.output[i] {
        s = quad_term(s, &e[a], q, &e[b]);
    }
    for &(a, b, r) in &terms.input[i] {
        s = quad_term(s, &us[a], r, &us[b]);
    }
    s
}

/// The shortest period P ≤ [`MAX_PERIOD`] after which lane `lane` repeats itself from step
/// `last` of the history on: its next window (the T_ini steps up to `last`) is the window P
/// steps before, so that every later step is the step P before it, to the bit.
fn repeats_after(hist: &History, last: usize, lane: usize) -> Option<usize> {
    let t_ini = hist.t_ini;
    // The compared windows reach back to step last + 1 − T_ini − P of the history.
    let reach = (last + 1).saturating_sub(t_ini).min(MAX_PERIOD);
    (1..=reach).find(|&period| {
        (last + 1 - t_ini..=last).all(|at| {
            hist.step(at)
                .iter()
                .zip(hist.step(at - period))
                .all(|(a, b)| a[lane].to_bits() == b[lane].to_bits())
        })
    })
}

/// Periods [`repeats_after`] looks for; the paper's loops repeat with periods of 1 to 10.
const MAX_PERIOD: usize = 64;

/// Steps back from the last simulated one of the step `j` steps into the repetition.
fn back_in_period(j: usize, period: usize) -> usize {
    period - 1 - j % period
}

/// The steps `todo` of a lane that repeats itself with period P = stage.len(): step j of them
/// has the stage costs (per player) `stage[back_in_period(j, P)]`, and the running sums move as
/// [`add_chunk_costs`] moves them, term for term. With `stop_on_overflow` the lane stops at the
/// first step whose sums are not finite. Returns the steps now done and whether the sums
/// overflowed.
///
/// The steps end early once no term can move a sum any more ([`sums_frozen`]): the sums are
/// then final, to the bit. With the paper's discounts (0.8, 0.9) that happens 320–340 steps
/// into a loop. O(N) per step; allocates the lane's P × N stage costs and sums.
fn finish_periodic(
    terms: &CostTerms,
    sums: &mut RunningSums,
    stage: &[Vec<Lane>],
    lane: usize,
    todo: std::ops::Range<usize>,
    stop_on_overflow: bool,
) -> (usize, bool) {
    let (period, n) = (stage.len(), terms.discount.len());
    // This lane's numbers, contiguous: costs by steps back, then player.
    let costs: Vec<f64> = stage
        .iter()
        .flat_map(|s| s.iter().map(|c| c[lane]))
        .collect();
    let largest: Vec<f64> = (0..n)
        .map(|i| {
            (0..period)
                .map(|b| costs[b * n + i].abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let mut acc: Vec<f64> = sums.acc.iter().map(|c| c[lane]).collect();
    let mut disc: Vec<f64> = sums.disc.iter().map(|c| c[lane]).collect();
    let (from, mut result) = (todo.start, (todo.end, false));
    for k in todo {
        if sums_frozen(&acc, &disc, &largest, &terms.discount) {
            break;
        }
        let back = back_in_period(k - from, period);
        let s = &costs[back * n..(back + 1) * n];
        for i in 0..n {
            acc[i] += 0.5 * disc[i] * s[i];
            disc[i] *= terms.discount[i];
        }
        if stop_on_overflow && !acc.iter().all(|c| c.is_finite()) {
            result = (k + 1, true);
            break;
        }
    }
    for i in 0..n {
        (sums.acc[i][lane], sums.disc[i][lane]) = (acc[i], disc[i]);
    }
    result
}

/// True when no later step can change any sum: for each player, every term (½·disc)·s, with
/// |s| ≤ `largest` (the stage costs of the period) and disc non-increasing (discount in
/// (0, 1]), is below a quarter of an ulp of the sum, so that adding it rounds back to the sum.
/// |acc|·2^-54 is at most ulp(acc)/2 and, when acc is a power of two (the neighbor below is
/// then ulp/2 away), exactly ulp/4; rounding is monotone, so the bound of the largest term
/// bounds every term of every later step, and the sum does not move, so neither does the
/// bound. Sums near the subnormal range never count as frozen.
fn sums_frozen(acc: &[f64], disc: &[f64], largest: &[f64], discount: &[f64]) -> bool {
    const TWO_M54: f64 = 1.0 / (1u64 << 54) as f64;
    acc.iter()
        .zip(disc)
        .zip(largest.iter().zip(discount))
        .all(|((&a, &dc), (&s, &delta))| {
            a.is_finite()
                && a.abs() >= f64::MIN_POSITIVE / TWO_M54
                && s.is_finite()
                && delta > 0.0
                && delta <= 1.0
                && 0.5 * dc * s < a.abs() * TWO_M54
        })
}

/// probe + x·0 lane by lane: x·0 is ±0 for a finite x and NaN otherwise, so a probe summed
/// over several x stays 0 exactly where all of them are finite.
#[inline(always)]
fn probe_finite(probe: Lane, x: &Lane) -> Lane {
    std::array::from_fn(|lane| probe[lane] + x[lane] * 0.0)
}

/// s + x·q·y lane by lane, in that order.
#[inline(always)]
fn quad_term(s: Lane, x: &Lane, q: f64, y: &Lane) -> Lane {
    std::array::from_fn(|lane| s[lane] + x[lane] * q * y[lane])
}

/// [u_k; y_k] = C z_k + c of one loop, C ((m + p) × d_0) kept column by column.
///
/// y_k = G_z z + G_u (K z + L) = (G_z + G_u K) z + G_u L: with the closed-loop output map the
/// outputs of a step no longer wait for its inputs, and C = [K; G_z + G_u K], c = [L; G_u L].
struct StepMap {
    columns: Vec<f64>,
    offset: Vec<f64>,
}

impl StepMap {
    fn new(w: &WindowDynamics, k: MatRef<'_, f64>, l: ColRef<'_, f64>) -> StepMap {
        let (m, p) = (w.m, w.p);
        let a_y = &w.g_z + &w.g_u * k;
        StepMap {
            columns: (0..k.ncols())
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
        }
    }
}

/// The step maps of [`LANES`] loops side by side: `columns[j·(m + p) + r]` holds C_rj of
/// every lane, `offset[r]` c_r.
struct StepLanes {
    width: usize,
    columns: Vec<Lane>,
    offset: Vec<Lane>,
}

/// Rows of [u; y] summed together in one pass over the window: few enough that their sums
/// stay in registers.
const ROW_BLOCK: usize = 4;

impl StepLanes {
    fn interleave(maps: &[StepMap]) -> StepLanes {
        let side_by_side = |entries: &dyn Fn(&StepMap) -> &[f64]| -> Vec<Lane> {
            (0..entries(&maps[0]).len())
                .map(|x| std::array::from_fn(|lane| entries(&maps[lane])[x]))
                .collect()
        };
        StepLanes {
            width: maps[0].offset.len(),
            columns: side_by_side(&|s| &s.columns),
            offset: side_by_side(&|s| &s.offset),
        }
    }

    /// out = C z + c in every lane, each entry c_r + Σ_j C_rj z_j with the sum in order of j
    /// (as a dot product of row r would add it), for the window z = col(u_{k−T_ini}, …,
    /// u_{k−1}, y_{k−T_ini}, …, y_{k−1}) of `past`, the [u; y] of the T_ini steps before. The
    /// rows go in blocks of up to [`ROW_BLOCK`], each block one pass over z.
    #[inline(always)]
    fn apply(&self, past: &[Lane], m: usize, out: &mut [Lane]) {
        let mut start = 0;
        while start < self.width {
            match (self.width - start).min(ROW_BLOCK) {
                1 => self.rows::<1>(start, past, m, out),
                2 => self.rows::<2>(start, past, m, out),
                3 => self.rows::<3>(start, past, m, out),
                _ => self.rows::<ROW_BLOCK>(start, past, m, out),
            }
            start += ROW_BLOCK;
        }
    }

    /// Rows start..start + B of [`StepLanes::apply`].
    #[inline(always)]
    fn rows<const B: usize>(&self, start: usize, past: &[Lane], m: usize, out: &mut [Lane]) {
        let w = self.width;
        let mut acc = [[0.0; LANES]; B];
        let mut columns = self.columns.chunks_exact(w);
        // The inputs of the window first, then its outputs: the order of z.
        for (lo, hi) in [(0, m), (m, w)] {
            for uy in past.chunks_exact(w) {
                for (zj, cj) in uy[lo..hi].iter().zip(columns.by_ref()) {
                    for (a, c) in acc.iter_mut().zip(&cj[start..start + B]) {
                        *a = std::array::from_fn(|lane| a[lane] + c[lane] * zj[lane]);
                    }
                }
            }
        }
        for ((o, a), c) in out[start..start + B]
            .iter_mut()
            .zip(acc)
            .zip(&self.offset[start..])
        {
            *o = std::array::from_fn(|lane| a[lane] + c[lane]);
        }
    }
}

/// Steps 0..`chunk` of every lane: step k reads its window from the histories and appends its
/// u and y to them. A lane whose u or y leaves the floating-point range at step k stops there:
/// `len[lane]` (`chunk` for a running lane, 0 for a stopped one) becomes k. Compiled for AVX2
/// and the baseline (the same bits in each). Not for AVX-512: the eight lanes would fill one
/// vector, one chain of dependent sums instead of two; forced to AVX-512 on the benchmark
/// machine, closed-loop-1000 ran 1.20× slower.
#[multiversion(targets("x86_64+avx2+fma"))]
fn simulate_chunk(map: &StepLanes, hist: &mut History, chunk: usize, len: &mut [usize; LANES]) {
    let (t_ini, m, w) = (hist.t_ini, hist.m, map.width);
    for k in 0..chunk {
        let (past, next) = hist.uy[k * w..(k + t_ini + 1) * w].split_at_mut(t_ini * w);
        map.apply(past, m, next);
        let mut probe = [0.0; LANES];
        for x in next.iter() {
            probe = probe_finite(probe, x);
        }
        if probe.iter().sum::<f64>() != 0.0 {
            for (l, pr) in len.iter_mut().zip(probe) {
                // A closed loop that has left the floating-point range has no more steps.
                if *l == chunk && pr != 0.0 {
                    *l = k;
                }
            }
        }
    }
}

/// ρ(Uᵀ (F + E K) U): the closed loop restricted to B_{T_ini}, which it leaves invariant;
/// NaN where the eigenvalues fail. faer's real EVD runs on one thread here, not on faer's
/// global parallelism as `Mat::eigenvalues` would: the matrix is at most d_0 × d_0, and the
/// horizons already run side by side on the workers (the same algorithm, the same bits).
fn spectral_radius(w: &WindowDynamics, k: MatRef<'_, f64>) -> f64 {
    let a_cl = &w.f + &w.e * k;
    let restricted = w.basis.transpose() * (&a_cl * &w.basis);
    let n = restricted.nrows();
    if n == 0 {
        return 0.0;
    }
    let (mut re, mut im) = (Diag::<f64>::zeros(n), Diag::<f64>::zeros(n));
    let no = ComputeEigenvectors::No;
    let mut mem = MemBuffer::new(evd::evd_scratch::<f64>(
        n,
        no,
        no,
        Par::Seq,
        Default::default(),
    ));
    let (stack, params) = (MemStack::new(&mut mem), Default::default());
    match evd::evd_real(
        restricted.as_ref(),
        re.as_mut(),
        im.as_mut(),
        None,
        None,
        Par::Seq,
        stack,
        params,
    ) {
        Ok(()) => (0..n).map(|j| re[j].hypot(im[j])).fold(0.0, f64::max),
        Err(_) => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::{
        repeats_after, simulate, History, InputsOutputs, Lane, StepLanes, StepMap, CHUNK, LANES,
    };
    use crate::{window_gains, WindowDynamics};
    use ddgame_hankel::{predictors_for_horizon, RankOptions};
    use ddgame_testkit::paper_game;
    use faer::Mat;

    /// A history of one-entry steps (m = 1, p = 0) with the given values in lane 0.
    fn history(t_ini: usize, values: &[f64]) -> History {
        History {
            t_ini,
            m: 1,
            p: 0,
            uy: values.iter().map(|&v| [v; LANES]).collect(),
        }
    }

    #[test]
    fn a_window_seen_before_is_found_with_its_shortest_period() {
        // Period 3 from the start: the window of the step after the last (its last 2 steps)
        // is the window 3 steps before, and no shorter period fits.
        let cyclic = [1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0, 2.0];
        assert_eq!(repeats_after(&history(2, &cyclic), 7, 0), Some(3));
        // A constant tail: period 1 once T_ini + 1 steps agree, not before.
        let settling = [5.0, 4.0, 3.0, 3.0, 3.0];
        assert_eq!(repeats_after(&history(2, &settling), 4, 0), Some(1));
        assert_eq!(repeats_after(&history(3, &settling), 4, 0), None);
        // Bits, not values: −0 is not 0.
        let signed = [0.0, -0.0, 0.0, -0.0, 0.0];
        assert_eq!(repeats_after(&history(1, &signed), 4, 0), Some(2));
        // No step repeats.
        let growing: Vec<f64> = (0..40).map(|k| k as f64).collect();
        assert_eq!(repeats_after(&history(2, &growing), 39, 0), None);
        // Only the steps up to `last` count.
        assert_eq!(repeats_after(&history(2, &cyclic), 4, 0), Some(3));
    }

    /// Wherever `sums_frozen` says so, adding any term the bound covers leaves the sum as it is:
    /// sums of many magnitudes, powers of two among them (the neighbor below is closer there),
    /// terms of both signs up to the bound, and the bound itself just missed or just met.
    #[test]
    fn a_frozen_sum_is_moved_by_no_term_within_the_bound() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let (mut frozen, mut open) = (0, 0);
        for case in 0..200_000 {
            let exponent = (next() % 1200) as i32 - 600;
            let mantissa = if case % 4 == 0 {
                1.0
            } else {
                1.0 + (next() >> 12) as f64 / (1u64 << 52) as f64
            };
            let acc = mantissa * 2f64.powi(exponent) * if case % 3 == 0 { -1.0 } else { 1.0 };
            let largest =
                2f64.powi((next() % 200) as i32 - 100) * (1.0 + (next() % 1000) as f64 / 1000.0);
            let bound = acc.abs() / (1u64 << 54) as f64;
            // disc around the point where (½·disc)·largest meets the bound.
            let disc = 2.0 * bound / largest * (1.0 + ((next() % 2001) as f64 - 1000.0) * 1e-15);
            if !(disc > 0.0 && disc <= 1.0) {
                continue;
            }
            let delta = [0.7];
            if super::sums_frozen(&[acc], &[disc], &[largest], &delta) {
                frozen += 1;
                for s in [largest, -largest, largest * 0.999_999, -largest * 0.75] {
                    let term = 0.5 * disc * s;
                    assert_eq!(
                        (acc + term).to_bits(),
                        acc.to_bits(),
                        "acc {acc:e}, term {term:e}"
                    );
                }
            } else {
                open += 1;
            }
        }
        assert!(frozen > 1000 && open > 1000, "{frozen} frozen, {open} not");
        // Never frozen: a sum near the subnormal range, an infinite cost, a discount above 1.
        assert!(!super::sums_frozen(&[1e-300], &[1e-300], &[1.0], &[0.5]));
        assert!(!super::sums_frozen(
            &[1.0],
            &[1e-30],
            &[f64::INFINITY],
            &[0.5]
        ));
        assert!(!super::sums_frozen(&[1.0], &[1e-30], &[1.0], &[1.5]));
    }

    /// The first step from which a recorded loop repeats itself with a period ≤ 64, if any.
    fn repeats_from(traj: &InputsOutputs, t_ini: usize) -> Option<usize> {
        let (u, y) = traj;
        let row = |k: usize| -> Vec<u64> {
            (0..u.ncols())
                .map(|c| u[(k, c)].to_bits())
                .chain((0..y.ncols()).map(|c| y[(k, c)].to_bits()))
                .collect()
        };
        (t_ini..u.nrows()).find(|&last| {
            (1..=64.min(last + 1 - t_ini))
                .any(|period| (last + 1 - t_ini..=last).all(|at| row(at) == row(at - period)))
        })
    }

    /// Loops that repeat themselves give the same bits with and without `settle`: costs,
    /// radius, steps and the recorded inputs and outputs, for step counts around the chunk's
    /// length and for a loop (T = 1) whose costs overflow.
    #[test]
    fn settled_loops_give_the_bits_of_loops_simulated_to_the_end() {
        let (mut game, t_max, opts) = (paper_game(500, 1), 2 * LANES + 3, RankOptions::default());
        let (pred, _) = predictors_for_horizon(&game.data, game.t_ini, t_max, &opts).unwrap();
        let (w, z0) = (WindowDynamics::new(&pred), game.initial.stacked());
        let gains = window_gains(&pred, game.costs(), t_max, 1e12).unwrap();
        let pairs: Vec<_> = (1..=t_max).map(|t| (gains.k(t), gains.l(t))).collect();
        // Debug prints every f64 so that it reads back to the same bits (−0 included).
        let bits = |x: &dyn std::fmt::Debug| format!("{x:?}");
        let mut repeating = 0;
        // The paper's discounts (0.8, 0.9); none (the sums never freeze); one fast, one slow.
        for (discounts, steps) in [
            (None, 1),
            (None, CHUNK - 1),
            (None, CHUNK),
            (None, CHUNK + 1),
        ]
        .into_iter()
        .chain([(None, 1000), (None, 10_000), (Some([1.0, 1.0]), 3000)])
        .chain([(Some([0.3, 0.99]), 3000)])
        {
            if let Some(d) = discounts {
                for (pl, d) in game.players.iter_mut().zip(d) {
                    pl.discount = d;
                }
            }
            for (b, batch) in pairs.chunks(LANES).enumerate() {
                let run =
                    |settle| simulate(&w, game.costs(), batch, z0.as_ref(), steps, false, settle);
                assert_eq!(
                    bits(&run(true)),
                    bits(&run(false)),
                    "{steps} steps, batch {b}"
                );
            }
            for (t, pair) in pairs.iter().enumerate() {
                let run =
                    |settle| simulate(&w, game.costs(), &[*pair], z0.as_ref(), steps, true, settle);
                let (settled, plain) = (run(true), run(false));
                assert_eq!(
                    bits(&settled),
                    bits(&plain),
                    "T = {}, {steps} steps, recorded",
                    t + 1
                );
                let traj: &(Mat<f64>, Mat<f64>) = plain.1.as_ref().unwrap();
                if discounts.is_none()
                    && steps == 1000
                    && repeats_from(traj, game.t_ini).is_some_and(|k| k < CHUNK)
                {
                    repeating += 1;
                }
            }
        }
        // The settled path is taken: most of these loops repeat within the first chunk.
        assert!(
            repeating >= t_max / 2,
            "{repeating} of {t_max} loops repeat within {CHUNK} steps"
        );
    }

    /// Every width, the constant ones and the general one, adds each row of each lane in the
    /// order of a dot product of that row: the results agree to the bit.
    #[test]
    fn step_lanes_add_like_a_dot_product_per_row() {
        let t_ini = 3;
        for width in 1..=12 {
            let (m, d0) = (width / 2, t_ini * width);
            let entry = |lane: usize, r: usize, j: usize| {
                ((r * 31 + j * 17 + lane * 7) % 23) as f64 / 7.0 - 1.3
            };
            let maps: Vec<StepMap> = (0..LANES)
                .map(|lane| StepMap {
                    columns: (0..d0)
                        .flat_map(|j| (0..width).map(move |r| entry(lane, r, j)))
                        .collect(),
                    offset: (0..width).map(|r| 0.1 * (r + lane) as f64 - 0.35).collect(),
                })
                .collect();
            let lanes = StepLanes::interleave(&maps);
            // z = col(u…, y…) in window order, and the same numbers as [u; y] per step.
            let z: Vec<Lane> = (0..d0)
                .map(|j| std::array::from_fn(|lane| ((j + 3 * lane) as f64 * 0.77).sin() * 1e3))
                .collect();
            let p = width - m;
            let past: Vec<Lane> = (0..t_ini)
                .flat_map(|s| {
                    let z = &z;
                    (0..m)
                        .map(move |c| z[s * m + c])
                        .chain((0..p).map(move |c| z[t_ini * m + s * p + c]))
                })
                .collect();
            let mut out = vec![[f64::NAN; LANES]; width];
            lanes.apply(&past, m, &mut out);
            for lane in 0..LANES {
                for (r, o) in out.iter().enumerate() {
                    let dot: f64 = (0..d0).map(|j| entry(lane, r, j) * z[j][lane]).sum();
                    assert_eq!(
                        o[lane].to_bits(),
                        (maps[lane].offset[r] + dot).to_bits(),
                        "width {width}, lane {lane}, row {r}"
                    );
                }
            }
        }
    }
}
