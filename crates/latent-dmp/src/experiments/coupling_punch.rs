//! Obstacle avoidance on the punches (CMU subject 13's left jabs, 59 channels, task = peak
//! wrist height above the shoulder): a latent DMP coupled through the decoder and the
//! skeleton's wrist, against a joint-space DMP coupled through the kinematic Jacobian alone.
//!
//! The latent model is the SS-GPLVM punch model of the policy-improvement benchmark
//! ([`super::policy_improvement::fit_punch_model`]); the joint-space baseline is the
//! identity "latent" model ([`Method::Joint`]) fitted on the same sequences, with the same
//! task regression and the same coupling ([`Coupling`] on the wrist, [`crate::pipeline::coupling::TaskPoint::for_model`]),
//! as in the arm benchmark ([`super::coupling`]).
//!
//! # Scenes
//! For each of `scenes` random scenes (fixed seed): a task request, the peak wrist height
//! $h = h_{\min} + \lambda (h_{\max} - h_{\min})$ of the demonstrated range at
//! $\lambda \sim U[0, 1]$, and one sphere of radius $r \sim U[r_{\min}, r_{\max}]$ centred
//! on the method's own *uncoupled* generated wrist path at a random phase
//! $\varphi \sim U[\varphi_{\min}, \varphi_{\max}]$ (so that the uncoupled movement
//! collides). The height-change scenes add a new height request while running
//! ([`Stepper::set_task_goal`]) at each phase of `change_phases`: every ordered pair of the
//! demonstrated heights (the upward changes first), the sphere on the uncoupled path *with*
//! the change. By default the changes come at 30 % of the movement and at 10 %. A jab's
//! wrist peaks at 35–45 % of it (the movement ends back on guard; `family_peak_phase`, the
//! family's mean, is 42 %),
//! so at 30 % the high jab's wrist is already above both lower heights and the upward
//! changes have 5 % of the movement left to rise; at 10 % a change can still be met. A
//! scene whose sphere contains the start or the end of the uncoupled movement, or whose
//! height change is refused on the uncoupled movement, is `unsolvable` and left out of the
//! rates; the row's `error` says whether the wrist had already risen above the new height
//! or the rest of the movement cannot reach it, and the summary counts both per phase
//! (`height_changes`). The movements are stepped at $T/1000$ over $[0, 1.5\,T]$ (`span`, as the arm's)
//! and sampled 151 times; the phases are of $T$.
//!
//! # Success
//! No wrist–obstacle contact at any sample (clearance > 0); the measured peak wrist height
//! within [`TASK_TOLERANCE`] of the final request; and the largest GP predictive variance
//! along the coupled latent path at most `variance_bound` (2) times the largest along the
//! family's uncoupled movements (task requests at $\lambda = 0, 0.1, \dots, 1$), so that the
//! postures stay on the demonstrated manifold. The joint-space model has no predictive
//! variance: it is judged on contact and task only (its `variance_ratio` is `None`).
//! Reported besides: the peak joint speed (finite differences of the samples) against the
//! largest of the family's uncoupled movements, and the peak joint acceleration (second
//! differences) against the demonstrated one. Every movement, the family's too, runs under
//! the stepper's limits (`speed_limit` and `acceleration_limit`, by default the
//! demonstrated speeds and accelerations, the slowing planned on the stepper's events; see
//! [`crate::pipeline::stepper`]): a slowed movement may not have reached its peak by
//! $1.5\,T$.
//!
//! # Re-solving the goal under the coupling
//! With [`Resolve::after`] (the default), once the coupling has acted and every obstacle lies
//! behind the wrist ($(c - x)\cdot\dot x < 0$), the latent goal is re-solved once, on that
//! event, for the (final) requested height ([`Stepper::set_task_goal`], which simulates the
//! rest of the movement under the coupling); with [`Resolve::onset`], when the coupling first
//! acts. A refused re-solve leaves the goal unchanged. The stepper does this itself
//! ([`StepperOptions::task_resolve`], the rule of [`crate::pipeline::adapt`]). Chosen on the means over the 26 full
//! scenes (20 solvable for the latent model; measured at γ = 8000, without the speed
//! envelope, sampled over $[0, T]$): latent success 20 % without
//! a re-solve, 40 % at the onset, 40 % after the obstacle (height within 1 cm in 50 % against
//! 45 %, mean height error 2.2 cm against 2.3 cm), 35 % with both.
//!
//! Scenes run in parallel (`parallel` feature), collected in scene order; the result does
//! not depend on the thread count.

use super::coupling::{peak_speed, sample_of_duration};
pub use super::results::{
    CouplingPunchResult, CouplingPunchRow, CouplingPunchSummary, HeightChangeRate, Resolve,
};
use super::{ExperimentError, job_seed, map_collect};
use crate::latent::LatentModel;
use crate::latent::Method;
use crate::latent::fit::FitSpec;
use crate::pipeline::adapt::TaskResolve;
use crate::pipeline::coupling::{Avoidance, Coupling, DEFAULT_INFLUENCE, Obstacle, Scene};
use crate::pipeline::retime::AccelerationLimit;
use crate::pipeline::stepper::{acceleration_ratio, demonstrated_accelerations};
use crate::pipeline::{
    LatentDmpModel, PipelineError, Request, SpeedLimit, Stepper, StepperOptions, TASK_TOLERANCE,
    TaskValue,
};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Configuration of the punch scenes.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingPunchConfig {
    /// Number of single-sphere scenes.
    pub scenes: usize,
    /// Height-change scenes per phase of the change (at most the 6 ordered pairs of
    /// demonstrated heights).
    pub height_changes: usize,
    /// Sphere radii, m.
    pub radius: (f64, f64),
    /// Phases of the obstacle on the uncoupled path.
    pub phase: (f64, f64),
    /// Phases of the height change, of $T$ (each pair is asked at every phase).
    pub change_phases: Vec<f64>,
    /// Avoidance term.
    pub avoidance: Avoidance,
    /// Influence distance, m.
    pub influence: f64,
    /// When the latent goal is re-solved for the height under the coupling.
    pub resolve: Resolve,
    /// Bound on the variance ratio.
    pub variance_bound: f64,
    /// Samples over $[0, \text{span}\,T]$ (the sample of $T$ is `(samples − 1)/span`).
    pub samples: usize,
    /// Control steps per sample interval.
    pub substeps: usize,
    /// Speed limit of the movements (default: the demonstrated speeds,
    /// [`SpeedLimit::default`]).
    pub speed_limit: SpeedLimit,
    /// Acceleration limit of the movements, planned by the stepper on its events (default:
    /// the demonstrated accelerations; [`AccelerationLimit::Off`]: the speed limit is the
    /// stepper's online envelope).
    pub acceleration_limit: AccelerationLimit,
    /// Span of every movement in durations $T$ (default 1.5, as the arm's): a movement the
    /// envelope slows is judged on what it does by then.
    pub span: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for CouplingPunchConfig {
    fn default() -> Self {
        Self {
            scenes: 20,
            height_changes: 6,
            radius: (0.03, 0.06),
            phase: (0.2, 0.6),
            change_phases: vec![0.3, 0.1],
            avoidance: Avoidance::default(),
            influence: DEFAULT_INFLUENCE,
            resolve: Resolve {
                onset: false,
                after: true,
            },
            variance_bound: 2.0,
            samples: 151,
            substeps: 10,
            speed_limit: SpeedLimit::default(),
            acceleration_limit: AccelerationLimit::default(),
            span: 1.5,
            seed: 13,
        }
    }
}

impl CouplingPunchConfig {
    /// The reduced configuration of `reproduce --quick`: 4 sphere scenes and 2 height
    /// changes (the first two, upward) at each phase.
    pub fn quick() -> Self {
        Self {
            scenes: 4,
            height_changes: 2,
            ..Self::default()
        }
    }
}

/// The first criterion a row fails (`""` on success): `error`, `contact`, `task`,
/// `variance`.
pub fn failure(row: &CouplingPunchRow, variance_bound: f64) -> &'static str {
    if !row.error.is_empty() {
        "error"
    } else if row.min_clearance <= 0.0 {
        "contact"
    } else if row.task_error > TASK_TOLERANCE {
        "task"
    } else if row.variance_ratio.is_some_and(|v| v > variance_bound) {
        "variance"
    } else {
        ""
    }
}

/// A movement: joints, latent path and wrist path at the samples, retargets done.
struct Run {
    joints: DMatrix<f64>,
    latent: DMatrix<f64>,
    path: DMatrix<f64>,
    frame_time: f64,
    retargets: usize,
}

/// A scene: initial height, final height, phase, radius, phase of the height change.
#[derive(Debug, Clone, Copy)]
struct Spec {
    h0: f64,
    h1: f64,
    phase: f64,
    radius: f64,
    change: Option<f64>,
}

/// Step the request for height `spec.h0` under `scene`, the height change to `spec.h1` at
/// the phase `spec.change` if any, and the re-solve after the obstacles if `resolve`.
fn run(
    model: &LatentDmpModel,
    cfg: &CouplingPunchConfig,
    spec: &Spec,
    scene: &Scene,
    resolve: Resolve,
) -> Result<Run, PipelineError> {
    let coupling = Coupling {
        scene: scene.clone(),
        ..Coupling::default()
    };
    let options = StepperOptions {
        coupling: Some(coupling),
        speed_limit: cfg.speed_limit,
        acceleration_limit: cfg.acceleration_limit,
        task_resolve: TaskResolve {
            onset: resolve.onset,
            after: resolve.after,
        },
        ..StepperOptions::default()
    };
    let mut st = Stepper::new(model, &Request::task(spec.h0), options)?;
    let n = cfg.samples;
    let t = st.duration() * cfg.span;
    let dt = t / ((n - 1) * cfg.substeps) as f64;
    let change_at = spec
        .change
        .map(|p| (p * (n - 1) as f64 / cfg.span).round() as usize);
    let (q, d) = (model.latent_dim(), model.data_dim());
    let mut joints = DMatrix::zeros(n, d);
    let mut latent = DMatrix::zeros(n, q);
    let mut path = DMatrix::zeros(n, 3);
    let mut retargets = 0;
    let step_err = |e| PipelineError::invalid("step", e, "a finite step");
    for i in 0..n {
        if i > 0 {
            // the re-solves after the obstacle are the stepper's own (TaskResolve)
            for _ in 0..cfg.substeps {
                st.step(dt, None).map_err(step_err)?;
            }
        }
        if change_at == Some(i) {
            st.set_task_goal(&TaskValue::from(spec.h1))?;
            retargets += 1;
        }
        let c = st.command();
        joints.row_mut(i).copy_from_slice(&c.positions);
        latent.row_mut(i).copy_from_slice(&c.latent);
        let x = st
            .coupler()
            .ok_or_else(|| PipelineError::invalid("coupling", "none", "a stepper with a coupling"))?
            .point(&c.positions)?;
        path.row_mut(i).copy_from_slice(&x);
    }
    Ok(Run {
        joints,
        latent,
        path,
        frame_time: t / (n - 1) as f64,
        retargets: retargets + st.task_resolves(),
    })
}

/// The measured task value (peak wrist height) of poses `q`.
fn task_of(model: &LatentDmpModel, q: &DMatrix<f64>) -> Result<f64, ExperimentError> {
    let f = model
        .measured_task_function()
        .ok_or_else(|| ExperimentError::Config("the punch model measures no task".into()))?;
    Ok(f.evaluate(&model.body, q)?.as_slice()[0])
}

/// The index of the highest wrist sample of poses `q` (the task of each pose alone).
fn peak_sample(model: &LatentDmpModel, q: &DMatrix<f64>) -> Result<usize, ExperimentError> {
    let mut best = (0, f64::NEG_INFINITY);
    for i in 0..q.nrows() {
        let h = task_of(model, &q.rows(i, 1).into_owned())?;
        if h > best.1 {
            best = (i, h);
        }
    }
    Ok(best.0)
}

/// Run the punch scenes (see the [module docs](self)) on the SS-GPLVM punch model `latent`
/// and a joint-space model fitted on `seqs`/`meta`.
///
/// # Errors
/// Fit failures, a model without a measured task, uncoupled movements that cannot be
/// generated.
pub fn run_punch(
    latent: &LatentDmpModel,
    seqs: &crate::Sequences,
    meta: &crate::pipeline::ModelMeta,
    cfg: &CouplingPunchConfig,
) -> Result<CouplingPunchResult, ExperimentError> {
    let t0 = Instant::now();
    let at_t = sample_of_duration(cfg.samples, cfg.span);
    let Some(at_t) = at_t.filter(|_| cfg.samples >= 3 && cfg.substeps > 0) else {
        return Err(ExperimentError::Config(format!(
            "punch coupling: samples = {} must be ≥ 3 with samples − 1 a whole multiple of \
             span = {} ≥ 1 (e.g. 3k + 1 for 1.5), and substeps = {} ≥ 1",
            cfg.samples, cfg.span, cfg.substeps
        )));
    };
    let joint = LatentDmpModel::fit(
        seqs,
        &FitSpec {
            method: Method::Joint,
            ..FitSpec::default()
        },
        meta.clone(),
        None,
    )?;
    let heights: Vec<f64> = latent
        .demos
        .iter()
        .map(|d| d.task_scalar().unwrap_or(f64::NAN))
        .collect();
    let (lo, hi) = heights
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| {
            (a.min(h), b.max(h))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(ExperimentError::Config(
            "punch coupling: the model's demonstrations have no task values".into(),
        ));
    }
    // The family's uncoupled movements: reference variance and joint speed.
    let empty = Scene {
        obstacles: Vec::new(),
        avoidance: cfg.avoidance,
        influence: cfg.influence,
    };
    let mut family_variance: f64 = 0.0;
    let mut family_peak = [0.0f64; 2];
    let mut peak_phase_sum = 0.0;
    const FAMILY: usize = 10;
    // (peak speed, largest variance, peak sample's phase) of every family movement, in
    // parallel, folded in order
    let jobs: Vec<(usize, usize)> = (0..=FAMILY)
        .flat_map(|k| (0..2).map(move |mi| (k, mi)))
        .collect();
    let family = map_collect(jobs, |(k, mi)| -> Result<_, ExperimentError> {
        let h = lo + (hi - lo) * k as f64 / FAMILY as f64;
        let spec = Spec {
            h0: h,
            h1: h,
            phase: 0.0,
            radius: 0.0,
            change: None,
        };
        let m = [latent, &joint][mi];
        let r = run(m, cfg, &spec, &empty, Resolve::default())?;
        let phase = if mi == 0 {
            peak_sample(m, &r.joints)? as f64 / at_t as f64
        } else {
            0.0
        };
        Ok((
            mi,
            peak_speed(&r.joints, r.frame_time),
            super::max_variance(m, &r.latent)?,
            phase,
        ))
    })?;
    for (mi, speed, variance, phase) in family {
        family_peak[mi] = family_peak[mi].max(speed);
        if let Some(v) = variance {
            family_variance = family_variance.max(v);
        }
        peak_phase_sum += phase;
    }
    let training_variance = latent
        .latent
        .predictive_variance(latent.latent.latent_points())
        .map_err(|e| ExperimentError::Config(format!("predictive variance: {e}")))?
        .map_or(0.0, |v| v.mean());
    let mut rng = ChaCha8Rng::seed_from_u64(job_seed(cfg.seed, &[13]));
    let mut specs: Vec<Spec> = (0..cfg.scenes)
        .map(|_| {
            let l: f64 = rng.random_range(0.0..=1.0);
            let h = lo + l * (hi - lo);
            Spec {
                h0: h,
                h1: h,
                phase: rng.random_range(cfg.phase.0..=cfg.phase.1),
                radius: rng.random_range(cfg.radius.0..=cfg.radius.1),
                change: None,
            }
        })
        .collect();
    // every ordered pair of demonstrated heights, the upward changes first
    let mut pairs = Vec::new();
    for i in 0..heights.len() {
        for j in 0..heights.len() {
            if i != j {
                pairs.push((heights[i], heights[j]));
            }
        }
    }
    pairs.sort_by_key(|p| p.1 < p.0);
    for &change in &cfg.change_phases {
        if !(change > 0.0 && change < cfg.span) {
            return Err(ExperimentError::Config(format!(
                "punch coupling: a height change at phase {change} must lie in (0, span = {})",
                cfg.span
            )));
        }
        for &(h0, h1) in pairs.iter().take(cfg.height_changes) {
            specs.push(Spec {
                h0,
                h1,
                phase: rng.random_range(cfg.phase.0..=cfg.phase.1),
                radius: rng.random_range(cfg.radius.0..=cfg.radius.1),
                change: Some(change),
            });
        }
    }
    let latent_name = latent
        .provenance
        .spec
        .as_ref()
        .map_or("latent", |s| s.method.name());
    let methods: [(&str, &LatentDmpModel); 2] = [(latent_name, latent), ("joint", &joint)];
    // both models are fitted on the same demonstrations
    let demonstrated_acc = demonstrated_accelerations(latent);
    let mut rows = Vec::new();
    let mut summary = Vec::new();
    for (mi, (name, model)) in methods.into_iter().enumerate() {
        let jobs: Vec<(usize, Spec)> = specs.iter().copied().enumerate().collect();
        let method_rows = map_collect(jobs, |(s, spec)| -> Result<_, ExperimentError> {
            let mut row = CouplingPunchRow {
                method: name.to_string(),
                scene: s,
                kind: if spec.change.is_some() {
                    "height-change"
                } else {
                    "obstacle"
                }
                .into(),
                change_phase: spec.change,
                initial_request: spec.h0,
                requested: spec.h1,
                phase: spec.phase,
                radius: spec.radius,
                uncoupled_clearance: f64::INFINITY,
                min_clearance: f64::NEG_INFINITY,
                task_error: f64::INFINITY,
                variance_ratio: None,
                peak_speed_ratio: f64::INFINITY,
                acceleration_ratio: None,
                retargets: 0,
                unsolvable: false,
                error: String::new(),
                success: false,
            };
            let free = match run(model, cfg, &spec, &empty, Resolve::default()) {
                Ok(r) => r,
                Err(PipelineError::TaskMissed { .. }) => {
                    // the height change cannot be met even without an obstacle
                    row.unsolvable = true;
                    row.error = refusal(model, cfg, &spec, &empty)?;
                    return Ok(row);
                }
                Err(e) => return Err(e.into()),
            };
            let n = free.path.nrows();
            let k = ((spec.phase * at_t as f64).round() as usize).min(n - 1);
            let c = free.path.row(k);
            let scene = Scene {
                obstacles: vec![Obstacle::sphere([c[0], c[1], c[2]], spec.radius)],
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
            row.uncoupled_clearance = clearance_of(&free.path);
            let (a, b) = (free.path.row(0), free.path.row(n - 1));
            row.unsolvable = scene.clearance(&[a[0], a[1], a[2]]) <= 0.0
                || scene.clearance(&[b[0], b[1], b[2]]) <= 0.0;
            match run(model, cfg, &spec, &scene, cfg.resolve) {
                Ok(m) => {
                    row.min_clearance = clearance_of(&m.path);
                    row.task_error = (task_of(model, &m.joints)? - spec.h1).abs();
                    row.variance_ratio =
                        super::max_variance(model, &m.latent)?.map(|v| v / family_variance);
                    row.peak_speed_ratio = peak_speed(&m.joints, m.frame_time) / family_peak[mi];
                    row.acceleration_ratio = Some(acceleration_ratio(
                        &m.joints,
                        m.frame_time,
                        &demonstrated_acc,
                    ));
                    row.retargets = m.retargets;
                    row.success = failure(&row, cfg.variance_bound).is_empty();
                }
                Err(e) => row.error = e.to_string(),
            }
            Ok(row)
        })?;
        summary.push(summarise(name, &method_rows, cfg));
        rows.extend(method_rows);
    }
    Ok(CouplingPunchResult {
        avoidance: cfg.avoidance,
        influence: cfg.influence,
        tolerance: TASK_TOLERANCE,
        variance_bound: cfg.variance_bound,
        resolve: cfg.resolve,
        speed_limit: match cfg.speed_limit {
            SpeedLimit::Demonstrated { factor } => Some(factor),
            SpeedLimit::Off => None,
        },
        acceleration_limit: cfg.acceleration_limit.factor(),
        family_variance,
        training_variance,
        family_peak_speed: family_peak.to_vec(),
        family_peak_phase: peak_phase_sum / (FAMILY + 1) as f64,
        summary,
        rows,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// How the row's `error` of a height change refused on the uncoupled movement begins.
const REFUSED: &str = "refused on the uncoupled movement";
/// The word of that `error` that says the wrist was already above the new height.
const ALREADY: &str = "already";

/// Why a height change is refused on the uncoupled movement: the wrist has already risen
/// above the new height before the change (no rest of the movement can lower the peak), or
/// the rest of the movement cannot reach it.
fn refusal(
    model: &LatentDmpModel,
    cfg: &CouplingPunchConfig,
    spec: &Spec,
    empty: &Scene,
) -> Result<String, ExperimentError> {
    let before = Spec {
        change: None,
        h1: spec.h0,
        ..*spec
    };
    let r = run(model, cfg, &before, empty, Resolve::default())?;
    let n = r.joints.nrows();
    let k = spec
        .change
        .map_or(0, |p| (p * (n - 1) as f64 / cfg.span).round() as usize)
        .min(n - 1);
    let so_far = task_of(model, &r.joints.rows(0, k + 1).into_owned())?;
    Ok(if so_far > spec.h1 + TASK_TOLERANCE {
        format!(
            "{REFUSED}: the wrist has {ALREADY} risen to {:.1} cm by the change, above the new \
             height {:.1} cm",
            100.0 * so_far,
            100.0 * spec.h1
        )
    } else {
        format!("{REFUSED}: the rest of the movement cannot reach the new height")
    })
}

fn summarise(
    name: &str,
    method_rows: &[CouplingPunchRow],
    cfg: &CouplingPunchConfig,
) -> CouplingPunchSummary {
    let counted: Vec<&CouplingPunchRow> = method_rows.iter().filter(|r| !r.unsolvable).collect();
    let n = counted.len().max(1) as f64;
    let rate =
        |f: &dyn Fn(&CouplingPunchRow) -> bool| counted.iter().filter(|r| f(r)).count() as f64 / n;
    let changes: Vec<&&CouplingPunchRow> = counted
        .iter()
        .filter(|r| r.kind == "height-change")
        .collect();
    let made: Vec<&&CouplingPunchRow> = counted.iter().filter(|r| r.error.is_empty()).collect();
    let ng = made.len().max(1) as f64;
    let mut failures = [0; 4];
    for r in &counted {
        match failure(r, cfg.variance_bound) {
            "contact" => failures[0] += 1,
            "task" => failures[1] += 1,
            "variance" => failures[2] += 1,
            "error" => failures[3] += 1,
            _ => {}
        }
    }
    let vars: Vec<f64> = made.iter().filter_map(|r| r.variance_ratio).collect();
    let has_var = !vars.is_empty();
    CouplingPunchSummary {
        method: name.to_string(),
        scenes: counted.len(),
        height_change_scenes: changes.len(),
        success_rate: rate(&|r| r.success),
        height_change_success_rate: changes.iter().filter(|r| r.success).count() as f64
            / changes.len().max(1) as f64,
        clear_rate: rate(&|r| r.error.is_empty() && r.min_clearance > 0.0),
        task_rate: rate(&|r| r.task_error <= TASK_TOLERANCE),
        variance_rate: has_var.then(|| {
            rate(&|r| {
                r.error.is_empty() && r.variance_ratio.is_some_and(|v| v <= cfg.variance_bound)
            })
        }),
        failures,
        mean_min_clearance: made.iter().map(|r| r.min_clearance).sum::<f64>() / ng,
        worst_min_clearance: made
            .iter()
            .map(|r| r.min_clearance)
            .fold(f64::INFINITY, f64::min),
        mean_task_error: made.iter().map(|r| r.task_error).sum::<f64>() / ng,
        max_task_error: made.iter().map(|r| r.task_error).fold(0.0, f64::max),
        mean_variance_ratio: has_var.then(|| vars.iter().sum::<f64>() / vars.len() as f64),
        max_variance_ratio: has_var.then(|| vars.iter().copied().fold(0.0, f64::max)),
        mean_peak_speed_ratio: made.iter().map(|r| r.peak_speed_ratio).sum::<f64>() / ng,
        max_peak_speed_ratio: made.iter().map(|r| r.peak_speed_ratio).fold(0.0, f64::max),
        mean_acceleration_ratio: made
            .iter()
            .filter_map(|r| r.acceleration_ratio)
            .sum::<f64>()
            / ng,
        max_acceleration_ratio: made
            .iter()
            .filter_map(|r| r.acceleration_ratio)
            .fold(0.0, f64::max),
        unsolvable_scenes: method_rows.iter().filter(|r| r.unsolvable).count(),
        height_changes: cfg
            .change_phases
            .iter()
            .map(|&p| {
                let at: Vec<&CouplingPunchRow> = method_rows
                    .iter()
                    .filter(|r| r.change_phase == Some(p))
                    .collect();
                let refused = |r: &&&CouplingPunchRow| r.error.starts_with(REFUSED);
                HeightChangeRate {
                    phase: p,
                    scenes: at.len(),
                    refused: at.iter().filter(refused).count(),
                    already_above: at
                        .iter()
                        .filter(|r| refused(r) && r.error.contains(ALREADY))
                        .count(),
                    solvable: at.iter().filter(|r| !r.unsolvable).count(),
                    successes: at.iter().filter(|r| !r.unsolvable && r.success).count(),
                }
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(clearance: f64, task: f64, var: Option<f64>, error: &str) -> CouplingPunchRow {
        CouplingPunchRow {
            method: "m".into(),
            scene: 0,
            kind: "obstacle".into(),
            change_phase: None,
            initial_request: 0.05,
            requested: 0.05,
            phase: 0.3,
            radius: 0.04,
            uncoupled_clearance: -0.01,
            min_clearance: clearance,
            task_error: task,
            variance_ratio: var,
            peak_speed_ratio: 1.0,
            acceleration_ratio: None,
            retargets: 0,
            unsolvable: false,
            error: error.into(),
            success: false,
        }
    }

    #[test]
    fn failures_name_the_first_unmet_criterion_and_the_summary_counts_them() {
        let cfg = CouplingPunchConfig::default();
        let rows = [
            row(0.01, 0.001, Some(1.0), ""),
            row(-0.01, 0.001, Some(1.0), ""),
            row(0.01, 0.02, Some(1.0), ""),
            row(0.01, 0.001, Some(2.5), ""),
            row(f64::NEG_INFINITY, f64::INFINITY, None, "step failed"),
        ];
        let names: Vec<&str> = rows.iter().map(|r| failure(r, 2.0)).collect();
        assert_eq!(names, ["", "contact", "task", "variance", "error"]);
        let mut rows = rows.to_vec();
        for r in &mut rows {
            r.success = failure(r, 2.0).is_empty();
        }
        let mut unsolvable = row(0.01, 0.001, Some(1.0), "");
        unsolvable.unsolvable = true;
        rows.push(unsolvable);
        let s = summarise("m", &rows, &cfg);
        assert_eq!(s.scenes, 5);
        assert_eq!(s.unsolvable_scenes, 1);
        assert_eq!(s.failures, [1, 1, 1, 1]);
        assert!((s.success_rate - 0.2).abs() < 1e-12);
        assert!((s.clear_rate - 0.6).abs() < 1e-12);
        assert_eq!(s.variance_rate, Some(0.6));
        assert_eq!(s.max_variance_ratio, Some(2.5));
        assert!((s.worst_min_clearance + 0.01).abs() < 1e-12);
        assert!((s.max_task_error - 0.02).abs() < 1e-12);
    }
}
