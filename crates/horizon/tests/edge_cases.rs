//! Numerical edge cases of the whole pipeline (data → predictors → Algorithm 1 → Algorithm 2):
//! singular stage problems, noisy data, badly scaled data, undiscounted long horizons, unstable
//! systems seen through short runs, odd sizes (N = 1, m_i > p, p = 1, T_ini ≫ lag) and divergent
//! closed loops. Each test states what it found in its comment.
//!
//! "Theorem 1" below is the check that Algorithm 1 on the data and the known-dynamics recursion
//! (the oracle) give the same first move u_1 = K_1 U_0 + L_1 = K̄_1 x_1 + L̄_1 and the same costs
//! J^{i*} = J^i(x_1) when the initial window is consistent with x_1.

use ddgame_backward::{BackwardError, Dims, Solver, SolverSettings};
use ddgame_game::{
    uniform_inputs, Game, InitialWindow, Objective, Player, Reference, System, Trajectory,
};
use ddgame_hankel::{
    predictors_for_horizon, HankelError, Predictors, RankOptions, RankReport, Tolerance,
};
use ddgame_horizon::{
    backward_gains, play, sweep, window_gains, HorizonError, Method, SweepOptions,
};
use ddgame_oracle::{finite_horizon, infinite_horizon, Dynamics, InfiniteOptions, OracleError};
use ddgame_testkit::{lag, mat, paper_game, random_game, spectral_radius, sysdata, GameShape};
use faer::{Col, Mat, Scale};

// ---------------------------------------------------------------- helpers

fn predictors(game: &Game, t_max: usize, opts: &RankOptions) -> Predictors {
    predictors_for_horizon(&game.data, game.t_ini, t_max, opts)
        .unwrap_or_else(|e| panic!("predictors for T = {t_max}: {e}"))
        .0
}

fn solver(game: &Game, t_max: usize, settings: SolverSettings) -> Solver {
    let dims = Dims {
        inputs: game.players.iter().map(|p| p.inputs).collect(),
        outputs: game.p(),
        t_ini: game.t_ini,
        t_max,
    };
    Solver::new(dims, settings)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// Largest relative difference between Algorithm 1 on the data and the known-dynamics game
/// in the first move and the costs (Theorem 1), for horizon `t`; also the solver, solved.
fn theorem1_gap(game: &Game, pred: &Predictors, t: usize) -> (f64, Solver) {
    let z0 = game.initial.stacked();
    let mut s = solver(game, t, SolverSettings::default());
    s.solve(pred, game.costs(), t)
        .unwrap_or_else(|e| panic!("Algorithm 1, T = {t}: {e}"));
    let eq = s.equilibrium(z0.as_ref());
    let u1 = eq.action(1, z0.as_ref());
    let sys = game.system.as_ref().expect("system");
    let x1 = sys.x1.as_ref().expect("x1");
    let known = finite_horizon(
        Dynamics::from(sys),
        game.costs(),
        t,
        Some(x1.as_ref()),
        1e12,
    )
    .unwrap_or_else(|e| panic!("oracle, T = {t}: {e}"));
    let k1 = &known.stages[0];
    let mut gap: f64 = 0.0;
    for r in 0..u1.nrows() {
        let known_u = k1.l[r] + (0..x1.nrows()).map(|c| k1.k[r][c] * x1[c]).sum::<f64>();
        gap = gap.max(rel(u1[r], known_u));
    }
    for (a, b) in eq.cost.iter().zip(known.cost.as_ref().unwrap()) {
        gap = gap.max(rel(*a, *b));
    }
    (gap, s)
}

/// A game on `sys` with the given players: `lengths` offline runs from random states (inputs
/// uniform on [−range, range]), and an initial window of `t_ini` steps matched with x_1.
fn game_on(
    mut sys: System,
    players: Vec<Player>,
    t_ini: usize,
    lengths: &[usize],
    range: f64,
    seed: u64,
) -> Game {
    let mut rng = sysdata::rng(seed);
    let data = sysdata::simulate_data(&sys, &mut rng, seed, lengths, range);
    let u_ini = sysdata::random_mat(&mut rng, t_ini, sys.m(), 1.0);
    let x_start = sysdata::random_col(&mut rng, sys.n(), 1.0);
    let (y_ini, x1) = sys.simulate(x_start.as_ref(), u_ini.as_ref());
    sys.x1 = Some(x1);
    Game::new(
        t_ini,
        players,
        data,
        InitialWindow { u: u_ini, y: y_ini },
        Some(sys),
    )
    .expect("valid game")
}

/// A player with `inputs` inputs out of `sizes` (all players' input counts), identity-like
/// weights and a constant reference.
fn player(i: usize, sizes: &[usize], p: usize, discount: f64) -> Player {
    Player {
        name: format!("player {}", i + 1),
        inputs: sizes[i],
        q: Mat::from_fn(p, p, |a, b| if a == b { 1.0 + i as f64 } else { 0.1 }),
        r: sizes
            .iter()
            .enumerate()
            .map(|(j, &mj)| {
                Mat::from_fn(mj, mj, |a, b| match (a == b, i == j) {
                    (true, true) => 0.5,
                    (true, false) => 0.05,
                    _ => 0.0,
                })
            })
            .collect(),
        discount,
        reference: Reference::Constant(Col::from_fn(p, |k| 0.5 - 0.3 * k as f64 + 0.2 * i as f64)),
        objective: Objective::Minimize,
    }
}

/// Adds noise uniform on [−level, level] to every output sample.
fn add_output_noise(game: &mut Game, level: f64, seed: u64) {
    let mut rng = sysdata::rng(seed);
    for w in game.data.iter_mut() {
        let mut y = w.y.to_mat();
        for j in 0..y.ncols() {
            for i in 0..y.nrows() {
                y[(i, j)] += sysdata::uniform(&mut rng, -level, level);
            }
        }
        w.y = y.into();
    }
}

// ---------------------------------------------------------------- singular H̃_t

/// A pure k-step delay: y_t = u_{t−k} (m = p = 2, n = 2k; D = 0, C A^{j} B = 0 for j < k − 1,
/// C A^{k−1} B = I). With these weights the stage problem (H̃_t) loses invertibility exactly at
/// stage T − k: there u_t reaches y_T through the identity, and the rows of H̃ are
/// e_iᵀ Q^i + R^{ii} e_iᵀ = [10, 10] for both players. Later stages see no output (H̃ = diag R),
/// and each player's own block is 10 > 0, so the verdict is "singular", not "not convex".
fn delay_game(k: usize) -> Game {
    let n = 2 * k;
    let a = Mat::from_fn(n, n, |r, c| if r >= 2 && c == r - 2 { 1.0 } else { 0.0 });
    let b = Mat::from_fn(n, 2, |r, c| if r == c { 1.0 } else { 0.0 });
    let c = Mat::from_fn(2, n, |r, col| if col == n - 2 + r { 1.0 } else { 0.0 });
    let sys = System {
        a,
        b,
        c,
        d: Mat::zeros(2, 2),
        x1: None,
    };
    let players = vec![
        Player {
            name: "player 1".into(),
            inputs: 1,
            q: mat(&[&[1.0, 10.0], &[10.0, 100.0]]),
            r: vec![mat(&[&[9.0]]), mat(&[&[0.0]])],
            discount: 1.0,
            reference: Reference::Constant(Col::from_fn(2, |_| 0.0)),
            objective: Objective::Minimize,
        },
        Player {
            name: "player 2".into(),
            inputs: 1,
            q: mat(&[&[100.0, 10.0], &[10.0, 1.0]]),
            r: vec![mat(&[&[0.0]]), mat(&[&[9.0]])],
            discount: 1.0,
            reference: Reference::Constant(Col::from_fn(2, |_| 0.0)),
            objective: Objective::Minimize,
        },
    ];
    game_on(sys, players, k, &[120], 1.0, 5)
}

/// Found: Algorithm 1 reports `Singular { stage: T − k }` for every horizon T > k, the oracle
/// reports the same stage, and both sweeps refuse the game at the first horizon that reaches
/// the singular stage (T = k + 1): the window recursion names step k + 1, the backward sweep a
/// failing horizon (whichever its workers met first, see the report) with the stage inside it.
#[test]
fn singular_stage_problem_is_named_by_its_stage() {
    for k in 1..=3 {
        let game = delay_game(k);
        let report = RankReport::analyze(&game.data, game.t_ini, &RankOptions::default()).unwrap();
        assert_eq!((report.order, report.lag), (2 * k, k), "delay {k}");
        let t_max = 6;
        let pred = predictors(&game, t_max, &RankOptions::default());
        let mut s = solver(&game, t_max, SolverSettings::default());
        for horizon in 1..=t_max {
            let r = s.solve(&pred, game.costs(), horizon);
            if horizon <= k {
                // The singular stage lies before stage 1: nothing to refuse.
                r.unwrap_or_else(|e| panic!("delay {k}, T = {horizon}: {e}"));
                continue;
            }
            match r {
                Err(BackwardError::Singular {
                    stage,
                    condition,
                    limit,
                }) => {
                    assert_eq!(stage, horizon - k, "delay {k}, T = {horizon}");
                    assert!(condition > limit);
                    let msg = r.unwrap_err().to_string();
                    assert!(msg.contains(&format!("stage t = {}", horizon - k)), "{msg}");
                }
                other => panic!("delay {k}, T = {horizon}: expected Singular, got {other:?}"),
            }
            // The oracle agrees on the stage.
            let sys = game.system.as_ref().unwrap();
            match finite_horizon(Dynamics::from(sys), game.costs(), horizon, None, 1e12) {
                Err(OracleError::Singular { at, .. }) => {
                    assert_eq!(at, format!("at stage t = {}", horizon - k))
                }
                other => panic!("oracle, delay {k}, T = {horizon}: {other:?}"),
            }
        }
        let z0 = game.initial.stacked();
        let opts = SweepOptions::new(t_max);
        match sweep(&pred, game.costs(), z0.as_ref(), &opts, None) {
            Err(HorizonError::Window {
                source: OracleError::Singular { at, .. },
                ..
            }) => {
                assert!(at.contains(&format!("{} steps", k + 1)), "{at}")
            }
            other => panic!("window sweep, delay {k}: {other:?}"),
        }
        let opts = SweepOptions {
            method: Method::Backward,
            ..SweepOptions::new(t_max)
        };
        match sweep(&pred, game.costs(), z0.as_ref(), &opts, None) {
            Err(HorizonError::Backward {
                horizon,
                source: BackwardError::Singular { stage, .. },
            }) => {
                eprintln!("backward sweep, delay {k}: reported T = {horizon}, stage {stage}");
                assert!(horizon > k);
                assert_eq!(stage, horizon - k);
            }
            other => panic!("backward sweep, delay {k}: {other:?}"),
        }
    }
}

/// Found: on the paper's game the worst κ₁(H̃_t) over T = 12 stages is ≈ 10.7, met at the last
/// stage; a limit just below it makes Algorithm 1 stop there and name that stage, the window
/// recursion then fails at its first step, and the CLI maps both to exit status 1.
#[test]
fn near_singular_verdict_follows_max_condition() {
    let game = paper_game(500, 1);
    let horizon = 12;
    let pred = predictors(&game, horizon, &RankOptions::default());
    let mut s = solver(&game, horizon, SolverSettings::default());
    let info = s.solve(&pred, game.costs(), horizon).unwrap();
    eprintln!("paper game, T = {horizon}: {info:?}");
    assert!(
        info.max_condition > 1.0 && info.max_condition < 1e3,
        "{info:?}"
    );
    let limit = info.max_condition * (1.0 - 1e-9);
    let mut tight = solver(
        &game,
        horizon,
        SolverSettings {
            max_condition: limit,
            ..Default::default()
        },
    );
    match tight.solve(&pred, game.costs(), horizon) {
        Err(BackwardError::Singular {
            stage,
            condition,
            limit: l,
        }) => {
            assert_eq!(stage, info.worst_stage);
            assert!(rel(condition, info.max_condition) < 1e-12);
            assert_eq!(l, limit);
        }
        other => panic!("expected Singular at stage {}: {other:?}", info.worst_stage),
    }
    // A failed solve leaves nothing to read.
    assert_eq!(tight.horizon(), 0);
    // The window recursion judges H̄ with the same limit.
    assert!(matches!(
        window_gains(&pred, game.costs(), horizon, limit),
        Err(HorizonError::Window {
            source: OracleError::Singular { .. },
            ..
        })
    ));
}

// ---------------------------------------------------------------- noisy data

/// Found (paper system, 120 samples, outputs + uniform noise of half-width ν, T_ini = 2; the
/// outputs have rms ≈ 9):
///
/// | ν    | default tolerance            | Relative(τ) giving n = 3, lag 2 | warnings then      |
/// | ---- | ---------------------------- | ------------------------------- | ------------------ |
/// | 1e-6 | error (rank grows to L = 25) | 1e-7 … 3e-2 (used: 1e-5)        | none               |
/// | 1e-4 | error                        | 1e-5 … 3e-2 (used: 1e-3)        | none               |
/// | 1e-2 | error                        | 1e-3 … 3e-2 (used: 1e-2)        | fragile rank gaps  |
///
/// The noise singular values sit at about ν/10 … ν/3 of σ_1 and the smallest signal one at
/// about 0.3 σ_1: τ ≈ 10ν works up to ν = 1e-3 and τ = ν at ν = 1e-2, where the gap
/// σ_r/σ_(r+1) ≈ 3e2 stays below 1e3 and is warned about. A τ among the noise singular values
/// gives a wrong order with warnings (τ = ν/100: n = 10, lag 7, "fragile rank gap" and "t_ini …
/// is less than the lag"); τ = 0.1 cuts a signal singular value (n = 2) even without noise.
/// With the default tolerance the error is `NotEnoughData` at the depth where the columns run
/// out (rank H_L − mL grew at every depth), not `OrderUndetermined` (see the report).
#[test]
fn noisy_outputs_need_a_relative_tolerance() {
    let cap = RankOptions {
        max_depth: Some(12),
        ..Default::default()
    };
    for (noise, tol) in [(1e-6, 1e-5), (1e-4, 1e-3), (1e-2, 1e-2)] {
        let mut game = paper_game(120, 1);
        add_output_noise(&mut game, noise, 99);
        match RankReport::analyze(&game.data, game.t_ini, &cap) {
            Err(HankelError::NotEnoughData { depth, .. })
            | Err(HankelError::OrderUndetermined { depth, .. }) => {
                // 121 − L columns against 4L rows: the rank grows until L = 25.
                assert!(depth > 12, "ν = {noise}: depth {depth}");
            }
            other => panic!("ν = {noise}: default tolerance should fail, got {other:?}"),
        }
        let opts = RankOptions {
            tol: Tolerance::Relative(tol),
            ..cap
        };
        let r = RankReport::analyze(&game.data, game.t_ini, &opts)
            .unwrap_or_else(|e| panic!("ν = {noise}, τ = {tol}: {e}"));
        assert_eq!((r.order, r.lag), (3, 2), "ν = {noise}, τ = {tol}");
        let fragile = r.warnings.iter().any(|w| w.contains("fragile rank gap"));
        assert_eq!(fragile, noise >= 1e-2, "ν = {noise}: {:?}", r.warnings);

        // Too tight a tolerance: a wrong order, flagged by warnings only.
        let tight = RankOptions {
            tol: Tolerance::Relative(noise * 1e-2),
            ..cap
        };
        match RankReport::analyze(&game.data, game.t_ini, &tight) {
            Ok(r) => {
                eprintln!("ν = {noise}, τ = ν/100: order {}, lag {}", r.order, r.lag);
                assert_ne!(r.order, 3, "ν = {noise}");
                assert!(r.warnings.iter().any(|w| w.contains("fragile rank gap")));
            }
            Err(e) => eprintln!("ν = {noise}, τ = ν/100: {e}"),
        }
    }
    // A signal singular value is cut by τ = 0.1 even without noise.
    let game = paper_game(120, 1);
    let loose = RankOptions {
        tol: Tolerance::Relative(0.1),
        ..cap
    };
    let r = RankReport::analyze(&game.data, game.t_ini, &loose).unwrap();
    assert!(r.order < 3, "order {}", r.order);
}

/// Found: with the tolerance above, the noisy data still give a usable game: at ν = 1e-4 the
/// first move and the costs of the 10-stage game are within ~5e-6 (relative) of the noise-free
/// ones (asserted: 1e-3).
#[test]
fn noisy_outputs_with_a_chosen_tolerance_solve_close_to_the_exact_game() {
    let exact = paper_game(200, 1);
    let t = 10;
    let z0 = exact.initial.stacked();
    let move_of = |game: &Game, opts: &RankOptions| {
        let pred = predictors(game, t, opts);
        let mut s = solver(game, t, SolverSettings::default());
        s.solve(&pred, game.costs(), t).unwrap();
        let eq = s.equilibrium(z0.as_ref());
        (eq.action(1, z0.as_ref()), eq.cost)
    };
    let (u_exact, j_exact) = move_of(&exact, &RankOptions::default());
    let mut noisy = exact.clone();
    add_output_noise(&mut noisy, 1e-4, 7);
    let opts = RankOptions {
        tol: Tolerance::Relative(1e-3),
        ..Default::default()
    };
    let (u_noisy, j_noisy) = move_of(&noisy, &opts);
    let du = (0..2)
        .map(|r| rel(u_noisy[r], u_exact[r]))
        .fold(0.0, f64::max);
    let dj = (0..2)
        .map(|i| rel(j_noisy[i], j_exact[i]))
        .fold(0.0, f64::max);
    eprintln!("ν = 1e-4: first move off by {du:.2e}, costs by {dj:.2e}");
    assert!(du < 1e-3 && dj < 1e-3, "du {du:e}, dj {dj:e}");
}

// ---------------------------------------------------------------- scaling

/// The paper's game with u → a·u and y → b·y everywhere (data and initial window), and the
/// costs rescaled to keep the game the same: Q → Q/b², R → R/a², l → b·l.
fn rescaled(a: f64, b: f64) -> Game {
    let mut g = paper_game(200, 1);
    for w in g.data.iter_mut() {
        w.u = (w.u.to_mat() * Scale(a)).into();
        w.y = (w.y.to_mat() * Scale(b)).into();
    }
    g.initial.u *= Scale(a);
    g.initial.y *= Scale(b);
    for pl in g.players.iter_mut() {
        pl.q *= Scale(1.0 / (b * b));
        for r in pl.r.iter_mut() {
            *r *= Scale(1.0 / (a * a));
        }
        if let Reference::Constant(l) = &mut pl.reference {
            *l *= Scale(b);
        }
    }
    g
}

/// Found: the equivalent game gives the same costs and u' = a·u: K' S = a K on B_{T_ini}
/// (S = diag(a on input entries, b on output entries)) and L' = a L. The entries of K' are not
/// the naively rescaled entries of K: the reported representative vanishes on the orthogonal
/// complement of B_{T_ini}, and rescaling changes which complement is orthogonal.
/// Accuracy by a/b: 1e-15 for a/b ≥ 1 (up to 1e12), ~3e-10 for a/b = 1e-6, ~4e-4 (costs) for
/// a/b = 1e-12; `scale_warning` fires whenever the rms ratio exceeds 1e4, so every case that
/// loses digits is warned about, and the order, lag and t_limit stay right in all of them.
#[test]
fn rescaled_inputs_and_outputs_give_the_equivalent_equilibrium() {
    let t = 10;
    let base = paper_game(200, 1);
    let base_pred = predictors(&base, t, &RankOptions::default());
    let mut s = solver(&base, t, SolverSettings::default());
    s.solve(&base_pred, base.costs(), t).unwrap();
    let basis = base_pred.behavior_basis().to_owned();
    let k_on_b = s.k(1) * &basis;
    let l_base = s.l(1).to_owned();
    let z0 = base.initial.stacked();
    let j_base: Vec<f64> = (0..2).map(|i| s.cost(i, z0.as_ref())).collect();

    let cap = RankOptions {
        max_depth: Some(12),
        ..Default::default()
    };
    // (a, b, tolerance on K and L, tolerance on the costs)
    for (a, b, tol_k, tol_j) in [
        (1e6, 1e6, 1e-12, 1e-12),
        (1e-6, 1e-6, 1e-12, 1e-12),
        (1e6, 1.0, 1e-12, 1e-12),
        (1.0, 1e-6, 1e-12, 1e-12),
        (1e6, 1e-6, 1e-12, 1e-12),
        (1e-6, 1.0, 1e-8, 1e-8),
        (1.0, 1e6, 1e-8, 1e-8),
        (1e-6, 1e6, 1e-2, 1e-2),
    ] {
        let g = rescaled(a, b);
        let report = RankReport::analyze(&g.data, g.t_ini, &cap).unwrap();
        assert_eq!(
            (report.order, report.lag, report.t_limit),
            (3, 2, 10),
            "a = {a}, b = {b}"
        );
        let warned = report
            .warnings
            .iter()
            .any(|w| w.contains("differ in scale"));
        assert_eq!(warned, a / b > 1e4 || b / a > 1e4, "a = {a}, b = {b}");
        // Digits are lost only where the report warns.
        assert!(warned || tol_k <= 1e-12, "a = {a}, b = {b}");

        let pred = predictors(&g, t, &RankOptions::default());
        let mut s = solver(&g, t, SolverSettings::default());
        s.solve(&pred, g.costs(), t).unwrap();
        let scale = Mat::from_fn(8, 8, |i, j| match (i == j, i < 4) {
            (false, _) => 0.0,
            (true, true) => a,
            (true, false) => b,
        });
        let lhs = s.k(1) * &scale * &basis;
        let rhs = &k_on_b * Scale(a);
        let dk = (&lhs - &rhs).norm_max() / rhs.norm_max();
        let dl = (0..2)
            .map(|r| (s.l(1)[r] - a * l_base[r]).abs() / (a * l_base.norm_max()))
            .fold(0.0, f64::max);
        let z = g.initial.stacked();
        let dj = (0..2)
            .map(|i| rel(s.cost(i, z.as_ref()), j_base[i]))
            .fold(0.0, f64::max);
        eprintln!("a = {a:e}, b = {b:e}: ΔK {dk:.1e}, ΔL {dl:.1e}, ΔJ {dj:.1e}");
        assert!(
            dk <= tol_k && dl <= tol_k,
            "a = {a}, b = {b}: ΔK {dk:e}, ΔL {dl:e}"
        );
        assert!(dj <= tol_j, "a = {a}, b = {b}: ΔJ {dj:e}");
    }
}

// ---------------------------------------------------------------- δ_i = 1, long horizons

/// Found: with δ_1 = δ_2 = 1 the data-driven game still matches the known game at T = 100
/// (Theorem 1, ~2e-15), the window recursion equals Algorithm 1 at T = 100, the sweep
/// converges (T* = 11) and every horizon from T* on is a stable closed loop. The known
/// infinite-horizon game has no finite cost when δ = 1 (w̄ grows by the steady-state stage
/// cost each step): `infinite_horizon` returns the limiting gains and flags the costs unbounded.
#[test]
fn unit_discount_with_long_horizons() {
    let mut game = paper_game(500, 1);
    for pl in game.players.iter_mut() {
        pl.discount = 1.0;
    }
    let t = 100;
    let pred = predictors(&game, t, &RankOptions::default());
    let (gap, s) = theorem1_gap(&game, &pred, t);
    eprintln!("Theorem 1 gap at T = {t}: {gap:e}");
    assert!(gap < 1e-9, "Theorem 1 gap at T = {t}: {gap:e}");

    let w = window_gains(&pred, game.costs(), t, 1e12).unwrap();
    let dk = (w.k(t) - s.k(1)).norm_max();
    let dl = (w.l(t) - s.l(1)).norm_max();
    assert!(
        dk < 1e-9 && dl < 1e-9,
        "window vs Algorithm 1 at T = {t}: {dk:e}, {dl:e}"
    );

    let z0 = game.initial.stacked();
    let mut opts = SweepOptions::new(t);
    opts.steps = 300;
    let sw = sweep(&pred, game.costs(), z0.as_ref(), &opts, None).unwrap();
    let t_star = sw.selected_horizon.expect("converges");
    eprintln!("δ = 1: {}", sw.message);
    assert!(t_star < 30, "{}", sw.message);
    for h in &sw.horizons[t_star - 1..] {
        assert!(!h.divergent, "T = {}: ρ = {}", h.horizon, h.spectral_radius);
        assert!(h.closed_loop_cost.iter().all(Option::is_some));
    }

    // Undiscounted: the infinite-horizon known game has no finite value here.
    let sys = game.system.as_ref().unwrap();
    let opts = InfiniteOptions {
        max_iter: 5000,
        ..Default::default()
    };
    // The gains settle and are the limit of the finite-horizon gains; the costs are unbounded
    // (the closed loop cannot hold both players' references), which the result says.
    let k = infinite_horizon(
        Dynamics::from(sys),
        game.costs(),
        sys.x1.as_ref().map(|x| x.as_ref()),
        opts,
    )
    .expect("the gains settle with δ = 1");
    assert!(
        k.unbounded.iter().any(|&u| u),
        "some cost is unbounded: {:?}",
        k.unbounded
    );
    for (cost, unbounded) in k.cost.as_ref().expect("x1 given").iter().zip(&k.unbounded) {
        assert_eq!(
            cost.is_none(),
            *unbounded,
            "no finite cost for an unbounded player"
        );
    }
    let long = finite_horizon(Dynamics::from(sys), game.costs(), 400, None, 1e12).unwrap();
    for (row, row400) in k.k.iter().zip(&long.stages[0].k) {
        for (a, b) in row.iter().zip(row400) {
            assert!((a - b).abs() < 1e-8, "K̄ {a} against K̄_1(400) {b}");
        }
    }
}

// ---------------------------------------------------------------- unstable, short runs

/// Found: an open-loop unstable system (spectral radius 1.4) seen through 40 runs of 15 steps
/// each (short, so that no run grows by more than 1.4^15 ≈ 150) gives the right order and lag,
/// and t_limit = 15 − T_ini: the depth is limited by the run length, not by the column count.
/// Theorem 1 holds to ~1e-13 at that horizon, and the sweep finds stabilizing horizons
/// (T ≥ 4 here; T = 1..3 are reported divergent).
#[test]
fn unstable_system_from_a_mosaic_of_short_runs() {
    let mut rng = sysdata::rng(2024);
    let mut sys = ddgame_testkit::random_system(&mut rng, 3, 2, 2, 1.4);
    sys.x1 = None;
    assert!(spectral_radius(&sys.a) > 1.3);
    let sizes = [1, 1];
    let players = (0..2).map(|i| player(i, &sizes, 2, 0.95)).collect();
    let t_ini = lag(&sys);
    let runs = vec![15; 40];
    let game = game_on(sys, players, t_ini, &runs, 1.0, 11);
    let report = RankReport::analyze(&game.data, game.t_ini, &RankOptions::default()).unwrap();
    assert_eq!(report.order, 3);
    assert_eq!(report.lag, t_ini);
    // Every run covers depths up to 15; 40 columns at L = 15 are enough for 2·15 + 3 = 33.
    assert_eq!(report.t_limit, 15 - t_ini, "{}", report.limit_reason);
    let t = report.t_limit;
    let pred = predictors(&game, t, &RankOptions::default());
    let (gap, _) = theorem1_gap(&game, &pred, t);
    eprintln!("Theorem 1 gap at T = {t}: {gap:e}");
    assert!(gap < 1e-8, "Theorem 1 gap at T = {t}: {gap:e}");

    let z0 = game.initial.stacked();
    let mut opts = SweepOptions::new(t);
    opts.steps = 200;
    let sw = sweep(&pred, game.costs(), z0.as_ref(), &opts, None).unwrap();
    let stable: Vec<usize> = sw
        .horizons
        .iter()
        .filter(|h| !h.divergent)
        .map(|h| h.horizon)
        .collect();
    eprintln!(
        "unstable plant: stable closed loops at T = {stable:?}; ρ(T_max) = {:.3}",
        sw.horizons[t - 1].spectral_radius
    );
    assert!(stable.contains(&t), "the longest horizon stabilizes");
    // Divergent horizons are reported with a radius ≥ 1 and no panic; costs may be null.
    for h in sw.horizons.iter().filter(|h| h.divergent) {
        assert!(h.spectral_radius >= 1.0);
    }
}

// ---------------------------------------------------------------- sizes

fn shape(inputs: Vec<usize>, outputs: usize, states: usize, extra_t_ini: usize) -> GameShape {
    GameShape {
        inputs,
        outputs,
        states,
        horizon: 6,
        extra_t_ini,
        trajectories: 2,
        varying_reference: false,
        unit_discount: false,
        seed: 0,
    }
}

/// Finds a random game of the shape for which the known game is solvable (indefinite cross
/// weights can make a stage problem non-convex), trying a few seeds.
fn solvable_game(mut s: GameShape) -> Game {
    for seed in 0..20 {
        s.seed = seed;
        let g = random_game(&s).game;
        let sys = g.system.as_ref().unwrap();
        if finite_horizon(Dynamics::from(sys), g.costs(), s.horizon, None, 1e12).is_ok() {
            return g;
        }
    }
    panic!("no solvable game of shape {s:?} in 20 seeds");
}

/// Theorem 1, window = Algorithm 1, play and the receding-horizon costs for one shape.
fn check_shape(game: &Game, what: &str) {
    let t = 6;
    let pred = predictors(game, t, &RankOptions::default());
    let (gap, _) = theorem1_gap(game, &pred, t);
    eprintln!("{what}: Theorem 1 gap {gap:e}");
    assert!(gap < 1e-8, "{what}: Theorem 1 gap {gap:e}");
    let w = window_gains(&pred, game.costs(), t, 1e12).unwrap();
    let b = backward_gains(&pred, game.costs(), t, SolverSettings::default(), None).unwrap();
    for h in 0..t {
        let dk = (w.k(h + 1) - b.k(h + 1)).norm_max() / b.k(h + 1).norm_max().max(1.0);
        assert!(
            dk < 1e-9,
            "{what}: window vs backward at T = {}: {dk:e}",
            h + 1
        );
    }
    let z0 = game.initial.stacked();
    let horizons: Vec<usize> = (0..game.n_players()).map(|i| t - i % 3).collect();
    let p = play(&pred, game.costs(), z0.as_ref(), &horizons, 50, 1e12).unwrap();
    assert_eq!(p.trajectory.u.len(), 50);
    assert_eq!(p.trajectory.u[0].len(), game.m());
    assert_eq!(p.trajectory.y[0].len(), game.p());
}

/// Found: a single player (an LQ tracking problem) goes through every layer unchanged.
#[test]
fn one_player() {
    let game = solvable_game(shape(vec![2], 2, 3, 0));
    assert_eq!(game.n_players(), 1);
    check_shape(&game, "N = 1");
}

/// Found: more inputs than outputs (m_1 = 3 > p = 2, m = 5) is fine: G_t has more input
/// columns than rows and Algorithm 1 still matches the oracle.
#[test]
fn more_inputs_than_outputs() {
    let game = solvable_game(shape(vec![3, 2], 2, 3, 0));
    assert!(game.players[0].inputs > game.p());
    check_shape(&game, "m_i > p");
}

/// Found: one output and three players (p = 1 < m = 3; lag = n = 3).
#[test]
fn one_output() {
    let game = solvable_game(shape(vec![1, 1, 1], 1, 3, 0));
    assert_eq!(game.p(), 1);
    check_shape(&game, "p = 1");
}

/// Found: T_ini = 8 against a lag of 2 on the paper's system. The window col(u_ini, y_ini) has
/// 32 entries but B_{T_ini} only dimension 8·2 + 3 = 19; the reported K_1 vanishes on its
/// orthogonal complement (to 1e-12), the first moves and costs match the oracle, and the sweep
/// still converges.
#[test]
fn t_ini_much_larger_than_the_lag() {
    let sys = ddgame_testkit::paper_system();
    let players = ddgame_testkit::paper_players();
    let t_ini = 8;
    let game = game_on(sys, players, t_ini, &[300], 5.0, 3);
    let report = RankReport::analyze(&game.data, game.t_ini, &RankOptions::default()).unwrap();
    assert_eq!((report.order, report.lag), (3, 2));
    let t = 20;
    let pred = predictors(&game, t, &RankOptions::default());
    assert_eq!(pred.behavior_basis().ncols(), t_ini * 2 + 3);
    let (gap, s) = theorem1_gap(&game, &pred, t);
    eprintln!("T_ini = {t_ini}: Theorem 1 gap {gap:e}");
    assert!(gap < 1e-8, "Theorem 1 gap {gap:e}");
    let u = pred.behavior_basis();
    let k1 = s.k(1);
    let d0 = pred.window_len();
    let off = k1.get(.., ..d0) - (k1.get(.., ..d0) * u) * u.transpose();
    assert!(
        off.norm_max() < 1e-12 * k1.norm_max().max(1.0),
        "K_1 on B^⊥: {}",
        off.norm_max()
    );
    let z0 = game.initial.stacked();
    let mut opts = SweepOptions::new(t);
    opts.steps = 200;
    let sw = sweep(&pred, game.costs(), z0.as_ref(), &opts, None).unwrap();
    assert!(sw.selected_horizon.is_some(), "{}", sw.message);
}

// ---------------------------------------------------------------- divergent closed loops

/// Found: on the paper's data the T = 1 closed loop has spectral radius ≈ 1.099: the sweep marks
/// it divergent and carries on (its cost over 1000 steps is still finite: ≈ 30.9 for player 1,
/// ≈ 3.9e37 for player 2; null where it overflows), later horizons are stable. Play with horizons [1, 1] is the same
/// loop: divergent, the costs null once the trajectory overflows (20000 steps), no panic.
#[test]
fn divergent_closed_loops_are_reported_not_fatal() {
    let game = paper_game(500, 1);
    let pred = predictors(&game, 10, &RankOptions::default());
    let z0 = game.initial.stacked();
    let sw = sweep(
        &pred,
        game.costs(),
        z0.as_ref(),
        &SweepOptions::new(10),
        None,
    )
    .unwrap();
    let first = &sw.horizons[0];
    eprintln!(
        "T = 1: ρ = {}, J̃ = {:?}",
        first.spectral_radius, first.closed_loop_cost
    );
    assert!(first.divergent);
    assert!(first.spectral_radius > 1.05 && first.spectral_radius < 1.15);
    assert!(!sw.horizons[9].divergent);

    let p = play(&pred, game.costs(), z0.as_ref(), &[1, 1], 200, 1e12).unwrap();
    assert!(p.divergent);
    assert!((p.spectral_radius - first.spectral_radius).abs() < 1e-12);
    // The same gains as the sweep's T = 1.
    for r in 0..2 {
        assert_eq!(p.k[r], first.k1[r]);
    }
    // Long enough to overflow: the costs become null, the run still ends normally.
    let p = play(&pred, game.costs(), z0.as_ref(), &[1, 1], 20_000, 1e12).unwrap();
    assert!(
        p.closed_loop_cost.iter().all(Option::is_none),
        "{:?}",
        p.closed_loop_cost
    );
    // The trajectory stops at the last finite step, so that it can be read back.
    let kept = p.trajectory.y.len();
    assert!(kept > 1000 && kept < 20_000, "{kept} steps kept");
    assert!(p.trajectory.y.iter().flatten().all(|v| v.is_finite()));
    assert!(p.trajectory.u.iter().flatten().all(|v| v.is_finite()));
    // Mixed: one short-sighted player and one far-sighted one.
    let p = play(&pred, game.costs(), z0.as_ref(), &[1, 10], 200, 1e12).unwrap();
    eprintln!(
        "horizons [1, 10]: ρ = {:.4}, divergent = {}",
        p.spectral_radius, p.divergent
    );
    assert!(p.spectral_radius.is_finite());
}

/// Also found while building the cases above: a single long run of the unstable system gives
/// data that grow like ρ^k: after 60 steps at ρ = 1.4 the outputs have rms ≈ 2.6e7 against
/// inputs of rms ≈ 0.6. The rank report still reads the order, and its scale warning is what
/// tells the user something is off.
#[test]
fn one_long_run_of_an_unstable_system() {
    let mut rng = sysdata::rng(2024);
    let sys = ddgame_testkit::random_system(&mut rng, 3, 2, 2, 1.4);
    let u = uniform_inputs(4, 60, 2, 1.0);
    let (y, _) = sys.simulate(Col::from_fn(3, |_| 0.5).as_ref(), u.as_ref());
    let data = vec![Trajectory::new(u, y)];
    let r = RankReport::analyze(&data, lag(&sys), &RankOptions::default());
    match r {
        Ok(r) => {
            eprintln!(
                "one long unstable run: order {}, lag {}, warnings {:?}",
                r.order, r.lag, r.warnings
            );
            assert_eq!(r.order, 3);
        }
        Err(e) => panic!("rank report: {e}"),
    }
}
