//! The infinite-horizon regret of a stationary profile on known affine dynamics.

use ddgame_game::{Costs, Objective, Player, Reference};
use ddgame_oracle::{infinite_horizon, Dynamics, InfiniteOptions, Offsets, OracleError};
use faer::{Col, ColRef, Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::evaluate::{constant_offsets, profile_value};
use crate::VerifyError;

/// One player's certificate: the profile's cost, the best response's, and the difference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Regret {
    /// J^i of the profile; `null` when it is unbounded.
    pub cost: Option<f64>,
    /// The smallest J^i player i can reach with the others' strategies fixed; `null` when
    /// unbounded.
    pub best_response: Option<f64>,
    /// cost − best_response (≥ 0 up to rounding); `null` when either is unbounded.
    pub regret: Option<f64>,
    /// regret / |cost| (the ε of an ε-Nash equilibrium relative to what is at stake).
    pub relative: Option<f64>,
    /// True when the profile's cost is unbounded while a best response keeps it finite: the
    /// profile is no ε-Nash equilibrium for any ε.
    pub unbounded: bool,
}

impl Regret {
    pub(crate) fn new(cost: Option<f64>, best_response: Option<f64>) -> Regret {
        let regret = cost.zip(best_response).map(|(c, b)| c - b);
        Regret {
            cost,
            best_response,
            regret,
            relative: regret
                .zip(cost)
                .map(|(r, c)| r / c.abs().max(f64::MIN_POSITIVE)),
            unbounded: cost.is_none() && best_response.is_some(),
        }
    }
}

/// Each player's regret of the stationary profile u = K ξ + L on `sys` from ξ_1, with the
/// players' discounted infinite-horizon costs (constant references and offsets).
///
/// The profile's value comes from [`profile_value`]; player i's best response from the
/// known-dynamics recursion on the one-player game the others' strategies leave:
/// ξ_{t+1} = (A + B_{−i}K_{−i})ξ + B_i u_i + (c + B_{−i}L_{−i}), with the output and the others'
/// inputs as the costed output ỹ = [(C + D_{−i}K_{−i})ξ + D_i u_i + e + D_{−i}L_{−i}; K_{−i}ξ + L_{−i}],
/// Q̃ = blockdiag(Q^i, R^{ij} for j ≠ i), R̃ = R^{ii}, reference [l^i; 0]. The best response is a
/// full-information deviation (it may use all of ξ), the strongest one.
pub fn infinite_regret(
    sys: Dynamics<'_>,
    costs: Costs<'_>,
    k: MatRef<'_, f64>,
    l: ColRef<'_, f64>,
    xi1: ColRef<'_, f64>,
) -> Result<Vec<Regret>, VerifyError> {
    let (n, m) = (sys.a.nrows(), costs.m());
    if k.shape() != (m, n) || l.nrows() != m || xi1.nrows() != n || sys.b.shape() != (n, m) {
        return Err(VerifyError::Dimensions(format!(
            "profile K {:?}, L {} and ξ_1 {} do not fit m = {m}, n = {n}",
            k.shape(),
            l.nrows(),
            xi1.nrows()
        )));
    }
    if let Some(i) = costs.varying_reference() {
        return Err(VerifyError::Dimensions(format!(
            "players[{i}].reference varies with the stage; the infinite-horizon game needs a constant reference"
        )));
    }
    (0..costs.players.len())
        .map(|i| {
            let cost = profile_value(sys, costs, i, k, l).at(xi1);
            let best = best_response(sys, costs, i, k, l, xi1)?;
            Ok(Regret::new(cost, best))
        })
        .collect()
}

/// Player i's best-response value from ξ_1 (`None`: unbounded).
fn best_response(
    sys: Dynamics<'_>,
    costs: Costs<'_>,
    i: usize,
    k: MatRef<'_, f64>,
    l: ColRef<'_, f64>,
    xi1: ColRef<'_, f64>,
) -> Result<Option<f64>, VerifyError> {
    let pl = &costs.players[i];
    let offsets = costs.input_offsets();
    let (n, m, p) = (sys.a.nrows(), costs.m(), sys.c.nrows());
    let own = offsets[i]..offsets[i] + pl.inputs;
    let others: Vec<usize> = (0..m).filter(|r| !own.contains(r)).collect();
    let mo = others.len();
    let (c, e) = constant_offsets(sys);
    // The others' columns of B and D, and their rows of K and L.
    let b_o = Mat::from_fn(n, mo, |r, j| sys.b[(r, others[j])]);
    let d_o = Mat::from_fn(p, mo, |r, j| sys.d[(r, others[j])]);
    let k_o = Mat::from_fn(mo, n, |r, j| k[(others[r], j)]);
    let l_o = Col::from_fn(mo, |r| l[others[r]]);
    let a_i = sys.a + &b_o * &k_o;
    let b_i = sys.b.get(.., own.clone()).to_owned();
    let c_y = sys.c + &d_o * &k_o;
    let c_t = Mat::from_fn(
        p + mo,
        n,
        |r, j| if r < p { c_y[(r, j)] } else { k_o[(r - p, j)] },
    );
    let d_t = Mat::from_fn(p + mo, pl.inputs, |r, j| {
        if r < p {
            sys.d[(r, own.start + j)]
        } else {
            0.0
        }
    });
    let state_offset = &c + &b_o * &l_o;
    let e_y = &e + &d_o * &l_o;
    let output_offset = Col::from_fn(p + mo, |r| if r < p { e_y[r] } else { l_o[r - p] });
    let mut q = Mat::<f64>::zeros(p + mo, p + mo);
    q.get_mut(..p, ..p).copy_from(&pl.q);
    let mut at = p;
    for (j, rij) in pl.r.iter().enumerate() {
        if j == i {
            continue;
        }
        let mj = rij.nrows();
        q.get_mut(at..at + mj, at..at + mj).copy_from(rij);
        at += mj;
    }
    let lref = pl.reference.constant().expect("checked constant");
    let reference = Col::from_fn(p + mo, |r| if r < p { lref[r] } else { 0.0 });
    let player = Player {
        name: pl.name.clone(),
        inputs: pl.inputs,
        q,
        r: vec![pl.r[i].clone()],
        discount: pl.discount,
        reference: Reference::Constant(reference),
        objective: Objective::Minimize,
    };
    let players = [player];
    let dyns = Dynamics {
        a: a_i.as_ref(),
        b: b_i.as_ref(),
        c: c_t.as_ref(),
        d: d_t.as_ref(),
        offsets: Some(Offsets {
            state: state_offset.as_mat(),
            output: output_offset.as_mat(),
        }),
    };
    let opts = InfiniteOptions {
        tol: 1e-13,
        max_iter: 1_000_000,
        ..Default::default()
    };
    match infinite_horizon(dyns, Costs { players: &players }, Some(xi1), opts) {
        Ok(r) => Ok(r.cost.and_then(|c| c[0])),
        Err(OracleError::Diverged(_)) => Ok(None),
        Err(OracleError::NotConvex { at, .. }) => Err(VerifyError::NotConvex { player: i, at }),
        Err(source) => Err(VerifyError::BestResponse { player: i, source }),
    }
}
