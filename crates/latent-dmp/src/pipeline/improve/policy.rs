//! The searched parameters of a latent DMP and its rollouts (see the [module docs](super)).

use std::str::FromStr;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::ImproveError;
use crate::dmp::{Modulation, Trajectory, WeightResponse};
use crate::latent::error::LatentError;
use crate::latent::{LatentModel, MapWorkspace};
use crate::pipeline::{LatentDmpModel, PipelineError};

/// Which parts of the DMP are searched: the forcing weights of some latent dimensions and
/// optionally the latent goal, the latent start and the rate $\tau$.
///
/// Parsed from a comma-separated list of `weights` (every dimension), `weights:J` (dimension
/// `J`, 0-based; repeatable), `goal`, `start`, `tau`.
///
/// # Example
/// ```
/// use latent_dmp::pipeline::improve::Selection;
/// let s: Selection = "weights,tau".parse().unwrap();
/// assert_eq!(s, Selection { tau: true, ..Selection::default() });
/// let one: Selection = "weights:1,goal".parse().unwrap();
/// assert_eq!(one.weight_dims, Some(vec![1]));
/// assert!("weights,speed".parse::<Selection>().is_err());
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct Selection {
    /// Latent dimensions whose weights are searched (`None`: all; `Some(vec![])`: none).
    pub weight_dims: Option<Vec<usize>>,
    /// Search the latent goal $g$.
    pub goal: bool,
    /// Search the latent start $z_0$.
    pub start: bool,
    /// Search the rate, as $\rho = \ln(\tau/\tau_0)$.
    pub tau: bool,
    /// Search a joint-space residual added to the decoded poses: per channel a movement of
    /// zero start and goal on the DMP's basis, $r_c = G\,\delta_c$ ($K$ parameters per
    /// channel). The fallback when the wanted movement lies outside the latent family
    /// (Luck et al. 2016); it is not part of the model's generation, so an improvement with
    /// a residual is not applied to a model.
    pub residual: bool,
}

impl Default for Selection {
    /// The forcing weights of every dimension.
    fn default() -> Self {
        Self {
            weight_dims: None,
            goal: false,
            start: false,
            tau: false,
            residual: false,
        }
    }
}

/// The names [`Selection`] parses.
pub const SELECTION_NAMES: &str = "weights, weights:J, goal, start, tau, residual";

impl FromStr for Selection {
    type Err = ImproveError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut out = Selection {
            weight_dims: Some(Vec::new()),
            ..Selection::default()
        };
        let unknown = |name: &str| ImproveError::UnknownSelection {
            name: name.to_string(),
            expected: SELECTION_NAMES,
        };
        for part in s.split(',').map(str::trim) {
            match part {
                "weights" => out.weight_dims = None,
                "goal" => out.goal = true,
                "start" => out.start = true,
                "tau" => out.tau = true,
                "residual" => out.residual = true,
                _ => {
                    let j = part
                        .strip_prefix("weights:")
                        .and_then(|j| j.parse::<usize>().ok())
                        .ok_or_else(|| unknown(part))?;
                    if let Some(d) = out.weight_dims.as_mut()
                        && !d.contains(&j)
                    {
                        d.push(j);
                    }
                }
            }
        }
        Ok(out)
    }
}

/// A rollout as the cost sees it: the decoded joint-space movement and its latent
/// trajectory.
pub struct Rollout<'a> {
    /// Sample times (s), $t_i = i\,T/(N-1)$.
    pub times: &'a [f64],
    /// Latent trajectory, `N × q`.
    pub latent: &'a DMatrix<f64>,
    /// Decoded poses, `N × D`.
    pub joints: &'a DMatrix<f64>,
    /// Joint accelerations by second differences of the poses, `N × D` (the first and last
    /// rows repeat their neighbours'), in units per s².
    pub joint_acc: &'a DMatrix<f64>,
    /// The parameter vector of this rollout.
    pub params: &'a [f64],
    pub(crate) model: &'a dyn LatentModel,
}

impl Rollout<'_> {
    /// The latent model's predictive variance along the latent trajectory (`N`), `None`
    /// for models without one (PCA, joint space): the "stay natural" term.
    ///
    /// # Errors
    /// Those of [`LatentModel::predictive_variance`].
    pub fn predictive_variance(&self) -> Result<Option<DVector<f64>>, LatentError> {
        self.model.predictive_variance(self.latent)
    }

    /// Mean over samples and channels of the squared joint accelerations.
    pub fn mean_squared_acceleration(&self) -> f64 {
        let n = self.joint_acc.len().max(1) as f64;
        self.joint_acc.iter().map(|a| a * a).sum::<f64>() / n
    }
}

/// Why a user's cost failed (it is returned inside [`ImproveError::Cost`]).
pub type CostFailure = Box<dyn std::error::Error + Send + Sync>;

/// The cost $J$ of a rollout (lower is better).
pub trait Cost: Sync {
    /// The cost of one rollout; must be finite.
    ///
    /// # Errors
    /// Any failure of the cost, returned to the caller as [`ImproveError::Cost`].
    fn cost(&self, rollout: &Rollout<'_>) -> Result<f64, CostFailure>;

    /// The task error of a rollout in the task's unit (e.g. metres), when it has one; the
    /// learning curve records it for the mean.
    fn task_error(&self, _rollout: &Rollout<'_>) -> Option<f64> {
        None
    }

    /// A short description, recorded in the model file's provenance.
    fn describe(&self) -> String {
        "user-supplied cost".into()
    }

    /// Whether the rollouts of an update may be costed on several threads at once (the
    /// default). A cost that must run on the calling thread, in the order of the rollouts
    /// (one calling into an interpreter that holds a lock, or keeping state between calls),
    /// returns `false`: [`improve`](super::improve) then evaluates each update's rollouts
    /// one after another on the thread that called it.
    fn parallel(&self) -> bool {
        true
    }

    /// The cost and the task error of one rollout together (by default
    /// [`cost`](Self::cost) then [`task_error`](Self::task_error)); a cost whose two share
    /// their expensive part (forward kinematics) computes it once here.
    ///
    /// # Errors
    /// As [`cost`](Self::cost).
    fn cost_and_error(&self, rollout: &Rollout<'_>) -> Result<(f64, Option<f64>), CostFailure> {
        Ok((self.cost(rollout)?, self.task_error(rollout)))
    }
}

/// A closure as a [`Cost`].
///
/// # Example
/// ```
/// use latent_dmp::pipeline::improve::{Cost, FnCost, Rollout};
/// let c = FnCost(|r: &Rollout<'_>| r.joints[(r.joints.nrows() - 1, 0)].powi(2));
/// assert_eq!(c.describe(), "user-supplied cost");
/// ```
pub struct FnCost<F>(pub F);

impl<F: Fn(&Rollout<'_>) -> f64 + Sync> Cost for FnCost<F> {
    fn cost(&self, rollout: &Rollout<'_>) -> Result<f64, CostFailure> {
        Ok((self.0)(rollout))
    }
}

/// How the initial standard deviations of the forcing weights are scaled (see the [module
/// docs](super#initial-exploration)); settings recorded without it read as
/// [`ExplorationScale::WeightRms`].
///
/// # Example
/// ```
/// use latent_dmp::pipeline::improve::ExplorationScale;
/// assert_eq!(ExplorationScale::default(), ExplorationScale::Extent);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExplorationScale {
    /// $\sigma_{w_j} = r \cdot \operatorname{rms}(w_{0j})$: relative to the root mean
    /// square of the dimension's own weights (the earlier default, with $r = 0.5$; dmpbbo's
    /// arm demo sets an absolute exploration on the weights, $100 \cdot I$).
    WeightRms,
    /// $\sigma_{w_j} = r\, \Delta_j / (|s_j|\, \lVert G\rVert_F / \sqrt N)$: the
    /// rollouts' displacement of latent dimension $j$ has root mean square $r$ times the
    /// extent $\Delta_j$ (max − min) of the training latent points in that dimension.
    #[default]
    Extent,
}

impl ExplorationScale {
    /// The scaling of settings recorded before the choice existed
    /// ([`ExplorationScale::WeightRms`]).
    pub fn recorded() -> Self {
        Self::WeightRms
    }
}

/// The weights (`K × q`), latent start, latent goal and duration (s) of a parameter vector.
pub type Decoded = (DMatrix<f64>, Vec<f64>, Vec<f64>, f64);

/// Reusable buffers of one rollout (one per thread).
#[derive(Debug, Default)]
pub struct RolloutBuffers {
    traj: Trajectory,
    joints: DMatrix<f64>,
    acc: DMatrix<f64>,
    work: MapWorkspace,
    delta: DVector<f64>,
    modulation: Modulation,
}

/// The searched DMP of a model: the base movement (start, goal, rate of a request), the
/// selected parameters and the cached weight responses.
#[derive(Debug)]
pub struct LatentPolicy<'m, M> {
    model: &'m LatentDmpModel<M>,
    n: usize,
    z0: Vec<f64>,
    g: Vec<f64>,
    tau: f64,
    dims: Vec<usize>,
    selection: Selection,
    response: WeightResponse,
}

impl<'m, M: LatentModel> LatentPolicy<'m, M> {
    /// The policy of `model` around the base movement from `z0` to `g` over `duration`
    /// seconds, in `n` samples.
    ///
    /// # Errors
    /// A selection naming a latent dimension the model has not or selecting nothing
    /// ([`ImproveError::UnknownSelection`]), bad shapes or values, `n` out of range.
    pub fn new(
        model: &'m LatentDmpModel<M>,
        z0: Vec<f64>,
        g: Vec<f64>,
        duration: f64,
        n: usize,
        selection: Selection,
    ) -> Result<Self, ImproveError> {
        let q = model.dmp.dim();
        let dims = match &selection.weight_dims {
            None => (0..q).collect(),
            Some(d) => d.clone(),
        };
        if let Some(j) = dims.iter().find(|&&j| j >= q) {
            return Err(ImproveError::UnknownSelection {
                name: format!("weights:{j} (the model's latent dimensions are 0..{q})"),
                expected: SELECTION_NAMES,
            });
        }
        if dims.is_empty()
            && !selection.goal
            && !selection.start
            && !selection.tau
            && !selection.residual
        {
            return Err(ImproveError::UnknownSelection {
                name: "(nothing selected)".into(),
                expected: SELECTION_NAMES,
            });
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(ImproveError::InvalidSetting {
                name: "duration",
                value: duration,
                expected: "a finite duration > 0 s",
            });
        }
        let k = model.dmp.weights().nrows();
        crate::limits::check_memory(
            n as f64 * (3.0 * k as f64 + 3.0 * q as f64 + 3.0 * model.data_dim() as f64),
            || format!("rollouts of {n} frames"),
            "; ask for fewer frames",
        )
        .map_err(PipelineError::from)?;
        let m = Modulation::default()
            .with_start(z0.clone())
            .with_goal(g.clone())
            .with_duration(duration);
        model
            .dmp
            .check_modulation(&m)
            .map_err(PipelineError::from)?;
        let response = model.dmp.weight_response(n).map_err(PipelineError::from)?;
        model.dmp.precompute(n).map_err(PipelineError::from)?;
        Ok(Self {
            model,
            n,
            z0,
            g,
            tau: 1.0 / duration,
            dims,
            selection,
            response,
        })
    }

    /// Samples per rollout.
    pub fn samples(&self) -> usize {
        self.n
    }

    /// The selection.
    pub fn selection(&self) -> &Selection {
        &self.selection
    }

    /// Number of searched parameters: $K$ per selected dimension, then $q$ for the goal,
    /// $q$ for the start, 1 for $\rho = \ln(\tau/\tau_0)$, $K$ per pose channel for the
    /// residual, in that order.
    pub fn len(&self) -> usize {
        let q = self.model.dmp.dim();
        let k = self.model.dmp.weights().nrows();
        self.dims.len() * k
            + q * usize::from(self.selection.goal)
            + q * usize::from(self.selection.start)
            + usize::from(self.selection.tau)
            + k * self.model.data_dim() * usize::from(self.selection.residual)
    }

    /// Whether nothing is searched (never, for a constructed policy).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The parameters of the base movement: the model's weights, the base goal and start,
    /// $\rho = 0$.
    pub fn initial(&self) -> Vec<f64> {
        let w = self.model.dmp.weights();
        let mut out = Vec::with_capacity(self.len());
        for &j in &self.dims {
            out.extend(w.column(j).iter());
        }
        if self.selection.goal {
            out.extend(&self.g);
        }
        if self.selection.start {
            out.extend(&self.z0);
        }
        if self.selection.tau {
            out.push(0.0);
        }
        if self.selection.residual {
            out.extend(std::iter::repeat_n(0.0, w.nrows() * self.model.data_dim()));
        }
        out
    }

    /// Initial standard deviations: `relative` times the root mean square of each selected
    /// dimension's weights (1 where they are all 0), times the spread (max − min) of each
    /// latent dimension over the training latent points for goal and start, `relative`
    /// itself for $\rho$, and for the residual `relative` times each channel's standard
    /// deviation over the training poses divided by the largest entry of $G$ (a residual
    /// weight of that size moves the channel by about `relative` standard deviations).
    /// These are the [`ExplorationScale::WeightRms`] rules.
    ///
    /// # Errors
    /// `relative` not finite and > 0.
    pub fn exploration(&self, relative: f64) -> Result<Vec<f64>, ImproveError> {
        self.exploration_scaled(relative, ExplorationScale::WeightRms)
    }

    /// Initial standard deviations as [`LatentPolicy::exploration`], the forcing weights'
    /// scaled by `scale` ([`ExplorationScale`]): with [`ExplorationScale::Extent`], those of
    /// dimension $j$ are `relative` times the spread $\Delta_j$ of the training latent
    /// points divided by $|s_j|\,\lVert G\rVert_F/\sqrt N$ ($s_j$ the forcing-term
    /// amplification of the base movement; $G$ the `N × K` position response to unit
    /// weights; the divisor is taken as 1 where it vanishes). The joint-space residual
    /// follows the same rule with amplification 1: channel $c$'s residual weights start at
    /// `relative` times the extent (max − min) of the channel over the training poses divided
    /// by $\lVert G\rVert_F/\sqrt N$, as a joint-space DMP's weights do.
    ///
    /// # Errors
    /// `relative` not finite and > 0; the base movement's amplification failing.
    pub fn exploration_scaled(
        &self,
        relative: f64,
        scale: ExplorationScale,
    ) -> Result<Vec<f64>, ImproveError> {
        if !(relative.is_finite() && relative > 0.0) {
            return Err(ImproveError::InvalidSetting {
                name: "exploration",
                value: relative,
                expected: "a finite relative standard deviation > 0",
            });
        }
        let w = self.model.dmp.weights();
        let z = self.model.latent.latent_points();
        let spread: Vec<f64> = (0..z.ncols())
            .map(|j| {
                let c = z.column(j);
                let r = c.max() - c.min();
                if r > 0.0 { r } else { 1.0 }
            })
            .collect();
        let gain = match scale {
            ExplorationScale::WeightRms => Vec::new(),
            ExplorationScale::Extent => {
                let m = Modulation::default()
                    .with_start(self.z0.clone())
                    .with_goal(self.g.clone())
                    .with_duration(1.0 / self.tau);
                let s = self
                    .model
                    .dmp
                    .amplification(&m)
                    .map_err(PipelineError::from)?;
                let g = self.response.pos.norm() / (self.response.pos.nrows().max(1) as f64).sqrt();
                s.iter()
                    .map(|s| {
                        let v = s.abs() * g;
                        if v.is_finite() && v > 1e-12 { v } else { 1.0 }
                    })
                    .collect()
            }
        };
        let mut out = Vec::with_capacity(self.len());
        for &j in &self.dims {
            let c = w.column(j);
            let s = match scale {
                ExplorationScale::WeightRms => {
                    let rms = (c.iter().map(|x| x * x).sum::<f64>() / c.len().max(1) as f64).sqrt();
                    if rms > 0.0 { rms } else { 1.0 }
                }
                ExplorationScale::Extent => spread.get(j).copied().unwrap_or(1.0) / gain[j],
            };
            out.extend(std::iter::repeat_n(relative * s, c.len()));
        }
        for on in [self.selection.goal, self.selection.start] {
            if on {
                out.extend(spread.iter().map(|s| relative * s));
            }
        }
        if self.selection.tau {
            out.push(relative);
        }
        if self.selection.residual {
            match scale {
                ExplorationScale::WeightRms => {
                    let gmax = self.response.pos.amax();
                    let gmax = if gmax > 0.0 { gmax } else { 1.0 };
                    for v in &self.model.data_variance {
                        let sd = if *v > 0.0 { v.sqrt() } else { 1.0 };
                        out.extend(std::iter::repeat_n(relative * sd / gmax, w.nrows()));
                    }
                }
                ExplorationScale::Extent => {
                    // The residual adds `G w` to a pose channel directly (amplification 1):
                    // the extent rule of a joint-space DMP's weights.
                    let g =
                        self.response.pos.norm() / (self.response.pos.nrows().max(1) as f64).sqrt();
                    let g = if g.is_finite() && g > 1e-12 { g } else { 1.0 };
                    let y = self.model.training.y();
                    for c in 0..self.model.data_dim() {
                        let col = y.column(c);
                        let extent = if col.is_empty() {
                            0.0
                        } else {
                            col.max() - col.min()
                        };
                        let extent = if extent > 0.0 { extent } else { 1.0 };
                        out.extend(std::iter::repeat_n(relative * extent / g, w.nrows()));
                    }
                }
            }
        }
        Ok(out)
    }

    /// The DMP weights (`K × q`), start, goal and duration of parameters `theta`.
    ///
    /// # Errors
    /// A vector of another length.
    pub fn decode(&self, theta: &[f64]) -> Result<Decoded, ImproveError> {
        self.check_len(theta)?;
        let mut w = self.model.dmp.weights().clone();
        let k = w.nrows();
        let mut at = 0;
        for &j in &self.dims {
            w.column_mut(j).copy_from_slice(&theta[at..at + k]);
            at += k;
        }
        let q = self.model.dmp.dim();
        let mut take = |on: bool, base: &[f64]| {
            if on {
                at += q;
                theta[at - q..at].to_vec()
            } else {
                base.to_vec()
            }
        };
        let g = take(self.selection.goal, &self.g);
        let z0 = take(self.selection.start, &self.z0);
        let tau = if self.selection.tau {
            self.tau * theta[at].exp()
        } else {
            self.tau
        };
        Ok((w, z0, g, 1.0 / tau))
    }

    fn check_len(&self, theta: &[f64]) -> Result<(), ImproveError> {
        if theta.len() != self.len() {
            return Err(ImproveError::InvalidSetting {
                name: "parameter vector length",
                value: theta.len() as f64,
                expected: "the policy's number of parameters (LatentPolicy::len)",
            });
        }
        Ok(())
    }

    /// Generate and decode the rollout of `theta` into `buf` and evaluate `cost` on it.
    /// Allocates nothing once `buf` has served one rollout.
    ///
    /// # Errors
    /// A parameter vector of another length, a generation that fails (e.g. a non-finite
    /// rate), non-finite poses, the cost's failure ([`ImproveError::Cost`] with `update`
    /// and `rollout` as given).
    pub fn evaluate(
        &self,
        theta: &[f64],
        cost: &dyn Cost,
        buf: &mut RolloutBuffers,
    ) -> Result<super::pibb::Evaluation, ImproveError> {
        self.rollout_into(theta, buf)?;
        let r = self.rollout(theta, buf);
        let (c, task_error) = cost
            .cost_and_error(&r)
            .map_err(|source| ImproveError::Cost {
                update: 0,
                rollout: None,
                source,
            })?;
        Ok(super::pibb::Evaluation {
            cost: c,
            task_error,
        })
    }

    /// The rollout of `theta`, generated into `buf`.
    ///
    /// # Errors
    /// As [`LatentPolicy::evaluate`], without the cost.
    pub fn rollout_into(
        &self,
        theta: &[f64],
        buf: &mut RolloutBuffers,
    ) -> Result<(), ImproveError> {
        self.check_len(theta)?;
        let dmp = &self.model.dmp;
        let q = dmp.dim();
        let k = dmp.weights().nrows();
        // modulation of this rollout
        let mut at = self.dims.len() * k;
        let m = &mut buf.modulation;
        let mut set = |on: bool, slot: &mut Option<Vec<f64>>, base: &[f64]| {
            let v = slot.get_or_insert_with(|| vec![0.0; q]);
            v.resize(q, 0.0);
            if on {
                v.copy_from_slice(&theta[at..at + q]);
                at += q;
            } else {
                v.copy_from_slice(base);
            }
        };
        set(self.selection.goal, &mut m.g, &self.g);
        set(self.selection.start, &mut m.z0, &self.z0);
        let tau = if self.selection.tau {
            self.tau * theta[at].exp()
        } else {
            self.tau
        };
        m.tau = Some(tau);
        dmp.generate_into(m, self.n, &mut buf.traj)
            .map_err(PipelineError::from)?;
        if !self.dims.is_empty() {
            let s = dmp.amplification(m).map_err(PipelineError::from)?;
            let w = dmp.weights();
            if buf.delta.len() != k {
                buf.delta = DVector::zeros(k);
            }
            for (slot, &j) in self.dims.iter().enumerate() {
                for i in 0..k {
                    buf.delta[i] = theta[slot * k + i] - w[(i, j)];
                }
                let sj = s[j];
                let r = &self.response;
                buf.traj.pos.column_mut(j).gemv(sj, &r.pos, &buf.delta, 1.0);
                buf.traj
                    .vel
                    .column_mut(j)
                    .gemv(sj * tau, &r.vel, &buf.delta, 1.0);
                buf.traj
                    .acc
                    .column_mut(j)
                    .gemv(sj * tau * tau, &r.acc, &buf.delta, 1.0);
            }
        }
        self.model
            .latent
            .map_into(&buf.traj.pos, &mut buf.joints, &mut buf.work)
            .map_err(PipelineError::from)?;
        if self.selection.residual {
            let off = self.len() - k * self.model.data_dim();
            for c in 0..buf.joints.ncols() {
                let d =
                    nalgebra::DVectorView::from_slice(&theta[off + c * k..off + (c + 1) * k], k);
                buf.joints
                    .column_mut(c)
                    .gemv(1.0, &self.response.pos, &d, 1.0);
            }
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(&buf.joints) {
            return Err(PipelineError::NonFinite { row, col }.into());
        }
        second_differences(&buf.joints, 1.0 / (tau * (self.n - 1) as f64), &mut buf.acc);
        Ok(())
    }

    /// The rollout last generated into `buf` (by [`LatentPolicy::rollout_into`]).
    pub fn rollout<'b>(&'b self, theta: &'b [f64], buf: &'b RolloutBuffers) -> Rollout<'b> {
        Rollout {
            times: &buf.traj.times,
            latent: &buf.traj.pos,
            joints: &buf.joints,
            joint_acc: &buf.acc,
            params: theta,
            model: &self.model.latent,
        }
    }
}

/// Second differences $(y_{i+1} - 2y_i + y_{i-1})/\Delta t^2$ of the rows of `y`, the
/// first and last rows copying their neighbours (zeros for fewer than 3 rows).
pub(crate) fn second_differences(y: &DMatrix<f64>, dt: f64, out: &mut DMatrix<f64>) {
    let (n, d) = y.shape();
    if out.shape() != (n, d) {
        *out = DMatrix::zeros(n, d);
    }
    if n < 3 {
        out.fill(0.0);
        return;
    }
    let inv = 1.0 / (dt * dt);
    for j in 0..d {
        for i in 1..n - 1 {
            out[(i, j)] = (y[(i + 1, j)] - 2.0 * y[(i, j)] + y[(i - 1, j)]) * inv;
        }
        out[(0, j)] = out[(1, j)];
        out[(n - 1, j)] = out[(n - 2, j)];
    }
}
