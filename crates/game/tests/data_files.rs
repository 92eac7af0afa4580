//! Offline data read from CSV, text and `.npy` files: the same `Game` as the same data inline,
//! bit for bit, and every malformed file refused with an error naming the file, row and column.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use ddgame_game::problem::ProblemFile;
use ddgame_game::{read_csv, read_npy, DataFile, Game, GameError};
use ddgame_testkit::npy::{npy_bytes, npy_f64};
use faer::MatRef;
use proptest::prelude::*;

// ---------------------------------------------------------------------------------------------
// Helpers

/// A fresh folder under the system's temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "ddgame-game-data-files-{}-{tag}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create temp dir");
        TempDir(dir)
    }

    fn path(&self) -> &Path {
        &self.0
    }

    fn write(&self, name: &str, bytes: impl AsRef<[u8]>) {
        std::fs::write(self.0.join(name), bytes).expect("write fixture");
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A valid problem of m one-input players and p outputs, with the given `data` entries (JSON).
fn problem(m: usize, p: usize, data: &[String]) -> String {
    let eye = |n: usize| {
        let rows: Vec<String> = (0..n)
            .map(|i| {
                let row: Vec<&str> = (0..n).map(|j| if i == j { "1.0" } else { "0.0" }).collect();
                format!("[{}]", row.join(", "))
            })
            .collect();
        format!("[{}]", rows.join(", "))
    };
    let zeros = |n: usize| format!("[{}]", vec!["0.0"; n].join(", "));
    let players: Vec<String> = (0..m)
        .map(|i| {
            let r: Vec<&str> = (0..m)
                .map(|j| if i == j { "[[1.0]]" } else { "[[0.0]]" })
                .collect();
            format!(
                r#"{{"inputs": 1, "q": {}, "r": [{}], "discount": 0.9, "reference": {}}}"#,
                eye(p),
                r.join(", "),
                zeros(p)
            )
        })
        .collect();
    format!(
        r#"{{"t_ini": 1, "players": [{}], "data": [{}], "initial": {{"u": [{}], "y": [{}]}}}}"#,
        players.join(", "),
        data.join(", "),
        zeros(m),
        zeros(p)
    )
}

fn load(dir: &Path, json: &str) -> Result<Game, GameError> {
    ProblemFile::from_json(json)?.into_game(dir)
}

/// Rows as a JSON array, each number in Rust's round-trip formatting.
fn json_rows(rows: &[Vec<f64>]) -> String {
    let rows: Vec<String> = rows
        .iter()
        .map(|r| {
            let r: Vec<String> = r.iter().map(|v| format!("{v:?}")).collect();
            format!("[{}]", r.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

fn inline(u: &[Vec<f64>], y: &[Vec<f64>]) -> String {
    format!(r#"{{"u": {}, "y": {}}}"#, json_rows(u), json_rows(y))
}

/// Rows as delimited text, each number in Rust's round-trip formatting.
fn text(header: Option<&str>, rows: &[Vec<f64>], sep: &str, newline: &str) -> String {
    let mut s = String::new();
    if let Some(h) = header {
        s.push_str(h);
        s.push_str(newline);
    }
    for r in rows {
        let r: Vec<String> = r.iter().map(|v| format!("{v}")).collect();
        s.push_str(&r.join(sep));
        s.push_str(newline);
    }
    s
}

fn f64_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Deterministic awkward f64 values: any finite bit pattern, ordinary sizes and edge cases.
fn values(rows: usize, cols: usize, seed: u64) -> Vec<Vec<f64>> {
    const SPECIAL: [f64; 10] = [
        -0.0,
        5e-324,
        f64::MIN_POSITIVE,
        f64::MAX,
        -f64::MAX,
        0.1,
        1.0 / 3.0,
        1e22,
        9007199254740993.0,
        -1.9836689537657826,
    ];
    let mut state = seed;
    let mut next = move || {
        // splitmix64
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let mut k = 0usize;
    (0..rows)
        .map(|_| {
            (0..cols)
                .map(|_| {
                    k += 1;
                    match k % 3 {
                        0 => loop {
                            let v = f64::from_bits(next());
                            if v.is_finite() {
                                break v;
                            }
                        },
                        1 => (next() >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0,
                        _ => SPECIAL[(next() % SPECIAL.len() as u64) as usize],
                    }
                })
                .collect()
        })
        .collect()
}

fn columns(rows: &[Vec<f64>], range: std::ops::Range<usize>) -> Vec<Vec<f64>> {
    rows.iter().map(|r| r[range.clone()].to_vec()).collect()
}

fn assert_bits(what: &str, got: MatRef<'_, f64>, want: &[Vec<f64>]) {
    assert_eq!(got.nrows(), want.len(), "{what}: rows");
    for (i, row) in want.iter().enumerate() {
        assert_eq!(got.ncols(), row.len(), "{what}: columns");
        for (j, v) in row.iter().enumerate() {
            assert_eq!(
                got[(i, j)].to_bits(),
                v.to_bits(),
                "{what}: entry ({i}, {j}) is {:?}, expected {v:?}",
                got[(i, j)]
            );
        }
    }
}

fn assert_same_data(game: &Game, reference: usize) {
    let r = &game.data[reference];
    for (s, w) in game.data.iter().enumerate() {
        for (name, got, want) in [("u", &w.u, &r.u), ("y", &w.y, &r.y)] {
            assert_eq!(got.shape(), want.shape(), "data[{s}].{name} shape");
            for i in 0..want.nrows() {
                for j in 0..want.ncols() {
                    assert_eq!(
                        got[(i, j)].to_bits(),
                        want[(i, j)].to_bits(),
                        "data[{s}].{name} entry ({i}, {j})"
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Files equal to inline data

#[test]
fn text_and_npy_files_give_the_inline_data_bit_for_bit() {
    let dir = TempDir::new("same");
    let (m, p) = (2, 2);
    let w = values(7, m + p, 1); // columns u1 u2 y1 y2
    let (u, y) = (columns(&w, 0..m), columns(&w, m..m + p));
    let mut data = vec![inline(&u, &y)];

    // Comma separated, no header; comma separated with a header, CRLF and trailing blank lines.
    dir.write("u.csv", text(None, &u, ",", "\n"));
    dir.write("y.csv", text(Some("y1,y2"), &y, ", ", "\r\n") + "\r\n\r\n");
    data.push(r#"{"u": "u.csv", "y": "y.csv"}"#.into());

    // Whitespace separated (runs of spaces and tabs) with a comment and a header; tab separated.
    let mut txt = String::from("# inputs of both players\n  \"u 1\"   'u2'\n");
    txt += &text(None, &u, " \t  ", "\n");
    txt += "\n   \n";
    dir.write("u.txt", txt);
    dir.write("y.tsv", text(None, &y, "\t", "\n"));
    data.push(r#"{"u": "u.txt", "y": "y.tsv"}"#.into());

    // .npy in C order and in Fortran order, either way round.
    dir.write("u_c.npy", npy_f64(&u, false));
    dir.write("y_f.npy", npy_f64(&y, true));
    dir.write("u_f.npy", npy_f64(&u, true));
    dir.write("y_c.npy", npy_f64(&y, false));
    data.push(r#"{"u": "u_c.npy", "y": "y_f.npy"}"#.into());
    data.push(r#"{"u": "u_f.npy", "y": "y_c.npy"}"#.into());

    // One file, columns by header name (in another order, with a column that is not used).
    let named: Vec<Vec<f64>> = w
        .iter()
        .enumerate()
        .map(|(k, r)| vec![k as f64, r[2], r[0], r[3], r[1]])
        .collect();
    dir.write(
        "named.csv",
        text(Some("# exported\n,y1,\"u1\",y2,u2"), &named, ",", "\n"),
    );
    data.push(
        r#"{"file": "named.csv", "u_columns": ["u1", "u2"], "y_columns": ["y1", "y2"]}"#.into(),
    );

    // One file, columns by range: whitespace text without header, and .npy in both orders.
    dir.write("w.txt", text(None, &w, " ", "\n"));
    data.push(r#"{"file": "w.txt", "u_columns": [0, 2], "y_columns": [2, 4]}"#.into());
    dir.write("w_c.npy", npy_f64(&w, false));
    dir.write("w_f.npy", npy_f64(&w, true));
    data.push(r#"{"file": "w_c.npy", "u_columns": [0, 2], "y_columns": [2, 4]}"#.into());
    data.push(r#"{"file": "w_f.npy", "u_columns": [0, 2], "y_columns": [2, 4]}"#.into());

    // Extensions are matched case-insensitively.
    dir.write("W.CSV", text(Some("a,b,c,d"), &w, ",", "\n"));
    data.push(r#"{"file": "W.CSV", "u_columns": [0, 2], "y_columns": ["c", "d"]}"#.into());

    let game = load(dir.path(), &problem(m, p, &data)).expect("problem loads");
    assert_eq!(game.data.len(), data.len());
    // The inline entry holds exactly the numbers written (JSON parsing is exact).
    assert_bits("inline u", game.data[0].u.as_ref(), &u);
    assert_bits("inline y", game.data[0].y.as_ref(), &y);
    assert_same_data(&game, 0);
}

#[test]
fn overlapping_column_selections_share_columns() {
    let dir = TempDir::new("overlap");
    let w = values(5, 3, 2);
    dir.write("w.csv", text(None, &w, ",", "\n"));
    dir.write("w.npy", npy_f64(&w, true));
    let data = [
        inline(&columns(&w, 0..2), &columns(&w, 1..3)),
        r#"{"file": "w.csv", "u_columns": [0, 2], "y_columns": [1, 3]}"#.into(),
        r#"{"file": "w.npy", "u_columns": [0, 2], "y_columns": [1, 3]}"#.into(),
    ];
    let game = load(dir.path(), &problem(2, 2, &data)).expect("problem loads");
    assert_same_data(&game, 0);
}

#[test]
fn an_explicit_index_list_selects_those_columns_in_that_order() {
    let dir = TempDir::new("indices");
    let w = values(6, 5, 3);
    dir.write("w.csv", text(None, &w, ",", "\n"));
    let pick = |ks: &[usize]| -> Vec<Vec<f64>> {
        w.iter()
            .map(|r| ks.iter().map(|&k| r[k]).collect())
            .collect()
    };
    let data = [
        inline(&pick(&[4, 0]), &pick(&[1, 3])),
        r#"{"file": "w.csv", "u_columns": {"indices": [4, 0]}, "y_columns": {"indices": [1, 3]}}"#
            .into(),
    ];
    let game = load(dir.path(), &problem(2, 2, &data)).expect("problem loads");
    assert_same_data(&game, 0);

    let past =
        [r#"{"file": "w.csv", "u_columns": {"indices": [0, 5]}, "y_columns": [1, 3]}"#.into()];
    let err = load(dir.path(), &problem(2, 2, &past))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("u_columns names column 5, past the last column: the file has 5 columns"),
        "{err}"
    );
}

#[test]
fn the_initial_window_may_name_files_like_the_data() {
    let dir = TempDir::new("initial_files");
    let w = values(6, 4, 5);
    dir.write("w.csv", text(None, &w, ",", "\n"));
    let u_ini = vec![vec![0.25, -1.5]];
    let y_ini = vec![vec![3.0, 0.125]];
    dir.write("u_ini.csv", text(None, &u_ini, ",", "\n"));
    dir.write("y_ini.npy", npy_f64(&y_ini, true));
    let data = [r#"{"file": "w.csv", "u_columns": [0, 2], "y_columns": [2, 4]}"#.into()];
    let inline = problem(2, 2, &data)
        .replace(
            r#""u": [[0.0, 0.0]]"#,
            &format!(r#""u": {}"#, json_rows(&u_ini)),
        )
        .replace(
            r#""y": [[0.0, 0.0]]}"#,
            &format!(r#""y": {}}}"#, json_rows(&y_ini)),
        );
    let files = problem(2, 2, &data)
        .replace(r#""u": [[0.0, 0.0]]"#, r#""u": "u_ini.csv""#)
        .replace(r#""y": [[0.0, 0.0]]}"#, r#""y": "y_ini.npy"}"#);
    assert!(
        files.contains("u_ini.csv") && files.contains("y_ini.npy"),
        "{files}"
    );
    let a = load(dir.path(), &inline).expect("inline window");
    let b = load(dir.path(), &files).expect("window from files");
    assert_bits("initial.u", b.initial.u.as_ref(), &u_ini);
    assert_bits("initial.y", b.initial.y.as_ref(), &y_ini);
    assert_eq!(a.initial.u, b.initial.u);

    let missing = problem(2, 2, &data).replace(r#""u": [[0.0, 0.0]]"#, r#""u": "none.csv""#);
    let err = load(dir.path(), &missing).unwrap_err().to_string();
    assert!(err.contains("none.csv"), "{err}");
}

/// NUMPY_VALUES of tests/fixtures/make_npy_fixtures.py, which wrote the numpy_*.npy fixtures.
const NUMPY_VALUES: [[&str; 4]; 5] = [
    ["0.1", "-0.2", "0.30000000000000004", "-1e-300"],
    [
        "3.141592653589793",
        "-2.718281828459045",
        "1.7976931348623157e308",
        "5e-324",
    ],
    ["-0.0", "123456789.125", "0.3333333333333333", "-7.0"],
    [
        "2.2250738585072014e-308",
        "9007199254740993",
        "-1.9836689537657826",
        "0.9331515487743589",
    ],
    ["1e22", "-4.35e-5", "6.02214076e23", "42.0"],
];

fn numpy_values() -> Vec<Vec<f64>> {
    NUMPY_VALUES
        .iter()
        .map(|r| r.iter().map(|s| s.parse().unwrap()).collect())
        .collect()
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

#[test]
fn files_written_by_numpy_are_read_exactly() {
    let w = numpy_values();
    for file in ["numpy_c.npy", "numpy_f.npy", "numpy_v2.npy"] {
        let mat = read_npy(&fixtures().join(file), file).expect(file);
        assert_bits(file, mat.as_ref(), &w);
    }
    let data = [
        inline(&columns(&w, 0..2), &columns(&w, 2..4)),
        r#"{"file": "numpy_c.npy", "u_columns": [0, 2], "y_columns": [2, 4]}"#.into(),
        r#"{"file": "numpy_f.npy", "u_columns": [0, 2], "y_columns": [2, 4]}"#.into(),
        r#"{"file": "numpy_v2.npy", "u_columns": [0, 2], "y_columns": [2, 4]}"#.into(),
    ];
    let game = load(&fixtures(), &problem(2, 2, &data)).expect("problem loads");
    assert_bits("inline u", game.data[0].u.as_ref(), &columns(&w, 0..2));
    assert_same_data(&game, 0);

    // A 1-D array is one column, where one column is expected.
    let y = columns(&w, 1..2);
    let data = [
        inline(&columns(&w, 0..1), &y),
        format!(r#"{{"u": "numpy_1d.npy", "y": {}}}"#, json_rows(&y)),
    ];
    let game = load(&fixtures(), &problem(1, 1, &data)).expect("problem loads");
    assert_same_data(&game, 0);
}

#[test]
fn read_csv_returns_the_header_names() {
    let dir = TempDir::new("header");
    dir.write("a.csv", "# note\n\"u, first\",y\n1,2\n3,4\n");
    let (mat, header) = read_csv(&dir.path().join("a.csv"), "a.csv").unwrap();
    assert_eq!(header, Some(vec!["u, first".to_string(), "y".to_string()]));
    assert_bits("a.csv", mat.as_ref(), &[vec![1.0, 2.0], vec![3.0, 4.0]]);
    dir.write("b.txt", "1 2\n3 4\n");
    let (mat, header) = read_csv(&dir.path().join("b.txt"), "b.txt").unwrap();
    assert_eq!(header, None);
    assert_eq!(mat.shape(), (2, 2));
}

#[test]
fn formats_follow_the_extension() {
    let df = |name: &str| DataFile::from_path(Path::new(name), name);
    assert_eq!(df("a.csv"), Ok(DataFile::Csv));
    assert_eq!(df("dir/a.TXT"), Ok(DataFile::Csv));
    assert_eq!(df("a.tsv"), Ok(DataFile::Csv));
    assert_eq!(df("a.Npy"), Ok(DataFile::Npy));
    assert!(df("a.json").is_err());
    assert!(df("a").is_err());
}

// ---------------------------------------------------------------------------------------------
// Malformed files

/// Five rows of one column.
const COL5: &str = "1\n2\n3\n4\n5\n";
const INLINE5: &str = "[[1.0], [2.0], [3.0], [4.0], [5.0]]";

struct Case {
    label: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    m: usize,
    p: usize,
    data: String,
    file: &'static str,
    row: Option<usize>,
    column: Option<usize>,
    message: &'static str,
}

/// u read from `file` (with the given content), y inline; m = p = 1 unless the case says so.
fn u_case(
    label: &'static str,
    file: &'static str,
    content: impl Into<Vec<u8>>,
    row: Option<usize>,
    column: Option<usize>,
    message: &'static str,
) -> Case {
    Case {
        label,
        files: vec![(file, content.into())],
        m: 1,
        p: 1,
        data: format!(r#"{{"u": "{file}", "y": {INLINE5}}}"#),
        file,
        row,
        column,
        message,
    }
}

/// One file `w.*` with column selections `u_columns`, `y_columns` (JSON); m = p = 1.
fn columns_case(
    label: &'static str,
    file: &'static str,
    content: impl Into<Vec<u8>>,
    u_columns: &str,
    y_columns: &str,
    row: Option<usize>,
    message: &'static str,
) -> Case {
    Case {
        label,
        files: vec![(file, content.into())],
        m: 1,
        p: 1,
        data: format!(
            r#"{{"file": "{file}", "u_columns": {u_columns}, "y_columns": {y_columns}}}"#
        ),
        file,
        row,
        column: None,
        message,
    }
}

fn with_m(mut case: Case, m: usize) -> Case {
    case.m = m;
    case
}

fn npy_header(descr: &str, shape: &str) -> String {
    format!("{{'descr': {descr}, 'fortran_order': False, 'shape': {shape}, }}")
}

fn malformed_cases() -> Vec<Case> {
    let five = f64_bytes(&[1.0, 2.0, 3.0, 4.0, 5.0]);
    let mut nan_fortran = f64_bytes(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]);
    // Fortran order: element 7 is row 3 (index 2) of column 2 (index 1).
    nan_fortran[7 * 8..8 * 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let mut bad_version = npy_bytes(&npy_header("'<f8'", "(5, 1)"), &five);
    bad_version[6] = 9;
    let mut long_header = npy_bytes(&npy_header("'<f8'", "(5, 1)"), &five);
    long_header[8..10].copy_from_slice(&1000u16.to_le_bytes());

    vec![
        // Text files.
        u_case("missing file", "missing.csv", "", None, None, "cannot read"),
        u_case("empty file", "empty.csv", "", None, None, "has no data rows"),
        u_case(
            "comments only",
            "comments.txt",
            "# nothing here\n\n   \n",
            None,
            None,
            "has no data rows",
        ),
        u_case(
            "header only",
            "header.csv",
            "u\n",
            None,
            None,
            "has a header row (line 1) but no data rows",
        ),
        with_m(
            u_case(
                "ragged row",
                "ragged.csv",
                "1,2\n3,4\n\n5\n6,7\n",
                Some(4),
                None,
                "row has 1 field, expected 2 like the first row on line 1",
            ),
            2,
        ),
        u_case(
            "ragged row, whitespace",
            "ragged.txt",
            "# u\n1\n2\n3 4\n",
            Some(4),
            None,
            "row has 2 fields, expected 1",
        ),
        u_case(
            "non-numeric field",
            "word.csv",
            "1\n2\nabc\n4\n5\n",
            Some(3),
            Some(1),
            "\"abc\" is not a number",
        ),
        with_m(
            u_case(
                "non-numeric field after a header",
                "word2.csv",
                "a,b\n1,2\n3,x1\n",
                Some(3),
                Some(2),
                "\"x1\" is not a number",
            ),
            2,
        ),
        with_m(
            u_case(
                "semicolon separated",
                "semi.csv",
                "a;b\n1;2\n",
                Some(2),
                Some(1),
                "\"1;2\" is not a number (fields are separated by commas or by whitespace",
            ),
            2,
        ),
        with_m(
            u_case(
                "empty field in the first row",
                "hole1.csv",
                ",2\n3,4\n",
                Some(1),
                Some(1),
                "empty field, expected a number",
            ),
            2,
        ),
        with_m(
            u_case(
                "empty field",
                "hole.csv",
                "1,2\n,3\n",
                Some(2),
                Some(1),
                "empty field, expected a number",
            ),
            2,
        ),
        u_case(
            "nan value",
            "nan.csv",
            "1\nnan\n3\n4\n5\n",
            Some(2),
            Some(1),
            "\"nan\" is not a finite number (NaN and infinities are not allowed)",
        ),
        with_m(
            u_case(
                "infinite value",
                "inf.txt",
                "1 2\n3 -inf\n",
                Some(2),
                Some(2),
                "\"-inf\" is not a finite number",
            ),
            2,
        ),
        u_case(
            "value out of range",
            "big.csv",
            "1\n1e400\n",
            Some(2),
            Some(1),
            "\"1e400\" is not a finite number (it is out of the range of f64)",
        ),
        u_case(
            "not UTF-8",
            "latin1.csv",
            b"1\n2\n\xe9\n".to_vec(),
            Some(3),
            None,
            "is not UTF-8 text",
        ),
        u_case(
            "wrong width for u",
            "u.csv",
            "1,2\n3,4\n5,6\n7,8\n9,10\n",
            None,
            None,
            "has 2 columns, expected 1",
        ),
        Case {
            label: "wrong width for y",
            files: vec![("y.csv", b"1 2 3\n4 5 6\n".to_vec())],
            m: 1,
            p: 2,
            data: r#"{"u": [[1.0], [2.0]], "y": "y.csv"}"#.into(),
            file: "y.csv",
            row: None,
            column: None,
            message: "has 3 columns, expected 2",
        },
        u_case("unknown extension", "u.xlsx", "1\n", None, None, "unsupported extension \".xlsx\": data files must end in .csv, .txt or .tsv (delimited text) or .npy (numpy)"),
        u_case("no extension", "data", "1\n", None, None, "has no extension"),
        u_case("npz archive", "u.npz", "", None, None, "save each array with numpy.save"),
        // Column selections in one file.
        columns_case(
            "u_columns wrong width",
            "w.csv",
            "a,b,c\n1,2,3\n",
            "[0, 2]",
            "[2, 3]",
            None,
            "u_columns selects 2 columns, expected m = 1 (the number of inputs)",
        ),
        columns_case(
            "y_columns wrong width",
            "w.csv",
            "a,b,c\n1,2,3\n",
            r#"["a"]"#,
            r#"["b", "c"]"#,
            None,
            "y_columns selects 2 columns, expected p = 1 (the number of outputs)",
        ),
        columns_case(
            "header name not found",
            "w.csv",
            "# made by hand\na,b,c\n1,2,3\n",
            r#"["a"]"#,
            r#"["nope"]"#,
            Some(2),
            "y_columns: no column named \"nope\" in the header (it has \"a\", \"b\", \"c\")",
        ),
        columns_case(
            "ambiguous header name",
            "w.csv",
            "a,a,b\n1,2,3\n",
            r#"["a"]"#,
            r#"["b"]"#,
            Some(1),
            "u_columns: the column name \"a\" is ambiguous: columns 1 and 2",
        ),
        columns_case(
            "names without a header",
            "w.txt",
            "1 2 3\n",
            r#"["a"]"#,
            "[1, 2]",
            None,
            "u_columns selects columns by name, but the file has no header row",
        ),
        columns_case(
            "column range out of bounds",
            "w.csv",
            "1,2,3\n",
            "[0, 1]",
            "[3, 4]",
            None,
            "y_columns [3, 4] reaches past the last column: the file has 3 columns",
        ),
        columns_case(
            "empty column range",
            "w.csv",
            "1,2,3\n",
            "[1, 1]",
            "[2, 3]",
            None,
            "u_columns [1, 1] selects no column",
        ),
        // .npy files.
        u_case(
            "npy bad magic",
            "u.npy",
            b"\x93NUMPZ\x01\x00\x10\x00{}              ".to_vec(),
            None,
            None,
            "is not a .npy file: it does not start with the magic string",
        ),
        u_case("npy too short", "u.npy", b"\x93NUM".to_vec(), None, None, "has only 4 bytes"),
        u_case(
            "npy bad version",
            "u.npy",
            bad_version,
            None,
            None,
            "unsupported .npy format version 9.0",
        ),
        u_case(
            "npy header past the end",
            "u.npy",
            long_header,
            None,
            None,
            "the .npy header claims 1000 bytes but the file holds only",
        ),
        u_case(
            "npy wrong dtype <f4",
            "u.npy",
            npy_bytes(&npy_header("'<f4'", "(5, 1)"), &[0; 20]),
            None,
            None,
            "dtype '<f4' is not supported: data must be little-endian float64 ('<f8')",
        ),
        u_case(
            "npy wrong dtype <i8",
            "u.npy",
            npy_bytes(&npy_header("'<i8'", "(5, 1)"), &[0; 40]),
            None,
            None,
            "dtype '<i8' is not supported",
        ),
        u_case(
            "npy object dtype",
            "u.npy",
            npy_bytes(&npy_header("'|O'", "(5, 1)"), b"\x80\x04pickle"),
            None,
            None,
            "dtype '|O' is not supported",
        ),
        u_case(
            "npy big-endian dtype",
            "u.npy",
            npy_bytes(&npy_header("'>f8'", "(5, 1)"), &five),
            None,
            None,
            "dtype '>f8' is not supported",
        ),
        u_case(
            "npy structured dtype",
            "u.npy",
            npy_bytes(&npy_header("[('a', '<f8')]", "(5,)"), &five),
            None,
            None,
            "dtype [('a', '<f8')] (a structured dtype) is not supported",
        ),
        u_case(
            "npy header claims more data than the file holds",
            "u.npy",
            npy_bytes(&npy_header("'<f8'", "(1000000000000, 4)"), &[0; 64]),
            None,
            None,
            "the .npy header claims shape (1000000000000, 4), 32000000000000 bytes of data, \
             but the file holds only 64 bytes after the header",
        ),
        u_case(
            "npy shape overflows",
            "u.npy",
            npy_bytes(
                &npy_header("'<f8'", "(18446744073709551615, 18446744073709551615)"),
                &five,
            ),
            None,
            None,
            "shape (18446744073709551615, 18446744073709551615) is too large: its size overflows",
        ),
        u_case(
            "npy shape times 8 overflows",
            "u.npy",
            npy_bytes(&npy_header("'<f8'", "(4611686018427387904, 1)"), &five),
            None,
            None,
            "is too large: its size overflows",
        ),
        u_case(
            "npy dimension beyond 64 bits",
            "u.npy",
            npy_bytes(&npy_header("'<f8'", "(99999999999999999999999, 1)"), &five),
            None,
            None,
            "a dimension too large for 64 bits",
        ),
        u_case(
            "npy negative dimension",
            "u.npy",
            npy_bytes(&npy_header("'<f8'", "(-5, 1)"), &five),
            None,
            None,
            "negative dimension",
        ),
        u_case(
            "npy 3-D shape",
            "u.npy",
            npy_bytes(&npy_header("'<f8'", "(2, 2, 2)"), &[0; 64]),
            None,
            None,
            "is a 3-D array of shape (2, 2, 2); expected a 2-D array",
        ),
        u_case(
            "npy 0-D shape",
            "u.npy",
            npy_bytes(&npy_header("'<f8'", "()"), &[0; 8]),
            None,
            None,
            "is a 0-D (scalar) array",
        ),
        u_case(
            "npy no rows",
            "u.npy",
            npy_bytes(&npy_header("'<f8'", "(0, 1)"), &[]),
            None,
            None,
            "has no data rows (shape (0, 1))",
        ),
        u_case(
            "npy trailing bytes",
            "u.npy",
            npy_bytes(&npy_header("'<f8'", "(5, 1)"), &[0; 48]),
            None,
            None,
            "the file holds 48 bytes after the .npy header, more than the 40 bytes of shape (5, 1)",
        ),
        u_case(
            "npy unparsable header",
            "u.npy",
            npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (5, 1)", &five),
            None,
            None,
            "cannot parse the .npy header",
        ),
        u_case(
            "npy header without shape",
            "u.npy",
            npy_bytes("{'descr': '<f8', 'fortran_order': False}", &five),
            None,
            None,
            "lacks one of 'descr', 'fortran_order' and 'shape'",
        ),
        u_case(
            "npy header with an unknown key",
            "u.npy",
            npy_bytes(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (5, 1), 'x': 1}",
                &five,
            ),
            None,
            None,
            "unexpected key",
        ),
        u_case(
            "npy deeply nested header",
            "u.npy",
            npy_bytes(&format!("{{'descr': {}", "[".repeat(5000)), &five),
            None,
            None,
            "nested more than",
        ),
        with_m(
            u_case(
                "npy NaN value in Fortran order",
                "u.npy",
                npy_bytes(
                    "{'descr': '<f8', 'fortran_order': True, 'shape': (5, 2), }",
                    &nan_fortran,
                ),
                Some(3),
                Some(2),
                "value NaN is not a finite number",
            ),
            2,
        ),
        with_m(
            u_case(
                "npy 1-D where two columns are expected",
                "u.npy",
                npy_bytes(&npy_header("'<f8'", "(5,)"), &five),
                None,
                None,
                "is a 1-D array of shape (5,), read as one column, but 2 columns are expected",
            ),
            2,
        ),
        u_case(
            "npy wrong width",
            "u.npy",
            npy_f64(&two_columns(), true),
            None,
            None,
            "has 2 columns, expected 1",
        ),
        columns_case(
            "npy columns by name",
            "w.npy",
            npy_f64(&two_columns(), false),
            r#"["a"]"#,
            "[1, 2]",
            None,
            "a .npy file has no header names",
        ),
        columns_case(
            "npy column range out of bounds",
            "w.npy",
            npy_f64(&two_columns(), false),
            "[0, 1]",
            "[1, 3]",
            None,
            "y_columns [1, 3] reaches past the last column: the file has 2 columns",
        ),
    ]
}

#[test]
fn malformed_data_files_are_refused_with_file_row_and_column() {
    let cases = malformed_cases();
    assert!(cases.len() >= 12);
    for case in cases {
        let dir = TempDir::new("bad");
        for (name, content) in &case.files {
            if case.label != "missing file" {
                dir.write(name, content);
            }
        }
        let json = problem(case.m, case.p, std::slice::from_ref(&case.data));
        let err = match load(dir.path(), &json) {
            Ok(_) => panic!("{}: loaded, expected an error", case.label),
            Err(e) => e,
        };
        let GameError::DataFile {
            file,
            row,
            column,
            message,
        } = &err
        else {
            panic!("{}: expected GameError::DataFile, got {err:?}", case.label);
        };
        assert_eq!(file, case.file, "{}: file ({err})", case.label);
        assert_eq!(*row, case.row, "{}: row ({err})", case.label);
        assert_eq!(*column, case.column, "{}: column ({err})", case.label);
        assert!(
            message.contains(case.message),
            "{}: message {message:?} lacks {:?}",
            case.label,
            case.message
        );
        assert!(
            err.to_string().starts_with(case.file),
            "{}: {err}",
            case.label
        );
    }
}

#[test]
fn error_messages_read_as_file_row_column() {
    let dir = TempDir::new("display");
    dir.write("u.csv", "1\n2\nabc\n4\n5\n");
    let json = problem(1, 1, &[format!(r#"{{"u": "u.csv", "y": {INLINE5}}}"#)]);
    let err = load(dir.path(), &json).unwrap_err();
    assert_eq!(
        err.to_string(),
        "u.csv, row 3, column 1: \"abc\" is not a number"
    );
    assert_eq!(err.field(), "u.csv");
}

#[test]
fn a_directory_is_not_a_data_file() {
    let dir = TempDir::new("dir");
    std::fs::create_dir(dir.path().join("sub.csv")).unwrap();
    let json = problem(1, 1, &[format!(r#"{{"u": "sub.csv", "y": {INLINE5}}}"#)]);
    let err = load(dir.path(), &json).unwrap_err();
    assert!(
        matches!(&err, GameError::DataFile { file, message, .. } if file == "sub.csv" && message.contains("cannot read")),
        "{err:?}"
    );
}

#[test]
fn data_files_are_found_relative_to_the_problem_file() {
    let dir = TempDir::new("relative");
    std::fs::create_dir(dir.path().join("data")).unwrap();
    dir.write("data/u.csv", COL5);
    dir.write("data/y.csv", COL5);
    let json = problem(1, 1, &[r#"{"u": "data/u.csv", "y": "data/y.csv"}"#.into()]);
    dir.write("problem.json", &json);
    let game = ProblemFile::load(&dir.path().join("problem.json")).expect("loads");
    assert_bits(
        "u",
        game.data[0].u.as_ref(),
        &[vec![1.0], vec![2.0], vec![3.0], vec![4.0], vec![5.0]],
    );
}

// ---------------------------------------------------------------------------------------------
// Properties

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any finite matrix, written in any of the text layouts or as .npy, reads back bit for bit.
    #[test]
    fn any_matrix_reads_back_exactly(
        rows in 1usize..8,
        cols in 1usize..5,
        seed in any::<u64>(),
        layout in 0usize..5,
        header in any::<bool>(),
    ) {
        let dir = TempDir::new("prop");
        let w = values(rows, cols, seed);
        let names: Vec<String> = (0..cols).map(|j| format!("c{j}")).collect();
        let (file, bytes) = match layout {
            0 => ("w.csv", text(header.then(|| names.join(",")).as_deref(), &w, ",", "\n").into_bytes()),
            1 => ("w.txt", text(header.then(|| names.join(" ")).as_deref(), &w, "  ", "\r\n").into_bytes()),
            2 => ("w.tsv", text(header.then(|| names.join("\t")).as_deref(), &w, "\t", "\n").into_bytes()),
            3 => ("w.npy", npy_f64(&w, false)),
            _ => ("w.npy", npy_f64(&w, true)),
        };
        dir.write(file, &bytes);
        let path = dir.path().join(file);
        let mat = if file.ends_with(".npy") {
            read_npy(&path, file).unwrap()
        } else {
            let (mat, got_header) = read_csv(&path, file).unwrap();
            prop_assert_eq!(got_header, header.then_some(names));
            mat
        };
        assert_bits(file, mat.as_ref(), &w);
    }

    /// Arbitrary bytes after the magic string give an error or a matrix, never a panic.
    #[test]
    fn arbitrary_npy_bytes_never_panic(tail in proptest::collection::vec(any::<u8>(), 0..200)) {
        let dir = TempDir::new("fuzz");
        let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
        bytes.extend(&tail);
        dir.write("f.npy", &bytes);
        let _ = read_npy(&dir.path().join("f.npy"), "f.npy");
    }

    /// Arbitrary header text gives an error or a matrix, never a panic.
    #[test]
    fn arbitrary_npy_headers_never_panic(header in "\\PC{0,120}", data in proptest::collection::vec(any::<u8>(), 0..64)) {
        let dir = TempDir::new("fuzzh");
        dir.write("f.npy", npy_bytes(&header, &data));
        let _ = read_npy(&dir.path().join("f.npy"), "f.npy");
    }

    /// Arbitrary text gives an error or a matrix, never a panic.
    #[test]
    fn arbitrary_text_never_panics(content in "[0-9a-z,;# \\t\\r\\n.eE+\"-]{0,200}") {
        let dir = TempDir::new("fuzzt");
        dir.write("f.csv", &content);
        let _ = read_csv(&dir.path().join("f.csv"), "f.csv");
    }
}

fn two_columns() -> Vec<Vec<f64>> {
    vec![vec![1.0, 2.0]; 5]
}
