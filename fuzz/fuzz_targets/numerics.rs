//! The numerical core on small arbitrary games: `Game::new` (may refuse), then
//! `RankReport::analyze` and `predictors_for_horizon` (may refuse), `Solver::solve` (may fail)
//! and `window_gains` (may fail). No input may panic, and every `Ok` must hold finite numbers.
//!
//! Sizes: N = 1..=3 players of m_i = 1..=2 inputs, p = 1..=3 outputs, T_ini = 1..=3, a horizon
//! of 1..=4, 1..=3 trajectories of up to 64 samples. Data come from a small known system
//! (n = 0..=3, possibly noisy) or straight from the input; every value is bounded and finite.
#![no_main]

use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_game::{
    uniform_inputs, Game, InitialWindow, Objective, Player, Reference, System, Trajectory,
};
use ddgame_hankel::{predictors_for_horizon, RankOptions, RankReport, Tolerance};
use faer::{Col, Mat, MatRef};
use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;

/// A bounded value: k/16 for k in −128..=127.
fn v(k: i8) -> f64 {
    f64::from(k) / 16.0
}

/// A square n × n matrix from up to 9 entries, in one of a few shapes.
#[derive(Arbitrary, Debug)]
enum SquareCase {
    /// F Fᵀ: positive semidefinite, possibly singular.
    Gram([i8; 9]),
    /// F Fᵀ + I/16: positive definite.
    GramShifted([i8; 9]),
    /// (F + Fᵀ)/2: symmetric, possibly indefinite.
    Symmetric([i8; 9]),
    /// F as given: possibly not symmetric.
    Raw([i8; 9]),
}

impl SquareCase {
    fn build(&self, n: usize) -> Mat<f64> {
        let f = |e: &[i8; 9]| Mat::from_fn(n, n, |i, j| v(e[(i * n + j) % 9]));
        match self {
            SquareCase::Gram(e) => {
                let f = f(e);
                &f * f.transpose()
            }
            SquareCase::GramShifted(e) => {
                let f = f(e);
                &f * f.transpose() + Mat::<f64>::identity(n, n) * (1.0 / 16.0)
            }
            SquareCase::Symmetric(e) => {
                let f = f(e);
                (&f + f.transpose()) * 0.5
            }
            SquareCase::Raw(e) => f(e),
        }
    }
}

#[derive(Arbitrary, Debug)]
enum ReferenceCase {
    Constant([i8; 3]),
    /// 1..=5 stages (fewer than the horizon is an error of the solver, not a panic).
    PerStage(u8, [i8; 15]),
}

#[derive(Arbitrary, Debug)]
struct PlayerCase {
    inputs: u8,
    q: SquareCase,
    r: [SquareCase; 3],
    /// 0: δ = 1; k: δ = k/256.
    discount: u8,
    reference: ReferenceCase,
}

#[derive(Arbitrary, Debug)]
struct SystemCase {
    n: u8,
    a: [i8; 9],
    b: [i8; 18],
    c: [i8; 9],
    d: [i8; 18],
    /// Attach the system to the game (validated by `Game::new`, unused by the solvers).
    attach: bool,
}

#[derive(Arbitrary, Debug)]
enum InputsCase {
    /// Uniform on [−1, 1], seeded.
    Seeded(u64),
    /// The given values, repeated cyclically (periodic data: rank deficient).
    Cyclic([i8; 8]),
}

#[derive(Arbitrary, Debug)]
enum OutputsCase {
    /// The known system's response from x0.
    System([i8; 3]),
    /// The system's response plus uniform noise of size 2^−(k % 40).
    Noisy([i8; 3], u64, u8),
    /// The given values, repeated cyclically.
    Cyclic([i8; 8]),
}

#[derive(Arbitrary, Debug)]
struct TrajectoryCase {
    len: u8,
    u: InputsCase,
    y: OutputsCase,
    /// Scales inputs and outputs by 2^(k % 31) (badly scaled data).
    scale: i8,
}

#[derive(Arbitrary, Debug)]
enum InitialCase {
    /// The system's response to seeded inputs from x0: on the behavior of system data.
    System([i8; 3], u64),
    /// Values as given.
    Raw([i8; 16]),
}

#[derive(Arbitrary, Debug)]
enum ToleranceCase {
    Default,
    /// 10^−(k % 17).
    Relative(u8),
    /// 10^((k % 24) − 16).
    Absolute(u8),
}

#[derive(Arbitrary, Debug)]
struct Case {
    n_players: u8,
    players: [PlayerCase; 3],
    p: u8,
    t_ini: u8,
    horizon: u8,
    system: SystemCase,
    n_data: u8,
    data: [TrajectoryCase; 3],
    initial: InitialCase,
    tol: ToleranceCase,
    /// max_elements = 2^(8 + k % 10); for k ≥ 128 the T_limit search also stops at depth
    /// T_ini + T + 1.
    budget: u8,
    /// max_condition = 10^(k % 16), or the default 1e12 for k ≥ 128.
    condition: u8,
}

fn system(sc: &SystemCase, m: usize, p: usize) -> System {
    let n = usize::from(sc.n % 4);
    System {
        a: Mat::from_fn(n, n, |i, j| v(sc.a[i * n + j]) / 2.0),
        b: Mat::from_fn(n, m, |i, j| v(sc.b[i * m + j])),
        c: Mat::from_fn(p, n, |i, j| v(sc.c[i * n + j])),
        d: Mat::from_fn(p, m, |i, j| v(sc.d[i * m + j])),
        x1: None,
    }
}

fn x0(sys: &System, e: &[i8; 3]) -> Col<f64> {
    Col::from_fn(sys.n(), |i| v(e[i]))
}

fn cyclic(rows: usize, cols: usize, e: &[i8; 8]) -> Mat<f64> {
    Mat::from_fn(rows, cols, |i, j| v(e[(i * cols + j) % 8]))
}

fn trajectory(tc: &TrajectoryCase, sys: &System, m: usize, p: usize) -> Trajectory {
    let len = usize::from(tc.len % 65); // 0 is refused by Game::new
    let u = match &tc.u {
        InputsCase::Seeded(seed) => uniform_inputs(*seed, len, m, 1.0),
        InputsCase::Cyclic(e) => cyclic(len, m, e),
    };
    let y = match &tc.y {
        OutputsCase::System(e) => sys.simulate(x0(sys, e).as_ref(), u.as_ref()).0,
        OutputsCase::Noisy(e, seed, k) => {
            let level = (-f64::from(k % 40)).exp2();
            sys.simulate(x0(sys, e).as_ref(), u.as_ref()).0 + uniform_inputs(*seed, len, p, level)
        }
        OutputsCase::Cyclic(e) => cyclic(len, p, e),
    };
    let s = f64::from(tc.scale % 31).exp2();
    Trajectory::new(u * s, y * s)
}

fn player(pc: &PlayerCase, sizes: &[usize], p: usize, i: usize) -> Player {
    let reference = match &pc.reference {
        ReferenceCase::Constant(e) => Reference::Constant(Col::from_fn(p, |k| v(e[k]))),
        ReferenceCase::PerStage(stages, e) => {
            let stages = 1 + usize::from(stages % 5);
            Reference::PerStage(Mat::from_fn(p, stages, |k, t| v(e[(t * p + k) % 15])))
        }
    };
    Player {
        name: format!("player {}", i + 1),
        inputs: sizes[i],
        q: pc.q.build(p),
        r: sizes
            .iter()
            .zip(&pc.r)
            .map(|(&mj, rc)| rc.build(mj))
            .collect(),
        discount: match pc.discount {
            0 => 1.0,
            k => f64::from(k) / 256.0,
        },
        reference,
        objective: Objective::Minimize,
    }
}

fn finite(what: &str, a: MatRef<'_, f64>) {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            assert!(a[(i, j)].is_finite(), "{what}[{i}][{j}] = {}", a[(i, j)]);
        }
    }
}

fn finite_all<'a>(what: &str, xs: impl IntoIterator<Item = &'a f64>) {
    for (k, x) in xs.into_iter().enumerate() {
        assert!(x.is_finite(), "{what}[{k}] = {x}");
    }
}

fuzz_target!(|case: Case| {
    // The solvers' own parallelism is beside the point here; one thread keeps runs comparable.
    static SEQ: std::sync::Once = std::sync::Once::new();
    SEQ.call_once(|| faer::set_global_parallelism(faer::Par::Seq));

    let n_players = 1 + usize::from(case.n_players % 3);
    let p = 1 + usize::from(case.p % 3);
    let t_ini = 1 + usize::from(case.t_ini % 3);
    let horizon = 1 + usize::from(case.horizon % 4);
    let sizes: Vec<usize> = case.players[..n_players]
        .iter()
        .map(|pc| 1 + usize::from(pc.inputs % 2))
        .collect();
    let m: usize = sizes.iter().sum();

    let players: Vec<Player> = (0..n_players)
        .map(|i| player(&case.players[i], &sizes, p, i))
        .collect();
    let sys = system(&case.system, m, p);
    let n_data = 1 + usize::from(case.n_data % 3);
    let data: Vec<Trajectory> = case.data[..n_data]
        .iter()
        .map(|tc| trajectory(tc, &sys, m, p))
        .collect();
    let initial = match &case.initial {
        InitialCase::System(e, seed) => {
            let u = uniform_inputs(*seed, t_ini, m, 1.0);
            let y = sys.simulate(x0(&sys, e).as_ref(), u.as_ref()).0;
            InitialWindow { u, y }
        }
        InitialCase::Raw(e) => InitialWindow {
            u: Mat::from_fn(t_ini, m, |i, j| v(e[(i * m + j) % 16])),
            y: Mat::from_fn(t_ini, p, |i, j| v(e[(7 + i * p + j) % 16])),
        },
    };
    let attached = case.system.attach.then(|| sys.clone());
    let game = match Game::new(t_ini, players, data, initial, attached) {
        Ok(g) => g,
        Err(e) => {
            ddgame_fuzz::note!("{e}");
            return;
        }
    };

    ddgame_fuzz::note!(
        "game: inputs {sizes:?}, p = {p}, t_ini = {t_ini}, horizon {horizon}, {n_data} trajectories of {:?} samples",
        game.data.iter().map(Trajectory::len).collect::<Vec<_>>()
    );
    let opts = RankOptions {
        tol: match case.tol {
            ToleranceCase::Default => Tolerance::Default,
            ToleranceCase::Relative(k) => Tolerance::Relative(10f64.powi(-i32::from(k % 17))),
            ToleranceCase::Absolute(k) => Tolerance::Absolute(10f64.powi(i32::from(k % 24) - 16)),
        },
        max_elements: 1 << (8 + case.budget % 10),
        max_depth: (case.budget >= 128).then_some(t_ini + horizon + 1),
        ..RankOptions::default()
    };
    let max_condition = if case.condition >= 128 {
        1e12
    } else {
        10f64.powi(i32::from(case.condition % 16))
    };

    match RankReport::analyze(&game.data, t_ini, &opts) {
        Ok(report) => {
            ddgame_fuzz::note!(
                "rank report: n = {}, lag = {}, t_limit = {}",
                report.order,
                report.lag,
                report.t_limit
            );
            assert!(report.lag >= 1 || report.order == 0);
            for pr in &report.probes {
                finite_all("singular values", &pr.singular_values);
                assert!(pr.singular_values.iter().all(|&s| s >= 0.0));
                assert!(
                    pr.singular_values.windows(2).all(|w| w[0] >= w[1]),
                    "singular values not sorted: {:?}",
                    pr.singular_values
                );
                assert!(pr.rank <= pr.rows.min(pr.columns));
                assert!(pr.info.threshold.is_finite() && pr.info.threshold >= 0.0);
            }
        }
        Err(e) => {
            ddgame_fuzz::note!("{e}");
        }
    }

    let (pred, order_lag) = match predictors_for_horizon(&game.data, t_ini, horizon, &opts) {
        Ok(x) => x,
        Err(e) => {
            ddgame_fuzz::note!("{e}");
            return;
        }
    };
    ddgame_fuzz::note!("predictors: Ok (T = {horizon})");
    assert_eq!(pred.t_max(), horizon);
    assert!(order_lag.lag <= t_ini);
    let d0 = t_ini * (m + p);
    for t in 1..=horizon {
        let g = pred.g(t);
        assert_eq!(g.shape(), (p, d0 + t * m));
        finite("G_t", g);
    }
    finite("behavior basis", pred.behavior_basis());
    let z = game.initial.stacked();
    let check = pred.check_initial(z.as_ref(), 1e-6);
    assert!(
        check.residual.is_finite(),
        "initial residual {}",
        check.residual
    );
    let z0 = if check.consistent {
        z
    } else {
        pred.project(z.as_ref())
    };
    finite("projected window", z0.as_mat());

    let dims = Dims {
        inputs: sizes.clone(),
        outputs: p,
        t_ini,
        t_max: horizon,
    };
    let settings = SolverSettings {
        max_condition,
        ..Default::default()
    };
    let mut solver = Solver::new(dims, settings);
    match solver.solve(&pred, game.costs(), horizon) {
        Ok(info) => {
            ddgame_fuzz::note!("solve: Ok, max condition {:.3e}", info.max_condition);
            assert_eq!(info.horizon, horizon);
            assert!(info.max_condition.is_finite() && info.max_condition <= max_condition);
            assert!(info.max_condition >= 0.5, "κ₁ = {} < 1", info.max_condition);
            let eq = solver.equilibrium(z0.as_ref());
            assert_eq!(eq.stages.len(), horizon);
            for s in &eq.stages {
                assert_eq!(s.k.len(), m);
                for row in &s.k {
                    finite_all("K_t", row);
                }
                finite_all("L_t", &s.l);
            }
            finite_all("cost", &eq.cost);
            for pv in &eq.value {
                for row in &pv.p {
                    finite_all("P^i_1", row);
                }
                finite_all("S^i_1", &pv.s);
                assert!(pv.w.is_finite(), "w^i_1 = {}", pv.w);
            }
        }
        Err(e) => {
            ddgame_fuzz::note!("{e}");
        }
    }

    // Refused for per-stage references; computed for constant ones.
    match ddgame_horizon::window_gains(&pred, game.costs(), horizon, max_condition) {
        Ok(gains) => {
            ddgame_fuzz::note!("window_gains: Ok");
            assert!(game.costs().constant_references());
            assert_eq!(gains.horizons(), horizon);
            for t in 1..=horizon {
                let c = gains.condition(t);
                assert!(
                    c >= 0.5 && c <= max_condition,
                    "κ₁ = {c}, limit {max_condition}"
                );
                assert_eq!(gains.k(t).shape(), (m, d0));
                finite("K_1(T)", gains.k(t));
                finite("L_1(T)", gains.l(t).as_mat());
            }
        }
        Err(e) => {
            ddgame_fuzz::note!("{e}");
        }
    }
});
