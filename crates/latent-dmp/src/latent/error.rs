//! The one error type of the latent layer: [`LatentError`], for every model behind
//! [`LatentModel`](super::LatentModel) (PCA, GTM, UKR, the GPLVM family, identity), their
//! fits and [`latent::fit`](super::fit).
//!
//! One variant per kind of failure, with one field set each: invalid parameters and inputs
//! of the wrong shape or with non-finite entries name the model, the field or input and
//! what was expected; the specific failures of a fit (a degenerate direction, a diverged
//! iteration, a template or sequence mismatch, a method without a sparse approximation)
//! have their own variants; failures of the layers below (initialisation, linear algebra,
//! GP, optimiser, memory limits) are wrapped. The checks of deserialised model parts
//! (`expect_*`) live here too, so that the models import this module and not one another
//! or [`latent::fit`](super::fit).
//!
//! # References
//! * linfa `linfa-reduction/src/error.rs` for the layout of a reduction-family error type.

use crate::gp::GpError;
use crate::init::InitError;
use crate::limits::LimitError;
use crate::linalg::LinalgError;
use crate::optim::OptimError;

/// Errors of the latent models (the [`LatentModel`](super::LatentModel) operations), of
/// their fits and of [`latent::fit`](super::fit).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LatentError {
    /// A parameter (of a model's params or of a [`FitSpec`](super::fit::FitSpec)) is
    /// outside its valid range.
    #[error("{model}: invalid {name} = {value}: expected {expected}")]
    InvalidParameter {
        /// Model (or method) whose parameters failed validation (`"pca"`, `"gplvm"`, …).
        model: &'static str,
        /// Field name.
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What would have been valid.
        expected: String,
    },
    /// An input matrix or vector has the wrong shape (a vector is `n x 1`).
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
    /// A sequence does not have the template's length (simple sequence prior).
    #[error("sequence {sequence} has {length} frames but the template has {template}")]
    TemplateLength {
        /// Index of the sequence.
        sequence: usize,
        /// Its length.
        length: usize,
        /// Template length.
        template: usize,
    },
    /// The simple sequence prior needs sequences of one length.
    #[error(
        "the simple sequence prior needs sequences of equal length; got lengths {lengths:?} \
         (resample them to a common number of frames)"
    )]
    UnequalLengths {
        /// Lengths found.
        lengths: Vec<usize>,
    },
    /// The simple sequence prior (`ss-gplvm`) was given fewer than two sequences. With one
    /// sequence the prior holds its latent path at the template up to a translation (for
    /// the default template, the mean over sequences of the lines initialisation: the
    /// sequence's own initial path), and the GP likelihood of a stationary kernel does not
    /// see a translation, so no latent layout is learnt; nor is there a second
    /// demonstration to interpolate towards.
    #[error(
        "the ss-gplvm's simple sequence prior needs at least 2 demonstrations, found {found}: \
         with one, the prior fixes the latent path to its template up to a translation, so no \
         latent space is learnt (fit a single demonstration with gplvm or joint)"
    )]
    TooFewSequences {
        /// Sequences given.
        found: usize,
    },
    /// The sparse approximation was asked for a method that has none.
    #[error(
        "inducing points (the sparse approximation) are available for gplvm and ss-gplvm, \
         not for {method}"
    )]
    SparseUnavailable {
        /// The method asked for.
        method: super::Method,
    },
    /// A model file could not be decoded.
    #[error("invalid model file: {message}")]
    Format {
        /// Decoder message (with its line and column) or the violated check.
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
    /// The initialisation of the latent points failed.
    #[error(transparent)]
    Init(#[from] InitError),
    /// A linear-algebra operation failed.
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// A GP operation failed.
    #[error(transparent)]
    Gp(#[from] GpError),
    /// The optimiser failed (e.g. the objective is not finite at the initial point).
    #[error("{model}: optimiser failed: {source}")]
    Optim {
        /// Model concerned.
        model: &'static str,
        /// The optimiser's error.
        #[source]
        source: OptimError,
    },
    /// The fit would need more memory than [`crate::limits::MEMORY_BUDGET`].
    #[error(transparent)]
    Limit(#[from] LimitError),
}

/// `Err(NonFinite)` for the first non-finite entry of `m`.
pub(crate) fn check_finite(
    m: &nalgebra::DMatrix<f64>,
    model: &'static str,
    what: &'static str,
) -> Result<(), LatentError> {
    match crate::linalg::find_non_finite(m) {
        Some((row, col)) => Err(LatentError::NonFinite {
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
) -> LatentError {
    LatentError::InvalidParameter {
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

/// `Err(Optim)` conversion of an optimiser failure of `model`.
pub(crate) fn optim(model: &'static str) -> impl Fn(OptimError) -> LatentError {
    move |source| LatentError::Optim { model, source }
}
