//! # ddgame-figures — the figures of ddgame, as SVG and PNG
//!
//! Plain data in, a [`Figure`] out: the SVG text, the PNG bytes and a description of every
//! chart drawn ([`Panel`]: its ranges, frame and markers). [`Figure::write`] writes
//! `<stem>.svg` and `<stem>.png`, each atomically. The crate depends on nothing else of
//! ddgame; it prints nothing and reports failures as [`FigureError`].
//!
//! | function | input | what |
//! | --- | --- | --- |
//! | [`gains`] | [`GainsData`] | Figure 1 of the paper: every entry of K^i_1(T) and L^i_1(T) against T |
//! | [`costs`] | [`CostsData`] | Figure 2: the closed-loop costs J̃^i(T) against T, with J^i(x₁) of the known game |
//! | [`singular_values`] | [`SingularValuesData`] | σₖ of the block Hankel matrix H_L around the rank cut |
//! | [`nash_gap`] | [`NashGapData`] | the ε-Nash gap εⁱ(T) of every player against T, log scale |
//! | [`noise`] | [`NoiseData`] | σₖ of the input-projected output Hankel matrix, the noise edge, the order, the noise level per output |
//!
//! ```no_run
//! use ddgame_figures::{costs, CostsData, FigureOptions, PlayerCosts};
//!
//! let data = CostsData {
//!     horizons: vec![1, 2, 3, 4],
//!     players: vec![PlayerCosts {
//!         name: "player 1".into(),
//!         cost: vec![None, Some(9.0), Some(6.2), Some(6.0)],
//!         known_cost: Some(5.9),
//!     }],
//!     divergent: vec![true, false, false, false],
//!     selected_horizon: Some(3),
//!     settled_horizon: Some(3),
//! };
//! let figure = costs(&data, &FigureOptions::default())?;
//! figure.write("out/costs".as_ref())?; // out/costs.svg, out/costs.png
//! # Ok::<(), ddgame_figures::FigureError>(())
//! ```
//!
//! ## Names
//!
//! Labels use Unicode sub- and superscripts with each player's index: K¹₁(T), L²₁(T), J̃²(T),
//! J²(x₁), ε¹(T). An entry of K^i_1(T) is named by the entry of the past window
//! U₀(t) = col(u_{t−T_ini} … u_{t−1}, y_{t−T_ini} … y_{t−1}) it multiplies — all inputs oldest
//! first, then all outputs oldest first, each vector's components in order — written as at
//! the first stage, t = 1, where the window holds the times k = 1 − T_ini, …, 0:
//! `uʲₖ` is player j's input at time k (`uʲₖ,ᵣ` its r-th when it has several) and `yₖ,ₗ` output
//! l at time k. With T_ini = 2, m = 2 (one input per player) and p = 2 the eight entries are
//! u¹₋₁ u²₋₁ u¹₀ u²₀ y₋₁,₁ y₋₁,₂ y₀,₁ y₀,₂ ([`WindowLayout::labels`]); the gains figure says so
//! in a line under its legend. Player names are cut to 40 characters, then to the room they
//! have, with an ellipsis.
//!
//! ## Frames
//!
//! The figures against the horizon mark the horizon Algorithm 2 selects (dashed) and the one
//! from which the gains stay settled (dotted), each named in the legend and over the frame.
//! Their frames always hold every value from the earlier of the two on (with neither, the
//! later half of the horizons) — so the selected horizon's value is never hidden — and the
//! known costs; earlier values are taken in when they lie within the reach of those (ten times
//! their magnitude for gains, so transients are shown and blow-ups are not; three times, or
//! three decades, for costs). Values beyond are drawn as triangles at the frame's edge and
//! counted in [`Panel::off_frame`]. [`FigureOptions::no_clip`] frames every finite value. The
//! costs figure is logarithmic when its values span more than a factor of 20
//! ([`Scale::Auto`], or forced by [`FigureOptions::cost_scale`]); the rank, noise and gap
//! figures always are, with zeros drawn at a floor a decade below the smallest value.
//!
//! ## Size, resolution and text
//!
//! [`FigureOptions`] sets the size in px (the SVG's), the PNG's resolution (it is the same
//! drawing rasterised at `dpi`, 192 by default: twice the px) and the body text size
//! (18 px); the defaults keep text at about 7 pt when a figure is printed a column wide
//! (3.5 in). Text is laid out with plotters' own `ab_glyph` font support and DejaVu Sans,
//! embedded (`assets/DejaVuSans-LICENSE.txt`), so no system font is needed and the SVG is
//! byte-for-byte the same on every machine; the SVG names the family
//! `"DejaVu Sans, sans-serif"`. The embedded font is registered with plotters under that name
//! (a process-wide table); a program that enables plotters' `ttf` feature as well gets
//! plotters' system-font backend instead, which this crate does not support.
//!
//! ## Files
//!
//! [`Figure::write`] (and [`write_atomic`]) writes each file to a temporary file in the same
//! folder, flushes and syncs it, and renames it over the target: a file appears whole or not
//! at all, and on failure the previous file is left intact and no temporary file remains.

#![warn(missing_docs)]

mod axes;
mod costs;
mod error;
mod gains;
mod legend;
mod marks;
mod nash_gap;
mod noise;
pub mod notation;
mod options;
mod render;
mod singular_values;
mod style;
mod text;

pub use costs::{costs, CostsData, PlayerCosts};
pub use error::FigureError;
pub use gains::{gains, GainsData, PlayerGains};
pub use nash_gap::{nash_gap, NashGapData, PlayerGap};
pub use noise::{noise, NoiseData};
pub use notation::WindowLayout;
pub use options::{FigureOptions, Scale};
pub use render::{write_atomic, Figure, Marker, Panel, Range};
pub use singular_values::{default_depth, singular_values, Probe, SingularValuesData};
