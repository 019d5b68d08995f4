//! `latent-dmp reproduce`: run both experiments of the paper on the shipped data and write
//! `results.json`, the fitted models, `report.md`, `index.html` and the figures. The runs
//! are the library's ([`latent_dmp::experiments::reproduce`]); this module shows their
//! progress and writes the files.

use anyhow::{Context, Result};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use latent_dmp::experiments::reproduce::{ReproduceConfig, reproduce};
use latent_dmp::experiments::results::ReproduceResults;
use latent_dmp::experiments::{Phase, Progress};
use latent_dmp::latent::LatentModel;
use std::path::PathBuf;
use std::sync::Mutex;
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

pub use latent_dmp::experiments::reproduce::GPY_SECONDS_PER_FIT;

/// One bar per phase (with its ETA) on a terminal; one line per finished phase otherwise.
struct Bars {
    mp: MultiProgress,
    current: Mutex<Option<ProgressBar>>,
    visible: bool,
}

impl Bars {
    fn with<F: FnOnce(&ProgressBar)>(&self, f: F) {
        if let Some(pb) = self
            .current
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
        {
            f(pb);
        }
    }
}

impl Progress for Bars {
    fn add_total(&self, n: usize) {
        self.with(|pb| pb.inc_length(n as u64));
    }
    fn inc(&self, n: usize) {
        self.with(|pb| pb.inc(n as u64));
    }
    fn phase(&self, phase: Phase) {
        let pb = if self.visible {
            self.mp.add(ProgressBar::new(0))
        } else {
            ProgressBar::hidden()
        };
        pb.set_style(
            ProgressStyle::with_template(
                "{prefix:>15} [{bar:40}] {pos}/{len} {elapsed_precise} (ETA {eta})",
            )
            .expect("static template")
            .progress_chars("=> "),
        );
        pb.set_prefix(phase.label());
        *self.current.lock().unwrap_or_else(|e| e.into_inner()) = Some(pb);
    }
    fn phase_done(&self, phase: Phase, summary: &str) {
        if let Some(pb) = self
            .current
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
        {
            pb.finish();
        }
        log(self.visible, &format!("{}: {summary}", phase.label()));
    }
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
    let cfg = ReproduceConfig {
        data_dir: opts.data_dir.clone(),
        quick: opts.quick,
        seed: opts.seed,
        gpy_seconds_per_fit: opts.gpy_seconds_per_fit,
    };
    let bars = Bars {
        mp: MultiProgress::new(),
        current: Mutex::new(None),
        visible: opts.progress,
    };
    let run = reproduce(&cfg, &bars)?;
    let mut results = run.results;

    // Models.
    let models_dir = opts.out.join("models");
    std::fs::create_dir_all(&models_dir)?;
    for f in &run.fits {
        let name = format!(
            "{}-{}-q{}.json",
            f.method.name(),
            f.init,
            f.model.latent_dim()
        );
        let js = serde_json::to_vec(&f.model)?;
        crate::fsio::write_atomic(&models_dir.join(name), &js)?;
    }
    results.timing.total_seconds = start.elapsed().as_secs_f64();
    let js = serde_json::to_vec_pretty(&results)?;
    crate::fsio::write_atomic(&opts.out.join("results.json"), &js)?;
    crate::report::render(&results, &opts.out)?;
    Ok(results)
}

/// A line on stderr when progress bars are off or stderr is not a terminal.
fn log(progress: bool, msg: &str) {
    use std::io::IsTerminal;
    if progress && !std::io::stderr().is_terminal() {
        eprintln!("{msg}");
    }
}
