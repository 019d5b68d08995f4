//! Online execution: the whole model — latent DMP, generative mapping, feedback and limits —
//! one control-loop step at a time.
//!
//! A [`Stepper`] is created like a generated movement, from a model and a [`Request`]
//! (interpolation, explicit latent start and goal, task value, or joint-space start and goal
//! poses projected by the model's own projection, [`LatentDmpModel::resolve`]). Each
//! [`Stepper::step`]`(dt, measured)`:
//!
//! 1. computes the phase-stopping factor $c = 1/(1 + \alpha_e\lVert\tilde y - y\rVert^2)$ of
//!    Ijspeert et al. (2013) from the measured pose $\tilde y$ and the pose $y$ commanded at
//!    the previous step ($c = 1$ without a measurement or with $\alpha_e = 0$);
//! 2. advances the latent DMP by one classical RK4 step of `dt` seconds with the phase
//!    running at $c$ times its rate ([`DmpStepper::step_slowed`]);
//! 3. maps the latent state $(z, \dot z)$ to the pose $y(z)$ and the joint velocity
//!    $\dot y = J(z)\dot z$ with the model's mean mapping and its analytic Jacobian
//!    ([`PoseMap`]; for the GPLVM family $k(z, X)\alpha + \bar y$ and
//!    $\sum_i -\gamma k_{\text{rbf}}(z, x_i)\,(z - x_i)^\top\dot z\;\alpha_i$);
//! 4. applies the joint limits, if any ([`JointLimits`]): the velocity is clamped to
//!    $\lvert\dot y_j\rvert \le \dot y_j^{\max}$, the position to $[y_j^{\min}, y_j^{\max}]$
//!    and to at most $\dot y_j^{\max}\,dt$ from the previous commanded position (so that the
//!    commanded positions themselves respect the velocity limit); a velocity pointing out of
//!    a position limit the command sits on is set to 0. Every clamped joint is reported in
//!    the [`Command`].
//!
//! Time is in seconds: the model's DMP runs in normalised time $u \in [0, 1]$ over the
//! request's duration $T$ ([`LatentDmpModel::resolve`]), i.e. at the rate $1/T$, exactly
//! what [`LatentDmpModel::generate`] samples at $t_i = iT/(n-1)$. Stepping at `dt` = $T/(n-1)$
//! therefore reproduces `generate` (RK4 at a step of $10^{-3}$ s agrees with the generator's
//! substeps to far below $10^{-6}$ rad; tested).
//!
//! While running, [`Stepper::set_goal`] (a latent goal, a joint-space goal pose projected by
//! the model, or a task value) and [`Stepper::set_tau`] take effect at the next step with the
//! commanded position and velocity continuous (the DMP state is kept). A new goal is by
//! default approached through a low-pass filter of the goal ([`GoalSwitch`],
//! [`StepperOptions::goal_switch`]), which keeps the acceleration continuous too and the
//! commanded joint speeds near the demonstrated ones; the immediate switches of before stay
//! selectable (see [`crate::dmp::stepwise`] for the maths and the measurements).
//!
//! # Coupling
//! With [`StepperOptions::coupling`] (or [`Stepper::set_obstacles`]) each step first
//! evaluates the coupling of [`super::coupling`] at the state where the step starts: the
//! obstacles' task-space acceleration on the task point (the wrist, the LWR flange), pulled
//! back through the composite Jacobian of the task map and the decoder by damped least
//! squares, plus a constant latent acceleration; it is held over the step
//! ([`DmpStepper::step_coupled`]). Without obstacles within the influence distance the step
//! is exactly the uncoupled one.
//!
//! A step allocates nothing (buffers are sized at construction; tested with a counting
//! allocator). Bad input — `dt` not finite or not positive, a measured pose of the wrong
//! length or with a non-finite entry — is a [`StepError`] and leaves the stepper unchanged; so
//! does a step whose result would not be finite.
//!
//! # Example
//! ```
//! use latent_dmp::latent::fit::FitSpec;
//! use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request, Stepper, StepperOptions};
//! use latent_dmp::Sequences;
//! use nalgebra::DMatrix;
//! let demos: Vec<DMatrix<f64>> = (0..2)
//!     .map(|s| DMatrix::from_fn(12, 3, |i, j| (1.0 + 0.3 * s as f64) * (i as f64 / 11.0 + j as f64).sin()))
//!     .collect();
//! let seqs = Sequences::new(&demos).unwrap();
//! let spec = FitSpec { max_iterations: 20, ..FitSpec::default() };
//! let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
//! let mut stepper = Stepper::new(&model, &Request::interpolate(0, 1, 0.5), StepperOptions::default()).unwrap();
//! while !stepper.is_done() {
//!     let cmd = stepper.step(1e-3, None).unwrap();
//!     assert_eq!(cmd.positions.len(), 3);
//! }
//! ```
//!
//! # References
//! * A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor, S. Schaal, "Dynamical movement
//!   primitives: learning attractor models for motor behaviors", Neural Computation 25(2),
//!   2013, §2.4 (phase stopping), §3.1 (online goal changes).
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §III (the DMP runs in latent space; the GPLVM mean maps it to joint space).

use std::sync::Arc;

use super::coupling::{Coupler, Coupling, CouplingReport, Obstacle};
use super::{LatentDmpModel, PipelineError, PoseMap, Request, TaskValue};
use crate::dmp::stepwise::Snapshot;
use crate::dmp::{DmpError, DmpStepper, GoalSwitch, Modulation, phase_stop_factor};
use crate::latent::ProjectionOptions;
use nalgebra::DMatrix;

/// Position and velocity limits per joint (`±∞` for none).
///
/// # Example
/// ```
/// use latent_dmp::pipeline::JointLimits;
/// let l = JointLimits::unlimited(2).with_positions(vec![-1.0, -2.0], vec![1.0, 2.0]);
/// assert!(l.max_velocity.iter().all(|v| v.is_infinite()));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    /// Lowest position per joint.
    pub lower: Vec<f64>,
    /// Highest position per joint.
    pub upper: Vec<f64>,
    /// Largest speed $\lvert\dot y_j\rvert$ per joint (per second, > 0).
    pub max_velocity: Vec<f64>,
}

impl JointLimits {
    /// No limit on any of `d` joints.
    pub fn unlimited(d: usize) -> Self {
        Self {
            lower: vec![f64::NEG_INFINITY; d],
            upper: vec![f64::INFINITY; d],
            max_velocity: vec![f64::INFINITY; d],
        }
    }

    /// Set the position limits.
    pub fn with_positions(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        self.lower = lower;
        self.upper = upper;
        self
    }

    /// Set the speed limits.
    pub fn with_max_velocity(mut self, max_velocity: Vec<f64>) -> Self {
        self.max_velocity = max_velocity;
        self
    }

    fn validate(&self, d: usize) -> Result<(), PipelineError> {
        for (what, v) in [
            ("lower joint limits", &self.lower),
            ("upper joint limits", &self.upper),
            ("joint velocity limits", &self.max_velocity),
        ] {
            if v.len() != d {
                return Err(PipelineError::Shape {
                    what: what.into(),
                    expected: d,
                    found: v.len(),
                });
            }
        }
        for j in 0..d {
            let (lo, hi, vm) = (self.lower[j], self.upper[j], self.max_velocity[j]);
            if lo.is_nan() || hi.is_nan() || lo > hi || lo == f64::INFINITY {
                return Err(PipelineError::invalid(
                    "joint position limits",
                    format!("[{lo}, {hi}] (joint {j})"),
                    "lower <= upper, neither NaN",
                ));
            }
            if vm.is_nan() || vm <= 0.0 {
                return Err(PipelineError::invalid(
                    "joint velocity limit",
                    format!("{vm} (joint {j})"),
                    "a speed > 0 (infinity for none)",
                ));
            }
        }
        Ok(())
    }
}

/// Options of a [`Stepper`]. Default: no phase stopping, no limits, the default projection.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepperOptions {
    /// Phase-stopping gain $\alpha_e \ge 0$ (per squared radian; 0: off).
    pub phase_stop_gain: f64,
    /// Joint limits (`None`: none).
    pub limits: Option<JointLimits>,
    /// Projection of joint-space goal poses ([`Goal::Pose`]).
    pub projection: ProjectionOptions,
    /// What a goal change does ([`GoalSwitch`]; default: the goal low-pass filtered with
    /// [`DEFAULT_ALPHA_G`](crate::dmp::DEFAULT_ALPHA_G), the forcing scale kept).
    pub goal_switch: GoalSwitch,
    /// Coupling terms: obstacles on a task point and a latent acceleration (`None`: none).
    pub coupling: Option<Coupling>,
}

/// A new goal while running.
#[derive(Debug, Clone, PartialEq)]
pub enum Goal {
    /// A latent goal $g$ (length $q$).
    Latent(Vec<f64>),
    /// A joint-space goal pose (length $D$), projected into the latent space by the model's
    /// own projection ([`LatentDmpModel::project_poses`]).
    Pose(Vec<f64>),
    /// A task value (a number, or a vector for a vector task); the goal of the task
    /// regression there (extrapolating if the request allowed it).
    Task(TaskValue),
}

/// What one step commands (and reports).
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// Time since the start, seconds.
    pub time: f64,
    /// Phase $\xi$ after the step.
    pub phase: f64,
    /// Phase-stopping factor $c$ used by the step (1 without feedback).
    pub phase_rate: f64,
    /// $\lVert\tilde y - y\rVert$ of the measured pose given to the step against the pose
    /// commanded before it (0 without a measurement).
    pub tracking_error: f64,
    /// Commanded pose (after the limits).
    pub positions: Vec<f64>,
    /// Commanded joint velocity, per second (after the limits).
    pub velocities: Vec<f64>,
    /// Latent position $z$.
    pub latent: Vec<f64>,
    /// Latent velocity $\dot z$, per second.
    pub latent_velocity: Vec<f64>,
    /// Joints whose position was clamped (position limit or rate limit).
    pub position_clamped: Vec<bool>,
    /// Joints whose velocity was clamped.
    pub velocity_clamped: Vec<bool>,
    /// Number of joints clamped in position or velocity.
    pub clamped: usize,
}

/// Bad input to [`Stepper::step`]; the stepper is left unchanged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StepError {
    /// The time step is not finite or not positive.
    #[error("invalid time step dt = {value}: expected a finite number of seconds > 0")]
    InvalidDt {
        /// The offending value.
        value: f64,
    },
    /// The measured pose has the wrong length.
    #[error("measured pose has {found} entries, the model has {expected} channels")]
    MeasuredLength {
        /// Pose dimension $D$.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// The measured pose has a NaN or infinite entry.
    #[error("measured pose has a non-finite value {value} at channel {index}")]
    MeasuredNonFinite {
        /// Channel.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The step would produce a non-finite latent state or pose.
    #[error("the step would give a non-finite {what}")]
    NonFinite {
        /// "latent state", "pose" or "coupling" (the coupling term itself, or the state
        /// it would give, is not finite).
        what: &'static str,
    },
}

/// Online execution of a latent DMP model (see the [module docs](self)).
///
/// Owns its data (the DMP, the mapping's matrices and a shared handle to the model), so it
/// can live anywhere, e.g. inside a Python object.
#[derive(Debug, Clone)]
pub struct Stepper {
    model: Arc<LatentDmpModel>,
    dmp: DmpStepper<'static>,
    map: PoseMap,
    /// Duration of the request at rate factor 1, seconds.
    base_duration: f64,
    tau: f64,
    extrapolate: bool,
    options: StepperOptions,
    snapshot: Snapshot,
    raw_pos: Vec<f64>,
    raw_vel: Vec<f64>,
    command: Command,
    coupler: Option<Coupler>,
    coupling_acc: Vec<f64>,
}

impl Stepper {
    /// A stepper for `req` on (a shared copy of) `model`, at $t = 0$.
    ///
    /// # Errors
    /// Invalid requests (as [`LatentDmpModel::resolve`]) or options (limits of the wrong
    /// length, lower > upper, non-positive speed limits, a negative or non-finite gain; an
    /// invalid coupling or an obstacle containing the start's task point,
    /// [`PipelineError::Coupling`]).
    pub fn new(
        model: &LatentDmpModel,
        req: &Request,
        options: StepperOptions,
    ) -> Result<Self, PipelineError> {
        Self::shared(Arc::new(model.clone()), req, options)
    }

    /// As [`Stepper::new`] on a model already shared (no copy).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::{fit::FitSpec, Method};
    /// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request, Stepper, StepperOptions};
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// use std::sync::Arc;
    /// let demos: Vec<DMatrix<f64>> = (0..2)
    ///     .map(|s| DMatrix::from_fn(10, 2, |i, j| (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
    ///     .collect();
    /// let seqs = Sequences::new(&demos).unwrap();
    /// let spec = FitSpec { method: Method::Pca, latent_dim: 1, ..FitSpec::default() };
    /// let model = Arc::new(LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap());
    /// let a = Stepper::shared(model.clone(), &Request::interpolate(0, 1, 0.0), StepperOptions::default()).unwrap();
    /// let b = Stepper::shared(model, &Request::interpolate(0, 1, 1.0), StepperOptions::default()).unwrap();
    /// assert!(a.command().positions != b.command().positions);
    /// ```
    pub fn shared(
        model: Arc<LatentDmpModel>,
        req: &Request,
        options: StepperOptions,
    ) -> Result<Self, PipelineError> {
        let d = model.data_dim();
        if !(options.phase_stop_gain >= 0.0 && options.phase_stop_gain.is_finite()) {
            return Err(PipelineError::invalid(
                "phase_stop_gain",
                options.phase_stop_gain,
                "a finite gain >= 0",
            ));
        }
        if let Some(l) = &options.limits {
            l.validate(d)?;
        }
        let (z0, g, duration) = model.resolve(req)?;
        let tau = req.tau.unwrap_or(1.0);
        let m = Modulation::default()
            .with_start(z0)
            .with_goal(g)
            .with_tau(1.0 / duration);
        let mut dmp = model.dmp.clone().into_stepper(&m)?;
        dmp.set_goal_switch(options.goal_switch)?;
        let map = PoseMap::new(&model)?;
        let q = model.latent_dim();
        let mut st = Self {
            base_duration: duration * tau,
            tau,
            extrapolate: req.extrapolate,
            options,
            snapshot: Snapshot::default(),
            raw_pos: vec![0.0; d],
            raw_vel: vec![0.0; d],
            command: Command {
                time: 0.0,
                phase: 1.0,
                phase_rate: 1.0,
                tracking_error: 0.0,
                positions: vec![0.0; d],
                velocities: vec![0.0; d],
                latent: vec![0.0; q],
                latent_velocity: vec![0.0; q],
                position_clamped: vec![false; d],
                velocity_clamped: vec![false; d],
                clamped: 0,
            },
            coupler: None,
            coupling_acc: vec![0.0; q],
            model,
            dmp,
            map,
        };
        st.dmp.save(&mut st.snapshot);
        if !st.map_state() {
            return Err(PipelineError::NonFinite { row: 0, col: 0 });
        }
        if let Some(c) = &st.options.coupling {
            let coupler = Coupler::new(&st.model, c)?;
            coupler.check_start(&st.raw_pos)?;
            st.map.select_channels(coupler.channels())?;
            st.coupler = Some(coupler);
        }
        st.command_from_raw(None, 1.0, 0.0);
        Ok(st)
    }

    /// Map the DMP state to `raw_pos`, `raw_vel`; whether all is finite.
    fn map_state(&mut self) -> bool {
        let s = self.dmp.state();
        // Lengths are fixed at construction, so the mapping cannot fail.
        let ok = self
            .map
            .map(&s.pos, &s.vel, &mut self.raw_pos, &mut self.raw_vel)
            .is_ok();
        ok && self
            .raw_pos
            .iter()
            .chain(&self.raw_vel)
            .all(|v| v.is_finite())
    }

    /// The command from `raw_pos`, `raw_vel` and the limits (`dt`: the step, for the rate
    /// limit; `None` at the start, where the position limits alone apply).
    fn command_from_raw(&mut self, dt: Option<f64>, rate: f64, err: f64) {
        let s = self.dmp.state();
        let c = &mut self.command;
        c.time = s.t;
        c.phase = s.phase;
        c.phase_rate = rate;
        c.tracking_error = err;
        c.latent.copy_from_slice(&s.pos);
        c.latent_velocity.copy_from_slice(&s.vel);
        c.clamped = 0;
        let Some(l) = &self.options.limits else {
            c.positions.copy_from_slice(&self.raw_pos);
            c.velocities.copy_from_slice(&self.raw_vel);
            return;
        };
        for j in 0..self.raw_pos.len() {
            let vmax = l.max_velocity[j];
            let mut v = self.raw_vel[j].clamp(-vmax, vmax);
            let (mut lo, mut hi) = (l.lower[j], l.upper[j]);
            if let Some(dt) = dt {
                let prev = c.positions[j];
                lo = lo.max(prev - vmax * dt);
                hi = hi.min(prev + vmax * dt);
            }
            let want = self.raw_pos[j];
            let p = want.clamp(lo, hi);
            let p_clamped = p != want;
            if (p <= l.lower[j] && v < 0.0) || (p >= l.upper[j] && v > 0.0) {
                v = 0.0;
            }
            let v_clamped = v != self.raw_vel[j];
            c.positions[j] = p;
            c.velocities[j] = v;
            c.position_clamped[j] = p_clamped;
            c.velocity_clamped[j] = v_clamped;
            c.clamped += usize::from(p_clamped || v_clamped);
        }
    }

    /// Advance by `dt` seconds; `measured` is the robot's pose now (length $D$), for phase
    /// stopping. Returns the new command.
    ///
    /// # Errors
    /// [`StepError`] for bad input or a non-finite result; the stepper is then unchanged.
    ///
    /// # Example
    /// See the [module docs](self).
    pub fn step(&mut self, dt: f64, measured: Option<&[f64]>) -> Result<&Command, StepError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StepError::InvalidDt { value: dt });
        }
        let mut err2 = 0.0;
        if let Some(y) = measured {
            let d = self.raw_pos.len();
            if y.len() != d {
                return Err(StepError::MeasuredLength {
                    expected: d,
                    found: y.len(),
                });
            }
            if let Some(index) = y.iter().position(|v| !v.is_finite()) {
                return Err(StepError::MeasuredNonFinite {
                    index,
                    value: y[index],
                });
            }
            err2 = y
                .iter()
                .zip(&self.command.positions)
                .map(|(a, b)| (a - b) * (a - b))
                .sum();
        }
        let rate = if self.options.phase_stop_gain > 0.0 && err2.is_finite() {
            phase_stop_factor(self.options.phase_stop_gain, err2)
        } else {
            1.0
        };
        self.dmp.save(&mut self.snapshot);
        let stepped = match self.coupler.as_mut() {
            None => self.dmp.step_slowed(dt, rate),
            Some(c) => {
                let duration = self.base_duration / self.tau;
                let z = &self.dmp.state().pos;
                // Lengths are fixed at construction, so the coupling cannot fail on them.
                match c.latent_acceleration(
                    &mut self.map,
                    z,
                    &self.raw_pos,
                    &self.raw_vel,
                    duration,
                ) {
                    Ok(acc) => self.coupling_acc.copy_from_slice(acc),
                    Err(_) => return Err(StepError::NonFinite { what: "coupling" }),
                }
                if self.coupling_acc.iter().any(|v| !v.is_finite()) {
                    return Err(StepError::NonFinite { what: "coupling" });
                }
                self.dmp.step_coupled(dt, rate, &self.coupling_acc)
            }
        };
        match stepped {
            Ok(_) => {}
            Err(DmpError::InvalidModulation { .. }) => {
                return Err(StepError::InvalidDt { value: dt });
            }
            Err(DmpError::NonFinite { what, .. }) if what.starts_with("coupl") => {
                self.dmp.restore(&self.snapshot);
                return Err(StepError::NonFinite { what: "coupling" });
            }
            Err(_) => {
                self.dmp.restore(&self.snapshot);
                return Err(StepError::NonFinite {
                    what: "latent state",
                });
            }
        }
        if !self.map_state() {
            self.dmp.restore(&self.snapshot);
            // Restores raw_pos/raw_vel too (they were finite before the step).
            self.map_state();
            return Err(StepError::NonFinite { what: "pose" });
        }
        self.command_from_raw(Some(dt), rate, err2.sqrt());
        Ok(&self.command)
    }

    /// Change the goal from the next step on (commanded position and velocity continuous).
    /// A task goal is resolved as [`LatentDmpModel::resolve`] resolves it: on a
    /// calibrated task map that takes about a hundred generations of the whole movement
    /// (milliseconds; call it beside the control loop's hard real-time step, not in it).
    ///
    /// # Errors
    /// Wrong lengths, non-finite values, a task value out of range without extrapolation, a
    /// model without task regression, projection failures; the stepper is then unchanged.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::{fit::FitSpec, Method};
    /// use latent_dmp::pipeline::{Goal, LatentDmpModel, ModelMeta, Request, Stepper, StepperOptions};
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let demos: Vec<DMatrix<f64>> = (0..2)
    ///     .map(|s| DMatrix::from_fn(10, 2, |i, j| (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
    ///     .collect();
    /// let seqs = Sequences::new(&demos).unwrap();
    /// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
    /// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
    /// let mut st = Stepper::new(&model, &Request::interpolate(0, 1, 0.0), StepperOptions::default()).unwrap();
    /// for _ in 0..400 { st.step(1e-3, None).unwrap(); }
    /// st.set_goal(&Goal::Pose(vec![2.0, 3.0])).unwrap();
    /// for _ in 0..4000 { st.step(1e-3, None).unwrap(); }
    /// assert!((st.command().positions[1] - 3.0).abs() < 1e-3);
    /// ```
    pub fn set_goal(&mut self, goal: &Goal) -> Result<(), PipelineError> {
        let g = match goal {
            Goal::Latent(g) => g.clone(),
            Goal::Pose(y) => {
                self.model.check_pose("goal pose", y)?;
                let (z, _) = self.model.project_poses(
                    &DMatrix::from_row_slice(1, y.len(), y),
                    &self.options.projection,
                )?;
                z.row(0).iter().copied().collect()
            }
            Goal::Task(h) => {
                if self.model.task.is_none() {
                    return Err(PipelineError::NoTaskRegression);
                }
                let mut req = Request::task(h.clone());
                req.extrapolate = self.extrapolate;
                self.model.resolve(&req)?.1
            }
        };
        self.dmp.set_goal(&g)?;
        Ok(())
    }

    /// Move the task target while running: the latent goal whose rest of the movement has
    /// the task value `value` (the punch's peak wrist height above the shoulder, the LWR
    /// flange position at rest, …), solved once, now, by continuing copies of this stepper
    /// with its coupling and limits (see [`super::adapt`] for the maths and the measure);
    /// it takes effect at the next step as [`set_goal`](Self::set_goal) does. Allocates and
    /// simulates the movement about a hundred times (milliseconds to a fraction of a
    /// second): call it beside the control loop's hard real-time step, not in it.
    ///
    /// # Errors
    /// A model without task regression or that does not measure its task, a value of the
    /// wrong dimension or out of range without extrapolation, a value the rest of the
    /// movement cannot reach within [`TASK_TOLERANCE`](super::TASK_TOLERANCE)
    /// ([`PipelineError::TaskMissed`]); the stepper is then unchanged.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::fit::FitSpec;
    /// use latent_dmp::pipeline::{Demonstrations, LatentDmpModel, LoadOptions, Request, Stepper, StepperOptions, TaskValue};
    /// use nalgebra::DMatrix;
    /// let demos: Vec<DMatrix<f64>> = (0..3)
    ///     .map(|s| DMatrix::from_fn(12, 2, |i, j| (1.0 + 0.2 * s as f64) * (i as f64 / 9.0 + j as f64).sin()))
    ///     .collect();
    /// let d = Demonstrations::from_arrays(demos, None, &LoadOptions::default(), None).unwrap()
    ///     .with_task_values(vec![0.1, 0.2, 0.3]).unwrap();
    /// let model = LatentDmpModel::fit_demonstrations(d, &FitSpec { max_iterations: 20, ..FitSpec::default() }, &Default::default(), vec![], None).unwrap();
    /// let mut st = Stepper::new(&model, &Request::interpolate(0, 2, 0.5), StepperOptions::default()).unwrap();
    /// // given task values are not measured on movements: nothing to solve for
    /// assert!(st.set_task_goal(&TaskValue::from(0.15)).is_err());
    /// ```
    pub fn set_task_goal(
        &mut self,
        value: &TaskValue,
    ) -> Result<super::adapt::Retarget, PipelineError> {
        let r = super::adapt::retarget(self, value)?;
        self.dmp.set_goal(&r.goal)?;
        Ok(r)
    }

    /// Whether the request allowed extrapolation (task goals outside the demonstrated
    /// range).
    pub fn extrapolates(&self) -> bool {
        self.extrapolate
    }

    /// Change the rate factor τ (as [`Request::tau`]: the movement lasts $T/\tau$) from the
    /// next step on; the commanded velocity is continuous.
    ///
    /// # Errors
    /// `tau` not finite or not positive; the stepper is then unchanged.
    pub fn set_tau(&mut self, tau: f64) -> Result<(), PipelineError> {
        if !(tau > 0.0 && tau.is_finite()) {
            return Err(PipelineError::invalid(
                "tau",
                tau,
                "a positive finite rate factor",
            ));
        }
        self.dmp.set_tau(tau / self.base_duration)?;
        self.tau = tau;
        Ok(())
    }

    /// Replace the obstacles of the coupling from the next step on (with the default
    /// avoidance and task point of [`Coupling::default`] if the stepper had no coupling).
    /// Allocates; call it beside the control loop's hard real-time step.
    ///
    /// # Errors
    /// [`PipelineError::Coupling`]: an invalid obstacle (naming the field), one containing
    /// the current task point, a model without a task point; the stepper is then unchanged.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::{fit::FitSpec, Method};
    /// use latent_dmp::pipeline::coupling::Obstacle;
    /// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request, Stepper, StepperOptions};
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let demos: Vec<DMatrix<f64>> = (0..2)
    ///     .map(|s| DMatrix::from_fn(10, 7, |i, j| 0.1 * (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
    ///     .collect();
    /// let seqs = Sequences::new(&demos).unwrap();
    /// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
    /// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
    /// let mut st = Stepper::new(&model, &Request::interpolate(0, 1, 0.5), StepperOptions::default()).unwrap();
    /// st.set_obstacles(&[Obstacle::sphere([0.5, 0.0, 0.5], 0.05)]).unwrap();
    /// assert!(st.set_obstacles(&[Obstacle::sphere([0.5, 0.0, 0.5], -1.0)]).is_err());
    /// st.step(1e-3, None).unwrap();
    /// ```
    pub fn set_obstacles(&mut self, obstacles: &[Obstacle]) -> Result<(), PipelineError> {
        match &mut self.coupler {
            Some(c) => c.set_obstacles(obstacles, &self.raw_pos)?,
            None => {
                let coupling = Coupling::obstacles(obstacles.to_vec());
                let c = Coupler::new(&self.model, &coupling)?;
                c.check_start(&self.raw_pos)?;
                self.map.select_channels(c.channels())?;
                self.coupler = Some(c);
            }
        }
        let scene = self.coupler.as_ref().map(|c| c.scene().clone());
        let coupling = self.options.coupling.get_or_insert_with(Coupling::default);
        if let Some(scene) = scene {
            coupling.scene = scene;
        }
        Ok(())
    }

    /// The task-space quantities of the coupling at the start of the last step (`None`
    /// without coupling).
    pub fn coupling_report(&self) -> Option<&CouplingReport> {
        self.coupler.as_ref().map(Coupler::report)
    }

    /// The latent coupling acceleration of the last step (latent units per s²; zeros without
    /// coupling).
    pub fn coupling_acceleration(&self) -> &[f64] {
        &self.coupling_acc
    }

    /// The coupler (task map, scene), if any.
    pub fn coupler(&self) -> Option<&Coupler> {
        self.coupler.as_ref()
    }

    /// The last command (at $t = 0$: the start pose, at rest).
    pub fn command(&self) -> &Command {
        &self.command
    }

    /// The latent DMP's stepper (state, goal, rate).
    pub fn dmp(&self) -> &DmpStepper<'static> {
        &self.dmp
    }

    /// The model.
    pub fn model(&self) -> &Arc<LatentDmpModel> {
        &self.model
    }

    /// The options.
    pub fn options(&self) -> &StepperOptions {
        &self.options
    }

    /// Current rate factor τ.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// Nominal duration of the movement at the current τ, seconds.
    pub fn duration(&self) -> f64 {
        self.base_duration / self.tau
    }

    /// Time since the start, seconds.
    pub fn time(&self) -> f64 {
        self.dmp.time()
    }

    /// Current phase $\xi$.
    pub fn phase(&self) -> f64 {
        self.dmp.phase()
    }

    /// Whether the phase has reached the end of the movement.
    pub fn is_done(&self) -> bool {
        self.dmp.is_done()
    }
}
