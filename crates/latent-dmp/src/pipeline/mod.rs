//! From demonstrations to new movements: fit a latent DMP model, generate, evaluate.
//!
//! This module is the library side of the `latent-dmp fit | generate | evaluate | view`
//! commands. A [`LatentDmpModel`] holds everything needed to generate:
//!
//! 1. a latent model $y = f(z)$ fitted to all demonstrations ([`AnyModel`](crate::latent::fit::AnyModel), any method of the
//!    paper; the SS-GPLVM by default);
//! 2. a DMP learned on the **first** demonstration's latent trajectory $Z^{(1)}$ (or the one
//!    [`DmpSource`] names) in normalised time $u_i = i/(T-1) \in [0, 1]$ ([`modulation`]);
//! 3. every demonstration's latent start $z_0^{(s)}$, goal $g^{(s)}$ and recorded duration
//!    $T^{(s)}$ (seconds); the task parameter (given, or measured by a [`TaskFunction`])
//!    and its [`TaskRegression`];
//! 4. the training poses, channel names and the body ([`Body`]: an ASF skeleton with its
//!    [`PoseLayout`](crate::data::PoseLayout), a BVH hierarchy, or none) to turn poses into
//!    files and joint positions; provenance.
//!
//! A new movement with start $z_0$, goal $g$ and rate factor $\tau$ is the DMP of Table I run
//! from $z_0$ to $g$, sampled at $N$ points of normalised time, mapped to joint space by the
//! model's generative mapping (for the GPLVM family the GP posterior mean
//! $\hat Y = k(Z_*, X)\,\alpha + \mathbf 1\bar y^\top$, $\alpha = K^{-1}(Y - \mathbf 1\bar
//! y^\top)$ precomputed). Its duration is $T/\tau$ where $T$ is the (interpolated) demonstrated
//! duration; since the sampled path does not depend on $\tau$ (see [`crate::dmp`]), $\tau$
//! only changes the frame time of the output. The [`Request`]s:
//!
//! * interpolation between demonstrations $i$ and $j$:
//!   $z_0 = (1-\lambda) z_0^{(i)} + \lambda z_0^{(j)}$, likewise $g$ and $T$ (the paper's
//!   §IV-B); $\lambda \in [0, 1]$ unless extrapolation is allowed;
//! * explicit latent start and goal;
//! * a task parameter value $h$: $z_0(h), g(h), T(h)$ from the [`TaskRegression`], by
//!   default calibrated so that the generated movement's measured task value is $h$
//!   ([`TaskMode`]);
//! * joint-space start and goal poses, projected into the latent space by the model's own
//!   projection ([`LatentDmpModel::project_poses`]).
//!
//! The DMP is learned on the first demonstration's latent trajectory unless the model's
//! [`DmpSource`] says otherwise (the demonstration of median task value, or the mean latent
//! trajectory).
//!
//! [`Generator`] is the allocation-free hot path (preallocated DMP output, kernel and pose
//! buffers); [`evaluate()`] computes the paper's errors on the model's own demonstrations and
//! three ways of reproducing new demonstrations beside the baselines of [`baselines`]
//! (movements made from the demonstrations without a latent model, and the measures that
//! judge a movement against a real one). [`Stepper`] runs a request online, one control-loop
//! step at a time (goal and τ changes, phase stopping, joint limits), through [`PoseMap`],
//! the mapping of one latent point and its velocity.
//!
//! No data normalisation is applied: poses are Euler angles in radians as in the paper, and
//! the GP centres them by their mean (GPmat's default), stored in the fitted model.
//!
//! # Example
//! ```
//! use latent_dmp::latent::fit::FitSpec;
//! use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request};
//! use latent_dmp::Sequences;
//! use nalgebra::DMatrix;
//! // Three demonstrations of a 3-D movement, 12 frames each, differing in amplitude.
//! let demos: Vec<DMatrix<f64>> = (0..3)
//!     .map(|s| {
//!         let a = 1.0 + 0.3 * s as f64;
//!         DMatrix::from_fn(12, 3, |i, j| a * ((i as f64 / 11.0) * 2.0 + j as f64).sin())
//!     })
//!     .collect();
//! let seqs = Sequences::new(&demos).unwrap();
//! let spec = FitSpec { max_iterations: 30, ..FitSpec::default() };
//! let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
//! let new = model.generate(&Request::interpolate(0, 2, 0.5), 12).unwrap();
//! assert_eq!(new.joints.shape(), (12, 3));
//! ```
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", IEEE-RAS
//!   Humanoids 2009, §III (DMPs in latent spaces, learn / modulate / interpolate) and §IV-B
//!   (the evaluation).
//! * N. D. Lawrence, "Probabilistic non-linear principal component analysis with Gaussian
//!   process latent variable models", JMLR 6, 2005 (projection of new data).

pub mod adapt;
pub mod baselines;
pub mod body;
pub mod coupling;
pub mod demos;
pub mod evaluate;
pub mod fit_options;
pub mod generator;
pub mod improve;
pub mod model;
pub mod modulation;
pub mod output;
pub mod pose_map;
pub mod registration;
pub mod request;
pub mod retime;
pub mod stepper;
pub mod task;

pub use body::{Body, BonePoint, JointPositions};
pub use demos::{
    DemoMeta, DemoSource, Demonstrations, LoadOptions, load_demonstrations, read_pose,
};
pub use evaluate::{EvaluateOptions, Evaluation, NewDemoEvaluation, evaluate};
pub use fit_options::{FitOptions, FitPlan};
pub use generator::Generator;
pub use model::{
    DemoRecord, DmpSource, GIVEN_TASK_PARAMETER, Generated, LatentDmpModel, ModelMeta, Provenance,
    Request, Target,
};
pub use output::{Converted, MovementFormat, convert, write_converted, write_movement};
pub use pose_map::PoseMap;
pub use request::{RequestParts, TASK_TOLERANCE, TaskMiss};
pub use stepper::{
    Command, DEFAULT_SPEED_FACTOR, Goal, JointLimits, SPEED_KNEE, SpeedLimit, StepError, Stepper,
    StepperOptions, demonstrated_speeds,
};
pub use task::{
    TaskFunction, TaskKnot, TaskMap, TaskMode, TaskPrediction, TaskRegression, TaskValue,
    TranslationLine, read_task_values,
};

use crate::data::DataError;

/// Errors of the pipeline.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// Reading or converting demonstrations or writing movements failed.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A segment does not lie inside the recorded frames of its file.
    #[error("{file}: segment {start}:{end} is outside the recorded frames {first}..={last}")]
    Segment {
        /// The file.
        file: String,
        /// First frame asked for.
        start: usize,
        /// Last frame asked for.
        end: usize,
        /// First recorded frame.
        first: usize,
        /// Last recorded frame.
        last: usize,
    },
    /// The latent model could not be fitted, map or project.
    #[error(transparent)]
    Latent(#[from] crate::latent::LatentError),
    /// The GP mapping failed.
    #[error(transparent)]
    Gp(#[from] crate::gp::GpError),
    /// A DMP could not be learned or generated.
    #[error(transparent)]
    Dmp(#[from] crate::dmp::DmpError),
    /// An error measure could not be computed.
    #[error(transparent)]
    Eval(#[from] crate::eval::EvalError),
    /// Sequences could not be stacked.
    #[error(transparent)]
    Sequences(#[from] crate::sequences::SequenceError),
    /// An optimiser failed.
    #[error(transparent)]
    Optim(#[from] crate::optim::OptimError),
    /// A model file could not be read or parsed.
    #[error("{file}: {reason}")]
    ModelFile {
        /// The file.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// A model file of another format version.
    #[error(
        "{file}: model format_version {found} (\"none\": missing), this version reads {expected}"
    )]
    FormatVersion {
        /// The file.
        file: String,
        /// Version found, as text.
        found: String,
        /// Version this library reads.
        expected: u32,
    },
    /// A setting given by name (a front end's option) that its type does not know.
    #[error("{message}")]
    UnknownName {
        /// The option (`"method"`, `"init"`, …).
        option: &'static str,
        /// What was given and what is accepted.
        message: String,
    },
    /// A parameter or argument is out of range.
    #[error("invalid {name} = {value}: expected {expected}")]
    Invalid {
        /// Which parameter.
        name: &'static str,
        /// The offending value, as text.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// An interpolation parameter outside [0, 1] without extrapolation.
    #[error(
        "lambda = {lambda} is outside [0, 1]; extrapolation must be asked for explicitly \
         (--extrapolate; Python: extrapolate=True)"
    )]
    LambdaOutOfRange {
        /// The value.
        lambda: f64,
    },
    /// A demonstration index beyond the model's demonstrations.
    #[error("demonstration {index} does not exist; the model has {count} (indices 0..{count})")]
    DemoIndex {
        /// Index asked for.
        index: usize,
        /// Number of demonstrations.
        count: usize,
    },
    /// The model has no task-parameter regression.
    #[error(
        "the model has no task-parameter regression (needs task values, or a task function \
         that measures the demonstrations' body, and at least two demonstrations)"
    )]
    NoTaskRegression,
    /// A task value outside the demonstrated range without extrapolation.
    #[error(
        "task value {value} is outside the demonstrated range [{min}, {max}]; extrapolation \
         must be asked for explicitly (--extrapolate; Python: extrapolate=True)"
    )]
    TaskOutOfRange {
        /// The value.
        value: f64,
        /// Smallest demonstrated value.
        min: f64,
        /// Largest demonstrated value.
        max: f64,
    },
    /// A value the task map's movements do not reach: over the whole (extrapolated) map
    /// the measured task value of the generated movement stays more than
    /// [`TASK_TOLERANCE`] from it.
    #[error(
        "task value {value} cannot be reached: the model's movements reach {min:.4} to {max:.4} \
         (the measured {function} along the{extrapolated} task map); the nearest misses by \
         {miss:.4}"
    )]
    TaskUnreachable {
        /// The value.
        value: f64,
        /// Smallest measured value over the map.
        min: f64,
        /// Largest measured value over the map.
        max: f64,
        /// Distance of the nearest movement's value.
        miss: f64,
        /// The task function that measured.
        function: &'static str,
        /// `" extrapolated"` or `""`.
        extrapolated: &'static str,
    },
    /// A strict task request whose achieved task value misses the requested one by more
    /// than the tolerance ([`TaskMiss`]).
    #[error(
        "the generated movement's task value is {achieved}, not the requested {requested} \
         (off by {miss:.4}, more than the tolerance {tolerance})"
    )]
    TaskMissed {
        /// The requested value, as text.
        requested: String,
        /// The measured value of the generated movement, as text.
        achieved: String,
        /// Largest component difference.
        miss: f64,
        /// The tolerance ([`TASK_TOLERANCE`]).
        tolerance: f64,
    },
    /// Parts of a request that do not go together ([`RequestParts`]).
    #[error("{reason}")]
    Request {
        /// What is wrong and what to give instead.
        reason: String,
    },
    /// Demonstrations of different lengths for a method that needs one length.
    #[error(
        "the demonstrations have different lengths {lengths:?} but the ss-gplvm prior needs \
         equal lengths: resample them to T poses (--frames T; Python: frames=T)"
    )]
    UnequalLengths {
        /// Poses per demonstration.
        lengths: Vec<usize>,
    },
    /// A file could not be written.
    #[error("cannot write {file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A vector or matrix has the wrong size.
    #[error("{what}: expected {expected}, found {found}")]
    Shape {
        /// Which quantity.
        what: String,
        /// Expected size.
        expected: usize,
        /// Size found.
        found: usize,
    },
    /// The operation needs a body the model does not have.
    #[error("{what} needs {needs}, but the model's body is {body}")]
    Body {
        /// What was asked for.
        what: String,
        /// What it needs.
        needs: &'static str,
        /// What the model has.
        body: &'static str,
    },
    /// A request would need more memory than [`crate::limits::MEMORY_BUDGET`].
    #[error(transparent)]
    Limit(#[from] crate::limits::LimitError),
    /// Bad coupling or obstacle input.
    #[error(transparent)]
    Coupling(#[from] coupling::CouplingError),
    /// A strict coupled request ([`adapt::generate_avoiding`]) whose movement touches an
    /// obstacle, misses the goal or the task value.
    #[error("the coupled movement does not meet the request: {reasons}")]
    CouplingUnmet {
        /// What is not met.
        reasons: String,
    },
    /// The mapping produced a non-finite value.
    #[error("the generated movement has a non-finite value at sample {row}, dimension {col}")]
    NonFinite {
        /// Sample.
        row: usize,
        /// Dimension.
        col: usize,
    },
}

impl PipelineError {
    pub(crate) fn invalid(
        name: &'static str,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            name,
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}
