//! Kernel-based-regression back constraints (GPmat `kbr`): the latent points are a smooth
//! function of the data,
//!
//! $$X = K_{bc} A + \mathbf 1 b^\top, \qquad
//!   (K_{bc})_{ij} = \exp\!\big(-\tfrac{\gamma_{bc}}{2}\lVert y_i - y_j\rVert^2\big),$$
//!
//! on the raw (uncentred) data, $K_{bc}$ fixed; $A$ ($N\times q$) and $b$ ($q$) are optimised
//! instead of $X$: $\partial L/\partial A = K_{bc}^\top\,\partial L/\partial X$,
//! $\partial L/\partial b = \mathbf 1^\top\partial L/\partial X$. The latent prior still
//! applies to $X$.
//!
//! Initialisation (`kbrOptimise` with `optimiseInitBack`): $b = \operatorname{mean}(X_0)$,
//! $A = K_{bc}^{-1}(X_0 - \mathbf 1 b^\top)$ by a jittered Cholesky, so that $X$ starts at
//! (numerically) the given $X_0$.
//!
//! Width: the paper's "rbf kernels with width 5" is read as the length scale $\ell = 5$, i.e.
//! $\gamma_{bc} = 1/\ell^2 = 0.04$ (the default, [`BackConstraint::from_width`]); GPmat's
//! `inverseWidth` is $\gamma_{bc}$ itself and can be set directly.
//!
//! # References
//! * N. D. Lawrence, J. Quiñonero Candela, "Local distance preservation in the GP-LVM through
//!   back constraints", ICML 2006.
//! * GPmat `mltools/kbrCreate.m`, `kbrOut.m`, `kbrOutputGrad.m`, `kbrOptimise.m`,
//!   `fgplvm/fgplvmBackConstraintGrad.m`.

use super::LatentError;
use super::MODEL;
use crate::gp::cross_sqdist;
use crate::latent::error::invalid;
use crate::linalg::Cholesky;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Back-constraint kernel (default $\gamma_{bc} = 0.04$, i.e. length scale 5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BackConstraint {
    /// Inverse width $\gamma_{bc}$ of the rbf on the data.
    pub inverse_width: f64,
}

impl Default for BackConstraint {
    fn default() -> Self {
        Self::from_width(5.0)
    }
}

impl BackConstraint {
    /// From a length scale $\ell$: $\gamma_{bc} = 1/\ell^2$.
    ///
    /// ```
    /// use latent_dmp::latent::gplvm::BackConstraint;
    /// assert!((BackConstraint::from_width(5.0).inverse_width - 0.04).abs() < 1e-15);
    /// ```
    pub fn from_width(length_scale: f64) -> Self {
        Self {
            inverse_width: 1.0 / (length_scale * length_scale),
        }
    }

    /// Check $\gamma_{bc}$ is finite and positive.
    pub fn validate(&self) -> Result<(), LatentError> {
        if !(self.inverse_width.is_finite() && self.inverse_width > 0.0) {
            return Err(invalid(
                MODEL,
                "back-constraint inverse_width",
                self.inverse_width,
                "finite and > 0",
            ));
        }
        Ok(())
    }

    /// $K_{bc}$ on the rows of `y`.
    pub fn kernel(&self, y: &DMatrix<f64>) -> DMatrix<f64> {
        cross_sqdist(y, y).map(|r| (-0.5 * self.inverse_width * r).exp())
    }

    /// $(A, b)$ interpolating `x0`: $b = \operatorname{mean}(X_0)$,
    /// $A = K_{bc}^{-1}(X_0 - \mathbf 1 b^\top)$; returns them with the jitter used.
    pub fn interpolate(
        kbc: &DMatrix<f64>,
        x0: &DMatrix<f64>,
    ) -> Result<(DMatrix<f64>, Vec<f64>, f64), LatentError> {
        let n = x0.nrows().max(1) as f64;
        let b: Vec<f64> = (0..x0.ncols()).map(|j| x0.column(j).sum() / n).collect();
        let mut xc = x0.clone();
        for (j, bj) in b.iter().enumerate() {
            xc.column_mut(j).add_scalar_mut(-bj);
        }
        let chol = Cholesky::new(kbc)?;
        let a = chol.solve(&xc);
        Ok((a, b, chol.jitter()))
    }
}
