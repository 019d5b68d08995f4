//! The fitted latent DMP model, its file format and generation requests.
//!
//! A model file is the JSON serialisation of [`LatentDmpModel`] with a top-level
//! `format_version` (currently [`FORMAT_VERSION`]); [`LatentDmpModel::from_json`] refuses
//! any other version before decoding the rest.
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §III (learn on one sequence, modulate $z_0$ and $g$, interpolate).

use super::demos::{DemoMeta, Demonstrations, check_task_values};
use super::modulation;
use super::registration::Registration;
use super::task::{TaskMap, TaskMode, TranslationLine, solve_nearest};
use super::{Body, Generator, PipelineError, TaskFunction, TaskKnot, TaskRegression, TaskValue};
use crate::dmp::{Dmp, DmpParams};
use crate::eval::column_variance;
use crate::latent::fit::{AnyModel, FitSpec, SequencePrior, fit};
use crate::latent::{FitReport, LatentModel, Method, ProjectionOptions};
use crate::sequences::Sequences;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

pub use crate::dmp::FORMAT_VERSION;

/// What a model keeps besides the fitted numbers: body, names, provenance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelMeta {
    /// Kinematic structure of the poses.
    pub body: Body,
    /// Names of the pose channels (one per data dimension).
    pub channel_names: Vec<String>,
    /// One entry per demonstration.
    pub demos: Vec<DemoMeta>,
    /// The task function measuring every demonstration's task parameter (`None`: none is
    /// measured). One that cannot measure the body ([`TaskFunction::measures`], e.g. one
    /// about a point the skeleton lacks) measures nothing.
    pub task_function: Option<TaskFunction>,
    /// DMP parameters (default: [`DmpParams::default`]).
    pub dmp: DmpParams,
    /// How the inputs were given (e.g. the command line), for provenance.
    pub inputs: Vec<String>,
    /// Which latent sequence the DMP is learned on (default [`DmpSource::DEFAULT`]).
    pub dmp_source: DmpSource,
    /// How task requests are served (default [`TaskMode::DEFAULT`]).
    pub task_mode: TaskMode,
    /// How the demonstrations were registered in time before the fit (recorded in the
    /// provenance; [`Demonstrations::registered`]).
    pub registration: Registration,
}

/// The latent sequence the model's DMP is learned on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DmpSource {
    /// The first demonstration's (the paper's §III; model files without the field).
    #[default]
    First,
    /// The demonstration with the median task value (the lower median; the first without
    /// one-dimensional task values).
    MedianTask,
    /// The mean latent trajectory over the demonstrations, sample by sample (demonstrations
    /// of one length; otherwise the first).
    MeanLatent,
}

impl DmpSource {
    /// What new fits use.
    pub const DEFAULT: DmpSource = DmpSource::First;

    /// The latent trajectory to learn on, from the latent points `z` of `demos`.
    fn sequence(self, demos: &Sequences, z: &DMatrix<f64>, records: &[DemoRecord]) -> DMatrix<f64> {
        match self {
            DmpSource::First => demos.split_rows(z, 0),
            DmpSource::MedianTask => {
                let mut v: Vec<(f64, usize)> = records
                    .iter()
                    .enumerate()
                    .filter_map(|(s, r)| r.task_scalar().map(|h| (h, s)))
                    .collect();
                v.sort_by(|a, b| a.0.total_cmp(&b.0));
                let s = v.get(v.len().saturating_sub(1) / 2).map_or(0, |p| p.1);
                demos.split_rows(z, s)
            }
            DmpSource::MeanLatent => match demos.equal_length() {
                Some(_) => {
                    let mut m = demos.split_rows(z, 0);
                    for s in 1..demos.n_seq() {
                        m += demos.split_rows(z, s);
                    }
                    m / demos.n_seq() as f64
                }
                None => demos.split_rows(z, 0),
            },
        }
    }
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
            task_function: None,
            dmp: DmpParams::default(),
            inputs: Vec::new(),
            dmp_source: DmpSource::DEFAULT,
            task_mode: TaskMode::DEFAULT,
            registration: Registration::None,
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
                task_function: d.task_function,
                dmp: DmpParams::default(),
                inputs,
                dmp_source: DmpSource::DEFAULT,
                task_mode: TaskMode::DEFAULT,
                registration: d.registration,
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
    /// Task parameter: given with the demonstrations, or measured by the task function
    /// ([`ModelMeta::task_function`]). A JSON number for a one-dimensional task, a list for
    /// a vector.
    pub task_value: Option<TaskValue>,
}

impl DemoRecord {
    /// The task parameter when it is one number.
    pub fn task_scalar(&self) -> Option<f64> {
        self.task_value.as_ref().and_then(TaskValue::scalar)
    }
}

/// Provenance of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// How the inputs were given.
    pub inputs: Vec<String>,
    /// The fit specification (`None` for a latent model fitted outside [`fit`]).
    pub spec: Option<FitSpec>,
    /// DMP parameters.
    pub dmp: DmpParams,
    /// How the latent model's fit ended (stop reason, iterations, final objective,
    /// collapse). Files written before the field had `stop_reason`, `objective` and
    /// `collapsed` here instead; [`LatentDmpModel::from_json`] reads them by taking the
    /// report from the latent model, which keeps its own.
    #[serde(default)]
    pub fit: FitReport,
    /// Library version that wrote the model.
    pub library_version: String,
    /// How the demonstrations were registered in time before the fit (files without the
    /// field: not registered).
    #[serde(default)]
    pub registration: Registration,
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
    /// Task-parameter regression, when at least two demonstrations have distinct task values.
    pub task: Option<TaskRegression>,
    /// Which latent sequence the DMP was learned on (files without the field: the first).
    #[serde(default)]
    pub dmp_source: DmpSource,
    /// The training poses.
    pub training: Sequences,
    /// Population variance of every pose channel over the training poses (normalises
    /// errors).
    pub data_variance: Vec<f64>,
    /// Provenance.
    pub provenance: Provenance,
    /// The policy improvement applied to the DMP, with its task, cost and learning curve
    /// ([`crate::pipeline::improve`]; files without the field: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub improvement: Option<crate::pipeline::improve::Improvement>,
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
    /// Explicit latent start and goal.
    Explicit {
        /// Latent start.
        z0: Vec<f64>,
        /// Latent goal.
        g: Vec<f64>,
        /// Duration in seconds before τ (`None`: the first demonstration's).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        duration: Option<f64>,
    },
    /// From a task parameter value through the task regression.
    Task {
        /// Task parameter value (of the model's task dimension).
        value: TaskValue,
    },
    /// Joint-space start and goal poses (length $D$ each), projected into the latent space
    /// by the model's own projection ([`LatentDmpModel::project_poses`], default options).
    Poses {
        /// Start pose.
        start: Vec<f64>,
        /// Goal pose.
        goal: Vec<f64>,
        /// Duration in seconds before τ (`None`: the first demonstration's).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        duration: Option<f64>,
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
        Self::from(Target::Explicit {
            z0,
            g,
            duration: None,
        })
    }

    /// From a task parameter value: a number, or a vector (`Vec<f64>`) for a vector task.
    pub fn task(value: impl Into<TaskValue>) -> Self {
        Self::from(Target::Task {
            value: value.into(),
        })
    }

    /// From joint-space start and goal poses.
    pub fn poses(start: Vec<f64>, goal: Vec<f64>) -> Self {
        Self::from(Target::Poses {
            start,
            goal,
            duration: None,
        })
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
    /// Latent velocity (`n × q`, per second); [`PoseMap::map_rows`](super::PoseMap::map_rows)
    /// turns it into joint velocities.
    pub latent_velocity: DMatrix<f64>,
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
    /// The measured task value of the generated poses, for a model that measures its task
    /// (its task function); `None` for task values given by
    /// the caller or a model without task regression.
    pub task_value: Option<TaskValue>,
    /// The requested task value of a task request.
    pub requested_task: Option<TaskValue>,
}

/// How a one-dimensional calibration treats a value that no scanned movement reaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Reach {
    /// Refused with the reachable range; with extrapolation the scan covers the value.
    Refuse,
    /// Answered by the nearest scanned movement; the scan is the demonstrated range widened
    /// by its width.
    Nearest,
}

/// Description of caller-given task values in a model's task regression.
pub const GIVEN_TASK_PARAMETER: &str = "task parameter (given with the demonstrations)";

impl LatentDmpModel<AnyModel> {
    /// Fit the latent model of `spec` to `demos` ([`latent::fit::fit`](crate::latent::fit::fit),
    /// reporting every optimiser iteration to `observer` if one is given), learn the DMP on
    /// the first demonstration's latent trajectory and build the task regression.
    ///
    /// # Errors
    /// Invalid meta data (checked before fitting), the spec's errors
    /// ([`FitSpec::check`], inside the fit), fit and DMP errors.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::{fit::FitSpec, Method};
    /// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta};
    /// use latent_dmp::Sequences;
    /// use nalgebra::{DMatrix, DVector};
    /// let demos: Vec<DMatrix<f64>> = (0..2)
    ///     .map(|s| DMatrix::from_fn(10, 2, |i, j| (s as f64 + 1.0) * (i as f64 / 9.0).powi(j as i32 + 1)))
    ///     .collect();
    /// let seqs = Sequences::new(&demos).unwrap();
    /// let spec = FitSpec { method: Method::Pca, ..FitSpec::default() };
    /// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
    /// assert_eq!(model.demos.len(), 2);
    /// let back = LatentDmpModel::from_json(&model.to_json().unwrap(), "model.json").unwrap();
    /// assert_eq!(back.demos, model.demos);
    /// ```
    pub fn fit(
        demos: &Sequences,
        spec: &FitSpec,
        meta: ModelMeta,
        observer: Option<&mut dyn crate::optim::Observer>,
    ) -> Result<Self, PipelineError> {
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
        let mut spec = spec.clone();
        if spec.method == Method::SsGplvm
            && spec.sequence_prior == SequencePrior::TaskAligned
            && spec.task_values.is_none()
            && let Some(f) = meta.task_function.filter(|f| f.measures(&meta.body))
        {
            let mut values = Vec::with_capacity(demos.n_seq());
            for s in 0..demos.n_seq() {
                let v = f.evaluate(&meta.body, &demos.sequence(s))?;
                values.push(v.scalar().ok_or_else(|| {
                    PipelineError::invalid(
                        "task values for the task-aligned sequence prior",
                        format!("vectors of {} components ({})", v.dim(), f.name()),
                        "one number per demonstration",
                    )
                })?);
            }
            spec.task_values = Some(values);
        }
        let latent = fit(&spec, demos, observer)?;
        let mut model = LatentDmpModel::from_latent(latent, demos, meta)?;
        model.provenance.spec = Some(spec);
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
        let mut value = value;
        let old = super::task::OldTaskParameters::fold(&mut value).map_err(bad)?;
        let has_report = value
            .get("provenance")
            .is_some_and(|p| p.get("fit").is_some());
        let mut model: Self = serde_json::from_value(value)
            .map_err(|e| bad(format!("not a latent-dmp model: {e}")))?;
        if let Some(t) = model.task.as_mut() {
            old.apply(t, &model.body);
        }
        model
            .latent
            .check_consistency()
            .map_err(|e| bad(e.to_string()))?;
        if !has_report {
            // A file of the layout before `provenance.fit`: the latent model keeps its report.
            model.provenance.fit = model.latent.fit_report();
        }
        model.check().map_err(|e| bad(e.to_string()))?;
        if let Some(t) = &mut model.task
            && !t.prepare()
        {
            return Err(bad(
                "the task map's vector values do not determine its interpolant (fewer than \
                 m + 1 distinct values, or all in one affine hyperplane)"
                    .into(),
            ));
        }
        Ok(model)
    }

    /// Fit `spec` to loaded demonstrations: the [`fit`](Self::fit) of their sequences and
    /// meta data, with the DMP learned by `dmp` (checked before the latent model is fitted,
    /// recorded in the model file), `inputs` as provenance and every optimiser iteration of
    /// the latent model's fit reported to `observer` if one is given. Task values given
    /// with the demonstrations ([`Demonstrations::task_values`]) replace the measured ones
    /// and feed the task-aligned sequence prior. This is what `latent-dmp fit` and the
    /// Python package's `fit` run; [`fit`](Self::fit) is the same fit on raw sequences with
    /// their meta data built by the caller.
    ///
    /// # Errors
    /// Demonstrations of unequal lengths for the SS-GPLVM
    /// ([`PipelineError::UnequalLengths`]), invalid DMP parameters, and those of
    /// [`fit`](Self::fit).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Derivatives, DmpParams};
    /// use latent_dmp::latent::{Method, fit::FitSpec};
    /// use latent_dmp::pipeline::{Demonstrations, LatentDmpModel, LoadOptions};
    /// use nalgebra::DMatrix;
    /// let demos: Vec<DMatrix<f64>> = (0..3)
    ///     .map(|s| DMatrix::from_fn(12 + s, 2, |i, j| (1.0 + 0.2 * s as f64) * (i as f64 / 9.0 + j as f64).sin()))
    ///     .collect();
    /// let opts = LoadOptions { frames: Some(12), ..LoadOptions::default() };
    /// let d = Demonstrations::from_arrays(demos, None, &opts, None).unwrap()
    ///     .with_task_values(vec![0.1, 0.2, 0.3]).unwrap();
    /// let spec = FitSpec { max_iterations: 20, ..FitSpec::default() };
    /// let model = LatentDmpModel::fit_demonstrations(d, &spec, &DmpParams::default(), vec![], None).unwrap();
    /// assert_eq!(model.demos[2].task_scalar(), Some(0.3));
    /// assert!(model.task.is_some());
    ///
    /// let demo = |a: f64| DMatrix::from_fn(20, 3, |i, j| (a * i as f64 / 19.0 + j as f64).sin());
    /// let arrays = vec![demo(1.0), demo(1.5), demo(2.0)];
    /// let demos = || Demonstrations::from_arrays(arrays.clone(), None, &LoadOptions::default(), None).unwrap();
    /// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
    /// let fd7 = DmpParams { derivatives: Derivatives::FiniteDifference { points: 7 }, ..DmpParams::default() };
    /// let m = LatentDmpModel::fit_demonstrations(demos(), &spec, &fd7, vec![], None).unwrap();
    /// assert_eq!(m.provenance.dmp, fd7);
    /// let bad = DmpParams { n_basis: 0, ..DmpParams::default() };
    /// assert!(LatentDmpModel::fit_demonstrations(demos(), &spec, &bad, vec![], None).is_err());
    /// ```
    pub fn fit_demonstrations(
        mut demos: Demonstrations,
        spec: &FitSpec,
        dmp: &DmpParams,
        inputs: Vec<String>,
        observer: Option<&mut dyn crate::optim::Observer>,
    ) -> Result<Self, PipelineError> {
        if spec.method == Method::SsGplvm && demos.seqs.equal_length().is_none() {
            return Err(PipelineError::UnequalLengths {
                lengths: demos.seqs.lengths().to_vec(),
            });
        }
        let task_values = demos.task_values.take();
        // with values given or computed, the function is recorded with them; without, it
        // measures the demonstrations in the fit (`ModelMeta::task_function`)
        let task_function = match task_values {
            Some(_) => demos.task_function.take(),
            None => None,
        };
        let (seqs, mut meta) = ModelMeta::from_demonstrations(demos, inputs);
        meta.dmp = dmp.clone();
        let mut spec = spec.clone();
        if spec.sequence_prior == SequencePrior::TaskAligned
            && spec.task_values.is_none()
            && let Some(v) = &task_values
        {
            let scalars: Option<Vec<f64>> = v.iter().map(TaskValue::scalar).collect();
            spec.task_values = Some(scalars.ok_or_else(|| {
                PipelineError::invalid(
                    "task values for the task-aligned sequence prior",
                    format!("vectors of {} components", v[0].dim()),
                    "one number per demonstration",
                )
            })?);
        }
        let task_mode = meta.task_mode;
        let mut model = Self::fit(&seqs, &spec, meta, observer)?;
        if let Some(v) = task_values {
            model.set_task_values(&v)?;
            if let (Some(t), Some(f)) = (model.task.as_mut(), task_function) {
                t.function = Some(f);
                t.mode = task_mode;
            }
        }
        Ok(model)
    }

    /// Write the model file atomically ([`crate::fsio`]): an error leaves no partial file.
    ///
    /// # Errors
    /// Serialisation or I/O errors ([`PipelineError::Io`]).
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<(), PipelineError> {
        let path = path.as_ref();
        let json = self.to_json()?;
        crate::fsio::write_atomic(path, json.as_bytes()).map_err(|source| PipelineError::Io {
            file: path.display().to_string(),
            source,
        })
    }
}

impl<M> LatentDmpModel<M> {
    /// The point of the body this model's task function is about (task-point paths,
    /// judges): that of its task function, or without one of [`TaskFunction::default_for`]
    /// the body; `None` when the function is about no point or the body lacks it.
    pub fn task_point(&self) -> Option<super::BonePoint> {
        super::task::point_function(self.task.as_ref().and_then(|t| t.function), &self.body)
            .and_then(TaskFunction::point)
    }
}

impl<M: LatentModel> LatentDmpModel<M> {
    /// A model around an already fitted latent model of any kind (the fit of
    /// [`LatentDmpModel::fit`] after its [`fit`]): learn the DMP on the first demonstration's
    /// latent trajectory, keep every demonstration's latent start and goal and build the task
    /// regression. `provenance.spec` is `None`. A constructor of its own since it fits no
    /// latent model: it takes one fitted elsewhere (any [`LatentModel`], also one defined
    /// outside this crate), where [`fit`](LatentDmpModel::fit) fits one of the paper's
    /// methods from a [`FitSpec`].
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
        let measure = meta.task_function.filter(|f| f.measures(&meta.body));
        let mut records = Vec::with_capacity(demos.n_seq());
        for (s, m) in meta.demos.into_iter().enumerate() {
            let zs = demos.split_rows(&z, s);
            let (z0, g) = modulation::endpoints(&zs);
            let task_value = match measure {
                Some(f) => Some(f.evaluate(&meta.body, &demos.sequence(s))?),
                None => None,
            };
            records.push(DemoRecord {
                meta: m,
                z0: z0.as_slice().to_vec(),
                g: g.as_slice().to_vec(),
                task_value,
            });
        }
        let dmp = modulation::learn(&meta.dmp, &meta.dmp_source.sequence(demos, &z, &records))?;
        let knots = records
            .iter()
            .filter_map(|r| {
                r.task_value.clone().map(|v| TaskKnot {
                    value: v,
                    z0: r.z0.clone(),
                    g: r.g.clone(),
                    duration: r.meta.duration,
                })
            })
            .collect();
        let parameter = measure.map_or(GIVEN_TASK_PARAMETER, TaskFunction::description);
        let task = TaskRegression::new(parameter, knots).map(|mut t| {
            t.mode = meta.task_mode;
            t.function = measure;
            t
        });
        let fit = latent.fit_report();
        Ok(Self {
            format_version: FORMAT_VERSION,
            latent,
            dmp,
            demos: records,
            channel_names: meta.channel_names,
            body: meta.body,
            task,
            dmp_source: meta.dmp_source,
            training: demos.clone(),
            data_variance: column_variance(demos.y()).as_slice().to_vec(),
            provenance: Provenance {
                inputs: meta.inputs,
                spec: None,
                dmp: meta.dmp,
                fit,
                library_version: env!("CARGO_PKG_VERSION").to_string(),
                registration: meta.registration,
            },
            improvement: None,
        })
    }

    /// Replace every demonstration's task parameter by `values` (one each: numbers, or
    /// vectors of one dimension) and rebuild the task regression on them
    /// ([`TaskRegression`]; none with fewer than two distinct values).
    ///
    /// # Errors
    /// A wrong count, a non-finite value, values of different dimensions; vector values
    /// that do not determine the interpolant (fewer than $m + 1$ distinct values, or all in
    /// one affine hyperplane).
    pub fn set_task_values<V: Into<TaskValue> + Clone>(
        &mut self,
        values: &[V],
    ) -> Result<(), PipelineError> {
        let values: Vec<TaskValue> = values.iter().cloned().map(Into::into).collect();
        check_task_values(&values, self.demos.len())?;
        let knots: Vec<TaskKnot> = self
            .demos
            .iter()
            .zip(&values)
            .map(|(r, v)| TaskKnot {
                value: v.clone(),
                z0: r.z0.clone(),
                g: r.g.clone(),
                duration: r.meta.duration,
            })
            .collect();
        let task = TaskRegression::new(GIVEN_TASK_PARAMETER, knots);
        let m = values.first().map_or(1, TaskValue::dim);
        if task.is_none() && m > 1 {
            return Err(PipelineError::invalid(
                "task values",
                format!("{} vectors of {m} components", values.len()),
                "at least m + 1 distinct values, not all in one affine hyperplane",
            ));
        }
        for (r, v) in self.demos.iter_mut().zip(values) {
            r.task_value = Some(v);
        }
        self.task = task;
        Ok(())
    }

    /// How the latent model's fit ended ([`Provenance::fit`]).
    pub fn fit_report(&self) -> &FitReport {
        &self.provenance.fit
    }

    /// Poses per generated movement when none is asked for: the training demonstrations'
    /// common length, else the first one's (as `latent-dmp generate`).
    pub fn default_samples(&self) -> usize {
        self.frames().unwrap_or(self.training.lengths()[0])
    }

    /// The generative mapping of latent points `z` (`M × q`) to poses (`M × D`), and the
    /// predictive variance at each point where the model has one (the GPLVM family).
    ///
    /// # Errors
    /// Points of another dimension, non-finite points or poses.
    pub fn map(
        &self,
        z: &DMatrix<f64>,
    ) -> Result<(DMatrix<f64>, Option<DVector<f64>>), PipelineError> {
        if z.ncols() != self.latent_dim() {
            return Err(PipelineError::Shape {
                what: "latent points (columns)".into(),
                expected: self.latent_dim(),
                found: z.ncols(),
            });
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(z) {
            return Err(PipelineError::invalid(
                "latent coordinate",
                format!("{} at row {row}, column {col}", z[(row, col)]),
                "a finite number",
            ));
        }
        let y = self.latent.map_to_data(z)?;
        if let Some((row, col)) = crate::linalg::find_non_finite(&y) {
            return Err(PipelineError::NonFinite { row, col });
        }
        Ok((y, self.latent.predictive_variance(z)?))
    }

    /// Learn the model's DMP anew on the latent sequence `source` names (its latent model,
    /// demonstrations and task map stay).
    ///
    /// # Errors
    /// DMP learning errors.
    pub fn relearn_dmp(&mut self, source: DmpSource) -> Result<(), PipelineError> {
        let z = self.latent.latent_points().clone();
        let seq = source.sequence(&self.training, &z, &self.demos);
        self.dmp = modulation::learn(&self.provenance.dmp, &seq)?;
        self.dmp_source = source;
        Ok(())
    }

    /// Serve task requests by the map `map` ([`TaskMap`]): for
    /// [`TaskMap::TranslationLine`] the mean latent trajectory plus the least-squares line of
    /// the demonstrations' translations in their task values (see [`super::task`]). Without a
    /// task regression, for vector task values, or for demonstrations of unequal lengths,
    /// nothing changes.
    pub fn set_task_map(&mut self, map: TaskMap) {
        let Some(reg) = self.task.as_mut() else {
            return;
        };
        reg.line = None;
        if map == TaskMap::PiecewiseLinear || reg.dim() != 1 {
            return;
        }
        let Some(t) = self.training.equal_length() else {
            return;
        };
        let z = self.latent.latent_points();
        let n = self.training.n_seq();
        let q = z.ncols();
        let mut mean = DMatrix::zeros(t, q);
        for s in 0..n {
            mean += self.training.split_rows(z, s);
        }
        mean /= n as f64;
        let mut b = Vec::new();
        let mut h = Vec::new();
        for (s, r) in self.demos.iter().enumerate() {
            if let Some(v) = r.task_scalar() {
                let d = self.training.split_rows(z, s) - &mean;
                b.push((0..q).map(|j| d.column(j).mean()).collect::<Vec<f64>>());
                h.push(v);
            }
        }
        let row = |i: usize| mean.row(i).iter().copied().collect::<Vec<f64>>();
        reg.line = TranslationLine::fit(row(0), row(t - 1), &b, &h);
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

    /// Latent start, goal and duration (after τ) of a request, checked: exactly what
    /// [`generate`](Self::generate) and the [`Stepper`](super::Stepper) use. Interpolation,
    /// explicit starts and goals and poses as the [`Target`] says; a task request through
    /// the task map, and on a calibrated map (see [`super::task`]) the start, goal and
    /// duration whose generated movement (of [`default_samples`](Self::default_samples)
    /// poses) has the requested measured task value.
    ///
    /// ```
    /// use latent_dmp::latent::fit::FitSpec;
    /// use latent_dmp::pipeline::{Demonstrations, LatentDmpModel, LoadOptions, Request};
    /// use nalgebra::DMatrix;
    /// let demos: Vec<DMatrix<f64>> = (0..3)
    ///     .map(|s| DMatrix::from_fn(12, 2, |i, j| (1.0 + 0.2 * s as f64) * (i as f64 / 9.0 + j as f64).sin()))
    ///     .collect();
    /// let d = Demonstrations::from_arrays(demos, None, &LoadOptions::default(), None).unwrap()
    ///     .with_task_values(vec![0.1, 0.2, 0.3]).unwrap();
    /// let model = LatentDmpModel::fit_demonstrations(d, &FitSpec { max_iterations: 20, ..FitSpec::default() }, &Default::default(), vec![], None).unwrap();
    /// let req = Request::task(0.15).with_tau(2.0);
    /// let (z0, g, duration) = model.resolve(&req).unwrap();
    /// let generated = model.generate(&req, 12).unwrap();
    /// assert_eq!((generated.z0, generated.g, generated.duration), (z0, g, duration));
    /// ```
    ///
    /// # Errors
    /// Invalid requests (index, λ, task value, τ, duration, dimensions); a task value the
    /// calibrated map does not reach ([`PipelineError::TaskUnreachable`]); generation errors
    /// of the calibration.
    pub fn resolve(&self, req: &Request) -> Result<(Vec<f64>, Vec<f64>, f64), PipelineError> {
        self.resolve_reaching(req, Reach::Refuse, None)
    }

    /// [`resolve`](Self::resolve) with the calibration's treatment of unreached values
    /// `reach`, on `generator` (default: one of [`default_samples`](Self::default_samples)
    /// poses).
    fn resolve_reaching(
        &self,
        req: &Request,
        reach: Reach,
        generator: Option<&mut Generator<'_, M>>,
    ) -> Result<(Vec<f64>, Vec<f64>, f64), PipelineError> {
        let (z0, g, duration) = self.resolve_map(req)?;
        let (Target::Task { value }, Some(reg)) = (&req.target, &self.task) else {
            return Ok((z0, g, duration));
        };
        let Some(f) = self.measured_task_function() else {
            return Ok((z0, g, duration));
        };
        if reg.mode != TaskMode::Calibrated {
            return Ok((z0, g, duration));
        }
        let (z0, g, d) = match generator {
            Some(generator) => self.calibrate(f, value, req.extrapolate, reach, generator)?,
            None => {
                let mut generator = Generator::new(self, self.default_samples().max(2))?;
                self.calibrate(f, value, req.extrapolate, reach, &mut generator)?
            }
        };
        Ok((z0, g, d / req.tau.unwrap_or(1.0)))
    }

    /// Latent start, goal and duration (after τ) of a request read off the interpolation
    /// or the task map, before any calibration.
    fn resolve_map(&self, req: &Request) -> Result<(Vec<f64>, Vec<f64>, f64), PipelineError> {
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
            Target::Explicit { z0, g, duration } => {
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
                (z0.clone(), g.clone(), self.explicit_duration(*duration)?)
            }
            Target::Task { value } => {
                let p = self
                    .task
                    .as_ref()
                    .ok_or(PipelineError::NoTaskRegression)?
                    .predict(value.as_slice(), req.extrapolate)?;
                (p.z0, p.g, p.duration)
            }
            Target::Poses {
                start,
                goal,
                duration,
            } => {
                let d = self.data_dim();
                let mut ends = DMatrix::zeros(2, d);
                for (r, (what, v)) in [("start pose", start), ("goal pose", goal)]
                    .into_iter()
                    .enumerate()
                {
                    self.check_pose(what, v)?;
                    ends.row_mut(r).copy_from_slice(v);
                }
                let (z, _) = self.project_poses(&ends, &ProjectionOptions::default())?;
                (
                    z.row(0).iter().copied().collect(),
                    z.row(1).iter().copied().collect(),
                    self.explicit_duration(*duration)?,
                )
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

    /// The duration of an explicit start and goal: `given` (checked), else the first
    /// demonstration's.
    fn explicit_duration(&self, given: Option<f64>) -> Result<f64, PipelineError> {
        match given {
            None => Ok(self.demos[0].meta.duration),
            Some(d) if d > 0.0 && d.is_finite() => Ok(d),
            Some(d) => Err(PipelineError::invalid(
                "duration",
                d,
                "a positive finite number of seconds",
            )),
        }
    }

    /// A pose of length $D$ with finite entries, or a clear error naming `what`.
    pub(crate) fn check_pose(&self, what: &str, v: &[f64]) -> Result<(), PipelineError> {
        let d = self.data_dim();
        if v.len() != d {
            return Err(PipelineError::Shape {
                what: what.into(),
                expected: d,
                found: v.len(),
            });
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(PipelineError::invalid("pose entry", x, "a finite number"));
        }
        Ok(())
    }

    /// Project poses (`M × D`, one per row) into the latent space (`M × q`) by the model's
    /// own projection; also returns its name: `gplvm-projection` (latent point optimised
    /// under the GPLVM, GPmat's `fgplvmOptimisePoint`), `sparse-gplvm-projection` (the same
    /// under a sparse model), `pca-projection` (least-squares latent point),
    /// `gtm-posterior` (GTM's latent position of the pose), `ukr-projection` (latent point
    /// minimising the UKR reconstruction error) or `identity` (joint space).
    ///
    /// # Errors
    /// Poses of another width, non-finite entries, projection failures.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::{fit::FitSpec, Method};
    /// use latent_dmp::latent::gplvm::ProjectionOptions;
    /// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta};
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let demos: Vec<DMatrix<f64>> = (0..2)
    ///     .map(|s| DMatrix::from_fn(10, 3, |i, j| (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
    ///     .collect();
    /// let seqs = Sequences::new(&demos).unwrap();
    /// let spec = FitSpec { method: Method::Pca, latent_dim: 1, ..FitSpec::default() };
    /// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
    /// let (z, how) = model.project_poses(&demos[1].rows(0, 1).into_owned(), &ProjectionOptions::default()).unwrap();
    /// assert_eq!((z.shape(), how), ((1, 1), "pca-projection"));
    /// ```
    pub fn project_poses(
        &self,
        poses: &DMatrix<f64>,
        opts: &ProjectionOptions,
    ) -> Result<(DMatrix<f64>, &'static str), PipelineError> {
        if poses.ncols() != self.data_dim() {
            return Err(PipelineError::Shape {
                what: "poses to project (columns)".into(),
                expected: self.data_dim(),
                found: poses.ncols(),
            });
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(poses) {
            return Err(PipelineError::invalid(
                "pose entry",
                format!("{} (pose {row}, channel {col})", poses[(row, col)]),
                "a finite number",
            ));
        }
        Ok((
            self.latent.project(poses, opts)?,
            self.latent.projection_kind(),
        ))
    }

    /// Generate `n` poses for `req` (see the [module docs](super)), from the start, goal
    /// and duration of [`resolve`](Self::resolve); the movement's measured task value is
    /// in [`Generated::task_value`].
    ///
    /// # Errors
    /// Invalid requests (index, λ, task value, τ, dimensions), `n < 2`, non-finite output.
    pub fn generate(&self, req: &Request, n: usize) -> Result<Generated, PipelineError> {
        let mut generator = Generator::new(self, n)?;
        let (z0, g, duration) = self.resolve(req)?;
        self.generated(req, &mut generator, z0, g, duration)
    }

    /// What the evaluation and the ground-truth study generate for a task value: as
    /// [`generate`](Self::generate) before requests were checked for their reach, i.e. the
    /// calibration on movements of `n` poses over the demonstrated range widened by its
    /// width, answering a value no scanned movement reaches by the nearest one (the
    /// measured value in [`Generated::task_value`] says how near), so that every fold is
    /// judged and the published numbers stay reproducible.
    pub(crate) fn generate_nearest(
        &self,
        req: &Request,
        n: usize,
    ) -> Result<Generated, PipelineError> {
        let mut generator = Generator::new(self, n)?;
        let (z0, g, duration) = self.resolve_reaching(req, Reach::Nearest, Some(&mut generator))?;
        self.generated(req, &mut generator, z0, g, duration)
    }

    fn generated(
        &self,
        req: &Request,
        generator: &mut Generator<'_, M>,
        z0: Vec<f64>,
        g: Vec<f64>,
        duration: f64,
    ) -> Result<Generated, PipelineError> {
        generator.generate(&z0, &g)?;
        let n = generator.poses().nrows();
        let task_value = match self.measured_task_function() {
            Some(f) => Some(f.evaluate(&self.body, generator.poses())?),
            None => None,
        };
        let requested_task = match &req.target {
            Target::Task { value } => Some(value.clone()),
            _ => None,
        };
        Ok(Generated {
            latent: generator.latent().clone(),
            latent_velocity: generator.latent_velocities() / duration,
            joints: generator.poses().clone(),
            z0,
            g,
            duration,
            frame_time: duration / (n.max(2) - 1) as f64,
            task_value,
            requested_task,
        })
    }

    /// The task function that measures a generated movement's task value: the one the task
    /// values were computed with ([`TaskRegression::function`]); `None` for given values.
    pub fn measured_task_function(&self) -> Option<TaskFunction> {
        self.task.as_ref()?.function
    }

    /// As [`calibrated_task`](Self::calibrated_task) for the task function `f` of any
    /// dimension: one-dimensional values by the same scan and bisection; vectors by
    /// Broyden's method on the map's input, $F(r) = f(\text{generate}(r)) - v$, from
    /// $r_0 = v$ with the inverse Jacobian started at the identity (the map reproduces
    /// the demonstrations, so $F(r) \approx r - v$), at most 30 generations, keeping the
    /// best point (smallest $\lVert F \rVert$, relative to the knots' range per component).
    ///
    /// With `extrapolate` the one-dimensional scan also covers the requested value widened
    /// by the range's width on each side (at the same spacing, at most 480 generations), so
    /// that a value beyond the demonstrations is served along the extrapolated map when its
    /// movements reach it. A one-dimensional value that no scanned movement reaches within
    /// [`TASK_TOLERANCE`](super::TASK_TOLERANCE) is refused with the range the movements do
    /// reach ([`PipelineError::TaskUnreachable`]), never answered by another movement.
    ///
    /// # Errors
    /// A value of another dimension; an unreachable one-dimensional value; generation errors
    /// other than non-finite poses.
    pub fn calibrated_task_function(
        &self,
        f: TaskFunction,
        value: &TaskValue,
        extrapolate: bool,
        generator: &mut Generator<'_, M>,
    ) -> Result<(Vec<f64>, Vec<f64>, f64), PipelineError> {
        self.calibrate(f, value, extrapolate, Reach::Refuse, generator)
    }

    fn calibrate(
        &self,
        f: TaskFunction,
        value: &TaskValue,
        extrapolate: bool,
        reach: Reach,
        generator: &mut Generator<'_, M>,
    ) -> Result<(Vec<f64>, Vec<f64>, f64), PipelineError> {
        let reg = self.task.as_ref().ok_or(PipelineError::NoTaskRegression)?;
        let target = value.as_slice();
        let m = reg.dim();
        if target.len() != m {
            return Err(PipelineError::Shape {
                what: "task value components".into(),
                expected: m,
                found: target.len(),
            });
        }
        if let Some(v) = target.iter().find(|v| !v.is_finite()) {
            return Err(PipelineError::invalid("task value", v, "a finite number"));
        }
        let scale = reg.scale();
        // measured minus requested value of the movement generated at map input `r`;
        // None for a miss (non-finite poses)
        let mut residual = |r: &[f64]| -> Result<Option<Vec<f64>>, PipelineError> {
            let p = reg.predict(r, true)?;
            let y = match generator.generate(&p.z0, &p.g) {
                Ok(y) => y,
                Err(PipelineError::NonFinite { .. }) => return Ok(None),
                Err(e) => return Err(e),
            };
            let got = f.evaluate(&self.body, y)?;
            Ok(Some(
                got.as_slice()
                    .iter()
                    .zip(target)
                    .map(|(a, b)| a - b)
                    .collect(),
            ))
        };
        if m == 1 {
            let (lo, hi) = reg.range();
            let w = hi - lo;
            let h = target[0];
            // the demonstrated range widened by its width, 48 intervals (the same grid for
            // every request inside it); with extrapolation also the request so widened, at
            // the same spacing
            let widen = extrapolate && reach == Reach::Refuse && (h < lo || h > hi);
            let (a, b, scan) = if widen {
                let (a, b) = ((lo - w).min(h - w), (hi + w).max(h + w));
                let scan = ((48.0 * (b - a) / (3.0 * w)).ceil() as usize).clamp(48, 480);
                (a, b, scan)
            } else {
                (lo - w, hi + w, 48)
            };
            let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
            let mut f1 = |s: f64| -> Result<f64, PipelineError> {
                let e = residual(&[s])?.map_or(f64::NAN, |e| e[0]);
                if e.is_finite() {
                    min = min.min(e + h);
                    max = max.max(e + h);
                }
                Ok(e)
            };
            let (s, miss) = solve_nearest(&mut f1, a, b, scan, h)?;
            if reach == Reach::Refuse && (miss.is_nan() || miss > super::TASK_TOLERANCE) {
                return Err(PipelineError::TaskUnreachable {
                    value: h,
                    min,
                    max,
                    miss,
                    function: f.name(),
                    extrapolated: if extrapolate { " extrapolated" } else { "" },
                });
            }
            let p = reg.predict(&[s], true)?;
            return Ok((p.z0, p.g, p.duration));
        }
        // Broyden in scaled coordinates: input u = r / scale, residual e = F / scale
        let mut scaled = |u: &DVector<f64>| -> Result<Option<DVector<f64>>, PipelineError> {
            let r: Vec<f64> = u.iter().zip(&scale).map(|(a, s)| a * s).collect();
            Ok(residual(&r)?
                .map(|e| DVector::from_iterator(m, e.iter().zip(&scale).map(|(a, s)| a / s))))
        };
        let to_r =
            |u: &DVector<f64>| -> Vec<f64> { u.iter().zip(&scale).map(|(a, s)| a * s).collect() };
        let u0 = DVector::from_iterator(m, target.iter().zip(&scale).map(|(a, s)| a / s));
        let Some((u, _)) = super::task::broyden(u0, 30, 1e-10, &mut scaled)? else {
            let p = reg.predict(target, true)?;
            return Ok((p.z0, p.g, p.duration));
        };
        let p = reg.predict(&to_r(&u), true)?;
        Ok((p.z0, p.g, p.duration))
    }

    /// Latent start, goal and duration (before τ) whose generated movement has the measured
    /// task value `value`: the task map's parameter solved on movements of `generator`
    /// ([`TaskMode::Calibrated`], see [`super::task`]), whatever the model's mode. The
    /// range check is the caller's ([`LatentDmpModel::resolve`]).
    ///
    /// # Errors
    /// No task regression, or no task function about a point the body has (see
    /// [`LatentDmpModel::task_point`]); generation errors other than non-finite
    /// poses (which count as misses).
    pub fn calibrated_task(
        &self,
        value: f64,
        generator: &mut Generator<'_, M>,
    ) -> Result<(Vec<f64>, Vec<f64>, f64), PipelineError> {
        let f =
            super::task::point_function(self.task.as_ref().and_then(|t| t.function), &self.body)
                .ok_or(PipelineError::NoTaskRegression)?;
        self.calibrated_task_function(f, &TaskValue::from(value), false, generator)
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
        if let Some(t) = &self.task {
            if t.knots.len() < 2 {
                return Err(PipelineError::invalid(
                    "task map knots",
                    t.knots.len(),
                    "at least two",
                ));
            }
            let m = t.knots[0].value.dim();
            for k in &t.knots {
                if k.z0.len() != q || k.g.len() != q {
                    return Err(PipelineError::Shape {
                        what: "task map latent start/goal".into(),
                        expected: q,
                        found: k.z0.len().min(k.g.len()),
                    });
                }
                if k.value.dim() != m {
                    return Err(PipelineError::Shape {
                        what: "task map value components".into(),
                        expected: m,
                        found: k.value.dim(),
                    });
                }
                TaskValue::new(k.value.as_slice().to_vec())?;
            }
        }
        Ok(())
    }
}
