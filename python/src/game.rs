//! `Game`: a validated game whose offline data live in numpy arrays, and the commands on it.

use std::path::{Path, PathBuf};

use ddgame_engine::{
    CheckOptions, Error, KnownOptions, PlayOptions, ReportOptions, SimulateOptions, SolveOptions,
    SweepOptions, VerifyOptions,
};
use ddgame_game::problem::ProblemFile;
use ddgame_game::{InitialWindow, Objective, Player, Reference, System, Trajectory};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::convert::{self, VectorOrRows};
use crate::document::{Doc, Document};
use crate::{guarded, Result};

/// The numpy arrays of one trajectory's u and y.
type ArrayPair = (Py<PyArray2<f64>>, Py<PyArray2<f64>>);

/// A validated game (ddgame-game's `Game`) with its offline data in numpy arrays.
///
/// Built from numpy arrays ([`Game::build`]: float64 arrays in column-major order are read in
/// place, others copied once into that order), or read from a problem file (its data then copied
/// once into new read-only arrays). The commands run on it with the interpreter detached.
#[pyclass(module = "ddgame._ddgame", frozen)]
pub struct Game {
    game: ddgame_game::Game,
    /// The arrays that trajectory s's u and y are read from.
    arrays: Vec<ArrayPair>,
}

impl Game {
    /// A game read by the engine (its data in Rust vectors), with its data moved into numpy.
    fn from_engine(py: Python<'_>, mut game: ddgame_game::Game) -> Result<Game> {
        let mut arrays = Vec::with_capacity(game.data.len());
        for w in game.data.iter_mut() {
            let (u, ua) = convert::signal_to_numpy(py, &w.u)?;
            let (y, ya) = convert::signal_to_numpy(py, &w.y)?;
            *w = Trajectory { u, y };
            arrays.push((ua.unbind(), ya.unbind()));
        }
        Ok(Game { game, arrays })
    }

    /// Runs an engine command on this game with the interpreter detached.
    fn run<T: Send, O: Serialize + DeserializeOwned + Send + Sync>(
        &self,
        py: Python<'_>,
        options: Option<&Bound<'_, PyDict>>,
        command: impl FnOnce(&ddgame_game::Game, &O) -> std::result::Result<T, Error> + Send,
    ) -> PyResult<T> {
        let run = || -> Result<T> {
            let opts: O = options_from(options)?;
            let game = &self.game;
            py.detach(|| guarded(|| command(game, &opts)))
        };
        run().map_err(|e| e.into_py(py))
    }
}

/// The options of a command from a dict of the command line's flag names (`_` for `-`), through
/// `ddgame_engine::options_from_json`; a value of the wrong type is an error naming its key.
fn options_from<O: Serialize + DeserializeOwned>(options: Option<&Bound<'_, PyDict>>) -> Result<O> {
    let value = match options {
        Some(d) => convert::to_json("", d.as_any())?,
        None => serde_json::Value::Null,
    };
    match ddgame_engine::options_from_json::<O>(value.clone()) {
        Ok(o) => Ok(o),
        Err(e) => {
            // serde names the type but not the key of a bad value: find the key alone at fault.
            if let (Some(rest), serde_json::Value::Object(map)) =
                (e.message.strip_prefix("options: "), &value)
            {
                for (key, v) in map {
                    let one =
                        serde_json::Value::Object([(key.clone(), v.clone())].into_iter().collect());
                    if ddgame_engine::options_from_json::<O>(one).is_err() {
                        return Err(Error::input(format!("{key}: {rest}")).into());
                    }
                }
            }
            Err(e.into())
        }
    }
}

fn item<'py>(
    d: &Bound<'py, PyDict>,
    field: &str,
    key: &str,
    needs: &str,
) -> Result<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| Error::input(format!("{field}.{key}: missing ({needs})")).into())
}

fn no_other_keys(d: &Bound<'_, PyDict>, field: &str, keys: &[&str]) -> Result<()> {
    for k in d.keys() {
        let name = k.str()?.to_string();
        if !keys.contains(&name.as_str()) {
            return Err(Error::input(format!(
                "{field}.{name}: no such field (fields: {})",
                keys.join(", ")
            ))
            .into());
        }
    }
    Ok(())
}

fn dict<'py>(field: &str, obj: &Bound<'py, PyAny>, what: &str) -> Result<Bound<'py, PyDict>> {
    obj.cast::<PyDict>().cloned().map_err(|_| {
        Error::input(format!(
            "{field}: expected {what}, got a {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
        .into()
    })
}

fn integer(field: &str, obj: &Bound<'_, PyAny>) -> Result<usize> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(Error::input(format!("{field}: expected an integer ≥ 0, got a bool")).into());
    }
    obj.call_method0("__index__")
        .and_then(|i| i.extract::<usize>())
        .map_err(|_| Error::input(format!("{field}: expected an integer ≥ 0, got {obj}")).into())
}

fn number(field: &str, obj: &Bound<'_, PyAny>) -> Result<f64> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(Error::input(format!("{field}: expected a number, got a bool")).into());
    }
    obj.extract::<f64>()
        .map_err(|_| Error::input(format!("{field}: expected a number, got {obj}")).into())
}

/// A pair (u, y): a 2-sequence or a dict with keys u and y.
fn pair<'py>(
    field: &str,
    obj: &Bound<'py, PyAny>,
) -> Result<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    if let Ok(d) = obj.cast::<PyDict>() {
        no_other_keys(d, field, &["u", "y"])?;
        let needs = "a dict with u and y";
        return Ok((item(d, field, "u", needs)?, item(d, field, "y", needs)?));
    }
    if (obj.is_instance_of::<PyTuple>() || obj.is_instance_of::<PyList>()) && obj.len()? == 2 {
        return Ok((obj.get_item(0)?, obj.get_item(1)?));
    }
    Err(Error::input(format!(
        "{field}: expected a pair (u, y) of 2-D arrays, or a dict with keys u and y"
    ))
    .into())
}

fn sequence<'py>(
    field: &str,
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> Result<Vec<Bound<'py, PyAny>>> {
    if obj.is_instance_of::<PyString>()
        || !(obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>())
    {
        return Err(Error::input(format!("{field}: expected a list of {what}")).into());
    }
    Ok(obj.try_iter()?.collect::<PyResult<Vec<_>>>()?)
}

const PLAYER_KEYS: [&str; 7] = [
    "name",
    "inputs",
    "q",
    "r",
    "discount",
    "reference",
    "objective",
];

fn player(i: usize, obj: &Bound<'_, PyAny>) -> Result<Player> {
    let field = format!("players[{i}]");
    let d = dict(
        &field,
        obj,
        "a Player or a dict with inputs, q, r, discount and reference",
    )?;
    no_other_keys(&d, &field, &PLAYER_KEYS)?;
    let needs = "a player needs inputs, q, r, discount and reference";
    let f = |k: &str| format!("{field}.{k}");
    let name = match d.get_item("name")? {
        Some(n) if !n.is_none() => n
            .extract::<String>()
            .map_err(|_| Error::input(format!("{field}.name: expected a string")))?,
        _ => format!("player {}", i + 1),
    };
    let inputs = integer(&f("inputs"), &item(&d, &field, "inputs", needs)?)?;
    let q = convert::matrix(&f("q"), &item(&d, &field, "q", needs)?)?;
    let r_obj = item(&d, &field, "r", needs)?;
    let r = sequence(&f("r"), &r_obj, "matrices R^ij, one per player j")?
        .iter()
        .enumerate()
        .map(|(j, rj)| convert::matrix(&format!("{field}.r[{j}]"), rj))
        .collect::<Result<Vec<_>>>()?;
    let discount = number(&f("discount"), &item(&d, &field, "discount", needs)?)?;
    let reference =
        match convert::vector_or_rows(&f("reference"), &item(&d, &field, "reference", needs)?)? {
            VectorOrRows::Vector(l) => Reference::Constant(l),
            VectorOrRows::Rows(l) => Reference::PerStage(l.transpose().to_owned()),
        };
    let objective = match d.get_item("objective")? {
        Some(o) if !o.is_none() => match o.extract::<String>().as_deref() {
            Ok("minimize") => Objective::Minimize,
            Ok("maximize") => Objective::Maximize,
            _ => {
                return Err(Error::input(format!(
                    "{field}.objective: expected \"minimize\" or \"maximize\""
                ))
                .into())
            }
        },
        _ => Objective::Minimize,
    };
    // The solvers minimize: a maximizer's weights are negated once, as the problem file does.
    let sign = faer::Scale(objective.sign());
    Ok(Player {
        name,
        inputs,
        q: q * sign,
        r: r.into_iter().map(|rj| rj * sign).collect(),
        discount,
        reference,
        objective,
    })
}

fn system(obj: &Bound<'_, PyAny>) -> Result<System> {
    let field = "system";
    let d = dict(field, obj, "a System or a dict with a, b, c, d (and x1)")?;
    no_other_keys(&d, field, &["a", "b", "c", "d", "x1"])?;
    let needs = "the system needs a, b, c and d";
    let m = |k: &str| convert::matrix(&format!("system.{k}"), &item(&d, field, k, needs)?);
    let x1 = match d.get_item("x1")? {
        Some(x) if !x.is_none() => Some(convert::vector("system.x1", &x)?),
        _ => None,
    };
    Ok(System {
        a: m("a")?,
        b: m("b")?,
        c: m("c")?,
        d: m("d")?,
        x1,
    })
}

fn players_to_py<'py>(py: Python<'py>, game: &ddgame_game::Game) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for pl in &game.players {
        let d = PyDict::new(py);
        d.set_item("name", &pl.name)?;
        d.set_item("inputs", pl.inputs)?;
        d.set_item("q", convert::mat_to_numpy(py, pl.q.as_ref()))?;
        let r = PyList::empty(py);
        for rj in &pl.r {
            r.append(convert::mat_to_numpy(py, rj.as_ref()))?;
        }
        d.set_item("r", r)?;
        d.set_item("discount", pl.discount)?;
        match &pl.reference {
            Reference::Constant(l) => {
                let v: Vec<f64> = l.iter().copied().collect();
                d.set_item("reference", PyArray1::from_vec(py, v))?
            }
            Reference::PerStage(l) => {
                d.set_item("reference", convert::mat_to_numpy(py, l.transpose()))?
            }
        }
        list.append(d)?;
    }
    Ok(list)
}

fn system_to_py<'py>(py: Python<'py>, sys: &System) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("a", convert::mat_to_numpy(py, sys.a.as_ref()))?;
    d.set_item("b", convert::mat_to_numpy(py, sys.b.as_ref()))?;
    d.set_item("c", convert::mat_to_numpy(py, sys.c.as_ref()))?;
    d.set_item("d", convert::mat_to_numpy(py, sys.d.as_ref()))?;
    match &sys.x1 {
        Some(x) => d.set_item("x1", PyArray1::from_vec(py, x.iter().copied().collect()))?,
        None => d.set_item("x1", py.None())?,
    }
    Ok(d)
}

fn base_dir(path: &Path) -> PathBuf {
    path.parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

#[pymethods]
impl Game {
    /// Validates a game from its parts: `t_ini`; `players`, a list of dicts with keys `inputs`,
    /// `q`, `r` (a list of matrices), `discount`, `reference` and optionally `name`; `data`, a
    /// list of pairs (u, y) of 2-D arrays (time steps × channels); `initial`, a pair (u_ini,
    /// y_ini); `system`, None or a dict with `a`, `b`, `c`, `d` and optionally `x1`. Every
    /// broken rule raises `ddgame.InputError` naming the field as the problem file does.
    #[staticmethod]
    #[pyo3(signature = (t_ini, players, data, initial, system=None))]
    fn build(
        py: Python<'_>,
        t_ini: &Bound<'_, PyAny>,
        players: &Bound<'_, PyAny>,
        data: &Bound<'_, PyAny>,
        initial: &Bound<'_, PyAny>,
        system: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Game> {
        let build = || -> Result<Game> {
            let t_ini = integer("t_ini", t_ini)?;
            let players = sequence("players", players, "players")?
                .iter()
                .enumerate()
                .map(|(i, p)| player(i, p))
                .collect::<Result<Vec<_>>>()?;
            let mut trajectories = Vec::new();
            let mut arrays = Vec::new();
            for (s, w) in sequence("data", data, "pairs (u, y)")?.iter().enumerate() {
                let field = format!("data[{s}]");
                let (u, y) = pair(&field, w)?;
                let (u, ua) = convert::signal(&format!("{field}.u"), &u)?;
                let (y, ya) = convert::signal(&format!("{field}.y"), &y)?;
                trajectories.push(Trajectory { u, y });
                arrays.push((ua.unbind(), ya.unbind()));
            }
            let (u, y) = pair("initial", initial)?;
            let initial = InitialWindow {
                u: convert::matrix("initial.u", &u)?,
                y: convert::matrix("initial.y", &y)?,
            };
            let system = match system {
                Some(s) if !s.is_none() => Some(self::system(s)?),
                _ => None,
            };
            let game = py.detach(|| {
                guarded(|| {
                    Ok(ddgame_game::Game::new(
                        t_ini,
                        players,
                        trajectories,
                        initial,
                        system,
                    )?)
                })
            })?;
            Ok(Game { game, arrays })
        };
        build().map_err(|e| e.into_py(py))
    }

    /// Reads and validates a problem file (data files relative to its folder).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Game> {
        let load = || -> Result<Game> {
            let game = py.detach(|| guarded(|| Ok(ProblemFile::load(&path)?)))?;
            Game::from_engine(py, game)
        };
        load().map_err(|e| e.into_py(py))
    }

    /// Parses and validates the JSON text of a problem file (data files relative to `base_dir`).
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=None))]
    fn from_json(py: Python<'_>, text: &str, base_dir: Option<PathBuf>) -> PyResult<Game> {
        let base = base_dir.unwrap_or_else(|| PathBuf::from("."));
        let parse = || -> Result<Game> {
            let game =
                py.detach(|| guarded(|| Ok(ProblemFile::from_json(text)?.into_game(&base)?)))?;
            Game::from_engine(py, game)
        };
        parse().map_err(|e| e.into_py(py))
    }

    /// `simulate` on a problem file that need not hold data yet (like `ddgame simulate FILE`):
    /// the file with its data and initial data replaced by a simulation of its system.
    #[staticmethod]
    #[pyo3(signature = (path, options=None))]
    fn simulate_file(
        py: Python<'_>,
        path: PathBuf,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Game> {
        let run = || -> Result<Game> {
            let opts: SimulateOptions = options_from(options)?;
            let game = py.detach(|| {
                guarded(|| {
                    let file = ddgame_engine::simulate(ProblemFile::read(&path)?, &opts)?;
                    Ok(file.into_game(&base_dir(&path))?)
                })
            })?;
            Game::from_engine(py, game)
        };
        run().map_err(|e| e.into_py(py))
    }

    /// `check`: the rank diagnostics of the data and the consistency of the initial data.
    #[pyo3(signature = (options=None))]
    fn check(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Document> {
        self.run(py, options, |g, o: &CheckOptions| {
            let (doc, report) = ddgame_engine::check(g, o)?;
            let sigma = report
                .probes
                .iter()
                .map(|p| p.singular_values.clone())
                .collect();
            Ok(Document::new(Doc::Check(doc, sigma)))
        })
    }

    /// `solve`: Algorithm 1 for one horizon.
    #[pyo3(signature = (options=None))]
    fn solve(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Document> {
        self.run(py, options, |g, o: &SolveOptions| {
            Ok(Document::new(Doc::Solve(ddgame_engine::solve(g, o)?)))
        })
    }

    /// `known`: the known-dynamics equilibrium from the game's system.
    #[pyo3(signature = (options=None))]
    fn known(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Document> {
        self.run(py, options, |g, o: &KnownOptions| {
            Ok(Document::new(Doc::Known(ddgame_engine::known(g, o)?)))
        })
    }

    /// `sweep`: Algorithm 2 over T = 1..t_max.
    #[pyo3(signature = (options=None))]
    fn sweep(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Document> {
        self.run(py, options, |g, o: &SweepOptions| {
            Ok(Document::new(Doc::Sweep(ddgame_engine::sweep(g, o, None)?)))
        })
    }

    /// `play`: receding-horizon play with one horizon per player.
    #[pyo3(signature = (options=None))]
    fn play(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Document> {
        self.run(py, options, |g, o: &PlayOptions| {
            Ok(Document::new(Doc::Play(ddgame_engine::play(g, o)?)))
        })
    }

    /// `verify`: the Nash certificate of a profile (Algorithm 1's equilibrium, the
    /// receding-horizon profile, or a profile file).
    #[pyo3(signature = (options=None))]
    fn verify(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Document> {
        self.run(py, options, |g, o: &VerifyOptions| {
            Ok(Document::new(Doc::Verify(ddgame_engine::verify(g, o)?)))
        })
    }

    /// `report`: the check and the sweep of the main job (report.json).
    #[pyo3(signature = (options=None))]
    fn report(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Document> {
        self.run(py, options, |g, o: &ReportOptions| {
            let (doc, report) = ddgame_engine::report(g, o, None)?;
            let sigma = report
                .probes
                .iter()
                .map(|p| p.singular_values.clone())
                .collect();
            Ok(Document::new(Doc::Report(doc, sigma)))
        })
    }

    /// `simulate`: a new game, this one with its data and initial data replaced by a
    /// simulation of its system.
    #[pyo3(signature = (options=None))]
    fn simulate(&self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<Game> {
        let run = || -> Result<Game> {
            let opts: SimulateOptions = options_from(options)?;
            let game = &self.game;
            let game = py.detach(|| {
                guarded(|| {
                    let mut file = ProblemFile::from_game(game);
                    file.data.clear();
                    let file = ddgame_engine::simulate(file, &opts)?;
                    Ok(file.into_game(Path::new("."))?)
                })
            })?;
            Game::from_engine(py, game)
        };
        run().map_err(|e| e.into_py(py))
    }

    /// The problem file of this game as JSON text, every matrix inline, laid out as the
    /// command line writes it (`ddgame simulate` prints the same text for the same game).
    fn to_json(&self) -> PyResult<String> {
        let mut s = serde_json::to_string_pretty(&ProblemFile::from_game(&self.game))
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        s.push('\n');
        Ok(s)
    }

    /// The problem file of this game as Python objects (what `json.loads` makes of `to_json`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(ProblemFile::from_game(&self.game))
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        convert::from_json(py, &v)
    }

    /// T_ini.
    #[getter]
    fn t_ini(&self) -> usize {
        self.game.t_ini
    }

    /// N, the number of players.
    #[getter]
    fn n_players(&self) -> usize {
        self.game.n_players()
    }

    /// m = Σ m_i, the number of inputs.
    #[getter]
    fn m(&self) -> usize {
        self.game.m()
    }

    /// p, the number of outputs.
    #[getter]
    fn p(&self) -> usize {
        self.game.p()
    }

    /// The players as dicts (name, inputs, q, r, discount, reference), matrices as new arrays.
    #[getter]
    fn players<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        players_to_py(py, &self.game)
    }

    /// The offline trajectories: a list of pairs (u, y), the arrays the game reads.
    #[getter]
    fn data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for (u, y) in &self.arrays {
            list.append((u.clone_ref(py), y.clone_ref(py)))?;
        }
        Ok(list)
    }

    /// The initial window (u_ini, y_ini), T_ini rows each, oldest first.
    #[getter]
    fn initial<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let u = convert::mat_to_numpy(py, self.game.initial.u.as_ref());
        let y = convert::mat_to_numpy(py, self.game.initial.y.as_ref());
        PyTuple::new(py, [u, y])
    }

    /// The known system as a dict (a, b, c, d, x1), or None.
    #[getter]
    fn system<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.game
            .system
            .as_ref()
            .map(|s| system_to_py(py, s))
            .transpose()
    }

    /// The address of the first entry each trajectory's u and y signals read (0 when empty):
    /// equal to the numpy array's own `ctypes.data` when the array is used without a copy.
    fn data_pointers(&self) -> Vec<(usize, usize)> {
        let ptr = |s: &ddgame_game::Signal| {
            if s.nrows() * s.ncols() == 0 {
                0
            } else {
                s.col_as_slice(0).as_ptr() as usize
            }
        };
        self.game
            .data
            .iter()
            .map(|w| (ptr(&w.u), ptr(&w.y)))
            .collect()
    }

    /// Pickling: the parts, rebuilt (and validated again) by `Game.build`.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let build = py.get_type::<Game>().getattr("build")?;
        let system = match self.system(py)? {
            Some(d) => d.into_any(),
            None => py.None().into_bound(py),
        };
        let args = PyTuple::new(
            py,
            [
                self.game.t_ini.into_pyobject(py)?.into_any(),
                self.players(py)?.into_any(),
                self.data(py)?.into_any(),
                self.initial(py)?.into_any(),
                system,
            ],
        )?;
        Ok((build, args))
    }
}
