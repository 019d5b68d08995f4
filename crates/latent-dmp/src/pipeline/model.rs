//! The fitted latent DMP model, its file format and generation requests.
//!
//! A model file is the JSON serialisation of [`LatentDmpModel`] with a top-level
//! `format_version` (currently [`FORMAT_VERSION`]); [`LatentDmpModel::from_json`] refuses
//! any other version before decoding the rest.
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §III (learn on one sequence, modulate $z_0$ and $g$, interpolate).

use super::demos::{DemoMeta, Demonstrations};
use super::modulation;
use super::{Body, Generator, PipelineError, TaskKnot, TaskRegression};
use crate::data::punches::Hand;
use crate::dmp::{Dmp, DmpParams};
use crate::eval::column_variance;
use crate::latent::fit::{AnyModel, FitSpec, fit_observed};
use crate::latent::{LatentModel, Method};
use crate::sequences::Sequences;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Version of the model file format written and read by this library.
pub const FORMAT_VERSION: u32 = 1;

/// What a model keeps besides the fitted numbers: body, names, provenance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelMeta {
    /// Kinematic structure of the poses.
    pub body: Body,
    /// Names of the pose channels (one per data dimension).
    pub channel_names: Vec<String>,
    /// One entry per demonstration.
    pub demos: Vec<DemoMeta>,
    /// Punching hand of the task parameter (used when the body has it).
    pub hand: Hand,
    /// DMP parameters (default: [`DmpParams::default`]).
    pub dmp: DmpParams,
    /// How the inputs were given (e.g. the command line), for provenance.
    pub inputs: Vec<String>,
}

impl ModelMeta {
    /// Meta data of plain trajectories sampled at `fps` (no body, channels `q0, q1, …`).
    pub fn for_trajectories(seqs: &Sequences, fps: f64) -> Self {
        Self {
            body: Body::None,
            channel_names: (0..seqs.dim()).map(|j| format!("q{j}")).collect(),
            demos: (0..seqs.n_seq())
                .map(|s| DemoMeta {
                    label: format!("demonstration {s}"),
                    source: String::new(),
                    segment: None,
                    recorded_frames: seqs.lengths()[s],
                    duration: (seqs.lengths()[s].max(2) - 1) as f64 / fps,
                })
                .collect(),
            hand: Hand::L,
            dmp: DmpParams::default(),
            inputs: Vec::new(),
        }
    }

    /// Meta data of loaded demonstrations; also returns their sequences.
    pub fn from_demonstrations(d: Demonstrations, inputs: Vec<String>) -> (Sequences, Self) {
        (
            d.seqs,
            Self {
                body: d.body,
                channel_names: d.channel_names,
                demos: d.demos,
                hand: d.hand,
                dmp: DmpParams::default(),
                inputs,
            },
        )
    }
}

/// One demonstration as the model keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoRecord {
    /// Provenance.
    pub meta: DemoMeta,
    /// Latent start $z_0^{(s)}$ (first latent point).
    pub z0: Vec<f64>,
    /// Latent goal $g^{(s)}$ (last latent point).
    pub g: Vec<f64>,
    /// Measured task parameter (peak wrist height above the shoulder, metres), if the body
    /// has the hand.
    pub task_value: Option<f64>,
}

/// Provenance of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// How the inputs were given.
    pub inputs: Vec<String>,
    /// The fit specification (`None` for a latent model fitted outside [`fit`](crate::latent::fit::fit)).
    pub spec: Option<FitSpec>,
    /// DMP parameters.
    pub dmp: DmpParams,
    /// Why the optimiser stopped (empty for non-iterative methods).
    pub stop_reason: String,
    /// Final objective (0 for non-iterative methods).
    pub objective: f64,
    /// Whether the GPLVM signal collapsed into noise.
    pub collapsed: bool,
    /// Library version that wrote the model.
    pub library_version: String,
}

/// A fitted latent DMP model (see the [module docs](super)).
///
/// Generic over its latent model: [`AnyModel`] (the default, any method of the paper, what
/// model files hold) or any other [`LatentModel`] given to
/// [`LatentDmpModel::from_latent`]; generation and evaluation use only the trait.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LatentDmpModel<M = AnyModel> {
    /// File format version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// The fitted latent model.
    pub latent: M,
    /// The DMP learned on the first demonstration's latent trajectory (normalised time).
    pub dmp: Dmp,
    /// Every demonstration's latent start, goal, duration and task value.
    pub demos: Vec<DemoRecord>,
    /// Names of the pose channels.
    pub channel_names: Vec<String>,
    /// Kinematic structure of the poses.
    pub body: Body,
    /// Punching hand of the task parameter.
    pub hand: Hand,
    /// Task-parameter regression, when at least two demonstrations have distinct task values.
    pub task: Option<TaskRegression>,
    /// The training poses.
    pub training: Sequences,
    /// Population variance of every pose channel over the training poses (normalises
    /// errors).
    pub data_variance: Vec<f64>,
    /// Provenance.
    pub provenance: Provenance,
}

/// What to generate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Target {
    /// Interpolate $z_0$, $g$ and the duration between demonstrations `i` and `j`.
    Interpolate {
        /// First demonstration (λ = 0).
        i: usize,
        /// Second demonstration (λ = 1).
        j: usize,
        /// Interpolation parameter.
        lambda: f64,
    },
    /// Explicit latent start and goal (duration of the first demonstration).
    Explicit {
        /// Latent start.
        z0: Vec<f64>,
        /// Latent goal.
        g: Vec<f64>,
    },
    /// From a task parameter value through the task regression.
    Task {
        /// Task parameter value.
        value: f64,
    },
}

/// A generation request: target, rate factor and whether extrapolation is allowed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// What to generate.
    pub target: Target,
    /// Rate factor $\tau$ (default 1): the movement lasts $T/\tau$.
    pub tau: Option<f64>,
    /// Allow λ outside [0, 1] and task values outside the demonstrated range.
    pub extrapolate: bool,
}

impl Request {
    /// Interpolation between demonstrations `i` and `j` at `lambda`.
    pub fn interpolate(i: usize, j: usize, lambda: f64) -> Self {
        Self::from(Target::Interpolate { i, j, lambda })
    }

    /// Explicit latent start and goal.
    pub fn explicit(z0: Vec<f64>, g: Vec<f64>) -> Self {
        Self::from(Target::Explicit { z0, g })
    }

    /// From a task parameter value.
    pub fn task(value: f64) -> Self {
        Self::from(Target::Task { value })
    }

    /// Set the rate factor τ.
    pub fn with_tau(mut self, tau: f64) -> Self {
        self.tau = Some(tau);
        self
    }

    /// Allow extrapolation.
    pub fn extrapolating(mut self) -> Self {
        self.extrapolate = true;
        self
    }
}

impl From<Target> for Request {
    fn from(target: Target) -> Self {
        Self {
            target,
            tau: None,
            extrapolate: false,
        }
    }
}

/// A generated movement.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// Latent trajectory (`n × q`).
    pub latent: DMatrix<f64>,
    /// Poses (`n × D`).
    pub joints: DMatrix<f64>,
    /// Latent start used.
    pub z0: Vec<f64>,
    /// Latent goal used.
    pub g: Vec<f64>,
    /// Duration, seconds.
    pub duration: f64,
    /// Time between samples, seconds.
    pub frame_time: f64,
}

/// Write `bytes` to a temporary file beside `path`, sync it and rename it over `path`.
fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => std::path::Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

fn validate_spec(spec: &FitSpec) -> Result<(), PipelineError> {
    if spec.method != Method::Joint && spec.latent_dim == 0 {
        return Err(PipelineError::invalid("latent_dim", 0, "at least 1"));
    }
    if spec.method.uses_init() && spec.iterations == 0 {
        return Err(PipelineError::invalid("iterations", 0, "at least 1"));
    }
    if !(spec.sigma2 > 0.0 && spec.sigma2.is_finite()) {
        return Err(PipelineError::invalid(
            "sigma2",
            spec.sigma2,
            "a positive finite number",
        ));
    }
    if spec.inducing_points == Some(0) {
        return Err(PipelineError::invalid("inducing_points", 0, "at least 1"));
    }
    if !(spec.back_inverse_width > 0.0 && spec.back_inverse_width.is_finite()) {
        return Err(PipelineError::invalid(
            "back_inverse_width",
            spec.back_inverse_width,
            "a positive finite number",
        ));
    }
    Ok(())
}

impl LatentDmpModel<AnyModel> {
    /// Fit the latent model of `spec` to `demos`, learn the DMP on the first demonstration's
    /// latent trajectory and build the task regression.
    ///
    /// # Errors
    /// Invalid parameters or meta data (checked before fitting), fit and DMP errors.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::{fit::FitSpec, Method};
    /// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta};
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let demos: Vec<DMatrix<f64>> = (0..2)
    ///     .map(|s| DMatrix::from_fn(10, 2, |i, j| (s as f64 + 1.0) * (i as f64 / 9.0).powi(j as i32 + 1)))
    ///     .collect();
    /// let seqs = Sequences::new(&demos).unwrap();
    /// let spec = FitSpec { method: Method::Pca, ..FitSpec::default() };
    /// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0)).unwrap();
    /// assert_eq!(model.demos.len(), 2);
    /// let back = LatentDmpModel::from_json(&model.to_json().unwrap(), "model.json").unwrap();
    /// assert_eq!(back.demos, model.demos);
    /// ```
    pub fn fit(demos: &Sequences, spec: &FitSpec, meta: ModelMeta) -> Result<Self, PipelineError> {
        Self::fit_observed(demos, spec, meta, &mut crate::optim::Silent)
    }

    /// [`fit`](Self::fit), reporting every optimiser iteration of the latent model's fit to
    /// `observer` ([`fit_observed`]).
    pub fn fit_observed(
        demos: &Sequences,
        spec: &FitSpec,
        meta: ModelMeta,
        observer: &mut dyn crate::optim::Observer,
    ) -> Result<Self, PipelineError> {
        validate_spec(spec)?;
        meta.dmp.validate()?;
        if meta.channel_names.len() != demos.dim() {
            return Err(PipelineError::Shape {
                what: "channel names".into(),
                expected: demos.dim(),
                found: meta.channel_names.len(),
            });
        }
        if meta.demos.len() != demos.n_seq() {
            return Err(PipelineError::Shape {
                what: "demonstration meta data".into(),
                expected: demos.n_seq(),
                found: meta.demos.len(),
            });
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(demos.y()) {
            return Err(PipelineError::NonFinite { row, col });
        }
        let latent = fit_observed(spec, demos, observer)?;
        let mut model = LatentDmpModel::from_latent(latent, demos, meta)?;
        model.provenance.spec = Some(spec.clone());
        Ok(model)
    }

    /// Read a model file.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self, PipelineError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| PipelineError::ModelFile {
            file: file.clone(),
            reason: format!("cannot read: {e}"),
        })?;
        Self::from_json(&text, &file)
    }

    /// Write the model file `path` (JSON, the format [`load`](Self::load) reads) through a
    /// temporary file renamed into place, so an interrupted write leaves no half-written
    /// file.
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<(), PipelineError> {
        let path = path.as_ref();
        let json = self.to_json()?;
        write_atomic(path, json.as_bytes()).map_err(|e| PipelineError::ModelFile {
            file: path.display().to_string(),
            reason: format!("cannot write: {e}"),
        })
    }

    /// A model from JSON text read from `file` (named in errors); the format version is
    /// checked first.
    pub fn from_json(text: &str, file: &str) -> Result<Self, PipelineError> {
        let bad = |reason: String| PipelineError::ModelFile {
            file: file.to_string(),
            reason,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| bad(format!("not a JSON model file: {e}")))?;
        let version = value.get("format_version");
        if version.and_then(|v| v.as_u64()) != Some(u64::from(FORMAT_VERSION)) {
            return Err(PipelineError::FormatVersion {
                file: file.to_string(),
                found: version.map_or_else(|| "none".to_string(), |v| v.to_string()),
                expected: FORMAT_VERSION,
            });
        }
        crate::json::check_matrix_shapes(&value).map_err(bad)?;
        let model: Self = serde_json::from_value(value)
            .map_err(|e| bad(format!("not a latent-dmp model: {e}")))?;
        model
            .latent
            .check_consistency()
            .map_err(|e| bad(e.to_string()))?;
        model.check().map_err(|e| bad(e.to_string()))?;
        Ok(model)
    }
}

impl<M: LatentModel> LatentDmpModel<M> {
    /// A model around an already fitted latent model of any kind (the fit of
    /// [`LatentDmpModel::fit`] after its [`fit`](crate::latent::fit::fit)): learn the DMP on the first demonstration's
    /// latent trajectory, keep every demonstration's latent start and goal and build the task
    /// regression. `provenance.spec` is `None`.
    ///
    /// # Errors
    /// Meta data or a latent model that does not match the demonstrations, DMP errors.
    pub fn from_latent(
        latent: M,
        demos: &Sequences,
        meta: ModelMeta,
    ) -> Result<Self, PipelineError> {
        meta.dmp.validate()?;
        for (what, expected, found) in [
            ("channel names", demos.dim(), meta.channel_names.len()),
            ("demonstration meta data", demos.n_seq(), meta.demos.len()),
            (
                "latent model data dimension",
                demos.dim(),
                latent.data_dim(),
            ),
            (
                "latent points (rows)",
                demos.n_points(),
                latent.latent_points().nrows(),
            ),
        ] {
            if expected != found {
                return Err(PipelineError::Shape {
                    what: what.into(),
                    expected,
                    found,
                });
            }
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(demos.y()) {
            return Err(PipelineError::NonFinite { row, col });
        }
        let z = latent.latent_points().clone();
        let dmp = modulation::learn(&meta.dmp, &demos.split_rows(&z, 0))?;
        let with_hand = meta.body.has_hand(meta.hand);
        let mut records = Vec::with_capacity(demos.n_seq());
        for (s, m) in meta.demos.into_iter().enumerate() {
            let zs = demos.split_rows(&z, s);
            let (z0, g) = modulation::endpoints(&zs);
            let task_value = if with_hand {
                Some(meta.body.peak_hand_height(&demos.sequence(s), meta.hand)?)
            } else {
                None
            };
            records.push(DemoRecord {
                meta: m,
                z0: z0.as_slice().to_vec(),
                g: g.as_slice().to_vec(),
                task_value,
            });
        }
        let knots = records
            .iter()
            .filter_map(|r| {
                r.task_value.map(|v| TaskKnot {
                    value: v,
                    z0: r.z0.clone(),
                    g: r.g.clone(),
                    duration: r.meta.duration,
                })
            })
            .collect();
        let task = TaskRegression::new("peak wrist height above the shoulder (m)", knots);
        let report = latent.fit_report();
        Ok(Self {
            format_version: FORMAT_VERSION,
            latent,
            dmp,
            demos: records,
            channel_names: meta.channel_names,
            body: meta.body,
            hand: meta.hand,
            task,
            training: demos.clone(),
            data_variance: column_variance(demos.y()).as_slice().to_vec(),
            provenance: Provenance {
                inputs: meta.inputs,
                spec: None,
                dmp: meta.dmp,
                stop_reason: report.stop_name(),
                objective: report.objective,
                collapsed: report.collapsed,
                library_version: env!("CARGO_PKG_VERSION").to_string(),
            },
        })
    }

    /// Latent dimension $q$.
    pub fn latent_dim(&self) -> usize {
        self.dmp.dim()
    }

    /// Pose dimension $D$.
    pub fn data_dim(&self) -> usize {
        self.channel_names.len()
    }

    /// Poses per training demonstration when all have one length.
    pub fn frames(&self) -> Option<usize> {
        self.training.equal_length()
    }

    /// Latent start, goal and duration of a request, checked.
    pub fn resolve(&self, req: &Request) -> Result<(Vec<f64>, Vec<f64>, f64), PipelineError> {
        let q = self.latent_dim();
        let (z0, g, duration) = match &req.target {
            Target::Interpolate { i, j, lambda } => {
                for &k in [i, j] {
                    if k >= self.demos.len() {
                        return Err(PipelineError::DemoIndex {
                            index: k,
                            count: self.demos.len(),
                        });
                    }
                }
                let l = *lambda;
                if !l.is_finite() {
                    return Err(PipelineError::invalid("lambda", l, "a finite number"));
                }
                if !(0.0..=1.0).contains(&l) && !req.extrapolate {
                    return Err(PipelineError::LambdaOutOfRange { lambda: l });
                }
                let (a, b) = (&self.demos[*i], &self.demos[*j]);
                let lerp = |x: &[f64], y: &[f64]| -> Vec<f64> {
                    x.iter()
                        .zip(y)
                        .map(|(p, q)| (1.0 - l) * p + l * q)
                        .collect()
                };
                let d = (1.0 - l) * a.meta.duration + l * b.meta.duration;
                (
                    lerp(&a.z0, &b.z0),
                    lerp(&a.g, &b.g),
                    d.max(1e-3 * a.meta.duration.min(b.meta.duration)),
                )
            }
            Target::Explicit { z0, g } => {
                for (what, v) in [("latent start z0", z0), ("latent goal g", g)] {
                    if v.len() != q {
                        return Err(PipelineError::Shape {
                            what: what.into(),
                            expected: q,
                            found: v.len(),
                        });
                    }
                    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                        return Err(PipelineError::invalid(
                            "latent coordinate",
                            x,
                            "a finite number",
                        ));
                    }
                }
                (z0.clone(), g.clone(), self.demos[0].meta.duration)
            }
            Target::Task { value } => {
                let p = self
                    .task
                    .as_ref()
                    .ok_or(PipelineError::NoTaskRegression)?
                    .predict(*value, req.extrapolate)?;
                (p.z0, p.g, p.duration)
            }
        };
        let tau = req.tau.unwrap_or(1.0);
        if !(tau > 0.0 && tau.is_finite()) {
            return Err(PipelineError::invalid(
                "tau",
                tau,
                "a positive finite rate factor",
            ));
        }
        Ok((z0, g, duration / tau))
    }

    /// Generate `n` poses for `req` (see the [module docs](super)).
    ///
    /// # Errors
    /// Invalid requests (index, λ, task value, τ, dimensions), `n < 2`, non-finite output.
    pub fn generate(&self, req: &Request, n: usize) -> Result<Generated, PipelineError> {
        let (z0, g, duration) = self.resolve(req)?;
        let mut generator = Generator::new(self, n)?;
        generator.generate(&z0, &g)?;
        Ok(Generated {
            latent: generator.latent().clone(),
            joints: generator.poses().clone(),
            z0,
            g,
            duration,
            frame_time: duration / (n.max(2) - 1) as f64,
        })
    }

    /// The model as JSON.
    pub fn to_json(&self) -> Result<String, PipelineError>
    where
        M: Serialize,
    {
        serde_json::to_string(self).map_err(|e| PipelineError::ModelFile {
            file: "model".into(),
            reason: e.to_string(),
        })
    }

    /// Internal consistency of a decoded model.
    fn check(&self) -> Result<(), PipelineError> {
        let d = self.channel_names.len();
        let q = self.dmp.dim();
        let checks = [
            ("latent model data dimension", d, self.latent.data_dim()),
            ("latent model latent dimension", q, self.latent.latent_dim()),
            ("training pose dimension", d, self.training.dim()),
            ("data variance", d, self.data_variance.len()),
            ("demonstrations", self.training.n_seq(), self.demos.len()),
            (
                "latent points (rows)",
                self.training.n_points(),
                self.latent.latent_points().nrows(),
            ),
        ];
        for (what, expected, found) in checks {
            if expected != found {
                return Err(PipelineError::Shape {
                    what: what.into(),
                    expected,
                    found,
                });
            }
        }
        for r in &self.demos {
            if r.z0.len() != q || r.g.len() != q {
                return Err(PipelineError::Shape {
                    what: "demonstration latent start/goal".into(),
                    expected: q,
                    found: r.z0.len().min(r.g.len()),
                });
            }
        }
        Ok(())
    }
}
