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
//! # Planned slowing (on by default)
//! A coupling, a goal switch, a faster rate or an extrapolated request can make the
//! decoded movement faster, or accelerate it harder, than anything demonstrated (coupled
//! arm movements at their own timing: 2.1× the demonstrated peak joint speed on average and
//! 15.6× a joint's demonstrated peak acceleration; coupled punches 4× and 8×). By default
//! ([`StepperOptions::speed_limit`] and [`StepperOptions::acceleration_limit`], the
//! demonstrated speeds and accelerations, [`demonstrated_speeds`] and
//! [`demonstrated_accelerations`]) the stepper follows the same path more slowly wherever
//! it would exceed them, slowing *ahead* of a turn as a planned movement does:
//!
//! 1. **On every event** — its creation, [`Stepper::set_goal`], [`Stepper::set_task_goal`],
//!    [`Stepper::set_tau`], [`Stepper::set_obstacles`] and its own re-solves — it simulates
//!    the rest of the movement at the DMP's own timing (a continuation with the coupling,
//!    on a grid of its own time $h = T/$[`PLAN_SAMPLES`], until the end of the movement
//!    and its settling: every channel below [`PLAN_REST`] of its demonstrated speed, at
//!    most [`PLAN_TAIL`] durations on) and plans the time-optimal slowing of that path
//!    under both limits ([`TimeScaling::plan_bspline`], reachability analysis; at
//!    [`PLAN_MARGIN`] of the limits), from the slowing it has now, so that the commanded
//!    velocity stays continuous. An event allocates and takes milliseconds (a punch of
//!    59 channels: about 5 ms); call it beside the control loop's hard real-time step.
//! 2. **Every step** advances the plan's own clock by `dt` and takes the DMP's own time
//!    $s$ and the slowing $\kappa = \dot s\,h$ from it (exactly as planned: constant
//!    $\ddot s$ between the plan's samples), steps the DMP on the plan's grid as far as the
//!    command needs (the continuation's own steps, so that it follows the planned path and
//!    not one integrated at other steps, which under a coupling differs), and commands the
//!    uniform quadratic B-spline of the last three grid states. The plan is that spline's:
//!    its samples are the spline's knots, midway between the grid states, where its
//!    velocity is their first difference, and between two knots its acceleration is
//!    constant, their second difference; with constant $\ddot s$ the acceleration limit is
//!    then linear along each segment, so imposed at both ends it holds all along it. The
//!    commands keep the limits however finely they sample the plan (speeds to a product of
//!    two linear functions between knots, inside [`PLAN_MARGIN`]). The commanded own time
//!    runs half a grid step behind the DMP's clock; a step allocates nothing.
//!
//! [`Command::speed_scale`] is the planned $\kappa$; [`Stepper::acceleration_excess`]
//! says whether the plan of the last event keeps the limits (about 1) or the event asked
//! the running movement for more than they allow from its speed (above 1: it then brakes
//! as hard as they allow, exceeding them until it is back within them; a sphere set just
//! ahead of a fast hand, a goal re-solved just before a turn). Between events the
//! commands follow the plan exactly; a measured pose slowing the phase (phase stopping)
//! changes the path, which the plan of the last event then fits only approximately.
//!
//! Measured in `reproduce` (second differences of the commands sampled at $T/100$, against
//! each joint's demonstrated peak acceleration): the coupled punches of the benchmark
//! ([`crate::experiments::coupling_punch`]), 24 latent and 28 joint-space movements with
//! obstacles, goals re-solved on events and height changes, keep to 0.99× at most (under
//! the online envelope: 3.5× and 2.7× on average, 8.2× and 4.4× at most) and to 0.95× the
//! family's peak speed, and the latent success rises from 50 % to 54 % (joint space 0 % to
//! 36 %: the plan spends the slowing where the path needs it). At the control step
//! ($T/1000$) the commands of coupled punches reach 0.990× too. The grid $T/500$ was chosen
//! on the benchmark's means: $T/1000$ gives the same successes and accelerations at twice
//! the cost of every event.
//!
//! [`AccelerationLimit::Off`] leaves the speed limit to the online envelope below, which
//! bounds speeds only; with both limits off the stepper runs at the DMP's own timing and
//! reproduces [`LatentDmpModel::generate`].
//!
//! # Speed envelope (with the acceleration limit off)
//! A coupling, a goal switch, a faster rate or an extrapolated request can make the
//! decoded movement faster than anything demonstrated (the coupled arm movements reached
//! 2.1× the demonstrated peak joint speed on average, the coupled punches 4×). By default
//! ([`SpeedLimit::Demonstrated`], [`StepperOptions::speed_limit`]) the stepper therefore
//! follows the same path more slowly wherever it would be faster than the demonstrations:
//! temporal scaling of the whole DMP, the time constant adapted online as a function of the
//! state (the temporal coupling of Ijspeert et al. 2013: $\tau$ multiplies every equation, so
//! that changing it changes the speed along a path and not the path; Dahlin & Karayiannidis
//! 2020 adapt it online against velocity constraints). Velocities are not clipped, which
//! would leave the commanded positions and velocities inconsistent and the dynamics
//! broken.
//!
//! The limit of channel $j$ is $\bar v_j = k\,\max\lvert\Delta y_j/\Delta t\rvert$, the
//! largest speed of the channel in the model's training poses (first differences over each
//! demonstration's own frame time, seconds), times the factor $k$
//! ([`DEFAULT_SPEED_FACTOR`] = 1), computed once per stepper ([`demonstrated_speeds`]);
//! channels that never move in the demonstrations are not limited (their decoded velocity
//! is zero to rounding). The latent DMP, its phase, its goal filter and its coupling run in
//! their own time $s$; the stepper advances $s$ by $\kappa\,dt$ per wall-clock step $dt$, with
//!
//! $$\rho = \Big(\sum_j (\dot y_j / \bar v_j)^{16}\Big)^{1/16}, \qquad
//! \kappa = \begin{cases} 1 & \rho \le a \\ \sigma(\rho)/\rho & \rho > a \end{cases}, \qquad
//! \sigma(\rho) = 1 - (1 - a)\,e^{-(\rho - a)/(1 - a)},$$
//!
//! where $\dot y = J(z)\,dz/ds$ is the decoded velocity in the DMP's own time and
//! $a$ = [`SPEED_KNEE`] = 0.9. The commanded velocity is $\kappa\dot y$, so
//! $\lvert\kappa\dot y_j\rvert \le \kappa\rho\,\bar v_j = \sigma(\rho)\,\bar v_j < \bar v_j$
//! at every command ($\rho$, a smooth maximum, is never below $\max_j\lvert\dot y_j\rvert/
//! \bar v_j$). $\kappa$ is a $C^1$ function of the state ($\sigma$ meets the identity with
//! its slope at $a$; the 16-norm is smooth where $\rho > a$), so the commanded position,
//! velocity $\kappa\dot y$ and acceleration $\kappa^2\ddot y + \dot\kappa\,\dot y$ are
//! continuous, and the path $y(s)$ is the path without the envelope: the obstacle
//! clearance, the task value and the goal are those of the unslowed movement, reached
//! later. Below $a$ of every limit the movement is unchanged. Over a step $\kappa$ is
//! taken at the step's middle, extrapolated from the last two commands (second order, the
//! same sequence for the same inputs); [`Command::speed_scale`] reports it, and a scale
//! below 1 says that the request cannot be met at its own timing. [`SpeedLimit::Off`]
//! restores the DMP's own timing (and the stepper then reproduces
//! [`LatentDmpModel::generate`]).
//!
//! **The online envelope does not bound accelerations**, which is why it is not the
//! default. Slowing by $\kappa$ divides the DMP's own $\ddot y$ by $\kappa^2$, but the
//! obstacle coupling turns the path sharply, and $\dot\kappa\,\dot y$ adds the slowing
//! itself: on the arm the coupled latent movements under the envelope alone reach 15.6×
//! (mean; 43.6× at most) a joint's demonstrated peak acceleration, the joint-space ones
//! 7.0×, Cartesian + IK 15.1× (second differences at $T/100$). Tried and not kept: the
//! $\kappa^2$ part alone online, $\kappa \le \min_j (\bar a_j / \lvert\ddot y_j\rvert)^{1/2}$
//! with $\ddot y$ from the last step, halves the arm's ratio (8.1× mean, 12.7× at most) but
//! leaves the slowing's own $\dot\kappa\,\dot y$: a bound needs the slowing planned
//! ahead, as above.
//!
//! ## What the envelope costs: measurements
//! The obstacle scenes of `reproduce` under the online envelope alone (`cargo run --release
//! --example coupling_envelope both off,1,1.25,1.5 data 1.5 7000 off`):
//! the arm's 100 scenes ([`crate::experiments::coupling`], success = no contact, flange
//! within 1 cm of the goal **at 1.5 T**, constraints) and the punches' 26
//! ([`crate::experiments::coupling_punch`], success = no contact, peak wrist height within
//! 1 cm, variance; also over $1.5\,T$), means over the solvable scenes, the default steering
//! gain; peak speeds as first differences of the samples over the largest demonstrated speed
//! of any channel. The Cartesian + IK row of the arm is the same baseline under the same
//! envelope (its IK's joint velocity):
//!
//! | envelope | arm latent: success | arm latent peak speed, mean (max) | arm joint space | arm Cartesian + IK | punch latent: success (contacts) | punch joint space |
//! |---|---|---|---|---|---|---|
//! | off | 76.3 % | 2.13× (5.12×) | 21.3 % | 98.3 % | 30 % (2) | 61.9 % |
//! | **$k = 1$ (default)** | 16.1 % | 0.90× (0.99×) | 19.4 % | 25.8 % | 45 % (0) | 0 % |
//! | $k = 1.25$ | 42.4 % | 1.13× (1.24×) | 21.3 % | 50.0 % | 20 % (2) | 0 % |
//! | $k = 1.5$ | 54.2 % | 1.32× (1.49×) | 21.3 % | 73.3 % | 30 % (3) | 0 % |
//!
//! The envelope does what it is for (no coupled arm movement above 0.99× the demonstrated
//! peak, against 5.1× without), and it costs time: the detours round the spheres move the
//! joints the demonstrations barely move (the base and the last wrist joint, whose limits
//! are 0.18 and 0.26 rad/s against 1.11 for the fastest), so slowed they are not at their
//! goal by 1.5 T (the failures are "goal"). The Cartesian + IK baseline under the same
//! envelope is as late (25.8 % against 98.3 % unlimited). Judged later (the `span` of
//! [`crate::experiments::coupling::CouplingArmConfig`], the same 2 ms steps), the slowed
//! latent movements get there: 64.5 % at 2.25 T and 91.9 % at 3 T (Cartesian + IK under the
//! envelope 82.3 % and 98.4 %), against 86.4 % at 3 T without the envelope (whose movements
//! then peak at 3.3× the demonstrated speed, mean).
//! The joint-space punch DMP commands 1.8× the largest demonstrated speed already without an
//! obstacle (the Table I forcing term in channels that barely move in the demonstrations),
//! so with the envelope its punches are slowed to a third and not at their peak by 1.5 T.
//! Larger factors buy back arm success and lose punch success, and they command speeds never
//! demonstrated; the default is therefore $k = 1$, the only factor that keeps the project's
//! rule (no default commands a speed the demonstrations never showed), and
//! [`SpeedLimit::Off`] is there for a caller who accepts the faster movement. Where the
//! coupling acts, the coupled path is the unslowed one only to the accuracy of the step (the
//! coupling is held over each step, first order in the step of the DMP's own time, which the
//! envelope shortens).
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
//!   2013, §2.4 (phase stopping), §3.1 (online goal changes); temporal scaling and coupling
//!   through $\tau$.
//! * A. Dahlin, Y. Karayiannidis, "Adaptive trajectory generation under velocity constraints
//!   using dynamical movement primitives", IEEE Control Systems Letters 4(2), 2020
//!   (the time constant adapted online to respect velocity limits).
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §III (the DMP runs in latent space; the GPLVM mean maps it to joint space).

use std::sync::Arc;

use super::adapt::{ResolveState, TaskResolve, resolve_events};
use super::coupling::{Coupler, Coupling, CouplingReport, Obstacle};
use super::retime::{AccelerationLimit, TimeScaling, planned_limits};
use super::{LatentDmpModel, PipelineError, PoseMap, Request, Target, TaskValue};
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

/// Default factor $k$ of [`SpeedLimit::Demonstrated`]: the demonstrated speeds themselves.
pub const DEFAULT_SPEED_FACTOR: f64 = 1.0;

/// Knee $a$ of the speed envelope: below $a$ times every channel's limit the movement keeps
/// the DMP's own timing (see the [module docs](self)).
pub const SPEED_KNEE: f64 = 0.9;

/// Exponent of the smooth maximum $\rho$ of the speed envelope.
const SPEED_NORM: i32 = 16;

/// The speed envelope of a [`Stepper`] (see the [module docs](self)).
///
/// # Example
/// ```
/// use latent_dmp::pipeline::{SpeedLimit, DEFAULT_SPEED_FACTOR};
/// assert_eq!(SpeedLimit::default(), SpeedLimit::Demonstrated { factor: DEFAULT_SPEED_FACTOR });
/// assert!(SpeedLimit::Demonstrated { factor: 0.0 }.validate().is_err());
/// assert!(SpeedLimit::Off.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpeedLimit {
    /// Every channel at most `factor` times its largest demonstrated speed; the movement is
    /// slowed along its path where it would be faster.
    Demonstrated {
        /// Factor $k > 0$ on the demonstrated speeds (default [`DEFAULT_SPEED_FACTOR`]).
        factor: f64,
    },
    /// No envelope: the latent DMP's own timing, whatever speed it commands.
    Off,
}

impl Default for SpeedLimit {
    /// [`SpeedLimit::Demonstrated`] with [`DEFAULT_SPEED_FACTOR`].
    fn default() -> Self {
        Self::Demonstrated {
            factor: DEFAULT_SPEED_FACTOR,
        }
    }
}

impl SpeedLimit {
    /// Check the factor.
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] naming `speed_limit` for a factor not finite or not
    /// positive.
    pub fn validate(&self) -> Result<(), PipelineError> {
        match *self {
            Self::Demonstrated { factor } if !(factor.is_finite() && factor > 0.0) => Err(
                PipelineError::invalid("speed_limit", factor, "a finite factor > 0 (or off)"),
            ),
            _ => Ok(()),
        }
    }
}

impl std::str::FromStr for SpeedLimit {
    type Err = PipelineError;

    /// `demonstrated` (the default factor), `off`, or a factor (`1.2`: 1.2 times the
    /// demonstrated speeds).
    ///
    /// ```
    /// use latent_dmp::pipeline::SpeedLimit;
    /// assert_eq!("off".parse::<SpeedLimit>().unwrap(), SpeedLimit::Off);
    /// assert_eq!("1.5".parse::<SpeedLimit>().unwrap(), SpeedLimit::Demonstrated { factor: 1.5 });
    /// assert!("-1".parse::<SpeedLimit>().unwrap_err().to_string().contains("speed_limit"));
    /// ```
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let l = match parse_limit(s, "speed_limit", "speeds", DEFAULT_SPEED_FACTOR)? {
            None => Self::Off,
            Some(factor) => Self::Demonstrated { factor },
        };
        l.validate()?;
        Ok(l)
    }
}

/// The text of a limit on the demonstrated `what` (`speeds`, `accelerations`): `off` or
/// `none` → `None`, `demonstrated` → the `default` factor, a number → that factor (checked
/// by the limit's own `validate`). The error names `field`.
pub(crate) fn parse_limit(
    s: &str,
    field: &'static str,
    what: &str,
    default: f64,
) -> Result<Option<f64>, PipelineError> {
    match s.trim() {
        "off" | "none" => Ok(None),
        "demonstrated" => Ok(Some(default)),
        t => t.parse().map(Some).map_err(|_| {
            PipelineError::invalid(
                field,
                t,
                format!("demonstrated, off, or a factor > 0 on the demonstrated {what}"),
            )
        }),
    }
}

/// The largest speed of every pose channel over the model's training poses: first
/// differences over each demonstration's frame time (its duration over its frames less
/// one), per second. Demonstrations with fewer than two poses or without a positive
/// duration are skipped.
///
/// # Example
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::{demonstrated_speeds, LatentDmpModel, ModelMeta};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(11, 2, |i, j| (s as f64 + 1.0) * (j as f64 + 1.0) * i as f64))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, latent_dim: 1, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let v = demonstrated_speeds(&model);
/// assert!((v[0] - 20.0).abs() < 1e-9 && (v[1] - 40.0).abs() < 1e-9);
/// ```
pub fn demonstrated_speeds(model: &LatentDmpModel) -> Vec<f64> {
    demonstrated_peaks(model, 1)
}

/// Per channel, the largest |first (`order` 1) or second (`order` 2) difference| of the
/// model's training poses, at each demonstration's frame time, over all demonstrations.
fn demonstrated_peaks(model: &LatentDmpModel, order: usize) -> Vec<f64> {
    let seqs = &model.training;
    let y = seqs.y();
    let mut peak = vec![0.0f64; seqs.dim()];
    for (s, meta) in model.demos.iter().enumerate().take(seqs.n_seq()) {
        let r = seqs.range(s);
        let n = r.len();
        let duration = meta.meta.duration;
        if n < order + 1 || !(duration.is_finite() && duration > 0.0) {
            continue;
        }
        let scale = ((n - 1) as f64 / duration).powi(order as i32);
        for i in r.start + 1..r.end + 1 - order {
            for (j, pj) in peak.iter_mut().enumerate() {
                let diff = if order == 1 {
                    y[(i, j)] - y[(i - 1, j)]
                } else {
                    y[(i + 1, j)] - 2.0 * y[(i, j)] + y[(i - 1, j)]
                };
                let d = (diff * scale).abs();
                if d.is_finite() {
                    *pj = pj.max(d);
                }
            }
        }
    }
    peak
}

/// Per channel, the largest acceleration of the model's demonstrations (second differences
/// of the training poses at each demonstration's frame time), the acceleration counterpart
/// of [`demonstrated_speeds`]. The speed envelope bounds speeds, not accelerations: this is
/// the yardstick the obstacle benchmarks report the commanded accelerations against
/// ([`crate::experiments::coupling`]). Second differences of recorded poses amplify the
/// recording's noise, so for motion capture this overstates what the movement itself shows.
///
/// # Example
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::stepper::demonstrated_accelerations;
/// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// // q = (s + 1) t² at 10 frames per second: acceleration 2 (s + 1)
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(11, 1, |i, _| (s as f64 + 1.0) * (i as f64 / 10.0).powi(2)))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, latent_dim: 1, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// assert!((demonstrated_accelerations(&model)[0] - 4.0).abs() < 1e-9);
/// ```
pub fn demonstrated_accelerations(model: &LatentDmpModel) -> Vec<f64> {
    demonstrated_peaks(model, 2)
}

/// The largest ratio, over the channels, of the peak acceleration of poses `q` sampled every
/// `dt` seconds (second differences) to the channel's entry of `limits`; channels whose limit
/// is below $10^{-9}$ of the largest (never accelerated in the demonstrations) are left out.
/// With `limits` = [`demonstrated_accelerations`], above 1 means a commanded acceleration
/// the demonstrations never showed.
///
/// # Example
/// ```
/// use latent_dmp::pipeline::stepper::acceleration_ratio;
/// use nalgebra::DMatrix;
/// // channel 0: 3 t² (acceleration 6) against 2; channel 1 never accelerated: left out;
/// // channel 2: 0.5 t² (acceleration 1) against 0.25
/// let dt = 0.01;
/// let q = DMatrix::from_fn(101, 3, |i, j| {
///     let t = i as f64 * dt;
///     [3.0 * t * t, t * t * t, 0.5 * t * t][j]
/// });
/// assert!((acceleration_ratio(&q, dt, &[2.0, 0.0, 0.25]) - 4.0).abs() < 1e-6);
/// assert!((acceleration_ratio(&q, dt, &[2.0, 0.0, 1.0]) - 3.0).abs() < 1e-6);
/// ```
pub fn acceleration_ratio(q: &DMatrix<f64>, dt: f64, limits: &[f64]) -> f64 {
    let top = limits.iter().copied().fold(0.0, f64::max);
    let mut m: f64 = 0.0;
    for (j, &l) in limits.iter().enumerate().take(q.ncols()) {
        if l.is_nan() || l <= 1e-9 * top {
            continue;
        }
        for i in 1..q.nrows().saturating_sub(1) {
            let a = (q[(i + 1, j)] - 2.0 * q[(i, j)] + q[(i - 1, j)]).abs() / (dt * dt);
            m = m.max(a / l);
        }
    }
    m
}

/// Options of a [`Stepper`]. Default: no phase stopping, no joint limits, the default
/// projection, the speed envelope of the demonstrations.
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
    /// The speed limit (default: the demonstrated speeds, [`SpeedLimit::default`];
    /// [`SpeedLimit::Off`]: none). With the acceleration limit it is planned with it, else
    /// it is the online envelope.
    pub speed_limit: SpeedLimit,
    /// The acceleration limit (default: the demonstrated accelerations,
    /// [`AccelerationLimit::default`]): the slowing planned on every event over the rest of
    /// the movement (see the [module docs](self)); [`AccelerationLimit::Off`]: the speed
    /// limit is the online envelope, which bounds speeds only.
    pub acceleration_limit: AccelerationLimit,
    /// When the stepper re-solves its latent goal for its task value under obstacles by
    /// itself ([`TaskResolve`], see [`super::adapt`]; default: never).
    pub task_resolve: TaskResolve,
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
    /// Time since the start, seconds (wall clock: with the speed envelope the DMP's own
    /// time, [`DmpStepper::time`], may lag behind it).
    pub time: f64,
    /// Phase $\xi$ after the step.
    pub phase: f64,
    /// Phase-stopping factor $c$ used by the step (1 without feedback).
    pub phase_rate: f64,
    /// Speed-envelope factor $\kappa \in (0, 1]$ of this command: the movement runs at
    /// $\kappa$ times the DMP's own speed (1: unslowed, and always without the envelope).
    pub speed_scale: f64,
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
    /// $1/\bar v_j$ per channel (0: not limited); empty without the envelope.
    inv_speed: Vec<f64>,
    /// $\kappa$ at the last command and at the one before.
    kappa: f64,
    kappa_prev: f64,
    /// The step before the last (for the extrapolation of $\kappa$).
    dt_prev: f64,
    /// The planned limits with an acceleration limit.
    plan_limits: Option<Arc<PlanLimits>>,
    /// The slowing planned at the last event (with an acceleration limit).
    plan: Option<Plan>,
    /// The planned stepping's grid (with an acceleration limit).
    grid: Option<Grid>,
    /// Wall-clock time since the start, seconds.
    wall_time: f64,
    /// The task value the goal was last solved for (`None`: a goal not given as one).
    task_target: Option<TaskValue>,
    resolve_state: ResolveState,
    task_resolves: usize,
}

/// Samples of the continuation a plan is made on, per duration $T$ of the movement.
pub const PLAN_SAMPLES: usize = 500;
/// Own time the continuation a plan is made on runs past the end of the movement at most,
/// in durations $T$: it stops earlier once every channel moves at less than
/// [`PLAN_REST`] of its largest demonstrated speed, at its own timing.
pub const PLAN_TAIL: f64 = 4.0;
/// The speed, as a fraction of every channel's largest demonstrated one, below which the
/// movement after its end counts as at rest (the plan's end; its last slowing is kept).
pub const PLAN_REST: f64 = 1e-2;

/// The fraction of the limits a stepper's plan keeps to at its knots: the accelerations
/// hold all along the commanded spline, the speeds only at the knots (between them to a
/// product of two linear functions), which this margin covers.
pub const PLAN_MARGIN: f64 = 0.99;

/// The per-channel limits of a stepper's plans, fixed at its creation.
#[derive(Debug, Clone, PartialEq)]
struct PlanLimits {
    /// Speeds (at [`PLAN_MARGIN`]; infinite: not limited).
    speed: Vec<f64>,
    /// Accelerations (at [`PLAN_MARGIN`]; infinite: not limited).
    accel: Vec<f64>,
    /// [`PLAN_REST`] of every channel's demonstrated speed (infinite for the channels the
    /// demonstrations never move, at most $10^{-9}$ of the fastest, which move by rounding
    /// only): the speeds below which the continuation after the end is at rest.
    rest: Vec<f64>,
}

/// A slowing planned on an event: the scaling of the knots of the continuation's B-spline,
/// and where the stepper is on it.
#[derive(Debug, Clone, PartialEq)]
struct Plan {
    /// The DMP's own time of the first sample (s).
    start: f64,
    /// The own-time step between samples (s).
    step: f64,
    /// The planned scaling of the samples.
    scaling: TimeScaling,
    /// The plan's wall-clock time now (s).
    t: f64,
    /// [`TimeScaling::acceleration_excess`] of the plan.
    excess: f64,
}

/// A state of the planned stepping: decoded pose and velocity, latent position and
/// velocity (velocities in the DMP's own time).
#[derive(Debug, Clone, Default, PartialEq)]
struct Sample {
    pos: Vec<f64>,
    vel: Vec<f64>,
    z: Vec<f64>,
    zv: Vec<f64>,
}

impl Sample {
    fn zeros(d: usize, q: usize) -> Self {
        Self {
            pos: vec![0.0; d],
            vel: vec![0.0; d],
            z: vec![0.0; q],
            zv: vec![0.0; q],
        }
    }

    fn copy_from(&mut self, o: &Sample) {
        self.pos.copy_from_slice(&o.pos);
        self.vel.copy_from_slice(&o.vel);
        self.z.copy_from_slice(&o.z);
        self.zv.copy_from_slice(&o.zv);
    }

    /// The state of `pos`, `vel` decoded from the DMP state `s`.
    fn fill(&mut self, pos: &[f64], vel: &[f64], s: &crate::dmp::stepwise::State) {
        self.pos.copy_from_slice(pos);
        self.vel.copy_from_slice(vel);
        self.z.copy_from_slice(&s.pos);
        self.zv.copy_from_slice(&s.vel);
    }
}

/// The planned stepping's grid of the DMP's own time (see [`Stepper::step`]): the states
/// `p0` at $s_k - h$ and `p1` at $s_k$, the DMP itself one grid step $h$ ahead at
/// $s_k + h$; the command at own time $s \in [s_k - h/2, s_k + h/2]$ is the uniform
/// quadratic B-spline of the three.
#[derive(Debug, Clone, Default)]
struct Grid {
    /// The DMP's own time commanded (s).
    s: f64,
    /// Own time $s_k$ of `p1` (s).
    s_k: f64,
    p0: Sample,
    p1: Sample,
    /// The interpolated command.
    out: Sample,
    /// `p0`, `p1` and the DMP before a step, for a failed one.
    saved0: Sample,
    saved1: Sample,
    snapshot: Snapshot,
}

impl Grid {
    /// `out` at $u = (s - s_k)/h + 1/2 \in [0, 1]$: the uniform quadratic B-spline of `p0`,
    /// `p1` and the state `pos`, `st` one grid step $h$ after `p1`,
    /// $C(u) = \tfrac12(1-u)^2 P_0 + (\tfrac12 + u - u^2) P_1 + \tfrac12 u^2 P_2$. It is
    /// $C^1$, its velocity $C'(u)/h$ runs linearly between the first differences, and its
    /// acceleration $(P_2 - 2P_1 + P_0)/h^2$ is the second difference the plan bounds, so
    /// that the commands keep the plan's limits however finely they sample it. (It leaves
    /// the states by at most an eighth of their second difference, $O(h^2)$.)
    fn interpolate(&mut self, u: f64, h: f64, pos: &[f64], st: &crate::dmp::stepwise::State) {
        let (b0, b1, b2) = (0.5 * (1.0 - u) * (1.0 - u), 0.5 + u - u * u, 0.5 * u * u);
        let one = |p0: &[f64], p1: &[f64], p2: &[f64], p: &mut [f64], v: &mut [f64]| {
            for j in 0..p.len() {
                p[j] = b0 * p0[j] + b1 * p1[j] + b2 * p2[j];
                v[j] = ((1.0 - u) * (p1[j] - p0[j]) + u * (p2[j] - p1[j])) / h;
            }
        };
        one(
            &self.p0.pos,
            &self.p1.pos,
            pos,
            &mut self.out.pos,
            &mut self.out.vel,
        );
        one(
            &self.p0.z,
            &self.p1.z,
            &st.pos,
            &mut self.out.z,
            &mut self.out.zv,
        );
    }
}

impl Plan {
    /// The DMP's own time and $\kappa$ at the plan's wall-clock time `t`: exactly as
    /// planned (constant $\ddot s$ between samples); after its end, on at the last
    /// sample's rate.
    fn at(&self, t: f64) -> (f64, f64) {
        let sc = &self.scaling;
        let end = sc.duration();
        let n = sc.times().len();
        if t >= end {
            let k = sc.rate(n - 1) * self.step;
            return (self.start + (n - 1) as f64 * self.step + (t - end) * k, k);
        }
        let (i, w, rate) = sc.locate(t);
        (self.start + (i as f64 + w) * self.step, rate * self.step)
    }
}

/// $1/\bar v_j$ per channel of `model` under `limit` (0: a channel not limited; empty for
/// [`SpeedLimit::Off`]), the input of [`speed_scale`].
pub(crate) fn inverse_speed_limits(model: &LatentDmpModel, limit: SpeedLimit) -> Vec<f64> {
    match limit {
        SpeedLimit::Off => Vec::new(),
        SpeedLimit::Demonstrated { factor } => demonstrated_speeds(model)
            .into_iter()
            .map(|v| {
                let l = factor * v;
                if l > 0.0 && l.is_finite() {
                    1.0 / l
                } else {
                    0.0
                }
            })
            .collect(),
    }
}

/// The speed-envelope factor $\kappa$ for the decoded velocity `vel` (DMP time) and the
/// inverse limits `inv` (see the [module docs](self)).
pub(crate) fn speed_scale(vel: &[f64], inv: &[f64]) -> f64 {
    let mut m: f64 = 0.0;
    for (v, w) in vel.iter().zip(inv) {
        m = m.max((v * w).abs());
    }
    if !(m > 0.0 && m.is_finite()) {
        return 1.0;
    }
    let mut sum = 0.0;
    for (v, w) in vel.iter().zip(inv) {
        sum += (v * w / m).powi(SPEED_NORM);
    }
    let rho = m * sum.powf(1.0 / f64::from(SPEED_NORM));
    if rho <= SPEED_KNEE {
        1.0
    } else {
        let w = 1.0 - SPEED_KNEE;
        (1.0 - w * (-(rho - SPEED_KNEE) / w).exp()) / rho
    }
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
        options.speed_limit.validate()?;
        options.acceleration_limit.validate()?;
        let plan_limits = options.acceleration_limit.factor().map(|f| {
            let (v, a) = planned_limits(&model, options.speed_limit, f);
            let margin = |l: Vec<f64>| l.into_iter().map(|x| PLAN_MARGIN * x).collect();
            let speeds = demonstrated_speeds(&model);
            let top = speeds.iter().copied().fold(0.0, f64::max);
            let rest = speeds
                .into_iter()
                .map(|v| {
                    if v > 1e-9 * top {
                        PLAN_REST * v
                    } else {
                        f64::INFINITY
                    }
                })
                .collect();
            Arc::new(PlanLimits {
                speed: margin(v),
                accel: margin(a),
                rest,
            })
        });
        let inv_speed = if plan_limits.is_some() {
            Vec::new()
        } else {
            inverse_speed_limits(&model, options.speed_limit)
        };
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
                speed_scale: 1.0,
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
            inv_speed,
            kappa: 1.0,
            kappa_prev: 1.0,
            dt_prev: 0.0,
            plan_limits,
            plan: None,
            grid: None,
            wall_time: 0.0,
            task_target: match &req.target {
                Target::Task { value } => Some(value.clone()),
                _ => None,
            },
            resolve_state: ResolveState::default(),
            task_resolves: 0,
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
        st.kappa = speed_scale(&st.raw_vel, &st.inv_speed);
        st.command_from(None, None, 1.0, 0.0);
        if st.plan_limits.is_some() {
            // the grid's first states (at rest before the start), the DMP one grid step
            // ahead of them
            let mut grid = Grid {
                p0: Sample::zeros(d, q),
                p1: Sample::zeros(d, q),
                out: Sample::zeros(d, q),
                saved0: Sample::zeros(d, q),
                saved1: Sample::zeros(d, q),
                ..Grid::default()
            };
            grid.p1.fill(&st.raw_pos, &st.raw_vel, st.dmp.state());
            grid.p1.vel.fill(0.0);
            grid.p1.zv.fill(0.0);
            grid.p0.copy_from(&grid.p1);
            grid.out.copy_from(&grid.p1);
            // the B-spline's start, u = 0 of the segment of s_k = 0: the start pose at
            // rest exactly (the commanded time half a grid step behind the DMP's clock)
            let h = st.duration() / PLAN_SAMPLES as f64;
            grid.s = -0.5 * h;
            st.dmp.save(&mut grid.snapshot);
            st.advance(h, 1.0)
                .map_err(|_| PipelineError::NonFinite { row: 1, col: 0 })?;
            st.grid = Some(grid);
            st.replan(None)?;
        }
        let grid = st.grid.take();
        st.command_from(grid.as_ref().map(|g| &g.out), None, 1.0, 0.0);
        st.grid = grid;
        st.kappa_prev = st.kappa;
        Ok(st)
    }

    /// With an acceleration limit: plan the slowing of the rest of the movement on its
    /// continuation at the DMP's own timing ([`PLAN_SAMPLES`] per duration, to
    /// [`PLAN_TAIL`] past the end), from the slowing `start` (`None`: the path's own rate
    /// where the limits allow it), and take $\kappa$ from it.
    fn replan(&mut self, start: Option<f64>) -> Result<(), PipelineError> {
        let Some(limits) = self.plan_limits.clone() else {
            return Ok(());
        };
        let Some(grid) = &self.grid else {
            return Ok(());
        };
        // The grid step: the nominal duration's at the first plan, kept after.
        let h = self
            .plan
            .as_ref()
            .map_or(self.duration() / PLAN_SAMPLES as f64, |p| p.step);
        let mut c = self.continuation();
        let tail = (PLAN_TAIL * PLAN_SAMPLES as f64).ceil() as usize;
        // bounded: the phase clock runs at the DMP's own rate in the continuation
        let most = ((1.0 - self.dmp.phase_clock()).max(0.0) * self.duration() / h).ceil() as usize
            + tail
            + 3;
        let d = self.raw_pos.len();
        crate::limits::check_memory(
            (most * d) as f64,
            || "the plan of a stepper".to_string(),
            "; ask for a longer duration or a slower rate",
        )?;
        let mut rows: Vec<f64> = Vec::with_capacity(most * d);
        rows.extend_from_slice(&grid.p0.pos);
        rows.extend_from_slice(&grid.p1.pos);
        rows.extend_from_slice(&self.raw_pos);
        let at_rest = |c: &Stepper| {
            c.raw_vel
                .iter()
                .zip(&limits.rest)
                .all(|(v, r)| v.abs() <= *r)
        };
        let mut after = 0;
        while after < tail && rows.len() < most * d && !(c.is_done() && at_rest(&c)) {
            let row = rows.len() / d;
            c.step(h, None).map_err(|e| match e {
                StepError::NonFinite { .. } => PipelineError::NonFinite { row, col: 0 },
                other => PipelineError::invalid("step", other, "a finite step"),
            })?;
            rows.extend_from_slice(&c.raw_pos);
            if c.is_done() {
                after += 1;
            }
        }
        let path = DMatrix::from_row_slice(rows.len() / d, d, &rows);
        // the plan of the B-spline the steps command: its knots midway between the rows
        let scaling = TimeScaling::plan_bspline(&path, h, &limits.speed, &limits.accel, start)?;
        let start_s = grid.s_k - 0.5 * h;
        let plan = Plan {
            start: start_s,
            step: h,
            // the commanded own time lies in the first segment
            t: scaling.time_at((grid.s - start_s) / h),
            excess: scaling.acceleration_excess() * PLAN_MARGIN,
            scaling,
        };
        self.kappa = plan.at(plan.t).1;
        self.plan = Some(plan);
        Ok(())
    }

    /// Apply the event `f` (which leaves the stepper unchanged when it fails) and plan the
    /// slowing again from the current one; the stepper is unchanged when either fails.
    fn with_replan<R>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<R, PipelineError>,
    ) -> Result<R, PipelineError> {
        if self.plan_limits.is_none() {
            return f(self);
        }
        let before = self.clone();
        let r = f(self)?;
        let kappa = self.kappa;
        if let Err(e) = self.replan(Some(kappa)) {
            *self = before;
            return Err(e);
        }
        Ok(r)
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

    /// The command from `src` (`None`: `raw_pos`, `raw_vel` and the DMP state), the speed
    /// scale and the limits (`dt`: the step, for the rate limit; `None` at the start, where
    /// the position limits alone apply).
    fn command_from(&mut self, src: Option<&Sample>, dt: Option<f64>, rate: f64, err: f64) {
        let s = self.dmp.state();
        let (pos, vel, z, zv) = match src {
            Some(o) => (&o.pos, &o.vel, &o.z, &o.zv),
            None => (&self.raw_pos, &self.raw_vel, &s.pos, &s.vel),
        };
        let k = self.kappa;
        let c = &mut self.command;
        c.time = self.wall_time;
        c.phase = s.phase;
        c.phase_rate = rate;
        c.speed_scale = k;
        c.tracking_error = err;
        c.latent.copy_from_slice(z);
        for (dst, v) in c.latent_velocity.iter_mut().zip(zv) {
            *dst = k * v;
        }
        c.clamped = 0;
        let Some(l) = &self.options.limits else {
            c.positions.copy_from_slice(pos);
            for (dst, v) in c.velocities.iter_mut().zip(vel) {
                *dst = k * v;
            }
            return;
        };
        for j in 0..pos.len() {
            let vmax = l.max_velocity[j];
            let raw_v = k * vel[j];
            let mut v = raw_v.clamp(-vmax, vmax);
            let (mut lo, mut hi) = (l.lower[j], l.upper[j]);
            if let Some(dt) = dt {
                let prev = c.positions[j];
                lo = lo.max(prev - vmax * dt);
                hi = hi.min(prev + vmax * dt);
            }
            let want = pos[j];
            let p = want.clamp(lo, hi);
            let p_clamped = p != want;
            if (p <= l.lower[j] && v < 0.0) || (p >= l.upper[j] && v > 0.0) {
                v = 0.0;
            }
            let v_clamped = v != raw_v;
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
        if self.plan.is_some() {
            self.step_planned(dt, rate)?;
        } else {
            self.step_live(dt, rate)?;
        }
        self.wall_time += dt;
        if let Some(grid) = self.grid.take() {
            self.command_from(Some(&grid.out), Some(dt), rate, err2.sqrt());
            self.grid = Some(grid);
        } else {
            self.command_from(None, Some(dt), rate, err2.sqrt());
        }
        if self.options.task_resolve.any() {
            self.resolve_on_events();
        }
        Ok(&self.command)
    }

    /// A step of the DMP itself: its own time advances by `dt` under the online speed
    /// envelope (or at its own timing).
    fn step_live(&mut self, dt: f64, rate: f64) -> Result<(), StepError> {
        // The DMP's own time advances by kappa dt, kappa at the step's middle extrapolated
        // from the last two commands (1 without the envelope).
        let ds = if self.inv_speed.is_empty() {
            dt
        } else {
            let slope = if self.dt_prev > 0.0 {
                (self.kappa - self.kappa_prev) / self.dt_prev
            } else {
                0.0
            };
            let mid = (self.kappa + 0.5 * dt * slope).clamp(0.5 * self.kappa, 1.0);
            mid * dt
        };
        self.advance(ds, rate).map_err(|e| match e {
            StepError::InvalidDt { .. } => StepError::InvalidDt { value: dt },
            e => e,
        })?;
        if !self.inv_speed.is_empty() {
            self.kappa_prev = self.kappa;
            self.kappa = speed_scale(&self.raw_vel, &self.inv_speed);
            self.dt_prev = dt;
        }
        Ok(())
    }

    /// A step along the plan: the plan's clock advances by `dt`, and the commanded own time
    /// with it as planned; the DMP is stepped on the plan's grid of its own time (the steps of the
    /// continuation the plan was made on, so that it follows the planned path) as far as
    /// the command needs, and the command is the B-spline of the grid's last three states.
    fn step_planned(&mut self, dt: f64, rate: f64) -> Result<(), StepError> {
        let (Some(plan), Some(mut grid)) = (self.plan.as_ref(), self.grid.take()) else {
            return Ok(());
        };
        let t_new = plan.t + dt;
        let (s_new, kappa) = plan.at(t_new);
        let h = plan.step;
        self.dmp.save(&mut grid.snapshot);
        grid.saved0.copy_from(&grid.p0);
        grid.saved1.copy_from(&grid.p1);
        let saved_k = grid.s_k;
        while grid.s_k + 0.5 * h < s_new {
            std::mem::swap(&mut grid.p0, &mut grid.p1);
            grid.p1.fill(&self.raw_pos, &self.raw_vel, self.dmp.state());
            grid.s_k += h;
            if let Err(e) = self.advance(h, rate) {
                self.dmp.restore(&grid.snapshot);
                self.map_state();
                grid.p0.copy_from(&grid.saved0);
                grid.p1.copy_from(&grid.saved1);
                grid.s_k = saved_k;
                self.grid = Some(grid);
                return Err(e);
            }
        }
        let u = ((s_new - grid.s_k) / h + 0.5).clamp(0.0, 1.0);
        grid.interpolate(u, h, &self.raw_pos, self.dmp.state());
        grid.s = s_new;
        self.kappa = kappa;
        self.grid = Some(grid);
        if let Some(p) = self.plan.as_mut() {
            p.t = t_new;
        }
        Ok(())
    }

    /// Advance the DMP by `ds` of its own time with the phase at `rate` (and the coupling),
    /// and map its state; the stepper is unchanged on failure.
    fn advance(&mut self, ds: f64, rate: f64) -> Result<(), StepError> {
        self.dmp.save(&mut self.snapshot);
        let stepped = match self.coupler.as_mut() {
            None => self.dmp.step_slowed(ds, rate),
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
                self.dmp.step_coupled(ds, rate, &self.coupling_acc)
            }
        };
        match stepped {
            Ok(_) => {}
            Err(DmpError::InvalidModulation { .. }) => {
                return Err(StepError::InvalidDt { value: ds });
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
        Ok(())
    }

    /// The re-solves of [`StepperOptions::task_resolve`] due at the end of this step.
    fn resolve_on_events(&mut self) {
        let (Some(c), Some(_)) = (&self.coupler, &self.task_target) else {
            return;
        };
        let n = resolve_events(
            self.options.task_resolve,
            &mut self.resolve_state,
            c.report(),
            c.scene(),
        );
        for _ in 0..n {
            let Some(value) = self.task_target.clone() else {
                return;
            };
            if self.with_replan(|st| st.retarget_to(&value, false)).is_ok() {
                self.task_resolves += 1;
            }
        }
    }

    /// The re-solves of the latent goal the stepper made by itself
    /// ([`StepperOptions::task_resolve`]).
    pub fn task_resolves(&self) -> usize {
        self.task_resolves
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
        self.with_replan(|st| st.set_goal_now(goal))
    }

    /// [`set_goal`](Self::set_goal) without planning again.
    fn set_goal_now(&mut self, goal: &Goal) -> Result<(), PipelineError> {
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
        self.task_target = match goal {
            Goal::Task(h) => Some(h.clone()),
            _ => None,
        };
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
        self.with_replan(|st| st.retarget_to(value, true))
    }

    /// [`set_task_goal`](Self::set_task_goal), with a faster goal filter allowed
    /// (`faster`, for a moving target) or only the stepper's own (the re-solves under
    /// obstacles).
    fn retarget_to(
        &mut self,
        value: &TaskValue,
        faster: bool,
    ) -> Result<super::adapt::Retarget, PipelineError> {
        let r = super::adapt::retarget(self, value, faster)?;
        let before = self.dmp.goal_switch();
        self.dmp.set_goal_switch(r.goal_switch)?;
        if let Err(e) = self.dmp.set_goal(&r.goal) {
            self.dmp.set_goal_switch(before)?;
            return Err(e.into());
        }
        self.task_target = Some(value.clone());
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
        self.with_replan(|st| {
            st.dmp.set_tau(tau / st.base_duration)?;
            st.tau = tau;
            Ok(())
        })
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
        self.with_replan(|st| st.set_obstacles_now(obstacles))
    }

    /// [`set_obstacles`](Self::set_obstacles) without planning again.
    fn set_obstacles_now(&mut self, obstacles: &[Obstacle]) -> Result<(), PipelineError> {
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

    /// Time since the start, seconds (wall clock; the DMP's own time is
    /// [`DmpStepper::time`] of [`Stepper::dmp`], behind it where the speed envelope slowed
    /// the movement).
    pub fn time(&self) -> f64 {
        self.wall_time
    }

    /// With an acceleration limit, the largest acceleration the plan of the last event
    /// commands, as a fraction of its limit (the demonstrated accelerations times the
    /// factor): at most about 1 when the rest of the movement keeps to the limits; above
    /// when the event (a goal, obstacles, a rate) asked the running movement for more than
    /// the limits allow from its current speed — it then brakes as hard as they allow, and
    /// exceeds them until its speed is back within them. `None` without an acceleration
    /// limit.
    pub fn acceleration_excess(&self) -> Option<f64> {
        self.plan.as_ref().map(|p| p.excess)
    }

    /// The speed limit of every channel, per second (`None` without the envelope;
    /// infinite for channels that never move in the demonstrations).
    pub fn speed_limits(&self) -> Option<Vec<f64>> {
        if let Some(l) = &self.plan_limits {
            return l
                .speed
                .iter()
                .any(|v| v.is_finite())
                .then(|| l.speed.iter().map(|v| v / PLAN_MARGIN).collect());
        }
        (!self.inv_speed.is_empty()).then(|| {
            self.inv_speed
                .iter()
                .map(|w| if *w > 0.0 { 1.0 / w } else { f64::INFINITY })
                .collect()
        })
    }

    /// The same stepper as a continuation for [`super::adapt`]'s re-solve: without the
    /// speed envelope (the DMP's own timing; its time as the clock) and without re-solve
    /// events; the state, goal and coupling kept.
    /// The goal switch the stepper was made with ([`StepperOptions::goal_switch`]).
    pub(crate) fn options_goal_switch(&self) -> GoalSwitch {
        self.options.goal_switch
    }

    /// [`continuation`](Self::continuation) approaching goals by `switch`.
    pub(crate) fn continuation_with(&self, switch: GoalSwitch) -> Result<Self, PipelineError> {
        let mut st = self.continuation();
        st.dmp.set_goal_switch(switch)?;
        Ok(st)
    }

    pub(crate) fn continuation(&self) -> Self {
        let mut st = self.clone();
        st.options.task_resolve = TaskResolve::default();
        st.inv_speed = Vec::new();
        st.kappa = 1.0;
        st.kappa_prev = 1.0;
        st.options.speed_limit = SpeedLimit::Off;
        st.options.acceleration_limit = AccelerationLimit::Off;
        st.plan_limits = None;
        st.plan = None;
        st.grid = None;
        st.wall_time = st.dmp.time();
        st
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
