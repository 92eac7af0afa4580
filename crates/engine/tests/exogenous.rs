//! `solve` with exogenous signals against the known-dynamics oracle.
//!
//! The paper's system with x_{t+1} = A x + B u + B_w w_t, y = C x + D u + D_w w_t, where
//! w_t = (r_t, s_t) are two recorded signals. The oracle takes the
//! same term as per-stage offsets c_t = B_w w_t, e_t = D_w w_t. Both strategies are played on the
//! true system from the same x_1 with the same future w_1 … w_T; the players' inputs agree to
//! 1e-9 (relative to the largest input) and the costs J^{i*} to 1e-9 relative.

use ddgame_engine::{solve, SolveOptions};
use ddgame_game::{uniform_inputs, Exogenous, Future, Game, InitialWindow, System, Trajectory};
use ddgame_oracle::{finite_horizon, Dynamics, Offsets};
use ddgame_testkit::{mat, paper_players, paper_system};
use faer::{Col, Mat};

fn side_by_side(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    let k = a.ncols();
    Mat::from_fn(a.nrows(), k + b.ncols(), |r, c| {
        if c < k {
            a[(r, c)]
        } else {
            b[(r, c - k)]
        }
    })
}

/// The paper's players on one trajectory (u, y) with initial window (u_ini, y_ini), and `exo`.
fn game_with(u: Mat<f64>, y: Mat<f64>, u_ini: Mat<f64>, y_ini: Mat<f64>, exo: Exogenous) -> Game {
    Game::new(
        u_ini.nrows(),
        paper_players(),
        vec![Trajectory::new(u, y)],
        InitialWindow { u: u_ini, y: y_ini },
        None,
    )
    .unwrap()
    .with_exogenous(exo)
    .unwrap()
}

#[test]
fn exogenous_solve_equals_the_oracle_with_offsets() {
    let sys = paper_system();
    let (m, horizon, t_ini) = (2, 6, 2);
    let bw = mat(&[&[0.3, 0.5], &[-0.2, -0.4], &[0.1, 0.7]]);
    let dw = mat(&[&[0.2, 0.1], &[0.0, -0.3]]);
    let aug = System {
        a: sys.a.clone(),
        b: side_by_side(&sys.b, &bw),
        c: sys.c.clone(),
        d: side_by_side(&sys.d, &dw),
        x1: None,
    };
    let samples = 300;
    let u = uniform_inputs(7, samples, m, 5.0);
    let w = uniform_inputs(8, samples, 2, 2.0);
    let (y, _) = aug.simulate(Col::zeros(3).as_ref(), side_by_side(&u, &w).as_ref());
    let u_ini = uniform_inputs(9, t_ini, m, 1.0);
    let w_ini = uniform_inputs(10, t_ini, 2, 1.0);
    let x0 = Col::from_fn(3, |_| -1.0);
    let (y_ini, x1) = aug.simulate(x0.as_ref(), side_by_side(&u_ini, &w_ini).as_ref());
    let future = Mat::from_fn(2, horizon, |r, t| {
        if r == 0 {
            (0.7 * t as f64).sin()
        } else {
            (0.3 * t as f64).cos()
        }
    });
    let game = game_with(
        u,
        y,
        u_ini,
        y_ini,
        Exogenous {
            names: vec!["r".into(), "s".into()],
            records: vec![w],
            initial: w_ini,
            future: Future::PerStep(future.clone()),
            affine: false,
        },
    );
    let doc = solve(
        &game,
        &SolveOptions {
            horizon,
            ..Default::default()
        },
    )
    .unwrap();

    let (cx, ey) = (&bw * &future, &dw * &future);
    let dynamics = Dynamics {
        a: sys.a.as_ref(),
        b: sys.b.as_ref(),
        c: sys.c.as_ref(),
        d: sys.d.as_ref(),
        offsets: Some(Offsets {
            state: cx.as_ref(),
            output: ey.as_ref(),
        }),
    };
    let known = finite_horizon(dynamics, game.costs(), horizon, Some(x1.as_ref()), 1e12).unwrap();

    // Play both on the true system: U_{t−1} = col(ũ_ini, y_ini, ũ_1, …, ũ_{t−1}).
    let mut history: Vec<f64> = game.input_initial().stacked().iter().copied().collect();
    let mut x = x1.clone();
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for t in 1..=horizon {
        let (dd, or) = (&doc.stages[t - 1], &known.stages[t - 1]);
        assert_eq!(dd.k.len(), m, "the players' rows only");
        let u: Vec<f64> = (0..m)
            .map(|r| {
                let data = dd.l[r]
                    + dd.k[r]
                        .iter()
                        .zip(&history)
                        .map(|(k, z)| k * z)
                        .sum::<f64>();
                let model = or.l[r]
                    + or.k[r]
                        .iter()
                        .zip(x.iter())
                        .map(|(k, z)| k * z)
                        .sum::<f64>();
                worst = worst.max((data - model).abs());
                scale = scale.max(model.abs());
                model
            })
            .collect();
        let ut = Col::from_fn(4, |k| if k < m { u[k] } else { future[(k - m, t - 1)] });
        x = &aug.a * &x + &aug.b * &ut;
        history.extend(ut.iter());
    }
    println!("inputs: max |u_data − u_oracle| = {worst:.3e} (max |u| = {scale:.3e})");
    assert!(worst <= 1e-9 * scale.max(1.0), "inputs differ by {worst:e}");
    for (a, b) in doc.cost.iter().zip(known.cost.unwrap()) {
        let rel = (a - b).abs() / b.abs().max(1.0);
        println!("cost: data {a} oracle {b} relative {rel:.3e}");
        assert!(rel <= 1e-9, "cost {a} vs {b}");
    }
}

#[test]
fn a_future_shorter_than_the_horizon_is_refused_naming_the_field() {
    let sys = paper_system();
    let u = uniform_inputs(1, 200, 2, 5.0);
    let (y, _) = sys.simulate(Col::zeros(3).as_ref(), u.as_ref());
    let u_ini = uniform_inputs(2, 2, 2, 1.0);
    let (y_ini, _) = sys.simulate(Col::zeros(3).as_ref(), u_ini.as_ref());
    let game = game_with(
        u,
        y,
        u_ini,
        y_ini,
        Exogenous {
            names: vec!["r".into()],
            records: vec![Mat::zeros(200, 1)],
            initial: Mat::zeros(2, 1),
            future: Future::PerStep(Mat::zeros(1, 3)),
            affine: false,
        },
    );
    let err = solve(
        &game,
        &SolveOptions {
            horizon: 5,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("exogenous.future"), "{err}");
}
