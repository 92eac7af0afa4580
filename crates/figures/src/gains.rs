//! Figure 1 of the paper: every entry of K^i_1(T) and L^i_1(T) against the horizon T, one row
//! of two charts per player.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axes::{
    chart, draw_curve, frame, horizon_span, panel, Axis, CurveStyle, DrawError, Framing, Span,
};
use crate::legend::{self, Entry, Swatch};
use crate::marks::{check_horizons, check_players, must_values, HorizonMarks};
use crate::notation::{gain_k, gain_l, WindowLayout};
use crate::render::{render, Draw, Figure, Panel};
use crate::style::{truncate_chars, Style, DARK, DASHES, GREY, MAX_NAME_CHARS, PALETTE};
use crate::{FigureError, FigureOptions};

/// The gains of one player along the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerGains {
    /// The player's name (titles the row; long names are cut with an ellipsis).
    pub name: String,
    /// `k[h]` is K^i_1(T) at `T = horizons[h]`: m_i rows of `window.len()` entries, in the
    /// order of U₀(t). Entries that are not finite leave a gap in their curve.
    pub k: Vec<Vec<Vec<f64>>>,
    /// `l[h]` is L^i_1(T) at `T = horizons[h]`: m_i entries.
    pub l: Vec<Vec<f64>>,
}

/// The input of [`gains`].
#[derive(Debug, Clone, PartialEq)]
pub struct GainsData {
    /// Horizons T, strictly ascending.
    pub horizons: Vec<usize>,
    /// The layout of U₀(t), which names the entries of K (see [`WindowLayout`]).
    pub window: WindowLayout,
    /// One per player, in order (player i is the i-th; `window.inputs[i]` is its m_i).
    pub players: Vec<PlayerGains>,
    /// The horizon Algorithm 2 selects, marked with a dashed line.
    pub selected_horizon: Option<usize>,
    /// The horizon from which the gains stay settled, marked with a dotted line.
    pub settled_horizon: Option<usize>,
}

/// How far beyond the gains from the first marked horizon on the frame reaches for earlier
/// values: ten times their magnitude (transients are shown, blow-ups are not).
const REACH: f64 = 10.0;

/// Draws Figure 1: for each player a row with K^i_1(T) (every entry, coloured by the entry of
/// U₀(t) it multiplies; a player with several inputs has one dash pattern per row of K^i) and
/// L^i_1(T), against T; the selected and the settled horizon marked in every chart; one legend
/// and the notation of the entries under the charts.
///
/// Default size 640 × (150 + 230 N) px for N players.
pub fn gains(data: &GainsData, opts: &FigureOptions) -> Result<Figure, FigureError> {
    validate(data)?;
    render(data, opts)
}

fn validate(d: &GainsData) -> Result<(), FigureError> {
    let bad = |m: String| FigureError::data("gains", m);
    check_horizons("gains", &d.horizons)?;
    let n = d.horizons.len();
    check_players(
        "gains",
        n,
        d.players.iter().map(|p| (p.name.as_str(), p.k.len())),
    )?;
    check_players(
        "gains",
        n,
        d.players.iter().map(|p| (p.name.as_str(), p.l.len())),
    )?;
    if d.players.len() != d.window.inputs.len() {
        return Err(bad(format!(
            "{} players but the window layout has inputs for {}",
            d.players.len(),
            d.window.inputs.len()
        )));
    }
    let cols = d.window.len();
    for (i, (p, &m)) in d.players.iter().zip(&d.window.inputs).enumerate() {
        let who = || {
            format!(
                "player {} ({})",
                i + 1,
                truncate_chars(&p.name, MAX_NAME_CHARS)
            )
        };
        for (h, (k, l)) in p.k.iter().zip(&p.l).enumerate() {
            if k.len() != m || l.len() != m || k.iter().any(|row| row.len() != cols) {
                return Err(bad(format!(
                    "{}: at T = {}, K must be {m} × {cols} and L {m} entries (m_i = {m}, T_ini (m + p) = {cols})",
                    who(),
                    d.horizons[h]
                )));
            }
        }
    }
    Ok(())
}

/// One curve of a chart: (row, column) of the entry, and its values along the horizons.
type Curve = ((usize, usize), Vec<Option<f64>>);

/// The curve of entry (r, c) of a player's K: coloured by c, dashed by r.
fn k_style(r: usize, c: usize) -> (RGBColor, crate::style::Dash) {
    (
        PALETTE[c % PALETTE.len()],
        DASHES[(r + c / PALETTE.len()) % DASHES.len()],
    )
}

impl Draw for GainsData {
    const NAME: &'static str = "gains";

    fn default_height(&self) -> u32 {
        150 + 230 * self.players.len() as u32
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        st: &Style,
    ) -> Result<Vec<Panel>, DrawError<DB>> {
        let d = self;
        let marks = HorizonMarks::new(d.selected_horizon, d.settled_horizon);
        let labels = d.window.labels();
        let max_m = d.window.inputs.iter().copied().max().unwrap_or(1);
        // Curves of all players: (K charts, L charts), each a list of (style, values).
        let series = |i: usize| {
            let p = &d.players[i];
            let m = d.window.inputs[i];
            let k: Vec<Curve> = (0..m)
                .flat_map(|r| (0..labels.len()).map(move |c| (r, c)))
                .map(|(r, c)| {
                    let v = p.k.iter().map(|k| Some(k[r][c]).filter(|v| v.is_finite()));
                    ((r, c), v.collect())
                })
                .collect();
            let l: Vec<Curve> = (0..m)
                .map(|r| {
                    let v = p.l.iter().map(|l| Some(l[r]).filter(|v| v.is_finite()));
                    ((r, 0), v.collect())
                })
                .collect();
            (k, l)
        };
        let all: Vec<_> = (0..d.players.len()).map(series).collect();
        let x_span = horizon_span(d.horizons.iter().copied().chain(marks.horizons()));
        let framing = Framing {
            reach: REACH,
            no_clip: st.opts.no_clip,
            log: false,
        };
        let frames: Vec<(Span, Span)> = all
            .iter()
            .map(|(k, l)| {
                let span = |s: &[Curve]| {
                    let values: Vec<Vec<Option<f64>>> = s.iter().map(|(_, v)| v.clone()).collect();
                    let flat: Vec<f64> = values.iter().flatten().flatten().copied().collect();
                    frame(&flat, &must_values(&d.horizons, &values, &marks), framing)
                };
                (span(k), span(l))
            })
            .collect();
        let off_frame = all.iter().zip(&frames).any(|((k, l), (fk, fl))| {
            let out = |s: &[Curve], f: &Span| {
                s.iter()
                    .flat_map(|(_, v)| v)
                    .flatten()
                    .any(|v| !f.contains(*v))
            };
            out(k, fk) || out(l, fl)
        });

        // The legend: the entries of U₀(t), the rows of K when a player has several inputs,
        // the horizons, and the off-frame marker.
        let entries: Vec<Entry> = labels
            .iter()
            .enumerate()
            .map(|(c, label)| {
                let (color, dash) = k_style(0, c);
                Entry::new(
                    Swatch::Line {
                        color,
                        dash,
                        dot: false,
                    },
                    label.clone(),
                )
            })
            .collect();
        let mut rows = Vec::new();
        if max_m > 1 {
            for r in 0..max_m {
                rows.push(Entry::new(
                    Swatch::Line {
                        color: GREY,
                        dash: DASHES[r % DASHES.len()],
                        dot: false,
                    },
                    format!("row {} of Kⁱ₁, Lⁱ₁", r + 1),
                ));
            }
        }
        let mut marked = marks.entries();
        if off_frame {
            marked.push(Entry::new(Swatch::OffScale(GREY), "beyond the frame"));
        }
        let notes = [d.window.notation()];
        let area = legend::below(root, st, &[entries, rows, marked], &notes)?;

        let rows = area.split_evenly((d.players.len(), 1));
        let mut panels = Vec::new();
        let dots = d.horizons.len() <= 25;
        for (i, row) in rows.iter().enumerate() {
            let (w, _) = row.dim_in_pixel();
            let name = truncate_chars(&d.players[i].name, MAX_NAME_CHARS);
            let inner = legend::titled(row, st, &name)?;
            let (left, right) = inner.split_horizontally((w as f64 * 0.6).round() as i32);
            let last = i + 1 == d.players.len();
            let (k, l) = &all[i];
            for (j, (part, curves, name, span)) in [
                (&left, k, gain_k(i + 1), frames[i].0),
                (&right, l, gain_l(i + 1), frames[i].1),
            ]
            .into_iter()
            .enumerate()
            {
                let x = Axis::integer(x_span, if j == 0 { 6 } else { 4 });
                let y = Axis::linear(span, 5);
                let tags = if i == 0 && j == 0 {
                    marks.tags()
                } else {
                    Vec::new()
                };
                let mut c = chart(part, st, x, y, last.then_some("horizon T"), &name, &tags)?;
                let markers = marks.draw(&mut c, st, span)?;
                let mut off = 0;
                for ((r, col), values) in curves {
                    let (color, dash) = if j == 0 {
                        k_style(*r, *col)
                    } else {
                        (DARK, DASHES[r % DASHES.len()])
                    };
                    let points: Vec<(f64, Option<f64>)> = d
                        .horizons
                        .iter()
                        .zip(values)
                        .map(|(&t, &v)| (t as f64, v))
                        .collect();
                    off += draw_curve(
                        &mut c,
                        st,
                        &points,
                        span,
                        CurveStyle {
                            color,
                            dash,
                            dots,
                            width: 1.8,
                        },
                    )?;
                }
                panels.push(panel(&c, name, (x_span, span, false), off, markers));
            }
        }
        Ok(panels)
    }
}
