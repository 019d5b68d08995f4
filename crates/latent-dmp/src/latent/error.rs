//! Errors of the latent-model contract ([`LatentModel`](super::LatentModel)) and of the
//! PCA, GTM and UKR fits.
//!
//! One enum, [`ModelError`], for every model behind the trait: invalid parameters (which
//! model, which field, what was expected), inputs of the wrong shape, non-finite inputs,
//! operations a model does not have, failures of the linear-algebra layer (wrapped
//! [`LinalgError`]), of the GP layer and of the GPLVM family (wrapped), and optimiser
//! failures.
//!
//! # References
//! * linfa `linfa-reduction/src/error.rs` for the layout of a reduction-family error type.

use crate::linalg::LinalgError;

/// Errors of the latent models (the [`LatentModel`](super::LatentModel) operations) and of
/// the PCA, GTM and UKR fits.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A parameter is outside its valid range.
    #[error("{model}: parameter `{name}` = {value} is invalid; expected {expected}")]
    InvalidParameter {
        /// Model whose parameter struct failed validation (`"pca"`, `"gtm"`, `"ukr"`).
        model: &'static str,
        /// Field name.
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What would have been valid.
        expected: String,
    },
    /// An input matrix has the wrong shape.
    #[error("{model}: {what} has shape {found_rows}x{found_cols}, expected {expected}")]
    Shape {
        /// Model concerned.
        model: &'static str,
        /// Which input (e.g. `"initial latent points"`).
        what: &'static str,
        /// Rows found.
        found_rows: usize,
        /// Columns found.
        found_cols: usize,
        /// Expected shape, in words (e.g. `"99x2"` or `"any x 57"`).
        expected: String,
    },
    /// An input matrix contains NaN or an infinity.
    #[error("{model}: {what} has a non-finite value at row {row}, column {col}")]
    NonFinite {
        /// Model concerned.
        model: &'static str,
        /// Which input.
        what: &'static str,
        /// Row of the first offending entry.
        row: usize,
        /// Column of the first offending entry.
        col: usize,
    },
    /// The data has (numerically) zero variance along a direction that must be divided by.
    #[error("{model}: {what} is {value:e}, too small to divide by")]
    Degenerate {
        /// Model concerned.
        model: &'static str,
        /// Which quantity (e.g. `"eigenvalue 3"`).
        what: String,
        /// Its value.
        value: f64,
    },
    /// A fit produced a non-finite quantity (numerical breakdown).
    #[error("{model}: {what} became non-finite at iteration {iteration}")]
    Diverged {
        /// Model concerned.
        model: &'static str,
        /// Which quantity.
        what: &'static str,
        /// Iteration at which it happened.
        iteration: usize,
    },
    /// A model file could not be decoded.
    #[error("invalid model file: {message}")]
    Format {
        /// Decoder message (with its line and column) or the violated check.
        message: String,
    },
    /// The optimiser failed before producing any usable point.
    #[error("{model}: optimiser failed: {message}")]
    Optimiser {
        /// Model concerned.
        model: &'static str,
        /// The optimiser's message.
        message: String,
    },
    /// The model does not have this operation (e.g. a projection of poses).
    #[error("{model}: {what} is not available for this model")]
    Unsupported {
        /// Model concerned.
        model: &'static str,
        /// The operation.
        what: &'static str,
    },
    /// A linear-algebra operation failed.
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// A GP operation failed.
    #[error(transparent)]
    Gp(#[from] crate::gp::GpError),
    /// An operation of a GPLVM-family model failed.
    #[error(transparent)]
    Gplvm(Box<crate::latent::gplvm::GplvmError>),
}

impl From<crate::latent::gplvm::GplvmError> for ModelError {
    fn from(e: crate::latent::gplvm::GplvmError) -> Self {
        ModelError::Gplvm(Box::new(e))
    }
}

/// `Err(NonFinite)` for the first non-finite entry of `m`.
pub(crate) fn check_finite(
    m: &nalgebra::DMatrix<f64>,
    model: &'static str,
    what: &'static str,
) -> Result<(), ModelError> {
    match crate::linalg::find_non_finite(m) {
        Some((row, col)) => Err(ModelError::NonFinite {
            model,
            what,
            row,
            col,
        }),
        None => Ok(()),
    }
}

/// `Err(InvalidParameter)` helper.
pub(crate) fn invalid(
    model: &'static str,
    name: &'static str,
    value: impl std::fmt::Display,
    expected: impl Into<String>,
) -> ModelError {
    ModelError::InvalidParameter {
        model,
        name,
        value: value.to_string(),
        expected: expected.into(),
    }
}

/// The shape and finiteness checks of a deserialised model part (the GP layer's, shared).
pub(crate) use crate::gp::{expect_finite, expect_shape};

/// Check of a deserialised model's sequence lengths: they add up to its `n` latent points
/// (an overflowing sum is an inconsistency, not a wrap).
pub(crate) fn expect_lengths(lengths: &[usize], n: usize) -> Result<(), String> {
    let total = lengths
        .iter()
        .try_fold(0usize, |acc, &l| acc.checked_add(l));
    if total == Some(n) {
        Ok(())
    } else {
        Err(format!(
            "sequence lengths {:?} do not add up to the {n} latent points",
            &lengths[..lengths.len().min(8)]
        ))
    }
}
