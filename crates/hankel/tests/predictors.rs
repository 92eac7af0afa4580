//! The data-driven predictors G_t = Y_ft M_t^† against the system the data came from.
//!
//! Tolerances: the data are exact up to rounding, the factorizations are backward stable, and
//! the solves amplify the backward error by the condition number κ = σ_1/σ_r of the data matrix
//! (r = its rank mL + n). So every comparison is `C · size · ε · κ` relative to the scale of the
//! quantities compared, with `size` = (m + p)L the row count, ε = f64::EPSILON and the constant
//! `C` below; κ is measured on the data at hand, not assumed.

use ddgame_game::{System, Trajectory};
use ddgame_hankel::{hankel_transposed, Predictors, RankOptions, RowLayout, Tolerance};
use ddgame_testkit::sysdata::{
    behavior_matrix, controllability, observability, random_col, random_mat, random_split,
    range_projector, relative_sigma, rng, simulate_data, singular_values, stack_window, ChaCha8Rng,
};
use ddgame_testkit::{lag, random_system};
use faer::{Col, Mat, MatRef};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

const EPS: f64 = f64::EPSILON;
/// Constant in front of the `size · ε · κ` bounds: absorbs the small factors of the QR/SVD
/// backward-error bounds and of forming products; not a fudge of orders of magnitude.
const C: f64 = 10.0;
/// Systems whose observability or controllability matrix has σ_n/σ_1 below this are skipped:
/// their rank (and so the predictor) is itself a matter of tolerance.
const WELL_POSED: f64 = 1e-4;
/// Rank cut for the true behavior matrix [[I, 0], [T, O]]: exact entries, well-posed system.
const TRUE_RANK_REL: f64 = 1e-10;

/// A rich data set for horizons up to `t_max`, from a well-posed random system.
struct Case {
    sys: System,
    t_ini: usize,
    t_max: usize,
    data: Vec<Trajectory>,
    pred: Predictors,
    /// σ_1/σ_r of the depth-(T_ini + T_max) data matrix and of every M_t, the largest.
    kappa: f64,
    rng: ChaCha8Rng,
}

impl Case {
    fn m(&self) -> usize {
        self.sys.m()
    }
    fn p(&self) -> usize {
        self.sys.p()
    }
    fn d0(&self) -> usize {
        self.t_ini * (self.m() + self.p())
    }
    /// The bound C · (m + p)L · ε · κ (dimensionless, relative).
    fn tol(&self) -> f64 {
        C * ((self.m() + self.p()) * (self.t_ini + self.t_max)) as f64 * EPS * self.kappa
    }
}

/// κ = σ_1/σ_r of H_L and of every M_t (rows col(U_p, Y_p, (U_f)_{1:t})), r their true ranks.
fn data_condition(data: &[Trajectory], sys: &System, t_ini: usize, t_max: usize) -> f64 {
    let (n, m) = (sys.n(), sys.m());
    let depth = t_ini + t_max;
    let xt = hankel_transposed(data, depth, RowLayout::PastFuture { t_ini });
    let s = singular_values(xt.as_ref());
    let whole = s[0] / s[m * depth + n - 1];
    whole.max(stage_condition(
        xt.as_ref(),
        t_ini,
        (m, sys.p()),
        t_max,
        t_ini * m + n,
    ))
}

/// The largest κ = σ_1/σ_r over M_t, t = 1..`t_max`, read off the data matrix `xt` (as
/// [`hankel_transposed`] lays it out), with r = `past_rank` + t·m.
fn stage_condition(
    xt: MatRef<'_, f64>,
    t_ini: usize,
    (m, p): (usize, usize),
    t_max: usize,
    past_rank: usize,
) -> f64 {
    (1..=t_max)
        .map(|t| {
            let s = singular_values(xt.get(.., ..t_ini * (m + p) + t * m));
            s[0] / s[past_rank + t * m - 1]
        })
        .fold(1.0, f64::max)
}

/// G_t of `pred` against a fresh SVD pseudo-inverse of M_t per t, to `tol` relative
/// (`kappa` only for the message).
fn equals_per_stage_svd(
    data: &[Trajectory],
    pred: &Predictors,
    t_ini: usize,
    t_max: usize,
    tol: f64,
    kappa: f64,
) -> Result<(), TestCaseError> {
    let reference = Predictors::per_stage_svd(data, t_ini, t_max, Tolerance::Default)
        .map_err(|e| TestCaseError::fail(format!("per-stage SVD: {e}")))?;
    prop_assert_eq!(reference.len(), t_max);
    for (t, g_svd) in reference.iter().enumerate() {
        let g = pred.g(t + 1);
        prop_assert_eq!(g.shape(), g_svd.shape());
        let diff = (g - g_svd).norm_l2();
        prop_assert!(
            diff <= tol * g_svd.norm_l2().max(f64::MIN_POSITIVE),
            "t = {}: ‖ΔG‖ = {diff:.3e}, ‖G‖ = {:.3e}, κ = {kappa:.2e}",
            t + 1,
            g_svd.norm_l2()
        );
    }
    Ok(())
}

/// Builds a case: n 1–6, m 1–3, p 1–4, 1–3 trajectories of random lengths, T_max 1–20,
/// T_ini = lag + extra; rejects ill-conditioned systems.
#[allow(clippy::too_many_arguments)]
fn make_case(
    n: usize,
    m: usize,
    p: usize,
    s: usize,
    t_max: usize,
    extra: usize,
    spare: usize,
    seed: u64,
    radius: f64,
) -> Result<Case, TestCaseError> {
    let mut g = rng(seed);
    let sys = random_system(&mut g, n, m, p, radius);
    let obs = relative_sigma(observability(&sys, n).as_ref(), n);
    let ctr = relative_sigma(controllability(&sys).as_ref(), n);
    if obs < WELL_POSED || ctr < WELL_POSED {
        return Err(TestCaseError::reject("ill-conditioned system"));
    }
    let t_ini = lag(&sys) + extra;
    let data = rich_data(&sys, &mut g, seed, t_ini + t_max, s, spare);
    let pred = Predictors::new(&data, t_ini, t_max, &RankOptions::default())
        .map_err(|e| TestCaseError::fail(format!("predictors: {e}")))?;
    let kappa = data_condition(&data, &sys, t_ini, t_max);
    Ok(Case {
        sys,
        t_ini,
        t_max,
        data,
        pred,
        kappa,
        rng: g,
    })
}

/// `s` trajectories with mL + n + spare columns at depth L in total, random lengths.
fn rich_data(
    sys: &System,
    g: &mut ChaCha8Rng,
    seed: u64,
    depth: usize,
    s: usize,
    spare: usize,
) -> Vec<Trajectory> {
    let cols = random_split(g, sys.m() * depth + sys.n() + spare.max(s), s);
    let lengths: Vec<usize> = cols.iter().map(|c| c + depth - 1).collect();
    simulate_data(sys, g, seed, &lengths, 1.0)
}

fn case_strategy(
) -> impl Strategy<Value = (usize, usize, usize, usize, usize, usize, usize, u64, f64)> {
    (
        1usize..=6,
        1usize..=3,
        1usize..=4,
        1usize..=3,
        // Beyond 8 the predictors solve several stages per group (`STAGE_GROUPS`).
        1usize..=20,
        0usize..=1,
        0usize..=10,
        any::<u64>(),
        0.4f64..0.98,
    )
}

/// col(z, u_1, …, u_t) for the window z and the inputs (rows of `u_f`).
fn regressor(z: &Col<f64>, u_f: MatRef<'_, f64>, t: usize) -> Col<f64> {
    let (d0, m) = (z.nrows(), u_f.ncols());
    Col::from_fn(d0 + t * m, |k| {
        if k < d0 {
            z[k]
        } else {
            let k = k - d0;
            u_f[(k / m, k % m)]
        }
    })
}

/// A consistent window and the inputs and outputs that follow it, from a random state.
fn simulate_window(case: &mut Case, future: usize) -> (Col<f64>, Mat<f64>, Mat<f64>) {
    let (t_ini, m) = (case.t_ini, case.m());
    let x0 = random_col(&mut case.rng, case.sys.n(), 2.0);
    let u = random_mat(&mut case.rng, t_ini + future, m, 2.0);
    let (y, _) = case.sys.simulate(x0.as_ref(), u.as_ref());
    let z = stack_window(u.get(..t_ini, ..), y.get(..t_ini, ..));
    (
        z,
        u.get(t_ini.., ..).to_owned(),
        y.get(t_ini.., ..).to_owned(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, max_global_rejects: 48, ..ProptestConfig::default() })]

    /// Theorem 1's predictor: y_t = G_t col(u_ini, y_ini, u_1..u_t) for every t ≤ T_max and a
    /// consistent window from a random state, with random future inputs; G_t vanishes on
    /// B_{T_ini}^⊥ × {0} (its own basis and the true one); the basis spans the true B_{T_ini}.
    #[test]
    fn predictors_are_the_true_output_map(
        (n, m, p, s, t_max, extra, spare, seed, radius) in case_strategy()
    ) {
        let mut case = make_case(n, m, p, s, t_max, extra, spare, seed, radius)?;
        let tol = case.tol();
        prop_assert_eq!(case.pred.order(), n);
        prop_assert_eq!(case.pred.behavior_basis().ncols(), case.t_ini * m + n);
        for _ in 0..3 {
            let (z, u_f, y_f) = simulate_window(&mut case, t_max);
            for t in 1..=t_max {
                let g = case.pred.g(t);
                prop_assert_eq!(g.shape(), (p, case.d0() + t * m));
                let v = regressor(&z, u_f.as_ref(), t);
                let err = (g * &v - y_f.row(t - 1).transpose()).norm_l2();
                let scale = g.norm_l2() * v.norm_l2() + y_f.row(t - 1).norm_l2();
                prop_assert!(err <= tol * scale, "t = {t}: error {err:.3e} > {:.3e} (κ = {:.2e})", tol * scale, case.kappa);
            }
        }
        // The true behavior: the library's basis spans it, and G_t vanishes on its complement.
        let w = behavior_matrix(&case.sys, case.t_ini);
        let basis = case.pred.behavior_basis();
        let off = &w - basis * (basis.transpose() * &w);
        prop_assert!(off.norm_l2() <= tol * w.norm_l2(), "basis misses B: {:.3e}", off.norm_l2());
        let p_true = range_projector(w.as_ref(), TRUE_RANK_REL);
        let d0 = case.d0();
        for _ in 0..3 {
            let v = random_col(&mut case.rng, d0, 1.0);
            let own = &v - case.pred.project(v.as_ref());
            let truth = &v - &p_true * &v;
            for t in 1..=t_max {
                let g = case.pred.g(t);
                let gz = g.get(.., ..d0);
                // Own basis: only rounding of one product (size · ε).
                let e_own = (gz * &own).norm_l2();
                prop_assert!(e_own <= C * d0 as f64 * EPS * g.norm_l2() * v.norm_l2(), "own: {e_own:.3e}");
                let e_true = (gz * &truth).norm_l2();
                prop_assert!(e_true <= tol * g.norm_l2() * v.norm_l2(), "true complement: {e_true:.3e}");
            }
        }
    }

    /// One QR for all t against a fresh SVD pseudo-inverse of M_t per t: the same G_t.
    #[test]
    fn one_factorization_equals_a_pinv_per_stage(
        (n, m, p, s, t_max, extra, spare, seed, radius) in case_strategy()
    ) {
        let case = make_case(n, m, p, s, t_max, extra, spare, seed, radius)?;
        equals_per_stage_svd(&case.data, &case.pred, case.t_ini, t_max, case.tol(), case.kappa)?;
    }

    /// check_initial: ~0 on consistent windows, the exact distance for a window with one
    /// perturbed output; project lands on the behavior, is idempotent and is the true projector.
    #[test]
    fn initial_check_and_projection(
        (n, m, p, s, t_max, extra, spare, seed, radius) in case_strategy()
    ) {
        let mut case = make_case(n, m, p, s, t_max, extra, spare, seed, radius)?;
        let tol = case.tol();
        let d0 = case.d0();
        let (z, _, _) = simulate_window(&mut case, 0);
        let ok = case.pred.check_initial(z.as_ref(), tol);
        prop_assert!(ok.consistent && ok.residual <= tol, "consistent window: residual {:.3e} > {tol:.3e}", ok.residual);
        prop_assert_eq!(ok.tolerance, tol);

        let w = behavior_matrix(&case.sys, case.t_ini);
        let p_true = range_projector(w.as_ref(), TRUE_RANK_REL);
        let um = case.t_ini * m;
        if case.t_ini * p > n {
            // Perturb the output entry farthest from B_{T_ini}; the residual is then known exactly.
            let (k, dist) = (um..d0)
                .map(|k| {
                    let e = Col::<f64>::from_fn(d0, |j| if j == k { 1.0 } else { 0.0 });
                    (k, (&e - &p_true * &e).norm_l2())
                })
                .fold((um, 0.0), |best, c| if c.1 > best.1 { c } else { best });
            prop_assert!(dist > 1e-3, "B^⊥ is nontrivial but far from every output axis: {dist:.3e}");
            let delta = 0.1 * z.norm_l2();
            let mut bad = z.clone();
            bad[k] += delta;
            let expected = delta * dist / bad.norm_l2();
            let chk = case.pred.check_initial(bad.as_ref(), tol);
            prop_assert!(!chk.consistent);
            prop_assert!((chk.residual - expected).abs() <= tol, "residual {:.6e}, expected {expected:.6e}", chk.residual);
        } else {
            // T_ini·p = n: B_{T_ini} is the whole window space; every window is consistent.
            prop_assert_eq!(case.t_ini * p, n);
            let v = random_col(&mut case.rng, d0, 1.0);
            prop_assert!(case.pred.check_initial(v.as_ref(), tol).consistent);
        }
        // Projection of an arbitrary window.
        let v = random_col(&mut case.rng, d0, 1.0);
        let pv = case.pred.project(v.as_ref());
        let on = case.pred.check_initial(pv.as_ref(), tol);
        prop_assert!(on.residual <= C * d0 as f64 * EPS, "projection off the behavior: {:.3e}", on.residual);
        let ppv = case.pred.project(pv.as_ref());
        prop_assert!((&ppv - &pv).norm_l2() <= C * d0 as f64 * EPS * v.norm_l2(), "not idempotent");
        let truth = &p_true * &v;
        prop_assert!((&pv - &truth).norm_l2() <= tol * v.norm_l2(), "not the true projector: {:.3e}", (&pv - &truth).norm_l2());
    }

    /// Design notes §1: any rich data from the same system give the same G_t.
    #[test]
    fn different_data_sets_give_the_same_predictors(
        (n, m, p, s, t_max, extra, spare, seed, radius) in case_strategy(),
        (s2, spare2, seed2) in (1usize..=3, 0usize..=10, any::<u64>())
    ) {
        let mut case = make_case(n, m, p, s, t_max, extra, spare, seed, radius)?;
        let depth = case.t_ini + t_max;
        let data2 = rich_data(&case.sys, &mut case.rng, seed2, depth, s2, spare2);
        let pred2 = Predictors::new(&data2, case.t_ini, t_max, &RankOptions::default())
            .map_err(|e| TestCaseError::fail(format!("second data set: {e}")))?;
        let kappa = case.kappa.max(data_condition(&data2, &case.sys, case.t_ini, t_max));
        let tol = case.tol() / case.kappa * kappa;
        for t in 1..=t_max {
            let (g1, g2) = (case.pred.g(t), pred2.g(t));
            let diff = (g1 - g2).norm_l2();
            prop_assert!(diff <= tol * g1.norm_l2(), "t = {t}: ‖ΔG‖ = {diff:.3e}, ‖G‖ = {:.3e}, κ = {kappa:.2e}", g1.norm_l2());
        }
    }
}

/// Exact rich data (one trajectory of 11 samples, 9 columns at depth 3) from a well-posed system
/// (n = 4, m = 1, p = 2, lag 2; σ_n/σ_1 of O_n 5e-2, of the controllability matrix 1e-2):
/// rank H_3 = mL + n = 7 (σ_8/σ_1 ≈ 4e-17), `RankReport` says T_limit = 2, but the predictors
/// count rank 8 (output residual 9.1e-15 against a threshold 6.3e-15 that ignores the past
/// block's condition number ≈ 1.8e4) and `predictors_for_horizon(.., 2, 1, ..)` refuses with
/// `HorizonBeyondLimit { horizon: 1, t_limit: 2 }`. About half of the data sets of lengths
/// 11–16 from this system are refused the same way.
#[test]
fn predictor_rank_count_on_exact_rich_data() {
    let seed = 13198207928218301236u64;
    let mut g = rng(seed);
    let sys = random_system(&mut g, 4, 1, 2, 0.520487945446846);
    let t_ini = lag(&sys);
    assert_eq!(t_ini, 2);
    let data = simulate_data(&sys, &mut g, seed, &[11], 1.0);
    let h = hankel_transposed(&data, 3, RowLayout::PastFuture { t_ini });
    let s = singular_values(h.as_ref());
    assert!(s[7] <= 1e-15 * s[0], "rank H_3 is 7: {s:?}");
    let pred = Predictors::new(&data, t_ini, 1, &RankOptions::default()).unwrap();
    assert_eq!(pred.info().rank, 7, "{:#?}", pred.info());
    assert!(
        ddgame_hankel::predictors_for_horizon(&data, t_ini, 1, &RankOptions::default()).is_ok()
    );
}

/// The paper's data (exact, 500 samples, T_max = 40): the future outputs lie in the rows of M,
/// so the factorization applies each stage group only its own reflectors and reports the bound
/// it stopped by as the output residual; G_t still equal a fresh SVD pseudo-inverse per stage,
/// to C·(m + p)L·ε·κ.
#[test]
fn exact_data_stop_at_each_stage_groups_reflectors() {
    let game = ddgame_testkit::paper_game(500, 1);
    let (t_ini, t_max) = (game.t_ini, 40);
    let sys = game.system.clone().expect("the paper's system");
    let pred = Predictors::new(&game.data, t_ini, t_max, &RankOptions::default()).unwrap();
    let info = pred.info();
    assert!(info.output_residual_is_bound, "{info:#?}");
    assert_eq!(info.rank, 2 * (t_ini + t_max) + 3, "{info:#?}");
    let kappa = data_condition(&game.data, &sys, t_ini, t_max);
    let tol = C * (4 * (t_ini + t_max)) as f64 * EPS * kappa;
    equals_per_stage_svd(&game.data, &pred, t_ini, t_max, tol, kappa).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Noisy data (outputs of a random system plus uniform noise of 1e-3) fit no order-n system:
    /// H_L has full rank min(c, (m + p)L), which the predictors count, with fewer columns than
    /// rows and with more; G_t still equals Y_ft M_t^† by a fresh SVD per stage, to
    /// C·(m + p)L·ε·κ with κ = σ_1/σ_min of the M_t (all of full rank here).
    #[test]
    fn noisy_data_have_full_rank_and_the_same_predictors(
        n in 1usize..=4,
        m in 1usize..=2,
        p in 1usize..=3,
        t_ini in 1usize..=3,
        t_max in 1usize..=12,
        spare in 0usize..=40,
        seed in any::<u64>(),
    ) {
        let mut g = rng(seed);
        let sys = random_system(&mut g, n, m, p, 0.9);
        let depth = t_ini + t_max;
        let (n_m, n_rows) = (t_ini * (m + p) + t_max * m, (m + p) * depth);
        let mut data = simulate_data(&sys, &mut g, seed, &[n_m + spare + depth - 1], 1.0);
        // Not from `g`: the inputs of `simulate_data` are drawn from the stream seeded by
        // `seed` too, and noise that repeats the inputs would lie in their span.
        let noise = random_mat(&mut rng(!seed), data[0].y.nrows(), p, 1e-3);
        data[0].y = (data[0].y.to_mat() + noise).into();
        let pred = Predictors::new(&data, t_ini, t_max, &RankOptions::default())
            .map_err(|e| TestCaseError::fail(format!("predictors: {e}")))?;
        let c = n_m + spare;
        prop_assert_eq!(pred.info().rank, c.min(n_rows), "{:#?}", pred.info());
        // With more columns than M has rows, the noisy outputs lie off the rows of M: the full
        // factorization, and the distance itself. (With as many, M spans them.)
        if spare > 0 {
            prop_assert!(!pred.info().output_residual_is_bound, "{:#?}", pred.info());
        }

        let xt = hankel_transposed(&data, depth, RowLayout::PastFuture { t_ini });
        let kappa = stage_condition(xt.as_ref(), t_ini, (m, p), t_max, t_ini * (m + p));
        let tol = C * n_rows as f64 * EPS * kappa;
        equals_per_stage_svd(&data, &pred, t_ini, t_max, tol, kappa)?;
    }
}
