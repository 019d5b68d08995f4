//! Velocities and accelerations of a demonstration: not-a-knot cubic spline, finite
//! differences, second-order central differences and Savitzky–Golay smoothing differentiators.
//!
//! Every estimator is linear in the samples, $Y' = D_1 Y$, $Y'' = D_2 Y$, with `K × K`
//! operators that depend only on the abscissae ([`derivative_operators`]); the DMP's weight fit
//! uses those operators directly ([`super::projection`]). The estimators:
//!
//! * **Central differences** ([`Derivatives::CentralDifference`](super::Derivatives)): the
//!   three-point centred stencils inside, $y'_k pprox (y_{k+1} - y_{k-1})/(2\Delta)$,
//!   $y''_k pprox (y_{k+1} - 2y_k + y_{k-1})/\Delta^2$ on a uniform grid (Fornberg weights on
//!   non-uniform ones), and second-order one-sided stencils at the ends (three points for
//!   $y'$, four for $y''$). Second order everywhere; the smallest noise gain of the
//!   stencils here: a sample-to-sample wiggle of amplitude $\epsilon$ gives
//!   $|y''| \le 4\epsilon/\Delta^2$.
//! * **Repeated gradient** ([`Derivatives::RepeatedGradient`](super::Derivatives)): $D_1$ as
//!   above (NumPy's `gradient(y, edge_order=2)`) and $D_2 = D_1 D_1$, what DMP libraries that
//!   call `np.gradient` twice compute (movement_primitives, pydmps). Its second derivative
//!   spans five samples and is blind to the highest frequency ($(-1)^k$ has $D_1 y = 0$
//!   inside).
//! * **Finite differences on `p` points** ([`finite_difference_derivatives`]): Fornberg
//!   weights, centred where possible; order $p-1$ / $p-2$, and a noise gain that grows with
//!   $p$ (for $p = 7$, $|y''| \le 7.6\,\epsilon/\Delta^2$ inside and far more in the
//!   one-sided end rows).
//! * **Savitzky–Golay** ([`Derivatives::SavitzkyGolay`](super::Derivatives)): the derivatives
//!   at $u_k$ of the least-squares polynomial of degree `order` through the `window` samples
//!   centred on $k$ (shifted at the ends). A smoothing differentiator: exact for polynomials
//!   of degree $\le$ `order`, it attenuates wiggles shorter than the window.
//! * **Not-a-knot cubic spline** ([`spline_derivatives`]), described next.
//!
//! ## Not-a-knot spline
//!
//! The samples $(u_k, y_k)$, $k = 0, \dots, K-1$ ($K \ge 4$, strictly increasing, possibly
//! non-uniform $u_k$) are interpolated per column by the $C^2$ cubic spline whose third
//! derivative is also continuous at $u_1$ and $u_{K-2}$ (MATLAB's `spline`, SciPy's
//! `CubicSpline(bc_type="not-a-knot")`). With $\Delta_k = u_{k+1} - u_k$ and
//! $\delta_k = (y_{k+1} - y_k)/\Delta_k$, the knot slopes $s_k$ solve the tridiagonal system
//!
//! $$\Delta_k s_{k-1} + 2(\Delta_{k-1} + \Delta_k) s_k + \Delta_{k-1} s_{k+1}
//!   = 3(\Delta_k \delta_{k-1} + \Delta_{k-1} \delta_k), \quad 0 < k < K-1,$$
//!
//! closed by $\Delta_1 s_0 + (u_2 - u_0) s_1 = ((\Delta_0 + 2(u_2-u_0))\Delta_1\delta_0 +
//! \Delta_0^2 \delta_1)/(u_2 - u_0)$ and its mirror image at the end. The second derivative at
//! a knot is that of the Hermite cubic on the interval to its right,
//! $y''_k = (6\delta_k - 4 s_k - 2 s_{k+1})/\Delta_k$ (the last from the left,
//! $(-6\delta + 2 s_{K-2} + 4 s_{K-1})/\Delta_{K-2}$). Slopes are $O(\Delta^3)$-accurate and
//! second derivatives $O(\Delta^2)$ for smooth data; the system is factorised once and
//! serves every column.
//!
//! # References
//! * C. de Boor, *A Practical Guide to Splines*, Springer 1978, ch. IV (not-a-knot condition).
//! * B. Fornberg, "Generation of finite difference formulas on arbitrarily spaced grids",
//!   Math. Comp. 51, 1988.
//! * A. Savitzky, M. J. E. Golay, "Smoothing and differentiation of data by simplified least
//!   squares procedures", Anal. Chem. 36, 1964.

use nalgebra::DMatrix;

use super::Derivatives;

/// First and second derivatives at the knots of the not-a-knot cubic spline through the
/// columns of `y` (`K × d`) at the strictly increasing abscissae `u` (`K ≥ 4`, unchecked
/// here: [`Dmp::learn`](super::Dmp::learn) validates its inputs).
///
/// # Example
/// ```
/// use latent_dmp::dmp::spline_derivatives;
/// use nalgebra::DMatrix;
/// // A cubic is reproduced exactly.
/// let u: [f64; 5] = [0.0, 0.3, 0.5, 0.9, 1.0];
/// let y = DMatrix::from_fn(5, 1, |k, _| u[k].powi(3));
/// let (dy, ddy) = spline_derivatives(&u, &y);
/// for k in 0..5 {
///     assert!((dy[(k, 0)] - 3.0 * u[k] * u[k]).abs() < 1e-12);
///     assert!((ddy[(k, 0)] - 6.0 * u[k]).abs() < 1e-11);
/// }
/// ```
pub fn spline_derivatives(u: &[f64], y: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let k = u.len();
    let d = y.ncols();
    let mut dy = DMatrix::zeros(k, d);
    let mut ddy = DMatrix::zeros(k, d);
    if k < 4 || y.nrows() != k {
        return (dy, ddy);
    }
    let dx: Vec<f64> = (0..k - 1).map(|i| u[i + 1] - u[i]).collect();
    // Tridiagonal system: sub[i] s_{i-1} + diag[i] s_i + sup[i] s_{i+1} = rhs[i].
    let mut sub = vec![0.0; k];
    let mut diag = vec![0.0; k];
    let mut sup = vec![0.0; k];
    let d0 = u[2] - u[0];
    let d1 = u[k - 1] - u[k - 3];
    diag[0] = dx[1];
    sup[0] = d0;
    for i in 1..k - 1 {
        sub[i] = dx[i];
        diag[i] = 2.0 * (dx[i - 1] + dx[i]);
        sup[i] = dx[i - 1];
    }
    sub[k - 1] = d1;
    diag[k - 1] = dx[k - 3];
    // Thomas factorisation (shared by all columns).
    let mut cp = vec![0.0; k];
    let mut denom = vec![0.0; k];
    denom[0] = diag[0];
    cp[0] = sup[0] / denom[0];
    for i in 1..k {
        denom[i] = diag[i] - sub[i] * cp[i - 1];
        cp[i] = sup[i] / denom[i];
    }
    let mut slope = vec![0.0; k - 1];
    let mut rhs = vec![0.0; k];
    for j in 0..d {
        let col = y.column(j);
        for i in 0..k - 1 {
            slope[i] = (col[i + 1] - col[i]) / dx[i];
        }
        rhs[0] = ((dx[0] + 2.0 * d0) * dx[1] * slope[0] + dx[0] * dx[0] * slope[1]) / d0;
        for i in 1..k - 1 {
            rhs[i] = 3.0 * (dx[i] * slope[i - 1] + dx[i - 1] * slope[i]);
        }
        rhs[k - 1] = (dx[k - 2] * dx[k - 2] * slope[k - 3]
            + (2.0 * d1 + dx[k - 2]) * dx[k - 3] * slope[k - 2])
            / d1;
        // Forward sweep then back substitution.
        rhs[0] /= denom[0];
        for i in 1..k {
            rhs[i] = (rhs[i] - sub[i] * rhs[i - 1]) / denom[i];
        }
        for i in (0..k - 1).rev() {
            rhs[i] -= cp[i] * rhs[i + 1];
        }
        let s = &rhs;
        let mut dcol = dy.column_mut(j);
        for i in 0..k {
            dcol[i] = s[i];
        }
        let mut acol = ddy.column_mut(j);
        for i in 0..k - 1 {
            acol[i] = (6.0 * slope[i] - 4.0 * s[i] - 2.0 * s[i + 1]) / dx[i];
        }
        acol[k - 1] = (-6.0 * slope[k - 2] + 2.0 * s[k - 2] + 4.0 * s[k - 1]) / dx[k - 2];
    }
    (dy, ddy)
}

/// Fornberg's weights for the derivatives of order 0..=`order` at `x0` from the values at
/// the nodes `x`: `w[k][i]` multiplies $y(x_i)$ in the $k$-th derivative.
pub(crate) fn fornberg_weights(x0: f64, x: &[f64], order: usize, w: &mut [Vec<f64>]) {
    let n = x.len();
    for row in w.iter_mut() {
        row.iter_mut().for_each(|v| *v = 0.0);
    }
    let mut c1 = 1.0;
    let mut c4 = x[0] - x0;
    w[0][0] = 1.0;
    for i in 1..n {
        let mn = i.min(order);
        let mut c2 = 1.0;
        let c5 = c4;
        c4 = x[i] - x0;
        for j in 0..i {
            let c3 = x[i] - x[j];
            c2 *= c3;
            if j == i - 1 {
                for k in (1..=mn).rev() {
                    w[k][i] = c1 * (k as f64 * w[k - 1][i - 1] - c5 * w[k][i - 1]) / c2;
                }
                w[0][i] = -c1 * c5 * w[0][i - 1] / c2;
            }
            for k in (1..=mn).rev() {
                w[k][j] = (c4 * w[k][j] - k as f64 * w[k - 1][j]) / c3;
            }
            w[0][j] *= c4 / c3;
        }
        c1 = c2;
    }
}

/// First and second derivatives at the samples by finite differences on `points`
/// consecutive samples (centred where possible, one-sided at the ends), with Fornberg's
/// weights for arbitrary spacing. For smooth data the error is $O(\Delta^{p-1})$ for the
/// first and $O(\Delta^{p-2})$ for the second derivative ($p$ = `points`, at least 3,
/// capped at the number of samples).
///
/// # Example
/// ```
/// use latent_dmp::dmp::finite_difference_derivatives;
/// use nalgebra::DMatrix;
/// // A polynomial of degree < points is differentiated exactly, also on a non-uniform grid.
/// let u: [f64; 9] = [0.0, 0.1, 0.25, 0.3, 0.5, 0.65, 0.8, 0.9, 1.0];
/// let y = DMatrix::from_fn(9, 1, |k, _| u[k].powi(5) - u[k]);
/// let (dy, ddy) = finite_difference_derivatives(&u, &y, 7);
/// for k in 0..9 {
///     assert!((dy[(k, 0)] - (5.0 * u[k].powi(4) - 1.0)).abs() < 1e-9);
///     assert!((ddy[(k, 0)] - 20.0 * u[k].powi(3)).abs() < 1e-7);
/// }
/// ```
pub fn finite_difference_derivatives(
    u: &[f64],
    y: &DMatrix<f64>,
    points: usize,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let k = u.len();
    let d = y.ncols();
    let mut dy = DMatrix::zeros(k, d);
    let mut ddy = DMatrix::zeros(k, d);
    let p = points.max(3).min(k);
    if k < 3 || y.nrows() != k {
        return (dy, ddy);
    }
    // Stencil weights per sample (shared by all columns), then contiguous column sweeps.
    let mut w = vec![vec![0.0; p]; 3];
    let mut w1 = vec![0.0; k * p];
    let mut w2 = vec![0.0; k * p];
    let mut first = vec![0usize; k];
    for i in 0..k {
        first[i] = i.saturating_sub(p / 2).min(k - p);
        fornberg_weights(u[i], &u[first[i]..first[i] + p], 2, &mut w);
        w1[i * p..(i + 1) * p].copy_from_slice(&w[1]);
        w2[i * p..(i + 1) * p].copy_from_slice(&w[2]);
    }
    // Interior rows use the centred stencil: sweep q outermost so the inner loop over rows
    // is a contiguous multiply-add (vectorisable); boundary rows are done one by one.
    let half = p / 2;
    let (lo, hi) = (half, k - p + half + 1); // rows whose stencil starts at i - half
    let mut w1q = vec![0.0; p * k];
    let mut w2q = vec![0.0; p * k];
    for i in lo..hi {
        for q in 0..p {
            w1q[q * k + i] = w1[i * p + q];
            w2q[q * k + i] = w2[i * p + q];
        }
    }
    let ys = y.as_slice();
    let (dys, ddys) = (dy.as_mut_slice(), ddy.as_mut_slice());
    for j in 0..d {
        let col = &ys[j * k..(j + 1) * k];
        let (dcol, acol) = (&mut dys[j * k..(j + 1) * k], &mut ddys[j * k..(j + 1) * k]);
        for q in 0..p {
            let shifted = &col[q + lo - half..q + hi - half];
            let (a, b) = (&w1q[q * k + lo..q * k + hi], &w2q[q * k + lo..q * k + hi]);
            let (da, db) = (&mut dcol[lo..hi], &mut acol[lo..hi]);
            for r in 0..hi - lo {
                da[r] += a[r] * shifted[r];
                db[r] += b[r] * shifted[r];
            }
        }
        for i in (0..lo).chain(hi..k) {
            let c = &col[first[i]..first[i] + p];
            let (a, b) = (&w1[i * p..(i + 1) * p], &w2[i * p..(i + 1) * p]);
            let (mut da, mut db) = (0.0, 0.0);
            for q in 0..p {
                da += a[q] * c[q];
                db += b[q] * c[q];
            }
            dcol[i] = da;
            acol[i] = db;
        }
    }
    (dy, ddy)
}

/// The finite-difference derivatives as dense `K × K` operators $(D_1, D_2)$ (banded,
/// `points` non-zeros per row): `finite_difference_derivatives(u, y, p)` equals
/// $(D_1 Y, D_2 Y)$.
pub(crate) fn finite_difference_operators(
    u: &[f64],
    points: usize,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let k = u.len();
    let p = points.max(3).min(k);
    let mut d1 = DMatrix::zeros(k, k);
    let mut d2 = DMatrix::zeros(k, k);
    let mut w = vec![vec![0.0; p]; 3];
    // On a uniform grid (to 1e-12 of a step) every centred row has the same weights.
    let h = (u[k - 1] - u[0]) / (k - 1) as f64;
    let uniform = (1..k).all(|i| ((u[i] - u[i - 1]) - h).abs() <= 1e-12 * h);
    let half = p / 2;
    let mut centred: Option<(Vec<f64>, Vec<f64>)> = None;
    for i in 0..k {
        let first = i.saturating_sub(half).min(k - p);
        let interior = first + half == i;
        if let (true, true, Some((c1, c2))) = (uniform, interior, centred.as_ref()) {
            for q in 0..p {
                d1[(i, first + q)] = c1[q];
                d2[(i, first + q)] = c2[q];
            }
            continue;
        }
        fornberg_weights(u[i], &u[first..first + p], 2, &mut w);
        for q in 0..p {
            d1[(i, first + q)] = w[1][q];
            d2[(i, first + q)] = w[2][q];
        }
        if uniform && interior {
            centred = Some((w[1].clone(), w[2].clone()));
        }
    }
    (d1, d2)
}

/// The derivative estimator `how` at the strictly increasing abscissae `u` as dense `K × K`
/// operators $(D_1, D_2)$: $Y' = D_1 Y$, $Y'' = D_2 Y$ (see the [module docs](self)).
/// `u` needs at least four samples (unchecked here: [`Dmp::learn`](super::Dmp::learn)
/// validates its inputs); stencils wider than `K` are narrowed to `K`.
///
/// # Example
/// ```
/// use latent_dmp::dmp::{Derivatives, derivative_operators};
/// use nalgebra::DMatrix;
/// // Every estimator differentiates a quadratic exactly.
/// let u: Vec<f64> = (0..9).map(|k| k as f64 / 8.0).collect();
/// let y = DMatrix::from_fn(9, 1, |k, _| 3.0 * u[k] * u[k] - u[k]);
/// for how in [
///     Derivatives::CentralDifference,
///     Derivatives::RepeatedGradient,
///     Derivatives::SavitzkyGolay { window: 7, order: 3 },
///     Derivatives::FiniteDifference { points: 5 },
///     Derivatives::Spline,
/// ] {
///     let (d1, d2) = derivative_operators(&u, how);
///     let (dy, ddy) = (&d1 * &y, &d2 * &y);
///     for k in 0..9 {
///         assert!((dy[(k, 0)] - (6.0 * u[k] - 1.0)).abs() < 1e-9, "{how:?}");
///         assert!((ddy[(k, 0)] - 6.0).abs() < 1e-7, "{how:?}");
///     }
/// }
/// ```
pub fn derivative_operators(u: &[f64], how: Derivatives) -> (DMatrix<f64>, DMatrix<f64>) {
    let k = u.len();
    match how {
        Derivatives::Spline => spline_derivatives(u, &DMatrix::identity(k, k)),
        Derivatives::FiniteDifference { points } => finite_difference_operators(u, points),
        Derivatives::CentralDifference => {
            let d1 = second_order_first_derivative(u);
            let mut d2 = DMatrix::zeros(k, k);
            let mut w = vec![vec![0.0; 4]; 3];
            for i in 0..k {
                let (first, p) = if i == 0 {
                    (0, 4.min(k))
                } else if i == k - 1 {
                    (k - 4.min(k), 4.min(k))
                } else {
                    (i - 1, 3)
                };
                fornberg_weights(u[i], &u[first..first + p], 2, &mut w);
                for q in 0..p {
                    d2[(i, first + q)] = w[2][q];
                }
            }
            (d1, d2)
        }
        Derivatives::RepeatedGradient => {
            let d1 = second_order_first_derivative(u);
            let d2 = &d1 * &d1;
            (d1, d2)
        }
        Derivatives::SavitzkyGolay { window, order } => savitzky_golay_operators(u, window, order),
    }
}

/// NumPy's `gradient(y, u, edge_order=2)` as an operator: centred three-point weights inside,
/// one-sided three-point weights at the ends (Fornberg weights: exact for quadratics on any
/// grid).
fn second_order_first_derivative(u: &[f64]) -> DMatrix<f64> {
    let k = u.len();
    let mut d1 = DMatrix::zeros(k, k);
    let mut w = vec![vec![0.0; 3]; 2];
    for i in 0..k {
        let first = i.saturating_sub(1).min(k.saturating_sub(3));
        let p = 3.min(k);
        fornberg_weights(u[i], &u[first..first + p], 1, &mut w);
        for q in 0..p {
            d1[(i, first + q)] = w[1][q];
        }
    }
    d1
}

/// Savitzky–Golay differentiators on arbitrary abscissae: row `i` holds the weights of the
/// first and second derivative at `u[i]` of the least-squares polynomial of degree `order`
/// through the `window` samples centred on `i` (shifted inside at the ends). The local
/// abscissae are scaled by the mean spacing so that the normal equations stay well
/// conditioned; `window` is narrowed to `K` and `order` to `window − 1`.
fn savitzky_golay_operators(
    u: &[f64],
    window: usize,
    order: usize,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let k = u.len();
    let w = window.clamp(1, k);
    let m = order.min(w - 1) + 1;
    let h = (u[k - 1] - u[0]) / (k - 1) as f64;
    let mut d1 = DMatrix::zeros(k, k);
    let mut d2 = DMatrix::zeros(k, k);
    for i in 0..k {
        let first = i.saturating_sub(w / 2).min(k - w);
        let v = DMatrix::from_fn(w, m, |r, c| ((u[first + r] - u[i]) / h).powi(c as i32));
        // Weights of the polynomial coefficients: (VᵀV)⁻¹Vᵀ, by the SVD's pseudo-inverse
        // (well conditioned on scaled abscissae; the SVD also covers a degenerate window).
        let pinv = match v.clone().pseudo_inverse(1e-12) {
            Ok(p) => p,
            Err(_) => continue,
        };
        for r in 0..w {
            if m > 1 {
                d1[(i, first + r)] = pinv[(1, r)] / h;
            }
            if m > 2 {
                d2[(i, first + r)] = 2.0 * pinv[(2, r)] / (h * h);
            }
        }
    }
    (d1, d2)
}
