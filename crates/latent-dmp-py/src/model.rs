//! `latent_dmp.Model`: a fitted latent DMP model ([`LatentDmpModel`]) and what it does.

use crate::convert::{
    py_err, task_value_to_py, to_matrix, to_numpy, to_task_value, to_task_values, to_vector,
    unsigned, unsigned_opt, value_error, vec_to_numpy,
};
use crate::demos::demonstrations_of;
use crate::obstacles::{acceleration_limit_kwarg, coupling_kwargs, speed_limit_kwarg};
use crate::stepper::PyStepper;
use latent_dmp::dmp::GoalSwitch;
use latent_dmp::latent::ProjectionOptions;
use latent_dmp::pipeline::adapt::{CouplingSummary, generate_avoiding_with};
use latent_dmp::pipeline::improve::preset::improved_generation;
use latent_dmp::pipeline::{
    self, Converted, EvaluateOptions, Generated, LatentDmpModel, MovementFormat, Request,
    RequestParts, TaskValue, convert, write_converted,
};
use latent_dmp::pipeline::{JointLimits, Stepper, StepperOptions};
use nalgebra::DMatrix;
use numpy::ndarray::Array3;
use numpy::{PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use std::path::PathBuf;
use std::sync::Arc;

/// A fitted latent DMP model: a latent model of the demonstrations' poses, a DMP learned on
/// the first demonstration's latent trajectory, every demonstration's latent start and goal,
/// and (where known) the task parameter of each.
///
/// Made by :func:`fit` or :func:`load`; pickles (as its JSON model file), so it crosses
/// process boundaries (multiprocessing, Ray, Dask).
///
/// Example::
///
///     model = latent_dmp.fit(demos, seed=0)
///     y = model.generate(between=(0, 2), at=0.5)     # (n, D)
#[pyclass(module = "latent_dmp", name = "Model", frozen)]
pub struct PyModel {
    pub inner: Arc<LatentDmpModel>,
}

fn index(v: i64, what: &str) -> PyResult<usize> {
    usize::try_from(v).map_err(|_| value_error(format!("{what} = {v}: expected an index ≥ 0")))
}

/// The keyword arguments of a request, converted; the rules are [`RequestParts`]'.
pub struct Parts<'a, 'py> {
    pub between: Option<(i64, i64)>,
    pub at: Option<&'a Bound<'py, PyAny>>,
    pub z0: Option<&'a Bound<'py, PyAny>>,
    pub goal: Option<&'a Bound<'py, PyAny>>,
    pub task: Option<&'a Bound<'py, PyAny>>,
    pub hand_height: Option<f64>,
    pub start_pose: Option<&'a Bound<'py, PyAny>>,
    pub goal_pose: Option<&'a Bound<'py, PyAny>>,
    pub duration: Option<f64>,
    pub tau: f64,
    pub extrapolate: bool,
}

impl Parts<'_, '_> {
    /// The library's request parts, and whether the result is one movement (`at` not a
    /// sequence).
    fn convert(&self) -> PyResult<(RequestParts, bool)> {
        let between = match self.between {
            Some((i, j)) => Some((index(i, "between[0]")?, index(j, "between[1]")?)),
            None => None,
        };
        let (at, single) = match self.at {
            None => (None, true),
            Some(at) => match at.extract::<f64>() {
                Ok(l) => (Some(vec![l]), true),
                Err(_) => (Some(to_vector(at, "at")?), false),
            },
        };
        let vector =
            |v: Option<&Bound<'_, PyAny>>, what: &str| v.map(|v| to_vector(v, what)).transpose();
        Ok((
            RequestParts {
                between,
                at,
                z0: vector(self.z0, "z0")?,
                goal: vector(self.goal, "goal")?,
                start_pose: vector(self.start_pose, "start_pose")?,
                goal_pose: vector(self.goal_pose, "goal_pose")?,
                task: self.task.map(|t| to_task_value(t, "task")).transpose()?,
                hand_height: self.hand_height,
                duration: self.duration,
                tau: Some(self.tau),
                extrapolate: self.extrapolate,
            },
            single,
        ))
    }
}

impl PyModel {
    /// The requests of `parts`, and whether the result is one movement (not a stack).
    fn requests(&self, parts: &Parts<'_, '_>) -> PyResult<(Vec<Request>, bool)> {
        let (parts, single) = parts.convert()?;
        Ok((parts.requests(&self.inner).map_err(py_err)?, single))
    }

    fn write_as(
        &self,
        path: PathBuf,
        poses: &Bound<'_, PyAny>,
        frame_time: Option<f64>,
        format: Option<MovementFormat>,
    ) -> PyResult<()> {
        let y = to_matrix(poses, "poses")?;
        let format = match format {
            Some(f) => f,
            None => MovementFormat::of_path(&path).map_err(py_err)?,
        };
        let frame_time = frame_time
            .unwrap_or_else(|| self.inner.demos[0].meta.duration / (y.nrows().max(2) - 1) as f64);
        let movement: Converted<'_> =
            convert(&self.inner, &y, frame_time, format).map_err(py_err)?;
        write_converted(&self.inner, &movement, &path).map_err(py_err)
    }
}

#[pymethods]
impl PyModel {
    /// Generate a new movement; returns float64 poses ``(n, D)``, or ``(len(at), n, D)`` when
    /// ``at`` is a sequence of λ.
    ///
    /// Give exactly one of:
    ///
    /// * ``at=λ`` (with ``between=(i, j)``, default the first and the last demonstration):
    ///   start, goal and duration interpolated between demonstrations ``i`` (λ = 0) and
    ///   ``j`` (λ = 1); ``at`` may be a sequence of λ;
    /// * a latent start (``z0=``, or ``start_pose=`` projected into the latent space) and a
    ///   latent goal (``goal=``, or ``goal_pose=``); ``duration=`` (seconds, before τ) sets
    ///   their duration, by default the first demonstration's;
    /// * ``task=h``: start, goal and duration from the task regression (for punches: the peak
    ///   wrist height above the shoulder, m); a sequence of numbers for a vector task;
    /// * ``hand_height=h``: ``task=h`` on a model whose task parameter is the punch's peak
    ///   wrist height (refused by any other model; the command line's ``--hand-height``).
    ///
    /// ``tau`` rescales time (the movement lasts T/τ; the sampled poses do not change), ``n``
    /// is the number of poses (default the training length), ``extrapolate`` allows λ
    /// outside [0, 1] and task values outside the demonstrated range (a value the model's
    /// movements do not reach is refused with the range they reach). The same rules, numbers
    /// and messages as ``latent-dmp generate``.
    ///
    /// On a model made by :meth:`improve` (or ``latent-dmp improve``) no request gives the
    /// improved movement, and any request uses the improved DMP; ``base=True`` gives the
    /// movement before the improvement (without a request: the improvement's base
    /// movement). ``info["movement"]`` says which: ``"improved"``, ``"base"`` or
    /// ``"plain"`` (a model without an improvement).
    ///
    /// A task request whose movement's measured task value misses the requested one by more
    /// than 1 cm warns (:class:`TaskMissWarning`), or raises :class:`TaskMissError` with
    /// ``strict=True``. With ``return_info=True`` the result is ``(poses, info)``: ``info`` a
    /// dict ``{"z0", "goal", "duration", "frame_time", "task_value", "requested_task",
    /// "task_error", "movement"}`` (``task_value``: the measured task value of the movement, ``None``
    /// for a model that does not measure its task), a list of such dicts for a sequence of λ.
    ///
    /// ``obstacles``: sphere obstacles, ``(x, y, z, r)`` tuples or an ``(n, 4)`` array in
    /// metres (``r = 0`` for a point), in the frame of the movements :meth:`write` exports
    /// for skeleton models (the skeleton as written, root translation included, Y up) and
    /// the robot base frame for LWR 4+ models (7 joint channels); ``scene``: a dict as a
    /// scene file (``{"obstacles": [{"centre": [x, y, z], "radius": r}], "avoidance":
    /// {"kind": "steering", "gamma": g, "beta": b}, "influence": m}``; ``obstacles`` add to
    /// its obstacles); ``point``: the task point they act on (a bone, e.g. ``"lwrist"``, or
    /// ``"flange"``; default the punching hand's wrist, or the flange). The movement is then
    /// stepped with the avoidance term pulled back to the latent DMP, as ``latent-dmp
    /// generate --obstacle``; ``info`` has ``"clearance"`` (m), ``"uncoupled_clearance"``,
    /// ``"goal_offset"`` (m between the coupled and the uncoupled end), ``"task_path"`` (the
    /// task point at every pose, ``(n, 3)``), ``"clear"``,
    /// ``"goal_reached"``, ``"task_reached"``, ``"acceleration_ratio"`` and
    /// ``"uncoupled_acceleration_ratio"`` (the largest over the channels of the peak
    /// acceleration over the demonstrated peak), ``"speed_scale"`` (the smallest slowing,
    /// 1 at the movement's own timing), ``"requested_duration"`` (``"duration"`` is the
    /// movement's: longer where the limits slow it, the whole path then sampled over it) and
    /// ``"problems"``. A movement that touches an
    /// obstacle or misses the goal or task warns (:class:`CouplingMissWarning`), or raises
    /// :class:`CouplingMissError` with ``strict=True``. Bad obstacles (a NaN or negative
    /// radius, one containing the start, a missing field of ``scene``) raise ``ValueError``
    /// naming the field. ``speed_limit`` and ``acceleration_limit``: the coupled movement's
    /// limits, ``"demonstrated"`` (the default of both: no channel faster, nor accelerating
    /// faster, than demonstrated; the path is followed more slowly where the obstacles would
    /// make it faster, by a slowing planned over the whole movement; the whole movement is
    /// then returned over the longer time it takes, ``info["duration"]`` against
    /// ``info["requested_duration"]``, and a warning says so), a factor on the
    /// demonstrated values, or ``"off"`` (``acceleration_limit="off"``: the speed limit is
    /// the online envelope of :meth:`stepper`, which does not bound accelerations; both
    /// off: the DMP's own timing).
    ///
    /// Example::
    ///
    ///     mid = model.generate(between=(0, 2), at=0.5)
    ///     many = model.generate(at=[0.0, 0.5, 1.0], n=50)     # (3, 50, D)
    ///     y, info = model.generate(task=0.05, return_info=True)
    ///     info["task_value"]                                   # the measured peak height
    ///     y, info = model.generate(at=0.5, obstacles=[(0.3, 1.2, 0.4, 0.05)], return_info=True)
    #[pyo3(signature = (*, between=None, at=None, z0=None, goal=None, task=None, start_pose=None, goal_pose=None, hand_height=None, duration=None, tau=1.0, n=None, extrapolate=false, strict=false, return_info=false, base=false, obstacles=None, scene=None, point=None, speed_limit=None, acceleration_limit=None))]
    #[allow(clippy::too_many_arguments)]
    fn generate<'py>(
        &self,
        py: Python<'py>,
        between: Option<(i64, i64)>,
        at: Option<&Bound<'py, PyAny>>,
        z0: Option<&Bound<'py, PyAny>>,
        goal: Option<&Bound<'py, PyAny>>,
        task: Option<&Bound<'py, PyAny>>,
        start_pose: Option<&Bound<'py, PyAny>>,
        goal_pose: Option<&Bound<'py, PyAny>>,
        hand_height: Option<f64>,
        duration: Option<f64>,
        tau: f64,
        n: Option<i64>,
        extrapolate: bool,
        strict: bool,
        return_info: bool,
        base: bool,
        obstacles: Option<&Bound<'py, PyAny>>,
        scene: Option<&Bound<'py, PyAny>>,
        point: Option<&str>,
        speed_limit: Option<&Bound<'py, PyAny>>,
        acceleration_limit: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n: Option<usize> = unsigned_opt(n, "n")?;
        let coupling = coupling_kwargs(obstacles, scene, point)?;
        let speed_limit = speed_limit_kwarg(speed_limit)?;
        let acceleration_limit = acceleration_limit_kwarg(acceleration_limit)?;
        let parts = Parts {
            between,
            at,
            z0,
            goal,
            task,
            hand_height,
            start_pose,
            goal_pose,
            duration,
            tau,
            extrapolate,
        };
        let (parts, single) = parts.convert()?;
        let (base_model, reqs, which) = improved_generation(&self.inner, &parts, base)
            .map_err(|e| value_error(e.to_string()))?;
        let model: &LatentDmpModel = base_model.as_ref().unwrap_or(&self.inner);
        let n = n.unwrap_or_else(|| model.default_samples());
        let mut generated = Vec::with_capacity(reqs.len());
        let mut summaries = Vec::with_capacity(reqs.len());
        for r in &reqs {
            if let Some(c) = &coupling {
                let out = py
                    .detach(|| {
                        generate_avoiding_with(model, r, c, n, speed_limit, acceleration_limit)
                    })
                    .map_err(py_err)?;
                match out.check(strict) {
                    Ok(problems) => {
                        for p in problems {
                            let category =
                                py.import("latent_dmp")?.getattr("CouplingMissWarning")?;
                            let msg = std::ffi::CString::new(p)
                                .map_err(|e| value_error(e.to_string()))?;
                            PyErr::warn(py, &category, &msg, 1)?;
                        }
                    }
                    Err(e) => {
                        let cls = py.import("latent_dmp")?.getattr("CouplingMissError")?;
                        return Err(PyErr::from_value(cls.call1((e.to_string(),))?));
                    }
                }
                let problems = out.problems();
                summaries.push(Some((out.summary, problems, out.movement.task_path)));
                generated.push(out.movement.generated);
                continue;
            }
            summaries.push(None);
            let g = model.generate(r, n).map_err(py_err)?;
            match g.check_task(strict) {
                Ok(Some(miss)) => {
                    let category = py.import("latent_dmp")?.getattr("TaskMissWarning")?;
                    let msg = std::ffi::CString::new(miss.to_string())
                        .map_err(|e| value_error(e.to_string()))?;
                    PyErr::warn(py, &category, &msg, 1)?;
                }
                Ok(None) => {}
                Err(e) => {
                    let cls = py.import("latent_dmp")?.getattr("TaskMissError")?;
                    return Err(PyErr::from_value(cls.call1((e.to_string(),))?));
                }
            }
            generated.push(g);
        }
        let poses = if single {
            to_numpy(py, &generated[0].joints).into_any()
        } else {
            let d = self.inner.data_dim();
            let mut out = Array3::<f64>::zeros((generated.len(), n, d));
            for (k, g) in generated.iter().enumerate() {
                for i in 0..n {
                    for j in 0..d {
                        out[[k, i, j]] = g.joints[(i, j)];
                    }
                }
            }
            PyArray3::from_owned_array(py, out).into_any()
        };
        if !return_info {
            return Ok(poses);
        }
        type Coupled = Option<(CouplingSummary, Vec<String>, DMatrix<f64>)>;
        let info = |(g, c): (&Generated, &Coupled)| -> PyResult<Bound<'py, PyDict>> {
            let d = PyDict::new(py);
            if let Some((s, problems, path)) = c {
                d.set_item("task_path", to_numpy(py, path))?;
                d.set_item("point", &s.point)?;
                d.set_item("clearance", s.clearance)?;
                d.set_item("uncoupled_clearance", s.uncoupled_clearance)?;
                d.set_item("goal_offset", s.goal_offset)?;
                d.set_item("clear", s.clear)?;
                d.set_item("goal_reached", s.goal_reached)?;
                d.set_item("task_reached", s.task_reached)?;
                d.set_item("acceleration_ratio", s.acceleration_ratio)?;
                d.set_item(
                    "uncoupled_acceleration_ratio",
                    s.uncoupled_acceleration_ratio,
                )?;
                d.set_item("speed_scale", s.speed_scale)?;
                d.set_item("requested_duration", s.requested_duration)?;
                d.set_item("problems", problems)?;
            }
            d.set_item("z0", vec_to_numpy(py, &g.z0))?;
            d.set_item("goal", vec_to_numpy(py, &g.g))?;
            d.set_item("duration", g.duration)?;
            d.set_item("frame_time", g.frame_time)?;
            let opt = |v: &Option<TaskValue>| -> PyResult<Bound<'py, PyAny>> {
                match v {
                    Some(v) => task_value_to_py(py, v),
                    None => Ok(py.None().into_bound(py)),
                }
            };
            d.set_item("task_value", opt(&g.task_value)?)?;
            d.set_item("requested_task", opt(&g.requested_task)?)?;
            d.set_item("task_error", g.task_error())?;
            d.set_item("movement", which.name())?;
            Ok(d)
        };
        let info: Bound<'py, PyAny> = if single {
            info((&generated[0], &summaries[0]))?.into_any()
        } else {
            let list = generated
                .iter()
                .zip(&summaries)
                .map(info)
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, list)?.into_any()
        };
        Ok(PyTuple::new(py, [poses, info])?.into_any())
    }

    /// The latent start, goal and duration (seconds, after τ) of a request given like
    /// :meth:`generate`'s, exactly those :meth:`generate` uses (a task request calibrated
    /// as it is): a dict ``{"z0", "goal", "duration"}`` (stacked over λ when ``at`` is a
    /// sequence). ``generate(z0=r["z0"], goal=r["goal"], duration=r["duration"])`` is the
    /// movement of the request. The frame time of an ``n``-pose movement is
    /// ``duration / (n - 1)``.
    ///
    /// Example::
    ///
    ///     r = model.resolve(between=(0, 2), at=0.5)
    ///     r["z0"], r["goal"], r["duration"]
    #[pyo3(signature = (*, between=None, at=None, z0=None, goal=None, task=None, start_pose=None, goal_pose=None, hand_height=None, duration=None, tau=1.0, extrapolate=false))]
    #[allow(clippy::too_many_arguments)]
    fn resolve<'py>(
        &self,
        py: Python<'py>,
        between: Option<(i64, i64)>,
        at: Option<&Bound<'py, PyAny>>,
        z0: Option<&Bound<'py, PyAny>>,
        goal: Option<&Bound<'py, PyAny>>,
        task: Option<&Bound<'py, PyAny>>,
        start_pose: Option<&Bound<'py, PyAny>>,
        goal_pose: Option<&Bound<'py, PyAny>>,
        hand_height: Option<f64>,
        duration: Option<f64>,
        tau: f64,
        extrapolate: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let parts = Parts {
            between,
            at,
            z0,
            goal,
            task,
            hand_height,
            start_pose,
            goal_pose,
            duration,
            tau,
            extrapolate,
        };
        let (reqs, single) = self.requests(&parts)?;
        let mut z0s = Vec::new();
        let mut gs = Vec::new();
        let mut ds = Vec::new();
        for r in &reqs {
            let (z, g, d) = self.inner.resolve(r).map_err(py_err)?;
            z0s.push(z);
            gs.push(g);
            ds.push(d);
        }
        let dict = PyDict::new(py);
        if single {
            dict.set_item("z0", vec_to_numpy(py, &z0s[0]))?;
            dict.set_item("goal", vec_to_numpy(py, &gs[0]))?;
            dict.set_item("duration", ds[0])?;
        } else {
            let q = self.inner.latent_dim();
            let stack = |v: &[Vec<f64>]| DMatrix::from_fn(v.len(), q, |i, j| v[i][j]);
            dict.set_item("z0", to_numpy(py, &stack(&z0s)))?;
            dict.set_item("goal", to_numpy(py, &stack(&gs)))?;
            dict.set_item("duration", vec_to_numpy(py, &ds))?;
        }
        Ok(dict)
    }

    /// Latent points ``(n, q)`` of poses ``(n, D)``, by the model's own projection (the
    /// GPLVM family: the latent point maximising the pose's likelihood, GPmat's
    /// ``fgplvmOptimisePoint``; PCA: least squares; GTM: posterior position; UKR: minimum
    /// reconstruction error; joint space: the poses).
    ///
    /// Example::
    ///
    ///     z = model.project(demos[0][[0, -1]])     # first and last pose → (2, q)
    fn project<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let y = to_matrix(poses, "poses")?;
        let (z, _) = py
            .detach(|| self.inner.project_poses(&y, &ProjectionOptions::default()))
            .map_err(py_err)?;
        Ok(to_numpy(py, &z))
    }

    /// The generative mapping of latent points ``(n, q)`` to poses ``(n, D)``; with
    /// ``return_var=True`` returns ``(poses, variance)``, the predictive variance ``(n,)`` at
    /// each point where the model has one (the GPLVM family), else ``None``.
    ///
    /// Example::
    ///
    ///     y, var = model.map(model.latent_points, return_var=True)
    #[pyo3(signature = (latent, return_var=false))]
    fn map<'py>(
        &self,
        py: Python<'py>,
        latent: &Bound<'py, PyAny>,
        return_var: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let z = to_matrix(latent, "latent")?;
        let (y, var) = self.inner.map(&z).map_err(py_err)?;
        let y = to_numpy(py, &y).into_any();
        if !return_var {
            return Ok(y);
        }
        let var = match var {
            Some(v) => vec_to_numpy(py, v.as_slice()).into_any(),
            None => py.None().into_bound(py),
        };
        Ok(PyTuple::new(py, [y, var])?.into_any())
    }

    /// Latent points of the training poses ``(N, q)``, the demonstrations stacked.
    #[getter]
    fn latent_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        use latent_dmp::latent::LatentModel;
        to_numpy(py, self.inner.latent.latent_points())
    }

    /// Number of demonstrations.
    #[getter]
    fn n_demos(&self) -> usize {
        self.inner.demos.len()
    }

    /// Latent dimension q.
    #[getter]
    fn latent_dim(&self) -> usize {
        self.inner.latent_dim()
    }

    /// Names of the pose channels (D).
    #[getter]
    fn channel_names(&self) -> Vec<String> {
        self.inner.channel_names.clone()
    }

    /// The latent model's method (``"ss-gplvm"``, ``"gplvm"``, ``"pca"``, …).
    #[getter]
    fn method(&self) -> &'static str {
        latent_dmp::latent::LatentModel::name(&self.inner.latent)
    }

    /// Task parameter of every demonstration: a float (a list for a vector task), ``None``
    /// where unknown.
    #[getter]
    fn task_values<'py>(&self, py: Python<'py>) -> PyResult<Vec<Option<Bound<'py, PyAny>>>> {
        self.inner
            .demos
            .iter()
            .map(|d| {
                d.task_value
                    .as_ref()
                    .map(|v| task_value_to_py(py, v))
                    .transpose()
            })
            .collect()
    }

    /// How the fit ended: ``{"stop_reason", "iterations", "objective", "collapsed"}``.
    #[getter]
    fn fit_report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = self.inner.fit_report();
        let d = PyDict::new(py);
        d.set_item("stop_reason", r.stop_name())?;
        d.set_item("iterations", r.stop.is_some().then_some(r.iterations))?;
        d.set_item("objective", r.objective)?;
        d.set_item("collapsed", r.collapsed)?;
        Ok(d)
    }

    /// The paper's errors on the model's own demonstrations and, for ``new_demos`` (a
    /// :class:`Demonstrations` or a list of ``(n, D)`` arrays), three ways of reproducing
    /// each beside two baselines: a dict with the keys of ``latent-dmp evaluate --json``.
    /// ``task_values`` (one per new demonstration) replaces their measured task parameter.
    ///
    /// Example::
    ///
    ///     ev = model.evaluate()
    ///     ev["e_m_js"]["mean"]
    #[pyo3(signature = (new_demos=None, task_values=None, *, fit_iterations=100))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        new_demos: Option<&Bound<'py, PyAny>>,
        task_values: Option<&Bound<'py, PyAny>>,
        fit_iterations: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let fit_iterations: usize = unsigned(fit_iterations, "fit_iterations")?;
        let new = match new_demos {
            Some(d) => {
                let (mut d, _) = demonstrations_of(d, None, Some(&self.inner))?;
                if let Some(v) = task_values {
                    let v = to_task_values(v, "task_values")?;
                    d = d.with_task_values(v).map_err(py_err)?;
                }
                Some(d)
            }
            None if task_values.is_some() => {
                return Err(value_error(
                    "task_values are for new_demos, which are not given",
                ));
            }
            None => None,
        };
        let opts = EvaluateOptions {
            modulation_max_iterations: fit_iterations,
            ..EvaluateOptions::default()
        };
        let json = py
            .detach(|| {
                pipeline::evaluate(&self.inner, new.as_ref(), &opts)
                    .map_err(|e| e.to_string())
                    .and_then(|ev| serde_json::to_string(&ev).map_err(|e| e.to_string()))
            })
            .map_err(value_error)?;
        py.import("json")?.call_method1("loads", (json,))
    }

    /// An online stepper for a request given like :meth:`generate`'s (a start pose and a goal
    /// pose are projected by the model). ``phase_stop_gain`` (α_e ≥ 0) slows the phase when
    /// the measured pose lags the command; ``lower``/``upper`` (D,) and ``max_velocity``
    /// (D,) are joint limits; ``goal_switch`` is what :meth:`Stepper.set_goal` does:
    /// ``"filtered"`` (default: the goal follows the new one through the low-pass filter
    /// τġ = α_g(g_new − g) with α_g = 2, the forcing scale kept, so position, velocity and
    /// acceleration stay continuous), a number (the filter with that α_g > 0), ``"keep"``
    /// (the goal jumps, the forcing scale kept) or ``"rescale"`` (the goal jumps and Table
    /// I's forcing term is rescaled to it: the earlier behaviour, which can command joint
    /// speeds many times the demonstrated ones). ``speed_limit`` and ``acceleration_limit``:
    /// ``None`` or ``"demonstrated"`` (default: no channel commanded faster, or with a
    /// larger acceleration, than the model's demonstrations show), a factor > 0 on the
    /// demonstrated values, or ``"off"``. Under both limits the stepper plans the slowing of
    /// the rest of the movement on every event (its creation, a goal, obstacles, a rate):
    /// where the movement would exceed them it follows the same path more slowly, slowing
    /// ahead of a turn, and the command's ``speed_scale`` < 1 says so; after an event that
    /// asked for more than the limits allow from the current speed,
    /// :attr:`Stepper.acceleration_excess` is above 1. ``acceleration_limit="off"`` leaves
    /// the speed limit to the online envelope, which bounds speeds only. With both ``"off"``
    /// stepping at ``dt = duration / (n - 1)`` reproduces :meth:`generate`.
    ///
    /// ``obstacles``, ``scene`` and ``point`` as in :meth:`generate`: each step then adds
    /// the obstacles' avoidance term (:meth:`Stepper.set_obstacles` replaces them while
    /// running).
    ///
    /// Example::
    ///
    ///     s = model.stepper(between=(0, 2), at=0.5, max_velocity=np.full(59, 20.0))
    ///     cmd = s.step(0.001)
    #[pyo3(signature = (*, between=None, at=None, z0=None, goal=None, task=None, start_pose=None, goal_pose=None, hand_height=None, duration=None, tau=1.0, extrapolate=false, phase_stop_gain=0.0, lower=None, upper=None, max_velocity=None, goal_switch=None, obstacles=None, scene=None, point=None, speed_limit=None, acceleration_limit=None))]
    #[allow(clippy::too_many_arguments)]
    fn stepper<'py>(
        &self,
        between: Option<(i64, i64)>,
        at: Option<&Bound<'py, PyAny>>,
        z0: Option<&Bound<'py, PyAny>>,
        goal: Option<&Bound<'py, PyAny>>,
        task: Option<&Bound<'py, PyAny>>,
        start_pose: Option<&Bound<'py, PyAny>>,
        goal_pose: Option<&Bound<'py, PyAny>>,
        hand_height: Option<f64>,
        duration: Option<f64>,
        tau: f64,
        extrapolate: bool,
        phase_stop_gain: f64,
        lower: Option<&Bound<'py, PyAny>>,
        upper: Option<&Bound<'py, PyAny>>,
        max_velocity: Option<&Bound<'py, PyAny>>,
        goal_switch: Option<&Bound<'py, PyAny>>,
        obstacles: Option<&Bound<'py, PyAny>>,
        scene: Option<&Bound<'py, PyAny>>,
        point: Option<&str>,
        speed_limit: Option<&Bound<'py, PyAny>>,
        acceleration_limit: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyStepper> {
        let coupling = coupling_kwargs(obstacles, scene, point)?;
        let speed_limit = speed_limit_kwarg(speed_limit)?;
        let acceleration_limit = acceleration_limit_kwarg(acceleration_limit)?;
        let parts = Parts {
            between,
            at,
            z0,
            goal,
            task,
            hand_height,
            start_pose,
            goal_pose,
            duration,
            tau,
            extrapolate,
        };
        let req = parts.convert()?.0.build(&self.inner).map_err(py_err)?;
        let d = self.inner.data_dim();
        let limits = if lower.is_some() || upper.is_some() || max_velocity.is_some() {
            let mut l = JointLimits::unlimited(d);
            if lower.is_some() || upper.is_some() {
                let lo = match lower {
                    Some(v) => to_vector(v, "lower")?,
                    None => vec![f64::NEG_INFINITY; d],
                };
                let hi = match upper {
                    Some(v) => to_vector(v, "upper")?,
                    None => vec![f64::INFINITY; d],
                };
                l = l.with_positions(lo, hi);
            }
            if let Some(v) = max_velocity {
                l = l.with_max_velocity(to_vector(v, "max_velocity")?);
            }
            Some(l)
        } else {
            None
        };
        let goal_switch = match goal_switch {
            None => GoalSwitch::default(),
            Some(v) => match v.extract::<f64>() {
                Ok(alpha_g) => GoalSwitch::filtered(alpha_g),
                Err(_) => match v.extract::<String>().ok().as_deref() {
                    Some("filtered") => GoalSwitch::default(),
                    Some("rescale") => GoalSwitch::RESCALE,
                    Some("keep") => GoalSwitch::KEEP,
                    _ => {
                        return Err(value_error(format!(
                            "unknown goal_switch {v}; expected \"filtered\", a filter gain \
                             alpha_g > 0, \"keep\" or \"rescale\""
                        )));
                    }
                },
            },
        };
        let options = StepperOptions {
            phase_stop_gain,
            limits,
            goal_switch,
            coupling,
            speed_limit,
            acceleration_limit,
            ..StepperOptions::default()
        };
        let inner = Stepper::shared(self.inner.clone(), &req, options).map_err(py_err)?;
        Ok(PyStepper { inner })
    }

    /// Learn a movement by trial: PI-BB over the model's latent DMP (as ``latent-dmp
    /// improve``). Returns ``(improved, curve)``: a **new** :class:`Model` carrying the
    /// improved DMP (``self`` is never changed, also not on error), and the learning curve,
    /// a list of dicts ``{"update", "rollouts", "cost", "task_error", "best_rollout_cost",
    /// "exploration"}`` of the search mean before every update and after the last.
    ///
    /// ``cost``: a preset name, ``"via-point"`` (``via=(x, y, z)`` metres, in the robot base
    /// frame for LWR 4+ models, in the frame of the exported AMC/BVH for skeleton models;
    /// ``at=`` the fraction of the movement, default 0.5; ``point=`` ``"flange"`` or a bone,
    /// default the model's task point) or ``"punch-target"`` (``target=`` the wrist relative
    /// to the shoulder, m, default ``margin=0.05`` m above the highest demonstration); or a
    /// callable ``cost(rollout) -> float`` (or ``(cost, task_error)``) where ``rollout`` is a
    /// dict of float64 arrays: ``"times"`` (n,), ``"latent"`` (n, q), ``"joints"`` (n, D),
    /// ``"joint_acc"`` (n, D, second differences), ``"params"`` (p,) and, for models with a
    /// task point, ``"task_points"`` (n, 3, as :meth:`task_points`), and ``"variance"``: the
    /// GP predictive variance (n,) along the latent trajectory (as ``map(rollout["latent"],
    /// return_var=True)[1]``; the "stay natural" term), ``None`` for models without one
    /// (PCA, joint space). A callable runs on
    /// the calling thread, the rollouts in order; an exception it raises propagates as
    /// itself, a result that is not a number is a ``TypeError``, a NaN or infinite cost a
    /// ``ValueError`` naming the update and rollout.
    ///
    /// ``variance_weight`` (≥ 0, presets only, default 0): add that times the mean
    /// predictive variance along the latent trajectory to the preset's cost (``latent-dmp
    /// improve --variance-weight``; refused on models without a variance).
    ///
    /// ``params``: the searched parameters, ``"weights"`` (default), ``"weights:J"``,
    /// ``"goal"``, ``"start"``, ``"tau"``, comma-separated; ``base``: the demonstration
    /// whose movement is the start; ``rollouts_per_update`` (≥ 2), ``updates`` (≥ 1),
    /// ``exploration`` (> 0, relative to each parameter's scale), ``exploration_scale``
    /// (``"extent"``: the weights' exploration a fraction of the latent extent, or
    /// ``"weight-rms"``: of each dimension's weights, the earlier default with
    /// ``exploration=0.5``), ``eliteness`` (> 0),
    /// ``decay`` (in (0, 1]) and ``seed`` as ``latent-dmp improve``'s options. Ctrl-C stops
    /// between updates (``KeyboardInterrupt``); ``progress`` as for :func:`fit`, a callable
    /// called as ``progress(update, updates, cost)``.
    ///
    /// Example::
    ///
    ///     improved, curve = arm.improve("via-point", via=(0.6, 0.05, 0.47), at=0.5, seed=0)
    ///     y = improved.generate()        # the improved movement
    ///     def cost(r):
    ///         return float(np.abs(r["joints"][-1] - 0.3).sum())
    ///     other, _ = arm.improve(cost, updates=10)
    #[pyo3(signature = (cost, *, via=None, at=None, point=None, target=None, margin=None, params=None, variance_weight=None, base=0, rollouts_per_update=10, updates=30, exploration=0.14, exploration_scale="extent", eliteness=10.0, decay=0.9, seed=0, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn improve<'py>(
        &self,
        py: Python<'py>,
        cost: &Bound<'py, PyAny>,
        via: Option<&Bound<'py, PyAny>>,
        at: Option<f64>,
        point: Option<String>,
        target: Option<&Bound<'py, PyAny>>,
        margin: Option<f64>,
        params: Option<String>,
        variance_weight: Option<f64>,
        base: i64,
        rollouts_per_update: i64,
        updates: i64,
        exploration: f64,
        exploration_scale: &str,
        eliteness: f64,
        decay: f64,
        seed: i64,
        progress: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(PyModel, Bound<'py, PyAny>)> {
        let args = crate::improve::ImproveArgs {
            cost,
            via,
            at,
            point,
            target,
            margin,
            params,
            variance_weight,
            base: unsigned(base, "base")?,
            rollouts_per_update: unsigned(rollouts_per_update, "rollouts_per_update")?,
            updates: unsigned(updates, "updates")?,
            exploration,
            exploration_scale,
            eliteness,
            decay,
            seed: unsigned(seed, "seed")?,
            progress,
        };
        let (model, imp) = crate::improve::run(py, &self.inner, &args)?;
        let curve = serde_json::to_string(&imp.curve).map_err(|e| value_error(e.to_string()))?;
        let curve = py.import("json")?.call_method1("loads", (curve,))?;
        Ok((
            PyModel {
                inner: Arc::new(model),
            },
            curve,
        ))
    }

    /// The improvement the model carries (``None`` for a model not made by
    /// :meth:`improve` or ``latent-dmp improve``): a dict with its ``"task"``, ``"cost"``,
    /// ``"settings"``, ``"updates"``, ``"rollouts"``, ``"stop"``, ``"curve"`` and the
    /// improved start, goal and duration.
    #[getter]
    fn improvement<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(imp) = &self.inner.improvement else {
            return Ok(None);
        };
        let text = serde_json::to_string(imp).map_err(|e| value_error(e.to_string()))?;
        Ok(Some(py.import("json")?.call_method1("loads", (text,))?))
    }

    /// The task point of every pose ``(n, D)`` as ``(n, 3)`` metres: the LWR 4+ flange in
    /// the robot base frame (``point="flange"``), or a bone's end in the frame of the
    /// exported AMC/BVH (``point="lwrist"``, …); default the model's task point (the
    /// flange for 7-joint models without a skeleton, the punching hand's wrist).
    ///
    /// Example::
    ///
    ///     p = arm.task_points(arm.generate())      # the flange path
    #[pyo3(signature = (poses, point=None))]
    fn task_points<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
        point: Option<&str>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let y = to_matrix(poses, "poses")?;
        let p = crate::improve::task_points(&self.inner, &y, point)?;
        Ok(to_numpy(py, &p))
    }

    /// Write the model file (the JSON of ``latent-dmp fit --out``) atomically.
    ///
    /// Example::
    ///
    ///     model.save("punches.json")
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.inner.save(&path).map_err(py_err)
    }

    /// The model file's JSON text.
    fn to_json(&self) -> PyResult<String> {
        self.inner.to_json().map_err(py_err)
    }

    /// A model from the JSON text of a model file.
    ///
    /// Example::
    ///
    ///     same = latent_dmp.Model.from_json(model.to_json())
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        LatentDmpModel::from_json(text, "model")
            .map(|inner| Self {
                inner: Arc::new(inner),
            })
            .map_err(py_err)
    }

    /// Write poses ``(n, D)`` in the format of the file's extension (``.csv``, ``.npy``,
    /// ``.amc``, ``.bvh``), atomically, as ``latent-dmp generate --out`` does.
    /// ``frame_time`` (seconds between poses; BVH) defaults to the first demonstration's
    /// duration over ``n - 1``.
    ///
    /// Example::
    ///
    ///     model.write("mid.csv", mid)
    #[pyo3(signature = (path, poses, frame_time=None))]
    fn write(
        &self,
        path: PathBuf,
        poses: &Bound<'_, PyAny>,
        frame_time: Option<f64>,
    ) -> PyResult<()> {
        self.write_as(path, poses, frame_time, None)
    }

    /// Write poses ``(n, D)`` as an AMC motion file of the model's ASF skeleton.
    ///
    /// Example::
    ///
    ///     model.write_amc("mid.amc", model.generate(between=(0, 2), at=0.5))
    fn write_amc(&self, path: PathBuf, poses: &Bound<'_, PyAny>) -> PyResult<()> {
        self.write_as(path, poses, None, Some(MovementFormat::Amc))
    }

    /// Write poses ``(n, D)`` as a BVH motion file (the model's ASF skeleton or BVH
    /// hierarchy), ``frame_time`` seconds between poses (default as :meth:`write`).
    ///
    /// Example::
    ///
    ///     r = model.resolve(between=(0, 2), at=0.5)
    ///     model.write_bvh("mid.bvh", mid, frame_time=r["duration"] / (len(mid) - 1))
    #[pyo3(signature = (path, poses, frame_time=None))]
    fn write_bvh(
        &self,
        path: PathBuf,
        poses: &Bound<'_, PyAny>,
        frame_time: Option<f64>,
    ) -> PyResult<()> {
        self.write_as(path, poses, frame_time, Some(MovementFormat::Bvh))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let f = py.import("latent_dmp")?.getattr("_model_from_json")?;
        Ok((f, (self.to_json()?,)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(method='{}', n_demos={}, latent_dim={}, n_dims={})",
            self.method(),
            self.inner.demos.len(),
            self.inner.latent_dim(),
            self.inner.data_dim()
        )
    }
}
