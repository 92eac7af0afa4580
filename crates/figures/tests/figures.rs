//! The figures, checked on what they draw: frames and their ranges, markers and their
//! positions, label texts and their extents, sizes, and the files written.

use std::path::{Path, PathBuf};

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
use ddgame_figures::*;

// ---------------------------------------------------------------------------
// Reading the SVG back

/// One `<text>` element: its attributes and its content.
#[derive(Debug)]
struct SvgText {
    x: f64,
    y: f64,
    anchor: String,
    /// The baseline shift: "0.76em" (top), "0.5ex" (centre) or "-0.5ex" (bottom).
    dy: String,
    size: f64,
    rotated: bool,
    text: String,
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = tag[start..].find('"')? + start;
    Some(&tag[start..end])
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

fn texts(svg: &str) -> Vec<SvgText> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text ") {
        rest = &rest[i..];
        let close = rest.find('>').expect("text tag closes");
        let tag = &rest[..close];
        let end = rest.find("</text>").expect("text element ends");
        let text = unescape(rest[close + 1..end].trim());
        let num = |n: &str| attr(tag, n).map_or(0.0, |v| v.parse::<f64>().expect("a number"));
        out.push(SvgText {
            x: num("x"),
            y: num("y"),
            anchor: attr(tag, "text-anchor").unwrap_or("start").to_string(),
            dy: attr(tag, "dy").unwrap_or("").to_string(),
            size: num("font-size"),
            rotated: attr(tag, "transform").is_some_and(|t| t.starts_with("rotate(270")),
            text,
        });
        rest = &rest[end..];
    }
    out
}

fn all_text(svg: &str) -> Vec<String> {
    texts(svg).into_iter().map(|t| t.text).collect()
}

fn has_text(svg: &str, needle: &str) -> bool {
    all_text(svg).iter().any(|t| t.contains(needle))
}

/// The vertical segments (x, y0, y1) of polylines and lines stroked in `color`.
fn vertical_strokes(svg: &str, color: &str) -> Vec<(i32, i32, i32)> {
    let mut out = Vec::new();
    for tag in svg
        .split('<')
        .filter(|t| t.contains(&format!("stroke=\"{color}\"")))
    {
        if tag.starts_with("polyline") {
            let points: Vec<(i32, i32)> = attr(&format!(" {tag}"), "points")
                .unwrap_or("")
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect();
            for w in points.windows(2) {
                if w[0].0 == w[1].0 && w[0].1 != w[1].1 {
                    out.push((w[0].0, w[0].1.min(w[1].1), w[0].1.max(w[1].1)));
                }
            }
        }
    }
    out
}

/// The PNG's size from its IHDR chunk.
fn png_size(png: &[u8]) -> (u32, u32) {
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&png[12..16], b"IHDR");
    (
        u32::from_be_bytes(png[16..20].try_into().unwrap()),
        u32::from_be_bytes(png[20..24].try_into().unwrap()),
    )
}

/// The resolution in the pHYs chunk, in dots per inch.
fn png_dpi(png: &[u8]) -> Option<f64> {
    let i = png.windows(4).position(|w| w == b"pHYs")?;
    let ppm = u32::from_be_bytes(png[i + 4..i + 8].try_into().unwrap());
    (png[i + 12] == 1).then(|| f64::from(ppm) * 0.0254)
}

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The width of `text` at CSS font size `em`, as the figures measure it.
fn text_width(text: &str, em: f64) -> f64 {
    let font = FontRef::try_from_slice(FONT).unwrap();
    let per_em = font.height_unscaled() / font.units_per_em().unwrap();
    let scaled = font.as_scaled(PxScale::from((em as f32) * per_em));
    let mut w = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            w += scaled.kern(p, id);
        }
        w += scaled.h_advance(id);
        prev = Some(id);
    }
    f64::from(w)
}

/// Checks that every text of `fig` lies within its image.
fn assert_texts_inside(fig: &Figure) {
    let (w, h) = (f64::from(fig.size.0), f64::from(fig.size.1));
    for t in texts(&fig.svg) {
        let len = text_width(&t.text, t.size);
        let (a, b) = match t.anchor.as_str() {
            "middle" => (-0.5 * len, 0.5 * len),
            "end" => (-len, 0.0),
            _ => (0.0, len),
        };
        // Ascender to descender about the baseline, which dy shifts (DejaVu Sans: 0.76 em
        // above, 0.24 below; x-height 0.55 em).
        let base = match t.dy.as_str() {
            "0.76em" => 0.76 * t.size,
            "0.5ex" => 0.27 * t.size,
            "-0.5ex" => -0.27 * t.size,
            _ => 0.0,
        };
        let (d0, d1) = (base - 0.76 * t.size, base + 0.24 * t.size);
        let (x0, x1, y0, y1) = if t.rotated {
            // Turned to run upwards about (x, y): along −y, its depth along +x.
            (t.x + d0, t.x + d1, t.y - b, t.y - a)
        } else {
            (t.x + a, t.x + b, t.y + d0, t.y + d1)
        };
        assert!(
            x0 >= -1.0 && x1 <= w + 1.0 && y0 >= -1.0 && y1 <= h + 1.0,
            "{:?} at ({x0:.0}..{x1:.0}, {y0:.0}..{y1:.0}) leaves the {w} × {h} image",
            t.text
        );
    }
}

// ---------------------------------------------------------------------------
// Sample data: the shapes of the paper's example

fn horizons(n: usize) -> Vec<usize> {
    (1..=n).collect()
}

/// Costs like the paper's: divergent at T = 1, player 2's 664 at the selected T = 3, a peak
/// of 806 at T = 4, settling from T = 10 on.
fn paper_costs() -> CostsData {
    let hs = horizons(50);
    let p2 = |t: usize| match t {
        1 => Some(3.9e37),
        2 => Some(29.9),
        3 => Some(664.4),
        4 => Some(806.6),
        _ => Some(12.0 + 800.0 * 0.55f64.powi(t as i32 - 4)),
    };
    let p1 = |t: usize| match t {
        1 => Some(30.9),
        2 => Some(6.7),
        3 => Some(19.96),
        4 => Some(22.9),
        _ => Some(5.58 + 17.0 * 0.6f64.powi(t as i32 - 4)),
    };
    CostsData {
        players: vec![
            PlayerCosts {
                name: "player 1".into(),
                cost: hs.iter().map(|&t| p1(t)).collect(),
                known_cost: Some(5.58),
            },
            PlayerCosts {
                name: "player 2".into(),
                cost: hs.iter().map(|&t| p2(t)).collect(),
                known_cost: Some(12.02),
            },
        ],
        divergent: hs.iter().map(|&t| t == 1).collect(),
        horizons: hs,
        selected_horizon: Some(3),
        settled_horizon: Some(10),
    }
}

fn paper_window() -> WindowLayout {
    WindowLayout {
        t_ini: 2,
        inputs: vec![1, 1],
        outputs: 2,
    }
}

/// Gains of two one-input players over T = 1..40: entries settling from transients; player
/// 1's L has a transient of −0.158 at T = 2 against a tail within ±0.01.
fn sample_gains() -> GainsData {
    let hs = horizons(40);
    let player = |seed: f64, name: &str| PlayerGains {
        name: name.into(),
        k: hs
            .iter()
            .map(|&t| {
                vec![(0..8)
                    .map(|c| {
                        let limit = ((c as f64 + seed) * 0.7).sin();
                        limit + 0.8 * (c as f64 * 1.3 + seed).cos() * 0.7f64.powi(t as i32)
                    })
                    .collect()]
            })
            .collect(),
        l: hs
            .iter()
            .map(|&t| {
                vec![match t {
                    2 => -0.158,
                    _ => 0.01 * (t as f64).cos(),
                }]
            })
            .collect(),
    };
    GainsData {
        window: paper_window(),
        players: vec![player(0.0, "player 1"), player(1.0, "player 2")],
        horizons: hs,
        selected_horizon: Some(6),
        settled_horizon: Some(12),
    }
}

fn paper_probes() -> SingularValuesData {
    let probe = |depth: usize, rank: usize, len: usize, expected: usize| Probe {
        depth,
        singular_values: (0..len)
            .map(|k| {
                if k < rank {
                    400.0 * 0.8f64.powi(k as i32)
                } else {
                    3e-14
                }
            })
            .collect(),
        rank,
        threshold: 4.7e-11,
        expected_rank: Some(expected),
    };
    SingularValuesData {
        probes: vec![
            probe(166, 335, 335, 335),
            probe(1, 4, 4, 4),
            probe(2, 7, 8, 7),
            probe(3, 9, 12, 9),
        ],
        lag: 2,
        depth: None,
    }
}

fn opts() -> FigureOptions {
    FigureOptions::default()
}

/// A fresh folder under the system's temporary folder.
fn test_dir(name: &str) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "ddgame-figures-{name}-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

const DARK: &str = "#282828";
const VIOLET: &str = "#6E3CA0";

// ---------------------------------------------------------------------------
// Costs

#[test]
fn the_costs_frame_holds_the_selected_and_the_settled_horizon() {
    let data = paper_costs();
    for scale in [Scale::Auto, Scale::Linear, Scale::Log] {
        let fig = costs(
            &data,
            &FigureOptions {
                cost_scale: scale,
                ..opts()
            },
        )
        .unwrap();
        let p = &fig.panels[0];
        // Every cost at the selected (3) and the settled (10) horizon is inside the frame.
        for pl in &data.players {
            for t in [3, 10] {
                let v = pl.cost[t - 1].unwrap();
                assert!(
                    p.y.contains(v),
                    "{scale:?}: {v} at T = {t} outside {:?}",
                    p.y
                );
            }
            assert!(p.y.contains(pl.known_cost.unwrap()));
        }
        assert!(p.x.contains(3.0) && p.x.contains(10.0));
        // The divergent T = 1 is not a value: it does not stretch the frame.
        assert!(p.y.hi < 1e4, "{scale:?}: {:?}", p.y);
        assert_eq!(p.off_frame, 0, "{scale:?}");
        assert_eq!(p.log_y, scale != Scale::Linear, "{scale:?}");
    }
}

#[test]
fn both_horizons_are_marked_distinctly_inside_the_frame() {
    let fig = costs(&paper_costs(), &opts()).unwrap();
    let p = &fig.panels[0];
    let labels: Vec<&str> = p.markers.iter().map(|m| m.label.as_str()).collect();
    assert_eq!(labels, ["selected T = 3", "settled from T = 10"]);
    let (left, top, right, bottom) = p.frame;
    for (m, color) in p.markers.iter().zip([DARK, VIOLET]) {
        assert!(left < m.px && m.px < right, "{m:?} outside {:?}", p.frame);
        // A dashed line of the marker's colour at its x, spanning the frame's height.
        let dashes: Vec<_> = vertical_strokes(&fig.svg, color)
            .into_iter()
            .filter(|s| s.0 == m.px)
            .collect();
        assert!(dashes.len() > 5, "{m:?}: {} dashes", dashes.len());
        let lo = dashes.iter().map(|s| s.1).min().unwrap();
        let hi = dashes.iter().map(|s| s.2).max().unwrap();
        assert!(lo >= top - 1 && hi <= bottom + 1 && hi - lo > (bottom - top) * 9 / 10);
    }
    assert!(p.markers[0].px < p.markers[1].px);
    // Named in the legend and over the frame.
    let svg = &fig.svg;
    for t in [
        "selected T = 3",
        "settled from T = 10",
        "selected",
        "settled",
    ] {
        assert!(all_text(svg).iter().any(|s| s == t), "no label {t:?}");
    }
}

#[test]
fn equal_horizons_share_one_marker() {
    let mut data = paper_costs();
    data.settled_horizon = Some(3);
    let fig = costs(&data, &opts()).unwrap();
    let labels: Vec<&str> = fig.panels[0]
        .markers
        .iter()
        .map(|m| m.label.as_str())
        .collect();
    assert_eq!(labels, ["selected = settled T = 3"]);
}

#[test]
fn costs_labels_are_unicode_with_the_players_index() {
    let fig = costs(&paper_costs(), &opts()).unwrap();
    for t in ["J̃¹(T)", "J̃²(T)", "J¹(x₁)", "J²(x₁)", "divergent"] {
        assert!(has_text(&fig.svg, t), "no {t:?}");
    }
    assert!(!has_text(&fig.svg, "^i"), "pseudo-LaTeX left");
}

#[test]
fn a_clipped_cost_is_counted_and_no_clip_shows_it() {
    let mut data = paper_costs();
    // A huge, finite cost before the marked horizons, far beyond the reach.
    data.players[0].cost[1] = Some(1e12);
    let lin = FigureOptions {
        cost_scale: Scale::Linear,
        ..opts()
    };
    let fig = costs(&data, &lin).unwrap();
    assert_eq!(fig.panels[0].off_frame, 1);
    assert!(fig.panels[0].y.contains(664.4));
    assert!(has_text(&fig.svg, "beyond the frame"));
    let fig = costs(
        &data,
        &FigureOptions {
            no_clip: true,
            ..lin
        },
    )
    .unwrap();
    assert_eq!(fig.panels[0].off_frame, 0);
    assert!(fig.panels[0].y.contains(1e12));
}

// ---------------------------------------------------------------------------
// Gains

#[test]
fn the_gains_frame_keeps_transients() {
    let data = sample_gains();
    let fig = gains(&data, &opts()).unwrap();
    assert_eq!(fig.panels.len(), 4);
    let names: Vec<&str> = fig.panels.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["K¹₁(T)", "L¹₁(T)", "K²₁(T)", "L²₁(T)"]);
    // L(T = 2) = −0.158 before the marked horizons, against a tail within ±0.01.
    assert!(fig.panels[1].y.contains(-0.158), "{:?}", fig.panels[1].y);
    for p in &fig.panels {
        assert_eq!(p.off_frame, 0, "{}", p.name);
        assert_eq!(p.markers.len(), 2);
    }
    // Every K entry, at every horizon, is inside its frame.
    for (i, pl) in data.players.iter().enumerate() {
        let f = &fig.panels[2 * i];
        assert!(pl.k.iter().flatten().flatten().all(|&v| f.y.contains(v)));
    }
}

#[test]
fn a_blow_up_is_off_the_gains_frame_unless_no_clip() {
    let mut data = sample_gains();
    data.players[0].k[0][0][0] = 1e6;
    data.players[0].k[3][0][1] = f64::NAN;
    let fig = gains(&data, &opts()).unwrap();
    assert_eq!(fig.panels[0].off_frame, 1);
    assert!(fig.panels[0].y.hi < 10.0);
    assert!(has_text(&fig.svg, "beyond the frame"));
    let fig = gains(
        &data,
        &FigureOptions {
            no_clip: true,
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(fig.panels[0].off_frame, 0);
    assert!(fig.panels[0].y.contains(1e6));
}

#[test]
fn gain_entries_are_named_by_what_they_multiply() {
    let fig = gains(&sample_gains(), &opts()).unwrap();
    let texts = all_text(&fig.svg);
    let legend = [
        "u¹₋₁",
        "u²₋₁",
        "u¹₀",
        "u²₀",
        "y₋₁,₁",
        "y₋₁,₂",
        "y₀,₁",
        "y₀,₂",
    ];
    for l in legend {
        assert!(texts.iter().any(|t| t == l), "no legend entry {l:?}");
    }
    for t in ["K¹₁(T)", "K²₁(T)", "L¹₁(T)", "L²₁(T)", "entries of U₀(1)"] {
        assert!(has_text(&fig.svg, t), "no {t:?}");
    }
    assert!(
        !texts.iter().any(|t| t.starts_with("K[")),
        "old K[c] labels"
    );
    assert!(has_text(&fig.svg, "selected T = 6") && has_text(&fig.svg, "settled from T = 12"));
}

#[test]
fn players_with_several_inputs_get_a_dash_per_row() {
    let hs = horizons(5);
    let window = WindowLayout {
        t_ini: 1,
        inputs: vec![2, 1],
        outputs: 1,
    };
    let player = |m: usize| PlayerGains {
        name: format!("{m} inputs"),
        k: hs
            .iter()
            .map(|&t| vec![vec![0.1 * t as f64; 4]; m])
            .collect(),
        l: hs.iter().map(|_| vec![0.2; m]).collect(),
    };
    let data = GainsData {
        horizons: hs.clone(),
        window,
        players: vec![player(2), player(1)],
        selected_horizon: None,
        settled_horizon: None,
    };
    let fig = gains(&data, &opts()).unwrap();
    for t in [
        "u¹₀,₁",
        "u¹₀,₂",
        "u²₀",
        "y₀",
        "row 1 of Kⁱ₁, Lⁱ₁",
        "row 2 of Kⁱ₁, Lⁱ₁",
    ] {
        assert!(has_text(&fig.svg, t), "no {t:?}");
    }
    assert!(fig.panels.iter().all(|p| p.markers.is_empty()));
    // Wrong shapes are refused, naming the player.
    let mut bad = data.clone();
    bad.players[0].k[2].pop();
    let err = gains(&bad, &opts()).unwrap_err();
    assert!(err.to_string().contains("player 1"), "{err}");
}

// ---------------------------------------------------------------------------
// Singular values

#[test]
fn the_singular_values_show_the_depth_that_decides_the_order() {
    let data = paper_probes();
    assert_eq!(default_depth(&data.probes, 2), Some(3));
    assert_eq!(data.chosen().unwrap().depth, 3);
    let fig = singular_values(&data, &opts()).unwrap();
    assert!(
        has_text(&fig.svg, "H₃ (depth L = 3 = lag + 1)"),
        "{:?}",
        all_text(&fig.svg)
    );
    // Rank and expected rank agree: one cut, one label saying so; the gap written out.
    let p = &fig.panels[0];
    assert_eq!(p.markers.len(), 1);
    assert_eq!(p.markers[0].x, 9.5);
    for t in ["r = 9 = mL + n", "gap σ₉/σ₁₀", "threshold 4.7×10⁻¹¹"] {
        assert!(has_text(&fig.svg, t), "no {t:?}");
    }
    assert!(p.y.contains(3e-14) && p.y.contains(400.0) && p.y.contains(4.7e-11));
    // The deepest probe ≤ lag + 1 when lag + 1 was not probed; the shallowest otherwise.
    assert_eq!(default_depth(&data.probes[..3], 2), Some(2));
    assert_eq!(default_depth(&data.probes[..1], 2), Some(166));
    assert_eq!(default_depth(&[], 2), None);
}

#[test]
fn a_chosen_depth_is_drawn_and_a_missing_one_named() {
    let mut data = paper_probes();
    data.depth = Some(166);
    let fig = singular_values(&data, &opts()).unwrap();
    assert!(has_text(&fig.svg, "H₁₆₆ (depth L = 166)"));
    data.depth = Some(5);
    let err = singular_values(&data, &opts()).unwrap_err();
    assert!(
        err.to_string()
            .contains("no probe at depth L = 5; probed depths: 1, 2, 3, 166"),
        "{err}"
    );
}

#[test]
fn rank_and_expected_rank_apart_keep_apart() {
    let mut data = paper_probes();
    data.probes[3].expected_rank = Some(10);
    let fig = singular_values(&data, &opts()).unwrap();
    let p = &fig.panels[0];
    assert_eq!(p.markers.len(), 2);
    let (a, b) = (p.markers[0].px, p.markers[1].px);
    assert!(a.abs_diff(b) > 10, "{a} {b}");
    for t in ["r = 9", "mL + n = 10", "rank r = 9", "expected mL + n = 10"] {
        assert!(all_text(&fig.svg).iter().any(|s| s == t), "no {t:?}");
    }
    // The two labels over the frame do not overlap.
    let tags: Vec<SvgText> = texts(&fig.svg)
        .into_iter()
        .filter(|t| t.text == "r = 9" || t.text == "mL + n = 10")
        .collect();
    assert_eq!(tags.len(), 2);
    let extent = |t: &SvgText| {
        let w = text_width(&t.text, t.size);
        match t.anchor.as_str() {
            "end" => (t.x - w, t.x),
            _ => (t.x, t.x + w),
        }
    };
    let (e0, e1) = (extent(&tags[0]), extent(&tags[1]));
    assert!(
        tags[0].y != tags[1].y || e0.1 <= e1.0 || e1.1 <= e0.0,
        "{tags:?}"
    );
}

#[test]
fn zeros_sit_on_a_floor_and_long_spectra_are_cut() {
    let mut sigma: Vec<f64> = (0..40).map(|k| 1e3 * 0.8f64.powi(k)).collect();
    sigma.extend((0..560).map(|k| 1e-9 * 0.99f64.powi(k)));
    sigma.extend([1e-310, 0.0]);
    let data = SingularValuesData {
        probes: vec![Probe {
            depth: 30,
            singular_values: sigma,
            rank: 40,
            threshold: 1e-6,
            expected_rank: Some(38),
        }],
        lag: 30,
        depth: None,
    };
    let fig = singular_values(&data, &opts()).unwrap();
    assert!(has_text(&fig.svg, "first 140 of 602"));
    assert_eq!(fig.panels[0].x.hi, 140.5);
}

// ---------------------------------------------------------------------------
// ε-Nash gap and noise

fn sample_gap() -> NashGapData {
    NashGapData {
        horizons: horizons(30),
        players: vec![
            PlayerGap {
                name: "player 1".into(),
                gap: (1..=30)
                    .map(|t| match t {
                        1 => None,
                        26.. => Some(0.0),
                        _ => Some(10f64.powf(-(t as f64) * 0.4)),
                    })
                    .collect(),
            },
            PlayerGap {
                name: "player 2".into(),
                gap: (1..=30).map(|t| Some(3.0 * 0.7f64.powi(t))).collect(),
            },
        ],
        tolerance: Some(1e-3),
        selected_horizon: Some(3),
        settled_horizon: Some(10),
    }
}

#[test]
fn the_nash_gap_is_logarithmic_with_zeros_at_a_floor() {
    let data = sample_gap();
    let fig = nash_gap(&data, &opts()).unwrap();
    let p = &fig.panels[0];
    assert!(p.log_y);
    assert!(p.y.contains(3.0 * 0.7) && p.y.contains(1e-3) && p.y.contains(1e-10));
    assert_eq!(p.markers.len(), 2);
    for t in [
        "ε¹(T) player 1",
        "ε²(T) player 2",
        "tolerance 0.001",
        "0, drawn at 10⁻¹¹",
    ] {
        assert!(
            has_text(&fig.svg, t),
            "no {t:?} in {:?}",
            all_text(&fig.svg)
        );
    }
    let mut bad = data;
    bad.players[1].gap.pop();
    assert!(matches!(
        nash_gap(&bad, &opts()),
        Err(FigureError::InvalidData { .. })
    ));
}

#[test]
fn noise_diagnostics_mark_the_edge_the_order_and_the_levels() {
    let data = NoiseData {
        singular_values: vec![40.0, 22.0, 9.0, 0.05, 0.04, 0.035, 0.03, 0.02, 0.0],
        depth: Some(3),
        noise_edge: Some(0.06),
        order: Some(3),
        noise_levels: vec![Some(0.01), Some(0.025)],
    };
    let fig = noise(&data, &opts()).unwrap();
    assert_eq!(fig.panels.len(), 2);
    let p = &fig.panels[0];
    assert_eq!(p.markers.len(), 1);
    assert_eq!(p.markers[0].x, 3.5);
    assert!(p.y.contains(0.06));
    assert!(fig.panels[1].y.contains(0.025) && fig.panels[1].y.contains(0.0));
    for t in [
        "noise edge 0.06",
        "order n = 3",
        "y₁",
        "y₂",
        "0.025",
        "L = 3",
    ] {
        assert!(has_text(&fig.svg, t), "no {t:?}");
    }
    // Without levels there is no bar panel, and a note says so.
    let none = NoiseData {
        noise_levels: vec![None, None],
        ..data
    };
    let fig = noise(&none, &opts()).unwrap();
    assert_eq!(fig.panels.len(), 1);
    assert!(has_text(&fig.svg, "not estimated"));
}

// ---------------------------------------------------------------------------
// Text, sizes and options

#[test]
fn a_huge_player_name_is_cut_and_no_label_leaves_the_image() {
    let huge = format!("<&> {}", "an endless name ".repeat(1 << 16)); // 1 MB
    let start = std::time::Instant::now();
    let mut g = sample_gains();
    g.players[0].name = huge.clone();
    let mut c = paper_costs();
    c.players[1].name = huge.clone();
    let mut e = sample_gap();
    e.players[0].name = huge.clone();
    let narrow = FigureOptions {
        width: Some(360),
        ..opts()
    };
    let figs = [
        gains(&g, &opts()).unwrap(),
        gains(&g, &narrow).unwrap(),
        costs(&c, &opts()).unwrap(),
        costs(&c, &narrow).unwrap(),
        nash_gap(&e, &narrow).unwrap(),
        singular_values(&paper_probes(), &narrow).unwrap(),
    ];
    assert!(
        start.elapsed().as_secs() < 20,
        "drawing took {:?}",
        start.elapsed()
    );
    for f in &figs {
        assert!(f.svg.len() < 200_000, "SVG of {} bytes", f.svg.len());
        assert_texts_inside(f);
    }
    // The name is shown cut, with an ellipsis; "<&>" is escaped in the SVG.
    assert!(figs[2].svg.contains("&lt;&amp;&gt; an endless"));
    let shown: Vec<String> = all_text(&figs[2].svg)
        .into_iter()
        .filter(|t| t.contains("an endless"))
        .collect();
    assert!(
        !shown.is_empty()
            && shown
                .iter()
                .all(|t| t.ends_with('…') && t.chars().count() <= 60)
    );
}

#[test]
fn labels_stay_inside_at_every_default_figure() {
    let figs = [
        gains(&sample_gains(), &opts()).unwrap(),
        costs(&paper_costs(), &opts()).unwrap(),
        singular_values(&paper_probes(), &opts()).unwrap(),
        nash_gap(&sample_gap(), &opts()).unwrap(),
    ];
    for f in &figs {
        assert_texts_inside(f);
    }
}

#[test]
fn options_set_the_png_size_resolution_and_font() {
    let data = paper_costs();
    let f = costs(&data, &opts()).unwrap();
    assert_eq!(f.size, (640, 420));
    assert_eq!(png_size(&f.png), (1280, 840));
    assert_eq!(f.png_size, (1280, 840));
    assert!((png_dpi(&f.png).unwrap() - 192.0).abs() < 0.1);
    let f = costs(
        &data,
        &FigureOptions {
            width: Some(800),
            height: Some(500),
            dpi: 96.0,
            font_size: 12.0,
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(f.size, (800, 500));
    assert_eq!(png_size(&f.png), (800, 500));
    assert!(f.svg.starts_with("<svg") && f.svg.contains("width=\"800\""));
    assert!(texts(&f.svg).iter().any(|t| t.size == 12.0));
    assert!(!texts(&f.svg).iter().any(|t| t.size == 18.0));
    let f = costs(
        &data,
        &FigureOptions {
            dpi: 300.0,
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(png_size(&f.png), (2000, 1313));
    // The gains figure grows with the players.
    let g = gains(&sample_gains(), &opts()).unwrap();
    assert_eq!(g.size, (640, 610));
    for (bad, field) in [
        (
            FigureOptions {
                width: Some(20),
                ..opts()
            },
            "width",
        ),
        (
            FigureOptions {
                height: Some(20_000),
                ..opts()
            },
            "height",
        ),
        (FigureOptions { dpi: 0.0, ..opts() }, "dpi"),
        (
            FigureOptions {
                dpi: f64::NAN,
                ..opts()
            },
            "dpi",
        ),
        (
            FigureOptions {
                font_size: 100.0,
                ..opts()
            },
            "font_size",
        ),
        (
            FigureOptions {
                width: Some(10_000),
                height: Some(10_000),
                dpi: 1200.0,
                ..opts()
            },
            "dpi",
        ),
    ] {
        match costs(&data, &bad) {
            Err(FigureError::InvalidOptions { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{bad:?}: {other:?}"),
        }
    }
}

#[test]
fn the_svg_is_deterministic() {
    let a = gains(&sample_gains(), &opts()).unwrap();
    let b = gains(&sample_gains(), &opts()).unwrap();
    assert_eq!(a.svg, b.svg);
    assert_eq!(a.png, b.png);
}

#[test]
fn degenerate_inputs_still_draw() {
    let empty = GainsData {
        horizons: vec![],
        window: WindowLayout {
            t_ini: 1,
            inputs: vec![1],
            outputs: 1,
        },
        players: vec![PlayerGains {
            name: "solo".into(),
            k: vec![],
            l: vec![],
        }],
        selected_horizon: Some(4),
        settled_horizon: None,
    };
    gains(&empty, &opts()).unwrap();
    let all_divergent = CostsData {
        horizons: vec![3, 4],
        players: vec![PlayerCosts {
            name: "p".into(),
            cost: vec![None, None],
            known_cost: None,
        }],
        divergent: vec![true, true],
        selected_horizon: None,
        settled_horizon: None,
    };
    costs(&all_divergent, &opts()).unwrap();
    let constant = CostsData {
        horizons: vec![1, 2, 3],
        players: vec![PlayerCosts {
            name: "p".into(),
            cost: vec![Some(2.0), None, Some(2.0)],
            known_cost: Some(2.0),
        }],
        divergent: vec![false; 3],
        selected_horizon: Some(1),
        settled_horizon: Some(3),
    };
    let f = costs(&constant, &opts()).unwrap();
    assert!(has_text(&f.svg, "not finite"));
    let zeros = SingularValuesData {
        probes: vec![Probe {
            depth: 1,
            singular_values: vec![0.0; 4],
            rank: 0,
            threshold: 0.0,
            expected_rank: None,
        }],
        lag: 0,
        depth: None,
    };
    singular_values(&zeros, &opts()).unwrap();
    let none = SingularValuesData {
        probes: vec![Probe {
            singular_values: vec![],
            ..zeros.probes[0].clone()
        }],
        ..zeros
    };
    singular_values(&none, &opts()).unwrap();
    let silent = NoiseData {
        singular_values: vec![],
        depth: None,
        noise_edge: None,
        order: None,
        noise_levels: vec![],
    };
    noise(&silent, &opts()).unwrap();
}

#[test]
fn inconsistent_data_are_refused() {
    let mut c = paper_costs();
    c.divergent.pop();
    assert!(matches!(
        costs(&c, &opts()),
        Err(FigureError::InvalidData { .. })
    ));
    let mut c = paper_costs();
    c.horizons.swap(0, 1);
    let err = costs(&c, &opts()).unwrap_err();
    assert!(err.to_string().contains("ascending"), "{err}");
    let mut g = sample_gains();
    g.window.outputs = 3;
    assert!(gains(&g, &opts()).is_err());
    let mut g = sample_gains();
    g.players.pop();
    assert!(gains(&g, &opts()).is_err());
    let mut s = paper_probes();
    s.probes[3].singular_values[0] = f64::NAN;
    assert!(singular_values(&s, &opts()).is_err());
}

// ---------------------------------------------------------------------------
// Files

#[test]
fn writing_leaves_the_two_files_and_nothing_else() {
    let dir = test_dir("write");
    let fig = costs(&paper_costs(), &opts()).unwrap();
    let paths = fig.write(&dir.join("nested/fig.v2")).unwrap();
    assert_eq!(
        paths,
        [dir.join("nested/fig.v2.svg"), dir.join("nested/fig.v2.png")]
    );
    assert_eq!(names_in(&dir.join("nested")), ["fig.v2.png", "fig.v2.svg"]);
    assert_eq!(std::fs::read_to_string(&paths[0]).unwrap(), fig.svg);
    assert_eq!(std::fs::read(&paths[1]).unwrap(), fig.png);
    // Writing again replaces both, still with nothing left over.
    let other = costs(
        &paper_costs(),
        &FigureOptions {
            dpi: 96.0,
            ..opts()
        },
    )
    .unwrap();
    other.write(&dir.join("nested/fig.v2")).unwrap();
    assert_eq!(names_in(&dir.join("nested")), ["fig.v2.png", "fig.v2.svg"]);
    assert_eq!(std::fs::read(&paths[1]).unwrap(), other.png);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
    // The temporary file's name is longer than the target's: a target name of 255 bytes,
    // the longest most file systems allow, cannot get one, so the write fails before the
    // rename, whoever runs the test.
    let dir = test_dir("fail-long");
    let target = dir.join(format!("{}.png", "f".repeat(251)));
    std::fs::write(&target, b"old").unwrap();
    let err = write_atomic(&target, b"new").unwrap_err();
    assert!(matches!(err, FigureError::Io { .. }), "{err}");
    assert_eq!(std::fs::read(&target).unwrap(), b"old");
    assert_eq!(names_in(&dir).len(), 1, "{:?}", names_in(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(unix)]
#[test]
fn a_read_only_folder_keeps_the_old_figure() {
    use std::os::unix::fs::PermissionsExt;
    let dir = test_dir("fail-readonly");
    let fig = costs(&paper_costs(), &opts()).unwrap();
    let stem = dir.join("costs");
    fig.write(&stem).unwrap();
    let before = (
        std::fs::read(dir.join("costs.svg")).unwrap(),
        std::fs::read(dir.join("costs.png")).unwrap(),
    );
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o555)).unwrap();
    // Permissions do not bind a privileged user (root in a container): then there is
    // nothing to check here (the long-name test covers the failure).
    let privileged = std::fs::write(dir.join("probe"), b"").is_ok();
    let result = costs(
        &paper_costs(),
        &FigureOptions {
            dpi: 96.0,
            ..opts()
        },
    )
    .unwrap()
    .write(&stem);
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    if privileged {
        std::fs::remove_dir_all(&dir).unwrap();
        return;
    }
    assert!(matches!(result, Err(FigureError::Io { .. })), "{result:?}");
    assert_eq!(std::fs::read(dir.join("costs.svg")).unwrap(), before.0);
    assert_eq!(std::fs::read(dir.join("costs.png")).unwrap(), before.1);
    assert_eq!(names_in(&dir), ["costs.png", "costs.svg"]);
    std::fs::remove_dir_all(&dir).unwrap();
}
