//! `ddgame._ddgame`: the Rust half of the Python package `ddgame`.
//!
//! Thin bindings over `ddgame-engine`: a [`Game`](game::Game) built from numpy arrays or read
//! from a problem file, the commands as its methods (options as a dict of the command line's
//! flag names, handed to [`ddgame_engine::options_from_json`]), and every result a
//! [`Document`](document::Document) that gives the command line's JSON document. No numerics
//! live here; the Python API (`ddgame/__init__.py`) wraps these classes.
//!
//! Every engine call runs with the interpreter detached (other Python threads go on) and inside
//! [`guarded`], so that a panic becomes a Python exception instead of crossing the FFI boundary.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

mod convert;
mod document;
mod game;

pub use ddgame_engine::{Error, ErrorKind};

/// A failure on its way to Python: an engine error (input or numerical), a panic caught at the
/// boundary, or a Python exception raised while reading the arguments.
pub(crate) enum Failure {
    Engine(Error),
    Internal(String),
    Python(PyErr),
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::Engine(e)
    }
}

impl From<PyErr> for Failure {
    fn from(e: PyErr) -> Self {
        Failure::Python(e)
    }
}

static ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static INPUT_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static NUMERICAL_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

impl Failure {
    /// The Python exception: `ddgame.InputError` (the command line's exit status 2),
    /// `ddgame.NumericalError` (exit 1), or `ddgame.Error` for a caught panic, each with the
    /// command line's message as its only argument.
    pub(crate) fn into_py(self, py: Python<'_>) -> PyErr {
        let (cell, name, message) = match self {
            Failure::Python(e) => return e,
            Failure::Engine(e) => match e.kind {
                ErrorKind::Input => (&INPUT_ERROR, "InputError", e.message),
                ErrorKind::Numerical => (&NUMERICAL_ERROR, "NumericalError", e.message),
            },
            Failure::Internal(m) => (&ERROR, "Error", m),
        };
        match cell.import(py, "ddgame._errors", name) {
            Ok(ty) => PyErr::from_type(ty.clone(), (message,)),
            Err(e) => e,
        }
    }
}

/// Results of the bindings: converted to a Python exception at the boundary.
pub(crate) type Result<T> = std::result::Result<T, Failure>;

/// Runs `f`, turning a panic into an internal error: no unwinding crosses into the interpreter.
pub(crate) fn guarded<T>(f: impl FnOnce() -> std::result::Result<T, Error>) -> Result<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(Failure::Engine),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            Err(Failure::Internal(format!(
                "internal error (a bug in ddgame, please report it): {what}"
            )))
        }
    }
}

/// Panics inside [`guarded`]: the test suite's proof that a panic becomes `ddgame.Error`.
#[pyfunction]
fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    py.detach(|| guarded(|| -> std::result::Result<(), Error> { panic!("a test panic") }))
        .map_err(|e| e.into_py(py))
}

#[pymodule]
fn _ddgame(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<game::Game>()?;
    m.add_class::<document::Document>()?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
