//! GP posterior (predictive) mean and variance at new inputs.
//!
//! With $K = K(X, X)$ (white on the diagonal), $k_* = k(X, x_*)$ (no white term),
//! $\alpha = K^{-1}(Y - \mathbf 1\bar y^\top)$:
//!
//! $$\mu(x_*) = k_*^\top \alpha + \bar y, \qquad
//!   \sigma^2(x_*) = k(x_*, x_*) - k_*^\top K^{-1} k_*, \quad
//!   k(x_*, x_*) = \sigma_f^2 + \sigma_b^2 + \sigma_w^2,$$
//!
//! the same variance for every output dimension (GPmat `gpPosteriorMeanVar`, whose
//! `kernDiagCompute` includes bias and white).
//!
//! Point log likelihood of a new output $y_*$ (GPmat `fgplvmPointLogLikelihood`, used to
//! project new data into the latent space), with $r = y_* - \mu(x_*)$:
//!
//! $$\ell(x_*) = -\tfrac D2\log\sigma^2 - \tfrac{\lVert r\rVert^2}{2\sigma^2} - \tfrac D2\log 2\pi,$$
//! $$\frac{\partial \ell}{\partial x_*} = \sum_i \frac{\partial k_{*i}}{\partial x_*}
//!   \Big[\frac{(\alpha r)_i}{\sigma^2} -
//!   2\,(K^{-1}k_*)_i\Big(\frac{\lVert r\rVert^2}{2\sigma^4} - \frac{D}{2\sigma^2}\Big)\Big],
//!   \quad \frac{\partial k_{*i}}{\partial x_*} = -\gamma (x_* - x_i)\,\sigma_f^2
//!   e^{-\gamma\lVert x_* - x_i\rVert^2/2}.$$
//!
//! # References
//! * GPmat `gp/gpPosteriorMeanVar.m`, `fgplvm/fgplvmPointLogLikelihood.m`,
//!   `fgplvm/fgplvmPointGradient.m`.
//! * Rasmussen & Williams 2006, eqs. (2.25)–(2.26).

use super::{GaussianLikelihood, GpError, KernelParams, LN_2PI, exp_nonpositive};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// A GP conditioned on training inputs and centred outputs.
///
/// # Example
/// ```
/// use latent_dmp::gp::{GpPosterior, KernelParams};
/// use nalgebra::{DMatrix, DVector};
/// let x = DMatrix::from_row_slice(3, 1, &[-1.0, 0.0, 1.0]);
/// let y = DMatrix::from_row_slice(3, 1, &[0.5, 1.0, 0.5]);
/// let k = KernelParams { white_variance: 1e-8, ..KernelParams::default() };
/// let post = GpPosterior::fit(&x, &y, k).unwrap();
/// let mu = post.mean(&x).unwrap();
/// assert!((&mu - &y).abs().max() < 1e-6);
/// assert!(post.variance(&x).unwrap().max() < 1e-6);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GpPosterior {
    x: DMatrix<f64>,
    params: KernelParams,
    mean: DVector<f64>,
    alpha: DMatrix<f64>,
    kinv: DMatrix<f64>,
    jitter: f64,
}

impl GpPosterior {
    /// Shapes and values of a deserialised posterior conditioned on the `N × q` inputs `x`
    /// with `d` outputs (used by the model-file readers).
    pub(crate) fn check_consistency(&self, x: &DMatrix<f64>, d: usize) -> Result<(), String> {
        use super::{expect_finite, expect_shape};
        let n = x.nrows();
        if self.x != *x {
            return Err("posterior inputs differ from the latent points".into());
        }
        if self.mean.len() != d {
            return Err(format!(
                "posterior mean has {} entries, expected {d}",
                self.mean.len()
            ));
        }
        expect_shape("posterior weights", &self.alpha, n, d)?;
        expect_shape("posterior inverse covariance", &self.kinv, n, n)?;
        self.params.validate().map_err(|e| e.to_string())?;
        for (name, v) in [
            ("posterior mean", self.mean.as_slice()),
            ("posterior weights", self.alpha.as_slice()),
            ("posterior inverse covariance", self.kinv.as_slice()),
        ] {
            expect_finite(name, v)?;
        }
        Ok(())
    }

    /// Condition on inputs `x` (`N × q`) and outputs `y` (`N × D`); outputs are centred by their
    /// column means as GPmat's `gpCreate` does.
    pub fn fit(x: &DMatrix<f64>, y: &DMatrix<f64>, params: KernelParams) -> Result<Self, GpError> {
        params.validate()?;
        if x.nrows() != y.nrows() {
            return Err(GpError::Shape {
                what: "outputs (rows)",
                expected: x.nrows(),
                found: y.nrows(),
            });
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(x) {
            return Err(GpError::NonFinite {
                what: "inputs",
                row,
                col,
            });
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(y) {
            return Err(GpError::NonFinite {
                what: "outputs",
                row,
                col,
            });
        }
        let n = x.nrows();
        let mean = DVector::from_fn(y.ncols(), |j, _| {
            if n == 0 {
                0.0
            } else {
                y.column(j).sum() / n as f64
            }
        });
        let mut m = y.clone();
        for j in 0..y.ncols() {
            m.column_mut(j).add_scalar_mut(-mean[j]);
        }
        let mut gl = GaussianLikelihood::new(n, y.ncols());
        gl.k_mut().copy_from(&params.train(x));
        gl.evaluate(&m, true)?;
        Ok(Self {
            x: x.clone(),
            params,
            mean,
            alpha: gl.alpha().clone(),
            kinv: gl.kinv().clone(),
            jitter: gl.jitter(),
        })
    }

    /// Build from precomputed parts ($\alpha = K^{-1}M$, $K^{-1}$, output mean).
    pub fn from_parts(
        x: DMatrix<f64>,
        params: KernelParams,
        mean: DVector<f64>,
        alpha: DMatrix<f64>,
        kinv: DMatrix<f64>,
        jitter: f64,
    ) -> Result<Self, GpError> {
        let n = x.nrows();
        if alpha.nrows() != n {
            return Err(GpError::Shape {
                what: "alpha (rows)",
                expected: n,
                found: alpha.nrows(),
            });
        }
        if kinv.shape() != (n, n) {
            return Err(GpError::Shape {
                what: "K^-1 (rows)",
                expected: n,
                found: kinv.nrows(),
            });
        }
        if mean.len() != alpha.ncols() {
            return Err(GpError::Shape {
                what: "mean",
                expected: alpha.ncols(),
                found: mean.len(),
            });
        }
        Ok(Self {
            x,
            params,
            mean,
            alpha,
            kinv,
            jitter,
        })
    }

    /// Training inputs.
    pub fn inputs(&self) -> &DMatrix<f64> {
        &self.x
    }

    /// Kernel parameters.
    pub fn params(&self) -> &KernelParams {
        &self.params
    }

    /// Output mean $\bar y$.
    pub fn output_mean(&self) -> &DVector<f64> {
        &self.mean
    }

    /// Jitter added to $K$ when it was factorised.
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Output dimension $D$.
    pub fn output_dim(&self) -> usize {
        self.alpha.ncols()
    }

    fn check_inputs(&self, z: &DMatrix<f64>) -> Result<(), GpError> {
        if z.ncols() != self.x.ncols() {
            return Err(GpError::Shape {
                what: "test inputs (columns)",
                expected: self.x.ncols(),
                found: z.ncols(),
            });
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(z) {
            return Err(GpError::NonFinite {
                what: "test inputs",
                row,
                col,
            });
        }
        Ok(())
    }

    /// Posterior mean $\mu(z_m)$ for every row of `z` (`M × D`).
    pub fn mean(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, GpError> {
        self.check_inputs(z)?;
        let ks = self.params.cross(z, &self.x);
        let mut mu =
            crate::linalg::matmul(&ks, crate::linalg::Op::N, &self.alpha, crate::linalg::Op::N);
        for j in 0..mu.ncols() {
            mu.column_mut(j).add_scalar_mut(self.mean[j]);
        }
        Ok(mu)
    }

    /// $\alpha = K^{-1}(Y - \mathbf 1\bar y^\top)$, `N × D`.
    pub fn alpha(&self) -> &DMatrix<f64> {
        &self.alpha
    }

    /// As [`GpPosterior::mean`], writing $\mu(z_m)$ into `out` (`M × D`) with the
    /// cross-covariance $k(Z, X)$ in `ks` (`M × N`); both are reshaped only when their shape
    /// differs, so repeated calls with one `M` allocate nothing.
    ///
    /// ```
    /// use latent_dmp::gp::{GpPosterior, KernelParams};
    /// use nalgebra::DMatrix;
    /// let x = DMatrix::from_row_slice(3, 1, &[-1.0, 0.0, 1.0]);
    /// let y = DMatrix::from_row_slice(3, 2, &[0.5, 1.0, 1.0, 2.0, 0.5, 0.0]);
    /// let post = GpPosterior::fit(&x, &y, KernelParams::default()).unwrap();
    /// let z = DMatrix::from_row_slice(2, 1, &[0.3, -0.7]);
    /// let (mut ks, mut out) = (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
    /// post.mean_into(&z, &mut ks, &mut out).unwrap();
    /// assert!((&out - post.mean(&z).unwrap()).abs().max() < 1e-12);
    /// ```
    pub fn mean_into(
        &self,
        z: &DMatrix<f64>,
        ks: &mut DMatrix<f64>,
        out: &mut DMatrix<f64>,
    ) -> Result<(), GpError> {
        self.check_inputs(z)?;
        posterior_mean_into(&self.x, &self.params, &self.alpha, &self.mean, z, ks, out);
        Ok(())
    }

    /// Posterior variance $\sigma^2(z_m)$ for every row of `z` (includes bias and white).
    pub fn variance(&self, z: &DMatrix<f64>) -> Result<DVector<f64>, GpError> {
        self.check_inputs(z)?;
        let ks = self.params.cross(z, &self.x);
        let v = crate::linalg::matmul(&ks, crate::linalg::Op::N, &self.kinv, crate::linalg::Op::N);
        let diag = self.params.diag();
        Ok(DVector::from_fn(z.nrows(), |m, _| {
            diag - ks.row(m).dot(&v.row(m))
        }))
    }

    /// Point log likelihood $\ell(x_*)$ of output `y` (length $D$) at input `xs` (length $q$),
    /// with its gradient written into `grad` (length $q$). The value is NaN when the
    /// predictive variance is not positive; wrong lengths are a [`GpError::Shape`].
    #[allow(clippy::needless_range_loop)]
    pub fn point_log_likelihood(
        &self,
        xs: &[f64],
        y: &[f64],
        grad: &mut [f64],
    ) -> Result<f64, GpError> {
        let n = self.x.nrows();
        let q = self.x.ncols();
        let d = self.alpha.ncols();
        for (what, expected, found) in [
            ("latent point", q, xs.len()),
            ("gradient buffer", q, grad.len()),
            ("pose", d, y.len()),
        ] {
            if expected != found {
                return Err(GpError::Shape {
                    what,
                    expected,
                    found,
                });
            }
        }
        let p = &self.params;
        // k_*, its rbf part and the distances.
        let mut krbf = vec![0.0; n];
        let mut kstar = vec![0.0; n];
        for i in 0..n {
            let mut r2 = 0.0;
            for k in 0..q {
                let t = xs[k] - self.x[(i, k)];
                r2 += t * t;
            }
            krbf[i] = p.rbf_variance * (-0.5 * p.inverse_width * r2).exp();
            kstar[i] = krbf[i] + p.bias_variance;
        }
        let mut resid = vec![0.0; d];
        for j in 0..d {
            let mut mu = self.mean[j];
            for i in 0..n {
                mu += kstar[i] * self.alpha[(i, j)];
            }
            resid[j] = y[j] - mu;
        }
        let mut kik = vec![0.0; n];
        let mut quad = 0.0;
        for j in 0..n {
            let mut s = 0.0;
            for i in 0..n {
                s += self.kinv[(i, j)] * kstar[i];
            }
            kik[j] = s;
            quad += s * kstar[j];
        }
        let var = p.diag() - quad;
        let rr: f64 = resid.iter().map(|r| r * r).sum();
        let df = d as f64;
        let ll = -0.5 * df * var.ln() - 0.5 * rr / var - 0.5 * df * LN_2PI;
        let dvar = 0.5 * rr / (var * var) - 0.5 * df / var;
        for g in grad.iter_mut() {
            *g = 0.0;
        }
        for i in 0..n {
            let mut ar = 0.0;
            for j in 0..d {
                ar += self.alpha[(i, j)] * resid[j];
            }
            let w = ar / var - 2.0 * kik[i] * dvar;
            let c = -p.inverse_width * krbf[i] * w;
            for k in 0..q {
                grad[k] += c * (xs[k] - self.x[(i, k)]);
            }
        }
        Ok(if var > 0.0 { ll } else { f64::NAN })
    }
}

crate::simd::multiversion! {
    /// $k(z_r, x_i)$ (rbf + bias) into the column-major `m × n` slice `ks`, for the
    /// column-major `m × q` test inputs `z` (vectorised loops, the same results on every
    /// machine: [`multiversion!`](crate::simd::multiversion)).
    fn fill_cross_covariance(
        ks: &mut [f64],
        z: &[f64],
        x: &DMatrix<f64>,
        p: &KernelParams,
    ) => fill_cross_covariance_body
}

#[inline]
/// $\mu(z_m) = k(z_m, X)\,\alpha + \bar y$ into `out` (`M × D`) with $k(Z, X)$ in `ks`
/// (`M × N`), both reshaped only when their shape differs; `z` must have `x.ncols()` columns
/// (checked by the callers). The computation of [`GpPosterior::mean_into`], for posteriors
/// kept as parts (the sparse GPLVM's posterior on its inducing inputs).
pub(crate) fn posterior_mean_into(
    x: &DMatrix<f64>,
    params: &KernelParams,
    alpha: &DMatrix<f64>,
    mean: &DVector<f64>,
    z: &DMatrix<f64>,
    ks: &mut DMatrix<f64>,
    out: &mut DMatrix<f64>,
) {
    let (m, n, d) = (z.nrows(), x.nrows(), alpha.ncols());
    if ks.shape() != (m, n) {
        *ks = DMatrix::zeros(m, n);
    }
    if out.shape() != (m, d) {
        *out = DMatrix::zeros(m, d);
    }
    fill_cross_covariance(ks.as_mut_slice(), z.as_slice(), x, params);
    crate::linalg::gemm_into(
        out,
        false,
        1.0,
        ks,
        crate::linalg::Op::N,
        alpha,
        crate::linalg::Op::N,
    );
    for j in 0..d {
        out.column_mut(j).add_scalar_mut(mean[j]);
    }
}

#[inline(always)]
fn fill_cross_covariance_body(ks: &mut [f64], z: &[f64], x: &DMatrix<f64>, p: &KernelParams) {
    let (n, q) = (x.nrows(), x.ncols());
    let m = ks.len().checked_div(n).unwrap_or(0);
    let c = -0.5 * p.inverse_width;
    for i in 0..n {
        let col = &mut ks[i * m..(i + 1) * m];
        col.fill(0.0);
        for k in 0..q {
            let xi = x[(i, k)];
            let zk = &z[k * m..(k + 1) * m];
            for (v, zr) in col.iter_mut().zip(zk) {
                let t = zr - xi;
                *v += t * t;
            }
        }
    }
    for v in ks.iter_mut() {
        *v = p.rbf_variance * exp_nonpositive(c * *v) + p.bias_variance;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn mean_into_matches_mean_on_random_inputs() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let x = DMatrix::from_fn(25, 2, |_, _| rng.random::<f64>() * 3.0 - 1.5);
        let y = DMatrix::from_fn(25, 4, |i, j| {
            (x[(i, 0)] * (j as f64 + 1.0)).sin() + x[(i, 1)]
        });
        let k = KernelParams {
            inverse_width: 1.7,
            ..KernelParams::default()
        };
        let post = GpPosterior::fit(&x, &y, k).unwrap();
        let z = DMatrix::from_fn(11, 2, |_, _| rng.random::<f64>() * 4.0 - 2.0);
        let (mut ks, mut out) = (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
        post.mean_into(&z, &mut ks, &mut out).unwrap();
        let reference = post.mean(&z).unwrap();
        assert!((&out - &reference).abs().max() < 1e-12);
        assert!(matches!(
            post.mean_into(&DMatrix::zeros(3, 1), &mut ks, &mut out),
            Err(GpError::Shape {
                expected: 2,
                found: 1,
                ..
            })
        ));
    }
}
