//! Random initialisation: independent standard normal latent coordinates.
//!
//! $x_{ij} \sim \mathcal N(0, 1)$ i.i.d., drawn from `ChaCha8Rng::seed_from_u64(seed)` in
//! row-major order (point 0 dimensions $1..q$, then point 1, …), so a seed fixes the result
//! on every platform and thread count. By default the columns are then standardised (zero
//! sample mean, unit sample variance, as GPy's `init='random'` and as every other init here);
//! [`RandomParams::standardise`] `= false` keeps the raw draws, the paper's literal "all points
//! are distributed as $N(0,1)$".
//!
//! # Example
//! ```
//! use latent_dmp::init::{random, RandomParams};
//! let a = random(50, 2, &RandomParams::default(), 42).unwrap();
//! let b = random(50, 2, &RandomParams::default(), 42).unwrap();
//! assert_eq!(a, b);
//! assert!(a.column(1).mean().abs() < 1e-12);
//! ```
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, Humanoids 2009, §IV ("In the random initialisation all points
//!   are distributed as $N(0,1)$").

use super::{Init, InitError, standardise};
use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Parameters of the random initialisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct RandomParams {
    /// Standardise the columns after drawing. Default `true`.
    pub standardise: bool,
}

impl Default for RandomParams {
    fn default() -> Self {
        Self { standardise: true }
    }
}

/// $n \times q$ standard normal latent points from `seed`.
///
/// Errors: $q = 0$ or $n = 0$.
pub fn random(
    n: usize,
    q: usize,
    params: &RandomParams,
    seed: u64,
) -> Result<DMatrix<f64>, InitError> {
    if q == 0 || n == 0 {
        return Err(InitError::LatentDimension {
            method: Init::Random,
            q,
            n,
            d: 0,
            max: usize::MAX,
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = DMatrix::zeros(n, q);
    for i in 0..n {
        for j in 0..q {
            x[(i, j)] = StandardNormal.sample(&mut rng);
        }
    }
    if params.standardise {
        standardise(&mut x);
    }
    Ok(x)
}
