//! Isomap (Tenenbaum, de Silva & Langford 2000).
//!
//! 1. $k$-NN graph of the data, symmetrised, edge weights the Euclidean distances
//!    ([`KnnGraph`]); a disconnected graph is [`InitError::DisconnectedGraph`] (GPmat's
//!    `isomapEmbed` only warns and leaves the unreached points at 0).
//! 2. Geodesic distances $G_{ij}$: shortest paths in that graph, Dijkstra from every point
//!    (`petgraph::algo::dijkstra`) ([`geodesic_distances`]).
//! 3. Classical MDS: $B = -\tfrac12 J (G \circ G) J$, $J = I - \tfrac1N \mathbf 1 \mathbf 1^\top$,
//!    $B = V \Lambda V^\top$; $X = V_q \Lambda_q^{1/2}$ for the $q$ largest eigenvalues, which
//!    must be positive ([`InitError::DegenerateSpectrum`] otherwise).
//! 4. Standardise the columns (zero mean, unit variance, as GPmat's `isomapEmbed`) and fix
//!    the signs ([`super::fix_signs`]).
//!
//! Default $k = 8$ (the paper; GPmat hard-codes 7). Equal to scikit-learn's
//! `Isomap(n_neighbors=k)` up to column signs and scales.
//!
//! # Example
//! ```
//! use latent_dmp::init::{isomap, IsomapParams};
//! use nalgebra::DMatrix;
//! // Points on a 270° arc: the geodesic coordinate orders them along the arc (a linear
//! // projection could not: the arc folds back on itself).
//! let y = DMatrix::from_fn(60, 2, |i, j| {
//!     let a = 0.08 * i as f64;
//!     if j == 0 { a.cos() } else { a.sin() }
//! });
//! let x = isomap(&y, 1, &IsomapParams::default()).unwrap();
//! let inc = (1..60).all(|i| x[(i, 0)] > x[(i - 1, 0)]);
//! let dec = (1..60).all(|i| x[(i, 0)] < x[(i - 1, 0)]);
//! assert!(inc || dec);
//! ```
//!
//! # References
//! * J. B. Tenenbaum, V. de Silva, J. C. Langford, "A Global Geometric Framework for
//!   Nonlinear Dimensionality Reduction", Science 290(5500), 2319–2323, 2000.
//! * N. D. Lawrence, GPmat / mltools `isomapEmbed.m`.

use super::knn::KnnGraph;
use super::{Init, InitError, finish};
use crate::linalg::sym_eigen;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Parameters of Isomap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct IsomapParams {
    /// Number of nearest neighbours. Default 8 (the paper).
    pub k: usize,
}

impl Default for IsomapParams {
    fn default() -> Self {
        Self { k: 8 }
    }
}

impl IsomapParams {
    /// Check $k \ge 1$.
    pub fn validate(&self) -> Result<(), InitError> {
        if self.k == 0 {
            return Err(InitError::InvalidParameter {
                name: "isomap.k",
                value: self.k.to_string(),
                expected: "k ≥ 1",
            });
        }
        Ok(())
    }
}

/// Isomap embedding of the rows of `y` into $q$ dimensions.
///
/// Errors: invalid parameters, non-finite data, $N \le k$, $q = 0$ or $q \ge N$, a
/// disconnected graph, non-positive MDS eigenvalues.
pub fn isomap(
    y: &DMatrix<f64>,
    q: usize,
    params: &IsomapParams,
) -> Result<DMatrix<f64>, InitError> {
    params.validate()?;
    let graph = KnnGraph::for_embedding(Init::Isomap, y, params.k, q)?;
    let g = geodesic_distances(&graph);
    Ok(finish(classical_mds(&g, q, Init::Isomap)?))
}

/// All-pairs shortest-path lengths of the symmetrised graph (Dijkstra from every point),
/// symmetrised as $\tfrac12 (G + G^\top)$ against rounding. Unreachable pairs are $+\infty$.
pub fn geodesic_distances(graph: &KnnGraph) -> DMatrix<f64> {
    let n = graph.n_points();
    let g = graph.to_graph();
    let mut dist = DMatrix::from_element(n, n, f64::INFINITY);
    for s in g.node_indices() {
        let reach = petgraph::algo::dijkstra(&g, s, None, |e| *e.weight());
        for (t, d) in reach {
            dist[(s.index(), t.index())] = d;
        }
    }
    for i in 0..n {
        dist[(i, i)] = 0.0;
        for j in (i + 1)..n {
            let m = 0.5 * (dist[(i, j)] + dist[(j, i)]);
            dist[(i, j)] = m;
            dist[(j, i)] = m;
        }
    }
    dist
}

/// Classical (Torgerson) MDS of a distance matrix: $X = V_q \Lambda_q^{1/2}$ of
/// $B = -\tfrac12 J (G \circ G) J$ (not standardised).
pub(crate) fn classical_mds(
    g: &DMatrix<f64>,
    q: usize,
    method: Init,
) -> Result<DMatrix<f64>, InitError> {
    let n = g.nrows();
    let mut b = g.map(|v| -0.5 * v * v);
    let row_means: Vec<f64> = (0..n).map(|i| b.row(i).mean()).collect();
    let total = row_means.iter().sum::<f64>() / n as f64;
    for j in 0..n {
        for i in 0..n {
            // B is symmetric: column means equal row means.
            b[(i, j)] += total - row_means[i] - row_means[j];
        }
    }
    let (vals, v) = sym_eigen(&b)?;
    let max = vals[n - 1].max(0.0);
    let tol = max * n as f64 * f64::EPSILON;
    let mut x = DMatrix::zeros(n, q);
    for k in 0..q {
        let idx = n - 1 - k;
        let lam = vals[idx];
        if lam <= tol || lam <= 0.0 {
            return Err(InitError::DegenerateSpectrum {
                method,
                q,
                index: k,
                value: lam,
            });
        }
        x.set_column(k, &(v.column(idx) * lam.sqrt()));
    }
    Ok(x)
}
