//! The compound kernel rbf + bias + white of GPmat (`kernCreate(X, {'rbf','bias','white'})`).
//!
//! $$k(x, x') = \sigma_f^2 \exp\!\big(-\tfrac{\gamma}{2}\lVert x - x'\rVert^2\big) +
//!   \sigma_b^2 + \sigma_w^2\,\delta(x, x'),$$
//!
//! the white term only on the diagonal of the training covariance $K(X, X)$, never in
//! cross-covariances. Parameters in GPmat order $(\gamma, \sigma_f^2, \sigma_b^2, \sigma_w^2)$;
//! $\gamma$ multiplies $r^2/2$, so the length scale is $\ell = \gamma^{-1/2}$.
//!
//! Gradients of a function $L$ of $K$ with $G = \partial L / \partial K$ (symmetric):
//!
//! * $\partial L/\partial\gamma = -\tfrac12 \sum_{ij} G_{ij} K^{\mathrm{rbf}}_{ij} r^2_{ij}$,
//!   $\partial L/\partial\sigma_f^2 = \sum_{ij} G_{ij} e^{-\gamma r_{ij}^2/2}$,
//!   $\partial L/\partial\sigma_b^2 = \sum_{ij} G_{ij}$,
//!   $\partial L/\partial\sigma_w^2 = \operatorname{tr} G$;
//! * $\partial L/\partial x_i = -2\gamma \sum_j G_{ij} K^{\mathrm{rbf}}_{ij}(x_i - x_j)$
//!   (the factor 2 from the symmetry of $K$; bias and white have no input gradient).
//!
//! # References
//! * GPmat `kern/rbfKernCompute.m`, `rbfKernGradient.m`, `rbfKernGradX.m`,
//!   `biasKernParamInit.m`, `whiteKernParamInit.m`, `kernGradient.m`.

use super::{GpError, Transform};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Parameters of the rbf + bias + white kernel, in GPmat order.
///
/// Defaults are GPmat's initial values: $\gamma = 1$, $\sigma_f^2 = 1$,
/// $\sigma_b^2 = \sigma_w^2 = e^{-2}$.
///
/// ```
/// use latent_dmp::gp::KernelParams;
/// let k = KernelParams::default();
/// assert_eq!(k.to_array(), [1.0, 1.0, (-2f64).exp(), (-2f64).exp()]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KernelParams {
    /// rbf inverse width $\gamma$ (GPmat `inverseWidth`).
    pub inverse_width: f64,
    /// rbf variance $\sigma_f^2$.
    pub rbf_variance: f64,
    /// bias variance $\sigma_b^2$.
    pub bias_variance: f64,
    /// white-noise variance $\sigma_w^2$.
    pub white_variance: f64,
}

impl Default for KernelParams {
    fn default() -> Self {
        Self {
            inverse_width: 1.0,
            rbf_variance: 1.0,
            bias_variance: (-2f64).exp(),
            white_variance: (-2f64).exp(),
        }
    }
}

impl KernelParams {
    /// Number of parameters.
    pub const COUNT: usize = 4;

    /// $(\gamma, \sigma_f^2, \sigma_b^2, \sigma_w^2)$.
    pub fn to_array(&self) -> [f64; 4] {
        [
            self.inverse_width,
            self.rbf_variance,
            self.bias_variance,
            self.white_variance,
        ]
    }

    /// From $(\gamma, \sigma_f^2, \sigma_b^2, \sigma_w^2)$.
    pub fn from_array(a: [f64; 4]) -> Self {
        Self {
            inverse_width: a[0],
            rbf_variance: a[1],
            bias_variance: a[2],
            white_variance: a[3],
        }
    }

    /// Check that every parameter is finite and strictly positive.
    pub fn validate(&self) -> Result<(), GpError> {
        const NAMES: [&str; 4] = [
            "inverse_width",
            "rbf_variance",
            "bias_variance",
            "white_variance",
        ];
        for (name, v) in NAMES.iter().zip(self.to_array()) {
            if !(v.is_finite() && v > 0.0) {
                return Err(GpError::InvalidParameter {
                    name,
                    value: v,
                    expected: "finite and > 0",
                });
            }
        }
        Ok(())
    }

    /// Unconstrained optimisation variables of the parameters.
    pub fn to_unconstrained(&self, t: Transform) -> [f64; 4] {
        self.to_array().map(|v| t.to_unconstrained(v))
    }

    /// Parameters from unconstrained optimisation variables.
    pub fn from_unconstrained(a: &[f64], t: Transform) -> Self {
        Self::from_array([
            t.to_param(a[0]),
            t.to_param(a[1]),
            t.to_param(a[2]),
            t.to_param(a[3]),
        ])
    }

    /// $k(x, x) = \sigma_f^2 + \sigma_b^2 + \sigma_w^2$ (GPmat `kernDiagCompute`).
    pub fn diag(&self) -> f64 {
        self.rbf_variance + self.bias_variance + self.white_variance
    }

    /// Cross-covariance $k(a_i, b_j)$ without the white term (`A` is `M × q`, `B` is `N × q`).
    pub fn cross(&self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
        let r2 = cross_sqdist(a, b);
        r2.map(|r| self.rbf_variance * (-0.5 * self.inverse_width * r).exp() + self.bias_variance)
    }

    /// Training covariance $K(X, X)$ including the white diagonal.
    ///
    /// ```
    /// use latent_dmp::gp::KernelParams;
    /// use nalgebra::DMatrix;
    /// let k = KernelParams::default();
    /// let x = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    /// let kk = k.train(&x);
    /// assert!((kk[(0, 1)] - ((-0.5f64).exp() + (-2f64).exp())).abs() < 1e-15);
    /// assert!((kk[(0, 0)] - k.diag()).abs() < 1e-15);
    /// ```
    pub fn train(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let n = x.nrows();
        let mut k = self.cross(x, x);
        for i in 0..n {
            k[(i, i)] = self.diag();
        }
        k
    }

    /// Gradient of $L$ with respect to $(\gamma, \sigma_f^2, \sigma_b^2, \sigma_w^2)$ given
    /// $G = \partial L/\partial K$ (symmetric), the squared distances $R^2$ and
    /// $E = e^{-\gamma R^2/2}$.
    pub fn param_gradient(
        &self,
        g: &DMatrix<f64>,
        r2: &DMatrix<f64>,
        e: &DMatrix<f64>,
    ) -> [f64; 4] {
        let mut s_ger2 = 0.0;
        let mut s_ge = 0.0;
        let mut s_g = 0.0;
        for ((gv, ev), rv) in g.iter().zip(e.iter()).zip(r2.iter()) {
            let ge = gv * ev;
            s_ge += ge;
            s_ger2 += ge * rv;
            s_g += gv;
        }
        let tr = g.diagonal().sum();
        [-0.5 * self.rbf_variance * s_ger2, s_ge, s_g, tr]
    }
}

/// Squared Euclidean distances between the rows of `a` (`M × q`) and of `b` (`N × q`).
pub fn cross_sqdist(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let q = a.ncols();
    DMatrix::from_fn(a.nrows(), b.nrows(), |i, j| {
        let mut s = 0.0;
        for k in 0..q {
            let d = a[(i, k)] - b[(j, k)];
            s += d * d;
        }
        s
    })
}

/// Squared distances between the rows of `x` written into the square `r2` (exactly symmetric,
/// zero diagonal).
#[cfg(test)]
fn sqdist_into(x: &DMatrix<f64>, r2: &mut DMatrix<f64>) {
    let n = x.nrows();
    let q = x.ncols();
    if r2.shape() != (n, n) {
        *r2 = DMatrix::zeros(n, n);
    }
    let xs = x.as_slice();
    let rs = r2.as_mut_slice();
    for j in 0..n {
        rs[j * n + j] = 0.0;
        for i in j + 1..n {
            let mut s = 0.0;
            for k in 0..q {
                let d = xs[k * n + i] - xs[k * n + j];
                s += d * d;
            }
            rs[j * n + i] = s;
            rs[i * n + j] = s;
        }
    }
}

/// Input gradient of the rbf part: with $H = G \circ K^{\mathrm{rbf}}$ (symmetric),
/// `out` $\mathrel{+}= -2\gamma\,(\operatorname{diag}(H\mathbf 1) X - H X)$, i.e.
/// $\partial L/\partial x_i = -2\gamma \sum_j H_{ij}(x_i - x_j)$.
#[cfg(test)]
fn rbf_input_gradient_acc(gamma: f64, h: &DMatrix<f64>, x: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = x.nrows();
    let q = x.ncols();
    let hs = h.as_slice();
    let xs = x.as_slice();
    let os = out.as_mut_slice();
    for k in 0..q {
        let xk = &xs[k * n..(k + 1) * n];
        for i in 0..n {
            let col = &hs[i * n..(i + 1) * n]; // column i == row i (symmetric)
            let xi = xk[i];
            let mut s = 0.0;
            for j in 0..n {
                s += col[j] * (xi - xk[j]);
            }
            os[k * n + i] += -2.0 * gamma * s;
        }
    }
}

crate::simd::multiversion! {
    /// Fill the lower triangles (diagonal included) of $R^2$, $E = e^{-\gamma R^2/2}$ and
    /// $K = \sigma_f^2 E + \sigma_b^2 + \sigma_w^2 I$ for the rows of `x`, column by column
    /// (contiguous writes; the strict upper triangles are not touched). The exponential is
    /// [`exp_nonpositive`] (vectorised; within 2 ulp of `f64::exp`).
    pub(crate) fn train_lower_into(
        p: &KernelParams,
        x: &DMatrix<f64>,
        r2: &mut DMatrix<f64>,
        e: &mut DMatrix<f64>,
        k: &mut DMatrix<f64>,
    ) => train_lower_impl
}

#[inline(always)]
fn train_lower_impl(
    p: &KernelParams,
    x: &DMatrix<f64>,
    r2: &mut DMatrix<f64>,
    e: &mut DMatrix<f64>,
    k: &mut DMatrix<f64>,
) {
    let n = x.nrows();
    let q = x.ncols();
    let xs = x.as_slice();
    let (half_gamma, sf2, sb2) = (-0.5 * p.inverse_width, p.rbf_variance, p.bias_variance);
    let r2s = r2.as_mut_slice();
    let es = e.as_mut_slice();
    let ks = k.as_mut_slice();
    for j in 0..n {
        let lo = j * n + j;
        let hi = (j + 1) * n;
        let rc = &mut r2s[lo..hi];
        rc.fill(0.0);
        for c in 0..q {
            let xc = &xs[c * n + j..(c + 1) * n];
            let xj = xc[0];
            for (r, xi) in rc.iter_mut().zip(xc) {
                let d = xi - xj;
                *r += d * d;
            }
        }
        rc[0] = 0.0;
        let ec = &mut es[lo..hi];
        for (ev, r) in ec.iter_mut().zip(rc.iter()) {
            *ev = exp_nonpositive(half_gamma * r);
        }
        let kc = &mut ks[lo..hi];
        for (kv, ev) in kc.iter_mut().zip(ec.iter()) {
            *kv = sf2 * ev + sb2;
        }
        kc[0] += p.white_variance;
    }
}

crate::simd::multiversion! {
    /// Parameter gradient $(\partial L/\partial\gamma, \partial L/\partial\sigma_f^2,
    /// \partial L/\partial\sigma_b^2, \partial L/\partial\sigma_w^2)$ and input gradient (added
    /// into `gx`) from the lower triangles of a symmetric $G = \partial L/\partial K$, $R^2$ and
    /// $E$ — the same quantities as [`KernelParams::param_gradient`] and
    /// the full-matrix input gradient in one pass over $N(N+1)/2$ entries.
    pub(crate) fn gradients_lower_acc(
        p: &KernelParams,
        g: &DMatrix<f64>,
        r2: &DMatrix<f64>,
        e: &DMatrix<f64>,
        x: &DMatrix<f64>,
        gx: &mut DMatrix<f64>,
        hbuf: &mut Vec<f64>,
    ) -> [f64; 4] => gradients_lower_impl
}

#[inline(always)]
fn gradients_lower_impl(
    p: &KernelParams,
    g: &DMatrix<f64>,
    r2: &DMatrix<f64>,
    e: &DMatrix<f64>,
    x: &DMatrix<f64>,
    gx: &mut DMatrix<f64>,
    hbuf: &mut Vec<f64>,
) -> [f64; 4] {
    let n = x.nrows();
    let q = x.ncols();
    let (gs, rs, es) = (g.as_slice(), r2.as_slice(), e.as_slice());
    let xs = x.as_slice();
    let gxs = gx.as_mut_slice();
    hbuf.resize(n, 0.0);
    let sf2 = p.rbf_variance;
    // h_ij = −2γ G_ij K^rbf_ij, so that the input gradient is Σ_j h_ij (x_i − x_j).
    let hscale = -2.0 * p.inverse_width * sf2;
    // Off-diagonal sums (counted twice at the end) in 4 lanes.
    let mut a_g = [0.0f64; 4];
    let mut a_ge = [0.0f64; 4];
    let mut a_ger2 = [0.0f64; 4];
    let mut diag = 0.0;
    for j in 0..n {
        diag += gs[j * n + j];
        let lo = j * n + j + 1;
        let hi = (j + 1) * n;
        let len = hi - lo;
        let (gc, rc, ec) = (&gs[lo..hi], &rs[lo..hi], &es[lo..hi]);
        let h = &mut hbuf[..len];
        let mut gch = gc.chunks_exact(4);
        let mut rch = rc.chunks_exact(4);
        let mut ech = ec.chunks_exact(4);
        let mut hch = h.chunks_exact_mut(4);
        for (((g4, r4), e4), h4) in (&mut gch).zip(&mut rch).zip(&mut ech).zip(&mut hch) {
            for l in 0..4 {
                let ge = g4[l] * e4[l];
                a_g[l] += g4[l];
                a_ge[l] += ge;
                a_ger2[l] += ge * r4[l];
                h4[l] = hscale * ge;
            }
        }
        for (((gv, rv), ev), hv) in gch
            .remainder()
            .iter()
            .zip(rch.remainder())
            .zip(ech.remainder())
            .zip(hch.into_remainder())
        {
            let ge = gv * ev;
            a_g[0] += gv;
            a_ge[0] += ge;
            a_ger2[0] += ge * rv;
            *hv = hscale * ge;
        }
        // Input gradient: t_ij = h_ij (x_i − x_j) goes to +i and −j.
        for c in 0..q {
            let (before, after) = gxs[c * n..(c + 1) * n].split_at_mut(j + 1);
            let xc = &xs[c * n + j..(c + 1) * n];
            let xj = xc[0];
            let mut acc = [0.0f64; 4];
            let mut gxch = after.chunks_exact_mut(4);
            let mut xch = xc[1..].chunks_exact(4);
            let mut hch = h.chunks_exact(4);
            for ((g4, x4), h4) in (&mut gxch).zip(&mut xch).zip(&mut hch) {
                for l in 0..4 {
                    let t = h4[l] * (x4[l] - xj);
                    g4[l] += t;
                    acc[l] += t;
                }
            }
            let mut rest = 0.0;
            for ((gv, xv), hv) in gxch
                .into_remainder()
                .iter_mut()
                .zip(xch.remainder())
                .zip(hch.remainder())
            {
                let t = hv * (xv - xj);
                *gv += t;
                rest += t;
            }
            before[j] -= (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest;
        }
    }
    let sum4 = |a: [f64; 4]| (a[0] + a[1]) + (a[2] + a[3]);
    let s_g = 2.0 * sum4(a_g) + diag;
    let s_ge = 2.0 * sum4(a_ge) + diag;
    let s_ger2 = 2.0 * sum4(a_ger2);
    [-0.5 * sf2 * s_ger2, s_ge, s_g, diag]
}

/// $e^x$ for $x \le 0$ by Cody–Waite range reduction and a degree-13 polynomial, written so
/// that loops over it vectorise (no library call, no branch): $x$ is clamped to
/// $[-708, 0]$ (so $e^{-708} \approx 3\cdot10^{-308}$ stands for smaller values, which only
/// ever enter sums next to terms of order one), $k = \operatorname{round}(x/\ln 2)$ by the
/// $1.5\cdot 2^{52}$ shift, $r = x - k\ln 2$ in two parts ($|r| \le \ln 2 / 2$),
/// $e^x = 2^k \sum_{i=0}^{13} r^i/i!$ (truncation $< 10^{-17}$). NaN gives NaN.
///
/// ```
/// use latent_dmp::gp::kernel::exp_nonpositive;
/// for x in [0.0, -1e-3, -0.5, -3.7, -50.0, -700.0] {
///     let rel = (exp_nonpositive(x) - x.exp()).abs() / x.exp();
///     assert!(rel < 5e-16, "{x}: {rel:e}");
/// }
/// ```
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    // fdlibm's two-part ln 2 (the high part has 32 significant bits, so k·LN2_HI is exact).
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    const C: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let nan = x.is_nan();
    let x = x.clamp(-708.0, 0.0);
    let t = x * std::f64::consts::LOG2_E + SHIFT;
    let kf = t - SHIFT;
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    // Estrin's scheme (short dependency chains, so that vector lanes pipeline).
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let q0 = (C[0] + C[1] * r) + (C[2] + C[3] * r) * r2;
    let q1 = (C[4] + C[5] * r) + (C[6] + C[7] * r) * r2;
    let q2 = (C[8] + C[9] * r) + (C[10] + C[11] * r) * r2;
    let q3 = C[12] + C[13] * r;
    let p = (q0 + q1 * r4) + (q2 + q3 * r4) * r8;
    let k = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    let scale = f64::from_bits(((k + 1023) as u64) << 52);
    if nan { f64::NAN } else { p * scale }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn exp_nonpositive_matches_std_exp() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            // dense near 0 (the kernel's range), and the whole domain
            let x: f64 = if i % 2 == 0 {
                -rng.random::<f64>() * 40.0
            } else {
                -rng.random::<f64>() * 708.0
            };
            let (a, b) = (exp_nonpositive(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 1e-15, "worst relative error {worst:e}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(-1e-300), 1.0);
        assert!(exp_nonpositive(-800.0) < 1e-300);
        assert!(exp_nonpositive(-800.0) >= 0.0);
    }

    /// The fused lower-triangle passes equal the plain full-matrix formulas.
    #[test]
    fn fused_passes_match_full_matrix_formulas() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for n in [1usize, 3, 7, 30] {
            let x = DMatrix::from_fn(n, 2, |_, _| rng.random_range(-2.0..2.0));
            let p = KernelParams {
                inverse_width: 0.7,
                rbf_variance: 1.3,
                bias_variance: 0.2,
                white_variance: 0.05,
            };
            let (mut r2, mut e, mut k) = (
                DMatrix::zeros(n, n),
                DMatrix::zeros(n, n),
                DMatrix::zeros(n, n),
            );
            train_lower_into(&p, &x, &mut r2, &mut e, &mut k);
            let kfull = p.train(&x);
            let mut r2full = DMatrix::zeros(n, n);
            sqdist_into(&x, &mut r2full);
            let efull = r2full.map(|r| (-0.5 * p.inverse_width * r).exp());
            for j in 0..n {
                for i in j..n {
                    assert!((k[(i, j)] - kfull[(i, j)]).abs() < 1e-15);
                    assert!((r2[(i, j)] - r2full[(i, j)]).abs() < 1e-14);
                    assert!((e[(i, j)] - efull[(i, j)]).abs() < 1e-15);
                }
            }
            let gm = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
            let g = &gm + gm.transpose();
            let mut gx = DMatrix::zeros(n, 2);
            let mut hbuf = Vec::new();
            let th = gradients_lower_acc(&p, &g, &r2, &e, &x, &mut gx, &mut hbuf);
            let th_full = p.param_gradient(&g, &r2full, &efull);
            let h = g.component_mul(&efull) * p.rbf_variance;
            let mut gx_full = DMatrix::zeros(n, 2);
            rbf_input_gradient_acc(p.inverse_width, &h, &x, &mut gx_full);
            for k in 0..4 {
                assert!((th[k] - th_full[k]).abs() < 1e-12 * (1.0 + th_full[k].abs()));
            }
            assert!((gx - gx_full).abs().max() < 1e-12);
        }
    }
}
