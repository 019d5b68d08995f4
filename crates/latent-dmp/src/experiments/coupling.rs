//! Obstacle avoidance on the arm (Fig. 6 data set): a latent DMP coupled through the decoder
//! and the LWR flange, against a joint-space DMP coupled through the kinematic Jacobian.
//!
//! A model is fitted on every $(w+1)$-th of the data set's upward movements (width $w$, the
//! Fig. 6 layout). For each of `scenes` random scenes (fixed seed): a request interpolating
//! two neighbouring demonstrations at a random λ, and one sphere of radius
//! $r \sim U[r_{\min}, r_{\max}]$ centred on the *unperturbed* flange path at a random phase
//! $\varphi \sim U[\varphi_{\min}, \varphi_{\max}]$ of the movement (so the uncoupled movement
//! collides). The coupled movement ([`generate_coupled`], 2 ms steps) runs to $1.5\,T$
//! (`span`), by default within the demonstrated joint speeds and accelerations
//! ([`CouplingArmConfig::speed_limit`], [`CouplingArmConfig::acceleration_limit`]: the path
//! slowed by the time-optimal scaling planned over the movement, [`TimeScaling`](crate::pipeline::retime::TimeScaling); with the
//! acceleration limit off, the stepper's online speed envelope alone).
//!
//! Success: no flange–obstacle contact at any sample, the flange at $1.5\,T$ within 1 cm of
//! the unperturbed movement's flange at $1.5\,T$ (its goal, reached by then), and the Fig. 6 task constraints at every sample
//! (swivel within 5° of the data set's, tool orientation within 5°;
//! [`crate::kinematics::arm_score`]'s margins). Reported besides: the minimum clearance, the
//! path-length ratio (coupled / unperturbed flange path over $[0, 1.5\,T]$) and the peak joint
//! speed (finite differences of the samples) against the demonstrations' peak. Scenes whose
//! sphere contains the start or the unperturbed end cannot be solved by a movement to that
//! end; they are marked `unavoidable` and left out of the rates (means over the generated
//! movements; a movement that could not be generated counts as a failure with its error).
//!
//! The joint-space baseline is the identity "latent" model ([`Method::Joint`]): its DMP runs
//! on the joints, and the same pull-back goes through the kinematic Jacobian alone. The
//! Cartesian baseline ([`CARTESIAN_IK`], what a user of a Cartesian DMP library builds) is a
//! DMP on the flange position learned from the ground-truth movement of the request, with
//! the same coupling on a point free in every direction (the tie-break towards the centroid
//! of the demonstrated flange positions) and the analytic IK at the data set's swivel angle
//! and tool orientation: it knows the IK, the latent model learned the constraint. It runs
//! twice: unlimited, as a user of a Cartesian DMP library runs it, and under the same limits
//! as the other rows ([`CARTESIAN_IK_ENVELOPE`], the demonstrated speed and acceleration of
//! every joint; the like-for-like row): its IK's joint path planned by the same time
//! scaling, or, with the acceleration limit off, its time slowed online by the stepper's
//! factor for the IK's joint velocity.
//!
//! Each method's scenes run in parallel (`parallel` feature), collected in scene order;
//! the result does not depend on the thread count (the per-step wall times aside).

pub use super::results::{
    CouplingArmResult, CouplingFigureScene, CouplingMethodSummary, CouplingSceneRow,
};
use super::{ExperimentError, job_seed, map_collect};
use crate::dmp::{Dmp, Modulation};
use crate::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
use crate::kinematics::arm_score::{SuccessMargins, wrap_angle};
use crate::latent::Method;
use crate::latent::fit::FitSpec;
use crate::pipeline::coupling::{
    Avoidance, BatchOptions, CoupledMovement, Coupling, DEFAULT_INFLUENCE, Obstacle, Reach, Scene,
    TaskPoint, generate_coupled,
};
use crate::pipeline::retime::{AccelerationLimit, plan_for_output, planned_limits, upsample};
use crate::pipeline::stepper::{
    acceleration_ratio, demonstrated_accelerations, inverse_speed_limits, speed_scale,
};
use crate::pipeline::{LatentDmpModel, ModelMeta, Request, SpeedLimit};
use nalgebra::{DMatrix, Isometry3, Matrix3, Translation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use std::time::Instant;

/// Name of the Cartesian DMP + analytic IK baseline in the rows.
pub const CARTESIAN_IK: &str = "cartesian-ik";
/// Name of the same baseline under the limits of the latent and joint-space movements
/// ([`CouplingArmConfig::speed_limit`], [`CouplingArmConfig::acceleration_limit`]), the
/// like-for-like row.
pub const CARTESIAN_IK_ENVELOPE: &str = "cartesian-ik-envelope";

/// Configuration of the arm coupling benchmark.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingArmConfig {
    /// Data set (the Fig. 6 geometry; 30 samples per movement).
    pub dataset: ArmDatasetParams,
    /// Interpolation width $w$ of the demonstrations (every $(w+1)$-th movement).
    pub width: usize,
    /// Number of scenes.
    pub scenes: usize,
    /// Sphere radii, m.
    pub radius: (f64, f64),
    /// Phases of the obstacle on the unperturbed path.
    pub phase: (f64, f64),
    /// Avoidance term and influence.
    pub avoidance: Avoidance,
    /// Influence distance, m.
    pub influence: f64,
    /// Latent-model iterations.
    pub max_iterations: usize,
    /// Methods coupled (the latent model and the joint-space baseline).
    pub methods: Vec<Method>,
    /// Also run the Cartesian (flange) DMP with the same coupling and the analytic IK at
    /// the data set's swivel angle ([`CARTESIAN_IK`]; and, when `speed_limit` is not
    /// [`SpeedLimit::Off`], once more under that envelope, [`CARTESIAN_IK_ENVELOPE`]).
    pub cartesian: bool,
    /// Samples over $[0, \text{span}\,T]$ (the sample of $T$ is `(samples − 1)/span`).
    pub samples: usize,
    /// Control steps per sample interval.
    pub substeps: usize,
    /// Scenes whose paths are kept for the figure.
    pub figure_scenes: usize,
    /// Success margins (swivel and orientation; the goal tolerance is `margins.position`).
    pub margins: SuccessMargins,
    /// Span of every movement, and the time at which the goal is judged, in durations $T$
    /// (default 1.5).
    pub span: f64,
    /// Speed limit of the latent and joint-space movements (default: the demonstrated
    /// speeds, [`SpeedLimit::default`]).
    pub speed_limit: SpeedLimit,
    /// Acceleration limit of the latent and joint-space movements (default: the
    /// demonstrated accelerations, planned: [`BatchOptions::acceleration_limit`]; off: the
    /// speed limit is the stepper's online envelope).
    pub acceleration_limit: AccelerationLimit,
    /// Seed.
    pub seed: u64,
}

impl Default for CouplingArmConfig {
    fn default() -> Self {
        Self {
            dataset: ArmDatasetParams::default(),
            width: 3,
            scenes: 100,
            radius: (0.03, 0.08),
            phase: (0.2, 0.8),
            avoidance: Avoidance::default(),
            influence: DEFAULT_INFLUENCE,
            max_iterations: 500,
            methods: vec![Method::SsGplvm, Method::Joint],
            cartesian: true,
            samples: 301,
            substeps: 5,
            figure_scenes: 3,
            margins: SuccessMargins::default(),
            span: 1.5,
            speed_limit: SpeedLimit::default(),
            acceleration_limit: AccelerationLimit::default(),
            seed: 21,
        }
    }
}

impl CouplingArmConfig {
    /// The configuration of the full `reproduce`: the benchmark's 100 scenes with a
    /// 100-iteration fit and 2 ms control steps (the phase's time budget).
    pub fn full() -> Self {
        Self {
            max_iterations: 100,
            samples: 151,
            ..Self::default()
        }
    }

    /// The reduced configuration of `reproduce --quick`: 12 scenes, a 100-iteration fit,
    /// 2 ms control steps.
    pub fn quick() -> Self {
        Self {
            scenes: 12,
            max_iterations: 100,
            samples: 151,
            substeps: 5,
            ..Self::default()
        }
    }
}

/// The first criterion a scene fails (`""` on success): `error`, `contact`, `goal`,
/// `constraints`.
pub fn failure(row: &CouplingSceneRow, margins: &SuccessMargins) -> &'static str {
    let within = |v: Option<f64>, bound: f64| v.is_some_and(|v| v <= bound);
    if !row.error.is_empty() {
        "error"
    } else if !row.min_clearance.is_some_and(|c| c > 0.0) {
        "contact"
    } else if !within(row.goal_error, margins.position) {
        "goal"
    } else if !within(row.max_swivel_error_deg, margins.swivel.to_degrees())
        || !within(
            row.max_orientation_error_deg,
            margins.orientation.to_degrees(),
        )
    {
        "constraints"
    } else {
        ""
    }
}

/// The sample of $t = T$ when `samples` samples span $[0, \text{span}\,T]$: `None` unless
/// span is finite and at least 1 and `samples − 1` a whole multiple of it.
pub(super) fn sample_of_duration(samples: usize, span: f64) -> Option<usize> {
    let at_t = ((samples.max(1) - 1) as f64 / span).round() as usize;
    (span.is_finite()
        && span >= 1.0
        && (at_t as f64 * span - (samples.max(1) - 1) as f64).abs() <= 1e-9)
        .then_some(at_t)
}

/// The largest joint speed of poses `q` sampled every `dt` seconds (first differences).
pub(super) fn peak_speed(q: &DMatrix<f64>, dt: f64) -> f64 {
    let mut m: f64 = 0.0;
    for i in 1..q.nrows() {
        for j in 0..q.ncols() {
            m = m.max((q[(i, j)] - q[(i - 1, j)]).abs() / dt);
        }
    }
    m
}

fn path_length(p: &DMatrix<f64>) -> f64 {
    (1..p.nrows())
        .map(|i| (p.row(i) - p.row(i - 1)).norm())
        .sum()
}

fn kin(e: crate::kinematics::KinematicsError) -> ExperimentError {
    ExperimentError::Kinematics(e.to_string())
}

fn rows_of(p: &DMatrix<f64>, every: usize) -> Vec<[f64; 3]> {
    (0..p.nrows())
        .step_by(every.max(1))
        .map(|i| [p[(i, 0)], p[(i, 1)], p[(i, 2)]])
        .collect()
}

/// A movement of one method: joints and flange path sampled over $[0, 1.5\,T]$, and the
/// wall time per control step.
struct Run {
    joints: DMatrix<f64>,
    path: DMatrix<f64>,
    frame_time: f64,
    seconds_per_step: f64,
}

/// The scene: demonstration pair, λ, phase, radius.
type SceneSpec = (usize, f64, f64, f64);

/// What one method needs to run a scene.
/// The joint limits of a Cartesian run.
enum CartesianLimits {
    /// None (as a user of a Cartesian DMP library runs it).
    None,
    /// The stepper's online speed envelope: the inverse joint-speed limits.
    Online(Vec<f64>),
    /// The joint speed and acceleration limits of a planned time scaling.
    Planned(Vec<f64>, Vec<f64>),
}

enum Runner<'a> {
    Latent(&'a LatentDmpModel),
    Cartesian {
        data: &'a ArmDataset,
        demos: &'a [usize],
        /// Centroid of the demonstrated flange positions (the family's interior).
        centre: Vector3<f64>,
        params: crate::dmp::DmpParams,
        limits: CartesianLimits,
    },
}

impl Runner<'_> {
    fn run(
        &self,
        cfg: &CouplingArmConfig,
        spec: &SceneSpec,
        scene: &Scene,
    ) -> Result<Run, ExperimentError> {
        let batch = BatchOptions {
            samples: cfg.samples,
            substeps: cfg.substeps,
            span: cfg.span,
            speed_limit: cfg.speed_limit,
            acceleration_limit: cfg.acceleration_limit,
            // judged at the span's wall-clock time
            whole_path: false,
        };
        let steps = (cfg.samples - 1) * cfg.substeps;
        match self {
            Runner::Latent(model) => {
                let (pair, lambda, _, _) = *spec;
                let coupling = Coupling {
                    point: Some(TaskPoint::LwrFlange),
                    scene: scene.clone(),
                    ..Coupling::default()
                };
                let t = Instant::now();
                let m: CoupledMovement = generate_coupled(
                    model,
                    &Request::interpolate(pair, pair + 1, lambda),
                    &coupling,
                    &batch,
                )?;
                Ok(Run {
                    seconds_per_step: t.elapsed().as_secs_f64() / steps as f64,
                    frame_time: m.generated.frame_time,
                    joints: m.generated.joints,
                    path: m.task_path,
                })
            }
            Runner::Cartesian {
                data,
                demos,
                centre,
                params,
                limits,
            } => cartesian_run(data, demos, *centre, params, limits, spec, scene, &batch),
        }
    }
}

/// The Cartesian baseline: a DMP on the flange position learned from the ground-truth
/// movement the request asks for, coupled in task space with the same term (the point free
/// in every direction, the same tie-break towards the demonstrated flange positions'
/// centroid), and the analytic IK at the data set's swivel angle and tool orientation.
///
/// With planned limits (joint speeds, accelerations) the DMP runs at its own timing, the IK
/// at every step, and the joint path is slowed by the time-optimal scaling under them
/// ([`TimeScaling`](crate::pipeline::retime::TimeScaling)), as the latent movements are. With online limits (inverse joint-speed
/// limits) instead the DMP runs under the stepper's speed
/// envelope: its own time advances by $\kappa\,dt$, $\kappa$ the stepper's factor
/// ([`crate::pipeline::stepper`]) for the joint velocity $\dot q = (\partial q/\partial x)
/// \dot x$ of the IK (a central difference of the IK along $\dot x$), taken at the step's
/// start.
#[allow(clippy::too_many_arguments)]
fn cartesian_run(
    data: &ArmDataset,
    demos: &[usize],
    centre: Vector3<f64>,
    params: &crate::dmp::DmpParams,
    limits: &CartesianLimits,
    spec: &SceneSpec,
    scene: &Scene,
    batch: &BatchOptions,
) -> Result<Run, ExperimentError> {
    let (pair, lambda, _, _) = *spec;
    let p = data.params();
    let (ua, ub) = (
        data.position(demos[pair]).map_err(kin)?,
        data.position(demos[pair + 1]).map_err(kin)?,
    );
    let gt = p
        .ground_truth((1.0 - lambda) * ua + lambda * ub)
        .map_err(kin)?;
    let demo = DMatrix::from_fn(gt.poses.len(), 3, |i, c| gt.poses[i].translation.vector[c]);
    let dmp = Dmp::learn_uniform(params, 1.0, &demo)
        .map_err(|e| ExperimentError::Config(format!("Cartesian DMP: {e}")))?;
    let duration = p.duration;
    let n = batch.samples;
    let ik = p.ik_params();
    let ik_at = |x: Vector3<f64>| {
        let pose = Isometry3::from_parts(Translation3::from(x), p.tool_orientation);
        p.robot
            .inverse(&pose, &ik)
            .map_err(|e| ExperimentError::Kinematics(format!("IK at {:?}: {e}", x.as_slice())))
    };
    let t = Instant::now();
    // a planned run records every step (and is planned on a finer sampling of its path
    // where the plan slows it much, as `generate_coupled` is), the online one every
    // `substeps`-th
    let (joints, path) = {
        let mut st = dmp
            .stepper(&Modulation::default().with_tau(1.0 / duration))
            .map_err(|e| ExperimentError::Config(format!("Cartesian DMP: {e}")))?;
        let steps = batch.substeps;
        let dt = batch.span * duration / ((n - 1) * steps) as f64;
        let (inv_speed, planned): (&[f64], _) = match limits {
            CartesianLimits::None => (&[], None),
            CartesianLimits::Online(inv) => (inv, None),
            CartesianLimits::Planned(v, a) => (&[], Some((v, a))),
        };
        let every = if planned.is_some() { 1 } else { steps };
        let recorded = (n - 1) * (steps / every) + 1;
        let mut path = DMatrix::zeros(recorded, 3);
        let mut joints = DMatrix::zeros(recorded, 7);
        for i in 0..recorded {
            if i > 0 {
                for _ in 0..every {
                    let s = st.state();
                    let x = [s.pos[0], s.pos[1], s.pos[2]];
                    let xd = [s.vel[0], s.vel[1], s.vel[2]];
                    let reach = Reach {
                        project: Matrix3::identity(),
                        inward: centre - Vector3::from(x),
                    };
                    let acc = scene.acceleration_within(&x, &xd, duration, &reach);
                    let kappa = if inv_speed.is_empty() {
                        1.0
                    } else {
                        let (x, xd) = (Vector3::from(x), Vector3::from(xd));
                        let speed = xd.norm();
                        if speed > 0.0 {
                            let h = 1e-4 * xd / speed;
                            let (a, b) = (ik_at(x + h)?, ik_at(x - h)?);
                            let qd: [f64; 7] =
                                std::array::from_fn(|j| (a[j] - b[j]) * speed / 2e-4);
                            speed_scale(&qd, inv_speed)
                        } else {
                            1.0
                        }
                    };
                    st.step_coupled(kappa * dt, 1.0, &acc)
                        .map_err(|e| ExperimentError::Config(format!("Cartesian DMP step: {e}")))?;
                }
            }
            let s = st.state();
            let x = Vector3::new(s.pos[0], s.pos[1], s.pos[2]);
            for c in 0..3 {
                path[(i, c)] = x[c];
            }
            let q =
                ik_at(x).map_err(|e| ExperimentError::Kinematics(format!("sample {i}: {e}")))?;
            for j in 0..7 {
                joints[(i, j)] = q[j];
            }
        }
        match planned {
            None => (joints, path),
            Some((speed, accel)) => {
                let span = batch.span * duration;
                let at: Vec<f64> = (0..n).map(|i| span * i as f64 / (n - 1) as f64).collect();
                let plan = plan_for_output(&joints, dt, (steps, n, 10), (speed, accel), |_| span)?;
                (
                    plan.scaling.sample(&plan.path, &at),
                    plan.scaling.sample(&upsample(&path, plan.refine), &at),
                )
            }
        }
    };
    Ok(Run {
        seconds_per_step: t.elapsed().as_secs_f64() / ((n - 1) * batch.substeps) as f64,
        frame_time: batch.span * duration / (n - 1) as f64,
        joints,
        path,
    })
}

/// The random scenes of `cfg` for `n_demos` demonstrations: pair, λ, phase, radius.
fn scene_specs(cfg: &CouplingArmConfig, n_demos: usize) -> Vec<SceneSpec> {
    let mut rng = ChaCha8Rng::seed_from_u64(job_seed(cfg.seed, &[21]));
    (0..cfg.scenes)
        .map(|_| {
            (
                rng.random_range(0..n_demos - 1),
                rng.random_range(0.0..=1.0),
                rng.random_range(cfg.phase.0..=cfg.phase.1),
                rng.random_range(cfg.radius.0..=cfg.radius.1),
            )
        })
        .collect()
}

/// One scene of the benchmark as an implementation outside this crate needs it to run the
/// Cartesian baseline: the request (pair, λ), the obstacle (phase on the unperturbed path,
/// radius) and the flange path the Cartesian DMP learns (the ground-truth movement of the
/// request, `n_samples` positions over $[0, T]$).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmSceneExport {
    /// Scene index.
    pub scene: usize,
    /// Demonstration pair (interpolating the demonstrations `pair` and `pair + 1`).
    pub pair: usize,
    /// Interpolation weight λ.
    pub lambda: f64,
    /// Phase of the obstacle on the unperturbed path, in $[0, 1]$ of $T$.
    pub phase: f64,
    /// Sphere radius, m.
    pub radius: f64,
    /// The flange path of the request, m (rows at $t_j = T j/(n-1)$).
    pub demonstration: Vec<[f64; 3]>,
}

/// The scenes of [`run_arm`] for `cfg` with the flange path of each request, and the
/// movement duration $T$ (seconds), for running the same benchmark elsewhere.
///
/// # Errors
/// Data set failures.
///
/// # Example
/// ```
/// use latent_dmp::experiments::coupling::{arm_scenes, CouplingArmConfig};
/// use latent_dmp::kinematics::arm_dataset::ArmDatasetParams;
/// let cfg = CouplingArmConfig {
///     dataset: ArmDatasetParams { n_movements: 7, n_samples: 12, ..ArmDatasetParams::default() },
///     width: 2,
///     scenes: 2,
///     ..CouplingArmConfig::default()
/// };
/// let (duration, scenes) = arm_scenes(&cfg).unwrap();
/// assert_eq!(scenes.len(), 2);
/// assert_eq!(scenes[0].demonstration.len(), 12);
/// assert!(duration > 0.0);
/// ```
pub fn arm_scenes(cfg: &CouplingArmConfig) -> Result<(f64, Vec<ArmSceneExport>), ExperimentError> {
    let data = ArmDataset::generate(&cfg.dataset).map_err(kin)?;
    let demos: Vec<usize> = (0..data.movements().len()).step_by(cfg.width + 1).collect();
    if demos.len() < 2 {
        return Err(ExperimentError::Config(format!(
            "coupling benchmark: {} demonstrations, at least 2 needed",
            demos.len()
        )));
    }
    let p = data.params();
    let mut out = Vec::new();
    for (s, (pair, lambda, phase, radius)) in scene_specs(cfg, demos.len()).into_iter().enumerate()
    {
        let (ua, ub) = (
            data.position(demos[pair]).map_err(kin)?,
            data.position(demos[pair + 1]).map_err(kin)?,
        );
        let gt = p
            .ground_truth((1.0 - lambda) * ua + lambda * ub)
            .map_err(kin)?;
        out.push(ArmSceneExport {
            scene: s,
            pair,
            lambda,
            phase,
            radius,
            demonstration: gt
                .poses
                .iter()
                .map(|x| {
                    let v = x.translation.vector;
                    [v.x, v.y, v.z]
                })
                .collect(),
        });
    }
    Ok((p.duration, out))
}

/// Run the benchmark (see the [module docs](self)).
///
/// # Errors
/// Data set, fit or generation failures.
pub fn run_arm(cfg: &CouplingArmConfig) -> Result<CouplingArmResult, ExperimentError> {
    let t0 = Instant::now();
    let at_t = sample_of_duration(cfg.samples, cfg.span);
    let Some(at_t) = at_t.filter(|_| cfg.samples >= 4 && cfg.substeps > 0) else {
        return Err(ExperimentError::Config(format!(
            "coupling benchmark: samples = {} must be ≥ 4 with samples − 1 a whole multiple of \
             span = {} ≥ 1 (e.g. 3k + 1 for 1.5), and substeps = {} ≥ 1",
            cfg.samples, cfg.span, cfg.substeps
        )));
    };
    let data = ArmDataset::generate(&cfg.dataset).map_err(kin)?;
    let demos: Vec<usize> = (0..data.movements().len()).step_by(cfg.width + 1).collect();
    let seqs = data.joint_sequences(&demos).map_err(kin)?;
    let t = cfg.dataset.n_samples;
    let fps = (t - 1) as f64 / cfg.dataset.duration;
    let demo_dt = 1.0 / fps;
    let demonstrated_peak = demos
        .iter()
        .map(|&k| peak_speed(&data.movements()[k].joints, demo_dt))
        .fold(0.0, f64::max);
    // Scenes: the same for every method.
    let scenes = scene_specs(cfg, demos.len());
    let mut models = Vec::new();
    for &method in &cfg.methods {
        let spec = FitSpec {
            method,
            latent_dim: if method == Method::Joint { 7 } else { 2 },
            max_iterations: cfg.max_iterations,
            seed: job_seed(cfg.seed, &[21, method as u64]),
            grow_k_until_connected: true,
            ..FitSpec::default()
        };
        models.push((
            method.name().to_string(),
            LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, fps), None)?,
        ));
    }
    // every model is fitted on the same demonstrations
    let demonstrated_acc = models
        .first()
        .map(|(_, m)| demonstrated_accelerations(m))
        .unwrap_or_default();
    let mut runners: Vec<(String, Runner)> = models
        .iter()
        .map(|(n, m)| (n.clone(), Runner::Latent(m)))
        .collect();
    if cfg.cartesian {
        let mut centre = Vector3::zeros();
        let mut count = 0.0;
        for &k in &demos {
            for pose in &data.movements()[k].poses {
                centre += pose.translation.vector;
                count += 1.0;
            }
        }
        let params = models
            .first()
            .map(|(_, m)| m.dmp.params().clone())
            .unwrap_or_default();
        let centre = centre / count;
        runners.push((
            CARTESIAN_IK.to_string(),
            Runner::Cartesian {
                data: &data,
                demos: &demos,
                centre,
                params: params.clone(),
                limits: CartesianLimits::None,
            },
        ));
        // The same baseline under the envelope of the other rows: the demonstrated joint
        // speeds of the same demonstrations.
        if let (SpeedLimit::Demonstrated { .. }, Some((_, m))) = (cfg.speed_limit, models.first()) {
            runners.push((
                CARTESIAN_IK_ENVELOPE.to_string(),
                Runner::Cartesian {
                    data: &data,
                    demos: &demos,
                    centre,
                    params,
                    limits: match cfg.acceleration_limit.factor() {
                        None => CartesianLimits::Online(inverse_speed_limits(m, cfg.speed_limit)),
                        Some(f) => {
                            let (v, a) = planned_limits(m, cfg.speed_limit, f);
                            CartesianLimits::Planned(v, a)
                        }
                    },
                },
            ));
        }
    }
    let empty = Scene {
        obstacles: Vec::new(),
        avoidance: cfg.avoidance,
        influence: cfg.influence,
    };
    let mut rows = Vec::new();
    let mut summary = Vec::new();
    let mut figure: Vec<CouplingFigureScene> = Vec::new();
    for (name, runner) in &runners {
        let jobs: Vec<(usize, SceneSpec)> = scenes.iter().copied().enumerate().collect();
        let results = map_collect(jobs, |(s, spec)| -> Result<_, ExperimentError> {
            let (pair, lambda, phase, radius) = spec;
            let free = runner.run(cfg, &spec, &empty)?;
            let k = ((phase * at_t as f64).round() as usize).min(at_t);
            let c = free.path.row(k);
            let scene = Scene {
                obstacles: vec![Obstacle::sphere([c[0], c[1], c[2]], radius)],
                ..empty.clone()
            };
            let clearance_of = |p: &DMatrix<f64>| {
                (0..p.nrows())
                    .map(|i| {
                        let r = p.row(i);
                        scene.clearance(&[r[0], r[1], r[2]])
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let uncoupled_clearance = clearance_of(&free.path);
            let end = free.path.row(at_t);
            let start = free.path.row(0);
            let unavoidable = scene.clearance(&[start[0], start[1], start[2]]) <= 0.0
                || scene.clearance(&[end[0], end[1], end[2]]) <= 0.0;
            let mut row = CouplingSceneRow {
                method: name.clone(),
                scene: s,
                pair,
                lambda,
                phase,
                radius,
                uncoupled_clearance,
                min_clearance: None,
                goal_error: None,
                max_swivel_error_deg: None,
                max_orientation_error_deg: None,
                path_length_ratio: None,
                peak_joint_velocity: None,
                acceleration_ratio: None,
                unavoidable,
                error: String::new(),
                success: false,
            };
            let mut step_time = f64::NAN;
            let mut paths = None;
            match runner.run(cfg, &spec, &scene) {
                Ok(m) => {
                    let n = m.path.nrows();
                    row.goal_error = Some((m.path.row(n - 1) - free.path.row(n - 1)).norm());
                    let samples = data.task_space_of(&m.joints).map_err(kin)?;
                    let mut swivel: f64 = 0.0;
                    let mut orient: f64 = 0.0;
                    for x in &samples {
                        orient = orient.max(x.orientation_error);
                        swivel = swivel.max(match x.swivel {
                            Some(psi) => wrap_angle(psi - cfg.dataset.swivel).abs(),
                            None => f64::INFINITY,
                        });
                    }
                    row.min_clearance = Some(clearance_of(&m.path));
                    row.max_swivel_error_deg = Some(swivel.to_degrees());
                    row.max_orientation_error_deg = Some(orient.to_degrees());
                    row.path_length_ratio = Some(path_length(&m.path) / path_length(&free.path));
                    row.peak_joint_velocity = Some(peak_speed(&m.joints, m.frame_time));
                    row.acceleration_ratio = Some(acceleration_ratio(
                        &m.joints,
                        m.frame_time,
                        &demonstrated_acc,
                    ));
                    row.success = failure(&row, &cfg.margins).is_empty();
                    step_time = m.seconds_per_step;
                    let every = (cfg.samples - 1) / 75;
                    paths = Some((rows_of(&free.path, every), rows_of(&m.path, every)));
                }
                // A coupled movement that cannot be generated is a failure.
                Err(e) => row.error = e.to_string(),
            }
            let free_peak = (
                peak_speed(&free.joints, free.frame_time),
                acceleration_ratio(&free.joints, free.frame_time, &demonstrated_acc),
            );
            Ok((row, step_time, free_peak, scene.obstacles[0], paths))
        })?;
        let mut method_rows = Vec::new();
        let mut uncoupled_peak: f64 = 0.0;
        let mut uncoupled_acc: f64 = 0.0;
        let mut step_times = Vec::new();
        for (row, step_time, (free_peak, free_acc), obstacle, paths) in results {
            uncoupled_peak = uncoupled_peak.max(free_peak);
            uncoupled_acc = uncoupled_acc.max(free_acc);
            if step_time.is_finite() {
                step_times.push(step_time);
            }
            // The figure: the first avoidable scenes, in scene order.
            if let Some((free, coupled)) = paths {
                let room = figure.len() < cfg.figure_scenes;
                match figure.iter_mut().find(|f| f.scene == row.scene) {
                    Some(f) => f.paths.push((name.clone(), free, coupled)),
                    None if !row.unavoidable && room => figure.push(CouplingFigureScene {
                        scene: row.scene,
                        centre: obstacle.centre,
                        radius: obstacle.radius,
                        paths: vec![(name.clone(), free, coupled)],
                    }),
                    None => {}
                }
            }
            method_rows.push(row);
        }
        summary.push(summarise(
            name,
            &method_rows,
            cfg,
            demonstrated_peak,
            (uncoupled_peak, uncoupled_acc),
            &step_times,
        ));
        rows.extend(method_rows);
    }
    Ok(CouplingArmResult {
        avoidance: cfg.avoidance,
        influence: cfg.influence,
        demonstrated_peak_joint_velocity: demonstrated_peak,
        speed_limit: match cfg.speed_limit {
            SpeedLimit::Demonstrated { factor } => Some(factor),
            SpeedLimit::Off => None,
        },
        acceleration_limit: cfg.acceleration_limit.factor(),
        summary,
        rows,
        figure,
        seconds: t0.elapsed().as_secs_f64(),
        punch: None,
    })
}

fn summarise(
    name: &str,
    method_rows: &[CouplingSceneRow],
    cfg: &CouplingArmConfig,
    demonstrated_peak: f64,
    (uncoupled_peak, uncoupled_acc): (f64, f64),
    step_times: &[f64],
) -> CouplingMethodSummary {
    let counted: Vec<&CouplingSceneRow> = method_rows.iter().filter(|r| !r.unavoidable).collect();
    let n = counted.len().max(1) as f64;
    let rate =
        |f: &dyn Fn(&CouplingSceneRow) -> bool| counted.iter().filter(|r| f(r)).count() as f64 / n;
    let generated: Vec<&&CouplingSceneRow> =
        counted.iter().filter(|r| r.error.is_empty()).collect();
    let ng = generated.len().max(1) as f64;
    let mut failures = [0; 4];
    for r in &counted {
        match failure(r, &cfg.margins) {
            "contact" => failures[0] += 1,
            "goal" => failures[1] += 1,
            "constraints" => failures[2] += 1,
            "error" => failures[3] += 1,
            _ => {}
        }
    }
    let blocked: Vec<&CouplingSceneRow> = method_rows
        .iter()
        .filter(|r| r.unavoidable && r.error.is_empty())
        .collect();
    let nb = blocked.len().max(1) as f64;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    // the measures of the generated movements (all set where there is no error)
    let of = |rows: &[&CouplingSceneRow], f: fn(&CouplingSceneRow) -> Option<f64>| -> Vec<f64> {
        rows.iter().filter_map(|r| f(r)).collect()
    };
    let generated: Vec<&CouplingSceneRow> = generated.into_iter().copied().collect();
    let clearances = of(&generated, |r| r.min_clearance);
    let blocked_clearances = of(&blocked, |r| r.min_clearance);
    CouplingMethodSummary {
        method: name.to_string(),
        avoidable_scenes: counted.len(),
        success_rate: rate(&|r| r.success),
        clear_rate: rate(&|r| r.error.is_empty() && r.min_clearance.is_some_and(|c| c > 0.0)),
        goal_rate: rate(&|r| r.goal_error.is_some_and(|g| g <= cfg.margins.position)),
        constraint_rate: rate(&|r| {
            r.max_swivel_error_deg
                .is_some_and(|v| v <= cfg.margins.swivel.to_degrees())
                && r.max_orientation_error_deg
                    .is_some_and(|v| v <= cfg.margins.orientation.to_degrees())
        }),
        failures,
        mean_min_clearance: clearances.iter().sum::<f64>() / ng,
        worst_min_clearance: clearances.iter().copied().fold(f64::INFINITY, f64::min),
        mean_path_length_ratio: of(&generated, |r| r.path_length_ratio).iter().sum::<f64>() / ng,
        mean_peak_velocity_ratio: of(&generated, |r| r.peak_joint_velocity)
            .iter()
            .map(|v| v / demonstrated_peak)
            .sum::<f64>()
            / ng,
        max_peak_joint_velocity: of(&generated, |r| r.peak_joint_velocity)
            .iter()
            .copied()
            .fold(0.0, f64::max),
        uncoupled_peak_joint_velocity: uncoupled_peak,
        mean_acceleration_ratio: of(&generated, |r| r.acceleration_ratio).iter().sum::<f64>() / ng,
        max_acceleration_ratio: of(&generated, |r| r.acceleration_ratio)
            .iter()
            .copied()
            .fold(0.0, f64::max),
        uncoupled_max_acceleration_ratio: uncoupled_acc,
        unavoidable_scenes: method_rows.iter().filter(|r| r.unavoidable).count(),
        unavoidable_mean_min_clearance: blocked_clearances.iter().sum::<f64>() / nb,
        unavoidable_mean_goal_error: of(&blocked, |r| r.goal_error).iter().sum::<f64>() / nb,
        seconds_per_step: mean(step_times),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_arm_benchmark_runs_and_is_deterministic() {
        let cfg = CouplingArmConfig {
            dataset: ArmDatasetParams {
                n_movements: 7,
                n_samples: 12,
                ..ArmDatasetParams::default()
            },
            width: 2,
            scenes: 2,
            max_iterations: 20,
            ..CouplingArmConfig::default()
        };
        let mut a = run_arm(&cfg).unwrap();
        // Latent, joint space, Cartesian + IK with and without the envelope.
        assert_eq!(a.rows.len(), 8);
        assert!(a.rows.iter().all(|r| r.uncoupled_clearance < 0.0));
        let mut b = run_arm(&cfg).unwrap();
        for r in [&mut a, &mut b] {
            r.seconds = 0.0;
            for s in &mut r.summary {
                s.seconds_per_step = 0.0;
            }
        }
        assert_eq!(a, b);
        let json = serde_json::to_string(&a.summary).unwrap();
        assert!(json.contains("success_rate"));
    }
}
