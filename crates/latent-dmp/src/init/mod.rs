//! Initialisations of latent points: parallel lines, random, PCA, Isomap, LLE, Laplacian
//! eigenmaps — the six starting configurations of the paper (§IV), in its order.
//!
//! Every initialisation maps the $N \times D$ stacked data $Y$ ([`Sequences`]) to $N \times q$
//! latent points $X$ and ends, as GPmat's embedding functions do, with **zero-mean,
//! unit-variance latent columns** (sample variance, $N-1$ in the denominator):
//!
//! $$ x_{ij} \leftarrow \frac{x_{ij} - \bar x_j}{s_j}, \qquad
//!    s_j^2 = \frac{1}{N-1} \sum_i (x_{ij} - \bar x_j)^2 ,$$
//!
//! so that the GPLVM's rbf start $\gamma = 1$ sees comparable scales for every init
//! ([`standardise`]). A column that is constant (only the unused dimensions $j \ge 2$ of the
//! lines init) is set to zero instead. The per-method exceptions are options:
//! [`RandomParams::standardise`], [`PpcaParams::standardise`].
//!
//! | init | module | maths |
//! |---|---|---|
//! | [`Init::Lines`] | [`lines`](mod@lines) | one straight line per sequence along dimension 1, sequences offset along dimension 2 |
//! | [`Init::Random`] | [`random`](mod@random) | $x_{ij} \sim \mathcal N(0, 1)$, seeded ChaCha8 |
//! | [`Init::Pca`] | [`ppca`](mod@ppca) | $X = Y_c U_q \Lambda_q^{-1/2}$ (GPmat `ppcaEmbed`) |
//! | [`Init::Isomap`] | [`isomap`](mod@isomap) | classical MDS of kNN-graph geodesic distances |
//! | [`Init::Lle`] | [`lle`](mod@lle) | bottom eigenvectors of $(I - W)^\top (I - W)$ |
//! | [`Init::Le`] | [`laplacian`](mod@laplacian) | $L v = \lambda D v$ on a heat-kernel kNN graph |
//!
//! The graph-based methods share an exact brute-force $k$-nearest-neighbour search with
//! deterministic tie-breaking ([`knn`]).
//!
//! **Sign convention.** Spectral embeddings are defined up to the sign of each column; every
//! spectral init (PCA, Isomap, LLE, LE) flips each latent column so that its entry of largest
//! absolute value (the first such entry on ties) is positive ([`fix_signs`]).
//!
//! # Example
//! ```
//! use latent_dmp::init::{initialise, Init, InitParams};
//! use latent_dmp::Sequences;
//! use nalgebra::DMatrix;
//! let a = DMatrix::from_fn(20, 3, |i, j| ((i as f64) * 0.3 + j as f64).sin());
//! let b = DMatrix::from_fn(25, 3, |i, j| ((i as f64) * 0.2 - j as f64).cos());
//! let seqs = Sequences::new(&[a, b]).unwrap();
//! for init in Init::ALL {
//!     let x = initialise(init, &seqs, 2, &InitParams::default(), 7).unwrap();
//!     assert_eq!(x.shape(), (45, 2));
//! }
//! ```
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   IEEE-RAS Humanoids 2009, §IV (Isomap $k = 8$, LLE $k = 8$, LE $k = 6$, $\sigma_w = 0.19$).
//! * N. D. Lawrence, GPmat / mltools: `ppcaEmbed.m`, `isomapEmbed.m`, `lleEmbed.m`,
//!   `leCreate.m` (the zero-mean unit-variance rescaling of every embedding).
//! * J. B. Tenenbaum, V. de Silva, J. C. Langford, "A Global Geometric Framework for
//!   Nonlinear Dimensionality Reduction", Science 290, 2000.
//! * S. T. Roweis, L. K. Saul, "Nonlinear Dimensionality Reduction by Locally Linear
//!   Embedding", Science 290, 2000.
//! * M. Belkin, P. Niyogi, "Laplacian Eigenmaps for Dimensionality Reduction and Data
//!   Representation", Neural Computation 15, 2003.

pub mod isomap;
pub mod knn;
pub mod laplacian;
pub mod lines;
pub mod lle;
pub mod ppca;
pub mod random;

pub use isomap::{IsomapParams, geodesic_distances, isomap};
pub use knn::KnnGraph;
pub use laplacian::{
    LaplacianParams, LaplacianProblem, LeScaling, heat_kernel_weights, laplacian_eigenmaps,
};
pub use lines::{LineTime, LinesParams, lines};
pub use lle::{LleParams, LleRegularisation, lle, reconstruction_weights};
pub use ppca::{PpcaParams, ppca};
pub use random::{RandomParams, random};

use crate::Sequences;
use crate::linalg::LinalgError;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The six initialisations of the paper, in its order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Init {
    /// Parallel straight lines, one per sequence.
    Lines,
    /// Independent N(0, 1) draws.
    Random,
    /// GPmat's whitened PPCA embedding.
    Pca,
    /// Isomap.
    Isomap,
    /// Locally linear embedding.
    Lle,
    /// Laplacian eigenmaps.
    Le,
}

impl Init {
    /// All initialisations, in the paper's order.
    pub const ALL: [Init; 6] = [
        Init::Lines,
        Init::Random,
        Init::Pca,
        Init::Isomap,
        Init::Lle,
        Init::Le,
    ];

    /// Name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Init::Lines => "lines",
            Init::Random => "random",
            Init::Pca => "pca",
            Init::Isomap => "isomap",
            Init::Lle => "lle",
            Init::Le => "le",
        }
    }
}

impl fmt::Display for Init {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Init {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Init::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown initialisation '{s}'; expected one of: {}",
                    Init::ALL.map(Init::name).join(", ")
                )
            })
    }
}

/// Errors of the initialisations.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InitError {
    /// A parameter is outside its valid range.
    #[error("invalid parameter {name} = {value}: expected {expected}")]
    InvalidParameter {
        /// Parameter name (`field` of its parameter struct).
        name: &'static str,
        /// The offending value.
        value: String,
        /// What is accepted.
        expected: &'static str,
    },
    /// The latent dimension is 0 or larger than the method can deliver.
    #[error(
        "{method}: latent dimension q = {q} is invalid for N = {n}, D = {d} (expected 1 ≤ q ≤ {max})"
    )]
    LatentDimension {
        /// Initialisation.
        method: Init,
        /// Requested latent dimension.
        q: usize,
        /// Number of points.
        n: usize,
        /// Data dimension.
        d: usize,
        /// Largest admissible q.
        max: usize,
    },
    /// Fewer points than the neighbourhood size needs.
    #[error("{method}: {n} points are too few for k = {k} neighbours (need N ≥ k + 1)")]
    TooFewPoints {
        /// Initialisation.
        method: Init,
        /// Number of points.
        n: usize,
        /// Neighbourhood size.
        k: usize,
    },
    /// NaN or infinity in the data.
    #[error("data has a non-finite value at row {row}, column {col}")]
    NonFinite {
        /// Row (sample).
        row: usize,
        /// Column (degree of freedom).
        col: usize,
    },
    /// The symmetrised kNN graph has more than one connected component.
    #[error(
        "{method}: the symmetrised {k}-nearest-neighbour graph has {components} connected \
         components (point 0 lies in one of {first_size} points); increase k"
    )]
    DisconnectedGraph {
        /// Initialisation.
        method: Init,
        /// Neighbourhood size.
        k: usize,
        /// Number of connected components.
        components: usize,
        /// Size of the component containing point 0.
        first_size: usize,
    },
    /// The spectrum does not support `q` informative dimensions (rank-deficient data, or a
    /// non-positive MDS eigenvalue).
    #[error(
        "{method}: eigenvalue {index} (of the q = {q} kept) is {value:e}; the data do not \
         support {q} latent dimensions"
    )]
    DegenerateSpectrum {
        /// Initialisation.
        method: Init,
        /// Requested latent dimension.
        q: usize,
        /// 0-based index of the offending kept eigenvalue.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The local Gram matrix of an LLE neighbourhood is singular (no regularisation).
    #[error(
        "lle: the local Gram matrix of point {point} is singular (k = {k} neighbours, D = {d}, \
         no regularisation); use LleRegularisation::Always"
    )]
    SingularLocalGram {
        /// Point whose reconstruction weights failed.
        point: usize,
        /// Neighbourhood size.
        k: usize,
        /// Data dimension.
        d: usize,
    },
    /// All heat-kernel weights of a point underflowed to zero.
    #[error(
        "le: all heat-kernel weights of point {point} are zero (σ = {sigma}, scaled squared \
         distance to its nearest neighbour {min_sq_dist:e}); increase sigma or scale the data"
    )]
    ZeroDegree {
        /// Point with zero degree.
        point: usize,
        /// Kernel width.
        sigma: f64,
        /// Smallest scaled squared neighbour distance of that point.
        min_sq_dist: f64,
    },
    /// Heat-kernel weights that underflowed to zero split the neighbourhood graph.
    #[error(
        "le: heat-kernel weights that underflow to zero split the graph into {components} \
         components (σ = {sigma}); increase sigma or scale the data"
    )]
    WeightUnderflow {
        /// Components of the graph of positive weights.
        components: usize,
        /// Kernel width.
        sigma: f64,
    },
    /// A decomposition failed.
    #[error("linear algebra: {0}")]
    Linalg(#[from] LinalgError),
}

/// Parameters of every initialisation, one struct per method (all with their defaults).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct InitParams {
    /// Parallel lines.
    pub lines: LinesParams,
    /// Random N(0, 1).
    pub random: RandomParams,
    /// Whitened PPCA.
    pub ppca: PpcaParams,
    /// Isomap (k = 8).
    pub isomap: IsomapParams,
    /// LLE (k = 8, Roweis' regularisation rule).
    pub lle: LleParams,
    /// Laplacian eigenmaps (k = 6, σ = 0.19, drtoolbox scaling).
    pub laplacian: LaplacianParams,
}

impl InitParams {
    /// Validate the parameters of every method.
    pub fn validate(&self) -> Result<(), InitError> {
        self.isomap.validate()?;
        self.lle.validate()?;
        self.laplacian.validate()
    }
}

/// $N \times q$ latent starting points for `seqs` by the initialisation `init`.
///
/// `seed` fixes every random choice (only [`Init::Random`] draws numbers; the others are
/// deterministic functions of the data). Dispatches to [`lines()`], [`random()`], [`ppca()`],
/// [`isomap()`], [`lle()`] and [`laplacian_eigenmaps`] with the matching field of `params`.
///
/// # Example
/// ```
/// use latent_dmp::init::{initialise, Init, InitParams};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let y = DMatrix::from_fn(30, 4, |i, j| (0.1 * i as f64 * (j + 1) as f64).sin());
/// let seqs = Sequences::from_stacked(y, vec![15, 15]).unwrap();
/// let x = initialise(Init::Isomap, &seqs, 2, &InitParams::default(), 0).unwrap();
/// let mean: f64 = x.column(0).mean();
/// assert!(mean.abs() < 1e-12);
/// ```
pub fn initialise(
    init: Init,
    seqs: &Sequences,
    q: usize,
    params: &InitParams,
    seed: u64,
) -> Result<DMatrix<f64>, InitError> {
    match init {
        Init::Lines => lines(seqs, q, &params.lines),
        Init::Random => random(seqs.n_points(), q, &params.random, seed),
        Init::Pca => ppca(seqs.y(), q, &params.ppca),
        Init::Isomap => isomap(seqs.y(), q, &params.isomap),
        Init::Lle => lle(seqs.y(), q, &params.lle),
        Init::Le => laplacian_eigenmaps(seqs.y(), q, &params.laplacian),
    }
}

/// Shift every column to zero mean and scale it to unit sample variance ($N - 1$). A column
/// whose standard deviation is below $10^{-12}$ times its largest absolute value (or exactly
/// zero) is constant: it is set to zero. With fewer than two rows only the centring applies.
///
/// # Example
/// ```
/// use latent_dmp::init::standardise;
/// use nalgebra::DMatrix;
/// let mut x = DMatrix::from_row_slice(3, 2, &[1.0, 5.0, 2.0, 5.0, 3.0, 5.0]);
/// standardise(&mut x);
/// assert_eq!(x.column(0).as_slice(), &[-1.0, 0.0, 1.0]);
/// assert_eq!(x.column(1).as_slice(), &[0.0, 0.0, 0.0]);
/// ```
pub fn standardise(x: &mut DMatrix<f64>) {
    let n = x.nrows();
    if n == 0 {
        return;
    }
    for mut col in x.column_iter_mut() {
        let scale = col.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mean = col.iter().sum::<f64>() / n as f64;
        col.iter_mut().for_each(|v| *v -= mean);
        if n < 2 {
            continue;
        }
        let var = col.iter().map(|v| v * v).sum::<f64>() / (n - 1) as f64;
        let sd = var.sqrt();
        if sd == 0.0 || sd <= 1e-12 * scale {
            col.fill(0.0);
        } else {
            col.iter_mut().for_each(|v| *v /= sd);
        }
    }
}

/// Flip the sign of each column so that its entry of largest absolute value (the first one
/// on ties) is positive: the deterministic sign of the spectral initialisations.
///
/// # Example
/// ```
/// use latent_dmp::init::fix_signs;
/// use nalgebra::DMatrix;
/// let mut x = DMatrix::from_row_slice(3, 1, &[0.5, -2.0, 1.0]);
/// fix_signs(&mut x);
/// assert_eq!(x.column(0).as_slice(), &[-0.5, 2.0, -1.0]);
/// ```
pub fn fix_signs(x: &mut DMatrix<f64>) {
    for mut col in x.column_iter_mut() {
        let mut best = 0.0f64;
        let mut sign = 1.0;
        for &v in col.iter() {
            if v.abs() > best {
                best = v.abs();
                sign = v.signum();
            }
        }
        if sign < 0.0 {
            col.iter_mut().for_each(|v| *v = -*v);
        }
    }
}

/// Typed error for the first non-finite entry of `y`.
pub(crate) fn check_finite(y: &DMatrix<f64>) -> Result<(), InitError> {
    match crate::linalg::find_non_finite(y) {
        Some((row, col)) => Err(InitError::NonFinite { row, col }),
        None => Ok(()),
    }
}

/// `1 ≤ q ≤ max`, else a typed error.
pub(crate) fn check_q(
    method: Init,
    q: usize,
    y: &DMatrix<f64>,
    max: usize,
) -> Result<(), InitError> {
    if q == 0 || q > max {
        return Err(InitError::LatentDimension {
            method,
            q,
            n: y.nrows(),
            d: y.ncols(),
            max,
        });
    }
    Ok(())
}

/// The `q` eigenvectors following the first `skip` ones (eigenvalues ascending, as returned by
/// [`crate::linalg::sym_eigen`]) as the columns of an $N \times q$ matrix.
pub(crate) fn bottom_vectors(u: &DMatrix<f64>, skip: usize, q: usize) -> DMatrix<f64> {
    u.columns(skip, q).into_owned()
}

/// Standardise, then fix the signs (the common ending of the spectral inits).
pub(crate) fn finish(mut x: DMatrix<f64>) -> DMatrix<f64> {
    standardise(&mut x);
    fix_signs(&mut x);
    x
}
