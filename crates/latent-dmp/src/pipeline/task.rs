//! Task-parameter regression: from a measured task parameter $h$ (for punches, the peak
//! wrist height above the shoulder in metres) to the DMP's latent start, goal and duration.
//!
//! **Piecewise-linear interpolation** along the demonstrations sorted by $h$: with knots
//! $h_1 < \dots < h_K$ and their latent $(z_0^{(k)}, g^{(k)}, T^{(k)})$, a value
//! $h \in [h_k, h_{k+1}]$ gives
//!
//! $$\lambda = \frac{h - h_k}{h_{k+1} - h_k}, \qquad
//!   z_0(h) = (1-\lambda) z_0^{(k)} + \lambda z_0^{(k+1)}$$
//!
//! and likewise $g(h)$, $T(h)$. Outside $[h_1, h_K]$ the end segments are extended linearly,
//! only when extrapolation is asked for. Demonstrations with equal $h$ (within $10^{-9}$) are
//! merged into one knot (their mean).
//!
//! Why this regression: with the paper's three demonstrations it is exactly the paper's
//! interpolation of $z_0, g$ between two neighbouring demonstrations, with $\lambda$ read off
//! the task parameter; it reproduces every demonstration at its own $h$ (a least-squares line
//! through three points would not), and it needs no parameter. Its limitation is the paper's
//! own finding: the latent space need not be linear in the task parameter, so an intermediate
//! $h$ gives an intermediate, not an exact, punch height.
//!
//! **Calibration** ([`TaskMode::Calibrated`]): the map above does not check the task value
//! of the movement it produces (a DMP learned on one demonstration, modulated to
//! interpolated endpoints, need not peak at the interpolated height). Generation takes
//! microseconds, so the map is inverted numerically on generated movements: with
//! $m(s)$ the measured task value of the movement generated from $z_0(s), g(s)$, the
//! request $h$ is served by the root $s^*$ of $m(s) = h$ nearest $s = h$ ([`solve_nearest`]:
//! a scan of $s$ over the range widened by its width on each side, then bisection on the sign
//! change nearest $h$; without a sign change the scanned $s$ of the smallest $|m(s) - h|$).
//! The duration follows $T(s^*)$.
//!
//! **Translation line** ([`TaskMap::TranslationLine`], beyond the paper; for demonstrations
//! of one length): every latent sequence as the mean latent trajectory $\bar Z$ (the
//! "template") plus a translation $b_s = \frac1T\sum_i (z_{s,i} - \bar z_i)$, and $b_s$
//! regressed on $h_s$ by least squares, $b(h) = \alpha + \beta h$; a request $h$ is served by
//! $z_0(h) = \bar z_1 + b(h)$, $g(h) = \bar z_T + b(h)$ (the duration as above). It suits
//! the SS-GPLVM, whose sequences are translated templates; calibration works on it as on
//! the piecewise-linear map.
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §IV-B and Fig. 9(b) (interpolated punches are denser towards one end).

use super::PipelineError;
use serde::{Deserialize, Serialize};

/// One knot of the regression.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskKnot {
    /// Task parameter value.
    pub value: f64,
    /// Latent start.
    pub z0: Vec<f64>,
    /// Latent goal.
    pub g: Vec<f64>,
    /// Duration, seconds.
    pub duration: f64,
}

/// How a task value becomes the DMP's start and goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TaskMode {
    /// $z_0(h), g(h)$ read off the piecewise-linear map (the paper's interpolation with
    /// $\lambda$ from the task value); what model files without the field were fitted with.
    #[default]
    Interpolated,
    /// The map's parameter solved so that the generated movement's measured task value
    /// equals the request (see the [module docs](self)).
    Calibrated,
}

impl TaskMode {
    /// What new fits use.
    pub const DEFAULT: TaskMode = TaskMode::Calibrated;
}

/// Which map from task value to latent start and goal a [`TaskRegression`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TaskMap {
    /// Piecewise-linear interpolation between the demonstrations (the paper's).
    #[default]
    PiecewiseLinear,
    /// Mean latent trajectory plus a translation linear in the task value.
    TranslationLine,
}

/// The translation line of [`TaskMap::TranslationLine`]: $z_0(h) = $ `start` $+ \alpha +
/// \beta h$, $g(h) = $ `goal` $+ \alpha + \beta h$.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TranslationLine {
    /// First point of the mean latent trajectory $\bar z_1$.
    pub start: Vec<f64>,
    /// Last point of the mean latent trajectory $\bar z_T$.
    pub goal: Vec<f64>,
    /// Intercept $\alpha$ of the translation.
    pub intercept: Vec<f64>,
    /// Slope $\beta$ of the translation per unit task value.
    pub slope: Vec<f64>,
}

impl TranslationLine {
    /// Least-squares line of the translations `b` (one row per sequence) on the task values
    /// `h`; `None` with fewer than two distinct values.
    pub fn fit(start: Vec<f64>, goal: Vec<f64>, b: &[Vec<f64>], h: &[f64]) -> Option<Self> {
        let n = h.len() as f64;
        let hm = h.iter().sum::<f64>() / n;
        let shh: f64 = h.iter().map(|v| (v - hm).powi(2)).sum();
        if h.len() < 2 || shh <= 1e-18 || b.len() != h.len() {
            return None;
        }
        let q = start.len();
        let mut intercept = vec![0.0; q];
        let mut slope = vec![0.0; q];
        for j in 0..q {
            let bm = b.iter().map(|r| r[j]).sum::<f64>() / n;
            let shb: f64 = b.iter().zip(h).map(|(r, v)| (v - hm) * (r[j] - bm)).sum();
            slope[j] = shb / shh;
            intercept[j] = bm - slope[j] * hm;
        }
        Some(Self {
            start,
            goal,
            intercept,
            slope,
        })
    }

    /// $z_0(h)$ and $g(h)$.
    pub fn at(&self, h: f64) -> (Vec<f64>, Vec<f64>) {
        let b: Vec<f64> = self
            .intercept
            .iter()
            .zip(&self.slope)
            .map(|(a, s)| a + s * h)
            .collect();
        let add = |p: &[f64]| p.iter().zip(&b).map(|(x, y)| x + y).collect();
        (add(&self.start), add(&self.goal))
    }
}

/// Piecewise-linear task-parameter regression (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskRegression {
    /// What the parameter is (e.g. "peak wrist height above the shoulder (m)").
    pub parameter: String,
    /// Knots sorted by value (at least two).
    pub knots: Vec<TaskKnot>,
    /// How requests are served.
    #[serde(default)]
    pub mode: TaskMode,
    /// The translation line replacing the interpolation of start and goal
    /// ([`TaskMap::TranslationLine`]); `None` (files without the field) interpolates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<TranslationLine>,
}

/// The root of `f(s) = 0` on `[lo, hi]` nearest `nominal`: `f` on `scan + 1` evenly spaced
/// points, then bisection (to `1e-10` of the interval) on the sign change nearest
/// `nominal`; without a sign change the scanned point of the smallest `|f|`. Returns
/// `(s, |f(s)|)`.
///
/// ```
/// use latent_dmp::pipeline::task::solve_nearest;
/// // roots at ±1: the one nearest 0.8
/// let (s, e) = solve_nearest(&mut |s: f64| Ok::<_, ()>(s * s - 1.0), -2.0, 2.0, 40, 0.8).unwrap();
/// assert!((s - 1.0).abs() < 1e-8 && e < 1e-8);
/// ```
pub fn solve_nearest<E>(
    f: &mut dyn FnMut(f64) -> Result<f64, E>,
    lo: f64,
    hi: f64,
    scan: usize,
    nominal: f64,
) -> Result<(f64, f64), E> {
    let scan = scan.max(1);
    let grid: Vec<f64> = (0..=scan)
        .map(|i| lo + (hi - lo) * i as f64 / scan as f64)
        .collect();
    let mut vals = Vec::with_capacity(grid.len());
    for &s in &grid {
        vals.push(f(s)?);
    }
    // the scanned zero nearest `nominal`, and the sign change nearest it
    let zero = (0..grid.len())
        .filter(|&i| vals[i] == 0.0)
        .min_by(|&i, &j| {
            (grid[i] - nominal)
                .abs()
                .total_cmp(&(grid[j] - nominal).abs())
        });
    let mut best: Option<(f64, usize)> = None;
    for i in 0..grid.len() {
        if vals[i] == 0.0 {
            continue;
        }
        if i + 1 < grid.len()
            && vals[i + 1] != 0.0
            && vals[i].is_finite()
            && vals[i + 1].is_finite()
            && vals[i].signum() != vals[i + 1].signum()
        {
            let d = (0.5 * (grid[i] + grid[i + 1]) - nominal).abs();
            if best.is_none_or(|b| d < b.0) {
                best = Some((d, i));
            }
        }
    }
    if let Some(z) = zero
        && best.is_none_or(|b| (grid[z] - nominal).abs() <= b.0)
    {
        return Ok((grid[z], 0.0));
    }
    let Some((_, i)) = best else {
        let i = (0..grid.len())
            .filter(|&i| vals[i].is_finite())
            .min_by(|&i, &j| vals[i].abs().total_cmp(&vals[j].abs()))
            .unwrap_or(0);
        return Ok((grid[i], vals[i].abs()));
    };
    let (mut a, mut b, mut fa) = (grid[i], grid[i + 1], vals[i]);
    let tol = 1e-10 * (hi - lo).abs().max(1e-300);
    let mut best = if vals[i].abs() < vals[i + 1].abs() {
        (a, vals[i].abs())
    } else {
        (b, vals[i + 1].abs())
    };
    while (b - a).abs() > tol {
        let m = 0.5 * (a + b);
        let fm = f(m)?;
        if fm.abs() < best.1 {
            best = (m, fm.abs());
        }
        if fm == 0.0 || !fm.is_finite() {
            break;
        }
        if fm.signum() == fa.signum() {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    Ok(best)
}

/// Output of [`TaskRegression::predict`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskPrediction {
    /// Latent start.
    pub z0: Vec<f64>,
    /// Latent goal.
    pub g: Vec<f64>,
    /// Duration, seconds.
    pub duration: f64,
    /// Whether the value lay outside the demonstrated range.
    pub extrapolated: bool,
}

impl TaskRegression {
    /// Build from unsorted knots; `None` with fewer than two distinct values.
    ///
    /// ```
    /// use latent_dmp::pipeline::{TaskKnot, TaskRegression};
    /// let k = |v: f64, z: f64| TaskKnot { value: v, z0: vec![z], g: vec![2.0 * z], duration: 1.0 };
    /// let r = TaskRegression::new("h", vec![k(0.3, 3.0), k(0.1, 1.0), k(0.2, 1.5)]).unwrap();
    /// let p = r.predict(0.25, false).unwrap();
    /// assert!((p.z0[0] - 2.25).abs() < 1e-12 && (p.g[0] - 4.5).abs() < 1e-12);
    /// assert!(r.predict(0.5, false).is_err());
    /// assert!((r.predict(0.4, true).unwrap().z0[0] - 4.5).abs() < 1e-12);
    /// ```
    pub fn new(parameter: impl Into<String>, mut knots: Vec<TaskKnot>) -> Option<Self> {
        knots.retain(|k| k.value.is_finite());
        knots.sort_by(|a, b| a.value.total_cmp(&b.value));
        let mut merged: Vec<(TaskKnot, usize)> = Vec::new();
        for k in knots {
            match merged.last_mut() {
                Some((m, c)) if (k.value - m.value).abs() <= 1e-9 => {
                    let n = *c as f64;
                    let blend = |a: &mut Vec<f64>, b: &[f64]| {
                        for (x, y) in a.iter_mut().zip(b) {
                            *x = (*x * n + y) / (n + 1.0);
                        }
                    };
                    blend(&mut m.z0, &k.z0);
                    blend(&mut m.g, &k.g);
                    m.duration = (m.duration * n + k.duration) / (n + 1.0);
                    *c += 1;
                }
                _ => merged.push((k, 1)),
            }
        }
        (merged.len() >= 2).then(|| Self {
            parameter: parameter.into(),
            knots: merged.into_iter().map(|(k, _)| k).collect(),
            mode: TaskMode::default(),
            line: None,
        })
    }

    /// The map in use.
    pub fn map(&self) -> TaskMap {
        if self.line.is_some() {
            TaskMap::TranslationLine
        } else {
            TaskMap::PiecewiseLinear
        }
    }

    /// Smallest and largest demonstrated value.
    pub fn range(&self) -> (f64, f64) {
        (self.knots[0].value, self.knots[self.knots.len() - 1].value)
    }

    /// $z_0(h)$, $g(h)$, $T(h)$; outside the demonstrated range an error unless
    /// `extrapolate`.
    pub fn predict(&self, value: f64, extrapolate: bool) -> Result<TaskPrediction, PipelineError> {
        if !value.is_finite() {
            return Err(PipelineError::invalid(
                "task value",
                value,
                "a finite number",
            ));
        }
        let (min, max) = self.range();
        let outside = value < min || value > max;
        if outside && !extrapolate {
            return Err(PipelineError::TaskOutOfRange { value, min, max });
        }
        let k = self.knots.len();
        let seg = self
            .knots
            .windows(2)
            .position(|w| value <= w[1].value)
            .unwrap_or(k - 2);
        let (a, b) = (&self.knots[seg], &self.knots[seg + 1]);
        let lambda = (value - a.value) / (b.value - a.value);
        let lerp = |x: &[f64], y: &[f64]| -> Vec<f64> {
            x.iter()
                .zip(y)
                .map(|(p, q)| (1.0 - lambda) * p + lambda * q)
                .collect()
        };
        let (z0, g) = match &self.line {
            Some(l) => l.at(value),
            None => (lerp(&a.z0, &b.z0), lerp(&a.g, &b.g)),
        };
        Ok(TaskPrediction {
            z0,
            g,
            duration: ((1.0 - lambda) * a.duration + lambda * b.duration)
                .max(1e-3 * a.duration.min(b.duration)),
            extrapolated: outside,
        })
    }
}
