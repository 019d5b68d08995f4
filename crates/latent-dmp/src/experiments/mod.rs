//! Experiments of the paper: the arm (Fig. 6, Figs. 2 and 5) and the punches (Table II,
//! Figs. 7–9), and beyond it generated movements against real ones ([`ground_truth`]), as
//! library functions returning [`results`] structures. Nothing here prints;
//! progress is reported through [`Progress`].
//!
//! Determinism: every fit gets its own seed from [`job_seed`] (the run's seed and the job's
//! identity), and parallel maps collect in input order, so results do not depend on the
//! number of threads.

pub mod arm;
pub mod convergence;
pub mod coupling;
pub mod coupling_punch;
pub mod dmp_sensitivity;
pub mod findings;
pub mod ground_truth;
pub mod policy_improvement;
pub mod punch;
pub mod reproduce;
pub mod results;

/// The DMP operations on latent trajectories (learn, modulate, interpolate), from the pipeline.
pub use crate::pipeline::modulation;

use std::sync::atomic::{AtomicUsize, Ordering};

/// Errors of the experiment layer (wrapping the errors of the stages it drives).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// A DMP could not be learned or generated.
    #[error(transparent)]
    Dmp(#[from] crate::dmp::DmpError),
    /// A latent model could not be fitted, map or project.
    #[error(transparent)]
    Latent(#[from] crate::latent::LatentError),
    /// An error measure could not be computed.
    #[error(transparent)]
    Eval(crate::eval::EvalError),
    /// Kinematics failed.
    #[error("kinematics: {0}")]
    Kinematics(String),
    /// Data could not be loaded.
    #[error("data: {0}")]
    Data(String),
    /// A run's configuration is out of range.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A pipeline operation (DMP on latent trajectories, generation) failed.
    #[error(transparent)]
    Pipeline(Box<crate::pipeline::PipelineError>),
}

impl From<crate::pipeline::PipelineError> for ExperimentError {
    fn from(e: crate::pipeline::PipelineError) -> Self {
        ExperimentError::Pipeline(Box::new(e))
    }
}

/// `f` over `items`, in parallel with the `parallel` feature (rayon), in order either way;
/// the first error in item order is returned.
pub(crate) fn map_collect<T, R, E, F>(items: Vec<T>, f: F) -> Result<Vec<R>, E>
where
    T: Send,
    R: Send,
    E: Send,
    F: Fn(T) -> Result<R, E> + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        items.into_par_iter().map(f).collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        items.into_iter().map(f).collect()
    }
}

impl From<crate::eval::EvalError> for ExperimentError {
    fn from(e: crate::eval::EvalError) -> Self {
        ExperimentError::Eval(e)
    }
}

/// The phases of [`reproduce::reproduce`], in the order they run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Table II: the punch fits.
    Table2,
    /// The DMP sensitivity study over the Table II models.
    DmpSensitivity,
    /// Fig. 9(a): the SS-GPLVM fits per template and σ².
    Fig9a,
    /// The convergence study: Table II's GPLVM-family cells at several iteration limits.
    Convergence,
    /// The ground-truth benchmark: folds (baselines), then fits.
    GroundTruth,
    /// Fig. 6: the arm jobs.
    Fig6,
    /// Policy improvement: latent and joint-space search on the arm via-point and the
    /// punch target.
    PolicyImprovement,
    /// Obstacle avoidance on the Fig. 6 arm ([`coupling`]).
    Coupling,
}

impl Phase {
    /// Short label (`Table II`, `DMP sensitivity`, `Fig. 9(a)`, `Convergence`, `Ground truth`,
    /// `Fig. 6`, `Obstacles`).
    pub fn label(self) -> &'static str {
        match self {
            Phase::Table2 => "Table II",
            Phase::DmpSensitivity => "DMP sensitivity",
            Phase::Fig9a => "Fig. 9(a)",
            Phase::Convergence => "Convergence",
            Phase::GroundTruth => "Ground truth",
            Phase::Fig6 => "Fig. 6",
            Phase::PolicyImprovement => "Policy improvement",
            Phase::Coupling => "Obstacles",
        }
    }
}

/// Progress reporting of long experiments (implemented by the command-line tool).
///
/// Units are counted per phase: [`phase`](Progress::phase) starts one, `add_total` and
/// `inc` count its work, [`phase_done`](Progress::phase_done) ends it with a summary.
pub trait Progress: Sync {
    /// `n` more units of work are planned.
    fn add_total(&self, n: usize);
    /// `n` units of work are done.
    fn inc(&self, n: usize);
    /// A phase begins; the units that follow are its own. By default nothing happens.
    fn phase(&self, _phase: Phase) {}
    /// The phase ended; `summary` says what it did (`"14 fits in 1.6 s"`). By default
    /// nothing happens.
    fn phase_done(&self, _phase: Phase, _summary: &str) {}
}

/// A [`Progress`] that only counts.
#[derive(Debug, Default)]
pub struct Counter {
    /// Planned units.
    pub total: AtomicUsize,
    /// Finished units.
    pub done: AtomicUsize,
}

impl Progress for Counter {
    fn add_total(&self, n: usize) {
        self.total.fetch_add(n, Ordering::Relaxed);
    }
    fn inc(&self, n: usize) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
}

/// Seed of one job: SplitMix64 over the run's seed and the job's identifying numbers.
///
/// ```
/// use latent_dmp::experiments::job_seed;
/// assert_eq!(job_seed(1, &[2, 3]), job_seed(1, &[2, 3]));
/// assert_ne!(job_seed(1, &[2, 3]), job_seed(1, &[3, 2]));
/// ```
pub fn job_seed(seed: u64, parts: &[u64]) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    parts.iter().fold(mix(seed), |acc, &p| mix(acc ^ mix(p)))
}

/// The largest GP predictive variance along the latent trajectory `z` (rows are latent
/// points); `None` for a model without a predictive variance.
pub(crate) fn max_variance<M: crate::latent::LatentModel>(
    model: &crate::pipeline::LatentDmpModel<M>,
    z: &nalgebra::DMatrix<f64>,
) -> Result<Option<f64>, ExperimentError> {
    Ok(model.latent.predictive_variance(z)?.map(|v| v.max()))
}
