//! Python bindings of latent-dmp: the extension module `latent_dmp._latent_dmp`, re-exported
//! by the `latent_dmp` package (`python/latent_dmp/__init__.py`, typed by its `.pyi` stub).
//!
//! The layer is thin: every number comes from `latent_dmp::pipeline`, called exactly as the
//! `latent-dmp` command calls it, so a Python fit with the same data and seed equals the
//! command's model and generation equals `latent-dmp generate` (tested bitwise by the pytest
//! suite). Arrays are numpy float64 `(n_steps, n_dims)` (module `convert`); library errors become
//! `ValueError` or `OSError` with the library's message; fits, projections and evaluations
//! release the GIL.

use latent_dmp::pipeline::{FitOptions, FitPlan, LatentDmpModel, TaskFunction};
use pyo3::prelude::*;
use std::path::PathBuf;

mod convert;
mod demos;
mod improve;
mod model;
mod obstacles;
mod progress;
mod stepper;

use convert::{py_err, unsigned, unsigned_opt, value_error};
use demos::{PyDemonstrations, demonstrations_of};
use model::PyModel;
use progress::FitObserver;

/// Fit a latent DMP model to demonstrations, as ``latent-dmp fit`` does.
///
/// ``demos``: a list of float64 arrays ``(n_steps, n_dims)`` (lists and other dtypes are
/// converted), or the :class:`Demonstrations` of a reader (which keep the skeleton, so the
/// model can write AMC/BVH and knows the hand height). ``method``: ``joint``, ``pca``,
/// ``gtm``, ``ukr``, ``gplvm``, ``gplvm-back``, ``gpdm``, ``ss-gplvm``; ``init``: ``lines``,
/// ``random``, ``pca``, ``isomap``, ``lle``, ``le``; ``iterations``: optimiser iterations;
/// ``sigma2`` and ``template`` (``line``, ``arc-shallow``, ``arc-deep``, ``s-curve``): the
/// simple sequence prior; ``frames``: resample every demonstration to that many poses
/// (not-a-knot spline; the ss-gplvm needs equal lengths); ``task_values``: one task
/// parameter per demonstration, a number or a vector (a list, or a 2-D array with one row
/// per demonstration; replaces the measured hand height); ``task_function``: compute it
/// instead by a named function (``"peak-wrist-height"``, ``"lwr-final-flange"``: the KUKA
/// LWR 4+ flange position at the last pose of 7 joint angles); ``inducing``: a sparse
/// fit with that many inducing points; ``sequence_prior``: ``translation`` (the paper's) or
/// ``task-aligned`` (the SS-GPLVM's translations on a line in the task values, given or
/// measured); ``derivatives`` (``gradient2``, ``central``, ``spline``, ``fd7``, ``sg7-3``, …)
/// and ``basis``: the DMP's derivative estimator and number of basis functions (defaults
/// ``gradient2`` and 20, as ``latent-dmp fit``); ``formulation``: the DMP's transformation
/// system, ``"table-i"`` (the paper's, default) or ``"hoffmann"`` (Hoffmann et al. 2009:
/// the forcing term not scaled by the start–goal gap, invariant under affine maps of the
/// latent space), recorded in the model; ``register``: register the demonstrations
/// in time before the fit (``"none"``, the default and the paper's; ``"extension"``: full
/// extension of the punching hand at the mean time; ``"peak-speed"``: peak joint speed at the
/// mean time); ``seed`` fixes every random choice. Sizes and counts are ints ≥ 0 (a
/// negative one is a ``ValueError`` naming it).
///
/// The GIL is released while fitting. Between optimiser iterations the fit checks for
/// signals: Ctrl-C stops it, raising ``KeyboardInterrupt`` (no model is returned).
/// ``progress``: ``None`` (the default) draws a bar on ``sys.stderr`` when it is a terminal,
/// ``False`` nothing, ``True`` the bar always; a callable is called after every iteration
/// as ``progress(iteration, max_iterations, objective)`` (an exception it raises stops the
/// fit and propagates). A full GP fit (``gplvm``, ``ss-gplvm``) of 1000 poses or more
/// warns (``UserWarning``) that ``inducing=`` (the sparse approximation) is much faster.
///
/// Example::
///
///     import numpy as np, latent_dmp
///     t = np.linspace(0, 1, 20)[:, None]
///     demos = [np.hstack([np.sin(a * t), np.cos(a * t), a * t]) for a in (1.0, 1.5, 2.0)]
///     model = latent_dmp.fit(demos, iterations=50, seed=0)
#[pyfunction]
#[pyo3(signature = (demos, *, method="ss-gplvm", init="lines", latent_dim=2, iterations=500, sigma2=1e-3, frames=None, task_values=None, seed=0, template="line", inducing=None, task_function=None, sequence_prior="translation", derivatives=None, basis=None, formulation="table-i", register="none", progress=None))]
#[allow(clippy::too_many_arguments)]
fn fit(
    py: Python<'_>,
    demos: &Bound<'_, PyAny>,
    method: &str,
    init: &str,
    latent_dim: i64,
    iterations: i64,
    sigma2: f64,
    frames: Option<i64>,
    task_values: Option<&Bound<'_, PyAny>>,
    seed: i64,
    template: &str,
    inducing: Option<i64>,
    task_function: Option<&str>,
    sequence_prior: &str,
    derivatives: Option<&str>,
    basis: Option<i64>,
    formulation: &str,
    register: &str,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyModel> {
    let latent_dim: usize = unsigned(latent_dim, "latent_dim")?;
    let iterations: usize = unsigned(iterations, "iterations")?;
    let frames: Option<usize> = unsigned_opt(frames, "frames")?;
    let seed: u64 = unsigned(seed, "seed")?;
    let inducing: Option<usize> = unsigned_opt(inducing, "inducing")?;
    let basis: Option<usize> = unsigned_opt(basis, "basis")?;
    let FitPlan {
        spec,
        dmp,
        registration,
    } = FitOptions {
        method,
        init,
        latent_dim,
        max_iterations: iterations,
        sigma2,
        template,
        sequence_prior,
        inducing,
        derivatives,
        basis,
        formulation,
        register,
        seed,
    }
    .resolve()
    .map_err(py_err)?;
    let (mut d, inputs) = demonstrations_of(demos, frames, None)?;
    match (task_values, task_function) {
        (Some(_), Some(_)) => {
            return Err(value_error("give task_values= or task_function=, not both"));
        }
        (Some(v), None) => {
            let values = convert::to_task_values(v, "task_values")?;
            d = d.with_task_values(values).map_err(py_err)?;
        }
        (None, Some(f)) => {
            // the peak wrist height of the hand the demonstrations were read with
            let f: TaskFunction = f.parse().map_err(value_error)?;
            let hand = d.task_hand();
            d = d.with_task_function(f.for_hand(hand)).map_err(py_err)?;
        }
        (None, None) => {}
    }
    let d = d.registered(registration).map_err(py_err)?;
    if spec.suggests_sparse(d.seqs.n_points()) {
        let msg = format!(
            "a full GP of {} poses costs O(N³) per iteration; inducing=200 (the sparse \
             approximation) is much faster",
            d.seqs.n_points()
        );
        let msg = std::ffi::CString::new(msg).map_err(value_error_of)?;
        let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
        PyErr::warn(py, category.as_any(), &msg, 1)?;
    }
    let mut observer = FitObserver::new(py, progress)?;
    let fitted = py
        .detach(|| LatentDmpModel::fit_demonstrations(d, &spec, &dmp, inputs, Some(&mut observer)));
    // An interrupt (or an exception of the progress callable) wins over the fit's result.
    observer.finish(py)?;
    let inner = fitted.map_err(py_err)?;
    Ok(PyModel {
        inner: std::sync::Arc::new(inner),
    })
}

fn value_error_of(e: impl std::fmt::Display) -> PyErr {
    value_error(e.to_string())
}

/// Read a model file written by ``latent-dmp fit`` or :meth:`Model.save`.
///
/// Example::
///
///     model = latent_dmp.load("punches.json")
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyModel> {
    let text = std::fs::read_to_string(&path).map_err(|e| {
        let msg = format!("{}: cannot read: {e}", path.display());
        match e.kind() {
            std::io::ErrorKind::NotFound => pyo3::exceptions::PyFileNotFoundError::new_err(msg),
            _ => pyo3::exceptions::PyOSError::new_err(msg),
        }
    })?;
    let file = path.display().to_string();
    let inner = py
        .detach(|| LatentDmpModel::from_json(&text, &file))
        .map_err(py_err)?;
    Ok(PyModel {
        inner: std::sync::Arc::new(inner),
    })
}

/// The extension module.
#[pymodule]
fn _latent_dmp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    m.add_class::<PyDemonstrations>()?;
    m.add_class::<stepper::PyStepper>()?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(demos::read_amc, m)?)?;
    m.add_function(wrap_pyfunction!(demos::read_bvh, m)?)?;
    m.add_function(wrap_pyfunction!(demos::read_csv, m)?)?;
    m.add_function(wrap_pyfunction!(demos::read_npy, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
