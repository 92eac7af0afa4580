//! `--bootstrap B`: how far the first-stage gains and the costs move when the record is
//! resampled, and whether a second consistent estimator agrees within that spread.
//!
//! The record is cut into S segments of equal length (each long enough for the Hankel depth
//! T_ini + T several times over); a resample draws S segments with replacement and joins them
//! as separate trajectories of a mosaic Hankel matrix, so that every resample keeps the
//! record's size and its short-range dependence (a moving-block bootstrap). Each resample is
//! solved with the estimator the full record chose, and with a reference estimator on the same
//! segments: `ident` is checked against `iv`, every other estimator against `ident`. A bootstrap
//! around a biased estimator is over-confident, so the two point estimates are compared with
//! the spread of their paired difference: beyond the two-sided 95 % level of the largest of k
//! standard normals (k the entries of K_1 and L_1, Bonferroni) flags the gains biased.
//!
//! Cost: 2·B solves of the command on a record of the original size.

use ddgame_game::{Game, Rows, Trajectory};
use ddgame_hankel::{EstimateDoc, Estimator};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{DataOptions, Error};

/// Largest `--bootstrap` accepted.
pub const MAX_REPLICATES: usize = 10_000;
/// Fewest segments a bootstrap resamples: with fewer, the resamples repeat each other.
pub const MIN_SEGMENTS: usize = 5;
/// Each segment holds at least this many Hankel depths.
const DEPTHS_PER_SEGMENT: usize = 4;
/// The record is cut into at most this many segments.
const MAX_SEGMENTS: usize = 50;
/// The two-sided level of the bias test, over all entries together.
pub const BIAS_LEVEL: f64 = 0.05;

/// `--bootstrap B` and its seed.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct BootstrapOptions {
    /// Resample segments of the record B times and report the spread of K_1, L_1 and intervals
    /// of the costs (0: no bootstrap).
    #[cfg_attr(
        feature = "clap",
        arg(long = "bootstrap", value_name = "B", default_value_t = 0)
    )]
    pub bootstrap: usize,
    /// Seed of the resampling.
    #[cfg_attr(feature = "clap", arg(long, value_name = "SEED", default_value_t = 1))]
    pub bootstrap_seed: u64,
}

impl Default for BootstrapOptions {
    fn default() -> Self {
        BootstrapOptions {
            bootstrap: 0,
            bootstrap_seed: 1,
        }
    }
}

impl BootstrapOptions {
    /// Checks the count before anything is solved: 0 (none) or 2 to [`MAX_REPLICATES`].
    pub fn check(&self) -> Result<(), Error> {
        match self.bootstrap {
            0 => Ok(()),
            b if (2..=MAX_REPLICATES).contains(&b) => Ok(()),
            b => Err(Error::input(format!(
                "--bootstrap {b}: must be between 2 and {MAX_REPLICATES}"
            ))),
        }
    }
}

/// What the bootstrap found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BootstrapDoc {
    /// B, the resamples drawn.
    pub replicates: usize,
    /// How many of them the estimator answered (the others are left out of the spread).
    pub answered: usize,
    /// Why the others gave no answer: each distinct error once, with its count.
    pub failures: Vec<String>,
    /// S, the segments the record was cut into, and their length in samples.
    pub segments: usize,
    /// The length of each segment (the last of a trajectory takes its remainder).
    pub segment_length: usize,
    /// The seed.
    pub seed: u64,
    /// Standard deviation of each entry of K_1 (the layout of K_1, all players stacked).
    pub k1_sd: Rows,
    /// Standard deviation of each entry of L_1.
    pub l1_sd: Vec<f64>,
    /// Per player: the spread of the cost the command reports (J^{i*}(T) for `solve`,
    /// J̃^i(T) at the last horizon for `sweep`), in the player's own sign convention.
    /// `null` for a player whose cost no resample gave finite.
    pub cost: Vec<Option<CostSpread>>,
    /// The second estimator's verdict, where the record is noisy.
    pub reference: Option<ReferenceCheck>,
}

/// The bootstrap spread of one player's cost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CostSpread {
    /// Standard deviation over the resamples.
    pub sd: f64,
    /// The 2.5 % and 97.5 % quantiles: a 95 % percentile interval.
    pub interval: [f64; 2],
}

/// The comparison with a second consistent estimator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceCheck {
    /// The reference estimator.
    pub estimator: Estimator,
    /// How many resamples both estimators answered.
    pub answered: usize,
    /// max over the entries of K_1 and L_1 of |a − b| / sd(a_r − b_r): the two full-record
    /// estimates apart, in standard deviations of their paired bootstrap difference.
    pub disagreement: f64,
    /// The normal quantile at [`BIAS_LEVEL`] shared over the k entries, z_{1 − 0.025/k}:
    /// what `disagreement` reaches by chance in 5 % of records.
    pub threshold: f64,
    /// `disagreement` > `threshold`: the estimates differ beyond their sampling spread, so at
    /// least one is biased and the spread understates the error.
    pub biased: bool,
}

/// What one run of the command gives the bootstrap: K_1, L_1 and the per-player costs.
#[derive(Clone, Debug)]
pub(crate) struct Sample {
    pub k1: Rows,
    pub l1: Vec<f64>,
    pub cost: Vec<Option<f64>>,
}

impl Sample {
    fn entries(&self) -> impl Iterator<Item = f64> + '_ {
        self.k1.iter().flatten().chain(&self.l1).copied()
    }
}

/// One resample's answers: with the record's estimator, and with the reference (noisy records).
type Draw = (Result<Sample, Error>, Option<Result<Sample, Error>>);

/// A command the bootstrap repeats on resamples.
pub(crate) trait Resampled: Sync {
    /// The bootstrap's options.
    fn bootstrap(&self) -> &BootstrapOptions;
    /// How the data are judged.
    fn data(&self) -> &DataOptions;
    /// The largest horizon the command solves.
    fn horizon(&self) -> usize;
    /// The command once, without the bootstrap, on `game` with the data options `data`.
    fn sample(&self, game: &Game, data: DataOptions) -> Result<Sample, Error>;
}

/// The bootstrap of `command` around the full record's `point`, estimated as `estimate` says.
/// `None` without `--bootstrap`.
pub(crate) fn bootstrap(
    game: &Game,
    command: &impl Resampled,
    estimate: &EstimateDoc,
    point: &Sample,
) -> Result<Option<BootstrapDoc>, Error> {
    let (opts, data) = (command.bootstrap(), command.data());
    let depth = game.t_ini + command.horizon();
    let b = opts.bootstrap;
    if b == 0 {
        return Ok(None);
    }
    opts.check()?;
    let (segments, segment_length) = segments(&game.data, depth)?;
    let estimator = estimate.estimator;
    let reference = (!estimate.noise.exact).then_some(match estimator {
        Estimator::Ident => Estimator::Iv,
        _ => Estimator::Ident,
    });
    let pinned = |estimator| DataOptions {
        estimator,
        order_lag: Some((estimate.order, estimate.lag)),
        ..data.clone()
    };
    let run = |g: &Game, e: Estimator| command.sample(g, pinned(e));
    // The resamples need neither the known system (no true-system evaluation per resample) nor
    // the record itself.
    let mut base = game.clone();
    base.system = None;
    base.data = Vec::new();
    let draws: Vec<Draw> = (0..b)
        .into_par_iter()
        .map(|r| {
            // One stream per resample: the draws do not depend on the threads' order.
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.bootstrap_seed);
            rng.set_stream(r as u64);
            let mut g = base.clone();
            g.data = (0..segments.len())
                .map(|_| segments[rng.random_range(0..segments.len())].clone())
                .collect();
            (run(&g, estimator), reference.map(|e| run(&g, e)))
        })
        .collect();
    let answered: Vec<&Sample> = draws.iter().filter_map(|(a, _)| a.as_ref().ok()).collect();
    if 2 * answered.len() < b {
        let first = draws
            .iter()
            .find_map(|(a, _)| a.as_ref().err())
            .map(|e| e.message.clone())
            .unwrap_or_default();
        return Err(Error::numerical(format!(
            "--bootstrap {b}: only {} of the {b} resamples gave an answer ({first})",
            answered.len()
        )));
    }
    let mut failures: Vec<(String, usize)> = Vec::new();
    for e in draws.iter().filter_map(|(a, _)| a.as_ref().err()) {
        match failures.iter_mut().find(|(m, _)| *m == e.message) {
            Some((_, count)) => *count += 1,
            None => failures.push((e.message.clone(), 1)),
        }
    }
    let sd_of = |f: &dyn Fn(&Sample) -> Vec<f64>| -> Vec<f64> {
        let rows: Vec<Vec<f64>> = answered.iter().map(|s| f(s)).collect();
        (0..rows[0].len())
            .map(|j| std_dev(rows.iter().map(|r| r[j])))
            .collect()
    };
    let cols = point.k1.first().map_or(0, Vec::len);
    let k_flat = sd_of(&|s| s.k1.iter().flatten().copied().collect());
    let k1_sd = k_flat.chunks(cols.max(1)).map(<[f64]>::to_vec).collect();
    let l1_sd = sd_of(&|s| s.l1.clone());
    let cost = (0..point.cost.len())
        .map(|i| {
            let mut v: Vec<f64> = answered.iter().filter_map(|s| s.cost[i]).collect();
            v.sort_by(f64::total_cmp);
            (!v.is_empty()).then(|| CostSpread {
                sd: std_dev(v.iter().copied()),
                interval: [quantile(&v, 0.025), quantile(&v, 0.975)],
            })
        })
        .collect();
    let reference = match reference {
        Some(e) => reference_check(game, e, point, &draws, &run)?,
        None => None,
    };
    Ok(Some(BootstrapDoc {
        replicates: b,
        answered: answered.len(),
        failures: failures
            .into_iter()
            .map(|(m, count)| format!("{count}×: {m}"))
            .collect(),
        segments: segments.len(),
        segment_length,
        seed: opts.bootstrap_seed,
        k1_sd,
        l1_sd,
        cost,
        reference,
    }))
}

/// The reference estimator on the full record and the paired differences of the resamples.
/// `None` when the reference cannot estimate the full record or too few resamples.
fn reference_check(
    game: &Game,
    estimator: Estimator,
    point: &Sample,
    draws: &[Draw],
    run: &(impl Fn(&Game, Estimator) -> Result<Sample, Error> + Sync),
) -> Result<Option<ReferenceCheck>, Error> {
    let Ok(other) = run(game, estimator) else {
        return Ok(None);
    };
    let pairs: Vec<Vec<f64>> = draws
        .iter()
        .filter_map(|(a, b)| match (a, b) {
            (Ok(a), Some(Ok(b))) => {
                Some(a.entries().zip(b.entries()).map(|(x, y)| x - y).collect())
            }
            _ => None,
        })
        .collect();
    if 2 * pairs.len() < draws.len() {
        return Ok(None);
    }
    let scale = point.entries().fold(0.0f64, |s, x| s.max(x.abs()));
    let disagreement = point
        .entries()
        .zip(other.entries())
        .enumerate()
        .map(|(j, (a, b))| {
            // Rounding floor: exact agreement reads as zero, not as 0/0.
            let sd = std_dev(pairs.iter().map(|d| d[j])) + 1e-12 * scale;
            (a - b).abs() / sd
        })
        .fold(0.0f64, f64::max);
    let entries = point.entries().count().max(1);
    let threshold = normal_upper_quantile(BIAS_LEVEL / (2 * entries) as f64);
    Ok(Some(ReferenceCheck {
        estimator,
        answered: pairs.len(),
        disagreement,
        threshold,
        biased: disagreement > threshold,
    }))
}

/// The record cut into segments of at least `DEPTHS_PER_SEGMENT`·`depth` samples (at most
/// `MAX_SEGMENTS` of them); a trajectory's remainder joins its last segment.
fn segments(data: &[Trajectory], depth: usize) -> Result<(Vec<Trajectory>, usize), Error> {
    let samples: usize = data.iter().map(Trajectory::len).sum();
    let len = (DEPTHS_PER_SEGMENT * depth).max(samples.div_ceil(MAX_SEGMENTS));
    let mut out = Vec::new();
    for t in data {
        let count = t.len() / len;
        for k in 0..count {
            let end = if k + 1 == count {
                t.len()
            } else {
                (k + 1) * len
            };
            out.push(t.segment(k * len..end));
        }
    }
    if out.len() < MIN_SEGMENTS {
        return Err(Error::input(format!(
            "--bootstrap: the record ({samples} samples in {} trajectories) gives {} segments of {len} samples ({DEPTHS_PER_SEGMENT} Hankel depths of {depth}), and a bootstrap needs at least {MIN_SEGMENTS}: record at least {} samples, or ask for a shorter horizon",
            data.len(),
            out.len(),
            MIN_SEGMENTS * len
        )));
    }
    Ok((out, len))
}

/// Sample standard deviation (0 for fewer than two values).
fn std_dev(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = values.clone().count();
    if n < 2 {
        return 0.0;
    }
    let mean = values.clone().sum::<f64>() / n as f64;
    (values.map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
}

/// z with P(Z > z) = `tail` for a standard normal Z (0 < tail ≤ ½), by Abramowitz & Stegun
/// 26.2.23 (absolute error below 4.5e-4).
fn normal_upper_quantile(tail: f64) -> f64 {
    let t = (-2.0 * tail.ln()).sqrt();
    t - (2.515517 + 0.802853 * t + 0.010328 * t * t)
        / (1.0 + 1.432788 * t + 0.189269 * t * t + 0.001308 * t * t * t)
}

/// The `q` quantile of sorted values (at least one), interpolating linearly.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_and_spread() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert!((quantile(&v, 0.975) - 4.9).abs() < 1e-12);
        assert!((std_dev(v.iter().copied()) - 2.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(std_dev([7.0].iter().copied()), 0.0);
        // Tabulated normal quantiles: z_{0.975} = 1.959964, z_{1 − 0.025/32} = 3.163.
        assert!((normal_upper_quantile(0.025) - 1.959964).abs() < 5e-4);
        assert!((normal_upper_quantile(0.025 / 32.0) - 3.1626).abs() < 5e-4);
    }
}
