//! `ddgame show`: a bincode result printed as JSON, so no result is locked in a binary file.

use std::path::PathBuf;

use clap::Args;

use crate::error::CliError;
use crate::output::bincode_kind;

#[derive(Args, Debug)]
/// Arguments of `show`.
pub struct ShowArgs {
    /// A result written with `--format bincode`.
    pub file: PathBuf,
}

/// Largest result file read.
const MAX_BYTES: u64 = 1 << 30;

/// Runs `show`.
pub fn run(a: ShowArgs) -> Result<(), CliError> {
    let name = a.file.display().to_string();
    // A regular file only, read through a bounded reader: a device reports length 0.
    let bytes = ddgame_game::source::read_input(&a.file, MAX_BYTES)
        .map_err(|e| CliError::input(format!("{name}: {e}")))?;
    let (kind, payload) =
        bincode_kind(&bytes).map_err(|e| CliError::input(format!("{name}: {}", e.message)))?;
    let json = super::decode_any(&kind, payload)
        .map_err(|e| CliError::input(format!("{name}: {}", e.message)))?;
    println!(
        "{}",
        serde_json::to_string_pretty(&json).unwrap_or_default()
    );
    Ok(())
}
