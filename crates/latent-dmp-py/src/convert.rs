//! Conversions between numpy arrays and nalgebra matrices, and from library errors to Python
//! exceptions.
//!
//! Arrays are float64, shaped `(n_steps, n_dims)` (one row per pose or latent point). Inputs
//! that are not float64 arrays (lists, integer arrays, …) go through `numpy.asarray(x,
//! dtype=float64)`; complex arrays, arrays of another rank and objects numpy cannot convert
//! are a `ValueError` naming the argument. Outputs are fresh C-ordered arrays.

use latent_dmp::data::DataError;
use latent_dmp::pipeline::{PipelineError, TaskValue};
use nalgebra::DMatrix;
use numpy::ndarray::{Array1, Array2, ArrayView2};
use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A library error as a Python exception carrying its message: `OSError` (or
/// `FileNotFoundError`) for input/output failures, `ValueError` for everything else.
pub fn py_err(e: PipelineError) -> PyErr {
    let msg = e.to_string();
    let io = match &e {
        PipelineError::Io { source, .. } => Some(source.kind()),
        PipelineError::Data(DataError::Io { source, .. }) => Some(source.kind()),
        _ => None,
    };
    match io {
        Some(std::io::ErrorKind::NotFound) => PyFileNotFoundError::new_err(msg),
        Some(_) => PyOSError::new_err(msg),
        None => PyValueError::new_err(msg),
    }
}

/// A size or count given as a Python int (`latent_dim=`, `n=`, `basis=`, …): the value if it
/// is ≥ 0 (and fits the target type), else a `ValueError` naming the parameter, where PyO3's
/// own conversion to an unsigned type would raise an `OverflowError` without a name.
pub fn unsigned<T: TryFrom<i64>>(value: i64, name: &str) -> PyResult<T> {
    T::try_from(value).map_err(|_| {
        value_error(format!(
            "invalid {name} = {value}: expected a whole number ≥ 0"
        ))
    })
}

/// [`unsigned`] of an optional size.
pub fn unsigned_opt<T: TryFrom<i64>>(value: Option<i64>, name: &str) -> PyResult<Option<T>> {
    value.map(|v| unsigned(v, name)).transpose()
}

/// `ValueError(msg)`.
pub fn value_error(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

fn view_to_matrix(a: ArrayView2<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[[i, j]])
}

/// `numpy.asarray(obj, dtype=numpy.float64)`; numpy's refusal becomes a `ValueError`
/// "`what`: `expected`: numpy's message".
fn asarray_f64<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    expected: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    np.call_method("asarray", (obj,), Some(&kwargs))
        .map_err(|e| value_error(format!("{what}: {expected}: {}", e.value(py))))
}

/// A 2-D float64 array (or anything `numpy.asarray` turns into one) as a matrix; `what`
/// names the argument in errors.
pub fn to_matrix(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<DMatrix<f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, f64>>() {
        return Ok(view_to_matrix(a.as_array()));
    }
    if let Ok(kind) = obj
        .getattr("dtype")
        .and_then(|d| d.getattr("kind"))
        .and_then(|k| k.extract::<String>())
        && kind == "c"
    {
        return Err(value_error(format!(
            "{what}: expected real numbers, found a complex array"
        )));
    }
    let arr = asarray_f64(
        obj,
        what,
        "expected a 2-D array of numbers (n_steps, n_dims)",
    )?;
    match arr.extract::<PyReadonlyArray2<'_, f64>>() {
        Ok(a) => Ok(view_to_matrix(a.as_array())),
        Err(_) => {
            let shape: Vec<usize> = arr
                .getattr("shape")
                .and_then(|s| s.extract())
                .unwrap_or_default();
            Err(value_error(format!(
                "{what}: expected a 2-D array (n_steps, n_dims), found shape {shape:?}"
            )))
        }
    }
}

/// A 1-D vector of numbers (list, tuple or array) as a `Vec`; `what` names it in errors.
pub fn to_vector(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(v) = obj.extract::<Vec<f64>>() {
        return Ok(v);
    }
    let arr = asarray_f64(obj, what, "expected numbers")?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if ndim != 1 {
        return Err(value_error(format!(
            "{what}: expected a 1-D vector of numbers, found a {ndim}-D array"
        )));
    }
    arr.call_method0("tolist")?.extract()
}

/// A task value: a number, or a 1-D sequence of numbers for a vector task.
pub fn to_task_value(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<TaskValue> {
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(TaskValue::from(v));
    }
    TaskValue::new(to_vector(obj, what)?).map_err(py_err)
}

/// One task value per demonstration: a sequence of numbers (one-dimensional task), or of
/// vectors / a 2-D array with one row per demonstration (vector task).
pub fn to_task_values(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<TaskValue>> {
    if let Ok(v) = obj.extract::<Vec<f64>>() {
        return Ok(v.into_iter().map(TaskValue::from).collect());
    }
    if let Ok(v) = obj.extract::<Vec<Vec<f64>>>() {
        return Ok(v.into_iter().map(TaskValue::from).collect());
    }
    let arr = asarray_f64(
        obj,
        what,
        "expected one number or one vector per demonstration",
    )?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    let list = arr.call_method0("tolist")?;
    match ndim {
        1 => Ok(list
            .extract::<Vec<f64>>()?
            .into_iter()
            .map(TaskValue::from)
            .collect()),
        2 => Ok(list
            .extract::<Vec<Vec<f64>>>()?
            .into_iter()
            .map(TaskValue::from)
            .collect()),
        _ => Err(value_error(format!(
            "{what}: expected one number or one vector per demonstration, found a {ndim}-D array"
        ))),
    }
}

/// A task value as Python: a float for a one-dimensional task, a list for a vector.
pub fn task_value_to_py<'py>(py: Python<'py>, v: &TaskValue) -> PyResult<Bound<'py, PyAny>> {
    match v.scalar() {
        Some(x) => Ok(x.into_pyobject(py)?.into_any()),
        None => Ok(v.as_slice().to_vec().into_pyobject(py)?.into_any()),
    }
}

/// A matrix as a new C-ordered `(rows, cols)` float64 array.
pub fn to_numpy<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_owned_array(
        py,
        Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]),
    )
}

/// A vector as a new 1-D float64 array.
pub fn vec_to_numpy<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_owned_array(py, Array1::from(v.to_vec()))
}
