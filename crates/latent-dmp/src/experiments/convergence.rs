//! Beyond the paper: how Table II depends on the optimiser's iteration limit.
//!
//! The paper (and GPmat's `fgplvmOptimise`) runs netlab SCG for at most 500 iterations; on
//! the punches every GPLVM-family fit stops at that limit, not on netlab's tolerances
//! ($\max_i|\alpha d_i| < 10^{-4}$ **and** $|f_{\text{new}} - f_{\text{old}}| < 10^{-4}$,
//! [`crate::optim::scg()`]). For every cell of Table II in the GPLVM family (gplvm,
//! gplvm-back, gpdm, ss-gplvm × the initialisations) this study reports Table II's errors
//! ($e_r$, $e_m^{LS}$, $e_m^{JS}$: means and medians over data dimensions and ordered pairs,
//! computed by [`PunchFit::row`](super::punch::PunchFit::row)) at each iteration limit of
//! [`ConvergenceConfig::limits`] and at the **tolerance stop**: netlab's own rule above, run
//! until it holds or until [`ConvergenceConfig::tolerance_cap`] iterations.
//!
//! Cost: one SCG run per cell, of `max(limits, tolerance_cap)` iterations at most, that keeps
//! the iterate after every limit ([`fit_checkpoints`]). The first $k$ iterations of SCG do
//! not depend on its limit, so the model at limit $k$ is bitwise the model of a fit limited to
//! $k$ iterations; in particular the row at Table II's own limit is Table II's row. A limit
//! beyond the iteration where a run met the tolerances gets the converged model (as a fit
//! with that limit would).
//!
//! The means over cells ([`ConvergenceMean`], per method and over all cells, `method = "all"`)
//! are what the choice of the library's default limit is made on; Table II itself stays at
//! the paper's 500.
//!
//! # Measured (seed 1, `latent-dmp reproduce`)
//! Means over cells of Table II's per-cell $e_m^{JS}$ means (overall: 24 cells; per method:
//! 6 inits); the tolerance stop met the tolerances in 7 of 24 cells by 5000 iterations (all
//! six SS-GPLVM fits, after 978–4488 iterations; one GPLVM fit), so it equals the
//! 5000 row here:
//!
//! | stop | mean iterations | all | all, medians | $e_r$ | GPLVM | GPLVM+back | GPDM | SS-GPLVM |
//! |---|---|---|---|---|---|---|---|---|
//! | 250 | 248 | 0.828 | 0.541 | 0.094 | 1.019 | **0.654** | 1.466 | 0.174 |
//! | 500 (Table II, default) | 488 | 0.694 | 0.520 | 0.099 | 1.021 | 0.753 | **0.852** | **0.149** |
//! | 1000 | 966 | **0.687** | **0.491** | 0.092 | **0.956** | 0.741 | 0.876 | 0.176 |
//! | 2000 | 1866 | 0.719 | 0.531 | 0.090 | 0.970 | 0.795 | 0.939 | 0.172 |
//! | 5000 / tolerance | 4143 | 0.734 | 0.535 | **0.089** | 0.976 | 0.858 | 0.931 | 0.172 |
//!
//! Longer fits reconstruct better ($e_r$ falls by 10 %) but do not modulate better: the
//! overall mean is flat between 500 and 1000 (−1 %) and worse converged (+6 %), and the
//! SS-GPLVM, the library's default method, is best at 500 (converged: lines 0.078 → 0.061
//! and PPCA 0.093 → 0.067 gain, LE 0.068 → 0.272 loses). The default therefore stays at 500
//! iterations ([`FitSpec::default`](crate::latent::fit::FitSpec)), the paper's and GPmat's
//! setting; a fit run to convergence is `iterations` ≥ 5000 (netlab's tolerances stop it).

use super::punch::{self, PunchConfig, PunchData};
pub use super::results::{Convergence, ConvergenceMean, ConvergenceRow};
use super::{ExperimentError, Progress};
use crate::eval::{column_variance, varying_dims};
use crate::init::Init;
use crate::latent::fit::fit_checkpoints;
use crate::latent::{LatentModel, Method};

/// What the study runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergenceConfig {
    /// Methods (GPLVM family).
    pub methods: Vec<Method>,
    /// Initialisations.
    pub inits: Vec<Init>,
    /// Iteration limits, increasing.
    pub limits: Vec<usize>,
    /// Iteration cap of the tolerance stop.
    pub tolerance_cap: usize,
}

impl ConvergenceConfig {
    /// The full study: gplvm, gplvm-back, gpdm and ss-gplvm × the six initialisations, limits
    /// 250, 500, 1000, 2000 and 5000, tolerance stop capped at 5000 iterations.
    pub fn full() -> Self {
        Self {
            methods: vec![
                Method::Gplvm,
                Method::GplvmBack,
                Method::Gpdm,
                Method::SsGplvm,
            ],
            inits: Init::ALL.to_vec(),
            limits: vec![250, 500, 1000, 2000, 5000],
            tolerance_cap: 5000,
        }
    }

    /// A reduced study: the SS-GPLVM from the lines initialisation, limits ½, 1 and 2 × Table
    /// II's `iterations` (so that Table II's own limit is a row), tolerance cap 2 ×.
    pub fn quick(iterations: usize) -> Self {
        let k = iterations.max(2);
        Self {
            methods: vec![Method::SsGplvm],
            inits: vec![Init::Lines],
            limits: vec![k / 2, k, 2 * k],
            tolerance_cap: 2 * k,
        }
    }
}

/// Name of the tolerance stop in reports.
pub const TOLERANCE_RULE: &str = "netlab SCG tolerances: max |step| < 1e-4 and |Δf| < 1e-4";

/// Run the study on the punches with Table II's configuration `cfg` (latent dimension,
/// σ², DMP parameters, seeds and its iteration limit, reported as `table2_iterations`).
///
/// # Errors
/// [`ExperimentError::Data`] for limits that are empty, not increasing or zero; otherwise the
/// errors of the fits and of the error measures.
///
/// # Example
/// ```no_run
/// use latent_dmp::experiments::convergence::{study, ConvergenceConfig};
/// use latent_dmp::experiments::{Counter, punch};
/// let data = punch::load_training("data", 33).unwrap();
/// let cfg = punch::PunchConfig::default();
/// let out = study(&data, &cfg, &ConvergenceConfig::quick(100), &Counter::default()).unwrap();
/// assert!(out.rows.iter().all(|r| r.row.e_m_js_mean.is_finite()));
/// ```
pub fn study(
    data: &PunchData,
    cfg: &PunchConfig,
    study: &ConvergenceConfig,
    progress: &dyn Progress,
) -> Result<Convergence, ExperimentError> {
    let t0 = std::time::Instant::now();
    let limits = &study.limits;
    if limits.is_empty() || limits[0] == 0 || limits.windows(2).any(|w| w[0] >= w[1]) {
        return Err(ExperimentError::Data(format!(
            "convergence study: iteration limits {limits:?} must be positive and increasing"
        )));
    }
    if study.tolerance_cap == 0 {
        return Err(ExperimentError::Data(
            "convergence study: the tolerance cap must be at least 1 iteration".into(),
        ));
    }
    let var = column_variance(data.seqs.y());
    let mask = varying_dims(&var);
    let mut stops: Vec<usize> = limits.clone();
    stops.push(study.tolerance_cap);
    let cells: Vec<(Method, Init)> = study
        .methods
        .iter()
        .flat_map(|&m| study.inits.iter().map(move |&i| (m, i)))
        .collect();
    progress.add_total(cells.len());
    let per_cell = super::map_collect(cells, |(method, init)| {
        let spec = punch::table2_spec(cfg, method, init);
        let t = std::time::Instant::now();
        let models = fit_checkpoints(&spec, &data.seqs, &stops, &mut crate::optim::Silent)?;
        let seconds = t.elapsed().as_secs_f64();
        let mut rows = Vec::with_capacity(stops.len());
        for (j, model) in models.into_iter().enumerate() {
            let iterations = model.fit_report().iterations;
            let fit = punch::evaluate(data, cfg, &spec, model, seconds, &var, &mask)?;
            rows.push(ConvergenceRow {
                limit: (j < limits.len()).then(|| limits[j]),
                iterations,
                row: fit.row()?,
            });
        }
        progress.inc(1);
        Ok::<_, ExperimentError>(rows)
    })?;
    let n_fits = per_cell.len();
    let rows: Vec<ConvergenceRow> = per_cell.into_iter().flatten().collect();
    let means = means(&rows, &study.methods, &stops, limits.len());
    Ok(Convergence {
        limits: limits.clone(),
        tolerance: TOLERANCE_RULE.into(),
        tolerance_cap: study.tolerance_cap,
        table2_iterations: cfg.max_iterations,
        rows,
        means,
        n_fits,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// The study as `reproduce` runs it: [`ConvergenceConfig::full`], or with `quick`
/// [`ConvergenceConfig::quick`] at Table II's iterations.
///
/// # Errors
/// As [`study`].
pub fn run(
    data: &PunchData,
    cfg: &PunchConfig,
    quick: bool,
    progress: &dyn Progress,
) -> Result<Convergence, ExperimentError> {
    let c = if quick {
        ConvergenceConfig::quick(cfg.max_iterations)
    } else {
        ConvergenceConfig::full()
    };
    study(data, cfg, &c, progress)
}

fn means(
    rows: &[ConvergenceRow],
    methods: &[Method],
    stops: &[usize],
    n_limits: usize,
) -> Vec<ConvergenceMean> {
    let names: Vec<String> = methods
        .iter()
        .map(|m| m.name().to_string())
        .chain(std::iter::once("all".to_string()))
        .collect();
    let mut out = Vec::new();
    for name in &names {
        for (j, _) in stops.iter().enumerate() {
            let limit = (j < n_limits).then(|| stops[j]);
            let sel: Vec<&ConvergenceRow> = rows
                .iter()
                .filter(|r| r.limit == limit && (name == "all" || r.row.method.name() == name))
                .collect();
            let n = sel.len().max(1) as f64;
            let avg =
                |f: &dyn Fn(&ConvergenceRow) -> f64| sel.iter().map(|r| f(r)).sum::<f64>() / n;
            out.push(ConvergenceMean {
                method: name.clone(),
                limit,
                n_cells: sel.len(),
                iterations: avg(&|r| r.iterations as f64),
                n_converged: sel
                    .iter()
                    .filter(|r| r.row.stop_reason == "Converged")
                    .count(),
                e_r_mean: avg(&|r| r.row.e_r_mean),
                e_r_median: avg(&|r| r.row.e_r_median),
                e_m_ls_mean: avg(&|r| r.row.e_m_ls_mean),
                e_m_ls_median: avg(&|r| r.row.e_m_ls_median),
                e_m_js_mean: avg(&|r| r.row.e_m_js_mean),
                e_m_js_median: avg(&|r| r.row.e_m_js_median),
            });
        }
    }
    out
}
