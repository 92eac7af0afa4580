//! Text: the embedded font, registered with plotters, and the two corrections plotters'
//! `ab_glyph` support needs for raster backends.
//!
//! Text is measured (for every backend) and drawn (in the PNG) by plotters' own `ab_glyph` font
//! support, with DejaVu Sans registered under the family name [`FAMILY`]; the SVG keeps its
//! text as `<text>` in that family (`"DejaVu Sans, sans-serif"`, so a viewer without DejaVu
//! uses its sans-serif face). [`TextFix`] wraps a backend to correct what plotters 0.3's
//! `ab_glyph` support gets wrong:
//!
//! - **size**: it scales glyphs so that ascent − descent fills the font size, while the SVG
//!   backend writes `font-size = size / 1.24` (the em); text is measured and drawn here at the
//!   SVG's em, so both files agree;
//! - **vertical anchor**: it puts the baseline half a font size below the anchor whatever the
//!   anchor says; here the baseline is placed as the SVG backend places it (`dy` of 0.76 em for
//!   top, 0.5 ex for centre, −0.5 ex for bottom);
//! - **combining marks** (the tilde of J̃): it draws every glyph at its pen position without
//!   the side bearing, so a mark of zero advance lands on the next letter; here marks are drawn
//!   separately, centred over their base letter and clear of it.
//!
//! Everything else, measuring included, goes to plotters.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontTransform};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

use crate::FigureError;

/// The font family of every text, as registered with plotters and written into the SVG.
pub(crate) const FAMILY: &str = "DejaVu Sans, sans-serif";
/// DejaVu Sans (see `assets/DejaVuSans-LICENSE.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The font's metrics, for the corrections only.
struct Metrics {
    font: FontRef<'static>,
    /// (ascent − descent) / em: plotters' ab_glyph size per em.
    height_per_em: f64,
    /// x-height / em.
    ex_per_em: f64,
}

fn metrics() -> Result<&'static Metrics, FigureError> {
    static METRICS: OnceLock<Option<Metrics>> = OnceLock::new();
    METRICS
        .get_or_init(|| {
            plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_BYTES).ok()?;
            let font = FontRef::try_from_slice(FONT_BYTES).ok()?;
            let upem = f64::from(font.units_per_em()?);
            let height_per_em = f64::from(font.height_unscaled()) / upem;
            let scale = PxScale::from(1000.0);
            let ex_per_em = font
                .outline_glyph(font.glyph_id('x').with_scale(scale))
                .map_or(0.55, |g| {
                    -f64::from(g.px_bounds().min.y) / (1000.0 / height_per_em)
                });
            Some(Metrics {
                font,
                height_per_em,
                ex_per_em,
            })
        })
        .as_ref()
        .ok_or(FigureError::Font)
}

/// Registers the embedded font with plotters (once per process).
pub(crate) fn register() -> Result<(), FigureError> {
    metrics().map(|_| ())
}

/// The em of a plotters font size, as the SVG backend writes it.
pub(crate) fn em_of(size: f64) -> f64 {
    size / 1.24
}

/// The size to hand plotters' ab_glyph support so that it draws and measures at the em of
/// `size`.
fn glyph_size(m: &Metrics, size: f64) -> f64 {
    em_of(size) * m.height_per_em
}

fn is_mark(c: char) -> bool {
    ('\u{300}'..='\u{36f}').contains(&c)
}

/// The width of `text` at plotters font size `size`, measured by plotters.
pub(crate) fn text_width(text: &str, size: f64) -> f64 {
    let Ok(m) = metrics() else {
        return 0.6 * em_of(size) * text.chars().count() as f64;
    };
    let font = FontDesc::new(
        FontFamily::Name(FAMILY),
        glyph_size(m, size),
        FontStyle::Normal,
    );
    match font.box_size(text) {
        Ok((w, _)) => f64::from(w) + 1.0,
        Err(_) => 0.6 * em_of(size) * text.chars().count() as f64,
    }
}

/// A backend whose text is measured at the SVG's em and, when `raster`, drawn with the
/// corrections of the module documentation.
pub(crate) struct TextFix<B> {
    inner: B,
    raster: bool,
}

impl<B> TextFix<B> {
    pub(crate) fn new(inner: B, raster: bool) -> Self {
        TextFix { inner, raster }
    }
}

impl<B: DrawingBackend> TextFix<B> {
    /// Draws `text` (without marks) with its baseline's left end at `(x, y)` in the text's
    /// own frame, turned by `transform` about `pos`.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &mut self,
        text: &str,
        family: FontFamily<'_>,
        size: f64,
        color: BackendColor,
        transform: FontTransform,
        pos: BackendCoord,
        (x, y): (f64, f64),
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        // plotters puts the baseline of a top-left anchored text size/2 below the anchor.
        let (dx, dy) = transform.transform(x.round() as i32, (y - size / 2.0).round() as i32);
        let style = TextStyle {
            font: FontDesc::new(family, size, FontStyle::Normal).transform(transform),
            color,
            pos: Pos::new(HPos::Left, VPos::Top),
        };
        self.inner.draw_text(text, &style, (pos.0 + dx, pos.1 + dy))
    }
}

impl<B: DrawingBackend> DrawingBackend for TextFix<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let size = style.size();
        Ok((
            text_width(text, size).ceil() as u32,
            em_of(size).ceil() as u32,
        ))
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if !self.raster {
            return self.inner.draw_text(text, style, pos);
        }
        let color = style.color();
        if color.alpha == 0.0 || text.is_empty() {
            return Ok(());
        }
        let Ok(m) = metrics() else {
            return self.inner.draw_text(text, style, pos);
        };
        let em = em_of(style.size());
        let size = glyph_size(m, style.size());
        let width = text_width(text, style.size()) - 1.0;
        let x0 = match style.anchor().h_pos {
            HPos::Left => 0.0,
            HPos::Center => -0.5 * width,
            HPos::Right => -width,
        };
        let baseline = match style.anchor().v_pos {
            VPos::Top => 0.76 * em,
            VPos::Center => 0.5 * m.ex_per_em * em,
            VPos::Bottom => -0.5 * m.ex_per_em * em,
        };
        let family = style.family();
        let transform = style.transform();
        let plain: String = text.chars().filter(|&c| !is_mark(c)).collect();
        self.run(
            &plain,
            family,
            size,
            color,
            transform.clone(),
            pos,
            (x0, baseline),
        )?;
        if plain.len() == text.len() {
            return Ok(());
        }
        // Each mark centred over the ink of the letter before it (plotters draws ink from the
        // pen position), and lifted clear of a tall letter.
        let scaled = m.font.as_scaled(PxScale::from(size as f32));
        let ink = |c: char| {
            m.font
                .outline_glyph(scaled.scaled_glyph(c))
                .map(|g| g.px_bounds())
        };
        let mut prefix = String::new();
        let mut base: Option<char> = None;
        for c in text.chars() {
            if !is_mark(c) {
                prefix.push(c);
                base = Some(c);
                continue;
            }
            let (Some(b), Some(mark)) = (base, ink(c)) else {
                continue;
            };
            let Some(b_ink) = ink(b) else { continue };
            let mut before = prefix.clone();
            before.pop();
            let pen = if before.is_empty() {
                0.0
            } else {
                text_width(&before, style.size()) - 1.0
            };
            let b_w = f64::from(b_ink.max.x - b_ink.min.x);
            let m_w = f64::from(mark.max.x - mark.min.x);
            let lift = (f64::from(mark.max.y) - (f64::from(b_ink.min.y) - 0.06 * em)).max(0.0);
            let mut glyph = String::new();
            glyph.push(c);
            self.run(
                &glyph,
                family,
                size,
                color,
                transform.clone(),
                pos,
                (x0 + pen + 0.5 * (b_w - m_w), baseline - lift),
            )?;
        }
        Ok(())
    }
}
