//! Latent models: dimensionality reduction with a generative mapping back to data space.
//!
//! Every method of the paper (PCA, GTM, UKR, GPLVM, back-constrained GPLVM, GPDM and the
//! SS-GPLVM) fits on [`Sequences`](crate::Sequences) and implements [`LatentModel`]: latent
//! points per training sample (stacked like the sequences), a fallible batched mapping
//! latent → data space (into a caller's buffer or allocating), the projection of new poses,
//! a typed [`FitReport`] and, where the model has one, a predictive variance.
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

pub use crate::optim::StopReason;
pub use error::LatentError;

/// A fitted latent model with a generative mapping to data space: the contract every
/// latent model of this crate implements and the pipeline relies on (nothing else).
///
/// Every operation on user input is fallible with a typed [`LatentError`]: latent points
/// with a column count other than [`latent_dim`](Self::latent_dim) give
/// [`LatentError::Shape`], poses with a column count other than
/// [`data_dim`](Self::data_dim) likewise, and a NaN or infinite entry gives
/// [`LatentError::NonFinite`] ([`check_latent_points`], [`check_poses`]).
///
/// To implement a model: the four accessors and [`map_into`](Self::map_into) are required;
/// override [`predictive_variance`](Self::predictive_variance),
/// [`project`](Self::project) (with [`projection_kind`](Self::projection_kind)),
/// [`fit_report`](Self::fit_report) and [`sequence_template`](Self::sequence_template)
/// where the model has them.
///
/// # Example
/// ```
/// use latent_dmp::latent::fit::{fit, FitSpec};
/// use latent_dmp::latent::{LatentModel, Method, LatentError};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let y = DMatrix::from_fn(12, 3, |i, j| (i as f64 * 0.3 + j as f64).sin());
/// let seqs = Sequences::from_stacked(y, vec![12]).unwrap();
/// let model = fit(&FitSpec { method: Method::Pca, ..FitSpec::default() }, &seqs, None).unwrap();
/// let poses = model.map_to_data(model.latent_points()).unwrap();
/// assert_eq!(poses.shape(), (12, 3));
/// // three latent columns for a 2-D latent space: a typed error, not a panic
/// let wrong = DMatrix::zeros(4, 3);
/// assert!(matches!(model.map_to_data(&wrong), Err(LatentError::Shape { .. })));
/// ```
pub trait LatentModel: Send + Sync {
    /// Short name of the model (the method name for this crate's models), used in errors.
    fn name(&self) -> &'static str;

    /// Latent dimension $q$.
    fn latent_dim(&self) -> usize;

    /// Data dimension $D$.
    fn data_dim(&self) -> usize;

    /// Latent points of the training data, `N × q`, stacked like the training sequences.
    fn latent_points(&self) -> &DMatrix<f64>;

    /// Map latent points `z` (`M × q`, one per row) to data space, writing `M × D` into
    /// `out` (reshaped only when its shape differs, so repeated calls with one `M` and one
    /// `work` allocate nothing for models whose mapping needs no other temporary).
    ///
    /// # Errors
    /// [`LatentError::Shape`] or [`LatentError::NonFinite`] for unusable `z`
    /// ([`check_latent_points`]); errors of the model's own computation.
    fn map_into(
        &self,
        z: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        work: &mut MapWorkspace,
    ) -> Result<(), LatentError>;

    /// Map latent points `z` (`M × q`) to data space (`M × D`), allocating the result.
    ///
    /// # Errors
    /// As [`map_into`](Self::map_into).
    fn map_to_data(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        let mut out = DMatrix::zeros(0, 0);
        self.map_into(z, &mut out, &mut MapWorkspace::default())?;
        Ok(out)
    }

    /// Predictive variance of the mapping at each latent point (`M`), `None` if the model
    /// has none.
    ///
    /// # Errors
    /// [`LatentError::Shape`] or [`LatentError::NonFinite`] for unusable `z`.
    fn predictive_variance(&self, z: &DMatrix<f64>) -> Result<Option<DVector<f64>>, LatentError> {
        check_latent_points(self, z)?;
        Ok(None)
    }

    /// Project poses `y` (`M × D`) into the latent space (`M × q`) by the model's own
    /// inverse (see [`projection_kind`](Self::projection_kind)).
    ///
    /// # Errors
    /// [`LatentError::Shape`] or [`LatentError::NonFinite`] for unusable `y`
    /// ([`check_poses`]), [`LatentError::Unsupported`] for a model without a projection,
    /// optimiser errors for unusable `opts`.
    fn project(
        &self,
        y: &DMatrix<f64>,
        _opts: &ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        check_poses(self, y)?;
        Err(LatentError::Unsupported {
            model: self.name(),
            what: "projection of poses",
        })
    }

    /// How [`project`](Self::project) places a pose (a stable label for reports, e.g.
    /// `gplvm-projection`, `pca-projection`, `identity`); `none` without a projection.
    fn projection_kind(&self) -> &'static str {
        "none"
    }

    /// What the fit did: stop reason, iterations, final objective, collapse. Models fitted
    /// in closed form report [`FitReport::default`].
    fn fit_report(&self) -> FitReport {
        FitReport::default()
    }

    /// The template of a sequence prior (`T × q`), for models whose training sequences are
    /// translated copies of one latent curve (the SS-GPLVM); `None` otherwise.
    fn sequence_template(&self) -> Option<&DMatrix<f64>> {
        None
    }
}

/// Temporaries of [`LatentModel::map_into`] kept between calls (e.g. a GP's cross-covariance
/// $k(Z_*, X)$), so that mapping batches of one size allocates once.
#[derive(Debug, Clone, Default)]
pub struct MapWorkspace {
    /// Cross-covariance buffer of GP-based mappings.
    pub(crate) cross: DMatrix<f64>,
}

/// What a fit did, in one form for every model.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FitReport {
    /// Why the iterative fit stopped (SCG, L-BFGS, GTM's EM, UKR); `None` for closed-form
    /// fits.
    pub stop: Option<StopReason>,
    /// Iterations performed (0 for closed-form fits).
    pub iterations: usize,
    /// Final objective as the method defines it (GPLVM: negative log posterior; UKR:
    /// leave-one-out error; GTM: log-likelihood); 0 for closed-form fits.
    pub objective: f64,
    /// Whether the latent space collapsed (GPLVM family: signal variance ≪ noise).
    pub collapsed: bool,
}

impl FitReport {
    /// The stop reason's name ([`StopReason::name`]), empty for closed-form fits.
    pub fn stop_name(&self) -> String {
        self.stop.as_ref().map(StopReason::name).unwrap_or_default()
    }
}

/// `Err(Shape)` unless `z` has `model.latent_dim()` columns, `Err(NonFinite)` for its first
/// NaN or infinite entry: the check of every latent-point input of [`LatentModel`].
///
/// # Example
/// ```
/// use latent_dmp::latent::{check_latent_points, identity::Identity, LatentError};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let m = Identity::fit(&Sequences::new(&[DMatrix::zeros(3, 2)]).unwrap());
/// assert!(check_latent_points(&m, &DMatrix::zeros(5, 2)).is_ok());
/// let bad = DMatrix::from_element(1, 2, f64::NAN);
/// assert!(matches!(check_latent_points(&m, &bad), Err(LatentError::NonFinite { .. })));
/// ```
pub fn check_latent_points<M: LatentModel + ?Sized>(
    model: &M,
    z: &DMatrix<f64>,
) -> Result<(), LatentError> {
    check_columns(model.name(), "latent points", z, model.latent_dim())
}

/// `Err(Shape)` unless `y` has `model.data_dim()` columns, `Err(NonFinite)` for its first NaN
/// or infinite entry: the check of every pose input of [`LatentModel`].
pub fn check_poses<M: LatentModel + ?Sized>(
    model: &M,
    y: &DMatrix<f64>,
) -> Result<(), LatentError> {
    check_columns(model.name(), "poses", y, model.data_dim())
}

fn check_columns(
    model: &'static str,
    what: &'static str,
    m: &DMatrix<f64>,
    cols: usize,
) -> Result<(), LatentError> {
    if m.ncols() != cols {
        return Err(LatentError::Shape {
            model,
            what,
            found_rows: m.nrows(),
            found_cols: m.ncols(),
            expected: format!("any x {cols}"),
        });
    }
    error::check_finite(m, model, what)
}

/// Reshape `out` to `rows × cols` unless it already has that shape.
pub(crate) fn shape_output(out: &mut DMatrix<f64>, rows: usize, cols: usize) {
    if out.shape() != (rows, cols) {
        *out = DMatrix::zeros(rows, cols);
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
        let e = "nope".parse::<Method>().unwrap_err().to_string();
        assert!(e.contains("unknown method 'nope'"), "{e}");
    }
}
