//! How a figure is drawn: size, resolution, font size, scales and clipping.

use crate::FigureError;

/// The y scale of the costs figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scale {
    /// Logarithmic when every value in the frame is positive and they span more than a
    /// factor of 20 (a transient many times the converged cost), linear otherwise.
    #[default]
    Auto,
    /// Linear.
    Linear,
    /// Base-10 logarithmic; values ≤ 0 are drawn at the bottom edge and counted as off scale.
    Log,
}

/// How every figure is drawn. [`FigureOptions::default`] gives the documented defaults.
///
/// Sizes are in px of the SVG (CSS px, 1/96 in). The PNG is the same drawing rasterised at
/// `dpi`: it has `width · dpi / 96` × `height · dpi / 96` pixels, with every line and letter
/// scaled alike, and records `dpi` in its `pHYs` chunk. The SVG stays the vector form.
///
/// The defaults are made for a paper: a figure 640 px wide shown at a column's width
/// (3.5 in) keeps its 18 px text at about 7 pt.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureOptions {
    /// Width in px (100–10 000). Default `None`: 640.
    pub width: Option<u32>,
    /// Height in px (100–10 000). Default `None`: each figure's own (420 for one chart, more
    /// for the gains figure's one row of panels per player).
    pub height: Option<u32>,
    /// Resolution of the PNG in dots per inch (24–1200); 96 draws one pixel per px.
    /// Default 192.
    pub dpi: f64,
    /// Size of the body text (axis names, legends) in px (6–72); tick labels are 0.9 of it,
    /// notes and labels on markers 0.85. Default 18.
    pub font_size: f64,
    /// The y scale of the costs figure. Default [`Scale::Auto`].
    pub cost_scale: Scale,
    /// Frame every finite value instead of choosing the frame from the values that matter
    /// (see the crate documentation, "Frames"). Default `false`.
    pub no_clip: bool,
}

impl Default for FigureOptions {
    fn default() -> Self {
        FigureOptions {
            width: None,
            height: None,
            dpi: 192.0,
            font_size: 18.0,
            cost_scale: Scale::Auto,
            no_clip: false,
        }
    }
}

/// A width and a height.
pub(crate) type Size = (u32, u32);

/// The default width in px.
pub(crate) const DEFAULT_WIDTH: u32 = 640;
/// The largest PNG drawn, in pixels (width × height).
const MAX_PIXELS: f64 = 2.5e8;

impl FigureOptions {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), FigureError> {
        let bad = |field, message: String| FigureError::InvalidOptions { field, message };
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if let Some(v) = v {
                if !(100..=10_000).contains(&v) {
                    return Err(bad(field, format!("{v}: must be between 100 and 10000 px")));
                }
            }
        }
        if !(self.dpi.is_finite() && (24.0..=1200.0).contains(&self.dpi)) {
            return Err(bad(
                "dpi",
                format!("{}: must be between 24 and 1200", self.dpi),
            ));
        }
        if !(self.font_size.is_finite() && (6.0..=72.0).contains(&self.font_size)) {
            return Err(bad(
                "font_size",
                format!("{}: must be between 6 and 72 px", self.font_size),
            ));
        }
        Ok(())
    }

    /// The size in px of a figure whose own default height is `default_height`, and the
    /// PNG's size in pixels.
    pub(crate) fn sizes(&self, default_height: u32) -> Result<(Size, Size), FigureError> {
        self.validate()?;
        let w = self.width.unwrap_or(DEFAULT_WIDTH);
        let h = self.height.unwrap_or(default_height.clamp(100, 10_000));
        let k = self.raster_scale();
        let (pw, ph) = ((w as f64 * k).round(), (h as f64 * k).round());
        if pw * ph > MAX_PIXELS {
            return Err(FigureError::InvalidOptions {
                field: "dpi",
                message: format!(
                    "{}: a PNG of {pw} × {ph} pixels ({w} × {h} px) is more than {MAX_PIXELS:.1e} pixels",
                    self.dpi
                ),
            });
        }
        Ok(((w, h), (pw.max(1.0) as u32, ph.max(1.0) as u32)))
    }

    /// Pixels per px in the PNG.
    pub(crate) fn raster_scale(&self) -> f64 {
        self.dpi / 96.0
    }
}
