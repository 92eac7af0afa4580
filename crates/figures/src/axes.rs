//! Axes: the frame of a chart (which values it shows), ticks and their labels, and the
//! drawing helpers every chart shares (clipped curves, markers, reference lines).

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::notation::sup;
use crate::render::{Marker, Panel, Range};
use crate::style::{Dash, Role, Style, DARK};

/// The visible range of one axis, in axis coordinates (log10 of the value on a log axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Span {
    pub lo: f64,
    pub hi: f64,
}

impl Span {
    pub(crate) fn contains(&self, v: f64) -> bool {
        v >= self.lo && v <= self.hi
    }

    pub(crate) fn width(&self) -> f64 {
        self.hi - self.lo
    }
}

fn min_max(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// How a frame is chosen from the data.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Framing {
    /// How far beyond the values that must be seen the frame may reach to take in more data:
    /// a multiple of their magnitude on a linear axis, decades on a log axis.
    pub reach: f64,
    /// Take in every finite value.
    pub no_clip: bool,
    /// The axis is log10 (values are exponents).
    pub log: bool,
}

/// The frame of one axis: every value of `must`, and of `values` those within the reach of
/// `must` (every value when `no_clip`, and when `must` is empty the reach counts from all of
/// `values`), padded by 5 %.
pub(crate) fn frame(values: &[f64], must: &[f64], f: Framing) -> Span {
    let all = values.iter().chain(must).copied();
    let Some((all_lo, all_hi)) = min_max(all.clone()) else {
        return if f.log {
            Span { lo: -1.0, hi: 1.0 }
        } else {
            Span { lo: 0.0, hi: 1.0 }
        };
    };
    let (lo, hi) = if f.no_clip {
        (all_lo, all_hi)
    } else {
        let (m_lo, m_hi) = min_max(must.iter().copied()).unwrap_or((all_lo, all_hi));
        let reach = if f.log {
            f.reach
        } else {
            f.reach * m_lo.abs().max(m_hi.abs()).max(m_hi - m_lo)
        };
        let (band_lo, band_hi) = (m_lo - reach, m_hi + reach);
        all.filter(|v| v.is_finite() && *v >= band_lo && *v <= band_hi)
            .fold((m_lo, m_hi), |(lo, hi), v| (lo.min(v), hi.max(v)))
    };
    pad(lo, hi, f.log)
}

/// `lo..hi` padded by 5 % on each side, widened when (nearly) empty; a linear range of
/// positive values does not pad below zero.
pub(crate) fn pad(mut lo: f64, mut hi: f64, log: bool) -> Span {
    if log {
        if hi - lo < 0.5 {
            let mid = 0.5 * (lo + hi);
            lo = mid - 0.25;
            hi = mid + 0.25;
        }
    } else {
        let scale = lo.abs().max(hi.abs());
        if hi - lo <= 1e-9 * scale || hi - lo == 0.0 {
            let half = if scale > 0.0 { 0.05 * scale } else { 1.0 };
            let mid = 0.5 * (lo + hi);
            lo = mid - half;
            hi = mid + half;
        }
    }
    let p = 0.05 * (hi - lo);
    let padded_lo = if !log && lo >= 0.0 && lo - p < 0.0 {
        0.0
    } else {
        lo - p
    };
    Span {
        lo: padded_lo,
        hi: hi + p,
    }
}

/// The x range for horizons: the data range with half a step (at least) of padding.
pub(crate) fn horizon_span(horizons: impl IntoIterator<Item = usize>) -> Span {
    match min_max(horizons.into_iter().map(|t| t as f64)) {
        None => Span { lo: 0.0, hi: 1.0 },
        Some((lo, hi)) => {
            let p = (0.02 * (hi - lo)).max(0.5);
            Span {
                lo: lo - p,
                hi: hi + p,
            }
        }
    }
}

/// A log10 frame for values that may be zero: whole decades around the normal positive
/// values and `extra` (thresholds, edges), and, when some value is zero, subnormal or
/// negative, a floor a decade below them where such values are drawn.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LogFrame {
    pub span: Span,
    /// The exponent values without a logarithm are drawn at.
    pub floor: Option<f64>,
}

/// Whether `v` has a logarithm worth drawing.
pub(crate) fn normal(v: f64) -> bool {
    v.is_finite() && v >= f64::MIN_POSITIVE
}

impl LogFrame {
    pub(crate) fn new(values: &[f64], extra: &[f64]) -> LogFrame {
        let logs = values
            .iter()
            .chain(extra)
            .copied()
            .filter(|&v| normal(v))
            .map(f64::log10);
        let (lo, hi) = min_max(logs).unwrap_or((-1.0, 0.0));
        let floored = values.iter().any(|&v| !normal(v) && !v.is_nan());
        let floor = floored.then(|| (lo - 1.0).floor());
        let lo = match floor {
            Some(f) => f - 0.5,
            None => (lo - 0.3).floor(),
        };
        let mut hi = (hi + 0.3).ceil();
        if hi - lo < 2.0 {
            hi = lo + 2.0;
        }
        LogFrame {
            span: Span { lo, hi },
            floor,
        }
    }

    /// Where `v` is drawn: its exponent, or the floor.
    pub(crate) fn at(&self, v: f64) -> f64 {
        if normal(v) {
            v.log10()
        } else {
            self.floor.unwrap_or(self.span.lo)
        }
    }
}

// ---------------------------------------------------------------------------
// Ticks

/// How tick labels are written.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Labels {
    /// A name for each whole number 1, 2, … (categories).
    Names(Vec<String>),
    /// Whole numbers.
    Integer,
    /// Decimals with `precision` digits, or scientific when `plain` is false.
    Linear { precision: usize, plain: bool },
    /// The axis holds exponents: `10ᵏ` throughout when `powers` (whole decades over a wide
    /// range), else plain numbers where they are short.
    Log { powers: bool },
}

/// One axis of a chart: its range, where its ticks (and faint minor grid lines) go, and how
/// they are labelled. It is a plotters coordinate, so the mesh draws exactly these ticks.
#[derive(Debug, Clone)]
pub(crate) struct Axis {
    pub span: Span,
    pub major: Vec<f64>,
    pub minor: Vec<f64>,
    pub labels: Labels,
}

impl Axis {
    /// A linear axis with about `max` ticks.
    pub(crate) fn linear(span: Span, max: usize) -> Axis {
        let major = linear_ticks(span, max, false);
        let labels = linear_labels(&major);
        Axis {
            span,
            major,
            minor: Vec::new(),
            labels,
        }
    }

    /// Categories 1…n named by `names`, one tick each.
    pub(crate) fn names(names: Vec<String>) -> Axis {
        let n = names.len().max(1);
        Axis {
            span: Span {
                lo: 0.4,
                hi: n as f64 + 0.6,
            },
            major: (1..=names.len()).map(|i| i as f64).collect(),
            minor: Vec::new(),
            labels: Labels::Names(names),
        }
    }

    /// An axis of whole numbers (horizons, indices) with at most `max` ticks.
    pub(crate) fn integer(span: Span, max: usize) -> Axis {
        Axis {
            span,
            major: linear_ticks(span, max, true),
            minor: Vec::new(),
            labels: Labels::Integer,
        }
    }

    /// A log10 axis over `span` (exponents) with at most about `max` labelled ticks.
    pub(crate) fn log(span: Span, max: usize) -> Axis {
        let (major, minor) = log_ticks(span, max);
        let decades_only = major.iter().all(|v| v.fract() == 0.0);
        let wide = major.iter().any(|&v| !(-3.0..=4.0).contains(&v));
        Axis {
            span,
            major,
            minor,
            labels: Labels::Log {
                powers: decades_only && wide,
            },
        }
    }

    /// The label of the tick at `v`.
    pub(crate) fn label(&self, v: f64) -> String {
        match &self.labels {
            Labels::Names(names) => {
                let k = v.round();
                if (v - k).abs() < 1e-6 && k >= 1.0 {
                    names.get(k as usize - 1).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            }
            Labels::Integer => {
                if (v - v.round()).abs() < 1e-6 {
                    minus(&format!("{}", v.round() as i64))
                } else {
                    String::new()
                }
            }
            &Labels::Linear { precision, plain } => {
                let step = tick_step(&self.major);
                if v.abs() < step * 1e-3 {
                    "0".into()
                } else if plain {
                    minus(&format!("{v:.precision$}"))
                } else {
                    sci(v, precision)
                }
            }
            &Labels::Log { powers } => log_label(v, powers),
        }
    }

    /// The widest tick label, in backend pixels.
    pub(crate) fn label_width(&self, st: &Style) -> i32 {
        self.major
            .iter()
            .map(|&v| st.width(&self.label(v), Role::Tick))
            .max()
            .unwrap_or(0)
    }
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let w = self.span.width();
        if w == 0.0 {
            return (limit.0 + limit.1) / 2;
        }
        let t = (v - self.span.lo) / w;
        let len = f64::from(limit.1 - limit.0);
        let p = f64::from(limit.0) + len * t;
        p.clamp(-1e7, 1e7).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.span.lo..self.span.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format(v: &f64) -> String {
        format!("{v}")
    }

    fn format_ext(&self, v: &f64) -> String {
        self.label(*v)
    }
}

/// A typographic minus sign for `-`.
pub(crate) fn minus(s: &str) -> String {
    s.replace('-', "−")
}

/// `v` as `1.5×10⁻³` with `precision` digits after the point.
fn sci(v: f64, precision: usize) -> String {
    let s = format!("{v:.precision$e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let m = if m.contains('.') {
        m.trim_end_matches('0').trim_end_matches('.')
    } else {
        m
    };
    if m == "1" {
        format!("10{}", sup(e))
    } else if m == "-1" {
        format!("−10{}", sup(e))
    } else {
        format!("{}×10{}", minus(m), sup(e))
    }
}

/// A number for a legend or a note: plain when moderate, `a×10ᵏ` otherwise, four digits.
pub(crate) fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if !v.is_finite() {
        format!("{v}")
    } else if (1e-3..1e5).contains(&v.abs()) {
        let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.digits$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        minus(&s)
    } else {
        sci(v, 3)
    }
}

fn tick_step(ticks: &[f64]) -> f64 {
    let step = ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    if step.is_finite() {
        step
    } else {
        ticks.first().map_or(1.0, |t| t.abs().max(1e-300))
    }
}

/// Plain decimals, or scientific notation for large or tiny values, with just enough digits
/// to tell the ticks apart.
fn linear_labels(ticks: &[f64]) -> Labels {
    let step = tick_step(ticks);
    let max_abs = ticks.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    let plain = max_abs < 1e6 && step >= 1e-4;
    let tol = step * 1e-3;
    let precision = (0..=8)
        .find(|&p| {
            ticks.iter().all(|&t| {
                let s = if plain {
                    format!("{t:.p$}")
                } else {
                    format!("{t:.p$e}")
                };
                s.parse::<f64>().is_ok_and(|back| (back - t).abs() <= tol)
            })
        })
        .unwrap_or(8);
    Labels::Linear { precision, plain }
}

/// A step of 1, 2, 2.5 or 5 × 10ᵏ giving at most `max` steps over `width`.
fn nice_step(width: f64, max: usize, integer: bool) -> f64 {
    let raw = width / max.max(1) as f64;
    if !(raw > 0.0 && raw.is_finite()) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let steps: &[f64] = if integer && mag < 10.0 {
        &[1.0, 2.0, 5.0, 10.0]
    } else {
        &[1.0, 2.0, 2.5, 5.0, 10.0]
    };
    let step = steps
        .iter()
        .map(|m| m * mag)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag);
    if integer {
        step.max(1.0).round()
    } else {
        step
    }
}

/// Multiples of a nice step within `span`, at most about `max` of them.
fn linear_ticks(span: Span, max: usize, integer: bool) -> Vec<f64> {
    let step = nice_step(span.width(), max, integer);
    let first = (span.lo / step).ceil();
    let last = (span.hi / step).floor();
    if !(first.is_finite() && last.is_finite()) || last - first > 1000.0 {
        return vec![span.lo, span.hi];
    }
    let mut ticks: Vec<f64> = (first as i64..=last as i64)
        .map(|k| {
            let t = k as f64 * step;
            if t.abs() < step * 1e-9 {
                0.0
            } else {
                t
            }
        })
        .collect();
    if ticks.is_empty() {
        ticks.push(0.5 * (span.lo + span.hi));
    }
    ticks
}

/// Ticks of a log10 axis: whole decades (every k-th when there are many), or 1-2-5 steps
/// within decades when the axis spans few; minor grid lines at 2…9 × 10ᵏ.
fn log_ticks(span: Span, max: usize) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = (span.lo, span.hi);
    if !(lo.is_finite() && hi.is_finite()) || hi - lo > 4000.0 {
        return (vec![lo, hi], Vec::new());
    }
    let decades: Vec<i64> = (lo.ceil() as i64..=hi.floor() as i64).collect();
    let within = |v: f64| v >= lo - 1e-9 && v <= hi + 1e-9;
    let minors = || -> Vec<f64> {
        (lo.floor() as i64..=hi.ceil() as i64)
            .flat_map(|k| (2..10).map(move |m| k as f64 + (m as f64).log10()))
            .filter(|&v| within(v))
            .collect()
    };
    if decades.len() >= 4 {
        let every = decades.len().div_ceil(max.max(1)) as i64;
        let major = decades
            .iter()
            .filter(|&&k| k.rem_euclid(every) == 0)
            .map(|&k| k as f64)
            .collect();
        let minor = if every == 1 && decades.len() <= 8 {
            minors()
        } else {
            Vec::new()
        };
        return (major, minor);
    }
    for mantissas in [&[1.0f64, 2.0, 5.0][..], &[1.0f64, 2.0, 3.0, 5.0, 7.0][..]] {
        let major: Vec<f64> = (lo.floor() as i64..=hi.ceil() as i64)
            .flat_map(|k| mantissas.iter().map(move |m| k as f64 + m.log10()))
            .filter(|&v| within(v))
            .collect();
        if major.len() >= 3 || mantissas.len() == 5 {
            if major.len() > max + 2 {
                break;
            }
            let minor = minors()
                .into_iter()
                .filter(|v| !major.iter().any(|m| (m - v).abs() < 1e-9))
                .collect();
            return (major, minor);
        }
    }
    (decades.iter().map(|&k| k as f64).collect(), minors())
}

/// The label of a log tick at exponent `v`: `10ᵏ` at whole decades when `powers` or outside
/// 0.001–10 000, plain numbers otherwise.
pub(crate) fn log_label(v: f64, powers: bool) -> String {
    let x = 10f64.powf(v);
    let k = v.round();
    if (v - k).abs() < 1e-9 && (powers || !(-3.0..=4.0).contains(&k)) {
        format!("10{}", sup(&format!("{}", k as i64)))
    } else if (1e-3..1e5).contains(&x) {
        fmt_num(x)
    } else {
        sci(x, 0)
    }
}

// ---------------------------------------------------------------------------
// Charts

/// A chart whose axes are [`Axis`] coordinates.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

/// The error of drawing on backend `DB`.
pub(crate) type DrawError<DB> = DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>;

/// A short label over the frame at `x` (a horizon, a rank cut), beside its marker line.
#[derive(Debug, Clone)]
pub(crate) struct Tag {
    pub x: f64,
    pub text: String,
    pub color: RGBColor,
    pub side: Side,
}

/// Builds a chart filling `area` with a light grid at the ticks, tick labels, the axis names
/// `x_desc` (none on charts stacked above others) and `y_desc`, and the `tags` above the
/// frame (in as many rows as they need not to overlap).
pub(crate) fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    st: &Style,
    x: Axis,
    y: Axis,
    x_desc: Option<&str>,
    y_desc: &str,
    tags: &[Tag],
) -> Result<Chart<'a, DB>, DrawError<DB>> {
    let tick = st.px(4.0);
    let tick_em = st.em(Role::Tick);
    let body = st.em(Role::Body);
    let y_area =
        st.width("0", Role::Tick).max(y.label_width(st)) + 2 * tick + (1.45 * body).round() as i32;
    let x_area = 2 * tick
        + (1.15 * tick_em).round() as i32
        + if x_desc.is_some() {
            (1.25 * body).round() as i32
        } else {
            0
        };
    let margin_right = st.ems(0.9);
    // Where the tags go: the frame's pixel columns are known before it is built.
    let (w, _) = area.dim_in_pixel();
    let (left, right) = (y_area, w as i32 - margin_right);
    let px_of = |v: f64| {
        let t = (v - x.span.lo) / x.span.width();
        left + (t * f64::from(right - left)).round() as i32
    };
    let gap = st.px(3.0);
    let mut placed: Vec<(usize, i32, HPos, &Tag)> = Vec::new();
    let mut taken: Vec<(usize, i32, i32)> = Vec::new();
    for tag in tags {
        let px = px_of(tag.x);
        let tw = st.width(&tag.text, Role::Note);
        let side = match tag.side {
            Side::Right if px + gap + tw > w as i32 => Side::Left,
            Side::Left if px - gap - tw < 0 => Side::Right,
            s => s,
        };
        let (a, b, x0, h) = match side {
            Side::Right => (px + gap, px + gap + tw, px + gap, HPos::Left),
            Side::Left => (px - gap - tw, px - gap, px - gap, HPos::Right),
        };
        let row = (0..)
            .find(|r| {
                !taken
                    .iter()
                    .any(|&(tr, ta, tb)| tr == *r && a < tb + gap && ta < b + gap)
            })
            .unwrap_or(0);
        taken.push((row, a, b));
        placed.push((row, x0, h, tag));
    }
    let rows = placed.iter().map(|p| p.0 + 1).max().unwrap_or(0);
    let row_h = 1.2 * st.em(Role::Note);
    let margin_top = st.ems(0.6) + (rows as f64 * row_h).round() as i32;
    // Axis names cut to the frame's size on small charts.
    let (_, h) = area.dim_in_pixel();
    let plot_w = right - left;
    let plot_h = h as i32 - margin_top - x_area;
    let x_desc = x_desc.map(|d| st.fit(d, Role::Body, plot_w + margin_right));
    let y_desc = st.fit(y_desc, Role::Body, plot_h + margin_top);
    let (nx, ny) = (x.major.len(), y.major.len());
    let mut chart = ChartBuilder::on(area)
        .margin_top(margin_top)
        .margin_right(margin_right)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x, y)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_desc.as_str())
        .axis_desc_style(st.text(Role::Body))
        .label_style(st.text(Role::Tick))
        .x_labels(nx.max(1))
        .y_labels(ny.max(1))
        .set_all_tick_mark_size(tick)
        .bold_line_style(BLACK.mix(0.12).stroke_width(st.upx(1.0)))
        .light_line_style(BLACK.mix(0.05).stroke_width(st.upx(1.0)))
        .axis_style(st.stroke(DARK, 1.0));
    if let Some(d) = x_desc {
        mesh.x_desc(d.as_str());
    }
    mesh.draw()?;
    // Row 0 just above the frame, further rows above it.
    for (row, x0, h, tag) in placed {
        let y = margin_top - st.px(2.0) - ((row as f64 + 0.5) * row_h).round() as i32;
        let style = st
            .text_color(Role::Note, tag.color)
            .pos(Pos::new(h, VPos::Center));
        area.draw_text(&tag.text, &style, (x0, y))?;
    }
    Ok(chart)
}

/// The pixel rectangle of a chart's plotting area: (left, top, right, bottom).
pub(crate) fn frame_px<DB: DrawingBackend>(chart: &Chart<'_, DB>) -> (i32, i32, i32, i32) {
    let (x, y) = chart.plotting_area().get_pixel_range();
    (x.start, y.start, x.end, y.end)
}

// ---------------------------------------------------------------------------
// Curves and marks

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
pub(crate) fn clipped_runs(points: &[(f64, Option<f64>)], y: Span) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let flush = |current: &mut Vec<(f64, f64)>, runs: &mut Vec<Vec<(f64, f64)>>| {
        if current.len() > 1 {
            runs.push(std::mem::take(current));
        }
        current.clear();
    };
    for w in points.windows(2) {
        let (Some(ya), Some(yb)) = (w[0].1, w[1].1) else {
            flush(&mut current, &mut runs);
            continue;
        };
        match clip_segment((w[0].0, ya), (w[1].0, yb), y) {
            Some((p, q)) => {
                if current.last() != Some(&p) {
                    flush(&mut current, &mut runs);
                    current.push(p);
                }
                current.push(q);
            }
            None => flush(&mut current, &mut runs),
        }
    }
    flush(&mut current, &mut runs);
    runs
}

/// How a curve is drawn.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CurveStyle {
    pub color: RGBColor,
    pub dash: Dash,
    /// A dot at every value (else only at isolated values).
    pub dots: bool,
    pub width: f64,
}

/// Draws one curve with gaps, clipped to the frame; values above or below the frame become
/// triangles at its edge. Returns how many values were off the frame.
pub(crate) fn draw_curve<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    st: &Style,
    points: &[(f64, Option<f64>)],
    y: Span,
    c: CurveStyle,
) -> Result<usize, DrawError<DB>> {
    let style = st.stroke(c.color, c.width);
    for run in clipped_runs(points, y) {
        match c.dash {
            Some((on, off)) => {
                chart.draw_series(DashedLineSeries::new(run, st.upx(on), st.upx(off), style))?
            }
            None => chart.draw_series(LineSeries::new(run, style))?,
        };
    }
    let mut off = 0;
    let (a, b) = (st.px(4.5), st.px(9.0));
    for (i, &(x, v)) in points.iter().enumerate() {
        let Some(v) = v else { continue };
        if v > y.hi {
            off += 1;
            chart.draw_series(std::iter::once(
                EmptyElement::at((x, y.hi))
                    + Polygon::new(vec![(0, 1), (-a, b), (a, b)], c.color.filled()),
            ))?;
        } else if v < y.lo {
            off += 1;
            chart.draw_series(std::iter::once(
                EmptyElement::at((x, y.lo))
                    + Polygon::new(vec![(0, -1), (-a, -b), (a, -b)], c.color.filled()),
            ))?;
        } else {
            let isolated = (i == 0 || points[i - 1].1.is_none())
                && points.get(i + 1).is_none_or(|p| p.1.is_none());
            if c.dots || isolated {
                chart.draw_series(std::iter::once(Circle::new(
                    (x, v),
                    st.upx(2.6),
                    c.color.filled(),
                )))?;
            }
        }
    }
    Ok(off)
}

/// A line across the frame, solid or dashed (`dash` = (on, off) in px).
pub(crate) fn draw_line<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    st: &Style,
    from: (f64, f64),
    to: (f64, f64),
    color: RGBColor,
    width: f64,
    dash: Dash,
) -> Result<(), DrawError<DB>> {
    let style = st.stroke(color, width);
    match dash {
        None => chart.draw_series(std::iter::once(PathElement::new(vec![from, to], style)))?,
        Some((on, off)) => chart.draw_series(std::iter::once(DashedPathElement::new(
            vec![from, to],
            st.upx(on),
            st.upx(off),
            style,
        )))?,
    };
    Ok(())
}

/// Where a label sits beside a vertical marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    Left,
    Right,
}

/// A red dashed level across the frame at `y` (a threshold, a tolerance, a noise edge).
pub(crate) fn draw_level<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    st: &Style,
    x: Span,
    y: f64,
) -> Result<(), DrawError<DB>> {
    draw_line(
        chart,
        st,
        (x.lo, y),
        (x.hi, y),
        crate::style::RED,
        1.6,
        Some((7.0, 4.0)),
    )
}

/// One solid curve per player against the horizons, in the palette's colours (dots at every
/// value up to 60 horizons); `values[i][h]` is in axis coordinates. Returns how many values
/// were off the frame.
pub(crate) fn draw_player_curves<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    st: &Style,
    horizons: &[usize],
    values: &[Vec<Option<f64>>],
    y: Span,
) -> Result<usize, DrawError<DB>> {
    let mut off = 0;
    for (i, v) in values.iter().enumerate() {
        let points: Vec<(f64, Option<f64>)> = horizons
            .iter()
            .zip(v)
            .map(|(&t, &v)| (t as f64, v))
            .collect();
        let style = CurveStyle {
            color: crate::style::PALETTE[i % crate::style::PALETTE.len()],
            dash: None,
            dots: horizons.len() <= 60,
            width: 1.8,
        };
        off += draw_curve(chart, st, &points, y, style)?;
    }
    Ok(off)
}

/// A hollow triangle pointing down at (x, y): a value drawn at the floor of a log axis.
pub(crate) fn draw_floor_mark<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    st: &Style,
    at: (f64, f64),
    color: RGBColor,
) -> Result<(), DrawError<DB>> {
    let (a, b) = (st.px(5.0), st.px(5.0));
    chart.draw_series(std::iter::once(
        EmptyElement::at(at)
            + PathElement::new(
                vec![(-a, -b), (a, -b), (0, b), (-a, -b)],
                st.stroke(color, 1.6),
            ),
    ))?;
    Ok(())
}

/// A vertical marker line across the frame at `x`, returned as a [`Marker`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_marker<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    st: &Style,
    x: f64,
    y: Span,
    color: RGBColor,
    width: f64,
    dash: Dash,
    label: String,
) -> Result<Marker, DrawError<DB>> {
    draw_line(chart, st, (x, y.lo), (x, y.hi), color, width, dash)?;
    Ok(Marker {
        label,
        x,
        px: chart.backend_coord(&(x, y.lo)).0,
    })
}

/// How many leading singular values a spectrum shows: all up to 400, else
/// max(2r, r + 100) for the cut r.
pub(crate) fn shown_values(n: usize, r: usize) -> usize {
    if n <= 400 {
        n
    } else {
        (2 * r).max(r + 100).min(n)
    }
}

/// A spectrum σ₁, σ₂, … on a log axis: a thin guide line, the first `split` values as dots of
/// `kept`, the rest of `dropped`, values without a logarithm as floor marks.
pub(crate) fn draw_spectrum<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    st: &Style,
    sigma: &[f64],
    lf: &LogFrame,
    split: usize,
    (kept, dropped): (RGBColor, RGBColor),
) -> Result<(), DrawError<DB>> {
    if sigma.len() > 1 {
        chart.draw_series(LineSeries::new(
            sigma
                .iter()
                .enumerate()
                .map(|(i, &v)| ((i + 1) as f64, lf.at(v))),
            st.stroke(crate::style::GREY, 1.0),
        ))?;
    }
    let radius = if sigma.len() <= 100 { 3.5 } else { 2.5 };
    for (i, &v) in sigma.iter().enumerate() {
        let k = (i + 1) as f64;
        let color = if i < split { kept } else { dropped };
        if normal(v) {
            chart.draw_series(std::iter::once(Circle::new(
                (k, v.log10()),
                st.upx(radius),
                color.filled(),
            )))?;
        } else {
            draw_floor_mark(chart, st, (k, lf.at(v)), color)?;
        }
    }
    Ok(())
}

/// What a chart shows, for [`Panel`]: `y` in exponents when `log`.
pub(crate) fn panel<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    name: impl Into<String>,
    (x, y, log): (Span, Span, bool),
    off_frame: usize,
    markers: Vec<Marker>,
) -> Panel {
    let unlog = |v: f64| if log { 10f64.powf(v) } else { v };
    Panel {
        name: name.into(),
        x: Range { lo: x.lo, hi: x.hi },
        y: Range {
            lo: unlog(y.lo),
            hi: unlog(y.hi),
        },
        log_y: log,
        frame: frame_px(chart),
        off_frame,
        markers,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_take_in_what_must_be_seen() {
        let lin = Framing {
            reach: 3.0,
            no_clip: false,
            log: false,
        };
        // A blow-up far beyond the reach is left out; the values that must be seen are in.
        let f = frame(&[1e9, 0.5, 0.6, 0.7], &[0.6, 664.0], lin);
        assert!(
            f.contains(664.0) && f.contains(0.5) && !f.contains(1e9),
            "{f:?}"
        );
        let f = frame(
            &[1e9, 0.5],
            &[0.6],
            Framing {
                no_clip: true,
                ..lin
            },
        );
        assert!(f.contains(1e9));
        let f = frame(&[], &[], lin);
        assert_eq!(f, Span { lo: 0.0, hi: 1.0 });
        let f = frame(&[2.0, 2.0], &[], lin);
        assert!(f.lo < 2.0 && f.hi > 2.0);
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
    fn ticks_and_labels() {
        let a = Axis::linear(Span { lo: -0.55, hi: 0.5 }, 6);
        let labels: Vec<String> = a.major.iter().map(|&v| a.label(v)).collect();
        assert_eq!(labels, ["−0.4", "−0.2", "0", "0.2", "0.4"]);
        let a = Axis::integer(Span { lo: 0.5, hi: 50.5 }, 6);
        assert_eq!(a.major, [10.0, 20.0, 30.0, 40.0, 50.0]);
        let a = Axis::log(Span { lo: -14.2, hi: 2.8 }, 8);
        assert!(a.major.iter().all(|v| v.fract() == 0.0));
        assert_eq!(a.label(-14.0), "10⁻¹⁴");
        assert_eq!(a.label(2.0), "10²");
        let a = Axis::log(Span { lo: 0.6, hi: 2.95 }, 8);
        let labels: Vec<String> = a.major.iter().map(|&v| a.label(v)).collect();
        assert_eq!(labels, ["5", "10", "20", "50", "100", "200", "500"]);
        assert_eq!(fmt_num(4.7014e-11), "4.701×10⁻¹¹");
        assert_eq!(fmt_num(-0.158), "−0.158");
        assert_eq!(fmt_num(664.4078), "664.4");
    }
}
