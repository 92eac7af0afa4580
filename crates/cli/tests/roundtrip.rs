//! The library's result types survive JSON (serde_json) and bincode 2 (serde,
//! `bincode::config::standard()`) unchanged: values built from arbitrary finite numbers, and
//! values computed by solving random small games.
//!
//! serde_json writes a non-finite f64 as `null`, which cannot come back as the same number, so
//! the JSON comparison is made only for values whose numbers are all finite (the generated ones
//! always are; a computed one with an infinite gap ratio, say, is compared through bincode only).

use std::fmt::Debug;

use ddgame_backward::{Dims, Equilibrium, PlayerValue, Solver, SolverSettings, StageGains};
use ddgame_game::Rows;
use ddgame_hankel::{predictors_for_horizon, DepthRank, RankInfo, RankOptions, RankReport};
use ddgame_horizon::{play, sweep, HorizonResult, Method, Play, Sweep, SweepOptions, Trajectory};
use ddgame_oracle::{
    finite_horizon, infinite_horizon, Dynamics, InfiniteOptions, KnownFinite, KnownInfinite,
    KnownStage,
};
use ddgame_testkit::{game_shapes, random_game};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Whether every f64 in a value is finite (and so survives JSON).
trait Finite {
    fn finite(&self) -> bool;
}

impl Finite for f64 {
    fn finite(&self) -> bool {
        self.is_finite()
    }
}

impl<T: Finite> Finite for Vec<T> {
    fn finite(&self) -> bool {
        self.iter().all(Finite::finite)
    }
}

impl<T: Finite> Finite for Option<T> {
    fn finite(&self) -> bool {
        self.as_ref().is_none_or(Finite::finite)
    }
}

impl Finite for Equilibrium {
    fn finite(&self) -> bool {
        self.stages.iter().all(|s| s.k.finite() && s.l.finite())
            && self.cost.finite()
            && self
                .value
                .iter()
                .all(|v| v.p.finite() && v.s.finite() && v.w.finite())
            && self.max_condition.finite()
    }
}

impl Finite for Sweep {
    fn finite(&self) -> bool {
        self.horizons.iter().all(|h| {
            h.k1.finite()
                && h.l1.finite()
                && h.closed_loop_cost.finite()
                && h.spectral_radius.finite()
                && h.change.finite()
        }) && self.tol.finite()
    }
}

impl Finite for Play {
    fn finite(&self) -> bool {
        self.closed_loop_cost.finite()
            && self.trajectory.u.finite()
            && self.trajectory.y.finite()
            && self.k.finite()
            && self.l.finite()
            && self.spectral_radius.finite()
    }
}

impl Finite for KnownFinite {
    fn finite(&self) -> bool {
        self.stages.iter().all(|s| s.k.finite() && s.l.finite()) && self.cost.finite()
    }
}

impl Finite for KnownInfinite {
    fn finite(&self) -> bool {
        self.k.finite() && self.l.finite() && self.cost.finite() && self.change.finite()
    }
}

impl Finite for RankInfo {
    fn finite(&self) -> bool {
        self.threshold.finite()
            && self.sigma_max.finite()
            && self.sigma_last_kept.finite()
            && self.sigma_first_dropped.finite()
            && self.gap_ratio.finite()
    }
}

impl Finite for RankReport {
    fn finite(&self) -> bool {
        self.probes
            .iter()
            .all(|p| p.info.finite() && p.singular_values.finite())
    }
}

/// JSON and bincode round trips of `v`; the JSON one only when `v` is finite.
fn roundtrip<T>(v: &T) -> Result<(), TestCaseError>
where
    T: Serialize + DeserializeOwned + PartialEq + Debug + Finite,
{
    let cfg = bincode::config::standard();
    let bytes = bincode::serde::encode_to_vec(v, cfg)
        .map_err(|e| TestCaseError::fail(format!("bincode encode: {e}")))?;
    let (back, used): (T, usize) = bincode::serde::decode_from_slice(&bytes, cfg)
        .map_err(|e| TestCaseError::fail(format!("bincode decode: {e}")))?;
    prop_assert_eq!(used, bytes.len(), "bincode: trailing bytes");
    // Bit for bit, NaN included: the decoded value encodes to the same bytes.
    let again = bincode::serde::encode_to_vec(&back, cfg)
        .map_err(|e| TestCaseError::fail(format!("bincode re-encode: {e}")))?;
    prop_assert_eq!(&again, &bytes, "bincode: re-encoding differs");
    if v.finite() {
        prop_assert_eq!(&back, v, "bincode");
        let text = serde_json::to_string(v)
            .map_err(|e| TestCaseError::fail(format!("json encode: {e}")))?;
        let back: T = serde_json::from_str(&text)
            .map_err(|e| TestCaseError::fail(format!("json decode: {e}\n{text}")))?;
        prop_assert_eq!(&back, v, "json");
        let pretty = serde_json::to_string_pretty(v).expect("pretty json");
        let back: T = serde_json::from_str(&pretty).expect("pretty json decodes");
        prop_assert_eq!(&back, v, "pretty json");
    }
    Ok(())
}

// ---------------------------------------------------------------- arbitrary values

/// Any finite f64: normal, subnormal or zero, of either sign.
fn num() -> impl Strategy<Value = f64> {
    prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO
}

fn nums(len: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(num(), len)
}

fn rows(r: usize, c: usize) -> impl Strategy<Value = Rows> {
    prop::collection::vec(nums(c), r)
}

fn opt_num() -> impl Strategy<Value = Option<f64>> {
    prop::option::of(num())
}

fn equilibrium() -> impl Strategy<Value = Equilibrium> {
    (1usize..4, 1usize..4, 1usize..5).prop_flat_map(|(m, n, t)| {
        (
            prop::collection::vec((rows(m, 3 + m), nums(m)), t),
            nums(n),
            prop::collection::vec((rows(4, 4), nums(4), num()), n),
            num(),
        )
            .prop_map(move |(stages, cost, value, max_condition)| Equilibrium {
                horizon: t,
                stages: stages
                    .into_iter()
                    .enumerate()
                    .map(|(i, (k, l))| StageGains { stage: i + 1, k, l })
                    .collect(),
                cost,
                value: value
                    .into_iter()
                    .map(|(p, s, w)| PlayerValue { p, s, w })
                    .collect(),
                max_condition,
            })
    })
}

fn sweep_value() -> impl Strategy<Value = Sweep> {
    (1usize..3, 1usize..3, 1usize..6).prop_flat_map(|(m, n, t)| {
        (
            prop::collection::vec(
                (
                    rows(m, 4),
                    nums(m),
                    prop::collection::vec(opt_num(), n),
                    num(),
                    any::<bool>(),
                    opt_num(),
                ),
                t,
            ),
            prop::option::of(1usize..10),
            prop::option::of(1usize..10),
            prop_oneof![Just(Method::Window), Just(Method::Backward)],
            num(),
            any::<usize>(),
            ".*",
        )
            .prop_map(
                |(hs, selected_horizon, settled_horizon, method, tol, steps, message)| Sweep {
                    horizons: hs
                        .into_iter()
                        .enumerate()
                        .map(
                            |(i, (k1, l1, cost, rho, divergent, change))| HorizonResult {
                                horizon: i + 1,
                                k1,
                                l1,
                                closed_loop_cost: cost,
                                spectral_radius: rho,
                                divergent,
                                change,
                            },
                        )
                        .collect(),
                    selected_horizon,
                    settled_horizon,
                    method,
                    tol,
                    steps,
                    message,
                },
            )
    })
}

fn play_value() -> impl Strategy<Value = Play> {
    (1usize..3, 1usize..3, 0usize..6).prop_flat_map(|(m, n, steps)| {
        (
            prop::collection::vec(1usize..100, n),
            prop::collection::vec(opt_num(), n),
            rows(steps, m),
            rows(steps, 2),
            rows(m, 6),
            nums(m),
            num(),
            any::<bool>(),
        )
            .prop_map(|(horizons, cost, u, y, k, l, rho, divergent)| Play {
                horizons,
                closed_loop_cost: cost,
                trajectory: Trajectory { u, y },
                k,
                l,
                spectral_radius: rho,
                divergent,
            })
    })
}

fn known_finite() -> impl Strategy<Value = KnownFinite> {
    (1usize..3, 1usize..4, 1usize..5).prop_flat_map(|(m, n, t)| {
        (
            prop::collection::vec((rows(m, n), nums(m)), t),
            prop::option::of(nums(2)),
        )
            .prop_map(move |(stages, cost)| KnownFinite {
                horizon: t,
                stages: stages
                    .into_iter()
                    .enumerate()
                    .map(|(i, (k, l))| KnownStage { stage: i + 1, k, l })
                    .collect(),
                cost,
            })
    })
}

fn known_infinite() -> impl Strategy<Value = KnownInfinite> {
    (1usize..3, 1usize..4).prop_flat_map(|(m, n)| {
        (
            rows(m, n),
            nums(m),
            prop::option::of(prop::collection::vec(prop::option::of(num()), 2)),
            prop::collection::vec(any::<bool>(), 2),
            any::<usize>(),
            num(),
        )
            .prop_map(
                |(k, l, cost, unbounded, iterations, change)| KnownInfinite {
                    k,
                    l,
                    cost,
                    unbounded,
                    iterations,
                    change,
                },
            )
    })
}

fn rank_info() -> impl Strategy<Value = RankInfo> {
    (
        any::<usize>(),
        num(),
        num(),
        opt_num(),
        opt_num(),
        opt_num(),
    )
        .prop_map(|(rank, threshold, sigma_max, last, first, gap)| RankInfo {
            rank,
            threshold,
            sigma_max,
            sigma_last_kept: last,
            sigma_first_dropped: first,
            gap_ratio: gap,
        })
}

fn rank_report() -> impl Strategy<Value = RankReport> {
    (
        any::<usize>(),
        any::<usize>(),
        any::<usize>(),
        any::<bool>(),
        ".*",
        prop::collection::vec(
            (
                (
                    any::<usize>(),
                    any::<usize>(),
                    any::<usize>(),
                    any::<usize>(),
                    any::<usize>(),
                ),
                prop::option::of(any::<usize>()),
                rank_info(),
                prop::collection::vec(num(), 0..6),
            ),
            0..4,
        ),
        prop::collection::vec(".*", 0..3),
    )
        .prop_map(
            |(order, lag, t_limit, capped, reason, probes, warnings)| RankReport {
                order,
                lag,
                t_limit,
                t_limit_capped: capped,
                limit_reason: reason,
                probes: probes
                    .into_iter()
                    .map(
                        |((depth, rows, columns, rank, input_rank), expected, info, sv)| {
                            DepthRank {
                                depth,
                                rows,
                                columns,
                                rank,
                                input_rank,
                                expected,
                                info,
                                singular_values: sv,
                            }
                        },
                    )
                    .collect(),
                warnings,
            },
        )
}

proptest! {
    #![proptest_config(Config { cases: 32, failure_persistence: None, ..Config::default() })]

    #[test]
    fn arbitrary_equilibria_round_trip(v in equilibrium()) {
        roundtrip(&v)?;
    }

    #[test]
    fn arbitrary_sweeps_round_trip(v in sweep_value()) {
        roundtrip(&v)?;
    }

    #[test]
    fn arbitrary_plays_round_trip(v in play_value()) {
        roundtrip(&v)?;
    }

    #[test]
    fn arbitrary_known_results_round_trip(f in known_finite(), i in known_infinite()) {
        roundtrip(&f)?;
        roundtrip(&i)?;
    }

    #[test]
    fn arbitrary_rank_reports_round_trip(v in rank_report()) {
        roundtrip(&v)?;
    }
}

// ---------------------------------------------------------------- computed values

#[test]
fn results_of_random_games_round_trip() {
    let mut runner = TestRunner::new(Config {
        cases: 8,
        failure_persistence: None,
        ..Config::default()
    });
    // How many values of each kind were compared: [equilibrium, sweep, play, known T, known ∞].
    let counts = std::cell::RefCell::new([0usize; 5]);
    let shapes = game_shapes(4).prop_map(|mut s| {
        s.varying_reference = false;
        s
    });
    runner
        .run(&shapes, |shape| {
            let rg = random_game(&shape);
            let game = &rg.game;
            let opts = RankOptions::default();
            let report = RankReport::analyze(&game.data, game.t_ini, &opts)
                .map_err(|e| TestCaseError::fail(format!("rank report: {e}")))?;
            roundtrip(&report)?;
            let (pred, _) = predictors_for_horizon(&game.data, game.t_ini, rg.horizon, &opts)
                .map_err(|e| TestCaseError::fail(format!("predictors: {e}")))?;
            let z0 = game.initial.stacked();
            let dims = Dims {
                inputs: game.players.iter().map(|p| p.inputs).collect(),
                outputs: game.p(),
                t_ini: game.t_ini,
                t_max: rg.horizon,
            };
            let mut solver = Solver::new(dims, SolverSettings::default());
            if solver.solve(&pred, game.costs(), rg.horizon).is_ok() {
                roundtrip(&solver.equilibrium(z0.as_ref()))?;
                counts.borrow_mut()[0] += 1;
            }
            let mut sopts = SweepOptions::new(rg.horizon);
            sopts.steps = 40;
            if let Ok(s) = sweep(&pred, game.costs(), z0.as_ref(), &sopts, None) {
                roundtrip(&s)?;
                counts.borrow_mut()[1] += 1;
            }
            let horizons: Vec<usize> = (0..game.n_players()).map(|i| 1 + i % rg.horizon).collect();
            if let Ok(p) = play(&pred, game.costs(), z0.as_ref(), &horizons, 25, 1e12) {
                roundtrip(&p)?;
                counts.borrow_mut()[2] += 1;
            }
            let sys = game
                .system
                .as_ref()
                .expect("random games carry their system");
            let x1 = sys.x1.as_ref().map(|x| x.as_ref());
            if let Ok(k) = finite_horizon(Dynamics::from(sys), game.costs(), rg.horizon, x1, 1e12) {
                roundtrip(&k)?;
                counts.borrow_mut()[3] += 1;
            }
            let iopts = InfiniteOptions {
                max_iter: 2000,
                ..Default::default()
            };
            if let Ok(k) = infinite_horizon(Dynamics::from(sys), game.costs(), x1, iopts) {
                roundtrip(&k)?;
                counts.borrow_mut()[4] += 1;
            }
            Ok(())
        })
        .unwrap();
    let counts = counts.into_inner();
    eprintln!("compared [equilibrium, sweep, play, known T, known ∞]: {counts:?}");
    // The finite-horizon results exist for every random game (strictly convex stage problems
    // are not guaranteed, so a few may fail; most must not).
    assert!(counts[..4].iter().all(|&c| c >= 4), "{counts:?}");
}
