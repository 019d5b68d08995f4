//! Laplacian eigenmaps (Belkin & Niyogi 2003) with heat-kernel weights.
//!
//! 1. $k$-NN graph, symmetrised ([`KnnGraph`]); it must be connected
//!    ([`InitError::DisconnectedGraph`]).
//! 2. **Data scaling** ([`LeScaling`]). The heat kernel has an absolute width, so its
//!    meaning depends on the data scale: on the raw bench data (median 6-NN distance 1.39)
//!    $\sigma = 0.19$ gives weights down to $10^{-57}$. The paper's $\sigma_w = 0.19$ follows
//!    van der Maaten's drtoolbox (`laplacian_eigen.m`: `G = G.^2; G = G ./ max(max(G))`), which
//!    divides the squared edge lengths by their maximum over the graph. Hence the default
//!    [`LeScaling::MaxEdge`]:
//!    $$ \tilde d_{ij}^2 = d_{ij}^2 / \max_{\{a,b\} \in E} d_{ab}^2 \in (0, 1] , $$
//!    so every weight is at least $e^{-1/(2\sigma^2)}$ ($9.6 \cdot 10^{-7}$ for $\sigma = 0.19$).
//!    Alternatives: [`LeScaling::MaxDistance`] (divide by the largest squared distance over
//!    all pairs, i.e. scale the data to diameter 1) and [`LeScaling::None`] (raw distances).
//! 3. Heat-kernel weights on the edges, $W_{ij} = \exp(-\tilde d_{ij}^2 / (2\sigma^2))$, zero
//!    off the graph ([`heat_kernel_weights`]); degrees $D_{ii} = \sum_j W_{ij}$. A point whose
//!    weights all underflow is [`InitError::ZeroDegree`]; if underflowed edges split the graph,
//!    [`InitError::WeightUnderflow`].
//! 4. Eigenproblem ([`LaplacianProblem`]), $L = D - W$:
//!    * `Generalized` (default; Belkin & Niyogi, drtoolbox, and scikit-learn's
//!      `SpectralEmbedding`, which rescales its normalised-Laplacian eigenvectors by
//!      $D^{-1/2}$): $L v = \lambda D v$, solved as the symmetric problem
//!      $\mathcal L u = \lambda u$, $\mathcal L = I - D^{-1/2} W D^{-1/2}$, $v = D^{-1/2} u$.
//!      This is the problem of the original method: it minimises
//!      $\sum_{ij} W_{ij} \lVert x_i - x_j \rVert^2$ subject to $X^\top D X = I$.
//!    * `Normalised` (GPmat's `leCreate`/`spectralUpdateX`): the eigenvectors $u$ of
//!      $\mathcal L$ themselves.
//!
//!    The smallest eigenvalue ($0$, eigenvector $\propto \mathbf 1$ resp. $D^{1/2}\mathbf 1$)
//!    is discarded; the next $q$ eigenvectors are the coordinates.
//! 5. Standardise (zero mean, unit variance) and fix the signs.
//!
//! Defaults: $k = 6$, $\sigma = 0.19$ (the paper), `MaxEdge`, `Generalized`.
//!
//! # Example
//! ```
//! use latent_dmp::init::{laplacian_eigenmaps, LaplacianParams};
//! use nalgebra::DMatrix;
//! let y = DMatrix::from_fn(40, 2, |i, j| {
//!     let t = 0.07 * i as f64;
//!     if j == 0 { t.cos() } else { t.sin() }
//! });
//! let x = laplacian_eigenmaps(&y, 1, &LaplacianParams::default()).unwrap();
//! // The first non-trivial eigenvector orders the points along the arc.
//! let inc = (1..40).all(|i| x[(i, 0)] > x[(i - 1, 0)]);
//! let dec = (1..40).all(|i| x[(i, 0)] < x[(i - 1, 0)]);
//! assert!(inc || dec);
//! ```
//!
//! # References
//! * M. Belkin, P. Niyogi, "Laplacian Eigenmaps for Dimensionality Reduction and Data
//!   Representation", Neural Computation 15(6), 1373–1396, 2003.
//! * L. J. P. van der Maaten, Matlab Toolbox for Dimensionality Reduction,
//!   `laplacian_eigen.m` (scaling of the squared distances, heat kernel $e^{-d^2/(2\sigma^2)}$).
//! * N. D. Lawrence, GPmat / mltools `leCreate.m`, `spectralUpdateX.m` (normalised Laplacian).
//! * scikit-learn, `sklearn.manifold.SpectralEmbedding`.

use super::knn::{KnnGraph, squared_distances};
use super::{Init, InitError, bottom_vectors, finish};
use crate::linalg::sym_eigen;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Scaling of the squared distances before the heat kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum LeScaling {
    /// Raw distances.
    None,
    /// Divide by the largest squared edge length of the kNN graph (drtoolbox; default).
    #[default]
    MaxEdge,
    /// Divide by the largest squared pairwise distance (data scaled to diameter 1).
    MaxDistance,
}

/// Which Laplacian eigenproblem is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum LaplacianProblem {
    /// $L v = \lambda D v$ (Belkin & Niyogi; default).
    #[default]
    Generalized,
    /// Eigenvectors of $I - D^{-1/2} W D^{-1/2}$ (GPmat).
    Normalised,
}

/// Parameters of Laplacian eigenmaps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LaplacianParams {
    /// Number of nearest neighbours. Default 6 (the paper).
    pub k: usize,
    /// Heat-kernel width $\sigma$ in $e^{-\tilde d^2/(2\sigma^2)}$. Default 0.19 (the paper).
    pub sigma: f64,
    /// Scaling of the squared distances. Default [`LeScaling::MaxEdge`].
    pub scaling: LeScaling,
    /// Eigenproblem. Default [`LaplacianProblem::Generalized`].
    pub problem: LaplacianProblem,
}

impl Default for LaplacianParams {
    fn default() -> Self {
        Self {
            k: 6,
            sigma: 0.19,
            scaling: LeScaling::default(),
            problem: LaplacianProblem::default(),
        }
    }
}

impl LaplacianParams {
    /// Check $k \ge 1$ and a finite $\sigma > 0$.
    pub fn validate(&self) -> Result<(), InitError> {
        if self.k == 0 {
            return Err(InitError::InvalidParameter {
                name: "laplacian.k",
                value: self.k.to_string(),
                expected: "k ≥ 1",
            });
        }
        if !(self.sigma.is_finite() && self.sigma > 0.0) {
            return Err(InitError::InvalidParameter {
                name: "laplacian.sigma",
                value: self.sigma.to_string(),
                expected: "a finite σ > 0",
            });
        }
        Ok(())
    }
}

/// Laplacian-eigenmap embedding of the rows of `y` into $q$ dimensions.
///
/// Errors: invalid parameters, non-finite data, $N \le k$, $q = 0$ or $q \ge N$, a
/// disconnected graph, underflowing weights.
pub fn laplacian_eigenmaps(
    y: &DMatrix<f64>,
    q: usize,
    params: &LaplacianParams,
) -> Result<DMatrix<f64>, InitError> {
    params.validate()?;
    let graph = KnnGraph::for_embedding(Init::Le, y, params.k, q)?;
    let n = y.nrows();
    let w = heat_kernel_weights(y, &graph, params)?;
    let deg: Vec<f64> = (0..n).map(|i| w.row(i).sum()).collect();
    let isq: Vec<f64> = deg.iter().map(|d| 1.0 / d.sqrt()).collect();
    let mut lsym = DMatrix::from_fn(n, n, |i, j| -w[(i, j)] * isq[i] * isq[j]);
    for i in 0..n {
        lsym[(i, i)] += 1.0;
    }
    let (_, u) = sym_eigen(&lsym)?;
    let mut x = bottom_vectors(&u, 1, q);
    if params.problem == LaplacianProblem::Generalized {
        for mut col in x.column_iter_mut() {
            col.iter_mut().zip(&isq).for_each(|(v, s)| *v *= s);
        }
    }
    Ok(finish(x))
}

/// The symmetric $N \times N$ heat-kernel weight matrix on the edges of the symmetrised graph
/// (zero diagonal and zero off the graph), after the scaling of `params`.
///
/// Errors: [`InitError::ZeroDegree`], [`InitError::WeightUnderflow`].
pub fn heat_kernel_weights(
    y: &DMatrix<f64>,
    graph: &KnnGraph,
    params: &LaplacianParams,
) -> Result<DMatrix<f64>, InitError> {
    let n = y.nrows();
    let edges = graph.symmetric_edges();
    let denom = match params.scaling {
        LeScaling::None => 1.0,
        LeScaling::MaxEdge => edges.iter().fold(0.0f64, |m, e| m.max(e.2 * e.2)),
        LeScaling::MaxDistance => squared_distances(y).max(),
    };
    // All points coincide: every scaled distance is 0.
    let denom = if denom > 0.0 { denom } else { 1.0 };
    let two_s2 = 2.0 * params.sigma * params.sigma;
    let mut w = DMatrix::zeros(n, n);
    let mut min_sq = vec![f64::INFINITY; n];
    for &(i, j, d) in &edges {
        let s = d * d / denom;
        min_sq[i] = min_sq[i].min(s);
        min_sq[j] = min_sq[j].min(s);
        let v = (-s / two_s2).exp();
        w[(i, j)] = v;
        w[(j, i)] = v;
    }
    for (point, &min_sq_dist) in min_sq.iter().enumerate() {
        if w.row(point).iter().all(|&v| v == 0.0) {
            return Err(InitError::ZeroDegree {
                point,
                sigma: params.sigma,
                min_sq_dist,
            });
        }
    }
    let components = positive_components(&w);
    if components > 1 {
        return Err(InitError::WeightUnderflow {
            components,
            sigma: params.sigma,
        });
    }
    Ok(w)
}

/// Connected components of the graph of strictly positive weights (union–find).
fn positive_components(w: &DMatrix<f64>) -> usize {
    let n = w.nrows();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for j in 0..n {
        for i in (j + 1)..n {
            if w[(i, j)] > 0.0 {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                if a != b {
                    parent[a] = b;
                }
            }
        }
    }
    (0..n).filter(|&i| root(&mut parent, i) == i).count()
}
