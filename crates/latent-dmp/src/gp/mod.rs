//! Gaussian processes with GPmat's compound kernel rbf + bias + white.
//!
//! * [`KernelParams`] — $k(x,x') = \sigma_f^2 e^{-\gamma\lVert x-x'\rVert^2/2} + \sigma_b^2 +
//!   \sigma_w^2\delta(x,x')$ with its parameter and input gradients ([`kernel`]).
//! * [`Transform`] — positive parameters optimised as $a = \log\theta$ (default) or through
//!   the soft-plus ([`transform`]).
//! * [`GaussianLikelihood`] — $\log p(M\mid K)$ and $\partial \log p/\partial K$ in
//!   preallocated buffers ([`marginal`]).
//! * [`GpPosterior`] — predictive mean and variance, point likelihood for projections
//!   ([`posterior`]).
//!
//! All linear algebra goes through [`crate::linalg`].
//!
//! # References
//! * N. D. Lawrence, GPmat toolbox (`kern`, `gp`, `ndlutil`), github.com/SheffieldML/GPmat.
//! * C. E. Rasmussen and C. K. I. Williams, *Gaussian Processes for Machine Learning*, MIT
//!   Press 2006.

pub mod kernel;
pub mod marginal;
pub mod posterior;
pub mod transform;

pub use kernel::{KernelParams, cross_sqdist, exp_nonpositive};
pub(crate) use kernel::{gradients_lower_acc, train_lower_into};
pub use marginal::{GaussianLikelihood, LN_2PI};
pub use posterior::GpPosterior;
pub use transform::{TRANSFORM_LIMIT, Transform};

use crate::linalg::LinalgError;

/// Errors of the GP layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GpError {
    /// A kernel parameter is out of its domain.
    #[error("kernel parameter {name} = {value} must be {expected}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// Shapes do not fit.
    #[error("{what}: expected {expected}, found {found}")]
    Shape {
        /// Which quantity.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Size found.
        found: usize,
    },
    /// NaN or infinity in an input.
    #[error("{what} contain a non-finite value at ({row}, {col})")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// Linear-algebra failure (covariance not positive definite even with jitter, ...).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
}

/// Shape check of a deserialised part (of a GP or of a model that holds one):
/// `Err("name is RxC, expected rxc")`.
pub(crate) fn expect_shape(
    name: &str,
    m: &nalgebra::DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), String> {
    if m.shape() == (rows, cols) {
        Ok(())
    } else {
        Err(format!(
            "{name} is {}x{}, expected {rows}x{cols}",
            m.nrows(),
            m.ncols()
        ))
    }
}

/// Finiteness check of a deserialised part: `Err("name has a non-finite entry (element k)")`.
pub(crate) fn expect_finite(name: &str, v: &[f64]) -> Result<(), String> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(k) => Err(format!("{name} has a non-finite entry (element {k})")),
    }
}
