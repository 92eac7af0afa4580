//! Offline data read from files: delimited text (`.csv`, `.txt`, `.tsv`) and numpy `.npy`.
//!
//! Every matrix read has one row per time step. Every error is a [`GameError::DataFile`] naming
//! the file as the problem file wrote it and, where it applies, the 1-based row (the line of a
//! text file, the array row of a `.npy` file) and the 1-based column.

use std::borrow::Cow;
use std::ffi::OsStr;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use faer::Mat;

use crate::problem::{ColumnsSpec, MAX_FILE_BYTES};
use crate::GameError;

/// A data file format, chosen by the file's extension (case-insensitive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataFile {
    /// Delimited text (`.csv`, `.txt`, `.tsv`), read by [`read_csv`].
    Csv,
    /// numpy's binary format (`.npy`), read by [`read_npy`].
    Npy,
}

impl DataFile {
    /// Extensions read as delimited text.
    pub const TEXT_EXTENSIONS: [&'static str; 3] = ["csv", "txt", "tsv"];

    /// The format of `path` by its extension; `name` (the file as written) labels the error.
    pub fn from_path(path: &Path, name: &str) -> Result<DataFile, GameError> {
        let ext = path
            .extension()
            .and_then(OsStr::to_str)
            .map(str::to_ascii_lowercase);
        let supported =
            "data files must end in .csv, .txt or .tsv (delimited text) or .npy (numpy)";
        match ext.as_deref() {
            Some(e) if Self::TEXT_EXTENSIONS.contains(&e) => Ok(DataFile::Csv),
            Some("npy") => Ok(DataFile::Npy),
            Some("npz") => Err(whole_file(
                name,
                format!(
                    "unsupported extension \".npz\" (an archive of arrays): {supported}; \
                     save each array with numpy.save"
                ),
            )),
            Some(e) => Err(whole_file(
                name,
                format!("unsupported extension \".{e}\": {supported}"),
            )),
            None => Err(whole_file(name, format!("has no extension: {supported}"))),
        }
    }
}

/// Reads a delimited text file as a matrix (one row per time step), with its header if any.
///
/// Layout:
/// - fields are separated by commas when the first content line holds a comma, by tabs in a
///   `.tsv` file, and by runs of spaces or tabs otherwise;
/// - the first content line is a header when one of its fields is not a number; its names are
///   returned and can select columns by name;
/// - blank lines and lines starting with `#` are skipped;
/// - every value must be a finite number (`nan` and `inf` are refused).
///
/// Error rows are the file's 1-based line numbers.
pub fn read_csv(path: &Path, name: &str) -> Result<(Mat<f64>, Option<Vec<String>>), GameError> {
    let table = read_text(path, name)?;
    Ok((table.mat, table.header.map(|h| h.names)))
}

/// Reads a `.npy` array of little-endian f64 (`'<f8'`) in C or Fortran order.
///
/// A 2-D array gives its own shape; a 1-D array is read as one column. The sizes the header
/// claims are checked against the file's length before anything is allocated for the data.
pub fn read_npy(path: &Path, name: &str) -> Result<Mat<f64>, GameError> {
    read_npy_array(path, name).map(|a| a.mat)
}

/// Reads the file `name` (at `path`) whole, in the format of its extension (a 1-D `.npy` array
/// as one column), whatever its number of columns.
pub fn read_data_file(path: &Path, name: &str) -> Result<Mat<f64>, GameError> {
    Ok(match DataFile::from_path(path, name)? {
        DataFile::Csv => read_text(path, name)?.mat,
        DataFile::Npy => read_npy_array(path, name)?.mat,
    })
}

/// Reads the file `name` (at `path`) as a matrix of `ncols` columns, in the format of its extension.
pub(crate) fn read_matrix(path: &Path, name: &str, ncols: usize) -> Result<Mat<f64>, GameError> {
    let mat = match DataFile::from_path(path, name)? {
        DataFile::Csv => read_text(path, name)?.mat,
        DataFile::Npy => {
            let a = read_npy_array(path, name)?;
            if a.one_d && ncols != 1 {
                return Err(whole_file(
                    name,
                    format!(
                        "is a 1-D array of shape ({},), read as one column, but {ncols} columns \
                         are expected",
                        a.mat.nrows()
                    ),
                ));
            }
            a.mat
        }
    };
    if mat.ncols() != ncols {
        return Err(whole_file(
            name,
            format!("has {}, expected {ncols}", plural(mat.ncols(), "column")),
        ));
    }
    Ok(mat)
}

/// The u, y and (when asked for) w columns of one data file.
pub(crate) type Selected = (Mat<f64>, Mat<f64>, Option<Mat<f64>>);

/// Reads one file holding both u and y; `u`, `y` select m and p of its columns.
pub(crate) fn read_columns(
    path: &Path,
    name: &str,
    u: &ColumnsSpec,
    y: &ColumnsSpec,
    m: usize,
    p: usize,
    w: Option<(&ColumnsSpec, usize)>,
) -> Result<Selected, GameError> {
    let table = match DataFile::from_path(path, name)? {
        DataFile::Csv => read_text(path, name)?,
        DataFile::Npy => {
            let a = read_npy_array(path, name)?;
            if a.one_d {
                return Err(whole_file(
                    name,
                    format!(
                        "is a 1-D array of shape ({},); a file holding both u and y columns \
                         must be 2-D",
                        a.mat.nrows()
                    ),
                ));
            }
            Table {
                mat: a.mat,
                header: None,
                npy: true,
            }
        }
    };
    let u_cols = select(name, &table, "u_columns", u, m, "m", "inputs")?;
    let y_cols = select(name, &table, "y_columns", y, p, "p", "outputs")?;
    let pick = |cols: &[usize]| {
        Mat::from_fn(table.mat.nrows(), cols.len(), |i, j| {
            table.mat[(i, cols[j])]
        })
    };
    let w = match w {
        Some((spec, mw)) => Some(pick(&select(
            name,
            &table,
            "w_columns",
            spec,
            mw,
            "m_w",
            "exogenous signals",
        )?)),
        None => None,
    };
    Ok((pick(&u_cols), pick(&y_cols), w))
}

/// A matrix read from a file, with the header of a text file.
struct Table {
    mat: Mat<f64>,
    header: Option<Header>,
    npy: bool,
}

struct Header {
    /// 1-based line of the header row.
    line: usize,
    names: Vec<String>,
}

fn error(name: &str, row: Option<usize>, column: Option<usize>, message: String) -> GameError {
    GameError::DataFile {
        file: name.into(),
        row,
        column,
        message,
    }
}

fn whole_file(name: &str, message: String) -> GameError {
    error(name, None, None, message)
}

/// Resolves one column selection into 0-based column indices, `expected` of them.
fn select(
    name: &str,
    table: &Table,
    key: &str,
    spec: &ColumnsSpec,
    expected: usize,
    symbol: &str,
    what: &str,
) -> Result<Vec<usize>, GameError> {
    let width = table.mat.ncols();
    let cols: Vec<usize> = match spec {
        ColumnsSpec::Range([start, end]) => {
            if start >= end {
                return Err(whole_file(
                    name,
                    format!(
                        "{key} [{start}, {end}] selects no column: a range [start, end] selects \
                         the 0-based columns start..end-1, so end must exceed start"
                    ),
                ));
            }
            if *end > width {
                return Err(whole_file(
                    name,
                    format!(
                        "{key} [{start}, {end}] reaches past the last column: the file has \
                         {width} columns (0-based 0..{})",
                        width.saturating_sub(1)
                    ),
                ));
            }
            (*start..*end).collect()
        }
        ColumnsSpec::Indices { indices } => {
            if let Some(&k) = indices.iter().find(|&&k| k >= width) {
                return Err(whole_file(
                    name,
                    format!(
                        "{key} names column {k}, past the last column: the file has {width} \
                         columns (0-based 0..{})",
                        width.saturating_sub(1)
                    ),
                ));
            }
            indices.clone()
        }
        ColumnsSpec::Names(names) => {
            if names.is_empty() {
                return Err(whole_file(name, format!("{key} lists no column names")));
            }
            let Some(header) = &table.header else {
                let why = if table.npy {
                    "a .npy file has no header names"
                } else {
                    "the file has no header row"
                };
                return Err(whole_file(
                    name,
                    format!("{key} selects columns by name, but {why}; select them by a range [start, end]"),
                ));
            };
            let mut cols = Vec::with_capacity(names.len());
            for wanted in names {
                let found: Vec<usize> = (0..header.names.len())
                    .filter(|&k| header.names[k] == *wanted)
                    .collect();
                match found.as_slice() {
                    [k] => cols.push(*k),
                    [] => {
                        return Err(error(
                            name,
                            Some(header.line),
                            None,
                            format!(
                                "{key}: no column named \"{wanted}\" in the header (it has {})",
                                list_names(&header.names)
                            ),
                        ))
                    }
                    [a, b, ..] => {
                        return Err(error(
                            name,
                            Some(header.line),
                            None,
                            format!(
                                "{key}: the column name \"{wanted}\" is ambiguous: columns {} and \
                                 {} of the header both carry it",
                                a + 1,
                                b + 1
                            ),
                        ))
                    }
                }
            }
            cols
        }
    };
    if cols.len() != expected {
        return Err(whole_file(
            name,
            format!(
                "{key} selects {}, expected {symbol} = {expected} (the number of {what})",
                plural(cols.len(), "column")
            ),
        ));
    }
    Ok(cols)
}

fn plural(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

fn list_names(names: &[String]) -> String {
    const SHOWN: usize = 12;
    let mut s = names
        .iter()
        .take(SHOWN)
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > SHOWN {
        s.push_str(&format!(", … ({} in all)", names.len()));
    }
    s
}

/// Opens a data file and returns it with its length, refusing what is not a regular file and
/// files above [`MAX_FILE_BYTES`] ([`open_input`]).
fn open(path: &Path, name: &str) -> Result<(File, u64), GameError> {
    open_input(path, MAX_FILE_BYTES)
        .map_err(|e| whole_file(name, format!("cannot read {}: {e}", path.display())))
}

// ---------------------------------------------------------------------------------------------
// Inputs and outputs: every file ddgame reads or writes goes through these.

/// Opens `path` for reading, once, and returns it with its length when it is a regular file of
/// at most `limit` bytes. A FIFO, a device, a socket or a folder is refused without reading
/// from it (on Unix the file is opened non-blocking, so a FIFO without a writer does not hang
/// the open). The message names no file: callers put the name in front.
///
/// The length is what the file system reports; read through [`Read::take`] with it (as
/// [`read_input`] does), never trusting it to bound the read by itself.
pub fn open_input(path: &Path, limit: u64) -> Result<(File, u64), String> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(|e| e.to_string())?;
    let meta = file.metadata().map_err(|e| e.to_string())?;
    let kind = meta.file_type();
    if !kind.is_file() {
        return Err(format!("it is {}, not a regular file", file_kind(&kind)));
    }
    if meta.len() > limit {
        return Err(format!(
            "file is {} bytes, more than the {limit} bytes allowed",
            meta.len()
        ));
    }
    Ok((file, meta.len()))
}

/// What a file that is not a regular file is, for messages.
fn file_kind(kind: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    if kind.is_dir() {
        "a directory"
    } else if kind.is_symlink() {
        "a symbolic link"
    } else {
        "not a regular file"
    }
}

/// Reads a regular file of at most `limit` bytes whole ([`open_input`]), through a reader that
/// stops after `limit + 1` bytes whatever the file system reported, so a file that grows while
/// it is read is refused rather than read without bound.
pub fn read_input(path: &Path, limit: u64) -> Result<Vec<u8>, String> {
    let (file, len) = open_input(path, limit)?;
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > limit {
        return Err(format!("file holds more than the {limit} bytes allowed"));
    }
    Ok(bytes)
}

/// Writes `bytes` to `path` so that it appears whole or not at all: to a temporary file in the
/// same folder (created new, never following a link), flushed and synced, then renamed over
/// `path`, and the folder synced where the platform allows. On failure the temporary file is
/// removed and a previous `path` is left as it was. Every file ddgame writes (results, the
/// report and its figures) goes through here.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(
        ".{}-{}.tmp",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = dir.join(tmp_name);
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.flush()?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        // Make the rename itself durable where the platform allows syncing a folder.
        if let Ok(d) = File::open(&dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

// ---------------------------------------------------------------------------------------------
// Delimited text

fn read_text(path: &Path, name: &str) -> Result<Table, GameError> {
    let bytes = read_input(path, MAX_FILE_BYTES)
        .map_err(|e| whole_file(name, format!("cannot read {}: {e}", path.display())))?;
    let text = match String::from_utf8(bytes) {
        Ok(text) => text,
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let bytes = e.as_bytes();
            let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
            return Err(error(
                name,
                Some(line),
                None,
                format!(
                    "is not UTF-8 text (byte 0x{:02x} at offset {at})",
                    bytes[at]
                ),
            ));
        }
    };
    // Spreadsheets often start UTF-8 files with a byte-order mark.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let tsv = path
        .extension()
        .and_then(OsStr::to_str)
        .is_some_and(|e| e.eq_ignore_ascii_case("tsv"));
    parse_text(text, name, tsv)
}

fn is_content(line: &str) -> bool {
    let line = line.trim();
    !line.is_empty() && !line.starts_with('#')
}

fn parse_text(text: &str, name: &str, tsv: bool) -> Result<Table, GameError> {
    // Lines end in LF or CRLF; a lone CR (old Mac line ends) would fold the file into one line.
    let bytes = text.as_bytes();
    if let Some(k) = (0..bytes.len())
        .find(|&k| bytes[k] == b'\r' && bytes.get(k + 1).is_some_and(|&b| b != b'\n'))
    {
        let line = 1 + bytes[..k].iter().filter(|&&b| b == b'\n').count();
        return Err(error(
            name,
            Some(line),
            None,
            "has a line ending in a lone carriage return (CR, old Mac line ends): lines must \
             end in LF or CRLF; convert the file (e.g. `tr '\\r' '\\n'`)"
                .into(),
        ));
    }
    let first = text.lines().find(|l| is_content(l)).unwrap_or("");
    let separator = if first.contains(',') {
        Separator::Byte(b',')
    } else if tsv {
        Separator::Byte(b'\t')
    } else {
        Separator::Whitespace
    };
    let mut rows = RowBuilder::new(name);
    // Lines are walked here rather than records by the csv crate: its record positions skip
    // blank and comment lines, and every error must name the line as an editor shows it.
    for (k, line) in text.lines().enumerate() {
        if !is_content(line) {
            continue;
        }
        let fields = split_line(line, separator);
        // Spreadsheets write empty rows as ",,".
        if fields.iter().all(|f| f.is_empty()) {
            continue;
        }
        let fields: Vec<&str> = fields.iter().map(|f| f.as_ref()).collect();
        rows.push(k + 1, &fields)?;
    }
    rows.finish()
}

#[derive(Clone, Copy)]
enum Separator {
    Byte(u8),
    Whitespace,
}

/// Splits one line into trimmed fields, honouring quotes (`"a, b"` is one field).
fn split_line(line: &str, separator: Separator) -> Vec<Cow<'_, str>> {
    match separator {
        Separator::Byte(d) if !line.contains('"') => line
            .split(char::from(d))
            .map(|f| Cow::Borrowed(f.trim()))
            .collect(),
        // The csv crate knows the quoting rules (`"say ""hi"""`); quoted lines are rare
        // (header names), so a reader per such line costs nothing that matters.
        Separator::Byte(d) => {
            let mut reader = csv::ReaderBuilder::new()
                .has_headers(false)
                .flexible(true)
                .trim(csv::Trim::All)
                .delimiter(d)
                .from_reader(line.as_bytes());
            let mut record = csv::StringRecord::new();
            match reader.read_record(&mut record) {
                Ok(true) => record.iter().map(|f| Cow::Owned(f.to_string())).collect(),
                _ => vec![Cow::Borrowed(line.trim())],
            }
        }
        Separator::Whitespace => {
            let mut fields = Vec::new();
            let mut rest = line.trim_start();
            while let Some(c) = rest.chars().next() {
                let (field, after) = if c == '"' || c == '\'' {
                    let body = &rest[1..];
                    match body.find(c) {
                        Some(k) => (&body[..k], &body[k + 1..]),
                        None => (body, ""),
                    }
                } else {
                    let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
                    (&rest[..end], &rest[end..])
                };
                fields.push(Cow::Borrowed(field));
                rest = after.trim_start();
            }
            fields
        }
    }
}

/// Collects rows of fields into a row-major buffer, taking the first row as a header when one of
/// its fields is not a number.
struct RowBuilder<'a> {
    name: &'a str,
    /// Width and the line that set it, once the first row is seen.
    width: Option<(usize, usize)>,
    header: Option<Header>,
    values: Vec<f64>,
    rows: usize,
}

impl<'a> RowBuilder<'a> {
    fn new(name: &'a str) -> Self {
        RowBuilder {
            name,
            width: None,
            header: None,
            values: Vec::new(),
            rows: 0,
        }
    }

    fn push(&mut self, line: usize, fields: &[&str]) -> Result<(), GameError> {
        let Some((width, width_line)) = self.width else {
            self.width = Some((fields.len(), line));
            // An empty field alone does not make a header (pandas writes ",u,y" headers, but
            // ",2" is a data row with a hole, to be reported rather than skipped).
            if fields
                .iter()
                .any(|f| !f.is_empty() && f.parse::<f64>().is_err())
            {
                self.header = Some(Header {
                    line,
                    names: fields.iter().map(|f| f.to_string()).collect(),
                });
                return Ok(());
            }
            return self.push_values(line, fields);
        };
        if fields.len() != width {
            let like = if self.header.is_some() {
                "the header"
            } else {
                "the first row"
            };
            return Err(error(
                self.name,
                Some(line),
                None,
                format!(
                    "row has {}, expected {width} like {like} on line {width_line}",
                    plural(fields.len(), "field")
                ),
            ));
        }
        self.push_values(line, fields)
    }

    fn push_values(&mut self, line: usize, fields: &[&str]) -> Result<(), GameError> {
        for (j, field) in fields.iter().enumerate() {
            let v = parse_number(field)
                .map_err(|message| error(self.name, Some(line), Some(j + 1), message))?;
            self.values.push(v);
        }
        self.rows += 1;
        Ok(())
    }

    fn finish(self) -> Result<Table, GameError> {
        if self.rows == 0 {
            let message = match &self.header {
                Some(h) => format!("has a header row (line {}) but no data rows", h.line),
                None => "has no data rows (the file is empty or holds only comments)".to_string(),
            };
            return Err(whole_file(self.name, message));
        }
        let width = self.width.map_or(0, |(w, _)| w);
        let values = self.values;
        Ok(Table {
            mat: Mat::from_fn(self.rows, width, |i, j| values[i * width + j]),
            header: self.header,
            npy: false,
        })
    }
}

fn parse_number(field: &str) -> Result<f64, String> {
    if field.is_empty() {
        return Err("empty field, expected a number".into());
    }
    match field.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => {
            let lower = field.to_ascii_lowercase();
            if lower.contains("nan") || lower.contains("inf") {
                Err(format!(
                    "\"{}\" is not a finite number (NaN and infinities are not allowed)",
                    shorten(field)
                ))
            } else {
                Err(format!(
                    "\"{}\" is not a finite number (it is out of the range of f64)",
                    shorten(field)
                ))
            }
        }
        Err(_) => {
            let hint = if field.contains(';') || field.contains(',') {
                " (fields are separated by commas or by whitespace, the same way on every line)"
            } else {
                ""
            };
            Err(format!("\"{}\" is not a number{hint}", shorten(field)))
        }
    }
}

/// Keeps error messages short when a field is long garbage.
fn shorten(field: &str) -> String {
    const MAX: usize = 40;
    match field.char_indices().nth(MAX) {
        Some((k, _)) => format!("{}…", &field[..k]),
        None => field.to_string(),
    }
}

// ---------------------------------------------------------------------------------------------
// numpy .npy
//
// The header is parsed here rather than with a crate: only '<f8' arrays of one or two dimensions
// are accepted, so the part of the format needed is small, and every length the file states is
// checked against the file before anything is allocated. `npyz` (the maintained crate) allocates
// the header buffer from the untrusted 32-bit length field and multiplies the shape unchecked,
// which is what a bounded reader must not do.

const NPY_MAGIC: &[u8; 6] = b"\x93NUMPY";

/// numpy itself refuses headers above 10 000 bytes by default; an '<f8' header needs ~128.
const NPY_MAX_HEADER: u64 = 1 << 16;

/// Nesting allowed in the header literal (numpy's own headers nest two levels).
const NPY_MAX_DEPTH: usize = 16;

struct NpyArray {
    mat: Mat<f64>,
    one_d: bool,
}

fn read_npy_array(path: &Path, name: &str) -> Result<NpyArray, GameError> {
    let (file, len) = open(path, name)?;
    // Never more than the length checked, whatever the file does while it is read.
    let mut reader = BufReader::with_capacity(1 << 16, file.take(len));
    let early_end = |what: &str, e: std::io::Error| {
        whole_file(
            name,
            format!("file ends inside the {what} ({len} bytes in all): {e}"),
        )
    };

    let mut pre = [0u8; 12];
    if len < 10 {
        return Err(whole_file(
            name,
            format!("is not a .npy file: it has only {len} bytes"),
        ));
    }
    reader
        .read_exact(&mut pre[..10])
        .map_err(|e| early_end("preamble", e))?;
    if &pre[..6] != NPY_MAGIC {
        return Err(whole_file(
            name,
            format!(
                "is not a .npy file: it does not start with the magic string \\x93NUMPY \
                 (first bytes {})",
                hex(&pre[..6])
            ),
        ));
    }
    let (major, minor) = (pre[6], pre[7]);
    let (header_len, preamble) = match (major, minor) {
        (1, 0) => (u64::from(u16::from_le_bytes([pre[8], pre[9]])), 10u64),
        (2, 0) | (3, 0) => {
            reader
                .read_exact(&mut pre[10..12])
                .map_err(|e| early_end("preamble", e))?;
            let n = u32::from_le_bytes([pre[8], pre[9], pre[10], pre[11]]);
            (u64::from(n), 12u64)
        }
        _ => {
            return Err(whole_file(
                name,
                format!(
                    "unsupported .npy format version {major}.{minor} (1.0, 2.0 and 3.0 are read)"
                ),
            ))
        }
    };
    if header_len > NPY_MAX_HEADER {
        return Err(whole_file(
            name,
            format!(
                "the .npy header claims {header_len} bytes, more than the {NPY_MAX_HEADER} allowed"
            ),
        ));
    }
    let data_start = preamble + header_len;
    if data_start > len {
        return Err(whole_file(
            name,
            format!(
                "the .npy header claims {header_len} bytes but the file holds only {} after the \
                 preamble",
                len - preamble
            ),
        ));
    }
    // Bounded by NPY_MAX_HEADER and by the file's length.
    let mut header_bytes = vec![0u8; header_len as usize];
    reader
        .read_exact(&mut header_bytes)
        .map_err(|e| early_end("header", e))?;
    let header = std::str::from_utf8(&header_bytes).map_err(|e| {
        whole_file(
            name,
            format!(
                "the .npy header is not text (invalid byte at offset {})",
                e.valid_up_to()
            ),
        )
    })?;
    let header = parse_npy_header(header).map_err(|message| whole_file(name, message))?;

    let shape_text = shape_string(&header.shape);
    let (rows, cols, one_d) = match header.shape.as_slice() {
        [n] => (*n, 1, true),
        [r, c] => (*r, *c, false),
        [] => {
            return Err(whole_file(
                name,
                "is a 0-D (scalar) array; expected a 2-D array with one row per time step".into(),
            ))
        }
        dims => {
            return Err(whole_file(
                name,
                format!(
                    "is a {}-D array of shape {shape_text}; expected a 2-D array with one row per \
                     time step",
                    dims.len()
                ),
            ))
        }
    };
    let too_large = || {
        whole_file(
            name,
            format!("the .npy header's shape {shape_text} is too large: its size overflows"),
        )
    };
    let count = rows.checked_mul(cols).ok_or_else(too_large)?;
    let bytes = count.checked_mul(8).ok_or_else(too_large)?;
    let available = len - data_start;
    if bytes > available {
        return Err(whole_file(
            name,
            format!(
                "the .npy header claims shape {shape_text}, {bytes} bytes of data, but the file \
                 holds only {available} bytes after the header"
            ),
        ));
    }
    if bytes < available {
        return Err(whole_file(
            name,
            format!(
                "the file holds {available} bytes after the .npy header, more than the {bytes} \
                 bytes of shape {shape_text}"
            ),
        ));
    }
    if rows == 0 {
        return Err(whole_file(
            name,
            format!("has no data rows (shape {shape_text})"),
        ));
    }
    // With no columns the data length bounds nothing: (2^62, 0) would be a matrix of 2^62 rows.
    if cols == 0 {
        return Err(whole_file(
            name,
            format!("has no data columns (shape {shape_text})"),
        ));
    }
    // Now bounded by the file's length, itself at most MAX_FILE_BYTES.
    let (rows, cols, count) = match (
        usize::try_from(rows),
        usize::try_from(cols),
        usize::try_from(count),
    ) {
        (Ok(r), Ok(c), Ok(n)) => (r, c, n),
        _ => return Err(too_large()),
    };

    let mut mat = Mat::<f64>::zeros(rows, cols);
    let mut buf = vec![0u8; 8 * count.clamp(1, 8192)];
    let mut done = 0usize;
    while done < count {
        let n = (count - done).min(buf.len() / 8);
        reader
            .read_exact(&mut buf[..8 * n])
            .map_err(|e| early_end("data", e))?;
        for (k, chunk) in buf[..8 * n].chunks_exact(8).enumerate() {
            let mut le = [0u8; 8];
            le.copy_from_slice(chunk);
            let v = f64::from_le_bytes(le);
            let idx = done + k;
            let (i, j) = if header.fortran_order {
                (idx % rows, idx / rows)
            } else {
                (idx / cols, idx % cols)
            };
            if !v.is_finite() {
                return Err(error(
                    name,
                    Some(i + 1),
                    Some(j + 1),
                    format!(
                        "value {v} is not a finite number (NaN and infinities are not allowed)"
                    ),
                ));
            }
            mat[(i, j)] = v;
        }
        done += n;
    }
    Ok(NpyArray { mat, one_d })
}

fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn shape_string(shape: &[u64]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

struct NpyHeader {
    fortran_order: bool,
    shape: Vec<u64>,
}

/// Parses the header dict, e.g. `{'descr': '<f8', 'fortran_order': False, 'shape': (5, 2), }`.
fn parse_npy_header(text: &str) -> Result<NpyHeader, String> {
    let mut parser = LiteralParser {
        text,
        pos: 0,
        depth: 0,
    };
    let bad = |e: String| {
        format!(
            "cannot parse the .npy header {:?}: {e}",
            shorten(text.trim_end())
        )
    };
    let entries = match parser.value().map_err(bad)? {
        Literal::Dict(entries) => entries,
        _ => return Err(bad("it is not a dict".into())),
    };
    parser.skip_space();
    if parser.pos != text.len() {
        return Err(bad(format!("unexpected text at byte {}", parser.pos)));
    }

    let (mut descr, mut fortran, mut shape) = (None, None, None);
    for (key, value, raw) in entries {
        match key {
            Literal::Str(k) if k == "descr" => descr = Some((value, raw)),
            Literal::Str(k) if k == "fortran_order" => fortran = Some(value),
            Literal::Str(k) if k == "shape" => shape = Some(value),
            _ => {
                return Err(format!(
                    "the .npy header has an unexpected key; it must hold exactly 'descr', \
                     'fortran_order' and 'shape' (header {:?})",
                    shorten(text.trim_end())
                ))
            }
        }
    }
    let (Some((descr, raw_descr)), Some(fortran), Some(shape)) = (descr, fortran, shape) else {
        return Err(format!(
            "the .npy header lacks one of 'descr', 'fortran_order' and 'shape' (header {:?})",
            shorten(text.trim_end())
        ));
    };
    match descr {
        Literal::Str(d) if d == "<f8" => {}
        Literal::Str(_) => {
            return Err(format!(
                "dtype {raw_descr} is not supported: data must be little-endian float64 ('<f8'); \
                 convert with numpy's astype('<f8')"
            ))
        }
        _ => {
            return Err(format!(
                "dtype {} (a structured dtype) is not supported: data must be little-endian \
                 float64 ('<f8')",
                shorten(&raw_descr)
            ))
        }
    }
    let Literal::Bool(fortran_order) = fortran else {
        return Err("the .npy header's 'fortran_order' is not True or False".into());
    };
    let dims = match shape {
        Literal::Seq(dims) => dims,
        _ => return Err("the .npy header's 'shape' is not a tuple".into()),
    };
    let mut shape = Vec::with_capacity(dims.len());
    for d in dims {
        match d {
            Literal::Int(Some(n)) => shape.push(n),
            Literal::Int(None) => {
                return Err("the .npy header's shape has a dimension too large for 64 bits".into())
            }
            Literal::NegInt => {
                return Err("the .npy header's shape has a negative dimension".into())
            }
            _ => return Err("the .npy header's shape holds something other than integers".into()),
        }
    }
    Ok(NpyHeader {
        fortran_order,
        shape,
    })
}

/// The Python literals a `.npy` header is made of.
enum Literal {
    Str(String),
    /// A non-negative integer; `None` when it does not fit in 64 bits.
    Int(Option<u64>),
    NegInt,
    Bool(bool),
    NoneValue,
    /// A tuple or a list.
    Seq(Vec<Literal>),
    /// Key, value and the value's source text.
    Dict(Vec<(Literal, Literal, String)>),
}

struct LiteralParser<'a> {
    text: &'a str,
    pos: usize,
    depth: usize,
}

impl LiteralParser<'_> {
    fn peek(&self) -> Option<u8> {
        self.text.as_bytes().get(self.pos).copied()
    }

    fn skip_space(&mut self) {
        while self.peek().is_some_and(|b| b.is_ascii_whitespace()) {
            self.pos += 1;
        }
    }

    fn expected(&self, what: &str) -> String {
        match self.peek() {
            Some(_) => format!("expected {what} at byte {}", self.pos),
            None => format!("expected {what} at the end"),
        }
    }

    fn value(&mut self) -> Result<Literal, String> {
        self.skip_space();
        match self.peek() {
            Some(q @ (b'\'' | b'"')) => self.string(q),
            Some(b'(') => self.nested(|p| p.seq(b')')),
            Some(b'[') => self.nested(|p| p.seq(b']')),
            Some(b'{') => self.nested(|p| p.dict()),
            Some(b'-') => {
                self.pos += 1;
                match self.int()? {
                    Literal::Int(Some(0)) => Ok(Literal::Int(Some(0))),
                    _ => Ok(Literal::NegInt),
                }
            }
            Some(b'0'..=b'9') => self.int(),
            Some(b) if b.is_ascii_alphabetic() => {
                let start = self.pos;
                while self
                    .peek()
                    .is_some_and(|b| b.is_ascii_alphanumeric() || b == b'_')
                {
                    self.pos += 1;
                }
                match &self.text[start..self.pos] {
                    "True" => Ok(Literal::Bool(true)),
                    "False" => Ok(Literal::Bool(false)),
                    "None" => Ok(Literal::NoneValue),
                    word => Err(format!("unknown word {word:?} at byte {start}")),
                }
            }
            _ => Err(self.expected("a value")),
        }
    }

    fn nested(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<Literal, String>,
    ) -> Result<Literal, String> {
        if self.depth >= NPY_MAX_DEPTH {
            return Err(format!("nested more than {NPY_MAX_DEPTH} levels"));
        }
        self.depth += 1;
        self.pos += 1; // the opening bracket
        let v = f(self);
        self.depth -= 1;
        v
    }

    fn string(&mut self, quote: u8) -> Result<Literal, String> {
        self.pos += 1;
        let mut s = String::new();
        loop {
            let rest = &self.text[self.pos..];
            let Some(c) = rest.chars().next() else {
                return Err("unterminated string".into());
            };
            self.pos += c.len_utf8();
            match c {
                '\\' => {
                    // Escapes do not occur in dtype strings; keep the escaped character.
                    let Some(e) = self.text[self.pos..].chars().next() else {
                        return Err("unterminated string".into());
                    };
                    self.pos += e.len_utf8();
                    s.push(e);
                }
                c if c as u32 == u32::from(quote) => return Ok(Literal::Str(s)),
                c => s.push(c),
            }
        }
    }

    fn int(&mut self) -> Result<Literal, String> {
        let start = self.pos;
        let mut n: Option<u64> = Some(0);
        while let Some(b @ b'0'..=b'9') = self.peek() {
            n = n
                .and_then(|n| n.checked_mul(10))
                .and_then(|n| n.checked_add(u64::from(b - b'0')));
            self.pos += 1;
        }
        if self.pos == start {
            return Err(self.expected("a digit"));
        }
        // Python 2's numpy wrote long integers as `5L`.
        if self.peek() == Some(b'L') {
            self.pos += 1;
        }
        Ok(Literal::Int(n))
    }

    fn seq(&mut self, close: u8) -> Result<Literal, String> {
        let mut items = Vec::new();
        loop {
            self.skip_space();
            if self.peek() == Some(close) {
                self.pos += 1;
                return Ok(Literal::Seq(items));
            }
            items.push(self.value()?);
            self.skip_space();
            match self.peek() {
                Some(b',') => self.pos += 1,
                Some(b) if b == close => {}
                _ => return Err(self.expected(&format!("',' or '{}'", close as char))),
            }
        }
    }

    fn dict(&mut self) -> Result<Literal, String> {
        let mut entries = Vec::new();
        loop {
            self.skip_space();
            if self.peek() == Some(b'}') {
                self.pos += 1;
                return Ok(Literal::Dict(entries));
            }
            let key = self.value()?;
            self.skip_space();
            if self.peek() != Some(b':') {
                return Err(self.expected("':'"));
            }
            self.pos += 1;
            self.skip_space();
            let start = self.pos;
            let value = self.value()?;
            let raw = self.text[start..self.pos].to_string();
            entries.push((key, value, raw));
            self.skip_space();
            match self.peek() {
                Some(b',') => self.pos += 1,
                Some(b'}') => {}
                _ => return Err(self.expected("',' or '}'")),
            }
        }
    }
}
