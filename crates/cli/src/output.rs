//! Writing results: JSON on stdout or to a file, or bincode with a bounded decoder.

use std::io::Write;
use std::path::Path;

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::CliError;

/// Result file formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A JSON document.
    Json,
    /// Binary, decoded with a size limit (`ddgame show` prints it).
    Bincode,
}

/// Largest bincode result decoded, in bytes: a corrupt length prefix cannot make us allocate more.
pub const BINCODE_LIMIT: usize = 1 << 30;

/// Magic prefix of ddgame's bincode result files, followed by the result kind.
const MAGIC: &[u8; 8] = b"DDGAME\x01\x00";

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<BINCODE_LIMIT>()
}

/// Encodes a result as ddgame bincode: magic, kind tag, payload.
pub fn to_bincode<T: Serialize>(kind: &str, value: &T) -> Result<Vec<u8>, CliError> {
    let mut out = MAGIC.to_vec();
    out.extend(
        bincode::serde::encode_to_vec(kind, config())
            .map_err(|e| CliError::input(e.to_string()))?,
    );
    out.extend(
        bincode::serde::encode_to_vec(value, config())
            .map_err(|e| CliError::input(format!("cannot encode the result: {e}")))?,
    );
    Ok(out)
}

/// Splits a ddgame bincode file into its kind and payload, checking the magic.
pub fn bincode_kind(bytes: &[u8]) -> Result<(String, &[u8]), CliError> {
    let rest = bytes
        .strip_prefix(MAGIC.as_slice())
        .ok_or_else(|| CliError::input("not a ddgame bincode result (bad magic bytes)"))?;
    let (kind, used): (String, usize) = bincode::serde::decode_from_slice(rest, config())
        .map_err(|e| CliError::input(format!("corrupt result header: {e}")))?;
    Ok((kind, &rest[used..]))
}

/// Decodes a payload with the size limit.
pub fn from_bincode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, CliError> {
    let (value, used): (T, usize) = bincode::serde::decode_from_slice(payload, config())
        .map_err(|e| CliError::input(format!("corrupt result: {e}")))?;
    if used != payload.len() {
        return Err(CliError::input(format!(
            "corrupt result: {} trailing bytes",
            payload.len() - used
        )));
    }
    Ok(value)
}

/// Writes `value` as pretty JSON (stdout or `path`) or bincode (`path` required).
pub fn emit<T: Serialize>(
    kind: &str,
    value: &T,
    path: Option<&Path>,
    format: Format,
) -> Result<(), CliError> {
    let bytes = match format {
        Format::Json => {
            let mut s = serde_json::to_vec_pretty(value)
                .map_err(|e| CliError::input(format!("cannot encode the result: {e}")))?;
            s.push(b'\n');
            s
        }
        Format::Bincode => {
            if path.is_none() {
                return Err(CliError::input(
                    "--format bincode needs --output PATH (binary output is not printed)",
                ));
            }
            to_bincode(kind, value)?
        }
    };
    match path {
        Some(p) => std::fs::write(p, &bytes)
            .map_err(|e| CliError::input(format!("--output {}: {e}", p.display()))),
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(&bytes)
                .and_then(|_| out.flush())
                .map_err(|e| CliError::input(format!("stdout: {e}")))
        }
    }
}
