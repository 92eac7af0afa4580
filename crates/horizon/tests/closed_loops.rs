//! Closed loops side by side (`closed_loops`) against one at a time (`closed_loop`) and against
//! a plain transcription of the closed-loop cost of interface.md.

use ddgame_game::Costs;
use ddgame_hankel::{predictors_for_horizon, RankOptions};
use ddgame_horizon::{closed_loop, closed_loops, window_gains, WindowDynamics, LANES};
use ddgame_testkit::paper_game;
use faer::{Col, ColRef, MatRef};

/// J̃^i over `steps` steps, transcribed term by term: u = K z + L, y = G_z z + G_u u, the window
/// shifted each step; stops where u, y or the costs stop being finite, as `closed_loop` does.
fn plain_costs(
    w: &WindowDynamics,
    costs: Costs<'_>,
    k: MatRef<'_, f64>,
    l: ColRef<'_, f64>,
    z0: ColRef<'_, f64>,
    steps: usize,
) -> (Vec<f64>, usize) {
    let offsets = costs.input_offsets();
    let mut z: Col<f64> = z0.to_owned();
    let mut acc = vec![0.0; costs.players.len()];
    for step in 0..steps {
        let u = k * &z + l;
        let y = w.output(z.as_ref(), u.as_ref());
        if !(u.iter().chain(y.iter()).all(|x| x.is_finite())) {
            return (vec![f64::INFINITY; acc.len()], step);
        }
        for (i, pl) in costs.players.iter().enumerate() {
            let e = &y - pl.reference.constant().unwrap();
            let mut stage = e.transpose() * &pl.q * &e;
            for (j, rij) in pl.r.iter().enumerate() {
                let uj = u.get(offsets[j]..offsets[j] + rij.nrows());
                stage += uj.transpose() * rij * uj;
            }
            acc[i] += 0.5 * pl.discount.powi(step as i32) * stage;
        }
        if !acc.iter().all(|c| c.is_finite()) {
            return (acc, step + 1);
        }
        w.shift(&mut z, u.as_ref(), y.as_ref());
    }
    (acc, steps)
}

/// Relative agreement with the transcription: the same sums in another order, over up to 10⁴
/// steps of a loop whose terms grow; 1e-9 relative is ~10⁷ ε.
fn close(a: Option<f64>, b: f64) -> bool {
    match a {
        Some(a) => b.is_finite() && (a - b).abs() <= 1e-9 * b.abs().max(1.0),
        None => !b.is_finite(),
    }
}

#[test]
fn loops_side_by_side_equal_loops_one_at_a_time_and_the_plain_sum() {
    let game = paper_game(500, 1);
    let t_max = 2 * LANES + 3;
    let (pred, _) =
        predictors_for_horizon(&game.data, game.t_ini, t_max, &RankOptions::default()).unwrap();
    let gains = window_gains(&pred, game.costs(), t_max, 1e12).unwrap();
    let w = WindowDynamics::new(&pred);
    let z0 = game.initial.stacked();
    // T = 1 diverges: over 10⁴ steps its costs overflow; over 1000 they are large but finite.
    for steps in [1, 1000, 10_000] {
        let pairs: Vec<_> = (0..t_max)
            .map(|t| (gains.k(t + 1), gains.l(t + 1)))
            .collect();
        let batch = closed_loops(&w, game.costs(), &pairs, z0.as_ref(), steps);
        assert_eq!(batch.len(), t_max);
        for (t, got) in batch.iter().enumerate() {
            let (one, _) = closed_loop(
                &w,
                game.costs(),
                pairs[t].0,
                pairs[t].1,
                z0.as_ref(),
                steps,
                false,
            );
            assert_eq!(got, &one, "T = {}, {steps} steps", t + 1);
            let (plain, plain_steps) =
                plain_costs(&w, game.costs(), pairs[t].0, pairs[t].1, z0.as_ref(), steps);
            assert_eq!(got.steps, plain_steps, "T = {}, {steps} steps", t + 1);
            for (c, p) in got.cost.iter().zip(&plain) {
                assert!(
                    close(*c, *p),
                    "T = {}, {steps} steps: {c:?} against {p:e}",
                    t + 1
                );
            }
        }
        if steps == 10_000 {
            assert!(batch[0].cost.iter().any(Option::is_none), "T = 1 overflows");
            assert!(batch[0].steps < steps);
        } else {
            assert!(batch[0].cost.iter().all(Option::is_some));
        }
    }
}
