//! Exact $k$-nearest-neighbour graphs for the graph-based initialisations.
//!
//! For points $y_1, \dots, y_N \in \mathbb R^D$ the neighbours of $i$ are the $k$ indices
//! $j \ne i$ of smallest Euclidean distance $d_{ij} = \lVert y_i - y_j \rVert_2$, found by
//! brute force ($O(N^2 D)$, exact; intended for $N$ up to a few thousand). Ties are broken by
//! the smaller index, so the graph is a deterministic function of the data. The point itself
//! is excluded by index, so an exact duplicate of $y_i$ is a neighbour at distance 0.
//!
//! The **symmetrised** graph has the undirected edge $\{i, j\}$ whenever $j$ is among the
//! neighbours of $i$ or $i$ among those of $j$ (the union, as Tenenbaum's Isomap, drtoolbox's
//! `max(G, G')` and scikit-learn's `directed=False` shortest paths). Connectivity is decided on
//! the symmetrised graph with `petgraph::algo::connected_components`.
//!
//! # Example
//! ```
//! use latent_dmp::init::KnnGraph;
//! use nalgebra::DMatrix;
//! let y = DMatrix::from_row_slice(4, 1, &[0.0, 1.0, 3.0, 10.0]);
//! let g = KnnGraph::new(&y, 1).unwrap();
//! assert_eq!(g.neighbours(2), &[(1, 2.0)]);
//! // Directed lists 0→1, 1→0, 2→1, 3→2; their union connects all four points.
//! assert_eq!(g.symmetric_edges(), vec![(0, 1, 1.0), (1, 2, 2.0), (2, 3, 7.0)]);
//! assert_eq!(g.components(), 1);
//! ```
//!
//! # References
//! * J. B. Tenenbaum, V. de Silva, J. C. Langford, Science 290, 2000 (the $k$-NN graph).
//! * L. J. P. van der Maaten, Matlab Toolbox for Dimensionality Reduction (`laplacian_eigen.m`:
//!   `G = max(G, G')`).

use super::InitError;
use nalgebra::DMatrix;
use petgraph::graph::UnGraph;

/// The directed $k$-NN lists of a point set and their symmetrised union.
#[derive(Debug, Clone, PartialEq)]
pub struct KnnGraph {
    k: usize,
    /// `neighbours[i]`: (index, distance), ascending distance, ties by index.
    neighbours: Vec<Vec<(usize, f64)>>,
}

impl KnnGraph {
    /// Exact $k$-NN of the rows of `y`. Needs $1 \le k < N$ and finite data.
    pub fn new(y: &DMatrix<f64>, k: usize) -> Result<Self, InitError> {
        super::check_finite(y)?;
        let n = y.nrows();
        if k == 0 || k >= n {
            return Err(InitError::InvalidParameter {
                name: "k",
                value: k.to_string(),
                expected: "1 ≤ k < number of points",
            });
        }
        let d2 = squared_distances(y);
        let mut cand: Vec<(usize, f64)> = Vec::with_capacity(n);
        let neighbours = (0..n)
            .map(|i| {
                cand.clear();
                let col = d2.column(i); // symmetric: column i = row i, contiguous
                cand.extend(
                    col.iter()
                        .enumerate()
                        .filter(|&(j, _)| j != i)
                        .map(|(j, &s)| (j, s)),
                );
                // Total order: distance, then index (distances are finite).
                let order =
                    |a: &(usize, f64), b: &(usize, f64)| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0));
                if k < cand.len() {
                    cand.select_nth_unstable_by(k - 1, order);
                }
                let mut nb: Vec<(usize, f64)> = cand[..k].to_vec();
                nb.sort_unstable_by(order);
                nb.into_iter().map(|(j, s)| (j, s.sqrt())).collect()
            })
            .collect();
        Ok(Self { k, neighbours })
    }

    /// Neighbourhood size $k$.
    pub fn k(&self) -> usize {
        self.k
    }

    /// Number of points $N$.
    pub fn n_points(&self) -> usize {
        self.neighbours.len()
    }

    /// The $k$ neighbours of point `i` as (index, distance), nearest first.
    pub fn neighbours(&self, i: usize) -> &[(usize, f64)] {
        &self.neighbours[i]
    }

    /// Undirected edges $(i, j, d_{ij})$, $i < j$, of the symmetrised graph, sorted by
    /// $(i, j)$ and without duplicates.
    pub fn symmetric_edges(&self) -> Vec<(usize, usize, f64)> {
        let mut e: Vec<(usize, usize, f64)> = self
            .neighbours
            .iter()
            .enumerate()
            .flat_map(|(i, nb)| nb.iter().map(move |&(j, d)| (i.min(j), i.max(j), d)))
            .collect();
        e.sort_by_key(|a| (a.0, a.1));
        e.dedup_by(|a, b| a.0 == b.0 && a.1 == b.1);
        e
    }

    /// The symmetrised graph as a petgraph undirected graph, edge weights = distances.
    pub fn to_graph(&self) -> UnGraph<(), f64> {
        let edges = self.symmetric_edges();
        let mut g = UnGraph::with_capacity(self.n_points(), edges.len());
        for _ in 0..self.n_points() {
            g.add_node(());
        }
        for (i, j, d) in edges {
            g.add_edge((i as u32).into(), (j as u32).into(), d);
        }
        g
    }

    /// Number of connected components of the symmetrised graph.
    pub fn components(&self) -> usize {
        petgraph::algo::connected_components(&self.to_graph())
    }

    /// Component label of every point (labels 0, 1, … in order of first appearance).
    pub fn component_labels(&self) -> Vec<usize> {
        let n = self.n_points();
        let mut label = vec![usize::MAX; n];
        let mut adj = vec![Vec::new(); n];
        for (i, j, _) in self.symmetric_edges() {
            adj[i].push(j);
            adj[j].push(i);
        }
        let mut next = 0;
        for s in 0..n {
            if label[s] != usize::MAX {
                continue;
            }
            let mut stack = vec![s];
            label[s] = next;
            while let Some(v) = stack.pop() {
                for &w in &adj[v] {
                    if label[w] == usize::MAX {
                        label[w] = next;
                        stack.push(w);
                    }
                }
            }
            next += 1;
        }
        label
    }

    /// The graph of a neighbourhood embedding of the rows of `y` into `q` dimensions, after
    /// the checks Isomap, LLE and Laplacian eigenmaps share, in this order: finite data,
    /// $N > k$, $1 \le q < N$, a connected graph.
    pub(crate) fn for_embedding(
        method: super::Init,
        y: &DMatrix<f64>,
        k: usize,
        q: usize,
    ) -> Result<Self, InitError> {
        super::check_finite(y)?;
        let n = y.nrows();
        if n <= k {
            return Err(InitError::TooFewPoints { method, n, k });
        }
        super::check_q(method, q, y, n - 1)?;
        let graph = Self::new(y, k)?;
        graph.require_connected(method)?;
        Ok(graph)
    }

    /// `Ok` if the symmetrised graph is connected, else [`InitError::DisconnectedGraph`].
    pub(crate) fn require_connected(&self, method: super::Init) -> Result<(), InitError> {
        let components = self.components();
        if components > 1 {
            let labels = self.component_labels();
            let first_size = labels.iter().filter(|&&l| l == labels[0]).count();
            return Err(InitError::DisconnectedGraph {
                method,
                k: self.k,
                components,
                first_size,
            });
        }
        Ok(())
    }
}

/// All squared Euclidean distances $\lVert y_i - y_j \rVert^2$ by direct differences (no
/// Gram-matrix cancellation).
pub(crate) fn squared_distances(y: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, d) = y.shape();
    let yt = y.transpose(); // columns = points, contiguous
    let pts = yt.as_slice();
    let mut d2 = DMatrix::zeros(n, n);
    for i in 0..n {
        let a = &pts[i * d..(i + 1) * d];
        for j in (i + 1)..n {
            let b = &pts[j * d..(j + 1) * d];
            let s: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
            d2[(i, j)] = s;
            d2[(j, i)] = s;
        }
    }
    d2
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn matches_linear_search_and_ties_by_index() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // Integer grid points: many exact ties.
        let y = DMatrix::from_fn(40, 2, |_, _| rng.random_range(0..4) as f64);
        let g = KnnGraph::new(&y, 5).unwrap();
        for i in 0..40 {
            let mut all: Vec<(usize, f64)> = (0..40)
                .filter(|&j| j != i)
                .map(|j| (j, (y.row(i) - y.row(j)).norm()))
                .collect();
            all.sort_by(|a, b| a.1.partial_cmp(&b.1).unwrap().then(a.0.cmp(&b.0)));
            assert_eq!(g.neighbours(i), &all[..5]);
        }
        let e = g.symmetric_edges();
        for w in e.windows(2) {
            assert!((w[0].0, w[0].1) < (w[1].0, w[1].1));
        }
        let e = KnnGraph::new(&y, 40).unwrap_err().to_string();
        assert!(e.contains("invalid parameter k = 40"), "{e}");
        let e = KnnGraph::new(&y, 0).unwrap_err().to_string();
        assert!(e.contains("invalid parameter k = 0"), "{e}");
    }

    #[test]
    fn components_of_two_clusters() {
        let y = DMatrix::from_fn(
            10,
            1,
            |i, _| if i < 4 { i as f64 } else { 100.0 + i as f64 },
        );
        let g = KnnGraph::new(&y, 2).unwrap();
        assert_eq!(g.components(), 2);
        assert_eq!(g.component_labels(), vec![0, 0, 0, 0, 1, 1, 1, 1, 1, 1]);
    }
}
