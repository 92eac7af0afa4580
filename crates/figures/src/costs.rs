//! Figure 2 of the paper: each player's closed-loop cost J̃^i(T) against the horizon T, with
//! the known game's cost J^i(x₁).

use std::collections::BTreeSet;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axes::{
    chart, draw_line, draw_player_curves, frame, horizon_span, panel, Axis, DrawError, Framing,
    Span,
};
use crate::legend::{self, Entry, Swatch};
use crate::marks::{check_horizons, check_players, must_values, HorizonMarks};
use crate::notation::{cost_known, cost_tilde};
use crate::render::{render, Draw, Figure, Panel};
use crate::style::{truncate_chars, Style, GREY, MAX_NAME_CHARS, PALETTE, RED};
use crate::{FigureError, FigureOptions, Scale};

/// One player's closed-loop costs along the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerCosts {
    /// The player's name (in the legend; long names are cut with an ellipsis).
    pub name: String,
    /// J̃^i(T) at each horizon; `None` where it is not finite.
    pub cost: Vec<Option<f64>>,
    /// J^i(x₁) of the known game, drawn as a dashed line.
    pub known_cost: Option<f64>,
}

/// The input of [`costs`].
#[derive(Debug, Clone, PartialEq)]
pub struct CostsData {
    /// Horizons T, strictly ascending.
    pub horizons: Vec<usize>,
    /// One per player, in order.
    pub players: Vec<PlayerCosts>,
    /// Whether the closed loop diverges at each horizon (spectral radius ≥ 1): such horizons
    /// are shaded and crossed, their costs not drawn.
    pub divergent: Vec<bool>,
    /// The horizon Algorithm 2 selects.
    pub selected_horizon: Option<usize>,
    /// The horizon from which the gains stay settled.
    pub settled_horizon: Option<usize>,
}

/// How far beyond the values that must be seen the frame reaches: three times their
/// magnitude on a linear axis, three decades on a log axis.
const REACH: f64 = 3.0;
/// [`Scale::Auto`] chooses a log axis when the framed values span more than this factor.
const AUTO_LOG_RATIO: f64 = 20.0;

/// Draws Figure 2: J̃^i(T) of every player against T (dots and a line; gaps where not
/// finite), J^i(x₁) dashed in the same colour, divergent horizons shaded, and the selected and
/// the settled horizon marked.
///
/// The frame always holds the costs from the first marked horizon on (so the selected
/// horizon's cost is never hidden) and the known costs; earlier costs within the reach are
/// taken in, the others drawn as triangles at the frame's edge (all of them with
/// [`FigureOptions::no_clip`]). The y scale follows [`FigureOptions::cost_scale`].
///
/// Default size 640 × 420 px.
pub fn costs(data: &CostsData, opts: &FigureOptions) -> Result<Figure, FigureError> {
    check_horizons("costs", &data.horizons)?;
    if data.divergent.len() != data.horizons.len() {
        return Err(FigureError::data(
            "costs",
            format!(
                "{} divergence flags for {} horizons",
                data.divergent.len(),
                data.horizons.len()
            ),
        ));
    }
    let players = data.players.iter().map(|p| (p.name.as_str(), p.cost.len()));
    check_players("costs", data.horizons.len(), players)?;
    render(data, opts)
}

impl CostsData {
    /// The costs drawn: finite, at horizons that do not diverge.
    fn values(&self) -> Vec<Vec<Option<f64>>> {
        self.players
            .iter()
            .map(|p| {
                p.cost
                    .iter()
                    .zip(&self.divergent)
                    .map(|(c, &d)| c.filter(|v| v.is_finite() && !d))
                    .collect()
            })
            .collect()
    }

    fn known(&self) -> Vec<f64> {
        self.players
            .iter()
            .filter_map(|p| p.known_cost.filter(|k| k.is_finite()))
            .collect()
    }

    /// Whether the y axis is log10, and its frame (in exponents when log).
    fn frame(
        &self,
        values: &[Vec<Option<f64>>],
        marks: &HorizonMarks,
        opts: &FigureOptions,
    ) -> (bool, Span) {
        let mut must = must_values(&self.horizons, values, marks);
        must.extend(self.known());
        let all: Vec<f64> = values.iter().flatten().flatten().copied().collect();
        let linear = Framing {
            reach: REACH,
            no_clip: opts.no_clip,
            log: false,
        };
        let log = match opts.cost_scale {
            Scale::Linear => false,
            Scale::Log => true,
            Scale::Auto => {
                let span = frame(&all, &must, linear);
                let framed: Vec<f64> = all
                    .iter()
                    .chain(&must)
                    .copied()
                    .filter(|v| span.contains(*v))
                    .collect();
                let lo = framed.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = framed.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                lo > 0.0 && hi / lo > AUTO_LOG_RATIO
            }
        };
        if !log {
            return (false, frame(&all, &must, linear));
        }
        let logs =
            |v: &[f64]| -> Vec<f64> { v.iter().filter(|&&x| x > 0.0).map(|x| x.log10()).collect() };
        (
            true,
            frame(
                &logs(&all),
                &logs(&must),
                Framing {
                    log: true,
                    ..linear
                },
            ),
        )
    }
}

impl Draw for CostsData {
    const NAME: &'static str = "costs";

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        st: &Style,
    ) -> Result<Vec<Panel>, DrawError<DB>> {
        let d = self;
        let marks = HorizonMarks::new(d.selected_horizon, d.settled_horizon);
        let values = self.values();
        let (log, y) = self.frame(&values, &marks, &st.opts);
        let to_axis = |v: f64| -> Option<f64> {
            if log {
                (v > 0.0).then(|| v.log10())
            } else {
                Some(v)
            }
        };
        let x = horizon_span(d.horizons.iter().copied().chain(marks.horizons()));
        let divergent: BTreeSet<usize> = d
            .horizons
            .iter()
            .zip(&d.divergent)
            .filter(|(_, &dv)| dv)
            .map(|(&t, _)| t)
            .collect();
        let non_finite = d.players.iter().any(|p| {
            p.cost
                .iter()
                .zip(&d.divergent)
                .any(|(c, &dv)| !dv && !c.is_some_and(f64::is_finite))
        });
        // On a log axis a cost ≤ 0 has no place: it is drawn at the bottom edge.
        let points: Vec<Vec<Option<f64>>> = values
            .iter()
            .map(|s| {
                s.iter()
                    .map(|v| v.map(|v| to_axis(v).unwrap_or(f64::NEG_INFINITY)))
                    .collect()
            })
            .collect();
        let off_frame = points.iter().flatten().flatten().any(|&v| !y.contains(v));

        let mut groups = Vec::new();
        for (i, p) in d.players.iter().enumerate() {
            let mut entries = Vec::new();
            let color = PALETTE[i % PALETTE.len()];
            let name = truncate_chars(&p.name, MAX_NAME_CHARS);
            entries.push(Entry::new(
                Swatch::Line {
                    color,
                    dash: None,
                    dot: true,
                },
                format!("{} {name}", cost_tilde(i + 1)),
            ));
            if p.known_cost.is_some_and(f64::is_finite) {
                entries.push(Entry::new(
                    Swatch::Line {
                        color,
                        dash: Some((7.0, 4.0)),
                        dot: false,
                    },
                    format!("{} known game", cost_known(i + 1)),
                ));
            }
            groups.push(entries);
        }
        let mut entries = marks.entries();
        if !divergent.is_empty() {
            entries.push(Entry::new(Swatch::Divergent, "divergent"));
        }
        if non_finite {
            entries.push(Entry::new(Swatch::Hollow(GREY), "not finite"));
        }
        if off_frame {
            entries.push(Entry::new(Swatch::OffScale(GREY), "beyond the frame"));
        }
        groups.push(entries);
        let area = legend::below(root, st, &groups, &[])?;

        let y_axis = if log {
            Axis::log(y, 8)
        } else {
            Axis::linear(y, 6)
        };
        let y_desc = if log {
            "closed-loop cost (log scale)"
        } else {
            "closed-loop cost"
        };
        let mut c = chart(
            &area,
            st,
            Axis::integer(x, 10),
            y_axis,
            Some("horizon T"),
            y_desc,
            &marks.tags(),
        )?;
        for &t in &divergent {
            let t = t as f64;
            c.draw_series(std::iter::once(Rectangle::new(
                [(t - 0.5, y.lo), (t + 0.5, y.hi)],
                RED.mix(0.10).filled(),
            )))?;
        }
        for (i, p) in d.players.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            if let Some(k) = p.known_cost.filter(|k| k.is_finite()).and_then(to_axis) {
                if y.contains(k) {
                    let dash = Some((7.0, 4.0));
                    draw_line(&mut c, st, (x.lo, k), (x.hi, k), color, 1.6, dash)?;
                }
            }
        }
        let markers = marks.draw(&mut c, st, y)?;
        let off = draw_player_curves(&mut c, st, &d.horizons, &points, y)?;
        for (i, p) in d.players.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            for ((&t, cost), &dv) in d.horizons.iter().zip(&p.cost).zip(&d.divergent) {
                if !dv && !cost.is_some_and(f64::is_finite) {
                    c.draw_series(std::iter::once(
                        EmptyElement::at((t as f64, y.hi))
                            + Circle::new((0, st.px(22.0)), st.upx(3.5), st.stroke(color, 1.6)),
                    ))?;
                }
            }
        }
        for &t in &divergent {
            c.draw_series(std::iter::once(
                EmptyElement::at((t as f64, y.hi))
                    + Cross::new((0, st.px(8.0)), st.upx(4.5), st.stroke(RED, 1.8)),
            ))?;
        }
        Ok(vec![panel(&c, "J̃(T)", (x, y, log), off, markers)])
    }
}
