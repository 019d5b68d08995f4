//! Latent models: dimensionality reduction with a generative mapping back to data space.
//!
//! Every method of the paper (PCA, GTM, UKR, GPLVM, back-constrained GPLVM, GPDM and the
//! SS-GPLVM) fits on [`Sequences`](crate::Sequences) and implements [`LatentModel`]: latent
//! points per training sample (stacked like the sequences), a batched mapping
//! latent → data space, and, where the model has one, a predictive variance.
//!
//! An experiment loops over [`Method`] × [`Init`](crate::init::Init) without knowing the
//! models; each method lives in its own file or folder below this module.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

pub mod error;
pub mod gplvm;
pub mod gtm;
pub mod pca;
pub mod ukr;

pub mod fit;
pub mod identity;

/// A fitted latent model with a generative mapping to data space.
pub trait LatentModel: Send + Sync {
    /// Which method produced the model.
    fn method(&self) -> Method;

    /// Latent dimension $q$.
    fn latent_dim(&self) -> usize;

    /// Data dimension $D$.
    fn data_dim(&self) -> usize;

    /// Latent points of the training data, `N × q`, stacked like the training sequences.
    fn latent_points(&self) -> &DMatrix<f64>;

    /// Map latent points (`M × q`, one per row) to data space (`M × D`).
    fn map_to_data(&self, z: &DMatrix<f64>) -> DMatrix<f64>;

    /// Predictive variance of the mapping at each latent point (`M`), if the model has one.
    fn predictive_variance(&self, _z: &DMatrix<f64>) -> Option<DVector<f64>> {
        None
    }
}

/// Options for projecting new poses into a fitted latent space by optimising their latent
/// points with netlab SCG ([`Gplvm::project`](gplvm::Gplvm::project),
/// [`Ukr::project`](ukr::Ukr::project)). Defaults: 200 iterations, netlab tolerances
/// $10^{-4}$ on step and function change (GPmat `fgplvmOptimisePoint`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProjectionOptions {
    /// Maximum SCG iterations per pose.
    pub iterations: usize,
    /// SCG step tolerance.
    pub x_tolerance: f64,
    /// SCG function-change tolerance.
    pub f_tolerance: f64,
}

impl Default for ProjectionOptions {
    fn default() -> Self {
        Self {
            iterations: 200,
            x_tolerance: 1e-4,
            f_tolerance: 1e-4,
        }
    }
}

/// Project each row of `y` to the latent point minimising `objective(row)` by netlab SCG,
/// starting from the row of `latent` whose entry in `poses` (data space, one row per latent
/// point) is nearest to it; `M × q`. `optim_error` converts an optimiser failure. The loop of
/// the GPLVM, sparse GPLVM and UKR projections.
pub(crate) fn project_rows<O, E>(
    latent: &DMatrix<f64>,
    poses: &DMatrix<f64>,
    y: &DMatrix<f64>,
    opts: &ProjectionOptions,
    mut objective: impl FnMut(Vec<f64>) -> Result<O, E>,
    optim_error: impl Fn(crate::optim::OptimError) -> E,
) -> Result<DMatrix<f64>, E>
where
    O: crate::optim::Objective,
{
    let d = y.ncols();
    let scg_opts = crate::optim::ScgOptions {
        max_iterations: opts.iterations,
        x_tolerance: opts.x_tolerance,
        f_tolerance: opts.f_tolerance,
    };
    let mut out = DMatrix::zeros(y.nrows(), latent.ncols());
    for m in 0..y.nrows() {
        let row: Vec<f64> = y.row(m).iter().copied().collect();
        let nearest = (0..poses.nrows())
            .map(|i| {
                let dist: f64 = (0..d).map(|j| (poses[(i, j)] - row[j]).powi(2)).sum();
                (i, dist)
            })
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
            .0;
        let start: Vec<f64> = latent.row(nearest).iter().copied().collect();
        let mut obj = objective(row)?;
        let (x, _) = crate::optim::scg(&mut obj, &start, &scg_opts).map_err(&optim_error)?;
        for (j, v) in x.iter().enumerate() {
            out[(m, j)] = *v;
        }
    }
    Ok(out)
}

/// The dimensionality-reduction methods compared in the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// No dimensionality reduction: the DMP runs in joint (data) space.
    Joint,
    /// Principal component analysis.
    Pca,
    /// Generative topographic mapping (Bishop et al. 1998).
    Gtm,
    /// Unsupervised kernel regression (Meinicke et al. 2005).
    Ukr,
    /// GPLVM with an N(0, I) latent prior (GPmat/fgplvm defaults).
    Gplvm,
    /// GPLVM with kernel-based-regression back constraints.
    GplvmBack,
    /// Gaussian process dynamical model (dynamics on latent differences).
    Gpdm,
    /// GPLVM with the simple sequence prior (the paper's contribution).
    SsGplvm,
}

impl Method {
    /// All methods, in the paper's order, joint space first.
    pub const ALL: [Method; 8] = [
        Method::Joint,
        Method::Pca,
        Method::Gtm,
        Method::Ukr,
        Method::Gplvm,
        Method::GplvmBack,
        Method::Gpdm,
        Method::SsGplvm,
    ];

    /// Name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Joint => "joint",
            Method::Pca => "pca",
            Method::Gtm => "gtm",
            Method::Ukr => "ukr",
            Method::Gplvm => "gplvm",
            Method::GplvmBack => "gplvm-back",
            Method::Gpdm => "gpdm",
            Method::SsGplvm => "ss-gplvm",
        }
    }

    /// Whether the fit depends on an initialisation of the latent points.
    pub fn uses_init(self) -> bool {
        !matches!(self, Method::Joint | Method::Pca | Method::Gtm)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown method '{s}'; expected one of: {}",
                    Method::ALL.map(Method::name).join(", ")
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_names_round_trip() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>().unwrap(), m);
            let js = serde_json::to_string(&m).unwrap();
            assert_eq!(js, format!("\"{}\"", m.name()));
        }
        assert!("nope".parse::<Method>().is_err());
    }
}
