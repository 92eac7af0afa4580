//! Errors on stderr: one line of text, or a JSON document with `--error-format json`.
//!
//! Every failure is a [`ddgame_engine::Error`]: bad input exits with status 2, a numerical
//! failure with status 1.

use serde::Serialize;

pub use ddgame_engine::Error as CliError;

/// How errors are printed on stderr.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorFormat {
    /// One line of text.
    Text,
    /// A JSON document.
    Json,
}

#[derive(Serialize)]
struct ErrorDoc<'a> {
    error: ErrorBody<'a>,
}

#[derive(Serialize)]
struct ErrorBody<'a> {
    kind: &'a str,
    exit_status: u8,
    message: &'a str,
}

/// Prints the error on stderr (even with --quiet: a failure is never silent).
pub fn report(e: &CliError, format: ErrorFormat) {
    match format {
        ErrorFormat::Text => eprintln!("error: {}", crate::output::terminal_safe(&e.message)),
        ErrorFormat::Json => {
            let doc = ErrorDoc {
                error: ErrorBody {
                    kind: e.kind.as_str(),
                    exit_status: e.exit_code(),
                    message: &e.message,
                },
            };
            eprintln!(
                "{}",
                serde_json::to_string(&doc).unwrap_or_else(|_| e.message.clone())
            );
        }
    }
}
