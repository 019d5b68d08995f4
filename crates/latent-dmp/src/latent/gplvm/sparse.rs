//! Sparse GPLVM with inducing points: the DTC and FITC approximations of GPmat's `fgplvm`
//! (Lawrence 2007), in $O(NM^2 + NMD)$ per evaluation.
//!
//! # Model
//! $M$ inducing inputs $X_u$ ($M \times q$) summarise the latent function. With the
//! rbf + bias part of the kernel $k_0(x, x') = \sigma_f^2 e^{-\gamma\lVert x - x'\rVert^2/2} +
//! \sigma_b^2$, $K_{uu} = k_0(X_u, X_u) + \epsilon I$ ($\epsilon = 10^{-6}$ fixed, GPmat
//! `gpUpdateKernels`), $K_{uf} = k_0(X_u, X)$ and the noise variance $\sigma^2$, the centred
//! data $Y$ ($N \times D$) have the covariance
//!
//! $$C = Q_{ff} + \Lambda, \qquad Q_{ff} = K_{fu}K_{uu}^{-1}K_{uf}, \qquad
//!   \Lambda = \begin{cases} \sigma^2 I & \text{DTC} \\
//!   \sigma^2 I + \operatorname{diag}(K_{ff} - Q_{ff}) & \text{FITC,}\end{cases}$$
//!
//! $\operatorname{diag} K_{ff} = \sigma_f^2 + \sigma_b^2$, and latent points, inducing
//! inputs and kernel parameters minimise
//!
//! $$f = \tfrac D2\log|C| + \tfrac12\operatorname{tr}(C^{-1}YY^\top) + \tfrac{ND}2\log 2\pi
//!   - \log p(X)$$
//!
//! with the prior of [`LatentPrior`] (Gaussian or simple sequence; no prior on $X_u$).
//!
//! **Noise.** The white variance of the rbf + bias + white kernel *is* the noise:
//! $\sigma^2 = \sigma_w^2$ ($\beta = 1/\sigma_w^2$), so the parameter vector and the
//! initial values are those of the full model and $M = N$, $X_u = X$ recovers the full
//! (FTC) objective up to the jitter $\epsilon$. GPmat keeps a separate precision $\beta$
//! (`options.beta`, optimised) next to the compound kernel, whose white term then lands on
//! the diagonal of $K_{uu}$ and of $K_{ff}$ (a learned jitter, redundant with $\beta$); with
//! no white term it adds the fixed $10^{-6}$ to $K_{uu}$, which is what is done here.
//!
//! # Evaluation (whitened, stable form)
//! $K_{uu} = LL^\top$ (GPmat jitter escalation on top of $\epsilon$ if needed),
//! $\Phi = L^{-1}K_{uf}$, $q_i = \lVert\phi_i\rVert^2$ (so $\lambda_i = \sigma^2 +
//! \sigma_f^2 + \sigma_b^2 - q_i$ for FITC), $\tilde A = I + \Phi\Lambda^{-1}\Phi^\top =
//! RR^\top$ (eigenvalues $\ge 1$), $\tilde E = \Phi\Lambda^{-1}Y$, $\tilde B = \tilde
//! A^{-1}\tilde E$:
//!
//! $$\log|C| = \textstyle\sum_i\log\lambda_i + \log|\tilde A|, \qquad
//!   \operatorname{tr}(C^{-1}YY^\top) = \sum_i \lVert y_i\rVert^2/\lambda_i -
//!   \lVert R^{-1}\tilde E\rVert_F^2 .$$
//!
//! Gradients of $\ell = -f$ (before the prior) with $\tilde H = D\tilde A^{-1} + \tilde
//! B\tilde B^\top$ (GPmat `gpCovGrads`, rewritten in the whitened frame):
//!
//! $$g_{\lambda_i} = \frac{-D\lambda_i + \lVert y_i\rVert^2 + \phi_i^\top\tilde H\phi_i -
//!   2\phi_i^\top\tilde B y_i}{2\lambda_i^2},$$
//! $$\frac{\partial\ell}{\partial K_{uf}} = L^{-\top}\big[(\tilde B Y^\top - \tilde H\Phi)
//!   \Lambda^{-1} - 2\,[\text{FITC}]\,\Phi\operatorname{diag}(g_\lambda)\big], \qquad
//!   \frac{\partial\ell}{\partial K_{uu}} = L^{-\top}\big[\tfrac12(DI - \tilde H) +
//!   [\text{FITC}]\,\Phi\operatorname{diag}(g_\lambda)\Phi^\top\big]L^{-1},$$
//! $$\frac{\partial\ell}{\partial\sigma_w^2} = \textstyle\sum_i g_{\lambda_i}, \qquad
//!   \text{FITC: } \frac{\partial\ell}{\partial\sigma_f^2},
//!   \frac{\partial\ell}{\partial\sigma_b^2} \mathrel{+}= \sum_i g_{\lambda_i},$$
//!
//! then through the kernel ([`crate::gp::kernel`]): $\partial k_0(a, b)/\partial a =
//! -\gamma(a - b)\,k_{\mathrm{rbf}}(a, b)$ for $X$ and $X_u$ (twice for $K_{uu}$, which is
//! symmetric), $\partial/\partial\gamma = -\tfrac12\sum G\circ K_{\mathrm{rbf}}\circ R^2$,
//! $\partial/\partial\sigma_f^2 = \sum G\circ e^{-\gamma R^2/2}$,
//! $\partial/\partial\sigma_b^2 = \sum G$.
//!
//! Parameter vector (GPmat `fgplvmExtractParam` with a sparse `gp`): `[X(:) (N·q),
//! X_u(:) (M·q), a_γ, a_σf², a_σb², a_σw²]`, column-major, kernel parameters transformed
//! ([`Transform`]).
//!
//! **Prediction** (GPmat `gpPosteriorMeanVar`): $\mu(x_*) = k_{*u}\alpha_u + \bar y$ with
//! $\alpha_u = A^{-1}K_{uf}\Lambda^{-1}Y = L^{-\top}\tilde B$, and
//! $\sigma^2(x_*) = \sigma_f^2 + \sigma_b^2 + \sigma_w^2 - k_{*u}(K_{uu}^{-1} - A^{-1})k_{u*}$
//! with $K_{uu}^{-1} - A^{-1} = L^{-\top}(I - \tilde A^{-1})L^{-1}$. This stored form cancels
//! digits in $\sigma^2$ when $K_{uu}$ is ill-conditioned (a few digits on small fitted
//! models).
//!
//! **Projection** of new poses ([`SparseGplvm::project`]): the full model's point likelihood
//! (GPmat `fgplvmOptimisePoint`) under this predictive distribution, which has the form of a
//! GP posterior on the inducing inputs ([`SparseGplvm::posterior`]).
//!
//! **Inducing inputs** start at $M$ of the initial latent points, chosen deterministically
//! ([`InducingInit`]; GPmat takes a random subset, `randperm`), and are optimised with the
//! latent points and the kernel (GPmat's default, `fixInducing = false`). Back constraints
//! and GPDM dynamics are not available with a sparse approximation.
//!
//! # Example
//! ```
//! use latent_dmp::latent::gplvm::sparse::{Approximation, SparseGplvmParams};
//! use latent_dmp::latent::gplvm::GplvmParams;
//! use latent_dmp::latent::LatentModel;
//! use latent_dmp::Sequences;
//! use nalgebra::DMatrix;
//! let y = DMatrix::from_fn(40, 3, |i, j| ((i as f64) * 0.15 + j as f64).sin());
//! let seqs = Sequences::from_stacked(y, vec![20, 20]).unwrap();
//! let x0 = DMatrix::from_fn(40, 2, |i, j| if j == 0 { (i % 20) as f64 / 19.0 - 0.5 } else { (i / 20) as f64 - 0.5 });
//! let params = SparseGplvmParams {
//!     base: GplvmParams { max_iterations: 40, ..GplvmParams::default() },
//!     approximation: Approximation::Fitc,
//!     inducing_points: 8,
//!     ..SparseGplvmParams::default()
//! };
//! let model = params.fit(&seqs, &x0, None).unwrap();
//! assert_eq!(model.inducing_inputs().shape(), (8, 2));
//! assert!(model.report().objective < model.report().initial_objective);
//! assert_eq!(model.map_to_data(model.latent_points()).unwrap().shape(), (40, 3));
//! ```
//!
//! # References
//! * N. D. Lawrence, "Learning for larger datasets with the Gaussian process latent variable
//!   model", AISTATS 2007.
//! * J. Quiñonero-Candela, C. E. Rasmussen, "A unifying view of sparse approximate Gaussian
//!   process regression", *JMLR* 6, 1939–1959, 2005.
//! * E. Snelson, Z. Ghahramani, "Sparse Gaussian processes using pseudo-inputs", NIPS 2006
//!   (FITC).
//! * GPmat `gp/gpCreate.m`, `gp/gpUpdateKernels.m`, `gp/gpUpdateAD.m`, `gp/gpLogLikelihood.m`,
//!   `gp/gpCovGrads.m`, `gp/gpPosteriorMeanVar.m`, `fgplvm/fgplvmOptions.m`,
//!   github.com/SheffieldML/GPmat.

use super::{Collapse, GplvmParams, LatentPrior};
use crate::Sequences;
use crate::gp::{KernelParams, LN_2PI, Transform, exp_nonpositive};
use crate::latent::error::{invalid, optim};
use crate::latent::{
    FitReport, LatentError, LatentModel, MapWorkspace, Method, check_latent_points, check_poses,
};
use crate::linalg::{CholeskyWorkspace, LinalgError, Op, gemm_into, syrk_lower_into};
use crate::optim::{Objective, OptimOptions, OptimReport};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Model name in errors.
const SPARSE_MODEL: &str = "sparse-gplvm";

/// Sparse approximation of the GP covariance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Approximation {
    /// Deterministic training conditional: $\Lambda = \sigma^2 I$ (GPmat `dtc`).
    Dtc,
    /// Fully independent training conditional: $\Lambda = \sigma^2 I +
    /// \operatorname{diag}(K_{ff} - Q_{ff})$ (GPmat `fitc`, default).
    #[default]
    Fitc,
}

/// How the inducing inputs are initialised from the initial latent points $X_0$.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum InducingInit {
    /// Rows $\lfloor (k + \tfrac12) N / M\rfloor$, $k = 0, \dots, M-1$, of $X_0$: evenly
    /// spaced in data order (for sequences: along time). Default. $M = N$ gives $X_u = X_0$.
    #[default]
    EvenlySpaced,
    /// k-means++ seeding on $X_0$ (first row uniform, then rows drawn with probability
    /// proportional to the squared distance to the nearest chosen row), with a seeded
    /// ChaCha8 generator.
    KMeansPlusPlus {
        /// Seed of the generator.
        seed: u64,
    },
    /// Given inducing inputs (`M × q`).
    Given(DMatrix<f64>),
}

impl InducingInit {
    /// The $M$ initial inducing inputs for initial latent points `x0` (`N × q`).
    ///
    /// ```
    /// use latent_dmp::latent::gplvm::sparse::InducingInit;
    /// use nalgebra::DMatrix;
    /// let x0 = DMatrix::from_fn(10, 1, |i, _| i as f64);
    /// let xu = InducingInit::EvenlySpaced.select(&x0, 4).unwrap();
    /// assert_eq!(xu.as_slice(), &[1.0, 3.0, 6.0, 8.0]);
    /// let km = InducingInit::KMeansPlusPlus { seed: 3 }.select(&x0, 4).unwrap();
    /// assert_eq!(km.nrows(), 4);
    /// ```
    pub fn select(&self, x0: &DMatrix<f64>, m: usize) -> Result<DMatrix<f64>, LatentError> {
        let (n, q) = x0.shape();
        if m == 0 || m > n {
            return Err(invalid(
                SPARSE_MODEL,
                "inducing_points",
                m,
                format!("between 1 and {n} (the latent points)"),
            ));
        }
        let rows: Vec<usize> = match self {
            InducingInit::EvenlySpaced => (0..m)
                .map(|k| (((2 * k + 1) * n) / (2 * m)).min(n - 1))
                .collect(),
            InducingInit::KMeansPlusPlus { seed } => kmeanspp_rows(x0, m, *seed),
            InducingInit::Given(xu) => {
                if xu.shape() != (m, q) {
                    return Err(LatentError::Shape {
                        model: SPARSE_MODEL,
                        what: "given inducing inputs",
                        found_rows: xu.nrows(),
                        found_cols: xu.ncols(),
                        expected: format!("{m}x{q} (inducing_points x latent_dim)"),
                    });
                }
                if let Some((row, col)) = crate::linalg::find_non_finite(xu) {
                    return Err(LatentError::NonFinite {
                        model: SPARSE_MODEL,
                        what: "given inducing inputs",
                        row,
                        col,
                    });
                }
                return Ok(xu.clone());
            }
        };
        Ok(DMatrix::from_fn(m, q, |k, j| x0[(rows[k], j)]))
    }
}

/// k-means++ seeding: `m` distinct rows of `x`.
fn kmeanspp_rows(x: &DMatrix<f64>, m: usize, seed: u64) -> Vec<usize> {
    let (n, q) = x.shape();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut chosen = vec![false; n];
    let mut rows = Vec::with_capacity(m);
    let first = rng.random_range(0..n);
    rows.push(first);
    chosen[first] = true;
    let sq = |a: usize, b: usize| (0..q).map(|j| (x[(a, j)] - x[(b, j)]).powi(2)).sum::<f64>();
    let mut dist: Vec<f64> = (0..n).map(|i| sq(i, first)).collect();
    while rows.len() < m {
        let total: f64 = (0..n).filter(|&i| !chosen[i]).map(|i| dist[i]).sum();
        let next = if total > 0.0 && total.is_finite() {
            let mut u = rng.random_range(0.0..total);
            let mut pick = None;
            for i in (0..n).filter(|&i| !chosen[i]) {
                if u < dist[i] {
                    pick = Some(i);
                    break;
                }
                u -= dist[i];
            }
            pick.unwrap_or_else(|| (0..n).rev().find(|&i| !chosen[i]).unwrap_or(0))
        } else {
            // All remaining rows coincide with chosen ones: take them in order.
            (0..n).find(|&i| !chosen[i]).unwrap_or(0)
        };
        chosen[next] = true;
        rows.push(next);
        for (i, d) in dist.iter_mut().enumerate() {
            *d = d.min(sq(i, next));
        }
    }
    rows
}

/// Parameters of a sparse GPLVM fit.
///
/// Defaults: the full model's [`GplvmParams`] defaults (latent dimension 2, 500 SCG
/// iterations, initial kernel $(1, 1, e^{-2}, e^{-2})$, $\mathcal N(0, I)$ prior), FITC,
/// $M = 100$ inducing points (GPmat `numActive`; $M > N$ is an error) evenly spaced in
/// data order, $K_{uu}$ jitter $10^{-6}$.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SparseGplvmParams {
    /// Shared GPLVM settings (latent dimension, optimiser, tolerances, transform, initial
    /// kernel, prior, jitter attempts). `back_constraint` and `dynamics` must be `None`.
    pub base: GplvmParams,
    /// DTC or FITC.
    pub approximation: Approximation,
    /// Number of inducing points $M$ ($1 \le M \le N$; GPmat `numActive`, default 100).
    pub inducing_points: usize,
    /// Initial inducing inputs.
    pub inducing_init: InducingInit,
    /// Fixed jitter $\epsilon$ on the diagonal of $K_{uu}$ (GPmat: $10^{-6}$).
    pub kuu_jitter: f64,
}

impl Default for SparseGplvmParams {
    fn default() -> Self {
        Self {
            base: GplvmParams::default(),
            approximation: Approximation::default(),
            inducing_points: 100,
            inducing_init: InducingInit::default(),
            kuu_jitter: 1e-6,
        }
    }
}

impl SparseGplvmParams {
    /// Check the parameters against the data and the initial latent points.
    pub fn validate(&self, seqs: &Sequences, x0: &DMatrix<f64>) -> Result<(), LatentError> {
        self.base.validate(seqs, x0)?;
        if self.base.back_constraint.is_some() {
            return Err(invalid(
                SPARSE_MODEL,
                "back_constraint",
                "Some(..)",
                "None (not available with a sparse approximation)",
            ));
        }
        if self.base.dynamics.is_some() {
            return Err(invalid(
                SPARSE_MODEL,
                "dynamics",
                "Some(..)",
                "None (not available with a sparse approximation)",
            ));
        }
        if !(self.kuu_jitter.is_finite() && self.kuu_jitter >= 0.0) {
            return Err(invalid(
                SPARSE_MODEL,
                "kuu_jitter",
                self.kuu_jitter,
                "finite and >= 0",
            ));
        }
        let n = seqs.n_points();
        if self.inducing_points == 0 || self.inducing_points > n {
            return Err(invalid(
                SPARSE_MODEL,
                "inducing_points",
                self.inducing_points,
                format!("between 1 and {n} (the latent points)"),
            ));
        }
        Ok(())
    }

    /// The method of the configuration: [`Method::SsGplvm`] with the simple sequence prior,
    /// else [`Method::Gplvm`].
    pub fn method(&self) -> Method {
        self.base.method()
    }

    /// Fit the sparse model to `seqs` from initial latent points `x0` (`N × q`).
    ///
    /// ```
    /// use latent_dmp::latent::gplvm::sparse::{Approximation, SparseGplvmParams};
    /// use latent_dmp::latent::gplvm::GplvmParams;
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let y = DMatrix::from_fn(30, 2, |i, j| ((i as f64) * 0.2 + j as f64).cos());
    /// let seqs = Sequences::from_stacked(y, vec![30]).unwrap();
    /// let x0 = DMatrix::from_fn(30, 1, |i, _| i as f64 / 29.0 - 0.5);
    /// let params = SparseGplvmParams {
    ///     base: GplvmParams { latent_dim: 1, max_iterations: 30, ..GplvmParams::default() },
    ///     approximation: Approximation::Dtc,
    ///     inducing_points: 6,
    ///     ..SparseGplvmParams::default()
    /// };
    /// let model = params.fit(&seqs, &x0, None).unwrap();
    /// assert_eq!(model.report().iterations, 30);
    /// ```
    pub fn fit(
        &self,
        seqs: &Sequences,
        x0: &DMatrix<f64>,
        observer: Option<&mut dyn crate::optim::Observer>,
    ) -> Result<SparseGplvm, LatentError> {
        let mut silent = crate::optim::Silent;
        let observer: &mut dyn crate::optim::Observer = match observer {
            Some(o) => o,
            None => &mut silent,
        };
        let mut obj = SparseObjective::new(self, seqs, x0)?;
        let p0 = obj.initial_point();
        let b = &self.base;
        let (p, report) = crate::optim::minimise_observed(
            b.optimiser,
            &mut obj,
            &p0,
            &OptimOptions {
                max_iterations: b.max_iterations,
                x_tolerance: b.x_tolerance,
                f_tolerance: b.f_tolerance,
                ..OptimOptions::default()
            },
            observer,
        )
        .map_err(optim(SPARSE_MODEL))?;
        let mut g = vec![0.0; p.len()];
        obj.evaluate(&p, Some(&mut g))?;
        let (x, xu, kernel) = obj.unpack(&p)?;
        let (alpha_u, var_w) = obj.posterior_parts();
        let ratio = kernel.rbf_variance / kernel.white_variance;
        Ok(SparseGplvm {
            method: self.method(),
            params: self.clone(),
            latent: x,
            inducing: xu,
            kernel,
            data_mean: obj.mean.clone(),
            lengths: seqs.lengths().to_vec(),
            alpha_u,
            var_w,
            jitter: obj.jitter(),
            max_fit_jitter: obj.max_jitter(),
            report,
            collapse: Collapse {
                ratio,
                threshold: b.collapse_ratio,
                collapsed: ratio < b.collapse_ratio,
            },
        })
    }
}

/// Objective and gradient of a sparse GPLVM configuration, with preallocated buffers
/// (memory $O(NM + M^2 + ND)$, never $N \times N$).
///
/// # Example
/// ```
/// use latent_dmp::latent::gplvm::sparse::{SparseGplvmParams, SparseObjective};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let y = DMatrix::from_fn(12, 3, |i, j| ((i * (j + 1)) as f64 * 0.3).sin());
/// let seqs = Sequences::from_stacked(y, vec![6, 6]).unwrap();
/// let x0 = DMatrix::from_fn(12, 2, |i, j| (i as f64 * 0.2 + j as f64).cos());
/// let params = SparseGplvmParams { inducing_points: 4, ..SparseGplvmParams::default() };
/// let mut obj = SparseObjective::new(&params, &seqs, &x0).unwrap();
/// let p = obj.initial_point();
/// assert_eq!(p.len(), 12 * 2 + 4 * 2 + 4);
/// let mut g = vec![0.0; p.len()];
/// let f = obj.evaluate(&p, Some(&mut g)).unwrap();
/// assert!(f.is_finite() && g.iter().all(|v| v.is_finite()));
/// ```
#[derive(Debug, Clone)]
pub struct SparseObjective {
    n: usize,
    m: usize,
    q: usize,
    d: usize,
    approximation: Approximation,
    transform: Transform,
    prior: LatentPrior,
    eps: f64,
    max_tries: usize,
    mean: DVector<f64>,
    y: DMatrix<f64>,
    yy: Vec<f64>,
    init: Vec<f64>,
    // buffers
    x: DMatrix<f64>,
    xu: DMatrix<f64>,
    r2uu: DMatrix<f64>,
    euu: DMatrix<f64>,
    kuu: DMatrix<f64>,
    r2uf: DMatrix<f64>,
    euf: DMatrix<f64>,
    phi: DMatrix<f64>,
    phis: DMatrix<f64>,
    lam: Vec<f64>,
    at: DMatrix<f64>,
    et: DMatrix<f64>,
    bt: DMatrix<f64>,
    ainv: DMatrix<f64>,
    ht: DMatrix<f64>,
    hphi: DMatrix<f64>,
    bty: DMatrix<f64>,
    guu: DMatrix<f64>,
    guu_t: DMatrix<f64>,
    glam: Vec<f64>,
    gx: DMatrix<f64>,
    gxu: DMatrix<f64>,
    chol_uu: CholeskyWorkspace,
    chol_a: CholeskyWorkspace,
    max_jitter: f64,
    last_error: Option<LinalgError>,
}

impl SparseObjective {
    /// Build the objective of `params` on `seqs` from initial latent points `x0` (`N × q`);
    /// validates the parameters and selects the initial inducing inputs.
    pub fn new(
        params: &SparseGplvmParams,
        seqs: &Sequences,
        x0: &DMatrix<f64>,
    ) -> Result<Self, LatentError> {
        params.validate(seqs, x0)?;
        let m = params.inducing_points;
        let xu0 = params.inducing_init.select(x0, m)?;
        let yraw = seqs.y();
        let (n, d) = yraw.shape();
        let q = params.base.latent_dim;
        let mean = DVector::from_fn(d, |j, _| yraw.column(j).sum() / n as f64);
        let mut y = yraw.clone();
        for j in 0..d {
            y.column_mut(j).add_scalar_mut(-mean[j]);
        }
        let yy: Vec<f64> = (0..n).map(|i| y.row(i).norm_squared()).collect();
        let mut init = Vec::with_capacity(n * q + m * q + 4);
        init.extend_from_slice(x0.as_slice());
        init.extend_from_slice(xu0.as_slice());
        init.extend_from_slice(
            &params
                .base
                .initial_kernel
                .to_unconstrained(params.base.transform),
        );
        let z = |r, c| DMatrix::zeros(r, c);
        Ok(Self {
            n,
            m,
            q,
            d,
            approximation: params.approximation,
            transform: params.base.transform,
            prior: params.base.prior.clone(),
            eps: params.kuu_jitter,
            max_tries: params.base.max_jitter_tries,
            mean,
            y,
            yy,
            init,
            x: z(n, q),
            xu: z(m, q),
            r2uu: z(m, m),
            euu: z(m, m),
            kuu: z(m, m),
            r2uf: z(m, n),
            euf: z(m, n),
            phi: z(m, n),
            phis: z(m, n),
            lam: vec![0.0; n],
            at: z(m, m),
            et: z(m, d),
            bt: z(m, d),
            ainv: z(m, m),
            ht: z(m, m),
            hphi: z(m, n),
            bty: z(m, n),
            guu: z(m, m),
            guu_t: z(m, m),
            glam: vec![0.0; n],
            gx: z(n, q),
            gxu: z(m, q),
            chol_uu: CholeskyWorkspace::new(m),
            chol_a: CholeskyWorkspace::new(m),
            max_jitter: 0.0,
            last_error: None,
        })
    }

    /// Number of optimised variables $Nq + Mq + 4$.
    pub fn n_params(&self) -> usize {
        self.init.len()
    }

    /// The starting parameter vector.
    pub fn initial_point(&self) -> Vec<f64> {
        self.init.clone()
    }

    /// Latent points $X$, inducing inputs $X_u$ and kernel parameters of a parameter vector.
    pub fn unpack(
        &self,
        p: &[f64],
    ) -> Result<(DMatrix<f64>, DMatrix<f64>, KernelParams), LatentError> {
        self.check_len(p)?;
        let (nq, mq) = (self.n * self.q, self.m * self.q);
        Ok((
            DMatrix::from_column_slice(self.n, self.q, &p[..nq]),
            DMatrix::from_column_slice(self.m, self.q, &p[nq..nq + mq]),
            KernelParams::from_unconstrained(&p[nq + mq..], self.transform),
        ))
    }

    /// Jitter added to $K_{uu}$ by the escalation at the last evaluation, on top of the fixed
    /// $\epsilon$ (0 if none was needed).
    pub fn jitter(&self) -> f64 {
        self.chol_uu.jitter()
    }

    /// Largest escalation jitter of any successful evaluation so far.
    pub fn max_jitter(&self) -> f64 {
        self.max_jitter
    }

    /// The linear-algebra error of the last failed evaluation, if any.
    pub fn last_error(&self) -> Option<&LinalgError> {
        self.last_error.as_ref()
    }

    fn check_len(&self, p: &[f64]) -> Result<(), LatentError> {
        if p.len() != self.init.len() {
            return Err(LatentError::Shape {
                model: SPARSE_MODEL,
                what: "parameter vector",
                found_rows: p.len(),
                found_cols: 1,
                expected: format!("{}x1", self.init.len()),
            });
        }
        Ok(())
    }

    /// $(\alpha_u, K_{uu}^{-1} - A^{-1})$ of the last gradient evaluation (prediction).
    fn posterior_parts(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let mut alpha = self.bt.clone();
        self.chol_uu.solve_upper_in_place(&mut alpha);
        // L^{-T}(I − Ã^{-1})L^{-1}
        let mut w = -&self.ainv;
        for i in 0..self.m {
            w[(i, i)] += 1.0;
        }
        self.chol_uu.solve_upper_in_place(&mut w);
        let mut wt = w.transpose();
        self.chol_uu.solve_upper_in_place(&mut wt);
        let wsym = (&wt + wt.transpose()) * 0.5;
        (alpha, wsym)
    }

    fn fail<T>(&mut self, e: LinalgError) -> Result<T, LatentError> {
        self.last_error = Some(e.clone());
        Err(e.into())
    }

    /// $f(p)$ and, if `grad` is given, $\nabla f(p)$: the likelihood's forward pass
    /// (`likelihood`), then its gradient with respect to $K_{uf}$, $K_{uu}$ and
    /// $\Lambda$ (`likelihood_gradients`), through the kernel to the latent points,
    /// the inducing inputs and the kernel parameters (`kernel_gradients`), plus the
    /// latent prior.
    pub fn evaluate(&mut self, p: &[f64], grad: Option<&mut [f64]>) -> Result<f64, LatentError> {
        self.check_len(p)?;
        if let Some(k) = p.iter().position(|v| !v.is_finite()) {
            return Err(LatentError::NonFinite {
                model: SPARSE_MODEL,
                what: "parameter vector",
                row: k,
                col: 0,
            });
        }
        let kp = self.load_parameters(p);
        let mut ll = self.likelihood(&kp)?;
        let Some(g) = grad else {
            let mut scratch = DMatrix::zeros(self.n, self.q);
            ll += self.prior.log_prob_acc(&self.x, &mut scratch);
            self.finish_ok();
            return Ok(-ll);
        };
        let sum_glam = self.likelihood_gradients();
        let gth = self.kernel_gradients(&kp, sum_glam);
        ll += self.prior.log_prob_acc(&self.x, &mut self.gx);
        let (nq, mq) = (self.n * self.q, self.m * self.q);
        for (gi, v) in g[..nq].iter_mut().zip(self.gx.iter()) {
            *gi = -v;
        }
        for (gi, v) in g[nq..nq + mq].iter_mut().zip(self.gxu.iter()) {
            *gi = -v;
        }
        let th = kp.to_array();
        for k in 0..4 {
            g[nq + mq + k] = -gth[k] * self.transform.grad_factor(th[k]);
        }
        self.finish_ok();
        Ok(-ll)
    }

    /// Copy the latent points and inducing inputs of `p` into place; its kernel parameters.
    fn load_parameters(&mut self, p: &[f64]) -> KernelParams {
        let (nq, mq) = (self.n * self.q, self.m * self.q);
        self.x.as_mut_slice().copy_from_slice(&p[..nq]);
        self.xu.as_mut_slice().copy_from_slice(&p[nq..nq + mq]);
        KernelParams::from_unconstrained(&p[nq + mq..], self.transform)
    }

    /// The forward pass: $K_{uu}$, $\Phi = L^{-1}K_{uf}$, $\Lambda$, $\tilde A$ and
    /// $\tilde B$ into the workspace; the log-likelihood without the prior.
    fn likelihood(&mut self, kp: &KernelParams) -> Result<f64, LatentError> {
        let (n, m, d) = (self.n, self.m, self.d);
        let (sf2, sb2, s2) = (kp.rbf_variance, kp.bias_variance, kp.white_variance);
        let fitc = self.approximation == Approximation::Fitc;
        // K_uu (full) and K_uf = Φ buffer before the solve.
        cross_into(
            kp,
            &self.xu,
            &self.xu,
            &mut self.r2uu,
            &mut self.euu,
            &mut self.kuu,
        );
        for i in 0..m {
            self.kuu[(i, i)] += self.eps;
        }
        cross_into(
            kp,
            &self.xu,
            &self.x,
            &mut self.r2uf,
            &mut self.euf,
            &mut self.phi,
        );
        if let Err(e) = self.chol_uu.factor(&self.kuu, self.max_tries) {
            return self.fail(e);
        }
        self.chol_uu.solve_lower_in_place(&mut self.phi);
        // Λ and Φ Λ^{-1/2}.
        let kdiag = sf2 + sb2;
        for i in 0..n {
            let col = &self.phi.as_slice()[i * m..(i + 1) * m];
            let lam = if fitc {
                let qi: f64 = col.iter().map(|v| v * v).sum();
                s2 + (kdiag - qi)
            } else {
                s2
            };
            if !(lam > 0.0 && lam.is_finite()) {
                return self.fail(LinalgError::NotPositiveDefinite {
                    size: n,
                    tries: 1,
                    last_jitter: 0.0,
                    pivot: i,
                });
            }
            self.lam[i] = lam;
            let s = lam.sqrt().recip();
            let dst = &mut self.phis.as_mut_slice()[i * m..(i + 1) * m];
            for (o, v) in dst.iter_mut().zip(col) {
                *o = v * s;
            }
        }
        // Ã = I + ΦΛ^{-1}Φᵀ (lower triangle).
        syrk_lower_into(&mut self.at, false, 1.0, &self.phis);
        for i in 0..m {
            self.at[(i, i)] += 1.0;
        }
        if let Err(e) = self.chol_a.factor(&self.at, self.max_tries) {
            return self.fail(e);
        }
        // Ẽ = ΦΛ^{-1}Y: scale Φ Λ^{-1/2} once more (kept in phis for the gradient as ΦΛ^{-1}).
        for i in 0..n {
            let s = self.lam[i].sqrt().recip();
            for v in &mut self.phis.as_mut_slice()[i * m..(i + 1) * m] {
                *v *= s;
            }
        }
        gemm_into(&mut self.et, false, 1.0, &self.phis, Op::N, &self.y, Op::N);
        self.bt.copy_from(&self.et);
        self.chol_a.solve_lower_in_place(&mut self.bt);
        let quad2 = self.bt.norm_squared();
        self.chol_a.solve_upper_in_place(&mut self.bt);
        let mut logdet = self.chol_a.log_det();
        let mut quad = -quad2;
        for i in 0..n {
            logdet += self.lam[i].ln();
            quad += self.yy[i] / self.lam[i];
        }
        let (nf, df) = (n as f64, d as f64);
        Ok(-0.5 * df * logdet - 0.5 * quad - 0.5 * nf * df * LN_2PI)
    }

    /// The gradient of the log-likelihood with respect to $K_{uf}$ (in `bty`), $K_{uu}$ (in
    /// `guu_t`) and $\Lambda$ (in `glam`), after [`Self::likelihood`]; returns
    /// $\sum_i g_{\lambda_i}$.
    fn likelihood_gradients(&mut self) -> f64 {
        let (n, m, d) = (self.n, self.m, self.d);
        let df = d as f64;
        let fitc = self.approximation == Approximation::Fitc;
        // H̃ = D Ã^{-1} + B̃B̃ᵀ.
        self.chol_a.inverse_into(&mut self.ainv);
        self.ht.copy_from(&self.ainv);
        self.ht *= df;
        gemm_into(&mut self.ht, true, 1.0, &self.bt, Op::N, &self.bt, Op::T);
        gemm_into(
            &mut self.hphi,
            false,
            1.0,
            &self.ht,
            Op::N,
            &self.phi,
            Op::N,
        );
        gemm_into(&mut self.bty, false, 1.0, &self.bt, Op::N, &self.y, Op::T);
        // g_λ and Ĝ_uf = (B̃Yᵀ − H̃Φ)Λ^{-1} − 2[FITC]Φ diag(g_λ), written into bty.
        let mut sum_glam = 0.0;
        for i in 0..n {
            let lo = i * m;
            let ph = &self.phi.as_slice()[lo..lo + m];
            let hp = &self.hphi.as_slice()[lo..lo + m];
            let by = &mut self.bty.as_mut_slice()[lo..lo + m];
            let mut s1 = 0.0;
            let mut s2b = 0.0;
            for k in 0..m {
                s1 += ph[k] * hp[k];
                s2b += ph[k] * by[k];
            }
            let lam = self.lam[i];
            let gl = (-df * lam + self.yy[i] + s1 - 2.0 * s2b) / (2.0 * lam * lam);
            self.glam[i] = gl;
            sum_glam += gl;
            let il = lam.recip();
            let c = if fitc { -2.0 * gl } else { 0.0 };
            for k in 0..m {
                by[k] = (by[k] - hp[k]) * il + c * ph[k];
            }
        }
        // Ĝ_uu = ½(D I − H̃) + [FITC] Φ diag(g_λ) Φᵀ.
        self.guu.copy_from(&self.ht);
        self.guu *= -0.5;
        for i in 0..m {
            self.guu[(i, i)] += 0.5 * df;
        }
        if fitc {
            // Φ diag(g) in hphi (no longer needed).
            for i in 0..n {
                let gl = self.glam[i];
                let lo = i * m;
                let (src, dst) = (
                    &self.phi.as_slice()[lo..lo + m],
                    &mut self.hphi.as_mut_slice()[lo..lo + m],
                );
                for (o, v) in dst.iter_mut().zip(src) {
                    *o = v * gl;
                }
            }
            gemm_into(
                &mut self.guu,
                true,
                1.0,
                &self.hphi,
                Op::N,
                &self.phi,
                Op::T,
            );
        }
        // Back to K: G_uf = L^{-T}Ĝ_uf, G_uu = L^{-T}Ĝ_uu L^{-1} (symmetrised).
        self.chol_uu.solve_upper_in_place(&mut self.bty);
        self.chol_uu.solve_upper_in_place(&mut self.guu);
        self.guu_t.tr_copy_from(&self.guu);
        self.chol_uu.solve_upper_in_place(&mut self.guu_t);
        for j in 0..m {
            for i in j + 1..m {
                let v = 0.5 * (self.guu_t[(i, j)] + self.guu_t[(j, i)]);
                self.guu_t[(i, j)] = v;
                self.guu_t[(j, i)] = v;
            }
        }
        sum_glam
    }

    /// The kernel's chain rule: gradients of the latent points (`gx`), the inducing inputs
    /// (`gxu`) and the four kernel parameters.
    fn kernel_gradients(&mut self, kp: &KernelParams, sum_glam: f64) -> [f64; 4] {
        let fitc = self.approximation == Approximation::Fitc;
        // Kernel gradients through K_uf and K_uu.
        self.gx.fill(0.0);
        self.gxu.fill(0.0);
        let th_uf = cross_gradients_acc(
            kp,
            &self.bty,
            &self.r2uf,
            &self.euf,
            &self.xu,
            &self.x,
            &mut self.gxu,
            Some(&mut self.gx),
        );
        let th_uu = cross_gradients_acc(
            kp,
            &self.guu_t,
            &self.r2uu,
            &self.euu,
            &self.xu,
            &self.xu,
            &mut self.gxu,
            None,
        );
        let mut gth = [
            th_uf[0] + th_uu[0],
            th_uf[1] + th_uu[1],
            th_uf[2] + th_uu[2],
            sum_glam,
        ];
        if fitc {
            gth[1] += sum_glam;
            gth[2] += sum_glam;
        }
        gth
    }

    fn finish_ok(&mut self) {
        self.last_error = None;
        self.max_jitter = self.max_jitter.max(self.chol_uu.jitter());
    }
}

impl Objective for SparseObjective {
    fn dim(&self) -> usize {
        self.init.len()
    }

    fn value_and_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        self.evaluate(x, Some(grad)).unwrap_or(f64::NAN)
    }
}

/// $R^2$, $E = e^{-\gamma R^2/2}$ and $K = \sigma_f^2 E + \sigma_b^2$ between the rows of `a`
/// (`P × q`) and `b` (`Q × q`), as `P × Q` matrices (one column per row of `b`).
fn cross_into(
    p: &KernelParams,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r2: &mut DMatrix<f64>,
    e: &mut DMatrix<f64>,
    k: &mut DMatrix<f64>,
) {
    let (pa, q) = a.shape();
    let pb = b.nrows();
    let (as_, bs) = (a.as_slice(), b.as_slice());
    let half_gamma = -0.5 * p.inverse_width;
    let (sf2, sb2) = (p.rbf_variance, p.bias_variance);
    let (r2s, es, ks) = (r2.as_mut_slice(), e.as_mut_slice(), k.as_mut_slice());
    for j in 0..pb {
        let lo = j * pa;
        let rc = &mut r2s[lo..lo + pa];
        rc.fill(0.0);
        for c in 0..q {
            let bj = bs[c * pb + j];
            for (r, av) in rc.iter_mut().zip(&as_[c * pa..(c + 1) * pa]) {
                let dlt = av - bj;
                *r += dlt * dlt;
            }
        }
        let ec = &mut es[lo..lo + pa];
        for (ev, r) in ec.iter_mut().zip(rc.iter()) {
            *ev = exp_nonpositive(half_gamma * r);
        }
        for (kv, ev) in ks[lo..lo + pa].iter_mut().zip(ec.iter()) {
            *kv = sf2 * ev + sb2;
        }
    }
}

/// Gradients through a cross-covariance $K(A, B)$ (`P × Q`) given $G = \partial L/\partial
/// K$: returns $(\partial L/\partial\gamma, \partial L/\partial\sigma_f^2,
/// \partial L/\partial\sigma_b^2)$ (and 0 for the white variance); adds
/// $\partial L/\partial a_p = \sum_j G_{pj}(-\gamma)(a_p - b_j)k_{\mathrm{rbf}}$ into `ga`
/// and, if given, $\partial L/\partial b_j$ into `gb`. For $K(A, A)$ with symmetric $G$
/// and `gb = None`, the input gradient is doubled (both arguments move).
#[allow(clippy::too_many_arguments)]
fn cross_gradients_acc(
    p: &KernelParams,
    g: &DMatrix<f64>,
    r2: &DMatrix<f64>,
    e: &DMatrix<f64>,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    ga: &mut DMatrix<f64>,
    mut gb: Option<&mut DMatrix<f64>>,
) -> [f64; 3] {
    let (pa, q) = a.shape();
    let pb = b.nrows();
    let (gs, rs, es) = (g.as_slice(), r2.as_slice(), e.as_slice());
    let (as_, bs) = (a.as_slice(), b.as_slice());
    let sf2 = p.rbf_variance;
    let same = gb.is_none();
    let hscale = -p.inverse_width * sf2 * if same { 2.0 } else { 1.0 };
    let (mut s_g, mut s_ge, mut s_ger2) = (0.0, 0.0, 0.0);
    let mut h = vec![0.0; pa];
    for j in 0..pb {
        let lo = j * pa;
        let (gc, rc, ec) = (&gs[lo..lo + pa], &rs[lo..lo + pa], &es[lo..lo + pa]);
        for i in 0..pa {
            let ge = gc[i] * ec[i];
            s_g += gc[i];
            s_ge += ge;
            s_ger2 += ge * rc[i];
            h[i] = hscale * ge;
        }
        for c in 0..q {
            let bj = bs[c * pb + j];
            let acol = &as_[c * pa..(c + 1) * pa];
            let gacol = &mut ga.as_mut_slice()[c * pa..(c + 1) * pa];
            let mut acc = 0.0;
            for i in 0..pa {
                let t = h[i] * (acol[i] - bj);
                gacol[i] += t;
                acc += t;
            }
            if let Some(gbm) = gb.as_deref_mut() {
                gbm.as_mut_slice()[c * pb + j] -= acc;
            }
        }
    }
    [-0.5 * sf2 * s_ger2, s_ge, s_g]
}

/// A fitted sparse GPLVM.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SparseGplvm {
    method: Method,
    params: SparseGplvmParams,
    latent: DMatrix<f64>,
    inducing: DMatrix<f64>,
    kernel: KernelParams,
    data_mean: DVector<f64>,
    lengths: Vec<usize>,
    alpha_u: DMatrix<f64>,
    var_w: DMatrix<f64>,
    jitter: f64,
    max_fit_jitter: f64,
    report: OptimReport,
    collapse: Collapse,
}

impl SparseGplvm {
    /// Shapes and values of a deserialised model (see `AnyModel::check_consistency`).
    pub(crate) fn check_consistency(&self) -> Result<(), String> {
        use crate::latent::error::{expect_finite, expect_lengths, expect_shape};
        let (n, q, d) = (
            self.latent.nrows(),
            self.latent.ncols(),
            self.data_mean.len(),
        );
        let m = self.inducing.nrows();
        if q == 0 {
            return Err("no latent dimensions".into());
        }
        if m == 0 {
            return Err("no inducing points".into());
        }
        if self.method != self.params.method() {
            return Err(format!(
                "method {:?} does not match its parameters ({:?})",
                self.method,
                self.params.method()
            ));
        }
        expect_shape("inducing inputs", &self.inducing, m, q)?;
        expect_shape("alpha_u", &self.alpha_u, m, d)?;
        expect_shape("K_uu^-1 - A^-1", &self.var_w, m, m)?;
        expect_lengths(&self.lengths, n)?;
        self.kernel.validate().map_err(|e| e.to_string())?;
        for (name, v) in [
            ("latent points", self.latent.as_slice()),
            ("inducing inputs", self.inducing.as_slice()),
            ("alpha_u", self.alpha_u.as_slice()),
            ("K_uu^-1 - A^-1", self.var_w.as_slice()),
            ("data mean", self.data_mean.as_slice()),
        ] {
            expect_finite(name, v)?;
        }
        Ok(())
    }

    /// The parameters the model was fitted with.
    pub fn params(&self) -> &SparseGplvmParams {
        &self.params
    }

    /// The approximation used.
    pub fn approximation(&self) -> Approximation {
        self.params.approximation
    }

    /// Learned inducing inputs $X_u$ (`M × q`).
    pub fn inducing_inputs(&self) -> &DMatrix<f64> {
        &self.inducing
    }

    /// Learned kernel parameters ($\sigma_w^2$ is the noise variance $\beta^{-1}$).
    pub fn kernel(&self) -> &KernelParams {
        &self.kernel
    }

    /// Mean of the training data (added back by the mapping).
    pub fn data_mean(&self) -> &DVector<f64> {
        &self.data_mean
    }

    /// Lengths of the training sequences.
    pub fn sequence_lengths(&self) -> &[usize] {
        &self.lengths
    }

    /// Which model of the family: [`Method::Gplvm`] or [`Method::SsGplvm`].
    pub fn method(&self) -> Method {
        self.method
    }

    /// What the optimiser did.
    pub fn report(&self) -> &OptimReport {
        &self.report
    }

    /// Signal-to-noise collapse check ($\sigma_f^2/\sigma_w^2$).
    pub fn collapse(&self) -> &Collapse {
        &self.collapse
    }

    /// Escalation jitter added to $K_{uu}$ (beyond the fixed $\epsilon$) at the final point.
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Largest escalation jitter of any evaluation of the fit.
    pub fn max_fit_jitter(&self) -> f64 {
        self.max_fit_jitter
    }

    fn check_points(&self, z: &DMatrix<f64>) -> Result<(), LatentError> {
        if z.ncols() != self.latent.ncols() {
            return Err(LatentError::Shape {
                model: SPARSE_MODEL,
                what: "latent points",
                found_rows: z.nrows(),
                found_cols: z.ncols(),
                expected: format!("any x {}", self.latent.ncols()),
            });
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(z) {
            return Err(LatentError::NonFinite {
                model: SPARSE_MODEL,
                what: "latent points",
                row,
                col,
            });
        }
        Ok(())
    }

    fn k_zu(&self, z: &DMatrix<f64>) -> DMatrix<f64> {
        self.kernel.cross(z, &self.inducing)
    }

    /// Posterior mean $k_{*u}\alpha_u + \bar y$ at latent points `z` (`P × q`), `P × D`.
    pub fn try_map_to_data(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        self.check_points(z)?;
        let kzu = self.k_zu(z);
        let mut mu = crate::linalg::matmul(&kzu, Op::N, &self.alpha_u, Op::N);
        for j in 0..mu.ncols() {
            mu.column_mut(j).add_scalar_mut(self.data_mean[j]);
        }
        Ok(mu)
    }

    /// Posterior variance $\sigma_f^2 + \sigma_b^2 + \sigma_w^2 - k_{*u}(K_{uu}^{-1} -
    /// A^{-1})k_{u*}$ at latent points `z` (the same for every output dimension).
    pub fn try_predictive_variance(&self, z: &DMatrix<f64>) -> Result<DVector<f64>, LatentError> {
        self.check_points(z)?;
        let kzu = self.k_zu(z);
        let kw = crate::linalg::matmul(&kzu, Op::N, &self.var_w, Op::N);
        let kdiag = self.kernel.diag();
        Ok(DVector::from_fn(z.nrows(), |i, _| {
            kdiag - kzu.row(i).dot(&kw.row(i))
        }))
    }

    /// The sparse predictive distribution as a [`GpPosterior`](crate::gp::GpPosterior)
    /// conditioned on the inducing inputs: $\mu(x) = k_{xu}\alpha_u + \bar y$,
    /// $\sigma^2(x) = k(x, x) - k_{xu}(K_{uu}^{-1} - A^{-1})k_{ux}$ — the same values as
    /// [`SparseGplvm::try_map_to_data`] and [`SparseGplvm::try_predictive_variance`], with the
    /// posterior's point likelihood and its gradient.
    pub fn posterior(&self) -> Result<crate::gp::GpPosterior, LatentError> {
        Ok(crate::gp::GpPosterior::from_parts(
            self.inducing.clone(),
            self.kernel,
            self.data_mean.clone(),
            self.alpha_u.clone(),
            self.var_w.clone(),
            self.jitter,
        )?)
    }

    /// Project new poses `y` (`M × D`) into the latent space (`M × q`): for each pose the
    /// latent point maximising the point likelihood under the sparse predictive distribution
    /// (+ the $\mathcal N(0, I)$ prior where configured), by netlab SCG from the training
    /// latent point whose reconstruction is nearest. Same objective as
    /// [`Gplvm::project`](super::Gplvm::project), with the inducing inputs, $\alpha_u$ and
    /// $K_{uu}^{-1} - A^{-1}$ in place of the training inputs, $\alpha$ and $K^{-1}$.
    ///
    /// # Errors
    /// [`LatentError::Shape`] if `y` does not have $D$ columns, [`LatentError::NonFinite`] for
    /// a NaN or infinite entry, an optimiser error for unusable `opts`.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::gplvm::sparse::SparseGplvmParams;
    /// use latent_dmp::latent::gplvm::{GplvmParams, ProjectionOptions};
    /// use latent_dmp::latent::LatentModel;
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let y = DMatrix::from_fn(24, 3, |i, j| ((i as f64) * 0.3 + j as f64).sin());
    /// let seqs = Sequences::from_stacked(y.clone(), vec![12, 12]).unwrap();
    /// let x0 = DMatrix::from_fn(24, 2, |i, j| {
    ///     if j == 0 { (i % 12) as f64 / 11.0 - 0.5 } else { (i / 12) as f64 - 0.5 }
    /// });
    /// let params = SparseGplvmParams {
    ///     base: GplvmParams { max_iterations: 50, ..GplvmParams::default() },
    ///     inducing_points: 8,
    ///     ..SparseGplvmParams::default()
    /// };
    /// let model = params.fit(&seqs, &x0, None).unwrap();
    /// let z = model.project(&y.rows(5, 1).into_owned(), &ProjectionOptions::default()).unwrap();
    /// let back = model.map_to_data(&z).unwrap();
    /// assert!((back.row(0) - y.row(5)).norm() < 0.1 * y.row(5).norm());
    /// ```
    pub fn project(
        &self,
        y: &DMatrix<f64>,
        opts: &crate::latent::ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        let posterior = self.posterior()?;
        let recon = self.try_map_to_data(&self.latent)?;
        let gaussian = matches!(self.params.base.prior, LatentPrior::Gaussian);
        super::project::project_poses(&posterior, &self.latent, &recon, y, gaussian, opts)
    }
}

impl LatentModel for SparseGplvm {
    fn name(&self) -> &'static str {
        self.method.name()
    }

    fn latent_dim(&self) -> usize {
        self.latent.ncols()
    }

    fn data_dim(&self) -> usize {
        self.data_mean.len()
    }

    fn latent_points(&self) -> &DMatrix<f64> {
        &self.latent
    }

    /// Posterior mean through the inducing points, $k(Z_*, X_u)\alpha_u + \bar y$ with
    /// $k(Z_*, X_u)$ in the workspace.
    fn map_into(
        &self,
        z: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        work: &mut MapWorkspace,
    ) -> Result<(), LatentError> {
        check_latent_points(self, z)?;
        crate::gp::posterior::posterior_mean_into(
            &self.inducing,
            &self.kernel,
            &self.alpha_u,
            &self.data_mean,
            z,
            &mut work.cross,
            out,
        );
        Ok(())
    }

    fn map_to_data(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        check_latent_points(self, z)?;
        self.try_map_to_data(z)
    }

    /// Posterior variance including bias and noise.
    fn predictive_variance(&self, z: &DMatrix<f64>) -> Result<Option<DVector<f64>>, LatentError> {
        check_latent_points(self, z)?;
        Ok(Some(self.try_predictive_variance(z)?))
    }

    /// [`SparseGplvm::project`].
    fn project(
        &self,
        y: &DMatrix<f64>,
        opts: &crate::latent::ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        check_poses(self, y)?;
        SparseGplvm::project(self, y, opts)
    }

    fn projection_kind(&self) -> &'static str {
        "sparse-gplvm-projection"
    }

    fn fit_report(&self) -> FitReport {
        FitReport {
            stop: Some(self.report.stop.clone()),
            iterations: self.report.iterations,
            objective: self.report.objective,
            collapsed: self.collapse.collapsed,
        }
    }

    /// The template of the simple sequence prior (SS-GPLVM only).
    fn sequence_template(&self) -> Option<&DMatrix<f64>> {
        match (&self.params.base.prior, self.method) {
            (LatentPrior::SimpleSequence(p), Method::SsGplvm) => Some(p.template.matrix()),
            _ => None,
        }
    }
}
