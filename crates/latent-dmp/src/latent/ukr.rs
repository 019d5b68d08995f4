//! Unsupervised kernel regression (UKR): latent points of a Nadaraya–Watson mapping fitted by
//! leave-one-out cross-validation.
//!
//! # Model
//! Given latent points $x_1, \dots, x_N \in \mathbb{R}^q$ for the data $y_1, \dots, y_N$, the
//! mapping to data space is the Nadaraya–Watson estimator with the Gaussian kernel
//! $K(u) = \exp(-\tfrac12 \lVert u \rVert^2)$ (unit bandwidth: the bandwidth is absorbed into
//! the scale of the latent points),
//!
//! $$ f(x) = \frac{\sum_i K(x - x_i)\, y_i}{\sum_j K(x - x_j)}. $$
//!
//! # Objective
//! The latent points minimise the leave-one-out reconstruction error
//!
//! $$ R(X) = \frac1N \sum_i \lVert y_i - f_{-i}(x_i) \rVert^2, \qquad
//!    f_{-i}(x_i) = \sum_{j \ne i} B_{ij}\, y_j, \quad
//!    B_{ij} = \frac{K_{ij}}{\sum_{l \ne i} K_{il}}, \ K_{ij} = K(x_i - x_j). $$
//!
//! With $e_i = f_{-i}(x_i) - y_i$ and
//! $T_{ij} = \tfrac2N\, e_i^\top (y_j - f_{-i}(x_i))\, B_{ij}$, $Q = T + T^\top$, the gradient is
//!
//! $$ \frac{\partial R}{\partial x_a} = \sum_j Q_{aj}\, (x_j - x_a). $$
//!
//! Weights are computed per row relative to the nearest neighbour
//! ($K_{ij} / K_{i,\mathrm{nn}(i)}$), which leaves $B$ unchanged and never underflows to 0/0.
//!
//! # Fitting
//! 1. **Scale of the initialisation.** The LOO error depends on the scale of the latent points
//!    (it plays the role of the kernel bandwidth). With $x^{(0)}$ the given initial points,
//!    centred, and $\hat s$ their overall standard deviation, the start is
//!    $X_0 = \alpha\, x^{(0)} / \hat s$ where $\alpha$ minimises $R$ over a log-spaced grid of
//!    31 values in $[10^{-1.5}, 10^{1.5}]$, refined by golden-section search in $\log\alpha$
//!    between the grid neighbours of the best value. python-ukr fits one scale per latent
//!    dimension instead; a single scale keeps the shape (and the relative scale of the
//!    dimensions) of the initialisation, which is what the comparison of initialisations in the
//!    paper varies. [`UkrParams::scale_search`] = `false` uses $x^{(0)}$ unchanged.
//! 2. **Optimisation.** L-BFGS ([`optim::lbfgs`](crate::optim::lbfgs()): argmin, Moré–Thuente
//!    line search) on $R$ over all $Nq$ coordinates, at most [`UkrParams::max_iterations`]
//!    iterations (500 like the GPLVM fits of the paper). python-ukr uses iRprop+ with an
//!    "exaggeration" phase; neither is used here. The best point evaluated is kept; if the
//!    line search fails, the reason is recorded ([`StopReason::SolverExit`]).
//!
//! # Projection
//! A new pose $y_*$ is mapped to the latent point that reconstructs it best (Meinicke et al.
//! 2005, §3.2, the UKR projection $g(y)$),
//!
//! $$ x_* = \arg\min_x E(x), \qquad E(x) = \lVert f(x) - y_* \rVert^2, \qquad
//!    \nabla E(x) = 2 \sum_i b_i(x)\, r^\top (y_i - f(x))\, (x_i - x), $$
//!
//! with $r = f(x) - y_*$ and $b_i(x) = K(x - x_i)/\sum_j K(x - x_j)$. The search starts from
//! the training latent point whose reconstruction $f(x_i)$ is nearest to $y_*$ and runs netlab
//! SCG ([`Ukr::project`]), as the GPLVM projection does. $E$ is flat far from the data
//! ($f$ tends to the nearest training pose), so the search does not run away.
//!
//! UKR has no predictive variance ([`LatentModel::predictive_variance`] is `None`). Klanke's
//! density regularisation is not implemented.
//!
//! # References
//! * P. Meinicke, S. Klanke, R. Memisevic, H. Ritter, "Principal Surfaces from Unsupervised
//!   Kernel Regression", IEEE TPAMI 27(9), 1379–1391, 2005.
//! * S. Klanke, H. Ritter, "Variants of Unsupervised Kernel Regression: General Cost
//!   Functions", Neurocomputing 70, 2007.
//! * C. Hermes, python-ukr (`src_naive/ukr.py`).
//! * J. Nocedal, S. J. Wright, *Numerical Optimization*, Springer 2006 (L-BFGS).

use super::error::{LatentError, check_finite, invalid, optim};
use super::{
    FitReport, LatentModel, MapWorkspace, Method, ProjectionOptions, StopReason,
    check_latent_points, check_poses, project_rows, shape_output,
};
use crate::Sequences;
use crate::linalg::{self, Op};
use crate::optim::{LbfgsOptions, Objective};
use nalgebra::DMatrix;
use serde::{Deserialize, Deserializer, Serialize};

const MODEL: &str = "ukr";

/// Parameters of [`Ukr::fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UkrParams {
    /// Iteration limit of L-BFGS. Default 500 (files written before the name was unified
    /// spell it `max_iters`).
    #[serde(alias = "max_iters")]
    pub max_iterations: u64,
    /// L-BFGS history length. Default 10.
    pub lbfgs_memory: usize,
    /// Stop when the gradient norm falls below this. Default $10^{-8}$. Non-negative.
    pub grad_tol: f64,
    /// Stop when the objective changes by less than this between iterations. Default
    /// $10^{-12}$. Non-negative.
    pub cost_tol: f64,
    /// Choose the scale of the initial latent points by a 1-D search on the LOO error first.
    /// Default `true`.
    pub scale_search: bool,
}

impl Default for UkrParams {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            lbfgs_memory: 10,
            grad_tol: 1e-8,
            cost_tol: 1e-12,
            scale_search: true,
        }
    }
}

impl UkrParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), LatentError> {
        if self.lbfgs_memory == 0 {
            return Err(invalid(MODEL, "lbfgs_memory", 0, ">= 1"));
        }
        if !(self.grad_tol.is_finite() && self.grad_tol >= 0.0) {
            return Err(invalid(
                MODEL,
                "grad_tol",
                self.grad_tol,
                "a finite non-negative number",
            ));
        }
        if !(self.cost_tol.is_finite() && self.cost_tol >= 0.0) {
            return Err(invalid(
                MODEL,
                "cost_tol",
                self.cost_tol,
                "a finite non-negative number",
            ));
        }
        Ok(())
    }
}

/// A fitted UKR model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ukr {
    params: UkrParams,
    /// Training data, `N × D` (the mapping is a weighted mean of it).
    y: DMatrix<f64>,
    /// Latent points, `N × q`.
    latent: DMatrix<f64>,
    /// Factor applied to the initial points (1 without scale search).
    init_scale: f64,
    loo_init: f64,
    loo_scaled: f64,
    loo_final: f64,
    iterations: u64,
    #[serde(deserialize_with = "stop_reason_or_text")]
    termination: StopReason,
}

/// A stop reason, or the argmin text that model files of earlier versions hold.
fn stop_reason_or_text<'de, D: Deserializer<'de>>(d: D) -> Result<StopReason, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Stored {
        Typed(StopReason),
        Text(String),
    }
    Ok(match Stored::deserialize(d)? {
        Stored::Typed(s) => s,
        Stored::Text(t) => match t.as_str() {
            "Maximum number of iterations reached" => StopReason::MaxIterations,
            "Solver converged" | "Target cost value reached" => StopReason::SolverConverged,
            _ => StopReason::SolverExit(t),
        },
    })
}

/// Leave-one-out reconstruction error $R(X)$ of latent points `x` (`N × q`) for data `y`
/// (`N × D`).
///
/// # Example
/// ```
/// use latent_dmp::latent::ukr::loo_error;
/// use nalgebra::DMatrix;
/// let y = DMatrix::from_fn(10, 3, |i, j| (i * j) as f64);
/// let x = DMatrix::from_fn(10, 1, |i, _| i as f64);
/// let r = loo_error(&y, &x).unwrap();
/// assert!(r.is_finite() && r > 0.0);
/// ```
pub fn loo_error(y: &DMatrix<f64>, x: &DMatrix<f64>) -> Result<f64, LatentError> {
    check_inputs(y, x)?;
    Ok(loo(y, x, false).0)
}

/// $R(X)$ and its gradient $\partial R / \partial X$ (`N × q`).
///
/// # Example
/// ```
/// use latent_dmp::latent::ukr::loo_error_and_gradient;
/// use nalgebra::DMatrix;
/// let y = DMatrix::from_fn(8, 2, |i, j| ((i + j) as f64).sin());
/// let x = DMatrix::from_fn(8, 2, |i, j| (i as f64 * 0.5) * (j as f64 - 0.5));
/// let (r, g) = loo_error_and_gradient(&y, &x).unwrap();
/// assert_eq!(g.shape(), (8, 2));
/// assert!(r >= 0.0);
/// ```
pub fn loo_error_and_gradient(
    y: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Result<(f64, DMatrix<f64>), LatentError> {
    check_inputs(y, x)?;
    let (r, g) = loo(y, x, true);
    Ok((r, g.unwrap_or_else(|| DMatrix::zeros(x.nrows(), x.ncols()))))
}

fn check_inputs(y: &DMatrix<f64>, x: &DMatrix<f64>) -> Result<(), LatentError> {
    if y.nrows() < 2 {
        return Err(LatentError::Shape {
            model: MODEL,
            what: "training data",
            found_rows: y.nrows(),
            found_cols: y.ncols(),
            expected: "at least 2 rows".into(),
        });
    }
    if x.nrows() != y.nrows() || x.ncols() == 0 {
        return Err(LatentError::Shape {
            model: MODEL,
            what: "latent points",
            found_rows: x.nrows(),
            found_cols: x.ncols(),
            expected: format!("{} x q with q >= 1", y.nrows()),
        });
    }
    check_finite(y, MODEL, "training data")?;
    check_finite(x, MODEL, "latent points")
}

/// Row-normalised kernel weights `w` (`M × N`) of query points `xq` against `x`, relative to
/// each row's nearest point; `exclude_diagonal` drops $j = i$ (leave-one-out).
fn nw_weights(xq: &DMatrix<f64>, x: &DMatrix<f64>, exclude_diagonal: bool) -> DMatrix<f64> {
    let (m, n) = (xq.nrows(), x.nrows());
    let q = x.ncols();
    let mut d2 = DMatrix::zeros(m, n);
    for j in 0..n {
        for i in 0..m {
            let mut s = 0.0;
            for c in 0..q {
                let t = xq[(i, c)] - x[(j, c)];
                s += t * t;
            }
            d2[(i, j)] = s;
        }
    }
    let mut w = DMatrix::zeros(m, n);
    for i in 0..m {
        let mut dmin = f64::INFINITY;
        for j in 0..n {
            if !(exclude_diagonal && i == j) {
                dmin = dmin.min(d2[(i, j)]);
            }
        }
        let mut s = 0.0;
        for j in 0..n {
            if !(exclude_diagonal && i == j) {
                let e = (-0.5 * (d2[(i, j)] - dmin)).exp();
                w[(i, j)] = e;
                s += e;
            }
        }
        for j in 0..n {
            w[(i, j)] /= s;
        }
    }
    w
}

fn loo(y: &DMatrix<f64>, x: &DMatrix<f64>, with_grad: bool) -> (f64, Option<DMatrix<f64>>) {
    let n = y.nrows();
    let b = nw_weights(x, x, true);
    let f = linalg::matmul(&b, Op::N, y, Op::N);
    let e = &f - y;
    let r = e.norm_squared() / n as f64;
    if !with_grad {
        return (r, None);
    }
    // H_ij = e_i · y_j, ef_i = e_i · f_i.
    let h = linalg::matmul(&e, Op::N, y, Op::T);
    let ef: Vec<f64> = (0..n).map(|i| e.row(i).dot(&f.row(i))).collect();
    let c = 2.0 / n as f64;
    let mut t = DMatrix::zeros(n, n);
    for j in 0..n {
        for i in 0..n {
            t[(i, j)] = c * (h[(i, j)] - ef[i]) * b[(i, j)];
        }
    }
    let qm = &t + t.transpose();
    let mut g = linalg::matmul(&qm, Op::N, x, Op::N);
    for a in 0..n {
        let rs = qm.row(a).sum();
        for col in 0..x.ncols() {
            g[(a, col)] -= rs * x[(a, col)];
        }
    }
    (r, Some(g))
}

/// The leave-one-out error $R(X)$ on the flat column-major latent coordinates, for
/// [`optim::lbfgs`](crate::optim::lbfgs()); non-finite coordinates are outside its domain.
struct LooObjective<'a> {
    y: &'a DMatrix<f64>,
    n: usize,
    q: usize,
}

impl Objective for LooObjective<'_> {
    fn dim(&self) -> usize {
        self.n * self.q
    }

    fn value_and_gradient(&mut self, p: &[f64], grad: &mut [f64]) -> f64 {
        if p.iter().any(|v| !v.is_finite()) {
            return f64::NAN;
        }
        let x = DMatrix::from_column_slice(self.n, self.q, p);
        match loo(self.y, &x, true) {
            (c, Some(g)) => {
                grad.copy_from_slice(g.as_slice());
                c
            }
            (_, None) => f64::NAN,
        }
    }
}

/// Scale factor α (relative to 1/ŝ) minimising the LOO error of α·x/ŝ.
fn search_scale(y: &DMatrix<f64>, xc: &DMatrix<f64>) -> f64 {
    let f = |log_a: f64| loo(y, &(xc * log_a.exp()), false).0;
    let (lo, hi, npts) = (
        -1.5f64 * std::f64::consts::LN_10,
        1.5 * std::f64::consts::LN_10,
        31,
    );
    let step = (hi - lo) / (npts - 1) as f64;
    let vals: Vec<f64> = (0..npts).map(|i| f(lo + step * i as f64)).collect();
    let ibest = (0..npts)
        .min_by(|&a, &b| vals[a].total_cmp(&vals[b]))
        .unwrap_or(0);
    // Golden-section search on the bracket around the best grid point.
    let (mut a, mut b) = (
        lo + step * ibest.saturating_sub(1) as f64,
        lo + step * (ibest + 1).min(npts - 1) as f64,
    );
    let gr = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - gr * (b - a);
    let mut d = a + gr * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    while (b - a).abs() > 1e-3 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - gr * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + gr * (b - a);
            fd = f(d);
        }
    }
    let mid = 0.5 * (a + b);
    // Never return something worse than the best grid point.
    let best_grid = lo + step * ibest as f64;
    if f(mid) <= vals[ibest] {
        mid.exp()
    } else {
        best_grid.exp()
    }
}

impl Ukr {
    /// Shapes and values of a deserialised model (see `AnyModel::check_consistency`).
    pub(crate) fn check_consistency(&self) -> Result<(), String> {
        use super::error::{expect_finite, expect_shape};
        expect_shape(
            "latent points",
            &self.latent,
            self.y.nrows(),
            self.latent.ncols(),
        )?;
        if self.latent.ncols() == 0 {
            return Err("no latent dimensions".into());
        }
        expect_finite("training data", self.y.as_slice())?;
        expect_finite("latent points", self.latent.as_slice())
    }

    /// Fit UKR from the initial latent points `x0` (`N × q`, e.g. one of the six
    /// initialisations).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::Sequences;
    /// use latent_dmp::latent::LatentModel;
    /// use latent_dmp::latent::ukr::{Ukr, UkrParams};
    /// use nalgebra::DMatrix;
    /// let y = DMatrix::from_fn(20, 3, |i, j| ((i as f64) * 0.3 + j as f64).sin());
    /// let seqs = Sequences::from_stacked(y, vec![10, 10]).unwrap();
    /// let x0 = DMatrix::from_fn(20, 2, |i, j| if j == 0 { (i % 10) as f64 } else { (i / 10) as f64 });
    /// let ukr = Ukr::fit(&seqs, &x0, &UkrParams { max_iterations: 50, ..UkrParams::default() }).unwrap();
    /// assert!(ukr.loo_final() <= ukr.loo_scaled());
    /// assert_eq!(ukr.map_to_data(ukr.latent_points()).unwrap().shape(), (20, 3));
    /// ```
    pub fn fit(
        seqs: &Sequences,
        x0: &DMatrix<f64>,
        params: &UkrParams,
    ) -> Result<Self, LatentError> {
        params.validate()?;
        let y = seqs.y();
        check_inputs(y, x0)?;
        let (n, q) = x0.shape();
        let loo_init = loo(y, x0, false).0;
        let (start, init_scale) = if params.scale_search {
            let mut xc = x0.clone();
            for c in 0..q {
                let m = xc.column(c).mean();
                xc.column_mut(c).add_scalar_mut(-m);
            }
            let sd = (xc.norm_squared() / (n * q) as f64).sqrt();
            if sd.is_nan() || sd <= 0.0 {
                return Err(LatentError::Degenerate {
                    model: MODEL,
                    what: "standard deviation of the initial latent points".into(),
                    value: sd,
                });
            }
            xc /= sd;
            let alpha = search_scale(y, &xc);
            // Translation does not change R; keep x0's mean.
            let mut s = xc * alpha;
            for c in 0..q {
                let m = x0.column(c).mean();
                s.column_mut(c).add_scalar_mut(m);
            }
            (s, alpha / sd)
        } else {
            (x0.clone(), 1.0)
        };
        let loo_scaled = loo(y, &start, false).0;

        let opts = LbfgsOptions {
            max_iterations: usize::try_from(params.max_iterations).unwrap_or(usize::MAX),
            memory: params.lbfgs_memory,
            f_tolerance: params.cost_tol,
            grad_tolerance: params.grad_tol,
        };
        let mut objective = LooObjective { y, n, q };
        let (param, report) =
            crate::optim::lbfgs(&mut objective, start.as_slice(), &opts).map_err(optim(MODEL))?;
        let iterations = if params.max_iterations == 0 {
            0
        } else {
            report.iterations as u64
        };
        let termination = report.stop;
        let latent = DMatrix::from_column_slice(n, q, &param);
        let loo_final = loo(y, &latent, false).0;
        Ok(Self {
            params: params.clone(),
            y: y.clone(),
            latent,
            init_scale,
            loo_init,
            loo_scaled,
            loo_final,
            iterations,
            termination,
        })
    }

    /// The fit parameters.
    pub fn params(&self) -> &UkrParams {
        &self.params
    }

    /// Factor applied to the (centred) initial points by the scale search (1 without it).
    pub fn init_scale(&self) -> f64 {
        self.init_scale
    }

    /// LOO error at the initial points as given.
    pub fn loo_init(&self) -> f64 {
        self.loo_init
    }

    /// LOO error after the scale search (the optimiser's start).
    pub fn loo_scaled(&self) -> f64 {
        self.loo_scaled
    }

    /// LOO error of the fitted latent points.
    pub fn loo_final(&self) -> f64 {
        self.loo_final
    }

    /// L-BFGS iterations done.
    pub fn iterations(&self) -> u64 {
        self.iterations
    }

    /// Why the optimiser stopped.
    pub fn termination(&self) -> &StopReason {
        &self.termination
    }

    /// Training data $y_i$, `N × D` (the mapping is their weighted mean).
    pub fn training_data(&self) -> &DMatrix<f64> {
        &self.y
    }

    /// The method: [`Method::Ukr`].
    pub fn method(&self) -> Method {
        Method::Ukr
    }

    /// Nadaraya–Watson weights of query points `z` (`M × q`) on the training latents (`M × N`,
    /// rows sum to 1).
    ///
    /// # Errors
    /// [`LatentError::Shape`] or [`LatentError::NonFinite`] for unusable `z`.
    pub fn weights(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        check_latent_points(self, z)?;
        Ok(nw_weights(z, &self.latent, false))
    }

    /// $f(z)$ for checked `z`.
    fn mapping(&self, z: &DMatrix<f64>) -> DMatrix<f64> {
        linalg::matmul(&nw_weights(z, &self.latent, false), Op::N, &self.y, Op::N)
    }

    /// Project poses `y` (`M × D`) into the latent space (`M × q`): for each pose the latent
    /// point minimising the squared reconstruction error $\lVert f(x) - y\rVert^2$, by SCG
    /// from the training latent point whose reconstruction is nearest (module docs,
    /// *Projection*). Poses are projected independently.
    ///
    /// # Errors
    /// [`LatentError::Shape`] if `y` does not have $D$ columns, [`LatentError::NonFinite`] for
    /// a NaN or infinite entry, [`LatentError::Optim`] for unusable `opts`.
    ///
    /// # Example
    /// ```
    /// # use latent_dmp::Sequences;
    /// # use latent_dmp::latent::{LatentModel, ProjectionOptions};
    /// # use latent_dmp::latent::ukr::{Ukr, UkrParams};
    /// # use nalgebra::DMatrix;
    /// let t = |i: usize| i as f64 / 19.0;
    /// let y = DMatrix::from_fn(20, 3, |i, j| (t(i) * (j + 1) as f64).sin());
    /// let x0 = DMatrix::from_fn(20, 1, |i, _| 4.0 * t(i));
    /// let seqs = Sequences::from_stacked(y.clone(), vec![20]).unwrap();
    /// let params = UkrParams { max_iterations: 0, scale_search: false, ..UkrParams::default() };
    /// let ukr = Ukr::fit(&seqs, &x0, &params).unwrap();
    /// // a pose the mapping produces between two training points is recovered
    /// let target = ukr.map_to_data(&DMatrix::from_element(1, 1, 2.1)).unwrap();
    /// let z = ukr.project(&target, &ProjectionOptions::default()).unwrap();
    /// let back = ukr.map_to_data(&z).unwrap();
    /// assert!((back - target).norm() < 1e-3);
    /// ```
    pub fn project(
        &self,
        y: &DMatrix<f64>,
        opts: &ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        check_poses(self, y)?;
        let recon = self.mapping(&self.latent);
        project_rows(
            &self.latent,
            &recon,
            y,
            opts,
            |target| UkrPointObjective::new(self, target),
            optim(MODEL),
        )
    }
}

/// The squared reconstruction error $E(x) = \lVert f(x) - y_*\rVert^2$ of one pose under a
/// fitted [`Ukr`], with its gradient (module docs, *Projection*), as an optimisation objective
/// over one latent point. Weights are taken relative to the nearest training latent point, as
/// in the mapping.
#[derive(Debug, Clone)]
pub struct UkrPointObjective<'a> {
    model: &'a Ukr,
    target: Vec<f64>,
    w: Vec<f64>,
    f: Vec<f64>,
    r: Vec<f64>,
}

impl<'a> UkrPointObjective<'a> {
    /// The objective for pose `target` (length $D$).
    ///
    /// # Errors
    /// [`LatentError::Shape`] for a length other than $D$, [`LatentError::NonFinite`] for a NaN
    /// or infinite entry.
    pub fn new(model: &'a Ukr, target: Vec<f64>) -> Result<Self, LatentError> {
        let d = model.y.ncols();
        if target.len() != d {
            return Err(LatentError::Shape {
                model: MODEL,
                what: "pose",
                found_rows: 1,
                found_cols: target.len(),
                expected: format!("1 x {d}"),
            });
        }
        if let Some(col) = target.iter().position(|v| !v.is_finite()) {
            return Err(LatentError::NonFinite {
                model: MODEL,
                what: "pose",
                row: 0,
                col,
            });
        }
        Ok(Self {
            model,
            target,
            w: vec![0.0; model.y.nrows()],
            f: vec![0.0; d],
            r: vec![0.0; d],
        })
    }
}

impl Objective for UkrPointObjective<'_> {
    fn dim(&self) -> usize {
        self.model.latent.ncols()
    }

    fn value_and_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        let (lat, y) = (&self.model.latent, &self.model.y);
        let (n, q, d) = (y.nrows(), lat.ncols(), y.ncols());
        let mut dmin = f64::INFINITY;
        for (i, w) in self.w.iter_mut().enumerate() {
            let d2: f64 = (0..q).map(|c| (x[c] - lat[(i, c)]).powi(2)).sum();
            *w = d2;
            dmin = dmin.min(d2);
        }
        if !dmin.is_finite() {
            grad.fill(f64::NAN);
            return f64::NAN;
        }
        let mut s = 0.0;
        for w in &mut self.w {
            *w = (-0.5 * (*w - dmin)).exp();
            s += *w;
        }
        for w in &mut self.w {
            *w /= s;
        }
        // f = Σ_i b_i y_i, r = f − y*
        for (j, fj) in self.f.iter_mut().enumerate() {
            let col = &y.as_slice()[j * n..(j + 1) * n];
            *fj = col.iter().zip(&self.w).map(|(a, b)| a * b).sum();
        }
        for ((r, f), t) in self.r.iter_mut().zip(&self.f).zip(&self.target) {
            *r = f - t;
        }
        let r = &self.r;
        let e: f64 = r.iter().map(|v| v * v).sum();
        let rf: f64 = r.iter().zip(&self.f).map(|(a, b)| a * b).sum();
        // ∇E = 2 Σ_i b_i (r·y_i − r·f)(x_i − x)
        grad.fill(0.0);
        for i in 0..n {
            let ry: f64 = (0..d).map(|j| r[j] * y[(i, j)]).sum();
            let ci = 2.0 * self.w[i] * (ry - rf);
            for (c, g) in grad.iter_mut().enumerate() {
                *g += ci * (lat[(i, c)] - x[c]);
            }
        }
        e
    }
}

impl LatentModel for Ukr {
    fn name(&self) -> &'static str {
        MODEL
    }

    fn latent_dim(&self) -> usize {
        self.latent.ncols()
    }

    fn data_dim(&self) -> usize {
        self.y.ncols()
    }

    fn latent_points(&self) -> &DMatrix<f64> {
        &self.latent
    }

    /// $f(x) = \sum_i K(x - x_i) y_i / \sum_j K(x - x_j)$ (all training points, no
    /// leave-one-out).
    fn map_into(
        &self,
        z: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        _work: &mut MapWorkspace,
    ) -> Result<(), LatentError> {
        check_latent_points(self, z)?;
        let y = self.mapping(z);
        shape_output(out, y.nrows(), y.ncols());
        out.copy_from(&y);
        Ok(())
    }

    fn map_to_data(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        check_latent_points(self, z)?;
        Ok(self.mapping(z))
    }

    /// [`Ukr::project`].
    fn project(
        &self,
        y: &DMatrix<f64>,
        opts: &ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        Ukr::project(self, y, opts)
    }

    fn projection_kind(&self) -> &'static str {
        "ukr-projection"
    }

    /// L-BFGS's stop reason and iterations; the objective is the final LOO error.
    fn fit_report(&self) -> FitReport {
        FitReport {
            stop: Some(self.termination.clone()),
            iterations: usize::try_from(self.iterations).unwrap_or(usize::MAX),
            objective: self.loo_final,
            collapsed: false,
        }
    }
}
