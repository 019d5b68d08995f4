//! `latent_dmp.Demonstrations` and the readers: motion capture segments and joint-trajectory
//! files loaded exactly as `latent-dmp fit` loads them.

use crate::convert::{py_err, to_matrix, to_numpy, unsigned, unsigned_opt, value_error};
use latent_dmp::data::FrameWindow;
use latent_dmp::data::punches::Hand;
use latent_dmp::data::trajectory::{read_trajectory_csv, read_trajectory_npy};
use latent_dmp::pipeline::{self, DemoSource, LoadOptions};
use numpy::ndarray::Array3;
use numpy::{PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyList, PySlice};
use std::path::PathBuf;

/// Demonstrations loaded by a reader: a sequence of float64 arrays ``(n_steps, n_dims)``
/// that also keeps the body (skeleton or BVH hierarchy), the channel names and the recorded
/// durations, so that :func:`fit` gives the same model as ``latent-dmp fit`` on the same
/// files.
///
/// ``len(demos)`` is the number of demonstrations. Indexing with an int returns a copy of
/// one demonstration; a slice (``demos[0:2]``, ``demos[::-1]``) returns a
/// :class:`Demonstrations` of those, with the body and task values kept (an empty slice
/// is a ``ValueError``). Iterating, or ``list(demos)``, gives plain arrays (a fit of plain
/// arrays has no body and no hand-height task parameter). :meth:`stack` (and
/// ``numpy.asarray(demos)``, through ``__array__``) gives one 3-D array
/// ``(n_demos, n_steps, n_dims)`` when every demonstration has the same length, and is a
/// ``ValueError`` naming the lengths otherwise.
///
/// Example::
///
///     demos, names = latent_dmp.read_amc("data/cmu/13.asf", "data/cmu/13_17.amc",
///                                        [(2578, 2647), (348, 405)], frames=33)
///     len(demos), demos[0].shape      # (2, (33, 59))
///     demos[:1], demos.stack().shape  # (Demonstrations(n=1, …), (2, 33, 59))
#[pyclass(module = "latent_dmp", name = "Demonstrations", frozen)]
pub struct PyDemonstrations {
    pub inner: pipeline::Demonstrations,
    pub inputs: Vec<String>,
}

#[pymethods]
impl PyDemonstrations {
    fn __len__(&self) -> usize {
        self.inner.seqs.n_seq()
    }

    fn __getitem__<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.seqs.n_seq() as isize;
        if let Ok(slice) = index.cast::<PySlice>() {
            let s = slice.indices(n)?;
            let picked: Vec<usize> = (0..s.slicelength as isize)
                .map(|k| (s.start + k * s.step) as usize)
                .collect();
            let inner = self.inner.select(&picked).map_err(py_err)?;
            let inputs = self
                .inputs
                .iter()
                .map(|i| format!("{i}, demonstrations {picked:?}"))
                .collect();
            return Ok(Bound::new(py, PyDemonstrations { inner, inputs })?.into_any());
        }
        let index: isize = index.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "Demonstrations indices are ints or slices, not {}",
                index
                    .get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?;
        let i = if index < 0 { index + n } else { index };
        if !(0..n).contains(&i) {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "demonstration {index} does not exist; there are {n}"
            )));
        }
        Ok(to_numpy(py, &self.inner.seqs.sequence(i as usize)).into_any())
    }

    /// The demonstrations as one float64 array ``(n_demos, n_steps, n_dims)``; they must
    /// have one length (else a ``ValueError`` naming the lengths: read them with
    /// ``frames=T`` to resample).
    ///
    /// Example::
    ///
    ///     y = demos.stack()     # (3, 33, 59)
    fn stack<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let seqs = &self.inner.seqs;
        let Some(t) = seqs.equal_length() else {
            return Err(value_error(format!(
                "the demonstrations have different lengths {:?}: a 3-D stack needs one length \
                 (read them with frames=T to resample)",
                seqs.lengths()
            )));
        };
        let (n, d) = (seqs.n_seq(), seqs.dim());
        let y = seqs.y();
        let a = Array3::from_shape_fn((n, t, d), |(s, i, j)| y[(s * t + i, j)]);
        Ok(PyArray3::from_owned_array(py, a))
    }

    /// ``numpy.asarray(demos)``: :meth:`stack`, converted to ``dtype`` when given. Always a
    /// new array, so ``copy=False`` is a ``ValueError``.
    #[pyo3(signature = (dtype=None, copy=None))]
    fn __array__<'py>(
        &self,
        py: Python<'py>,
        dtype: Option<&Bound<'py, PyAny>>,
        copy: Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if copy == Some(false) {
            return Err(value_error(
                "Demonstrations hold their poses outside numpy: converting them always copies",
            ));
        }
        let a = self.stack(py)?.into_any();
        match dtype {
            Some(dt) => a.call_method1("astype", (dt,)),
            None => Ok(a),
        }
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let list = PyList::new(
            py,
            (0..self.inner.seqs.n_seq()).map(|s| to_numpy(py, &self.inner.seqs.sequence(s))),
        )?;
        list.try_iter().map(Bound::into_any)
    }

    fn __repr__(&self) -> String {
        format!(
            "Demonstrations(n={}, lengths={:?}, n_dims={}, body='{}')",
            self.inner.seqs.n_seq(),
            self.inner.seqs.lengths(),
            self.inner.seqs.dim(),
            self.inner.body.kind()
        )
    }

    /// Names of the pose channels (one per column).
    #[getter]
    fn channel_names(&self) -> Vec<String> {
        self.inner.channel_names.clone()
    }

    /// Label of every demonstration (file name and segment).
    #[getter]
    fn labels(&self) -> Vec<String> {
        self.inner.demos.iter().map(|d| d.label.clone()).collect()
    }

    /// Recorded duration of every demonstration, seconds.
    #[getter]
    fn durations(&self) -> Vec<f64> {
        self.inner.demos.iter().map(|d| d.duration).collect()
    }

    /// Kind of body: ``"asf"``, ``"bvh"`` or ``"none"``.
    #[getter]
    fn body(&self) -> &'static str {
        self.inner.body.kind()
    }
}

fn parse_hand(hand: &str) -> PyResult<Hand> {
    hand.parse().map_err(value_error)
}

/// Segments as `(start, end)` pairs or `"start:end"` strings.
fn parse_segments(segments: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<FrameWindow>> {
    let Some(segments) = segments else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for item in segments.try_iter()? {
        let item = item?;
        if let Ok(s) = item.extract::<String>() {
            out.push(s.parse::<FrameWindow>().map_err(value_error)?);
            continue;
        }
        let (a, b) = {
            let (a, b): (i64, i64) = item.extract().map_err(|_| {
                value_error(format!(
                    "invalid segment {item}: expected a pair (start, end) of frame numbers"
                ))
            })?;
            if a < 0 || b < 0 {
                return Err(value_error(format!(
                    "invalid segment ({a}, {b}): frame numbers are not negative"
                )));
            }
            (a as usize, b as usize)
        };
        out.push(FrameWindow::new(a, b).map_err(|e| py_err(e.into()))?);
    }
    Ok(out)
}

fn load(
    py: Python<'_>,
    src: DemoSource,
    (opts, hand): (LoadOptions, Hand),
    inputs: String,
) -> PyResult<(PyDemonstrations, Vec<String>)> {
    let mut d = py
        .detach(|| pipeline::load_demonstrations(&src, &opts, None))
        .map_err(py_err)?;
    // the hand is the peak-wrist-height task function's
    d.task_function = d.task_function.map(|f| f.for_hand(hand));
    let names = d.channel_names.clone();
    Ok((
        PyDemonstrations {
            inner: d,
            inputs: vec![inputs],
        },
        names,
    ))
}

fn options(
    every: usize,
    frames: Option<usize>,
    fps: Option<f64>,
    hand: &str,
) -> PyResult<(LoadOptions, Hand)> {
    Ok((LoadOptions { every, frames, fps }, parse_hand(hand)?))
}

/// Segments of an ASF/AMC recording as demonstrations, as ``latent-dmp fit --asf --amc``
/// reads them.
///
/// ``segments``: frame windows ``(start, end)`` (inclusive AMC frame numbers; or
/// ``"start:end"`` strings); none: the whole recording. Every ``every``-th frame is kept;
/// ``frames`` resamples every demonstration to that many poses (not-a-knot spline); ``fps``
/// is the recording's rate (default 120); ``hand`` the punching hand whose peak height is the
/// task parameter.
///
/// Returns ``(demos, channel_names)``; ``demos`` is a :class:`Demonstrations`.
///
/// Example::
///
///     demos, names = latent_dmp.read_amc("data/cmu/13.asf", "data/cmu/13_17.amc",
///         [(2578, 2647), (348, 405), (3905, 3970)], frames=33)
///     model = latent_dmp.fit(demos)
#[pyfunction]
#[pyo3(signature = (asf, amc, segments=None, every=2, frames=None, fps=None, hand="L"))]
#[allow(clippy::too_many_arguments)]
pub fn read_amc(
    py: Python<'_>,
    asf: PathBuf,
    amc: PathBuf,
    segments: Option<&Bound<'_, PyAny>>,
    every: i64,
    frames: Option<i64>,
    fps: Option<f64>,
    hand: &str,
) -> PyResult<(PyDemonstrations, Vec<String>)> {
    let (every, frames) = (unsigned(every, "every")?, unsigned_opt(frames, "frames")?);
    let segments = parse_segments(segments)?;
    let inputs = format!(
        "latent_dmp.read_amc({}, {}, {} segments, every={every}, frames={frames:?})",
        asf.display(),
        amc.display(),
        segments.len()
    );
    let src = DemoSource::Amc {
        asf: Some(asf),
        amc,
        segments,
    };
    load(py, src, options(every, frames, fps, hand)?, inputs)
}

/// Segments of a BVH recording as demonstrations (frames numbered from 1), as
/// ``latent-dmp fit --bvh`` reads them: every rotation channel in radians, unwrapped along
/// each segment. Arguments as :func:`read_amc` (the frame rate is the file's).
///
/// Example::
///
///     demos, names = latent_dmp.read_bvh("walk.bvh", [(10, 80), (120, 190)], frames=33)
#[pyfunction]
#[pyo3(signature = (path, segments=None, every=2, frames=None, hand="L"))]
pub fn read_bvh(
    py: Python<'_>,
    path: PathBuf,
    segments: Option<&Bound<'_, PyAny>>,
    every: i64,
    frames: Option<i64>,
    hand: &str,
) -> PyResult<(PyDemonstrations, Vec<String>)> {
    let (every, frames) = (unsigned(every, "every")?, unsigned_opt(frames, "frames")?);
    let segments = parse_segments(segments)?;
    let inputs = format!(
        "latent_dmp.read_bvh({}, {} segments, every={every}, frames={frames:?})",
        path.display(),
        segments.len()
    );
    let src = DemoSource::Bvh {
        bvh: path,
        segments,
    };
    load(py, src, options(every, frames, None, hand)?, inputs)
}

/// An array with its column names, if any.
type NamedArray<'py> = (Bound<'py, PyArray2<f64>>, Option<Vec<String>>);

/// A joint trajectory from a CSV file (one row per pose, optional header row of channel
/// names), as ``latent-dmp fit --demo`` reads it. Returns ``(array, names or None)``.
///
/// Example::
///
///     y, names = latent_dmp.read_csv("demo.csv")
#[pyfunction]
pub fn read_csv(py: Python<'_>, path: PathBuf) -> PyResult<NamedArray<'_>> {
    let t = read_trajectory_csv(&path).map_err(|e| py_err(e.into()))?;
    Ok((to_numpy(py, &t.data), t.names))
}

/// A joint trajectory from a 2-D float NPY file, as ``latent-dmp fit --demo`` reads it.
///
/// Example::
///
///     y = latent_dmp.read_npy("demo.npy")
#[pyfunction]
pub fn read_npy(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let y = read_trajectory_npy(&path).map_err(|e| py_err(e.into()))?;
    Ok(to_numpy(py, &y))
}

/// Demonstrations from a Python argument: a [`PyDemonstrations`] as loaded, or a sequence of
/// 2-D arrays (plain trajectories, resampled to `frames` when given). Returns the
/// demonstrations and their provenance.
pub fn demonstrations_of(
    demos: &Bound<'_, PyAny>,
    frames: Option<usize>,
    like: Option<&latent_dmp::pipeline::LatentDmpModel>,
) -> PyResult<(pipeline::Demonstrations, Vec<String>)> {
    if let Ok(d) = demos.cast::<PyDemonstrations>() {
        let d = d.get();
        let inner = match frames {
            Some(t) => d.inner.clone().resampled(t).map_err(py_err)?,
            None => d.inner.clone(),
        };
        return Ok((inner, d.inputs.clone()));
    }
    if demos.is_instance_of::<pyo3::types::PyString>() {
        return Err(value_error(
            "demonstrations: expected a list of 2-D arrays (n_steps, n_dims), found a string",
        ));
    }
    // One array for all demonstrations: its axes are a guess (demonstrations × steps ×
    // channels, or steps × channels of one demonstration), so it is refused, not iterated.
    if let Ok(shape) = demos
        .getattr("shape")
        .and_then(|s| s.extract::<Vec<usize>>())
        && !demos.is_instance_of::<PyList>()
    {
        let hint = match shape.len() {
            2 => "; for one demonstration give [array]",
            3 => {
                "; for one demonstration per first index give list(array) (axes: demonstration, \
                 step, channel)"
            }
            _ => "",
        };
        return Err(value_error(format!(
            "demonstrations: expected a list of 2-D arrays (n_steps, n_dims), found one \
             {}-D array of shape ({}){hint}",
            shape.len(),
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let iter = demos.try_iter().map_err(|_| {
        value_error(format!(
            "demonstrations: expected a list of 2-D arrays (n_steps, n_dims), found {}",
            demos
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    let mut arrays = Vec::new();
    for (s, item) in iter.enumerate() {
        arrays.push(to_matrix(&item?, &format!("demonstration {s}"))?);
    }
    let opts = LoadOptions {
        frames,
        ..LoadOptions::default()
    };
    let inputs = vec![format!("{} arrays from Python", arrays.len())];
    let d = pipeline::Demonstrations::from_arrays(arrays, None, &opts, like).map_err(py_err)?;
    Ok((d, inputs))
}
