//! The arm experiment (paper §IV-A, Figs. 2, 5 and 6): interpolating straight upward
//! movements of the redundant 7-DoF arm by interpolating DMP start and goal.
//!
//! For interpolation width $w$ every $(w+1)$-th of the 36 movements is demonstrated, starting
//! at offset $o \in \{0, …, w\}$ (at most `max_offsets` offsets are used; results accumulate
//! over them). A latent model is fitted on the demonstrations, a DMP is learned on the first
//! demonstration's latent trajectory (the paper's footnote 2) and modulated to every
//! demonstration's latent start and end. For a skipped movement $k$ between neighbouring
//! demonstrations $a < k < b$, $\lambda = (k-a)/(b-a)$ and
//! $z_0 = (1-\lambda) z_0^{(a)} + \lambda z_0^{(b)}$, $g$ likewise; the generated latent
//! trajectory is mapped to joint space and scored against the inverse-kinematics ground truth
//! of movement $k$ ([`crate::kinematics::arm_score`]). Movements outside the first and last
//! demonstrations are not scored (that would be extrapolation).

use super::modulation::{self, endpoints, lerp};
use super::results::{Fig2, Fig5, Fig6Entry, Fig6MarginEntry, Fig6PValue, P2, RowInit};
use super::{ExperimentError, Progress, job_seed};
use crate::dmp::DmpParams;
use crate::eval::paired_t_test_greater;
use crate::init::Init;
use crate::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
use crate::kinematics::arm_score::{SuccessMargins, TrajectoryErrors, trajectory_errors};
use crate::latent::fit::{AnyModel, FitSpec};
use crate::latent::{LatentModel, Method};
use nalgebra::DMatrix;

/// Configuration of the arm experiment.
#[derive(Debug, Clone)]
pub struct ArmConfig {
    /// Data set geometry and sampling.
    pub dataset: ArmDatasetParams,
    /// Interpolation widths.
    pub widths: Vec<usize>,
    /// At most this many of the $w+1$ offsets per width.
    pub max_offsets: usize,
    /// Methods (joint space is always run as the baseline).
    pub methods: Vec<Method>,
    /// Initialisations of the iterative methods.
    pub inits: Vec<Init>,
    /// Latent dimension.
    pub latent_dim: usize,
    /// Optimiser iterations.
    pub max_iterations: usize,
    /// σ² of the simple sequence prior.
    pub sigma2: f64,
    /// Success margins.
    pub margins: SuccessMargins,
    /// Factors applied to all margins for the sensitivity table.
    pub margin_scales: Vec<f64>,
    /// DMP parameters.
    pub dmp: DmpParams,
    /// Seed.
    pub seed: u64,
}

impl Default for ArmConfig {
    fn default() -> Self {
        Self {
            dataset: ArmDatasetParams {
                n_samples: 10,
                ..ArmDatasetParams::default()
            },
            widths: (1..=10).collect(),
            max_offsets: 2,
            methods: vec![
                Method::Pca,
                Method::Gtm,
                Method::Ukr,
                Method::Gplvm,
                Method::GplvmBack,
                Method::Gpdm,
                Method::SsGplvm,
            ],
            inits: Init::ALL.to_vec(),
            latent_dim: 2,
            max_iterations: 500,
            sigma2: 1e-3,
            margins: SuccessMargins::default(),
            margin_scales: vec![0.5, 1.0, 2.0, 4.0],
            dmp: DmpParams::default(),
            seed: 1,
        }
    }
}

/// Demonstrated indices for width `w` and offset `o`.
pub fn demo_indices(n: usize, w: usize, o: usize) -> Vec<usize> {
    (o..n).step_by(w + 1).collect()
}

/// One (method, init, width, offset) job's scored interpolations.
#[derive(Debug, Clone)]
pub struct ArmJob {
    /// Method.
    pub method: Method,
    /// Initialisation (none where the method takes none).
    pub init: RowInit,
    /// Width.
    pub width: usize,
    /// Offset.
    pub offset: usize,
    /// Errors of every interpolated movement, with its index.
    pub errors: Vec<(usize, TrajectoryErrors)>,
    /// Generated joint trajectories of the interpolated movements (kept for figures).
    pub generated: Vec<(usize, DMatrix<f64>)>,
    /// Wall time of the latent-model fit, seconds.
    pub fit_seconds: f64,
    /// Errors of the demonstrated movements reproduced by modulation (DMP learned on the
    /// first demonstration, modulated to each demonstration's own start and goal).
    pub floor: Vec<(usize, TrajectoryErrors)>,
}

/// Run one job: fit, learn, modulate, interpolate, score.
pub fn run_job(
    data: &ArmDataset,
    cfg: &ArmConfig,
    spec: &FitSpec,
    width: usize,
    offset: usize,
) -> Result<ArmJob, ExperimentError> {
    let n = data.movements().len();
    let demos = demo_indices(n, width, offset);
    let seqs = data
        .joint_sequences(&demos)
        .map_err(|e| ExperimentError::Kinematics(e.to_string()))?;
    let t0 = std::time::Instant::now();
    let model: AnyModel = crate::latent::fit::fit(spec, &seqs, None)?;
    let fit_seconds = t0.elapsed().as_secs_f64();
    let z = model.latent_points();
    let first = seqs.split_rows(z, 0);
    let dmp = modulation::learn(&cfg.dmp, &first)?;
    let t = first.nrows();
    let ends: Vec<_> = (0..seqs.n_seq())
        .map(|s| endpoints(&seqs.split_rows(z, s)))
        .collect();
    let err = |e: crate::kinematics::KinematicsError| ExperimentError::Kinematics(e.to_string());
    let mut floor = Vec::with_capacity(demos.len());
    for (s, &k) in demos.iter().enumerate() {
        let zt = modulation::generate(&dmp, &ends[s].0, &ends[s].1, t)?;
        let q = model.map_to_data(&zt)?;
        let u = data.position(k).map_err(err)?;
        floor.push((k, trajectory_errors(data.params(), &q, u).map_err(err)?));
    }
    let mut errors = Vec::new();
    let mut generated = Vec::new();
    for (pair, win) in demos.windows(2).enumerate() {
        let (a, b) = (win[0], win[1]);
        for k in a + 1..b {
            let lambda = (k - a) as f64 / (b - a) as f64;
            let z0 = lerp(&ends[pair].0, &ends[pair + 1].0, lambda);
            let g = lerp(&ends[pair].1, &ends[pair + 1].1, lambda);
            let zt = modulation::generate(&dmp, &z0, &g, t)?;
            let q = model.map_to_data(&zt)?;
            let u = data
                .position(k)
                .map_err(|e| ExperimentError::Kinematics(e.to_string()))?;
            let e = trajectory_errors(data.params(), &q, u)
                .map_err(|e| ExperimentError::Kinematics(e.to_string()))?;
            errors.push((k, e));
            generated.push((k, q));
        }
    }
    Ok(ArmJob {
        method: spec.method,
        init: RowInit::of(spec.method, spec.init),
        width,
        offset,
        errors,
        generated,
        fit_seconds,
        floor,
    })
}

/// All jobs of the experiment, in a fixed order: joint space, then methods × inits, each over
/// widths × offsets.
pub fn jobs(cfg: &ArmConfig) -> Vec<(FitSpec, usize, usize)> {
    let mut specs = vec![FitSpec {
        method: Method::Joint,
        ..FitSpec::default()
    }];
    for &m in &cfg.methods {
        if m.uses_init() {
            for &init in &cfg.inits {
                specs.push(FitSpec {
                    method: m,
                    init,
                    ..FitSpec::default()
                });
            }
        } else if m != Method::Joint {
            specs.push(FitSpec {
                method: m,
                ..FitSpec::default()
            });
        }
    }
    let mut out = Vec::new();
    for spec in specs {
        for &w in &cfg.widths {
            for o in 0..(w + 1).min(cfg.max_offsets.max(1)) {
                let s = FitSpec {
                    latent_dim: cfg.latent_dim,
                    max_iterations: cfg.max_iterations,
                    sigma2: cfg.sigma2,
                    grow_k_until_connected: true,
                    seed: job_seed(
                        cfg.seed,
                        &[6, spec.method as u64, spec.init as u64, w as u64, o as u64],
                    ),
                    ..spec.clone()
                };
                out.push((s, w, o));
            }
        }
    }
    out
}

/// Run every job in parallel (results in job order).
pub fn run(
    data: &ArmDataset,
    cfg: &ArmConfig,
    progress: &dyn Progress,
) -> Result<Vec<ArmJob>, ExperimentError> {
    let jobs = jobs(cfg);
    progress.add_total(jobs.len());
    super::map_collect(jobs, |(spec, w, o)| {
        let r = run_job(data, cfg, &spec, w, o);
        progress.inc(1);
        r
    })
}

fn scaled(m: &SuccessMargins, s: f64) -> SuccessMargins {
    SuccessMargins {
        position: m.position * s,
        swivel: m.swivel * s,
        orientation: m.orientation * s,
    }
}

/// Fig. 6 cells, p-values, the margin sensitivity and the reproduction floor.
pub type Fig6Summary = (
    Vec<Fig6Entry>,
    Vec<Fig6PValue>,
    Vec<Fig6MarginEntry>,
    Vec<Fig6Entry>,
);

/// Fig. 6 cells, p-values and the margin sensitivity from the jobs.
pub fn summarise(jobs: &[ArmJob], cfg: &ArmConfig) -> Result<Fig6Summary, ExperimentError> {
    let mut keys: Vec<(Method, RowInit)> = Vec::new();
    for j in jobs {
        let k = (j.method, j.init);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let ratio = |m: Method, init: RowInit, w: usize, margins: &SuccessMargins| {
        let errs: Vec<&TrajectoryErrors> = jobs
            .iter()
            .filter(|j| j.method == m && j.init == init && j.width == w)
            .flat_map(|j| j.errors.iter().map(|(_, e)| e))
            .collect();
        let ok = errs.iter().filter(|e| e.within(margins)).count();
        (
            if errs.is_empty() {
                0.0
            } else {
                ok as f64 / errs.len() as f64
            },
            errs.len(),
        )
    };
    let mut fig6 = Vec::new();
    let mut margins = Vec::new();
    let mut floor = Vec::new();
    for (m, init) in &keys {
        for &w in &cfg.widths {
            let demos: Vec<&TrajectoryErrors> = jobs
                .iter()
                .filter(|j| j.method == *m && j.init == *init && j.width == w)
                .flat_map(|j| j.floor.iter().map(|(_, e)| e))
                .collect();
            let ok = demos.iter().filter(|e| e.within(&cfg.margins)).count();
            floor.push(Fig6Entry {
                method: *m,
                init: *init,
                width: w,
                success_ratio: if demos.is_empty() {
                    0.0
                } else {
                    ok as f64 / demos.len() as f64
                },
                n_trials: demos.len(),
            });
            let (r, n) = ratio(*m, *init, w, &cfg.margins);
            fig6.push(Fig6Entry {
                method: *m,
                init: *init,
                width: w,
                success_ratio: r,
                n_trials: n,
            });
            for &s in &cfg.margin_scales {
                margins.push(Fig6MarginEntry {
                    margin_scale: s,
                    method: *m,
                    init: *init,
                    width: w,
                    success_ratio: ratio(*m, *init, w, &scaled(&cfg.margins, s)).0,
                });
            }
        }
    }
    let joint: Vec<f64> = cfg
        .widths
        .iter()
        .map(|&w| ratio(Method::Joint, RowInit::None, w, &cfg.margins).0)
        .collect();
    let mut pvalues = Vec::new();
    for (m, init) in &keys {
        if *m == Method::Joint {
            continue;
        }
        let r: Vec<f64> = cfg
            .widths
            .iter()
            .map(|&w| ratio(*m, *init, w, &cfg.margins).0)
            .collect();
        let p = if r.len() >= 2 {
            paired_t_test_greater(&r, &joint)?
        } else {
            f64::NAN
        };
        pvalues.push(Fig6PValue {
            method: *m,
            init: *init,
            p_value: p,
        });
    }
    Ok((fig6, pvalues, margins, floor))
}

fn task_p2(m: &DMatrix<f64>) -> Vec<P2> {
    (0..m.nrows()).map(|i| [m[(i, 0)], m[(i, 1)]]).collect()
}

/// Fig. 5: demonstrations and movements to interpolate for width `w`, offset 0.
pub fn fig5(data: &ArmDataset, w: usize) -> Fig5 {
    let demos = demo_indices(data.movements().len(), w, 0);
    let (first, last) = (demos[0], *demos.last().unwrap_or(&0));
    let mut f = Fig5 {
        width: w,
        ..Fig5::default()
    };
    for (k, mv) in data.movements().iter().enumerate() {
        if demos.contains(&k) {
            f.demos.push(task_p2(&mv.task));
        } else if k > first && k < last {
            f.targets.push(task_p2(&mv.task));
        }
    }
    f
}

/// Fig. 2: task-space and joint-angle trajectories of the interpolated movements of a
/// joint-space job and an SS-GPLVM job (same width and offset).
pub fn fig2(data: &ArmDataset, joint: &ArmJob, ss: &ArmJob) -> Fig2 {
    let task_of = |q: &DMatrix<f64>| -> Vec<P2> {
        data.params()
            .task_space_of(q)
            .map(|s| s.iter().map(|x| [x.u, x.h]).collect())
            .unwrap_or_default()
    };
    let rows = |q: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..q.nrows())
            .map(|i| q.row(i).iter().copied().collect())
            .collect()
    };
    let truth: Vec<&DMatrix<f64>> = joint
        .generated
        .iter()
        .filter_map(|(k, _)| data.movements().get(*k).map(|m| &m.joints))
        .collect();
    Fig2 {
        width: joint.width,
        ground_truth: truth.iter().map(|q| task_of(q)).collect(),
        joint: joint.generated.iter().map(|(_, q)| task_of(q)).collect(),
        ss_gplvm: ss.generated.iter().map(|(_, q)| task_of(q)).collect(),
        joint_angles: vec![
            (
                "ground truth".into(),
                truth.iter().map(|q| rows(q)).collect(),
            ),
            (
                "joint space".into(),
                joint.generated.iter().map(|(_, q)| rows(q)).collect(),
            ),
            (
                "ss-gplvm".into(),
                ss.generated.iter().map(|(_, q)| rows(q)).collect(),
            ),
        ],
    }
}
