//! `Document`: one command's result, the command line's JSON document and what goes with it.

use ddgame_engine::{CheckDoc, KnownDoc, ReportDoc, SolveDoc, SweepDoc, VerifyDoc};
use ddgame_horizon::Play;
use ddgame_oracle::{KnownFinite, KnownInfinite};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyList, PyTuple};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::convert;

/// A command's result. `Check` and `Report` keep the singular values of every probed H_L
/// beside the document (the command line draws its figure from them; they are not printed).
// One Doc per call, held by one Python object and never in a collection: its size is no cost.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Doc {
    Check(CheckDoc, Vec<Vec<f64>>),
    Solve(SolveDoc),
    Known(KnownDoc),
    Sweep(SweepDoc),
    Play(Play),
    Verify(VerifyDoc),
    Report(ReportDoc, Vec<Vec<f64>>),
}

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

fn encode<T: Serialize>(v: &T) -> PyResult<Vec<u8>> {
    bincode::serde::encode_to_vec(v, config()).map_err(|e| PyValueError::new_err(e.to_string()))
}

fn decode<T: DeserializeOwned>(bytes: &[u8]) -> PyResult<T> {
    let (v, used) = bincode::serde::decode_from_slice(bytes, config())
        .map_err(|e| PyValueError::new_err(format!("not a pickled ddgame result: {e}")))?;
    if used != bytes.len() {
        return Err(PyValueError::new_err(
            "not a pickled ddgame result: trailing bytes",
        ));
    }
    Ok(v)
}

impl Doc {
    /// The result kind, as in the command line's bincode files.
    fn kind(&self) -> &'static str {
        match self {
            Doc::Check(..) => "check",
            Doc::Solve(_) => "solve",
            Doc::Known(k) => k.kind(),
            Doc::Sweep(_) => "sweep",
            Doc::Play(_) => "play",
            Doc::Verify(_) => "verify",
            Doc::Report(..) => "report",
        }
    }

    /// The printed document, as JSON (non-finite numbers become null, as the command line writes).
    fn value(&self) -> serde_json::Result<serde_json::Value> {
        match self {
            Doc::Check(d, _) => serde_json::to_value(d),
            Doc::Solve(d) => serde_json::to_value(d),
            Doc::Known(d) => serde_json::to_value(d),
            Doc::Sweep(d) => serde_json::to_value(d),
            Doc::Play(d) => serde_json::to_value(d),
            Doc::Verify(d) => serde_json::to_value(d),
            Doc::Report(d, _) => serde_json::to_value(d),
        }
    }

    /// The text the command line prints.
    fn text(&self) -> serde_json::Result<String> {
        let mut s = match self {
            Doc::Check(d, _) => serde_json::to_string_pretty(d),
            Doc::Solve(d) => serde_json::to_string_pretty(d),
            Doc::Known(d) => serde_json::to_string_pretty(d),
            Doc::Sweep(d) => serde_json::to_string_pretty(d),
            Doc::Play(d) => serde_json::to_string_pretty(d),
            Doc::Verify(d) => serde_json::to_string_pretty(d),
            Doc::Report(d, _) => serde_json::to_string_pretty(d),
        }?;
        s.push('\n');
        Ok(s)
    }

    fn bytes(&self) -> PyResult<Vec<u8>> {
        match self {
            Doc::Check(d, s) => encode(&(d, s)),
            Doc::Solve(d) => encode(d),
            Doc::Known(KnownDoc::Finite(d)) => encode(d),
            Doc::Known(KnownDoc::Infinite(d)) => encode(d),
            Doc::Sweep(d) => encode(d),
            Doc::Play(d) => encode(d),
            Doc::Verify(d) => encode(d),
            Doc::Report(d, s) => encode(&(d, s)),
        }
    }

    fn from_bytes(kind: &str, b: &[u8]) -> PyResult<Doc> {
        Ok(match kind {
            "check" => {
                let (d, s) = decode(b)?;
                Doc::Check(d, s)
            }
            "solve" => Doc::Solve(decode(b)?),
            "known" => Doc::Known(KnownDoc::Finite(decode::<KnownFinite>(b)?)),
            "known-infinite" => Doc::Known(KnownDoc::Infinite(decode::<KnownInfinite>(b)?)),
            "sweep" => Doc::Sweep(decode(b)?),
            "play" => Doc::Play(decode(b)?),
            "verify" => Doc::Verify(decode(b)?),
            "report" => {
                let (d, s) = decode(b)?;
                Doc::Report(d, s)
            }
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown result kind {other:?}"
                )))
            }
        })
    }
}

/// One command's result: `to_dict()` is the document the command line prints as JSON, exactly.
#[pyclass(module = "ddgame._ddgame", frozen)]
pub struct Document {
    doc: Doc,
}

impl Document {
    pub fn new(doc: Doc) -> Document {
        Document { doc }
    }
}

fn json_error(e: serde_json::Error) -> PyErr {
    PyValueError::new_err(format!("cannot encode the result: {e}"))
}

#[pymethods]
impl Document {
    /// `check`, `solve`, `known`, `known-infinite`, `sweep`, `play` or `report`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.doc.kind()
    }

    /// The command line's JSON document as Python objects (dicts, lists, numbers, None).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.doc.value().map_err(json_error)?;
        convert::from_json(py, &v)
    }

    /// The command line's JSON text, byte for byte (pretty-printed, with a final newline).
    fn to_json(&self) -> PyResult<String> {
        self.doc.text().map_err(json_error)
    }

    /// The singular values of every probed H_L (check and report; None otherwise), one 1-D
    /// array per entry of `probes`, largest first.
    fn singular_values<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyList>>> {
        let sigma = match &self.doc {
            Doc::Check(_, s) | Doc::Report(_, s) => s,
            _ => return Ok(None),
        };
        let list = PyList::empty(py);
        for s in sigma {
            list.append(PyArray1::from_slice(py, s))?;
        }
        Ok(Some(list))
    }

    /// Rebuilds a pickled document.
    #[staticmethod]
    fn _from_bytes(kind: &str, data: &[u8]) -> PyResult<Document> {
        Ok(Document {
            doc: Doc::from_bytes(kind, data)?,
        })
    }

    /// Pickling: the kind and the document in bincode, every number bit for bit.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let f = py.get_type::<Document>().getattr("_from_bytes")?;
        let args = PyTuple::new(
            py,
            [
                self.doc.kind().into_pyobject(py)?.into_any(),
                PyBytes::new(py, &self.doc.bytes()?).into_any(),
            ],
        )?;
        Ok((f, args))
    }

    fn __repr__(&self) -> String {
        format!("<ddgame Document {}>", self.doc.kind())
    }
}
