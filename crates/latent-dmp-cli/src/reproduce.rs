//! `latent-dmp reproduce`: run both experiments of the paper on the shipped data and write
//! `results.json`, the fitted models, `report.md`, `index.html` and the figures.

use anyhow::{Context, Result};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use latent_dmp::experiments::arm::{self, ArmConfig};
use latent_dmp::experiments::ground_truth::{self, GroundTruthConfig};
use latent_dmp::experiments::punch::{self, PunchConfig, PunchData};
use latent_dmp::experiments::results::{
    LatentScatter, RESULTS_FORMAT_VERSION, ReproduceResults, RunConfig, Timing,
};
use latent_dmp::experiments::{Progress, dmp_sensitivity, findings};
use latent_dmp::init::Init;
use latent_dmp::kinematics::arm_dataset::ArmDataset;
use latent_dmp::latent::fit::TemplateKind;
use latent_dmp::latent::{LatentModel, Method};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of a reproduce run.
#[derive(Debug, Clone)]
pub struct ReproduceOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Reduced-size run.
    pub quick: bool,
    /// Seed.
    pub seed: u64,
    /// Folder with the vendored data (`cmu/13.asf`, `cmu/13_17.amc`, `punches.json`).
    pub data_dir: PathBuf,
    /// Show progress bars.
    pub progress: bool,
    /// GPy's seconds per 500-iteration fit of the anchor problem, for the GPy estimate
    /// (default [`GPY_SECONDS_PER_FIT`]).
    pub gpy_seconds_per_fit: f64,
}

/// GPy's wall time for one 500-iteration SCG fit of the 99 × 57 anchor problem (seconds,
/// the anchors' record, `bench/anchors/run.sh`): the default of `--gpy-seconds-per-fit`.
pub const GPY_SECONDS_PER_FIT: f64 = 6.3;

struct Bar(ProgressBar);

impl Progress for Bar {
    fn add_total(&self, n: usize) {
        self.0.inc_length(n as u64);
    }
    fn inc(&self, n: usize) {
        self.0.inc(n as u64);
    }
}

fn bar(mp: &MultiProgress, label: &str, visible: bool) -> Bar {
    let pb = if visible {
        mp.add(ProgressBar::new(0))
    } else {
        ProgressBar::hidden()
    };
    pb.set_style(
        ProgressStyle::with_template("{prefix:>10} [{bar:40}] {pos}/{len} {elapsed_precise}")
            .expect("static template")
            .progress_chars("=> "),
    );
    pb.set_prefix(label.to_string());
    Bar(pb)
}

fn punch_config(quick: bool, seed: u64) -> PunchConfig {
    let mut c = PunchConfig {
        seed,
        ..PunchConfig::default()
    };
    if quick {
        c.inits = vec![Init::Lines, Init::Pca];
        c.iterations = 100;
        c.fig9a_sigma2 = vec![1e-4, 1e-2, 1.0];
        c.fig9a_templates = TemplateKind::FIG9A[..2].to_vec();
    }
    c
}

fn arm_config(quick: bool, seed: u64) -> ArmConfig {
    let mut c = ArmConfig {
        seed,
        ..ArmConfig::default()
    };
    if quick {
        c.widths = vec![1, 3, 5];
        c.max_offsets = 1;
        c.inits = vec![Init::Lines, Init::Pca];
        c.methods = vec![Method::Pca, Method::Gplvm, Method::SsGplvm];
        c.iterations = 100;
        c.dataset.n_samples = 8;
    }
    c
}

/// Run everything and write the outputs; returns the results.
pub fn run(opts: &ReproduceOptions) -> Result<ReproduceResults> {
    let start = Instant::now();
    if !(opts.gpy_seconds_per_fit.is_finite() && opts.gpy_seconds_per_fit > 0.0) {
        anyhow::bail!(
            "--gpy-seconds-per-fit must be a positive number of seconds, got {}",
            opts.gpy_seconds_per_fit
        );
    }
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("cannot create output folder {}", opts.out.display()))?;
    let mp = MultiProgress::new();
    let pcfg = punch_config(opts.quick, opts.seed);
    let acfg = arm_config(opts.quick, opts.seed);

    // Punches: Table II, Figs. 7–9.
    let t_punch = Instant::now();
    let data = load_punches(&opts.data_dir, 33)?;
    let b = bar(&mp, "Table II", opts.progress);
    let fits = punch::table2(&data, &pcfg, &b)?;
    b.0.finish();
    log(
        opts,
        &format!(
            "Table II: {} fits in {:.1} s",
            fits.len(),
            t_punch.elapsed().as_secs_f64()
        ),
    );
    let mut table2 = Vec::new();
    for f in &fits {
        table2.push(f.row()?);
    }
    let t_sens = Instant::now();
    let dmp_grid = dmp_sensitivity::grid(&pcfg.dmp, opts.quick);
    let dmp_sensitivity = dmp_sensitivity::study(&fits, &data, &dmp_grid)?;
    log(
        opts,
        &format!(
            "DMP sensitivity: {} parameter sets x {} models in {:.1} s",
            dmp_grid.len(),
            fits.len(),
            t_sens.elapsed().as_secs_f64()
        ),
    );
    let b = bar(&mp, "Fig. 9(a)", opts.progress);
    let fig9a = punch::fig9a(&data, &pcfg, &b)?;
    b.0.finish();
    log(
        opts,
        &format!(
            "Fig. 9(a): {} fits, {:.1} s so far",
            fig9a.len(),
            t_punch.elapsed().as_secs_f64()
        ),
    );
    let best_gplvm = fits
        .iter()
        .filter(|f| f.method == Method::Gplvm)
        .min_by(|a, b| {
            let ea = table2_js(&table2, a.method, &a.init);
            let eb = table2_js(&table2, b.method, &b.init);
            ea.total_cmp(&eb)
        });
    let ss_lines = fits
        .iter()
        .find(|f| f.method == Method::SsGplvm && f.init == "lines")
        .or_else(|| fits.iter().find(|f| f.method == Method::SsGplvm));
    let mut fig8 = Vec::new();
    for f in [best_gplvm, ss_lines].into_iter().flatten() {
        fig8.push(punch::latent_map(f, &data, &pcfg.dmp, 40));
    }
    let mut fig9b = match ss_lines {
        Some(f) => punch::fig9b(f, &data, 0, 2, pcfg.n_interpolants, &pcfg.dmp)?,
        None => Default::default(),
    };
    fig9b.templates = pcfg
        .fig9a_templates
        .iter()
        .filter_map(|t| t.curve(33, 2).ok().map(|c| (t.name().to_string(), c)))
        .collect();
    let fig7 = fig7(&data, opts.seed)?;
    let punch_seconds = t_punch.elapsed().as_secs_f64();
    let b = bar(&mp, "Iterations", opts.progress);
    let convergence = latent_dmp::experiments::convergence::run(&data, &pcfg, opts.quick, &b)?;
    b.0.finish();
    log(
        opts,
        &format!(
            "Convergence: {} runs in {:.1} s",
            convergence.n_fits, convergence.seconds
        ),
    );

    // Beyond the paper: generated movements against real ones.
    let gt_sets = ground_truth::load_sets(&opts.data_dir, 2, 33)?;
    let gcfg = if opts.quick {
        GroundTruthConfig::quick(opts.seed)
    } else {
        GroundTruthConfig::full(opts.seed)
    };
    let b = bar(&mp, "Real jabs", opts.progress);
    let ground_truth = ground_truth::run(&gt_sets, &gcfg, &b)?;
    b.0.finish();
    log(
        opts,
        &format!(
            "Ground truth: {} fits in {:.1} s",
            ground_truth.n_fits, ground_truth.seconds
        ),
    );

    // Arm: Figs. 2, 5, 6.
    let t_arm = Instant::now();
    let arm_data =
        ArmDataset::generate(&acfg.dataset).map_err(|e| anyhow::anyhow!("arm data set: {e}"))?;
    let b = bar(&mp, "Fig. 6", opts.progress);
    let jobs = arm::run(&arm_data, &acfg, &b)?;
    b.0.finish();
    log(
        opts,
        &format!(
            "Fig. 6: {} arm jobs in {:.1} s",
            jobs.len(),
            t_arm.elapsed().as_secs_f64()
        ),
    );
    let (fig6, fig6_pvalues, fig6_margins, fig6_floor) = arm::summarise(&jobs, &acfg)?;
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
                && (j.init == "lines" || j.init == "none")
        })
    };
    let fig2 = match (pick(Method::Joint), pick(Method::SsGplvm)) {
        (Some(j), Some(s)) => arm::fig2(&arm_data, j, s),
        _ => Default::default(),
    };
    let arm_seconds = t_arm.elapsed().as_secs_f64();

    // Models.
    let models_dir = opts.out.join("models");
    std::fs::create_dir_all(&models_dir)?;
    for f in &fits {
        let name = format!(
            "{}-{}-q{}.json",
            f.method.name(),
            f.init,
            f.model.latent_dim()
        );
        let js = serde_json::to_vec(&f.model)?;
        crate::fsio::write_atomic(&models_dir.join(name), &js)?;
    }

    let n_fits = fits.len() + fig9a.len() + jobs.len() + ground_truth.n_fits;
    let mut per_method: Vec<(String, f64, usize)> = Vec::new();
    for f in &fits {
        let name = f.method.name().to_string();
        match per_method.iter_mut().find(|x| x.0 == name) {
            Some(x) => {
                x.1 += f.seconds;
                x.2 += 1;
            }
            None => per_method.push((name, f.seconds, 1)),
        }
    }
    let gp_family = [
        Method::Gplvm,
        Method::GplvmBack,
        Method::Gpdm,
        Method::SsGplvm,
    ];
    // GPy estimate from the measured per-fit ratio: GPy needs GPY_SECONDS_PER_FIT for a
    // 500-iteration fit of 99 points (the anchor problem, 99 × 57); our plain-GPLVM punch fits
    // are the same size (99 × 59), so their mean time gives the ratio, applied to the time of
    // every GPLVM-family fit of the run (punches, Fig. 9(a) and the arm).
    let is_gp = |m: Method| gp_family.contains(&m);
    let punch_gp: Vec<f64> = fits
        .iter()
        .filter(|f| f.method == Method::Gplvm)
        .map(|f| f.seconds)
        .collect();
    let ours_per_fit = punch_gp.iter().sum::<f64>() / punch_gp.len().max(1) as f64;
    let gpy_ratio = if ours_per_fit > 0.0 {
        opts.gpy_seconds_per_fit * pcfg.iterations as f64 / 500.0 / ours_per_fit
    } else {
        0.0
    };
    let ss_mean = {
        let v: Vec<f64> = fits
            .iter()
            .filter(|f| f.method == Method::SsGplvm)
            .map(|f| f.seconds)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let gp_seconds: f64 = fits
        .iter()
        .filter(|f| is_gp(f.method))
        .map(|f| f.seconds)
        .sum::<f64>()
        + fig9a.len() as f64 * ss_mean
        + jobs
            .iter()
            .filter(|j| is_gp(j.method))
            .map(|j| j.fit_seconds)
            .sum::<f64>();
    let mut results = ReproduceResults {
        format_version: RESULTS_FORMAT_VERSION,
        config: RunConfig {
            quick: opts.quick,
            seed: opts.seed,
            iterations: pcfg.iterations,
            methods: pcfg.methods.iter().map(|m| m.name().to_string()).collect(),
            inits: pcfg.inits.iter().map(|i| i.name().to_string()).collect(),
            widths: acfg.widths.clone(),
            max_offsets: acfg.max_offsets,
            arm_samples: acfg.dataset.n_samples,
            punch_frames: 33,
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
        },
        timing: Timing {
            total_seconds: 0.0,
            arm_seconds,
            punch_seconds,
            n_fits,
            mean_fit_seconds: per_method
                .into_iter()
                .map(|(n, s, c)| (n, s / c as f64))
                .collect(),
            gpy_estimate_seconds: gp_seconds * gpy_ratio / rayon::current_num_threads() as f64,
            gpy_seconds_per_fit: opts.gpy_seconds_per_fit,
            threads: rayon::current_num_threads(),
        },
        fig6,
        fig6_pvalues,
        fig6_margins,
        fig6_floor,
        table2,
        fig9a,
        fig9b,
        fig2,
        fig5,
        fig7,
        fig8,
        findings: Vec::new(),
        dmp_sensitivity,
        ground_truth,
        convergence,
    };
    results.findings = findings::check(&results);
    results.timing.total_seconds = start.elapsed().as_secs_f64();
    let js = serde_json::to_vec_pretty(&results)?;
    crate::fsio::write_atomic(&opts.out.join("results.json"), &js)?;
    crate::report::render(&results, &opts.out)?;
    Ok(results)
}

/// A line on stderr when progress bars are off or stderr is not a terminal.
fn log(opts: &ReproduceOptions, msg: &str) {
    use std::io::IsTerminal;
    if opts.progress && !std::io::stderr().is_terminal() {
        eprintln!("{msg}");
    }
}

fn table2_js(rows: &[latent_dmp::experiments::results::Table2Row], m: Method, init: &str) -> f64 {
    rows.iter()
        .find(|r| r.method == m.name() && r.init == init)
        .map_or(f64::INFINITY, |r| r.e_m_js_mean)
}

fn fig7(data: &PunchData, seed: u64) -> Result<Vec<LatentScatter>> {
    let mut out = Vec::new();
    for init in Init::ALL {
        let z = latent_dmp::init::initialise(
            init,
            &data.seqs,
            2,
            &latent_dmp::init::InitParams::default(),
            seed,
        )?;
        out.push(punch::scatter(&z, &data.seqs, &data.labels, init.name()));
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

/// Load the three training punches from the vendored data.
pub fn load_punches(data_dir: &Path, frames: usize) -> Result<PunchData> {
    Ok(punch::load_training(data_dir, frames)?)
}
