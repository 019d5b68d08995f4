//! Generative topographic mapping (GTM): a constrained Gaussian mixture on a 2-D latent grid.
//!
//! # Model
//! $K = k^2$ latent nodes $x_k$ on a regular $k \times k$ grid over $[-1, 1]^2$ and
//! $M = m^2$ Gaussian basis functions with centres $\mu_j$ on an $m \times m$ grid over
//! $[-1, 1]^2$ and common variance $\sigma^2 = s \cdot \overline{d^2_{\mathrm{nn}}}$ (netlab
//! `rbfsetfw`: $s$ times the mean squared distance of a centre to its nearest neighbour; ugtm
//! `computeWidth`), give the basis row
//!
//! $$ \phi(x) = \big[\exp(-\lVert x - \mu_1 \rVert^2 / 2\sigma^2), \dots,
//!    \exp(-\lVert x - \mu_M \rVert^2 / 2\sigma^2),\ 1\big] \in \mathbb{R}^{M+1} $$
//!
//! (last entry: bias). The mapping is $y(x) = \phi(x) W$ with $W \in \mathbb{R}^{(M+1)\times D}$,
//! and the data density is
//! $p(y) = \frac1K \sum_k \mathcal{N}(y \mid \phi(x_k) W, \beta^{-1} I_D)$.
//!
//! # Initialisation (netlab `gtminit`, sample type `'regular'`)
//! With the covariance eigenpairs $(\lambda_i, u_i)$ of the data ($N-1$ normalisation) and the
//! grid standardised column-wise ($\tilde X$, zero mean, unit sample standard deviation),
//! the RBF weights solve the least-squares problem
//! $\Phi_{\text{rbf}} W_{\text{rbf}} \approx \tilde X A^\top$, $A = [u_1 \sqrt{\lambda_1},\ u_2 \sqrt{\lambda_2}]$,
//! and the bias row is the data mean. The sign of each eigenvector is fixed so that its entry
//! of largest magnitude is positive (this only mirrors the map). The noise variance starts at
//! $\beta^{-1} = \min\big(\tfrac12\, \overline{\min_{l \ne k} \lVert c_k - c_l \rVert^2},\ \lambda_3\big)$
//! with $c_k = \phi(x_k) W$ (netlab; the $\lambda_3$ term only when $D > 2$).
//!
//! # EM (Bishop, Svensén & Williams 1998; netlab `gtmem`; ugtm `optimize`)
//! * E-step, in the log domain: $\log \rho_{nk} = \tfrac D2 \log\tfrac{\beta}{2\pi}
//!   {}- \tfrac\beta2 \lVert y_n - c_k \rVert^2$, responsibilities
//!   $R_{nk} = \exp(\log\rho_{nk} - \operatorname{logsumexp}_l \log \rho_{nl})$,
//!   log-likelihood
//!   $\mathcal L = \sum_n \big(\operatorname{logsumexp}_k \log\rho_{nk} - \log K\big)$.
//! * M-step: $(\Phi^\top G \Phi + \tfrac{\lambda}{\beta} I)\, W = \Phi^\top R^\top Y$ with
//!   $G = \operatorname{diag}(\sum_n R_{nk})$, then
//!   $\beta^{-1} = \frac{1}{ND} \sum_{n,k} R_{nk} \lVert y_n - \phi(x_k) W \rVert^2$ with the new
//!   $W$.
//!
//! The weight regulariser $\lambda$ is a Gaussian prior of precision $\lambda$ on every entry of
//! $W$ (bias included, as in netlab and ugtm), so EM increases the *penalised* log-likelihood
//! $\mathcal L - \tfrac\lambda2 \lVert W \rVert_F^2$ monotonically (an ECM: $W$ given the old
//! $\beta$, then $\beta$ given the new $W$); with $\lambda = 0$ it is $\mathcal L$ itself. Both are
//! kept per iteration ([`Gtm::log_likelihood_history`], [`Gtm::penalised_history`]).
//!
//! Stopping (ugtm): after `max_iterations` M-steps, or once the change of the mean log-likelihood
//! per point, $|\Delta \mathcal L| / N$, was at most `tol` in `converged_after` consecutive
//! iterations. The responsibilities and latent points are those of the final parameters.
//!
//! # Latent positions and mapping
//! The latent point of $y_n$ is the posterior mean $\sum_k R_{nk} x_k$ (default) or the mode
//! $x_{\arg\max_k R_{nk}}$ ([`GtmLatentPosition`]). The generative mapping $y = \phi(x) W$ is
//! evaluated at *any* latent point, not only at grid nodes. The predictive variance is the
//! constant noise variance $\beta^{-1}$ of every mixture component.
//!
//! # Defaults
//! $k = 16$, $m = 4$, $s = 0.3$, $\lambda = 0.1$, 200 iterations, tolerance $10^{-4}$ on four
//! consecutive iterations: the ugtm defaults (`runGTM`). Initial $\beta$ and the
//! least-squares start follow netlab `gtminit`.
//!
//! # References
//! * C. M. Bishop, M. Svensén, C. K. I. Williams, "GTM: The Generative Topographic Mapping",
//!   Neural Computation 10(1), 215–234, 1998.
//! * I. T. Nabney, *NETLAB*, Springer 2002 (`gtm.m`, `gtminit.m`, `gtmem.m`, `rbfsetfw.m`).
//! * H. A. Gaspar, ugtm (`ugtm/ugtm_gtm.py`, `ugtm/ugtm_core.py`).

use super::error::{LatentError, invalid};
use super::{
    FitReport, LatentModel, MapWorkspace, Method, ProjectionOptions, StopReason,
    check_latent_points, check_poses, shape_output,
};
use crate::Sequences;
use crate::linalg::{self, Op};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

const MODEL: &str = "gtm";

/// How a data point is placed in the latent space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GtmLatentPosition {
    /// Posterior mean $\sum_k R_{nk} x_k$ (the usual GTM output).
    #[default]
    Mean,
    /// Posterior mode: the grid node of largest responsibility.
    Mode,
}

/// Parameters of [`Gtm::fit`]; defaults are ugtm's `runGTM`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GtmParams {
    /// Latent grid side $k$ ($K = k^2$ nodes). Default 16. At least 2.
    pub grid_size: usize,
    /// RBF grid side $m$ ($M = m^2$ basis functions). Default 4. At least 2.
    pub rbf_grid_size: usize,
    /// RBF width factor $s$: variance = $s$ × mean squared nearest-centre distance.
    /// Default 0.3. Positive.
    pub rbf_width_factor: f64,
    /// Weight regulariser $\lambda$ (prior precision of $W$). Default 0.1. Non-negative.
    pub regularisation: f64,
    /// Iteration limit of EM. Default 200 (files written before the name was unified spell
    /// it `max_iter`).
    #[serde(alias = "max_iter")]
    pub max_iterations: usize,
    /// Tolerance on $|\Delta \mathcal L| / N$. Default $10^{-4}$. Non-negative.
    pub tol: f64,
    /// Consecutive iterations within `tol` that count as convergence. Default 4. At least 1.
    pub converged_after: usize,
    /// Latent position of a data point. Default [`GtmLatentPosition::Mean`].
    pub latent_position: GtmLatentPosition,
}

impl Default for GtmParams {
    fn default() -> Self {
        Self {
            grid_size: 16,
            rbf_grid_size: 4,
            rbf_width_factor: 0.3,
            regularisation: 0.1,
            max_iterations: 200,
            tol: 1e-4,
            converged_after: 4,
            latent_position: GtmLatentPosition::Mean,
        }
    }
}

impl GtmParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), LatentError> {
        if self.grid_size < 2 {
            return Err(invalid(MODEL, "grid_size", self.grid_size, ">= 2"));
        }
        if self.rbf_grid_size < 2 {
            return Err(invalid(MODEL, "rbf_grid_size", self.rbf_grid_size, ">= 2"));
        }
        if !(self.rbf_width_factor.is_finite() && self.rbf_width_factor > 0.0) {
            return Err(invalid(
                MODEL,
                "rbf_width_factor",
                self.rbf_width_factor,
                "a finite positive number",
            ));
        }
        if !(self.regularisation.is_finite() && self.regularisation >= 0.0) {
            return Err(invalid(
                MODEL,
                "regularisation",
                self.regularisation,
                "a finite non-negative number",
            ));
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return Err(invalid(
                MODEL,
                "tol",
                self.tol,
                "a finite non-negative number",
            ));
        }
        if self.converged_after == 0 {
            return Err(invalid(MODEL, "converged_after", 0, ">= 1"));
        }
        Ok(())
    }
}

/// A fitted GTM.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gtm {
    params: GtmParams,
    /// Latent grid nodes, `K × 2`.
    nodes: DMatrix<f64>,
    /// RBF centres, `M × 2`.
    centres: DMatrix<f64>,
    /// Common RBF variance $\sigma^2$.
    rbf_variance: f64,
    /// Weights, `(M + 1) × D` (last row: bias).
    w: DMatrix<f64>,
    /// Noise precision $\beta$.
    beta: f64,
    /// Responsibilities of the training data, `N × K`.
    responsibilities: DMatrix<f64>,
    /// Latent points, `N × 2`.
    latent: DMatrix<f64>,
    loglik: Vec<f64>,
    penalised: Vec<f64>,
    iterations: usize,
    termination: StopReason,
}

/// `k × k` grid on `[-1, 1]²`, row `i·k + j` = (g_i, g_j).
fn square_grid(k: usize) -> DMatrix<f64> {
    let g = |i: usize| -1.0 + 2.0 * i as f64 / (k - 1) as f64;
    DMatrix::from_fn(k * k, 2, |r, c| if c == 0 { g(r / k) } else { g(r % k) })
}

impl Gtm {
    /// Shapes and values of a deserialised model (see `AnyModel::check_consistency`).
    pub(crate) fn check_consistency(&self) -> Result<(), String> {
        use super::error::{expect_finite, expect_shape};
        let m = self.centres.nrows();
        expect_shape("basis centres", &self.centres, m, 2)?;
        expect_shape("grid nodes", &self.nodes, self.nodes.nrows(), 2)?;
        expect_shape("weights", &self.w, m + 1, self.w.ncols())?;
        expect_shape("latent points", &self.latent, self.latent.nrows(), 2)?;
        for (name, v) in [
            ("basis centres", self.centres.as_slice()),
            ("grid nodes", self.nodes.as_slice()),
            ("weights", self.w.as_slice()),
            ("latent points", self.latent.as_slice()),
        ] {
            expect_finite(name, v)?;
        }
        for (name, v) in [("rbf_variance", self.rbf_variance), ("beta", self.beta)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} is not a finite value > 0"));
            }
        }
        Ok(())
    }

    /// Fit a GTM by EM.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::Sequences;
    /// use latent_dmp::latent::LatentModel;
    /// use latent_dmp::latent::gtm::{Gtm, GtmParams};
    /// use nalgebra::DMatrix;
    /// let y = DMatrix::from_fn(30, 5, |i, j| ((i as f64) * 0.2 + j as f64).sin());
    /// let seqs = Sequences::from_stacked(y, vec![15, 15]).unwrap();
    /// let params = GtmParams { grid_size: 6, max_iterations: 20, ..GtmParams::default() };
    /// let gtm = Gtm::fit(&seqs, &params).unwrap();
    /// assert_eq!(gtm.latent_points().shape(), (30, 2));
    /// // The mapping is defined on the whole latent plane.
    /// let y0 = gtm.map_to_data(&DMatrix::from_row_slice(1, 2, &[0.1234, -0.5])).unwrap();
    /// assert_eq!(y0.shape(), (1, 5));
    /// ```
    pub fn fit(seqs: &Sequences, params: &GtmParams) -> Result<Self, LatentError> {
        params.validate()?;
        let y = seqs.y();
        let (n, d) = y.shape();
        if n < 2 || d < 2 {
            return Err(LatentError::Shape {
                model: MODEL,
                what: "training data",
                found_rows: n,
                found_cols: d,
                expected: "at least 2 rows and 2 columns".into(),
            });
        }
        let nodes = square_grid(params.grid_size);
        let centres = square_grid(params.rbf_grid_size);
        let rbf_variance = params.rbf_width_factor * mean_nn_sq_distance(&centres);
        let mut model = Self {
            params: params.clone(),
            nodes,
            centres,
            rbf_variance,
            w: DMatrix::zeros(0, 0),
            beta: 1.0,
            responsibilities: DMatrix::zeros(0, 0),
            latent: DMatrix::zeros(0, 0),
            loglik: Vec::new(),
            penalised: Vec::new(),
            iterations: 0,
            termination: StopReason::MaxIterations,
        };
        let phi = model.basis(&model.nodes);
        model.init_netlab(y, &phi)?;

        let lambda = params.regularisation;
        let mut dist = sq_distances(y, &linalg::matmul(&phi, Op::N, &model.w, Op::N));
        let (mut r, mut ll) = e_step(&dist, model.beta, d);
        model.record(ll);
        let mut within = 0usize;
        for it in 1..=params.max_iterations {
            // M-step: W given the old β, then β given the new W.
            let g = DVector::from_fn(r.ncols(), |k, _| r.column(k).sum());
            let mut a = DMatrix::zeros(phi.ncols(), phi.ncols());
            let mut phig = phi.clone();
            for (i, gk) in g.iter().enumerate() {
                phig.row_mut(i).scale_mut(*gk);
            }
            linalg::gemm_into(&mut a, false, 1.0, &phig, Op::T, &phi, Op::N);
            let ry = linalg::matmul(&r, Op::T, y, Op::N);
            let b = linalg::matmul(&phi, Op::T, &ry, Op::N);
            model.w = linalg::solve_spd(&a, lambda / model.beta, &b)?;
            dist = sq_distances(y, &linalg::matmul(&phi, Op::N, &model.w, Op::N));
            let sse: f64 = r.iter().zip(dist.iter()).map(|(a, b)| a * b).sum();
            let beta_inv = sse / (n * d) as f64;
            if !(beta_inv.is_finite() && beta_inv > 0.0) {
                return Err(LatentError::Diverged {
                    model: MODEL,
                    what: "noise variance",
                    iteration: it,
                });
            }
            model.beta = 1.0 / beta_inv;
            let ll_prev = ll;
            (r, ll) = e_step(&dist, model.beta, d);
            if !ll.is_finite() {
                return Err(LatentError::Diverged {
                    model: MODEL,
                    what: "log-likelihood",
                    iteration: it,
                });
            }
            model.record(ll);
            model.iterations = it;
            if (ll - ll_prev).abs() / n as f64 <= params.tol {
                within += 1;
                if within >= params.converged_after {
                    model.termination = StopReason::Converged;
                    break;
                }
            } else {
                within = 0;
            }
        }
        model.latent = match params.latent_position {
            GtmLatentPosition::Mean => linalg::matmul(&r, Op::N, &model.nodes, Op::N),
            GtmLatentPosition::Mode => DMatrix::from_fn(n, 2, |i, c| {
                let k = r.row(i).transpose().imax();
                model.nodes[(k, c)]
            }),
        };
        model.responsibilities = r;
        Ok(model)
    }

    /// netlab `gtminit` ('regular'): least-squares W from the two leading scaled PCs, bias =
    /// data mean, β⁻¹ = min(half the mean squared nearest-centre distance, λ₃).
    fn init_netlab(&mut self, y: &DMatrix<f64>, phi: &DMatrix<f64>) -> Result<(), LatentError> {
        let (n, d) = y.shape();
        let mean = DVector::from_fn(d, |j, _| y.column(j).mean());
        let mut yc = y.clone();
        for j in 0..d {
            yc.column_mut(j).add_scalar_mut(-mean[j]);
        }
        let mut cov = linalg::matmul(&yc, Op::T, &yc, Op::N);
        cov /= (n - 1) as f64;
        let (vals, vecs) = linalg::sym_eigen(&cov)?;
        let lam = |i: usize| vals[d - 1 - i];
        let mut a = DMatrix::from_fn(d, 2, |i, j| vecs[(i, d - 1 - j)] * lam(j).max(0.0).sqrt());
        // Deterministic orientation of the map: largest-magnitude entry of each PC positive.
        for j in 0..2 {
            let mut col = a.column_mut(j);
            if col[col.iamax()] < 0.0 {
                col.neg_mut();
            }
        }
        // Standardised grid (sample std, as MATLAB `std`).
        let kn = self.nodes.nrows();
        let mut xs = self.nodes.clone();
        for c in 0..2 {
            let m = xs.column(c).mean();
            xs.column_mut(c).add_scalar_mut(-m);
            let sd = (xs.column(c).norm_squared() / (kn - 1) as f64).sqrt();
            xs.column_mut(c).unscale_mut(sd);
        }
        let target = linalg::matmul(&xs, Op::N, &a, Op::T); // K × D
        let m = self.centres.nrows();
        let phi_rbf = phi.columns(0, m).into_owned();
        let ptp = linalg::matmul(&phi_rbf, Op::T, &phi_rbf, Op::N);
        let ptt = linalg::matmul(&phi_rbf, Op::T, &target, Op::N);
        let w_rbf = linalg::solve_spd(&ptp, 0.0, &ptt)?;
        let mut w = DMatrix::zeros(m + 1, d);
        w.rows_mut(0, m).copy_from(&w_rbf);
        w.row_mut(m).copy_from(&mean.transpose());
        self.w = w;
        let c = linalg::matmul(phi, Op::N, &self.w, Op::N);
        let mut beta_inv = 0.5 * mean_nn_sq_distance(&c);
        if d > 2 {
            beta_inv = beta_inv.min(lam(2));
        }
        if !(beta_inv.is_finite() && beta_inv > 0.0) {
            return Err(LatentError::Degenerate {
                model: MODEL,
                what: "initial noise variance".into(),
                value: beta_inv,
            });
        }
        self.beta = 1.0 / beta_inv;
        Ok(())
    }

    fn record(&mut self, ll: f64) {
        self.loglik.push(ll);
        let pen = 0.5 * self.params.regularisation * self.w.norm_squared();
        self.penalised.push(ll - pen);
    }

    /// Basis rows $\phi(x)$ for latent points `x` (`M' × 2`), `M' × (M + 1)`.
    pub fn basis(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let m = self.centres.nrows();
        let s2 = self.rbf_variance;
        DMatrix::from_fn(x.nrows(), m + 1, |i, j| {
            if j == m {
                1.0
            } else {
                let dx = x[(i, 0)] - self.centres[(j, 0)];
                let dy = x[(i, 1)] - self.centres[(j, 1)];
                (-(dx * dx + dy * dy) / (2.0 * s2)).exp()
            }
        })
    }

    /// The fit parameters.
    pub fn params(&self) -> &GtmParams {
        &self.params
    }

    /// Latent grid nodes $x_k$, `K × 2`.
    pub fn nodes(&self) -> &DMatrix<f64> {
        &self.nodes
    }

    /// RBF centres $\mu_j$, `M × 2`.
    pub fn rbf_centres(&self) -> &DMatrix<f64> {
        &self.centres
    }

    /// Common RBF variance $\sigma^2$.
    pub fn rbf_variance(&self) -> f64 {
        self.rbf_variance
    }

    /// Weights $W$, `(M + 1) × D`, last row the bias.
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.w
    }

    /// Noise precision $\beta$.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// Responsibilities $R_{nk}$ of the training data under the final parameters, `N × K`.
    pub fn responsibilities(&self) -> &DMatrix<f64> {
        &self.responsibilities
    }

    /// Log-likelihood $\mathcal L$ at the initial parameters and after every EM iteration.
    pub fn log_likelihood_history(&self) -> &[f64] {
        &self.loglik
    }

    /// Penalised log-likelihood $\mathcal L - \frac\lambda2 \lVert W \rVert_F^2$, same indexing.
    pub fn penalised_history(&self) -> &[f64] {
        &self.penalised
    }

    /// Number of EM iterations done.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Why EM stopped ([`StopReason::MaxIterations`] or [`StopReason::Converged`]).
    pub fn termination(&self) -> StopReason {
        self.termination.clone()
    }

    /// The method: [`Method::Gtm`].
    pub fn method(&self) -> Method {
        Method::Gtm
    }

    /// Responsibilities (`M × K`) and latent posterior means (`M × 2`) of new data rows
    /// ([`LatentModel::project`] gives the latent position of the model's
    /// [`GtmLatentPosition`]).
    ///
    /// # Example
    /// ```
    /// # use latent_dmp::Sequences;
    /// # use latent_dmp::latent::gtm::{Gtm, GtmParams};
    /// # use nalgebra::DMatrix;
    /// # let y = DMatrix::from_fn(20, 3, |i, j| ((i + j) as f64 * 0.3).cos());
    /// # let seqs = Sequences::from_stacked(y.clone(), vec![20]).unwrap();
    /// # let gtm = Gtm::fit(&seqs, &GtmParams { grid_size: 5, max_iterations: 5, ..Default::default() }).unwrap();
    /// let (r, z) = gtm.posterior(&y).unwrap();
    /// assert!((r.row(0).sum() - 1.0).abs() < 1e-12);
    /// assert_eq!(z.shape(), (20, 2));
    /// ```
    pub fn posterior(&self, y: &DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), LatentError> {
        check_poses(self, y)?;
        let c = linalg::matmul(&self.basis(&self.nodes), Op::N, &self.w, Op::N);
        let (r, _) = e_step(&sq_distances(y, &c), self.beta, self.data_dim());
        let z = linalg::matmul(&r, Op::N, &self.nodes, Op::N);
        Ok((r, z))
    }
}

/// Mean over rows of the squared distance to the nearest other row.
fn mean_nn_sq_distance(c: &DMatrix<f64>) -> f64 {
    let k = c.nrows();
    let mut total = 0.0;
    for i in 0..k {
        let mut best = f64::INFINITY;
        for l in 0..k {
            if l != i {
                let d2 = (c.row(i) - c.row(l)).norm_squared();
                best = best.min(d2);
            }
        }
        total += best;
    }
    total / k as f64
}

/// Squared distances between data rows and centre rows, `N × K`, clamped at 0.
fn sq_distances(y: &DMatrix<f64>, c: &DMatrix<f64>) -> DMatrix<f64> {
    let yy: Vec<f64> = (0..y.nrows()).map(|i| y.row(i).norm_squared()).collect();
    let cc: Vec<f64> = (0..c.nrows()).map(|k| c.row(k).norm_squared()).collect();
    let mut d = linalg::matmul(y, Op::N, c, Op::T);
    for k in 0..c.nrows() {
        for i in 0..y.nrows() {
            d[(i, k)] = (yy[i] + cc[k] - 2.0 * d[(i, k)]).max(0.0);
        }
    }
    d
}

/// Responsibilities (`N × K`) and log-likelihood, by log-sum-exp over the nodes.
fn e_step(dist: &DMatrix<f64>, beta: f64, d: usize) -> (DMatrix<f64>, f64) {
    let (n, k) = dist.shape();
    let log_norm = 0.5 * d as f64 * (beta / (2.0 * std::f64::consts::PI)).ln();
    let mut r = DMatrix::zeros(n, k);
    let mut ll = 0.0;
    for i in 0..n {
        let mut mx = f64::NEG_INFINITY;
        for j in 0..k {
            mx = mx.max(-0.5 * beta * dist[(i, j)]);
        }
        let mut s = 0.0;
        for j in 0..k {
            let e = (-0.5 * beta * dist[(i, j)] - mx).exp();
            r[(i, j)] = e;
            s += e;
        }
        for j in 0..k {
            r[(i, j)] /= s;
        }
        ll += log_norm + mx + s.ln() - (k as f64).ln();
    }
    (r, ll)
}

impl LatentModel for Gtm {
    fn name(&self) -> &'static str {
        MODEL
    }

    fn latent_dim(&self) -> usize {
        2
    }

    fn data_dim(&self) -> usize {
        self.w.ncols()
    }

    fn latent_points(&self) -> &DMatrix<f64> {
        &self.latent
    }

    /// $y = \phi(x) W$ for every row $x$ of `z` (any point of the plane).
    fn map_into(
        &self,
        z: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        _work: &mut MapWorkspace,
    ) -> Result<(), LatentError> {
        let y = self.map_to_data(z)?;
        shape_output(out, y.nrows(), y.ncols());
        out.copy_from(&y);
        Ok(())
    }

    fn map_to_data(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        check_latent_points(self, z)?;
        Ok(linalg::matmul(&self.basis(z), Op::N, &self.w, Op::N))
    }

    /// The constant noise variance $\beta^{-1}$.
    fn predictive_variance(&self, z: &DMatrix<f64>) -> Result<Option<DVector<f64>>, LatentError> {
        check_latent_points(self, z)?;
        Ok(Some(DVector::from_element(z.nrows(), 1.0 / self.beta)))
    }

    /// The latent position of each pose under the fitted model (posterior mean of the
    /// responsibilities, or the mode: the model's [`GtmLatentPosition`]).
    fn project(
        &self,
        y: &DMatrix<f64>,
        _opts: &ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        let (r, z) = self.posterior(y)?;
        Ok(match self.params.latent_position {
            GtmLatentPosition::Mean => z,
            GtmLatentPosition::Mode => DMatrix::from_fn(y.nrows(), 2, |i, c| {
                let k = r.row(i).transpose().imax();
                self.nodes[(k, c)]
            }),
        })
    }

    fn projection_kind(&self) -> &'static str {
        "gtm-posterior"
    }

    /// EM's stop reason and iterations; the objective is the final log-likelihood.
    fn fit_report(&self) -> FitReport {
        FitReport {
            stop: Some(self.termination.clone()),
            iterations: self.iterations,
            objective: self.loglik.last().copied().unwrap_or(0.0),
            collapsed: false,
        }
    }
}
