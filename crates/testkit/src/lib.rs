//! # ddgame-testkit — shared test support
//!
//! The paper's Section 5 example built in code, random controllable and observable systems,
//! and proptest strategies for random games (N 1–4, m_i 1–3, p 1–4, n 1–6, several trajectories,
//! constant and time-varying references, δ_i < 1 and = 1). Used as a dev-dependency only.

use ddgame_game::{uniform_inputs, Game, InitialWindow, Player, Reference, System, Trajectory};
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
        },
        Player {
            name: "player 2".into(),
            inputs: 1,
            q: mat(&[&[3.0, 0.5], &[0.5, 3.0]]),
            r: vec![mat(&[&[-0.3]]), mat(&[&[1.0]])],
            discount: 0.9,
            reference: Reference::Constant(col(&[0.4, -0.3])),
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
        vec![Trajectory { u, y }],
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
    a = a * faer::Scale(radius / rho);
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
            Trajectory { u, y }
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
