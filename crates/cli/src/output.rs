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
    /// A CSV table of the gains and costs (`solve` and `sweep` only).
    Csv,
}

/// Largest bincode result decoded, in bytes of decoded data: no length prefix, however corrupt,
/// makes us allocate more. Smaller payloads get a smaller limit (see [`decode_bounded`]).
pub const BINCODE_LIMIT: usize = 1 << 30;

/// Decoded bytes bincode may claim per payload byte. A claim is the in-memory size of what is
/// decoded: 1 per byte of a string, 8 for an `f64` (8 bytes on the wire) or a `u64`/`usize`
/// (1 to 9 bytes on the wire as a varint), 1 for a tag. 16 covers every result type with room.
const CLAIM_PER_BYTE: usize = 16;

/// Magic prefix of ddgame's bincode result files, followed by the result kind.
pub const MAGIC: &[u8; 8] = b"DDGAME\x01\x00";

/// Decodes a `T` from the front of `bytes` with a limit that follows their length: the smallest
/// power of four ≥ 16 × `bytes.len()` (at least 4 KiB, at most [`BINCODE_LIMIT`]).
///
/// bincode allocates a string or byte buffer at its claimed length before reading it, so a
/// corrupt prefix in an 18-byte file would otherwise allocate up to the global limit. The limit
/// is a const generic in bincode 2, hence one instance per tier.
fn decode_bounded<T: DeserializeOwned>(bytes: &[u8]) -> Result<(T, usize), String> {
    fn with_limit<T: DeserializeOwned, const LIMIT: usize>(
        bytes: &[u8],
    ) -> Result<(T, usize), bincode::error::DecodeError> {
        bincode::serde::decode_from_slice(bytes, bincode::config::standard().with_limit::<LIMIT>())
    }
    let claim = bytes.len().saturating_mul(CLAIM_PER_BYTE);
    let decoded = match claim {
        c if c <= 1 << 12 => with_limit::<T, { 1 << 12 }>(bytes),
        c if c <= 1 << 14 => with_limit::<T, { 1 << 14 }>(bytes),
        c if c <= 1 << 16 => with_limit::<T, { 1 << 16 }>(bytes),
        c if c <= 1 << 18 => with_limit::<T, { 1 << 18 }>(bytes),
        c if c <= 1 << 20 => with_limit::<T, { 1 << 20 }>(bytes),
        c if c <= 1 << 22 => with_limit::<T, { 1 << 22 }>(bytes),
        c if c <= 1 << 24 => with_limit::<T, { 1 << 24 }>(bytes),
        c if c <= 1 << 26 => with_limit::<T, { 1 << 26 }>(bytes),
        c if c <= 1 << 28 => with_limit::<T, { 1 << 28 }>(bytes),
        _ => with_limit::<T, BINCODE_LIMIT>(bytes),
    };
    decoded.map_err(|e| match e {
        bincode::error::DecodeError::LimitExceeded => format!(
            "a length prefix claims more than the {} bytes that follow can hold",
            bytes.len()
        ),
        e => e.to_string(),
    })
}

/// Encodes a result as ddgame bincode: magic, kind tag, payload.
pub fn to_bincode<T: Serialize>(kind: &str, value: &T) -> Result<Vec<u8>, CliError> {
    let mut out = MAGIC.to_vec();
    out.extend(
        bincode::serde::encode_to_vec(kind, bincode::config::standard())
            .map_err(|e| CliError::input(e.to_string()))?,
    );
    out.extend(
        bincode::serde::encode_to_vec(value, bincode::config::standard())
            .map_err(|e| CliError::input(format!("cannot encode the result: {e}")))?,
    );
    Ok(out)
}

/// Splits a ddgame bincode file into its kind and payload, checking the magic.
pub fn bincode_kind(bytes: &[u8]) -> Result<(String, &[u8]), CliError> {
    let rest = bytes
        .strip_prefix(MAGIC.as_slice())
        .ok_or_else(|| CliError::input("not a ddgame bincode result (bad magic bytes)"))?;
    let (kind, used): (String, usize) =
        decode_bounded(rest).map_err(|e| CliError::input(format!("corrupt result header: {e}")))?;
    Ok((kind, &rest[used..]))
}

/// Decodes a payload with a size limit that follows its length ([`decode_bounded`]).
pub fn from_bincode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, CliError> {
    let (value, used): (T, usize) =
        decode_bounded(payload).map_err(|e| CliError::input(format!("corrupt result: {e}")))?;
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
        Format::Csv => {
            return Err(CliError::input(format!(
                "--format csv: a {kind} result has no table form; csv is for the gains and costs \
                 of solve and sweep (use json or bincode)"
            )))
        }
    };
    write_out(&bytes, path)
}

/// Writes finished bytes to `path` (atomically) or to stdout.
pub fn write_out(bytes: &[u8], path: Option<&Path>) -> Result<(), CliError> {
    match path {
        Some(p) => write_file("--output", p, bytes),
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(bytes)
                .and_then(|_| out.flush())
                .map_err(|e| CliError::input(format!("stdout: {e}")))
        }
    }
}

/// `text` safe to print on a terminal: every control character (escape sequences, carriage
/// returns, line feeds, NUL, …) written as its Rust escape (`\u{1b}`), so that a player name,
/// a file name or a header in a message cannot rewrite the terminal or fake a line.
pub fn terminal_safe(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return std::borrow::Cow::Borrowed(text);
    }
    std::borrow::Cow::Owned(
        text.chars()
            .map(|c| {
                if c.is_control() {
                    c.escape_default().to_string()
                } else {
                    c.to_string()
                }
            })
            .collect(),
    )
}

/// Writes a whole file ddgame produces (`flag` names the option that chose it): atomically,
/// through [`ddgame_game::source::write_atomic`], so a failure or a kill leaves the previous
/// file as it was.
pub fn write_file(flag: &str, path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    ddgame_game::source::write_atomic(path, bytes)
        .map_err(|e| CliError::input(format!("{flag} {}: {e}", path.display())))
}

/// Whether `a` and `b` are one file: the same path once links are resolved, or the same file by
/// another name (a hard link). A path that does not exist is no other file.
pub fn same_file(a: &Path, b: &Path) -> bool {
    let same_path = match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    #[cfg(unix)]
    let same_inode = {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    };
    #[cfg(not(unix))]
    let same_inode = false;
    same_path || same_inode
}

/// Refuses to write `output` (chosen by `flag`) when it is the file `input` ([`same_file`]).
pub fn refuse_overwrite(input: &Path, output: &Path, flag: &str) -> Result<(), CliError> {
    if same_file(input, output) {
        return Err(CliError::input(format!(
            "{flag} {}: is the input problem file {}; writing the result there would destroy \
             the input: choose another file",
            output.display(),
            input.display()
        )));
    }
    Ok(())
}
