//! Why a figure could not be drawn or written.

use std::path::PathBuf;

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The data handed in are inconsistent (lengths differ, horizons out of order, …).
    #[error("{figure} figure: {message}")]
    InvalidData {
        /// Which figure (`"gains"`, `"costs"`, …).
        figure: &'static str,
        /// What is wrong, naming the player, series or field.
        message: String,
    },
    /// A [`FigureOptions`](crate::FigureOptions) field is out of range.
    #[error("figure option {field} {message}")]
    InvalidOptions {
        /// The field: `"width"`, `"height"`, `"dpi"` or `"font_size"`.
        field: &'static str,
        /// The value and the range it must lie in.
        message: String,
    },
    /// The embedded font could not be registered with plotters.
    #[error("the embedded font (DejaVu Sans) could not be loaded")]
    Font,
    /// The drawing backend or the PNG encoder failed.
    #[error("{figure} figure: cannot draw the {format}: {message}")]
    Draw {
        /// Which figure.
        figure: &'static str,
        /// `"SVG"` or `"PNG"`.
        format: &'static str,
        /// The backend's message.
        message: String,
    },
    /// A file or folder could not be written; any previous file at `path` is left as it was.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file or folder concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl FigureError {
    pub(crate) fn data(figure: &'static str, message: impl Into<String>) -> Self {
        FigureError::InvalidData {
            figure,
            message: message.into(),
        }
    }
}
