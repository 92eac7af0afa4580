//! Arbitrary bytes as a data file, read both directly (`read_csv`, `read_npy`) and through a
//! problem file naming it (`u`/`y` file names or one `file` with column selections), the paths
//! `ProblemFile::into_game` takes.
//!
//! Input layout: byte 0 chooses the extension (`.csv`, `.tsv`, `.txt`, `.npy`); byte 1 chooses
//! the problem file's layout, m and p; the rest is the file's content.
#![no_main]

use ddgame_game::problem::ProblemFile;
use ddgame_game::{read_csv, read_npy, GameError};
use faer::Mat;
use libfuzzer_sys::fuzz_target;

/// The u and y columns a problem file selects.
type Columns = (std::ops::Range<usize>, std::ops::Range<usize>);

const EXTENSIONS: [&str; 4] = ["csv", "tsv", "txt", "npy"];

/// A one-player problem with m inputs and p outputs whose only trajectory is `data`.
fn problem(m: usize, p: usize, data: &str) -> String {
    let eye = |n: usize| {
        let rows: Vec<String> = (0..n)
            .map(|i| {
                let r: Vec<&str> = (0..n).map(|j| if i == j { "1.0" } else { "0.0" }).collect();
                format!("[{}]", r.join(","))
            })
            .collect();
        format!("[{}]", rows.join(","))
    };
    let zeros = |n: usize| format!("[{}]", vec!["0.0"; n].join(","));
    format!(
        r#"{{"t_ini": 1,
  "players": [{{"inputs": {m}, "q": {q}, "r": [{r}], "discount": 1.0, "reference": {l}}}],
  "data": [{data}],
  "initial": {{"u": [{u0}], "y": [{y0}]}}}}"#,
        q = eye(p),
        r = eye(m),
        l = zeros(p),
        u0 = zeros(m),
        y0 = zeros(p),
    )
}

fn all_finite(a: &Mat<f64>) -> bool {
    (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| a[(i, j)].is_finite()))
}

fn columns(mat: &Mat<f64>, range: std::ops::Range<usize>) -> Mat<f64> {
    Mat::from_fn(mat.nrows(), range.len(), |i, j| mat[(i, range.start + j)])
}

fn check_error(e: &GameError, name: &str) {
    ddgame_fuzz::note!("  {e}");
    if let GameError::DataFile { file, .. } = e {
        assert_eq!(file, name, "a data file error names the file");
    }
}

fuzz_target!(|input: &[u8]| {
    let (&[ext, layout], content) = input.split_at(2.min(input.len())) else {
        return;
    };
    let dir = ddgame_fuzz::scratch_dir("data_files");
    let ext = EXTENSIONS[usize::from(ext) % EXTENSIONS.len()];
    let name = format!("data.{ext}");
    let path = dir.join(&name);
    std::fs::write(&path, content).expect("write the data file");

    // The public readers, whatever the extension.
    let text = read_csv(&path, &name);
    let npy = read_npy(&path, &name);
    ddgame_fuzz::note!(
        "{name}: read_csv {}, read_npy {}",
        if text.is_ok() { "Ok" } else { "Err" },
        if npy.is_ok() { "Ok" } else { "Err" }
    );
    match &text {
        Ok((mat, header)) => {
            assert!(mat.nrows() >= 1 && mat.ncols() >= 1);
            assert!(all_finite(mat));
            if let Some(h) = header {
                assert_eq!(h.len(), mat.ncols());
            }
        }
        Err(e) => check_error(e, &name),
    }
    match &npy {
        Ok(mat) => {
            assert!(mat.nrows() >= 1);
            assert!(all_finite(mat));
            assert!(8 * (mat.nrows() as u128) * (mat.ncols() as u128) <= content.len() as u128);
        }
        Err(e) => check_error(e, &name),
    }
    // The reader the problem file uses for this extension.
    let direct: Option<Mat<f64>> = if ext == "npy" {
        npy.ok()
    } else {
        text.ok().map(|(m, _)| m)
    };

    // Through a problem file.
    let m = 1 + usize::from(layout & 3) % 3; // 1..=3
    let p = 1 + usize::from((layout >> 2) & 3) % 3; // 1..=3
    let (spec, expect): (String, Option<Columns>) = match layout >> 4 {
        // u and y from the same file, both all of its columns.
        0..=3 => {
            let p = m;
            let spec = format!(r#"{{"u": "{name}", "y": "{name}"}}"#);
            let json = problem(m, p, &spec);
            run(&json, dir, &name, direct.as_ref(), Some((0..m, 0..p)));
            return;
        }
        // Column ranges: u first, y after (overlapping when the shift is small).
        4..=11 => {
            let shift = usize::from(layout >> 4) - 4; // 0..=7
            let (u, y) = (0..m, shift..shift + p);
            (
                format!(
                    r#"{{"file": "{name}", "u_columns": [{}, {}], "y_columns": [{}, {}]}}"#,
                    u.start, u.end, y.start, y.end
                ),
                Some((u, y)),
            )
        }
        // Header names.
        _ => {
            let names = |prefix: &str, n: usize| {
                (1..=n)
                    .map(|k| format!("\"{prefix}{k}\""))
                    .collect::<Vec<_>>()
                    .join(",")
            };
            (
                format!(
                    r#"{{"file": "{name}", "u_columns": [{}], "y_columns": [{}]}}"#,
                    names("u", m),
                    names("y", p)
                ),
                None,
            )
        }
    };
    let json = problem(m, p, &spec);
    run(&json, dir, &name, direct.as_ref(), expect);
});

fn run(
    json: &str,
    dir: &std::path::Path,
    name: &str,
    direct: Option<&Mat<f64>>,
    expect: Option<Columns>,
) {
    let file = ProblemFile::from_json(json).expect("the template problem file parses");
    match file.into_game(dir) {
        Ok(game) => {
            ddgame_fuzz::note!("into_game: Ok");
            let w = &game.data[0];
            // What the game holds is what the reader read, column for column.
            if let (Some(mat), Some((u, y))) = (direct, expect) {
                assert!(
                    w.u.as_ref() == columns(mat, u).as_ref(),
                    "u differs from the file's columns"
                );
                assert!(
                    w.y.as_ref() == columns(mat, y).as_ref(),
                    "y differs from the file's columns"
                );
            }
            assert!(direct.is_some(), "the game read a file the reader refuses");
        }
        Err(e) => check_error(&e, name),
    }
}
