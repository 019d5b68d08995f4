//! The GPLVM objective $f = -\log p(Y, X \mid \theta)$ and its gradient (GPmat
//! `fgplvmObjective` / `fgplvmGradient`, ftc).
//!
//! With $M = Y - \mathbf 1\bar y^\top$ (centred, not scaled; output scales fixed to 1) and
//! $K = K(X, X)$ of the rbf + bias + white kernel:
//!
//! $$f(X, \theta) = \tfrac D2\log|K| + \tfrac12\operatorname{tr}(K^{-1}MM^\top) +
//!   \tfrac{ND}{2}\log 2\pi - \log p(X),$$
//!
//! $\log p(X)$ the latent prior ([`LatentPrior`]) or, with dynamics, the
//! GPDM term ([`GpdmDynamics`](super::GpdmDynamics)) instead. Gradients through
//! $G = \partial\log p(M\mid K)/\partial K = \tfrac12(\alpha\alpha^\top - DK^{-1})$,
//! $\alpha = K^{-1}M$:
//!
//! $$\frac{\partial \log p}{\partial x_i} = -2\gamma\sum_j G_{ij}K^{\mathrm{rbf}}_{ij}(x_i - x_j),
//!   \qquad \frac{\partial\log p}{\partial a_k} = \frac{d\theta_k}{da_k}\frac{\partial \log p}{\partial\theta_k}$$
//!
//! for the unconstrained kernel variables $a_k$ (see [`Transform`]).
//!
//! Parameter vector (GPmat `fgplvmExtractParam`): `[X(:) column-major (N·q), a_γ, a_σf², a_σb²,
//! a_σw²]`, or with back constraints `[A(:) column-major (N·q), b (q), a_γ, ...]`.
//!
//! One evaluation at $N = 99$, $D = 57$, $q = 2$ costs about $N^3 + 3N^2D$ flops (Cholesky,
//! inverse, two triangular solves, one rank-$D$ update) and $N(N-1)/2$ exponentials; all
//! buffers are allocated once in [`GplvmObjective::new`]. Values and gradients of the last
//! evaluated point are cached.
//!
//! # References
//! * N. D. Lawrence, "Probabilistic non-linear principal component analysis with Gaussian
//!   process latent variable models", *JMLR* 6, 1783–1816, 2005.
//! * GPmat `fgplvm/fgplvmLogLikelihood.m`, `fgplvmLogLikeGradients.m`,
//!   `gp/gpLogLikeGradients.m`.

use super::MODEL;
use super::back::BackConstraint;
use super::dynamics::DynamicsTerm;
use super::{GplvmParams, LatentError, LatentPrior};
use crate::Sequences;
use crate::gp::{
    GaussianLikelihood, KernelParams, Transform, gradients_lower_acc, train_lower_into,
};
use crate::linalg::{LinalgError, Op, gemm_into};
use crate::optim::Objective;
use nalgebra::DMatrix;

/// Objective and gradient of a GPLVM configuration, with preallocated buffers.
///
/// # Example
/// ```
/// use latent_dmp::latent::gplvm::{GplvmObjective, GplvmParams};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let y = DMatrix::from_fn(10, 3, |i, j| ((i * (j + 1)) as f64 * 0.3).sin());
/// let seqs = Sequences::from_stacked(y, vec![5, 5]).unwrap();
/// let x0 = DMatrix::from_fn(10, 2, |i, j| (i as f64 * 0.2 + j as f64).cos());
/// let mut obj = GplvmObjective::new(&GplvmParams::default(), &seqs, &x0).unwrap();
/// let p = obj.initial_point();
/// let mut g = vec![0.0; p.len()];
/// let f = obj.evaluate(&p, Some(&mut g)).unwrap();
/// assert!(f.is_finite() && g.iter().all(|v| v.is_finite()));
/// ```
#[derive(Debug, Clone)]
pub struct GplvmObjective {
    n: usize,
    q: usize,
    transform: Transform,
    prior: LatentPrior,
    m: DMatrix<f64>,
    dynamics: Option<DynamicsTerm>,
    kbc: Option<DMatrix<f64>>,
    init: Vec<f64>,
    // buffers
    x: DMatrix<f64>,
    a: DMatrix<f64>,
    r2: DMatrix<f64>,
    e: DMatrix<f64>,
    hbuf: Vec<f64>,
    gx: DMatrix<f64>,
    ga: DMatrix<f64>,
    gl: GaussianLikelihood,
    last_error: Option<LinalgError>,
    back_jitter: f64,
    max_jitter: f64,
}

impl GplvmObjective {
    /// Build the objective of `params` on `seqs`, starting from latent points `x0` (`N × q`).
    /// Validates the parameters; computes the constant parts (centred data, back-constraint
    /// kernel and its interpolating weights, the frozen dynamics bias).
    pub fn new(
        params: &GplvmParams,
        seqs: &Sequences,
        x0: &DMatrix<f64>,
    ) -> Result<Self, LatentError> {
        params.validate(seqs, x0)?;
        let y = seqs.y();
        let (n, d) = y.shape();
        let q = params.latent_dim;
        let mut m = y.clone();
        for j in 0..d {
            let mean = y.column(j).sum() / n as f64;
            m.column_mut(j).add_scalar_mut(-mean);
        }
        let tries = params.max_jitter_tries;
        let dynamics = params.dynamics.map(|dynp| {
            let bias = super::GpdmDynamics::bias_from(x0, seqs);
            DynamicsTerm::new(dynp, bias, seqs, q, tries)
        });
        let mut init = Vec::with_capacity(n * q + q + 4);
        let mut back_jitter = 0.0;
        let kbc = match params.back_constraint {
            Some(bc) => {
                let kbc = bc.kernel(y);
                let (a, b, jit) = BackConstraint::interpolate(&kbc, x0)?;
                back_jitter = jit;
                init.extend_from_slice(a.as_slice());
                init.extend_from_slice(&b);
                Some(kbc)
            }
            None => {
                init.extend_from_slice(x0.as_slice());
                None
            }
        };
        init.extend_from_slice(&params.initial_kernel.to_unconstrained(params.transform));
        Ok(Self {
            n,
            q,
            transform: params.transform,
            prior: params.prior.clone(),
            m,
            dynamics,
            kbc,
            init,
            x: DMatrix::zeros(n, q),
            a: DMatrix::zeros(n, q),
            r2: DMatrix::zeros(n, n),
            e: DMatrix::zeros(n, n),
            hbuf: vec![0.0; n],
            gx: DMatrix::zeros(n, q),
            ga: DMatrix::zeros(n, q),
            gl: GaussianLikelihood::new(n, d).with_max_tries(tries),
            last_error: None,
            back_jitter,
            max_jitter: 0.0,
        })
    }

    /// Number of optimised variables.
    pub fn n_params(&self) -> usize {
        self.init.len()
    }

    /// The starting parameter vector (from `x0` and the initial kernel).
    pub fn initial_point(&self) -> Vec<f64> {
        self.init.clone()
    }

    /// Whether the latent points are back-constrained.
    pub fn is_back_constrained(&self) -> bool {
        self.kbc.is_some()
    }

    /// Latent points $X$ and kernel parameters encoded by a parameter vector.
    pub fn unpack(&self, p: &[f64]) -> Result<(DMatrix<f64>, KernelParams), LatentError> {
        self.check_len(p)?;
        let nq = self.n * self.q;
        let x = match &self.kbc {
            None => DMatrix::from_column_slice(self.n, self.q, &p[..nq]),
            Some(kbc) => {
                let a = DMatrix::from_column_slice(self.n, self.q, &p[..nq]);
                let mut x = kbc * a;
                for j in 0..self.q {
                    x.column_mut(j).add_scalar_mut(p[nq + j]);
                }
                x
            }
        };
        let kp = KernelParams::from_unconstrained(&p[p.len() - 4..], self.transform);
        Ok((x, kp))
    }

    /// Back-constraint weights $(A, b)$ encoded by a parameter vector, if back-constrained.
    pub fn back_weights(&self, p: &[f64]) -> Option<(DMatrix<f64>, Vec<f64>)> {
        let nq = self.n * self.q;
        self.kbc.as_ref().map(|_| {
            (
                DMatrix::from_column_slice(self.n, self.q, &p[..nq]),
                p[nq..nq + self.q].to_vec(),
            )
        })
    }

    /// Frozen GPDM bias, if the objective has dynamics.
    pub fn dynamics_bias(&self) -> Option<Vec<f64>> {
        self.dynamics.as_ref().map(|d| d.bias.clone())
    }

    /// Jitter added to $K$ at the last evaluation (0 if none was needed).
    pub fn jitter(&self) -> f64 {
        self.gl.jitter()
    }

    /// Jitter added to the dynamics covariance at the last evaluation.
    pub fn dynamics_jitter(&self) -> f64 {
        self.dynamics.as_ref().map_or(0.0, |d| d.jitter())
    }

    /// Largest jitter added to $K$ or to the dynamics covariance by any successful
    /// evaluation so far.
    pub fn max_jitter(&self) -> f64 {
        self.max_jitter
    }

    /// Jitter needed to interpolate the initial points through the back constraint.
    pub fn back_jitter(&self) -> f64 {
        self.back_jitter
    }

    /// The linear-algebra error of the last failed evaluation, if any.
    pub fn last_error(&self) -> Option<&LinalgError> {
        self.last_error.as_ref()
    }

    fn check_len(&self, p: &[f64]) -> Result<(), LatentError> {
        if p.len() != self.init.len() {
            return Err(LatentError::Shape {
                model: MODEL,
                what: "parameter vector",
                found_rows: p.len(),
                found_cols: 1,
                expected: format!("{}x1", self.init.len()),
            });
        }
        Ok(())
    }

    /// $f(p)$ and, if `grad` is given, $\nabla f(p)$.
    pub fn evaluate(&mut self, p: &[f64], grad: Option<&mut [f64]>) -> Result<f64, LatentError> {
        self.check_len(p)?;
        if p.iter().any(|v| !v.is_finite()) {
            let k = p.iter().position(|v| !v.is_finite()).unwrap_or(0);
            return Err(LatentError::NonFinite {
                model: MODEL,
                what: "parameter vector",
                row: k,
                col: 0,
            });
        }
        let (n, q) = (self.n, self.q);
        let nq = n * q;
        // Latent points.
        match &self.kbc {
            None => self.x.as_mut_slice().copy_from_slice(&p[..nq]),
            Some(kbc) => {
                self.a.as_mut_slice().copy_from_slice(&p[..nq]);
                gemm_into(&mut self.x, false, 1.0, kbc, Op::N, &self.a, Op::N);
                for j in 0..q {
                    self.x.column_mut(j).add_scalar_mut(p[nq + j]);
                }
            }
        }
        let kp = KernelParams::from_unconstrained(&p[p.len() - 4..], self.transform);
        // Lower triangles of R², E = exp(−γR²/2) and K (all that the factorisation reads).
        train_lower_into(&kp, &self.x, &mut self.r2, &mut self.e, self.gl.k_mut());
        let want = grad.is_some();
        let mut ll = match self.gl.evaluate(&self.m, want) {
            Ok(v) => v,
            Err(e) => {
                self.last_error = Some(e.clone());
                return Err(e.into());
            }
        };
        let mut gth = [0.0; 4];
        if want {
            self.gx.fill(0.0);
            gth = gradients_lower_acc(
                &kp,
                self.gl.dk(),
                &self.r2,
                &self.e,
                &self.x,
                &mut self.gx,
                &mut self.hbuf,
            );
        }
        // Latent prior or dynamics.
        if let Some(dynt) = self.dynamics.as_mut() {
            let g = if want { Some(&mut self.gx) } else { None };
            match dynt.log_lik_acc(&self.x, g) {
                Ok(v) => ll += v,
                Err(e) => {
                    self.last_error = Some(e.clone());
                    return Err(e.into());
                }
            }
        } else if want {
            ll += self.prior.log_prob_acc(&self.x, &mut self.gx);
        } else {
            let mut scratch = DMatrix::zeros(n, q);
            ll += self.prior.log_prob_acc(&self.x, &mut scratch);
        }
        if let Some(g) = grad {
            match &self.kbc {
                None => {
                    for (gi, v) in g[..nq].iter_mut().zip(self.gx.iter()) {
                        *gi = -v;
                    }
                }
                Some(kbc) => {
                    // K_bc symmetric: ∂/∂A = K_bc ∂/∂X.
                    gemm_into(&mut self.ga, false, -1.0, kbc, Op::T, &self.gx, Op::N);
                    g[..nq].copy_from_slice(self.ga.as_slice());
                    for j in 0..q {
                        g[nq + j] = -self.gx.column(j).sum();
                    }
                }
            }
            let off = p.len() - 4;
            let th = kp.to_array();
            for k in 0..4 {
                g[off + k] = -gth[k] * self.transform.grad_factor(th[k]);
            }
        }
        self.last_error = None;
        self.max_jitter = self
            .max_jitter
            .max(self.gl.jitter())
            .max(self.dynamics_jitter());
        Ok(-ll)
    }
}

impl Objective for GplvmObjective {
    fn dim(&self) -> usize {
        self.init.len()
    }

    fn value_and_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        self.evaluate(x, Some(grad)).unwrap_or(f64::NAN)
    }
}
