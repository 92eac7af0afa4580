//! Affine dynamics x_{t+1} = A x + B u + c_t, y = C x + D u + e_t.
//!
//! * Constant offsets against the same game with the constant kept as a state, x̃ = (x, 1):
//!   Ã = [[A, c], [0, 1]], B̃ = [B; 0], C̃ = [C, e], D̃ = D. The two have the same equilibrium,
//!   K̃_t = [K̄_t, L̄_t − L̃_t] (the constant state's column carries the constant part), and the
//!   same costs at x̃_1 = (x_1, 1), in the finite horizon and, for δ < 1, the infinite one.
//! * Per-stage offsets: the oracle's cost is the cost of playing its strategies on the affine
//!   system, summed directly by eq. (2.2).
//!
//! Tolerance: both recursions do the same arithmetic up to the order of the products,
//! 1e-9 relative to the size of the gains and costs (κ₁(H̄) ≤ 1e6 on these games).

use ddgame_game::{Costs, Player};
use ddgame_oracle::{finite_horizon, infinite_horizon, Dynamics, InfiniteOptions, Offsets};
use ddgame_testkit::checks::{run_counted, Case};
use ddgame_testkit::sysdata::{random_col, rng};
use ddgame_testkit::{game_shapes, random_game};
use faer::{Col, Mat};
use proptest::prelude::*;

fn augmented(
    a: &Mat<f64>,
    b: &Mat<f64>,
    c: &Mat<f64>,
    d: &Mat<f64>,
    cx: &Col<f64>,
    ey: &Col<f64>,
) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let at = Mat::from_fn(n + 1, n + 1, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (true, false) => cx[i],
        (false, true) => 0.0,
        (false, false) => 1.0,
    });
    let bt = Mat::from_fn(n + 1, b.ncols(), |i, j| if i < n { b[(i, j)] } else { 0.0 });
    let ct = Mat::from_fn(
        c.nrows(),
        n + 1,
        |i, j| if j < n { c[(i, j)] } else { ey[i] },
    );
    (at, bt, ct, d.clone())
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1.0)
}

#[test]
fn constant_offsets_equal_a_constant_state() {
    run_counted(
        "affine vs constant state",
        40,
        0.5,
        game_shapes(8),
        |shape| {
            let rg = random_game(&shape);
            let game = &rg.game;
            let sys = game.system.as_ref().expect("system");
            let x1 = sys.x1.as_ref().expect("x1");
            let mut g = rng(rg.seed ^ 0xaff1);
            let cx = random_col(&mut g, sys.n(), 1.0);
            let ey = random_col(&mut g, sys.p(), 1.0);
            let offsets = Offsets {
                state: cx.as_mat(),
                output: ey.as_mat(),
            };
            let dyns = Dynamics {
                offsets: Some(offsets),
                ..Dynamics::from(sys)
            };
            let (at, bt, ct, dt) = augmented(&sys.a, &sys.b, &sys.c, &sys.d, &cx, &ey);
            let aug = Dynamics {
                a: at.as_ref(),
                b: bt.as_ref(),
                c: ct.as_ref(),
                d: dt.as_ref(),
                offsets: None,
            };
            let x1t = Col::from_fn(sys.n() + 1, |i| if i < sys.n() { x1[i] } else { 1.0 });
            let horizon = rg.horizon;
            let (affine, stated) = match (
                finite_horizon(dyns, game.costs(), horizon, Some(x1.as_ref()), 1e6),
                finite_horizon(aug, game.costs(), horizon, Some(x1t.as_ref()), 1e6),
            ) {
                (Ok(a), Ok(b)) => (a, b),
                (Err(e), _) | (_, Err(e)) => return Ok(Case::Skipped(format!("oracle: {e}"))),
            };
            let n = sys.n();
            for (sa, sb) in affine.stages.iter().zip(&stated.stages) {
                let scale = sb.k.iter().flatten().fold(1.0f64, |s, x| s.max(x.abs()));
                for (r, row) in sa.k.iter().enumerate() {
                    for (j, &v) in row.iter().enumerate() {
                        prop_assert!(
                            (v - sb.k[r][j]).abs() <= 1e-9 * scale,
                            "stage {}: K",
                            sa.stage
                        );
                    }
                    prop_assert!(
                        (sa.l[r] - (sb.k[r][n] + sb.l[r])).abs() <= 1e-9 * scale,
                        "stage {}: L",
                        sa.stage
                    );
                }
            }
            for (ca, cb) in affine.cost.unwrap().iter().zip(stated.cost.unwrap()) {
                prop_assert!(rel(*ca, cb) <= 1e-9, "cost {ca} vs {cb}");
            }
            // The infinite horizon, where the constant state is only settled for δ < 1.
            if game.players.iter().all(|p| p.discount < 1.0) {
                let opts = InfiniteOptions::default();
                if let (Ok(a), Ok(b)) = (
                    infinite_horizon(dyns, game.costs(), Some(x1.as_ref()), opts),
                    infinite_horizon(aug, game.costs(), Some(x1t.as_ref()), opts),
                ) {
                    for (ca, cb) in a.cost.unwrap().iter().zip(b.cost.unwrap()) {
                        prop_assert!(rel(ca.unwrap(), cb.unwrap()) <= 1e-8, "infinite cost");
                    }
                }
            }
            Ok(Case::Ran)
        },
    );
}

/// Per-stage offsets: the cost the oracle reports is the cost of playing its strategies on the
/// affine system, summed directly by eq. (2.2).
#[test]
fn per_stage_offsets_cost_is_the_cost_of_the_strategies() {
    run_counted("per-stage offsets", 40, 0.5, game_shapes(8), |shape| {
        let rg = random_game(&shape);
        let game = &rg.game;
        let sys = game.system.as_ref().expect("system");
        let x1 = sys.x1.as_ref().expect("x1");
        let horizon = rg.horizon;
        let mut g = rng(rg.seed ^ 0x5747e);
        let cx = Mat::from_fn(sys.n(), horizon, |_, _| random_col(&mut g, 1, 1.0)[0]);
        let ey = Mat::from_fn(sys.p(), horizon, |_, _| random_col(&mut g, 1, 1.0)[0]);
        let dyns = Dynamics {
            offsets: Some(Offsets {
                state: cx.as_ref(),
                output: ey.as_ref(),
            }),
            ..Dynamics::from(sys)
        };
        let known = match finite_horizon(dyns, game.costs(), horizon, Some(x1.as_ref()), 1e6) {
            Ok(k) => k,
            Err(e) => return Ok(Case::Skipped(format!("oracle: {e}"))),
        };
        let costs: Costs<'_> = game.costs();
        let mut direct = vec![0.0; game.n_players()];
        let mut magnitude = 1.0f64;
        let mut x = x1.clone();
        for (t, st) in known.stages.iter().enumerate() {
            let k = ddgame_game::mat_from_rows(&st.k, sys.n());
            let u = &k * &x + Col::from_fn(sys.m(), |i| st.l[i]);
            let y = &sys.c * &x + &sys.d * &u + ey.col(t);
            let offsets = costs.input_offsets();
            for (i, pl) in costs.players.iter().enumerate() {
                let pl: &Player = pl;
                let e = &y - pl.reference.at(t + 1).unwrap();
                let mut stage = e.transpose() * &pl.q * &e;
                for (j, rij) in pl.r.iter().enumerate() {
                    let uj = u.get(offsets[j]..offsets[j] + rij.nrows());
                    stage += uj.transpose() * rij * uj;
                }
                magnitude = magnitude.max(stage.abs());
                direct[i] += 0.5 * pl.discount.powi(t as i32) * stage;
            }
            x = &sys.a * &x + &sys.b * &u + cx.col(t);
        }
        for (a, b) in known.cost.unwrap().iter().zip(&direct) {
            prop_assert!(
                (a - b).abs() <= 1e-10 * magnitude * horizon as f64,
                "oracle {a} vs direct {b}"
            );
        }
        Ok(Case::Ran)
    });
}
