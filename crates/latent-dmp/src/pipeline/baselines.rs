//! Movements a user can make from demonstrations without a latent model, and how a
//! movement is judged against a real one.
//!
//! # Measures
//! With $Y$ the real movement, $\hat Y$ another one ($T \times D$, normalised time), $v_t$,
//! $\hat v_t$ their task points relative to the point's origin (metres, a [`BonePoint`],
//! [`Body::point_path`]; the point of the task function, [`TaskFunction::point`](super::TaskFunction::point)):
//!
//! * **task error** $|h(\hat Y) - h|$ in cm, $h(\cdot) = \max_t v_{t,y}$ (the requested task
//!   value: the real movement's);
//! * **nMSE** in joint space, normalised by the training movements' per-channel variance,
//!   constant channels excluded ([`crate::eval`]);
//! * **task-point RMS** $\sqrt{\frac1T\sum_t\lVert\hat v_t - v_t\rVert^2}$ in cm;
//! * **realism**: an average of misaligned movements is slower and shorter than any real
//!   one, so it cannot score well here. With the path length $L = \sum_t \lVert v_{t+1} -
//!   v_t\rVert$ (cm) and the peak speed in normalised time $S = (T-1)\max_t\lVert v_{t+1} -
//!   v_t\rVert$ (cm per movement duration; free of the duration, which is not compared),
//!   $$\text{realism} = \sqrt{\frac{\hat L}{L}\cdot\frac{\hat S}{S}},$$
//!   1 for a movement as long and as fast as the real one, below 1 for blurred ones. $L$ and
//!   $S$ are reported too, to set them against the range of real movements' own values.
//!
//! # Baselines (no latent model) and references
//! From training movements of one length $T$ with task values $h_k$ ([`baseline_movements`]):
//!
//! * `nearest_task_copy`: the training movement nearest in task value, copied;
//! * `blend`: $(1-\lambda) Y_a + \lambda Y_b$ of the two training movements bracketing $h$
//!   (the end pair outside the range, [`bracket`]), time-normalised, with
//!   $\lambda = (h - h_a)/(h_b - h_a)$ clamped to $[0, 1]$ (outside the range: the end
//!   movement; extrapolating from two close task values would multiply their difference
//!   several times over);
//! * `calibrated_blend`: the same pair with $\lambda$ solved so that $h$ of the blend equals
//!   the request ([`calibrate_blend`]: scan of $\lambda \in [-1, 2]$, bisection on the
//!   crossing nearest the task-value $\lambda$, [`solve_nearest`]; the same search as
//!   [`TaskMode::Calibrated`](super::TaskMode::Calibrated));
//! * `registered_blend`: the strongest of these, a kernel-weighted average of **all**
//!   training movements after landmark registration in time ([`registered_blend`],
//!   [`super::registration`], landmark: full extension, the peak of $\lVert v_t\rVert$), with
//!   Gaussian weights $w_k \propto \exp(-\tfrac12 (h_k - c)^2/\ell^2)$, bandwidth $\ell =
//!   \kappa\,\mathrm{sd}(h_k)$ ([`REGISTERED_BLEND_BANDWIDTH`]) and the centre $c$ calibrated
//!   so that the average's task value equals the request (the same search as the calibrated
//!   blend, over $c$ from three task ranges below the lowest to three above the highest task
//!   value: far enough for the weights to fall on one end movement).
//!   The average keeps the timing of the mean landmark, not of any one movement;
//! * `joint_dmp`: a DMP in joint space learned on the nearest training movement, started at
//!   the blended first pose and ending at the blended last pose (the clamped λ);
//! * references, not competitors: `mean_demo` (the mean of the training movements, blind to
//!   the task: how much of the variation the task value can explain at all) and `best_demo`
//!   (the training movement of lowest nMSE, chosen by looking at the answer).
//!
//! # What pointwise error can say: the real-movement reference
//! For a movement $X$ judged against real movements $Y_k$ ($k = 1 \dots K$) of one condition,
//! with $\bar Y$ their mean and any squared error that is a weighted sum over entries (the
//! nMSE is one: the weights are $1/(T D' \operatorname{Var}_d)$), the cross term vanishes and
//! $$\frac1K\sum_k \lVert X - Y_k\rVert^2 = \lVert X - \bar Y\rVert^2 +
//! \underbrace{\frac1K\sum_k \lVert Y_k - \bar Y\rVert^2}_{\text{spread}}.$$
//! So the mean of movements, and any blend of them, wins pointwise error by construction,
//! and a *realistic* movement (one that could have been recorded) cannot beat it. The fair
//! reference for a generator is therefore a real movement of that condition: the nearest
//! task copy, and the mean over **all** real training movements of their scores against the
//! held-out one ([`RealReference::real_mean`], [`real_reference`]). Taking $X$ as the held-out
//! movement, the identity reads $\text{real\_mean.js} = \text{mean\_demo.js} +
//! \text{spread\_js}$ ([`RealReference::spread_js`]), exactly, fold by fold.
//!
//! # References
//! * S. Balasubramanian et al., "A robust and sensitive metric for quantifying movement
//!   smoothness", IEEE TBME 59(8), 2012 (speed-profile statistics to judge movements).
//!
//! # Example
//! ```
//! use latent_dmp::pipeline::baselines::{blend, bracket};
//! use nalgebra::DMatrix;
//! let (a, b, l) = bracket(&[0.3, 0.1, 0.2], 0.25).unwrap();
//! assert_eq!((a, b), (2, 0));
//! assert!((l - 0.5).abs() < 1e-12);
//! let y = blend(&DMatrix::zeros(2, 1), &DMatrix::from_element(2, 1, 2.0), l);
//! assert_eq!(y[(0, 0)], 1.0);
//! ```

use super::modulation;
use super::registration::{extension_landmarks, register};
use super::task::solve_nearest;
use super::{Body, BonePoint, PipelineError};
use crate::dmp::DmpParams;
use crate::eval::{column_variance, nmse_per_dim, varying_dims};
use crate::sequences::Sequences;
use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

/// Scores of one movement against the real one (see the [module docs](self)).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Joint-space nMSE (training variance).
    pub js: f64,
    /// Task-point path RMS relative to the point's origin, cm (the results file's key is
    /// still the older name).
    #[serde(rename = "hand_rmse_cm", alias = "point_rmse_cm")]
    pub point_rmse_cm: f64,
    /// |task value of the movement − requested|, cm.
    pub task_error_cm: f64,
    /// Realism: geometric mean of the path-length and peak-speed ratios to the real movement.
    pub realism: f64,
    /// Task-point path length, cm.
    pub path_length_cm: f64,
    /// Peak task-point speed in normalised time, cm per movement duration.
    pub peak_speed: f64,
}

/// The realism of real movements against one another ([`realism_among`]): the range a
/// generated movement's realism is set against.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RealismRange {
    /// Lowest realism of one real movement against another.
    pub min: f64,
    /// Highest.
    pub max: f64,
    /// Mean over all ordered pairs.
    pub mean: f64,
    /// Lowest of the means per held-out movement (each movement judged against the others).
    pub held_out_mean_min: f64,
    /// Highest of the means per held-out movement.
    pub held_out_mean_max: f64,
}

/// Realism of every real movement as the prediction of every other, from their task-point path
/// lengths and peak speeds `(L, S)` ([`path_and_speed`]): for the ordered pair $(j, k)$,
/// $\sqrt{(L_j/L_k)(S_j/S_k)}$, the realism [`Judge::score`] gives movement $j$ judged
/// against movement $k$. `None` for fewer than two movements.
///
/// # Example
/// ```
/// use latent_dmp::pipeline::baselines::realism_among;
/// // twice as long, equally fast: realism √2 one way, 1/√2 the other
/// let r = realism_among(&[(1.0, 1.0), (2.0, 1.0)]).unwrap();
/// assert!((r.max - 2f64.sqrt()).abs() < 1e-12 && (r.min - 0.5f64.sqrt()).abs() < 1e-12);
/// ```
pub fn realism_among(path_speed: &[(f64, f64)]) -> Option<RealismRange> {
    if path_speed.len() < 2 {
        return None;
    }
    let mut all = Vec::new();
    let mut means = Vec::new();
    for (k, &(lk, sk)) in path_speed.iter().enumerate() {
        let v: Vec<f64> = path_speed
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != k)
            .map(|(_, &(lj, sj))| ((lj / lk) * (sj / sk)).sqrt())
            .collect();
        means.push(v.iter().sum::<f64>() / v.len() as f64);
        all.extend(v);
    }
    let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some(RealismRange {
        min: lo(&all),
        max: hi(&all),
        mean: all.iter().sum::<f64>() / all.len() as f64,
        held_out_mean_min: lo(&means),
        held_out_mean_max: hi(&means),
    })
}

/// One value per baseline and reference of the [module docs](self): their movements
/// ([`baseline_movements`]), their [`Score`]s, or means of scores. Serialised as one key per
/// baseline (`nearest_task_copy`, `blend`, …), in the order of [`Baselines::NAMES`].
///
/// # Example
/// ```
/// use latent_dmp::pipeline::baselines::Baselines;
/// let b = Baselines::<f64>::default().map(|x| x + 1.0);
/// assert_eq!(b.each().len(), Baselines::<f64>::NAMES.len());
/// assert!(b.each().iter().all(|(_, v)| **v == 1.0));
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(bound(deserialize = "T: Deserialize<'de> + Default"))]
pub struct Baselines<T> {
    /// The training movement nearest in task value, copied.
    pub nearest_task_copy: T,
    /// Blend of the bracketing pair, λ from the task values.
    pub blend: T,
    /// Blend of the bracketing pair, λ calibrated to the task value.
    pub calibrated_blend: T,
    /// Kernel-weighted average of the registered training movements, calibrated
    /// ([`registered_blend`]; absent from files written before it existed).
    #[serde(default)]
    pub registered_blend: T,
    /// Joint-space DMP with blended endpoints.
    pub joint_dmp: T,
    /// Reference: the mean of the training movements.
    pub mean_demo: T,
    /// Reference: the training movement of lowest nMSE (sees the answer).
    pub best_demo: T,
}

impl<T> Baselines<T> {
    /// The baselines' names, as serialised.
    pub const NAMES: [&'static str; 7] = [
        "nearest_task_copy",
        "blend",
        "calibrated_blend",
        "registered_blend",
        "joint_dmp",
        "mean_demo",
        "best_demo",
    ];

    /// `(name, value)` of every baseline, in the order of [`NAMES`](Self::NAMES).
    pub fn each(&self) -> [(&'static str, &T); 7] {
        let n = Self::NAMES;
        [
            (n[0], &self.nearest_task_copy),
            (n[1], &self.blend),
            (n[2], &self.calibrated_blend),
            (n[3], &self.registered_blend),
            (n[4], &self.joint_dmp),
            (n[5], &self.mean_demo),
            (n[6], &self.best_demo),
        ]
    }

    /// Apply a fallible `f` to every baseline, stopping at the first error.
    ///
    /// # Errors
    /// The first error of `f`.
    pub fn try_map<U, E>(&self, mut f: impl FnMut(&T) -> Result<U, E>) -> Result<Baselines<U>, E> {
        Ok(Baselines {
            nearest_task_copy: f(&self.nearest_task_copy)?,
            blend: f(&self.blend)?,
            calibrated_blend: f(&self.calibrated_blend)?,
            registered_blend: f(&self.registered_blend)?,
            joint_dmp: f(&self.joint_dmp)?,
            mean_demo: f(&self.mean_demo)?,
            best_demo: f(&self.best_demo)?,
        })
    }

    /// Apply `f` to every baseline.
    pub fn map<U>(&self, mut f: impl FnMut(&T) -> U) -> Baselines<U> {
        match self.try_map(|v| Ok::<U, std::convert::Infallible>(f(v))) {
            Ok(b) => b,
            Err(never) => match never {},
        }
    }
}

impl Baselines<Score> {
    /// Field-wise means ([`mean_score`]) of the scores of several folds.
    pub fn mean<'a>(v: impl IntoIterator<Item = &'a Baselines<Score>> + Clone) -> Self {
        let m = |f: fn(&Baselines<Score>) -> Score| {
            mean_score(&v.clone().into_iter().map(f).collect::<Vec<_>>())
        };
        Self {
            nearest_task_copy: m(|b| b.nearest_task_copy),
            blend: m(|b| b.blend),
            calibrated_blend: m(|b| b.calibrated_blend),
            registered_blend: m(|b| b.registered_blend),
            joint_dmp: m(|b| b.joint_dmp),
            mean_demo: m(|b| b.mean_demo),
            best_demo: m(|b| b.best_demo),
        }
    }
}

/// The real-movement reference of one held-out movement (see the
/// [module docs](self#what-pointwise-error-can-say-the-real-movement-reference)).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RealReference {
    /// Field-wise mean of the scores of every training movement, each judged against the
    /// real one as a generated movement would be: what a realistic movement scores on
    /// average.
    pub real_mean: Score,
    /// Spread of the training movements about their mean in the judge's nMSE,
    /// $\frac1K\sum_k \mathrm{nMSE}(Y_k, \bar Y)$: `real_mean.js` minus the mean
    /// movement's nMSE.
    pub spread_js: f64,
}

/// The [`RealReference`] of `training` movements (one shape, the real movement's) against
/// the judge's real movement.
///
/// # Errors
/// No movements, movements of another shape, or the measures failing.
///
/// # Example
/// ```
/// use latent_dmp::data::load_punch_set;
/// use latent_dmp::pipeline::baselines::{Judge, real_reference};
/// use latent_dmp::pipeline::{DemoSource, LoadOptions, load_demonstrations};
/// let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"));
/// let set = load_punch_set(dir.join("punches.json")).unwrap();
/// let src = DemoSource::Amc {
///     asf: Some(dir.join(&set.asf)),
///     amc: dir.join(&set.amc),
///     segments: set.training.iter().chain(&set.left_jabs).map(|p| p.window).collect(),
/// };
/// let opts = LoadOptions { frames: Some(33), fps: Some(set.fps), ..LoadOptions::default() };
/// let jabs = load_demonstrations(&src, &opts, None).unwrap();
/// // the first left jab held out, the other six as training movements
/// let train = jabs.select(&[1, 2, 3, 4, 5, 6]).unwrap();
/// let real = jabs.seqs.sequence(0);
/// let point = train.task_point().unwrap();
/// let judge = Judge::new(&train.body, point, train.seqs.y(), real.clone()).unwrap();
/// let moves: Vec<_> = (0..6).map(|k| train.seqs.sequence(k)).collect();
/// let r = real_reference(&moves, &judge).unwrap();
/// // a real punch's mean nMSE = the mean punch's nMSE + the spread
/// let mean = moves.iter().fold(real.clone() * 0.0, |m, y| m + y / 6.0);
/// let identity = judge.nmse(&mean, &real).unwrap() + r.spread_js;
/// assert!((r.real_mean.js - identity).abs() < 1e-12);
/// ```
pub fn real_reference(
    training: &[DMatrix<f64>],
    judge: &Judge<'_>,
) -> Result<RealReference, PipelineError> {
    let shape = judge.real.shape();
    if training.is_empty() {
        return Err(PipelineError::invalid(
            "training movements",
            0,
            "at least one",
        ));
    }
    if training.iter().any(|y| y.shape() != shape) {
        return Err(PipelineError::invalid(
            "training movements",
            "of another shape",
            "the real movement's shape (resample them)",
        ));
    }
    let scores = training
        .iter()
        .map(|y| judge.score(y))
        .collect::<Result<Vec<_>, _>>()?;
    let mean = weighted_average(training, &vec![1.0 / training.len() as f64; training.len()]);
    let mut spread = 0.0;
    for y in training {
        spread += judge.nmse(y, &mean)?;
    }
    Ok(RealReference {
        real_mean: mean_score(&scores),
        spread_js: spread / training.len() as f64,
    })
}

/// Scores movements against one real movement, with a training set's nMSE normalisation.
pub struct Judge<'a> {
    body: &'a Body,
    point: BonePoint,
    var: DVector<f64>,
    mask: Vec<bool>,
    real: DMatrix<f64>,
    real_points: Vec<Vector3<f64>>,
    real_path: f64,
    real_speed: f64,
    /// The requested task value (m).
    pub task_value: f64,
}

/// Path length (cm) and peak speed in normalised time (cm per duration) of task points.
pub fn path_and_speed(v: &[Vector3<f64>]) -> (f64, f64) {
    let steps: Vec<f64> = v.windows(2).map(|w| 100.0 * (w[1] - w[0]).norm()).collect();
    let n = steps.len() as f64;
    (
        steps.iter().sum(),
        n * steps.iter().copied().fold(0.0, f64::max),
    )
}

impl<'a> Judge<'a> {
    /// A judge of movements against `real` (`T × D`), with the training poses `training`
    /// giving the nMSE normalisation.
    pub fn new(
        body: &'a Body,
        point: BonePoint,
        training: &DMatrix<f64>,
        real: DMatrix<f64>,
    ) -> Result<Self, PipelineError> {
        let var = column_variance(training);
        let mask = varying_dims(&var);
        let real_points = body.point_path(&real, point)?;
        let (real_path, real_speed) = path_and_speed(&real_points);
        let task_value = peak_height(&real_points);
        Ok(Self {
            body,
            point,
            var,
            mask,
            real,
            real_points,
            real_path,
            real_speed,
            task_value,
        })
    }

    /// Task points of the real movement.
    pub fn real_points(&self) -> &[Vector3<f64>] {
        &self.real_points
    }

    /// The task point movements are measured on.
    pub fn point(&self) -> BonePoint {
        self.point
    }

    /// Joint-space nMSE of `a` against `b` under this judge's normalisation (the training
    /// variance per channel, constant channels excluded): [`Score::js`] for `b` the real
    /// movement.
    ///
    /// # Errors
    /// Shapes that do not match.
    pub fn nmse(&self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<f64, PipelineError> {
        let e = nmse_per_dim(a, b, &self.var, Some(&self.mask))?;
        Ok(e.iter().sum::<f64>() / e.len().max(1) as f64)
    }

    /// Score a movement (`T × D`).
    pub fn score(&self, y: &DMatrix<f64>) -> Result<Score, PipelineError> {
        let js = self.nmse(y, &self.real)?;
        let v = self.body.point_path(y, self.point)?;
        let sq: f64 = v
            .iter()
            .zip(&self.real_points)
            .map(|(a, b)| (a - b).norm_squared())
            .sum();
        let point_rmse_cm = 100.0 * (sq / v.len().max(1) as f64).sqrt();
        let (path, speed) = path_and_speed(&v);
        Ok(Score {
            js,
            point_rmse_cm,
            task_error_cm: 100.0 * (peak_height(&v) - self.task_value).abs(),
            realism: ((path / self.real_path) * (speed / self.real_speed)).sqrt(),
            path_length_cm: path,
            peak_speed: speed,
        })
    }
}

/// Task value of task points: the peak height $\max_t v_{t,y}$ (m).
pub fn peak_height(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max)
}

/// `(1 − λ) a + λ b`.
pub fn blend(a: &DMatrix<f64>, b: &DMatrix<f64>, lambda: f64) -> DMatrix<f64> {
    a * (1.0 - lambda) + b * lambda
}

/// The pair of training indices bracketing `h` among `values` (the end pair outside the
/// range) and the task-value λ (extrapolated linearly outside): `(a, b, λ)` with
/// `values[a] ≤ values[b]`. Needs at least two distinct values.
pub fn bracket(values: &[f64], h: f64) -> Option<(usize, usize, f64)> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    order.dedup_by(|i, j| (values[*i] - values[*j]).abs() <= 1e-12);
    if order.len() < 2 {
        return None;
    }
    let k = order.len();
    let seg = order
        .windows(2)
        .position(|w| h <= values[w[1]])
        .unwrap_or(k - 2);
    let (a, b) = (order[seg], order[seg + 1]);
    Some((a, b, (h - values[a]) / (values[b] - values[a])))
}

/// λ such that `task(blend(a, b, λ)) = target`: [`solve_nearest`] over λ ∈ [-1, 2] (60
/// steps) from the task-value λ `lambda0`. Returns `(λ, |error|)`.
pub fn calibrate_blend(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    lambda0: f64,
    target: f64,
    task: &dyn Fn(&DMatrix<f64>) -> Result<f64, PipelineError>,
) -> Result<(f64, f64), PipelineError> {
    let mut f = |l: f64| -> Result<f64, PipelineError> { Ok(task(&blend(a, b, l))? - target) };
    solve_nearest(&mut f, -1.0, 2.0, 60, lambda0)
}

/// Relative bandwidth $\kappa$ of [`registered_blend`] ($\ell = \kappa\,\mathrm{sd}(h_k)$).
///
/// Chosen on the leave-one-out means of the ground-truth benchmark over both sets (7 left
/// jabs, 9 right crosses; `ground_truth.registered_blend_sensitivity` of `results.json`):
/// the $\kappa$ of lowest pooled nMSE among those whose mean task error stays ≤ 1 cm on both
/// sets. Wider kernels average more movements (lower nMSE) but can no longer reach the
/// extreme task values; narrower ones tend to the nearest copy.
pub const REGISTERED_BLEND_BANDWIDTH: f64 = 1.5;

/// Normalised Gaussian weights of `values` around `centre` with bandwidth `bandwidth`
/// (uniform for a bandwidth that is not positive and finite); computed with the largest
/// exponent subtracted, so that far centres do not underflow to zero weights.
pub fn kernel_weights(values: &[f64], centre: f64, bandwidth: f64) -> Vec<f64> {
    if !(bandwidth.is_finite() && bandwidth > 0.0) {
        return vec![1.0 / values.len().max(1) as f64; values.len()];
    }
    let e: Vec<f64> = values
        .iter()
        .map(|&h| -0.5 * ((h - centre) / bandwidth).powi(2))
        .collect();
    let top = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = e.iter().map(|x| (x - top).exp()).collect();
    let sum: f64 = w.iter().sum();
    w.into_iter().map(|x| x / sum).collect()
}

/// The registered blend (see the [module docs](self)): `registered` movements (already
/// registered, one length), their task values, the requested `target` and the relative
/// bandwidth `kappa`. Returns the movement and its |task error|.
///
/// # Errors
/// No movements, movements of other lengths, or `task` failing.
pub fn registered_blend(
    registered: &[DMatrix<f64>],
    values: &[f64],
    target: f64,
    kappa: f64,
    task: &dyn Fn(&DMatrix<f64>) -> Result<f64, PipelineError>,
) -> Result<(DMatrix<f64>, f64), PipelineError> {
    let first = registered
        .first()
        .ok_or_else(|| PipelineError::invalid("training movements", 0, "at least one"))?;
    if registered.len() != values.len() || registered.iter().any(|y| y.shape() != first.shape()) {
        return Err(PipelineError::invalid(
            "registered movements",
            "of other shapes or counts",
            "one task value each, all of one shape",
        ));
    }
    let bandwidth = relative_bandwidth(values, kappa);
    calibrate_centre(
        &|c| weighted_average(registered, &kernel_weights(values, c, bandwidth)),
        values,
        target,
        task,
    )
}

/// The kernel width $\kappa\,\mathrm{sd}(h_k)$ of relative bandwidth `kappa` over the task
/// values `values` (population standard deviation), as the registered blend uses it.
///
/// ```
/// use latent_dmp::pipeline::baselines::relative_bandwidth;
/// assert!((relative_bandwidth(&[1.0, 3.0], 1.5) - 1.5).abs() < 1e-12);
/// ```
pub fn relative_bandwidth(values: &[f64], kappa: f64) -> f64 {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = (values.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / n).sqrt();
    kappa * sd
}

/// $\sum_k w_k Y_k$ of movements of one shape (the registered blend's average; a 0 × 0
/// matrix for no movements).
///
/// ```
/// use latent_dmp::pipeline::baselines::weighted_average;
/// use nalgebra::DMatrix;
/// let y = weighted_average(&[DMatrix::zeros(2, 1), DMatrix::from_element(2, 1, 4.0)], &[0.5, 0.5]);
/// assert_eq!(y, DMatrix::from_element(2, 1, 2.0));
/// ```
pub fn weighted_average(ys: &[DMatrix<f64>], w: &[f64]) -> DMatrix<f64> {
    let Some(first) = ys.first() else {
        return DMatrix::zeros(0, 0);
    };
    let mut m = DMatrix::zeros(first.nrows(), first.ncols());
    for (y, wk) in ys.iter().zip(w) {
        m += y * *wk;
    }
    m
}

/// The centre search of the registered blend for any family of movements `make(c)`: `c`
/// solved so that `task(make(c))` equals `target`, over three task ranges of `values` below
/// the lowest to three above the highest ([`solve_nearest`], 120 scan steps). Returns
/// `make(c)` and its |task error|.
///
/// # Errors
/// `task` failing.
///
/// ```
/// use latent_dmp::pipeline::baselines::calibrate_centre;
/// use nalgebra::DMatrix;
/// // a movement whose task value is twice its centre: the request 0.6 needs c = 0.3
/// let (y, err) = calibrate_centre(
///     &|c| DMatrix::from_element(1, 1, 2.0 * c),
///     &[0.0, 1.0],
///     0.6,
///     &|y| Ok(y[(0, 0)]),
/// )
/// .unwrap();
/// assert!(err < 1e-9 && (y[(0, 0)] - 0.6).abs() < 1e-9);
/// ```
pub fn calibrate_centre(
    make: &dyn Fn(f64) -> DMatrix<f64>,
    values: &[f64],
    target: f64,
    task: &dyn Fn(&DMatrix<f64>) -> Result<f64, PipelineError>,
) -> Result<(DMatrix<f64>, f64), PipelineError> {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = (hi - lo).max(f64::EPSILON);
    let mut f = |c: f64| -> Result<f64, PipelineError> { Ok(task(&make(c))? - target) };
    let (c, err) = solve_nearest(&mut f, lo - 3.0 * span, hi + 3.0 * span, 120, target)?;
    Ok((make(c), err))
}

/// Movements of the baselines and references that need no latent model, for one fold (see
/// the [module docs](self)).
pub fn baseline_movements(
    training: &Sequences,
    task_values: &[f64],
    judge: &Judge<'_>,
    dmp: &DmpParams,
) -> Result<Baselines<DMatrix<f64>>, PipelineError> {
    let h = judge.task_value;
    let n = training.n_seq();
    let seq: Vec<DMatrix<f64>> = (0..n).map(|s| training.sequence(s)).collect();
    let t = judge.real.nrows();
    if seq.iter().any(|y| y.nrows() != t) {
        return Err(PipelineError::invalid(
            "training movements",
            "of other lengths",
            "the real movement's length (resample them)",
        ));
    }
    let nearest = (0..n)
        .min_by(|&i, &j| {
            (task_values[i] - h)
                .abs()
                .total_cmp(&(task_values[j] - h).abs())
        })
        .ok_or_else(|| PipelineError::invalid("training movements", 0, "at least one"))?;
    let (a, b, lambda) = bracket(task_values, h).ok_or_else(|| {
        PipelineError::invalid("task values", "fewer than two distinct", "at least two")
    })?;
    let task = |y: &DMatrix<f64>| -> Result<f64, PipelineError> {
        Ok(peak_height(&judge.body.point_path(y, judge.point)?))
    };
    let (lc, _) = calibrate_blend(&seq[a], &seq[b], lambda, h, &task)?;
    let landmarks = extension_landmarks(judge.body, judge.point, &seq)?;
    let (registered, _) = register(&seq, &landmarks)?;
    let (reg, _) = registered_blend(
        &registered,
        task_values,
        h,
        REGISTERED_BLEND_BANDWIDTH,
        &task,
    )?;
    let lambda = lambda.clamp(0.0, 1.0);
    let joint = modulation::learn(dmp, &seq[nearest])?;
    let (a0, ag) = modulation::endpoints(&seq[a]);
    let (b0, bg) = modulation::endpoints(&seq[b]);
    let yj = modulation::generate(
        &joint,
        &modulation::lerp(&a0, &b0, lambda),
        &modulation::lerp(&ag, &bg, lambda),
        t,
    )?;
    let mut mean = DMatrix::zeros(t, training.dim());
    for y in &seq {
        mean += y;
    }
    mean /= n as f64;
    let mut best = (f64::INFINITY, 0usize);
    for (k, y) in seq.iter().enumerate() {
        let s = judge.score(y)?.js;
        if s < best.0 {
            best = (s, k);
        }
    }
    Ok(Baselines {
        nearest_task_copy: seq[nearest].clone(),
        blend: blend(&seq[a], &seq[b], lambda),
        calibrated_blend: blend(&seq[a], &seq[b], lc),
        registered_blend: reg,
        joint_dmp: yj,
        mean_demo: mean,
        best_demo: seq[best.1].clone(),
    })
}

/// Field-wise mean of scores.
pub fn mean_score(v: &[Score]) -> Score {
    let n = v.len().max(1) as f64;
    let m = |f: fn(&Score) -> f64| v.iter().map(f).sum::<f64>() / n;
    Score {
        js: m(|s| s.js),
        point_rmse_cm: m(|s| s.point_rmse_cm),
        task_error_cm: m(|s| s.task_error_cm),
        realism: m(|s| s.realism),
        path_length_cm: m(|s| s.path_length_cm),
        peak_speed: m(|s| s.peak_speed),
    }
}
