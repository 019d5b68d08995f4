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
//! # References
//! * GPmat `fgplvm/fgplvmOptimisePoint.m`, `fgplvmPointObjective.m`,
//!   `fgplvmPointLogLikelihood.m`.

use crate::gp::{GpError, GpPosterior, LN_2PI};
use crate::optim::Objective;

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
