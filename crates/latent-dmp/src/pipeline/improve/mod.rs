//! Black-box policy improvement of a fitted model's latent DMP.
//!
//! Demonstrations cover a family of movements; a movement outside it (a via-point no
//! demonstration passes, a target above the demonstrated ones) can be learned by trial:
//! perturb the DMP's parameters, roll the perturbed movements out through the model, score
//! them with a cost on the decoded joint-space movement and move the parameters towards the
//! cheaper ones. Searching the latent DMP keeps every sample on the latent manifold: each
//! rollout decodes to postures of the demonstrated kind (Bitzer, Howard & Vijayakumar 2010).
//!
//! # Parameters
//! A [`Selection`] chooses the searched vector $\theta$: the forcing weights
//! $w_j \in \mathbb R^K$ of some latent dimensions, optionally the latent goal $g$, the latent
//! start $z_0$ and $\rho = \ln(\tau/\tau_0)$ (so that the rate stays positive). The base
//! movement (start, goal, duration) is a generation [`Request`]'s.
//!
//! # Rollouts
//! For a fixed modulation the movement is affine in the weights
//! ([`crate::dmp::weight_response`]): with $W_0$ the model's weights,
//! $z(\theta) = z_{W_0}(z_0, g, \tau) + s_j\, G\,(w_j - w_{0j})$, one cached generation plus
//! one $N \times K$ product per searched dimension. The latent trajectory is decoded by the
//! model's mapping ([`LatentModel::map_into`]) into per-thread buffers; joint accelerations
//! are second differences of the decoded poses (the same rule in every space, so costs
//! compare across latent and joint-space models).
//!
//! # PI-BB
//! Each update $u$ draws $K$ samples $\theta_k \sim \mathcal N(\mu_u, C_u)$, costs them,
//! $J_k = J(\theta_k)$, and sets
//!
//! $$P_k = \frac{e^{-h (J_k - J_{\min})/(J_{\max} - J_{\min})}}{\sum_l e^{-h (J_l - J_{\min})/(J_{\max} - J_{\min})}},
//!   \qquad \mu_{u+1} = \sum_k P_k \theta_k,$$
//!
//! with eliteness $h$ (Stulp & Sigaud 2012, 2013). The covariance either decays,
//! $C_{u+1} = \gamma^2 C_u$, or is adapted as in CMA-ES by reward-weighted averaging of the
//! sample outer products, $C_{u+1} = (1-\eta)C_u + \eta \sum_k P_k (\theta_k - \mu_u)(\theta_k -
//! \mu_u)^\top$, with a floor on its diagonal ([`CovarianceUpdate`]). These are the updates of
//! dmpbbo's `UpdaterCovarDecay` and `UpdaterCovarAdaptation` (its decay factor also
//! multiplies the covariance squared). The initial covariance is diagonal, its standard
//! deviations relative to each parameter's scale ([`LatentPolicy::exploration_scaled`]), so
//! one setting serves latent and joint-space models alike.
//!
//! # Initial exploration
//! A forcing weight moves its dimension's movement by the position response: for the base
//! movement, perturbing the weights $w_j$ of latent dimension $j$ by $\delta \sim \mathcal
//! N(0, \sigma_j^2 I_K)$ displaces $z_j$ by $s_j G \delta$ ($G$ the `N × K` response, $s_j$
//! the forcing-term amplification), whose mean square over the $N$ samples has expectation
//! $E\,\lVert s_j G\delta\rVert^2 / N = \sigma_j^2 s_j^2 \lVert G\rVert_F^2 / N$. The default
//! [`ExplorationScale::Extent`] sets
//!
//! $$\sigma_j = r\,\frac{\Delta_j}{|s_j|\,\lVert G\rVert_F/\sqrt N},$$
//!
//! so that the rollouts' displacement of dimension $j$ has root mean square $r$ times the
//! extent $\Delta_j$ (max − min) of the training latent points in that dimension (in joint
//! space: of the demonstrated joint values): the exploration is a fraction of the space
//! the demonstrations span, whatever the size of the weights. The alternative
//! [`ExplorationScale::WeightRms`], $\sigma_j = r\,\operatorname{rms}(w_{0j})$, ties the
//! exploration to the size of the dimension's own weights; in a latent space those can be
//! small against the extent (a latent movement close to a minimum-jerk transition needs
//! little forcing), and the search then samples too close to the base movement before the
//! decay shrinks it further. On the arm via-point task (two via-points and 20 seeds that the
//! benchmark does not evaluate) the extent scaling with $r = 0.14$ reaches 1 cm in a median
//! of 30 and 35 rollouts in the SS-GPLVM latent space and 45 and 70 in joint space (20/20
//! searches each), where the weight scaling with $r = 0.5$ reached it in 1/20 and 17/20 of
//! the SS-GPLVM searches and 11/20 and 15/20 of the joint-space ones
//! ([`DEFAULT_EXPLORATION`]; the example `improve_tuning` reruns the comparison).
//!
//! The learning curve records the cost (and task error) of the mean before every update and
//! after the last, against the number of exploration rollouts done (the mean's own
//! evaluation is not counted, as in dmpbbo's curves).
//!
//! # CMA-ES
//! A full CMA-ES (evolution paths, step-size control) is not offered: the maintained
//! `cmaes` crate (0.2.2) depends on nalgebra 0.33 and rand 0.8, and this crate uses
//! nalgebra 0.35 and rand 0.9 — two copies of each in one build, with matrices that do not
//! convert. PI-BB with [`CovarianceUpdate::Adapt`] is the CMA-style variant that Stulp &
//! Sigaud (2013) show converges as fast as the black-box $(\mu_W, \lambda)$-ES on these
//! tasks.
//!
//! # Determinism
//! All samples come from one ChaCha8 stream seeded by [`Improve::seed`], drawn before the
//! update's rollouts are evaluated; the rollouts are independent and their costs are
//! gathered in order, so the curve is the same whatever the number of threads (with the
//! `parallel` feature the rollouts of an update run on rayon's pool).
//!
//! # Example
//! ```
//! use latent_dmp::pipeline::improve::{improve, FnCost, Improve, NoObserver, PiBb, Rollout};
//! use latent_dmp::latent::{fit::FitSpec, Method};
//! use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request};
//! use latent_dmp::Sequences;
//! use nalgebra::DMatrix;
//! let demos: Vec<DMatrix<f64>> = (0..3)
//!     .map(|s| DMatrix::from_fn(20, 3, |i, j| (1.0 + 0.3 * s as f64) * (i as f64 / 19.0 + j as f64).sin()))
//!     .collect();
//! let seqs = Sequences::new(&demos).unwrap();
//! let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
//! let mut model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 20.0), None).unwrap();
//! // pass channel 0 through 0.9 at mid-movement
//! let cost = FnCost(|r: &Rollout<'_>| (r.joints[(10, 0)] - 0.9).powi(2));
//! let opts = Improve { pibb: PiBb { updates: 20, ..PiBb::default() }, ..Improve::default() };
//! let imp = improve(&model, &Request::interpolate(0, 0, 0.0), &cost, "mid-point", &opts, &mut NoObserver).unwrap();
//! assert!(imp.curve.last().unwrap().cost < imp.curve[0].cost);
//! model.apply_improvement(imp).unwrap();
//! assert!(model.improvement.is_some());
//! ```
//!
//! # References
//! * F. Stulp, O. Sigaud, "Path integral policy improvement with covariance matrix
//!   adaptation", ICML 2012 (PI²-CMA, PI-BB).
//! * F. Stulp, O. Sigaud, "Robot skill learning: from reinforcement learning to evolution
//!   strategies", Paladyn 4(1), 2013 (PI-BB against the $(\mu_W, \lambda)$-ES).
//! * S. Bitzer, M. Howard, S. Vijayakumar, "Using dimensionality reduction to exploit
//!   constraints in reinforcement learning", IROS 2010.
//! * G. Luck, G. Neumann, E. Berger, J. Peters, H. Ben Amor, "Sparse latent space policy
//!   search", AAAI 2016 (the limits of searching a subspace of the initial solutions).
//! * F. Stulp, dmpbbo (github.com/stulp/dmpbbo): the arm via-point demo's settings.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::latent::LatentModel;
use crate::pipeline::{LatentDmpModel, PipelineError, Request};

pub mod pibb;
pub mod policy;
pub mod preset;
pub mod tasks;

pub use pibb::{CovarianceUpdate, CurvePoint, NoObserver, Observer, PiBb, Stop};
pub use policy::{
    Cost, CostFailure, ExplorationScale, FnCost, LatentPolicy, Rollout, RolloutBuffers, Selection,
};
pub use tasks::{PointTarget, ViaPoint};

/// Errors of policy improvement.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImproveError {
    /// A setting is out of range.
    #[error("invalid {name} = {value}: expected {expected}")]
    InvalidSetting {
        /// The setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A parameter selection names nothing known.
    #[error("unknown parameter selection {name:?}: expected a comma-separated list of {expected}")]
    UnknownSelection {
        /// The offending part.
        name: String,
        /// The names understood.
        expected: &'static str,
    },
    /// A cost was NaN or infinite.
    #[error("the cost of {} in update {update} is {value}: costs must be finite", rollout.map_or("the mean".to_string(), |r| format!("rollout {r}")))]
    NonFiniteCost {
        /// Update (0-based).
        update: usize,
        /// Rollout within the update (`None`: the mean).
        rollout: Option<usize>,
        /// The value.
        value: f64,
    },
    /// The user's cost failed.
    #[error("the cost failed in update {update}: {source}")]
    Cost {
        /// Update (0-based).
        update: usize,
        /// Rollout within the update (`None`: the mean).
        rollout: Option<usize>,
        /// The cost's error.
        source: CostFailure,
    },
    /// A task point cannot be reached.
    #[error(
        "{what} ({x:.3}, {y:.3}, {z:.3}) m is {distance:.3} m from the shoulder; the arm reaches {reach:.3} m"
    )]
    Unreachable {
        /// Which point.
        what: &'static str,
        /// Coordinates (m).
        x: f64,
        /// Coordinates (m).
        y: f64,
        /// Coordinates (m).
        z: f64,
        /// Distance from the shoulder (m).
        distance: f64,
        /// The arm's reach (m).
        reach: f64,
    },
    /// A task does not fit the model (no task point, no demonstrations, ...).
    #[error("task {task}: {reason}")]
    Task {
        /// The task.
        task: &'static str,
        /// Why.
        reason: String,
    },
    /// Generation, decoding or the model failed.
    #[error(transparent)]
    Pipeline(#[from] PipelineError),
}

/// Default relative exploration $r$ ([`Improve::exploration`]) with the default
/// [`ExplorationScale::Extent`]: the mean over two tuning via-points and 20 tuning seeds of
/// the rollouts to 1 cm in the SS-GPLVM latent space and joint space is lowest at 0.12–0.17
/// (of 0.05–0.8; see the [module docs](self#initial-exploration)). With
/// [`ExplorationScale::WeightRms`] the earlier default was 0.5.
pub const DEFAULT_EXPLORATION: f64 = 0.14;

/// Settings of [`improve`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Improve {
    /// The optimiser.
    pub pibb: PiBb,
    /// Searched parameters (default: the forcing weights of every latent dimension).
    pub selection: Selection,
    /// Initial standard deviation relative to each parameter's scale
    /// ([`LatentPolicy::exploration_scaled`]). Default [`DEFAULT_EXPLORATION`].
    pub exploration: f64,
    /// How the forcing weights' initial standard deviations are scaled
    /// ([`ExplorationScale`]; default [`ExplorationScale::Extent`], settings recorded
    /// without it read as [`ExplorationScale::WeightRms`]).
    #[serde(default = "ExplorationScale::recorded")]
    pub scale: ExplorationScale,
    /// Samples per rollout (default: the model's [`default_samples`](LatentDmpModel::default_samples)).
    pub samples: Option<usize>,
    /// Seed of the search.
    pub seed: u64,
}

impl Default for Improve {
    fn default() -> Self {
        Self {
            pibb: PiBb::default(),
            selection: Selection::default(),
            exploration: DEFAULT_EXPLORATION,
            scale: ExplorationScale::default(),
            samples: None,
            seed: 0,
        }
    }
}

/// An improved DMP with its provenance; [`LatentDmpModel::apply_improvement`] puts it into
/// a model, whose file then carries it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Improvement {
    /// The task's name (e.g. `via-point`).
    pub task: String,
    /// The cost's description.
    pub cost: String,
    /// The settings used.
    pub settings: Improve,
    /// The base request.
    pub request: Request,
    /// Updates done.
    pub updates: usize,
    /// Exploration rollouts done.
    pub rollouts: usize,
    /// Why it stopped.
    pub stop: Stop,
    /// Learning curve of the mean.
    pub curve: Vec<CurvePoint>,
    /// Improved weights (`K × q`).
    pub weights: DMatrix<f64>,
    /// Improved latent start.
    pub z0: Vec<f64>,
    /// Improved latent goal.
    pub g: Vec<f64>,
    /// Improved duration (s).
    pub duration: f64,
    /// The final mean parameter vector (the [`LatentPolicy`]'s layout).
    pub params: Vec<f64>,
    /// The weights before the improvement (to undo it).
    pub original_weights: DMatrix<f64>,
}

impl Improvement {
    /// Final cost of the mean.
    pub fn final_cost(&self) -> f64 {
        self.curve.last().map_or(f64::NAN, |c| c.cost)
    }

    /// The request that generates the improved movement (explicit start and goal, the
    /// improved duration), given the model's first demonstration's duration `base_duration`.
    pub fn request(&self, base_duration: f64) -> Request {
        Request::explicit(self.z0.clone(), self.g.clone()).with_tau(base_duration / self.duration)
    }
}

/// Improve `model`'s DMP by PI-BB from the movement of `request` under `cost` (see the
/// [module docs](self)); `task` names the task in the provenance. The model is not
/// changed; apply the result with [`LatentDmpModel::apply_improvement`].
///
/// # Errors
/// Invalid settings or selection, a request that does not resolve, a rollout that fails, a
/// non-finite cost or the cost's own failure (with the update and rollout).
pub fn improve<M: LatentModel + Sync>(
    model: &LatentDmpModel<M>,
    request: &Request,
    cost: &dyn Cost,
    task: &str,
    opts: &Improve,
    observer: &mut dyn Observer,
) -> Result<Improvement, ImproveError> {
    opts.pibb.validate()?;
    let (z0, g, duration) = model.resolve(request)?;
    let n = opts
        .samples
        .unwrap_or_else(|| model.default_samples())
        .max(2);
    let policy = LatentPolicy::new(model, z0, g, duration, n, opts.selection.clone())?;
    let mean0 = policy.initial();
    let std0 = policy.exploration_scaled(opts.exploration, opts.scale)?;
    let mut update = 0usize;
    let out = pibb::minimise(
        &opts.pibb,
        &mean0,
        &std0,
        opts.seed,
        observer,
        |batch, evals| {
            let r = evaluate_batch(&policy, cost, batch, evals);
            let u = update;
            update += 1;
            r.map_err(|(i, e)| match e {
                ImproveError::Cost { source, .. } => ImproveError::Cost {
                    update: u,
                    rollout: i.checked_sub(1),
                    source,
                },
                e => e,
            })
        },
    )?;
    let (weights, z0, g, duration) = policy.decode(&out.mean)?;
    let updates = out.curve.last().map_or(0, |c| c.update);
    Ok(Improvement {
        task: task.to_string(),
        cost: cost.describe(),
        settings: opts.clone(),
        request: request.clone(),
        updates,
        rollouts: updates * opts.pibb.rollouts_per_update,
        stop: out.stop,
        curve: out.curve,
        weights,
        z0,
        g,
        duration,
        params: out.mean.clone(),
        original_weights: model.dmp.weights().clone(),
    })
}

/// Evaluate a batch, each rollout on its own buffers (in parallel with the `parallel`
/// feature, unless the cost is not [`Cost::parallel`]: then in order on the calling
/// thread); the first error with its index.
fn evaluate_batch<M: LatentModel + Sync>(
    policy: &LatentPolicy<'_, M>,
    cost: &dyn Cost,
    batch: &[Vec<f64>],
    evals: &mut [pibb::Evaluation],
) -> Result<(), (usize, ImproveError)> {
    #[cfg(feature = "parallel")]
    if cost.parallel() {
        use rayon::prelude::*;
        let res: Vec<Result<pibb::Evaluation, (usize, ImproveError)>> = batch
            .par_iter()
            .enumerate()
            .map_init(RolloutBuffers::default, |buf, (i, theta)| {
                policy.evaluate(theta, cost, buf).map_err(|e| (i, e))
            })
            .collect();
        for (slot, r) in evals.iter_mut().zip(res) {
            *slot = r?;
        }
        return Ok(());
    }
    {
        let mut buf = RolloutBuffers::default();
        for (i, (theta, slot)) in batch.iter().zip(evals.iter_mut()).enumerate() {
            *slot = policy.evaluate(theta, cost, &mut buf).map_err(|e| (i, e))?;
        }
        Ok(())
    }
}

impl<M: LatentModel> LatentDmpModel<M> {
    /// Put an improvement into the model: the DMP takes its weights, and
    /// [`improvement`](LatentDmpModel::improvement) records it (saved with the model).
    /// Every later generation uses the improved weights; [`LatentDmpModel::improved_request`]
    /// is the improved movement itself.
    ///
    /// # Errors
    /// An improvement with a joint-space residual ([`Selection::residual`]); weights of
    /// another shape than the model's DMP, or non-finite.
    pub fn apply_improvement(&mut self, imp: Improvement) -> Result<(), ImproveError> {
        if imp.settings.selection.residual {
            return Err(ImproveError::Task {
                task: "apply",
                reason: "an improvement with a joint-space residual is not part of the model's \
                         generation and cannot be applied"
                    .into(),
            });
        }
        self.dmp = self
            .dmp
            .with_weights(imp.weights.clone())
            .map_err(PipelineError::from)?;
        self.improvement = Some(imp);
        Ok(())
    }

    /// The request of the improved movement (its latent start, goal and duration), `None`
    /// for a model without an improvement.
    pub fn improved_request(&self) -> Option<Request> {
        let imp = self.improvement.as_ref()?;
        Some(imp.request(self.demos.first()?.meta.duration))
    }
}
