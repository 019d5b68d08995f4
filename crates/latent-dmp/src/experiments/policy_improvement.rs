//! Policy improvement in latent and joint space (see [`crate::pipeline::improve`]): the same PI-BB on
//! the DMP of an SS-GPLVM latent space, of a PCA latent space and of joint space.
//!
//! # Arm via-point
//! Demonstrations: every fourth of the 36 upward movements of the LWR 4+ data set
//! ([`ArmDataset`]). The task: the flange passes a Cartesian via-point at mid-movement that
//! no demonstration passes, and ends at the demonstrated goal of the base movement
//! ([`ViaPoint`]: distance + $10^{-4}$ · mean squared joint acceleration, dmpbbo's arm
//! demo). Optimiser: dmpbbo's arm-demo PI-BB (10 rollouts per update, eliteness 10,
//! covariance decay 0.9), the initial exploration [`PolicyConfig::exploration`] scaled by the
//! latent extent ([`ExplorationScale::Extent`]), both chosen on tuning seeds (1000..1020) and
//! via-points that are not evaluated (the example `improve_tuning`), the same in every space. Measured over the seeds: the
//! exploration rollouts until the mean's via-point error is ≤ 1 cm (capped), the final cost
//! and the Fig. 6 constraints of the final movement (largest tool-orientation and swivel
//! deviations from the demonstrated 180° / 30°, degrees).
//!
//! # Outside the latent family
//! A via-point off the demonstrations' task plane (Luck et al. 2016's critique of latent
//! search: the latent space holds only movements like the demonstrations): the latent
//! search alone, and with the joint-space residual ([`Selection::residual`]).
//!
//! # Punch target
//! [`punch_target`]: the wrist reaches a point at full extension 5 cm above the highest
//! demonstrated punch ([`PointTarget`]); measured: the task error and the largest GP
//! predictive variance along the final punch, against the largest along the demonstrated
//! family's movements (interpolations λ ∈ [0, 1] between every pair of demonstrations).

use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};

use super::{Counter, ExperimentError, Progress};
use crate::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
use crate::kinematics::arm_score::wrap_angle;
use crate::latent::LatentModel;
use crate::latent::Method;
use crate::latent::fit::{AnyModel, FitSpec};
use crate::pipeline::improve::{
    CurvePoint, ExplorationScale, Improve, ImproveError, Improvement, LatentPolicy, PiBb,
    PointTarget, RolloutBuffers, Selection, ViaPoint, improve,
};
use crate::pipeline::{LatentDmpModel, ModelMeta, Request};

/// Configuration of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyConfig {
    /// Arm data set.
    pub dataset: ArmDatasetParams,
    /// Demonstrated movements.
    pub demos: Vec<usize>,
    /// Base movement: demonstration index (of `demos`) whose start and goal are kept.
    pub base: usize,
    /// The via-point (m, robot base frame).
    pub via: [f64; 3],
    /// A via-point outside the latent family (off the task plane).
    pub outside_via: [f64; 3],
    /// When (fraction of the movement).
    pub at: f64,
    /// Optimiser seeds.
    pub seeds: Vec<u64>,
    /// How many of `seeds` (the first) the searches for the via-point outside the latent
    /// family run: that case shows what happens there, and its searches run to the cap
    /// (results recorded without it read as all the seeds).
    #[serde(default = "all_seeds")]
    pub outside_seeds: usize,
    /// The optimiser; `updates × rollouts_per_update` is the rollout cap.
    pub pibb: PiBb,
    /// Initial relative exploration ([`Improve::exploration`]).
    pub exploration: f64,
    /// Scaling of the forcing weights' exploration ([`Improve::scale`]; results recorded
    /// without it read as [`ExplorationScale::WeightRms`]).
    #[serde(default = "ExplorationScale::recorded")]
    pub scale: ExplorationScale,
    /// Via-point error counted as reached (m).
    pub tolerance: f64,
    /// Iterations of the SS-GPLVM fit.
    #[serde(rename = "iterations")]
    pub max_iterations: usize,
    /// Seed of the fits.
    pub fit_seed: u64,
    /// Stop a search once the mean's task error is ≤ `tolerance` (its last point then
    /// stands for the rest of the curve in the quartile curves).
    #[serde(default)]
    pub stop_at_tolerance: bool,
}

/// `outside_seeds` of results recorded before the field existed: every seed.
fn all_seeds() -> usize {
    usize::MAX
}

impl Default for PolicyConfig {
    fn default() -> Self {
        Self {
            dataset: ArmDatasetParams::default(),
            demos: (0..36).step_by(4).collect(),
            base: 4,
            via: [0.6, 0.05, 0.47],
            outside_via: [0.5, 0.0, 0.42],
            at: 0.5,
            seeds: (0..20).collect(),
            outside_seeds: 5,
            pibb: PiBb {
                updates: 200,
                ..PiBb::default()
            },
            exploration: crate::pipeline::improve::DEFAULT_EXPLORATION,
            scale: ExplorationScale::default(),
            tolerance: 0.01,
            max_iterations: 300,
            fit_seed: 1,
            stop_at_tolerance: false,
        }
    }
}

impl PolicyConfig {
    /// A reduced configuration for tests and `--quick`: 3 seeds, 300 rollouts, 12 samples
    /// per movement, 100 fit iterations.
    pub fn quick() -> Self {
        Self {
            dataset: ArmDatasetParams {
                n_samples: 12,
                ..ArmDatasetParams::default()
            },
            seeds: (0..3).collect(),
            pibb: PiBb {
                updates: 30,
                ..PiBb::default()
            },
            max_iterations: 100,
            ..Self::default()
        }
    }
}

/// Quartiles of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quartiles {
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
}

impl Quartiles {
    /// Quartiles by linear interpolation between order statistics (NaN for no values).
    pub fn of(values: &[f64]) -> Self {
        let mut v: Vec<f64> = values.to_vec();
        v.sort_by(f64::total_cmp);
        let at = |p: f64| {
            if v.is_empty() {
                return f64::NAN;
            }
            let x = p * (v.len() - 1) as f64;
            let i = x.floor() as usize;
            let j = (i + 1).min(v.len() - 1);
            v[i] + (x - i as f64) * (v[j] - v[i])
        };
        Self {
            q1: at(0.25),
            median: at(0.5),
            q3: at(0.75),
        }
    }
}

/// One space's runs on one task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpaceResult {
    /// `ss-gplvm`, `pca`, `joint`, or with `+residual`.
    pub space: String,
    /// Searched parameters.
    pub parameters: usize,
    /// Per seed: rollouts until the mean's task error ≤ tolerance (`None`: not within the cap).
    pub rollouts_to_tolerance: Vec<Option<usize>>,
    /// Quartiles of those rollouts, the cap standing for runs that did not reach it.
    pub rollouts: Quartiles,
    /// Runs that reached the tolerance.
    pub reached: usize,
    /// Per seed: final cost.
    pub final_cost: Vec<f64>,
    /// Per seed: final task error (m).
    pub final_error: Vec<f64>,
    /// Per seed: largest tool-orientation deviation of the final movement (degrees).
    pub orientation_deg: Vec<f64>,
    /// Per seed: largest swivel deviation of the final movement (degrees; NaN where the
    /// swivel is undefined).
    pub swivel_deg: Vec<f64>,
    /// Quartiles of the final error (m).
    pub error: Quartiles,
    /// Quartiles of the orientation deviation (degrees).
    pub orientation: Quartiles,
    /// Quartiles of the swivel deviation (degrees).
    pub swivel: Quartiles,
    /// Median over seeds of the mean's task error at every update.
    pub median_curve: Vec<f64>,
    /// Quartiles over seeds of the mean's task error (m) at every update (a search stopped
    /// at the tolerance holds its last value).
    #[serde(default)]
    pub curve: Vec<Quartiles>,
    /// Wall time of all seeds (s).
    pub seconds: f64,
}

/// The arm comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmViaPointResult {
    /// Configuration.
    pub config: PolicyConfig,
    /// Via-point error of the base movement in each space (m).
    pub initial_error: Vec<(String, f64)>,
    /// The in-family via-point.
    pub via_point: Vec<SpaceResult>,
    /// The via-point outside the latent family.
    pub outside: Vec<SpaceResult>,
    /// Per latent space, the smallest distance (m) from the via-point (first) and from the
    /// outside via-point (second) of the flange of any posture the latent model decodes on a
    /// 121 × 121 grid over its training latent points' bounding box widened by a quarter on
    /// each side: whether the latent family holds a posture at the via-point at all.
    #[serde(default)]
    pub reach: Vec<(String, f64, f64)>,
}

/// The smallest flange distances from `points` of the postures `model` decodes on a
/// 121 × 121 grid over its latent points' bounding box (widened by a quarter per side;
/// NaN for latent spaces of another dimension than 2).
///
/// # Errors
/// The model's mapping failing.
pub fn latent_reach<M: LatentModel>(
    model: &LatentDmpModel<M>,
    points: &[&ViaPoint],
) -> Result<Vec<f64>, ExperimentError> {
    let z = model.latent.latent_points();
    if z.ncols() != 2 {
        return Ok(vec![f64::NAN; points.len()]);
    }
    const G: usize = 121;
    let range = |j: usize| {
        let (lo, hi) = (z.column(j).min(), z.column(j).max());
        let w = 0.25 * (hi - lo);
        (lo - w, hi + w)
    };
    let ((a0, a1), (b0, b1)) = (range(0), range(1));
    let grid = DMatrix::from_fn(G * G, 2, |i, j| {
        let (u, v) = (
            (i % G) as f64 / (G - 1) as f64,
            (i / G) as f64 / (G - 1) as f64,
        );
        if j == 0 {
            a0 + u * (a1 - a0)
        } else {
            b0 + v * (b1 - b0)
        }
    });
    let q = model.latent.map_to_data(&grid)?;
    let mut best = vec![f64::INFINITY; points.len()];
    for i in 0..q.nrows() {
        let row = crate::kinematics::lwr::JointVector::from_fn(|j, _| q[(i, j)]);
        for (b, p) in best.iter_mut().zip(points) {
            let f = p.robot.flange(&row).translation.vector;
            *b = b.min((f - p.point).norm());
        }
    }
    Ok(best)
}

fn fit(
    seqs: &crate::Sequences,
    method: Method,
    cfg: &PolicyConfig,
    fps: f64,
) -> Result<LatentDmpModel, ExperimentError> {
    let spec = FitSpec {
        method,
        latent_dim: 2,
        max_iterations: cfg.max_iterations,
        seed: cfg.fit_seed,
        ..FitSpec::default()
    };
    LatentDmpModel::fit(seqs, &spec, ModelMeta::for_trajectories(seqs, fps), None)
        .map_err(|e| ExperimentError::Kinematics(e.to_string()))
}

fn improve_error(e: ImproveError) -> ExperimentError {
    ExperimentError::Kinematics(e.to_string())
}

/// Largest orientation and swivel deviations (degrees) of an arm movement.
fn constraints(params: &ArmDatasetParams, q: &DMatrix<f64>) -> Result<(f64, f64), ExperimentError> {
    let samples = params
        .task_space_of(q)
        .map_err(|e| ExperimentError::Kinematics(e.to_string()))?;
    let mut o: f64 = 0.0;
    let mut s: f64 = 0.0;
    for t in &samples {
        o = o.max(t.orientation_error);
        s = match t.swivel {
            Some(psi) => s.max(wrap_angle(psi - params.swivel).abs()),
            None => f64::NAN,
        };
    }
    Ok((o.to_degrees(), s.to_degrees()))
}

/// Run the search of one space on one via-point over every seed.
fn run_space<M: LatentModel + Sync>(
    name: &str,
    model: &LatentDmpModel<M>,
    cfg: &PolicyConfig,
    via: &ViaPoint,
    selection: &Selection,
    seeds: &[u64],
    progress: &dyn Progress,
) -> Result<SpaceResult, ExperimentError> {
    let t0 = std::time::Instant::now();
    let n = cfg.dataset.n_samples;
    let cap = cfg.pibb.updates * cfg.pibb.rollouts_per_update;
    let runs = super::map_collect(seeds.to_vec(), |seed| {
        let opts = Improve {
            pibb: cfg.pibb,
            selection: selection.clone(),
            exploration: cfg.exploration,
            scale: cfg.scale,
            samples: Some(n),
            seed,
        };
        let r = via_point_search(model, cfg, via, &opts)?;
        progress.inc(1);
        Ok::<_, ExperimentError>((r.improvement, r.orientation_deg, r.swivel_deg, r.parameters))
    })?;
    let mut out = SpaceResult {
        space: name.to_string(),
        parameters: runs.first().map_or(0, |r| r.3),
        rollouts_to_tolerance: Vec::new(),
        rollouts: Quartiles::of(&[]),
        reached: 0,
        final_cost: Vec::new(),
        final_error: Vec::new(),
        orientation_deg: Vec::new(),
        swivel_deg: Vec::new(),
        error: Quartiles::of(&[]),
        orientation: Quartiles::of(&[]),
        swivel: Quartiles::of(&[]),
        median_curve: Vec::new(),
        curve: Vec::new(),
        seconds: 0.0,
    };
    for (imp, o, s, _) in &runs {
        let hit = imp
            .curve
            .iter()
            .find(|c| c.task_error.is_some_and(|e| e <= cfg.tolerance))
            .map(|c| c.rollouts);
        out.rollouts_to_tolerance.push(hit);
        out.final_cost.push(imp.final_cost());
        out.final_error.push(
            imp.curve
                .last()
                .and_then(|c| c.task_error)
                .unwrap_or(f64::NAN),
        );
        out.orientation_deg.push(*o);
        out.swivel_deg.push(*s);
    }
    out.reached = out.rollouts_to_tolerance.iter().flatten().count();
    let counts: Vec<f64> = out
        .rollouts_to_tolerance
        .iter()
        .map(|r| r.unwrap_or(cap) as f64)
        .collect();
    out.rollouts = Quartiles::of(&counts);
    out.error = Quartiles::of(&out.final_error);
    out.orientation = Quartiles::of(&out.orientation_deg);
    out.swivel = Quartiles::of(&out.swivel_deg);
    let curves: Vec<&[CurvePoint]> = runs.iter().map(|r| r.0.curve.as_slice()).collect();
    out.curve = quartile_curve(&curves, cfg.pibb.updates + 1);
    out.median_curve = out.curve.iter().map(|q| q.median).collect();
    out.seconds = t0.elapsed().as_secs_f64();
    Ok(out)
}

/// One seeded search of [`PolicyConfig::base`]'s movement for `via` with `opts`, stopped by
/// the configuration's rule ([`PolicyConfig::stop_at_tolerance`]), and its final movement's
/// constraints.
#[derive(Debug, Clone)]
pub struct ViaPointSearch {
    /// The improvement (learning curve, final parameters).
    pub improvement: Improvement,
    /// Largest deviation of the final movement's tool orientation from the demonstrated one
    /// (degrees).
    pub orientation_deg: f64,
    /// Largest deviation of its swivel angle from the demonstrated one (degrees).
    pub swivel_deg: f64,
    /// Number of searched parameters.
    pub parameters: usize,
}

/// One via-point search of the benchmark ([`ViaPointSearch`]); `opts` gives the optimiser,
/// the parameter selection, the exploration and the seed, so that a study of the settings
/// (`examples/improve_tuning.rs`) runs the benchmark's own search.
///
/// # Errors
/// The search's and the kinematics' failures.
pub fn via_point_search<M: LatentModel + Sync>(
    model: &LatentDmpModel<M>,
    cfg: &PolicyConfig,
    via: &ViaPoint,
    opts: &Improve,
) -> Result<ViaPointSearch, ExperimentError> {
    let req = Request::interpolate(cfg.base, cfg.base, 0.0);
    let n = opts.samples.unwrap_or(cfg.dataset.n_samples);
    let mut stop = stop_rule(cfg);
    let improvement =
        improve(model, &req, via, "via-point", opts, &mut stop).map_err(improve_error)?;
    let (z0, g, d) = model.resolve(&req)?;
    let policy =
        LatentPolicy::new(model, z0, g, d, n, opts.selection.clone()).map_err(improve_error)?;
    let mut buf = RolloutBuffers::default();
    policy
        .rollout_into(&improvement.params, &mut buf)
        .map_err(improve_error)?;
    let q = policy.rollout(&improvement.params, &buf).joints.clone();
    let (orientation_deg, swivel_deg) = constraints(&cfg.dataset, &q)?;
    Ok(ViaPointSearch {
        improvement,
        orientation_deg,
        swivel_deg,
        parameters: policy.len(),
    })
}

/// The observer of a benchmark search: stop at the tolerance when the configuration says so.
fn stop_rule(cfg: &PolicyConfig) -> impl FnMut(&CurvePoint) -> bool + use<> {
    let (on, tol) = (cfg.stop_at_tolerance, cfg.tolerance);
    move |p: &CurvePoint| !(on && p.task_error.is_some_and(|e| e <= tol))
}

/// Quartiles over runs of the task error at each of `len` updates; a run that stopped
/// early holds its last value.
fn quartile_curve(curves: &[&[CurvePoint]], len: usize) -> Vec<Quartiles> {
    (0..len)
        .map(|u| {
            let e: Vec<f64> = curves
                .iter()
                .filter_map(|c| c.get(u).or(c.last()))
                .map(|p| p.task_error.unwrap_or(f64::NAN))
                .collect();
            Quartiles::of(&e)
        })
        .collect()
}

/// The arm via-point comparison (see the [module docs](self)).
///
/// # Errors
/// Data set, fit and search failures.
pub fn arm_via_point(cfg: &PolicyConfig) -> Result<ArmViaPointResult, ExperimentError> {
    arm_via_point_with(cfg, &Counter::default())
}

/// [`arm_via_point`], counting one unit of `progress` per finished search (3 spaces × the
/// seeds, and 5 cases outside the family × `outside_seeds`).
///
/// # Errors
/// As [`arm_via_point`].
pub fn arm_via_point_with(
    cfg: &PolicyConfig,
    progress: &dyn Progress,
) -> Result<ArmViaPointResult, ExperimentError> {
    let data = ArmDataset::generate(&cfg.dataset)
        .map_err(|e| ExperimentError::Kinematics(e.to_string()))?;
    let seqs = data
        .joint_sequences(&cfg.demos)
        .map_err(|e| ExperimentError::Kinematics(e.to_string()))?;
    let fps = (cfg.dataset.n_samples - 1) as f64 / cfg.dataset.duration;
    let models = [
        ("ss-gplvm", fit(&seqs, Method::SsGplvm, cfg, fps)?),
        ("pca", fit(&seqs, Method::Pca, cfg, fps)?),
        ("joint", fit(&seqs, Method::Joint, cfg, fps)?),
    ];
    let via = ViaPoint::new(Vector3::from(cfg.via), cfg.at).map_err(improve_error)?;
    let outside = ViaPoint::new(Vector3::from(cfg.outside_via), cfg.at).map_err(improve_error)?;
    let mut initial_error = Vec::new();
    let mut in_family = Vec::new();
    let mut off = Vec::new();
    let weights = Selection::default();
    let residual = Selection {
        residual: true,
        ..Selection::default()
    };
    let mut reach = Vec::new();
    let outside_seeds = &cfg.seeds[..cfg.outside_seeds.min(cfg.seeds.len())];
    for (name, model) in &models {
        if *name != "joint" {
            let r = latent_reach(model, &[&via, &outside])?;
            reach.push((name.to_string(), r[0], r[1]));
        }
        let g = model.generate(
            &Request::interpolate(cfg.base, cfg.base, 0.0),
            cfg.dataset.n_samples,
        )?;
        let e = (via
            .flange_at(&g.joints)
            .map_err(|e| ExperimentError::Kinematics(e.to_string()))?
            - via.point)
            .norm();
        initial_error.push((name.to_string(), e));
        in_family.push(run_space(
            name, model, cfg, &via, &weights, &cfg.seeds, progress,
        )?);
        off.push(run_space(
            name,
            model,
            cfg,
            &outside,
            &weights,
            outside_seeds,
            progress,
        )?);
        if *name != "joint" {
            off.push(run_space(
                &format!("{name}+residual"),
                model,
                cfg,
                &outside,
                &residual,
                outside_seeds,
                progress,
            )?);
        }
    }
    Ok(ArmViaPointResult {
        config: cfg.clone(),
        initial_error,
        via_point: in_family,
        outside: off,
        reach,
    })
}

/// The punch-target result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PunchTargetResult {
    /// The target (wrist relative to shoulder, m).
    pub target: [f64; 3],
    /// Highest demonstrated peak wrist height (m).
    pub demonstrated_peak: f64,
    /// Task error of the base movement (m).
    pub initial_error: f64,
    /// Per seed: final task error (m).
    pub final_error: Vec<f64>,
    /// Per seed: largest predictive variance along the final punch.
    pub final_variance: Vec<f64>,
    /// Largest predictive variance along the demonstrated family (λ ∈ [0, 1] between every
    /// pair of demonstrations).
    pub family_variance: f64,
    /// Per seed: rollouts until the task error ≤ tolerance.
    pub rollouts_to_tolerance: Vec<Option<usize>>,
    /// Quartiles of the final error (m).
    pub error: Quartiles,
    /// Per seed: final cost.
    #[serde(default)]
    pub final_cost: Vec<f64>,
    /// Quartiles of the rollouts to the tolerance (the cap for runs that did not reach it).
    #[serde(default)]
    pub rollouts: Option<Quartiles>,
    /// Rollout cap.
    #[serde(default)]
    pub cap: usize,
    /// Quartiles over seeds of the task error (m) at every update.
    #[serde(default)]
    pub curve: Vec<Quartiles>,
    /// Wall time (s).
    pub seconds: f64,
}

/// The punch target on a fitted punch model (see the [module docs](self)); the base
/// movement is the interpolation half-way between the first and the last demonstration.
///
/// # Errors
/// A model without the punching hand, search failures.
pub fn punch_target(
    model: &LatentDmpModel<AnyModel>,
    pibb: &PiBb,
    exploration: f64,
    seeds: &[u64],
    tolerance: f64,
) -> Result<PunchTargetResult, ExperimentError> {
    punch_target_with(
        model,
        pibb,
        exploration,
        seeds,
        tolerance,
        false,
        &Counter::default(),
    )
}

/// [`punch_target`], optionally stopping each search at the tolerance, one unit of
/// `progress` per seed.
///
/// # Errors
/// As [`punch_target`].
pub fn punch_target_with(
    model: &LatentDmpModel<AnyModel>,
    pibb: &PiBb,
    exploration: f64,
    seeds: &[u64],
    tolerance: f64,
    stop_at_tolerance: bool,
    progress: &dyn Progress,
) -> Result<PunchTargetResult, ExperimentError> {
    let t0 = std::time::Instant::now();
    let task =
        PointTarget::above_demonstrations(model, 0.05, "punch-target").map_err(improve_error)?;
    let peak = task.target.y - 0.05;
    let last = model.demos.len() - 1;
    let req = Request::interpolate(0, last, 0.5);
    let n = model.default_samples();
    let base = model.generate(&req, n)?;
    let dist = |q: &DMatrix<f64>| -> Result<f64, ExperimentError> {
        let v = model.body.hand_vectors(q, model.task_hand())?;
        Ok(v.iter()
            .map(|v| (v - task.target).norm())
            .fold(f64::INFINITY, f64::min))
    };
    let initial_error = dist(&base.joints)?;
    let mut family_variance: f64 = 0.0;
    for i in 0..model.demos.len() {
        for j in i + 1..model.demos.len() {
            for k in 0..=10 {
                let g = model.generate(&Request::interpolate(i, j, k as f64 / 10.0), n)?;
                family_variance =
                    family_variance.max(super::max_variance(model, &g.latent)?.unwrap_or(0.0));
            }
        }
    }
    let runs = super::map_collect(seeds.to_vec(), |seed| {
        let opts = Improve {
            pibb: *pibb,
            exploration,
            samples: Some(n),
            seed,
            ..Improve::default()
        };
        let mut stop = move |p: &CurvePoint| {
            !(stop_at_tolerance && p.task_error.is_some_and(|e| e <= tolerance))
        };
        let imp =
            improve(model, &req, &task, "punch-target", &opts, &mut stop).map_err(improve_error)?;
        progress.inc(1);
        let mut m = model.clone();
        m.apply_improvement(imp.clone()).map_err(improve_error)?;
        let g = m.generate(&m.improved_request().unwrap_or(req.clone()), n)?;
        Ok::<_, ExperimentError>((
            imp,
            dist(&g.joints)?,
            super::max_variance(&m, &g.latent)?.unwrap_or(0.0),
        ))
    })?;
    let final_error: Vec<f64> = runs.iter().map(|r| r.1).collect();
    let cap = pibb.updates * pibb.rollouts_per_update;
    let to_tol: Vec<Option<usize>> = runs
        .iter()
        .map(|r| {
            r.0.curve
                .iter()
                .find(|c| c.task_error.is_some_and(|e| e <= tolerance))
                .map(|c| c.rollouts)
        })
        .collect();
    let counts: Vec<f64> = to_tol.iter().map(|r| r.unwrap_or(cap) as f64).collect();
    let curves: Vec<&[CurvePoint]> = runs.iter().map(|r| r.0.curve.as_slice()).collect();
    Ok(PunchTargetResult {
        final_cost: runs.iter().map(|r| r.0.final_cost()).collect(),
        rollouts: Some(Quartiles::of(&counts)),
        cap,
        curve: quartile_curve(&curves, pibb.updates + 1),
        target: [task.target.x, task.target.y, task.target.z],
        demonstrated_peak: peak,
        initial_error,
        error: Quartiles::of(&final_error),
        final_error,
        final_variance: runs.iter().map(|r| r.2).collect(),
        family_variance,
        rollouts_to_tolerance: to_tol,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The policy-improvement benchmark of `reproduce` (`results.json` key
/// `policy_improvement`): [`arm_via_point_with`] and [`punch_target_with`] with the same
/// optimiser, every search stopped once the task error is ≤ the tolerance (the task is then
/// solved; the rollouts to it do not depend on what would follow) or at the cap.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PolicyImprovement {
    /// The arm via-point comparison (in and outside the latent family).
    pub arm: Option<ArmViaPointResult>,
    /// The punch target on the SS-GPLVM punch model.
    pub punch: Option<PunchTargetResult>,
    /// Wall time of the benchmark (s).
    pub seconds: f64,
}

/// The benchmark's configuration: [`PolicyConfig::default`] (20 seeds, cap 2000 rollouts)
/// or, when `quick`, [`PolicyConfig::quick`], both stopping at the tolerance.
pub fn benchmark_config(quick: bool) -> PolicyConfig {
    let mut c = if quick {
        PolicyConfig::quick()
    } else {
        PolicyConfig::default()
    };
    c.stop_at_tolerance = true;
    c
}

/// The benchmark's punch model: the default SS-GPLVM fit of the three training punches at
/// 33 frames (100 fit iterations when `quick`, else 500), with the sequences and metadata
/// it was fitted on (for baselines fitted on the same data).
pub struct PunchModel {
    /// The fitted model.
    pub model: LatentDmpModel,
    /// The training sequences.
    pub seqs: crate::Sequences,
    /// Their metadata (body, hand, task values).
    pub meta: ModelMeta,
}

/// Fit the benchmark's punch model ([`PunchModel`]) on the vendored data in `data_dir`.
///
/// # Errors
/// Data and fit failures.
pub fn fit_punch_model(
    data_dir: &std::path::Path,
    quick: bool,
    seed: u64,
) -> Result<PunchModel, ExperimentError> {
    use crate::data::load_punch_set;
    use crate::pipeline::{DemoSource, LoadOptions, load_demonstrations};
    let set = load_punch_set(data_dir.join("punches.json"))
        .map_err(|e| ExperimentError::Data(e.to_string()))?;
    let src = DemoSource::Amc {
        asf: Some(data_dir.join("cmu/13.asf")),
        amc: data_dir.join("cmu/13_17.amc"),
        segments: set.training.iter().map(|p| p.window).collect(),
    };
    let opts = LoadOptions {
        frames: Some(33),
        ..LoadOptions::default()
    };
    let (seqs, meta) =
        ModelMeta::from_demonstrations(load_demonstrations(&src, &opts, None)?, vec![]);
    let spec = FitSpec {
        max_iterations: if quick { 100 } else { 500 },
        seed,
        ..FitSpec::default()
    };
    let model = LatentDmpModel::fit(&seqs, &spec, meta.clone(), None)?;
    Ok(PunchModel { model, seqs, meta })
}

/// Run the benchmark on the vendored data in `data_dir` (the punch model: the default
/// SS-GPLVM fit of the three training punches at 33 frames; 100 fit iterations when
/// `quick`), one unit of `progress` per search.
///
/// # Errors
/// Data, fit and search failures.
pub fn benchmark(
    data_dir: &std::path::Path,
    quick: bool,
    progress: &dyn Progress,
) -> Result<PolicyImprovement, ExperimentError> {
    Ok(benchmark_with_model(data_dir, quick, progress)?.0)
}

/// [`benchmark`], also returning its punch model.
///
/// # Errors
/// As [`benchmark`].
pub fn benchmark_with_model(
    data_dir: &std::path::Path,
    quick: bool,
    progress: &dyn Progress,
) -> Result<(PolicyImprovement, PunchModel), ExperimentError> {
    let t0 = std::time::Instant::now();
    let cfg = benchmark_config(quick);
    // 3 spaces in the family, 5 searches outside it, and the punch.
    let outside = cfg.outside_seeds.min(cfg.seeds.len());
    progress.add_total(3 * cfg.seeds.len() + 5 * outside + cfg.seeds.len());
    let arm = arm_via_point_with(&cfg, progress)?;
    let pm = fit_punch_model(data_dir, quick, cfg.fit_seed)?;
    let punch = punch_target_with(
        &pm.model,
        &cfg.pibb,
        cfg.exploration,
        &cfg.seeds,
        cfg.tolerance,
        true,
        progress,
    )?;
    Ok((
        PolicyImprovement {
            arm: Some(arm),
            punch: Some(punch),
            seconds: t0.elapsed().as_secs_f64(),
        },
        pm,
    ))
}
