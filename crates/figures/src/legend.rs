//! Titles over the charts, legends laid out in centred rows under them, and notes.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::axes::DrawError;
use crate::style::{Dash, Role, Style, RED};

/// How a legend entry is pictured.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Swatch {
    /// A line, solid or dashed (`dash` = (on, off) in px), with or without a dot.
    Line {
        color: RGBColor,
        dash: Dash,
        dot: bool,
    },
    /// A vertical line: solid, dashed or dotted (`dash` = (on, off) in px).
    Vertical { color: RGBColor, dash: Dash },
    /// A horizontal line with the given dash.
    Horizontal { color: RGBColor, dash: Dash },
    /// A shaded band with a cross (a divergent closed loop).
    Divergent,
    /// A filled triangle at the frame's edge (a value off the frame).
    OffScale(RGBColor),
    /// A hollow circle (a value that is not finite).
    Hollow(RGBColor),
    /// A filled dot.
    Dot(RGBColor),
    /// A hollow triangle pointing down (a value drawn at the floor of a log axis).
    Floor(RGBColor),
}

/// One legend entry.
#[derive(Debug, Clone)]
pub(crate) struct Entry {
    pub swatch: Swatch,
    pub label: String,
}

impl Entry {
    pub(crate) fn new(swatch: Swatch, label: impl Into<String>) -> Self {
        Entry {
            swatch,
            label: label.into(),
        }
    }
}

/// The most legend rows drawn; further entries are counted in a last "… n more".
const MAX_ROWS: usize = 6;

/// One placed entry: its x offset in the row, its label as drawn, and (group, entry), or none
/// for the "more" note.
type Cell = (i32, String, Option<(usize, usize)>);

/// Where each entry goes: rows of (x offset, label as drawn, (group, entry) or none for the
/// "more" note), each row centred.
struct Layout {
    rows: Vec<Vec<Cell>>,
    /// The width each row is centred by (a grid's rows share theirs), or none for its own.
    widths: Vec<Option<i32>>,
    row_h: i32,
}

fn swatch_w(st: &Style) -> i32 {
    st.ems(1.4)
}

/// Rows of entries: each group starts a new row. A group that fits one row flows; one that
/// needs more is set as a grid of aligned columns, as many as fit.
fn layout(st: &Style, groups: &[Vec<Entry>], width: i32) -> Layout {
    let gap = st.ems(0.35);
    let sep = st.ems(0.9);
    let sw = swatch_w(st);
    let room = (width - sw - gap).max(st.ems(2.0));
    let mut rows: Vec<Vec<Cell>> = Vec::new();
    let mut widths = Vec::new();
    for (g, group) in groups.iter().enumerate() {
        let cells: Vec<(String, i32)> = group
            .iter()
            .map(|e| {
                let label = st.fit(&e.label, Role::Body, room);
                let w = sw + gap + st.width(&label, Role::Body);
                (label, w)
            })
            .collect();
        let total: i32 = cells.iter().map(|c| c.1).sum::<i32>() + sep * (cells.len() as i32 - 1);
        if total <= width {
            let mut x = 0;
            let row = cells
                .into_iter()
                .enumerate()
                .map(|(i, (label, w))| {
                    let cell = (x, label, Some((g, i)));
                    x += w + sep;
                    cell
                })
                .collect::<Vec<_>>();
            if !row.is_empty() {
                rows.push(row);
                widths.push(None);
            }
            continue;
        }
        let col_w = cells.iter().map(|c| c.1).max().unwrap_or(0) + sep;
        let fit = ((width + sep) / col_w.max(1)).max(1) as usize;
        // As few rows as the columns allow, the entries spread evenly over them.
        let n_rows = cells.len().div_ceil(fit);
        let cols = cells.len().div_ceil(n_rows);
        for (r, chunk) in cells.chunks(cols).enumerate() {
            rows.push(
                chunk
                    .iter()
                    .enumerate()
                    .map(|(c, (label, _))| {
                        (c as i32 * col_w, label.clone(), Some((g, r * cols + c)))
                    })
                    .collect(),
            );
            widths.push(Some(cols as i32 * col_w - sep));
        }
    }
    if rows.len() > MAX_ROWS {
        let total: usize = groups.iter().map(Vec::len).sum();
        rows.truncate(MAX_ROWS);
        widths.truncate(MAX_ROWS);
        let shown: usize = rows.iter().map(Vec::len).sum();
        let last = rows.last_mut().expect("MAX_ROWS ≥ 1");
        let more = total - shown + 1;
        last.pop();
        let x = last
            .last()
            .map_or(0, |(x, l, _)| x + sw + gap + st.width(l, Role::Body) + sep);
        last.push((x, format!("… {more} more"), None));
    }
    Layout {
        rows,
        widths,
        row_h: st.ems(1.35),
    }
}

/// Draws `text` as a title centred at the top of `area` (cut to its width) and returns the
/// area below it.
pub(crate) fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    st: &Style,
    text: &str,
) -> Result<DrawingArea<DB, Shift>, DrawError<DB>> {
    let (w, _) = area.dim_in_pixel();
    let text = st.fit(text, Role::Title, w as i32 - st.ems(1.0));
    area.draw(&Text::new(
        text,
        ((w / 2) as i32, st.ems(0.95)),
        st.text(Role::Title)
            .pos(Pos::new(HPos::Center, VPos::Center)),
    ))?;
    Ok(area.split_vertically(st.ems(1.7)).1)
}

/// Lines of `text` no wider than `width` in a role's size, broken at spaces.
pub(crate) fn wrap(st: &Style, text: &str, role: Role, width: i32) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && st.width(&candidate, role) > width {
            lines.push(std::mem::take(&mut line));
            line = word.to_string();
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines.into_iter().map(|l| st.fit(&l, role, width)).collect()
}

/// Draws the legend and the `notes` (in small text) at the bottom of `area`, and returns the
/// area above them. Each group of entries starts a row of its own.
pub(crate) fn below<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    st: &Style,
    groups: &[Vec<Entry>],
    notes: &[String],
) -> Result<DrawingArea<DB, Shift>, DrawError<DB>> {
    let (w, h) = area.dim_in_pixel();
    let width = w as i32 - 2 * st.ems(0.5);
    let lay = layout(st, groups, width);
    let note_lines: Vec<String> = notes
        .iter()
        .flat_map(|n| wrap(st, n, Role::Note, width))
        .collect();
    let note_h = (1.25 * st.em(Role::Note)).round() as i32;
    let pad = st.ems(0.35);
    let needed = lay.rows.len() as i32 * lay.row_h
        + note_lines.len() as i32 * note_h
        + if lay.rows.is_empty() && note_lines.is_empty() {
            0
        } else {
            2 * pad
        };
    let needed = needed.clamp(0, (h as i32) / 2);
    if needed == 0 {
        return Ok(area.clone());
    }
    let (top, bottom) = area.split_vertically(h as i32 - needed);
    let mut y = pad + lay.row_h / 2;
    for (row, fixed) in lay.rows.iter().zip(&lay.widths) {
        let own = row.last().map_or(0, |(x, label, idx)| {
            x + if idx.is_some() {
                swatch_w(st) + st.ems(0.35)
            } else {
                0
            } + st.width(label, Role::Body)
        });
        let row_w = fixed.unwrap_or(own).max(own);
        let x0 = (w as i32 - row_w) / 2;
        for (x, label, idx) in row {
            let x = x0 + x;
            let text_x = match idx {
                Some((g, i)) => {
                    draw_swatch(&bottom, st, groups[*g][*i].swatch, x, y)?;
                    x + swatch_w(st) + st.ems(0.35)
                }
                None => x,
            };
            bottom.draw(&Text::new(
                label.clone(),
                (text_x, y),
                st.text(Role::Body).pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
        }
        y += lay.row_h;
    }
    let mut y = y - lay.row_h / 2 + note_h / 2;
    if lay.rows.is_empty() {
        y = pad + note_h / 2;
    }
    for line in &note_lines {
        bottom.draw(&Text::new(
            line.clone(),
            ((w / 2) as i32, y),
            st.text(Role::Note)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
        y += note_h;
    }
    Ok(top)
}

fn draw_swatch<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    st: &Style,
    swatch: Swatch,
    x: i32,
    y: i32,
) -> Result<(), DrawError<DB>> {
    let w = swatch_w(st);
    let xm = x + w / 2;
    let r = |v: f64| st.px(v);
    let line = |color: RGBColor| st.stroke(color, 2.0);
    let dashed = |pts: Vec<(i32, i32)>, color: RGBColor, on: f64, off: f64| {
        DashedPathElement::new(pts, st.upx(on), st.upx(off), line(color))
    };
    match swatch {
        Swatch::Line { color, dash, dot } => {
            let pts = vec![(x, y), (x + w, y)];
            match dash {
                Some((on, off)) => area.draw(&dashed(pts, color, on, off))?,
                None => area.draw(&PathElement::new(pts, line(color)))?,
            }
            if dot {
                area.draw(&Circle::new((xm, y), st.upx(2.6), color.filled()))?;
            }
        }
        Swatch::Vertical { color, dash } => {
            let pts = vec![(xm, y - r(8.0)), (xm, y + r(8.0))];
            match dash {
                Some((on, off)) => area.draw(&dashed(pts, color, on, off))?,
                None => area.draw(&PathElement::new(pts, line(color)))?,
            }
        }
        Swatch::Horizontal { color, dash } => {
            let pts = vec![(x, y), (x + w, y)];
            match dash {
                Some((on, off)) => area.draw(&dashed(pts, color, on, off))?,
                None => area.draw(&PathElement::new(pts, line(color)))?,
            }
        }
        Swatch::Divergent => {
            area.draw(&Rectangle::new(
                [(x + r(4.0), y - r(8.0)), (x + w - r(4.0), y + r(8.0))],
                RED.mix(0.12).filled(),
            ))?;
            area.draw(&Cross::new((xm, y), st.upx(4.5), line(RED)))?;
        }
        Swatch::OffScale(color) => {
            area.draw(&Polygon::new(
                vec![
                    (xm, y - r(6.0)),
                    (xm - r(5.0), y + r(4.0)),
                    (xm + r(5.0), y + r(4.0)),
                ],
                color.filled(),
            ))?;
        }
        Swatch::Hollow(color) => {
            area.draw(&Circle::new((xm, y), st.upx(4.0), line(color)))?;
        }
        Swatch::Dot(color) => {
            area.draw(&Circle::new((xm, y), st.upx(3.5), color.filled()))?;
        }
        Swatch::Floor(color) => {
            area.draw(&PathElement::new(
                vec![
                    (xm - r(5.0), y - r(4.0)),
                    (xm + r(5.0), y - r(4.0)),
                    (xm, y + r(5.0)),
                    (xm - r(5.0), y - r(4.0)),
                ],
                line(color),
            ))?;
        }
    }
    Ok(())
}
