//! Noise diagnostics: the singular values of the input-projected output Hankel matrix with
//! the noise edge and the chosen order, and the estimated noise level of each output.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::axes::{
    chart, draw_level, draw_marker, draw_spectrum, fmt_num, frame, frame_px, log_label, normal,
    panel, shown_values, Axis, DrawError, Framing, LogFrame, Side, Span, Tag,
};
use crate::legend::{self, Entry, Swatch};
use crate::render::{render, Draw, Figure, Panel};
use crate::style::{Role, Style, DARK, DROPPED, GREY, KEPT, PALETTE, RED};
use crate::{FigureError, FigureOptions};

/// The input of [`noise`].
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseData {
    /// Singular values of the input-projected output Hankel matrix, non-increasing.
    pub singular_values: Vec<f64>,
    /// Its depth L, for the title.
    pub depth: Option<usize>,
    /// The noise edge: singular values at or below it are taken for noise.
    pub noise_edge: Option<f64>,
    /// The order n chosen: the cut is drawn between σₙ and σₙ₊₁.
    pub order: Option<usize>,
    /// The estimated noise level of each output (y₁, y₂, …); `None` where not estimated.
    pub noise_levels: Vec<Option<f64>>,
}

/// Draws the noise diagnostics: on the left the singular values (log scale; those above the
/// order in one colour, the rest in another, zeros at a floor), the noise edge as a red
/// dashed line and the order as a vertical line; on the right a bar per output with its
/// estimated noise level written on it (omitted when no level is given).
///
/// Default size 640 × 420 px.
pub fn noise(data: &NoiseData, opts: &FigureOptions) -> Result<Figure, FigureError> {
    if data.singular_values.iter().any(|s| s.is_nan()) {
        return Err(FigureError::data("noise", "a singular value is NaN"));
    }
    if data
        .noise_levels
        .iter()
        .flatten()
        .any(|v| !v.is_finite() || *v < 0.0)
    {
        return Err(FigureError::data(
            "noise",
            "noise levels must be finite and ≥ 0 (None where not estimated)",
        ));
    }
    render(data, opts)
}

impl Draw for NoiseData {
    const NAME: &'static str = "noise";

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        st: &Style,
    ) -> Result<Vec<Panel>, DrawError<DB>> {
        let d = self;
        let n = d.singular_values.len();
        let shown = shown_values(n, d.order.unwrap_or(0));
        let sigma = &d.singular_values[..shown];
        let edge = d.noise_edge.filter(|&e| normal(e));
        let lf = LogFrame::new(sigma, &edge.into_iter().collect::<Vec<_>>());
        let y = lf.span;
        let x = Span {
            lo: 0.5,
            hi: shown.max(1) as f64 + 0.5,
        };
        let order = d.order.map(|o| o.min(n));

        let title = match d.depth {
            Some(l) => format!("noise diagnostics: input-projected output Hankel matrix, L = {l}"),
            None => "noise diagnostics: input-projected output Hankel matrix".into(),
        };
        let area = legend::titled(root, st, &title)?;

        let split = order.unwrap_or(shown);
        let mut entries = Vec::new();
        if split > 0 && shown > 0 {
            entries.push(Entry::new(Swatch::Dot(KEPT), "signal"));
        }
        if shown > split {
            entries.push(Entry::new(Swatch::Dot(DROPPED), "noise"));
        }
        if let Some(f) = lf.floor {
            entries.push(Entry::new(
                Swatch::Floor(GREY),
                format!("zero, at {}", log_label(f, true)),
            ));
        }
        if let Some(e) = edge {
            entries.push(Entry::new(
                Swatch::Horizontal {
                    color: RED,
                    dash: Some((7.0, 4.0)),
                },
                format!("noise edge {}", fmt_num(e)),
            ));
        }
        let levels_given = d.noise_levels.iter().any(Option::is_some);
        let notes = if levels_given || d.noise_levels.is_empty() {
            Vec::new()
        } else {
            vec!["noise levels: not estimated".to_string()]
        };
        let area = legend::below(&area, st, &[entries], &notes)?;
        let (aw, _) = area.dim_in_pixel();
        let (left, right) = if levels_given {
            area.split_horizontally((f64::from(aw) * 0.68).round() as i32)
        } else {
            (area.clone(), area.clone())
        };

        let tags: Vec<Tag> = order
            .map(|o| Tag {
                x: o as f64 + 0.5,
                text: format!("order n = {o}"),
                color: DARK,
                side: Side::Right,
            })
            .into_iter()
            .collect();
        let decades = (y.hi - y.lo).round() as usize;
        let mut c = chart(
            &left,
            st,
            Axis::integer(x, 8),
            Axis::log(y, (decades + 1).clamp(2, 8)),
            Some("index k"),
            "singular value σₖ",
            &tags,
        )?;
        if let Some(e) = edge {
            draw_level(&mut c, st, x, e.log10())?;
        }
        let mut markers = Vec::new();
        if let Some(o) = order {
            let (ox, label) = (o as f64 + 0.5, format!("order n = {o}"));
            markers.push(draw_marker(
                &mut c,
                st,
                ox,
                y,
                DARK,
                1.6,
                Some((7.0, 4.0)),
                label,
            )?);
        }
        draw_spectrum(&mut c, st, sigma, &lf, split, (KEPT, DROPPED))?;
        let mut panels = vec![panel(&c, "σₖ", (x, y, true), 0, markers)];

        if levels_given {
            let p = d.noise_levels.len();
            let xa = Axis::names(
                (1..=p)
                    .map(|l| format!("y{}", crate::notation::sub(&l.to_string())))
                    .collect(),
            );
            let bx = xa.span;
            let levels: Vec<f64> = d.noise_levels.iter().flatten().copied().collect();
            let by = frame(
                &levels,
                &[0.0],
                Framing {
                    reach: 1.0,
                    no_clip: true,
                    log: false,
                },
            );
            // Room over the tallest bar for its value.
            let by = Span {
                lo: by.lo,
                hi: by.hi + 0.12 * by.width(),
            };
            let mut bc = chart(
                &right,
                st,
                xa,
                Axis::linear(by, 4),
                Some("output"),
                "noise level",
                &[],
            )?;
            let (fl, ft, _, _) = frame_px(&bc);
            for (i, level) in d.noise_levels.iter().enumerate() {
                let xi = (i + 1) as f64;
                let color = PALETTE[i % PALETTE.len()];
                let text = match level {
                    Some(v) => {
                        bc.draw_series(std::iter::once(Rectangle::new(
                            [(xi - 0.3, 0f64.max(by.lo)), (xi + 0.3, *v)],
                            color.filled(),
                        )))?;
                        fmt_num(*v)
                    }
                    None => "n/a".into(),
                };
                let top = level.unwrap_or(0.0);
                let (px, py) = bc.backend_coord(&(xi, top));
                bc.plotting_area().strip_coord_spec().draw(&Text::new(
                    text,
                    (px - fl, py - ft - st.px(3.0)),
                    st.text(Role::Note)
                        .pos(Pos::new(HPos::Center, VPos::Bottom)),
                ))?;
            }
            panels.push(panel(&bc, "noise level", (bx, by, false), 0, Vec::new()));
        }
        Ok(panels)
    }
}
