//! Online adaptation as the command line and the Python package ask for it: obstacles from
//! rows, text and scene files; the coupled movement of a request, checked against what was
//! asked; the DMP's transformation system; and task targets that move while a
//! [`Stepper`] runs. Both front ends call these functions, so that their rules and
//! messages are one.
//!
//! # Frames
//! Obstacle coordinates are metres in the frame of the task point ([`TaskPoint`]): for
//! skeleton models the frame of the exported AMC/BVH files (the skeleton as written, root
//! translation of the body's base frame included, Y up); for LWR 4+ models (7 joint
//! channels, no body) the robot's base frame.
//!
//! # Checking a coupled movement
//! [`generate_avoiding`] steps the request's movement under the coupling
//! ([`generate_coupled`], 10 control steps per sample over the request's duration $T$) and
//! the uncoupled movement ([`LatentDmpModel::generate`], the same samples), and reports the
//! smallest clearance of both, the distance between their final task points and the
//! measured task value of the coupled movement. [`CoupledOutcome::problems`] names what the
//! coupled movement does not meet: contact with an obstacle (clearance ≤ 0), a final task
//! point more than [`TASK_TOLERANCE`] from the uncoupled movement's (the goal not reached
//! within $T$), a task value missed by more than [`TASK_TOLERANCE`]. The front ends warn,
//! or refuse under `strict` ([`PipelineError::CouplingUnmet`]); the movement returned is
//! always the coupled one. The coupled movement keeps by default to the demonstrated speeds
//! and accelerations ([`SpeedLimit`], [`AccelerationLimit`]; [`generate_avoiding_with`]
//! chooses them): where the coupling would make it faster, or turn faster, than the
//! demonstrations it follows its path more slowly, by a time scaling planned over the whole
//! movement ([`crate::pipeline::retime`]); the movement returned is then its whole path,
//! slowed, over the longer duration it takes, which the summary reports (`duration`) and
//! [`CoupledOutcome::problems`] names. With the acceleration limit off, the online envelope
//! slows it within $T$, and if that makes it reach its goal after $T$ the goal check says so.
//!
//! # Moving task targets
//! [`Stepper::set_task_goal`] re-solves the latent goal once, on the event, for the task
//! value of the *rest* of the movement: for a candidate goal $g(r)$ on the task map
//! ($r$ the map's input) a copy of the stepper continues from its current state, with its
//! coupling and limits, to $\max(T, t) + T/2$ at $T/400$ steps, and the task function is
//! evaluated on those poses followed by the pose the goal settles to, $y(g(r))$ (so that
//! "final" tasks such as the LWR flange are judged at rest and "peak" tasks such as the
//! punch's wrist height on the rest of the movement). A candidate whose rest of the movement,
//! or the pose it settles to, brings the task point into an obstacle of the stepper's
//! coupling is not a solution (a goal the avoidance would have to fight for the rest of the
//! movement; the punch scenes touched spheres after $T$ that way). One-dimensional values: the scan and
//! bisection of [`solve_nearest`] over the demonstrated range widened by its width (49 +
//! about 35 continuations); vectors: Broyden's method from $r_0 = v$ (at most 20).
//!
//! The continuations approach the new goal through the stepper's goal filter
//! ([`GoalSwitch::Filtered`], gain $\alpha_g$). A task that is met during the movement, such
//! as the punch's peak, needs the goal to have moved *before* that moment, and the default
//! gain covers only $1 - e^{-\alpha_g \Delta}$ of the switch in $\Delta$ durations (39–48 %
//! between 10 % of a jab and its peak at 35–45 %). Where the
//! stepper's own gain cannot meet the value, the search is repeated with the gain doubled,
//! up to [`RETARGET_FILTER_SPEEDUP`] times (so $2\alpha_g$, then $4\alpha_g$), and the first
//! gain that meets it is the stepper's from then on ([`Retarget::goal_switch`]); the next
//! [`Stepper::set_task_goal`] starts again from the stepper's own. The goal stays filtered,
//! so position, velocity and acceleration stay continuous, and the speed envelope still
//! bounds every joint's speed by the demonstrated one. Measured on the punch benchmark's
//! height changes at 10 % of the movement ([`crate::experiments::coupling_punch`]): 2 of the 6
//! ordered pairs of demonstrated heights are met with $\alpha_g = 2$, 4 with the faster
//! filters ($4\alpha_g$ and $2\alpha_g$ for one each). The peak joint acceleration of those
//! two was at most 1.04 times the largest of the family's uncoupled movements; one met with
//! $\alpha_g = 2$ itself reached 2.7 times (the envelope bounds speeds, not accelerations).
//! At 30 % none is met with any gain: in the three downward changes the wrist has already
//! risen above the new height, and the upward ones have too little of the rise left. The
//! re-solves under obstacles below keep the stepper's own gain:
//! with the faster ones one punch scene re-rose into its sphere after the re-solve. A value
//! missed by more than [`TASK_TOLERANCE`] with every gain is refused (the nearest value of
//! the fastest one is reported) and the stepper left unchanged.
//!
//! # Re-solving the task goal under obstacles
//! The coupling moves the movement off the path its latent goal was solved for, so the
//! task value (the punch's peak wrist height) is missed after an avoidance. With
//! [`StepperOptions::task_resolve`](super::StepperOptions::task_resolve) a [`Stepper`]
//! whose request is a task value (or that was given one since, by
//! [`Stepper::set_task_goal`] or a [`Goal::Task`]) re-solves its latent goal for that value
//! by itself, as [`Stepper::set_task_goal`] does, on these events, checked at the end of
//! every step on the coupling of that step ([`TaskResolve`]):
//! * `onset`: the first step on which the coupling acts (a nonzero task-space acceleration);
//! * `after`: once the coupling has acted, the first step on which every obstacle lies
//!   behind the task point, $(c - x)\cdot\dot x < 0$ for every obstacle centre $c$ (task
//!   point $x$, its velocity $\dot x$); once per stepper.
//!
//! A refused re-solve (the value cannot be met by the rest of the movement) leaves the goal
//! unchanged; [`Stepper::task_resolves`] counts those made. The step that makes one
//! allocates and takes milliseconds (about a hundred continuations of the movement); the
//! other steps are unchanged. Chosen on the means over the 26 full punch scenes of
//! [`crate::experiments::coupling_punch`] (20 solvable for the latent model): success 20 %
//! without a re-solve, 40 % at the onset, 40 % after the obstacle (height within 1 cm in
//! 50 % against 45 %), 35 % with both. Default: none (a stepper keeps the goal it was
//! given).
//!
//! # References
//! * A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor, S. Schaal, "Dynamical movement
//!   primitives: learning attractor models for motor behaviors", Neural Computation 25(2),
//!   2013, §3.1 (goal changes while running).
//! * C. G. Broyden, "A class of methods for solving nonlinear simultaneous equations",
//!   Mathematics of Computation 19, 1965.

use super::coupling::{
    BatchOptions, CoupledMovement, Coupler, Coupling, CouplingError, Obstacle, Scene, TaskPoint,
    generate_coupled,
};
use super::retime::AccelerationLimit;
use super::stepper::{acceleration_ratio, demonstrated_accelerations};
use super::task::solve_nearest;
use super::{
    Goal, LatentDmpModel, PipelineError, Request, SpeedLimit, Stepper, TASK_TOLERANCE, Target,
    TaskValue,
};
use crate::dmp::{Formulation, GoalSwitch};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

impl Obstacle {
    /// An obstacle from a row `[x, y, z, r]` (metres; `r = 0` for a point), validated;
    /// `index` names it in errors.
    ///
    /// ```
    /// use latent_dmp::pipeline::coupling::Obstacle;
    /// let o = Obstacle::from_row(0, &[0.4, 1.0, 0.2, 0.05]).unwrap();
    /// assert_eq!((o.centre, o.radius), ([0.4, 1.0, 0.2], 0.05));
    /// let e = Obstacle::from_row(1, &[0.4, 1.0, 0.2, -0.05]).unwrap_err();
    /// assert!(e.to_string().contains("obstacle 1: invalid radius"));
    /// ```
    ///
    /// # Errors
    /// [`CouplingError::PoseLength`] for a row of other than 4 numbers;
    /// [`CouplingError::InvalidObstacle`] naming the field for a NaN, infinite or negative
    /// radius or a non-finite centre.
    pub fn from_row(index: usize, row: &[f64]) -> Result<Self, CouplingError> {
        if row.len() != 4 {
            return Err(CouplingError::PoseLength {
                what: "obstacle (x, y, z, radius)",
                expected: 4,
                found: row.len(),
            });
        }
        let o = Obstacle::sphere([row[0], row[1], row[2]], row[3]);
        Scene::with_obstacles(vec![o])
            .validate()
            .map_err(|e| match e {
                CouplingError::InvalidObstacle {
                    field,
                    value,
                    expected,
                    ..
                } => CouplingError::InvalidObstacle {
                    index,
                    field,
                    value,
                    expected,
                },
                other => other,
            })?;
        Ok(o)
    }

    /// An obstacle from the text `x,y,z,r` (the command line's `--obstacle`).
    ///
    /// ```
    /// use latent_dmp::pipeline::coupling::Obstacle;
    /// assert_eq!(Obstacle::parse(0, "0.1, 0.2,0.3,0").unwrap(), Obstacle::point([0.1, 0.2, 0.3]));
    /// assert!(Obstacle::parse(0, "0.1,0.2,0.3").unwrap_err().to_string().contains("4"));
    /// ```
    ///
    /// # Errors
    /// [`CouplingError::Scene`] for a number that does not parse (field `obstacle`), then
    /// those of [`from_row`](Self::from_row).
    pub fn parse(index: usize, text: &str) -> Result<Self, CouplingError> {
        let row = text
            .split(',')
            .map(|t| {
                t.trim().parse::<f64>().map_err(|_| CouplingError::Scene {
                    field: "obstacle".into(),
                    message: format!(
                        "obstacle {index}: '{}' in '{text}' is not a number; expected x,y,z,r \
                         (metres, r = 0 for a point)",
                        t.trim()
                    ),
                })
            })
            .collect::<Result<Vec<f64>, _>>()?;
        Self::from_row(index, &row)
    }
}

/// The field a serde message names (`missing field `x``, `unknown field `x``).
fn serde_field(message: &str) -> String {
    ["missing field `", "unknown field `", "unknown variant `"]
        .iter()
        .find_map(|p| {
            let i = message.find(p)? + p.len();
            Some(message[i..].split('`').next()?.to_string())
        })
        .unwrap_or_default()
}

impl Scene {
    /// A scene of obstacle rows `[x, y, z, r]` with the default avoidance term and
    /// influence, validated.
    ///
    /// ```
    /// use latent_dmp::pipeline::coupling::Scene;
    /// let s = Scene::from_rows(&[vec![0.0, 1.0, 0.5, 0.05], vec![0.2, 1.0, 0.5, 0.0]]).unwrap();
    /// assert_eq!(s.obstacles.len(), 2);
    /// ```
    ///
    /// # Errors
    /// Those of [`Obstacle::from_row`], naming the row.
    pub fn from_rows(rows: &[Vec<f64>]) -> Result<Self, CouplingError> {
        let obstacles = rows
            .iter()
            .enumerate()
            .map(|(i, r)| Obstacle::from_row(i, r))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Scene::with_obstacles(obstacles))
    }

    /// Parse a JSON scene (the format of [`Scene`]) read from `file`: every error names the
    /// file, and the line, column and field where the parser stopped.
    ///
    /// ```
    /// use latent_dmp::pipeline::coupling::Scene;
    /// let e = Scene::from_json_file_text("{\n \"obstacles\": [\n  {\"centre\": [0, 1, 0]}\n ]\n}", "scene.json").unwrap_err();
    /// assert_eq!(e.to_string(), "scene: scene.json: line 3, column 23: missing field `radius` (field radius)");
    /// ```
    ///
    /// # Errors
    /// [`CouplingError::Scene`] with the field (`radius`, `centre`, `obstacles`, `kind`, …).
    pub fn from_json_file_text(text: &str, file: &str) -> Result<Self, CouplingError> {
        let s: Scene = serde_json::from_str(text).map_err(|e| {
            let raw = e.to_string();
            let message = raw
                .rsplit_once(" at line ")
                .map_or(raw.as_str(), |(m, _)| m)
                .to_string();
            let field = serde_field(&message);
            CouplingError::Scene {
                message: format!(
                    "{file}: line {}, column {}: {message}{}",
                    e.line(),
                    e.column(),
                    if field.is_empty() {
                        String::new()
                    } else {
                        format!(" (field {field})")
                    }
                ),
                field,
            }
        })?;
        s.validate().map_err(|e| {
            let field = match &e {
                CouplingError::InvalidObstacle { field, .. }
                | CouplingError::InvalidParameter { field, .. } => (*field).to_string(),
                _ => String::new(),
            };
            CouplingError::Scene {
                message: format!("{file}: {e}"),
                field,
            }
        })?;
        Ok(s)
    }

    /// Read a JSON scene file ([`from_json_file_text`](Self::from_json_file_text)).
    ///
    /// # Errors
    /// [`PipelineError::Io`] when the file cannot be read, else
    /// [`PipelineError::Coupling`] as above.
    pub fn read(path: impl AsRef<std::path::Path>) -> Result<Self, PipelineError> {
        let p = path.as_ref();
        let text = std::fs::read_to_string(p).map_err(|source| PipelineError::Io {
            file: p.display().to_string(),
            source,
        })?;
        Ok(Self::from_json_file_text(&text, &p.display().to_string())?)
    }
}

impl TaskPoint {
    /// A task point by name: `flange` (or `lwr-flange`) for the LWR 4+ flange, else a bone
    /// of the skeleton (its end), e.g. `lwrist`.
    ///
    /// ```
    /// use latent_dmp::pipeline::coupling::TaskPoint;
    /// assert_eq!(TaskPoint::named("flange"), TaskPoint::LwrFlange);
    /// assert_eq!(TaskPoint::named("rwrist"), TaskPoint::Bone("rwrist".into()));
    /// ```
    pub fn named(name: &str) -> Self {
        match name {
            "flange" | "lwr-flange" => TaskPoint::LwrFlange,
            b => TaskPoint::Bone(b.to_string()),
        }
    }
}

/// The coupling of the front ends' options: obstacle rows `[x, y, z, r]` added to the
/// obstacles of `scene` (a scene file's or dict's: its avoidance term and influence
/// apply; default [`Scene::default`]), on `point` (default [`TaskPoint::for_model`]).
/// `None` when neither rows nor a scene are given.
///
/// ```
/// use latent_dmp::pipeline::adapt::coupling_of;
/// assert!(coupling_of(&[], None, None).unwrap().is_none());
/// let c = coupling_of(&[vec![0.0, 1.0, 0.0, 0.1]], None, None).unwrap().unwrap();
/// assert_eq!(c.scene.obstacles.len(), 1);
/// ```
///
/// # Errors
/// Those of [`Scene::from_rows`] (the rows numbered after the scene's obstacles).
pub fn coupling_of(
    rows: &[Vec<f64>],
    scene: Option<Scene>,
    point: Option<TaskPoint>,
) -> Result<Option<Coupling>, CouplingError> {
    if rows.is_empty() && scene.is_none() && point.is_none() {
        return Ok(None);
    }
    let mut scene = scene.unwrap_or_default();
    let first = scene.obstacles.len();
    for (i, r) in rows.iter().enumerate() {
        scene.obstacles.push(Obstacle::from_row(first + i, r)?);
    }
    scene.validate()?;
    Ok(Some(Coupling {
        point,
        scene,
        ..Coupling::default()
    }))
}

/// The relative excess of a coupled movement's duration over the request's that
/// [`CoupledOutcome::problems`] names (1 %).
pub const DURATION_TOLERANCE: f64 = 0.01;

/// What [`generate_avoiding`] measured (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CouplingSummary {
    /// The task point's name (`lwrist`, `flange`, …).
    pub point: String,
    /// Number of obstacles.
    pub obstacles: usize,
    /// Smallest clearance of the coupled movement's task point (m; negative: inside).
    pub clearance: f64,
    /// Smallest clearance of the uncoupled movement (m).
    pub uncoupled_clearance: f64,
    /// Distance between the final task points of the coupled and the uncoupled movement (m).
    pub goal_offset: f64,
    /// Whether the coupled movement stays out of every obstacle.
    pub clear: bool,
    /// Whether its final task point is within [`TASK_TOLERANCE`] of the uncoupled one's.
    pub goal_reached: bool,
    /// Whether the task value is met (`None`: not a task request or not measured).
    pub task_reached: Option<bool>,
    /// The largest over the channels of the coupled movement's peak acceleration over the
    /// channel's demonstrated peak ([`acceleration_ratio`] against
    /// [`demonstrated_accelerations`]; above 1: faster changes of speed than any
    /// demonstration's). Bounded by the planned acceleration limit (the default; to a few
    /// percent, the accuracy of the differences), not by the online speed envelope.
    pub acceleration_ratio: f64,
    /// The same of the uncoupled movement, at the same samples.
    pub uncoupled_acceleration_ratio: f64,
    /// The smallest slowing of the coupled movement by the limits
    /// ([`CoupledMovement::min_speed_scale`]: 1 at its own timing).
    pub speed_scale: f64,
    /// Wall-clock duration of the coupled movement (s): the request's, or, slowed by the
    /// planned limits, the time its whole path takes.
    pub duration: f64,
    /// The request's duration $T$ (s).
    pub requested_duration: f64,
}

/// A coupled movement and what it meets ([`generate_avoiding`]).
#[derive(Debug, Clone)]
pub struct CoupledOutcome {
    /// The coupled movement; its [`Generated`](super::Generated) carries the measured and
    /// the requested task value, as [`LatentDmpModel::generate`]'s does.
    pub movement: CoupledMovement,
    /// The measurements.
    pub summary: CouplingSummary,
}

impl CoupledOutcome {
    /// What the coupled movement does not meet, one sentence each (empty: all met).
    pub fn problems(&self) -> Vec<String> {
        let s = &self.summary;
        let mut out = Vec::new();
        if !s.clear {
            out.push(format!(
                "the {} touches an obstacle (clearance {:.4} m; uncoupled {:.4} m)",
                s.point, s.clearance, s.uncoupled_clearance
            ));
        }
        if !s.goal_reached {
            out.push(format!(
                "the {} ends {:.4} m from the uncoupled movement's end (more than {} m): \
                 the goal is not reached within the movement's duration{}",
                s.point,
                s.goal_offset,
                TASK_TOLERANCE,
                if s.speed_scale < 1.0 {
                    format!(
                        " (slowed to {:.2} of its own speed to keep to the demonstrated speeds \
                         and accelerations)",
                        s.speed_scale
                    )
                } else {
                    String::new()
                }
            ));
        }
        if s.duration > s.requested_duration * (1.0 + DURATION_TOLERANCE) {
            out.push(format!(
                "the demonstrated speeds and accelerations slow it (to {:.2} of its own speed \
                 at most): it takes {:.3} s instead of {:.3} s",
                s.speed_scale, s.duration, s.requested_duration
            ));
        }
        if s.task_reached == Some(false)
            && let Ok(Some(m)) = self.movement.generated.check_task(false)
        {
            out.push(m.to_string());
        }
        out
    }

    /// The problems (see [`problems`](Self::problems)) to warn about; under `strict` an
    /// error if there are any.
    ///
    /// # Errors
    /// [`PipelineError::CouplingUnmet`] listing them, under `strict`.
    pub fn check(&self, strict: bool) -> Result<Vec<String>, PipelineError> {
        let p = self.problems();
        if strict && !p.is_empty() {
            return Err(PipelineError::CouplingUnmet {
                reasons: p.join("; "),
            });
        }
        Ok(p)
    }
}

/// The movement of `req` under `coupling`, `n` samples over the request's duration, with
/// its measurements against the uncoupled movement (see the [module docs](self)).
///
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::adapt::{coupling_of, generate_avoiding};
/// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 7, |i, j| 0.1 * (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let c = coupling_of(&[vec![5.0, 5.0, 5.0, 0.1]], None, None).unwrap().unwrap();
/// let out = generate_avoiding(&model, &Request::interpolate(0, 1, 0.5), &c, 10).unwrap();
/// assert!(out.summary.clear && out.summary.goal_reached);
/// // the demonstrations move at constant speed, the DMP faster half-way: slowed to them
/// let s = &out.summary;
/// assert!(s.speed_scale < 1.0 && s.duration > s.requested_duration);
/// let named = out.problems().iter().any(|p| p.contains("instead of"));
/// assert_eq!(named, s.duration > s.requested_duration * 1.01);
/// ```
///
/// # Errors
/// Invalid requests and couplings (an obstacle containing the start's task point:
/// [`CouplingError::StartInside`]); a coupling that drives the state to non-finite values
/// ([`PipelineError::Invalid`] naming `coupling`); `n < 2`.
pub fn generate_avoiding(
    model: &LatentDmpModel,
    req: &Request,
    coupling: &Coupling,
    n: usize,
) -> Result<CoupledOutcome, PipelineError> {
    generate_avoiding_with(
        model,
        req,
        coupling,
        n,
        SpeedLimit::default(),
        AccelerationLimit::default(),
    )
}

/// As [`generate_avoiding`], with the limits `speed_limit` and `acceleration_limit`
/// ([`BatchOptions`]; both off: the DMP's own timing, whatever speed and acceleration it
/// commands).
///
/// # Example
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::adapt::{coupling_of, generate_avoiding_with};
/// use latent_dmp::pipeline::retime::AccelerationLimit;
/// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request, SpeedLimit};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 7, |i, j| 0.1 * (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let c = coupling_of(&[vec![5.0, 5.0, 5.0, 0.1]], None, None).unwrap().unwrap();
/// let req = Request::interpolate(0, 1, 0.5);
/// let out = generate_avoiding_with(&model, &req, &c, 10, SpeedLimit::Off, AccelerationLimit::Off).unwrap();
/// assert!(out.summary.clear);
/// ```
///
/// # Errors
/// As [`generate_avoiding`]; an invalid factor ([`PipelineError::Invalid`] naming
/// `speed_limit` or `acceleration_limit`).
pub fn generate_avoiding_with(
    model: &LatentDmpModel,
    req: &Request,
    coupling: &Coupling,
    n: usize,
    speed_limit: SpeedLimit,
    acceleration_limit: AccelerationLimit,
) -> Result<CoupledOutcome, PipelineError> {
    let plain = model.generate(req, n)?;
    let opts = BatchOptions {
        samples: n,
        speed_limit,
        acceleration_limit,
        whole_path: true,
        ..BatchOptions::default()
    };
    let mut movement = generate_coupled(model, req, coupling, &opts).map_err(|e| match e {
        PipelineError::NonFinite { row, .. } => PipelineError::invalid(
            "coupling",
            format!("a non-finite state at sample {row}"),
            "a coupling that keeps the state finite (lower the avoidance gain)",
        ),
        other => other,
    })?;
    let point = match &coupling.point {
        Some(p) => p.clone(),
        None => TaskPoint::for_model(model)?,
    };
    let coupler = Coupler::new(model, coupling)?;
    let mut uncoupled_clearance = f64::INFINITY;
    let mut last_plain = [0.0; 3];
    for i in 0..plain.joints.nrows() {
        let y: Vec<f64> = plain.joints.row(i).iter().copied().collect();
        last_plain = coupler.point(&y)?;
        uncoupled_clearance = uncoupled_clearance.min(coupler.scene().clearance(&last_plain));
    }
    let k = movement.task_path.nrows() - 1;
    let goal_offset = (0..3)
        .map(|r| (movement.task_path[(k, r)] - last_plain[r]).powi(2))
        .sum::<f64>()
        .sqrt();
    let g = &mut movement.generated;
    g.requested_task = match &req.target {
        Target::Task { value } => Some(value.clone()),
        _ => None,
    };
    g.task_value = match model.measured_task_function() {
        Some(f) => Some(f.evaluate(&model.body, &g.joints)?),
        None => None,
    };
    let task_reached = g.task_error().map(|e| e <= TASK_TOLERANCE);
    let demonstrated = demonstrated_accelerations(model);
    let clearance = movement.min_clearance();
    let summary = CouplingSummary {
        point: match &point {
            TaskPoint::Bone(b) => b.clone(),
            TaskPoint::LwrFlange => "flange".into(),
        },
        obstacles: coupling.scene.obstacles.len(),
        clearance,
        uncoupled_clearance,
        goal_offset,
        clear: clearance > 0.0,
        goal_reached: goal_offset <= TASK_TOLERANCE,
        task_reached,
        acceleration_ratio: acceleration_ratio(
            &movement.generated.joints,
            movement.generated.frame_time,
            &demonstrated,
        ),
        uncoupled_acceleration_ratio: acceleration_ratio(
            &plain.joints,
            plain.frame_time,
            &demonstrated,
        ),
        speed_scale: movement.min_speed_scale,
        duration: movement.generated.duration,
        requested_duration: movement.nominal_duration,
    };
    Ok(CoupledOutcome { movement, summary })
}

impl LatentDmpModel {
    /// Use the transformation system `formulation` for the model's DMP: learned anew on the
    /// latent sequence the model's DMP was learned on ([`LatentDmpModel::relearn_dmp`]),
    /// the latent model, demonstrations and task map unchanged (task requests are
    /// calibrated on the new DMP's movements). Returns whether anything changed.
    ///
    /// ```
    /// use latent_dmp::dmp::Formulation;
    /// use latent_dmp::latent::{fit::FitSpec, Method};
    /// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta};
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let demos: Vec<DMatrix<f64>> = (0..2)
    ///     .map(|s| DMatrix::from_fn(10, 2, |i, j| (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
    ///     .collect();
    /// let seqs = Sequences::new(&demos).unwrap();
    /// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
    /// let mut model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
    /// assert!(model.use_formulation(Formulation::Hoffmann).unwrap());
    /// assert_eq!(model.dmp.params().formulation, Formulation::Hoffmann);
    /// assert!(!model.use_formulation(Formulation::Hoffmann).unwrap());
    /// ```
    ///
    /// # Errors
    /// A model whose DMP was improved by policy improvement (its improved weights belong to
    /// the stored formulation; [`PipelineError::Invalid`] naming `formulation`); DMP
    /// learning errors.
    pub fn use_formulation(&mut self, formulation: Formulation) -> Result<bool, PipelineError> {
        if self.dmp.params.formulation == formulation {
            return Ok(false);
        }
        if self.improvement.is_some() {
            return Err(PipelineError::invalid(
                "formulation",
                formulation.name(),
                format!(
                    "the model's own ({}): its DMP was improved and the improved weights \
                     belong to that formulation",
                    self.dmp.params.formulation.name()
                ),
            ));
        }
        self.provenance.dmp.formulation = formulation;
        self.relearn_dmp(self.dmp_source)?;
        Ok(true)
    }
}

/// When a [`Stepper`] with obstacles re-solves its latent goal for its task value by
/// itself (see the [module docs](self); default: never).
///
/// # Example
/// ```
/// use latent_dmp::pipeline::adapt::TaskResolve;
/// assert!(!TaskResolve::default().any());
/// assert!(TaskResolve::AFTER.any() && !TaskResolve::AFTER.onset);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TaskResolve {
    /// On the first step on which the coupling acts.
    pub onset: bool,
    /// Once every obstacle lies behind the task point, after the coupling has acted.
    pub after: bool,
}

impl TaskResolve {
    /// Re-solve once the obstacles are behind (what the punch scenes use).
    pub const AFTER: Self = Self {
        onset: false,
        after: true,
    };

    /// Whether any event is on.
    pub fn any(&self) -> bool {
        self.onset || self.after
    }
}

/// What a stepper remembers of the re-solve events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct ResolveState {
    /// The coupling has acted.
    acted: bool,
    /// The `after` event has fired.
    after_done: bool,
}

/// How many re-solves `rule` asks for at the end of a step whose coupling reported `rep`
/// with the obstacles of `scene`, updating `state` (see the [module docs](self)).
pub(crate) fn resolve_events(
    rule: TaskResolve,
    state: &mut ResolveState,
    rep: &super::coupling::CouplingReport,
    scene: &Scene,
) -> usize {
    let mut n = 0;
    if rep.task_acceleration != [0.0; 3] && !state.acted {
        state.acted = true;
        n += usize::from(rule.onset);
    }
    if rule.after && state.acted && !state.after_done {
        let behind = scene.obstacles.iter().all(|o| {
            (0..3)
                .map(|r| (o.centre[r] - rep.point[r]) * rep.velocity[r])
                .sum::<f64>()
                < 0.0
        });
        if behind {
            state.after_done = true;
            n += 1;
        }
    }
    n
}

/// What [`Stepper::set_task_goal`] solved.
#[derive(Debug, Clone, PartialEq)]
pub struct Retarget {
    /// The new latent goal.
    pub goal: Vec<f64>,
    /// The task value of the rest of the movement with it (as the module docs measure it).
    pub predicted: TaskValue,
    /// Its largest component difference from the requested value.
    pub miss: f64,
    /// Continuations of the movement simulated.
    pub evaluations: usize,
    /// How the stepper approaches the new goal: its own goal switch, or its goal filter
    /// made faster (at most [`RETARGET_FILTER_SPEEDUP`] times) where its own gain cannot
    /// bring the rest of the movement to the value in time.
    pub goal_switch: GoalSwitch,
}

/// Steps per movement duration of a continuation.
const RETARGET_STEPS: f64 = 400.0;

/// The largest factor by which a task-goal re-solve speeds up the stepper's goal filter
/// (gains $\alpha_g$, $2\alpha_g$, $4\alpha_g$ are tried in turn; see the [module docs](self)).
pub const RETARGET_FILTER_SPEEDUP: f64 = 4.0;

/// The latent goal for the task value `value` of the rest of `st`'s movement (see the
/// [module docs](self)), with the stepper's own goal filter and then, if `faster`, faster
/// ones; `st` is not changed.
pub(crate) fn retarget(
    st: &Stepper,
    value: &TaskValue,
    faster: bool,
) -> Result<Retarget, PipelineError> {
    let own = st.options_goal_switch();
    let switches: Vec<GoalSwitch> = match own {
        GoalSwitch::Filtered { alpha_g, scaling } if faster => {
            let mut k = 1.0;
            let mut v = Vec::new();
            while k <= RETARGET_FILTER_SPEEDUP {
                v.push(GoalSwitch::Filtered {
                    alpha_g: k * alpha_g,
                    scaling,
                });
                k *= 2.0;
            }
            v
        }
        own_switch => vec![own_switch],
    };
    let mut evaluations = 0;
    let mut missed = None;
    for switch in switches {
        let base = st.continuation_with(switch)?;
        match retarget_with(&base, value, &mut evaluations) {
            Ok(goal_predicted_miss) => {
                let (goal, predicted, miss) = goal_predicted_miss;
                return Ok(Retarget {
                    goal,
                    predicted,
                    miss,
                    evaluations,
                    goal_switch: switch,
                });
            }
            // the nearest value of the fastest filter is the one reported
            Err(e @ PipelineError::TaskMissed { .. }) => missed = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(missed.unwrap_or(PipelineError::NoTaskRegression))
}

/// The latent goal, its task value and miss for the task value `value` of the rest of the
/// continuation `base`'s movement, counting its continuations in `evaluations`.
fn retarget_with(
    base: &Stepper,
    value: &TaskValue,
    evaluations: &mut usize,
) -> Result<(Vec<f64>, TaskValue, f64), PipelineError> {
    let st = base;
    let model = st.model().clone();
    let reg = model.task.as_ref().ok_or(PipelineError::NoTaskRegression)?;
    let f = model.measured_task_function().ok_or_else(|| {
        PipelineError::invalid(
            "task goal",
            value,
            "a model that measures its task (a task function)",
        )
    })?;
    let target = value.as_slice();
    let m = reg.dim();
    if target.len() != m {
        return Err(PipelineError::Shape {
            what: "task value components".into(),
            expected: m,
            found: target.len(),
        });
    }
    let extrapolate = st.extrapolates();
    // the range check of a task request
    reg.predict(target, extrapolate)?;
    let d = model.data_dim();
    // The continuation runs in the DMP's own time, without the speed envelope: the
    // envelope changes the timing along the path, not the path the task is measured on.
    let now = st.dmp().time();
    let t_end = st.duration().max(now) + 0.5 * st.duration();
    let dt = st.duration() / RETARGET_STEPS;
    let steps = ((t_end - now) / dt).ceil().max(1.0) as usize;
    // measured task value of the rest of the movement with the goal of map input r
    // (measured task value, latent goal) of a continuation; None where it failed
    type Measured = Option<(Vec<f64>, Vec<f64>)>;
    // `clear`: a continuation whose task point touches an obstacle has failed
    let mut measure_with = |r: &[f64], clear: bool| -> Result<Measured, PipelineError> {
        *evaluations += 1;
        let g = reg.predict(r, true)?.g;
        let mut sim = base.clone();
        sim.set_goal(&Goal::Latent(g.clone()))?;
        let mut poses = DMatrix::zeros(steps + 2, d);
        poses.row_mut(0).copy_from_slice(&sim.command().positions);
        // whether the task point touches an obstacle at pose y (never without a coupling)
        let touches = |sim: &Stepper, y: &[f64]| {
            sim.coupler()
                .is_some_and(|c| c.point(y).map_or(true, |x| c.scene().clearance(&x) <= 0.0))
        };
        for i in 1..=steps {
            match sim.step(dt, None) {
                Ok(c) => poses.row_mut(i).copy_from_slice(&c.positions),
                Err(_) => return Ok(None),
            }
            if clear && touches(&sim, &sim.command().positions) {
                return Ok(None);
            }
        }
        let rest = match model.map(&DMatrix::from_row_slice(1, g.len(), &g)) {
            Ok((y, _)) => y,
            Err(_) => return Ok(None),
        };
        if clear && touches(&sim, rest.row(0).clone_owned().as_slice()) {
            return Ok(None);
        }
        poses.row_mut(steps + 1).copy_from(&rest.row(0));
        let got = f.evaluate(&model.body, &poses)?;
        Ok(Some((got.as_slice().to_vec(), g)))
    };
    let mut measure = |r: &[f64]| measure_with(r, true);
    let (best_r, _) = if m == 1 {
        let (lo, hi) = reg.range();
        let w = hi - lo;
        let h = target[0];
        let (a, b) = ((lo - w).min(h - w), (hi + w).max(h + w));
        let mut f1 = |s: f64| -> Result<f64, PipelineError> {
            Ok(measure(&[s])?.map_or(f64::NAN, |(v, _)| v[0] - h))
        };
        let (s, miss) = solve_nearest(&mut f1, a, b, 48, h)?;
        (vec![s], miss)
    } else {
        let scale = reg.scale();
        let to_r =
            |u: &DVector<f64>| -> Vec<f64> { u.iter().zip(&scale).map(|(a, s)| a * s).collect() };
        let mut resid = |u: &DVector<f64>| -> Result<Option<DVector<f64>>, PipelineError> {
            Ok(measure(&to_r(u))?.map(|(v, _)| {
                DVector::from_iterator(
                    m,
                    v.iter()
                        .zip(target)
                        .zip(&scale)
                        .map(|((a, b), s)| (a - b) / s),
                )
            }))
        };
        let u0 = DVector::from_iterator(m, target.iter().zip(&scale).map(|(a, s)| a / s));
        // a failed first continuation: judged (and refused) below
        let (u, miss) =
            super::task::broyden(u0.clone(), 20, 1e-8, &mut resid)?.unwrap_or((u0, f64::INFINITY));
        (to_r(&u), miss)
    };
    let (got, goal) = match measure(&best_r)? {
        Some(v) => v,
        None => {
            // no goal keeps the rest clear: say what the nearest one would reach
            let achieved = match measure_with(&best_r, false)? {
                Some((v, _)) => format!(
                    "{} with its task point inside an obstacle",
                    TaskValue::new(v)?
                ),
                None => "not measurable".to_string(),
            };
            return Err(PipelineError::TaskMissed {
                requested: value.to_string(),
                achieved,
                miss: f64::INFINITY,
                tolerance: TASK_TOLERANCE,
            });
        }
    };
    let miss = got
        .iter()
        .zip(target)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let predicted = TaskValue::new(got)?;
    if miss.is_nan() || miss > TASK_TOLERANCE {
        return Err(PipelineError::TaskMissed {
            requested: value.to_string(),
            achieved: predicted.to_string(),
            miss,
            tolerance: TASK_TOLERANCE,
        });
    }
    Ok((goal, predicted, miss))
}
