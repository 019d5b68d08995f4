//! Gradient-based minimisers for smooth objectives: netlab's scaled conjugate gradients
//! (the optimiser of GPmat/fgplvm and of the paper) and L-BFGS (through `argmin`).
//!
//! Both minimise an [`Objective`] that returns $f(x)$ and writes $\nabla f(x)$; a non-finite
//! value marks a point where the objective is not defined (for a GP: a covariance that is not
//! positive definite even with jitter). Every run ends with an [`OptimReport`]: why it
//! stopped, iterations, final objective, evaluation counts and the number of trial steps
//! rejected because the objective was not finite.
//!
//! # Example
//! ```
//! use latent_dmp::optim::{minimise, Objective, Optimiser, OptimOptions};
//! struct Quad;
//! impl Objective for Quad {
//!     fn dim(&self) -> usize { 2 }
//!     fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
//!         g[0] = 2.0 * (x[0] - 1.0);
//!         g[1] = 20.0 * (x[1] + 2.0);
//!         (x[0] - 1.0).powi(2) + 10.0 * (x[1] + 2.0).powi(2)
//!     }
//! }
//! let (x, rep) = minimise(Optimiser::Scg, &mut Quad, &[0.0, 0.0], &OptimOptions::default()).unwrap();
//! assert!((x[0] - 1.0).abs() < 1e-3 && (x[1] + 2.0).abs() < 1e-3);
//! assert!(rep.objective < 1e-6);
//! ```
//!
//! # References
//! * M. F. Møller, "A scaled conjugate gradient algorithm for fast supervised learning",
//!   *Neural Networks* 6(4), 525–533, 1993.
//! * I. T. Nabney, *NETLAB: Algorithms for Pattern Recognition*, Springer 2002 (`scg.m`).
//! * J. Nocedal, "Updating quasi-Newton matrices with limited storage", *Math. Comp.* 35,
//!   773–782, 1980; argmin's `LBFGS` with the Moré–Thuente line search.

pub mod lbfgs;
pub mod scg;

pub use lbfgs::{LbfgsOptions, lbfgs};
pub use scg::{ScgOptions, scg, scg_observed};

use serde::{Deserialize, Serialize};

/// A differentiable objective $f : \mathbb R^n \to \mathbb R$.
pub trait Objective {
    /// Number of variables $n$.
    fn dim(&self) -> usize;

    /// $f(x)$, writing $\nabla f(x)$ into `grad` (length $n$). A non-finite return value (or a
    /// non-finite gradient entry) marks $x$ as outside the domain.
    fn value_and_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> f64;
}

/// The state after one iteration of a minimiser, for progress reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iteration {
    /// Iterations done (1-based).
    pub iteration: usize,
    /// The iteration limit.
    pub max_iterations: usize,
    /// Objective at the current point.
    pub objective: f64,
}

/// Receives every [`Iteration`] of a minimisation (e.g. to draw a progress bar). The library
/// prints nothing itself; closures `FnMut(&Iteration)` are observers.
///
/// ```
/// use latent_dmp::optim::{minimise_observed, Iteration, Objective, Optimiser, OptimOptions};
/// struct Quad;
/// impl Objective for Quad {
///     fn dim(&self) -> usize { 1 }
///     fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
///         g[0] = 2.0 * x[0];
///         x[0] * x[0]
///     }
/// }
/// let mut seen = Vec::new();
/// let mut record = |it: &Iteration| seen.push(it.objective);
/// minimise_observed(Optimiser::Scg, &mut Quad, &[3.0], &OptimOptions::default(), &mut record).unwrap();
/// assert!(!seen.is_empty() && seen.last().unwrap() < &9.0);
/// ```
///
/// An observer may also keep intermediate iterates ([`Observer::wants_checkpoint`],
/// [`Observer::checkpoint`]): SCG then hands it, after the iterations it asks for, the point
/// and the report that a run with that iteration limit would have returned. Since the first
/// $k$ iterations of a run do not depend on its limit, one long run yields the results of
/// every shorter one (the checkpoint at $k$ is bitwise the result of a run limited to $k$).
///
/// ```
/// use latent_dmp::optim::{scg, scg_observed, Iteration, Objective, Observer, OptimReport, ScgOptions};
/// struct Quartic;
/// impl Objective for Quartic {
///     fn dim(&self) -> usize { 2 }
///     fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
///         g[0] = 4.0 * x[0].powi(3);
///         g[1] = 2.0 * (x[1] - 1.0);
///         x[0].powi(4) + (x[1] - 1.0).powi(2)
///     }
/// }
/// struct At(usize, Option<(Vec<f64>, OptimReport)>);
/// impl Observer for At {
///     fn iteration(&mut self, _it: &Iteration) {}
///     fn wants_checkpoint(&mut self, it: &Iteration) -> bool { it.iteration == self.0 }
///     fn checkpoint(&mut self, x: &[f64], report: &OptimReport) { self.1 = Some((x.to_vec(), report.clone())); }
/// }
/// let long = ScgOptions { max_iterations: 50, x_tolerance: 0.0, f_tolerance: 0.0 };
/// let mut at = At(7, None);
/// scg_observed(&mut Quartic, &[1.0, 0.0], &long, &mut at).unwrap();
/// let short = scg(&mut Quartic, &[1.0, 0.0], &ScgOptions { max_iterations: 7, ..long }).unwrap();
/// assert_eq!(at.1, Some(short));
/// ```
pub trait Observer {
    /// Called after every iteration.
    fn iteration(&mut self, it: &Iteration);

    /// Asked after every reported iteration: `true` stops the minimisation there, which
    /// returns its current point with [`StopReason::Stopped`] (an interrupted fit: a
    /// front end's Ctrl-C). The default never stops; closures never stop.
    ///
    /// ```
    /// use latent_dmp::optim::{minimise_observed, Iteration, Objective, Observer, Optimiser, OptimOptions, StopReason};
    /// struct Quad;
    /// impl Objective for Quad {
    ///     fn dim(&self) -> usize { 2 }
    ///     fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
    ///         g[0] = 2.0 * x[0];
    ///         g[1] = 20.0 * x[1];
    ///         x[0] * x[0] + 10.0 * x[1] * x[1]
    ///     }
    /// }
    /// struct StopAfterOne(usize);
    /// impl Observer for StopAfterOne {
    ///     fn iteration(&mut self, it: &Iteration) { self.0 = it.iteration; }
    ///     fn stop_requested(&mut self) -> bool { self.0 >= 1 }
    /// }
    /// let mut obs = StopAfterOne(0);
    /// let (_, rep) = minimise_observed(Optimiser::Scg, &mut Quad, &[3.0, 1.0], &OptimOptions::default(), &mut obs).unwrap();
    /// assert_eq!((rep.stop, rep.iterations), (StopReason::Stopped, 1));
    /// ```
    fn stop_requested(&mut self) -> bool {
        false
    }
    /// Whether [`Observer::checkpoint`] should receive the point after this iteration
    /// (called after every iteration, before [`Observer::iteration`]; by default never).
    fn wants_checkpoint(&mut self, it: &Iteration) -> bool {
        let _ = it;
        false
    }

    /// The point after an iteration [`Observer::wants_checkpoint`] asked for, with the report
    /// a run limited to that many iterations would return (stop reason
    /// [`StopReason::MaxIterations`]). Only SCG calls it.
    fn checkpoint(&mut self, x: &[f64], report: &OptimReport) {
        let _ = (x, report);
    }
}

impl<F: FnMut(&Iteration)> Observer for F {
    fn iteration(&mut self, it: &Iteration) {
        self(it)
    }
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Observer for Silent {
    fn iteration(&mut self, _it: &Iteration) {}
}

/// Which minimiser to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Optimiser {
    /// netlab scaled conjugate gradients (GPmat's default, the paper's optimiser).
    #[default]
    Scg,
    /// Limited-memory BFGS with the Moré–Thuente line search (argmin).
    Lbfgs,
}

/// Options shared by both minimisers.
///
/// Defaults: 500 iterations (the paper), netlab tolerances `options(2) = options(3) = 1e-4`,
/// L-BFGS memory 10.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OptimOptions {
    /// Maximum number of iterations (netlab `options(14)`).
    pub max_iterations: usize,
    /// Step tolerance: SCG stops when $\max_i|\alpha d_i|$ is below it **and** the
    /// function change is below `f_tolerance` (netlab `options(2)`).
    pub x_tolerance: f64,
    /// Function-change tolerance (netlab `options(3)`); L-BFGS uses it as argmin's cost
    /// tolerance.
    pub f_tolerance: f64,
    /// L-BFGS history length.
    pub lbfgs_memory: usize,
}

impl Default for OptimOptions {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            x_tolerance: 1e-4,
            f_tolerance: 1e-4,
            lbfgs_memory: 10,
        }
    }
}

impl OptimOptions {
    /// Check that the options are usable.
    pub fn validate(&self) -> Result<(), OptimError> {
        if self.x_tolerance.is_nan() || self.x_tolerance < 0.0 {
            return Err(OptimError::InvalidOption {
                name: "x_tolerance",
                value: self.x_tolerance,
            });
        }
        if self.f_tolerance.is_nan() || self.f_tolerance < 0.0 {
            return Err(OptimError::InvalidOption {
                name: "f_tolerance",
                value: self.f_tolerance,
            });
        }
        if self.lbfgs_memory == 0 {
            return Err(OptimError::InvalidOption {
                name: "lbfgs_memory",
                value: 0.0,
            });
        }
        Ok(())
    }
}

/// Why an iterative fit stopped: one enum for netlab SCG, L-BFGS, GTM's EM and UKR.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum StopReason {
    /// The iteration limit was reached.
    MaxIterations,
    /// Step and function change both below their tolerances (netlab's rule).
    Converged,
    /// The gradient vanished exactly.
    ZeroGradient,
    /// The search direction vanished ($d^\top d < \varepsilon$).
    ZeroDirection,
    /// The solver reported convergence (L-BFGS gradient or cost tolerance).
    SolverConverged,
    /// The solver stopped for another reason (L-BFGS line-search failure...); the best
    /// point seen is returned.
    SolverExit(String),
    /// The observer asked to stop ([`Observer::stop_requested`]); the current point is
    /// returned.
    Stopped,
}

impl StopReason {
    /// A stable name for reports and model files: the variant's name (`MaxIterations`,
    /// `Converged`, …; `SolverExit("reason")` with the reason quoted).
    ///
    /// ```
    /// use latent_dmp::optim::StopReason;
    /// assert_eq!(StopReason::MaxIterations.name(), "MaxIterations");
    /// assert_eq!(StopReason::SolverExit("line search".into()).name(), "SolverExit(\"line search\")");
    /// ```
    pub fn name(&self) -> String {
        match self {
            StopReason::MaxIterations => "MaxIterations".into(),
            StopReason::Converged => "Converged".into(),
            StopReason::ZeroGradient => "ZeroGradient".into(),
            StopReason::ZeroDirection => "ZeroDirection".into(),
            StopReason::SolverConverged => "SolverConverged".into(),
            StopReason::SolverExit(s) => format!("SolverExit({s:?})"),
            StopReason::Stopped => "Stopped".into(),
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// What happened during a minimisation; kept with fitted models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimReport {
    /// The minimiser used.
    pub optimiser: Optimiser,
    /// Why it stopped.
    pub stop: StopReason,
    /// Iterations performed.
    pub iterations: usize,
    /// $f$ at the start.
    pub initial_objective: f64,
    /// $f$ at the returned point.
    pub objective: f64,
    /// Function values requested by the algorithm (netlab's `options(10)`).
    pub function_evaluations: usize,
    /// Gradients requested by the algorithm (netlab's `options(11)`).
    pub gradient_evaluations: usize,
    /// Distinct objective evaluations actually computed (value and gradient share one).
    pub evaluations: usize,
    /// Trial steps rejected (SCG: comparison ratio $\Delta < 0$), including non-finite ones.
    pub rejected_steps: usize,
    /// Trial steps rejected because $f$ or $\nabla f$ was not finite there.
    pub non_finite_steps: usize,
    /// Curvature probes at $x + \sigma d$ with a non-finite gradient (SCG then uses zero
    /// curvature information for that direction).
    pub non_finite_probes: usize,
    /// $f$ after every iteration (netlab's `flog`; for L-BFGS the best value per iteration is
    /// not recorded and this holds the start and the end).
    pub trace: Vec<f64>,
}

/// Errors of the minimisers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OptimError {
    /// The starting point has a non-finite objective or gradient.
    #[error("objective is not finite at the starting point (f = {value})")]
    NonFiniteStart {
        /// The value found.
        value: f64,
    },
    /// The starting point has the wrong length.
    #[error("starting point has {found} entries, the objective has {expected} variables")]
    Dimension {
        /// Variables of the objective.
        expected: usize,
        /// Length of the starting point.
        found: usize,
    },
    /// An option is out of range.
    #[error("optimiser option {name} = {value} is out of range")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Offending value.
        value: f64,
    },
    /// The L-BFGS backend failed before any usable point was found.
    #[error("L-BFGS failed: {0}")]
    Backend(String),
}

/// Minimise with the chosen optimiser.
pub fn minimise<O: Objective + ?Sized>(
    optimiser: Optimiser,
    obj: &mut O,
    x0: &[f64],
    opts: &OptimOptions,
) -> Result<(Vec<f64>, OptimReport), OptimError> {
    minimise_observed(optimiser, obj, x0, opts, &mut Silent)
}

/// [`minimise`], reporting every SCG iteration to `observer`, which may stop it
/// ([`Observer::stop_requested`]) and ask for checkpoints; L-BFGS runs report none, give no
/// checkpoints and are not stopped.
pub fn minimise_observed<O: Objective + ?Sized>(
    optimiser: Optimiser,
    obj: &mut O,
    x0: &[f64],
    opts: &OptimOptions,
    observer: &mut dyn Observer,
) -> Result<(Vec<f64>, OptimReport), OptimError> {
    match optimiser {
        Optimiser::Scg => scg_observed(
            obj,
            x0,
            &ScgOptions {
                max_iterations: opts.max_iterations,
                x_tolerance: opts.x_tolerance,
                f_tolerance: opts.f_tolerance,
            },
            observer,
        ),
        Optimiser::Lbfgs => lbfgs(
            obj,
            x0,
            &LbfgsOptions {
                max_iterations: opts.max_iterations,
                memory: opts.lbfgs_memory,
                f_tolerance: opts.f_tolerance,
                ..LbfgsOptions::default()
            },
        ),
    }
}

pub(crate) fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}
