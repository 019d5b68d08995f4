//! How much the DMP's learning parameters matter, measured on what the DMP is for.
//!
//! Table II of the paper measures how well one DMP, learned on one punch's latent trajectory
//! and modulated to another punch's latent start and goal, reproduces that other punch
//! ($e_m^{JS}$, [`super::modulation`]). This study re-uses the fitted latent models of
//! Table II (a DMP costs microseconds; the fits are the expensive part) and recomputes, for
//! every DMP parameter set of a grid and every fitted model:
//!
//! * $e_m^{JS}$ (mean and median over data dimensions and ordered pairs), the measure the DMP
//!   defaults are chosen on;
//! * the *reproduction* nMSE: the DMP learned on a sequence, run to that sequence's own latent
//!   start and goal, against the sequence in latent space (normalised by the latent
//!   variance), mean over sequences and dimensions. This is what a DMP library usually
//!   optimises; it is shown beside $e_m^{JS}$ to see whether it predicts it. (On smooth
//!   synthetic demonstrations the ranking of the derivative estimators is the inverse of
//!   their ranking on $e_m^{JS}$; see [`crate::dmp::DmpParams`]'s module docs.)
//!
//! The grid ([`grid`]) crosses every derivative estimator with the number of basis
//! functions, and varies the width overlap, the RK4 substeps and the degenerate-dimension
//! threshold one at a time around the default ([`DmpParams::default`]).
//!
//! Why modulation punishes accurate derivatives: the forcing term learned on sequence $i$ is
//! replayed with the factor $s = (g - z_0)/(g^* - z_0^*)$; a stencil with a large noise gain
//! fits the latent trajectory's sample-to-sample wiggles into the forcing term, and $s$
//! stretches them into the modulated movement (Fig. 8(b)'s zigzag), where they are not part
//! of the target sequence.
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, Table II (the modulation error) and §III ("a wide range of choices gives good
//!   results" for the DMP's parameters).

use super::modulation::{self, endpoints};
use super::punch::{PunchData, PunchFit};
use super::results::DmpSensitivityRow;
use super::{ExperimentError, Progress, map_collect};
use crate::dmp::{Derivatives, DmpParams};
use crate::eval::{Summary, column_variance, nmse_per_dim, varying_dims};
use crate::latent::{LatentModel, Method};

/// The derivative estimators of the study.
pub fn estimators() -> Vec<Derivatives> {
    vec![
        Derivatives::CentralDifference,
        Derivatives::RepeatedGradient,
        Derivatives::FiniteDifference { points: 5 },
        Derivatives::FiniteDifference { points: 7 },
        Derivatives::Spline,
        Derivatives::SavitzkyGolay {
            window: 7,
            order: 3,
        },
    ]
}

/// The parameter grid around `base`: every estimator × `n_basis` ∈ {10, 15, 20, 30, 50}
/// (the other fields as in `base`), then one field at a time for the estimator of `base`:
/// `width_overlap` ∈ {0.5, 0.65, 0.9, 0.95}, `substeps` ∈ {1, 2, 8},
/// `degenerate_rel` ∈ {0, 10⁻³, 5·10⁻³, 2·10⁻², 5·10⁻²}. `quick` keeps the estimators
/// × {10, 20, 50} only. No duplicates; `base` itself is in the grid.
pub fn grid(base: &DmpParams, quick: bool) -> Vec<DmpParams> {
    let bases: &[usize] = if quick {
        &[10, 20, 50]
    } else {
        &[10, 15, 20, 30, 50]
    };
    let mut out: Vec<DmpParams> = Vec::new();
    let mut push = |p: DmpParams| {
        if !out.contains(&p) {
            out.push(p);
        }
    };
    for der in estimators() {
        for &n in bases {
            push(DmpParams {
                derivatives: der,
                n_basis: n,
                ..base.clone()
            });
        }
    }
    if !quick {
        for w in [0.5, 0.65, 0.9, 0.95] {
            push(DmpParams {
                width_overlap: w,
                ..base.clone()
            });
        }
        for s in [1, 2, 8] {
            push(DmpParams {
                substeps: s,
                ..base.clone()
            });
        }
        for d in [0.0, 1e-3, 5e-3, 2e-2, 5e-2] {
            push(DmpParams {
                degenerate_rel: d,
                ..base.clone()
            });
        }
    }
    out
}

/// Reproduction nMSE of `model`'s latent sequences under `params`: each sequence's DMP run to
/// its own start and goal, against the sequence (latent variance), mean over sequences and
/// dimensions.
pub fn reproduction_nmse(
    model: &dyn LatentModel,
    data: &PunchData,
    params: &DmpParams,
) -> Result<f64, ExperimentError> {
    let z = model.latent_points();
    let var = column_variance(z);
    let mask = vec![true; z.ncols()];
    let mut all = Vec::new();
    for s in 0..data.seqs.n_seq() {
        let zs = data.seqs.split_rows(z, s);
        let dmp = modulation::learn(params, &zs)?;
        let (a, b) = endpoints(&zs);
        let gen_z = modulation::generate(&dmp, &a, &b, zs.nrows())?;
        all.extend(nmse_per_dim(&gen_z, &zs, &var, Some(&mask))?);
    }
    Ok(Summary::of(&all)?.mean)
}

/// The study: one row per (parameter set of `grid`, fitted model of `fits`), in that order
/// (parameter sets outermost). Runs in parallel; the result does not depend on the thread
/// count (every row is computed independently). One unit of `progress` per row.
pub fn study(
    fits: &[PunchFit],
    data: &PunchData,
    grid: &[DmpParams],
    progress: &dyn Progress,
) -> Result<Vec<DmpSensitivityRow>, ExperimentError> {
    let var = column_variance(data.seqs.y());
    let mask = varying_dims(&var);
    let jobs: Vec<(usize, usize)> = (0..grid.len())
        .flat_map(|g| (0..fits.len()).map(move |f| (g, f)))
        .collect();
    progress.add_total(jobs.len());
    map_collect(jobs, |(g, f)| {
        let (params, fit) = (&grid[g], &fits[f]);
        let errors =
            modulation::modulation_errors(&fit.model, &data.seqs, params, &var, &mask, None)?;
        let js = Summary::of(&errors.e_m_js)?;
        Ok(DmpSensitivityRow {
            derivatives: params.derivatives.name(),
            n_basis: params.n_basis,
            width_overlap: params.width_overlap,
            substeps: params.substeps,
            degenerate_rel: params.degenerate_rel,
            method: fit.method,
            init: fit.init,
            latent_dim: fit.model.latent_dim(),
            e_m_js_mean: js.mean,
            e_m_js_median: js.median,
            reproduction_nmse: reproduction_nmse(&fit.model, data, params)?,
            held_out_js: None,
        })
        .inspect(|_| progress.inc(1))
    })
}

/// One parameter set of the study, summarised over the fitted models.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigSummary {
    /// Derivative estimator name.
    pub derivatives: String,
    /// Number of basis functions.
    pub n_basis: usize,
    /// Width overlap.
    pub width_overlap: f64,
    /// RK4 substeps.
    pub substeps: usize,
    /// Degenerate threshold.
    pub degenerate_rel: f64,
    /// SS-GPLVM: mean over initialisations of the mean $e_m^{JS}$.
    pub ss_mean: f64,
    /// SS-GPLVM: largest mean $e_m^{JS}$ over initialisations.
    pub ss_max: f64,
    /// SS-GPLVM: initialisations with mean $e_m^{JS} \le 0.1$.
    pub ss_below: usize,
    /// SS-GPLVM fits summarised.
    pub ss_count: usize,
    /// Standard GPLVM family (GPLVM, back-constrained GPLVM, GPDM): mean over methods and
    /// initialisations of the mean $e_m^{JS}$.
    pub standard_mean: f64,
    /// Joint space's mean $e_m^{JS}$, if it was in the study.
    pub joint: Option<f64>,
    /// SS-GPLVM: mean reproduction nMSE over initialisations.
    pub ss_reproduction: f64,
}

impl ConfigSummary {
    /// Whether this is the parameter set `p`.
    pub fn is(&self, p: &DmpParams) -> bool {
        self.derivatives == p.derivatives.name()
            && self.n_basis == p.n_basis
            && self.width_overlap == p.width_overlap
            && self.substeps == p.substeps
            && self.degenerate_rel == p.degenerate_rel
    }
}

/// Summaries of the study's rows per parameter set, in the order the sets first appear.
pub fn summarise(rows: &[DmpSensitivityRow]) -> Vec<ConfigSummary> {
    let key = |r: &DmpSensitivityRow| {
        (
            r.derivatives.clone(),
            r.n_basis,
            r.width_overlap.to_bits(),
            r.substeps,
            r.degenerate_rel.to_bits(),
        )
    };
    let mut keys = Vec::new();
    for r in rows {
        let k = key(r);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mean = |v: &[f64]| {
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    keys.into_iter()
        .map(|k| {
            let of: Vec<&DmpSensitivityRow> = rows.iter().filter(|r| key(r) == k).collect();
            let ss: Vec<&&DmpSensitivityRow> =
                of.iter().filter(|r| r.method == Method::SsGplvm).collect();
            let ss_js: Vec<f64> = ss.iter().map(|r| r.e_m_js_mean).collect();
            let standard: Vec<f64> = of
                .iter()
                .filter(|r| matches!(r.method, Method::Gplvm | Method::GplvmBack | Method::Gpdm))
                .map(|r| r.e_m_js_mean)
                .collect();
            let first = of[0];
            ConfigSummary {
                derivatives: first.derivatives.clone(),
                n_basis: first.n_basis,
                width_overlap: first.width_overlap,
                substeps: first.substeps,
                degenerate_rel: first.degenerate_rel,
                ss_mean: mean(&ss_js),
                ss_max: ss_js.iter().copied().fold(f64::NAN, f64::max),
                ss_below: ss_js.iter().filter(|v| **v <= 0.1).count(),
                ss_count: ss_js.len(),
                standard_mean: mean(&standard),
                joint: of
                    .iter()
                    .find(|r| r.method == Method::Joint)
                    .map(|r| r.e_m_js_mean),
                ss_reproduction: mean(&ss.iter().map(|r| r.reproduction_nmse).collect::<Vec<_>>()),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_holds_the_base_once_and_no_duplicates() {
        let base = DmpParams::default();
        for quick in [false, true] {
            let g = grid(&base, quick);
            assert_eq!(g.iter().filter(|p| **p == base).count(), 1);
            for (i, a) in g.iter().enumerate() {
                assert!(g[i + 1..].iter().all(|b| b != a), "duplicate {a:?}");
                assert!(a.validate().is_ok(), "{a:?}");
            }
        }
        assert_eq!(grid(&base, true).len(), estimators().len() * 3);
    }

    fn row(der: &str, method: &str, init: &str, js: f64) -> DmpSensitivityRow {
        DmpSensitivityRow {
            derivatives: der.into(),
            n_basis: 20,
            width_overlap: 0.8,
            substeps: 4,
            degenerate_rel: 0.01,
            method: method.parse().unwrap(),
            init: init.parse().unwrap(),
            latent_dim: 2,
            e_m_js_mean: js,
            e_m_js_median: js,
            reproduction_nmse: js / 10.0,
            held_out_js: None,
        }
    }

    #[test]
    fn summaries_average_per_parameter_set_and_method_family() {
        let rows = vec![
            row("central", "ss-gplvm", "lines", 0.05),
            row("central", "ss-gplvm", "pca", 0.25),
            row("central", "gplvm", "lines", 1.0),
            row("central", "gpdm", "lines", 0.5),
            row("central", "joint", "none", 3.0),
            row("fd7", "ss-gplvm", "lines", 0.2),
        ];
        let s = summarise(&rows);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].derivatives, "central");
        assert!((s[0].ss_mean - 0.15).abs() < 1e-15);
        assert_eq!(s[0].ss_max, 0.25);
        assert_eq!((s[0].ss_below, s[0].ss_count), (1, 2));
        assert!((s[0].standard_mean - 0.75).abs() < 1e-15);
        assert_eq!(s[0].joint, Some(3.0));
        assert!((s[0].ss_reproduction - 0.015).abs() < 1e-15);
        assert_eq!(s[1].joint, None);
        assert!(s[1].standard_mean.is_nan());
        assert!(s[0].is(&DmpParams {
            derivatives: Derivatives::CentralDifference,
            ..DmpParams::default()
        }));
    }
}
