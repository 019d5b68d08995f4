//! Task presets by name and the generation of an improved model: the one place where the
//! command line's and the Python package's options become a cost, a parameter selection
//! and a request (see the [module docs](super)).
//!
//! # Presets
//! * `via-point`: a task point passes `via` $= p^\dagger$ at the fraction `at` of the
//!   movement (default 0.5). On a KUKA LWR 4+ model (7 joint channels) the point is the
//!   flange and the cost is [`ViaPoint`]'s (dmpbbo's arm demo; `via` in metres in the robot
//!   base frame; a point beyond the arm's reach is refused). On a skeleton model the point
//!   is the end of a bone (default: the point of the model's task function,
//!   [`TaskFunction::point`](crate::pipeline::TaskFunction::point)), placed by the forward kinematics of the skeleton as written into
//!   AMC/BVH files (metres, Y up, the root translation included: the frame of the exported
//!   files), and the cost is [`BoneViaPoint`]'s.
//! * [`POINT_TARGET`]: [`PointTarget`]: the task function's point reaches `target` (metres,
//!   relative to the point's origin, the skeleton's axes), by default `margin` (default
//!   0.05 m) above the highest demonstration at full extension
//!   ([`PointTarget::above_demonstrations`]).
//!
//! The searched parameters are a [`Selection`] parsed from `params` (default: every
//! latent dimension's forcing weights).
//!
//! # Staying natural
//! `variance_weight` $w_\sigma > 0$ adds the mean predictive variance of the latent model
//! along the rollout's latent trajectory, $w_\sigma \frac1N \sum_t \sigma^2(z_t)$, to either
//! preset's cost (the "stay natural" term: a GP's variance grows away from the training
//! points, so the term keeps the search where the decoded postures resemble the
//! demonstrated ones; Bitzer, Howard & Vijayakumar 2010). [`POINT_TARGET`] sets
//! [`PointTarget::variance_weight`], `via-point` wraps its cost in [`StayNatural`]. Models
//! without a predictive variance (PCA, joint space) refuse a positive weight rather than
//! ignore it.
//!
//! # Generation of an improved model
//! [`improved_generation`] chooses what a generation without a named movement gives on a
//! model carrying an [`Improvement`]: the improved movement
//! ([`LatentDmpModel::improved_request`]), or with `base` the movement before the
//! improvement (the original weights and the improvement's base request).

use nalgebra::{DMatrix, Vector3};

use super::tasks::ACCELERATION_WEIGHT;
use super::{Cost, CostFailure, ImproveError, Improvement, PointTarget, Rollout, Selection};
use super::{ViaPoint, policy::second_differences};
use crate::latent::LatentModel;
use crate::pipeline::coupling::{AnyTaskMap, TaskMap, TaskPoint};
use crate::pipeline::{LatentDmpModel, PipelineError, Request, RequestParts};

/// The name of the [`PointTarget`] preset: the task point reaches a target (named after the
/// movement it was made for, a punch at a target).
pub const POINT_TARGET: &str = "punch-target";

/// The preset names [`preset`] knows.
pub const TASK_NAMES: &str = "via-point, punch-target";

/// Default fraction of the movement at which the via-point is passed.
pub const DEFAULT_AT: f64 = 0.5;

/// Default height of the point target above the highest demonstration (m).
pub const DEFAULT_MARGIN: f64 = 0.05;

/// A task preset's options as the command line and the Python package take them (see the
/// [module docs](self)); `None` for an option not given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TaskSpec {
    /// `via-point` or [`POINT_TARGET`].
    pub task: String,
    /// Via-point (m): the robot base frame, or the frame of the exported AMC/BVH.
    pub via: Option<[f64; 3]>,
    /// When the via-point is passed, a fraction of the movement (default [`DEFAULT_AT`]).
    pub at: Option<f64>,
    /// The task point: `flange` (LWR models) or a bone's name (skeleton models); default
    /// [`TaskPoint::for_model`].
    pub point: Option<String>,
    /// Target of [`POINT_TARGET`], the task point relative to its origin (m).
    pub target: Option<[f64; 3]>,
    /// Height of the default point target above the highest demonstration (m).
    pub margin: Option<f64>,
    /// Searched parameters, a [`Selection`] list (`weights`, `weights:J`, `goal`, `start`,
    /// `tau`).
    pub params: Option<String>,
    /// Weight $w_\sigma \ge 0$ of the mean predictive variance along the latent trajectory
    /// (the "stay natural" term, see the [module docs](self)); default 0.
    pub variance_weight: Option<f64>,
}

/// A preset made by [`preset`]: its name, cost, selection and task point.
pub struct Preset {
    /// The task's name (`via-point`, [`POINT_TARGET`]), for the provenance.
    pub task: &'static str,
    /// The cost.
    pub cost: Box<dyn Cost>,
    /// The searched parameters.
    pub selection: Selection,
    /// The task point the cost measures.
    pub point: TaskPoint,
}

impl std::fmt::Debug for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Preset")
            .field("task", &self.task)
            .field("cost", &self.cost.describe())
            .field("selection", &self.selection)
            .field("point", &self.point)
            .finish()
    }
}

/// A task point by name: `flange` (or `lwr-flange`) for the LWR 4+ flange, anything else
/// a skeleton bone.
///
/// # Example
/// ```
/// use latent_dmp::pipeline::coupling::TaskPoint;
/// use latent_dmp::pipeline::improve::preset::parse_task_point;
/// assert_eq!(parse_task_point("flange"), TaskPoint::LwrFlange);
/// assert_eq!(parse_task_point("head"), TaskPoint::Bone("head".into()));
/// ```
pub fn parse_task_point(name: &str) -> TaskPoint {
    match name.trim() {
        "flange" | "lwr-flange" => TaskPoint::LwrFlange,
        bone => TaskPoint::Bone(bone.to_string()),
    }
}

fn task_error(task: &'static str, reason: impl Into<String>) -> ImproveError {
    ImproveError::Task {
        task,
        reason: reason.into(),
    }
}

/// The task point `point` (default: the model's, [`TaskPoint::for_model`]) and its map.
fn point_map(
    model: &LatentDmpModel,
    point: Option<&str>,
) -> Result<(TaskPoint, AnyTaskMap), ImproveError> {
    let p = match point {
        Some(name) => parse_task_point(name),
        None => TaskPoint::for_model(model).map_err(PipelineError::Coupling)?,
    };
    let map = p.task_map(model).map_err(PipelineError::Coupling)?;
    Ok((p, map))
}

/// The task point (`point`, default the model's) of every pose of `poses` (`N × D`), as
/// `N × 3` (metres; the robot base frame or the frame of the exported AMC/BVH).
///
/// # Errors
/// A point the model has not ([`PipelineError::Coupling`]), poses of another width.
///
/// # Example
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::improve::preset::task_points;
/// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 7, |i, j| 0.1 * (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let p = task_points(&model, None, &DMatrix::zeros(1, 7)).unwrap();
/// assert!((p[(0, 2)] - 1.1785).abs() < 1e-12); // the flange of the zero pose
/// ```
pub fn task_points(
    model: &LatentDmpModel,
    point: Option<&str>,
    poses: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ImproveError> {
    let (_, map) = point_map(model, point)?;
    points_of(&map, poses).map_err(|e| task_error("task points", e.to_string()))
}

fn points_of(map: &AnyTaskMap, poses: &DMatrix<f64>) -> Result<DMatrix<f64>, CostFailure> {
    let mut out = DMatrix::zeros(poses.nrows(), 3);
    let mut row = vec![0.0; poses.ncols()];
    for i in 0..poses.nrows() {
        for (j, r) in row.iter_mut().enumerate() {
            *r = poses[(i, j)];
        }
        let p = map.point(&row)?;
        for (c, v) in p.iter().enumerate() {
            out[(i, c)] = *v;
        }
    }
    Ok(out)
}

/// The task points of every pose of a rollout, by the map of a [`Preset`] or
/// [`task_points`]; for costs written outside the library.
///
/// # Errors
/// Poses of another width than the map's.
pub fn rollout_task_points(
    map: &AnyTaskMap,
    rollout: &Rollout<'_>,
) -> Result<DMatrix<f64>, CostFailure> {
    points_of(map, rollout.joints)
}

/// The task point map of `point` (default the model's) on `model`.
///
/// # Errors
/// As [`task_points`].
pub fn task_map(model: &LatentDmpModel, point: Option<&str>) -> Result<AnyTaskMap, ImproveError> {
    Ok(point_map(model, point)?.1)
}

/// The pose at the fraction `at` of `q`, interpolated linearly between the nearest rows
/// (as [`ViaPoint::flange_at`]).
fn pose_at(q: &DMatrix<f64>, at: f64, out: &mut Vec<f64>) -> Result<(), CostFailure> {
    if q.nrows() < 2 {
        return Err(format!(
            "a via-point needs movements of at least 2 poses, got {}",
            q.nrows()
        )
        .into());
    }
    let x = at * (q.nrows() - 1) as f64;
    let i = (x.floor() as usize).min(q.nrows() - 2);
    let f = x - i as f64;
    out.clear();
    out.extend((0..q.ncols()).map(|j| (1.0 - f) * q[(i, j)] + f * q[(i + 1, j)]));
    Ok(())
}

/// The end of a skeleton bone passes `point` (metres, the frame of the exported AMC/BVH)
/// at the fraction `at` of the movement:
///
/// $$J = \lVert p(y(t_{\text{at}})) - p^\dagger \rVert + w_a \overline{\ddot y^2} /
///   \overline{\ddot y^{*2}},$$
///
/// with $y(t_{\text{at}})$ interpolated linearly between the nearest poses, $p$ the bone's
/// end ([`crate::pipeline::coupling::SkeletonPoint`]), the mean squared pose acceleration
/// relative to the demonstrations' (so that the term does not depend on the angle unit, as
/// in [`PointTarget`]) and $w_a = 10^{-4}$. The task error is the distance.
#[derive(Debug, Clone, PartialEq)]
pub struct BoneViaPoint {
    /// The task point's map.
    pub map: AnyTaskMap,
    /// The via-point (m).
    pub point: Vector3<f64>,
    /// When, as a fraction of the movement in $[0, 1]$.
    pub at: f64,
    /// Weight $w_a$ of the relative mean squared acceleration.
    pub acceleration_weight: f64,
    /// The demonstrations' mean squared acceleration $\overline{\ddot y^{*2}}$.
    pub demonstrated_acceleration: f64,
}

impl BoneViaPoint {
    fn distance(&self, r: &Rollout<'_>) -> Result<f64, CostFailure> {
        let mut y = Vec::with_capacity(r.joints.ncols());
        pose_at(r.joints, self.at, &mut y)?;
        let p = self.map.point(&y)?;
        Ok((Vector3::from(p) - self.point).norm())
    }
}

impl Cost for BoneViaPoint {
    fn cost(&self, r: &Rollout<'_>) -> Result<f64, CostFailure> {
        let d = self.distance(r)?;
        Ok(d + self.acceleration_weight * r.mean_squared_acceleration()
            / self.demonstrated_acceleration)
    }

    fn task_error(&self, r: &Rollout<'_>) -> Option<f64> {
        self.distance(r).ok()
    }

    fn describe(&self) -> String {
        let bone = match &self.map {
            AnyTaskMap::Skeleton(s) => s.bone().to_string(),
            AnyTaskMap::Lwr(_) => "flange".into(),
        };
        format!(
            "via-point ({:.4}, {:.4}, {:.4}) m of {bone} at {} of the movement: distance + {:e} · mean squared acceleration / the demonstrations'",
            self.point.x, self.point.y, self.point.z, self.at, self.acceleration_weight
        )
    }
}

/// A cost plus the "stay natural" term $w_\sigma \frac1N \sum_t \sigma^2(z_t)$, the mean
/// predictive variance of the latent model along the rollout's latent trajectory
/// ([`Rollout::predictive_variance`]); the task error is the inner cost's.
///
/// # Example
/// ```
/// use latent_dmp::pipeline::improve::preset::StayNatural;
/// use latent_dmp::pipeline::improve::{Cost, FnCost, Rollout};
/// let c = StayNatural {
///     inner: Box::new(FnCost(|r: &Rollout<'_>| r.joints[(0, 0)].abs())),
///     weight: 0.1,
/// };
/// assert!(c.describe().ends_with("+ 1e-1 · mean predictive variance"));
/// ```
pub struct StayNatural {
    /// The task's cost.
    pub inner: Box<dyn Cost>,
    /// Weight $w_\sigma$ of the mean predictive variance.
    pub weight: f64,
}

impl StayNatural {
    /// $\frac1N \sum_t \sigma^2(z_t)$ of a rollout.
    ///
    /// # Errors
    /// A model without a predictive variance, or its failure.
    pub fn mean_variance(r: &Rollout<'_>) -> Result<f64, CostFailure> {
        match r.predictive_variance()? {
            Some(v) => Ok(v.mean()),
            None => Err(
                "the stay-natural term needs a latent model with a predictive \
                         variance (the GPLVM family)"
                    .into(),
            ),
        }
    }
}

impl Cost for StayNatural {
    fn cost(&self, r: &Rollout<'_>) -> Result<f64, CostFailure> {
        Ok(self.cost_and_error(r)?.0)
    }

    fn cost_and_error(&self, r: &Rollout<'_>) -> Result<(f64, Option<f64>), CostFailure> {
        let (c, e) = self.inner.cost_and_error(r)?;
        Ok((c + self.weight * Self::mean_variance(r)?, e))
    }

    fn task_error(&self, r: &Rollout<'_>) -> Option<f64> {
        self.inner.task_error(r)
    }

    fn describe(&self) -> String {
        format!(
            "{} + {:e} · mean predictive variance",
            self.inner.describe(),
            self.weight
        )
    }

    fn parallel(&self) -> bool {
        self.inner.parallel()
    }
}

/// The checked `variance_weight` of `spec` (0 when not given).
fn variance_weight(model: &LatentDmpModel, spec: &TaskSpec) -> Result<f64, ImproveError> {
    let w = spec.variance_weight.unwrap_or(0.0);
    if !(w.is_finite() && w >= 0.0) {
        return Err(ImproveError::InvalidSetting {
            name: "variance_weight (--variance-weight)",
            value: w,
            expected: "a finite number ≥ 0",
        });
    }
    if w > 0.0 {
        let z = model.latent.latent_points();
        let probe = z.rows(0, z.nrows().min(1)).into_owned();
        if model
            .latent
            .predictive_variance(&probe)
            .map_err(PipelineError::from)?
            .is_none()
        {
            return Err(task_error(
                "stay natural",
                format!(
                    "variance_weight = {w}: the model's latent space ({}) has no predictive \
                     variance; fit a GPLVM-family model or leave the weight at 0",
                    model.latent.name()
                ),
            ));
        }
    }
    Ok(w)
}

/// The demonstrations' mean squared pose acceleration (second differences), 1 when it is 0.
fn demonstrated_acceleration(model: &LatentDmpModel) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    let mut acc = DMatrix::zeros(0, 0);
    for (s, demo) in model.demos.iter().enumerate() {
        let y = model.training.sequence(s);
        let dt = demo.meta.duration / (y.nrows().max(2) - 1) as f64;
        second_differences(&y, dt, &mut acc);
        sum += acc.iter().map(|a| a * a).sum::<f64>();
        n += acc.len();
    }
    if n > 0 && sum > 0.0 && sum.is_finite() {
        sum / n as f64
    } else {
        1.0
    }
}

/// The cost, selection and task point of a preset (see the [module docs](self)).
///
/// # Errors
/// An unknown task ([`ImproveError::Task`]) or selection
/// ([`ImproveError::UnknownSelection`]); a missing via-point; options of the other task;
/// a non-finite coordinate or `at` outside $[0, 1]$ ([`ImproveError::InvalidSetting`]); a
/// via-point beyond the LWR's reach ([`ImproveError::Unreachable`]); a task point the
/// model has not.
///
/// # Example
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::improve::preset::{preset, TaskSpec};
/// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 7, |i, j| 0.1 * (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let task = TaskSpec { task: "via-point".into(), via: Some([0.5, 0.0, 0.6]), ..TaskSpec::default() };
/// let p = preset(&model, &task).unwrap();
/// assert_eq!(p.task, "via-point");
/// let far = TaskSpec { via: Some([3.0, 0.0, 0.6]), ..task };
/// assert!(preset(&model, &far).unwrap_err().to_string().contains("reaches"));
/// ```
pub fn preset(model: &LatentDmpModel, spec: &TaskSpec) -> Result<Preset, ImproveError> {
    let selection: Selection = match &spec.params {
        Some(p) => p.parse()?,
        None => Selection::default(),
    };
    if let Some(x) = spec
        .via
        .iter()
        .chain(&spec.target)
        .flatten()
        .copied()
        .find(|x| !x.is_finite())
    {
        return Err(ImproveError::InvalidSetting {
            name: "task coordinate",
            value: x,
            expected: "finite metres",
        });
    }
    let w_sigma = variance_weight(model, spec)?;
    match spec.task.trim() {
        "via-point" => {
            if spec.target.is_some() || spec.margin.is_some() {
                return Err(task_error(
                    "via-point",
                    format!(
                        "a target and a margin are options of {POINT_TARGET}; give the \
                         via-point (via = x,y,z)"
                    ),
                ));
            }
            let via = spec.via.ok_or_else(|| {
                task_error(
                    "via-point",
                    "no via-point: give via = x,y,z (metres; the robot base frame, or the \
                     frame of the exported AMC/BVH for skeletons)",
                )
            })?;
            let at = spec.at.unwrap_or(DEFAULT_AT);
            let (point, map) = point_map(model, spec.point.as_deref())?;
            let mut cost: Box<dyn Cost> = match map {
                AnyTaskMap::Lwr(_) => Box::new(ViaPoint::new(Vector3::from(via), at)?),
                map @ AnyTaskMap::Skeleton(_) => {
                    // the same checks of `at` as the flange's via-point
                    if !(0.0..=1.0).contains(&at) {
                        return Err(ImproveError::InvalidSetting {
                            name: "via-point time (--at)",
                            value: at,
                            expected: "a fraction of the movement in [0, 1]",
                        });
                    }
                    Box::new(BoneViaPoint {
                        map,
                        point: Vector3::from(via),
                        at,
                        acceleration_weight: ACCELERATION_WEIGHT,
                        demonstrated_acceleration: demonstrated_acceleration(model),
                    })
                }
            };
            if w_sigma > 0.0 {
                cost = Box::new(StayNatural {
                    inner: cost,
                    weight: w_sigma,
                });
            }
            Ok(Preset {
                task: "via-point",
                cost,
                selection,
                point,
            })
        }
        POINT_TARGET => {
            if spec.via.is_some() || spec.at.is_some() || spec.point.is_some() {
                return Err(task_error(
                    POINT_TARGET,
                    "via, at and point are options of via-point; the target is one for the \
                     point of the model's task function (give target = x,y,z or margin)",
                ));
            }
            let mut cost = PointTarget::above_demonstrations(
                model,
                spec.margin.unwrap_or(DEFAULT_MARGIN),
                POINT_TARGET,
            )?;
            if let Some(t) = spec.target {
                if spec.margin.is_some() {
                    return Err(task_error(POINT_TARGET, "give target or margin, not both"));
                }
                cost.target = Vector3::from(t);
            }
            cost.variance_weight = w_sigma;
            let point = TaskPoint::Bone(cost.point.bone.into());
            Ok(Preset {
                task: POINT_TARGET,
                cost: Box::new(cost),
                selection,
                point,
            })
        }
        other => Err(task_error(
            "preset",
            format!("unknown task {other:?}: expected one of {TASK_NAMES}"),
        )),
    }
}

/// Which movement a generation gives on a model with an improvement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Generation {
    /// The model has no improvement: its movements as they are.
    Plain,
    /// The improved DMP (the default on an improved model).
    Improved,
    /// The DMP before the improvement (`base`).
    Base,
}

impl Generation {
    /// `plain`, `improved` or `base`.
    pub fn name(self) -> &'static str {
        match self {
            Generation::Plain => "plain",
            Generation::Improved => "improved",
            Generation::Base => "base",
        }
    }
}

/// Whether `parts` names a movement (any of its forms; `tau` and `extrapolate` alone do
/// not).
fn names_movement(parts: &RequestParts) -> bool {
    parts.between.is_some()
        || parts.at.is_some()
        || parts.z0.is_some()
        || parts.goal.is_some()
        || parts.start_pose.is_some()
        || parts.goal_pose.is_some()
        || parts.task.is_some()
        || parts.hand_height.is_some()
        || parts.duration.is_some()
}

/// The model and the requests of a generation from `parts` on `model` (see the
/// [module docs](self)): on a model with an improvement, parts that name no movement give
/// the improved movement (with `base`: the base movement of the improvement, generated with
/// the weights before it), `tau` applied on top; parts that name a movement give it with
/// the improved weights (with `base`: the original ones). Returns the model to generate
/// with (`None`: `model` itself) and which kind of movement it is.
///
/// # Errors
/// `base` on a model without an improvement; the errors of [`RequestParts::requests`].
///
/// # Example
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::improve::preset::{improved_generation, Generation};
/// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, RequestParts};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 2, |i, j| (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let parts = RequestParts { at: Some(vec![0.5]), ..RequestParts::default() };
/// let (m, reqs, which) = improved_generation(&model, &parts, false).unwrap();
/// assert!(m.is_none() && reqs.len() == 1 && which == Generation::Plain);
/// assert!(improved_generation(&model, &parts, true).is_err());
/// ```
pub fn improved_generation(
    model: &LatentDmpModel,
    parts: &RequestParts,
    base: bool,
) -> Result<(Option<LatentDmpModel>, Vec<Request>, Generation), ImproveError> {
    let Some(imp) = model.improvement.as_ref() else {
        if base {
            return Err(task_error(
                "generate",
                "the base movement was asked for, but the model carries no improvement",
            ));
        }
        return Ok((None, parts.clone().requests(model)?, Generation::Plain));
    };
    let with_tau = |mut r: Request| {
        if let Some(t) = parts.tau {
            r.tau = Some(r.tau.unwrap_or(1.0) * t);
        }
        r.extrapolate |= parts.extrapolate;
        r
    };
    if base {
        let m = unimproved(model, imp)?;
        let reqs = if names_movement(parts) {
            parts.clone().requests(&m)?
        } else {
            vec![with_tau(imp.request.clone())]
        };
        return Ok((Some(m), reqs, Generation::Base));
    }
    let reqs = if names_movement(parts) {
        parts.clone().requests(model)?
    } else {
        let r = model.improved_request().ok_or_else(|| {
            task_error(
                "generate",
                "the model has an improvement but no demonstrations",
            )
        })?;
        vec![with_tau(r)]
    };
    Ok((None, reqs, Generation::Improved))
}

/// `model` with the weights before `imp` and no improvement record.
fn unimproved(model: &LatentDmpModel, imp: &Improvement) -> Result<LatentDmpModel, ImproveError> {
    let mut m = model.clone();
    m.dmp = m
        .dmp
        .with_weights(imp.original_weights.clone())
        .map_err(PipelineError::from)?;
    m.improvement = None;
    Ok(m)
}
