//! Property tests on random matrices of chosen rank.
//!
//! Error bounds are stated as multiples of `n·ε·κ` (or `n·ε·κ²` where a
//! normal-equations reference is involved), with `n = max(rows, cols)`,
//! `ε = f64::EPSILON` and `κ = σ_1/σ_r` the condition number of the rank-`r`
//! part. The SVD is backward stable, `Ã = A + E` with `‖E‖ ≲ n·ε·‖A‖`, and
//! forming products such as `A·A⁺·A` in floating point costs another
//! `n·ε·‖A‖·‖A⁺‖·‖A‖ = n·ε·κ·‖A‖`; the constant in front (`C` below) only
//! absorbs the small factors of these bounds, it is not a fudge of orders of
//! magnitude.

mod common;

use common::{dot, fro, low_rank, rng, scaled, uniform};
use ddgame_pinv::{
    numerical_rank, pinv, pinv_into, pinv_scratch, singular_values, Pinv, RankInfo, Tolerance,
};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, Par, Side};
use proptest::prelude::*;
use rand::seq::SliceRandom;
use rand::Rng;

const EPS: f64 = f64::EPSILON;
/// Constant in front of the `n·ε·κ` bounds.
const C: f64 = 10.0;

/// `σ_1/σ_r`, or 1 for rank 0.
fn kappa(info: &RankInfo) -> f64 {
    match info.sigma_last_kept {
        Some(last) => info.sigma_max / last,
        None => 1.0,
    }
}

/// Shape `rows × cols` (each 1..=40), rank `r ≤ min(rows, cols)`, seed, a decimal
/// scale exponent and whether to scale columns.
fn shape_rank_seed() -> impl Strategy<Value = (usize, usize, usize, u64, i32, bool)> {
    (1usize..=40, 1usize..=40).prop_flat_map(|(rows, cols)| {
        (
            Just(rows),
            Just(cols),
            0..=rows.min(cols),
            any::<u64>(),
            prop_oneof![Just(0), -250i32..=250],
            any::<bool>(),
        )
    })
}

/// `fro(x)` for an `n × 1` column as a matrix view.
fn col_norm(x: MatRef<'_, f64>) -> f64 {
    fro(x)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The four Penrose identities, exact rank recovery and `(Aᵀ)⁺ = (A⁺)ᵀ`.
    #[test]
    fn penrose_identities_and_rank((rows, cols, r, seed, exp, col_scaling) in shape_rank_seed()) {
        let mut g = rng(seed);
        let a0 = low_rank(rows, cols, r, &mut g);
        let a = scaled(&a0, exp, col_scaling, &mut g);
        let (p, info) = pinv(a.as_ref(), Tolerance::Default).unwrap();
        prop_assert_eq!(p.shape(), (cols, rows));
        prop_assert_eq!(info.rank, r);
        prop_assert_eq!(&numerical_rank(a.as_ref(), Tolerance::Default).unwrap(), &info);

        // Forming A·A⁺·A, A⁺·A·A⁺ and the projectors in floating point errs by
        // up to n·ε·‖A‖_F·‖A⁺‖_F times the size of the result's factors, so the
        // κ-scale used here is κ_F = ‖A‖_F·‖A⁺‖_F (between κ and r·κ).
        let n = rows.max(cols) as f64;
        let kappa_f = (fro(a.as_ref()) * fro(p.as_ref())).max(1.0);
        let bound = C * n * EPS * kappa_f;
        let ap = &a * &p; // A·A⁺, rows × rows
        let pa = &p * &a; // A⁺·A, cols × cols
        // (1) A·A⁺·A = A, relative to ‖A‖_F.
        let e1 = fro((&ap * &a - &a).as_ref());
        prop_assert!(e1 <= bound * fro(a.as_ref()), "AA⁺A: {e1:e} > {bound:e}·{:e}", fro(a.as_ref()));
        // (2) A⁺·A·A⁺ = A⁺, relative to ‖A⁺‖_F.
        let e2 = fro((&pa * &p - &p).as_ref());
        prop_assert!(e2 <= bound * fro(p.as_ref()), "A⁺AA⁺: {e2:e}");
        // (3), (4): A·A⁺ and A⁺·A are symmetric (absolute: both are
        // orthogonal projectors, of norm 1).
        let e3 = fro((&ap - ap.transpose()).as_ref());
        let e4 = fro((&pa - pa.transpose()).as_ref());
        prop_assert!(e3 <= bound, "AA⁺ symmetric: {e3:e}");
        prop_assert!(e4 <= bound, "A⁺A symmetric: {e4:e}");
        // The projectors have trace r.
        let tr: f64 = (0..rows).map(|i| ap[(i, i)]).sum();
        prop_assert!((tr - r as f64).abs() <= bound, "trace {tr}");

        // Transpose: the same singular values, so the same decision, and
        // (Aᵀ)⁺ = (A⁺)ᵀ. The two are computed along different paths, so this
        // compares forward errors, which for the pseudo-inverse carry κ²
        // (Wedin): ‖Δ(A⁺)‖ ≲ n·ε·κ²·‖A⁺‖.
        let (pt, info_t) = pinv(a.transpose(), Tolerance::Default).unwrap();
        prop_assert_eq!(info_t.rank, r);
        let k = kappa(&info);
        let et = fro((&pt - p.transpose()).as_ref());
        prop_assert!(et <= C * n * EPS * k * k * fro(p.as_ref()), "transpose: {et:e}");
    }

    /// σ_{r+1} ≤ threshold < σ_r on the rank-r inputs, under overrides too.
    #[test]
    fn rank_decision_brackets_the_threshold((rows, cols, r, seed, exp, col_scaling) in shape_rank_seed()) {
        let mut g = rng(seed);
        let a = scaled(&low_rank(rows, cols, r, &mut g), exp, col_scaling, &mut g);
        let s = singular_values(a.as_ref()).unwrap();
        prop_assert!(s.windows(2).all(|w| w[0] >= w[1]));
        prop_assert!(s.iter().all(|&x| x >= 0.0));
        for tol in [Tolerance::Default, Tolerance::Relative(1e-8), Tolerance::Absolute(s.get(r / 2).copied().unwrap_or(0.0))] {
            let info = numerical_rank(a.as_ref(), tol).unwrap();
            prop_assert_eq!(info.sigma_max, s.first().copied().unwrap_or(0.0));
            if let Some(last) = info.sigma_last_kept {
                prop_assert!(last > info.threshold);
                prop_assert_eq!(last, s[info.rank - 1]);
            }
            if let Some(next) = info.sigma_first_dropped {
                prop_assert!(next <= info.threshold);
                prop_assert_eq!(next, s[info.rank]);
            }
            if tol == Tolerance::Default {
                prop_assert_eq!(info.rank, r);
            }
        }
    }

    /// Full column rank (tall or square): A⁺b is the least-squares solution
    /// of the normal equations AᵀA x = Aᵀb (solved by Cholesky). The normal
    /// equations lose κ² (forward error ≲ n·ε·κ²·(‖x‖ + ‖b‖/σ_1)), so the
    /// bound here is C·n·ε·κ² on that scale.
    #[test]
    fn least_squares_full_column_rank(rows in 1usize..=40, cols_frac in 0.0f64..=1.0, seed in any::<u64>()) {
        let cols = ((rows as f64 * cols_frac).ceil() as usize).clamp(1, rows);
        let mut g = rng(seed);
        let a = uniform(rows, cols, &mut g);
        let b = uniform(rows, 1, &mut g);
        let (p, info) = pinv(a.as_ref(), Tolerance::Default).unwrap();
        prop_assert_eq!(info.rank, cols);
        let x = &p * &b;
        let ata = a.transpose() * &a;
        let atb = a.transpose() * &b;
        let x_ne = ata.llt(Side::Lower).unwrap().solve(&atb);
        let k = kappa(&info);
        let scale = col_norm(x.as_ref()) + col_norm(b.as_ref()) / info.sigma_max;
        let err = col_norm((&x - &x_ne).as_ref());
        prop_assert!(err <= C * rows as f64 * EPS * k * k * scale, "{err:e}, κ = {k:e}");
    }

    /// Full row rank (wide or square): A⁺b is the minimum-norm solution
    /// Aᵀ(AAᵀ)⁻¹b of A x = b. Same κ² bound as above.
    #[test]
    fn minimum_norm_full_row_rank(cols in 1usize..=40, rows_frac in 0.0f64..=1.0, seed in any::<u64>()) {
        let rows = ((cols as f64 * rows_frac).ceil() as usize).clamp(1, cols);
        let mut g = rng(seed);
        let a = uniform(rows, cols, &mut g);
        let b = uniform(rows, 1, &mut g);
        let (p, info) = pinv(a.as_ref(), Tolerance::Default).unwrap();
        prop_assert_eq!(info.rank, rows);
        let x = &p * &b;
        let aat = &a * a.transpose();
        let x_mn = a.transpose() * aat.llt(Side::Lower).unwrap().solve(&b);
        let k = kappa(&info);
        let scale = col_norm(x.as_ref()) + col_norm(b.as_ref()) / info.sigma_max;
        let err = col_norm((&x - &x_mn).as_ref());
        prop_assert!(err <= C * cols as f64 * EPS * k * k * scale, "{err:e}, κ = {k:e}");
        // Consistent system: A x = b.
        let res = col_norm((&a * &x - &b).as_ref());
        prop_assert!(res <= C * cols as f64 * EPS * k * col_norm(b.as_ref()), "residual {res:e}");
    }

    /// Rank-deficient least squares. A = B·C with B = rows×r and
    /// C = [I, M]·Pᵀ (P a column permutation), so that the null space of A is
    /// spanned exactly by the columns of Z = P·[−M; I]. Then x = A⁺b must
    ///   (i) be orthogonal to the null space: |zᵀx| ≤ C·n·ε·κ·‖z‖·‖A⁺‖·‖b‖ (the
    ///       computed row space is within an angle O(n·ε·κ) of the true one,
    ///       and x carries absolute errors of order ε·‖A⁺‖·‖b‖, which can be
    ///       large next to ‖x‖ when b is nearly orthogonal to the range);
    ///  (ii) satisfy the normal equations: ‖Aᵀ(Ax − b)‖ ≤ C·n·ε·κ·‖A‖·(‖A‖·‖x‖ + ‖b‖);
    /// (iii) match the closed form A⁺ = Cᵀ(CCᵀ)⁻¹(BᵀB)⁻¹Bᵀ evaluated with two
    ///       Cholesky solves, to C·n·ε·(κ_B² + κ_C²)·κ·(‖x‖ + ‖b‖/σ_r(A)).
    #[test]
    fn minimum_norm_rank_deficient(
        (rows, cols, r, seed) in (2usize..=40, 2usize..=40).prop_flat_map(|(rows, cols)| {
            (Just(rows), Just(cols), 1..rows.min(cols), any::<u64>())
        })
    ) {
        let mut g = rng(seed);
        let bm = uniform(rows, r, &mut g);
        let m = uniform(r, cols - r, &mut g);
        let mut perm: Vec<usize> = (0..cols).collect();
        perm.shuffle(&mut g);
        // C = [I, M]·Pᵀ: column perm[j] of C is column j of [I, M].
        let mut c = Mat::<f64>::zeros(r, cols);
        for j in 0..cols {
            for i in 0..r {
                c[(i, perm[j])] = if j < r { f64::from(u8::from(i == j)) } else { m[(i, j - r)] };
            }
        }
        // A = [B, B·M]·Pᵀ, formed so that A·Z is zero up to the rounding of B·M.
        let bmm = &bm * &m;
        let a = Mat::from_fn(rows, cols, |i, jp| {
            let j = perm.iter().position(|&q| q == jp).unwrap();
            if j < r { bm[(i, j)] } else { bmm[(i, j - r)] }
        });
        // Z = P·[−M; I].
        let z = Mat::from_fn(cols, cols - r, |ip, l| {
            let i = perm.iter().position(|&q| q == ip).unwrap();
            if i < r { -m[(i, l)] } else { f64::from(u8::from(i - r == l)) }
        });

        let b = uniform(rows, 1, &mut g);
        let (p, info) = pinv(a.as_ref(), Tolerance::Default).unwrap();
        prop_assert_eq!(info.rank, r);
        let x = &p * &b;
        let n = rows.max(cols) as f64;
        let k = kappa(&info);
        let xn = col_norm(x.as_ref());
        let bn = col_norm(b.as_ref());

        // (i) orthogonal to the null space.
        let pb = fro(p.as_ref()) * bn;
        for l in 0..cols - r {
            let zl = z.as_ref().subcols(l, 1);
            let d = dot(zl, x.as_ref()).abs();
            prop_assert!(d <= C * n * EPS * k * col_norm(zl) * pb, "zᵀx = {d:e}");
        }
        // (ii) normal equations.
        let an = fro(a.as_ref());
        let ne = col_norm((a.transpose() * (&a * &x - &b)).as_ref());
        prop_assert!(ne <= C * n * EPS * k * an * (an * xn + bn), "Aᵀ(Ax − b) = {ne:e}");
        // (iii) closed form.
        let y = (bm.transpose() * &bm).llt(Side::Lower).unwrap().solve(bm.transpose() * &b);
        let x_ref = c.transpose() * (&c * c.transpose()).llt(Side::Lower).unwrap().solve(&y);
        let kb = cond(bm.as_ref());
        let kc = cond(c.as_ref());
        let err = col_norm((&x - &x_ref).as_ref());
        let sigma_r = info.sigma_last_kept.unwrap();
        prop_assert!(err <= C * n * EPS * (kb * kb + kc * kc) * k * (xn + bn / sigma_r), "closed form: {err:e}");
    }

    /// Exact power-of-two scaling: (2^k·A)⁺ = 2^-k·A⁺ and the same rank,
    /// including scales that take faer's SVD outside its safe range.
    #[test]
    fn power_of_two_scaling((rows, cols, r, seed, _, _) in shape_rank_seed(), k in -900i32..=900) {
        let mut g = rng(seed);
        let a = low_rank(rows, cols, r, &mut g);
        let c = 2f64.powi(k);
        let ac = Mat::from_fn(rows, cols, |i, j| a[(i, j)] * c);
        let (p, info) = pinv(a.as_ref(), Tolerance::Default).unwrap();
        let (pc, info_c) = pinv(ac.as_ref(), Tolerance::Default).unwrap();
        prop_assert_eq!(info.rank, r);
        prop_assert_eq!(info_c.rank, r);
        let bound = C * rows.max(cols) as f64 * EPS * kappa(&info);
        let err = fro((&pc * c - &p).as_ref());
        prop_assert!(err <= bound * fro(p.as_ref()), "{err:e}");
    }

    /// An owned workspace reused over a sequence of shapes and ranks gives
    /// the same answers as fresh scratch.
    #[test]
    fn owned_workspace_reuse(seed in any::<u64>()) {
        let mut g = rng(seed);
        let mut ws = Pinv::new(20, 20, Par::Seq);
        for _ in 0..8 {
            let rows = g.random_range(0..=30);
            let cols = g.random_range(0..=30);
            let r = g.random_range(0..=rows.min(cols));
            let a = low_rank(rows, cols, r, &mut g);
            let (p, info) = ws.pinv(a.as_ref(), Tolerance::Default).unwrap();
            let mut q = Mat::<f64>::zeros(cols, rows);
            let mut buf = MemBuffer::new(pinv_scratch(rows, cols, Par::Seq));
            let info_q = pinv_into(q.as_mut(), a.as_ref(), Tolerance::Default, Par::Seq, MemStack::new(&mut buf)).unwrap();
            prop_assert_eq!(&info, &info_q);
            prop_assert_eq!(&p, &q);
            prop_assert_eq!(info.rank, r);
        }
    }
}

/// σ_1/σ_min of a full-rank matrix.
fn cond(a: MatRef<'_, f64>) -> f64 {
    let s = singular_values(a).unwrap();
    s[0] / s[s.len() - 1]
}

/// One `MemStack` sized once for every shape up to 12×12, reused for many
/// `pinv_into` calls of varying shape into outputs pre-filled with NaN: each
/// result must be fully overwritten and identical to a fresh-scratch call.
#[test]
fn pinv_into_with_reused_stack() {
    let par = Par::Seq;
    let max = 12;
    let req = StackReq::any_of(
        &(0..=max)
            .flat_map(|m| (0..=max).map(move |n| pinv_scratch(m, n, par)))
            .collect::<Vec<_>>(),
    );
    let mut buf = MemBuffer::new(req);
    let stack = MemStack::new(&mut buf);
    let mut g = rng(7);
    for call in 0..300 {
        let rows = g.random_range(0..=max);
        let cols = g.random_range(0..=max);
        let r = g.random_range(0..=rows.min(cols));
        let a = scaled(
            &low_rank(rows, cols, r, &mut g),
            g.random_range(-200..=200),
            call % 2 == 0,
            &mut g,
        );
        let mut out = Mat::from_fn(cols, rows, |_, _| f64::NAN);
        let info = pinv_into(out.as_mut(), a.as_ref(), Tolerance::Default, par, stack).unwrap();
        assert_eq!(info.rank, r, "call {call}");

        let mut fresh_out = Mat::<f64>::zeros(cols, rows);
        let mut fresh = MemBuffer::new(pinv_scratch(rows, cols, par));
        let fresh_info = pinv_into(
            fresh_out.as_mut(),
            a.as_ref(),
            Tolerance::Default,
            par,
            MemStack::new(&mut fresh),
        )
        .unwrap();
        assert_eq!(info, fresh_info, "call {call}");
        assert_eq!(out, fresh_out, "call {call}");
    }
}
