//! PCA initialisation: GPmat's whitened PPCA embedding (`mltools/ppcaEmbed.m`).
//!
//! With the centred data $Y_c = Y - \mathbf 1 \bar y^\top$ ($N \times D$):
//!
//! * $N \ge D$ (netlab `pca`): eigen-decomposition of the sample covariance
//!   $C = Y_c^\top Y_c / (N - 1) = U \Lambda U^\top$; with the $q$ leading eigenpairs
//!   $$ X = Y_c\, U_q\, \Lambda_q^{-1/2}, $$
//!   whitened: every column has zero mean and unit sample variance exactly.
//! * $N < D$: eigen-decomposition of the inner-product matrix $Y_c Y_c^\top = V M V^\top$
//!   and $X = \sqrt N\, V_q$ (columns of sample variance $N / (N-1)$). Since
//!   $Y_c U_q \Lambda_q^{-1/2} = \sqrt{N-1}\, V_q$, both branches give the same directions;
//!   they differ by the factor $\sqrt{N/(N-1)}$.
//!
//! Afterwards ([`PpcaParams::standardise`], default `true`) the columns are standardised:
//! the identity (up to rounding) for $N \ge D$, and for $N < D$ it replaces GPmat's
//! $\sqrt N$ by $\sqrt{N-1}$ so that every init has unit-variance columns. `standardise =
//! false` returns GPmat's numbers exactly. The sign of each column is fixed by
//! [`super::fix_signs`] (largest-magnitude entry positive).
//!
//! A kept eigenvalue $\le \lambda_{\max} \max(N, D)\, \varepsilon$ means the data have rank
//! below $q$: [`InitError::DegenerateSpectrum`] (GPmat would divide by zero).
//!
//! This equals scikit-learn's `PCA(q, whiten=True)` up to column signs.
//!
//! # Example
//! ```
//! use latent_dmp::init::{ppca, PpcaParams};
//! use nalgebra::DMatrix;
//! let y = DMatrix::from_fn(40, 5, |i, j| ((i * (j + 1)) as f64 * 0.37).sin());
//! let x = ppca(&y, 2, &PpcaParams::default()).unwrap();
//! let cov = x.transpose() * &x / 39.0;
//! assert!((cov - DMatrix::<f64>::identity(2, 2)).abs().max() < 1e-10);
//! ```
//!
//! # References
//! * N. D. Lawrence, GPmat / mltools `ppcaEmbed.m`; I. T. Nabney, netlab `pca.m`.
//! * M. E. Tipping, C. M. Bishop, "Probabilistic Principal Component Analysis", JRSS B 61, 1999.

use super::{Init, InitError, check_finite, check_q, finish, fix_signs};
use crate::linalg::{Op, matmul, sym_eigen};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Parameters of the PCA initialisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct PpcaParams {
    /// Standardise the columns at the end (changes only the $N < D$ branch, by
    /// $\sqrt{(N-1)/N}$). Default `true`.
    pub standardise: bool,
}

impl Default for PpcaParams {
    fn default() -> Self {
        Self { standardise: true }
    }
}

/// Whitened PPCA embedding of the rows of `y` into $q$ dimensions.
///
/// Errors: non-finite data, $q = 0$ or $q > \min(D, N - 1)$, rank below $q$.
pub fn ppca(y: &DMatrix<f64>, q: usize, params: &PpcaParams) -> Result<DMatrix<f64>, InitError> {
    check_finite(y)?;
    let (n, d) = y.shape();
    check_q(Init::Pca, q, y, d.min(n.saturating_sub(1)))?;
    let mut yc = y.clone();
    for mut col in yc.column_iter_mut() {
        let m = col.mean();
        col.add_scalar_mut(-m);
    }
    let mut x = if n >= d {
        let mut c = matmul(&yc, Op::T, &yc, Op::N);
        c /= (n - 1) as f64;
        let (vals, u) = sym_eigen(&c)?;
        let lead = leading(&vals, q, n.max(d))?;
        let mut uq = DMatrix::zeros(d, q);
        for (k, &(idx, lam)) in lead.iter().enumerate() {
            uq.set_column(k, &(u.column(idx) / lam.sqrt()));
        }
        matmul(&yc, Op::N, &uq, Op::N)
    } else {
        let inner = matmul(&yc, Op::N, &yc, Op::T);
        let (vals, v) = sym_eigen(&inner)?;
        let lead = leading(&vals, q, n.max(d))?;
        let mut x = DMatrix::zeros(n, q);
        let s = (n as f64).sqrt();
        for (k, &(idx, _)) in lead.iter().enumerate() {
            x.set_column(k, &(v.column(idx) * s));
        }
        x
    };
    if params.standardise {
        x = finish(x);
    } else {
        fix_signs(&mut x);
    }
    Ok(x)
}

/// Indices and values of the `q` largest eigenvalues (ascending input), largest first;
/// error if one of them is not clearly positive.
fn leading(
    vals: &nalgebra::DVector<f64>,
    q: usize,
    size: usize,
) -> Result<Vec<(usize, f64)>, InitError> {
    let m = vals.len();
    let max = vals[m - 1].max(0.0);
    let tol = max * size as f64 * f64::EPSILON;
    (0..q)
        .map(|k| {
            let idx = m - 1 - k;
            let lam = vals[idx];
            if lam > tol && lam > 0.0 {
                Ok((idx, lam))
            } else {
                Err(InitError::DegenerateSpectrum {
                    method: Init::Pca,
                    q,
                    index: k,
                    value: lam,
                })
            }
        })
        .collect()
}
