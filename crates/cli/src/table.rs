//! `--format csv`: the gains and costs of `solve` and `sweep` as one table, one row per stage
//! (or horizon) and player input, for a spreadsheet or `pandas.read_csv`.
//!
//! The gain columns are named after the entry of the past window U₀(t) they multiply, as the
//! figures name them, in ASCII: `K_u1[-1]` is player 1's input at time −1, `K_u2.1[0]` input 1
//! of player 2 at time 0 (when players have several), `K_y2[0]` output 2 at time 0 (`K_y[0]`
//! with one output); times run 1 − T_ini … 0, 0 the latest sample, and `solve`'s later stages
//! add the inputs played since, `K_u1[1]` …. A non-finite or unbounded number is an empty cell.

use ddgame_engine::{SolveDoc, SweepDoc};
use ddgame_game::Game;

use crate::error::CliError;
use crate::output::terminal_safe;

/// A header and its rows, every cell already text.
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// The table as CSV bytes (RFC 4180 quoting where a cell needs it).
    pub fn to_csv(&self) -> Result<Vec<u8>, CliError> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let fail = |e: csv::Error| CliError::input(format!("cannot write the table: {e}"));
        w.write_record(&self.header).map_err(fail)?;
        for row in &self.rows {
            w.write_record(row).map_err(fail)?;
        }
        w.into_inner()
            .map_err(|e| CliError::input(format!("cannot write the table: {e}")))
    }
}

/// The names of every player's inputs at time `k`.
fn input_columns(game: &Game, k: i64, out: &mut Vec<String>) {
    for (i, pl) in game.players.iter().enumerate() {
        for r in 0..pl.inputs {
            out.push(match pl.inputs {
                1 => format!("K_u{}[{k}]", i + 1),
                _ => format!("K_u{}.{}[{k}]", i + 1, r + 1),
            });
        }
    }
}

/// The names of the entries of U₀(t), in its order (inputs oldest first, then outputs).
fn window_columns(game: &Game) -> Vec<String> {
    let p = game.p();
    let times: Vec<i64> = (0..game.t_ini)
        .map(|j| j as i64 + 1 - game.t_ini as i64)
        .collect();
    let mut out = Vec::new();
    for &k in &times {
        input_columns(game, k, &mut out);
    }
    for &k in &times {
        for l in 0..p {
            out.push(match p {
                1 => format!("K_y[{k}]"),
                _ => format!("K_y{}[{k}]", l + 1),
            });
        }
    }
    out
}

/// Each input row of u: (player index, the player's name, its input number from 1).
fn input_rows(game: &Game) -> Vec<(usize, String, usize)> {
    game.players
        .iter()
        .enumerate()
        .flat_map(|(i, pl)| {
            let name = terminal_safe(&pl.name).into_owned();
            (1..=pl.inputs).map(move |r| (i, name.clone(), r))
        })
        .collect()
}

/// A number in its shortest form that reads back exactly; empty when not finite.
fn number(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        String::new()
    }
}

fn optional(x: Option<f64>) -> String {
    x.map_or_else(String::new, number)
}

/// Algorithm 1's gains: one row per stage t and player input, with the player's cost J^{i*}.
/// K_t acts on col(u_ini, y_ini, u_1, …, u_{t−1}), so the columns of the inputs u_1 … u_{T−1}
/// follow the window's, empty where a stage does not reach them.
pub fn solve_table(game: &Game, doc: &SolveDoc) -> Table {
    let mut header = vec!["stage".into(), "player".into(), "input".into()];
    header.extend(window_columns(game));
    for s in 1..doc.horizon {
        input_columns(game, s as i64, &mut header);
    }
    let gains = header.len() - 3;
    header.extend(["L".into(), "cost".into()]);
    let inputs = input_rows(game);
    let mut rows = Vec::new();
    for st in &doc.stages {
        for (row, &(i, ref name, r)) in inputs.iter().enumerate() {
            let mut cells = vec![st.stage.to_string(), name.clone(), r.to_string()];
            cells.extend(st.k[row].iter().map(|&x| number(x)));
            cells.resize(3 + gains, String::new());
            cells.push(number(st.l[row]));
            cells.push(number(doc.cost[i]));
            rows.push(cells);
        }
    }
    Table { header, rows }
}

/// Algorithm 2's first-stage gains K^i_1(T), L^i_1(T): one row per horizon T and player input,
/// with the closed-loop cost J̃^i(T) on the predictors and, when the file gives the system, the
/// cost and ε-Nash gap on the true system (empty cells where a cost is unbounded).
pub fn sweep_table(game: &Game, doc: &SweepDoc) -> Table {
    let mut header = vec!["horizon".into(), "player".into(), "input".into()];
    header.extend(window_columns(game));
    header.extend(["L".into(), "cost".into()]);
    let truth = doc.true_system.as_ref();
    if truth.is_some() {
        header.extend(["true_cost".into(), "true_gap".into()]);
    }
    let inputs = input_rows(game);
    let mut rows = Vec::new();
    for (t, h) in doc.horizons.iter().enumerate() {
        for (row, &(i, ref name, r)) in inputs.iter().enumerate() {
            let mut cells = vec![h.horizon.to_string(), name.clone(), r.to_string()];
            cells.extend(h.k1[row].iter().map(|&x| number(x)));
            cells.push(number(h.l1[row]));
            cells.push(optional(h.closed_loop_cost[i]));
            if let Some(ts) = truth {
                cells.push(optional(ts.horizons[t].cost[i]));
                cells.push(optional(ts.horizons[t].regret[i]));
            }
            rows.push(cells);
        }
    }
    Table { header, rows }
}
