//! Rank of the block Hankel matrix, order, lag and T_limit on exact data from random systems.
//!
//! Every expectation is computed independently of `RankReport`: from the true system
//! (observability matrices and the observability index `lag`) and from a brute-force scan of
//! rank H_L at every depth with `ddgame_pinv::numerical_rank`. The data are exact (rounding only),
//! so the library's default rank rule σ > max(rows, cols)·ε·σ_1 is the right one; systems whose
//! observability or controllability matrix is worse conditioned than `WELL_POSED` are skipped,
//! because on those the true rank is itself a matter of tolerance.

use ddgame_game::{System, Trajectory};
use ddgame_hankel::{
    columns, hankel_transposed, predictors_for_horizon, HankelError, OrderLag, Predictors,
    RankOptions, RankReport, RowLayout, Tolerance,
};
use ddgame_testkit::sysdata::{
    controllability, observability, random_col, random_split, rank_rel, relative_sigma, rng,
    simulate_data, ChaCha8Rng,
};
use ddgame_testkit::{lag, random_system};
use faer::Mat;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Systems are kept when σ_n/σ_1 of O_n and of the controllability matrix exceed this: then the
/// nonzero singular values of H_L stay many orders above the rank threshold ~ 100·ε·σ_1.
const WELL_POSED: f64 = 1e-4;
/// Rank of the true observability matrices: their entries are exact products of A, C, so a
/// relative cut far above ε (and far below `WELL_POSED`) decides them unambiguously.
const OBS_RANK_REL: f64 = 1e-10;

/// A random system of the given sizes, or a rejection when it is badly conditioned.
fn well_posed_system(
    rng: &mut ChaCha8Rng,
    n: usize,
    m: usize,
    p: usize,
    radius: f64,
) -> Result<System, TestCaseError> {
    let sys = random_system(rng, n, m, p, radius);
    let obs = relative_sigma(observability(&sys, n).as_ref(), n);
    let ctr = relative_sigma(controllability(&sys).as_ref(), n);
    if obs < WELL_POSED || ctr < WELL_POSED {
        return Err(TestCaseError::reject(format!(
            "ill-conditioned system: σ_n/σ_1 of O_n {obs:.1e}, of the controllability matrix {ctr:.1e}"
        )));
    }
    Ok(sys)
}

/// rank H_L of the mosaic by a direct SVD (0 when there are no columns).
fn direct_rank(data: &[Trajectory], depth: usize, t_ini: usize) -> usize {
    if columns(data, depth) == 0 {
        return 0;
    }
    let xt = hankel_transposed(
        data,
        depth,
        RowLayout::PastFuture {
            t_ini: t_ini.min(depth),
        },
    );
    ddgame_pinv::numerical_rank(xt.as_ref(), Tolerance::Default)
        .expect("rank")
        .rank
}

/// What rank H_L must be for random inputs: min(columns, mL + rank O_L) (generic data fill
/// every column up to the rank of the map (x, u) ↦ (u, O_L x + T_L u)).
fn generic_rank(sys: &System, data: &[Trajectory], depth: usize) -> usize {
    let obs_rank = rank_rel(observability(sys, depth).as_ref(), OBS_RANK_REL);
    columns(data, depth).min(sys.m() * depth + obs_rank)
}

/// The largest depth L ≥ lag with columns(L) ≥ mL + n (what rich data can support).
fn column_limit(data: &[Trajectory], m: usize, n: usize) -> usize {
    let max_len = data.iter().map(Trajectory::len).max().unwrap_or(0);
    (1..=max_len)
        .take_while(|&l| columns(data, l) >= m * l + n)
        .last()
        .unwrap_or(0)
}

/// Sizes: n 1–6, m 1–3, p 1–4, trajectory count, target horizon, spare columns, seed, radius.
fn sizes(
    trajectories: std::ops::RangeInclusive<usize>,
) -> impl Strategy<Value = (usize, usize, usize, usize, usize, usize, u64, f64)> {
    (
        1usize..=6,
        1usize..=3,
        1usize..=4,
        trajectories,
        1usize..=5,
        0usize..=6,
        any::<u64>(),
        0.4f64..0.98,
    )
}

/// Checks the report against the system and the brute-force scan; returns the scanned ranks.
fn check_report(
    sys: &System,
    data: &[Trajectory],
    t_ini: usize,
) -> Result<RankReport, TestCaseError> {
    let (n, m) = (sys.n(), sys.m());
    let true_lag = lag(sys);
    let max_len = data.iter().map(Trajectory::len).max().unwrap();
    // Brute force: the rank at every depth, against the generic rank of the true system.
    let ranks: Vec<usize> = (1..=max_len + 1)
        .map(|l| direct_rank(data, l, t_ini))
        .collect();
    for (i, &r) in ranks.iter().enumerate() {
        let l = i + 1;
        prop_assert_eq!(
            r,
            generic_rank(sys, data, l),
            "rank H_{} ({} columns, m = {}, n = {})",
            l,
            columns(data, l),
            m,
            n
        );
    }
    let full = |l: usize| ranks[l - 1] == m * l + n;
    let good: Vec<usize> = (1..=max_len).filter(|&l| full(l)).collect();
    let l_max = *good.last().expect("the data reach depth lag + 1");
    // Lemma 2: the depths with rank mL + n form an interval, starting at the lag.
    prop_assert_eq!(good[0], true_lag);
    prop_assert_eq!(
        good.len(),
        l_max - true_lag + 1,
        "not an interval: {:?}",
        good
    );
    prop_assert_eq!(
        l_max,
        column_limit(data, m, n),
        "rich data: limited by columns only"
    );

    let report = RankReport::analyze(data, t_ini, &RankOptions::default())
        .map_err(|e| TestCaseError::fail(format!("analyze: {e}")))?;
    prop_assert_eq!(report.order, n);
    prop_assert_eq!(report.lag, true_lag);
    prop_assert_eq!(report.t_limit, l_max.saturating_sub(t_ini));
    prop_assert!(!report.t_limit_capped);
    prop_assert!(
        report.limit_reason.contains("more columns needed"),
        "reason: {}",
        report.limit_reason
    );
    for pr in &report.probes {
        prop_assert_eq!(pr.rank, ranks[pr.depth - 1], "probe at L = {}", pr.depth);
        prop_assert_eq!(pr.columns, columns(data, pr.depth));
        prop_assert_eq!(pr.rows, (m + sys.p()) * pr.depth);
    }
    let ol = OrderLag::analyze(data, &RankOptions::default())
        .map_err(|e| TestCaseError::fail(format!("order/lag: {e}")))?;
    prop_assert_eq!((ol.order, ol.lag), (n, true_lag));
    Ok(report)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, max_global_rejects: 48, ..ProptestConfig::default() })]

    /// rank H_L = min(columns, mL + rank O_L) at every depth; order, lag and T_limit of the
    /// report equal the system's n, its observability index and the column limit.
    #[test]
    fn rank_order_lag_and_t_limit_match_the_system(
        (n, m, p, s, t_target, spare, seed, radius) in sizes(1..=4)
    ) {
        let mut g = rng(seed);
        let sys = well_posed_system(&mut g, n, m, p, radius)?;
        let t_ini = lag(&sys);
        let deep = t_ini + t_target;
        // Deciding the order needs one column more than m(lag + 1) + n at depth lag + 1: with
        // exactly that many the rank equals the column count and the order is ambiguous.
        let decide = usize::from(t_target == 1);
        let cols = random_split(&mut g, m * deep + n + spare + decide, s);
        let lengths: Vec<usize> = cols.iter().map(|c| c + deep - 1).collect();
        let data = simulate_data(&sys, &mut g, seed, &lengths, 1.0);
        let report = check_report(&sys, &data, t_ini)?;
        prop_assert!(report.t_limit >= t_target);
        // Every probe at or beyond the lag expects mL + n.
        for pr in report.probes.iter().filter(|pr| pr.depth >= t_ini) {
            prop_assert_eq!(pr.expected, Some(m * pr.depth + n));
        }
    }

    /// The mosaic: several trajectories, none of which alone has the mL + n columns the target
    /// depth needs (each shorter than (m+1)L + n − 1), together give the right order, lag and
    /// T_limit; each one alone supports a shorter horizon or nothing.
    #[test]
    fn mosaic_of_short_trajectories_gives_order_lag_and_t_limit(
        (n, m, p, s, t_target, spare, seed, radius) in sizes(3..=6)
    ) {
        let mut g = rng(seed);
        let sys = well_posed_system(&mut g, n, m, p, radius)?;
        let t_ini = lag(&sys);
        let deep = t_ini + t_target;
        let needed = m * deep + n;
        // One column beyond m(lag + 1) + n at depth lag + 1 decides the order (see above).
        let total = needed + spare.min(s) + usize::from(t_target == 1);
        // Room for `s` trajectories of 1..needed − 1 columns each.
        prop_assume!(total >= s && s * (needed - 1) >= total);
        let mut cols = random_split(&mut g, total, s);
        // Rebalance so that no trajectory alone reaches `needed` columns at the target depth.
        while let Some(big) = cols.iter().position(|&c| c >= needed) {
            let small = (0..s).min_by_key(|&j| cols[j]).unwrap();
            cols[big] -= 1;
            cols[small] += 1;
        }
        let lengths: Vec<usize> = cols.iter().map(|c| c + deep - 1).collect();
        prop_assert!(lengths.iter().all(|&len| len < (m + 1) * deep + n - 1));
        let data = simulate_data(&sys, &mut g, seed, &lengths, 1.0);
        let report = check_report(&sys, &data, t_ini)?;
        prop_assert!(report.t_limit >= t_target);
        for w in &data {
            match RankReport::analyze(std::slice::from_ref(w), t_ini, &RankOptions::default()) {
                Ok(alone) => prop_assert!(
                    alone.t_limit < t_target,
                    "one trajectory of length {} alone supports T = {}",
                    w.len(),
                    alone.t_limit
                ),
                Err(e) => prop_assert!(matches!(
                    e,
                    HankelError::NotEnoughData { .. } | HankelError::OrderUndetermined { .. }
                ), "{e}"),
            }
        }
    }

    /// Columns enough for the order and the lag but not for one horizon: T_limit = 0, the reason
    /// names the missing columns, and a horizon of 1 is refused with that T_limit.
    #[test]
    fn one_column_short_gives_t_limit_zero_and_says_how_many_more(
        (n, m, p, s, _t, short, seed, radius) in sizes(1..=3)
    ) {
        let mut g = rng(seed);
        let sys = well_posed_system(&mut g, n, m, p, radius)?;
        // T_ini one above the lag: depth T_ini is enough for the order, depth T_ini + 1 is not.
        let t_ini = lag(&sys) + 1;
        let deep = t_ini + 1;
        // columns(deep) = needed − missing with 1 ≤ missing < m + s, so that
        // columns(t_ini) = columns(deep) + s > m·t_ini + n still decides the order.
        let missing = 1 + short % (m + s - 1).max(1);
        let cols = m * deep + n - missing;
        prop_assume!(cols >= s);
        let parts = random_split(&mut g, cols, s);
        let lengths: Vec<usize> = parts.iter().map(|c| c + deep - 1).collect();
        let data = simulate_data(&sys, &mut g, seed, &lengths, 1.0);
        let report = RankReport::analyze(&data, t_ini, &RankOptions::default())
            .map_err(|e| TestCaseError::fail(format!("analyze: {e}")))?;
        prop_assert_eq!(report.order, n);
        prop_assert_eq!(report.t_limit, 0);
        let want = format!("{missing} more columns needed");
        prop_assert!(report.limit_reason.contains(&want), "reason: {}", report.limit_reason);
        prop_assert!(report.warnings.iter().any(|w| w.contains("no horizon")), "{:?}", report.warnings);
        match predictors_for_horizon(&data, t_ini, 1, &RankOptions::default()) {
            Err(HankelError::HorizonBeyondLimit { horizon: 1, t_limit: 0 }) => {}
            other => prop_assert!(false, "expected HorizonBeyondLimit, got {:?}", other.map(|_| ())),
        }
    }

    /// Too little data for the order (fewer columns at depth lag + 1 than m(lag + 1) + n): either
    /// an error about the columns, or a report with T_limit = 0 that says more columns are needed;
    /// no predictors in either case.
    #[test]
    fn too_little_data_is_reported_as_missing_columns(
        (n, m, p, s, _t, _spare, seed, radius) in sizes(1..=3)
    ) {
        let (sys, data) = too_little_data(n, m, p, s, seed, radius)?;
        let l = lag(&sys);
        match RankReport::analyze(&data, l, &RankOptions::default()) {
            Err(err) => {
                let text = err.to_string();
                match &err {
                    HankelError::NotEnoughData { columns: c, needed, .. } => {
                        prop_assert!(c < needed);
                        prop_assert!(text.contains("more columns"), "{text}");
                    }
                    HankelError::OrderUndetermined { .. } => {
                        prop_assert!(text.contains("ran out"), "{text}");
                    }
                    other => prop_assert!(false, "unexpected error {other}"),
                }
            }
            Ok(r) => {
                prop_assert_eq!(r.t_limit, 0, "order {}, lag {}: {}", r.order, r.lag, r.limit_reason);
                prop_assert!(r.limit_reason.contains("more columns needed"), "{}", r.limit_reason);
            }
        }
        prop_assert!(predictors_for_horizon(&data, l, 1, &RankOptions::default()).is_err());
        // Predictors::new checks the column count itself.
        let short = Predictors::new(&data, l, l + 4, &RankOptions::default());
        prop_assert!(matches!(short, Err(HankelError::NotEnoughData { .. })), "{:?}", short.err());
    }

    /// Stricter than the brief: a depth whose rank equals its column count says nothing about
    /// the order, so a report read off such depths must not state a wrong order.
    /// Fails today (see `order_is_read_off_a_column_limited_depth`).
    #[test]
    fn too_little_data_never_gives_a_wrong_order(
        (n, m, p, s, _t, _spare, seed, radius) in sizes(1..=3)
    ) {
        let (sys, data) = too_little_data(n, m, p, s, seed, radius)?;
        if let Ok(r) = RankReport::analyze(&data, lag(&sys), &RankOptions::default()) {
            prop_assert_eq!((r.order, r.lag), (n, lag(&sys)), "accepted: {}", r.limit_reason);
        }
    }
}

/// Fewer columns at depth lag + 1 than m(lag + 1) + n, in `s` trajectories.
fn too_little_data(
    n: usize,
    m: usize,
    p: usize,
    s: usize,
    seed: u64,
    radius: f64,
) -> Result<(System, Vec<Trajectory>), TestCaseError> {
    let mut g = rng(seed);
    let sys = well_posed_system(&mut g, n, m, p, radius)?;
    let l = lag(&sys);
    let cols = (m * (l + 1) + n) / 2;
    if cols < s {
        return Err(TestCaseError::reject("fewer columns than trajectories"));
    }
    let parts = random_split(&mut g, cols, s);
    let lengths: Vec<usize> = parts.iter().map(|c| c + l).collect();
    let data = simulate_data(&sys, &mut g, seed, &lengths, 1.0);
    Ok((sys, data))
}

/// The outcome the brief asks for on data whose inputs do not excite the system.
fn assert_not_exciting(data: &[Trajectory], t_ini: usize, what: &str) {
    match RankReport::analyze(data, t_ini, &RankOptions::default()) {
        Err(HankelError::NotExciting { .. } | HankelError::InputsNotExciting { .. }) => {}
        Ok(r) => assert!(
            r.t_limit == 0 && !r.limit_reason.is_empty(),
            "{what}: accepted with order {}, lag {}, t_limit {} ({})",
            r.order,
            r.lag,
            r.t_limit,
            r.limit_reason
        ),
        Err(e) => panic!("{what}: unexpected error {e}"),
    }
}

/// Plenty of data (100 samples, ten times what the orders here need) from one random system with constant or partly zero inputs.
fn unexciting_data(
    seed: u64,
    n: usize,
    m: usize,
    p: usize,
    zero_channel: Option<usize>,
) -> (System, Vec<Trajectory>) {
    let mut g = rng(seed);
    let sys = random_system(&mut g, n, m, p, 0.8);
    let len = 100;
    let u = match zero_channel {
        None => {
            let c = random_col(&mut g, m, 1.0);
            Mat::from_fn(len, m, |_, j| c[j] + 0.5)
        }
        Some(z) => {
            let mut u = ddgame_game::uniform_inputs(seed, len, m, 1.0);
            u.col_mut(z).fill(0.0);
            u
        }
    };
    let x0 = random_col(&mut g, n, 1.0);
    let (y, _) = sys.simulate(x0.as_ref(), u.as_ref());
    (sys, vec![Trajectory::new(u, y)])
}

#[test]
fn non_exciting_data_are_refused_by_the_predictors() {
    // Predictors need independent future inputs; constant or zero inputs cannot give them.
    for (seed, n, m, p, zero) in [
        (1, 3, 1, 1, None),
        (2, 4, 2, 2, Some(1)),
        (3, 2, 2, 1, Some(0)),
    ] {
        let (sys, data) = unexciting_data(seed, n, m, p, zero);
        for t_ini in [1, lag(&sys), lag(&sys) + 1] {
            let r = predictors_for_horizon(&data, t_ini, 1, &RankOptions::default());
            assert!(
                r.is_err(),
                "seed {seed}, t_ini {t_ini}: non-exciting data gave predictors"
            );
        }
    }
}

/// With T_ini = the true lag: NotExciting, or T_limit = 0 with the reason.
#[test]
fn non_exciting_data_give_not_exciting_or_no_horizon() {
    for (seed, n, m, p) in [(1, 3, 1, 1), (4, 5, 2, 2), (5, 2, 1, 3)] {
        let (sys, data) = unexciting_data(seed, n, m, p, None);
        assert_not_exciting(&data, lag(&sys), &format!("constant inputs, seed {seed}"));
    }
    for (seed, n, m, p, z) in [(2, 4, 2, 2, 1), (3, 2, 2, 1, 0), (6, 3, 3, 2, 2)] {
        let (sys, data) = unexciting_data(seed, n, m, p, Some(z));
        assert_not_exciting(&data, lag(&sys), &format!("input {z} zero, seed {seed}"));
    }
}

/// Stricter: the report must not find a horizon for non-exciting data whatever T_ini is, and
/// must not state an order. Fails today: constant inputs on a 3-state system give order 1,
/// lag 1 and, with T_ini = 1, T_limit = 2; `predictors_for_horizon(.., 1, 1, ..)` then answers
/// `HorizonBeyondLimit { horizon: 1, t_limit: 2 }`, a horizon within the limit it states.
#[test]
fn non_exciting_data_support_no_horizon_for_any_t_ini() {
    let (_, data) = unexciting_data(1, 3, 1, 1, None);
    assert_not_exciting(&data, 1, "constant inputs, T_ini = 1");
    let (_, data) = unexciting_data(3, 2, 2, 1, Some(0));
    assert_not_exciting(&data, 1, "input 0 zero, T_ini = 1");
}

/// Minimal reproduction of the column-limited order: n = 2, m = p = 1, one trajectory of
/// 4 samples. rank H_2 = 3 = its column count (the depth is limited by columns, not by the
/// order), yet the report reads order 1, lag 1 off it, and `predictors_for_horizon(.., 1, 1, ..)`
/// builds predictors for that order-1 model. Expected: NotEnoughData or OrderUndetermined.
#[test]
fn order_is_read_off_a_column_limited_depth() {
    let sys = System {
        a: Mat::from_fn(2, 2, |i, j| [[0.5, 1.0], [0.0, 0.3]][i][j]),
        b: Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]),
        c: Mat::from_fn(1, 2, |_, j| [1.0, 0.0][j]),
        d: Mat::zeros(1, 1),
        x1: None,
    };
    let u = ddgame_game::uniform_inputs(1, 4, 1, 1.0);
    let (y, _) = sys.simulate(
        faer::Col::from_fn(2, |i| [0.3, -0.7][i]).as_ref(),
        u.as_ref(),
    );
    let data = vec![Trajectory::new(u, y)];
    match RankReport::analyze(&data, 2, &RankOptions::default()) {
        Err(HankelError::NotEnoughData { .. } | HankelError::OrderUndetermined { .. }) => {}
        Ok(r) => panic!("order {} lag {} (true 2, 2) from 4 samples", r.order, r.lag),
        Err(e) => panic!("unexpected error {e}"),
    }
    assert!(predictors_for_horizon(&data, 1, 1, &RankOptions::default()).is_err());
}
