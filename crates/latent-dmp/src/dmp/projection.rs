//! The weight fit of [`Dmp::learn`] as one cached linear projection of the positions.
//!
//! With estimated derivatives $Z' = D_1 Z$, $Z'' = D_2 Z$ ([`super::derivatives`]) the
//! target forcing term is $F = L Z - \alpha_v\beta_v \mathbf 1 g^{*\top}$ with
//! $L = D_2 + \alpha_v D_1 + \alpha_v\beta_v I$, and the demonstrated goal is the last
//! sample, $g^{*\top} = e_{K-1}^\top Z$. The ridge solution ([`super::learn`]) is therefore
//! linear in the positions,
//!
//! $$W = P Z, \qquad P = A^{-1}\Phi^\top L - \alpha_v\beta_v\, (A^{-1}\Phi^\top \mathbf 1)\,
//!   e_{K-1}^\top, \qquad A = \Phi^\top\Phi + \lambda_{\text{eff}} I,$$
//!
//! an $n \times K$ matrix (the goal term only changes its last column), and the demonstrated
//! start velocity is $v^*(0) = (e_0^\top D_1) Z$. Both operators depend only on the
//! normalised sample times $u_k = (t_k - t_0)/T^*$ and on the parameters `n_basis`,
//! `alpha_v`, `beta_v`, `alpha_xi`, `width_overlap`, `ridge` and `derivatives` — not on the
//! positions, the dimension $d$ or the time offset and duration. Building them (the $K n$
//! basis evaluations, $A$ and its Cholesky factorisation, the solve with $K + 1$ right-hand
//! sides) costs far more than applying them (one $n \times K \times d$ product), so they are
//! kept in a process-wide cache:
//!
//! * **Key**: the exact bit patterns of all $u_k$ and of the parameters above. Two keys
//!   match only if every input of the build is bit-identical, so a cached operator is the
//!   one the build would return: results do not depend on the cache state, the call order
//!   or the thread (tested).
//! * **Size**: at most [`CACHE_ENTRIES`] operators; the least recently used one is evicted.
//!   [`Dmp::clear_learn_cache`] empties it.
//! * **Threads**: a [`Mutex`] guards only the lookup and the insertion; operators are
//!   shared as [`Arc`]s and never mutated, builds run outside the lock (two threads
//!   missing at once both build the same operator; one copy is kept).
//!
//! [`Dmp::learn_with_derivatives`] (caller-given derivatives) does not use the cache.
//!
//! # References
//! * A. E. Hoerl, R. W. Kennard, "Ridge regression: biased estimation for nonorthogonal
//!   problems", Technometrics 12, 1970 (the ridge estimator as a linear smoother).
//! * S. Schaal, J. Peters, J. Nakanishi, A. Ijspeert, "Learning movement primitive libraries
//!   through imitation", ISRR 2003.

use std::sync::{Arc, Mutex, MutexGuard};

use nalgebra::DMatrix;

use super::{Basis, Derivatives, Dmp, DmpError, DmpParams};
use crate::linalg::{self, Cholesky, Op};

/// Most projection operators kept in the process-wide learn cache.
pub const CACHE_ENTRIES: usize = 8;

/// Everything the operators depend on, as exact bit patterns.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Key {
    n_basis: usize,
    /// `alpha_v, beta_v, alpha_xi, width_overlap, ridge`.
    scalars: [u64; 5],
    derivatives: Derivatives,
    u: Vec<u64>,
}

impl Key {
    fn new(params: &DmpParams, u: &[f64]) -> Self {
        Self {
            n_basis: params.n_basis,
            scalars: [
                params.alpha_v.to_bits(),
                params.beta_v.to_bits(),
                params.alpha_xi.to_bits(),
                params.width_overlap.to_bits(),
                params.ridge.to_bits(),
            ],
            derivatives: params.derivatives,
            u: u.iter().map(|x| x.to_bits()).collect(),
        }
    }

    /// Same as `*self == Key::new(params, u)`, without building the key.
    fn matches(&self, params: &DmpParams, u: &[f64]) -> bool {
        self.n_basis == params.n_basis
            && self.scalars
                == [
                    params.alpha_v.to_bits(),
                    params.beta_v.to_bits(),
                    params.alpha_xi.to_bits(),
                    params.width_overlap.to_bits(),
                    params.ridge.to_bits(),
                ]
            && self.derivatives == params.derivatives
            && self.u.len() == u.len()
            && self.u.iter().zip(u).all(|(a, b)| *a == b.to_bits())
    }
}

/// The linear operators of the weight fit for one set of sample times and parameters.
#[derive(Debug)]
pub(crate) struct Projection {
    key: Key,
    /// The basis of the parameters.
    pub(crate) basis: Basis,
    /// $P$ (`n × K`): $W = P Z$.
    pub(crate) p: DMatrix<f64>,
    /// Index of the first non-zero of $e_0^\top D_1$.
    pub(crate) v0_first: usize,
    /// The non-zeros of $e_0^\top D_1$ from `v0_first` on.
    pub(crate) v0: Vec<f64>,
    /// $c = A^{-1}\Phi^\top\xi$ (length `n`): the fit of the phase itself, the extra
    /// term of the Hoffmann weights ([`super::learn`]).
    pub(crate) xi_fit: Vec<f64>,
}

/// Process-wide cache, most recently used last.
static CACHE: Mutex<Vec<Arc<Projection>>> = Mutex::new(Vec::new());

/// The cache contents are immutable `Arc`s, so a panic in another thread while it held the
/// lock cannot have left them inconsistent: recover from poisoning.
fn lock() -> MutexGuard<'static, Vec<Arc<Projection>>> {
    CACHE.lock().unwrap_or_else(|e| e.into_inner())
}

/// The operators for `(params, u)` (validated inputs), from the cache or built and cached.
pub(crate) fn get(params: &DmpParams, u: &[f64]) -> Result<Arc<Projection>, DmpError> {
    {
        let mut v = lock();
        if let Some(i) = v.iter().position(|e| e.key.matches(params, u)) {
            let e = v.remove(i);
            v.push(e.clone());
            return Ok(e);
        }
    }
    let built = Arc::new(build(params, u)?);
    let mut v = lock();
    if let Some(e) = v.iter().find(|e| e.key == built.key) {
        return Ok(e.clone());
    }
    if v.len() >= CACHE_ENTRIES {
        v.remove(0);
    }
    v.push(built.clone());
    Ok(built)
}

/// Number of operators currently cached.
pub(crate) fn cached_entries() -> usize {
    lock().len()
}

/// Build the operators (no cache).
pub(crate) fn build(params: &DmpParams, u: &[f64]) -> Result<Projection, DmpError> {
    let k = u.len();
    let (a, b) = (params.alpha_v, params.beta_v);
    let (d1, d2) = super::derivative_operators(u, params.derivatives);
    let basis = Basis::new(params);
    let (phi, chol) = regression(params, &basis, u)?;
    let mut l = d2 + &d1 * a;
    for i in 0..k {
        l[(i, i)] += a * b;
    }
    // [Φᵀ L | Φᵀ 1], then A⁻¹ of both.
    let n = params.n_basis;
    let mut rhs = DMatrix::zeros(n, k + 1);
    let pl = linalg::matmul(&phi, Op::T, &l, Op::N);
    rhs.columns_mut(0, k).copy_from(&pl);
    for c in 0..n {
        rhs[(c, k)] = phi.column(c).sum();
    }
    chol.solve_in_place(&mut rhs);
    let mut p = rhs.columns(0, k).into_owned();
    for c in 0..n {
        p[(c, k - 1)] -= a * b * rhs[(c, k)];
    }
    // Solved on its own (not as a further column of `rhs`), so that P does not depend on it.
    let mut xi_rhs = DMatrix::zeros(n, 1);
    for (i, &ui) in u.iter().enumerate() {
        let xi = super::phase(params.alpha_xi, ui);
        for c in 0..n {
            xi_rhs[(c, 0)] += phi[(i, c)] * xi;
        }
    }
    chol.solve_in_place(&mut xi_rhs);
    let xi_fit = xi_rhs.as_slice().to_vec();
    let row: Vec<f64> = (0..k).map(|q| d1[(0, q)]).collect();
    let v0_first = row.iter().position(|&x| x != 0.0).unwrap_or(k);
    let v0_last = row.iter().rposition(|&x| x != 0.0).map_or(k, |i| i + 1);
    let v0 = row[v0_first..v0_last.max(v0_first)].to_vec();
    Ok(Projection {
        key: Key::new(params, u),
        basis,
        p,
        v0_first,
        v0,
        xi_fit,
    })
}

/// Regressors $\Phi$ (`K × n`) and the Cholesky factor of $\Phi^\top\Phi + \lambda_{\text{eff}} I$.
pub(crate) fn regression(
    params: &DmpParams,
    basis: &Basis,
    u: &[f64],
) -> Result<(DMatrix<f64>, Cholesky), DmpError> {
    let n = params.n_basis;
    let mut phi = DMatrix::zeros(u.len(), n);
    let mut row = vec![0.0; n];
    for (i, &ui) in u.iter().enumerate() {
        basis.regressors(super::phase(params.alpha_xi, ui), &mut row);
        for (c, &r) in row.iter().enumerate() {
            phi[(i, c)] = r;
        }
    }
    let mut gram = linalg::matmul(&phi, Op::T, &phi, Op::N);
    let trace: f64 = (0..n).map(|i| gram[(i, i)]).sum();
    let lambda = params.ridge * trace / n as f64;
    for i in 0..n {
        gram[(i, i)] += lambda;
    }
    Ok((phi, Cholesky::new(&gram)?))
}

impl Dmp {
    /// Empty the process-wide cache of learn operators (see [`self`](mod@self)); the
    /// next [`Dmp::learn`] rebuilds them. Learned weights do not depend on the cache.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(10, 2, |k, j| (k * (j + 1)) as f64);
    /// let warm = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// Dmp::clear_learn_cache();
    /// let cold = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// assert_eq!(warm.weights(), cold.weights());
    /// ```
    pub fn clear_learn_cache() {
        lock().clear();
    }

    /// Number of learn operators currently in the process-wide cache (at most
    /// [`CACHE_ENTRIES`]).
    pub fn learn_cache_len() -> usize {
        cached_entries()
    }
}

#[cfg(test)]
mod tests {
    //! The cache is process-wide and other tests learn concurrently, so every assertion here
    //! holds whatever the cache contains.
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn times(seed: u64, k: usize) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut t = vec![0.0];
        for _ in 1..k {
            let last = t[t.len() - 1];
            t.push(last + rng.random_range(0.5..1.5));
        }
        let end = t[k - 1];
        t.iter().map(|x| x / end).collect()
    }

    fn demo(seed: u64, u: &[f64], d: usize) -> DMatrix<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let c: Vec<(f64, f64, f64)> = (0..d)
            .map(|_| {
                (
                    rng.random_range(-1.0..1.0),
                    rng.random_range(0.3..2.0),
                    rng.random_range(-0.5..0.5),
                )
            })
            .collect();
        DMatrix::from_fn(u.len(), d, |k, j| {
            let s = u[k];
            let (z0, gap, a) = c[j];
            z0 + gap * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
                + a * 64.0 * (s * (1.0 - s)).powi(3)
        })
    }

    /// Variants that differ from the first in one key component each (by one ulp for the
    /// floating-point ones, except the ridge: one ulp of a 1e-9 ridge is lost in rounding).
    fn variants() -> Vec<(DmpParams, Vec<f64>)> {
        let p = DmpParams::default();
        let u: Vec<f64> = (0..33).map(|i| i as f64 / 32.0).collect();
        let mut u_ulp = u.clone();
        u_ulp[16] = f64::from_bits(u_ulp[16].to_bits() + 1);
        let up = |x: f64| f64::from_bits(x.to_bits() + 1);
        vec![
            (p.clone(), u.clone()),
            (p.clone(), u_ulp),
            (p.clone(), times(3, 33)),
            (p.clone(), times(4, 20)),
            (
                DmpParams {
                    ridge: 1.5 * p.ridge,
                    ..p.clone()
                },
                u.clone(),
            ),
            (
                DmpParams {
                    alpha_v: up(p.alpha_v),
                    ..p.clone()
                },
                u.clone(),
            ),
            (
                DmpParams {
                    beta_v: up(p.beta_v),
                    ..p.clone()
                },
                u.clone(),
            ),
            (
                DmpParams {
                    alpha_xi: up(p.alpha_xi),
                    ..p.clone()
                },
                u.clone(),
            ),
            (
                DmpParams {
                    width_overlap: up(p.width_overlap),
                    ..p.clone()
                },
                u.clone(),
            ),
            (
                DmpParams {
                    n_basis: 21,
                    ..p.clone()
                },
                u.clone(),
            ),
            (
                DmpParams {
                    derivatives: Derivatives::Spline,
                    ..p.clone()
                },
                u.clone(),
            ),
            (
                DmpParams {
                    derivatives: Derivatives::FiniteDifference { points: 5 },
                    ..p.clone()
                },
                u.clone(),
            ),
        ]
    }

    fn same_bits(a: &DMatrix<f64>, b: &DMatrix<f64>) -> bool {
        a.shape() == b.shape()
            && a.iter()
                .zip(b.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits())
    }

    #[test]
    fn cached_operators_are_the_built_ones() {
        let v = variants();
        // Interleave lookups so that near-identical keys meet a warm cache.
        for round in 0..3 {
            for (i, (p, u)) in v.iter().enumerate() {
                let got = get(p, u).unwrap();
                let fresh = build(p, u).unwrap();
                assert!(same_bits(&got.p, &fresh.p), "round {round}, variant {i}");
                assert_eq!(got.v0_first, fresh.v0_first);
                assert_eq!(got.v0, fresh.v0);
                assert_eq!(got.basis, fresh.basis);
            }
        }
        // Distinct keys give distinct operators.
        let p0 = build(&v[0].0, &v[0].1).unwrap().p;
        for (i, (p, u)) in v.iter().enumerate().skip(1) {
            let q = build(p, u).unwrap().p;
            assert!(!same_bits(&p0, &q), "variant {i} equals variant 0");
        }
        assert!(Dmp::learn_cache_len() <= CACHE_ENTRIES);
    }

    #[test]
    fn learn_is_independent_of_the_cache_state_and_thread() {
        let v = variants();
        let reference: Vec<DMatrix<f64>> = v
            .iter()
            .map(|(p, u)| {
                Dmp::clear_learn_cache();
                Dmp::learn(p, u, &demo(7, u, 5)).unwrap().weights().clone()
            })
            .collect();
        let check = |order: Vec<usize>| {
            for i in order {
                let (p, u) = &v[i];
                let w = Dmp::learn(p, u, &demo(7, u, 5)).unwrap();
                assert!(same_bits(w.weights(), &reference[i]), "variant {i}");
            }
        };
        check((0..v.len()).rev().collect());
        std::thread::scope(|s| {
            for t in 0..4 {
                let n = v.len();
                let check = &check;
                s.spawn(move || check((0..3 * n).map(|i| (i * (t + 1)) % n).collect()));
            }
        });
    }

    #[test]
    fn projected_learn_equals_the_fit_from_explicit_derivatives() {
        // W = P Z against the direct ridge solve with the same derivative estimates.
        for (seed, der) in [
            (1, Derivatives::default()),
            (2, Derivatives::Spline),
            (3, Derivatives::FiniteDifference { points: 4 }),
            (4, Derivatives::CentralDifference),
            (5, Derivatives::RepeatedGradient),
            (
                6,
                Derivatives::SavitzkyGolay {
                    window: 7,
                    order: 3,
                },
            ),
        ] {
            let p = DmpParams {
                derivatives: der,
                ..DmpParams::default()
            };
            let u = times(seed, 33);
            let t: Vec<f64> = u.iter().map(|x| 0.5 + 3.0 * x).collect();
            let z = demo(seed, &u, 9);
            let (dz, ddz) = match der {
                Derivatives::Spline => crate::dmp::spline_derivatives(&u, &z),
                Derivatives::FiniteDifference { points } => {
                    crate::dmp::finite_difference_derivatives(&u, &z, points)
                }
                other => {
                    let (d1, d2) = crate::dmp::derivative_operators(&u, other);
                    (&d1 * &z, &d2 * &z)
                }
            };
            let a = Dmp::learn(&p, &t, &z).unwrap();
            let b = Dmp::learn_with_derivatives(&p, &t, &z, &(dz / 3.0), &(ddz / 9.0)).unwrap();
            let scale = b.weights().amax();
            let err = (a.weights() - b.weights()).amax() / scale;
            assert!(err < 1e-10, "{der:?}: relative weight difference {err:e}");
            for (x, y) in a.start_velocity.iter().zip(&b.start_velocity) {
                assert!((x - y).abs() <= 1e-10 * (1.0 + y.abs()), "{x} vs {y}");
            }
            assert_eq!(a.basis(), b.basis());
        }
    }
}
