//! Drawing a figure on both backends, and writing the files atomically.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axes::DrawError;
use crate::style::Style;
use crate::text::{self, TextFix};
use crate::{FigureError, FigureOptions};

/// A value range of a chart axis, in data units (also on a log axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// The low end.
    pub lo: f64,
    /// The high end.
    pub hi: f64,
}

impl Range {
    /// Whether `v` lies in the range.
    pub fn contains(&self, v: f64) -> bool {
        v >= self.lo && v <= self.hi
    }
}

/// A vertical marker drawn in a chart (a horizon, a rank cut, an order).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// What it marks, as its legend or label says.
    pub label: String,
    /// Its x in data units.
    pub x: f64,
    /// Its x in px of the SVG.
    pub px: i32,
}

/// What one chart of a figure shows: for tests, and for callers that annotate the files.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The chart's name (e.g. `"K¹₁(T)"`, `"J̃(T)"`, `"σₖ"`).
    pub name: String,
    /// The x range shown.
    pub x: Range,
    /// The y range shown, in data units.
    pub y: Range,
    /// Whether the y axis is logarithmic.
    pub log_y: bool,
    /// The plotting area in px of the SVG: (left, top, right, bottom).
    pub frame: (i32, i32, i32, i32),
    /// How many values lie off the frame (drawn as triangles at its edge).
    pub off_frame: usize,
    /// The vertical markers drawn.
    pub markers: Vec<Marker>,
}

/// A drawn figure: the SVG text, the PNG bytes, and what the charts show.
#[derive(Debug, Clone)]
pub struct Figure {
    /// The SVG document.
    pub svg: String,
    /// The PNG file.
    pub png: Vec<u8>,
    /// The PNG's size in pixels.
    pub png_size: (u32, u32),
    /// The SVG's size in px.
    pub size: (u32, u32),
    /// Each chart, in drawing order.
    pub panels: Vec<Panel>,
}

impl Figure {
    /// Writes `<stem>.svg` and `<stem>.png` (creating the folder if needed) and returns their
    /// paths. Each file is written to a temporary file in the same folder, flushed to disk and
    /// renamed over the target, so it appears whole or not at all; on failure the previous
    /// file, if any, is left as it was and no temporary file remains.
    pub fn write(&self, stem: &Path) -> Result<Vec<PathBuf>, FigureError> {
        if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| FigureError::Io {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        let svg = with_extension(stem, "svg");
        let png = with_extension(stem, "png");
        write_atomic(&svg, self.svg.as_bytes())?;
        write_atomic(&png, &self.png)?;
        Ok(vec![svg, png])
    }
}

/// `stem` with `.ext` appended (a stem with dots keeps them).
fn with_extension(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Writes `bytes` to `path` through a temporary file in the same folder: written, synced,
/// then renamed over `path`. On failure the temporary file is removed and `path` untouched.
/// The one atomic writer of ddgame, [`ddgame_game::source::write_atomic`], with a figure error.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FigureError> {
    ddgame_game::source::write_atomic(path, bytes).map_err(|source| FigureError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// A figure that can be drawn on any backend.
pub(crate) trait Draw {
    /// The figure's name in errors.
    const NAME: &'static str;
    /// The default height in px.
    fn default_height(&self) -> u32 {
        420
    }
    /// Draws the figure on `root` and describes its charts.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        st: &Style,
    ) -> Result<Vec<Panel>, DrawError<DB>>;
}

/// Draws `fig` as SVG (1 pixel per px) and PNG (dpi / 96 pixels per px).
pub(crate) fn render<F: Draw>(fig: &F, opts: &FigureOptions) -> Result<Figure, FigureError> {
    let (size, png_size) = opts.sizes(fig.default_height())?;
    text::register()?;
    let draw_err = |format: &'static str| {
        move |e: String| FigureError::Draw {
            figure: F::NAME,
            format,
            message: e,
        }
    };
    let mut svg = String::new();
    let panels = {
        let root = TextFix::new(SVGBackend::with_string(&mut svg, size), false).into_drawing_area();
        let panels = draw_root(&root, fig, &Style::new(1.0, opts)).map_err(draw_err("SVG"))?;
        drop(root);
        panels
    };
    let mut pixels = vec![255u8; png_size.0 as usize * png_size.1 as usize * 3];
    {
        let root = TextFix::new(BitMapBackend::with_buffer(&mut pixels, png_size), true)
            .into_drawing_area();
        let scale = f64::from(png_size.0) / f64::from(size.0);
        draw_root(&root, fig, &Style::new(scale, opts)).map_err(draw_err("PNG"))?;
    }
    let png = encode_png(&pixels, png_size, opts.dpi).map_err(draw_err("PNG"))?;
    Ok(Figure {
        svg,
        png,
        png_size,
        size,
        panels,
    })
}

fn draw_root<DB: DrawingBackend, F: Draw>(
    root: &DrawingArea<DB, Shift>,
    fig: &F,
    st: &Style,
) -> Result<Vec<Panel>, String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = fig.draw(root, st).map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(panels)
}

/// An RGB image as PNG, with its resolution in the `pHYs` chunk.
fn encode_png(pixels: &[u8], (w, h): (u32, u32), dpi: f64) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let ppm = (dpi / 0.0254).round() as u32;
        enc.set_pixel_dims(Some(png::PixelDimensions {
            xppu: ppm,
            yppu: ppm,
            unit: png::Unit::Meter,
        }));
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(pixels).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
    }
    Ok(out)
}
