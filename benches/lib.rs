//! Shared fixtures for the benchmarks: the paper's game at any data length, games of a given
//! shape, and the predictors and solvers built from them.
//!
//! Every fixture is deterministic (seeded), so two runs of the suite time the same problems.

use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_game::{uniform_inputs, Costs, Objective, Player, Reference, Trajectory};
use ddgame_hankel::{predictors_for_horizon, Predictors, RankOptions};
use ddgame_testkit::sysdata::{rng, uniform};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, Col, Mat, Par};

pub use ddgame_testkit::paper_game;

/// The estimators the noisy-record benchmarks compare, `auto` aside.
pub const ESTIMATORS: [ddgame_hankel::Estimator; 5] = [
    ddgame_hankel::Estimator::Cut,
    ddgame_hankel::Estimator::Ls,
    ddgame_hankel::Estimator::Bcls,
    ddgame_hankel::Estimator::Iv,
    ddgame_hankel::Estimator::Ident,
];

/// A game ready for Algorithm 1: the players, the offline data and its predictors.
pub struct Prepared {
    pub players: Vec<Player>,
    pub data: Vec<Trajectory>,
    pub t_ini: usize,
    pub pred: Predictors,
    /// The initial window col(u_ini, y_ini) when known (the paper's game).
    pub z0: Option<Col<f64>>,
}

impl Prepared {
    /// The cost part of the game.
    pub fn costs(&self) -> Costs<'_> {
        Costs {
            players: &self.players,
        }
    }

    /// The solver sizes for horizons up to `t_max`.
    pub fn dims(&self, t_max: usize) -> Dims {
        Dims {
            inputs: self.players.iter().map(|p| p.inputs).collect(),
            outputs: self.pred.p(),
            t_ini: self.t_ini,
            t_max,
        }
    }

    /// A solver sized for `t_max`.
    pub fn solver(&self, t_max: usize, settings: SolverSettings) -> Solver {
        Solver::new(self.dims(t_max), settings)
    }
}

/// The paper's game with `samples` offline samples (seed 1) and predictors up to `t_max`,
/// checked as `ddgame` checks them (Assumption 1 at depth T_ini + t_max).
pub fn paper(samples: usize, t_max: usize) -> Prepared {
    let game = paper_game(samples, 1);
    let (pred, _) = predictors_for_horizon(&game.data, game.t_ini, t_max, &RankOptions::default())
        .expect("the paper's data support this horizon");
    let z0 = game.initial.stacked();
    Prepared {
        players: game.players,
        data: game.data,
        t_ini: game.t_ini,
        pred,
        z0: Some(z0),
    }
}

/// The sizes of a benchmark game.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape {
    /// N.
    pub players: usize,
    /// m_i, the same for every player.
    pub inputs_each: usize,
    /// p.
    pub outputs: usize,
    /// n, the state dimension of the random system.
    pub states: usize,
    pub t_ini: usize,
    /// Deepest horizon the predictors serve.
    pub horizon: usize,
}

impl Shape {
    /// A shape with n = min(6, T_ini·p) states, so that T_ini ≥ lag (generic systems have
    /// lag ⌈n/p⌉) and the data satisfy Assumption 1.
    pub fn grid(
        players: usize,
        inputs_each: usize,
        outputs: usize,
        t_ini: usize,
        horizon: usize,
    ) -> Shape {
        Shape {
            players,
            inputs_each,
            outputs,
            states: 6.min(t_ini * outputs),
            t_ini,
            horizon,
        }
    }

    /// m = N·m_i.
    pub fn m(&self) -> usize {
        self.players * self.inputs_each
    }

    /// A short label for benchmark ids: `N4_m2_p8_ti2`.
    pub fn label(&self) -> String {
        format!(
            "N{}_m{}_p{}_ti{}",
            self.players, self.inputs_each, self.outputs, self.t_ini
        )
    }
}

/// The large game of the benchmarks: N = 8, m_i = 1, p = 4, n = 6, T_ini = 3, T = 200
/// (d_T = 1628, d_{T+1} = 1636).
pub const LARGE: Shape = Shape {
    players: 8,
    inputs_each: 1,
    outputs: 4,
    states: 6,
    t_ini: 3,
    horizon: 200,
};

/// A random game of `shape`: a random stable system (spectral radius 0.9), one trajectory of
/// uniform inputs on [−1, 1] with 25 % more Hankel columns than m(T_ini + T) + n, positive
/// definite Q^i and R^{ii}, small cross weights, discounts in [0.8, 1) and constant references.
/// Seeds are tried from `seed` on until Algorithm 1 succeeds at the full horizon (a random
/// game may have a non-convex stage); the seed used is returned.
pub fn shaped(shape: Shape, seed: u64) -> (Prepared, u64) {
    for s in seed..seed + 64 {
        let prepared = shaped_once(shape, s);
        let mut solver = prepared.solver(shape.horizon, SolverSettings::default());
        if solver
            .solve(&prepared.pred, prepared.costs(), shape.horizon)
            .is_ok()
        {
            return (prepared, s);
        }
    }
    panic!(
        "no seed in {seed}..{} gives a solvable game of {shape:?}",
        seed + 64
    );
}

fn shaped_once(shape: Shape, seed: u64) -> Prepared {
    let mut r = rng(seed);
    let m = shape.m();
    let (n, p) = (shape.states, shape.outputs);
    let sys = ddgame_testkit::random_system(&mut r, n, m, p, 0.9);
    let depth = shape.t_ini + shape.horizon;
    let needed = m * depth + n;
    let len = needed + needed / 4 + depth;
    let u = uniform_inputs(seed.wrapping_mul(7919), len, m, 1.0);
    let x0 = Col::from_fn(n, |_| uniform(&mut r, -1.0, 1.0));
    let (y, _) = sys.simulate(x0.as_ref(), u.as_ref());
    let data = vec![Trajectory::new(u, y)];
    let players: Vec<Player> = (0..shape.players)
        .map(|i| {
            let g = Mat::from_fn(p, p, |_, _| uniform(&mut r, -1.0, 1.0));
            let q = g.transpose() * &g + Mat::<f64>::identity(p, p) * faer::Scale(0.1);
            let rr = (0..shape.players)
                .map(|j| {
                    let mj = shape.inputs_each;
                    let h = Mat::from_fn(mj, mj, |_, _| uniform(&mut r, -0.5, 0.5));
                    if i == j {
                        h.transpose() * &h + Mat::<f64>::identity(mj, mj)
                    } else {
                        (&h + h.transpose()) * faer::Scale(0.05)
                    }
                })
                .collect();
            Player {
                name: format!("player {}", i + 1),
                inputs: shape.inputs_each,
                q,
                r: rr,
                discount: uniform(&mut r, 0.8, 1.0),
                reference: Reference::Constant(Col::from_fn(p, |_| uniform(&mut r, -1.0, 1.0))),
                objective: Objective::Minimize,
            }
        })
        .collect();
    let pred = Predictors::new(&data, shape.t_ini, shape.horizon, &RankOptions::default())
        .expect("rich random data");
    Prepared {
        players,
        data,
        t_ini: shape.t_ini,
        pred,
        z0: None,
    }
}

/// The paper's system driven by `samples` uniform inputs on [−5, 5] (seed 1): the data of the
/// data-layer benchmarks at any length.
pub fn paper_data(samples: usize) -> Vec<Trajectory> {
    paper_game(samples, 1).data
}

/// Flops of a thin Householder QR of a rows × cols matrix (rows ≥ cols): 2·cols²·(rows − cols/3).
pub fn qr_flops(rows: usize, cols: usize) -> f64 {
    let (r, c) = (rows as f64, cols as f64);
    2.0 * c * c * (r - c / 3.0)
}

/// The two factors of the solver's P update at size d × k (column-major, fixed entries): the
/// reference kernels below multiply them as the solver does, left · rightᵀ.
pub fn product_factors(d: usize, k: usize) -> (Mat<f64>, Mat<f64>) {
    (
        Mat::from_fn(d, k, |j, i| ((i * 7 + j * 3) % 11) as f64 - 5.0),
        Mat::from_fn(d, k, |j, i| ((i * 5 + j * 2) % 13) as f64 - 6.0),
    )
}

/// dst += upper(left · rightᵀ): the call the solver makes for P^i_t.
pub fn upper_product(dst: &mut Mat<f64>, left: &Mat<f64>, right: &Mat<f64>, par: Par) {
    triangular::matmul(
        dst.as_mut(),
        BlockStructure::TriangularUpper,
        Accum::Add,
        left.as_ref(),
        BlockStructure::Rectangular,
        right.transpose(),
        BlockStructure::Rectangular,
        1.0,
        par,
    )
}

/// dst += left · rightᵀ, the full rectangular product of the same operands.
pub fn full_product(dst: &mut Mat<f64>, left: &Mat<f64>, right: &Mat<f64>, par: Par) {
    matmul(
        dst.as_mut(),
        Accum::Add,
        left.as_ref(),
        right.transpose(),
        1.0,
        par,
    )
}

/// Flops of one triangle of a d × k × d product (multiply-adds counted as 2): k·d(d + 1).
pub fn triangle_product_flops(d: usize, k: usize) -> f64 {
    (k * d * (d + 1)) as f64
}

/// Flops of a full d × k × d product: 2·k·d².
pub fn full_product_flops(d: usize, k: usize) -> f64 {
    2.0 * (k * d * d) as f64
}

/// In-place thin Householder QR (no pivoting) of `a` with faer's recommended block size: the
/// single factorization the predictors are measured against.
pub fn thin_qr(mut a: Mat<f64>, par: faer::Par) -> Mat<f64> {
    let (rows, cols) = a.shape();
    let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(rows, cols);
    let mut hh = Mat::<f64>::zeros(bs, rows.min(cols));
    let mut mem = faer::dyn_stack::MemBuffer::new(
        faer::linalg::qr::no_pivoting::factor::qr_in_place_scratch::<f64>(
            rows,
            cols,
            bs,
            par,
            Default::default(),
        ),
    );
    faer::linalg::qr::no_pivoting::factor::qr_in_place(
        a.as_mut(),
        hh.as_mut(),
        par,
        faer::dyn_stack::MemStack::new(&mut mem),
        Default::default(),
    );
    a
}
