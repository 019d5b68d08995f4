//! Learning the weights from one demonstration.
//!
//! Given samples $z_k$ at times $t_k$ ($K \ge 4$, strictly increasing), with
//! $T^* = t_{K-1} - t_0$, $\tau^* = 1/T^*$, normalised times $u_k = (t_k - t_0)/T^*$ and phase
//! $\xi_k = e^{-\alpha_\xi u_k}$, the derivatives in normalised time $z' = \dot z/\tau^*$,
//! $z'' = \ddot z/\tau^{*2}$ come from a not-a-knot cubic spline ([`super::derivatives`]) or
//! from the caller. The target forcing term (the transformation system solved for $f$ with
//! $s^* = 1$) is
//!
//! $$F_{kj} = z''_{kj} - \alpha_v\big(\beta_v (g^*_j - z_{kj}) - z'_{kj}\big),$$
//!
//! and the weights of all $d$ dimensions solve one ridge problem with the shared regressors
//! $\Phi_{ki} = \varphi_i(\xi_k)$:
//!
//! $$W = (\Phi^\top\Phi + \lambda_{\text{eff}} I)^{-1} \Phi^\top F, \qquad
//!   \lambda_{\text{eff}} = \lambda\, \operatorname{tr}(\Phi^\top\Phi)/n,$$
//!
//! factorised once by [`crate::linalg::Cholesky`]. When the derivatives are estimated
//! ([`Dmp::learn`]) they are linear in the positions, $Z' = D_1 Z$, $Z'' = D_2 Z$ (banded
//! finite-difference or dense spline operators), so
//! $F = L Z - \alpha_v\beta_v \mathbf 1 g^{*\top}$ with $L = D_2 + \alpha_v D_1 + \alpha_v\beta_v I$
//! and, as $g^* = Z^\top e_{K-1}$, $W = P Z$ with one $n \times K$ operator $P$ that depends
//! only on the sample times and the parameters; it is built once (one solve with $K + 1$
//! right-hand sides) and cached ([`super::projection`]), so a learn costs one
//! $n \times K \times d$ product. The relative ridge ($\lambda = 10^{-9}$ by
//! default) keeps the weights bounded when a basis function sees few samples, and is
//! invariant to the number of samples and the phase scale.
//!
//! With [`Formulation::Hoffmann`] the target is $F_{kj}/K + (g^*_j - z^*_{0j})\xi_k$
//! ($K = \alpha_v\beta_v$, see [`super`]), so its weights are $W/K + c\,(g^* - z_0^*)^\top$
//! with $c = (\Phi^\top\Phi + \lambda_{\text{eff}} I)^{-1}\Phi^\top\xi$ (cached with $P$).
//!
//! # References
//! * S. Schaal, J. Peters, J. Nakanishi, A. Ijspeert, "Learning movement primitive libraries
//!   through imitation", ISRR 2003 (locally weighted / global regression of the weights).

use nalgebra::DMatrix;

use super::projection::{Projection, regression};
use super::{Basis, Dmp, DmpError, DmpParams, Formulation, Scaling, response::ResponseCache};
use crate::linalg::{self, Op};

/// Fewest samples a demonstration must have (the not-a-knot spline needs four).
pub const MIN_SAMPLES: usize = 4;

impl Dmp {
    /// Learn from positions (`K × d`, one row per sample) at `times` (length `K`); velocities
    /// and accelerations come from a not-a-knot cubic spline.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams};
    /// use nalgebra::DMatrix;
    /// let times: Vec<f64> = (0..20).map(|i| 0.1 * i as f64).collect();
    /// let demo = DMatrix::from_fn(20, 3, |k, j| (j as f64 + 1.0) * (k as f64 / 19.0).powi(2));
    /// let dmp = Dmp::learn(&DmpParams::default(), &times, &demo).unwrap();
    /// assert_eq!(dmp.dim(), 3);
    /// assert!((dmp.duration() - 1.9).abs() < 1e-12);
    /// assert!(dmp.degenerate_dims().is_empty());
    /// ```
    pub fn learn(
        params: &DmpParams,
        times: &[f64],
        positions: &DMatrix<f64>,
    ) -> Result<Self, DmpError> {
        let (t0, duration) = check_demo(params, times, positions)?;
        let u: Vec<f64> = times.iter().map(|t| (t - t0) / duration).collect();
        // W = P Z with P cached per (u, params); see `projection`.
        let proj = super::projection::get(params, &u)?;
        fit_projected(params, duration, positions, &proj)
    }

    /// Learn from `K` equally spaced samples spanning `duration`.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(8, 1, |k, _| (k as f64).sqrt());
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 2.0, &demo).unwrap();
    /// assert_eq!(dmp.tau(), 0.5);
    /// ```
    pub fn learn_uniform(
        params: &DmpParams,
        duration: f64,
        positions: &DMatrix<f64>,
    ) -> Result<Self, DmpError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(DmpError::InvalidModulation {
                what: "duration",
                value: duration,
                expected: "a finite duration > 0",
            });
        }
        let k = positions.nrows();
        let times: Vec<f64> = (0..k)
            .map(|i| {
                if i + 1 == k {
                    duration
                } else {
                    i as f64 * duration / (k.max(2) - 1) as f64
                }
            })
            .collect();
        Self::learn(params, &times, positions)
    }

    /// Learn from positions with given velocities and accelerations (same shape, caller's
    /// time unit).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams};
    /// use nalgebra::DMatrix;
    /// let times: Vec<f64> = (0..10).map(|i| i as f64 / 9.0).collect();
    /// let z = DMatrix::from_fn(10, 1, |k, _| times[k].powi(2));
    /// let v = DMatrix::from_fn(10, 1, |k, _| 2.0 * times[k]);
    /// let a = DMatrix::from_element(10, 1, 2.0);
    /// let dmp = Dmp::learn_with_derivatives(&DmpParams::default(), &times, &z, &v, &a).unwrap();
    /// assert!(dmp.demo_start_velocity()[0].abs() < 1e-15);
    /// ```
    pub fn learn_with_derivatives(
        params: &DmpParams,
        times: &[f64],
        positions: &DMatrix<f64>,
        velocities: &DMatrix<f64>,
        accelerations: &DMatrix<f64>,
    ) -> Result<Self, DmpError> {
        let (t0, duration) = check_demo(params, times, positions)?;
        for (what, m) in [("velocities", velocities), ("accelerations", accelerations)] {
            check_matrix(what, m, positions.nrows(), positions.ncols())?;
        }
        let u: Vec<f64> = times.iter().map(|t| (t - t0) / duration).collect();
        let dz = velocities * duration;
        let ddz = accelerations * (duration * duration);
        fit(params, &u, duration, positions, &dz, &ddz)
    }
}

fn check_matrix(
    what: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), DmpError> {
    if m.shape() != (rows, cols) {
        return Err(DmpError::ShapeMismatch {
            what,
            expected_rows: rows,
            expected_cols: cols,
            found_rows: m.nrows(),
            found_cols: m.ncols(),
        });
    }
    if !all_finite(m.as_slice())
        && let Some((row, col)) = linalg::find_non_finite(m)
    {
        return Err(DmpError::NonFinite { what, row, col });
    }
    Ok(())
}

/// Whether every entry is finite: a branch-free scan of the exponent bits (vectorisable;
/// the position of a failure is then found by [`linalg::find_non_finite`]).
fn all_finite(v: &[f64]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    let mut bad = [0u64; 4];
    let chunks = v.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for (b, x) in bad.iter_mut().zip(c) {
            *b |= u64::from(x.to_bits() & EXP == EXP);
        }
    }
    for x in tail {
        bad[0] |= u64::from(x.to_bits() & EXP == EXP);
    }
    bad == [0; 4]
}

/// Minimum and maximum of a non-empty slice of finite values (branch-free, four lanes).
fn min_max(v: &[f64]) -> (f64, f64) {
    let mut lo = [v[0]; 4];
    let mut hi = [v[0]; 4];
    let chunks = v.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for ((l, h), &x) in lo.iter_mut().zip(hi.iter_mut()).zip(c) {
            *l = if x < *l { x } else { *l };
            *h = if x > *h { x } else { *h };
        }
    }
    for &x in tail {
        lo[0] = if x < lo[0] { x } else { lo[0] };
        hi[0] = if x > hi[0] { x } else { hi[0] };
    }
    let lo = lo[0].min(lo[1]).min(lo[2].min(lo[3]));
    let hi = hi[0].max(hi[1]).max(hi[2].max(hi[3]));
    (lo, hi)
}

/// Validate parameters, times and positions; returns $(t_0, T^*)$.
fn check_demo(
    params: &DmpParams,
    times: &[f64],
    positions: &DMatrix<f64>,
) -> Result<(f64, f64), DmpError> {
    params.validate()?;
    let k = times.len();
    if k < MIN_SAMPLES {
        return Err(DmpError::TooFewSamples {
            found: k,
            min: MIN_SAMPLES,
        });
    }
    if positions.ncols() == 0 {
        return Err(DmpError::ShapeMismatch {
            what: "positions",
            expected_rows: k,
            expected_cols: 1,
            found_rows: positions.nrows(),
            found_cols: 0,
        });
    }
    check_matrix("positions", positions, k, positions.ncols())?;
    if let Some(row) = times.iter().position(|t| !t.is_finite()) {
        return Err(DmpError::NonFinite {
            what: "times",
            row,
            col: 0,
        });
    }
    for i in 1..k {
        if times[i] <= times[i - 1] {
            return Err(DmpError::NonMonotonicTimes {
                index: i,
                previous: times[i - 1],
                value: times[i],
            });
        }
    }
    let duration = times[k - 1] - times[0];
    if !(duration.is_finite() && duration > 0.0) {
        return Err(DmpError::InvalidModulation {
            what: "duration",
            value: duration,
            expected: "a finite demonstration duration > 0",
        });
    }
    Ok((times[0], duration))
}

/// The fit with linear derivative operators, $W = P Z$ and $v^*(0) = (e_0^\top D_1) Z$
/// ([`super::projection`]): one $n \times K \times d$ product.
fn fit_projected(
    params: &DmpParams,
    duration: f64,
    z: &DMatrix<f64>,
    proj: &Projection,
) -> Result<Dmp, DmpError> {
    let (k, d) = z.shape();
    let mut weights = DMatrix::zeros(proj.p.nrows(), d);
    linalg::gemm_into(&mut weights, false, 1.0, &proj.p, Op::N, z, Op::N);
    if params.formulation == Formulation::Hoffmann {
        // W_H = W / K + (A⁻¹ Φᵀ ξ)(g* − z0*)ᵀ (module docs of `super`).
        let kk = params.alpha_v * params.beta_v;
        for (j, col) in weights
            .as_mut_slice()
            .chunks_exact_mut(proj.p.nrows())
            .enumerate()
        {
            let gap = z[(k - 1, j)] - z[(0, j)];
            for (w, c) in col.iter_mut().zip(&proj.xi_fit) {
                *w = *w / kk + c * gap;
            }
        }
    }
    let (first, row) = (proj.v0_first, &proj.v0[..]);
    let start_velocity: Vec<f64> = z
        .as_slice()
        .chunks_exact(k)
        .map(|col| {
            col[first..first + row.len()]
                .iter()
                .zip(row)
                .map(|(x, w)| x * w)
                .sum()
        })
        .collect();
    finish(
        params,
        proj.basis.clone(),
        duration,
        z,
        weights,
        start_velocity,
    )
}

/// The shared ridge fit (inputs validated, derivatives in normalised time).
fn fit(
    params: &DmpParams,
    u: &[f64],
    duration: f64,
    z: &DMatrix<f64>,
    dz: &DMatrix<f64>,
    ddz: &DMatrix<f64>,
) -> Result<Dmp, DmpError> {
    let (k, d) = z.shape();
    let (a, b) = (params.alpha_v, params.beta_v);
    let basis = Basis::new(params);
    let (phi, chol) = regression(params, &basis, u)?;
    let goal: Vec<f64> = (0..d).map(|j| z[(k - 1, j)]).collect();
    // F = z'' - α(β(g* - z) - z'), column by column; Hoffmann: F / K + (g* - z0*) ξ.
    let mut target = ddz.clone();
    {
        let (zs, dzs) = (z.as_slice(), dz.as_slice());
        let hoffmann = params.formulation == Formulation::Hoffmann;
        let kk = a * b;
        for (j, col) in target.as_mut_slice().chunks_exact_mut(k).enumerate() {
            let (zc, dc) = (&zs[j * k..(j + 1) * k], &dzs[j * k..(j + 1) * k]);
            let g = goal[j];
            for i in 0..k {
                col[i] -= a * (b * (g - zc[i]) - dc[i]);
            }
            if hoffmann {
                let gap = g - zc[0];
                for i in 0..k {
                    col[i] = col[i] / kk + gap * super::phase(params.alpha_xi, u[i]);
                }
            }
        }
    }
    let mut weights = linalg::matmul(&phi, Op::T, &target, Op::N);
    chol.solve_in_place(&mut weights);
    let start_velocity = (0..d).map(|j| dz[(0, j)]).collect();
    finish(params, basis, duration, z, weights, start_velocity)
}

/// Degeneracy tests and assembly of the learned DMP.
fn finish(
    params: &DmpParams,
    basis: Basis,
    duration: f64,
    z: &DMatrix<f64>,
    weights: DMatrix<f64>,
    start_velocity: Vec<f64>,
) -> Result<Dmp, DmpError> {
    let (k, d) = z.shape();
    if !all_finite(weights.as_slice())
        && let Some((row, col)) = linalg::find_non_finite(&weights)
    {
        return Err(DmpError::NonFinite {
            what: "weights",
            row,
            col,
        });
    }
    let mut start = Vec::with_capacity(d);
    let mut goal = Vec::with_capacity(d);
    let mut range = Vec::with_capacity(d);
    let mut scaling = Vec::with_capacity(d);
    for col in z.as_slice().chunks_exact(k) {
        let (lo, hi) = min_max(col);
        let r = hi - lo;
        let (z0, g) = (col[0], col[k - 1]);
        let threshold = (params.degenerate_rel * r).max(params.degenerate_abs);
        let hoffmann = params.formulation == Formulation::Hoffmann;
        scaling.push(if !hoffmann && (g - z0).abs() <= threshold {
            match params.degenerate_scaling {
                super::DegenerateScaling::Translate => Scaling::Translate,
                super::DegenerateScaling::Range => Scaling::Range,
            }
        } else {
            Scaling::Gap
        });
        start.push(z0);
        goal.push(g);
        range.push(r);
    }

    Ok(Dmp {
        params: params.clone(),
        basis,
        weights,
        start,
        goal,
        range,
        scaling,
        start_velocity,
        tau: 1.0 / duration,
        cache: ResponseCache::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn scans_agree_with_the_plain_folds() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for len in 1..=13 {
            let v: Vec<f64> = (0..len).map(|_| rng.random_range(-10.0..10.0)).collect();
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(min_max(&v), (lo, hi), "len {len}");
            assert!(all_finite(&v));
            for i in 0..len {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut w = v.clone();
                    w[i] = bad;
                    assert!(!all_finite(&w), "len {len}, index {i}, {bad}");
                }
            }
        }
        assert!(all_finite(&[]));
        assert!(all_finite(&[f64::MAX, f64::MIN_POSITIVE, 5e-324, -0.0]));
    }
}
