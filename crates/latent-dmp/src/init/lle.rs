//! Locally linear embedding (Roweis & Saul 2000).
//!
//! 1. $k$ nearest neighbours $\mathcal N(i)$ of every point ([`KnnGraph`]); the symmetrised
//!    graph must be connected (otherwise the null space of $M$ below holds one indicator
//!    vector per component and the embedding degenerates): [`InitError::DisconnectedGraph`].
//! 2. Reconstruction weights: with $Z_i = [y_j - y_i]_{j \in \mathcal N(i)}$ ($k \times D$) and
//!    the local Gram matrix $C_i = Z_i Z_i^\top$, solve
//!    $$ (C_i + r_i I)\, \tilde w = \mathbf 1, \qquad w_i = \tilde w / \mathbf 1^\top \tilde w , $$
//!    the minimiser of $\lVert y_i - \sum_j w_{ij} y_j \rVert^2 + r_i \lVert w_i \rVert^2$ subject
//!    to $\sum_j w_{ij} = 1$ ([`reconstruction_weights`]). The ridge $r_i$
//!    ([`LleRegularisation`]):
//!    * `Roweis { tol }` (default, `tol = 1e-3`; Roweis' `lle.m`, used by GPmat's
//!      `lleEmbed`): $r_i = \mathrm{tol}\cdot \operatorname{tr} C_i$ **only when $k > D$**
//!      (then $C_i$ is singular), else $r_i = 0$;
//!    * `Always { reg }` (scikit-learn, `reg = 1e-3`): $r_i = \mathrm{reg}\cdot\operatorname{tr} C_i$
//!      (or `reg` if the trace is 0) for every $k$.
//!
//!    An unregularised singular $C_i$ is [`InitError::SingularLocalGram`].
//! 3. $M = (I - W)^\top (I - W)$; its eigenvectors for the eigenvalues $2, \dots, q+1$ (in
//!    ascending order; the first, $\propto \mathbf 1$ with eigenvalue 0, is discarded) are the
//!    embedding coordinates.
//! 4. Standardise (zero mean, unit variance, as GPmat's `lleEmbed`; Roweis multiplies by
//!    $\sqrt N$, scikit-learn returns unit-norm vectors) and fix the signs.
//!
//! Default $k = 8$ (the paper; GPmat's default is 7). With `Always { reg: 1e-3 }` this equals
//! scikit-learn's `LocallyLinearEmbedding(n_neighbors=k)` up to column signs and scales.
//!
//! # Example
//! ```
//! use latent_dmp::init::{lle, LleParams};
//! use nalgebra::DMatrix;
//! let y = DMatrix::from_fn(40, 3, |i, j| {
//!     let t = 0.15 * i as f64;
//!     [t.cos(), t.sin(), 0.3 * t][j]
//! });
//! let x = lle(&y, 1, &LleParams::default()).unwrap();
//! // A helix is unrolled monotonically.
//! let inc = (1..40).all(|i| x[(i, 0)] > x[(i - 1, 0)]);
//! let dec = (1..40).all(|i| x[(i, 0)] < x[(i - 1, 0)]);
//! assert!(inc || dec);
//! ```
//!
//! # References
//! * S. T. Roweis, L. K. Saul, "Nonlinear Dimensionality Reduction by Locally Linear
//!   Embedding", Science 290(5500), 2323–2326, 2000; S. T. Roweis, `lle.m`.
//! * N. D. Lawrence, GPmat / mltools `lleEmbed.m`.
//! * scikit-learn, `sklearn.manifold.LocallyLinearEmbedding` (`barycenter_weights`).

use super::knn::KnnGraph;
use super::{Init, InitError, bottom_vectors, finish};
use crate::linalg::{Op, matmul, solve_general, sym_eigen};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Regularisation of the local Gram matrices $C_i$.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum LleRegularisation {
    /// Roweis' rule: $r_i = \mathrm{tol}\cdot\operatorname{tr} C_i$ if $k > D$, else 0.
    Roweis {
        /// Relative ridge (Roweis: `1e-3`).
        tol: f64,
    },
    /// Always $r_i = \mathrm{reg}\cdot\operatorname{tr} C_i$ (`reg` if the trace is 0), as
    /// scikit-learn.
    Always {
        /// Relative ridge (scikit-learn: `1e-3`).
        reg: f64,
    },
}

impl Default for LleRegularisation {
    fn default() -> Self {
        Self::Roweis { tol: 1e-3 }
    }
}

/// Parameters of LLE.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LleParams {
    /// Number of nearest neighbours. Default 8 (the paper).
    pub k: usize,
    /// Regularisation of the local Gram matrices. Default `Roweis { tol: 1e-3 }`.
    pub reg: LleRegularisation,
}

impl Default for LleParams {
    fn default() -> Self {
        Self {
            k: 8,
            reg: LleRegularisation::default(),
        }
    }
}

impl LleParams {
    /// Check $k \ge 1$ and a finite, non-negative ridge.
    pub fn validate(&self) -> Result<(), InitError> {
        if self.k == 0 {
            return Err(InitError::InvalidParameter {
                name: "lle.k",
                value: self.k.to_string(),
                expected: "k ≥ 1",
            });
        }
        let (name, r) = match self.reg {
            LleRegularisation::Roweis { tol } => ("lle.reg.tol", tol),
            LleRegularisation::Always { reg } => ("lle.reg.reg", reg),
        };
        if !(r.is_finite() && r >= 0.0) {
            return Err(InitError::InvalidParameter {
                name,
                value: r.to_string(),
                expected: "a finite value ≥ 0",
            });
        }
        Ok(())
    }
}

/// LLE embedding of the rows of `y` into $q$ dimensions.
///
/// Errors: invalid parameters, non-finite data, $N \le k$, $q = 0$ or $q \ge N$, a
/// disconnected graph, a singular unregularised local Gram matrix.
pub fn lle(y: &DMatrix<f64>, q: usize, params: &LleParams) -> Result<DMatrix<f64>, InitError> {
    params.validate()?;
    let graph = KnnGraph::for_embedding(Init::Lle, y, params.k, q)?;
    let n = y.nrows();
    let w = reconstruction_weights(y, &graph, params.reg)?;
    let mut iw = -w;
    for i in 0..n {
        iw[(i, i)] += 1.0;
    }
    let m = matmul(&iw, Op::T, &iw, Op::N);
    let (_, u) = sym_eigen(&m)?;
    Ok(finish(bottom_vectors(&u, 1, q)))
}

/// The $N \times N$ matrix of reconstruction weights $W$ (row $i$: the weights of the
/// neighbours of point $i$, summing to 1; zero elsewhere).
pub fn reconstruction_weights(
    y: &DMatrix<f64>,
    graph: &KnnGraph,
    reg: LleRegularisation,
) -> Result<DMatrix<f64>, InitError> {
    let (n, d) = y.shape();
    let k = graph.k();
    let mut w = DMatrix::zeros(n, n);
    let ones = DMatrix::from_element(k, 1, 1.0);
    for i in 0..n {
        let nb = graph.neighbours(i);
        let z = DMatrix::from_fn(k, d, |a, c| y[(nb[a].0, c)] - y[(i, c)]);
        let mut c = matmul(&z, Op::N, &z, Op::T);
        let trace = c.trace();
        let ridge = match reg {
            LleRegularisation::Roweis { tol } => {
                if k > d {
                    tol * trace
                } else {
                    0.0
                }
            }
            LleRegularisation::Always { reg } => {
                if trace > 0.0 {
                    reg * trace
                } else {
                    reg
                }
            }
        };
        for a in 0..k {
            c[(a, a)] += ridge;
        }
        let singular = InitError::SingularLocalGram { point: i, k, d };
        let sol = solve_general(&c, &ones).map_err(|_| singular.clone())?;
        let sum: f64 = sol.iter().sum();
        if !(sum.is_finite() && sum != 0.0) {
            return Err(singular);
        }
        for (a, &(j, _)) in nb.iter().enumerate() {
            w[(i, j)] = sol[a] / sum;
        }
    }
    Ok(w)
}
