//! Principal component analysis as a (linear) generative latent model.
//!
//! With the data mean $\bar y$ and the sample covariance (netlab `pca.m`, $N-1$ normalisation)
//!
//! $$ C = \frac{1}{N-1} \sum_n (y_n - \bar y)(y_n - \bar y)^\top = U \Lambda U^\top,
//!    \quad \lambda_1 \ge \dots \ge \lambda_D, $$
//!
//! the $q$ leading eigenvectors $U_q$ ($D \times q$, orthonormal columns) define
//!
//! * the projection $z = (y - \bar y)\, U_q$ (a row vector per sample),
//! * the generative mapping $y = \bar y + z\, U_q^\top$,
//! * the explained variance ratio $\lambda_j / \sum_{i=1}^{D} \lambda_i$.
//!
//! The squared reconstruction residual of the training data is
//! $\sum_n \lVert y_n - \hat y_n \rVert^2 = (N-1) \sum_{j > q} \lambda_j$.
//!
//! **Whitening** ([`PcaParams::whiten`], off by default) rescales the latent coordinates to
//! unit variance, $z_w = (y - \bar y)\, U_q \Lambda_q^{-1/2}$, and the mapping accordingly,
//! $y = \bar y + z_w \Lambda_q^{1/2} U_q^\top$, so that latent points and mapping always agree.
//! Off, the latent space is the plain (unwhitened) projection: distances in it are distances
//! in data space within the principal subspace.
//!
//! Eigenvector signs are fixed deterministically: the entry of largest magnitude of every
//! component is positive.
//!
//! PCA has no predictive variance here ([`LatentModel::predictive_variance`] is `None`).
//!
//! # References
//! * I. T. Jolliffe, *Principal Component Analysis*, 2nd ed., Springer 2002.
//! * I. T. Nabney, *NETLAB: Algorithms for Pattern Recognition*, Springer 2002 (`pca.m`).
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   Humanoids 2009, §IV-B.1 (PCA with 2 and 10 latent dimensions).

use super::error::{LatentError, invalid};
use super::{
    LatentModel, MapWorkspace, Method, ProjectionOptions, check_latent_points, shape_output,
};
use crate::Sequences;
use crate::linalg::{self, Op};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

const MODEL: &str = "pca";

/// Parameters of [`Pca::fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PcaParams {
    /// Latent dimension $q$, $1 \le q \le D$. Default 2 (the paper also uses 10).
    pub latent_dim: usize,
    /// Whiten the latent coordinates (unit variance per dimension). Default `false`.
    pub whiten: bool,
}

impl Default for PcaParams {
    fn default() -> Self {
        Self {
            latent_dim: 2,
            whiten: false,
        }
    }
}

impl PcaParams {
    /// Parameters with latent dimension `q`, other fields at their defaults.
    pub fn with_latent_dim(q: usize) -> Self {
        Self {
            latent_dim: q,
            ..Self::default()
        }
    }

    /// Check the parameters against a data dimension `d`.
    pub fn validate(&self, d: usize) -> Result<(), LatentError> {
        if self.latent_dim == 0 || self.latent_dim > d {
            return Err(invalid(
                MODEL,
                "latent_dim",
                self.latent_dim,
                format!("1 ..= {d} (the data dimension)"),
            ));
        }
        Ok(())
    }
}

/// A fitted PCA model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pca {
    params: PcaParams,
    mean: DVector<f64>,
    /// All eigenvalues of the covariance, descending.
    eigenvalues: DVector<f64>,
    /// Leading `q` eigenvectors as columns, `D × q`.
    components: DMatrix<f64>,
    /// Latent points of the training data, `N × q`.
    latent: DMatrix<f64>,
}

impl Pca {
    /// Shapes and values of a deserialised model (see `AnyModel::check_consistency`).
    pub(crate) fn check_consistency(&self) -> Result<(), String> {
        use super::error::{expect_finite, expect_shape};
        let (d, q) = (self.mean.len(), self.params.latent_dim);
        expect_shape("components", &self.components, d, q)?;
        if self.eigenvalues.len() < q {
            return Err(format!(
                "{} eigenvalues for {q} latent dimensions",
                self.eigenvalues.len()
            ));
        }
        expect_shape("latent points", &self.latent, self.latent.nrows(), q)?;
        for (name, v) in [
            ("mean", self.mean.as_slice()),
            ("components", self.components.as_slice()),
            ("eigenvalues", self.eigenvalues.as_slice()),
            ("latent points", self.latent.as_slice()),
        ] {
            expect_finite(name, v)?;
        }
        // The leading q scale the whitened latent space. Eigenvalues of a covariance are
        // non-negative; round-off leaves those of rank-deficient data (q above the rank)
        // slightly negative, which a fit writes and a file may hold.
        let round_off = 1e-9 * self.eigenvalues.iter().fold(0.0f64, |a, l| a.max(l.abs()));
        if self.eigenvalues.iter().take(q).any(|&l| l < -round_off) {
            return Err("negative leading eigenvalue".into());
        }
        Ok(())
    }

    /// Fit PCA to the stacked training sequences.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::Sequences;
    /// use latent_dmp::latent::LatentModel;
    /// use latent_dmp::latent::pca::{Pca, PcaParams};
    /// use nalgebra::DMatrix;
    /// let y = DMatrix::from_fn(20, 4, |i, j| ((i * (j + 1)) as f64 * 0.3).sin());
    /// let seqs = Sequences::from_stacked(y.clone(), vec![10, 10]).unwrap();
    /// let pca = Pca::fit(&seqs, &PcaParams::with_latent_dim(4)).unwrap();
    /// // With q = D the reconstruction is exact.
    /// let recon = pca.map_to_data(pca.latent_points()).unwrap();
    /// assert!((recon - y).abs().max() < 1e-10);
    /// ```
    pub fn fit(seqs: &Sequences, params: &PcaParams) -> Result<Self, LatentError> {
        let y = seqs.y();
        let (n, d) = y.shape();
        params.validate(d)?;
        let q = params.latent_dim;
        if n < 2 {
            return Err(LatentError::Shape {
                model: MODEL,
                what: "training data",
                found_rows: n,
                found_cols: d,
                expected: "at least 2 rows".into(),
            });
        }
        let mean = DVector::from_fn(d, |j, _| y.column(j).mean());
        let yc = centre(y, &mean);
        let mut cov = linalg::matmul(&yc, Op::T, &yc, Op::N);
        cov /= (n - 1) as f64;
        let (vals, vecs) = linalg::sym_eigen(&cov)?;
        // Descending order.
        let eigenvalues = DVector::from_fn(d, |i, _| vals[d - 1 - i]);
        let mut components = DMatrix::from_fn(d, q, |i, j| vecs[(i, d - 1 - j)]);
        for j in 0..q {
            let mut col = components.column_mut(j);
            let imax = col.iamax();
            if col[imax] < 0.0 {
                col.neg_mut();
            }
        }
        if params.whiten {
            for j in 0..q {
                let lam = eigenvalues[j];
                if lam.is_nan() || lam <= f64::EPSILON * eigenvalues[0].abs().max(f64::MIN_POSITIVE)
                {
                    return Err(LatentError::Degenerate {
                        model: MODEL,
                        what: format!("eigenvalue {} (whitening)", j + 1),
                        value: lam,
                    });
                }
            }
        }
        let mut out = Self {
            params: params.clone(),
            mean,
            eigenvalues,
            components,
            latent: DMatrix::zeros(0, q),
        };
        out.latent = out.project_centred(&yc);
        Ok(out)
    }

    /// The method: [`Method::Pca`].
    pub fn method(&self) -> Method {
        Method::Pca
    }

    /// The parameters of the fit.
    pub fn params(&self) -> &PcaParams {
        &self.params
    }

    /// Data mean $\bar y$ (`D`).
    pub fn mean(&self) -> &DVector<f64> {
        &self.mean
    }

    /// All $D$ eigenvalues of the sample covariance ($N-1$ normalisation), descending.
    pub fn eigenvalues(&self) -> &DVector<f64> {
        &self.eigenvalues
    }

    /// The $q$ principal directions as orthonormal columns, `D × q`.
    pub fn components(&self) -> &DMatrix<f64> {
        &self.components
    }

    /// Fraction of the total variance explained by each of the $q$ components.
    pub fn explained_variance_ratio(&self) -> DVector<f64> {
        let total: f64 = self.eigenvalues.iter().map(|v| v.max(0.0)).sum();
        let q = self.params.latent_dim;
        DVector::from_fn(q, |j, _| {
            if total > 0.0 {
                self.eigenvalues[j].max(0.0) / total
            } else {
                0.0
            }
        })
    }

    /// Project data rows (`M × D`) to latent coordinates (`M × q`), whitened if the model
    /// is: $z = (y - \bar y)\, U_q$. Also the model's [`LatentModel::project`].
    ///
    /// # Errors
    /// [`LatentError::Shape`] for a column count other than $D$, [`LatentError::NonFinite`]
    /// for a NaN or infinite entry.
    ///
    /// # Example
    /// ```
    /// # use latent_dmp::Sequences;
    /// # use latent_dmp::latent::pca::{Pca, PcaParams};
    /// # use nalgebra::DMatrix;
    /// # let y = DMatrix::from_fn(12, 3, |i, j| (i as f64 * 0.4 + j as f64).cos());
    /// # let seqs = Sequences::from_stacked(y.clone(), vec![12]).unwrap();
    /// let pca = Pca::fit(&seqs, &PcaParams::default()).unwrap();
    /// let z = pca.try_project(&y).unwrap();
    /// assert_eq!(z.shape(), (12, 2));
    /// assert!(pca.try_project(&DMatrix::zeros(1, 4)).is_err());
    /// ```
    pub fn try_project(&self, y: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        super::check_poses(self, y)?;
        Ok(self.project_centred(&centre(y, &self.mean)))
    }

    /// Project then map back: the best rank-$q$ reconstruction of `y` (`M × D`).
    ///
    /// # Errors
    /// As [`Pca::try_project`].
    pub fn reconstruct(&self, y: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        Ok(self.mapping(&self.try_project(y)?))
    }

    /// $y = \bar y + z\, U_q^\top$ for checked `z`.
    fn mapping(&self, z: &DMatrix<f64>) -> DMatrix<f64> {
        let zs = if self.params.whiten {
            let mut zs = z.clone();
            for j in 0..zs.ncols() {
                zs.column_mut(j).scale_mut(self.eigenvalues[j].sqrt());
            }
            zs
        } else {
            z.clone()
        };
        let mut y = linalg::matmul(&zs, Op::N, &self.components, Op::T);
        for j in 0..y.ncols() {
            y.column_mut(j).add_scalar_mut(self.mean[j]);
        }
        y
    }

    fn project_centred(&self, yc: &DMatrix<f64>) -> DMatrix<f64> {
        let mut z = linalg::matmul(yc, Op::N, &self.components, Op::N);
        if self.params.whiten {
            for j in 0..z.ncols() {
                let s = self.eigenvalues[j].sqrt();
                z.column_mut(j).unscale_mut(s);
            }
        }
        z
    }
}

fn centre(y: &DMatrix<f64>, mean: &DVector<f64>) -> DMatrix<f64> {
    let mut yc = y.clone();
    for j in 0..yc.ncols() {
        yc.column_mut(j).add_scalar_mut(-mean[j]);
    }
    yc
}

impl LatentModel for Pca {
    fn name(&self) -> &'static str {
        MODEL
    }

    fn latent_dim(&self) -> usize {
        self.params.latent_dim
    }

    fn data_dim(&self) -> usize {
        self.mean.len()
    }

    fn latent_points(&self) -> &DMatrix<f64> {
        &self.latent
    }

    /// $y = \bar y + z\, U_q^\top$ (whitened: $\bar y + z \Lambda_q^{1/2} U_q^\top$).
    fn map_into(
        &self,
        z: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        _work: &mut MapWorkspace,
    ) -> Result<(), LatentError> {
        check_latent_points(self, z)?;
        let y = self.mapping(z);
        shape_output(out, y.nrows(), y.ncols());
        out.copy_from(&y);
        Ok(())
    }

    fn map_to_data(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        check_latent_points(self, z)?;
        Ok(self.mapping(z))
    }

    /// The least-squares latent point ([`Pca::try_project`]).
    fn project(
        &self,
        y: &DMatrix<f64>,
        _opts: &ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        self.try_project(y)
    }

    fn projection_kind(&self) -> &'static str {
        "pca-projection"
    }
}
