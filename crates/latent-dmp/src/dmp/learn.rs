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
//! and $W = (A^{-1}\Phi^\top L) Z - \alpha_v\beta_v (A^{-1}\Phi^\top\mathbf 1) g^{*\top}$: the
//! solve has $K + 1$ right-hand sides and the cost in $d$ is one $n \times K \times d$ product. The relative ridge ($\lambda = 10^{-9}$ by
//! default) keeps the weights bounded when a basis function sees few samples, and is
//! invariant to the number of samples and the phase scale.
//!
//! # References
//! * S. Schaal, J. Peters, J. Nakanishi, A. Ijspeert, "Learning movement primitive libraries
//!   through imitation", ISRR 2003 (locally weighted / global regression of the weights).

use nalgebra::DMatrix;

use super::{Basis, Dmp, DmpError, DmpParams, Scaling, response::ResponseCache};
use crate::linalg::{self, Cholesky, Op};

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
        let k = u.len();
        // The derivative estimates are linear in the positions: Z' = D1 Z, Z'' = D2 Z.
        let (d1, d2) = match params.derivatives {
            super::Derivatives::Spline => super::spline_derivatives(&u, &DMatrix::identity(k, k)),
            super::Derivatives::FiniteDifference { points } => {
                super::derivatives::finite_difference_operators(&u, points)
            }
        };
        fit_linear(params, &u, duration, positions, &d1, &d2)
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
    if let Some((row, col)) = linalg::find_non_finite(m) {
        return Err(DmpError::NonFinite { what, row, col });
    }
    Ok(())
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

/// Regressors $\Phi$ (`K × n`) and the Cholesky factor of $\Phi^\top\Phi + \lambda_{\text{eff}} I$.
fn regression(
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

/// The ridge fit with linear derivative operators: with
/// $L = D_2 + \alpha_v D_1 + \alpha_v\beta_v I$ the targets are
/// $F = L Z - \alpha_v\beta_v \mathbf 1 g^{*\top}$, so
/// $W = (A^{-1}\Phi^\top L) Z - \alpha_v\beta_v (A^{-1}\Phi^\top \mathbf 1) g^{*\top}$:
/// one solve with $K + 1$ right-hand sides and one product, whatever $d$.
fn fit_linear(
    params: &DmpParams,
    u: &[f64],
    duration: f64,
    z: &DMatrix<f64>,
    d1: &DMatrix<f64>,
    d2: &DMatrix<f64>,
) -> Result<Dmp, DmpError> {
    let (k, d) = z.shape();
    let (a, b) = (params.alpha_v, params.beta_v);
    let basis = Basis::new(params);
    let (phi, chol) = regression(params, &basis, u)?;
    let mut l = d2 + d1 * a;
    for i in 0..k {
        l[(i, i)] += a * b;
    }
    // [Φᵀ L | Φᵀ 1], then A⁻¹ of both.
    let mut rhs = DMatrix::zeros(params.n_basis, k + 1);
    let pl = linalg::matmul(&phi, Op::T, &l, Op::N);
    rhs.columns_mut(0, k).copy_from(&pl);
    for c in 0..params.n_basis {
        rhs[(c, k)] = phi.column(c).sum();
    }
    chol.solve_in_place(&mut rhs);
    let m = rhs.columns(0, k).into_owned();
    let mut weights = linalg::matmul(&m, Op::N, z, Op::N);
    let goal: Vec<f64> = (0..d).map(|j| z[(k - 1, j)]).collect();
    for (j, col) in weights
        .as_mut_slice()
        .chunks_exact_mut(params.n_basis)
        .enumerate()
    {
        let ab_g = a * b * goal[j];
        for (c, w) in col.iter_mut().enumerate() {
            *w -= ab_g * rhs[(c, k)];
        }
    }
    let start_velocity: Vec<f64> = (0..d)
        .map(|j| (0..k).map(|q| d1[(0, q)] * z[(q, j)]).sum())
        .collect();
    finish(params, basis, duration, z, weights, start_velocity)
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
    // F = z'' - α(β(g* - z) - z'), column by column.
    let mut target = ddz.clone();
    {
        let (zs, dzs) = (z.as_slice(), dz.as_slice());
        for (j, col) in target.as_mut_slice().chunks_exact_mut(k).enumerate() {
            let (zc, dc) = (&zs[j * k..(j + 1) * k], &dzs[j * k..(j + 1) * k]);
            let g = goal[j];
            for i in 0..k {
                col[i] -= a * (b * (g - zc[i]) - dc[i]);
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
    if let Some((row, col)) = linalg::find_non_finite(&weights) {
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
        let (lo, hi) = col
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            });
        let r = hi - lo;
        let (z0, g) = (col[0], col[k - 1]);
        let threshold = (params.degenerate_rel * r).max(params.degenerate_abs);
        scaling.push(if (g - z0).abs() <= threshold {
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
