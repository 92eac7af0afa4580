//! Shared by the property tests of Algorithm 1: predictors and a solve for a random game, the
//! history U_{t−1}, and closed-loop simulation of the data-driven strategies on the true system.
#![allow(dead_code)] // each test binary uses a different part

use ddgame_backward::{BackwardError, Dims, Solver, SolverSettings};
use ddgame_game::{Game, System};
use ddgame_hankel::{predictors_for_horizon, Predictors, RankOptions};
use ddgame_oracle::OracleError;
use ddgame_testkit::{game_shapes, random_game, GameShape, RandomGame};
use faer::{Col, ColRef, Mat};
use proptest::prelude::*;

pub const EPS: f64 = f64::EPSILON;

/// Gains beyond this size mean an ill-conditioned game; such cases are skipped (and counted).
pub const MAX_GAIN: f64 = 1e6;

/// Predictors, a solved solver and z0 = col(u_ini, y_ini) of one game.
pub struct Solved {
    pub pred: Predictors,
    pub solver: Solver,
    pub z0: Col<f64>,
    pub horizon: usize,
}

/// Why a case cannot be checked: a short label for the skip counts.
pub fn backward_reason(e: &BackwardError) -> String {
    match e {
        BackwardError::NotConvex { .. } => "solver: NotConvex".into(),
        BackwardError::Singular { .. } => "solver: Singular".into(),
        other => format!("solver: {other}"),
    }
}

/// Predictors for horizons up to `horizon`; `Err(reason)` when the data do not allow it.
pub fn predictors(game: &Game, horizon: usize) -> Result<Predictors, String> {
    predictors_for_horizon(&game.data, game.t_ini, horizon, &RankOptions::default())
        .map(|(pred, _)| pred)
        .map_err(|e| format!("predictors: {}", hankel_kind(&e)))
}

/// Algorithm 1 for `horizon` on given predictors.
pub fn solve_with(game: &Game, pred: Predictors, horizon: usize) -> Result<Solved, BackwardError> {
    let mut solver = Solver::new(Dims::for_game(game, horizon), SolverSettings::default());
    solver.solve(&pred, game.costs(), horizon)?;
    Ok(Solved {
        pred,
        solver,
        z0: game.initial.stacked(),
        horizon,
    })
}

/// Predictors for `horizon` and Algorithm 1 solved for it; `Err(reason)` when the data or the
/// game do not allow it.
pub fn solve(game: &Game, horizon: usize) -> Result<Solved, String> {
    let pred = predictors(game, horizon)?;
    solve_with(game, pred, horizon).map_err(|e| backward_reason(&e))
}

fn hankel_kind(e: &ddgame_hankel::HankelError) -> String {
    let s = format!("{e:?}");
    s.split([' ', '(', '{']).next().unwrap_or("").to_string()
}

/// Largest |entry| of every K_t, L_t of the last solve.
pub fn max_gain(solver: &Solver) -> f64 {
    (1..=solver.horizon())
        .map(|t| solver.k(t).norm_max().max(solver.l(t).norm_max()))
        .fold(0.0, f64::max)
}

/// U_{t−1} = col(u_ini, y_ini, u_1, …, u_{t−1}) with `inputs` = [u_1, …, u_{t−1}].
pub fn history(z0: ColRef<'_, f64>, inputs: &[Col<f64>]) -> Col<f64> {
    let d0 = z0.nrows();
    let m = inputs.first().map_or(0, |u| u.nrows());
    Col::from_fn(d0 + inputs.len() * m, |k| {
        if k < d0 {
            z0[k]
        } else {
            inputs[(k - d0) / m][(k - d0) % m]
        }
    })
}

/// One input deviation: at stage `stage`, `delta` is added to u_t[offset..offset + delta.len()]
/// after the feedback law has computed it.
pub struct Deviation<'a> {
    pub stage: usize,
    pub offset: usize,
    pub delta: ColRef<'a, f64>,
}

/// Runs the true system from x_1 for the solver's horizon with every player following
/// u_t = K_t U_{t−1} + L_t (U_{t−1} from the actual initial window and inputs), apart from an
/// optional one-stage deviation. Returns u (T × m) and y (T × p).
pub fn closed_loop(
    sys: &System,
    solver: &Solver,
    z0: ColRef<'_, f64>,
    deviation: Option<&Deviation<'_>>,
) -> (Mat<f64>, Mat<f64>) {
    let horizon = solver.horizon();
    let (m, p) = (sys.m(), sys.p());
    let mut x = sys.x1.clone().expect("the random games carry x1");
    let mut inputs: Vec<Col<f64>> = Vec::with_capacity(horizon);
    let mut u_out = Mat::zeros(horizon, m);
    let mut y_out = Mat::zeros(horizon, p);
    for t in 1..=horizon {
        let h = history(z0, &inputs);
        let mut u = solver.k(t) * &h + solver.l(t);
        if let Some(dev) = deviation.filter(|d| d.stage == t) {
            for (k, v) in dev.delta.iter().enumerate() {
                u[dev.offset + k] += v;
            }
        }
        let y = &sys.c * &x + &sys.d * &u;
        x = &sys.a * &x + &sys.b * &u;
        u_out.row_mut(t - 1).copy_from(u.transpose());
        y_out.row_mut(t - 1).copy_from(y.transpose());
        inputs.push(u);
    }
    (u_out, y_out)
}

/// κ_data of the predictors (see the module comment).
pub fn data_condition(pred: &Predictors) -> f64 {
    let info = pred.info();
    let past = info.past_rank.sigma_max / info.past_rank.sigma_last_kept.unwrap_or(f64::NAN);
    // threshold = rows·ε·‖H_L‖ (the default tolerance), so this is ‖H_L‖ / min pivot.
    let rows = (info.depth * (pred.m() + pred.p())).max(info.columns) as f64;
    let future = info.threshold / (rows * EPS * info.min_input_pivot);
    past.max(future).max(1.0)
}

pub fn oracle_reason(e: &OracleError) -> String {
    let s = format!("{e:?}");
    format!("oracle: {}", s.split([' ', '(', '{']).next().unwrap_or(""))
}

/// The response of the closed loop of [`closed_loop`] to a one-stage deviation alone: the
/// strategies are affine and the initial window is unchanged, so the deviation propagates
/// linearly from Δx_1 = 0, ΔU_{t−1} = col(0, Δu_1, …, Δu_{t−1}),
/// Δu_t = K_t ΔU_{t−1} (+ δu at the deviating stage), Δy_t = CΔx_t + DΔu_t, Δx_{t+1} = AΔx_t + BΔu_t.
/// Returns Δu (T × m) and Δy (T × p), computed without the large base trajectory, so that cost
/// changes formed from them do not suffer its cancellation.
pub fn deviation_response(
    sys: &System,
    solver: &Solver,
    window_len: usize,
    deviation: &Deviation<'_>,
) -> (Mat<f64>, Mat<f64>) {
    let horizon = solver.horizon();
    let (n, m, p) = (sys.n(), sys.m(), sys.p());
    let zero_window = Col::<f64>::zeros(window_len);
    let mut dx = Col::<f64>::zeros(n);
    let mut inputs: Vec<Col<f64>> = Vec::with_capacity(horizon);
    let mut du_out = Mat::zeros(horizon, m);
    let mut dy_out = Mat::zeros(horizon, p);
    for t in 1..=horizon {
        let h = history(zero_window.as_ref(), &inputs);
        let mut du = solver.k(t) * &h;
        if deviation.stage == t {
            for (k, v) in deviation.delta.iter().enumerate() {
                du[deviation.offset + k] += v;
            }
        }
        let dy = &sys.c * &dx + &sys.d * &du;
        dx = &sys.a * &dx + &sys.b * &du;
        du_out.row_mut(t - 1).copy_from(du.transpose());
        dy_out.row_mut(t - 1).copy_from(dy.transpose());
        inputs.push(du);
    }
    (du_out, dy_out)
}

/// Random game shapes with horizons 6–20, for [`tiny_discount_game`].
pub fn long_shapes() -> impl Strategy<Value = GameShape> {
    game_shapes(20).prop_filter("several stages", |s| s.horizon >= 6)
}

/// The random game of `shape` with every discount 1e-40: the factor Algorithm 1's stored
/// triangles carry (the product of the discounts so far) leaves [2^-500, 2^500] every few
/// stages and must be absorbed by the stored values, also while gathered updates are pending.
pub fn tiny_discount_game(shape: &GameShape) -> RandomGame {
    let mut rg = random_game(shape);
    for pl in &mut rg.game.players {
        pl.discount = 1e-40;
    }
    rg
}
