//! Every experiment of `latent-dmp reproduce` in one call: [`reproduce`] runs the punches
//! (Table II, the DMP sensitivity study, Figs. 7–9), the ground-truth benchmark and the arm
//! (Figs. 2, 5, 6) and the obstacle-avoidance benchmark on it and on the punches on the vendored data and returns the [`ReproduceResults`] (with the
//! findings checked) and the fitted punch models. The full and the reduced (`quick`)
//! configurations are [`ReproduceConfig::punch`], [`ReproduceConfig::arm`] and
//! [`GroundTruthConfig::quick`]. Progress goes through [`Progress`], one [`Phase`] after the
//! other; nothing is printed.
//!
//! # The GPy estimate
//! GPy needs [`GPY_SECONDS_PER_FIT`] (the anchors' record, `bench/anchors/run.sh`) for one
//! 500-iteration SCG fit of the 99 × 57 anchor problem. The plain-GPLVM punch fits are the
//! same size (99 × 59), so their mean time gives the ratio GPy / this library, scaled to the
//! run's iteration count and applied to the time of every GPLVM-family fit of the run
//! (punches, Fig. 9(a) at the SS-GPLVM mean, the arm), divided by the threads used.

use super::arm::{self, ArmConfig};
use super::coupling::CouplingArmConfig;
use super::coupling_punch::CouplingPunchConfig;
use super::ground_truth::{self, GroundTruthConfig};
use super::punch::{self, PunchConfig, PunchData, PunchFit};
use super::results::{
    LatentScatter, RESULTS_FORMAT_VERSION, ReproduceResults, RowInit, RunConfig, Table2Row, Timing,
};
use super::{ExperimentError, Phase, Progress, dmp_sensitivity, findings};
use crate::init::Init;
use crate::kinematics::arm_dataset::ArmDataset;
use crate::latent::LatentError;
use crate::latent::Method;
use crate::latent::fit::TemplateKind;
use std::path::PathBuf;
use std::time::Instant;

/// GPy's wall time for one 500-iteration SCG fit of the 99 × 57 anchor problem (seconds).
pub const GPY_SECONDS_PER_FIT: f64 = 6.3;

/// Frames of every resampled punch.
const PUNCH_FRAMES: usize = 33;

/// What [`reproduce`] runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ReproduceConfig {
    /// Folder with the vendored data (`cmu/13.asf`, `cmu/13_17.amc`, `punches.json`).
    pub data_dir: PathBuf,
    /// The reduced configuration (fewer inits, methods, widths and iterations).
    pub quick: bool,
    /// Seed of every random choice.
    pub seed: u64,
    /// GPy's seconds per 500-iteration fit of the anchor problem (for the GPy estimate).
    pub gpy_seconds_per_fit: f64,
}

impl ReproduceConfig {
    /// The full run on `data_dir` with seed 1.
    pub fn new(data_dir: impl Into<PathBuf>) -> Self {
        ReproduceConfig {
            data_dir: data_dir.into(),
            quick: false,
            seed: 1,
            gpy_seconds_per_fit: GPY_SECONDS_PER_FIT,
        }
    }

    /// The punch experiment's configuration (reduced when `quick`).
    pub fn punch(&self) -> PunchConfig {
        let mut c = PunchConfig {
            seed: self.seed,
            ..PunchConfig::default()
        };
        if self.quick {
            c.inits = vec![Init::Lines, Init::Pca];
            c.max_iterations = 100;
            c.fig9a_sigma2 = vec![1e-4, 1e-2, 1.0];
            c.fig9a_templates = TemplateKind::FIG9A[..2].to_vec();
        }
        c
    }

    /// The arm experiment's configuration (reduced when `quick`).
    pub fn arm(&self) -> ArmConfig {
        let mut c = ArmConfig {
            seed: self.seed,
            ..ArmConfig::default()
        };
        if self.quick {
            c.widths = vec![1, 3, 5];
            c.max_offsets = 1;
            c.inits = vec![Init::Lines, Init::Pca];
            c.methods = vec![Method::Pca, Method::Gplvm, Method::SsGplvm];
            c.max_iterations = 100;
            c.dataset.n_samples = 8;
        }
        c
    }

    /// The obstacle-avoidance benchmark's configuration (reduced when `quick`,
    /// [`CouplingArmConfig::quick`]).
    pub fn coupling(&self) -> CouplingArmConfig {
        let c = if self.quick {
            CouplingArmConfig::quick()
        } else {
            CouplingArmConfig::full()
        };
        CouplingArmConfig {
            seed: c.seed.wrapping_add(self.seed.wrapping_sub(1)),
            ..c
        }
    }

    /// The punch obstacle scenes' configuration (reduced when `quick`,
    /// [`CouplingPunchConfig::quick`]).
    pub fn coupling_punch(&self) -> CouplingPunchConfig {
        let c = if self.quick {
            CouplingPunchConfig::quick()
        } else {
            CouplingPunchConfig::default()
        };
        CouplingPunchConfig {
            seed: c.seed.wrapping_add(self.seed.wrapping_sub(1)),
            ..c
        }
    }

    /// The ground-truth benchmark's configuration (reduced when `quick`).
    pub fn ground_truth(&self) -> GroundTruthConfig {
        if self.quick {
            GroundTruthConfig::quick(self.seed)
        } else {
            GroundTruthConfig::full(self.seed)
        }
    }

    fn check(&self) -> Result<(), ExperimentError> {
        if self.gpy_seconds_per_fit.is_finite() && self.gpy_seconds_per_fit > 0.0 {
            Ok(())
        } else {
            Err(ExperimentError::Config(format!(
                "gpy_seconds_per_fit must be a positive number of seconds, got {}",
                self.gpy_seconds_per_fit
            )))
        }
    }
}

/// What [`reproduce`] returns: the results and the fitted punch models of Table II.
pub struct Reproduction {
    /// Everything `results.json` holds (`timing.total_seconds` up to the return).
    pub results: ReproduceResults,
    /// The Table II fits, in the table's order.
    pub fits: Vec<PunchFit>,
}

/// Threads the parallel maps use.
fn threads() -> usize {
    #[cfg(feature = "parallel")]
    {
        rayon::current_num_threads()
    }
    #[cfg(not(feature = "parallel"))]
    {
        1
    }
}

/// Run every experiment of the paper and the ground-truth benchmark.
///
/// ```no_run
/// use latent_dmp::experiments::Counter;
/// use latent_dmp::experiments::reproduce::{ReproduceConfig, reproduce};
/// let cfg = ReproduceConfig { quick: true, ..ReproduceConfig::new("data") };
/// let run = reproduce(&cfg, &Counter::default()).unwrap();
/// assert!(!run.results.table2.is_empty());
/// assert!(run.results.findings.iter().all(|f| !f.claim.is_empty()));
/// ```
pub fn reproduce(
    cfg: &ReproduceConfig,
    progress: &dyn Progress,
) -> Result<Reproduction, ExperimentError> {
    let start = Instant::now();
    cfg.check()?;
    let pcfg = cfg.punch();
    let acfg = cfg.arm();
    let punches = punch_phases(cfg, &pcfg, progress)?;
    let data = &punches.data;

    // Beyond the paper: Table II's errors against the iteration limit.
    progress.phase(Phase::Convergence);
    let convergence = super::convergence::run(data, &pcfg, cfg.quick, progress)?;
    progress.phase_done(
        Phase::Convergence,
        &format!(
            "{} runs in {:.1} s",
            convergence.n_fits, convergence.seconds
        ),
    );

    // Beyond the paper: generated movements against real ones.
    let gt_sets = ground_truth::load_sets(&cfg.data_dir, 2, PUNCH_FRAMES)?;
    progress.phase(Phase::GroundTruth);
    let ground_truth = ground_truth::run(&gt_sets, &cfg.ground_truth(), progress)?;
    progress.phase_done(
        Phase::GroundTruth,
        &format!(
            "{} fits in {:.1} s",
            ground_truth.n_fits, ground_truth.seconds
        ),
    );

    let arm = arm_phase(&acfg, progress)?;
    let (policy_improvement, punch_model) = policy_improvement_phase(cfg, progress)?;
    let coupling = coupling_phase(cfg, &punch_model, progress)?;

    let fits = punches.fits;
    let n_fits = fits.len() + punches.fig9a.len() + arm.jobs.len() + ground_truth.n_fits;
    let gp_seconds = fits
        .iter()
        .filter(|f| is_gp(f.method))
        .map(|f| f.seconds)
        .sum::<f64>()
        + punches.fig9a.len() as f64 * mean_seconds(&fits, Method::SsGplvm)
        + arm
            .jobs
            .iter()
            .filter(|j| is_gp(j.method))
            .map(|j| j.fit_seconds)
            .sum::<f64>();
    let ours_per_fit = mean_seconds(&fits, Method::Gplvm);
    let gpy_ratio = if ours_per_fit > 0.0 {
        cfg.gpy_seconds_per_fit * pcfg.max_iterations as f64 / 500.0 / ours_per_fit
    } else {
        0.0
    };
    let mut results = ReproduceResults {
        format_version: RESULTS_FORMAT_VERSION,
        config: run_config(cfg, &pcfg, &acfg),
        timing: Timing {
            total_seconds: 0.0,
            arm_seconds: arm.seconds,
            punch_seconds: punches.seconds,
            n_fits,
            mean_fit_seconds: mean_fit_seconds(&fits),
            gpy_estimate_seconds: gp_seconds * gpy_ratio / threads() as f64,
            gpy_seconds_per_fit: cfg.gpy_seconds_per_fit,
            threads: threads(),
        },
        fig6: arm.fig6,
        fig6_pvalues: arm.fig6_pvalues,
        fig6_margins: arm.fig6_margins,
        fig6_floor: arm.fig6_floor,
        table2: punches.table2,
        fig9a: punches.fig9a,
        fig9b: punches.fig9b,
        fig2: arm.fig2,
        fig5: arm.fig5,
        fig7: punches.fig7,
        fig8: punches.fig8,
        findings: Vec::new(),
        dmp_sensitivity: punches.dmp_sensitivity,
        ground_truth,
        convergence,
        policy_improvement,
        coupling,
    };
    results.findings = findings::check(&results);
    results.timing.total_seconds = start.elapsed().as_secs_f64();
    Ok(Reproduction { results, fits })
}

/// What the paper's punch experiments give: the Table II fits and rows, the DMP
/// sensitivity, Figs. 7, 8, 9(a) and 9(b), and the data they were run on.
struct PunchPhases {
    data: PunchData,
    fits: Vec<PunchFit>,
    table2: Vec<Table2Row>,
    dmp_sensitivity: Vec<super::results::DmpSensitivityRow>,
    fig9a: Vec<super::results::Fig9aEntry>,
    fig9b: super::results::Fig9b,
    fig7: Vec<LatentScatter>,
    fig8: Vec<super::results::LatentMap>,
    /// Wall time of all of them.
    seconds: f64,
}

/// Punches: Table II, the DMP sensitivity study on its fits, Figs. 7–9.
fn punch_phases(
    cfg: &ReproduceConfig,
    pcfg: &PunchConfig,
    progress: &dyn Progress,
) -> Result<PunchPhases, ExperimentError> {
    let t_punch = Instant::now();
    let data = punch::load_training(&cfg.data_dir, PUNCH_FRAMES)?;
    progress.phase(Phase::Table2);
    let fits = punch::table2(&data, pcfg, progress)?;
    progress.phase_done(
        Phase::Table2,
        &format!(
            "{} fits in {:.1} s",
            fits.len(),
            t_punch.elapsed().as_secs_f64()
        ),
    );
    let table2 = fits
        .iter()
        .map(PunchFit::row)
        .collect::<Result<Vec<_>, _>>()?;
    let t_sens = Instant::now();
    let dmp_grid = dmp_sensitivity::grid(&pcfg.dmp, cfg.quick);
    progress.phase(Phase::DmpSensitivity);
    let dmp_sensitivity = dmp_sensitivity::study(&fits, &data, &dmp_grid, progress)?;
    progress.phase_done(
        Phase::DmpSensitivity,
        &format!(
            "{} parameter sets x {} models in {:.1} s",
            dmp_grid.len(),
            fits.len(),
            t_sens.elapsed().as_secs_f64()
        ),
    );
    progress.phase(Phase::Fig9a);
    let fig9a = punch::fig9a(&data, pcfg, progress)?;
    progress.phase_done(
        Phase::Fig9a,
        &format!(
            "{} fits, {:.1} s so far",
            fig9a.len(),
            t_punch.elapsed().as_secs_f64()
        ),
    );
    let (best_gplvm, ss_lines) = fig8_fits(&fits, &table2);
    let fig8 = [best_gplvm, ss_lines]
        .into_iter()
        .flatten()
        .map(|f| punch::latent_map(f, &data, &pcfg.dmp, 40))
        .collect();
    let mut fig9b = match ss_lines {
        Some(f) => punch::fig9b(f, &data, 0, 2, pcfg.n_interpolants, &pcfg.dmp)?,
        None => Default::default(),
    };
    fig9b.templates = pcfg
        .fig9a_templates
        .iter()
        .filter_map(|t| {
            t.curve(PUNCH_FRAMES, 2)
                .ok()
                .map(|c| (t.name().to_string(), c))
        })
        .collect();
    let fig7 = fig7(&data, cfg.seed)?;
    Ok(PunchPhases {
        data,
        fits,
        table2,
        dmp_sensitivity,
        fig9a,
        fig9b,
        fig7,
        fig8,
        seconds: t_punch.elapsed().as_secs_f64(),
    })
}

/// What the arm experiments give: the Fig. 6 jobs, their summaries, Figs. 2 and 5.
struct ArmPhase {
    jobs: Vec<arm::ArmJob>,
    fig6: Vec<super::results::Fig6Entry>,
    fig6_pvalues: Vec<super::results::Fig6PValue>,
    fig6_margins: Vec<super::results::Fig6MarginEntry>,
    fig6_floor: Vec<super::results::Fig6Entry>,
    fig2: super::results::Fig2,
    fig5: super::results::Fig5,
    /// Wall time.
    seconds: f64,
}

/// Arm: Figs. 2, 5, 6.
fn arm_phase(acfg: &ArmConfig, progress: &dyn Progress) -> Result<ArmPhase, ExperimentError> {
    let t_arm = Instant::now();
    let arm_data = ArmDataset::generate(&acfg.dataset)
        .map_err(|e| ExperimentError::Kinematics(format!("arm data set: {e}")))?;
    progress.phase(Phase::Fig6);
    let jobs = arm::run(&arm_data, acfg, progress)?;
    progress.phase_done(
        Phase::Fig6,
        &format!(
            "{} arm jobs in {:.1} s",
            jobs.len(),
            t_arm.elapsed().as_secs_f64()
        ),
    );
    let (fig6, fig6_pvalues, fig6_margins, fig6_floor) = arm::summarise(&jobs, acfg)?;
    let fig_w = if acfg.widths.contains(&5) {
        5
    } else {
        acfg.widths[0]
    };
    let fig5 = arm::fig5(&arm_data, fig_w);
    let pick = |m: Method| {
        jobs.iter().find(|j| {
            j.method == m
                && j.width == fig_w
                && j.offset == 0
                && matches!(j.init, RowInit::Init(Init::Lines) | RowInit::None)
        })
    };
    let fig2 = match (pick(Method::Joint), pick(Method::SsGplvm)) {
        (Some(j), Some(s)) => arm::fig2(&arm_data, j, s),
        _ => Default::default(),
    };
    Ok(ArmPhase {
        jobs,
        fig6,
        fig6_pvalues,
        fig6_margins,
        fig6_floor,
        fig2,
        fig5,
        seconds: t_arm.elapsed().as_secs_f64(),
    })
}

/// Beyond the paper: obstacle avoidance through the latent map on the arm, and on the
/// punches (the policy-improvement benchmark's punch model).
fn coupling_phase(
    cfg: &ReproduceConfig,
    punch_model: &super::policy_improvement::PunchModel,
    progress: &dyn Progress,
) -> Result<super::results::CouplingArmResult, ExperimentError> {
    progress.phase(Phase::Coupling);
    let mut coupling = super::coupling::run_arm(&cfg.coupling())?;
    let punch_coupling = super::coupling_punch::run_punch(
        &punch_model.model,
        &punch_model.seqs,
        &punch_model.meta,
        &cfg.coupling_punch(),
    )?;
    let punch_note = format!(
        "; {} punch scenes x {} methods in {:.1} s",
        punch_coupling.rows.len() / punch_coupling.summary.len().max(1),
        punch_coupling.summary.len(),
        punch_coupling.seconds
    );
    coupling.punch = Some(punch_coupling);
    progress.phase_done(
        Phase::Coupling,
        &format!(
            "{} scenes x {} methods in {:.1} s{punch_note}",
            coupling.rows.len() / coupling.summary.len().max(1),
            coupling.summary.len(),
            coupling.seconds
        ),
    );
    Ok(coupling)
}

/// The run's configuration as results.json records it.
fn run_config(cfg: &ReproduceConfig, pcfg: &PunchConfig, acfg: &ArmConfig) -> RunConfig {
    RunConfig {
        quick: cfg.quick,
        seed: cfg.seed,
        iterations: pcfg.max_iterations,
        methods: pcfg.methods.iter().map(|m| m.name().to_string()).collect(),
        inits: pcfg.inits.iter().map(|i| i.name().to_string()).collect(),
        widths: acfg.widths.clone(),
        max_offsets: acfg.max_offsets,
        arm_samples: acfg.dataset.n_samples,
        punch_frames: PUNCH_FRAMES,
        latent_dim: pcfg.latent_dim,
        sigma2: pcfg.sigma2,
        dmp: pcfg.dmp.clone(),
        margins: format!(
            "position ≤ {:.1} cm, swivel ≤ {:.1}°, orientation ≤ {:.1}° at every sample",
            acfg.margins.position * 100.0,
            acfg.margins.swivel.to_degrees(),
            acfg.margins.orientation.to_degrees()
        ),
        notes: notes(),
    }
}

/// Beyond the paper: the policy-improvement benchmark
/// ([`super::policy_improvement::benchmark`]) as its own phase, with its punch model.
fn policy_improvement_phase(
    cfg: &ReproduceConfig,
    progress: &dyn Progress,
) -> Result<
    (
        super::policy_improvement::PolicyImprovement,
        super::policy_improvement::PunchModel,
    ),
    ExperimentError,
> {
    progress.phase(Phase::PolicyImprovement);
    let out = super::policy_improvement::benchmark_with_model(&cfg.data_dir, cfg.quick, progress)?;
    progress.phase_done(Phase::PolicyImprovement, &format!("{:.1} s", out.0.seconds));
    Ok(out)
}

/// The fits of Fig. 8: the standard GPLVM with the lowest Table II modulation error, and
/// the SS-GPLVM initialised by lines (any SS-GPLVM if none was).
fn fig8_fits<'a>(
    fits: &'a [PunchFit],
    table2: &[Table2Row],
) -> (Option<&'a PunchFit>, Option<&'a PunchFit>) {
    let js = |f: &PunchFit| {
        table2
            .iter()
            .find(|r| r.method == f.method && r.init == f.init)
            .map_or(f64::INFINITY, |r| r.e_m_js_mean)
    };
    let best_gplvm = fits
        .iter()
        .filter(|f| f.method == Method::Gplvm)
        .min_by(|a, b| js(a).total_cmp(&js(b)));
    let ss_lines = fits
        .iter()
        .find(|f| f.method == Method::SsGplvm && f.init == RowInit::Init(Init::Lines))
        .or_else(|| fits.iter().find(|f| f.method == Method::SsGplvm));
    (best_gplvm, ss_lines)
}

/// The GPLVM family (the fits the GPy estimate covers).
fn is_gp(m: Method) -> bool {
    matches!(
        m,
        Method::Gplvm | Method::GplvmBack | Method::Gpdm | Method::SsGplvm
    )
}

/// Mean fit time of the fits of `method` (0 without any).
fn mean_seconds(fits: &[PunchFit], method: Method) -> f64 {
    let v: Vec<f64> = fits
        .iter()
        .filter(|f| f.method == method)
        .map(|f| f.seconds)
        .collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Mean fit time per method, in the order the methods first appear.
fn mean_fit_seconds(fits: &[PunchFit]) -> Vec<(String, f64)> {
    let mut per_method: Vec<(Method, f64, usize)> = Vec::new();
    for f in fits {
        match per_method.iter_mut().find(|x| x.0 == f.method) {
            Some(x) => {
                x.1 += f.seconds;
                x.2 += 1;
            }
            None => per_method.push((f.method, f.seconds, 1)),
        }
    }
    per_method
        .into_iter()
        .map(|(m, s, c)| (m.name().to_string(), s / c as f64))
        .collect()
}

/// Fig. 7: the six initialisations of the punches.
fn fig7(data: &PunchData, seed: u64) -> Result<Vec<LatentScatter>, ExperimentError> {
    let mut out = Vec::new();
    for init in Init::ALL {
        let z = crate::init::initialise(
            init,
            &data.seqs,
            2,
            &crate::init::InitParams::default(),
            seed,
        )
        .map_err(LatentError::from)?;
        out.push(punch::scatter(&z, &data.seqs, &data.labels, init.into()));
    }
    Ok(out)
}

fn notes() -> Vec<String> {
    vec![
        "Punches: CMU subject 13, trial 17 (left jabs high 2578–2647, low 348–405, very low \
         3905–3970), every 2nd frame, resampled to 33 frames by not-a-knot cubic splines; \
         pose = 56 rotational channels + root orientation as continuous yaw–pitch–roll \
         (the paper used 57 Euler angles of 19 joints of another subject)."
            .into(),
        "Time is normalised per sequence (t ∈ [0, 1]); only z0 and g are modulated.".into(),
        "Arm: KUKA LWR 4+ (the commercial DLR LWR-III) with analytic IK at a fixed swivel \
         angle; the paper's own data set is not public."
            .into(),
    ]
}
