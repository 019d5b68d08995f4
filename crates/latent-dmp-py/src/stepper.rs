//! `latent_dmp.Stepper`: online execution of a model one control-loop step at a time
//! ([`latent_dmp::pipeline::Stepper`]).

use crate::convert::{
    py_err, task_value_to_py, to_task_value, to_vector, value_error, vec_to_numpy,
};
use crate::obstacles::obstacle_rows;
use latent_dmp::pipeline::coupling::Scene;
use latent_dmp::pipeline::{Goal, StepError, Stepper};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Online execution of a model: each :meth:`step` advances the latent DMP by ``dt`` seconds
/// (RK4; the phase slowed by phase stopping when a measured pose is given) and maps it to a
/// commanded pose and joint velocity (the model's mean mapping and its Jacobian), within the
/// joint limits. Made by :meth:`Model.stepper`.
///
/// Example::
///
///     s = model.stepper(between=(0, 2), at=0.5)
///     while not s.done:
///         cmd = s.step(0.001)            # cmd["positions"], cmd["velocities"], …
#[pyclass(module = "latent_dmp", name = "Stepper")]
pub struct PyStepper {
    pub inner: Stepper,
}

fn step_err(e: StepError) -> PyErr {
    value_error(e.to_string())
}

#[pymethods]
impl PyStepper {
    /// ``Stepper(model, **kwargs)``: the same as ``model.stepper(**kwargs)`` (the request,
    /// limits, goal switch and ``obstacles=``/``scene=``/``point=``).
    ///
    /// Example::
    ///
    ///     s = latent_dmp.Stepper(model, at=0.5, obstacles=[(0.3, 1.2, 0.4, 0.05)])
    #[new]
    #[pyo3(signature = (model, **kwargs))]
    fn new(
        model: &Bound<'_, crate::model::PyModel>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let made = model.call_method("stepper", (), kwargs)?;
        let st: PyRef<'_, PyStepper> = made.extract()?;
        Ok(PyStepper {
            inner: st.inner.clone(),
        })
    }

    /// Advance by ``dt`` seconds; ``measured`` is the measured pose ``(D,)`` for phase
    /// stopping. Returns the command: a dict with ``time``, ``phase``, ``phase_rate``,
    /// ``speed_scale`` (the speed envelope's factor κ ≤ 1: the movement runs at κ times the
    /// DMP's own speed), ``tracking_error``, ``positions`` ``(D,)``, ``velocities`` ``(D,)``, ``latent``
    /// ``(q,)``, ``latent_velocity`` ``(q,)``, ``position_clamped`` and ``velocity_clamped``
    /// (bool ``(D,)``: the joints whose commanded position, or velocity, the joint limits
    /// changed at this step) and ``clamped``, an int: the number of joints clamped in
    /// position or velocity at this step (0 when no limit acted).
    /// Bad input (``dt`` ≤ 0, a wrong or non-finite measurement) is a ``ValueError`` and
    /// leaves the stepper unchanged.
    ///
    /// Example::
    ///
    ///     cmd = s.step(0.001, measured=robot_pose)
    #[pyo3(signature = (dt, measured=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        dt: f64,
        measured: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let m = match measured {
            Some(m) => Some(to_vector(m, "measured")?),
            None => None,
        };
        let c = self.inner.step(dt, m.as_deref()).map_err(step_err)?;
        let d = PyDict::new(py);
        d.set_item("time", c.time)?;
        d.set_item("phase", c.phase)?;
        d.set_item("phase_rate", c.phase_rate)?;
        d.set_item("speed_scale", c.speed_scale)?;
        d.set_item("tracking_error", c.tracking_error)?;
        d.set_item("positions", vec_to_numpy(py, &c.positions))?;
        d.set_item("velocities", vec_to_numpy(py, &c.velocities))?;
        d.set_item("latent", vec_to_numpy(py, &c.latent))?;
        d.set_item("latent_velocity", vec_to_numpy(py, &c.latent_velocity))?;
        d.set_item(
            "position_clamped",
            PyArray1::from_slice(py, &c.position_clamped),
        )?;
        d.set_item(
            "velocity_clamped",
            PyArray1::from_slice(py, &c.velocity_clamped),
        )?;
        d.set_item("clamped", c.clamped)?;
        Ok(d)
    }

    /// Change the goal at the next step: a latent goal ``goal=(q,)``, a joint-space pose
    /// ``goal_pose=(D,)`` (projected by the model) or a task value ``task=h``.
    ///
    /// Example::
    ///
    ///     s.set_goal(task=0.05)
    #[pyo3(signature = (*, goal=None, goal_pose=None, task=None))]
    fn set_goal(
        &mut self,
        goal: Option<&Bound<'_, PyAny>>,
        goal_pose: Option<&Bound<'_, PyAny>>,
        task: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let g = match (goal, goal_pose, task) {
            (Some(g), None, None) => Goal::Latent(to_vector(g, "goal")?),
            (None, Some(p), None) => Goal::Pose(to_vector(p, "goal_pose")?),
            (None, None, Some(h)) => Goal::Task(to_task_value(h, "task")?),
            _ => return Err(value_error("give exactly one of: goal=, goal_pose=, task=")),
        };
        self.inner.set_goal(&g).map_err(py_err)
    }

    /// Move the task target while running: ``task`` (for punches the peak wrist height
    /// above the shoulder, m; for LWR models the flange position x, y, z, m) for the rest of
    /// the movement. The latent goal is solved once, now, by continuing copies of the
    /// stepper (with its obstacles and limits), not at every step; it takes a fraction of a
    /// second. Returns ``{"goal", "predicted", "miss", "evaluations", "alpha_g"}``:
    /// ``alpha_g`` is the goal filter's gain from now on, the stepper's own or up to 4 times
    /// faster where its own cannot move the goal in time (``None`` for an immediate goal
    /// switch). A value the rest of the movement cannot reach within 1 cm, or out of range
    /// without ``extrapolate``, raises ``ValueError`` and leaves the stepper unchanged.
    ///
    /// Example::
    ///
    ///     s.set_task_goal(0.05)
    fn set_task_goal<'py>(
        &mut self,
        py: Python<'py>,
        task: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let v = to_task_value(task, "task")?;
        let r = self.inner.set_task_goal(&v).map_err(py_err)?;
        let d = PyDict::new(py);
        d.set_item("goal", vec_to_numpy(py, &r.goal))?;
        d.set_item("predicted", task_value_to_py(py, &r.predicted)?)?;
        d.set_item("miss", r.miss)?;
        d.set_item("evaluations", r.evaluations)?;
        let alpha_g = match r.goal_switch {
            latent_dmp::dmp::GoalSwitch::Filtered { alpha_g, .. } => Some(alpha_g),
            latent_dmp::dmp::GoalSwitch::Immediate(_) => None,
        };
        d.set_item("alpha_g", alpha_g)?;
        Ok(d)
    }

    /// Replace the obstacles from the next step on: ``(x, y, z, r)`` tuples or an
    /// ``(n, 4)`` array (metres, frames as :meth:`Model.generate`); an empty list removes
    /// them. A NaN or negative radius, or an obstacle containing the current task point,
    /// raises ``ValueError`` naming it and leaves the stepper unchanged.
    ///
    /// Example::
    ///
    ///     s.set_obstacles([(0.3, 1.2, 0.4, 0.05)])
    fn set_obstacles(&mut self, obstacles: &Bound<'_, PyAny>) -> PyResult<()> {
        let scene = Scene::from_rows(&obstacle_rows(Some(obstacles))?)
            .map_err(|e| value_error(e.to_string()))?;
        self.inner.set_obstacles(&scene.obstacles).map_err(py_err)
    }

    /// Smallest distance (m) of the task point to an obstacle's surface at the start of the
    /// last step (``None`` without obstacles).
    #[getter]
    fn clearance(&self) -> Option<f64> {
        self.inner.coupling_report().map(|r| r.clearance)
    }

    /// The task point the obstacles act on at the last command, ``(3,)`` metres (``None``
    /// without obstacles).
    #[getter]
    fn task_point<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray1<f64>>> {
        let c = self.inner.coupler()?;
        let p = c.point(&self.inner.command().positions).ok()?;
        Some(vec_to_numpy(py, &p))
    }

    /// Change the rate factor τ (the rest of the movement runs τ times as fast).
    ///
    /// Example::
    ///
    ///     s.set_tau(2.0)
    fn set_tau(&mut self, tau: f64) -> PyResult<()> {
        self.inner.set_tau(tau).map_err(py_err)
    }

    /// Whether the movement has reached its end (phase past the duration).
    #[getter]
    fn done(&self) -> bool {
        self.inner.is_done()
    }

    /// Time since the start, seconds.
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// Current phase ξ of the DMP's canonical system.
    #[getter]
    fn phase(&self) -> f64 {
        self.inner.phase()
    }

    /// Duration of the movement at the current τ, seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Current rate factor τ.
    #[getter]
    fn tau(&self) -> f64 {
        self.inner.tau()
    }

    /// Under the acceleration limit, the largest acceleration the plan of the last event
    /// commands, as a fraction of its limit: at most about 1 when the rest of the movement
    /// keeps to the limits, above when the event asked for more than they allow from the
    /// current speed (``None`` with ``acceleration_limit="off"``).
    #[getter]
    fn acceleration_excess(&self) -> Option<f64> {
        self.inner.acceleration_excess()
    }

    fn __repr__(&self) -> String {
        format!(
            "Stepper(time={:.6}, phase={:.6}, duration={:.6}, tau={}, done={}, n_dims={})",
            self.inner.time(),
            self.inner.phase(),
            self.inner.duration(),
            self.inner.tau(),
            if self.inner.is_done() {
                "True"
            } else {
                "False"
            },
            self.inner.command().positions.len()
        )
    }

    /// Commanded pose of the last step (the start pose before the first step), ``(D,)``.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_to_numpy(py, &self.inner.command().positions)
    }
}
