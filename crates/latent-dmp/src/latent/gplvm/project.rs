//! Projection of new poses into a fitted latent space (GPmat `fgplvmOptimisePoint`).
//!
//! For a new pose $y_*$ the latent point maximises the GP point likelihood with the kernel and
//! the training latent points fixed, plus the model's latent prior where it applies:
//!
//! $$x_* = \arg\max_x\; \log\mathcal N\big(y_*;\ \mu(x),\ \sigma^2(x) I_D\big) + \log p(x),$$
//!
//! $\mu, \sigma^2$ as in [`GpPosterior`]; $\log p(x)$ is the
//! $\mathcal N(0, I)$ prior for models configured with [`LatentPrior::Gaussian`](super::LatentPrior)
//! (also for GPDM models, whose underlying prior setting GPmat keeps for single points) and 0
//! otherwise (the simple sequence prior is a prior over whole sequences). The search starts
//! from the latent point of the nearest training pose (Euclidean distance in data space) and
//! runs netlab SCG. Poses of a sequence are projected independently.
//!
//! The sparse models ([`SparseGplvm::project`](super::sparse::SparseGplvm::project)) have the
//! same predictive form with the inducing inputs in place of the training inputs,
//! $\alpha_u$ in place of $\alpha$ and $K_{uu}^{-1} - A^{-1}$ in place of $K^{-1}$, so the
//! same objective serves them; they start from the latent point whose *reconstruction*
//! $\mu(x_i)$ is nearest, as they keep no training poses.
//!
//! # References
//! * GPmat `fgplvm/fgplvmOptimisePoint.m`, `fgplvmPointObjective.m`,
//!   `fgplvmPointLogLikelihood.m`.

use super::LatentError;
use super::MODEL;
use crate::gp::{GpError, GpPosterior, LN_2PI};
use crate::latent::ProjectionOptions;
use crate::latent::error::optim;
use crate::optim::Objective;
use nalgebra::DMatrix;

/// $-\big[\log\mathcal N(y_*; \mu(x), \sigma^2(x)I) + \log p(x)\big]$ as an optimisation
/// objective over one latent point.
#[derive(Debug, Clone)]
pub struct PointObjective<'a> {
    posterior: &'a GpPosterior,
    y: Vec<f64>,
    gaussian_prior: bool,
}

impl<'a> PointObjective<'a> {
    /// The objective for pose `y` (length $D$) under `posterior`, with or without the
    /// $\mathcal N(0, I)$ prior.
    pub fn new(
        posterior: &'a GpPosterior,
        y: Vec<f64>,
        gaussian_prior: bool,
    ) -> Result<Self, GpError> {
        if y.len() != posterior.output_dim() {
            return Err(GpError::Shape {
                what: "pose",
                expected: posterior.output_dim(),
                found: y.len(),
            });
        }
        Ok(Self {
            posterior,
            y,
            gaussian_prior,
        })
    }
}

impl Objective for PointObjective<'_> {
    fn dim(&self) -> usize {
        self.posterior.inputs().ncols()
    }

    fn value_and_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        let Ok(mut ll) = self.posterior.point_log_likelihood(x, &self.y, grad) else {
            return f64::NAN;
        };
        if self.gaussian_prior {
            for (g, v) in grad.iter_mut().zip(x) {
                ll -= 0.5 * (v * v + LN_2PI);
                *g -= v;
            }
        }
        for g in grad.iter_mut() {
            *g = -*g;
        }
        -ll
    }
}

/// Project poses `y` (`M × D`) one by one under `posterior`, each from the row of `latent`
/// whose pose (row of `poses`, data space) is nearest; `M × q`.
pub(crate) fn project_poses(
    posterior: &GpPosterior,
    latent: &DMatrix<f64>,
    poses: &DMatrix<f64>,
    y: &DMatrix<f64>,
    gaussian_prior: bool,
    opts: &ProjectionOptions,
) -> Result<DMatrix<f64>, LatentError> {
    let d = posterior.output_dim();
    if y.ncols() != d {
        return Err(LatentError::Shape {
            model: MODEL,
            what: "poses to project",
            found_rows: y.nrows(),
            found_cols: y.ncols(),
            expected: format!("any x {d}"),
        });
    }
    if let Some((row, col)) = crate::linalg::find_non_finite(y) {
        return Err(LatentError::NonFinite {
            model: MODEL,
            what: "poses to project",
            row,
            col,
        });
    }
    crate::latent::project_rows(
        latent,
        poses,
        y,
        opts,
        |row| PointObjective::new(posterior, row, gaussian_prior).map_err(LatentError::from),
        optim(MODEL),
    )
}
