//! Conversions at the boundary: numpy arrays into signals and matrices (without a copy where the
//! layout allows), Python values into JSON values for the engine's options, and JSON documents
//! back into Python objects.

use std::sync::Arc;

use ddgame_engine::Error;
use ddgame_game::{Signal, SignalBuffer};
use faer::{Col, Mat, MatRef};
use numpy::{
    PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

use crate::{Failure, Result};

static NUMPY: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

fn numpy(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    NUMPY
        .get_or_try_init(py, || py.import("numpy").map(Bound::unbind))
        .map(|m| m.bind(py))
}

/// A numpy array's memory as the storage of a [`Signal`]: the array is kept alive (and so its
/// buffer, which numpy neither moves nor frees while a reference is held), and read in place.
///
/// The contents must not change while the engine reads them; the Python API documents that
/// arrays handed to a `Problem` are not to be mutated while a call runs.
struct NumpyBuffer {
    _owner: Py<PyAny>,
    ptr: *const f64,
    len: usize,
}

// SAFETY: the buffer is only read, and the owner is a reference-counted Python object whose
// release pyo3 defers to a thread attached to the interpreter.
unsafe impl Send for NumpyBuffer {}
unsafe impl Sync for NumpyBuffer {}

impl SignalBuffer for NumpyBuffer {
    fn as_slice(&self) -> &[f64] {
        // SAFETY: `ptr` is the aligned start of `len` f64 of a float64 array that `_owner`
        // keeps alive (checked at construction: F-contiguous, aligned, native byte order).
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into())
}

/// `obj` as a float64 numpy array with one of the `ndims` and in column-major order, aligned:
/// `obj` itself when it is one already, otherwise a single copy made by numpy straight into that
/// layout (from any strides, and from integer or other float dtypes). Other dtypes (bool,
/// complex, strings, objects) and other dimensions are input errors naming `field`.
pub(crate) fn fortran_f64<'py>(
    field: &str,
    obj: &Bound<'py, PyAny>,
    ndims: &[usize],
    what: &str,
) -> Result<Bound<'py, PyArrayDyn<f64>>> {
    let py = obj.py();
    let np = numpy(py)?;
    let arr: Bound<'py, PyUntypedArray> = match obj.cast::<PyUntypedArray>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let converted = np.call_method1("asarray", (obj,)).map_err(|e| {
                Error::input(format!(
                    "{field}: expected {what}, got a {} that numpy cannot read as an array ({})",
                    type_name(obj),
                    e.value(py)
                ))
            })?;
            converted
                .cast_into::<PyUntypedArray>()
                .map_err(|e| Failure::Python(e.into()))?
        }
    };
    let dtype = arr.dtype();
    if !matches!(dtype.kind(), b'f' | b'i' | b'u') {
        return Err(Error::input(format!(
            "{field}: an array of dtype {dtype} is not real numbers; give float64 values (integer and other float dtypes are converted)"
        ))
        .into());
    }
    if !ndims.contains(&arr.ndim()) {
        // numpy's own spelling of the shape: (3, 2), (500,).
        let shape = arr.getattr("shape")?.repr()?.to_string();
        return Err(Error::input(format!(
            "{field}: expected {what}, got an array of shape {shape}"
        ))
        .into());
    }
    let kwargs = PyDict::new(py);
    kwargs.set_item("requirements", ("F", "A"))?;
    let f = np.call_method("require", (&arr, "float64"), Some(&kwargs))?;
    if !f.is(&arr) {
        // The copy is the game's own: read-only, so that it cannot change under the engine.
        let kwargs = PyDict::new(py);
        kwargs.set_item("write", false)?;
        f.call_method("setflags", (), Some(&kwargs))?;
    }
    f.cast_into::<PyArrayDyn<f64>>()
        .map_err(|e| Failure::Python(e.into()))
}

/// The column-major entries of a float64 array from [`fortran_f64`].
fn entries<'a>(a: &'a Bound<'_, PyArrayDyn<f64>>) -> &'a [f64] {
    let len = a.len();
    if len == 0 {
        return &[];
    }
    // SAFETY: `fortran_f64` returned an aligned, F-contiguous float64 array of `len` entries,
    // alive as long as the borrow of `a`; nothing writes to it while the GIL is held here.
    unsafe { std::slice::from_raw_parts(a.data(), len) }
}

/// A 2-D array (time steps × channels) as a [`Signal`] over the array's own memory when it is
/// float64 and column-major, or over one column-major copy otherwise. Returns the array the
/// signal reads (the argument itself, or the copy).
pub(crate) fn signal<'py>(
    field: &str,
    obj: &Bound<'py, PyAny>,
) -> Result<(Signal, Bound<'py, PyArray2<f64>>)> {
    let a = fortran_f64(field, obj, &[2], "a 2-D array (time steps × channels)")?;
    let (nrows, ncols) = (a.shape()[0], a.shape()[1]);
    let len = nrows * ncols;
    let signal = if len == 0 {
        Signal::from_buffer(Arc::new(Vec::<f64>::new()), nrows, ncols)
    } else {
        let buf = NumpyBuffer {
            _owner: a.clone().into_any().unbind(),
            ptr: a.data() as *const f64,
            len,
        };
        Signal::from_buffer(Arc::new(buf), nrows, ncols)
    }
    .expect("the buffer holds nrows × ncols entries");
    let a2 = a
        .cast_into::<PyArray2<f64>>()
        .map_err(|e| Failure::Python(e.into()))?;
    Ok((signal, a2))
}

/// A 2-D array as a matrix (copied: costs, system and initial data are small).
pub(crate) fn matrix(field: &str, obj: &Bound<'_, PyAny>) -> Result<Mat<f64>> {
    let a = fortran_f64(field, obj, &[2], "a 2-D array")?;
    let (r, c) = (a.shape()[0], a.shape()[1]);
    Ok(MatRef::from_column_major_slice(entries(&a), r, c).to_owned())
}

/// A 1-D array as a column.
pub(crate) fn vector(field: &str, obj: &Bound<'_, PyAny>) -> Result<Col<f64>> {
    let a = fortran_f64(field, obj, &[1], "a 1-D array")?;
    let e = entries(&a);
    Ok(Col::from_fn(e.len(), |k| e[k]))
}

/// A 1-D array (a constant reference) or a 2-D one (one row per stage).
pub(crate) fn vector_or_rows(field: &str, obj: &Bound<'_, PyAny>) -> Result<VectorOrRows> {
    let a = fortran_f64(
        field,
        obj,
        &[1, 2],
        "a 1-D array (one p-vector) or a 2-D array (one row per stage)",
    )?;
    let e = entries(&a);
    Ok(match a.shape() {
        [n] => VectorOrRows::Vector(Col::from_fn(*n, |k| e[k])),
        shape => {
            VectorOrRows::Rows(MatRef::from_column_major_slice(e, shape[0], shape[1]).to_owned())
        }
    })
}

/// What [`vector_or_rows`] read.
pub(crate) enum VectorOrRows {
    Vector(Col<f64>),
    Rows(Mat<f64>),
}

/// A matrix as a new float64 numpy array (column-major, like the engine's matrices).
pub(crate) fn mat_to_numpy<'py>(py: Python<'py>, m: MatRef<'_, f64>) -> Bound<'py, PyArray2<f64>> {
    let a = PyArray2::<f64>::zeros(py, [m.nrows(), m.ncols()], true);
    if m.nrows() * m.ncols() > 0 {
        // SAFETY: `a` is new, F-contiguous and of the same shape; no one else sees it yet.
        let out = unsafe { std::slice::from_raw_parts_mut(a.data(), m.nrows() * m.ncols()) };
        for j in 0..m.ncols() {
            for (o, x) in out[j * m.nrows()..(j + 1) * m.nrows()]
                .iter_mut()
                .zip(m.col(j).iter())
            {
                *o = *x;
            }
        }
    }
    a
}

/// A signal's entries as a new read-only float64 numpy array, and a signal over that array.
pub(crate) fn signal_to_numpy<'py>(
    py: Python<'py>,
    s: &Signal,
) -> Result<(Signal, Bound<'py, PyArray2<f64>>)> {
    let a = mat_to_numpy(py, s.as_ref());
    let kwargs = PyDict::new(py);
    kwargs.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kwargs))?;
    signal("data", a.as_any())
}

/// A Python value as JSON for the engine's options: None, bools, integers, finite floats,
/// strings, lists, tuples, dicts with string keys, numpy scalars and arrays (as lists).
pub(crate) fn to_json(path: &str, obj: &Bound<'_, PyAny>) -> Result<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(v) = obj.extract::<u64>() {
            return Ok(Value::from(v));
        }
        if let Ok(v) = obj.extract::<i64>() {
            return Ok(Value::from(v));
        }
        return Err(Error::input(format!("{path}: the integer {obj} is out of range")).into());
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        let v = f.value();
        return serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| Error::input(format!("{path}: {v} is not a finite number")).into());
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key = k
                .cast::<PyString>()
                .map_err(|_| {
                    Error::input(format!("{path}: option names must be strings, got {k}"))
                })?
                .extract::<String>()?;
            let inner = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            map.insert(key, to_json(&inner, &v)?);
        }
        return Ok(Value::Object(map));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (k, item) in obj.try_iter()?.enumerate() {
            items.push(to_json(&format!("{path}[{k}]"), &item?)?);
        }
        return Ok(Value::Array(items));
    }
    // numpy scalars and arrays: their Python equivalents.
    if obj.hasattr("dtype")? {
        if obj.is_instance_of::<PyUntypedArray>() {
            return to_json(path, &obj.call_method0("tolist")?);
        }
        if let Ok(item) = obj.call_method0("item") {
            return to_json(path, &item);
        }
    }
    if obj.hasattr("__index__")? {
        return to_json(path, &obj.call_method0("__index__")?);
    }
    Err(Error::input(format!(
        "{path}: a {} is not an option value (give a number, a string, a bool or a list)",
        type_name(obj)
    ))
    .into())
}

/// A JSON value as Python objects: what `json.loads` makes of the same document.
pub(crate) fn from_json<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(from_json(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let d = PyDict::new(py);
            for (k, item) in map {
                d.set_item(k, from_json(py, item)?)?;
            }
            d.into_any()
        }
    })
}
