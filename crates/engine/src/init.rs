//! `init`: a problem file drafted from a recorded u and y — the data referenced by name, T_ini
//! from the data's lag, the record's last T_ini samples as the initial window, and placeholder
//! costs marked as such.

use std::path::{Path, PathBuf};

use ddgame_game::problem::{
    DataSpec, MatrixSpec, PlayerSpec, ProblemFile, ReferenceSpec, WindowSpec,
};
use ddgame_game::Rows;
use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

use ddgame_hankel::{noise_report, OrderLag};

use crate::check::{check, CheckOptions};
use crate::{DataOptions, Error};

/// The note every placeholder player carries, until its weights are the user's.
pub const PLACEHOLDER: &str = "placeholder costs written by `ddgame init` (Q^i = I, R^ii = I, \
    R^ij = 0, discount 1, reference 0): replace them with the player's own, then delete this \
    comment";

/// Options of `init`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct InitOptions {
    /// The recorded inputs: CSV/TSV/text or `.npy`, one row per sample, the players' inputs in
    /// order.
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE"))]
    pub u: PathBuf,
    /// The recorded outputs, one row per sample.
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE"))]
    pub y: PathBuf,
    /// Inputs per player, e.g. `1,1` for two players of one input each (they must add up to the
    /// columns of the u file).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_delimiter = ',', required = true, value_name = "M1,M2,…")
    )]
    pub inputs: Vec<usize>,
    /// T_ini: `auto` (the lag the data show) or a number.
    #[cfg_attr(feature = "clap", arg(long, default_value = "auto", value_parser = parse_t_ini))]
    pub t_ini: TIni,
    /// How the data are judged when the lag is read from them.
    #[cfg_attr(feature = "clap", command(flatten))]
    #[serde(flatten)]
    pub data: DataOptions,
}

/// T_ini as asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TIni {
    /// The lag of the data.
    Auto,
    /// This length.
    Fixed(usize),
}

/// Parses `--t-ini`: `auto` or a number ≥ 1.
pub fn parse_t_ini(s: &str) -> Result<TIni, String> {
    if s == "auto" {
        return Ok(TIni::Auto);
    }
    match s.parse::<usize>() {
        Ok(0) => Err("T_ini must be at least 1".into()),
        Ok(n) => Ok(TIni::Fixed(n)),
        Err(_) => Err(format!("{s:?} is neither `auto` nor a whole number")),
    }
}

/// What `init` found in the record, beside the file it drafts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InitDoc {
    /// Samples in the record.
    pub samples: usize,
    /// m = Σ m_i.
    pub inputs: usize,
    /// p.
    pub outputs: usize,
    /// The order n̂ the data show.
    pub order: usize,
    /// The lag the data show.
    pub lag: usize,
    /// T_ini written.
    pub t_ini: usize,
    /// The longest horizon these data support.
    pub t_limit: usize,
    /// The fields that hold placeholders, for the user to fill in.
    pub placeholders: Vec<String>,
    /// What the check of the drafted file warns about (a T_ini below the lag among them).
    pub warnings: Vec<String>,
}

/// Drafts a problem file from the record in `opts.u`, `opts.y`. `names` are how the problem
/// file refers to the two files: relative to `base_dir`, the folder it will be written to, where
/// [`ProblemFile::into_game`] looks for them.
pub fn init(
    opts: &InitOptions,
    base_dir: &Path,
    names: [&str; 2],
) -> Result<(ProblemFile, InitDoc), Error> {
    let u = ddgame_game::source::read_data_file(&opts.u, names[0])?;
    let y = ddgame_game::source::read_data_file(&opts.y, names[1])?;
    let m: usize = opts.inputs.iter().sum();
    if opts.inputs.contains(&0) {
        return Err(Error::input(
            "--inputs: every player needs at least one input",
        ));
    }
    if u.ncols() != m {
        return Err(Error::input(format!(
            "--inputs {} adds up to m = {m}, but {} has {} columns",
            join(&opts.inputs),
            names[0],
            u.ncols()
        )));
    }
    if u.nrows() != y.nrows() {
        return Err(Error::input(format!(
            "{} has {} rows but {} has {}: one row per sample in each",
            names[0],
            u.nrows(),
            names[1],
            y.nrows()
        )));
    }
    let p = y.ncols();
    let draft = |t_ini: usize| {
        let last = |x: &Mat<f64>| -> Result<Rows, Error> {
            let rows = x.nrows();
            if rows < t_ini {
                return Err(Error::input(format!(
                    "the record has {rows} samples, fewer than T_ini = {t_ini}"
                )));
            }
            Ok(rows_of(x.as_ref().subrows(rows - t_ini, t_ini)))
        };
        Ok::<_, Error>(ProblemFile {
            t_ini,
            players: placeholders(&opts.inputs, p),
            data: vec![DataSpec {
                u: Some(MatrixSpec::File(names[0].into())),
                y: Some(MatrixSpec::File(names[1].into())),
                file: None,
                u_columns: None,
                y_columns: None,
                w: None,
                w_columns: None,
            }],
            initial: WindowSpec {
                u: MatrixSpec::Inline(last(&u)?),
                y: MatrixSpec::Inline(last(&y)?),
                w: None,
            },
            system: None,
            exogenous: None,
        })
    };
    let t_ini = match opts.t_ini {
        TIni::Auto => {
            // The files are read through a one-sample draft, as every later command reads them;
            // order and lag do not depend on the window.
            let probe = draft(1)?.into_game(base_dir)?;
            let rank = opts.data.rank_options()?;
            let noise = noise_report(&probe.data, rank.max_elements)?;
            OrderLag::of_record(&probe.data, &rank, &noise)?.lag.max(1)
        }
        TIni::Fixed(t) => t,
    };
    let file = draft(t_ini)?;
    // The check of the file as written: its window judged, a T_ini below the lag among the
    // warnings.
    let game = file.clone().into_game(base_dir)?;
    let check_opts = CheckOptions {
        data: opts.data.clone(),
        ..Default::default()
    };
    let (doc, _) = check(&game, &check_opts)?;
    let warnings = doc.warnings.clone();
    let placeholders = (0..opts.inputs.len())
        .flat_map(|i| ["q", "r", "discount", "reference"].map(|f| format!("players[{i}].{f}")))
        .collect();
    Ok((
        file,
        InitDoc {
            samples: u.nrows(),
            inputs: m,
            outputs: p,
            order: doc.order,
            lag: doc.lag,
            t_ini,
            t_limit: doc.t_limit,
            placeholders,
            warnings,
        },
    ))
}

/// One player per entry of `inputs`: Q = I_p, R^ii = I, R^ij = 0, δ = 1, l = 0.
fn placeholders(inputs: &[usize], p: usize) -> Vec<PlayerSpec> {
    let eye = |n: usize| rows_of(Mat::<f64>::identity(n, n).as_ref());
    inputs
        .iter()
        .enumerate()
        .map(|(i, &mi)| PlayerSpec {
            name: Some(format!("player {}", i + 1)),
            comment: Some(PLACEHOLDER.into()),
            inputs: mi,
            q: eye(p),
            r: inputs
                .iter()
                .enumerate()
                .map(|(j, &mj)| {
                    if i == j {
                        eye(mj)
                    } else {
                        vec![vec![0.0; mj]; mj]
                    }
                })
                .collect(),
            discount: 1.0,
            reference: ReferenceSpec::Constant(vec![0.0; p]),
            objective: None,
        })
        .collect()
}

fn rows_of(x: MatRef<'_, f64>) -> Rows {
    ddgame_game::mat_to_rows(x)
}

fn join(v: &[usize]) -> String {
    v.iter().map(usize::to_string).collect::<Vec<_>>().join(",")
}
