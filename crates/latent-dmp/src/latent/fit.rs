//! One entry point for fitting any latent model of the paper: [`fit`] with a [`FitSpec`]
//! (method, initialisation, latent dimension, iterations, prior settings, seed) returns an
//! [`AnyModel`] that implements [`LatentModel`] and serialises with its method tag.
//!
//! Configuration of the paper's methods (§IV):
//!
//! | method | model |
//! |---|---|
//! | `joint` | identity (DMP in joint space) |
//! | `pca` | PCA, `latent_dim` components (the paper: 2 and 10) |
//! | `gtm` | GTM, 16 × 16 latent grid, 4 × 4 RBF centres |
//! | `ukr` | UKR from the initialisation |
//! | `gplvm` | GPLVM, N(0, I) prior, kernel rbf + bias + white learned, SCG |
//! | `gplvm-back` | GPLVM with kbr back constraints, rbf of width 5 (γ = 1/25) |
//! | `gpdm` | GPLVM with GPDM dynamics on differences (γ 1, var 0.01, white 1e-6, fixed) |
//! | `ss-gplvm` | GPLVM with the simple sequence prior, σ² = 1e-3, template a line (the mean of the parallel-lines initialisation) |
//!
//! Beyond the paper, [`FitSpec::sequence_prior`] = [`SequencePrior::TaskAligned`] ties the
//! SS-GPLVM's translations to the demonstrations' task values
//! ([`TaskAlignment`]).
//!
//! For long demonstrations, [`FitSpec::inducing_points`] replaces the full GP of `gplvm` and
//! `ss-gplvm` by its FITC approximation with $M$ inducing points
//! ([`SparseGplvm`], $O(NM^2)$ per evaluation instead of
//! $O(N^3)$). The paper fits the full model (the default).
//!
//! # Example
//! ```
//! use latent_dmp::latent::fit::{fit, FitSpec};
//! use latent_dmp::latent::{LatentModel, Method};
//! use latent_dmp::Sequences;
//! use nalgebra::DMatrix;
//! let y = DMatrix::from_fn(20, 3, |i, j| ((i % 10) as f64 * 0.3 + j as f64).sin());
//! let seqs = Sequences::from_stacked(y, vec![10, 10]).unwrap();
//! let spec = FitSpec { method: Method::SsGplvm, max_iterations: 20, ..FitSpec::default() };
//! let model = fit(&spec, &seqs, None).unwrap();
//! assert_eq!(model.latent_points().shape(), (20, 2));
//! ```

use super::gplvm::sparse::{SparseGplvm, SparseGplvmParams};
use super::gplvm::{
    BackConstraint, GpdmDynamics, Gplvm, GplvmParams, LatentPrior, SimpleSequencePrior,
    TaskAlignment, Template,
};
use super::gtm::{Gtm, GtmParams};
use super::identity::Identity;
use super::pca::{Pca, PcaParams};
use super::ukr::{Ukr, UkrParams};
use super::{FitReport, LatentModel, MapWorkspace, Method, ProjectionOptions, error::LatentError};
use crate::init::{Init, InitError, InitParams, initialise, lines};
use crate::sequences::Sequences;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Shapes of the SS-GPLVM template (the paper's Fig. 9(a) compares several).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TemplateKind {
    /// A straight line: the mean of the parallel-lines initialisation (the paper's choice).
    #[default]
    Line,
    /// A shallow circular arc (curvature 0.5).
    ArcShallow,
    /// A strongly bent circular arc (curvature 1.5).
    ArcDeep,
    /// An S-shaped curve.
    SCurve,
}

impl TemplateKind {
    /// The templates of Fig. 9(a).
    pub const FIG9A: [TemplateKind; 4] = [
        TemplateKind::Line,
        TemplateKind::ArcShallow,
        TemplateKind::ArcDeep,
        TemplateKind::SCurve,
    ];

    /// Name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            TemplateKind::Line => "line",
            TemplateKind::ArcShallow => "arc-shallow",
            TemplateKind::ArcDeep => "arc-deep",
            TemplateKind::SCurve => "s-curve",
        }
    }

    /// The template for sequences of `t` frames in `q` latent dimensions.
    pub fn template(self, t: usize, q: usize) -> Result<Template, LatentError> {
        match self {
            TemplateKind::Line => Template::line(t, q),
            TemplateKind::ArcShallow => Template::arc(t, q, 0.5),
            TemplateKind::ArcDeep => Template::arc(t, q, 1.5),
            TemplateKind::SCurve => Template::s_curve(t, q, 0.5),
        }
    }

    /// The template's first two coordinates, for plots.
    pub fn curve(self, t: usize, q: usize) -> Result<Vec<[f64; 2]>, LatentError> {
        let m = self.template(t, q)?;
        let m = m.matrix();
        Ok((0..m.nrows())
            .map(|i| [m[(i, 0)], if m.ncols() > 1 { m[(i, 1)] } else { 0.0 }])
            .collect())
    }
}

impl std::str::FromStr for TemplateKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TemplateKind::FIG9A
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown template '{s}'; expected one of: {}",
                    TemplateKind::FIG9A.map(TemplateKind::name).join(", ")
                )
            })
    }
}

/// The SS-GPLVM's sequence prior.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SequencePrior {
    /// The paper's: every sequence a translated template, the translation free with unit
    /// variance.
    #[default]
    Translation,
    /// Beyond the paper: the translations on a line in the sequences' task values
    /// ([`TaskAlignment`]; needs [`FitSpec::task_values`]).
    TaskAligned,
}

impl SequencePrior {
    /// Both priors.
    pub const ALL: [SequencePrior; 2] = [SequencePrior::Translation, SequencePrior::TaskAligned];

    /// Name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SequencePrior::Translation => "translation",
            SequencePrior::TaskAligned => "task-aligned",
        }
    }
}

impl std::str::FromStr for SequencePrior {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SequencePrior::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                format!("unknown sequence prior '{s}'; expected one of: translation, task-aligned")
            })
    }
}

/// What to fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FitSpec {
    /// Method.
    pub method: Method,
    /// Initialisation of the latent points (methods that take one).
    pub init: Init,
    /// Parameters of the initialisations.
    pub init_params: InitParams,
    /// Latent dimension $q$ (ignored by `joint`; GTM is always 2-D).
    pub latent_dim: usize,
    /// Iteration limit of the optimiser (GPLVM family, UKR) and of GTM's EM. Default 500,
    /// the paper's (GPmat's) limit; on Table II's punches longer fits reconstruct better but
    /// modulate no better on average ([`crate::experiments::convergence`]). Files written
    /// before the name was unified spell it `iterations`.
    #[serde(alias = "iterations")]
    pub max_iterations: usize,
    /// σ² of the simple sequence prior.
    pub sigma2: f64,
    /// Template of the simple sequence prior.
    pub template: TemplateKind,
    /// Inverse width γ of the back-constraint kernel (default 1/25: "width 5").
    pub back_inverse_width: f64,
    /// Seed of every random choice.
    pub seed: u64,
    /// When the kNN graph of Isomap, LLE or Laplacian eigenmaps is disconnected, grow `k`
    /// by one until it is connected (at most to `3k`) instead of failing. Off by default
    /// (the paper's k); the arm experiment turns it on, since its k are not given in the
    /// paper and small demonstration subsets can split into separate movements. The `k`
    /// actually used is in the returned init parameters.
    pub grow_k_until_connected: bool,
    /// Fit `gplvm` or `ss-gplvm` with the sparse FITC approximation and this many inducing
    /// points ($1 \le M \le N$; GPmat `numActive`) instead of the full GP. `None` (the
    /// default, the paper's setting) fits the full model. Other methods reject it.
    pub inducing_points: Option<usize>,
    /// The SS-GPLVM's sequence prior (default the paper's [`SequencePrior::Translation`]).
    pub sequence_prior: SequencePrior,
    /// $\sigma_b^2$ of [`SequencePrior::TaskAligned`]: variance of a translation about the
    /// line in the task value.
    pub translation_variance: f64,
    /// $\beta^2$ of [`SequencePrior::TaskAligned`]: prior variance of the line's slope per
    /// unit standardised task value.
    pub slope_variance: f64,
    /// One task value per demonstration, for [`SequencePrior::TaskAligned`]. The pipeline's
    /// fits ([`LatentDmpModel::fit`](crate::pipeline::LatentDmpModel::fit)) fill it from
    /// the demonstrations' given or measured task values when it is `None`.
    pub task_values: Option<Vec<f64>>,
}

impl Default for FitSpec {
    fn default() -> Self {
        Self {
            method: Method::SsGplvm,
            init: Init::Lines,
            init_params: InitParams::default(),
            latent_dim: 2,
            max_iterations: 500,
            sigma2: SimpleSequencePrior::DEFAULT_SIGMA2,
            template: TemplateKind::Line,
            back_inverse_width: BackConstraint::default().inverse_width,
            seed: 0,
            grow_k_until_connected: false,
            inducing_points: None,
            sequence_prior: SequencePrior::Translation,
            translation_variance: TaskAlignment::DEFAULT_TRANSLATION_VARIANCE,
            slope_variance: TaskAlignment::DEFAULT_SLOPE_VARIANCE,
            task_values: None,
        }
    }
}

/// Training poses from which a full GP fit (`gplvm`, `ss-gplvm`) costs about a second per
/// iteration on 2 cores ($O(N^3)$), so that [`FitSpec::suggests_sparse`] holds.
pub const SLOW_FULL_GP_POSES: usize = 1000;

impl FitSpec {
    /// Check the spec against the training data before anything is allocated: at least two
    /// sequences for the simple sequence prior ([`LatentError::TooFewSequences`]), the latent
    /// dimension ($1 \le q \le D$ for the methods that take one), the inducing points
    /// ($1 \le M \le N$), the iterations (at least 1 for the methods with an
    /// initialisation, at most [`MAX_ITERATIONS`]), $\sigma^2$ and the back-constraint
    /// width (positive and finite) and the memory the fit needs (within
    /// [`MEMORY_BUDGET`]; see [`crate::limits`]). [`fit`] calls it; it is the one check of a
    /// spec (the pipeline, the command line and Python rely on it).
    ///
    /// [`MAX_ITERATIONS`]: crate::limits::MAX_ITERATIONS
    /// [`MEMORY_BUDGET`]: crate::limits::MEMORY_BUDGET
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::fit::FitSpec;
    /// use latent_dmp::latent::LatentError;
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let seqs = Sequences::from_stacked(DMatrix::zeros(20, 3), vec![10, 10]).unwrap();
    /// assert!(FitSpec::default().check(&seqs).is_ok());
    /// let wide = FitSpec { latent_dim: 100_000, ..FitSpec::default() };
    /// assert!(matches!(wide.check(&seqs), Err(LatentError::InvalidParameter { name: "latent_dim", .. })));
    /// let one = Sequences::from_stacked(DMatrix::zeros(10, 3), vec![10]).unwrap();
    /// assert!(matches!(FitSpec::default().check(&one), Err(LatentError::TooFewSequences { found: 1 })));
    /// ```
    pub fn check(&self, seqs: &Sequences) -> Result<(), LatentError> {
        let (n, d) = (seqs.n_points(), seqs.dim());
        let invalid = |name, value: String, expected: String| LatentError::InvalidParameter {
            model: self.method.name(),
            name,
            value,
            expected,
        };
        let q = match self.method {
            Method::Joint => d,
            Method::Gtm => 2,
            _ => self.latent_dim,
        };
        if !matches!(self.method, Method::Joint | Method::Gtm) && !(1..=d).contains(&q) {
            return Err(invalid(
                "latent_dim",
                q.to_string(),
                format!("at least 1 and at most {d} (the pose dimension)"),
            ));
        }
        if self.method != Method::Joint && self.latent_dim == 0 {
            return Err(invalid("latent_dim", "0".into(), "at least 1".into()));
        }
        if self.method.uses_init() && self.max_iterations == 0 {
            return Err(invalid("max_iterations", "0".into(), "at least 1".into()));
        }
        for (name, v) in [
            ("sigma2", self.sigma2),
            ("back_inverse_width", self.back_inverse_width),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(invalid(
                    name,
                    v.to_string(),
                    "a positive finite number".into(),
                ));
            }
        }
        if self.max_iterations > crate::limits::MAX_ITERATIONS {
            return Err(invalid(
                "max_iterations",
                self.max_iterations.to_string(),
                format!("at most {}", crate::limits::MAX_ITERATIONS),
            ));
        }
        if let Some(m) = self.inducing_points
            && !(1..=n).contains(&m)
        {
            return Err(invalid(
                "inducing_points",
                m.to_string(),
                format!("at least 1 and at most {n} inducing points (the training poses)"),
            ));
        }
        if self.method == Method::SsGplvm && seqs.n_seq() < 2 {
            return Err(LatentError::TooFewSequences {
                found: seqs.n_seq(),
            });
        }
        let (nf, df, qf) = (n as f64, d as f64, q as f64);
        let init = if !self.method.uses_init() {
            0.0
        } else if matches!(self.init, Init::Isomap | Init::Lle | Init::Le) {
            4.0 * nf * nf
        } else {
            nf * qf + df * df
        };
        let model = match (self.method, self.inducing_points) {
            (_, Some(m)) => 10.0 * nf * m as f64 + 6.0 * (m as f64).powi(2),
            (Method::Joint, _) => nf * df,
            (Method::Pca, _) => 3.0 * df * df,
            (Method::Gtm, _) => {
                let k = GtmParams::default().grid_size.pow(2) as f64;
                4.0 * nf * k + 2.0 * k * df
            }
            (Method::Ukr, _) => 8.0 * nf * nf,
            _ => 10.0 * nf * nf + 4.0 * nf * qf,
        };
        let hint = if self.inducing_points.is_none()
            && matches!(self.method, Method::Gplvm | Method::SsGplvm)
        {
            "; fit with fewer poses (resample the demonstrations) or with the sparse \
             approximation (inducing points, e.g. 200)"
        } else {
            "; fit with fewer poses (resample the demonstrations)"
        };
        crate::limits::check_memory(
            4.0 * nf * df + init + model,
            || format!("a {} fit of {n} poses × {d} channels", self.method),
            hint,
        )?;
        Ok(())
    }

    /// Whether a fit of `n_points` training poses is slow enough with the full GP (`gplvm`
    /// or `ss-gplvm` without [`inducing_points`](Self::inducing_points), at least
    /// [`SLOW_FULL_GP_POSES`]) that a front end should suggest the sparse approximation.
    ///
    /// ```
    /// use latent_dmp::latent::fit::FitSpec;
    /// assert!(FitSpec::default().suggests_sparse(1200));
    /// assert!(!FitSpec::default().suggests_sparse(99));
    /// assert!(!FitSpec { inducing_points: Some(200), ..FitSpec::default() }.suggests_sparse(1200));
    /// ```
    pub fn suggests_sparse(&self, n_points: usize) -> bool {
        self.inducing_points.is_none()
            && matches!(self.method, Method::Gplvm | Method::SsGplvm)
            && n_points >= SLOW_FULL_GP_POSES
    }

    /// The GPLVM parameters this spec stands for (GPLVM-family methods only).
    pub fn gplvm_params(&self, seqs: &Sequences) -> Result<GplvmParams, LatentError> {
        let mut p = GplvmParams {
            latent_dim: self.latent_dim,
            max_iterations: self.max_iterations,
            ..GplvmParams::default()
        };
        match self.method {
            Method::GplvmBack => {
                p.back_constraint = Some(BackConstraint {
                    inverse_width: self.back_inverse_width,
                })
            }
            Method::Gpdm => p.dynamics = Some(GpdmDynamics::default()),
            Method::SsGplvm => {
                let t = seqs
                    .equal_length()
                    .ok_or_else(|| LatentError::UnequalLengths {
                        lengths: seqs.lengths().to_vec(),
                    })?;
                let template = match self.template {
                    // The paper: the mean over sequences of the parallel-lines initialisation.
                    TemplateKind::Line => Template::mean_of(
                        &lines(seqs, self.latent_dim, &self.init_params.lines)?,
                        seqs,
                    )?,
                    other => other.template(t, self.latent_dim)?,
                };
                let task = match self.sequence_prior {
                    SequencePrior::Translation => None,
                    SequencePrior::TaskAligned => {
                        let values = self
                            .task_values
                            .clone()
                            .filter(|v| v.len() == seqs.n_seq())
                            .ok_or_else(|| LatentError::InvalidParameter {
                                model: self.method.name(),
                                name: "task_values",
                                value: format!("{:?}", self.task_values.as_ref().map(|v| v.len())),
                                expected: format!(
                                    "one task value per demonstration ({}) for the \
                                     task-aligned sequence prior",
                                    seqs.n_seq()
                                ),
                            })?;
                        Some(TaskAlignment {
                            translation_variance: self.translation_variance,
                            slope_variance: self.slope_variance,
                            ..TaskAlignment::new(values)
                        })
                    }
                };
                p.prior = LatentPrior::SimpleSequence(SimpleSequencePrior {
                    template,
                    sigma2: self.sigma2,
                    task,
                });
            }
            _ => {}
        }
        Ok(p)
    }
}

/// A fitted latent model of any method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
#[allow(clippy::large_enum_variant)]
pub enum AnyModel {
    /// Joint space (identity).
    Identity(Identity),
    /// PCA.
    Pca(Pca),
    /// GTM.
    Gtm(Gtm),
    /// UKR.
    Ukr(Ukr),
    /// GPLVM family (GPLVM, back constraints, GPDM, SS-GPLVM).
    Gplvm(Gplvm),
    /// Sparse (inducing-point) GPLVM or SS-GPLVM.
    SparseGplvm(SparseGplvm),
}

impl AnyModel {
    fn inner(&self) -> &dyn LatentModel {
        match self {
            AnyModel::Identity(m) => m,
            AnyModel::Pca(m) => m,
            AnyModel::Gtm(m) => m,
            AnyModel::Ukr(m) => m,
            AnyModel::Gplvm(m) => m,
            AnyModel::SparseGplvm(m) => m,
        }
    }

    /// Which method produced the model.
    pub fn method(&self) -> Method {
        match self {
            AnyModel::Identity(m) => m.method(),
            AnyModel::Pca(m) => m.method(),
            AnyModel::Gtm(m) => m.method(),
            AnyModel::Ukr(m) => m.method(),
            AnyModel::Gplvm(m) => m.method(),
            AnyModel::SparseGplvm(m) => m.method(),
        }
    }

    /// Serialise to JSON (tagged with `kind`).
    pub fn to_json(&self) -> Result<String, LatentError> {
        serde_json::to_string(self).map_err(|e| LatentError::Format {
            message: e.to_string(),
        })
    }

    /// Load from JSON written by [`AnyModel::to_json`] (or any serde_json serialisation of an
    /// `AnyModel`). Matrix shapes whose entry count overflows are rejected before decoding
    /// (see the crate's JSON checks), so no input panics.
    ///
    /// ```
    /// use latent_dmp::latent::fit::{fit, AnyModel, FitSpec};
    /// use latent_dmp::latent::Method;
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let y = DMatrix::from_fn(8, 3, |i, j| (i as f64 * 0.4 + j as f64).sin());
    /// let seqs = Sequences::from_stacked(y, vec![8]).unwrap();
    /// let spec = FitSpec { method: Method::Pca, ..FitSpec::default() };
    /// let model = fit(&spec, &seqs, None).unwrap();
    /// let back = AnyModel::from_json(&model.to_json().unwrap()).unwrap();
    /// assert_eq!(back, model);
    /// assert!(AnyModel::from_json(r#"{"kind":"identity","y":[[],4294967296,4294967296]}"#).is_err());
    /// ```
    pub fn from_json(json: &str) -> Result<Self, LatentError> {
        let fmt = |e: serde_json::Error| LatentError::Format {
            message: format!("line {}, column {}: {e}", e.line(), e.column()),
        };
        let value: serde_json::Value = serde_json::from_str(json).map_err(fmt)?;
        crate::json::check_matrix_shapes(&value)
            .map_err(|message| LatentError::Format { message })?;
        let model: Self = serde_json::from_value(value).map_err(|e| LatentError::Format {
            message: e.to_string(),
        })?;
        model.check_consistency()?;
        Ok(model)
    }

    /// Check that the parts of a model fit together (shapes, finiteness, positive
    /// parameters), so that a model read from a file maps latent points without panicking.
    /// [`from_json`](Self::from_json) calls it; a model made by a fit always passes.
    pub fn check_consistency(&self) -> Result<(), LatentError> {
        let res = match self {
            AnyModel::Identity(m) => m.check_consistency(),
            AnyModel::Pca(m) => m.check_consistency(),
            AnyModel::Gtm(m) => m.check_consistency(),
            AnyModel::Ukr(m) => m.check_consistency(),
            AnyModel::Gplvm(m) => m.check_consistency(),
            AnyModel::SparseGplvm(m) => m.check_consistency(),
        };
        res.map_err(|message| LatentError::Format {
            message: format!("inconsistent {:?} model: {message}", self.method()),
        })
    }

    /// The GPLVM-family model, if this is one.
    pub fn as_gplvm(&self) -> Option<&Gplvm> {
        match self {
            AnyModel::Gplvm(m) => Some(m),
            _ => None,
        }
    }
}

/// Every operation forwards to the fitted model.
impl LatentModel for AnyModel {
    fn name(&self) -> &'static str {
        self.inner().name()
    }
    fn latent_dim(&self) -> usize {
        self.inner().latent_dim()
    }
    fn data_dim(&self) -> usize {
        self.inner().data_dim()
    }
    fn latent_points(&self) -> &DMatrix<f64> {
        self.inner().latent_points()
    }
    fn map_into(
        &self,
        z: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        work: &mut MapWorkspace,
    ) -> Result<(), LatentError> {
        self.inner().map_into(z, out, work)
    }
    fn map_to_data(&self, z: &DMatrix<f64>) -> Result<DMatrix<f64>, LatentError> {
        self.inner().map_to_data(z)
    }
    fn predictive_variance(&self, z: &DMatrix<f64>) -> Result<Option<DVector<f64>>, LatentError> {
        self.inner().predictive_variance(z)
    }
    fn project(
        &self,
        y: &DMatrix<f64>,
        opts: &ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        self.inner().project(y, opts)
    }
    fn projection_kind(&self) -> &'static str {
        self.inner().projection_kind()
    }
    fn fit_report(&self) -> FitReport {
        self.inner().fit_report()
    }
    fn sequence_template(&self) -> Option<&DMatrix<f64>> {
        self.inner().sequence_template()
    }
}

/// Initial latent points of `spec` for `seqs`, with the connectivity fallback of
/// [`FitSpec::grow_k_until_connected`]; returns the points and the parameters used.
pub fn initial_latents(
    spec: &FitSpec,
    seqs: &Sequences,
    q: usize,
) -> Result<(DMatrix<f64>, InitParams), LatentError> {
    let mut params = spec.init_params.clone();
    loop {
        match initialise(spec.init, seqs, q, &params, spec.seed) {
            Ok(x) => return Ok((x, params)),
            Err(InitError::DisconnectedGraph { method, k, .. }) if spec.grow_k_until_connected => {
                let k0 = match method {
                    Init::Isomap => spec.init_params.isomap.k,
                    Init::Lle => spec.init_params.lle.k,
                    _ => spec.init_params.laplacian.k,
                };
                if k + 1 > 3 * k0 || k + 1 >= seqs.n_points() {
                    return Err(initialise(spec.init, seqs, q, &params, spec.seed)
                        .err()
                        .map(LatentError::Init)
                        .expect("failed above"));
                }
                match method {
                    Init::Isomap => params.isomap.k = k + 1,
                    Init::Lle => params.lle.k = k + 1,
                    _ => params.laplacian.k = k + 1,
                }
            }
            Err(e) => return Err(e.into()),
        }
    }
}

/// Fit the model described by `spec` to `seqs`, reporting every optimiser iteration of the
/// GPLVM family's fits to `observer` if one is given (for progress bars; the library prints
/// nothing).
///
/// # Errors
/// [`FitSpec::check`] first, then the errors of the initialisation and the fit.
///
/// # Example
/// ```
/// use latent_dmp::latent::fit::{fit, FitSpec};
/// use latent_dmp::optim::Iteration;
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let y = DMatrix::from_fn(20, 3, |i, j| ((i % 10) as f64 * 0.3 + j as f64).sin());
/// let seqs = Sequences::from_stacked(y, vec![10, 10]).unwrap();
/// let spec = FitSpec { max_iterations: 15, ..FitSpec::default() };
/// let mut last = None;
/// let model = fit(&spec, &seqs, Some(&mut |it: &Iteration| last = Some(it.iteration))).unwrap();
/// assert_eq!(last, Some(15));
/// // without an observer
/// assert_eq!(fit(&spec, &seqs, None).unwrap(), model);
/// ```
pub fn fit(
    spec: &FitSpec,
    seqs: &Sequences,
    observer: Option<&mut dyn crate::optim::Observer>,
) -> Result<AnyModel, LatentError> {
    spec.check(seqs)?;
    let x0 = |q: usize| initial_latents(spec, seqs, q).map(|(x, _)| x);
    if let Some(m) = spec.inducing_points {
        if !matches!(spec.method, Method::Gplvm | Method::SsGplvm) {
            return Err(LatentError::SparseUnavailable {
                method: spec.method,
            });
        }
        let params = SparseGplvmParams {
            base: spec.gplvm_params(seqs)?,
            inducing_points: m,
            ..SparseGplvmParams::default()
        };
        return Ok(AnyModel::SparseGplvm(params.fit(
            seqs,
            &x0(spec.latent_dim)?,
            observer,
        )?));
    }
    Ok(match spec.method {
        Method::Joint => AnyModel::Identity(Identity::fit(seqs)),
        Method::Pca => AnyModel::Pca(Pca::fit(
            seqs,
            &PcaParams {
                latent_dim: spec.latent_dim,
                ..PcaParams::default()
            },
        )?),
        Method::Gtm => AnyModel::Gtm(Gtm::fit(seqs, &GtmParams::default())?),
        Method::Ukr => AnyModel::Ukr(Ukr::fit(
            seqs,
            &x0(spec.latent_dim)?,
            &UkrParams {
                max_iterations: spec.max_iterations as u64,
                ..UkrParams::default()
            },
        )?),
        Method::Gplvm | Method::GplvmBack | Method::Gpdm | Method::SsGplvm => {
            let params = spec.gplvm_params(seqs)?;
            AnyModel::Gplvm(params.fit(seqs, &x0(spec.latent_dim)?, observer)?)
        }
    })
}

/// One fit per iteration limit at the cost of the longest: for every $k$ in `limits`, the
/// model [`fit`] returns with `iterations = k` (bitwise), from one SCG run of `max(limits)`
/// iterations that keeps the iterate after each limit
/// ([`GplvmParams::fit_checkpoints`]). `spec.max_iterations` is ignored. GPLVM family only,
/// full GP (no inducing points).
///
/// # Errors
/// [`LatentError::InvalidParameter`] (`method`, `inducing_points`, `iterations`) for a method other than
/// the GPLVM family, a sparse fit or a limit above [`MAX_ITERATIONS`](crate::limits::MAX_ITERATIONS);
/// then the errors of [`fit`].
///
/// # Example
/// ```
/// use latent_dmp::latent::fit::{fit, fit_checkpoints, FitSpec};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let y = DMatrix::from_fn(20, 3, |i, j| ((i % 10) as f64 * 0.3 + j as f64).sin());
/// let seqs = Sequences::from_stacked(y, vec![10, 10]).unwrap();
/// let spec = FitSpec::default();
/// let models = fit_checkpoints(&spec, &seqs, &[3, 10], &mut latent_dmp::optim::Silent).unwrap();
/// let ten = fit(&FitSpec { max_iterations: 10, ..spec }, &seqs, None).unwrap();
/// assert_eq!(models[1], ten);
/// ```
pub fn fit_checkpoints(
    spec: &FitSpec,
    seqs: &Sequences,
    limits: &[usize],
    observer: &mut dyn crate::optim::Observer,
) -> Result<Vec<AnyModel>, LatentError> {
    let invalid = |name, value: String, expected: &str| LatentError::InvalidParameter {
        model: spec.method.name(),
        name,
        value,
        expected: expected.to_string(),
    };
    if !matches!(
        spec.method,
        Method::Gplvm | Method::GplvmBack | Method::Gpdm | Method::SsGplvm
    ) {
        return Err(invalid(
            "method",
            spec.method.name().to_string(),
            "one of the GPLVM family (gplvm, gplvm-back, gpdm, ss-gplvm)",
        ));
    }
    if spec.inducing_points.is_some() {
        return Err(invalid(
            "inducing_points",
            format!("{:?}", spec.inducing_points),
            "none (checkpoints are kept for the full GP only)",
        ));
    }
    let longest = limits.iter().copied().max().unwrap_or(0);
    FitSpec {
        max_iterations: longest,
        ..spec.clone()
    }
    .check(seqs)?;
    let (x0, _) = initial_latents(spec, seqs, spec.latent_dim)?;
    let params = spec.gplvm_params(seqs)?;
    Ok(params
        .fit_checkpoints(seqs, &x0, limits, observer)?
        .into_iter()
        .map(AnyModel::Gplvm)
        .collect())
}
