use thiserror::Error;

/// Everything that can be wrong with a game or a problem file. Each variant names where.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GameError {
    /// The file is not JSON of the problem layout (`path` is the JSON path, e.g. `players[0].q`).
    #[error("{path}: {message} (line {line}, column {column})")]
    Syntax {
        /// Where: a JSON path or a file path.
        path: String,
        /// Line in the file (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A field breaks a rule of the game definition.
    #[error("{field}: {message}")]
    Invalid {
        /// The field, e.g. `players[0].q`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// Where: a JSON path or a file path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A data file (CSV or .npy) is malformed; row and column are 1-based where known.
    #[error("{file}{}: {message}", location(.row, .column))]
    DataFile {
        /// The file, as named in the problem file.
        file: String,
        /// Row (1-based).
        row: Option<usize>,
        /// Column (1-based).
        column: Option<usize>,
        /// What is wrong.
        message: String,
    },
}

fn location(row: &Option<usize>, column: &Option<usize>) -> String {
    match (row, column) {
        (Some(r), Some(c)) => format!(", row {r}, column {c}"),
        (Some(r), None) => format!(", row {r}"),
        (None, Some(c)) => format!(", column {c}"),
        (None, None) => String::new(),
    }
}

impl GameError {
    pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        GameError::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The field, path or file the error is about.
    pub fn field(&self) -> &str {
        match self {
            GameError::Syntax { path, .. } => path,
            GameError::Invalid { field, .. } => field,
            GameError::Io { path, .. } => path,
            GameError::DataFile { file, .. } => file,
        }
    }
}
