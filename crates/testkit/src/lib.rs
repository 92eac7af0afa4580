//! # ddgame-testkit — shared test support
//!
//! The paper's Section 5 example built in code, random controllable and observable systems,
//! and proptest strategies for random games (N 1–4, m_i 1–3, p 1–4, n 1–6, several trajectories,
//! constant and time-varying references, δ_i < 1 and = 1). Used as a dev-dependency only.

use ddgame_game::{
    uniform_inputs, Game, InitialWindow, Objective, Player, Reference, System, Trajectory,
};
use faer::{Col, Mat};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The paper's system (Section 5) with D = [[0.1, 0.5], [−0.4, 1.0]] (design notes §7).
pub fn paper_system() -> System {
    System {
        a: mat(&[&[0.9, 0.2, -0.6], &[-0.4, 0.8, 0.2], &[0.5, 0.3, 0.1]]),
        b: mat(&[&[1.0, -0.3], &[-2.0, 0.5], &[-0.3, 0.3]]),
        c: mat(&[&[-1.0, 0.3, -0.2], &[-0.1, 0.5, 1.0]]),
        d: mat(&[&[0.1, 0.5], &[-0.4, 1.0]]),
        x1: None,
    }
}

/// The paper's two players (eq. 5.2).
pub fn paper_players() -> Vec<Player> {
    vec![
        Player {
            name: "player 1".into(),
            inputs: 1,
            q: mat(&[&[2.0, 0.2], &[0.2, 2.0]]),
            r: vec![mat(&[&[0.5]]), mat(&[&[-0.1]])],
            discount: 0.8,
            reference: Reference::Constant(col(&[-1.0, 0.3])),
            objective: Objective::Minimize,
        },
        Player {
            name: "player 2".into(),
            inputs: 1,
            q: mat(&[&[3.0, 0.5], &[0.5, 3.0]]),
            r: vec![mat(&[&[-0.3]]), mat(&[&[1.0]])],
            discount: 0.9,
            reference: Reference::Constant(col(&[0.4, -0.3])),
            objective: Objective::Minimize,
        },
    ]
}

/// The paper's printed u_ini = (u_{−1}, u_0).
pub const PAPER_U_INI: [[f64; 2]; 2] = [[-0.640, -4.741], [0.497, -0.647]];

/// The paper's printed K^{1*}, K^{2*} (three decimals) and L^{1*}, L^{2*}.
pub const PAPER_K: [[f64; 8]; 2] = [
    [0.079, 0.090, -0.335, 0.167, -0.129, 0.039, 0.067, 0.018],
    [0.182, 0.069, 1.217, 0.168, -0.108, -0.032, -0.231, -0.509],
];
pub const PAPER_L: [f64; 2] = [0.146, 0.064];

/// The paper's game: `samples` offline samples with inputs uniform on [−5, 5] (seeded), x^d_1 = 0,
/// and the printed u_ini from x_{−1} = (−1, −1, −1); `system` carries the matched x_1.
pub fn paper_game(samples: usize, seed: u64) -> Game {
    let mut sys = paper_system();
    let u = uniform_inputs(seed, samples, 2, 5.0);
    let (y, _) = sys.simulate(Col::zeros(3).as_ref(), u.as_ref());
    let u_ini = Mat::from_fn(2, 2, |k, j| PAPER_U_INI[k][j]);
    let (y_ini, x1) = sys.simulate(col(&[-1.0, -1.0, -1.0]).as_ref(), u_ini.as_ref());
    sys.x1 = Some(x1);
    Game::new(
        2,
        paper_players(),
        vec![Trajectory::new(u, y)],
        InitialWindow { u: u_ini, y: y_ini },
        Some(sys),
    )
    .expect("the paper's game is valid")
}

/// A matrix from rows.
pub fn mat(rows: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// A column from entries.
pub fn col(v: &[f64]) -> Col<f64> {
    Col::from_fn(v.len(), |i| v[i])
}

/// A player of a game with one output: one input, output weight q, R^{ij} = r[j], δ = 1, zero
/// reference.
pub fn scalar_player(name: &str, q: f64, r: &[f64]) -> Player {
    Player {
        name: name.into(),
        inputs: 1,
        q: mat(&[&[q]]),
        r: r.iter().map(|&rij| mat(&[&[rij]])).collect(),
        discount: 1.0,
        reference: Reference::Constant(Col::zeros(1)),
        objective: Objective::Minimize,
    }
}

/// Observability index of (A, C): the smallest l with rank col(C, CA, …, CA^{l−1}) = n.
pub fn lag(sys: &System) -> usize {
    let n = sys.n();
    if n == 0 {
        return 0;
    }
    let p = sys.p();
    let mut obs = Mat::<f64>::zeros(0, n);
    let mut block = sys.c.clone();
    for l in 1..=n {
        let mut next = Mat::zeros(obs.nrows() + p, n);
        next.get_mut(..obs.nrows(), ..).copy_from(&obs);
        next.get_mut(obs.nrows().., ..).copy_from(&block);
        obs = next;
        let s = obs.singular_values().expect("svd");
        let tol = s[0] * 1e-10;
        if s.iter().filter(|&&x| x > tol).count() == n {
            return l;
        }
        block = &block * &sys.a;
    }
    n
}

/// A random system with spectral radius about `radius`: A = radius · Q D Qᵀ-like mixing of a
/// random matrix scaled by its spectral radius; B, C, D standard normal-ish entries in [−1, 1].
/// Controllable and observable with probability one.
pub fn random_system(rng: &mut ChaCha8Rng, n: usize, m: usize, p: usize, radius: f64) -> System {
    let mut a = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    let rho = spectral_radius(&a).max(1e-3);
    a *= faer::Scale(radius / rho);
    System {
        a,
        b: Mat::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0)),
        c: Mat::from_fn(p, n, |_, _| rng.random_range(-1.0..1.0)),
        d: Mat::from_fn(p, m, |_, _| rng.random_range(-0.5..0.5)),
        x1: None,
    }
}

/// max |λ(A)|.
pub fn spectral_radius(a: &Mat<f64>) -> f64 {
    if a.nrows() == 0 {
        return 0.0;
    }
    a.eigenvalues()
        .expect("eigenvalues")
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// A random game on a random system, with everything Theorem 1 needs: T_ini = lag (+ extra),
/// offline data rich enough for `horizon`, and initial data matched with `system.x1`.
#[derive(Clone, Debug)]
pub struct RandomGame {
    pub game: Game,
    pub horizon: usize,
    pub seed: u64,
}

/// Parameters of a random game.
#[derive(Clone, Debug)]
pub struct GameShape {
    pub inputs: Vec<usize>,
    pub outputs: usize,
    pub states: usize,
    pub horizon: usize,
    pub extra_t_ini: usize,
    pub trajectories: usize,
    pub varying_reference: bool,
    pub unit_discount: bool,
    pub seed: u64,
}

/// Builds the random game of a shape (deterministic in `shape.seed`).
pub fn random_game(shape: &GameShape) -> RandomGame {
    let mut rng = ChaCha8Rng::seed_from_u64(shape.seed);
    let m: usize = shape.inputs.iter().sum();
    let (n, p) = (shape.states, shape.outputs);
    let radius = rng.random_range(0.3..1.1);
    let mut sys = random_system(&mut rng, n, m, p, radius);
    let t_ini = lag(&sys).max(1) + shape.extra_t_ini;
    let depth = t_ini + shape.horizon;
    // Columns needed: m·L + n, spread over the trajectories, with a margin.
    let needed = m * depth + n + 8;
    let per = needed.div_ceil(shape.trajectories);
    let data = (0..shape.trajectories)
        .map(|s| {
            let len = per + depth - 1 + rng.random_range(0..4);
            let u = uniform_inputs(
                shape.seed.wrapping_mul(31).wrapping_add(s as u64),
                len,
                m,
                1.0,
            );
            let x0 = Col::from_fn(n, |_| rng.random_range(-1.0..1.0));
            let (y, _) = sys.simulate(x0.as_ref(), u.as_ref());
            Trajectory::new(u, y)
        })
        .collect();
    let n_players = shape.inputs.len();
    let players = (0..n_players)
        .map(|i| {
            let g = Mat::from_fn(p, p, |_, _| rng.random_range(-1.0..1.0));
            let q = g.transpose() * &g + Mat::<f64>::identity(p, p) * faer::Scale(0.1);
            let r = (0..n_players)
                .map(|j| {
                    let mj = shape.inputs[j];
                    let h = Mat::from_fn(mj, mj, |_, _| rng.random_range(-0.5..0.5));
                    let sym = &h + h.transpose();
                    if i == j {
                        h.transpose() * &h + Mat::<f64>::identity(mj, mj)
                    } else {
                        sym * faer::Scale(0.2)
                    }
                })
                .collect();
            let reference = if shape.varying_reference {
                Reference::PerStage(Mat::from_fn(p, shape.horizon, |_, _| {
                    rng.random_range(-1.0..1.0)
                }))
            } else {
                Reference::Constant(Col::from_fn(p, |_| rng.random_range(-1.0..1.0)))
            };
            Player {
                name: format!("player {}", i + 1),
                inputs: shape.inputs[i],
                q,
                r,
                discount: if shape.unit_discount {
                    1.0
                } else {
                    rng.random_range(0.5..1.0)
                },
                reference,
                objective: Objective::Minimize,
            }
        })
        .collect();
    let x_start = Col::from_fn(n, |_| rng.random_range(-1.0..1.0));
    let u_ini = Mat::from_fn(t_ini, m, |_, _| rng.random_range(-1.0..1.0));
    let (y_ini, x1) = sys.simulate(x_start.as_ref(), u_ini.as_ref());
    sys.x1 = Some(x1);
    let game = Game::new(
        t_ini,
        players,
        data,
        InitialWindow { u: u_ini, y: y_ini },
        Some(sys),
    )
    .expect("random game is valid");
    RandomGame {
        game,
        horizon: shape.horizon,
        seed: shape.seed,
    }
}

/// Proptest strategy over game shapes: N 1–4, m_i 1–3, p 1–4, n 1–6, horizon 1–`max_horizon`,
/// 1–3 trajectories, constant or time-varying references, δ_i < 1 or = 1.
pub fn game_shapes(max_horizon: usize) -> impl Strategy<Value = GameShape> {
    (
        proptest::collection::vec(1usize..=3, 1..=4),
        1usize..=4,
        1usize..=6,
        1usize..=max_horizon,
        0usize..=1,
        1usize..=3,
        any::<bool>(),
        any::<bool>(),
        any::<u64>(),
    )
        .prop_map(
            |(
                inputs,
                outputs,
                states,
                horizon,
                extra_t_ini,
                trajectories,
                varying_reference,
                unit_discount,
                seed,
            )| GameShape {
                inputs,
                outputs,
                states,
                horizon,
                extra_t_ini,
                trajectories,
                varying_reference,
                unit_discount,
                seed,
            },
        )
}

/// Noisy records: measurement noise on the outputs of a game's data (and of its initial window),
/// as a researcher's record has it, for the noisy-data tests.
pub mod noisy {
    use ddgame_game::{gaussian_noise, uniform_inputs, Game, Trajectory};
    use faer::{Col, Mat};

    /// `game` with its data replaced by one record of `samples` steps from its system, inputs
    /// uniform on [−1, 1], with process noise w_t ~ N(0, process²) through a fixed channel G
    /// (n × 1, entries ±1 alternating, so that every state is disturbed) and measurement noise
    /// of `output`·RMS(clean outputs) on every output (the initial window stays exact). The
    /// noise draws depend on `seed` only, so two calls that differ in the levels scale the same
    /// draws. Returns the game and the clean one (same inputs, no noise).
    pub fn noisy_record(
        game: &Game,
        samples: usize,
        output: f64,
        process: f64,
        seed: u64,
    ) -> (Game, Game) {
        let sys = game.system.as_ref().expect("a game with its system");
        let (n, m) = (sys.n(), sys.m());
        let u = uniform_inputs(seed, samples, m, 1.0);
        let channel = Mat::from_fn(n, 1, |i, _| if i % 2 == 0 { 1.0 } else { -1.0 });
        let w = gaussian_noise(seed ^ 0x9e37, samples, 1, process);
        let x0 = Col::zeros(n);
        let (y, _) = sys.simulate_disturbed(
            x0.as_ref(),
            u.as_ref(),
            Some((channel.as_ref(), w.as_ref())),
        );
        let (clean_y, _) = sys.simulate(x0.as_ref(), u.as_ref());
        let mut clean = game.clone();
        clean.data = vec![Trajectory::new(u.clone(), clean_y)];
        let rms = output_rms(&clean);
        let mut noisy = game.clone();
        let e = gaussian_noise(seed ^ 0x7f4a, samples, sys.p(), output * rms);
        noisy.data = vec![Trajectory::new(u, y + e)];
        (noisy, clean)
    }

    /// RMS of all offline outputs of `game`.
    pub fn output_rms(game: &Game) -> f64 {
        let (mut s, mut k) = (0.0, 0usize);
        for w in &game.data {
            s += w.y.as_ref().squared_norm_l2();
            k += w.y.nrows() * w.y.ncols();
        }
        (s / k.max(1) as f64).sqrt()
    }

    /// `game` with white Gaussian noise of standard deviation `relative`·RMS(clean outputs)
    /// added to every offline output and, when `window` is set, to the initial window's
    /// outputs (seeded, reproducible). Returns the game and the absolute standard deviation.
    pub fn with_output_noise(game: &Game, relative: f64, seed: u64, window: bool) -> (Game, f64) {
        let std = relative * output_rms(game);
        let mut g = game.clone();
        for (s, w) in g.data.iter_mut().enumerate() {
            let noise = gaussian_noise(
                seed.wrapping_mul(7919).wrapping_add(s as u64),
                w.len(),
                w.y.ncols(),
                std,
            );
            *w = Trajectory::new(w.u.clone(), w.y.to_mat() + noise);
        }
        if window {
            let y = &g.initial.y;
            g.initial.y = y + gaussian_noise(seed ^ 0x5eed, y.nrows(), y.ncols(), std);
        }
        (g, std)
    }
}

/// Linear-algebra and data helpers for the property tests of `hankel` and `horizon`: the true
/// structure matrices of a known system (observability, Toeplitz, behavior), seeded random data,
/// and numerical ranks, so that tests can check the data layer against the system it came from.
pub mod sysdata {
    use ddgame_game::{uniform_inputs, System, Trajectory};
    use faer::{Col, Mat, MatRef};
    use rand::{Rng, SeedableRng};
    pub use rand_chacha::ChaCha8Rng;

    /// A seeded generator (the tests' crates do not depend on `rand` themselves).
    pub fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    /// A number uniform on [lo, hi).
    pub fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
        rng.random_range(lo..hi)
    }

    /// An integer uniform on lo..=hi.
    pub fn uniform_usize(rng: &mut ChaCha8Rng, lo: usize, hi: usize) -> usize {
        rng.random_range(lo..=hi)
    }

    /// A rows × cols matrix with entries uniform on [−range, range).
    pub fn random_mat(rng: &mut ChaCha8Rng, rows: usize, cols: usize, range: f64) -> Mat<f64> {
        Mat::from_fn(rows, cols, |_, _| rng.random_range(-range..range))
    }

    /// A vector with entries uniform on [−range, range).
    pub fn random_col(rng: &mut ChaCha8Rng, len: usize, range: f64) -> Col<f64> {
        Col::from_fn(len, |_| rng.random_range(-range..range))
    }

    /// The L-step observability matrix col(C, CA, …, CA^{L−1}) (Lp × n).
    pub fn observability(sys: &System, depth: usize) -> Mat<f64> {
        let (n, p) = (sys.n(), sys.p());
        let mut o = Mat::<f64>::zeros(depth * p, n);
        let mut block = sys.c.clone();
        for k in 0..depth {
            o.get_mut(k * p..(k + 1) * p, ..).copy_from(&block);
            block = &block * &sys.a;
        }
        o
    }

    /// The controllability matrix [B, AB, …, A^{n−1}B] (n × nm).
    pub fn controllability(sys: &System) -> Mat<f64> {
        let (n, m) = (sys.n(), sys.m());
        let mut c = Mat::<f64>::zeros(n, n * m);
        let mut block = sys.b.clone();
        for k in 0..n {
            c.get_mut(.., k * m..(k + 1) * m).copy_from(&block);
            block = &sys.a * &block;
        }
        c
    }

    /// The block lower-triangular Toeplitz matrix of Markov parameters (Lp × Lm): block (i, j)
    /// is D for i = j and C A^{i−j−1} B for i > j, so that col(y_1..y_L) = O_L x_1 + T_L col(u_1..u_L).
    pub fn toeplitz(sys: &System, depth: usize) -> Mat<f64> {
        let (m, p) = (sys.m(), sys.p());
        let mut markov = Vec::with_capacity(depth);
        markov.push(sys.d.clone());
        let mut cab = sys.c.clone();
        for _ in 1..depth {
            markov.push(&cab * &sys.b);
            cab = &cab * &sys.a;
        }
        let mut t = Mat::<f64>::zeros(depth * p, depth * m);
        for i in 0..depth {
            for j in 0..=i {
                t.get_mut(i * p..(i + 1) * p, j * m..(j + 1) * m)
                    .copy_from(&markov[i - j]);
            }
        }
        t
    }

    /// A basis (not orthonormal) of the restricted behavior B_L in the window layout
    /// col(u_1 … u_L, y_1 … y_L) of interface.md: the columns of [[I, 0], [T_L, O_L]]
    /// (L(m+p) × (Lm + n)); full column rank when L ≥ lag.
    pub fn behavior_matrix(sys: &System, depth: usize) -> Mat<f64> {
        let (n, m, p) = (sys.n(), sys.m(), sys.p());
        let um = depth * m;
        let mut w = Mat::<f64>::zeros(depth * (m + p), um + n);
        w.get_mut(..um, ..um)
            .copy_from(Mat::<f64>::identity(um, um));
        w.get_mut(um.., ..um).copy_from(toeplitz(sys, depth));
        w.get_mut(um.., um..).copy_from(observability(sys, depth));
        w
    }

    /// Singular values, non-increasing.
    pub fn singular_values(a: MatRef<'_, f64>) -> Vec<f64> {
        if a.nrows() == 0 || a.ncols() == 0 {
            return Vec::new();
        }
        a.singular_values().expect("svd")
    }

    /// Number of singular values above `rel · σ_1`.
    pub fn rank_rel(a: MatRef<'_, f64>, rel: f64) -> usize {
        let s = singular_values(a);
        let Some(&s1) = s.first() else { return 0 };
        s.iter().filter(|&&x| x > rel * s1).count()
    }

    /// σ_k / σ_1 for k = `rank` (the smallest of the first `rank` singular values relative to
    /// the largest); 0 when `rank` exceeds the number of singular values.
    pub fn relative_sigma(a: MatRef<'_, f64>, rank: usize) -> f64 {
        let s = singular_values(a);
        if rank == 0 {
            return 1.0;
        }
        match (s.first(), s.get(rank - 1)) {
            (Some(&s1), Some(&sr)) if s1 > 0.0 => sr / s1,
            _ => 0.0,
        }
    }

    /// Orthogonal projector onto the column space of `a` (rank cut at `rel · σ_1`).
    pub fn range_projector(a: MatRef<'_, f64>, rel: f64) -> Mat<f64> {
        let svd = a.thin_svd().expect("svd");
        let s = svd.S();
        let s1 = if s.dim() > 0 { s[0] } else { 0.0 };
        let r = (0..s.dim()).filter(|&j| s[j] > rel * s1).count();
        let u = svd.U().get(.., ..r);
        u * u.transpose()
    }

    /// One trajectory per entry of `lengths`, from random initial states in [−1, 1]^n, with
    /// inputs uniform on [−range, range] seeded by `seed + s` (reproducible).
    pub fn simulate_data(
        sys: &System,
        rng: &mut ChaCha8Rng,
        seed: u64,
        lengths: &[usize],
        range: f64,
    ) -> Vec<Trajectory> {
        lengths
            .iter()
            .enumerate()
            .map(|(s, &len)| {
                let u = uniform_inputs(seed.wrapping_add(s as u64), len, sys.m(), range);
                let x0 = random_col(rng, sys.n(), 1.0);
                let (y, _) = sys.simulate(x0.as_ref(), u.as_ref());
                Trajectory::new(u, y)
            })
            .collect()
    }

    /// col(u_1 … u_L, y_1 … y_L) of a window given as L × m inputs and L × p outputs, oldest
    /// first (interface.md layout).
    pub fn stack_window(u: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Col<f64> {
        let (len, m, p) = (u.nrows(), u.ncols(), y.ncols());
        Col::from_fn(len * (m + p), |k| {
            if k < len * m {
                u[(k / m, k % m)]
            } else {
                let k = k - len * m;
                y[(k / p, k % p)]
            }
        })
    }

    /// Splits `total` into `parts` positive integers at random (`total ≥ parts ≥ 1`).
    pub fn random_split(rng: &mut ChaCha8Rng, total: usize, parts: usize) -> Vec<usize> {
        assert!(
            parts >= 1 && total >= parts,
            "split {total} into {parts} positive parts"
        );
        let mut out = vec![1usize; parts];
        for _ in 0..total - parts {
            out[rng.random_range(0..parts)] += 1;
        }
        out
    }
}

/// Independent checks for the property tests of Algorithm 1 and the oracle: the game's costs by
/// direct summation (eq. 2.2), matrix powers, and a proptest runner that counts skipped cases so
/// that a property which skips most of its cases fails instead of passing vacuously.
pub mod checks {
    use std::cell::RefCell;
    use std::collections::BTreeMap;

    use ddgame_game::Player;
    use faer::{Col, Mat, MatRef};
    use proptest::strategy::Strategy;
    use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

    /// What a solve of Algorithm 1 gives, as plain matrices: K_t and L_t for t = 1..T, and
    /// (P^i_1, S^i_1, w^i_1) for every player.
    pub struct SolveParts {
        pub k: Vec<Mat<f64>>,
        pub l: Vec<Col<f64>>,
        pub values: Vec<(Mat<f64>, Col<f64>, f64)>,
    }

    /// Largest |a − b| relative to the larger magnitude of a and b, over every entry; NaN when
    /// either side holds a NaN (faer's `norm_max` skips NaNs), so that it fails every bound.
    pub fn rel_diff(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
        if a.has_nan() || b.has_nan() {
            return f64::NAN;
        }
        let scale = a.norm_max().max(b.norm_max()).max(f64::MIN_POSITIVE);
        (a - b).norm_max() / scale
    }

    /// Every part of `got` within `tol` of `want`, each matrix relative to its larger side
    /// ([`rel_diff`]); `label` names the case in the failure.
    pub fn same_solve(
        got: &SolveParts,
        want: &SolveParts,
        tol: f64,
        label: &str,
    ) -> Result<(), TestCaseError> {
        let check = |what: String, e: f64| {
            if e <= tol {
                Ok(())
            } else {
                Err(TestCaseError::fail(format!(
                    "{label}, {what}: {e:e} > {tol:e}"
                )))
            }
        };
        for (t, (k, k_want)) in got.k.iter().zip(&want.k).enumerate() {
            check(
                format!("K_{}", t + 1),
                rel_diff(k.as_ref(), k_want.as_ref()),
            )?;
        }
        for (t, (l, l_want)) in got.l.iter().zip(&want.l).enumerate() {
            check(
                format!("L_{}", t + 1),
                rel_diff(l.as_mat(), l_want.as_mat()),
            )?;
        }
        for (i, ((p, s, w), (p_want, s_want, w_want))) in
            got.values.iter().zip(&want.values).enumerate()
        {
            check(format!("P^{i}_1"), rel_diff(p.as_ref(), p_want.as_ref()))?;
            check(format!("S^{i}_1"), rel_diff(s.as_mat(), s_want.as_mat()))?;
            let w_scale = w.abs().max(w_want.abs()).max(f64::MIN_POSITIVE);
            check(format!("w^{i}_1"), (w - w_want).abs() / w_scale)?;
        }
        if (got.k.len(), got.l.len(), got.values.len())
            != (want.k.len(), want.l.len(), want.values.len())
        {
            return Err(TestCaseError::fail(format!(
                "{label}: solves of different sizes"
            )));
        }
        Ok(())
    }

    /// A^k (A^0 = I).
    pub fn mat_pow(a: MatRef<'_, f64>, k: usize) -> Mat<f64> {
        let mut out = Mat::<f64>::identity(a.nrows(), a.ncols());
        for _ in 0..k {
            out = a * &out;
        }
        out
    }

    /// One player's cost by direct summation, with the scale rounding errors are relative to.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct DirectCost {
        /// J^i = ½ Σ_t δ_i^{t−1} [(y_t − l^i_t)ᵀ Q^i (y_t − l^i_t) + Σ_j (u^j_t)ᵀ R^{ij} u^j_t].
        pub value: f64,
        /// The same sum with |Q^i|, |R^{ij}|, |y_t − l^i_t|, |u^j_t| entrywise: a bound on the size
        /// of the terms, so that rounding in `value` is at most a few ε·(entries per term)·`magnitude`.
        pub magnitude: f64,
    }

    /// Every player's cost (paper eq. 2.2) of the trajectory `u` (T × m, row t−1 = u_t, players'
    /// inputs in player order) and `y` (T × p), summed term by term. References are read at
    /// stages 1..T; a per-stage reference must cover T stages.
    pub fn direct_costs(
        players: &[Player],
        u: MatRef<'_, f64>,
        y: MatRef<'_, f64>,
    ) -> Vec<DirectCost> {
        let horizon = u.nrows();
        let p = y.ncols();
        let mut offsets = Vec::with_capacity(players.len());
        let mut acc = 0;
        for pl in players {
            offsets.push(acc);
            acc += pl.inputs;
        }
        players
            .iter()
            .map(|pl| {
                let (mut value, mut magnitude) = (0.0, 0.0);
                let mut weight = 1.0;
                for t in 1..=horizon {
                    let l = pl.reference.at(t).expect("reference covers the horizon");
                    let e: Vec<f64> = (0..p).map(|k| y[(t - 1, k)] - l[k]).collect();
                    let (mut v, mut mag) = (0.0, 0.0);
                    for r in 0..p {
                        for c in 0..p {
                            v += e[r] * pl.q[(r, c)] * e[c];
                            mag += (e[r] * pl.q[(r, c)] * e[c]).abs();
                        }
                    }
                    for (j, rij) in pl.r.iter().enumerate() {
                        let o = offsets[j];
                        for r in 0..rij.nrows() {
                            for c in 0..rij.ncols() {
                                let term = u[(t - 1, o + r)] * rij[(r, c)] * u[(t - 1, o + c)];
                                v += term;
                                mag += term.abs();
                            }
                        }
                    }
                    value += 0.5 * weight * v;
                    magnitude += 0.5 * weight * mag;
                    weight *= pl.discount;
                }
                DirectCost { value, magnitude }
            })
            .collect()
    }

    /// What one counted case did.
    #[derive(Clone, Debug, PartialEq, Eq)]
    pub enum Case {
        /// The property was checked.
        Ran,
        /// The case was not checked, for the stated reason (e.g. "oracle: NotConvex").
        Skipped(String),
    }

    /// How many cases ran and why the others were skipped.
    #[derive(Clone, Debug, Default, PartialEq, Eq)]
    pub struct CaseCounts {
        pub ran: usize,
        pub skipped: BTreeMap<String, usize>,
    }

    impl CaseCounts {
        /// Number of skipped cases.
        pub fn skipped_total(&self) -> usize {
            self.skipped.values().sum()
        }
    }

    /// Runs `cases` proptest cases of `strategy` (`PROPTEST_CASES` overrides) with a deterministic
    /// generator (the same shapes on every run, so the counts are reproducible) and no failure
    /// persistence. Panics with the shrunk failing input when `test` fails, and when fewer than
    /// `min_ran_fraction` of the cases ran (so that a property that skips most cases cannot pass
    /// vacuously). Prints the counts.
    pub fn run_counted<S: Strategy>(
        name: &str,
        cases: u32,
        min_ran_fraction: f64,
        strategy: S,
        test: impl Fn(S::Value) -> Result<Case, TestCaseError>,
    ) -> CaseCounts {
        // The usual proptest override, for longer runs: PROPTEST_CASES=500 cargo test …
        let cases = std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(cases);
        let config = Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        };
        let mut runner =
            TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
        let counts = RefCell::new(CaseCounts::default());
        let result = runner.run(&strategy, |value| {
            let case = test(value)?;
            let mut c = counts.borrow_mut();
            match case {
                Case::Ran => c.ran += 1,
                Case::Skipped(why) => *c.skipped.entry(why).or_insert(0) += 1,
            }
            Ok(())
        });
        if let Err(e) = result {
            panic!("{name}: {e}");
        }
        let counts = counts.into_inner();
        let total = counts.ran + counts.skipped_total();
        eprintln!(
            "{name}: {} of {total} cases ran; skipped: {:?}",
            counts.ran, counts.skipped
        );
        assert!(
            counts.ran as f64 >= min_ran_fraction * total as f64,
            "{name}: only {} of {total} cases ran (need {:.0}%); skipped: {:?}",
            counts.ran,
            100.0 * min_ran_fraction,
            counts.skipped
        );
        counts
    }
}

/// `.npy` files as numpy writes them, for tests and fuzz seeds of the readers.
pub mod npy {
    /// A version 1.0 `.npy` file: the magic, the header dict `dict` padded with spaces and a
    /// newline to a multiple of 64 bytes (as numpy pads it), then `data` as given.
    pub fn npy_bytes(dict: &str, data: &[u8]) -> Vec<u8> {
        let mut header = dict.to_string();
        let pad = (64 - (10 + header.len() + 1) % 64) % 64;
        header.push_str(&" ".repeat(pad));
        header.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend((header.len() as u16).to_le_bytes());
        out.extend(header.as_bytes());
        out.extend(data);
        out
    }

    /// A 2-D little-endian f64 `.npy` file of `rows` (all of one length), in C or Fortran order.
    pub fn npy_f64(rows: &[Vec<f64>], fortran: bool) -> Vec<u8> {
        let (r, c) = (rows.len(), rows.first().map_or(0, Vec::len));
        let data: Vec<u8> = if fortran {
            (0..c)
                .flat_map(|j| rows.iter().flat_map(move |row| row[j].to_le_bytes()))
                .collect()
        } else {
            rows.iter()
                .flatten()
                .flat_map(|v| v.to_le_bytes())
                .collect()
        };
        let order = if fortran { "True" } else { "False" };
        npy_bytes(
            &format!("{{'descr': '<f8', 'fortran_order': {order}, 'shape': ({r}, {c}), }}"),
            &data,
        )
    }
}
