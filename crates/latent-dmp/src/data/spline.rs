//! Interpolating cubic splines with the not-a-knot end condition (MATLAB's `spline`
//! default), for resampling demonstrations to a common length.
//!
//! Given knots $x_0 < x_1 < \dots < x_{n-1}$ and values $y_i$ (one column per channel), the
//! spline is, on $[x_i, x_{i+1}]$ with $h_i = x_{i+1} - x_i$, $\delta_i = (y_{i+1}-y_i)/h_i$
//! and $t = x - x_i$, the cubic Hermite piece
//!
//! $$S(x) = y_i + s_i t + c_i t^2 + d_i t^3,\quad
//!   c_i = \frac{3\delta_i - 2 s_i - s_{i+1}}{h_i},\quad
//!   d_i = \frac{s_i + s_{i+1} - 2\delta_i}{h_i^2}.$$
//!
//! The slopes $s_i$ make $S''$ continuous at the interior knots,
//! $h_i s_{i-1} + 2(h_{i-1} + h_i) s_i + h_{i-1} s_{i+1} = 3(h_i \delta_{i-1} + h_{i-1}\delta_i)$,
//! and *not-a-knot* makes $S'''$ continuous at $x_1$ and $x_{n-2}$ (the first two and the last
//! two pieces are one cubic each). Eliminating $s_2$ (resp. $s_{n-3}$) keeps the system
//! tridiagonal:
//!
//! $$h_1 s_0 + (x_2 - x_0) s_1 = \frac{(h_0 + 2(x_2-x_0))\,h_1\,\delta_0 + h_0^2\,\delta_1}{x_2 - x_0},$$
//!
//! and symmetrically at the right end. The tridiagonal system is solved by Gaussian
//! elimination with partial pivoting (LAPACK `dgttrf`/`dgttrs`), factored once for all
//! channels. With $n = 3$ the spline is the interpolating parabola and with $n = 2$ the line
//! (as in MATLAB). Outside $[x_0, x_{n-1}]$ the end pieces are extended.
//!
//! Any cubic polynomial satisfies the not-a-knot conditions, so it is reproduced exactly.
//!
//! # References
//! - C. de Boor, *A Practical Guide to Splines*, Springer, 1978 (rev. 2001), ch. IV.
//! - MATLAB `spline` documentation (not-a-knot end conditions).
//! - E. Anderson et al., *LAPACK Users' Guide*, 3rd ed., SIAM 1999 (`dgttrf`, `dgttrs`).

use super::DataError;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// A not-a-knot cubic spline through `n` knots with `d` channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CubicSpline {
    x: Vec<f64>,
    /// Values, `n × d`.
    y: DMatrix<f64>,
    /// Slopes at the knots, `n × d`.
    s: DMatrix<f64>,
}

/// LU factors of a tridiagonal matrix with partial pivoting (LAPACK `dgttrf` layout).
struct Tridiagonal {
    dl: Vec<f64>,
    d: Vec<f64>,
    du: Vec<f64>,
    du2: Vec<f64>,
    swap: Vec<bool>,
}

impl Tridiagonal {
    /// Factor in place; `None` if singular.
    fn factor(mut dl: Vec<f64>, mut d: Vec<f64>, mut du: Vec<f64>) -> Option<Self> {
        let n = d.len();
        let mut du2 = vec![0.0; n.saturating_sub(2)];
        let mut swap = vec![false; n.saturating_sub(1)];
        for i in 0..n.saturating_sub(1) {
            if d[i].abs() >= dl[i].abs() {
                if d[i] != 0.0 {
                    let fact = dl[i] / d[i];
                    dl[i] = fact;
                    d[i + 1] -= fact * du[i];
                }
            } else {
                let fact = d[i] / dl[i];
                d[i] = dl[i];
                dl[i] = fact;
                let temp = du[i];
                du[i] = d[i + 1];
                d[i + 1] = temp - fact * d[i + 1];
                if i + 2 < n {
                    du2[i] = du[i + 1];
                    du[i + 1] *= -fact;
                }
                swap[i] = true;
            }
        }
        if d.iter().any(|&v| v == 0.0 || !v.is_finite()) {
            return None;
        }
        Some(Self {
            dl,
            d,
            du,
            du2,
            swap,
        })
    }

    /// Solve in place for one right-hand side.
    fn solve(&self, b: &mut [f64]) {
        let n = self.d.len();
        for i in 0..n - 1 {
            if !self.swap[i] {
                b[i + 1] -= self.dl[i] * b[i];
            } else {
                let temp = b[i];
                b[i] = b[i + 1];
                b[i + 1] = temp - self.dl[i] * b[i];
            }
        }
        b[n - 1] /= self.d[n - 1];
        if n > 1 {
            b[n - 2] = (b[n - 2] - self.du[n - 2] * b[n - 1]) / self.d[n - 2];
        }
        for i in (0..n.saturating_sub(2)).rev() {
            b[i] = (b[i] - self.du[i] * b[i + 1] - self.du2[i] * b[i + 2]) / self.d[i];
        }
    }
}

impl CubicSpline {
    /// The not-a-knot spline through `(x[i], y.row(i))`; `x` strictly increasing, `n ≥ 2`,
    /// all values finite.
    ///
    /// ```
    /// use latent_dmp::data::CubicSpline;
    /// use nalgebra::DMatrix;
    /// let x = [0.0, 0.5, 1.5, 2.0, 3.0];
    /// let f = |t: f64| 1.0 - 2.0 * t + 0.5 * t * t * t;
    /// let y = DMatrix::from_fn(5, 1, |i, _| f(x[i]));
    /// let s = CubicSpline::not_a_knot(&x, &y).unwrap();
    /// assert!((s.value(2.7)[0] - f(2.7)).abs() < 1e-12);
    /// assert!((s.derivative(2.7, 1)[0] - (-2.0 + 1.5 * 2.7 * 2.7)).abs() < 1e-12);
    /// ```
    pub fn not_a_knot(x: &[f64], y: &DMatrix<f64>) -> Result<Self, DataError> {
        let n = x.len();
        if n < 2 {
            return Err(DataError::Invalid(format!(
                "a spline needs at least 2 knots, got {n}"
            )));
        }
        if y.nrows() != n {
            return Err(DataError::Invalid(format!(
                "{} knots but {} rows of values",
                n,
                y.nrows()
            )));
        }
        if x.iter().any(|v| !v.is_finite()) || x.windows(2).any(|w| w[1] <= w[0]) {
            return Err(DataError::Invalid(
                "spline knots must be finite and strictly increasing".into(),
            ));
        }
        if let Some((r, c)) = super::first_non_finite(y) {
            return Err(DataError::Invalid(format!(
                "non-finite spline value at row {r}, column {c}"
            )));
        }
        let d = y.ncols();
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        let delta = |i: usize, c: usize| (y[(i + 1, c)] - y[(i, c)]) / h[i];
        let mut s = DMatrix::zeros(n, d);
        match n {
            2 => {
                for c in 0..d {
                    s[(0, c)] = delta(0, c);
                    s[(1, c)] = delta(0, c);
                }
            }
            3 => {
                for c in 0..d {
                    let c2 = (delta(1, c) - delta(0, c)) / (x[2] - x[0]);
                    s[(0, c)] = delta(0, c) - c2 * h[0];
                    s[(1, c)] = delta(0, c) + c2 * h[0];
                    s[(2, c)] = delta(0, c) + c2 * (h[0] + 2.0 * h[1]);
                }
            }
            _ => {
                let x31 = x[2] - x[0];
                let xn = x[n - 1] - x[n - 3];
                let mut dl = vec![0.0; n - 1];
                let mut dd = vec![0.0; n];
                let mut du = vec![0.0; n - 1];
                dd[0] = h[1];
                du[0] = x31;
                for i in 1..n - 1 {
                    dl[i - 1] = h[i];
                    dd[i] = 2.0 * (h[i - 1] + h[i]);
                    du[i] = h[i - 1];
                }
                dl[n - 2] = xn;
                dd[n - 1] = h[n - 3];
                let lu = Tridiagonal::factor(dl, dd, du).ok_or_else(|| {
                    DataError::Invalid("singular spline system (degenerate knots)".into())
                })?;
                let mut b = vec![0.0; n];
                for c in 0..d {
                    b[0] =
                        ((h[0] + 2.0 * x31) * h[1] * delta(0, c) + h[0] * h[0] * delta(1, c)) / x31;
                    for i in 1..n - 1 {
                        b[i] = 3.0 * (h[i] * delta(i - 1, c) + h[i - 1] * delta(i, c));
                    }
                    b[n - 1] = (h[n - 2] * h[n - 2] * delta(n - 3, c)
                        + (2.0 * xn + h[n - 2]) * h[n - 3] * delta(n - 2, c))
                        / xn;
                    lu.solve(&mut b);
                    for (i, v) in b.iter().enumerate() {
                        s[(i, c)] = *v;
                    }
                }
            }
        }
        Ok(Self {
            x: x.to_vec(),
            y: y.clone(),
            s,
        })
    }

    /// The spline through equally spaced samples at $x_i = i$.
    pub fn uniform(y: &DMatrix<f64>) -> Result<Self, DataError> {
        let x: Vec<f64> = (0..y.nrows()).map(|i| i as f64).collect();
        Self::not_a_knot(&x, y)
    }

    /// Knots.
    pub fn knots(&self) -> &[f64] {
        &self.x
    }

    /// Slopes $s_i$ at the knots (`n × d`).
    pub fn slopes(&self) -> &DMatrix<f64> {
        &self.s
    }

    /// Number of channels.
    pub fn dim(&self) -> usize {
        self.y.ncols()
    }

    /// Write the `order`-th derivative (0 = value, up to 3) at `t` into `out` (`dim()` long).
    pub fn eval_into(&self, t: f64, order: usize, out: &mut [f64]) {
        let n = self.x.len();
        let i = self.x.partition_point(|&k| k <= t).clamp(1, n - 1) - 1;
        let h = self.x[i + 1] - self.x[i];
        let u = t - self.x[i];
        for (c, o) in out.iter_mut().enumerate().take(self.y.ncols()) {
            let y0 = self.y[(i, c)];
            let dlt = (self.y[(i + 1, c)] - y0) / h;
            let s0 = self.s[(i, c)];
            let s1 = self.s[(i + 1, c)];
            let cc = (3.0 * dlt - 2.0 * s0 - s1) / h;
            let dc = (s0 + s1 - 2.0 * dlt) / (h * h);
            *o = match order {
                0 => y0 + u * (s0 + u * (cc + u * dc)),
                1 => s0 + u * (2.0 * cc + 3.0 * u * dc),
                2 => 2.0 * cc + 6.0 * u * dc,
                3 => 6.0 * dc,
                _ => 0.0,
            };
        }
    }

    /// Value at `t`.
    pub fn value(&self, t: f64) -> Vec<f64> {
        self.derivative(t, 0)
    }

    /// `order`-th derivative at `t` (zero above 3).
    pub fn derivative(&self, t: f64, order: usize) -> Vec<f64> {
        let mut out = vec![0.0; self.dim()];
        self.eval_into(t, order, &mut out);
        out
    }

    /// Values (or derivatives) at many points, one row per point.
    pub fn eval_many(&self, ts: &[f64], order: usize) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(ts.len(), self.dim());
        let mut row = vec![0.0; self.dim()];
        for (r, &t) in ts.iter().enumerate() {
            self.eval_into(t, order, &mut row);
            for (c, v) in row.iter().enumerate() {
                m[(r, c)] = *v;
            }
        }
        m
    }
}

/// Resample the rows of `y` (equally spaced samples) to `t` equally spaced samples with the
/// not-a-knot spline, keeping both endpoints: MATLAB's
/// `spline(1:n, y', linspace(1, n, t))'`.
///
/// ```
/// use latent_dmp::data::resample;
/// use nalgebra::DMatrix;
/// let y = DMatrix::from_fn(27, 2, |i, j| (i as f64) * (j as f64 + 1.0));
/// let r = resample(&y, 33).unwrap();
/// assert_eq!(r.shape(), (33, 2));
/// assert!((r[(32, 1)] - 52.0).abs() < 1e-12);
/// ```
pub fn resample(y: &DMatrix<f64>, t: usize) -> Result<DMatrix<f64>, DataError> {
    if t < 2 {
        return Err(DataError::Invalid(format!(
            "resampling needs at least 2 output samples, got {t}"
        )));
    }
    let n = y.nrows();
    let sp = CubicSpline::uniform(y)?;
    let last = (n - 1) as f64;
    let ts: Vec<f64> = (0..t)
        .map(|k| {
            if k + 1 == t {
                last
            } else {
                last * k as f64 / (t - 1) as f64
            }
        })
        .collect();
    Ok(sp.eval_many(&ts, 0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_knots(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
        let mut x = vec![rng.random_range(-2.0..0.0)];
        for _ in 1..n {
            let last = *x.last().unwrap();
            x.push(last + rng.random_range(0.1..1.5));
        }
        x
    }

    #[test]
    fn reproduces_cubic_polynomials_exactly() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for n in 2..12 {
            let x = random_knots(&mut rng, n);
            let a: Vec<f64> = (0..4).map(|_| rng.random_range(-1.0..1.0)).collect();
            // the polynomial's degree is capped at n - 1 (fewer knots cannot determine more)
            let deg = (n - 1).min(3);
            let p = |t: f64, o: usize| -> f64 {
                (o..=deg)
                    .map(|k| {
                        let fall: f64 = (0..o).map(|j| (k - j) as f64).product();
                        a[k] * fall * t.powi((k - o) as i32)
                    })
                    .sum()
            };
            let y = DMatrix::from_fn(n, 1, |i, _| p(x[i], 0));
            let s = CubicSpline::not_a_knot(&x, &y).unwrap();
            let scale = x.iter().map(|v| v.abs()).fold(1.0, f64::max).powi(3);
            for k in 0..50 {
                let t = x[0] - 0.3 + (x[n - 1] - x[0] + 0.6) * k as f64 / 49.0;
                for o in 0..4 {
                    let err = (s.derivative(t, o)[0] - p(t, o)).abs();
                    assert!(err < 1e-12 * scale * 10.0, "n={n} o={o} err={err}");
                }
            }
        }
    }

    #[test]
    fn interpolates_knots_and_is_c2_and_not_a_knot() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 9;
        let x = random_knots(&mut rng, n);
        let y = DMatrix::from_fn(n, 3, |_, _| rng.random_range(-1.0..1.0));
        let s = CubicSpline::not_a_knot(&x, &y).unwrap();
        for i in 0..n {
            for c in 0..3 {
                assert!((s.value(x[i])[c] - y[(i, c)]).abs() < 1e-13);
            }
        }
        let e = 1e-9;
        for (i, &xi) in x.iter().enumerate().take(n - 1).skip(1) {
            for o in 1..3 {
                let l = s.derivative(xi - e, o);
                let r = s.derivative(xi + e, o);
                for c in 0..3 {
                    assert!((l[c] - r[c]).abs() < 1e-6, "C{o} at knot {i}");
                }
            }
        }
        for i in [1, n - 2] {
            let l = s.derivative(x[i] - e, 3);
            let r = s.derivative(x[i] + e, 3);
            for c in 0..3 {
                assert!(
                    (l[c] - r[c]).abs() < 1e-8 * l[c].abs().max(1.0),
                    "not-a-knot at {i}"
                );
            }
        }
    }

    #[test]
    fn tridiagonal_solver_residual() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for n in 2..20 {
            let dl: Vec<f64> = (0..n - 1).map(|_| rng.random_range(-2.0..2.0)).collect();
            let d: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let du: Vec<f64> = (0..n - 1).map(|_| rng.random_range(-2.0..2.0)).collect();
            let b: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let lu = Tridiagonal::factor(dl.clone(), d.clone(), du.clone()).unwrap();
            let mut xs = b.clone();
            lu.solve(&mut xs);
            for i in 0..n {
                let mut r = d[i] * xs[i] - b[i];
                if i > 0 {
                    r += dl[i - 1] * xs[i - 1];
                }
                if i + 1 < n {
                    r += du[i] * xs[i + 1];
                }
                let norm: f64 = xs.iter().map(|v| v.abs()).sum::<f64>() + 1.0;
                assert!(r.abs() < 1e-12 * norm * 4.0, "n={n} residual {r}");
            }
        }
    }

    #[test]
    fn linear_data_stays_linear_and_endpoints_are_kept() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for n in [2, 3, 4, 27, 37] {
            let y = DMatrix::from_fn(n, 2, |i, j| 0.3 - 1.7 * i as f64 + j as f64);
            for t in [2, 5, 33] {
                let r = resample(&y, t).unwrap();
                for k in 0..t {
                    let x = (n - 1) as f64 * k as f64 / (t - 1) as f64;
                    for j in 0..2 {
                        let want = 0.3 - 1.7 * x + j as f64;
                        assert!((r[(k, j)] - want).abs() < 1e-12, "n={n} t={t} k={k}");
                    }
                }
            }
            let z = DMatrix::from_fn(n, 3, |_, _| rng.random_range(-1.0..1.0));
            let r = resample(&z, 33).unwrap();
            assert_eq!(r.row(0), z.row(0));
            assert!((r.row(32) - z.row(n - 1)).abs().max() < 1e-14);
        }
    }

    #[test]
    fn matches_scipy_not_a_knot_golden_values() {
        let text = include_str!("../../tests/data/spline/not_a_knot_golden.json");
        let g: serde_json::Value = serde_json::from_str(text).unwrap();
        let v = |k: &str| -> Vec<f64> {
            g[k].as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let (x, y, t) = (v("x"), v("y"), v("t"));
        let s = CubicSpline::not_a_knot(&x, &DMatrix::from_column_slice(y.len(), 1, &y)).unwrap();
        for (o, key) in ["value", "d1", "d2"].iter().enumerate() {
            for (ti, want) in t.iter().zip(v(key)) {
                let got = s.derivative(*ti, o)[0];
                assert!(
                    (got - want).abs() < 1e-12 * want.abs().max(1.0),
                    "{key} at {ti}"
                );
            }
        }
    }

    #[test]
    fn rejects_bad_knots() {
        let y = DMatrix::from_element(3, 1, 1.0);
        let e = CubicSpline::not_a_knot(&[0.0, 1.0, 1.0], &y)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("knots must be finite and strictly increasing"),
            "{e}"
        );
        let e = CubicSpline::not_a_knot(&[0.0], &DMatrix::zeros(1, 1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least 2 knots, got 1"), "{e}");
        let mut bad = y.clone();
        bad[(1, 0)] = f64::NAN;
        let e = CubicSpline::not_a_knot(&[0.0, 1.0, 2.0], &bad)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("non-finite spline value at row 1, column 0"),
            "{e}"
        );
    }
}
