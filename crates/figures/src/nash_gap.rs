//! The ε-Nash gap against the horizon T: how much each player could gain by deviating alone
//! from the receding-horizon strategies.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axes::{
    chart, draw_floor_mark, draw_level, draw_player_curves, fmt_num, horizon_span, log_label,
    normal, panel, Axis, DrawError, LogFrame,
};
use crate::legend::{self, Entry, Swatch};
use crate::marks::{check_horizons, check_players, HorizonMarks};
use crate::notation::sup;
use crate::render::{render, Draw, Figure, Panel};
use crate::style::{truncate_chars, Style, GREY, MAX_NAME_CHARS, PALETTE, RED};
use crate::{FigureError, FigureOptions};

/// One player's ε-Nash gap (regret) along the horizons.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerGap {
    /// The player's name (in the legend; long names are cut with an ellipsis).
    pub name: String,
    /// εⁱ(T) ≥ 0 at each horizon; `None` (or NaN) where it was not computed, drawn as a gap.
    /// A value of 0 (or a rounding error below 0) is drawn at the floor of the log axis.
    pub gap: Vec<Option<f64>>,
}

/// The input of [`nash_gap`].
#[derive(Debug, Clone, PartialEq)]
pub struct NashGapData {
    /// Horizons T, strictly ascending.
    pub horizons: Vec<usize>,
    /// One per player, in order.
    pub players: Vec<PlayerGap>,
    /// A tolerance drawn as a horizontal line (e.g. the ε a certificate asks for).
    pub tolerance: Option<f64>,
    /// The horizon Algorithm 2 selects.
    pub selected_horizon: Option<usize>,
    /// The horizon from which the gains stay settled.
    pub settled_horizon: Option<usize>,
}

/// Draws εⁱ(T) of every player against T on a log axis, one curve per player; zeros at a
/// floor a decade below the smallest positive gap (hollow triangles, noted in the legend),
/// missing values as gaps, the tolerance as a red dashed line, and the selected and the
/// settled horizon marked.
///
/// Default size 640 × 420 px.
pub fn nash_gap(data: &NashGapData, opts: &FigureOptions) -> Result<Figure, FigureError> {
    check_horizons("ε-Nash gap", &data.horizons)?;
    let players = data.players.iter().map(|p| (p.name.as_str(), p.gap.len()));
    check_players("ε-Nash gap", data.horizons.len(), players)?;
    render(data, opts)
}

impl Draw for NashGapData {
    const NAME: &'static str = "ε-Nash gap";

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        st: &Style,
    ) -> Result<Vec<Panel>, DrawError<DB>> {
        let d = self;
        let marks = HorizonMarks::new(d.selected_horizon, d.settled_horizon);
        // Present values; NaN counts as missing, anything ≤ 0 (or subnormal) goes to the floor.
        let values: Vec<Vec<Option<f64>>> = d
            .players
            .iter()
            .map(|p| p.gap.iter().map(|g| g.filter(|v| !v.is_nan())).collect())
            .collect();
        let flat: Vec<f64> = values
            .iter()
            .flatten()
            .flatten()
            .map(|&v| if v.is_infinite() { f64::NAN } else { v })
            .filter(|v| !v.is_nan())
            .collect();
        let tol = d.tolerance.filter(|&t| normal(t));
        let lf = LogFrame::new(&flat, &tol.into_iter().collect::<Vec<_>>());
        let y = lf.span;
        let x = horizon_span(d.horizons.iter().copied().chain(marks.horizons()));
        let floored = values
            .iter()
            .flatten()
            .flatten()
            .any(|&v| !normal(v) && v.is_finite());

        let mut players = Vec::new();
        for (i, p) in d.players.iter().enumerate() {
            players.push(Entry::new(
                Swatch::Line {
                    color: PALETTE[i % PALETTE.len()],
                    dash: None,
                    dot: true,
                },
                format!(
                    "ε{}(T) {}",
                    sup(&(i + 1).to_string()),
                    truncate_chars(&p.name, MAX_NAME_CHARS)
                ),
            ));
        }
        let mut other = marks.entries();
        if let Some(t) = tol {
            other.push(Entry::new(
                Swatch::Horizontal {
                    color: RED,
                    dash: Some((7.0, 4.0)),
                },
                format!("tolerance {}", fmt_num(t)),
            ));
        }
        if let Some(f) = lf.floor.filter(|_| floored) {
            other.push(Entry::new(
                Swatch::Floor(GREY),
                format!("0, drawn at {}", log_label(f, true)),
            ));
        }
        let area = legend::below(root, st, &[players, other], &[])?;
        let decades = (y.hi - y.lo).round() as usize;
        let mut c = chart(
            &area,
            st,
            Axis::integer(x, 10),
            Axis::log(y, (decades + 1).clamp(2, 9)),
            Some("horizon T"),
            "ε-Nash gap (log scale)",
            &marks.tags(),
        )?;
        if let Some(t) = tol {
            draw_level(&mut c, st, x, t.log10())?;
        }
        let markers = marks.draw(&mut c, st, y)?;
        // Gaps where there is no logarithm; zeros get a mark at the floor instead.
        let logs: Vec<Vec<Option<f64>>> = values
            .iter()
            .map(|v| {
                v.iter()
                    .map(|g| g.filter(|&g| normal(g)).map(f64::log10))
                    .collect()
            })
            .collect();
        let off = draw_player_curves(&mut c, st, &d.horizons, &logs, y)?;
        for (i, v) in values.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            for (&t, g) in d.horizons.iter().zip(v) {
                if g.is_some_and(|g| !normal(g) && g.is_finite()) {
                    draw_floor_mark(&mut c, st, (t as f64, lf.at(0.0)), color)?;
                }
            }
        }
        Ok(vec![panel(&c, "ε(T)", (x, y, true), off, markers)])
    }
}
