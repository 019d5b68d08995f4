//! Obstacle avoidance on the arm (Fig. 6 data set): a latent DMP coupled through the decoder
//! and the LWR flange, against a joint-space DMP coupled through the kinematic Jacobian.
//!
//! A model is fitted on every $(w+1)$-th of the data set's upward movements (width $w$, the
//! Fig. 6 layout). For each of `scenes` random scenes (fixed seed): a request interpolating
//! two neighbouring demonstrations at a random λ, and one sphere of radius
//! $r \sim U[r_{\min}, r_{\max}]$ centred on the *unperturbed* flange path at a random phase
//! $\varphi \sim U[\varphi_{\min}, \varphi_{\max}]$ of the movement (so the uncoupled movement
//! collides). The coupled movement ([`generate_coupled`], 1 ms steps) runs to $1.5\,T$.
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
//! on the joints, and the same pull-back goes through the kinematic Jacobian alone.

use super::{ExperimentError, job_seed};
use crate::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
use crate::kinematics::arm_score::{SuccessMargins, wrap_angle};
use crate::latent::Method;
use crate::latent::fit::FitSpec;
use crate::pipeline::coupling::{
    Avoidance, BatchOptions, CoupledMovement, Coupling, DEFAULT_INFLUENCE, Obstacle, Scene,
    TaskPoint, generate_coupled,
};
use crate::pipeline::{LatentDmpModel, ModelMeta, Request};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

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
    pub iterations: usize,
    /// Methods coupled (the latent model and the joint-space baseline).
    pub methods: Vec<Method>,
    /// Success margins (swivel and orientation; the goal tolerance is `margins.position`).
    pub margins: SuccessMargins,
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
            iterations: 500,
            methods: vec![Method::SsGplvm, Method::Joint],
            margins: SuccessMargins::default(),
            seed: 21,
        }
    }
}

/// One scene of one method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplingSceneRow {
    /// Method name.
    pub method: String,
    /// Scene index.
    pub scene: usize,
    /// Demonstration pair and λ of the request.
    pub pair: usize,
    /// λ.
    pub lambda: f64,
    /// Phase of the obstacle on the unperturbed path.
    pub phase: f64,
    /// Sphere radius (m).
    pub radius: f64,
    /// Smallest clearance of the unperturbed movement (m, < 0: it collides).
    pub uncoupled_clearance: f64,
    /// Smallest clearance of the coupled movement (m).
    pub min_clearance: f64,
    /// Flange distance at $1.5\,T$ to the unperturbed movement's at $1.5\,T$ (m).
    pub goal_error: f64,
    /// Largest swivel deviation (degrees; `inf` where undefined).
    pub max_swivel_error_deg: f64,
    /// Largest tool-orientation error (degrees).
    pub max_orientation_error_deg: f64,
    /// Coupled / unperturbed flange path length over $[0, 1.5\,T]$.
    pub path_length_ratio: f64,
    /// Peak joint speed (rad/s).
    pub peak_joint_velocity: f64,
    /// The sphere contains the start or the unperturbed end (the scene cannot be solved
    /// by any movement to that goal; excluded from the rates).
    pub unavoidable: bool,
    /// Why the coupled movement could not be generated (empty when it was).
    pub error: String,
    /// All criteria met.
    pub success: bool,
}

/// Means of one method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplingMethodSummary {
    /// Method name.
    pub method: String,
    /// Scenes counted (sphere around neither the start nor the end).
    pub avoidable_scenes: usize,
    /// Fraction of the avoidable scenes with success.
    pub success_rate: f64,
    /// Fraction without contact.
    pub clear_rate: f64,
    /// Fraction reaching the goal within the tolerance.
    pub goal_rate: f64,
    /// Fraction within the swivel and orientation margins throughout.
    pub constraint_rate: f64,
    /// Mean of the per-scene minimum clearance (m).
    pub mean_min_clearance: f64,
    /// Smallest minimum clearance (m).
    pub worst_min_clearance: f64,
    /// Mean path-length ratio.
    pub mean_path_length_ratio: f64,
    /// Largest peak joint speed (rad/s).
    pub max_peak_joint_velocity: f64,
    /// Peak joint speed of the unperturbed movements (rad/s).
    pub uncoupled_peak_joint_velocity: f64,
}

/// The benchmark's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplingArmResult {
    /// Avoidance term used.
    pub avoidance: Avoidance,
    /// Influence distance (m).
    pub influence: f64,
    /// Peak joint speed of the demonstrations (rad/s).
    pub demonstrated_peak_joint_velocity: f64,
    /// Per method.
    pub summary: Vec<CouplingMethodSummary>,
    /// Per scene and method.
    pub rows: Vec<CouplingSceneRow>,
}

fn peak_speed(q: &DMatrix<f64>, dt: f64) -> f64 {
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

/// Run the benchmark (see the [module docs](self)).
///
/// # Errors
/// Data set, fit or generation failures.
pub fn run_arm(cfg: &CouplingArmConfig) -> Result<CouplingArmResult, ExperimentError> {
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
    let mut rng = ChaCha8Rng::seed_from_u64(job_seed(cfg.seed, &[21]));
    let scenes: Vec<(usize, f64, f64, f64)> = (0..cfg.scenes)
        .map(|_| {
            (
                rng.random_range(0..demos.len() - 1),
                rng.random_range(0.0..=1.0),
                rng.random_range(cfg.phase.0..=cfg.phase.1),
                rng.random_range(cfg.radius.0..=cfg.radius.1),
            )
        })
        .collect();
    let batch = BatchOptions {
        samples: 301,
        substeps: 5,
        span: 1.5,
    };
    let at_t = 200; // sample of t = T
    let mut rows = Vec::new();
    let mut summary = Vec::new();
    for &method in &cfg.methods {
        let spec = FitSpec {
            method,
            latent_dim: if method == Method::Joint { 7 } else { 2 },
            iterations: cfg.iterations,
            seed: job_seed(cfg.seed, &[21, method as u64]),
            grow_k_until_connected: true,
            ..FitSpec::default()
        };
        let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, fps))?;
        let free_coupling = Coupling {
            point: Some(TaskPoint::LwrFlange),
            ..Coupling::default()
        };
        let mut uncoupled_peak: f64 = 0.0;
        let mut method_rows = Vec::new();
        for (s, &(pair, lambda, phase, radius)) in scenes.iter().enumerate() {
            let req = Request::interpolate(pair, pair + 1, lambda);
            let free = generate_coupled(&model, &req, &free_coupling, &batch)?;
            let dt = free.generated.frame_time;
            uncoupled_peak = uncoupled_peak.max(peak_speed(&free.generated.joints, dt));
            let k = ((phase * at_t as f64).round() as usize).min(at_t);
            let c = free.task_path.row(k);
            let scene = Scene {
                obstacles: vec![Obstacle::sphere([c[0], c[1], c[2]], radius)],
                avoidance: cfg.avoidance,
                influence: cfg.influence,
            };
            let clearance_of = |m: &CoupledMovement| {
                (0..m.task_path.nrows())
                    .map(|i| {
                        let r = m.task_path.row(i);
                        scene.clearance(&[r[0], r[1], r[2]])
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let uncoupled_clearance = clearance_of(&free);
            let end = free.task_path.row(at_t);
            let start = free.task_path.row(0);
            let unavoidable = scene.clearance(&[start[0], start[1], start[2]]) <= 0.0
                || scene.clearance(&[end[0], end[1], end[2]]) <= 0.0;
            let coupling = Coupling {
                scene: scene.clone(),
                ..free_coupling.clone()
            };
            let row = match generate_coupled(&model, &req, &coupling, &batch) {
                Ok(m) => {
                    let n = m.task_path.nrows();
                    let goal_error = (m.task_path.row(n - 1)
                        - free.task_path.row(free.task_path.nrows() - 1))
                    .norm();
                    let samples = data.task_space_of(&m.generated.joints).map_err(kin)?;
                    let mut swivel: f64 = 0.0;
                    let mut orient: f64 = 0.0;
                    for x in &samples {
                        orient = orient.max(x.orientation_error);
                        swivel = swivel.max(match x.swivel {
                            Some(psi) => wrap_angle(psi - cfg.dataset.swivel).abs(),
                            None => f64::INFINITY,
                        });
                    }
                    let min_clearance = m.min_clearance();
                    let success = min_clearance > 0.0
                        && goal_error <= cfg.margins.position
                        && swivel <= cfg.margins.swivel
                        && orient <= cfg.margins.orientation;
                    CouplingSceneRow {
                        method: method.name().to_string(),
                        scene: s,
                        pair,
                        lambda,
                        phase,
                        radius,
                        uncoupled_clearance,
                        min_clearance,
                        goal_error,
                        max_swivel_error_deg: swivel.to_degrees(),
                        max_orientation_error_deg: orient.to_degrees(),
                        path_length_ratio: path_length(&m.task_path) / path_length(&free.task_path),
                        peak_joint_velocity: peak_speed(&m.generated.joints, dt),
                        unavoidable,
                        error: String::new(),
                        success,
                    }
                }
                // A coupled movement that cannot be generated (non-finite) is a failure.
                Err(e) => CouplingSceneRow {
                    unavoidable,
                    error: e.to_string(),
                    method: method.name().to_string(),
                    scene: s,
                    pair,
                    lambda,
                    phase,
                    radius,
                    uncoupled_clearance,
                    min_clearance: f64::NEG_INFINITY,
                    goal_error: f64::INFINITY,
                    max_swivel_error_deg: f64::INFINITY,
                    max_orientation_error_deg: f64::INFINITY,
                    path_length_ratio: f64::INFINITY,
                    peak_joint_velocity: f64::INFINITY,
                    success: false,
                },
            };
            method_rows.push(row);
        }
        let counted: Vec<&CouplingSceneRow> =
            method_rows.iter().filter(|r| !r.unavoidable).collect();
        let n = counted.len().max(1) as f64;
        let rate = |f: &dyn Fn(&CouplingSceneRow) -> bool| {
            counted.iter().filter(|r| f(r)).count() as f64 / n
        };
        let generated: Vec<&&CouplingSceneRow> =
            counted.iter().filter(|r| r.error.is_empty()).collect();
        let ng = generated.len().max(1) as f64;
        summary.push(CouplingMethodSummary {
            method: method.name().to_string(),
            avoidable_scenes: counted.len(),
            success_rate: rate(&|r| r.success),
            clear_rate: rate(&|r| r.min_clearance > 0.0),
            goal_rate: rate(&|r| r.goal_error <= cfg.margins.position),
            constraint_rate: rate(&|r| {
                r.max_swivel_error_deg <= cfg.margins.swivel.to_degrees()
                    && r.max_orientation_error_deg <= cfg.margins.orientation.to_degrees()
            }),
            mean_min_clearance: generated.iter().map(|r| r.min_clearance).sum::<f64>() / ng,
            worst_min_clearance: generated
                .iter()
                .map(|r| r.min_clearance)
                .fold(f64::INFINITY, f64::min),
            mean_path_length_ratio: generated.iter().map(|r| r.path_length_ratio).sum::<f64>() / ng,
            max_peak_joint_velocity: generated
                .iter()
                .map(|r| r.peak_joint_velocity)
                .fold(0.0, f64::max),
            uncoupled_peak_joint_velocity: uncoupled_peak,
        });
        rows.extend(method_rows);
    }
    Ok(CouplingArmResult {
        avoidance: cfg.avoidance,
        influence: cfg.influence,
        demonstrated_peak_joint_velocity: demonstrated_peak,
        summary,
        rows,
    })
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
            iterations: 20,
            ..CouplingArmConfig::default()
        };
        let a = run_arm(&cfg).unwrap();
        assert_eq!(a.rows.len(), 4);
        assert!(a.rows.iter().all(|r| r.uncoupled_clearance < 0.0));
        let b = run_arm(&cfg).unwrap();
        assert_eq!(a, b);
        let json = serde_json::to_string(&a.summary).unwrap();
        assert!(json.contains("success_rate"));
    }
}
