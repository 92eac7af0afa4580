//! Order, lag and T_limit from the rank of H_L for increasing L (Assumption 1, design notes §5).
//!
//! For rich data from a controllable system, rank H_L = mL + rank O_L: rank H_L − mL rises to the
//! order n, reaches it at the lag, and stays there until the data run out of columns. By
//! Lemma 2 (Corollary 19 of the cited work) the depths with rank H_L = mL + n form an interval,
//! so T_limit comes from a bisection rather than one SVD per depth.

use ddgame_game::Trajectory;
use ddgame_pinv::{rank_of_singular_values, RankInfo, Tolerance};
use serde::{Deserialize, Serialize};

use crate::data::{columns, hankel_transposed, RowLayout};
use crate::noise::NoiseReport;
use crate::HankelError;

/// How ranks are judged and how much memory a probe may take.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RankOptions {
    /// Rank tolerance (default: σ > max(rows, cols)·ε·σ_1).
    pub tol: Tolerance,
    /// Largest data matrix (rows × columns, in f64 elements) a probe may build. Default 2^28 (2 GiB).
    pub max_elements: usize,
    /// Deepest L the T_limit search may probe (default: as deep as the data allow).
    pub max_depth: Option<usize>,
    /// Flops one probe of the T_limit search may cost ([`probe_flops`]); deeper depths are
    /// not probed, and T_limit is then reported as a lower bound. `None`: no limit (the full
    /// T_limit, whose deepest probes grow like the cube of the record). Default
    /// [`DEFAULT_PROBE_FLOPS`].
    pub probe_flops: Option<f64>,
}

/// Default work budget of one T_limit probe: 2·10⁹ flops, a few tenths of a second on one core.
/// The paper's 500 samples (deepest probe L = 166: 6·10⁸ flops) get the full T_limit; from
/// about 1000 samples on the search stops at the deepest affordable depth (L ≈ 230 at 1000
/// samples, 80 at 10⁴, 25 at 10⁵ with m + p = 4), which keeps `check` linear in the record.
pub const DEFAULT_PROBE_FLOPS: f64 = 2e9;

/// Flops of one rank probe of a rows × columns data matrix: its SVD without vectors
/// (bidiagonalization, 4·columns·rows², when columns ≥ rows) and a small decomposition of the
/// triangle (10·rows³).
pub fn probe_flops(rows: usize, columns: usize) -> f64 {
    let (r, c) = (rows as f64, columns as f64);
    4.0 * c.max(r) * r.min(c) * r.min(c) + 10.0 * r.min(c).powi(3)
}

impl Default for RankOptions {
    fn default() -> Self {
        RankOptions {
            tol: Tolerance::Default,
            max_elements: 1 << 28,
            max_depth: None,
            probe_flops: Some(DEFAULT_PROBE_FLOPS),
        }
    }
}

impl RankOptions {
    /// Whether the ranks of a record with this noise report are decided by the tolerance (exact
    /// data, or a tolerance the caller set) rather than against the noise.
    pub fn decided_by_tolerance(&self, noise: &crate::NoiseReport) -> bool {
        noise.exact || self.tol != Tolerance::Default
    }

    /// Refuses a data matrix larger than the budget before it is allocated.
    pub(crate) fn admit(&self, what: &str, rows: usize, cols: usize) -> Result<(), HankelError> {
        admit(self.max_elements, what, rows, cols)
    }
}

/// Refuses a `rows` × `cols` matrix (`what`) beyond `max_elements` entries.
pub(crate) fn admit(
    max_elements: usize,
    what: &str,
    rows: usize,
    cols: usize,
) -> Result<(), HankelError> {
    let asked = rows as u128 * cols as u128;
    if asked > max_elements as u128 {
        return Err(HankelError::Budget {
            what: what.into(),
            asked,
            allowed: max_elements as u128,
        });
    }
    Ok(())
}

/// The rank of H_L at one depth, with the singular values that decided it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepthRank {
    /// L, the number of block rows.
    pub depth: usize,
    /// (m + p)L.
    pub rows: usize,
    /// Columns of the mosaic at this depth.
    pub columns: usize,
    /// The numerical rank.
    pub rank: usize,
    /// mL + n, once n is known.
    pub expected: Option<usize>,
    /// Rank of the input rows U_L alone: mL when the inputs are persistently exciting of order L.
    pub input_rank: usize,
    /// The singular values at the cut and the threshold.
    pub info: RankInfo,
    /// All singular values of H_L, non-increasing.
    pub singular_values: Vec<f64>,
}

/// What the offline data say about the system (Assumption 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RankReport {
    /// n: rank H_L − mL once it has settled.
    pub order: usize,
    /// The smallest L with rank H_L − mL = n.
    pub lag: usize,
    /// The largest T with rank H_{T_ini+T} = m(T_ini + T) + n; 0 when no horizon is supported.
    pub t_limit: usize,
    /// True when the search stopped at the depth or memory cap, so T_limit is a lower bound.
    pub t_limit_capped: bool,
    /// Why the next depth fails, in words with its numbers.
    pub limit_reason: String,
    /// Every depth probed, in the order probed.
    pub probes: Vec<DepthRank>,
    /// Things worth a look: fragile rank gaps, badly scaled data, T_ini below the lag.
    pub warnings: Vec<String>,
}

/// A rank gap σ_r/σ_{r+1} below this makes a rank decision fragile, and is warned about.
pub const FRAGILE_GAP: f64 = 1e3;

impl DepthRank {
    /// The rank of H_L at `depth` with the singular values that decide it (one SVD of the
    /// (m + p)L × columns matrix, refused beyond `opts.max_elements`).
    pub fn probe(
        data: &[Trajectory],
        depth: usize,
        opts: &RankOptions,
    ) -> Result<DepthRank, HankelError> {
        if data.is_empty() || depth == 0 || columns(data, depth) == 0 {
            return Err(HankelError::Argument(format!(
                "depth {depth}: H_L has no columns (the longest trajectory has {} samples)",
                data.iter().map(Trajectory::len).max().unwrap_or(0)
            )));
        }
        probe(data, depth, opts)
    }
}

fn probe(data: &[Trajectory], depth: usize, opts: &RankOptions) -> Result<DepthRank, HankelError> {
    let m = data[0].u.ncols();
    let p = data[0].y.ncols();
    let rows = (m + p) * depth;
    let cols = columns(data, depth);
    opts.admit(&format!("rank probe at L = {depth}"), rows, cols)?;
    // All rows as "past", so that the input rows U_L come first and contiguous.
    let xt = hankel_transposed(data, depth, RowLayout::PastFuture { t_ini: depth });
    let (singular_values, input_rank) = if cols == 0 {
        (Vec::new(), 0)
    } else {
        // pinv's SVD keeps the accuracy the rank cut needs on very tall matrices.
        let s = ddgame_pinv::singular_values(xt.as_ref())?;
        let inputs = xt.get(.., ..m * depth);
        (s, ddgame_pinv::numerical_rank(inputs, opts.tol)?.rank)
    };
    let info = rank_of_singular_values(&singular_values, rows, cols, opts.tol);
    Ok(DepthRank {
        depth,
        rows,
        columns: cols,
        rank: info.rank,
        input_rank,
        expected: None,
        info,
        singular_values,
    })
}

/// Order and lag from rank H_L, L = 1, 2, … until rank H_L − mL stops growing.
pub(crate) fn order_and_lag(
    data: &[Trajectory],
    opts: &RankOptions,
    probes: &mut Vec<DepthRank>,
) -> Result<(usize, usize), HankelError> {
    let m = data[0].u.ncols();
    let mut prev = 0usize; // rank O_0 = 0
    for depth in 1.. {
        let pr = probe(data, depth, opts)?;
        let (rank, cols, rows, input_rank) = (pr.rank, pr.columns, pr.rows, pr.input_rank);
        probes.push(pr);
        // Too few columns for even the rank seen so far: the rank never settled.
        if cols < m * depth + prev {
            return Err(HankelError::OrderUndetermined {
                depth,
                detail: ran_out(depth, cols),
            });
        }
        if input_rank < m * depth {
            return Err(HankelError::InputsNotExciting {
                depth,
                rank: input_rank,
                needed: m * depth,
            });
        }
        if rank < m * depth + prev {
            return Err(HankelError::NotExciting {
                depth,
                rank,
                expected: m * depth + prev,
            });
        }
        // A rank capped by the column count says nothing about the order.
        if rank == cols && cols < rows {
            return Err(HankelError::OrderUndetermined {
                depth,
                detail: ran_out(depth, cols),
            });
        }
        let o = rank - m * depth;
        if o == prev {
            return Ok((prev, depth - 1));
        }
        prev = o;
    }
    unreachable!("the loop returns once the data run out of columns")
}

fn ran_out(depth: usize, cols: usize) -> String {
    format!(
        "rank H_L − mL kept growing until the data ran out of columns at L = {depth} ({cols} columns): \
         either more data are needed, or noise inflates the rank (then the singular-value gaps of \
         `check` show it, and a looser rank tolerance, --rank-tol, finds the order)"
    )
}

impl RankReport {
    /// Full report: order, lag, and T_limit with the probes that decided them, every rank by
    /// `opts.tol` (exact data, or an explicit tolerance).
    ///
    /// Cost: one SVD of H_L per probed depth: lag + 1 small ones, then O(log L) for T_limit.
    pub fn analyze(
        data: &[Trajectory],
        t_ini: usize,
        opts: &RankOptions,
    ) -> Result<RankReport, HankelError> {
        if data.is_empty() {
            return Err(HankelError::Argument("no offline data".into()));
        }
        let m = data[0].u.ncols();
        let mut probes = Vec::new();
        let (n, lag) = order_and_lag(data, opts, &mut probes)?;
        for pr in probes.iter_mut() {
            pr.expected = Some(m * pr.depth + n.min(pr.depth * data[0].y.ncols()));
        }
        let report = t_limit_search(data, t_ini, (n, lag), opts, probes, |depth| {
            probe(data, depth, opts)
        })?;
        Ok(report)
    }

    /// The report of noisy data: order and lag from the noise edge of `noise` (not exact), and
    /// every rank of the T_limit search decided against the noise ([`crate::noisy_rank`]).
    /// Cost: the shallow QRs of the noise report and one QR of H_L per probed depth.
    pub fn analyze_noisy(
        data: &[Trajectory],
        t_ini: usize,
        opts: &RankOptions,
        noise: &NoiseReport,
    ) -> Result<RankReport, HankelError> {
        let (n, lag) = crate::noise::order_and_lag_of(data, noise, t_ini, opts.max_elements)?;
        let mut report = t_limit_search(data, t_ini, (n, lag), opts, Vec::new(), |depth| {
            noisy_probe(data, depth, opts, noise)
        })?;
        report
            .warnings
            .retain(|w| !w.starts_with("fragile rank gap"));
        Ok(report)
    }
}

/// A depth probed against the noise, in the form of the exact probes.
fn noisy_probe(
    data: &[Trajectory],
    depth: usize,
    opts: &RankOptions,
    noise: &NoiseReport,
) -> Result<DepthRank, HankelError> {
    let (m, p) = (data[0].u.ncols(), data[0].y.ncols());
    let rows = (m + p) * depth;
    let cols = columns(data, depth);
    opts.admit(&format!("rank probe at L = {depth}"), rows, cols)?;
    let nr = crate::noisy_rank(data, depth, noise, opts.max_elements)?;
    let mut info = rank_of_singular_values(
        &nr.singular_values,
        p * depth,
        cols,
        Tolerance::Absolute(nr.threshold),
    );
    info.rank = nr.rank;
    Ok(DepthRank {
        depth,
        rows,
        columns: cols,
        rank: nr.rank,
        expected: None,
        input_rank: nr.input_rank,
        info,
        singular_values: nr.singular_values,
    })
}

/// T_limit by bisection between the lag and the deepest depth the columns, `opts.max_depth`
/// and the memory budget allow (Lemma 2: the depths with rank H_L = mL + n form an interval),
/// then the report's reason and warnings. `probe` decides one depth's rank.
fn t_limit_search(
    data: &[Trajectory],
    t_ini: usize,
    (n, lag): (usize, usize),
    opts: &RankOptions,
    mut probes: Vec<DepthRank>,
    probe: impl Fn(usize) -> Result<DepthRank, HankelError>,
) -> Result<RankReport, HankelError> {
    let m = data[0].u.ncols();
    let expected = |depth: usize| m * depth + n;
    // Deepest depth whose column count could carry rank mL + n, then the memory/depth caps.
    let max_len = data.iter().map(Trajectory::len).max().unwrap_or(0);
    let mut l_cols = 0;
    for depth in 1..=max_len {
        if columns(data, depth) >= expected(depth) {
            l_cols = depth;
        } else {
            break;
        }
    }
    let mut l_hi = l_cols;
    if let Some(cap) = opts.max_depth {
        l_hi = l_hi.min(cap);
    }
    let width = m + data[0].y.ncols();
    while l_hi > 0
        && (width * l_hi) as u128 * columns(data, l_hi) as u128 > opts.max_elements as u128
    {
        l_hi -= 1;
    }
    let memory_cap = l_hi;
    if let Some(budget) = opts.probe_flops {
        // The cost of a probe grows with the depth (until the columns run out): bisect on it.
        let affordable = |l: usize| probe_flops(width * l, columns(data, l)) <= budget;
        if !affordable(l_hi) {
            let (mut lo, mut hi) = (0, l_hi);
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if affordable(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            l_hi = lo.max(lag.min(l_hi));
        }
    }
    let capped = l_hi < l_cols;
    let cap_reason = if l_hi < memory_cap {
        format!(
            "search stopped at L = {l_hi}: deeper probes cost more than the work budget of {:.0e} flops (check --full-t-limit searches on; the columns allow up to L = {l_cols})",
            opts.probe_flops.unwrap_or(f64::INFINITY)
        )
    } else {
        format!("search capped at L = {l_hi} (memory or depth limit); the data may support deeper matrices")
    };
    let ok = |pr: &DepthRank| pr.rank == expected(pr.depth);
    let mut warnings = Vec::new();
    let record = |probes: &mut Vec<DepthRank>, depth: usize| -> Result<bool, HankelError> {
        if let Some(pr) = probes.iter().find(|pr| pr.depth == depth) {
            return Ok(ok(pr));
        }
        let mut pr = probe(depth)?;
        pr.expected = Some(expected(depth));
        let good = ok(&pr);
        probes.push(pr);
        Ok(good)
    };
    let l_m = if l_hi <= lag {
        lag.min(l_hi)
    } else if record(&mut probes, l_hi)? {
        l_hi
    } else {
        let (mut lo, mut hi) = (lag, l_hi);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if record(&mut probes, mid)? {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let next = l_m + 1;
    let limit_reason = if capped {
        cap_reason
    } else {
        let cols = columns(data, next);
        if cols < expected(next) {
            format!(
                "at L = {next}: {cols} columns < mL + n = {}: {} more columns needed",
                expected(next),
                expected(next) - cols
            )
        } else {
            let rank = probes.iter().find(|pr| pr.depth == next).map(|pr| pr.rank);
            match rank {
                Some(r) => format!(
                    "at L = {next}: rank {r} < mL + n = {}: the inputs are not exciting enough",
                    expected(next)
                ),
                None => format!(
                    "at L = {next}: rank falls short of mL + n = {}",
                    expected(next)
                ),
            }
        }
    };
    let t_limit = l_m.saturating_sub(t_ini);
    if t_ini < lag {
        warnings.push(format!(
            "t_ini = {t_ini} is less than the lag {lag}: the initial window does not determine the state (Assumption 1)"
        ));
    }
    if t_limit == 0 {
        warnings.push(format!(
            "the data support no horizon with t_ini = {t_ini}: {limit_reason}"
        ));
    }
    for pr in &probes {
        if let Some(g) = pr.info.gap_ratio {
            if g < FRAGILE_GAP && pr.info.sigma_first_dropped.is_some() {
                warnings.push(format!(
                    "fragile rank gap at L = {}: σ_r/σ_(r+1) = {:.3e} (σ_r = {:.3e}, σ_(r+1) = {:.3e}, threshold {:.3e}); noisy data may need a looser tolerance",
                    pr.depth,
                    g,
                    pr.info.sigma_last_kept.unwrap_or(0.0),
                    pr.info.sigma_first_dropped.unwrap_or(0.0),
                    pr.info.threshold
                ));
            }
        }
    }
    if let Some(w) = scale_warning(data) {
        warnings.push(w);
    }
    probes.sort_by_key(|pr| pr.depth);
    Ok(RankReport {
        order: n,
        lag,
        t_limit,
        t_limit_capped: capped,
        limit_reason,
        probes,
        warnings,
    })
}

/// A relative rank threshold is skewed when inputs and outputs differ in size by orders.
pub(crate) fn scale_warning(data: &[Trajectory]) -> Option<String> {
    let rms = |f: &dyn Fn(&Trajectory) -> faer::MatRef<'_, f64>| {
        let (mut s, mut k) = (0.0, 0usize);
        for w in data {
            let a = f(w);
            s += a.squared_norm_l2();
            k += a.nrows() * a.ncols();
        }
        (s / k.max(1) as f64).sqrt()
    };
    let (ru, ry) = (rms(&|w| w.u.as_ref()), rms(&|w| w.y.as_ref()));
    if ru == 0.0 || ry == 0.0 {
        return Some(format!(
            "inputs (rms {ru:.3e}) or outputs (rms {ry:.3e}) are identically zero"
        ));
    }
    let ratio = (ru / ry).max(ry / ru);
    (ratio > 1e4).then(|| {
        format!(
            "inputs (rms {ru:.3e}) and outputs (rms {ry:.3e}) differ in scale by {ratio:.1e}: a relative rank threshold is skewed; consider rescaling the data"
        )
    })
}

/// Order and lag only: the cheap part of [`RankReport::analyze`] (lag + 1 small SVDs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrderLag {
    /// n.
    pub order: usize,
    /// The lag.
    pub lag: usize,
    /// The depths probed.
    pub probes: Vec<DepthRank>,
}

impl OrderLag {
    /// rank H_L for L = 1, 2, … until rank H_L − mL settles.
    pub fn analyze(data: &[Trajectory], opts: &RankOptions) -> Result<OrderLag, HankelError> {
        if data.is_empty() {
            return Err(HankelError::Argument("no offline data".into()));
        }
        let mut probes = Vec::new();
        let (order, lag) = order_and_lag(data, opts, &mut probes)?;
        Ok(OrderLag { order, lag, probes })
    }

    /// Order and lag whatever the record: by the tolerance ([`OrderLag::analyze`]) where
    /// [`RankOptions::decided_by_tolerance`], else against the noise of `noise` (the lag searched
    /// no deeper than the report's past length s; no probes listed).
    pub fn of_record(
        data: &[Trajectory],
        opts: &RankOptions,
        noise: &crate::NoiseReport,
    ) -> Result<OrderLag, HankelError> {
        if opts.decided_by_tolerance(noise) {
            return OrderLag::analyze(data, opts);
        }
        let (order, lag) = crate::noise::order_and_lag_of(data, noise, 1, opts.max_elements)?;
        Ok(OrderLag {
            order,
            lag,
            probes: Vec::new(),
        })
    }
}
