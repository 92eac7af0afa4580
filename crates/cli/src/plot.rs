//! Figures of a sweep and of a rank check.
//!
//! Every figure is written twice, as `<stem>.svg` and `<stem>.png`. Text is
//! measured, and in the PNG rasterised, with DejaVu Sans embedded in the
//! binary (see `crates/cli/assets/DejaVuSans-LICENSE.txt`), so no system font
//! is needed; the SVG keeps its text as `<text>` in the generic `sans-serif`
//! family and leaves the choice of face to the viewer.
//!
//! Out-of-range data never stretch an axis: the y range is chosen from the
//! converged tail of the data, and values outside it are drawn as markers at
//! the edge of the frame.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{BackendColor, BackendCoord, DrawingErrorKind};

/// Figure 1 of the paper: every component of `K^i_1(T)` and `L^i_1(T)`
/// against the horizon `T`, one panel per player.
#[derive(Debug, Clone, PartialEq)]
pub struct GainPanel {
    /// Player name from the problem file; it titles the panel.
    pub player: String,
    /// Horizons `T`, strictly ascending.
    pub horizons: Vec<usize>,
    /// `k_components[c][idx]` is component `c` of `K^i_1(T = horizons[idx])`
    /// (`K^i` flattened row-major, `m_i` rows × `d` columns). Non-finite
    /// entries leave a gap in the curve.
    pub k_components: Vec<Vec<f64>>,
    /// Legend label per component of `K`, e.g. `"K[1]"`; missing labels
    /// default to `K[c]` (1-based).
    pub k_labels: Vec<String>,
    /// The same for `L^i_1(T)` (`m_i` components).
    pub l_components: Vec<Vec<f64>>,
    /// Legend label per component of `L`; missing labels default to `L[c]`.
    pub l_labels: Vec<String>,
    /// The horizon at which the sweep converged, drawn as a vertical marker.
    pub selected_horizon: Option<usize>,
}

/// Figure 2 of the paper: one player's closed-loop cost `J̃^i(T)` against
/// the horizon `T`.
#[derive(Debug, Clone, PartialEq)]
pub struct CostSeries {
    /// Player name from the problem file; it labels the curve.
    pub player: String,
    /// Horizons `T`, strictly ascending.
    pub horizons: Vec<usize>,
    /// The cost at each horizon; `None` where it is not finite.
    pub cost: Vec<Option<f64>>,
    /// Whether the closed loop diverges at each horizon (spectral radius
    /// ≥ 1); such horizons are marked, not plotted as values.
    pub divergent: Vec<bool>,
    /// The known-game cost `J^i(x1)`, drawn as a dashed horizontal line.
    pub known_cost: Option<f64>,
}

/// The singular values of the block Hankel matrix `H_L` around the rank cut.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularValuesPlot {
    /// The depth `L` of the Hankel matrix.
    pub depth: usize,
    /// Singular values in descending order.
    pub sigma: Vec<f64>,
    /// The numerical rank: the number of singular values kept.
    pub rank: usize,
    /// The threshold that decided the rank.
    pub threshold: f64,
    /// The rank the problem expects, if known; drawn as a second cut.
    pub expected_rank: Option<usize>,
}

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output directory could not be created, or a file is missing after
    /// it was written.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The drawing backend failed (this includes failing to write the file).
    #[error("{}: cannot draw the figure: {message}", .path.display())]
    Draw {
        /// The file being drawn.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
    /// The data handed in are inconsistent (e.g. lengths differ).
    #[error("{}: invalid figure data: {message}", .path.display())]
    InvalidData {
        /// The figure's path stem.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The embedded font could not be parsed.
    #[error("{}: the embedded font could not be loaded", .path.display())]
    Font {
        /// The figure's path stem.
        path: PathBuf,
    },
}

/// Writes Figure 1 (`<path_stem>.svg` and `<path_stem>.png`, 1000 px wide,
/// 400 px per panel) and returns the paths written.
pub fn gains_figure(path_stem: &Path, panels: &[GainPanel]) -> Result<Vec<PathBuf>, PlotError> {
    if panels.is_empty() {
        return Err(invalid(path_stem, "no panels to draw"));
    }
    for p in panels {
        check_horizons(path_stem, &p.player, &p.horizons)?;
        for (name, comps) in [("K", &p.k_components), ("L", &p.l_components)] {
            for (c, comp) in comps.iter().enumerate() {
                if comp.len() != p.horizons.len() {
                    return Err(invalid(
                        path_stem,
                        format!(
                            "player {}: {name} component {} has {} values for {} horizons",
                            p.player,
                            c + 1,
                            comp.len(),
                            p.horizons.len()
                        ),
                    ));
                }
            }
        }
    }
    render(path_stem, &GainsFigure { panels })
}

/// Writes Figure 2 (`<path_stem>.svg` and `<path_stem>.png`, 1000×600 px) and
/// returns the paths written.
///
/// The y range comes from the finite costs at non-divergent horizons, centred
/// on their converged tail; costs outside it are drawn as triangles at the
/// frame edge. Divergent horizons are shaded and marked with a red cross at
/// the top edge.
pub fn costs_figure(path_stem: &Path, series: &[CostSeries]) -> Result<Vec<PathBuf>, PlotError> {
    if series.is_empty() {
        return Err(invalid(path_stem, "no cost series to draw"));
    }
    for s in series {
        check_horizons(path_stem, &s.player, &s.horizons)?;
        if s.cost.len() != s.horizons.len() || s.divergent.len() != s.horizons.len() {
            return Err(invalid(
                path_stem,
                format!(
                    "player {}: {} costs and {} divergence flags for {} horizons",
                    s.player,
                    s.cost.len(),
                    s.divergent.len(),
                    s.horizons.len()
                ),
            ));
        }
    }
    render(path_stem, &CostsFigure { series })
}

/// Writes the singular-value figure (`<path_stem>.svg` and `<path_stem>.png`,
/// 1000×600 px) and returns the paths written.
///
/// The y axis is log10. Values that are zero, subnormal or negative are
/// clamped to a floor, the whole decade at least one decade below the
/// smallest normal value and the threshold, and drawn there as hollow
/// triangles. When there are more than 400 values only those up to
/// `max(2·rank, rank + 100)` are drawn.
pub fn singular_values_figure(
    path_stem: &Path,
    plot: &SingularValuesPlot,
) -> Result<Vec<PathBuf>, PlotError> {
    if plot.sigma.iter().any(|s| s.is_nan()) {
        return Err(invalid(path_stem, "a singular value is NaN"));
    }
    render(path_stem, &SingularValuesFigure { plot })
}

// ---------------------------------------------------------------------------
// Rendering to both backends

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A figure that can be drawn on any backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// The font family named in styles (and in the SVG).
const FONT: &str = "sans-serif";
/// DejaVu Sans, used to measure all text and to draw the PNG's.
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn with_extension(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn render<F: Figure>(stem: &Path, fig: &F) -> Result<Vec<PathBuf>, PlotError> {
    let font = FontRef::try_from_slice(FONT_BYTES).map_err(|_| PlotError::Font {
        path: stem.to_path_buf(),
    })?;
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    let svg = with_extension(stem, "svg");
    let png = with_extension(stem, "png");
    {
        let backend = TextBackend::new(SVGBackend::new(&svg, fig.size()), font.clone(), false);
        let root = backend.into_drawing_area();
        draw_root(&root, fig).map_err(|e| draw_error(&svg, e))?;
    }
    {
        let backend = TextBackend::new(BitMapBackend::new(&png, fig.size()), font, true);
        let root = backend.into_drawing_area();
        draw_root(&root, fig).map_err(|e| draw_error(&png, e))?;
    }
    for path in [&svg, &png] {
        std::fs::metadata(path).map_err(|source| PlotError::Io {
            path: path.clone(),
            source,
        })?;
    }
    Ok(vec![svg, png])
}

fn draw_root<DB: DrawingBackend, F: Figure>(
    root: &DrawingArea<DB, Shift>,
    fig: &F,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    fig.draw(root)?;
    root.present()
}

fn draw_error(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn invalid(stem: &Path, message: impl Into<String>) -> PlotError {
    PlotError::InvalidData {
        path: stem.to_path_buf(),
        message: message.into(),
    }
}

fn check_horizons(stem: &Path, player: &str, horizons: &[usize]) -> Result<(), PlotError> {
    if horizons.windows(2).any(|w| w[0] >= w[1]) {
        return Err(invalid(
            stem,
            format!("player {player}: horizons are not strictly ascending"),
        ));
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Text

/// A backend wrapper that measures text with the embedded font and, for
/// raster backends, draws it with that font too; everything else goes to the
/// wrapped backend unchanged (so an SVG keeps `<text>` elements).
///
/// Sizes follow the SVG backend's convention: a plotters font size `s` is a
/// CSS font size of `s / 1.24` px, so PNG and SVG lay out alike.
struct TextBackend<B> {
    inner: B,
    font: FontRef<'static>,
    rasterise: bool,
}

impl<B> TextBackend<B> {
    fn new(inner: B, font: FontRef<'static>, rasterise: bool) -> Self {
        Self {
            inner,
            font,
            rasterise,
        }
    }

    fn scale(&self, size: f64) -> (PxScale, f32) {
        let em = (size / 1.24) as f32;
        let upem = self.font.units_per_em().unwrap_or(2048.0);
        (PxScale::from(em * self.font.height_unscaled() / upem), em)
    }

    /// Glyphs on a baseline at y = 0 starting at x = 0, and the advance width.
    ///
    /// Combining diacritical marks (U+0300–U+036F) take no advance; they are
    /// centred over the preceding glyph and lifted clear of it, since the
    /// font's mark-positioning tables are not used.
    fn layout(&self, text: &str, size: f64) -> (Vec<ab_glyph::Glyph>, f32) {
        let (scale, em) = self.scale(size);
        let scaled = self.font.as_scaled(scale);
        let ink = |g: &ab_glyph::Glyph| self.font.outline_glyph(g.clone()).map(|o| o.px_bounds());
        let mut glyphs = Vec::with_capacity(text.len());
        let mut pen = 0.0f32;
        let mut prev = None;
        let mut base = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            let mut glyph = id.with_scale_and_position(scale, point(pen, 0.0));
            if ('\u{300}'..='\u{36f}').contains(&c) {
                if let (Some(b), Some(m)) = (base, ink(&glyph)) {
                    let b: ab_glyph::Rect = b;
                    glyph.position.x += 0.5 * (b.min.x + b.max.x - m.min.x - m.max.x);
                    let lift = m.max.y - (b.min.y - 0.06 * em);
                    if lift > 0.0 {
                        glyph.position.y -= lift;
                    }
                }
                glyphs.push(glyph);
                continue;
            }
            if let Some(p) = prev {
                pen += scaled.kern(p, id);
                glyph.position.x = pen;
            }
            base = ink(&glyph);
            glyphs.push(glyph);
            pen += scaled.h_advance(id);
            prev = Some(id);
        }
        (glyphs, pen)
    }
}

impl<B: DrawingBackend> DrawingBackend for TextBackend<B> {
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

    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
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

    fn estimate_text_size<S: plotters_backend::BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let (_, width) = self.layout(text, style.size());
        let (_, em) = self.scale(style.size());
        Ok((width.ceil() as u32, em.ceil() as u32))
    }

    fn draw_text<S: plotters_backend::BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if !self.rasterise {
            return self.inner.draw_text(text, style, pos);
        }
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let (glyphs, width) = self.layout(text, style.size());
        let (scale, em) = self.scale(style.size());
        // The SVG backend's anchors: `text-anchor` horizontally, and a
        // baseline shift (`dy`) of 0.76 em, 0.5 ex or -0.5 ex vertically.
        let ex = self
            .font
            .outline_glyph(self.font.glyph_id('x').with_scale(scale))
            .map_or(0.5 * em, |g| -g.px_bounds().min.y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0.0,
            HPos::Center => -0.5 * width,
            HPos::Right => -width,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0.76 * em,
            VPos::Center => 0.5 * ex,
            VPos::Bottom => -0.5 * ex,
        };
        let transform = style.transform();
        let mut pixels = Vec::new();
        for mut glyph in glyphs {
            glyph.position.x += dx;
            glyph.position.y += dy;
            let Some(outlined) = self.font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outlined.px_bounds();
            let (x0, y0) = (bounds.min.x as i32, bounds.min.y as i32);
            outlined.draw(|x, y, coverage| {
                if coverage > 0.0 {
                    pixels.push((x0 + x as i32, y0 + y as i32, coverage.min(1.0)));
                }
            });
        }
        for (x, y, coverage) in pixels {
            let (tx, ty) = transform.transform(x, y);
            self.inner.draw_pixel(
                (pos.0 + tx, pos.1 + ty),
                BackendColor {
                    alpha: color.alpha * f64::from(coverage),
                    rgb: color.rgb,
                },
            )?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// Style

/// Series colours (a colour-blind-friendly qualitative set without red, which
/// is kept for divergence).
const PALETTE: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const RED_MARK: RGBColor = RGBColor(214, 39, 40);
const DARK: RGBColor = RGBColor(60, 60, 60);
const GREY: RGBColor = RGBColor(120, 120, 120);
const KEPT: RGBColor = RGBColor(31, 119, 180);
const DROPPED: RGBColor = RGBColor(255, 127, 14);
const EXPECTED: RGBColor = RGBColor(44, 160, 44);

const TITLE_SIZE: u32 = 25;
const DESC_SIZE: u32 = 22;
const TICK_SIZE: u32 = 19;
const LEGEND_SIZE: u32 = 19;
const GAIN_LEGEND_SIZE: u32 = 17;
const CHART_MARGIN: u32 = 12;

fn palette(i: usize) -> (RGBColor, bool) {
    (PALETTE[i % PALETTE.len()], (i / PALETTE.len()) % 2 == 1)
}

fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

/// A number for a legend or a title: plain when moderate, scientific otherwise.
fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else if !v.is_finite() {
        format!("{v}")
    } else if (1e-3..1e5).contains(&v.abs()) {
        let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

/// Tick label for integer axes (horizon, index): integers only.
fn fmt_int_tick(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-6 {
        format!("{}", v.round() as i64)
    } else {
        String::new()
    }
}

/// A formatter for the given ticks of a linear axis: plain decimals, or
/// scientific notation for large or tiny values, with just enough digits to
/// tell the ticks apart.
fn linear_tick_formatter(ticks: &[f64]) -> impl Fn(&f64) -> String {
    let step = ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let step = if step.is_finite() { step } else { 1.0 };
    let max_abs = ticks.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    let plain = max_abs < 1e6 && step >= 1e-4;
    let tol = step * 1e-3;
    let render = move |v: f64, p: usize| {
        if v.abs() < tol {
            "0".to_string()
        } else if plain {
            format!("{v:.p$}")
        } else {
            format!("{v:.p$e}")
        }
    };
    let precision = (0..=8)
        .find(|&p| {
            ticks.iter().all(|&t| {
                render(t, p)
                    .parse::<f64>()
                    .is_ok_and(|back| (back - t).abs() <= tol)
            })
        })
        .unwrap_or(8);
    move |v: &f64| render(*v, precision)
}

/// Tick label for a log10 axis whose coordinate is the exponent.
fn fmt_log_tick(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-6 {
        format!("1e{}", v.round() as i64)
    } else {
        format!("{:.1e}", 10f64.powf(*v))
    }
}

// ---------------------------------------------------------------------------
// Ranges

/// The visible range of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Span {
    lo: f64,
    hi: f64,
}

impl Span {
    fn contains(&self, v: f64) -> bool {
        v >= self.lo && v <= self.hi
    }
}

/// The x range for horizons: the data range with half a step of padding.
fn horizon_span(horizons: impl IntoIterator<Item = usize>) -> Span {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for t in horizons {
        lo = lo.min(t as f64);
        hi = hi.max(t as f64);
    }
    if !lo.is_finite() {
        return Span { lo: 0.0, hi: 1.0 };
    }
    let pad = (0.02 * (hi - lo)).max(0.5);
    Span {
        lo: lo - pad,
        hi: hi + pad,
    }
}

/// A y range that is robust to transients and blow-ups.
///
/// The core is the union over series of the 10–90 % quantile range of the
/// last half of each series (its converged tail), plus `extra` values that
/// must be visible. Data within `max(3·core width, core magnitude)` of the
/// core widen the range to include them, with the magnitude term scaled by
/// `reach`; data beyond are off scale. The range is padded by a fraction of
/// its width (`top_pad` at the top).
fn robust_span(series: &[Vec<Option<f64>>], extra: &[f64], top_pad: f64, reach: f64) -> Span {
    let mut all = Vec::new();
    let (mut core_lo, mut core_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        let values: Vec<f64> = s
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        let mut tail: Vec<f64> = s[s.len() / 2..]
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        if tail.is_empty() {
            tail = values.clone();
        }
        all.extend(values);
        if tail.is_empty() {
            continue;
        }
        tail.sort_by(f64::total_cmp);
        let q = |p: f64| tail[((tail.len() - 1) as f64 * p).round() as usize];
        core_lo = core_lo.min(q(0.1));
        core_hi = core_hi.max(q(0.9));
    }
    for &e in extra.iter().filter(|e| e.is_finite()) {
        core_lo = core_lo.min(e);
        core_hi = core_hi.max(e);
        all.push(e);
    }
    if all.is_empty() {
        return Span { lo: 0.0, hi: 1.0 };
    }
    let scale = core_lo.abs().max(core_hi.abs());
    let mut margin = (3.0 * (core_hi - core_lo)).max(reach * scale);
    if margin == 0.0 {
        margin = 1.0;
    }
    // The most extreme data inside the band, so that the frame hugs the data.
    let (band_lo, band_hi) = (core_lo - margin, core_hi + margin);
    let mut lo = all
        .iter()
        .copied()
        .filter(|&v| v >= band_lo)
        .fold(core_lo, f64::min);
    let mut hi = all
        .iter()
        .copied()
        .filter(|&v| v <= band_hi)
        .fold(core_hi, f64::max);
    if hi - lo <= 1e-9 * scale.max(f64::MIN_POSITIVE) {
        let mid = 0.5 * (lo + hi);
        let half = if scale > 0.0 { 0.05 * scale } else { 1.0 };
        lo = mid - half;
        hi = mid + half;
    }
    let width = hi - lo;
    let padded_lo = lo - 0.06 * width;
    Span {
        lo: if lo > 0.0 && padded_lo < 0.0 {
            0.0
        } else {
            padded_lo
        },
        hi: hi + top_pad * width,
    }
}

// ---------------------------------------------------------------------------
// Legends

/// How a legend entry is pictured.
#[derive(Debug, Clone, Copy)]
enum Swatch {
    /// A line, optionally dashed, optionally with a dot.
    Line {
        color: RGBColor,
        dashed: bool,
        dot: bool,
    },
    /// A dotted line.
    Dotted(RGBColor),
    /// A vertical dashed line.
    Vertical(RGBColor),
    /// A shaded band with a cross (divergence).
    Divergent,
    /// A filled triangle pointing up (off-scale value).
    OffScale(RGBColor),
    /// A hollow circle (non-finite value).
    Hollow(RGBColor),
    /// A filled dot.
    Dot(RGBColor),
    /// A hollow triangle pointing down (clamped value).
    Clamped(RGBColor),
    /// A thick translucent vertical bar (a gap).
    Bar(RGBColor),
}

struct LegendEntry {
    swatch: Swatch,
    label: String,
}

impl LegendEntry {
    fn new(swatch: Swatch, label: impl Into<String>) -> Self {
        Self {
            swatch,
            label: label.into(),
        }
    }
}

const LEGEND_PAD: i32 = 8;
const SWATCH_W: i32 = 30;
const SWATCH_GAP: i32 = 8;

/// Column layout of a legend that fits a given height.
struct LegendLayout {
    rows: usize,
    col_w: i32,
    width: u32,
    font_size: u32,
    shown: usize,
}

/// Lays a legend out in as many columns as its height needs, within
/// `max_width`, shrinking the font and finally dropping entries if it must.
fn legend_layout<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    height: u32,
    max_width: u32,
    font_size: u32,
) -> Result<LegendLayout, DrawingAreaErrorKind<DB::ErrorType>> {
    let n = entries.len();
    if n == 0 {
        return Ok(LegendLayout {
            rows: 0,
            col_w: 0,
            width: 0,
            font_size,
            shown: 0,
        });
    }
    let mut last = None;
    for font_size in [font_size, font_size - 3, font_size - 5] {
        let row_h = font_size as i32 + 6;
        let max_rows =
            (((height as i32) - 2 * LEGEND_PAD - CHART_MARGIN as i32) / row_h).max(1) as usize;
        let mut text_w = 0;
        for e in entries {
            text_w = text_w.max(area.estimate_text_size(&e.label, &font(font_size))?.0 as i32);
        }
        let col_w = SWATCH_W + SWATCH_GAP + text_w + LEGEND_PAD;
        let cols = n.div_ceil(max_rows);
        let rows = n.div_ceil(cols);
        let width = (cols as i32 * col_w + 2 * LEGEND_PAD + CHART_MARGIN as i32) as u32;
        let fits_cols =
            ((max_width as i32 - 2 * LEGEND_PAD - CHART_MARGIN as i32) / col_w).max(1) as usize;
        let layout = LegendLayout {
            rows,
            col_w,
            width,
            font_size,
            shown: n,
        };
        if width <= max_width {
            return Ok(layout);
        }
        let shown = (fits_cols * max_rows).min(n);
        last = Some(LegendLayout {
            rows: max_rows.min(shown),
            width: (fits_cols as i32 * col_w + 2 * LEGEND_PAD + CHART_MARGIN as i32) as u32,
            shown,
            ..layout
        });
    }
    Ok(last.expect("at least one font size was tried"))
}

/// Draws a legend box at the top left of `area`.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    layout: &LegendLayout,
) -> DrawResult<DB> {
    if layout.shown == 0 {
        return Ok(());
    }
    let row_h = layout.font_size as i32 + 6;
    let cols = layout.shown.div_ceil(layout.rows.max(1));
    let x0 = 2;
    let y0 = CHART_MARGIN as i32;
    let w = cols as i32 * layout.col_w + 2 * LEGEND_PAD;
    let h = layout.rows as i32 * row_h + 2 * LEGEND_PAD - 4;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        WHITE.filled(),
    ))?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        BLACK.mix(0.3).stroke_width(1),
    ))?;
    let style = font(layout.font_size).pos(Pos::new(HPos::Left, VPos::Center));
    let truncated = layout.shown < entries.len();
    for (i, e) in entries.iter().take(layout.shown).enumerate() {
        let col = (i / layout.rows) as i32;
        let row = (i % layout.rows) as i32;
        let x = x0 + LEGEND_PAD + col * layout.col_w;
        let y = y0 + LEGEND_PAD + row * row_h + row_h / 2 - 2;
        if truncated && i + 1 == layout.shown {
            let more = entries.len() - layout.shown + 1;
            area.draw(&Text::new(format!("… {more} more"), (x, y), style.clone()))?;
            break;
        }
        draw_swatch(area, e.swatch, x, y)?;
        area.draw(&Text::new(
            e.label.clone(),
            (x + SWATCH_W + SWATCH_GAP, y),
            style.clone(),
        ))?;
    }
    Ok(())
}

fn draw_swatch<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    swatch: Swatch,
    x: i32,
    y: i32,
) -> DrawResult<DB> {
    let xm = x + SWATCH_W / 2;
    match swatch {
        Swatch::Line { color, dashed, dot } => {
            let pts = vec![(x, y), (x + SWATCH_W, y)];
            if dashed {
                area.draw(&DashedPathElement::new(pts, 7, 4, color.stroke_width(2)))?;
            } else {
                area.draw(&PathElement::new(pts, color.stroke_width(2)))?;
            }
            if dot {
                area.draw(&Circle::new((xm, y), 3, color.filled()))?;
            }
        }
        Swatch::Dotted(color) => {
            area.draw(&DashedPathElement::new(
                vec![(x, y), (x + SWATCH_W, y)],
                2,
                3,
                color.stroke_width(2),
            ))?;
        }
        Swatch::Vertical(color) => {
            area.draw(&DashedPathElement::new(
                vec![(xm, y - 8), (xm, y + 8)],
                4,
                3,
                color.stroke_width(2),
            ))?;
        }
        Swatch::Divergent => {
            area.draw(&Rectangle::new(
                [(x + 4, y - 8), (x + SWATCH_W - 4, y + 8)],
                RED_MARK.mix(0.12).filled(),
            ))?;
            area.draw(&Cross::new((xm, y), 5, RED_MARK.stroke_width(2)))?;
        }
        Swatch::OffScale(color) => {
            area.draw(&Polygon::new(
                vec![(xm, y - 6), (xm - 6, y + 5), (xm + 6, y + 5)],
                color.filled(),
            ))?;
        }
        Swatch::Hollow(color) => {
            area.draw(&Circle::new((xm, y), 4, color.stroke_width(2)))?;
        }
        Swatch::Dot(color) => {
            area.draw(&Circle::new((xm, y), 4, color.filled()))?;
        }
        Swatch::Clamped(color) => {
            area.draw(&PathElement::new(
                vec![
                    (xm - 6, y - 5),
                    (xm + 6, y - 5),
                    (xm, y + 6),
                    (xm - 6, y - 5),
                ],
                color.stroke_width(2),
            ))?;
        }
        Swatch::Bar(color) => {
            area.draw(&Rectangle::new(
                [(xm - 3, y - 8), (xm + 3, y + 8)],
                color.mix(0.45).filled(),
            ))?;
        }
    }
    Ok(())
}

/// Splits `area` into a chart part and a legend strip on its right (at most
/// `max_fraction` of the width), and draws the legend.
fn with_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    max_fraction: f64,
    font_size: u32,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, h) = area.dim_in_pixel();
    let max_width = (w as f64 * max_fraction) as u32;
    let layout = legend_layout(area, entries, h, max_width, font_size)?;
    if layout.shown == 0 {
        return Ok(area.clone());
    }
    let (chart, legend) = area.split_horizontally(w.saturating_sub(layout.width));
    draw_legend(&legend, entries, &layout)?;
    Ok(chart)
}

// ---------------------------------------------------------------------------
// Charts

/// How the y axis is labelled.
#[derive(Debug, Clone, Copy)]
enum YAxis {
    /// Plain numbers.
    Linear,
    /// The coordinate is a base-10 exponent, labelled `1e<k>`.
    Log10,
}

/// Draws a title centred at the top of `area` and returns the area below it.
fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let style = font(TITLE_SIZE).pos(Pos::new(HPos::Center, VPos::Top));
    let (_, h) = area.estimate_text_size(text, &style)?;
    let (w, _) = area.dim_in_pixel();
    area.draw(&Text::new(text.to_string(), ((w / 2) as i32, 10), style))?;
    Ok(area.split_vertically(h + 18).1)
}

/// The axes of a chart.
struct Axes<'s> {
    x: Span,
    y: Span,
    x_desc: &'s str,
    y_desc: &'s str,
    /// At most this many x ticks, fewer if the chart is narrow.
    x_labels: usize,
    y_axis: YAxis,
    y_labels: usize,
}

/// Builds a chart with a light grid and the given axes.
fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    axes: &Axes<'_>,
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let Axes {
        x,
        y,
        x_desc,
        y_desc,
        x_labels,
        y_axis,
        y_labels,
    } = *axes;
    let ticks = RangedCoordf64::from(y.lo..y.hi).key_points(y_labels);
    let linear = linear_tick_formatter(&ticks);
    let y_fmt = |v: &f64| match y_axis {
        YAxis::Linear => linear(v),
        YAxis::Log10 => fmt_log_tick(v),
    };
    let mut tick_w = 0;
    for t in &ticks {
        tick_w = tick_w.max(area.estimate_text_size(&y_fmt(t), &font(TICK_SIZE))?.0);
    }
    // Tick labels, tick marks, and the rotated description beside them.
    let y_area = (tick_w + 14 + DESC_SIZE + 14).max(64);
    let (w, _) = area.dim_in_pixel();
    let x_cap = ((w as i32 - y_area as i32 - 2 * CHART_MARGIN as i32) / 45).max(2) as usize;
    let mut chart = ChartBuilder::on(area)
        .margin(CHART_MARGIN)
        .x_label_area_size(52)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x.lo..x.hi, y.lo..y.hi)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style(font(DESC_SIZE))
        .label_style(font(TICK_SIZE))
        .x_labels(x_labels.min(x_cap))
        .y_labels(y_labels)
        .x_label_formatter(&fmt_int_tick)
        .y_label_formatter(&y_fmt)
        .bold_line_style(BLACK.mix(0.10))
        .light_line_style(BLACK.mix(0.03))
        .axis_style(BLACK.mix(0.8))
        .draw()?;
    Ok(chart)
}

/// Number of x labels for an integer axis over `span` so ticks fall on integers.
fn int_labels(span: Span, max: usize) -> usize {
    let whole = (span.hi.floor() - span.lo.ceil()).max(0.0) as usize + 1;
    whole.clamp(2, max)
}

/// Clips the segment `a`–`b` to `lo ≤ y ≤ hi`.
fn clip_segment(a: (f64, f64), b: (f64, f64), y: Span) -> Option<((f64, f64), (f64, f64))> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let dy = b.1 - a.1;
    for (p, q) in [(-dy, a.1 - y.lo), (dy, y.hi - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * (b.0 - a.0), a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Splits a polyline with gaps (`None`) into runs clipped to the y span.
fn clipped_runs(points: &[(f64, Option<f64>)], y: Span) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let (Some(ya), Some(yb)) = (w[0].1, w[1].1) else {
            if current.len() > 1 {
                runs.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        };
        match clip_segment((w[0].0, ya), (w[1].0, yb), y) {
            Some((p, q)) => {
                if current.last() != Some(&p) {
                    if current.len() > 1 {
                        runs.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(p);
                }
                current.push(q);
            }
            None => {
                if current.len() > 1 {
                    runs.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        runs.push(current);
    }
    runs
}

/// Draws one curve with gaps, clipped to the frame; values above or below
/// the y span become triangles at the frame edge. Returns whether any value
/// was off scale.
fn draw_curve<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    points: &[(f64, Option<f64>)],
    y: Span,
    color: RGBColor,
    dashed: bool,
    dots: bool,
) -> Result<bool, DrawingAreaErrorKind<DB::ErrorType>> {
    let style = color.stroke_width(2);
    for run in clipped_runs(points, y) {
        if dashed {
            chart.draw_series(DashedLineSeries::new(run, 7, 4, style))?;
        } else {
            chart.draw_series(LineSeries::new(run, style))?;
        }
    }
    let mut off_scale = false;
    for (i, &(x, v)) in points.iter().enumerate() {
        let Some(v) = v else { continue };
        if v > y.hi {
            off_scale = true;
            chart.draw_series(std::iter::once(
                EmptyElement::at((x, y.hi))
                    + Polygon::new(vec![(0, 1), (-5, 10), (5, 10)], color.filled()),
            ))?;
        } else if v < y.lo {
            off_scale = true;
            chart.draw_series(std::iter::once(
                EmptyElement::at((x, y.lo))
                    + Polygon::new(vec![(0, -1), (-5, -10), (5, -10)], color.filled()),
            ))?;
        } else {
            let isolated = (i == 0 || points[i - 1].1.is_none())
                && points.get(i + 1).is_none_or(|p| p.1.is_none());
            if dots || isolated {
                chart.draw_series(std::iter::once(Circle::new((x, v), 3, color.filled())))?;
            }
        }
    }
    Ok(off_scale)
}

/// Draws a dashed vertical line across the frame.
fn draw_vline<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x: f64,
    y: Span,
    color: RGBColor,
    dash: (u32, u32),
    width: u32,
) -> DrawResult<DB> {
    chart.draw_series(DashedLineSeries::new(
        vec![(x, y.lo), (x, y.hi)],
        dash.0,
        dash.1,
        color.stroke_width(width),
    ))?;
    Ok(())
}

/// Draws a dashed horizontal line across the frame.
fn draw_hline<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x: Span,
    y: f64,
    color: RGBColor,
    width: u32,
) -> DrawResult<DB> {
    chart.draw_series(DashedLineSeries::new(
        vec![(x.lo, y), (x.hi, y)],
        10,
        6,
        color.stroke_width(width),
    ))?;
    Ok(())
}

// ---------------------------------------------------------------------------
// Figure 1: gains

struct GainsFigure<'a> {
    panels: &'a [GainPanel],
}

impl Figure for GainsFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 400 * self.panels.len() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let areas = root.split_evenly((self.panels.len(), 1));
        for (panel, area) in self.panels.iter().zip(&areas) {
            let mut title = format!(
                "{}: K^i_1(T) and L^i_1(T) against the horizon T",
                panel.player
            );
            // The marker is explained once, in the title, to keep the legends narrow.
            if let Some(t) = panel.selected_horizon {
                title.push_str(&format!(" (dashed: selected T = {t})"));
            }
            let inner = titled(area, &title)?;
            let (w, _) = inner.dim_in_pixel();
            // K has more components than L, so it gets the wider half.
            let (left, right) = inner.split_horizontally(w * 29 / 50);
            draw_gain_chart(
                &left,
                panel,
                &panel.k_components,
                &panel.k_labels,
                "K",
                "K^i_1(T) components",
            )?;
            draw_gain_chart(
                &right,
                panel,
                &panel.l_components,
                &panel.l_labels,
                "L",
                "L^i_1(T) components",
            )?;
        }
        Ok(())
    }
}

fn draw_gain_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &GainPanel,
    components: &[Vec<f64>],
    labels: &[String],
    prefix: &str,
    y_desc: &str,
) -> DrawResult<DB> {
    let series: Vec<Vec<Option<f64>>> = components
        .iter()
        .map(|c| c.iter().map(|&v| v.is_finite().then_some(v)).collect())
        .collect();
    let x = horizon_span(panel.horizons.iter().copied().chain(panel.selected_horizon));
    // Gains move by several times their limit before they settle: show all of that.
    let y = robust_span(&series, &[], 0.06, 10.0);
    let off_scale = series.iter().flatten().flatten().any(|&v| !y.contains(v));

    let mut entries: Vec<LegendEntry> = (0..series.len())
        .map(|c| {
            let (color, dashed) = palette(c);
            let label = labels
                .get(c)
                .cloned()
                .unwrap_or_else(|| format!("{prefix}[{}]", c + 1));
            LegendEntry::new(
                Swatch::Line {
                    color,
                    dashed,
                    dot: false,
                },
                label,
            )
        })
        .collect();
    if off_scale {
        entries.push(LegendEntry::new(Swatch::OffScale(GREY), "off scale"));
    }

    let chart_area = with_legend(area, &entries, 0.45, GAIN_LEGEND_SIZE)?;
    let mut chart = build_chart(
        &chart_area,
        &Axes {
            x,
            y,
            x_desc: "horizon T",
            y_desc,
            x_labels: int_labels(x, 8),
            y_axis: YAxis::Linear,
            y_labels: 8,
        },
    )?;
    if let Some(t) = panel.selected_horizon {
        draw_vline(&mut chart, t as f64, y, DARK, (6, 4), 2)?;
    }
    let dots = panel.horizons.len() <= 25;
    for (c, s) in series.iter().enumerate() {
        let (color, dashed) = palette(c);
        let points: Vec<(f64, Option<f64>)> = panel
            .horizons
            .iter()
            .zip(s)
            .map(|(&t, &v)| (t as f64, v))
            .collect();
        draw_curve(&mut chart, &points, y, color, dashed, dots)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Figure 2: costs

struct CostsFigure<'a> {
    series: &'a [CostSeries],
}

impl Figure for CostsFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let area = titled(
            root,
            "closed-loop cost J̃^i(T) of the data-driven gains against the horizon T",
        )?;
        // Values at divergent or non-finite horizons are gaps.
        let values: Vec<Vec<Option<f64>>> = self
            .series
            .iter()
            .map(|s| {
                s.cost
                    .iter()
                    .zip(&s.divergent)
                    .map(|(c, &d)| c.filter(|v| v.is_finite() && !d))
                    .collect()
            })
            .collect();
        let known: Vec<f64> = self.series.iter().filter_map(|s| s.known_cost).collect();
        let x = horizon_span(self.series.iter().flat_map(|s| s.horizons.iter().copied()));
        let y = robust_span(&values, &known, 0.12, 1.0);
        let divergent: BTreeSet<usize> = self
            .series
            .iter()
            .flat_map(|s| {
                s.horizons
                    .iter()
                    .zip(&s.divergent)
                    .filter(|(_, &d)| d)
                    .map(|(&t, _)| t)
            })
            .collect();
        let non_finite = self.series.iter().any(|s| {
            s.cost
                .iter()
                .zip(&s.divergent)
                .any(|(c, &d)| !d && !c.is_some_and(f64::is_finite))
        });
        let off_scale = values.iter().flatten().flatten().any(|&v| !y.contains(v));

        let mut entries = Vec::new();
        for (i, s) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            entries.push(LegendEntry::new(
                Swatch::Line {
                    color,
                    dashed: false,
                    dot: true,
                },
                s.player.clone(),
            ));
            if s.known_cost.is_some_and(f64::is_finite) {
                entries.push(LegendEntry::new(
                    Swatch::Line {
                        color,
                        dashed: true,
                        dot: false,
                    },
                    format!("{}: J^i(x1), known game", s.player),
                ));
            }
        }
        if !divergent.is_empty() {
            entries.push(LegendEntry::new(Swatch::Divergent, "divergent"));
        }
        if non_finite {
            entries.push(LegendEntry::new(Swatch::Hollow(GREY), "non-finite cost"));
        }
        if off_scale {
            entries.push(LegendEntry::new(Swatch::OffScale(GREY), "off scale"));
        }

        let chart_area = with_legend(&area, &entries, 0.4, LEGEND_SIZE)?;
        let mut chart = build_chart(
            &chart_area,
            &Axes {
                x,
                y,
                x_desc: "horizon T",
                y_desc: "closed-loop cost J̃^i(T)",
                x_labels: int_labels(x, 12),
                y_axis: YAxis::Linear,
                y_labels: 10,
            },
        )?;

        for &t in &divergent {
            let t = t as f64;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(t - 0.5, y.lo), (t + 0.5, y.hi)],
                RED_MARK.mix(0.10).filled(),
            )))?;
        }
        for (i, s) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            if let Some(k) = s.known_cost.filter(|k| k.is_finite()) {
                draw_hline(&mut chart, x, k, color, 2)?;
            }
        }
        let dots = self
            .series
            .iter()
            .map(|s| s.horizons.len())
            .max()
            .unwrap_or(0)
            <= 60;
        for (i, (s, v)) in self.series.iter().zip(&values).enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let points: Vec<(f64, Option<f64>)> = s
                .horizons
                .iter()
                .zip(v)
                .map(|(&t, &c)| (t as f64, c))
                .collect();
            draw_curve(&mut chart, &points, y, color, false, dots)?;
            for ((&t, c), &d) in s.horizons.iter().zip(&s.cost).zip(&s.divergent) {
                if !d && !c.is_some_and(f64::is_finite) {
                    chart.draw_series(std::iter::once(
                        EmptyElement::at((t as f64, y.hi))
                            + Circle::new((0, 24), 4, color.stroke_width(2)),
                    ))?;
                }
            }
        }
        for &t in &divergent {
            chart.draw_series(std::iter::once(
                EmptyElement::at((t as f64, y.hi))
                    + Cross::new((0, 9), 5, RED_MARK.stroke_width(2)),
            ))?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// Singular values

struct SingularValuesFigure<'a> {
    plot: &'a SingularValuesPlot,
}

impl SingularValuesFigure<'_> {
    /// How many leading values to draw.
    fn shown(&self) -> usize {
        let n = self.plot.sigma.len();
        if n <= 400 {
            n
        } else {
            let r = self.plot.rank.max(self.plot.expected_rank.unwrap_or(0));
            (2 * r).max(r + 100).min(n)
        }
    }
}

impl Figure for SingularValuesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let p = self.plot;
        let n = p.sigma.len();
        let shown = self.shown();
        let sigma = &p.sigma[..shown];
        let mut title = format!(
            "singular values σ_k of the block Hankel matrix H_L (L = {}), rank {}",
            p.depth, p.rank
        );
        if shown < n {
            title.push_str(&format!(" (first {shown} of {n})"));
        }
        let area = titled(root, &title)?;

        let normal = |v: f64| v.is_finite() && v >= f64::MIN_POSITIVE;
        let threshold = (p.threshold.is_finite() && p.threshold > 0.0).then_some(p.threshold);
        let logs: Vec<f64> = sigma
            .iter()
            .copied()
            .filter(|&v| normal(v))
            .map(f64::log10)
            .chain(threshold.map(f64::log10))
            .collect();
        let (min_log, max_log) = if logs.is_empty() {
            (-1.0, 0.0)
        } else {
            (
                logs.iter().copied().fold(f64::INFINITY, f64::min),
                logs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        };
        let clamped = sigma.iter().any(|&v| !normal(v));
        let floor_log = (min_log - 1.0).floor();
        let lo = if clamped {
            floor_log - 0.5
        } else {
            (min_log - 0.3).floor()
        };
        let mut hi = (max_log + 0.3).ceil();
        if hi - lo < 2.0 {
            hi = lo + 2.0;
        }
        let y = Span { lo, hi };
        let x = Span {
            lo: 0.5,
            hi: shown.max(1) as f64 + 0.5,
        };
        let log_of = |v: f64| if normal(v) { v.log10() } else { floor_log };

        let rank = p.rank.min(n);
        let kept_any = rank > 0 && shown > 0;
        let dropped_any = shown > rank;
        let mut entries = Vec::new();
        if kept_any {
            entries.push(LegendEntry::new(
                Swatch::Dot(KEPT),
                format!("kept (k ≤ {rank})"),
            ));
        }
        if dropped_any {
            entries.push(LegendEntry::new(Swatch::Dot(DROPPED), "dropped"));
        }
        if clamped {
            entries.push(LegendEntry::new(
                Swatch::Clamped(GREY),
                format!("zero/subnormal, at 1e{}", floor_log as i64),
            ));
        }
        if let Some(t) = threshold {
            entries.push(LegendEntry::new(
                Swatch::Line {
                    color: RED_MARK,
                    dashed: true,
                    dot: false,
                },
                format!("threshold {}", fmt_num(t)),
            ));
        }
        entries.push(LegendEntry::new(
            Swatch::Vertical(DARK),
            format!("rank cut r = {rank}"),
        ));
        let gap = (rank >= 1 && rank < shown).then(|| (sigma[rank - 1], sigma[rank]));
        if let Some((a, b)) = gap {
            let label = if normal(b) {
                format!("gap σ_r/σ_r+1 = {}", fmt_num(a / b))
            } else {
                "gap σ_r/σ_r+1 = ∞".to_string()
            };
            entries.push(LegendEntry::new(Swatch::Bar(RED_MARK), label));
        }
        if let Some(e) = p.expected_rank {
            entries.push(LegendEntry::new(
                Swatch::Dotted(EXPECTED),
                format!("expected rank {e}"),
            ));
        }

        let chart_area = with_legend(&area, &entries, 0.4, LEGEND_SIZE)?;
        let decades = (hi - lo).round() as usize;
        let mut chart = build_chart(
            &chart_area,
            &Axes {
                x,
                y,
                x_desc: "index k",
                y_desc: "singular value σ_k",
                x_labels: int_labels(x, 12),
                y_axis: YAxis::Log10,
                y_labels: (decades + 1).clamp(2, 12),
            },
        )?;

        if let Some((a, b)) = gap {
            let xc = rank as f64 + 0.5;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(xc, log_of(b)), (xc, log_of(a))],
                RED_MARK.mix(0.35).stroke_width(7),
            )))?;
        }
        if let Some(t) = threshold {
            draw_hline(&mut chart, x, t.log10(), RED_MARK, 2)?;
        }
        if let Some(e) = p.expected_rank.filter(|&e| e <= shown) {
            draw_vline(&mut chart, e as f64 + 0.5, y, EXPECTED, (2, 4), 3)?;
        }
        if rank <= shown {
            draw_vline(&mut chart, rank as f64 + 0.5, y, DARK, (8, 5), 2)?;
        }
        chart.draw_series(LineSeries::new(
            sigma
                .iter()
                .enumerate()
                .map(|(i, &v)| ((i + 1) as f64, log_of(v))),
            BLACK.mix(0.25).stroke_width(1),
        ))?;
        let radius = if shown <= 100 { 4 } else { 3 };
        for (i, &v) in sigma.iter().enumerate() {
            let k = (i + 1) as f64;
            let color = if i < rank { KEPT } else { DROPPED };
            if normal(v) {
                chart.draw_series(std::iter::once(Circle::new(
                    (k, v.log10()),
                    radius,
                    color.filled(),
                )))?;
            } else {
                chart.draw_series(std::iter::once(
                    EmptyElement::at((k, floor_log))
                        + PathElement::new(
                            vec![(-6, -5), (6, -5), (0, 6), (-6, -5)],
                            color.stroke_width(2),
                        ),
                ))?;
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory under the system temp dir.
    fn test_dir(name: &str) -> PathBuf {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "ddgame-plot-{name}-{}-{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    /// Checks the PNG signature, the size in the IHDR chunk and the file size.
    fn assert_png(path: &Path, width: u32, height: u32) {
        let bytes = std::fs::read(path).expect("png written");
        assert!(
            bytes.len() > 10_000,
            "{} is only {} bytes",
            path.display(),
            bytes.len()
        );
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert_eq!((w, h), (width, height));
    }

    fn assert_svg(path: &Path, texts: &[&str]) {
        let svg = std::fs::read_to_string(path).expect("svg written");
        assert!(
            svg.len() > 2_000,
            "{} is only {} bytes",
            path.display(),
            svg.len()
        );
        assert!(svg.starts_with("<svg") || svg.contains("<svg"));
        for t in texts {
            assert!(svg.contains(t), "{} lacks {t:?}", path.display());
        }
    }

    fn sample_gains() -> Vec<GainPanel> {
        let horizons: Vec<usize> = (1..=40).collect();
        let panel = |player: &str, m: usize, d: usize, seed: f64| {
            let k_components = (0..m * d)
                .map(|c| {
                    let limit = ((c as f64 + seed) * 0.7).sin();
                    let a = 0.8 * ((c as f64) * 1.3 + seed).cos();
                    horizons
                        .iter()
                        .map(|&t| limit + a * 0.75f64.powi(t as i32))
                        .collect()
                })
                .collect();
            let l_components = (0..m)
                .map(|c| {
                    horizons
                        .iter()
                        .map(|&t| 0.3 * (c as f64 + 1.0) - 0.2 * 0.8f64.powi(t as i32))
                        .collect()
                })
                .collect();
            GainPanel {
                player: player.to_string(),
                horizons: horizons.clone(),
                k_components,
                k_labels: (1..=m * d).map(|c| format!("K[{c}]")).collect(),
                l_components,
                l_labels: (1..=m).map(|c| format!("L[{c}]")).collect(),
                selected_horizon: Some(23),
            }
        };
        let mut p1 = panel("P1", 2, 4, 0.0);
        // A blow-up at T = 1 and a non-finite value must not flatten the axis.
        p1.k_components[0][0] = 1e6;
        p1.k_components[1][3] = f64::NAN;
        let p2 = panel("P2", 1, 4, 1.0);
        vec![p1, p2]
    }

    fn sample_costs() -> Vec<CostSeries> {
        let horizons: Vec<usize> = (1..=50).collect();
        let series = |player: &str, known: f64, amp: f64| {
            let divergent: Vec<bool> = horizons.iter().map(|&t| t <= 4 || t == 9).collect();
            let cost = horizons
                .iter()
                .zip(&divergent)
                .map(|(&t, &d)| {
                    if d {
                        None
                    } else if t == 5 {
                        Some(1e9) // far off scale: a marker at the top edge
                    } else {
                        Some(known * (1.0 + amp * 0.85f64.powi(t as i32)))
                    }
                })
                .collect();
            CostSeries {
                player: player.to_string(),
                horizons: horizons.clone(),
                cost,
                divergent,
                known_cost: Some(known),
            }
        };
        let mut s1 = series("P1", 12.0, 3.0);
        s1.cost[30] = None; // a non-finite cost at a stable horizon
        let s2 = series("P2", 7.5, 2.0);
        vec![s1, s2]
    }

    fn sample_singular_values() -> SingularValuesPlot {
        let mut sigma: Vec<f64> = (0..12).map(|k| 80.0 * 0.6f64.powi(k)).collect();
        sigma.extend((0..10).map(|k| 3e-13 * 0.7f64.powi(k)));
        sigma.push(1e-310); // subnormal
        sigma.push(0.0);
        sigma.push(0.0);
        SingularValuesPlot {
            depth: 6,
            sigma,
            rank: 12,
            threshold: 1e-9,
            expected_rank: Some(12),
        }
    }

    #[test]
    fn gains_figure_writes_svg_and_png() {
        let dir = test_dir("gains");
        let panels = sample_gains();
        let paths = gains_figure(&dir.join("fig1"), &panels).unwrap();
        assert_eq!(paths, vec![dir.join("fig1.svg"), dir.join("fig1.png")]);
        assert_svg(
            &paths[0],
            &[
                "horizon T",
                "K^i_1(T) components",
                "L^i_1(T) components",
                "P1",
                "P2",
                "K[1]",
                "K[8]",
                "L[2]",
                "selected T = 23",
            ],
        );
        assert_png(&paths[1], 1000, 800);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn costs_figure_marks_divergence_and_gaps() {
        let dir = test_dir("costs");
        let paths = costs_figure(&dir.join("fig2"), &sample_costs()).unwrap();
        assert_svg(
            &paths[0],
            &[
                "horizon T",
                "closed-loop cost J̃^i(T)",
                "P1",
                "P2",
                "J^i(x1), known game",
                "divergent",
                "non-finite cost",
                "off scale",
            ],
        );
        assert_png(&paths[1], 1000, 600);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn singular_values_figure_clamps_zeros() {
        let dir = test_dir("sv");
        let paths = singular_values_figure(&dir.join("sv"), &sample_singular_values()).unwrap();
        assert_svg(
            &paths[0],
            &[
                "index k",
                "singular value σ_k",
                "kept",
                "dropped",
                "zero/subnormal",
                "threshold",
                "rank cut r = 12",
                "expected rank 12",
            ],
        );
        assert_png(&paths[1], 1000, 600);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn degenerate_inputs_still_render() {
        let dir = test_dir("degenerate");
        // No horizons at all, no components, constant data.
        let panels = [GainPanel {
            player: "solo".into(),
            horizons: vec![],
            k_components: vec![vec![]],
            k_labels: vec![],
            l_components: vec![],
            l_labels: vec![],
            selected_horizon: None,
        }];
        gains_figure(&dir.join("empty-gains"), &panels).unwrap();
        let all_divergent = [CostSeries {
            player: "P1".into(),
            horizons: vec![3, 4],
            cost: vec![None, None],
            divergent: vec![true, true],
            known_cost: None,
        }];
        costs_figure(&dir.join("all-divergent"), &all_divergent).unwrap();
        let constant = [CostSeries {
            player: "P1".into(),
            horizons: vec![1, 2, 3],
            cost: vec![Some(2.0); 3],
            divergent: vec![false; 3],
            known_cost: Some(2.0),
        }];
        costs_figure(&dir.join("constant"), &constant).unwrap();
        let zeros = SingularValuesPlot {
            depth: 1,
            sigma: vec![0.0; 4],
            rank: 0,
            threshold: 0.0,
            expected_rank: None,
        };
        singular_values_figure(&dir.join("zeros"), &zeros).unwrap();
        let none = SingularValuesPlot {
            sigma: vec![],
            ..zeros
        };
        singular_values_figure(&dir.join("none"), &none).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn stem_with_dots_gets_extensions_appended() {
        let dir = test_dir("dots");
        let paths = costs_figure(&dir.join("nested/fig.v2"), &sample_costs()).unwrap();
        assert_eq!(
            paths,
            vec![dir.join("nested/fig.v2.svg"), dir.join("nested/fig.v2.png")]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn inconsistent_data_is_rejected_with_the_path() {
        let dir = test_dir("invalid");
        let mut costs = sample_costs();
        costs[0].divergent.pop();
        let err = costs_figure(&dir.join("bad"), &costs).unwrap_err();
        assert!(matches!(err, PlotError::InvalidData { .. }));
        assert!(err.to_string().contains("bad"), "{err}");
        let mut panels = sample_gains();
        panels[1].horizons.swap(0, 1);
        assert!(gains_figure(&dir.join("bad"), &panels).is_err());
        assert!(gains_figure(&dir.join("bad"), &[]).is_err());
        assert!(!dir.exists(), "nothing is written for invalid data");
    }

    #[test]
    fn robust_span_ignores_blow_ups() {
        let mut s: Vec<Option<f64>> = (1..=30).map(|t| Some(10.0 + 1.0 / t as f64)).collect();
        s[0] = Some(1e12);
        let span = robust_span(&[s], &[10.0], 0.0, 1.0);
        assert!(span.hi < 30.0 && span.lo >= 0.0, "{span:?}");
        assert!(span.contains(10.0) && span.contains(10.5));
    }

    #[test]
    fn clipping_keeps_segments_inside() {
        let y = Span { lo: 0.0, hi: 1.0 };
        let runs = clipped_runs(
            &[
                (0.0, Some(0.5)),
                (1.0, Some(3.0)),
                (2.0, Some(0.5)),
                (3.0, None),
            ],
            y,
        );
        assert_eq!(runs.len(), 2);
        for run in &runs {
            assert!(run.iter().all(|p| y.contains(p.1)));
        }
        assert_eq!(runs[0][1], (0.2, 1.0));
    }

    #[test]
    fn number_formats() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(12.5), "12.5");
        assert_eq!(fmt_num(1e-9), "1e-9");
        assert_eq!(fmt_num(9.675e11), "9.675e11");
        assert_eq!(fmt_log_tick(&-3.0), "1e-3");
        let f = linear_tick_formatter(&[0.0, 0.05, 0.1, 0.15]);
        assert_eq!(
            (f(&0.05), f(&0.1), f(&0.0)),
            ("0.05".into(), "0.10".into(), "0".into())
        );
        let f = linear_tick_formatter(&[1.0e6, 1.5e6, 2.0e6]);
        assert_eq!(f(&1.5e6), "1.5e6");
        let f = linear_tick_formatter(&[100000.0, 102000.0]);
        assert_eq!(f(&102000.0), "102000");
        let f = linear_tick_formatter(&[1e-14, 1.2e-14, 1.4e-14]);
        assert_eq!(f(&1.2e-14), "1.2e-14");
        assert_eq!(fmt_int_tick(&2.5), "");
    }

    /// Writes sample figures to `<temp>/ddgame-plot-samples` for inspection:
    /// `cargo test -p ddgame-cli plot -- --ignored`.
    #[test]
    #[ignore]
    fn write_samples() {
        let dir = std::env::temp_dir().join("ddgame-plot-samples");
        gains_figure(&dir.join("fig1-gains"), &sample_gains()).unwrap();
        costs_figure(&dir.join("fig2-costs"), &sample_costs()).unwrap();
        singular_values_figure(&dir.join("singular-values"), &sample_singular_values()).unwrap();

        // Stress cases: many components, many singular values, long sweeps.
        let horizons: Vec<usize> = (1..=200).collect();
        let many = GainPanel {
            player: "a player with a long name".into(),
            k_components: (0..24)
                .map(|c| {
                    horizons
                        .iter()
                        .map(|&t| (c as f64 * 0.4).sin() * (1.0 - 0.97f64.powi(t as i32)))
                        .collect()
                })
                .collect(),
            k_labels: (0..24)
                .map(|c| format!("K[{},{}]", c / 6 + 1, c % 6 + 1))
                .collect(),
            l_components: vec![horizons.iter().map(|&t| 1e-4 * t as f64).collect()],
            l_labels: vec!["L[1]".into()],
            horizons: horizons.clone(),
            selected_horizon: None,
        };
        gains_figure(&dir.join("fig1-gains-many"), &[many]).unwrap();
        let long = CostSeries {
            player: "P1".into(),
            cost: horizons
                .iter()
                .map(|&t| (t % 17 != 0).then(|| 1e5 + 1e5 * 0.9f64.powi(t as i32)))
                .collect(),
            divergent: horizons.iter().map(|&t| t < 20 || t % 37 == 0).collect(),
            horizons: horizons.clone(),
            known_cost: Some(1e5),
        };
        costs_figure(&dir.join("fig2-costs-long"), &[long]).unwrap();
        let mut sigma: Vec<f64> = (0..40).map(|k| 1e3 * 0.8f64.powi(k)).collect();
        sigma.extend((0..560).map(|k| 1e-9 * 0.99f64.powi(k)));
        let long_sv = SingularValuesPlot {
            depth: 30,
            sigma,
            rank: 40,
            threshold: 1e-6,
            expected_rank: Some(38),
        };
        singular_values_figure(&dir.join("singular-values-long"), &long_sv).unwrap();
    }
}
