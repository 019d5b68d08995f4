//! Log marginal likelihood of an exact GP with a given covariance, in preallocated buffers.
//!
//! For targets $M$ ($n \times d$, one GP per column sharing $K$):
//!
//! $$\log p(M \mid K) = -\tfrac d2 \log|K| - \tfrac12 \operatorname{tr}(K^{-1} M M^\top) -
//!   \tfrac{n d}{2}\log 2\pi,$$
//! $$\alpha = K^{-1} M, \qquad
//!   \frac{\partial \log p}{\partial K} = \tfrac12\big(\alpha\alpha^\top - d\,K^{-1}\big),
//!   \qquad \frac{\partial \log p}{\partial M} = -\alpha .$$
//!
//! Value only: from $K = LL^\top$ (GPmat jitter escalation), $W = L^{-1}M$,
//! $\operatorname{tr}(K^{-1}MM^\top) = \lVert W\rVert_F^2$. With the gradient: $K^{-1}$ and
//! $\log|K|$ from [`SpdInverseWorkspace`] (the same
//! jitter escalation; the arithmetic of `potrf` + `potri` arranged as matrix products),
//! $\alpha = K^{-1}M$, $\operatorname{tr}(K^{-1}MM^\top) = \sum_{ij}\alpha_{ij}M_{ij}$
//! (about $n^3 + 3n^2 d$ flops).
//!
//! # References
//! * GPmat `gp/gpLogLikelihood.m`, `gp/gpLogLikeGradients.m`, `ndlutil/pdinv.m`,
//!   `ndlutil/jitChol.m`.
//! * C. E. Rasmussen and C. K. I. Williams, *Gaussian Processes for Machine Learning*, MIT
//!   Press 2006, §2.2 and §5.4.1.

use crate::linalg::{
    CholeskyWorkspace, LinalgError, Op, SpdInverseWorkspace, gemm_into, mirror_lower,
    syrk_lower_into,
};
use nalgebra::DMatrix;

/// $\log 2\pi$.
pub const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Buffers and results of [`GaussianLikelihood::evaluate`].
///
/// # Example
/// ```
/// use latent_dmp::gp::GaussianLikelihood;
/// use nalgebra::DMatrix;
/// let mut gl = GaussianLikelihood::new(1, 1);
/// gl.k_mut()[(0, 0)] = 2.0;
/// let m = DMatrix::from_element(1, 1, 1.0);
/// let ll = gl.evaluate(&m, true).unwrap();
/// let expect = -0.5 * (2f64).ln() - 0.25 - 0.5 * (2.0 * std::f64::consts::PI).ln();
/// assert!((ll - expect).abs() < 1e-14);
/// assert!((gl.alpha()[(0, 0)] - 0.5).abs() < 1e-15);
/// ```
#[derive(Debug, Clone)]
pub struct GaussianLikelihood {
    n: usize,
    d: usize,
    k: DMatrix<f64>,
    chol: CholeskyWorkspace,
    spd: SpdInverseWorkspace,
    jitter: f64,
    alpha: DMatrix<f64>,
    gk: DMatrix<f64>,
    max_tries: usize,
}

impl GaussianLikelihood {
    /// Buffers for an `n × n` covariance and `n × d` targets.
    pub fn new(n: usize, d: usize) -> Self {
        Self {
            n,
            d,
            k: DMatrix::zeros(n, n),
            chol: CholeskyWorkspace::new(n),
            spd: SpdInverseWorkspace::new(n),
            jitter: 0.0,
            alpha: DMatrix::zeros(n, d),
            gk: DMatrix::zeros(n, n),
            max_tries: crate::linalg::Cholesky::DEFAULT_MAX_TRIES,
        }
    }

    /// Set the number of Cholesky attempts (GPmat: 10).
    pub fn with_max_tries(mut self, tries: usize) -> Self {
        self.max_tries = tries.max(1);
        self
    }

    /// The covariance buffer, to be filled (at least its lower triangle) before
    /// [`evaluate`](Self::evaluate).
    pub fn k_mut(&mut self) -> &mut DMatrix<f64> {
        &mut self.k
    }

    /// The covariance buffer.
    pub fn k(&self) -> &DMatrix<f64> {
        &self.k
    }

    /// $\log p(M\mid K)$; with `gradient`, also $\alpha$, $K^{-1}$ and $\partial\log p/\partial K$.
    pub fn evaluate(&mut self, m: &DMatrix<f64>, gradient: bool) -> Result<f64, LinalgError> {
        if m.shape() != (self.n, self.d) {
            return Err(LinalgError::Shape(format!(
                "targets {}x{} for a likelihood of size {}x{}",
                m.nrows(),
                m.ncols(),
                self.n,
                self.d
            )));
        }
        let (n, d) = (self.n as f64, self.d as f64);
        let (logdet, quad) = if gradient {
            // K^{-1} is needed for the gradient anyway: α = K^{-1}M by one product is cheaper
            // than two triangular solves at these sizes.
            self.jitter = self.spd.invert(&self.k, self.max_tries)?;
            let kinv = self.spd.inverse();
            gemm_into(&mut self.alpha, false, 1.0, kinv, Op::N, m, Op::N);
            // gK = ½ αα^T − (d/2) K^{-1}, lower triangle only.
            syrk_lower_into(&mut self.gk, false, 0.5, &self.alpha);
            let nn = self.n;
            let (gs, ks) = (self.gk.as_mut_slice(), kinv.as_slice());
            for j in 0..nn {
                for (gv, kv) in gs[j * nn + j..(j + 1) * nn]
                    .iter_mut()
                    .zip(&ks[j * nn + j..(j + 1) * nn])
                {
                    *gv -= 0.5 * d * kv;
                }
            }
            (self.spd.log_det(), self.alpha.dot(m))
        } else {
            self.jitter = self.chol.factor(&self.k, self.max_tries)?;
            self.alpha.copy_from(m);
            self.chol.solve_lower_in_place(&mut self.alpha);
            let quad = self.alpha.norm_squared();
            self.chol.solve_upper_in_place(&mut self.alpha);
            (self.chol.log_det(), quad)
        };
        Ok(-0.5 * d * logdet - 0.5 * quad - 0.5 * n * d * LN_2PI)
    }

    /// Jitter added by the last factorisation.
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// $\partial \log p/\partial K$ as a full symmetric matrix (a copy).
    pub fn dk_full(&self) -> DMatrix<f64> {
        let mut g = self.gk.clone();
        mirror_lower(&mut g);
        g
    }

    /// $\alpha = K^{-1}M$ (after a gradient evaluation).
    pub fn alpha(&self) -> &DMatrix<f64> {
        &self.alpha
    }

    /// $K^{-1}$ (after a gradient evaluation).
    pub fn kinv(&self) -> &DMatrix<f64> {
        self.spd.inverse()
    }

    /// $\partial \log p/\partial K$ (after a gradient evaluation). The matrix is symmetric
    /// and only its **lower triangle** (diagonal included) is written; see
    /// [`dk_full`](Self::dk_full).
    pub fn dk(&self) -> &DMatrix<f64> {
        &self.gk
    }
}
