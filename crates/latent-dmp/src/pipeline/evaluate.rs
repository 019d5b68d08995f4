//! Evaluation of a fitted model: the paper's errors on its own demonstrations, and how well
//! it reproduces **new** demonstrations.
//!
//! **Own demonstrations** (§IV-B): reconstruction error $e_r$, modulation errors
//! $e_m^{LS}$ and $e_m^{JS}$ of a DMP learned on each demonstration's latent trajectory and
//! modulated to every other one's latent start and goal
//! ([`modulation_errors`]), summarised as
//! mean, standard deviation and median over the per-dimension values.
//!
//! **New demonstrations** $Y$ ($T \times D$, loaded like the training ones, compared sample by
//! sample in normalised time): the model's DMP generates $T$ samples, mapped to joint space,
//! for three choices of $z_0, g$:
//!
//! 1. *endpoint projection* (`e_m_js`): $z_0, g$ = the latent projections of $Y$'s first and
//!    last poses, by each model's own projection ([`LatentModel::project`]):
//!    [`Gplvm::project`](crate::latent::gplvm::Gplvm::project) for the GPLVM family,
//!    [`Pca::try_project`](crate::latent::pca::Pca::try_project),
//!    [`Gtm::posterior`](crate::latent::gtm::Gtm::posterior),
//!    [`Ukr::project`](crate::latent::ukr::Ukr::project); joint space: the poses themselves;
//! 2. *best modulation* (`e_fit_js`): $z_0, g$ minimising the nMSE below over all $2q$
//!    numbers, by L-BFGS with central finite-difference gradients. The objective is not
//!    convex (the GP mean flattens away from the data), so candidate starts are scored
//!    first: every pairing of a start and a goal from {the endpoint projection, each training
//!    demonstration's, the midpoint of each pair of demonstrations'}, and for the SS-GPLVM
//!    the best translation of the template, $z_0 = \bar z_1 + o$, $g = \bar z_T + o$ over
//!    $o \in \mathbb R^q$ (itself fitted by L-BFGS, reported as `e_fit_translation_js`);
//!    L-BFGS then runs from the best few (`modulation_runs`). τ is not
//!    optimised: with the sample count fixed to $T$ in normalised time it leaves the sampled
//!    path unchanged;
//! 3. *task parameter* (`e_task_js`): the model's task request
//!    ([`LatentDmpModel::generate`] with [`Request::task`], the model's
//!    [`TaskMode`](super::TaskMode)) at $Y$'s task value, given or measured by the
//!    model's task function (extrapolated
//!    when outside the demonstrated range; flagged), with its task error
//!    (`task_peak_error_cm`) and realism ([`super::baselines`]).
//!
//! Beside them, the baselines and references of [`super::baselines`] for the same task value
//! (`nearest_task_copy_*`, `blend_*`, `calibrated_blend_*`, `registered_blend_*`,
//! `mean_demo_*`), and the realism of every movement.
//!
//! Each is compared with $Y$ by the nMSE normalised by the **training** data's per-dimension
//! variance, constant channels excluded, averaged over dimensions
//! ($\frac{1}{|\mathcal D|}\sum_{d\in\mathcal D}\frac{1}{T}\sum_t (\hat y_{td}-y_{td})^2/
//! \operatorname{Var}_d$), and, when the model's task function is about a point of its body
//! ([`TaskFunction::point`]), by the RMS of that point's path
//! $\sqrt{\frac1T\sum_t\lVert\hat v_t - v_t\rVert^2}$ in cm (`*_point_rmse_cm`). Baselines: the training
//! demonstration with the lowest nMSE against $Y$ (resampled to $T$ poses) copied unchanged
//! (an oracle choice, favourable to the baseline), and a joint-space DMP learned on the first
//! training demonstration with $Y$'s first and last poses as start and goal.
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §IV-B (error measures).
//! * GPmat `fgplvmOptimisePoint` (projection of new poses).

use super::baselines::{Baselines, Judge, Score, baseline_movements};
use super::demos::Demonstrations;
use super::modulation::{self, modulation_errors};
use super::{
    BonePoint, Generator, LatentDmpModel, PipelineError, Request, TaskFunction, TaskValue,
};
use crate::data::resample;
use crate::dmp::Dmp;
use crate::eval::{Summary, nmse_per_dim, varying_dims};
use crate::latent::{LatentModel, ProjectionOptions};
use crate::optim::{Objective, OptimOptions, Optimiser, minimise};
use crate::sequences::Sequences;
use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

/// Options of [`evaluate`]. Defaults: GPmat projection options; best modulation by 3 L-BFGS
/// runs of at most 100 iterations from the 3 best candidate starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EvaluateOptions {
    /// Projection of new poses (GPLVM family).
    pub projection: ProjectionOptions,
    /// L-BFGS iterations per start of the best-modulation search (at most).
    #[serde(alias = "fit_iterations")]
    pub modulation_max_iterations: usize,
    /// L-BFGS runs of the best-modulation search, from the best candidate starts.
    #[serde(alias = "fit_runs")]
    pub modulation_runs: usize,
}

impl Default for EvaluateOptions {
    fn default() -> Self {
        Self {
            projection: ProjectionOptions::default(),
            modulation_max_iterations: 100,
            modulation_runs: 3,
        }
    }
}

/// Results of one new demonstration (nMSE values are means over the varying dimensions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewDemoEvaluation {
    /// File it came from.
    pub source: String,
    /// Segment `start:end`, if one was cut.
    pub segment: Option<String>,
    /// Label.
    pub label: String,
    /// Poses compared.
    pub frames: usize,
    /// How the endpoints were projected: `gplvm-projection` (latent point optimised under
    /// the GPLVM, GPmat's `fgplvmOptimisePoint`), `sparse-gplvm-projection` (the same under
    /// a sparse model), `pca-projection` (least-squares latent point), `gtm-posterior`
    /// (GTM's latent position of the pose: posterior mean or mode, as the model's
    /// `latent_position`), `ukr-projection` (latent point minimising the UKR reconstruction
    /// error) or `identity` (joint space).
    pub projection: String,
    /// (1) Endpoint projection.
    pub e_m_js: f64,
    /// (2) Best modulation.
    pub e_fit_js: f64,
    /// (2') Best translation of the SS-GPLVM template.
    pub e_fit_translation_js: Option<f64>,
    /// (3) Task parameter.
    pub e_task_js: Option<f64>,
    /// Baseline: nearest training demonstration copied.
    pub copy_nearest_js: f64,
    /// Which training demonstration that was.
    pub copy_nearest: String,
    /// Baseline: joint-space DMP with the new start and goal.
    pub joint_dmp_js: f64,
    /// Task parameter of the new demonstration (measured, or given): a JSON number for a
    /// one-dimensional task, a list for a vector.
    pub task_value: Option<TaskValue>,
    /// Whether the task regression extrapolated.
    pub task_extrapolated: bool,
    /// Task-point RMS (cm) of (1).
    #[serde(alias = "hand_rmse_cm")]
    pub point_rmse_cm: Option<f64>,
    /// Task-point RMS (cm) of (2).
    #[serde(alias = "fit_hand_rmse_cm")]
    pub fit_point_rmse_cm: Option<f64>,
    /// Task-point RMS (cm) of (3).
    #[serde(alias = "task_hand_rmse_cm")]
    pub task_point_rmse_cm: Option<f64>,
    /// Task-point RMS (cm) of the copied demonstration.
    #[serde(alias = "copy_nearest_hand_rmse_cm")]
    pub copy_nearest_point_rmse_cm: Option<f64>,
    /// Task-point RMS (cm) of the joint-space DMP.
    #[serde(alias = "joint_dmp_hand_rmse_cm")]
    pub joint_dmp_point_rmse_cm: Option<f64>,
    /// |measured task value of (3) − requested|, cm.
    #[serde(default)]
    pub task_peak_error_cm: Option<f64>,
    /// Realism of (3) ([`super::baselines`]).
    #[serde(default)]
    pub task_realism: Option<f64>,
    /// Reference: mean of the training demonstrations (nMSE).
    #[serde(default)]
    pub mean_demo_js: Option<f64>,
    /// Reference: mean of the training demonstrations (task-point RMS, cm).
    #[serde(default)]
    #[serde(alias = "mean_demo_hand_rmse_cm")]
    pub mean_demo_point_rmse_cm: Option<f64>,
    /// Reference: mean of the training demonstrations (realism).
    #[serde(default)]
    pub mean_demo_realism: Option<f64>,
    /// Baseline: training demonstration nearest in task value, copied (nMSE).
    #[serde(default)]
    pub nearest_task_copy_js: Option<f64>,
    /// Baseline: nearest in task value (task-point RMS, cm).
    #[serde(default)]
    #[serde(alias = "nearest_task_copy_hand_rmse_cm")]
    pub nearest_task_copy_point_rmse_cm: Option<f64>,
    /// Baseline: nearest in task value (realism).
    #[serde(default)]
    pub nearest_task_copy_realism: Option<f64>,
    /// Baseline: blend of the two demonstrations bracketing the task value, λ from the task
    /// values (nMSE).
    #[serde(default)]
    pub blend_js: Option<f64>,
    /// Baseline: blend (task-point RMS, cm).
    #[serde(default)]
    #[serde(alias = "blend_hand_rmse_cm")]
    pub blend_point_rmse_cm: Option<f64>,
    /// Baseline: blend (realism).
    #[serde(default)]
    pub blend_realism: Option<f64>,
    /// Baseline: blend with λ calibrated to the task value (nMSE).
    #[serde(default)]
    pub calibrated_blend_js: Option<f64>,
    /// Baseline: calibrated blend (task-point RMS, cm).
    #[serde(default)]
    #[serde(alias = "calibrated_blend_hand_rmse_cm")]
    pub calibrated_blend_point_rmse_cm: Option<f64>,
    /// Baseline: calibrated blend (task error, cm).
    #[serde(default)]
    pub calibrated_blend_task_error_cm: Option<f64>,
    /// Baseline: calibrated blend (realism).
    #[serde(default)]
    pub calibrated_blend_realism: Option<f64>,
    /// Baseline: kernel-weighted average of the registered training movements, calibrated
    /// to the task value (nMSE; [`registered_blend`](super::baselines::registered_blend)).
    #[serde(default)]
    pub registered_blend_js: Option<f64>,
    /// Baseline: registered blend (task-point RMS, cm).
    #[serde(default)]
    #[serde(alias = "registered_blend_hand_rmse_cm")]
    pub registered_blend_point_rmse_cm: Option<f64>,
    /// Baseline: registered blend (task error, cm).
    #[serde(default)]
    pub registered_blend_task_error_cm: Option<f64>,
    /// Baseline: registered blend (realism).
    #[serde(default)]
    pub registered_blend_realism: Option<f64>,
    /// Baseline: joint-space DMP (realism).
    #[serde(default)]
    pub joint_dmp_realism: Option<f64>,
    /// Latent start of (2).
    pub fit_z0: Vec<f64>,
    /// Latent goal of (2).
    pub fit_g: Vec<f64>,
}

/// Output of [`evaluate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Reconstruction error on the training demonstrations.
    pub e_r: Summary,
    /// Latent-space modulation error (all ordered pairs).
    pub e_m_ls: Summary,
    /// Joint-space modulation error (all ordered pairs).
    pub e_m_js: Summary,
    /// New demonstrations.
    pub new: Vec<NewDemoEvaluation>,
}

/// Mean nMSE against a target, with the training normalisation.
struct Scorer<'a> {
    var: DVector<f64>,
    mask: Vec<bool>,
    target: &'a DMatrix<f64>,
}

impl Scorer<'_> {
    fn score(&self, pred: &DMatrix<f64>) -> Result<f64, PipelineError> {
        let e = nmse_per_dim(pred, self.target, &self.var, Some(&self.mask))?;
        Ok(e.iter().sum::<f64>() / e.len().max(1) as f64)
    }

    /// The same value without allocating, for the optimiser (`INFINITY` on a shape error).
    fn score_fast(&self, pred: &DMatrix<f64>) -> f64 {
        if pred.shape() != self.target.shape() {
            return f64::INFINITY;
        }
        let t = self.target.nrows() as f64;
        let mut s = 0.0;
        let mut n = 0usize;
        for d in 0..self.target.ncols() {
            if !self.mask[d] {
                continue;
            }
            n += 1;
            let mut se = 0.0;
            for i in 0..self.target.nrows() {
                se += (pred[(i, d)] - self.target[(i, d)]).powi(2);
            }
            s += se / t / self.var[d];
        }
        s / n.max(1) as f64
    }
}

/// The best-modulation objective over $(z_0, g)$ or a template offset $o$.
struct ModulationFit<'g, 'm, 's, M> {
    generator: &'g mut Generator<'m, M>,
    scorer: &'s Scorer<'s>,
    /// Template ends for the translation mode.
    ends: Option<(Vec<f64>, Vec<f64>)>,
    q: usize,
    z0: Vec<f64>,
    g: Vec<f64>,
    xp: Vec<f64>,
}

impl<M: LatentModel> ModulationFit<'_, '_, '_, M> {
    fn split(&mut self, x: &[f64]) {
        let q = self.q;
        match &self.ends {
            None => {
                self.z0.copy_from_slice(&x[..q]);
                self.g.copy_from_slice(&x[q..]);
            }
            Some((a, b)) => {
                for k in 0..q {
                    self.z0[k] = a[k] + x[k];
                    self.g[k] = b[k] + x[k];
                }
            }
        }
    }

    fn value(&mut self, x: &[f64]) -> f64 {
        self.split(x);
        match self.generator.generate(&self.z0, &self.g) {
            Ok(y) => self.scorer.score_fast(y),
            Err(_) => f64::INFINITY,
        }
    }
}

impl<M: LatentModel> Objective for ModulationFit<'_, '_, '_, M> {
    fn dim(&self) -> usize {
        if self.ends.is_some() {
            self.q
        } else {
            2 * self.q
        }
    }

    fn value_and_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        let f = self.value(x);
        let mut xp = std::mem::take(&mut self.xp);
        xp.clear();
        xp.extend_from_slice(x);
        for k in 0..x.len() {
            let h = 1e-5 * x[k].abs().max(1.0);
            xp[k] = x[k] + h;
            let fp = self.value(&xp);
            xp[k] = x[k] - h;
            let fm = self.value(&xp);
            xp[k] = x[k];
            grad[k] = (fp - fm) / (2.0 * h);
        }
        self.xp = xp;
        f
    }
}

fn point_rmse_cm(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> Option<f64> {
    if a.len() != b.len() || a.is_empty() {
        return None;
    }
    let s: f64 = a.iter().zip(b).map(|(p, q)| (p - q).norm_squared()).sum();
    Some(100.0 * (s / a.len() as f64).sqrt())
}

/// Project the first and last poses of `y`; returns `(z0, g, method)`.
fn project_endpoints<M: LatentModel>(
    model: &LatentDmpModel<M>,
    y: &DMatrix<f64>,
    opts: &ProjectionOptions,
) -> Result<(Vec<f64>, Vec<f64>, &'static str), PipelineError> {
    let last = y.nrows() - 1;
    let ends = DMatrix::from_fn(2, y.ncols(), |r, c| y[(if r == 0 { 0 } else { last }, c)]);
    let (z, how) = model.project_poses(&ends, opts)?;
    Ok((
        z.row(0).iter().copied().collect(),
        z.row(1).iter().copied().collect(),
        how,
    ))
}

/// Template ends $(\bar z_1, \bar z_T)$ of a model with a sequence template (SS-GPLVM).
fn template_ends<M: LatentModel>(model: &LatentDmpModel<M>) -> Option<(Vec<f64>, Vec<f64>)> {
    let t = model.latent.sequence_template()?;
    let last = t.nrows().checked_sub(1)?;
    Some((
        t.row(0).iter().copied().collect(),
        t.row(last).iter().copied().collect(),
    ))
}

/// Evaluate every candidate, run L-BFGS from the `runs` best ones; best `(value, x)`.
fn best_of<M: LatentModel>(
    obj: &mut ModulationFit<'_, '_, '_, M>,
    candidates: &[Vec<f64>],
    runs: usize,
    iterations: usize,
) -> (f64, Vec<f64>) {
    let opts = OptimOptions {
        max_iterations: iterations,
        f_tolerance: 1e-10,
        ..OptimOptions::default()
    };
    let mut scored: Vec<(f64, &Vec<f64>)> = candidates.iter().map(|c| (obj.value(c), c)).collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = (scored[0].0, scored[0].1.clone());
    for &(f0, s) in scored.iter().take(runs) {
        if !f0.is_finite() {
            continue;
        }
        // A failed run (line search error) leaves the start as it is.
        if let Ok((x, _)) = minimise(Optimiser::Lbfgs, obj, s, &opts) {
            let f = obj.value(&x);
            if f < best.0 {
                best = (f, x);
            }
        }
    }
    best
}

/// Candidate starts of the best-modulation search: every combination of a start from
/// {projection, each demonstration's $z_0$, midpoints of pairs} with a goal from the same
/// set of goals.
fn candidate_starts<M>(model: &LatentDmpModel<M>, z0p: &[f64], gp: &[f64]) -> Vec<Vec<f64>> {
    let mut zs = vec![z0p.to_vec()];
    let mut gs = vec![gp.to_vec()];
    let r = &model.demos;
    for i in 0..r.len() {
        zs.push(r[i].z0.clone());
        gs.push(r[i].g.clone());
        for j in i + 1..r.len() {
            let mid = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| 0.5 * (p + q)).collect();
            zs.push(mid(&r[i].z0, &r[j].z0));
            gs.push(mid(&r[i].g, &r[j].g));
        }
    }
    let mut out = Vec::with_capacity(zs.len() * gs.len());
    for z in &zs {
        for g in &gs {
            out.push([z.clone(), g.clone()].concat());
        }
    }
    out
}

/// Evaluate `model` on its own demonstrations and on `new` ones (see the
/// [module docs](self)).
///
/// # Errors
/// New demonstrations of another pose dimension, failures of projection, DMP or error
/// measures.
///
/// # Example
/// ```
/// use latent_dmp::latent::fit::FitSpec;
/// use latent_dmp::pipeline::{evaluate, EvaluateOptions, LatentDmpModel, ModelMeta};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..3)
///     .map(|s| DMatrix::from_fn(10, 3, |i, j| (1.0 + 0.2 * s as f64) * (i as f64 / 9.0 + j as f64).sin()))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { max_iterations: 20, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let ev = evaluate(&model, None, &EvaluateOptions::default()).unwrap();
/// assert!(ev.e_m_js.mean.is_finite() && ev.new.is_empty());
/// ```
pub fn evaluate<M: LatentModel>(
    model: &LatentDmpModel<M>,
    new: Option<&Demonstrations>,
    opts: &EvaluateOptions,
) -> Result<Evaluation, PipelineError> {
    let var = DVector::from_vec(model.data_variance.clone());
    let mask = varying_dims(&var);
    let own = modulation_errors(
        &model.latent,
        &model.training,
        &model.provenance.dmp,
        &var,
        &mask,
        None,
    )?;
    let summary = |v: &[f64]| Summary::of(v).map_err(PipelineError::from);
    let mut out = Evaluation {
        e_r: summary(&own.e_r)?,
        e_m_ls: summary(&own.e_m_ls)?,
        e_m_js: summary(&own.e_m_js)?,
        new: Vec::new(),
    };
    let Some(new) = new else {
        return Ok(out);
    };
    if new.seqs.dim() != model.data_dim() {
        return Err(PipelineError::Shape {
            what: "pose dimension of the new demonstrations (the model's)".into(),
            expected: model.data_dim(),
            found: new.seqs.dim(),
        });
    }
    if let Some(v) = &new.task_values {
        super::demos::check_task_values(v, new.seqs.n_seq())?;
    }
    let ctx = NewDemoContext {
        model,
        opts,
        var,
        mask,
        joint_dmp: modulation::learn(&model.provenance.dmp, &model.training.sequence(0))?,
        point: TaskPointPaths::of(model),
        ends: template_ends(model),
    };
    for (s, meta) in new.demos.iter().enumerate() {
        let given = new.task_values.as_ref().and_then(|v| v.get(s).cloned());
        out.new
            .push(ctx.evaluate_one(meta, &new.seqs.sequence(s), given)?);
    }
    Ok(out)
}

/// Paths of the model's task point ([`TaskFunction::point`]), when its task function is
/// about a point its body has (task-point RMS).
struct TaskPointPaths<'a> {
    body: &'a super::Body,
    /// The task function about the point, which measures a new demonstration's task value.
    function: Option<TaskFunction>,
    point: Option<BonePoint>,
}

impl<'a> TaskPointPaths<'a> {
    fn of<M>(model: &'a LatentDmpModel<M>) -> Self {
        let function =
            super::task::point_function(model.task.as_ref().and_then(|t| t.function), &model.body);
        Self {
            body: &model.body,
            function,
            point: function.and_then(TaskFunction::point),
        }
    }

    /// The task point's path of `y` (`None` without the point).
    fn path(&self, y: &DMatrix<f64>) -> Result<Option<Vec<Vector3<f64>>>, PipelineError> {
        match self.point {
            Some(p) => Ok(Some(self.body.point_path(y, p)?)),
            None => Ok(None),
        }
    }

    /// Task-point RMS (cm) of `y` against the real path `real`.
    fn rmse(
        &self,
        y: &DMatrix<f64>,
        real: &Option<Vec<Vector3<f64>>>,
    ) -> Result<Option<f64>, PipelineError> {
        Ok(match (self.path(y)?, real) {
            (Some(a), Some(b)) => point_rmse_cm(&a, b),
            _ => None,
        })
    }
}

/// What every new demonstration is evaluated with.
struct NewDemoContext<'a, M> {
    model: &'a LatentDmpModel<M>,
    opts: &'a EvaluateOptions,
    var: DVector<f64>,
    mask: Vec<bool>,
    /// The joint-space DMP baseline, learned on the first training demonstration.
    joint_dmp: Dmp,
    point: TaskPointPaths<'a>,
    /// Template ends of a model with a sequence template (SS-GPLVM).
    ends: Option<(Vec<f64>, Vec<f64>)>,
}

/// The best modulation (2) and the best template translation (2') of one new
/// demonstration.
struct BestModulation {
    e_translation: Option<f64>,
    z0: Vec<f64>,
    g: Vec<f64>,
}

/// The task request (3) at one new demonstration's task value.
#[derive(Default)]
struct TaskRequest {
    value: Option<TaskValue>,
    e_task: Option<f64>,
    point_rmse: Option<f64>,
    extrapolated: bool,
}

impl<M: LatentModel> NewDemoContext<'_, M> {
    fn evaluate_one(
        &self,
        meta: &super::demos::DemoMeta,
        y: &DMatrix<f64>,
        given: Option<TaskValue>,
    ) -> Result<NewDemoEvaluation, PipelineError> {
        let model = self.model;
        let t = y.nrows();
        let scorer = Scorer {
            var: self.var.clone(),
            mask: self.mask.clone(),
            target: y,
        };
        let real_point = self.point.path(y)?;
        let mut generator = Generator::new(model, t)?;

        // (1) endpoint projection
        let (z0p, gp, how) = project_endpoints(model, y, &self.opts.projection)?;
        let y1 = generator.generate(&z0p, &gp)?.clone();
        let e_m_js = scorer.score(&y1)?;
        let point_rmse = self.point.rmse(&y1, &real_point)?;

        // (2) best modulation, and the template translation for the SS-GPLVM
        let best = self.best_modulation(&mut generator, &scorer, &z0p, &gp);
        let y2 = generator.generate(&best.z0, &best.g)?.clone();
        let e_fit_js = scorer.score(&y2)?;
        let fit_point = self.point.rmse(&y2, &real_point)?;

        // (3) task parameter, the model's default task request; baselines from the task
        let task = self.task_request(y, given, &scorer, &real_point)?;
        let task_scores = match task.value.as_ref().and_then(TaskValue::scalar) {
            Some(h) => self.task_baselines(y, h)?,
            None => None,
        };
        let pick = |f: fn(&Baselines<Score>) -> f64| task_scores.as_ref().map(|(_, b)| f(b));

        // baselines
        let copy = self.copy_nearest(&scorer, t)?;
        let copy_point = self.point.rmse(&copy.2, &real_point)?;
        let (first, last) = modulation::endpoints(y);
        let yj = modulation::generate(&self.joint_dmp, &first, &last, t)?;
        let joint_dmp_js = scorer.score(&yj)?;
        let joint_point = self.point.rmse(&yj, &real_point)?;
        let joint_realism = match (&task_scores, self.point.point) {
            (Some(_), Some(point)) => Some(
                Judge::new(&model.body, point, model.training.y(), y.clone())?
                    .score(&yj)?
                    .realism,
            ),
            _ => None,
        };

        Ok(NewDemoEvaluation {
            source: meta.source.clone(),
            segment: meta.segment.map(|w| format!("{}:{}", w.start, w.end)),
            label: meta.label.clone(),
            frames: t,
            projection: how.to_string(),
            e_m_js,
            e_fit_js,
            e_fit_translation_js: best.e_translation,
            e_task_js: task.e_task,
            copy_nearest_js: copy.0,
            copy_nearest: model.demos[copy.1].meta.label.clone(),
            joint_dmp_js,
            task_value: task.value,
            task_extrapolated: task.extrapolated,
            point_rmse_cm: point_rmse,
            fit_point_rmse_cm: fit_point,
            task_point_rmse_cm: task.point_rmse,
            copy_nearest_point_rmse_cm: copy_point,
            joint_dmp_point_rmse_cm: joint_point,
            task_peak_error_cm: task_scores.as_ref().map(|(s, _)| s.task_error_cm),
            task_realism: task_scores.as_ref().map(|(s, _)| s.realism),
            mean_demo_js: pick(|b| b.mean_demo.js),
            mean_demo_point_rmse_cm: pick(|b| b.mean_demo.point_rmse_cm),
            mean_demo_realism: pick(|b| b.mean_demo.realism),
            nearest_task_copy_js: pick(|b| b.nearest_task_copy.js),
            nearest_task_copy_point_rmse_cm: pick(|b| b.nearest_task_copy.point_rmse_cm),
            nearest_task_copy_realism: pick(|b| b.nearest_task_copy.realism),
            blend_js: pick(|b| b.blend.js),
            blend_point_rmse_cm: pick(|b| b.blend.point_rmse_cm),
            blend_realism: pick(|b| b.blend.realism),
            calibrated_blend_js: pick(|b| b.calibrated_blend.js),
            calibrated_blend_point_rmse_cm: pick(|b| b.calibrated_blend.point_rmse_cm),
            calibrated_blend_task_error_cm: pick(|b| b.calibrated_blend.task_error_cm),
            calibrated_blend_realism: pick(|b| b.calibrated_blend.realism),
            registered_blend_js: pick(|b| b.registered_blend.js),
            registered_blend_point_rmse_cm: pick(|b| b.registered_blend.point_rmse_cm),
            registered_blend_task_error_cm: pick(|b| b.registered_blend.task_error_cm),
            registered_blend_realism: pick(|b| b.registered_blend.realism),
            joint_dmp_realism: joint_realism,
            fit_z0: best.z0,
            fit_g: best.g,
        })
    }

    /// (2) $z_0, g$ of the lowest nMSE from the candidate starts (and, for a model with a
    /// template, the best template translation among them).
    fn best_modulation(
        &self,
        generator: &mut Generator<'_, M>,
        scorer: &Scorer<'_>,
        z0p: &[f64],
        gp: &[f64],
    ) -> BestModulation {
        let q = self.model.latent_dim();
        let (runs, iterations) = (
            self.opts.modulation_runs,
            self.opts.modulation_max_iterations,
        );
        let mut starts = candidate_starts(self.model, z0p, gp);
        let mut e_translation = None;
        if let Some((a, b)) = &self.ends {
            let offset: Vec<f64> = (0..q)
                .map(|k| 0.5 * ((z0p[k] - a[k]) + (gp[k] - b[k])))
                .collect();
            let mut obj = ModulationFit {
                generator: &mut *generator,
                scorer,
                ends: Some((a.clone(), b.clone())),
                q,
                z0: vec![0.0; q],
                g: vec![0.0; q],
                xp: Vec::new(),
            };
            let (f, o) = best_of(&mut obj, &[offset, vec![0.0; q]], 2, iterations);
            if f.is_finite() {
                e_translation = Some(f);
                starts.push(
                    (0..2 * q)
                        .map(|k| {
                            if k < q {
                                a[k] + o[k]
                            } else {
                                b[k - q] + o[k - q]
                            }
                        })
                        .collect(),
                );
            }
        }
        let mut obj = ModulationFit {
            generator,
            scorer,
            ends: None,
            q,
            z0: vec![0.0; q],
            g: vec![0.0; q],
            xp: Vec::new(),
        };
        let (_, x) = best_of(&mut obj, &starts, runs, iterations);
        BestModulation {
            e_translation,
            z0: x[..q].to_vec(),
            g: x[q..].to_vec(),
        }
    }

    /// (3) The model's task request at the demonstration's task value: the given one, else
    /// the value measured by the task function about the task point.
    fn task_request(
        &self,
        y: &DMatrix<f64>,
        given: Option<TaskValue>,
        scorer: &Scorer<'_>,
        real_point: &Option<Vec<Vector3<f64>>>,
    ) -> Result<TaskRequest, PipelineError> {
        let model = self.model;
        let Some(reg) = &model.task else {
            return Ok(TaskRequest::default());
        };
        let h = match (given, self.point.function) {
            (Some(h), _) => h,
            (None, Some(f)) => f.evaluate(&model.body, y)?,
            (None, None) => return Ok(TaskRequest::default()),
        };
        let y3 = model
            .generate_nearest(&Request::task(h.clone()).extrapolating(), y.nrows())?
            .joints;
        Ok(TaskRequest {
            extrapolated: reg.outside(h.as_slice()),
            value: Some(h),
            e_task: Some(scorer.score(&y3)?),
            point_rmse: self.point.rmse(&y3, real_point)?,
        })
    }

    /// The scores of the task request and of the baselines at the scalar task value `h`
    /// ([`super::baselines`]), for a model with a task map and a body with the task point.
    fn task_baselines(
        &self,
        y: &DMatrix<f64>,
        h: f64,
    ) -> Result<Option<(Score, Baselines<Score>)>, PipelineError> {
        let model = self.model;
        let (Some(_), Some(point)) = (&model.task, self.point.point) else {
            return Ok(None);
        };
        let t = y.nrows();
        let training: Vec<DMatrix<f64>> = (0..model.training.n_seq())
            .map(|k| {
                let yk = model.training.sequence(k);
                if yk.nrows() == t {
                    Ok(yk)
                } else {
                    resample(&yk, t)
                }
            })
            .collect::<Result<_, _>>()?;
        let training = Sequences::new(&training)?;
        let values: Vec<f64> = model.demos.iter().filter_map(|r| r.task_scalar()).collect();
        let judge = Judge::new(&model.body, point, model.training.y(), y.clone())?;
        let moves = baseline_movements(&training, &values, &judge, &model.provenance.dmp)?;
        let scored = moves.try_map(|m| judge.score(m))?;
        let y3 = model
            .generate_nearest(&Request::task(h).extrapolating(), t)?
            .joints;
        Ok(Some((judge.score(&y3)?, scored)))
    }

    /// The training demonstration (resampled to `t` poses) of lowest nMSE: `(nMSE, index,
    /// poses)`.
    fn copy_nearest(
        &self,
        scorer: &Scorer<'_>,
        t: usize,
    ) -> Result<(f64, usize, DMatrix<f64>), PipelineError> {
        let training = &self.model.training;
        let mut copy = (f64::INFINITY, 0usize, DMatrix::zeros(0, 0));
        for k in 0..training.n_seq() {
            let yk = training.sequence(k);
            let yk = if yk.nrows() == t {
                yk
            } else {
                resample(&yk, t)?
            };
            let e = scorer.score(&yk)?;
            if e < copy.0 {
                copy = (e, k, yk);
            }
        }
        Ok(copy)
    }
}
