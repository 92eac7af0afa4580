//! The two horizons every figure against T marks: the one Algorithm 2 selects and the one from
//! which the gains stay settled.

use plotters::prelude::*;

use crate::axes::{draw_line, Chart, DrawError, Side, Span, Tag};
use crate::legend::{Entry, Swatch};
use crate::render::Marker;
use crate::style::{Dash, Style, DARK, VIOLET};

const SELECTED_DASH: Dash = Some((7.0, 4.0));
const SETTLED_DASH: Dash = Some((2.0, 3.0));

/// The selected and the settled horizon.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct HorizonMarks {
    pub selected: Option<usize>,
    pub settled: Option<usize>,
}

impl HorizonMarks {
    pub(crate) fn new(selected: Option<usize>, settled: Option<usize>) -> Self {
        HorizonMarks { selected, settled }
    }

    /// The earlier of the two.
    pub(crate) fn first(&self) -> Option<usize> {
        match (self.selected, self.settled) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Both horizons.
    pub(crate) fn horizons(&self) -> impl Iterator<Item = usize> {
        self.selected.into_iter().chain(self.settled)
    }

    fn same(&self) -> bool {
        self.selected.is_some() && self.selected == self.settled
    }

    /// (horizon, legend label, short label, colour, dash) of each line drawn.
    fn lines(&self) -> Vec<(usize, String, &'static str, RGBColor, Dash)> {
        if self.same() {
            let t = self.selected.unwrap_or(0);
            return vec![(
                t,
                format!("selected = settled T = {t}"),
                "selected = settled",
                DARK,
                SELECTED_DASH,
            )];
        }
        let mut out = Vec::new();
        if let Some(t) = self.selected {
            out.push((
                t,
                format!("selected T = {t}"),
                "selected",
                DARK,
                SELECTED_DASH,
            ));
        }
        if let Some(t) = self.settled {
            out.push((
                t,
                format!("settled from T = {t}"),
                "settled",
                VIOLET,
                SETTLED_DASH,
            ));
        }
        out
    }

    /// The legend entries of the lines.
    pub(crate) fn entries(&self) -> Vec<Entry> {
        self.lines()
            .into_iter()
            .map(|(_, label, _, color, dash)| Entry::new(Swatch::Vertical { color, dash }, label))
            .collect()
    }

    /// The short names of the lines, to go over the frame: the earlier horizon's to the left
    /// of its line, the later's to the right.
    pub(crate) fn tags(&self) -> Vec<Tag> {
        let lines = self.lines();
        let max_t = lines.iter().map(|l| l.0).max().unwrap_or(0);
        lines
            .iter()
            .map(|(t, _, short, color, _)| Tag {
                x: *t as f64,
                text: (*short).to_string(),
                color: *color,
                side: if lines.len() == 2 && *t < max_t {
                    Side::Left
                } else {
                    Side::Right
                },
            })
            .collect()
    }

    /// Draws the lines across the frame and returns them as markers.
    pub(crate) fn draw<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        st: &Style,
        y: Span,
    ) -> Result<Vec<Marker>, DrawError<DB>> {
        let mut markers = Vec::new();
        for (t, label, _, color, dash) in self.lines() {
            let x = t as f64;
            draw_line(chart, st, (x, y.lo), (x, y.hi), color, 1.6, dash)?;
            markers.push(Marker {
                label,
                x,
                px: chart.backend_coord(&(x, y.lo)).0,
            });
        }
        Ok(markers)
    }
}

/// The values that must be in the frame: those at horizons from the first marked horizon on,
/// or, with no horizon marked, those of the later half of the horizons.
pub(crate) fn must_values(
    horizons: &[usize],
    series: &[Vec<Option<f64>>],
    marks: &HorizonMarks,
) -> Vec<f64> {
    let from = match marks.first() {
        Some(t) => t,
        None => horizons.get(horizons.len() / 2).copied().unwrap_or(0),
    };
    series
        .iter()
        .flat_map(|s| {
            horizons
                .iter()
                .zip(s)
                .filter(move |(&t, _)| t >= from)
                .filter_map(|(_, v)| *v)
        })
        .filter(|v| v.is_finite())
        .collect()
}

/// Checks that there are players and that each has one value per horizon: `players` gives
/// each one's name and number of values.
pub(crate) fn check_players<'a>(
    figure: &'static str,
    horizons: usize,
    players: impl ExactSizeIterator<Item = (&'a str, usize)>,
) -> Result<(), crate::FigureError> {
    if players.len() == 0 {
        return Err(crate::FigureError::data(figure, "no players"));
    }
    for (i, (name, n)) in players.enumerate() {
        if n != horizons {
            return Err(crate::FigureError::data(
                figure,
                format!(
                    "player {} ({}): {n} values for {horizons} horizons",
                    i + 1,
                    crate::style::truncate_chars(name, crate::style::MAX_NAME_CHARS)
                ),
            ));
        }
    }
    Ok(())
}

/// Checks that horizons are strictly ascending.
pub(crate) fn check_horizons(
    figure: &'static str,
    horizons: &[usize],
) -> Result<(), crate::FigureError> {
    if horizons.windows(2).any(|w| w[0] >= w[1]) {
        return Err(crate::FigureError::data(
            figure,
            "horizons are not strictly ascending",
        ));
    }
    Ok(())
}
