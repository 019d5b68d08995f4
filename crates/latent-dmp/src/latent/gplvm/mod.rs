//! The GPLVM family of GPmat/fgplvm: GPLVM, back-constrained GPLVM, GPDM and the paper's
//! SS-GPLVM (GPLVM with the simple sequence prior).
//!
//! Model (Lawrence 2005; GPmat `fgplvm` defaults, ftc): the centred data
//! $M = Y - \mathbf 1\bar y^\top$ (not scaled, output scales fixed to 1) are $D$ independent
//! GPs of the latent points $X$ with the kernel rbf + bias + white
//! ([`KernelParams`]); latent points and kernel parameters minimise
//!
//! $$f = \tfrac D2\log|K| + \tfrac12\operatorname{tr}(K^{-1}MM^\top) + \tfrac{ND}2\log2\pi -
//!   \log p(X)$$
//!
//! with initial $\theta_0 = (\gamma, \sigma_f^2, \sigma_b^2, \sigma_w^2) = (1, 1, e^{-2}, e^{-2})$.
//! Variants, by configuration of [`GplvmParams`]:
//!
//! | method | configuration | $\log p(X)$ |
//! |---|---|---|
//! | [`Method::Gplvm`] | `prior: Gaussian` (default) | $\sum\log\mathcal N(x_{ij}; 0, 1)$ |
//! | [`Method::SsGplvm`] | `prior: SimpleSequence` | [simple sequence prior](prior) |
//! | [`Method::GplvmBack`] | `back_constraint: Some(..)` | as the prior; $X = K_{bc}A + \mathbf 1b^\top$ ([back]) |
//! | [`Method::Gpdm`] | `dynamics: Some(..)` | [GPDM dynamics](dynamics) (replaces the prior) |
//!
//! The objective and its gradient are in [`objective`]; the optimiser is netlab SCG (or
//! L-BFGS), 500 iterations as in the paper. A fit whose signal variance collapses relative to
//! the noise ($\sigma_f^2/\sigma_w^2 <$ `collapse_ratio`, default $10^{-2}$: the data explained
//! as white noise) is flagged in [`Collapse`], not rejected. New poses are projected with
//! [`Gplvm::project`] ([project]).
//!
//! # Example
//! ```
//! use latent_dmp::latent::gplvm::GplvmParams;
//! use latent_dmp::latent::{LatentModel, Method};
//! use latent_dmp::Sequences;
//! use nalgebra::DMatrix;
//! let y = DMatrix::from_fn(20, 4, |i, j| ((i as f64) * 0.3 + j as f64).sin());
//! let seqs = Sequences::from_stacked(y, vec![10, 10]).unwrap();
//! let x0 = DMatrix::from_fn(20, 2, |i, j| ((i % 10) as f64 / 9.0 - 0.5) * (1.0 - j as f64) + 0.1 * j as f64 * (i / 10) as f64);
//! let params = GplvmParams { max_iterations: 30, ..GplvmParams::default() };
//! let model = params.fit(&seqs, &x0, None).unwrap();
//! assert_eq!(model.method(), Method::Gplvm);
//! assert!(model.report().objective < model.report().initial_objective);
//! let ymap = model.map_to_data(model.latent_points()).unwrap();
//! assert_eq!(ymap.shape(), (20, 4));
//! ```
//!
//! # References
//! * N. D. Lawrence, "Probabilistic non-linear principal component analysis with Gaussian
//!   process latent variable models", *JMLR* 6, 2005.
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §III-B and §IV-B.
//! * GPmat `fgplvm` toolbox (`fgplvmCreate.m`, `fgplvmOptions.m`, `fgplvmOptimise.m`),
//!   github.com/SheffieldML/GPmat.

pub mod back;
pub mod dynamics;
pub mod objective;
pub mod prior;
pub mod project;
pub mod sparse;

pub use crate::latent::ProjectionOptions;
pub use back::BackConstraint;
pub use dynamics::GpdmDynamics;
pub use objective::GplvmObjective;
pub use prior::{LatentPrior, SimpleSequencePrior, TaskAlignment, Template};
pub use project::PointObjective;

use super::{
    FitReport, LatentError, LatentModel, MapWorkspace, Method, check_latent_points, check_poses,
};
use crate::Sequences;
use crate::gp::{GpPosterior, KernelParams, Transform};
use crate::latent::error::{invalid, optim};
use crate::optim::{OptimOptions, OptimReport, Optimiser};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Model name in errors.
const MODEL: &str = "gplvm";

/// Parameters of a GPLVM fit.
///
/// Defaults (GPmat `fgplvmOptions` + the paper): latent dimension 2, 500 iterations of netlab
/// SCG with tolerances $10^{-4}$, kernel parameters through `exp`, initial kernel
/// $(1, 1, e^{-2}, e^{-2})$, $\mathcal N(0, I)$ prior, no back constraint, no dynamics,
/// collapse ratio $10^{-2}$, 10 Cholesky jitter attempts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GplvmParams {
    /// Latent dimension $q$.
    pub latent_dim: usize,
    /// Iteration limit of the optimiser (netlab `options(14)`; files written before the
    /// name was unified spell it `iterations`).
    #[serde(alias = "iterations")]
    pub max_iterations: usize,
    /// Optimiser.
    pub optimiser: Optimiser,
    /// SCG step tolerance (netlab `options(2)`).
    pub x_tolerance: f64,
    /// SCG function-change tolerance (netlab `options(3)`).
    pub f_tolerance: f64,
    /// Transform of the positive kernel parameters.
    pub transform: Transform,
    /// Initial kernel parameters.
    pub initial_kernel: KernelParams,
    /// Latent prior (ignored when `dynamics` is set, as in GPmat).
    pub prior: LatentPrior,
    /// Kernel-based-regression back constraint.
    pub back_constraint: Option<BackConstraint>,
    /// GPDM dynamics (fixed kernel, differences, frozen bias).
    pub dynamics: Option<GpdmDynamics>,
    /// Collapse threshold on $\sigma_f^2 / \sigma_w^2$.
    pub collapse_ratio: f64,
    /// Cholesky attempts with escalating jitter (GPmat `jitChol`: 10).
    pub max_jitter_tries: usize,
}

impl Default for GplvmParams {
    fn default() -> Self {
        Self {
            latent_dim: 2,
            max_iterations: 500,
            optimiser: Optimiser::Scg,
            x_tolerance: 1e-4,
            f_tolerance: 1e-4,
            transform: Transform::Exp,
            initial_kernel: KernelParams::default(),
            prior: LatentPrior::Gaussian,
            back_constraint: None,
            dynamics: None,
            collapse_ratio: 1e-2,
            max_jitter_tries: crate::linalg::Cholesky::DEFAULT_MAX_TRIES,
        }
    }
}

/// Signal-to-noise check of a fitted model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Collapse {
    /// $\sigma_f^2 / \sigma_w^2$ at the end of the fit.
    pub ratio: f64,
    /// Threshold used.
    pub threshold: f64,
    /// `ratio < threshold`: the latent space explains (almost) nothing, the data are modelled
    /// as white noise.
    pub collapsed: bool,
}

impl GplvmParams {
    /// The method this configuration implements: GPDM if dynamics are set, else SS-GPLVM with
    /// the simple sequence prior, else back-constrained GPLVM with a back constraint, else
    /// GPLVM.
    pub fn method(&self) -> Method {
        if self.dynamics.is_some() {
            Method::Gpdm
        } else if matches!(self.prior, LatentPrior::SimpleSequence(_)) {
            Method::SsGplvm
        } else if self.back_constraint.is_some() {
            Method::GplvmBack
        } else {
            Method::Gplvm
        }
    }

    /// Check the parameters against the data and the initial latent points.
    pub fn validate(&self, seqs: &Sequences, x0: &DMatrix<f64>) -> Result<(), LatentError> {
        if self.latent_dim == 0 {
            return Err(invalid(MODEL, "latent_dim", 0, ">= 1"));
        }
        if x0.shape() != (seqs.n_points(), self.latent_dim) {
            return Err(LatentError::Shape {
                model: MODEL,
                what: "initial latent points",
                found_rows: x0.nrows(),
                found_cols: x0.ncols(),
                expected: format!("{}x{}", seqs.n_points(), self.latent_dim),
            });
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(x0) {
            return Err(LatentError::NonFinite {
                model: MODEL,
                what: "initial latent points",
                row,
                col,
            });
        }
        self.initial_kernel.validate()?;
        for (name, v) in [
            ("x_tolerance", self.x_tolerance),
            ("f_tolerance", self.f_tolerance),
            ("collapse_ratio", self.collapse_ratio),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(invalid(MODEL, name, v, "finite and >= 0"));
            }
        }
        if self.max_jitter_tries == 0 {
            return Err(invalid(MODEL, "max_jitter_tries", 0, ">= 1"));
        }
        if let LatentPrior::SimpleSequence(p) = &self.prior {
            p.validate(seqs, self.latent_dim)?;
        }
        if let Some(b) = &self.back_constraint {
            b.validate()?;
        }
        if let Some(d) = &self.dynamics {
            d.validate()?;
        }
        Ok(())
    }

    /// Fit the model to `seqs` starting from latent points `x0` (`N × q`, any
    /// initialisation).
    ///
    /// ```
    /// use latent_dmp::latent::gplvm::{GplvmParams, GpdmDynamics};
    /// use latent_dmp::latent::{LatentModel, Method};
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let y = DMatrix::from_fn(16, 3, |i, j| ((i as f64) * 0.4 + j as f64).sin());
    /// let seqs = Sequences::from_stacked(y, vec![8, 8]).unwrap();
    /// let x0 = DMatrix::from_fn(16, 2, |i, j| if j == 0 { (i % 8) as f64 / 7.0 - 0.5 } else { (i / 8) as f64 - 0.5 });
    /// let params = GplvmParams { max_iterations: 20, dynamics: Some(GpdmDynamics::default()), ..GplvmParams::default() };
    /// let model = params.fit(&seqs, &x0, None).unwrap();
    /// assert_eq!(model.method(), Method::Gpdm);
    /// assert_eq!(model.report().iterations, 20);
    /// ```
    pub fn fit(
        &self,
        seqs: &Sequences,
        x0: &DMatrix<f64>,
        observer: Option<&mut dyn crate::optim::Observer>,
    ) -> Result<Gplvm, LatentError> {
        let mut silent = crate::optim::Silent;
        let observer: &mut dyn crate::optim::Observer = match observer {
            Some(o) => o,
            None => &mut silent,
        };
        let mut obj = GplvmObjective::new(self, seqs, x0)?;
        let p0 = obj.initial_point();
        let (p, report) = crate::optim::minimise_observed(
            self.optimiser,
            &mut obj,
            &p0,
            &self.optim_options(),
            observer,
        )
        .map_err(optim(MODEL))?;
        // Re-evaluate at the returned point to leave its factorisation in the buffers.
        obj.evaluate(&p, None)?;
        let max_jitter = obj.max_jitter();
        self.assemble(&obj, seqs, &p, report, max_jitter)
    }

    fn optim_options(&self) -> OptimOptions {
        OptimOptions {
            max_iterations: self.max_iterations,
            x_tolerance: self.x_tolerance,
            f_tolerance: self.f_tolerance,
            ..OptimOptions::default()
        }
    }

    /// One SCG run of `max(limits)` iterations, returning for every iteration limit $k$ in
    /// `limits` the model a fit with `iterations = k` returns (bitwise: the first $k$ SCG
    /// iterations do not depend on the limit, and the iterate after iteration $k$ is kept
    /// through the optimiser's [`Observer::checkpoint`](crate::optim::Observer::checkpoint)).
    /// A limit at or beyond the iteration where the run stopped on its tolerances gets the
    /// final model. `self.iterations` is ignored; `observer` sees every iteration.
    ///
    /// # Errors
    /// As [`GplvmParams::fit`]; [`LatentError::InvalidParameter`] (`optimiser`) for
    /// L-BFGS, which gives no checkpoints, and (`limits`) for an empty list.
    ///
    /// ```
    /// use latent_dmp::latent::gplvm::GplvmParams;
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let y = DMatrix::from_fn(16, 3, |i, j| ((i as f64) * 0.4 + j as f64).sin());
    /// let seqs = Sequences::from_stacked(y, vec![8, 8]).unwrap();
    /// let x0 = DMatrix::from_fn(16, 2, |i, j| if j == 0 { (i % 8) as f64 / 7.0 - 0.5 } else { (i / 8) as f64 - 0.5 });
    /// let params = GplvmParams::default();
    /// let models = params.fit_checkpoints(&seqs, &x0, &[5, 20], &mut latent_dmp::optim::Silent).unwrap();
    /// let short = GplvmParams { max_iterations: 5, ..params }.fit(&seqs, &x0, None).unwrap();
    /// assert_eq!(models[0], short);
    /// ```
    pub fn fit_checkpoints(
        &self,
        seqs: &Sequences,
        x0: &DMatrix<f64>,
        limits: &[usize],
        observer: &mut dyn crate::optim::Observer,
    ) -> Result<Vec<Gplvm>, LatentError> {
        use crate::optim::{Iteration, Objective, Observer};
        use std::cell::Cell;
        if self.optimiser != Optimiser::Scg {
            return Err(invalid(
                MODEL,
                "optimiser",
                format!("{:?}", self.optimiser),
                "SCG (the only optimiser that gives checkpoints)",
            ));
        }
        let Some(&longest) = limits.iter().max() else {
            return Err(invalid(
                MODEL,
                "limits",
                "[]",
                "at least one iteration limit",
            ));
        };
        /// The objective, publishing the largest jitter so far after every evaluation.
        struct Tracked<'a> {
            obj: &'a mut GplvmObjective,
            max_jitter: &'a Cell<f64>,
        }
        impl Objective for Tracked<'_> {
            fn dim(&self) -> usize {
                self.obj.dim()
            }
            fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
                let v = self.obj.value_and_gradient(x, g);
                self.max_jitter.set(self.obj.max_jitter());
                v
            }
        }
        /// Keeps the point, report and largest jitter after every iteration in `limits`.
        struct Keep<'a> {
            limits: &'a [usize],
            max_jitter: &'a Cell<f64>,
            kept: Vec<(usize, Vec<f64>, OptimReport, f64)>,
            inner: &'a mut dyn Observer,
        }
        impl Observer for Keep<'_> {
            fn iteration(&mut self, it: &Iteration) {
                self.inner.iteration(it);
            }
            fn wants_checkpoint(&mut self, it: &Iteration) -> bool {
                self.limits.contains(&it.iteration)
            }
            fn checkpoint(&mut self, x: &[f64], report: &OptimReport) {
                self.kept.push((
                    report.iterations,
                    x.to_vec(),
                    report.clone(),
                    self.max_jitter.get(),
                ));
            }
        }
        let mut obj = GplvmObjective::new(self, seqs, x0)?;
        let p0 = obj.initial_point();
        let max_jitter = Cell::new(0.0);
        let mut keep = Keep {
            limits,
            max_jitter: &max_jitter,
            kept: Vec::new(),
            inner: observer,
        };
        let long = GplvmParams {
            max_iterations: longest,
            ..self.clone()
        };
        let (p_end, report_end) = crate::optim::minimise_observed(
            self.optimiser,
            &mut Tracked {
                obj: &mut obj,
                max_jitter: &max_jitter,
            },
            &p0,
            &long.optim_options(),
            &mut keep,
        )
        .map_err(optim(MODEL))?;
        let kept = keep.kept;
        let mut models = Vec::with_capacity(limits.len());
        for &k in limits {
            let (p, report, jitter_so_far) = match kept.iter().find(|c| c.0 == k) {
                Some((_, p, r, j)) => (p.as_slice(), r.clone(), *j),
                None => (p_end.as_slice(), report_end.clone(), max_jitter.get()),
            };
            obj.evaluate(p, None)?;
            // As a run limited to k: its largest jitter, then the re-evaluation's.
            let jitter = jitter_so_far.max(obj.jitter()).max(obj.dynamics_jitter());
            let at_k = GplvmParams {
                max_iterations: k,
                ..self.clone()
            };
            models.push(at_k.assemble(&obj, seqs, p, report, jitter)?);
        }
        Ok(models)
    }

    fn assemble(
        &self,
        obj: &GplvmObjective,
        seqs: &Sequences,
        p: &[f64],
        report: OptimReport,
        max_jitter: f64,
    ) -> Result<Gplvm, LatentError> {
        let (x, kernel) = obj.unpack(p)?;
        let posterior = GpPosterior::fit(&x, seqs.y(), kernel)?;
        let ratio = kernel.rbf_variance / kernel.white_variance;
        Ok(Gplvm {
            method: self.method(),
            params: self.clone(),
            latent: x,
            kernel,
            data_mean: posterior.output_mean().clone(),
            y: seqs.y().clone(),
            lengths: seqs.lengths().to_vec(),
            dynamics_bias: obj.dynamics_bias(),
            back_weights: obj.back_weights(p),
            jitter: posterior.jitter(),
            max_fit_jitter: max_jitter,
            report,
            collapse: Collapse {
                ratio,
                threshold: self.collapse_ratio,
                collapsed: ratio < self.collapse_ratio,
            },
            posterior,
        })
    }
}

/// A fitted GPLVM-family model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gplvm {
    method: Method,
    params: GplvmParams,
    latent: DMatrix<f64>,
    kernel: KernelParams,
    data_mean: DVector<f64>,
    y: DMatrix<f64>,
    lengths: Vec<usize>,
    dynamics_bias: Option<Vec<f64>>,
    back_weights: Option<(DMatrix<f64>, Vec<f64>)>,
    jitter: f64,
    max_fit_jitter: f64,
    report: OptimReport,
    collapse: Collapse,
    posterior: GpPosterior,
}

impl Gplvm {
    /// Shapes and values of a deserialised model (see `AnyModel::check_consistency`).
    pub(crate) fn check_consistency(&self) -> Result<(), String> {
        use crate::latent::error::{expect_finite, expect_lengths, expect_shape};
        let (n, q, d) = (
            self.latent.nrows(),
            self.latent.ncols(),
            self.data_mean.len(),
        );
        if q == 0 {
            return Err("no latent dimensions".into());
        }
        expect_shape("training data", &self.y, n, d)?;
        expect_lengths(&self.lengths, n)?;
        self.kernel.validate().map_err(|e| e.to_string())?;
        for (name, v) in [
            ("latent points", self.latent.as_slice()),
            ("training data", self.y.as_slice()),
            ("data mean", self.data_mean.as_slice()),
        ] {
            expect_finite(name, v)?;
        }
        if let Some((a, b)) = &self.back_weights {
            expect_shape("back-constraint weights", a, n, q)?;
            if b.len() != q {
                return Err(format!(
                    "back-constraint bias has {} entries, expected {q}",
                    b.len()
                ));
            }
        }
        self.posterior.check_consistency(&self.latent, d)
    }

    /// Which variant of the family the model is.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The parameters the model was fitted with.
    pub fn params(&self) -> &GplvmParams {
        &self.params
    }

    /// Learned kernel parameters.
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

    /// What the optimiser did.
    pub fn report(&self) -> &OptimReport {
        &self.report
    }

    /// Signal-to-noise collapse check.
    pub fn collapse(&self) -> &Collapse {
        &self.collapse
    }

    /// Jitter added to $K$ for the final posterior (0 if none was needed).
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Largest jitter any objective evaluation of the fit needed (GPmat `jitChol` escalation).
    pub fn max_fit_jitter(&self) -> f64 {
        self.max_fit_jitter
    }

    /// Frozen GPDM bias (GPDM models only).
    pub fn dynamics_bias(&self) -> Option<&[f64]> {
        self.dynamics_bias.as_deref()
    }

    /// Back-constraint weights $(A, b)$ (back-constrained models only).
    pub fn back_weights(&self) -> Option<(&DMatrix<f64>, &[f64])> {
        self.back_weights.as_ref().map(|(a, b)| (a, b.as_slice()))
    }

    /// The GP posterior latent → data.
    pub fn posterior(&self) -> &GpPosterior {
        &self.posterior
    }

    /// Posterior mean in data space at latent points `z` (`M × q`).
    pub fn try_map_to_data(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        Ok(self.posterior.mean(z)?)
    }

    /// Posterior variance at latent points `z` (notes: includes bias and white).
    pub fn try_predictive_variance(&self, z: &DMatrix<f64>) -> Result<DVector<f64>, LatentError> {
        Ok(self.posterior.variance(z)?)
    }

    /// Project new poses `y` (`M × D`, one per row) into the latent space: for each row, the
    /// latent point maximising the point likelihood (+ the Gaussian prior where configured),
    /// from the latent point of the nearest training pose. Returns `M × q`.
    ///
    /// ```
    /// use latent_dmp::latent::gplvm::{GplvmParams, ProjectionOptions};
    /// use latent_dmp::latent::LatentModel;
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let y = DMatrix::from_fn(16, 3, |i, j| ((i as f64) * 0.4 + j as f64).sin());
    /// let seqs = Sequences::from_stacked(y.clone(), vec![8, 8]).unwrap();
    /// let x0 = DMatrix::from_fn(16, 2, |i, j| if j == 0 { (i % 8) as f64 / 7.0 - 0.5 } else { (i / 8) as f64 - 0.5 });
    /// let model = GplvmParams { max_iterations: 50, ..GplvmParams::default() }.fit(&seqs, &x0, None).unwrap();
    /// let z = model.project(&y.rows(3, 1).into_owned(), &ProjectionOptions::default()).unwrap();
    /// assert_eq!(z.shape(), (1, 2));
    /// let back = model.map_to_data(&z).unwrap();
    /// assert!((back.row(0) - y.row(3)).norm() < 0.1 * y.row(3).norm());
    /// ```
    pub fn project(
        &self,
        y: &DMatrix<f64>,
        opts: &ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        let gaussian = matches!(self.params.prior, LatentPrior::Gaussian);
        project::project_poses(&self.posterior, &self.latent, &self.y, y, gaussian, opts)
    }
}

impl LatentModel for Gplvm {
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

    /// Posterior mean + data mean, with $k(Z_*, X)$ in the workspace
    /// ([`GpPosterior::mean_into`]).
    fn map_into(
        &self,
        z: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        work: &mut MapWorkspace,
    ) -> Result<(), LatentError> {
        check_latent_points(self, z)?;
        Ok(self.posterior.mean_into(z, &mut work.cross, out)?)
    }

    fn map_to_data(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        check_latent_points(self, z)?;
        Ok(self.posterior.mean(z)?)
    }

    /// Posterior variance including bias and white.
    fn predictive_variance(&self, z: &DMatrix<f64>) -> Result<Option<DVector<f64>>, LatentError> {
        check_latent_points(self, z)?;
        Ok(Some(self.posterior.variance(z)?))
    }

    /// [`Gplvm::project`].
    fn project(
        &self,
        y: &DMatrix<f64>,
        opts: &ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        check_poses(self, y)?;
        Gplvm::project(self, y, opts)
    }

    fn projection_kind(&self) -> &'static str {
        "gplvm-projection"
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
        match (&self.params.prior, self.method) {
            (LatentPrior::SimpleSequence(p), Method::SsGplvm) => Some(p.template.matrix()),
            _ => None,
        }
    }
}
