//! The regret of a profile in the T-stage game on the data-driven predictors.

use ddgame_game::Costs;
use ddgame_hankel::Predictors;
use faer::{Col, ColRef, Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::evaluate::positive_definite;
use crate::infinite::Regret;
use crate::VerifyError;

/// K_t and L_t of one stage, all players stacked: u_t = K_t U_{t−1} + L_t.
#[derive(Clone, Debug, PartialEq)]
pub struct StageStrategy {
    /// K_t, m × d_{t−1}.
    pub k: Mat<f64>,
    /// L_t, m entries.
    pub l: Col<f64>,
}

impl StageStrategy {
    /// A stage from its gains as lists of rows (the layout of `solve`'s `stages`); `None` when
    /// the rows differ in length or L has another number of entries.
    pub fn from_rows(k: &[Vec<f64>], l: &[f64]) -> Option<StageStrategy> {
        let cols = k.first().map_or(0, Vec::len);
        (k.iter().all(|r| r.len() == cols) && l.len() == k.len()).then(|| StageStrategy {
            k: Mat::from_fn(k.len(), cols, |i, j| k[i][j]),
            l: Col::from_fn(l.len(), |i| l[i]),
        })
    }
}

/// The certificate of a T-stage profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FiniteRegret {
    /// T.
    pub horizon: usize,
    /// Each player's cost of the profile, best response and regret over the whole game, from
    /// the initial window.
    pub players: Vec<Regret>,
    /// `stages[t − 1][i]`: player i's regret in the subgame from stage t on, at the history
    /// U_{t−1} the profile plays into (every subgame of a feedback Nash equilibrium has
    /// regret 0).
    pub stages: Vec<Vec<f64>>,
}

/// The value ½ sᵀPs + Sᵀs + w of one player on histories of one length.
struct Value {
    p: Mat<f64>,
    s: Col<f64>,
    w: f64,
}

impl Value {
    fn zero(d: usize) -> Value {
        Value {
            p: Mat::zeros(d, d),
            s: Col::zeros(d),
            w: 0.0,
        }
    }

    fn at(&self, x: ColRef<'_, f64>) -> f64 {
        0.5 * (x.transpose() * &self.p * x) + self.s.transpose() * x + self.w
    }
}

/// Each player's regret of the profile `stages` (t = 1..T) in the T-stage game on `pred`'s
/// predictors, from the window `z0` = col(u_ini, y_ini).
///
/// The game's state is the history U_{t−1} (d_{t−1} entries); U_t = col(U_{t−1}, u_t) and
/// y_t = G_t U_t. Player i's cost-to-go from stage t, with the others playing the profile, is
/// V_t(U_{t−1}) = min over u^i_t of Z_t(U_t), Z_t(U_t) = ½U_tᵀH U_t + hᵀU_t + c with
/// H = G_tᵀQ^iG_t + R̂^i + δ_iP_{t+1}, h = −G_tᵀQ^il^i_t + δ_iS_{t+1}, c = ½l^iᵀQ^il^i + δ_iw_{t+1}
/// (R̂^i: blockdiag(R^{i1}, …, R^{iN}) on the u_t block). With u_t = K̂U_{t−1} + L̂ (the others'
/// rows of K_t, L_t, and for player i either the profile's rows — the value of the profile —
/// or the minimizer −H_{ii}^{-1}(H_{i,:}[I; K̂] , H_{i,u}L̂ + h_i) — the best response), the
/// value is P_t = H_11 + H_12K̂ + K̂ᵀH_21 + K̂ᵀH_22K̂, S_t = h_1 + K̂ᵀh_2 + (H_12 + K̂ᵀH_22)L̂,
/// w_t = c + h_2ᵀL̂ + ½L̂ᵀH_22L̂ (the blocks split at d_{t−1}), as in design notes §2.
///
/// Cost per player: O(T·d²·(m + p)) with d = d_{T−1}; memory: four d_T × d_T matrices.
pub fn finite_regret(
    pred: &Predictors,
    costs: Costs<'_>,
    stages: &[StageStrategy],
    z0: ColRef<'_, f64>,
) -> Result<FiniteRegret, VerifyError> {
    let horizon = stages.len();
    let (m, d0) = (pred.m(), pred.window_len());
    let d = |t: usize| d0 + (t - 1) * m;
    if horizon == 0 || horizon > pred.t_max() {
        return Err(VerifyError::Dimensions(format!(
            "the profile has {horizon} stages; the predictors serve 1 to {}",
            pred.t_max()
        )));
    }
    if z0.nrows() != d0 || costs.m() != m {
        return Err(VerifyError::Dimensions(format!(
            "the window has {} entries and the players {} inputs; the predictors need {d0} and {m}",
            z0.nrows(),
            costs.m()
        )));
    }
    for (t, st) in stages.iter().enumerate() {
        if st.k.shape() != (m, d(t + 1)) || st.l.nrows() != m {
            return Err(VerifyError::Dimensions(format!(
                "stage {}: K is {:?} and L has {} entries, expected {m} × {} and {m}",
                t + 1,
                st.k.shape(),
                st.l.nrows(),
                d(t + 1)
            )));
        }
    }
    if let Some((player, covered)) = costs.short_reference(horizon) {
        return Err(VerifyError::Dimensions(format!(
            "players[{player}].reference covers {covered} stages; the profile has {horizon}"
        )));
    }
    // The history the profile plays: U_T = col(z0, u_1, …, u_T); U_{t−1} is its first d_t.
    let mut history = Col::<f64>::zeros(d(horizon + 1));
    history.get_mut(..d0).copy_from(z0);
    for (t, st) in stages.iter().enumerate() {
        let dt = d(t + 1);
        let u = &st.k * history.get(..dt) + &st.l;
        history.get_mut(dt..dt + m).copy_from(&u);
    }
    let offsets = costs.input_offsets();
    let mut players = Vec::with_capacity(costs.players.len());
    let mut per_stage = vec![vec![0.0; costs.players.len()]; horizon];
    for (i, pl) in costs.players.iter().enumerate() {
        let own = offsets[i]..offsets[i] + pl.inputs;
        let (mut profile, mut best) = (Value::zero(d(horizon + 1)), Value::zero(d(horizon + 1)));
        for t in (1..=horizon).rev() {
            let (dp, dt) = (d(t), d(t + 1));
            let st = &stages[t - 1];
            let g = pred.g(t);
            let lref = pl.reference.at(t).expect("checked");
            let qg = &pl.q * g;
            let gqg = g.transpose() * &qg;
            let gql = g.transpose() * (&pl.q * lref);
            let lql = 0.5 * (lref.transpose() * &pl.q * lref);
            let mut rhat = Mat::<f64>::zeros(m, m);
            for (j, rij) in pl.r.iter().enumerate() {
                let o = offsets[j];
                rhat.get_mut(o..o + rij.nrows(), o..o + rij.nrows())
                    .copy_from(rij);
            }
            let stage_terms = |next: &Value| {
                let mut h = &gqg + faer::Scale(pl.discount) * &next.p;
                let mut uu = h.get_mut(dp..dt, dp..dt);
                uu += &rhat;
                let hv = faer::Scale(pl.discount) * &next.s - &gql;
                (h, hv, lql + pl.discount * next.w)
            };
            // The profile's own value.
            let (h, hv, c) = stage_terms(&profile);
            profile = close(&h, &hv, c, dp, st.k.as_ref(), st.l.as_ref());
            // The best response: player i's rows by minimization.
            let (h, hv, c) = stage_terms(&best);
            let hii = h.get(dp + own.start..dp + own.end, dp + own.start..dp + own.end);
            if !positive_definite(hii) {
                return Err(VerifyError::NotConvex {
                    player: i,
                    at: format!("at stage t = {t}"),
                });
            }
            let mut k_hat = st.k.clone();
            let mut l_hat = st.l.clone();
            k_hat.get_mut(own.clone(), ..).fill(0.0);
            l_hat.get_mut(own.clone()).fill(0.0);
            let h_iu = h.get(dp + own.start..dp + own.end, dp..dt);
            let rhs_k = h.get(dp + own.start..dp + own.end, ..dp) + h_iu * &k_hat;
            let rhs_l = h_iu * &l_hat + hv.get(dp + own.start..dp + own.end);
            let llt = hii
                .llt(faer::Side::Lower)
                .expect("checked positive definite");
            let kb = -faer::linalg::solvers::Solve::solve(&llt, &rhs_k);
            let lb = -faer::linalg::solvers::Solve::solve(&llt, rhs_l.as_mat());
            k_hat.get_mut(own.clone(), ..).copy_from(&kb);
            l_hat.get_mut(own.clone()).copy_from(lb.col(0));
            best = close(&h, &hv, c, dp, k_hat.as_ref(), l_hat.as_ref());
            let at = history.get(..dp);
            per_stage[t - 1][i] = profile.at(at) - best.at(at);
        }
        let cost = profile.at(z0);
        let br = best.at(z0);
        players.push(Regret::new(
            cost.is_finite().then_some(cost),
            br.is_finite().then_some(br),
        ));
    }
    Ok(FiniteRegret {
        horizon,
        players,
        stages: per_stage,
    })
}

/// The value on U_{t−1} of Z(U_t) = ½U_tᵀHU_t + hᵀU_t + c with u_t = K U_{t−1} + L.
fn close(
    h: &Mat<f64>,
    hv: &Col<f64>,
    c: f64,
    dp: usize,
    k: MatRef<'_, f64>,
    l: ColRef<'_, f64>,
) -> Value {
    let h11 = h.get(..dp, ..dp);
    let h12 = h.get(..dp, dp..);
    let h22 = h.get(dp.., dp..);
    let (h1, h2) = (hv.get(..dp), hv.get(dp..));
    let h12k = h12 * k;
    let kh22 = k.transpose() * h22;
    let p = h11 + &h12k + h12k.transpose() + &kh22 * k;
    let p = faer::Scale(0.5) * (&p + p.transpose());
    let s = h1 + k.transpose() * h2 + (h12 + &kh22) * l;
    let w = c + h2.transpose() * l + 0.5 * (l.transpose() * h22 * l);
    Value { p, s, w }
}
