//! K_1(T), L_1(T) for T = 1..T_max, by Algorithm 1 per horizon or by the window recursion.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_game::Costs;
use ddgame_hankel::Predictors;
use faer::{Col, ColRef, Mat, MatRef};

use crate::window::WindowDynamics;
use crate::window_recursion::WindowRecursion;
use crate::HorizonError;

/// First-stage gains of the T-stage games, T = 1..T_max: K_1(T) of every T in one matrix and
/// L_1(T) in another, not a pair of allocations per horizon.
///
/// The accessors take the horizon T itself and panic outside 1 ≤ T ≤ T_max.
#[derive(Clone, Debug)]
pub struct FirstStageGains {
    /// K_1(T) in rows (T − 1)m..Tm: (T_max·m) × T_ini(m + p).
    k: Mat<f64>,
    /// L_1(T) in column T − 1: m × T_max.
    l: Mat<f64>,
    /// max_t κ₁(H̃_t) of horizon T at index T − 1 (the window recursion reports its own H̄).
    condition: Vec<f64>,
}

impl FirstStageGains {
    fn zeros(t_max: usize, m: usize, window_len: usize) -> FirstStageGains {
        FirstStageGains {
            k: Mat::zeros(t_max * m, window_len),
            l: Mat::zeros(m, t_max),
            condition: vec![0.0; t_max],
        }
    }

    fn set(&mut self, horizon: usize, k: MatRef<'_, f64>, l: ColRef<'_, f64>, condition: f64) {
        let m = self.l.nrows();
        self.k
            .get_mut((horizon - 1) * m..horizon * m, ..)
            .copy_from(k);
        self.l.col_mut(horizon - 1).copy_from(l);
        self.condition[horizon - 1] = condition;
    }

    fn check(&self, horizon: usize) {
        assert!(
            (1..=self.horizons()).contains(&horizon),
            "horizon T = {horizon} outside 1..={}",
            self.horizons()
        );
    }

    /// T_max: the gains are those of T = 1..T_max.
    pub fn horizons(&self) -> usize {
        self.condition.len()
    }

    /// K_1(T), m × T_ini(m + p), for 1 ≤ T ≤ T_max.
    ///
    /// # Panics
    /// When T is 0 or above T_max.
    pub fn k(&self, horizon: usize) -> MatRef<'_, f64> {
        self.check(horizon);
        let m = self.l.nrows();
        self.k.get((horizon - 1) * m..horizon * m, ..)
    }

    /// L_1(T), m entries, for 1 ≤ T ≤ T_max.
    ///
    /// # Panics
    /// When T is 0 or above T_max.
    pub fn l(&self, horizon: usize) -> ColRef<'_, f64> {
        self.check(horizon);
        self.l.col(horizon - 1)
    }

    /// max_t κ₁(H̃_t) of the T-stage game (κ₁(H̄) of window step T), for 1 ≤ T ≤ T_max.
    ///
    /// # Panics
    /// When T is 0 or above T_max.
    pub fn condition(&self, horizon: usize) -> f64 {
        self.check(horizon);
        self.condition[horizon - 1]
    }
}

fn constant_references(costs: Costs<'_>) -> Result<(), HorizonError> {
    match costs.varying_reference() {
        Some(i) => Err(HorizonError::VaryingReference(i)),
        None => Ok(()),
    }
}

/// Algorithm 1 for every T = 1..`t_max`, horizons in parallel on the current rayon pool.
///
/// One solver per worker, sized once for `t_max`; workers take horizons from a shared counter,
/// longest first (horizon T costs ~T³, so this greedy order balances the workers). Faer runs
/// sequentially inside each solve so that the two levels of parallelism do not compete.
/// `progress` is called once per finished horizon.
pub fn backward_gains(
    pred: &Predictors,
    costs: Costs<'_>,
    t_max: usize,
    settings: SolverSettings,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<FirstStageGains, HorizonError> {
    constant_references(costs)?;
    if t_max == 0 || t_max > pred.t_max() {
        return Err(HorizonError::Argument(format!(
            "t-max {t_max}: must be between 1 and the predictors' T_max {}",
            pred.t_max()
        )));
    }
    let dims = Dims {
        inputs: costs.players.iter().map(|p| p.inputs).collect(),
        outputs: pred.p(),
        t_ini: pred.t_ini(),
        t_max,
    };
    let workers = rayon::current_num_threads().min(t_max).max(1);
    let settings = SolverSettings {
        par: faer::Par::Seq,
        ..settings
    };
    let next = AtomicUsize::new(0);
    type Slot = Mutex<Option<Result<(Mat<f64>, Col<f64>, f64), HorizonError>>>;
    let slots: Vec<Slot> = (0..t_max).map(|_| Mutex::new(None)).collect();
    rayon::scope(|s| {
        for _ in 0..workers {
            s.spawn(|_| {
                let mut solver = Solver::new(dims.clone(), settings);
                loop {
                    let idx = next.fetch_add(1, Ordering::Relaxed);
                    if idx >= t_max {
                        break;
                    }
                    let horizon = t_max - idx;
                    let r = solver
                        .solve(pred, costs, horizon)
                        .map(|info| {
                            (
                                solver.k(1).to_owned(),
                                solver.l(1).to_owned(),
                                info.max_condition,
                            )
                        })
                        .map_err(|source| HorizonError::Backward { horizon, source });
                    // Every horizon runs even after a failure, so that the error reported (the
                    // shortest failing horizon) does not depend on which worker came first.
                    *slots[horizon - 1].lock().expect("slot lock") = Some(r);
                    if let Some(f) = progress {
                        f();
                    }
                }
            });
        }
    });
    let results: Vec<_> = slots
        .into_iter()
        .map(|s| s.into_inner().expect("slot lock"))
        .collect();
    // Report the shortest failing horizon.
    if let Some(Some(Err(e))) = results.iter().find(|r| matches!(r, Some(Err(_)))) {
        return Err(e.clone());
    }
    let mut out = FirstStageGains::zeros(t_max, pred.m(), pred.window_len());
    for (idx, r) in results.into_iter().enumerate() {
        let Some(Ok((k, l, c))) = r else {
            return Err(HorizonError::Argument(format!(
                "horizon {} was not computed",
                idx + 1
            )));
        };
        out.set(idx + 1, k.as_ref(), l.as_ref(), c);
    }
    Ok(out)
}

/// All first-stage gains in one backward pass of the window recursion (design notes §4).
///
/// Step T of the coupled recursion on (F, E, G_z, G_u) from P̄ = 0 is the first stage of the
/// T-stage game; its gain, projected onto B_{T_ini}, is K_1(T), and L̄ is L_1(T). The steps are
/// those of [`WindowRecursion`], which uses the shift structure of F and E.
/// Cost: T_max steps of O(N d_0²(m + p)) with d_0 = T_ini(m + p), then one projection of all
/// T_max gains stacked (two products of T_max·m rows); allocation-free steps (the outputs and
/// the recursion's buffers are allocated once).
pub fn window_gains(
    pred: &Predictors,
    costs: Costs<'_>,
    t_max: usize,
    max_condition: f64,
) -> Result<FirstStageGains, HorizonError> {
    constant_references(costs)?;
    if t_max == 0 {
        return Err(HorizonError::Argument("t-max must be at least 1".into()));
    }
    let w = WindowDynamics::new(pred);
    let mut rec = WindowRecursion::new(&w, costs, max_condition)?;
    let mut out = FirstStageGains::zeros(t_max, pred.m(), w.len());
    for horizon in 1..=t_max {
        let kappa = rec
            .step()
            .map_err(|source| HorizonError::Window { horizon, source })?;
        out.set(horizon, rec.k(), rec.l(), kappa);
    }
    // The window gains of all horizons, projected together once the pass is done.
    out.k = w.canonical(out.k.as_ref());
    Ok(out)
}
