//! Colours, text sizes and lengths, scaled for the backend being drawn.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontStyle};

use crate::text::{text_width, FAMILY};
use crate::FigureOptions;

/// Series colours: a colour-blind-friendly qualitative set without red, which marks
/// divergence and thresholds.
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(120, 120, 120),
    RGBColor(140, 100, 40),
];
/// Divergence, thresholds and noise edges.
pub(crate) const RED: RGBColor = RGBColor(200, 30, 40);
/// Text, frames and the selected horizon.
pub(crate) const DARK: RGBColor = RGBColor(40, 40, 40);
/// The settled horizon.
pub(crate) const VIOLET: RGBColor = RGBColor(110, 60, 160);
/// Secondary marks.
pub(crate) const GREY: RGBColor = RGBColor(120, 120, 120);
/// Kept singular values.
pub(crate) const KEPT: RGBColor = RGBColor(0, 114, 178);
/// Dropped singular values.
pub(crate) const DROPPED: RGBColor = RGBColor(230, 159, 0);
/// The expected rank.
pub(crate) const EXPECTED: RGBColor = RGBColor(0, 140, 100);

/// A line's dash: (on, off) in px, or solid.
pub(crate) type Dash = Option<(f64, f64)>;

/// Dash patterns that tell curves of one colour apart: solid, dashed, dotted, long dashes.
pub(crate) const DASHES: [Dash; 4] = [None, Some((6.0, 4.0)), Some((2.0, 3.0)), Some((12.0, 4.0))];

/// What a text is, which decides its size relative to the body text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    /// Titles of a figure or a row of panels.
    Title,
    /// Axis names and legends.
    Body,
    /// Tick labels.
    Tick,
    /// Notes, and labels on markers.
    Note,
}

impl Role {
    fn factor(self) -> f64 {
        match self {
            Role::Title => 1.0,
            Role::Body => 1.0,
            Role::Tick => 0.9,
            Role::Note => 0.85,
        }
    }
}

/// Longest name drawn, in characters, before anything is measured: a name is cut to this
/// length (with an ellipsis) first, so that a huge name costs nothing, then to the width it
/// has.
pub(crate) const MAX_NAME_CHARS: usize = 40;

/// Lengths in px scaled to the backend's pixels, text styles, and the options drawn with.
#[derive(Clone, Debug)]
pub(crate) struct Style {
    /// Backend pixels per px: 1 for the SVG, dpi / 96 for the PNG.
    pub scale: f64,
    /// The body text's em in px.
    pub font: f64,
    /// The options the figure is drawn with.
    pub opts: FigureOptions,
}

impl Style {
    pub(crate) fn new(scale: f64, opts: &FigureOptions) -> Self {
        Style {
            scale,
            font: opts.font_size,
            opts: opts.clone(),
        }
    }

    /// `v` px in backend pixels.
    pub(crate) fn px(&self, v: f64) -> i32 {
        (v * self.scale).round() as i32
    }

    /// `v` px in backend pixels, at least 1.
    pub(crate) fn upx(&self, v: f64) -> u32 {
        self.px(v).max(1) as u32
    }

    /// `k` ems of the body text, in backend pixels.
    pub(crate) fn ems(&self, k: f64) -> i32 {
        self.px(k * self.font)
    }

    /// The em of a role's text in backend pixels.
    pub(crate) fn em(&self, role: Role) -> f64 {
        role.factor() * self.font * self.scale
    }

    /// The plotters font size of a role (plotters writes `size / 1.24` as the SVG font size).
    fn size(&self, role: Role) -> f64 {
        self.em(role) * 1.24
    }

    /// A role's text style, anchored at its left end and vertical centre.
    pub(crate) fn text(&self, role: Role) -> TextStyle<'static> {
        self.text_color(role, DARK)
    }

    /// A role's text style in `color`.
    pub(crate) fn text_color(&self, role: Role, color: RGBColor) -> TextStyle<'static> {
        TextStyle {
            font: FontDesc::new(FontFamily::Name(FAMILY), self.size(role), FontStyle::Normal),
            color: color.to_backend_color(),
            pos: Pos::new(HPos::Left, VPos::Center),
        }
    }

    /// The width of `text` in a role's size, in backend pixels.
    pub(crate) fn width(&self, text: &str, role: Role) -> i32 {
        text_width(text, self.size(role)).ceil() as i32
    }

    /// A stroke of `width` px.
    pub(crate) fn stroke(&self, color: RGBColor, width: f64) -> ShapeStyle {
        color.stroke_width(self.upx(width))
    }

    /// `text` cut with an ellipsis to at most `max` backend pixels in a role's size. Names
    /// come here cut to [`MAX_NAME_CHARS`] already, so that this stays cheap.
    pub(crate) fn fit(&self, text: &str, role: Role, max: i32) -> String {
        if self.width(text, role) <= max {
            return text.to_string();
        }
        let chars: Vec<char> = text.chars().collect();
        // The longest prefix that fits with the ellipsis.
        let (mut lo, mut hi) = (0usize, chars.len());
        while lo < hi {
            let mid = (lo + hi).div_ceil(2);
            let s: String = chars[..mid].iter().chain(['…'].iter()).collect();
            if self.width(&s, role) <= max {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        if lo == 0 {
            return if self.width("…", role) <= max {
                "…".into()
            } else {
                String::new()
            };
        }
        let mut s: String = chars[..lo].iter().collect::<String>().trim_end().into();
        s.push('…');
        s
    }
}

/// `text` cut to `max` characters, the last replaced by an ellipsis when cut; control
/// characters become spaces.
pub(crate) fn truncate_chars(text: &str, max: usize) -> String {
    let mut out = String::new();
    for (n, c) in text.chars().enumerate() {
        if n + 1 == max && text.chars().nth(max).is_some() {
            out.push('…');
            break;
        }
        if n == max {
            break;
        }
        out.push(if c.is_control() { ' ' } else { c });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncation_is_bounded_and_marked() {
        assert_eq!(truncate_chars("player 1", 40), "player 1");
        let long = "x".repeat(1 << 20);
        let t = truncate_chars(&long, 40);
        assert_eq!(t.chars().count(), 40);
        assert!(t.ends_with('…'));
        assert_eq!(truncate_chars("a\nb", 40), "a b");
        assert_eq!(truncate_chars(&"y".repeat(40), 40), "y".repeat(40));
    }
}
