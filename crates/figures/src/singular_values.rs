//! The singular values of the block Hankel matrix H_L at one probed depth, around the rank
//! cut that decides the order.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::axes::{
    chart, draw_level, draw_marker, draw_spectrum, fmt_num, frame_px, panel, shown_values, Axis,
    DrawError, LogFrame, Side, Span, Tag,
};
use crate::legend::{self, Entry, Swatch};
use crate::notation::sub;
use crate::render::{render, Draw, Figure, Panel};
use crate::style::{Role, Style, DARK, DROPPED, EXPECTED, GREY, KEPT, RED};
use crate::{FigureError, FigureOptions};

/// The rank of H_L at one depth, as the rank test decided it.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    /// L, the depth (block rows) of H_L.
    pub depth: usize,
    /// Its singular values, non-increasing.
    pub singular_values: Vec<f64>,
    /// The numerical rank: how many singular values are kept.
    pub rank: usize,
    /// Singular values at or below this count as zero.
    pub threshold: f64,
    /// mL + n, the rank the order predicts, when known.
    pub expected_rank: Option<usize>,
}

/// The input of [`singular_values`].
#[derive(Debug, Clone, PartialEq)]
pub struct SingularValuesData {
    /// Every probed depth (any order).
    pub probes: Vec<Probe>,
    /// The lag the probes found.
    pub lag: usize,
    /// The depth to draw; `None` for the default, [`default_depth`].
    pub depth: Option<usize>,
}

/// The depth drawn by default: lag + 1 when probed — the shallow probe that decides the
/// order, where rank H_L − mL has settled at n — else the deepest probe no deeper, else the
/// shallowest.
pub fn default_depth(probes: &[Probe], lag: usize) -> Option<usize> {
    let target = lag + 1;
    probes
        .iter()
        .map(|p| p.depth)
        .filter(|&d| d <= target)
        .max()
        .or_else(|| probes.iter().map(|p| p.depth).min())
}

impl SingularValuesData {
    /// The probe drawn: at `depth` when given (an error naming the probed depths when there
    /// is none there), else at [`default_depth`].
    pub fn chosen(&self) -> Result<&Probe, FigureError> {
        let depth = match self.depth {
            Some(d) => d,
            None => default_depth(&self.probes, self.lag)
                .ok_or_else(|| FigureError::data("singular values", "no probes"))?,
        };
        self.probes
            .iter()
            .find(|p| p.depth == depth)
            .ok_or_else(|| {
                let mut probed: Vec<usize> = self.probes.iter().map(|p| p.depth).collect();
                probed.sort_unstable();
                let probed: Vec<String> = probed.iter().map(ToString::to_string).collect();
                FigureError::data(
                    "singular values",
                    format!(
                        "no probe at depth L = {depth}; probed depths: {}",
                        probed.join(", ")
                    ),
                )
            })
    }
}

/// Draws the singular values σₖ of H_L at the chosen depth (log scale): kept ones and dropped
/// ones in two colours, zeros and subnormals at a floor; the threshold as a horizontal line,
/// the rank cut r as a vertical line, the expected rank mL + n as a second line when it
/// differs (one label "r = mL + n" when it does not), and the gap σᵣ/σᵣ₊₁ as a bracket beside
/// the cut with its value written out. With more than 400 values only the first
/// max(2r, r + 100) are drawn.
///
/// Default size 640 × 420 px.
pub fn singular_values(
    data: &SingularValuesData,
    opts: &FigureOptions,
) -> Result<Figure, FigureError> {
    let probe = data.chosen()?;
    if probe.singular_values.iter().any(|s| s.is_nan()) {
        return Err(FigureError::data(
            "singular values",
            format!("a singular value of H_{} is NaN", probe.depth),
        ));
    }
    let default = data.depth.is_none();
    render(
        &SingularValues {
            probe,
            lag: data.lag,
            default,
        },
        opts,
    )
}

struct SingularValues<'a> {
    probe: &'a Probe,
    lag: usize,
    default: bool,
}

impl SingularValues<'_> {
    /// How many leading values to draw.
    fn shown(&self) -> usize {
        let r = self.probe.rank.max(self.probe.expected_rank.unwrap_or(0));
        shown_values(self.probe.singular_values.len(), r)
    }
}

impl Draw for SingularValues<'_> {
    const NAME: &'static str = "singular values";

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        st: &Style,
    ) -> Result<Vec<Panel>, DrawError<DB>> {
        let p = self.probe;
        let n = p.singular_values.len();
        let shown = self.shown();
        let sigma = &p.singular_values[..shown];
        let rank = p.rank.min(n);
        let threshold = (p.threshold.is_finite() && p.threshold > 0.0).then_some(p.threshold);
        let lf = LogFrame::new(sigma, &threshold.into_iter().collect::<Vec<_>>());
        let y = lf.span;
        let x = Span {
            lo: 0.5,
            hi: shown.max(1) as f64 + 0.5,
        };

        // The title: which matrix, and why this depth.
        let why = if !self.default {
            String::new()
        } else if p.depth == self.lag + 1 {
            " = lag + 1".into()
        } else if p.depth < self.lag + 1 {
            format!(" < lag + 1 = {}", self.lag + 1)
        } else {
            String::new()
        };
        let mut title = format!(
            "singular values of H{} (depth L = {}{why})",
            sub(&p.depth.to_string()),
            p.depth
        );
        if shown < n {
            title.push_str(&format!(", first {shown} of {n}"));
        }
        let area = legend::titled(root, st, &title)?;

        let mut entries = Vec::new();
        if rank > 0 && shown > 0 {
            entries.push(Entry::new(Swatch::Dot(KEPT), format!("kept, k ≤ {rank}")));
        }
        if shown > rank {
            entries.push(Entry::new(Swatch::Dot(DROPPED), "dropped"));
        }
        if let Some(f) = lf.floor {
            entries.push(Entry::new(
                Swatch::Floor(GREY),
                format!("zero or subnormal, at {}", crate::axes::log_label(f, true)),
            ));
        }
        let mut lines = Vec::new();
        if let Some(t) = threshold {
            lines.push(Entry::new(
                Swatch::Horizontal {
                    color: RED,
                    dash: Some((7.0, 4.0)),
                },
                format!("threshold {}", fmt_num(t)),
            ));
        }
        let expected = p.expected_rank;
        let same = expected == Some(rank);
        lines.push(Entry::new(
            Swatch::Vertical {
                color: DARK,
                dash: Some((7.0, 4.0)),
            },
            if same {
                format!("rank r = {rank} = mL + n (expected)")
            } else {
                format!("rank r = {rank}")
            },
        ));
        if let Some(e) = expected.filter(|_| !same) {
            lines.push(Entry::new(
                Swatch::Vertical {
                    color: EXPECTED,
                    dash: Some((2.0, 3.0)),
                },
                format!("expected mL + n = {e}"),
            ));
        }
        let area = legend::below(&area, st, &[entries, lines], &[])?;

        // Tags over the frame: the cut, and the expected rank on the other side when apart.
        let cut_x = rank as f64 + 0.5;
        let mut tags = vec![Tag {
            x: cut_x,
            text: if same {
                format!("r = {rank} = mL + n")
            } else {
                format!("r = {rank}")
            },
            color: DARK,
            side: Side::Left,
        }];
        if let Some(e) = expected.filter(|_| !same) {
            tags.push(Tag {
                x: e as f64 + 0.5,
                text: format!("mL + n = {e}"),
                color: EXPECTED,
                side: if e > rank { Side::Right } else { Side::Left },
            });
            if e < rank {
                tags[0].side = Side::Right;
            }
        }
        let decades = (y.hi - y.lo).round() as usize;
        let mut c = chart(
            &area,
            st,
            Axis::integer(x, 12),
            Axis::log(y, (decades + 1).clamp(2, 9)),
            Some("index k"),
            "singular value σₖ",
            &tags,
        )?;

        let mut markers = Vec::new();
        if let Some(t) = threshold {
            draw_level(&mut c, st, x, t.log10())?;
        }
        if let Some(e) = expected.filter(|&e| !same && e <= shown) {
            let label = format!("expected mL + n = {e}");
            let ex = e as f64 + 0.5;
            markers.push(draw_marker(
                &mut c,
                st,
                ex,
                y,
                EXPECTED,
                2.0,
                Some((2.0, 3.0)),
                label,
            )?);
        }
        if rank <= shown {
            let label = format!("rank r = {rank}");
            markers.push(draw_marker(
                &mut c,
                st,
                cut_x,
                y,
                DARK,
                1.6,
                Some((7.0, 4.0)),
                label,
            )?);
        }
        // The gap: a bracket just right of the cut from σ_r to σ_(r+1), and its ratio.
        if rank >= 1 && rank < shown {
            let (a, b) = (sigma[rank - 1], sigma[rank]);
            let (ya, yb) = (lf.at(a), lf.at(b));
            let (px, pa) = c.backend_coord(&(cut_x, ya));
            let (_, pb) = c.backend_coord(&(cut_x, yb));
            let bx = px + st.px(7.0);
            let cap = st.px(4.0);
            let plot = c.plotting_area().strip_coord_spec();
            let (left, top, right, _) = frame_px(&c);
            let style = st.stroke(RED, 1.6);
            for pts in [
                vec![(bx, pa), (bx, pb)],
                vec![(bx - cap, pa), (bx + cap, pa)],
                vec![(bx - cap, pb), (bx + cap, pb)],
            ] {
                plot.draw(&PathElement::new(
                    pts.into_iter()
                        .map(|(x, y)| (x - left, y - top))
                        .collect::<Vec<_>>(),
                    style,
                ))?;
            }
            let ratio = if normal_ratio(a, b) {
                fmt_num(a / b)
            } else {
                "∞".into()
            };
            let label = format!(
                "gap σ{}/σ{} = {ratio}",
                sub(&rank.to_string()),
                sub(&(rank + 1).to_string())
            );
            let lw = st.width(&label, Role::Note);
            let mid = (pa + pb) / 2;
            let (tx, h) = if bx + cap + st.px(4.0) + lw < right {
                (bx + cap + st.px(4.0), HPos::Left)
            } else {
                (px - st.px(6.0), HPos::Right)
            };
            plot.draw(&Text::new(
                label,
                (tx - left, mid - top),
                st.text_color(Role::Note, RED)
                    .pos(Pos::new(h, VPos::Center)),
            ))?;
        }
        draw_spectrum(&mut c, st, sigma, &lf, rank, (KEPT, DROPPED))?;
        Ok(vec![panel(&c, "σₖ", (x, y, true), 0, markers)])
    }
}

fn normal_ratio(a: f64, b: f64) -> bool {
    crate::axes::normal(b) && (a / b).is_finite()
}
