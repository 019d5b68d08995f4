//! Requests from optional parts: the one set of rules by which `latent-dmp generate`, the
//! Python package's `generate`/`resolve`/`stepper` and the [`Stepper`](super::Stepper) turn
//! what a caller gave into [`Request`]s, and the check of a generated movement's task value.
//!
//! A request names its movement by **exactly one** of:
//!
//! * `at` (one or several λ), with `between` = (i, j) (default: the first and the last
//!   demonstration): start, goal and duration interpolated between demonstrations i and j;
//! * a start (`z0`, a latent point, or `start_pose`, a joint-space pose projected by the
//!   model's own projection) **with** a goal (`goal` or `goal_pose`); `duration` (seconds,
//!   before τ) sets its duration, by default the first demonstration's;
//! * `task`: a value of the model's task parameter (a number, or a vector for a vector
//!   task), served by the task map (calibrated where the model measures its task);
//! * `hand_height`: the same as `task` for a model whose task parameter is the punch's peak
//!   wrist height above the shoulder (metres); refused by any other model. It is the
//!   command line's `--hand-height`, kept beside `--task` so that a height is never read as
//!   another task's value.
//!
//! `tau` (rate factor, the movement lasts $T/\tau$) and `extrapolate` (λ outside [0, 1],
//! task values outside the demonstrated range) apply to every form. Refused, each with its
//! own message ([`PipelineError::Request`]): none or several of the forms; `between` without
//! `at`; `at` with no λ; `z0` with `start_pose`, `goal` with `goal_pose`; a start without a
//! goal or a goal without a start; `duration` with `at`, `task` or `hand_height` (they give
//! their own); `hand_height` on a model whose task parameter is not the peak wrist height.
//! The values themselves (indices, λ, task range, τ, duration, lengths) are checked where
//! the request is resolved, [`LatentDmpModel::resolve`].
//!
//! **Extrapolated task values** are served along the extrapolated task map and calibrated
//! there like any other (see [`LatentDmpModel::calibrated_task_function`]), or refused with
//! the range of values the map's movements reach ([`PipelineError::TaskUnreachable`]). On
//! the three 13_17 training punches (demonstrated 0.013 … 0.093 m) 0.095 m and 0.1 m are
//! met; 0.2 m and 5 m are refused (the movements reach up to about 0.10 m).
//!
//! **Achieved task values.** Every [`Generated`] movement of a model with a measured task
//! function carries its measured task value ([`Generated::task_value`]); a task request whose
//! achieved value is more than [`TASK_TOLERANCE`] from the requested one is a [`TaskMiss`]
//! ([`Generated::check_task`]): the front ends warn, or refuse under `strict`.

use super::model::{Generated, LatentDmpModel, Request, Target};
use super::{PipelineError, TaskFunction, TaskValue};
use crate::latent::{LatentModel, ProjectionOptions};
use nalgebra::DMatrix;

/// Largest distance (the largest component difference, in the task's unit: metres for the
/// peak wrist height and the flange position) between a generated movement's measured task
/// value and the requested one that counts as met: 1 cm.
pub const TASK_TOLERANCE: f64 = 0.01;

/// The optional parts of a request, as the command line and the Python package take them
/// (see the [module docs](self) for the rules).
///
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, RequestParts, Target};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..3)
///     .map(|s| DMatrix::from_fn(10, 2, |i, j| (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// // two λ between the first and the last demonstration
/// let reqs = RequestParts { at: Some(vec![0.25, 0.75]), ..RequestParts::default() }
///     .requests(&model).unwrap();
/// assert_eq!(reqs[1].target, Target::Interpolate { i: 0, j: 2, lambda: 0.75 });
/// // a latent start with a joint-space goal, for 2 s
/// let req = RequestParts {
///     z0: Some(vec![0.0, 0.0]),
///     goal_pose: Some(vec![2.0, 3.0]),
///     duration: Some(2.0),
///     ..RequestParts::default()
/// }
/// .build(&model)
/// .unwrap();
/// assert_eq!(model.resolve(&req).unwrap().2, 2.0);
/// // a start with two goals is refused
/// let e = RequestParts { z0: Some(vec![0.0, 0.0]), goal: Some(vec![1.0, 1.0]), goal_pose: Some(vec![2.0, 3.0]), ..RequestParts::default() }
///     .build(&model)
///     .unwrap_err();
/// assert_eq!(e.to_string(), "give goal or goal_pose, not both");
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RequestParts {
    /// Demonstrations (i, j) to interpolate between (with `at`; default the first and the
    /// last).
    pub between: Option<(usize, usize)>,
    /// Interpolation parameters λ (one request each).
    pub at: Option<Vec<f64>>,
    /// Latent start.
    pub z0: Option<Vec<f64>>,
    /// Latent goal.
    pub goal: Option<Vec<f64>>,
    /// Joint-space start pose (length $D$), projected by the model.
    pub start_pose: Option<Vec<f64>>,
    /// Joint-space goal pose (length $D$), projected by the model.
    pub goal_pose: Option<Vec<f64>>,
    /// Task parameter value.
    pub task: Option<TaskValue>,
    /// Peak wrist height above the shoulder, metres (the punch's task parameter).
    pub hand_height: Option<f64>,
    /// Duration in seconds (before τ) of an explicit start and goal.
    pub duration: Option<f64>,
    /// Rate factor τ.
    pub tau: Option<f64>,
    /// Allow λ outside [0, 1] and task values outside the demonstrated range.
    pub extrapolate: bool,
}

fn refuse(reason: impl Into<String>) -> PipelineError {
    PipelineError::Request {
        reason: reason.into(),
    }
}

/// The message of a request with none or several of its forms.
pub const EXACTLY_ONE: &str = "give exactly one of: at (λ, with between (i, j)), a start (z0 or \
                               start_pose) with a goal (goal or goal_pose), task, hand_height";

impl RequestParts {
    /// The requests of the parts, one per λ (one for the other forms).
    ///
    /// # Errors
    /// [`PipelineError::Request`] for parts that do not go together (see the
    /// [module docs](self)); poses of the wrong length or that cannot be projected.
    pub fn requests<M: LatentModel>(
        self,
        model: &LatentDmpModel<M>,
    ) -> Result<Vec<Request>, PipelineError> {
        let explicit = self.z0.is_some()
            || self.goal.is_some()
            || self.start_pose.is_some()
            || self.goal_pose.is_some();
        let forms = [
            self.at.is_some(),
            explicit,
            self.task.is_some(),
            self.hand_height.is_some(),
        ]
        .iter()
        .filter(|&&b| b)
        .count();
        if forms != 1 {
            return Err(refuse(EXACTLY_ONE));
        }
        if self.between.is_some() && self.at.is_none() {
            return Err(refuse("between (i, j) needs at (λ)"));
        }
        if self.duration.is_some() && !explicit {
            return Err(refuse(
                "duration applies to a start and a goal; at, task and hand_height give their \
                 own",
            ));
        }
        let finish = |target: Target| Request {
            target,
            tau: self.tau,
            extrapolate: self.extrapolate,
        };
        if let Some(ls) = &self.at {
            if ls.is_empty() {
                return Err(refuse("at: no λ given"));
            }
            let (i, j) = self
                .between
                .unwrap_or((0, model.demos.len().saturating_sub(1)));
            return Ok(ls
                .iter()
                .map(|&lambda| finish(Target::Interpolate { i, j, lambda }))
                .collect());
        }
        if let Some(h) = self.hand_height {
            if !matches!(
                model.measured_task_function(),
                Some(TaskFunction::PeakWristHeight { .. })
            ) {
                return Err(refuse(
                    "hand_height is the peak wrist height above the shoulder, but this \
                     model's task parameter is not (give task)",
                ));
            }
            return Ok(vec![finish(Target::Task {
                value: TaskValue::from(h),
            })]);
        }
        if let Some(v) = &self.task {
            return Ok(vec![finish(Target::Task { value: v.clone() })]);
        }
        if self.z0.is_some() && self.start_pose.is_some() {
            return Err(refuse("give z0 or start_pose, not both"));
        }
        if self.goal.is_some() && self.goal_pose.is_some() {
            return Err(refuse("give goal or goal_pose, not both"));
        }
        if self.z0.is_none() && self.start_pose.is_none() {
            return Err(refuse("a goal needs a start: z0 or start_pose"));
        }
        if self.goal.is_none() && self.goal_pose.is_none() {
            return Err(refuse("a start needs a goal: goal or goal_pose"));
        }
        let duration = self.duration;
        let target = match (&self.z0, &self.start_pose, &self.goal, &self.goal_pose) {
            (None, Some(start), None, Some(goal)) => Target::Poses {
                start: start.clone(),
                goal: goal.clone(),
                duration,
            },
            _ => {
                let latent =
                    |z: &Option<Vec<f64>>, pose: &Option<Vec<f64>>, what: &str| match (z, pose) {
                        (Some(z), _) => Ok(z.clone()),
                        (None, Some(p)) => project(model, p, what),
                        (None, None) => Err(refuse(EXACTLY_ONE)),
                    };
                Target::Explicit {
                    z0: latent(&self.z0, &self.start_pose, "start pose")?,
                    g: latent(&self.goal, &self.goal_pose, "goal pose")?,
                    duration,
                }
            }
        };
        Ok(vec![finish(target)])
    }

    /// The one request of the parts.
    ///
    /// # Errors
    /// Those of [`requests`](Self::requests); several λ.
    pub fn build<M: LatentModel>(
        self,
        model: &LatentDmpModel<M>,
    ) -> Result<Request, PipelineError> {
        let mut reqs = self.requests(model)?;
        if reqs.len() != 1 {
            return Err(refuse(format!(
                "this request runs one movement: give one λ, not {}",
                reqs.len()
            )));
        }
        Ok(reqs.remove(0))
    }
}

/// The latent point of one pose by the model's own projection.
fn project<M: LatentModel>(
    model: &LatentDmpModel<M>,
    pose: &[f64],
    what: &str,
) -> Result<Vec<f64>, PipelineError> {
    model.check_pose(what, pose)?;
    let (z, _) = model.project_poses(
        &DMatrix::from_row_slice(1, pose.len(), pose),
        &ProjectionOptions::default(),
    )?;
    Ok(z.row(0).iter().copied().collect())
}

/// A task request whose generated movement's measured task value is more than
/// [`TASK_TOLERANCE`] from the requested one.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskMiss {
    /// The requested value.
    pub requested: TaskValue,
    /// The measured value of the generated movement.
    pub achieved: TaskValue,
    /// Largest component difference.
    pub miss: f64,
}

impl TaskMiss {
    /// The error of a strict request ([`PipelineError::TaskMissed`]).
    pub fn into_error(self) -> PipelineError {
        PipelineError::TaskMissed {
            requested: self.requested.to_string(),
            achieved: self.achieved.to_string(),
            miss: self.miss,
            tolerance: TASK_TOLERANCE,
        }
    }
}

impl std::fmt::Display for TaskMiss {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.clone().into_error())
    }
}

impl Generated {
    /// The distance of the achieved task value from the requested one (largest component
    /// difference), for a task request on a model that measures its task.
    pub fn task_error(&self) -> Option<f64> {
        let (r, a) = (self.requested_task.as_ref()?, self.task_value.as_ref()?);
        Some(
            r.as_slice()
                .iter()
                .zip(a.as_slice())
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max),
        )
    }

    /// The [`TaskMiss`] of a task request that missed by more than [`TASK_TOLERANCE`]
    /// (`Ok(None)`: met, or nothing to check); under `strict` the miss is an error.
    ///
    /// # Errors
    /// [`PipelineError::TaskMissed`] naming the requested and the achieved value, under
    /// `strict`.
    pub fn check_task(&self, strict: bool) -> Result<Option<TaskMiss>, PipelineError> {
        let Some(miss) = self.task_error().filter(|&e| e > TASK_TOLERANCE) else {
            return Ok(None);
        };
        let m = TaskMiss {
            requested: self.requested_task.clone().unwrap_or_else(|| 0.0.into()),
            achieved: self.task_value.clone().unwrap_or_else(|| 0.0.into()),
            miss,
        };
        if strict {
            Err(m.into_error())
        } else {
            Ok(Some(m))
        }
    }
}
