//! The problem file of `interface.md` (JSON), read with serde and validated into a [`Game`].
//!
//! Structural errors (wrong types, unknown fields) come back as [`GameError::Syntax`] with the
//! JSON path of the offending value; rule violations as [`GameError::Invalid`] naming the field.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::matrix::{mat_from_rows, Rows};
use crate::{
    source, Exogenous, Future, Game, GameError, InitialWindow, Objective, Player, Reference,
    System, Trajectory,
};

/// The problem file as written by users (before validation).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemFile {
    /// T_ini.
    pub t_ini: usize,
    /// The players, in order.
    pub players: Vec<PlayerSpec>,
    /// The offline trajectories.
    pub data: Vec<DataSpec>,
    /// u_ini, y_ini.
    pub initial: WindowSpec,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// The known system, when given.
    pub system: Option<SystemSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Signals no player controls, and the constant input of affine dynamics.
    pub exogenous: Option<ExogenousSpec>,
}

/// The exogenous signals as written in the file.
///
/// `signals` names the m_w recorded channels (each data entry and `initial` then carry a `w`
/// of m_w columns); `future` gives w_1, w_2, … like a reference: one m_w-vector held constant,
/// or a list of m_w-vectors, one per step t = 1, 2, …. `affine: true` appends the constant
/// channel 1, recorded as ones and held at 1, which needs neither records nor a future.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExogenousSpec {
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    /// The names of the recorded channels, in order.
    pub signals: Vec<String>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    /// Adds the constant input 1 (affine dynamics).
    pub affine: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// w_1, w_2, …: one vector (held constant) or one vector per step.
    pub future: Option<ReferenceSpec>,
}

/// One player as written in the file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlayerSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Label in reports (default `player i`).
    pub name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Free text for the file's reader (e.g. `ddgame init`'s placeholder note); not read.
    pub comment: Option<String>,
    /// m_i.
    pub inputs: usize,
    /// Q^i (p × p).
    pub q: Rows,
    /// R^{ij} for j = 1..N.
    pub r: Vec<Rows>,
    /// δ_i.
    pub discount: f64,
    /// l^i.
    pub reference: ReferenceSpec,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// `"minimize"` (default) or `"maximize"`: a maximizer's `q` and `r` weigh its payoff.
    pub objective: Option<Objective>,
}

/// A reference: one p-vector, or one p-vector per stage.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ReferenceSpec {
    /// One p-vector for every stage.
    Constant(Vec<f64>),
    /// One p-vector per stage t = 1, 2, ….
    PerStage(Rows),
}

/// A matrix given inline (a list of rows) or as the name of a CSV or `.npy` file.
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum MatrixSpec {
    /// A list of rows.
    Inline(Rows),
    /// A CSV/text or `.npy` file, relative to the problem file.
    File(String),
}

/// By hand rather than `untagged`: serde's untagged enums first buffer the whole value, here
/// every number of an inline data matrix, in a tree of `Content` nodes and then try each
/// variant on it, which made the paper's problem file take 1.5 times as long to parse.
impl<'de> Deserialize<'de> for MatrixSpec {
    fn deserialize<D: serde::Deserializer<'de>>(de: D) -> Result<MatrixSpec, D::Error> {
        struct Spec;
        impl<'de> serde::de::Visitor<'de> for Spec {
            type Value = MatrixSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a list of rows of numbers, or the name of a CSV or .npy file")
            }
            fn visit_str<E: serde::de::Error>(self, name: &str) -> Result<MatrixSpec, E> {
                Ok(MatrixSpec::File(name.to_owned()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                rows: A,
            ) -> Result<MatrixSpec, A::Error> {
                Rows::deserialize(serde::de::value::SeqAccessDeserializer::new(rows))
                    .map(MatrixSpec::Inline)
            }
        }
        de.deserialize_any(Spec)
    }
}

/// A column selection in a data file: a half-open 0-based range `[start, end]`, an explicit
/// list of 0-based indices `{"indices": [0, 2, 5]}`, or header names `["u1", "u2"]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ColumnsSpec {
    /// Columns start..end (0-based, end excluded).
    Range([usize; 2]),
    /// Columns by 0-based index, in the order given.
    Indices {
        /// The indices.
        indices: Vec<usize>,
    },
    /// Columns by header name.
    Names(Vec<String>),
}

/// One offline trajectory: `u` and `y` (inline or files), or one file with column selections.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Inputs (len × m), inline or a file.
    pub u: Option<MatrixSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Outputs (len × p), inline or a file.
    pub y: Option<MatrixSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// One file holding both, with column selections.
    pub file: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// The input columns of `file`.
    pub u_columns: Option<ColumnsSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// The output columns of `file`.
    pub y_columns: Option<ColumnsSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// The recorded exogenous signals (len × m_w), inline or a file.
    pub w: Option<MatrixSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// The exogenous columns of `file`.
    pub w_columns: Option<ColumnsSpec>,
}

/// The initial window u_ini, y_ini: T_ini rows each, oldest first; inline, or files named
/// relative to the problem file as in `data`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowSpec {
    /// u_{−T_ini+1} … u_0, one row each.
    pub u: MatrixSpec,
    /// y_{−T_ini+1} … y_0, one row each.
    pub y: MatrixSpec,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// w_{−T_ini+1} … w_0, one row each (with exogenous signals).
    pub w: Option<MatrixSpec>,
}

/// The known system and x_1.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemSpec {
    /// A (n × n).
    pub a: Rows,
    /// B (n × m).
    pub b: Rows,
    /// C (p × n).
    pub c: Rows,
    /// D (p × m).
    pub d: Rows,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// x_1, the state at stage 1 matched with `initial`.
    pub x1: Option<Vec<f64>>,
}

/// Largest problem file read, in bytes: a bound on the memory a file can make us spend.
pub const MAX_FILE_BYTES: u64 = 4 << 30;

impl ProblemFile {
    /// Parses JSON text; a structural error names the JSON path.
    ///
    /// A file that parses is read once without tracking paths (about twice as fast); only a
    /// file with an error is read again with the path tracked, to name where it is.
    pub fn from_json(text: &str) -> Result<ProblemFile, GameError> {
        if let Ok(file) = serde_json::from_str(text) {
            return Ok(file);
        }
        let de = &mut serde_json::Deserializer::from_str(text);
        let syntax = |path: String, inner: serde_json::Error| GameError::Syntax {
            path: if path == "." || path == "?" {
                "problem file".into()
            } else {
                path
            },
            line: inner.line(),
            column: inner.column(),
            message: clean_serde_message(&inner.to_string()),
        };
        let file: ProblemFile = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
            let path = e.path().to_string();
            syntax(path, e.into_inner())
        })?;
        // The whole document parsed, so what made the first parse fail follows it: trailing
        // characters, such as a second JSON document. A problem file is one document.
        match de.end() {
            Ok(()) => Ok(file),
            Err(e) => Err(GameError::Syntax {
                path: "problem file".into(),
                line: e.line(),
                column: e.column(),
                message: "trailing characters after the problem document (a problem file is \
                          one JSON document)"
                    .into(),
            }),
        }
    }

    /// Reads and parses a problem file.
    pub fn read(path: &Path) -> Result<ProblemFile, GameError> {
        let io = |message: String| GameError::Io {
            path: path.display().to_string(),
            message,
        };
        // One open, a regular file only, and a read bounded whatever size the file reports.
        let bytes = source::read_input(path, MAX_FILE_BYTES).map_err(io)?;
        if bytes.starts_with(b"\xEF\xBB\xBF") {
            return Err(io(
                "starts with a UTF-8 byte-order mark (BOM); a problem file is JSON, which has \
                 none: save it as UTF-8 without a BOM"
                    .into(),
            ));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
            io(format!(
                "is not UTF-8 text (byte 0x{:02x} at offset {at}, line {line})",
                e.as_bytes()[at]
            ))
        })?;
        ProblemFile::from_json(&text)
    }

    /// The number of outputs p before any data file is read: the width of the first inline
    /// output record (`data[0].y`, then `initial.y`), else the size of `players[0].q`. Each
    /// size that disagrees is reported against its own field, with where p came from.
    fn outputs(&self) -> crate::validate::Outputs<'static> {
        let inline_y = self.data.first().and_then(|d| match &d.y {
            Some(MatrixSpec::Inline(rows)) if !rows.is_empty() => Some(width(rows)),
            _ => None,
        });
        let initial_y = match &self.initial.y {
            MatrixSpec::Inline(rows) => rows.first(),
            MatrixSpec::File(_) => None,
        };
        let (p, from) = match (inline_y, initial_y) {
            (Some(p), _) => (p, "data[0].y"),
            (None, Some(row)) => (row.len(), "initial.y"),
            (None, None) => (
                self.players.first().map_or(0, |pl| pl.q.len()),
                "players[0].q",
            ),
        };
        crate::validate::Outputs { p, from }
    }

    /// Validates into a [`Game`]. Data files named in `data` are read relative to `base_dir`.
    pub fn into_game(self, base_dir: &Path) -> Result<Game, GameError> {
        let outputs = self.outputs();
        let p = outputs.p;
        let mut players = Vec::with_capacity(self.players.len());
        for (i, spec) in self.players.iter().enumerate() {
            players.push(player(i, spec, p)?);
        }
        // The players' rules first: `inputs` sizes every data matrix below, and an empty `u`
        // (no rows to check its width against) must not stand for a matrix of any width.
        crate::validate::players(self.t_ini, &players, outputs)?;
        let m: usize = players.iter().map(|pl| pl.inputs).sum();
        let exo = self.exogenous.as_ref();
        let mw = exo.map_or(0, |x| x.signals.len());
        let mut data = Vec::with_capacity(self.data.len());
        let mut records = Vec::with_capacity(self.data.len());
        for (s, spec) in self.data.iter().enumerate() {
            let (traj, w) = trajectory(s, spec, base_dir, m, p, mw)?;
            data.push(traj);
            records.push(w);
        }
        let initial = InitialWindow {
            u: matrix_source("initial.u", &self.initial.u, base_dir, m)?,
            y: matrix_source("initial.y", &self.initial.y, base_dir, p)?,
        };
        let w_ini = match (&self.initial.w, mw) {
            (None, 0) => faer::Mat::zeros(initial.u.nrows(), 0),
            (Some(_), 0) => return Err(undeclared("initial.w")),
            (Some(w), _) => matrix_source("initial.w", w, base_dir, mw)?,
            (None, _) => return Err(missing_record("initial.w", exo)),
        };
        let system = self.system.as_ref().map(system).transpose()?;
        let game = Game::new(self.t_ini, players, data, initial, system)?;
        match exo {
            None => Ok(game),
            Some(spec) => {
                let exogenous = exogenous(spec, records, w_ini)?;
                game.with_exogenous(exogenous)
            }
        }
    }

    /// The problem file of a validated game, every matrix inline and every player named: what
    /// [`into_game`](ProblemFile::into_game) turns back into the same game, number for number.
    pub fn from_game(game: &Game) -> ProblemFile {
        let rows = |m: faer::MatRef<'_, f64>| crate::matrix::mat_to_rows(m);
        ProblemFile {
            t_ini: game.t_ini,
            players: game
                .players
                .iter()
                .map(|pl| PlayerSpec {
                    name: Some(pl.name.clone()),
                    comment: None,
                    inputs: pl.inputs,
                    // Back in the player's own convention (a maximizer's weights negated).
                    q: rows((&pl.q * faer::Scale(pl.objective.sign())).as_ref()),
                    r: pl
                        .r
                        .iter()
                        .map(|r| rows((r * faer::Scale(pl.objective.sign())).as_ref()))
                        .collect(),
                    objective: (pl.objective != Objective::Minimize).then_some(pl.objective),
                    discount: pl.discount,
                    reference: match &pl.reference {
                        Reference::Constant(l) => {
                            ReferenceSpec::Constant(l.iter().copied().collect())
                        }
                        Reference::PerStage(l) => ReferenceSpec::PerStage(rows(l.transpose())),
                    },
                })
                .collect(),
            data: game
                .data
                .iter()
                .map(|w| DataSpec {
                    u: Some(MatrixSpec::Inline(rows(w.u.as_ref()))),
                    y: Some(MatrixSpec::Inline(rows(w.y.as_ref()))),
                    file: None,
                    u_columns: None,
                    y_columns: None,
                    w: None,
                    w_columns: None,
                })
                .collect(),
            initial: WindowSpec {
                u: MatrixSpec::Inline(rows(game.initial.u.as_ref())),
                y: MatrixSpec::Inline(rows(game.initial.y.as_ref())),
                w: None,
            },
            system: game.system.as_ref().map(|sys| SystemSpec {
                a: rows(sys.a.as_ref()),
                b: rows(sys.b.as_ref()),
                c: rows(sys.c.as_ref()),
                d: rows(sys.d.as_ref()),
                x1: sys.x1.as_ref().map(|x| x.iter().copied().collect()),
            }),
            exogenous: None,
        }
        .with_exogenous_of(game)
    }

    /// The exogenous declaration and records of `game` written back (the constant channel of an
    /// affine game as `"affine": true`, without records).
    fn with_exogenous_of(mut self, game: &Game) -> ProblemFile {
        let x = &game.exogenous;
        if x.is_empty() {
            return self;
        }
        let recorded = x.channels() - usize::from(x.affine);
        let rows = |m: faer::MatRef<'_, f64>| crate::matrix::mat_to_rows(m.get(.., ..recorded));
        if recorded > 0 {
            for (spec, w) in self.data.iter_mut().zip(&x.records) {
                spec.w = Some(MatrixSpec::Inline(rows(w.as_ref())));
            }
            self.initial.w = Some(MatrixSpec::Inline(rows(x.initial.as_ref())));
        }
        let future = match &x.future {
            Future::Constant(w) => {
                ReferenceSpec::Constant(w.iter().take(recorded).copied().collect())
            }
            Future::PerStep(w) => ReferenceSpec::PerStage(rows(w.transpose())),
        };
        self.exogenous = Some(ExogenousSpec {
            signals: x.names[..recorded].to_vec(),
            affine: x.affine,
            future: (recorded > 0).then_some(future),
        });
        self
    }

    /// Reads, parses and validates a problem file (data files relative to its folder).
    pub fn load(path: &Path) -> Result<Game, GameError> {
        let base = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        ProblemFile::read(path)?.into_game(&base)
    }
}

fn clean_serde_message(s: &str) -> String {
    // serde_json appends " at line L column C"; the error carries those separately.
    match s.rfind(" at line ") {
        Some(k) => s[..k].to_string(),
        None => s.to_string(),
    }
}

/// Checks that `rows` is rectangular with `ncols` columns (ncols = None: any common width).
pub(crate) fn matrix(field: &str, rows: &Rows, ncols: usize) -> Result<faer::Mat<f64>, GameError> {
    for (k, row) in rows.iter().enumerate() {
        if row.len() != ncols {
            return Err(GameError::invalid(
                format!("{field}[{k}]"),
                format!("row has {} entries, expected {ncols}", row.len()),
            ));
        }
    }
    Ok(mat_from_rows(rows, ncols))
}

fn width(rows: &Rows) -> usize {
    rows.first().map(Vec::len).unwrap_or(0)
}

fn player(i: usize, spec: &PlayerSpec, p: usize) -> Result<Player, GameError> {
    let f = |name: &str| format!("players[{i}].{name}");
    let objective = spec.objective.unwrap_or_default();
    // The solvers minimize: a maximizer's weights are negated once, here.
    let sign = faer::Scale(objective.sign());
    let q = matrix(&f("q"), &spec.q, spec.q.len())? * sign;
    let mut r = Vec::with_capacity(spec.r.len());
    for (j, rj) in spec.r.iter().enumerate() {
        r.push(matrix(&format!("players[{i}].r[{j}]"), rj, rj.len())? * sign);
    }
    let reference = match &spec.reference {
        ReferenceSpec::Constant(l) => Reference::Constant(faer::Col::from_fn(l.len(), |k| l[k])),
        ReferenceSpec::PerStage(rows) => {
            let l = matrix(&f("reference"), rows, p)?;
            Reference::PerStage(l.transpose().to_owned())
        }
    };
    Ok(Player {
        name: spec
            .name
            .clone()
            .unwrap_or_else(|| format!("player {}", i + 1)),
        inputs: spec.inputs,
        q,
        r,
        discount: spec.discount,
        reference,
        objective,
    })
}

fn trajectory(
    s: usize,
    spec: &DataSpec,
    base: &Path,
    m: usize,
    p: usize,
    mw: usize,
) -> Result<(Trajectory, faer::Mat<f64>), GameError> {
    let field = |name: &str| format!("data[{s}].{name}");
    let (u, y, w) = match (&spec.u, &spec.y, &spec.file) {
        (Some(u), Some(y), None) => {
            if spec.u_columns.is_some() || spec.y_columns.is_some() || spec.w_columns.is_some() {
                return Err(GameError::invalid(field("u_columns"), "column selections go with \"file\", not with \"u\"/\"y\""));
            }
            (matrix_source(&field("u"), u, base, m)?, matrix_source(&field("y"), y, base, p)?, None)
        }
        (None, None, Some(file)) => {
            let (Some(uc), Some(yc)) = (&spec.u_columns, &spec.y_columns) else {
                return Err(GameError::invalid(field("file"), "a data file needs both \"u_columns\" and \"y_columns\""));
            };
            if spec.w_columns.is_some() && spec.w.is_some() {
                return Err(GameError::invalid(field("w"), "give the exogenous records either as \"w\" or as \"w_columns\" of \"file\", not both"));
            }
            if spec.w_columns.is_some() && mw == 0 {
                return Err(undeclared(&field("w_columns")));
            }
            file_name(&field("file"), file)?;
            let wc = spec.w_columns.as_ref().map(|c| (c, mw));
            source::read_columns(&base.join(file), file, uc, yc, m, p, wc)?
        }
        _ => {
            return Err(GameError::invalid(
                format!("data[{s}]"),
                "give either \"u\" and \"y\" (arrays or file names), or \"file\" with \"u_columns\" and \"y_columns\"",
            ))
        }
    };
    if u.nrows() != y.nrows() {
        return Err(GameError::invalid(
            format!("data[{s}]"),
            format!(
                "u has {} rows but y has {}; every time step needs both",
                u.nrows(),
                y.nrows()
            ),
        ));
    }
    let w = match (w, &spec.w, mw) {
        (Some(w), _, _) => w,
        (None, None, 0) => faer::Mat::zeros(u.nrows(), 0),
        (None, Some(_), 0) => return Err(undeclared(&field("w"))),
        (None, Some(w), _) => matrix_source(&field("w"), w, base, mw)?,
        (None, None, _) => return Err(missing_record(&field("w"), None)),
    };
    if w.nrows() != u.nrows() {
        return Err(GameError::invalid(
            field("w"),
            format!(
                "has {} rows but u has {}; every time step needs its exogenous values",
                w.nrows(),
                u.nrows()
            ),
        ));
    }
    Ok((Trajectory::new(u, y), w))
}

fn undeclared(field: &str) -> GameError {
    GameError::invalid(
        field,
        "exogenous values given, but \"exogenous\" declares no \"signals\"",
    )
}

fn missing_record(field: &str, spec: Option<&ExogenousSpec>) -> GameError {
    let names = spec
        .map(|x| format!(" {:?}", x.signals))
        .unwrap_or_default();
    GameError::invalid(
        field,
        format!("missing: the exogenous signals{names} need their recorded values here"),
    )
}

/// The declared signals with their records, plus the constant channel of `"affine": true`.
fn exogenous(
    spec: &ExogenousSpec,
    mut records: Vec<faer::Mat<f64>>,
    mut initial: faer::Mat<f64>,
) -> Result<Exogenous, GameError> {
    let field = "exogenous.future";
    let mw = spec.signals.len();
    let mut future = match (&spec.future, mw) {
        (None, 0) => Future::Constant(faer::Col::zeros(0)),
        (Some(_), 0) => {
            return Err(GameError::invalid(
                field,
                "a future is given, but \"exogenous\" declares no \"signals\"",
            ))
        }
        (None, _) => {
            return Err(GameError::invalid(
                field,
                format!(
                    "missing: the signals {:?} need their future values (one vector held constant, or one per step)",
                    spec.signals
                ),
            ))
        }
        (Some(ReferenceSpec::Constant(w)), _) => {
            if w.len() != mw {
                return Err(GameError::invalid(
                    field,
                    format!("has {} entries, expected m_w = {mw} (one per signal)", w.len()),
                ));
            }
            Future::Constant(faer::Col::from_fn(mw, |k| w[k]))
        }
        (Some(ReferenceSpec::PerStage(rows)), _) => {
            Future::PerStep(matrix(field, rows, mw)?.transpose().to_owned())
        }
    };
    let mut names = spec.signals.clone();
    if spec.affine {
        names.push("1".into());
        let one = |w: faer::Mat<f64>| {
            let k = w.ncols();
            faer::Mat::from_fn(w.nrows(), k + 1, |r, c| if c < k { w[(r, c)] } else { 1.0 })
        };
        records = records.into_iter().map(one).collect();
        initial = one(initial);
        future = match future {
            Future::Constant(w) => {
                let k = w.nrows();
                Future::Constant(faer::Col::from_fn(
                    k + 1,
                    |r| if r < k { w[r] } else { 1.0 },
                ))
            }
            Future::PerStep(w) => {
                Future::PerStep(one(w.transpose().to_owned()).transpose().to_owned())
            }
        };
    }
    Ok(Exogenous {
        names,
        records,
        initial,
        future,
        affine: spec.affine,
    })
}

fn matrix_source(
    field: &str,
    spec: &MatrixSpec,
    base: &Path,
    ncols: usize,
) -> Result<faer::Mat<f64>, GameError> {
    match spec {
        MatrixSpec::Inline(rows) => matrix(field, rows, ncols),
        MatrixSpec::File(name) => {
            file_name(field, name)?;
            source::read_matrix(&base.join(name), name, ncols)
        }
    }
}

/// Refuses a data-file name that names no file (the folder of the problem file would be read).
fn file_name(field: &str, name: &str) -> Result<(), GameError> {
    if name.trim().is_empty() {
        return Err(GameError::invalid(
            field,
            "the data-file name is empty: give a file name (relative to the problem file's \
             folder) or the rows inline",
        ));
    }
    Ok(())
}

fn system(spec: &SystemSpec) -> Result<System, GameError> {
    let a = matrix("system.a", &spec.a, spec.a.len())?;
    let n = a.nrows();
    let b = matrix("system.b", &spec.b, width(&spec.b))?;
    let c = matrix("system.c", &spec.c, n)?;
    let d = matrix("system.d", &spec.d, b.ncols())?;
    let x1 = spec
        .x1
        .as_ref()
        .map(|x| faer::Col::from_fn(x.len(), |k| x[k]));
    Ok(System { a, b, c, d, x1 })
}
