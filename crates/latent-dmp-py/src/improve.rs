//! `Model.improve`: policy improvement of a model's latent DMP
//! ([`latent_dmp::pipeline::improve`]) with a preset cost (by name, the library's
//! [`preset`], as `latent-dmp improve`) or a Python callable.
//!
//! A preset runs with the GIL released, its rollouts in parallel. A callable runs on the
//! calling thread with the GIL held, the rollouts of each update in order
//! ([`Cost::parallel`] is `false`), so that the learning curve is deterministic whatever the
//! callable does. After every update the observer checks for signals (Ctrl-C raises
//! `KeyboardInterrupt`) and shows progress, as fits do ([`FitObserver`]).
//!
//! The callable's rollout dict holds `"variance"`, the latent model's predictive variance
//! along the latent trajectory ([`Rollout::predictive_variance`], computed for every
//! rollout), or `None` for models without one.
//!
//! An exception raised by the callable propagates as itself; a result that is not a number
//! (or a tuple `(cost, task_error)`) is a `TypeError`, a non-finite cost a `ValueError`,
//! each naming the update and the rollout. The model is never changed: the improved model
//! is a new one.

use crate::convert::{py_err, to_numpy, to_vector, value_error, vec_to_numpy};
use crate::progress::FitObserver;
use latent_dmp::optim::{Iteration, Observer as _};
use latent_dmp::pipeline::coupling::AnyTaskMap;
use latent_dmp::pipeline::improve::preset::{TaskSpec, preset, rollout_task_points, task_map};
use latent_dmp::pipeline::improve::{
    Cost, CostFailure, CovarianceUpdate, CurvePoint, ExplorationScale, Improve, ImproveError,
    Improvement, Observer, PiBb, Rollout, Selection, improve,
};
use latent_dmp::pipeline::{LatentDmpModel, Request};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A callable's result of another type than a number.
#[derive(Debug)]
struct WrongType(String);

impl std::fmt::Display for WrongType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the cost returned {}", self.0)
    }
}

impl std::error::Error for WrongType {}

/// A Python callable as a [`Cost`] (module docs).
struct PyCost {
    f: Py<PyAny>,
    map: Option<AnyTaskMap>,
}

impl Cost for PyCost {
    fn cost(&self, r: &Rollout<'_>) -> Result<f64, CostFailure> {
        Ok(self.cost_and_error(r)?.0)
    }

    /// The callable's task error comes with its cost, from one call
    /// ([`Cost::cost_and_error`]); asked alone, none.
    fn task_error(&self, _: &Rollout<'_>) -> Option<f64> {
        None
    }

    fn cost_and_error(&self, r: &Rollout<'_>) -> Result<(f64, Option<f64>), CostFailure> {
        Python::attach(|py| -> Result<(f64, Option<f64>), CostFailure> {
            let d = PyDict::new(py);
            d.set_item("times", vec_to_numpy(py, r.times))?;
            d.set_item("latent", to_numpy(py, r.latent))?;
            d.set_item("joints", to_numpy(py, r.joints))?;
            d.set_item("joint_acc", to_numpy(py, r.joint_acc))?;
            d.set_item("params", vec_to_numpy(py, r.params))?;
            if let Some(m) = &self.map {
                d.set_item("task_points", to_numpy(py, &rollout_task_points(m, r)?))?;
            }
            match r.predictive_variance()? {
                Some(v) => d.set_item("variance", vec_to_numpy(py, v.as_slice()))?,
                None => d.set_item("variance", py.None())?,
            }
            let out = self.f.bind(py).call1((d,))?;
            let (c, e) = if let Ok(c) = out.extract::<f64>() {
                (c, None)
            } else if let Ok((c, e)) = out.extract::<(f64, Option<f64>)>() {
                (c, e)
            } else {
                return Err(Box::new(WrongType(out.get_type().name()?.to_string())));
            };
            Ok((c, e))
        })
    }

    fn describe(&self) -> String {
        "user-supplied cost (Python)".into()
    }

    fn parallel(&self) -> bool {
        false
    }
}

/// The fit observer after every update.
struct UpdateObserver<'a> {
    inner: &'a mut FitObserver,
    updates: usize,
}

impl Observer for UpdateObserver<'_> {
    fn on_update(&mut self, c: &CurvePoint) -> bool {
        self.inner.iteration(&Iteration {
            iteration: c.update,
            max_iterations: self.updates,
            objective: c.cost,
        });
        !self.inner.stop_requested()
    }
}

/// An improvement error as a Python exception (module docs).
fn improve_error(e: ImproveError) -> PyErr {
    match e {
        ImproveError::Cost {
            update,
            rollout,
            source,
        } => {
            let source = match source.downcast::<PyErr>() {
                Ok(e) => return *e,
                Err(s) => s,
            };
            let at = rollout.map_or("the mean".to_string(), |r| format!("rollout {r}"));
            match source.downcast::<WrongType>() {
                Ok(w) => PyTypeError::new_err(format!(
                    "the cost of {at} in update {update} returned {}: expected a float (or a \
                     tuple (cost, task_error))",
                    w.0
                )),
                Err(s) => value_error(format!("the cost of {at} in update {update} failed: {s}")),
            }
        }
        ImproveError::Pipeline(p) => py_err(p),
        e => value_error(e.to_string()),
    }
}

/// Three coordinates.
fn triple(v: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<[f64; 3]>> {
    let Some(v) = v else { return Ok(None) };
    match to_vector(v, what)?.as_slice() {
        [x, y, z] => Ok(Some([*x, *y, *z])),
        other => Err(value_error(format!(
            "{what}: expected three coordinates x, y, z (metres), found {}",
            other.len()
        ))),
    }
}

/// The options of `Model.improve` (converted).
pub struct ImproveArgs<'a, 'py> {
    pub cost: &'a Bound<'py, PyAny>,
    pub via: Option<&'a Bound<'py, PyAny>>,
    pub at: Option<f64>,
    pub point: Option<String>,
    pub target: Option<&'a Bound<'py, PyAny>>,
    pub margin: Option<f64>,
    pub params: Option<String>,
    pub variance_weight: Option<f64>,
    pub base: usize,
    pub rollouts_per_update: usize,
    pub updates: usize,
    pub exploration: f64,
    pub exploration_scale: &'a str,
    pub eliteness: f64,
    pub decay: f64,
    pub seed: u64,
    pub progress: Option<&'a Bound<'py, PyAny>>,
}

/// Run `Model.improve`: the improved model (a new one) and the improvement.
pub fn run(
    py: Python<'_>,
    model: &LatentDmpModel,
    a: &ImproveArgs<'_, '_>,
) -> PyResult<(LatentDmpModel, Improvement)> {
    let mut opts = Improve {
        pibb: PiBb {
            rollouts_per_update: a.rollouts_per_update,
            updates: a.updates,
            eliteness: a.eliteness,
            covariance: CovarianceUpdate::Decay { factor: a.decay },
        },
        exploration: a.exploration,
        scale: match a.exploration_scale {
            "extent" => ExplorationScale::Extent,
            "weight-rms" => ExplorationScale::WeightRms,
            other => {
                return Err(value_error(format!(
                    "invalid exploration_scale = {other:?}: expected \"extent\" or \"weight-rms\""
                )));
            }
        },
        seed: a.seed,
        ..Improve::default()
    };
    opts.pibb.validate().map_err(improve_error)?;
    if a.base >= model.demos.len() {
        return Err(value_error(format!(
            "invalid base = {}: the model has demonstrations 0..{}",
            a.base,
            model.demos.len()
        )));
    }
    let request = Request::interpolate(a.base, a.base, 0.0);
    let mut observer = FitObserver::new(py, a.progress)?.labelled(("improve", "updates", "cost"));
    let result = if let Ok(name) = a.cost.extract::<String>() {
        let spec = TaskSpec {
            task: name,
            via: triple(a.via, "via")?,
            at: a.at,
            point: a.point.clone(),
            target: triple(a.target, "target")?,
            margin: a.margin,
            params: a.params.clone(),
            variance_weight: a.variance_weight,
        };
        let p = preset(model, &spec).map_err(improve_error)?;
        opts.selection = p.selection.clone();
        let mut obs = UpdateObserver {
            inner: &mut observer,
            updates: a.updates,
        };
        py.detach(|| improve(model, &request, &*p.cost, p.task, &opts, &mut obs))
    } else if a.cost.is_callable() {
        if a.via.is_some()
            || a.at.is_some()
            || a.target.is_some()
            || a.margin.is_some()
            || a.variance_weight.is_some()
        {
            return Err(value_error(
                "via=, at=, target=, margin= and variance_weight= are options of the preset \
                 costs (\"via-point\", \"punch-target\"), not of a callable (it receives \
                 rollout[\"variance\"] itself)",
            ));
        }
        opts.selection = match &a.params {
            Some(p) => p.parse::<Selection>().map_err(improve_error)?,
            None => Selection::default(),
        };
        let map = match &a.point {
            Some(p) => Some(task_map(model, Some(p)).map_err(improve_error)?),
            None => task_map(model, None).ok(),
        };
        let cost = PyCost {
            f: a.cost.clone().unbind(),
            map,
        };
        let mut obs = UpdateObserver {
            inner: &mut observer,
            updates: a.updates,
        };
        improve(model, &request, &cost, "user", &opts, &mut obs)
    } else {
        return Err(PyTypeError::new_err(format!(
            "cost: expected a callable cost(rollout) -> float or a preset name (\"via-point\", \
             \"punch-target\"), found {}",
            a.cost.get_type().name()?
        )));
    };
    // An interrupt (or an exception of the progress callable) wins over the result.
    observer.finish(py)?;
    let imp = result.map_err(improve_error)?;
    let mut improved = model.clone();
    improved
        .apply_improvement(imp.clone())
        .map_err(improve_error)?;
    Ok((improved, imp))
}

/// The task points `(n, 3)` of poses.
pub fn task_points(
    model: &LatentDmpModel,
    poses: &nalgebra::DMatrix<f64>,
    point: Option<&str>,
) -> PyResult<nalgebra::DMatrix<f64>> {
    latent_dmp::pipeline::improve::preset::task_points(model, point, poses).map_err(improve_error)
}
