//! The rules of the game definition (interface.md), each broken rule an error naming the field.

use faer::{MatRef, Side};

use crate::{Exogenous, Future, Game, GameError, Objective, Player, Reference};

/// Relative tolerance of the symmetry test: |a_ij − a_ji| ≤ SYMMETRY_TOL · max(1, max|a|).
pub const SYMMETRY_TOL: f64 = 1e-10;

fn inv(field: impl Into<String>, message: impl Into<String>) -> GameError {
    GameError::invalid(field, message)
}

/// The number of outputs p, and the field it was read from (named when a size disagrees).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Outputs<'a> {
    pub p: usize,
    pub from: &'a str,
}

pub(crate) fn validate(g: &Game) -> Result<(), GameError> {
    if g.data.is_empty() {
        return Err(inv("data", "at least one offline trajectory is needed"));
    }
    // The record says how many outputs there are; every weight is judged against it.
    let outputs = Outputs {
        p: g.data[0].y.ncols(),
        from: "data[0].y",
    };
    players(g.t_ini, &g.players, outputs)?;
    let p = outputs.p;
    let sizes: Vec<usize> = g.players.iter().map(|pl| pl.inputs).collect();
    // Each m_i is the order of an R^{ii} held in memory (checked above): the sum cannot overflow.
    let m: usize = sizes.iter().sum();
    for (s, w) in g.data.iter().enumerate() {
        let f = |name: &str| format!("data[{s}].{name}");
        if w.u.ncols() != m {
            return Err(inv(
                f("u"),
                format!(
                    "rows have {} entries, expected m = Σ inputs = {m}",
                    w.u.ncols()
                ),
            ));
        }
        if w.y.ncols() != p {
            return Err(inv(
                f("y"),
                format!(
                    "rows have {} entries, expected p = {p} (as data[0].y)",
                    w.y.ncols()
                ),
            ));
        }
        if w.u.nrows() != w.y.nrows() {
            return Err(inv(
                format!("data[{s}]"),
                format!("u has {} rows but y has {}", w.u.nrows(), w.y.nrows()),
            ));
        }
        if w.u.nrows() == 0 {
            return Err(inv(f("u"), "trajectory is empty"));
        }
        finite(&f("u"), w.u.as_ref())?;
        finite(&f("y"), w.y.as_ref())?;
    }
    let ini = &g.initial;
    if ini.u.nrows() != g.t_ini {
        return Err(inv(
            "initial.u",
            format!("has {} rows, expected t_ini = {}", ini.u.nrows(), g.t_ini),
        ));
    }
    if ini.y.nrows() != g.t_ini {
        return Err(inv(
            "initial.y",
            format!("has {} rows, expected t_ini = {}", ini.y.nrows(), g.t_ini),
        ));
    }
    if ini.u.ncols() != m {
        return Err(inv(
            "initial.u",
            format!("rows have {} entries, expected m = {m}", ini.u.ncols()),
        ));
    }
    if ini.y.ncols() != p {
        return Err(inv(
            "initial.y",
            format!("rows have {} entries, expected p = {p}", ini.y.ncols()),
        ));
    }
    finite("initial.u", ini.u.as_ref())?;
    finite("initial.y", ini.y.as_ref())?;
    if let Some(sys) = &g.system {
        let n = sys.a.nrows();
        square("system.a", sys.a.as_ref(), n)?;
        dims("system.b", sys.b.as_ref(), n, m)?;
        dims("system.c", sys.c.as_ref(), p, n)?;
        dims("system.d", sys.d.as_ref(), p, m)?;
        for (name, mat) in [("a", &sys.a), ("b", &sys.b), ("c", &sys.c), ("d", &sys.d)] {
            finite(&format!("system.{name}"), mat.as_ref())?;
        }
        if let Some(x1) = &sys.x1 {
            if x1.nrows() != n {
                return Err(inv(
                    "system.x1",
                    format!(
                        "has {} entries, expected n = {n} (the size of A)",
                        x1.nrows()
                    ),
                ));
            }
            if !x1.iter().all(|x| x.is_finite()) {
                return Err(inv("system.x1", "contains a non-finite number"));
            }
        }
    }
    Ok(())
}

/// The rules of T_ini and of the players alone (costs, discounts, references), which need no
/// data. [`ProblemFile::into_game`](crate::problem::ProblemFile::into_game) checks them before it
/// sizes any data matrix by m = Σ m_i: an `inputs` count is trusted only once R^{ii} of that
/// order has been read, so an empty `u` cannot stand for a matrix of absurd width.
pub(crate) fn players(
    t_ini: usize,
    players: &[Player],
    outputs: Outputs<'_>,
) -> Result<(), GameError> {
    if t_ini < 1 {
        return Err(inv("t_ini", "must be at least 1"));
    }
    if players.is_empty() {
        return Err(inv("players", "at least one player is needed"));
    }
    let n_players = players.len();
    let Outputs { p, from } = outputs;
    if p == 0 {
        return Err(inv(from, "has no outputs; Q^i is p × p with p ≥ 1 outputs"));
    }
    let sizes: Vec<usize> = players.iter().map(|pl| pl.inputs).collect();
    for (i, pl) in players.iter().enumerate() {
        let f = |name: &str| format!("players[{i}].{name}");
        if pl.inputs == 0 {
            return Err(inv(f("inputs"), "must be at least 1"));
        }
        if pl.q.nrows() != p || pl.q.ncols() != p {
            return Err(inv(
                f("q"),
                format!(
                    "is {}×{}, expected p × p = {p}×{p}: {from} has p = {p} outputs",
                    pl.q.nrows(),
                    pl.q.ncols()
                ),
            ));
        }
        finite(&f("q"), pl.q.as_ref())?;
        // Q^i may be indefinite: what an equilibrium needs is that each player's stage problem
        // is strictly convex in their own input, which the solvers test stage by stage.
        symmetric(&f("q"), pl.q.as_ref())?;
        if pl.r.len() != n_players {
            return Err(inv(
                f("r"),
                format!(
                    "has {} matrices, expected one per player ({n_players})",
                    pl.r.len()
                ),
            ));
        }
        for (j, rij) in pl.r.iter().enumerate() {
            let field = format!("players[{i}].r[{j}]");
            square(&field, rij.as_ref(), sizes[j])?;
            finite(&field, rij.as_ref())?;
            symmetric(&field, rij.as_ref())?;
        }
        // In the minimization convention (a maximizer's weights negated), R^ii ≻ 0 is the
        // condition on the player's own input weight at the last stage.
        if pl.r[i].llt(Side::Lower).is_err() {
            return Err(inv(
                format!("players[{i}].r[{i}]"),
                match pl.objective {
                    Objective::Minimize => "R^ii must be positive definite",
                    Objective::Maximize => {
                        "R^ii must be negative definite for a maximizer (its own input must cost payoff)"
                    }
                },
            ));
        }
        if !(pl.discount > 0.0 && pl.discount <= 1.0) {
            return Err(inv(
                f("discount"),
                format!("is {}, must satisfy 0 < discount ≤ 1", pl.discount),
            ));
        }
        match &pl.reference {
            Reference::Constant(l) => {
                if l.nrows() != p {
                    return Err(inv(
                        f("reference"),
                        format!("has {} entries, expected p = {p}", l.nrows()),
                    ));
                }
                if !l.iter().all(|x| x.is_finite()) {
                    return Err(inv(f("reference"), "contains a non-finite number"));
                }
            }
            Reference::PerStage(l) => {
                if l.ncols() == 0 {
                    return Err(inv(
                        f("reference"),
                        "a per-stage reference needs at least one stage",
                    ));
                }
                if l.nrows() != p {
                    return Err(inv(
                        f("reference"),
                        format!("stages have {} entries, expected p = {p}", l.nrows()),
                    ));
                }
                finite(&f("reference"), l.as_ref())?;
            }
        }
    }
    Ok(())
}

/// The rules of the exogenous signals, against the game's trajectories and T_ini: a record per
/// trajectory of its length and m_w columns, T_ini initial rows, a future of m_w entries per
/// step, every value finite, and the constant channel of an affine game equal to 1 throughout.
pub(crate) fn exogenous(g: &Game, x: &Exogenous) -> Result<(), GameError> {
    let mw = x.channels();
    if mw == 0 {
        return Err(inv(
            "exogenous",
            "declares no signal: name at least one in \"signals\", or set \"affine\": true",
        ));
    }
    if x.records.len() != g.data.len() {
        return Err(inv(
            "exogenous",
            format!(
                "{} records for {} trajectories; every data entry needs its \"w\"",
                x.records.len(),
                g.data.len()
            ),
        ));
    }
    let constant = x.affine.then_some(mw - 1);
    let ones = |field: &str, a: MatRef<'_, f64>| -> Result<(), GameError> {
        match constant {
            Some(c) if (0..a.nrows()).any(|r| a[(r, c)] != 1.0) => Err(inv(
                field,
                format!("channel {c} is the constant of an affine game and must be 1 throughout"),
            )),
            _ => Ok(()),
        }
    };
    for (s, (w, traj)) in x.records.iter().zip(&g.data).enumerate() {
        let f = format!("data[{s}].w");
        dims(&f, w.as_ref(), traj.len(), mw)?;
        finite(&f, w.as_ref())?;
        ones(&f, w.as_ref())?;
    }
    dims("initial.w", x.initial.as_ref(), g.t_ini, mw)?;
    finite("initial.w", x.initial.as_ref())?;
    ones("initial.w", x.initial.as_ref())?;
    let field = "exogenous.future";
    match &x.future {
        Future::Constant(w) => {
            if w.nrows() != mw {
                return Err(inv(
                    field,
                    format!("has {} entries, expected m_w = {mw}", w.nrows()),
                ));
            }
            finite(field, w.as_ref().as_mat())?;
            ones(field, w.as_ref().as_mat().transpose())?;
        }
        Future::PerStep(w) => {
            if w.ncols() == 0 {
                return Err(inv(field, "a per-step future needs at least one step"));
            }
            if w.nrows() != mw {
                return Err(inv(
                    field,
                    format!("steps have {} entries, expected m_w = {mw}", w.nrows()),
                ));
            }
            finite(field, w.as_ref())?;
            ones(field, w.transpose())?;
        }
    }
    Ok(())
}

fn square(field: &str, a: MatRef<'_, f64>, n: usize) -> Result<(), GameError> {
    dims(field, a, n, n)
}

fn dims(field: &str, a: MatRef<'_, f64>, rows: usize, cols: usize) -> Result<(), GameError> {
    if a.nrows() != rows || a.ncols() != cols {
        return Err(GameError::invalid(
            field,
            format!("is {}×{}, expected {rows}×{cols}", a.nrows(), a.ncols()),
        ));
    }
    Ok(())
}

fn finite(field: &str, a: MatRef<'_, f64>) -> Result<(), GameError> {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if !a[(i, j)].is_finite() {
                return Err(GameError::invalid(
                    field,
                    format!("entry [{i}][{j}] is not a finite number"),
                ));
            }
        }
    }
    Ok(())
}

fn symmetric(field: &str, a: MatRef<'_, f64>) -> Result<(), GameError> {
    let tol = SYMMETRY_TOL * a.norm_max().max(1.0);
    for i in 0..a.nrows() {
        for j in 0..i {
            if (a[(i, j)] - a[(j, i)]).abs() > tol {
                return Err(GameError::invalid(
                    field,
                    format!(
                        "is not symmetric: entry [{i}][{j}] = {} but [{j}][{i}] = {}",
                        a[(i, j)],
                        a[(j, i)]
                    ),
                ));
            }
        }
    }
    Ok(())
}
