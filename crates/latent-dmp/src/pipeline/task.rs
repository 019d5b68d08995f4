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
//! **Vector task parameters** ($h \in \mathbb R^m$, $m \ge 2$, e.g. a target position):
//! the same map generalised as a polyharmonic spline of order one, the linear radial basis
//! function with an affine tail,
//!
//! $$f(h) = \sum_{k=1}^K w_k \lVert h - h_k \rVert + c + A h, \qquad
//!   \sum_k w_k = 0, \quad \sum_k w_k h_k^\top = 0,$$
//!
//! fitted to interpolate every knot's $(z_0^{(k)}, g^{(k)}, T^{(k)})$ exactly: the
//! $(K + m + 1)$-square system $\begin{pmatrix}\Phi & P\\ P^\top & 0\end{pmatrix}
//! \begin{pmatrix}W\\ C\end{pmatrix} = \begin{pmatrix}Y\\ 0\end{pmatrix}$ with
//! $\Phi_{kl} = \lVert h_k - h_l\rVert$ and $P = (\mathbf 1, H)$ is non-singular for
//! distinct knots that are not all in one affine hyperplane (at least $m + 1$ of them;
//! $\lVert\cdot\rVert$ is conditionally negative definite of order one), and is solved once
//! by LU when the map is built. Every component is first divided by the knots' range of
//! that component, so that components in different units (metres, radians) weigh alike in
//! $\lVert\cdot\rVert$. In one dimension this interpolant *is* the piecewise-linear
//! map above inside the demonstrated range (piecewise linear with kinks only at the knots,
//! and interpolating); outside it, the side conditions make both ends follow one line,
//! $c + a h$, the chord through the first and the last knot, where the direct formula
//! extends the end segments. The one-dimensional path keeps the direct formula. A value counts as outside the demonstrated
//! range when any component lies outside the knots' smallest and largest value of that
//! component (the bounding box: a convex-hull test would be stricter). Duplicated knots are
//! merged as in one dimension.
//!
//! **Calibration** ([`TaskMode::Calibrated`]): the map above does not check the task value
//! of the movement it produces (a DMP learned on one demonstration, modulated to
//! interpolated endpoints, need not peak at the interpolated height). Generation takes
//! microseconds, so the map is inverted numerically on generated movements: with
//! $m(s)$ the measured task value of the movement generated from $z_0(s), g(s)$, the
//! request $h$ is served by the root $s^*$ of $m(s) = h$ nearest $s = h$ ([`solve_nearest`]:
//! a scan of $s$ over the range widened by its width on each side, then bisection on the sign
//! change nearest $h$; without a sign change the scanned $s$ of the smallest $|m(s) - h|$).
//! The duration follows $T(s^*)$. With extrapolation the scan also covers $h$ widened by
//! the range's width on each side, so a value beyond the demonstrations is served along the
//! extrapolated map; a value that no scanned movement reaches within 1 cm is refused with the
//! range $[\min_s m(s), \max_s m(s)]$ the movements do reach
//! ([`PipelineError::TaskUnreachable`]), never answered by the nearest movement. Calibration needs a task function that measures a
//! movement: the punch's peak wrist height, or the [`TaskFunction`] the task values were
//! computed with (kept in [`TaskRegression::function`]). For a vector task function the
//! map's input $r$ is solved for $F(r) = m(r) - h = 0$ by Broyden's method, started at
//! $r_0 = h$ with the identity as inverse Jacobian, since the map reproduces every
//! demonstration and so $F(r) \approx r - h$ near them
//! ([`LatentDmpModel::calibrated_task_function`](super::LatentDmpModel::calibrated_task_function));
//! values given by the caller cannot be measured and are interpolated.
//!
//! * C. G. Broyden, "A class of methods for solving nonlinear simultaneous equations",
//!   Math. Comp. 19, 1965 (the inverse update of the "good" method).
//! * J. Duchon, "Splines minimizing rotation-invariant semi-norms in Sobolev spaces", 1977;
//!   H. Wendland, *Scattered Data Approximation*, 2005, §8.5 (conditionally positive
//!   definite functions, solvability of the augmented system).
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
use crate::data::punches::Hand;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A task parameter value: one number, or a vector of them.
///
/// Serialised as a JSON number when it has one component and as a list otherwise, so model
/// files of one-dimensional tasks keep their numbers.
///
/// ```
/// use latent_dmp::pipeline::TaskValue;
/// let h = TaskValue::from(0.3);
/// assert_eq!((h.dim(), h.scalar()), (1, Some(0.3)));
/// assert_eq!(serde_json::to_string(&h).unwrap(), "0.3");
/// let v: TaskValue = serde_json::from_str("[0.1, 0.2]").unwrap();
/// assert_eq!((v.as_slice(), v.scalar()), (&[0.1, 0.2][..], None));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TaskValue(Vec<f64>);

impl TaskValue {
    /// A value of the given components.
    ///
    /// # Errors
    /// No component, or a component that is not finite.
    pub fn new(components: Vec<f64>) -> Result<Self, PipelineError> {
        if components.is_empty() {
            return Err(PipelineError::invalid(
                "task value",
                "no component",
                "at least one number",
            ));
        }
        if let Some(v) = components.iter().find(|v| !v.is_finite()) {
            return Err(PipelineError::invalid("task value", v, "a finite number"));
        }
        Ok(Self(components))
    }

    /// Number of components $m$.
    pub fn dim(&self) -> usize {
        self.0.len()
    }

    /// The components.
    pub fn as_slice(&self) -> &[f64] {
        &self.0
    }

    /// The number of a one-dimensional value.
    pub fn scalar(&self) -> Option<f64> {
        match self.0.as_slice() {
            [v] => Some(*v),
            _ => None,
        }
    }
}

impl From<f64> for TaskValue {
    fn from(v: f64) -> Self {
        Self(vec![v])
    }
}

impl From<Vec<f64>> for TaskValue {
    /// Unchecked; [`TaskValue::new`] checks.
    fn from(v: Vec<f64>) -> Self {
        Self(v)
    }
}

impl std::fmt::Display for TaskValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.scalar() {
            Some(v) => write!(f, "{v}"),
            None => {
                let parts: Vec<String> = self.0.iter().map(f64::to_string).collect();
                write!(f, "({})", parts.join(", "))
            }
        }
    }
}

impl Serialize for TaskValue {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.scalar() {
            Some(v) => s.serialize_f64(v),
            None => self.0.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for TaskValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Repr {
            One(f64),
            Many(Vec<f64>),
        }
        let v = match Repr::deserialize(d)? {
            Repr::One(v) => vec![v],
            Repr::Many(v) => v,
        };
        if v.is_empty() {
            return Err(serde::de::Error::custom(
                "task value: an empty list (expected a number or a list of numbers)",
            ));
        }
        Ok(Self(v))
    }
}

/// One knot of the regression.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskKnot {
    /// Task parameter value.
    pub value: TaskValue,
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
    /// Weights of the vector interpolant (see the [module docs](self)), solved from the
    /// knots when the map is built or loaded; `None` for one-dimensional tasks.
    #[serde(skip)]
    surface: Option<Surface>,
    /// The translation line replacing the interpolation of start and goal
    /// ([`TaskMap::TranslationLine`], one-dimensional tasks only); `None` (files without
    /// the field) interpolates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<TranslationLine>,
    /// The task function the knots' values were computed with, when they were
    /// ([`Demonstrations::with_task_function`](super::Demonstrations::with_task_function),
    /// [`ModelMeta::task_function`](super::ModelMeta::task_function)); calibrated requests
    /// then measure generated movements with it. `None`: values given by the caller.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub function: Option<TaskFunction>,
}

/// The solved vector interpolant: radial weights `W` (`K × p`) and the affine tail `C`
/// (`(m + 1) × p`), `p` = outputs per knot ($2q + 1$).
#[derive(Debug, Clone, PartialEq)]
struct Surface {
    w: DMatrix<f64>,
    c: DMatrix<f64>,
    /// Per-component scale (the knots' range of that component).
    scale: Vec<f64>,
}

/// The knot's outputs as one row: $z_0$, $g$, $T$.
fn outputs(k: &TaskKnot) -> impl Iterator<Item = f64> + '_ {
    k.z0.iter()
        .chain(&k.g)
        .copied()
        .chain(std::iter::once(k.duration))
}

/// Smallest and largest value of every component over `knots` (all of one dimension).
fn knot_bounds(knots: &[TaskKnot]) -> (Vec<f64>, Vec<f64>) {
    let m = knots.first().map_or(0, |k| k.value.dim());
    let mut lo = vec![f64::INFINITY; m];
    let mut hi = vec![f64::NEG_INFINITY; m];
    for k in knots {
        for (d, &v) in k.value.as_slice().iter().enumerate() {
            lo[d] = lo[d].min(v);
            hi[d] = hi[d].max(v);
        }
    }
    (lo, hi)
}

/// The knots' range of every component, 1 for a component that does not vary: the unit
/// in which components of different units are compared.
fn knot_scale(knots: &[TaskKnot]) -> Vec<f64> {
    let (lo, hi) = knot_bounds(knots);
    lo.iter()
        .zip(&hi)
        .map(|(a, b)| if b > a { b - a } else { 1.0 })
        .collect()
}

/// Distance of `a` and `b` with every component divided by `scale`'s.
fn distance(a: &[f64], b: &[f64], scale: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(scale)
        .map(|((x, y), s)| ((x - y) / s).powi(2))
        .sum::<f64>()
        .sqrt()
}

impl Surface {
    /// Solve the augmented system of the knots; `None` when it is singular (fewer than
    /// $m + 1$ knots, or all in one affine hyperplane).
    fn solve(knots: &[TaskKnot]) -> Option<Self> {
        let k = knots.len();
        let m = knots[0].value.dim();
        let p = outputs(&knots[0]).count();
        let n = k + m + 1;
        let scale = knot_scale(knots);
        let mut a = DMatrix::zeros(n, n);
        let mut rhs = DMatrix::zeros(n, p);
        for (i, ki) in knots.iter().enumerate() {
            for (j, kj) in knots.iter().enumerate() {
                a[(i, j)] = distance(ki.value.as_slice(), kj.value.as_slice(), &scale);
            }
            a[(i, k)] = 1.0;
            a[(k, i)] = 1.0;
            for (d, &h) in ki.value.as_slice().iter().enumerate() {
                a[(i, k + 1 + d)] = h / scale[d];
                a[(k + 1 + d, i)] = h / scale[d];
            }
            for (c, y) in outputs(ki).enumerate() {
                rhs[(i, c)] = y;
            }
        }
        // scale-aware singularity test: the LU's smallest pivot against the largest
        let lu = a.clone().lu();
        let u = lu.u();
        let diag: Vec<f64> = (0..n).map(|i| u[(i, i)].abs()).collect();
        let max = diag.iter().copied().fold(0.0, f64::max);
        let regular = max.is_finite() && max > 0.0 && diag.iter().all(|&d| d > 1e-12 * max);
        if !regular {
            return None;
        }
        let x = lu.solve(&rhs)?;
        if x.iter().any(|v| !v.is_finite()) {
            return None;
        }
        Some(Self {
            w: x.rows(0, k).into_owned(),
            c: x.rows(k, m + 1).into_owned(),
            scale,
        })
    }

    /// $f(h)$ as one row of outputs.
    fn eval(&self, knots: &[TaskKnot], h: &[f64]) -> Vec<f64> {
        let p = self.w.ncols();
        let mut out = vec![0.0; p];
        for (c, o) in out.iter_mut().enumerate() {
            let mut v = self.c[(0, c)];
            for (d, &x) in h.iter().enumerate() {
                v += self.c[(1 + d, c)] * x / self.scale[d];
            }
            for (i, k) in knots.iter().enumerate() {
                v += self.w[(i, c)] * distance(h, k.value.as_slice(), &self.scale);
            }
            *o = v;
        }
        out
    }
}

/// Broyden's ("good") method for $F(u) = 0$ from `u0`, with the inverse Jacobian started at
/// the identity (right where $F(u) \approx u - u^\star$, as for a task map that reproduces
/// its knots): at most `max_iterations` steps $u \leftarrow u - H F(u)$, each followed by the
/// rank-one update of $H$, stopping once $\lVert F \rVert \le$ `tolerance` or where `f`
/// returns `None` (a failed evaluation). Returns the best point seen and its
/// $\lVert F \rVert$, or `None` when `f(u0)` itself fails. Written here because it is a few
/// lines on nalgebra and no maintained crate offers it without a second matrix type.
///
/// ```
/// use latent_dmp::pipeline::task::broyden;
/// use nalgebra::DVector;
/// // F(u) = (u0 + u1³/10 − 1, u1 − 2): root (0.2, 2)
/// let f = |u: &DVector<f64>| {
///     Ok::<_, ()>(Some(DVector::from_vec(vec![u[0] + u[1].powi(3) / 10.0 - 1.0, u[1] - 2.0])))
/// };
/// let (u, e) = broyden(DVector::zeros(2), 30, 1e-12, f).unwrap().unwrap();
/// assert!(e < 1e-10 && (u[0] - 0.2).abs() < 1e-9 && (u[1] - 2.0).abs() < 1e-9);
/// ```
///
/// # Errors
/// The first error of `f`.
///
/// # References
/// C. G. Broyden, "A class of methods for solving nonlinear simultaneous equations",
/// Mathematics of Computation 19, 1965.
pub fn broyden<E>(
    u0: DVector<f64>,
    max_iterations: usize,
    tolerance: f64,
    mut f: impl FnMut(&DVector<f64>) -> Result<Option<DVector<f64>>, E>,
) -> Result<Option<(DVector<f64>, f64)>, E> {
    let mut u = u0;
    let Some(mut e) = f(&u)? else {
        return Ok(None);
    };
    let m = u.len();
    let mut best = (u.clone(), e.norm());
    let mut h = DMatrix::<f64>::identity(m, m);
    for _ in 0..max_iterations {
        if best.1 <= tolerance {
            break;
        }
        let step = -(&h * &e);
        let u_new = &u + &step;
        let Some(e_new) = f(&u_new)? else {
            break;
        };
        if e_new.norm() < best.1 {
            best = (u_new.clone(), e_new.norm());
        }
        let y = &e_new - &e;
        let hy = &h * &y;
        let denom = step.dot(&hy);
        if denom.abs() > 1e-300 {
            h += (&step - &hy) * (step.transpose() * &h) / denom;
        }
        u = u_new;
        e = e_new;
    }
    Ok(Some(best))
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
    /// Build from unsorted knots; `None` with fewer than two distinct values, values of
    /// different dimensions, or vector values that do not determine the interpolant
    /// (see the [module docs](self)).
    ///
    /// ```
    /// use latent_dmp::pipeline::{TaskKnot, TaskRegression};
    /// let k = |v: f64, z: f64| TaskKnot { value: v.into(), z0: vec![z], g: vec![2.0 * z], duration: 1.0 };
    /// let r = TaskRegression::new("h", vec![k(0.3, 3.0), k(0.1, 1.0), k(0.2, 1.5)]).unwrap();
    /// let p = r.predict(&[0.25], false).unwrap();
    /// assert!((p.z0[0] - 2.25).abs() < 1e-12 && (p.g[0] - 4.5).abs() < 1e-12);
    /// assert!(r.predict(&[0.5], false).is_err());
    /// assert!((r.predict(&[0.4], true).unwrap().z0[0] - 4.5).abs() < 1e-12);
    ///
    /// // a two-dimensional task: an affine map is reproduced everywhere
    /// let k2 = |a: f64, b: f64| TaskKnot {
    ///     value: vec![a, b].into(), z0: vec![a + 2.0 * b], g: vec![1.0 - b], duration: 1.0,
    /// };
    /// let r = TaskRegression::new("target", vec![k2(0.0, 0.0), k2(1.0, 0.0), k2(0.0, 1.0), k2(1.0, 1.0)]).unwrap();
    /// let p = r.predict(&[0.25, 0.5], false).unwrap();
    /// assert!((p.z0[0] - 1.25).abs() < 1e-12 && (p.g[0] - 0.5).abs() < 1e-12);
    /// assert!(r.predict(&[0.25], false).is_err());
    /// ```
    pub fn new(parameter: impl Into<String>, mut knots: Vec<TaskKnot>) -> Option<Self> {
        knots.retain(|k| k.value.dim() >= 1 && k.value.as_slice().iter().all(|v| v.is_finite()));
        let m = knots.first()?.value.dim();
        if knots.iter().any(|k| k.value.dim() != m) {
            return None;
        }
        // sorted by value (lexicographically for vectors): equal values become neighbours
        knots.sort_by(|a, b| {
            a.value
                .as_slice()
                .iter()
                .zip(b.value.as_slice())
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let mut merged: Vec<(TaskKnot, usize)> = Vec::new();
        for k in knots {
            let same = |m: &TaskKnot| {
                m.value
                    .as_slice()
                    .iter()
                    .zip(k.value.as_slice())
                    .all(|(x, y)| (x - y).abs() <= 1e-9)
            };
            match merged.iter_mut().find(|(m, _)| same(m)) {
                Some((m, c)) => {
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
                None => merged.push((k, 1)),
            }
        }
        if merged.len() < 2 {
            return None;
        }
        let mut out = Self {
            parameter: parameter.into(),
            knots: merged.into_iter().map(|(k, _)| k).collect(),
            mode: TaskMode::default(),
            surface: None,
            line: None,
            function: None,
        };
        out.prepare().then_some(out)
    }

    /// The map in use.
    pub fn map(&self) -> TaskMap {
        if self.line.is_some() {
            TaskMap::TranslationLine
        } else {
            TaskMap::PiecewiseLinear
        }
    }

    /// Solve the vector interpolant's weights (after loading a model file); `false` when
    /// the knots do not determine it (see the [module docs](self)). One-dimensional maps
    /// need nothing.
    pub fn prepare(&mut self) -> bool {
        if self.dim() == 1 {
            return true;
        }
        self.surface = Surface::solve(&self.knots);
        self.surface.is_some()
    }

    /// Number of components $m$ of the task parameter.
    pub fn dim(&self) -> usize {
        self.knots[0].value.dim()
    }

    /// Smallest and largest demonstrated value of a one-dimensional task (of the first
    /// component of a vector task: [`TaskRegression::bounds`] gives every component's).
    pub fn range(&self) -> (f64, f64) {
        let (lo, hi) = self.bounds();
        (lo[0], hi[0])
    }

    /// Smallest and largest demonstrated value of every component.
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        knot_bounds(&self.knots)
    }

    /// The demonstrated range of every component ([`TaskRegression::bounds`]), 1 for a
    /// component that does not vary: the unit in which the vector map and its calibration
    /// compare components.
    pub fn scale(&self) -> Vec<f64> {
        knot_scale(&self.knots)
    }

    /// Whether `value` lies outside the demonstrated range (any component outside its
    /// bounds).
    pub fn outside(&self, value: &[f64]) -> bool {
        let (lo, hi) = self.bounds();
        value
            .iter()
            .zip(lo.iter().zip(&hi))
            .any(|(v, (a, b))| v < a || v > b)
    }

    /// $z_0(h)$, $g(h)$, $T(h)$ for a value of the map's dimension; outside the
    /// demonstrated range an error unless `extrapolate`.
    ///
    /// # Errors
    /// A value of another dimension or with a non-finite component; a value outside the
    /// range without `extrapolate`.
    pub fn predict(
        &self,
        value: &[f64],
        extrapolate: bool,
    ) -> Result<TaskPrediction, PipelineError> {
        if value.len() != self.dim() {
            return Err(PipelineError::Shape {
                what: "task value components".into(),
                expected: self.dim(),
                found: value.len(),
            });
        }
        if let Some(v) = value.iter().find(|v| !v.is_finite()) {
            return Err(PipelineError::invalid("task value", v, "a finite number"));
        }
        if self.dim() > 1 {
            return self.predict_vector(value, extrapolate);
        }
        let value = value[0];
        let (min, max) = self.range();
        let outside = value < min || value > max;
        if outside && !extrapolate {
            return Err(PipelineError::TaskOutOfRange { value, min, max });
        }
        let k = self.knots.len();
        let seg = self
            .knots
            .windows(2)
            .position(|w| value <= w[1].value.as_slice()[0])
            .unwrap_or(k - 2);
        let (a, b) = (&self.knots[seg], &self.knots[seg + 1]);
        let (va, vb) = (a.value.as_slice()[0], b.value.as_slice()[0]);
        let lambda = (value - va) / (vb - va);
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

    fn predict_vector(
        &self,
        value: &[f64],
        extrapolate: bool,
    ) -> Result<TaskPrediction, PipelineError> {
        let outside = self.outside(value);
        if outside && !extrapolate {
            let (lo, hi) = self.bounds();
            let d = (0..value.len())
                .find(|&d| value[d] < lo[d] || value[d] > hi[d])
                .unwrap_or(0);
            return Err(PipelineError::TaskOutOfRange {
                value: value[d],
                min: lo[d],
                max: hi[d],
            });
        }
        let solved;
        let surface = match &self.surface {
            Some(s) => s,
            None => {
                solved = Surface::solve(&self.knots).ok_or_else(|| {
                    PipelineError::invalid(
                        "task values",
                        "knots in one affine hyperplane",
                        "at least m + 1 distinct values not all in one hyperplane",
                    )
                })?;
                &solved
            }
        };
        let y = surface.eval(&self.knots, value);
        let q = self.knots[0].z0.len();
        let min_duration = self
            .knots
            .iter()
            .map(|k| k.duration)
            .fold(f64::INFINITY, f64::min);
        Ok(TaskPrediction {
            z0: y[..q].to_vec(),
            g: y[q..2 * q].to_vec(),
            duration: y[2 * q].max(1e-3 * min_duration),
            extrapolated: outside,
        })
    }
}

/// Task values from a file, one row per demonstration (CSV with an optional header row, or
/// NPY, as [`read_trajectory`](crate::data::trajectory::read_trajectory) reads them): one
/// column for a one-dimensional task, `m` columns for a vector.
///
/// # Errors
/// The reader's (file, line and what was expected), an empty file.
///
/// # Example
/// ```
/// let dir = std::env::temp_dir().join(format!("latent-dmp-doc-task-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let f = dir.join("tasks.csv");
/// std::fs::write(&f, "x,y\n0.1,0.2\n0.3,0.4\n").unwrap();
/// let v = latent_dmp::pipeline::read_task_values(&f).unwrap();
/// assert_eq!(v[1].as_slice(), &[0.3, 0.4]);
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn read_task_values(
    path: impl AsRef<std::path::Path>,
) -> Result<Vec<TaskValue>, PipelineError> {
    let path = path.as_ref();
    let t = crate::data::trajectory::read_trajectory(path)?;
    if t.data.nrows() == 0 || t.data.ncols() == 0 {
        return Err(crate::data::DataError::Invalid(format!(
            "{}: expected one row of task values per demonstration, found none",
            path.display()
        ))
        .into());
    }
    (0..t.data.nrows())
        .map(|i| TaskValue::new(t.data.row(i).iter().copied().collect()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn knot(v: Vec<f64>, z: f64, d: f64) -> TaskKnot {
        TaskKnot {
            value: v.into(),
            z0: vec![z, -z],
            g: vec![z * z],
            duration: d,
        }
    }

    /// In one dimension the linear-RBF interpolant with affine tail is the piecewise-linear
    /// map inside the range, and the chord through the end knots outside it (the module
    /// docs' claim).
    #[test]
    fn one_dimensional_surface_is_the_piecewise_linear_map_inside_the_range() {
        let hs = [0.3, -0.2, 0.9, 0.5, 1.4];
        let knots: Vec<TaskKnot> = hs
            .iter()
            .enumerate()
            .map(|(i, &h)| knot(vec![h], (i as f64 * 1.7).sin(), 1.0 + 0.1 * i as f64))
            .collect();
        let reg = TaskRegression::new("h", knots).unwrap();
        let surface = Surface::solve(&reg.knots).unwrap();
        let out = |k: &TaskKnot| -> Vec<f64> { outputs(k).collect() };
        let (first, last) = (&reg.knots[0], &reg.knots[reg.knots.len() - 1]);
        let (h1, hk) = (first.value.as_slice()[0], last.value.as_slice()[0]);
        for i in 0..=80 {
            let h = -0.6 + 2.4 * i as f64 / 80.0;
            let y = surface.eval(&reg.knots, &[h]);
            let expected: Vec<f64> = if (h1..=hk).contains(&h) {
                let p = reg.predict(&[h], false).unwrap();
                p.z0.iter()
                    .chain(&p.g)
                    .copied()
                    .chain([p.duration])
                    .collect()
            } else {
                let l = (h - h1) / (hk - h1);
                out(first)
                    .iter()
                    .zip(out(last))
                    .map(|(a, b)| (1.0 - l) * a + l * b)
                    .collect()
            };
            for (a, b) in expected.iter().zip(&y) {
                assert!((a - b).abs() < 1e-10, "h = {h}: {a} vs {b}");
            }
        }
    }
}

/// A named task function: what a demonstration's task parameter is when it is computed from
/// the demonstration rather than given.
///
/// Serialised (in a model file's task map) as its name, with its parameters where it has
/// some: `"lwr-final-flange"`, `{"peak-wrist-height": {"hand": "L"}}`.
///
/// ```
/// use latent_dmp::pipeline::{Body, TaskFunction};
/// use nalgebra::DMatrix;
/// let f: TaskFunction = "lwr-final-flange".parse().unwrap();
/// // the LWR 4+ stretched upwards: the flange straight above the base
/// let q = DMatrix::<f64>::zeros(5, 7);
/// let h = f.evaluate(&Body::None, &q).unwrap();
/// assert_eq!(h.dim(), 3);
/// assert!(h.as_slice()[0].abs() < 1e-12 && h.as_slice()[2] > 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TaskFunction {
    /// The punch's task parameter: peak height of the punching hand's wrist above its
    /// shoulder over the movement, metres ([`Body::peak_hand_height`](super::Body::peak_hand_height));
    /// needs a skeleton with the hand's shoulder and wrist. What loaded skeleton
    /// demonstrations are measured with when no task values are given
    /// ([`TaskFunction::default_for`]).
    PeakWristHeight {
        /// The punching hand.
        hand: Hand,
    },
    /// The KUKA LWR 4+ flange position $(x, y, z)$ in the base frame, metres, at the
    /// movement's last pose ([`Lwr4::flange`](crate::kinematics::lwr::Lwr4::flange)): the
    /// reaching target of an arm movement; needs 7 channels of joint angles in radians.
    LwrFinalFlange,
}

impl TaskFunction {
    /// Every task function, by name (the peak wrist height of the left hand).
    pub const ALL: [TaskFunction; 2] = [
        TaskFunction::PeakWristHeight { hand: Hand::L },
        TaskFunction::LwrFinalFlange,
    ];

    /// The name on the command line and in the Python package.
    pub fn name(self) -> &'static str {
        match self {
            TaskFunction::PeakWristHeight { .. } => "peak-wrist-height",
            TaskFunction::LwrFinalFlange => "lwr-final-flange",
        }
    }

    /// What the task parameter is, with its unit (the task map's
    /// [`parameter`](TaskRegression::parameter) of a model whose demonstrations it
    /// measured).
    pub fn description(self) -> &'static str {
        match self {
            TaskFunction::PeakWristHeight { .. } => "peak wrist height above the shoulder (m)",
            TaskFunction::LwrFinalFlange => "LWR 4+ flange position at the last pose (m)",
        }
    }

    /// The punching hand of [`TaskFunction::PeakWristHeight`]; `None` for the others.
    pub fn hand(self) -> Option<Hand> {
        match self {
            TaskFunction::PeakWristHeight { hand } => Some(hand),
            TaskFunction::LwrFinalFlange => None,
        }
    }

    /// The point of the body the function is about, if any: for
    /// [`TaskFunction::PeakWristHeight`] the wrist of its hand relative to the shoulder
    /// ([`BonePoint::wrist`](super::BonePoint::wrist)); `None` for the LWR flange (a point
    /// of no skeleton).
    ///
    /// ```
    /// use latent_dmp::pipeline::TaskFunction;
    /// let f: TaskFunction = "peak-wrist-height".parse().unwrap();
    /// assert_eq!(f.point().unwrap().bone, "lwrist");
    /// assert!(TaskFunction::LwrFinalFlange.point().is_none());
    /// ```
    pub fn point(self) -> Option<super::BonePoint> {
        match self {
            TaskFunction::PeakWristHeight { hand } => Some(super::BonePoint::wrist(hand)),
            TaskFunction::LwrFinalFlange => None,
        }
    }

    /// The same function for the punching hand `hand` (a function without a hand is
    /// returned as it is).
    ///
    /// ```
    /// use latent_dmp::data::punches::Hand;
    /// use latent_dmp::pipeline::TaskFunction;
    /// let f: TaskFunction = "peak-wrist-height".parse().unwrap();
    /// assert_eq!(f.for_hand(Hand::R), TaskFunction::PeakWristHeight { hand: Hand::R });
    /// assert_eq!(TaskFunction::LwrFinalFlange.for_hand(Hand::R), TaskFunction::LwrFinalFlange);
    /// ```
    pub fn for_hand(self, hand: Hand) -> Self {
        match self {
            TaskFunction::PeakWristHeight { .. } => TaskFunction::PeakWristHeight { hand },
            other => other,
        }
    }

    /// The task function demonstrations of `body` are measured with when none is named and
    /// no values are given: the peak wrist height of the left hand for a skeleton with it,
    /// none otherwise.
    pub fn default_for(body: &super::Body) -> Option<Self> {
        body.has_hand(Hand::L)
            .then_some(TaskFunction::PeakWristHeight { hand: Hand::L })
    }

    /// Whether the function can measure movements of `body`: the peak wrist height needs
    /// a skeleton with its hand; the flange position needs no body (its pose width is
    /// checked by [`evaluate`](Self::evaluate)).
    pub fn measures(self, body: &super::Body) -> bool {
        match self {
            TaskFunction::PeakWristHeight { hand } => body.has_hand(hand),
            TaskFunction::LwrFinalFlange => true,
        }
    }

    /// The task parameter of one demonstration (`T × D` poses of `body`).
    ///
    /// # Errors
    /// A body without the punching hand, poses of the wrong width or with no row.
    pub fn evaluate(
        self,
        body: &super::Body,
        poses: &DMatrix<f64>,
    ) -> Result<TaskValue, PipelineError> {
        match self {
            TaskFunction::PeakWristHeight { hand } => {
                if !body.has_hand(hand) {
                    return Err(PipelineError::NoTaskRegression);
                }
                Ok(TaskValue::from(body.peak_hand_height(poses, hand)?))
            }
            TaskFunction::LwrFinalFlange => {
                if poses.ncols() != 7 {
                    return Err(PipelineError::Shape {
                        what: "joint channels of the LWR 4+ (lwr-final-flange)".into(),
                        expected: 7,
                        found: poses.ncols(),
                    });
                }
                if poses.nrows() == 0 {
                    return Err(PipelineError::invalid("poses", "none", "at least one pose"));
                }
                let q = crate::kinematics::arm_dataset::joint_row(poses, poses.nrows() - 1);
                let p = crate::kinematics::lwr::Lwr4::new()
                    .flange(&q)
                    .translation
                    .vector;
                TaskValue::new(vec![p.x, p.y, p.z])
            }
        }
    }
}

/// The punching hand of `f` when it is [`TaskFunction::PeakWristHeight`], else the left
/// hand (that of [`TaskFunction::default_for`]): the hand whose wrist the skeleton measures
/// (hand paths, extension landmarks, the default task point).
pub(crate) fn punching_hand(f: Option<TaskFunction>) -> Hand {
    f.and_then(TaskFunction::hand).unwrap_or(Hand::L)
}

/// The task function about a point of `body` that demonstrations or a model with the task
/// function `f` are measured with (the task point's paths, landmarks and judges): `f`, or
/// without one that of [`TaskFunction::default_for`]; `None` when that function is about
/// no point or `body` lacks it.
pub(crate) fn point_function(f: Option<TaskFunction>, body: &super::Body) -> Option<TaskFunction> {
    f.or_else(|| TaskFunction::default_for(body))
        .filter(|f| f.point().is_some_and(|p| body.has_point(p)))
}

impl<M> super::LatentDmpModel<M> {
    /// The hand whose wrist the skeleton measures for this model: that of its
    /// peak-wrist-height task function, else the left hand (see
    /// [`task_point`](super::LatentDmpModel::task_point) for the point itself).
    pub fn task_hand(&self) -> Hand {
        punching_hand(self.task.as_ref().and_then(|t| t.function))
    }
}

impl super::Demonstrations {
    /// The hand whose wrist the skeleton measures for these demonstrations: that of their
    /// peak-wrist-height task function, else the left hand (see
    /// [`task_point`](super::Demonstrations::task_point) for the point itself).
    pub fn task_hand(&self) -> Hand {
        punching_hand(self.task_function)
    }
}

/// The task-function parameters of a model file written before they moved into
/// [`TaskFunction`]: a top-level `hand`, the punching hand of
/// [`TaskFunction::PeakWristHeight`].
pub(crate) struct OldTaskParameters(Option<Hand>);

impl OldTaskParameters {
    /// The old parameters removed from the model file `value`; a task function written by
    /// its bare name `"peak-wrist-height"` gets the old hand (the left one without it).
    pub(crate) fn fold(value: &mut serde_json::Value) -> Result<Self, String> {
        let old = match value.as_object_mut().and_then(|o| o.remove("hand")) {
            Some(h) => Some(
                serde_json::from_value::<Hand>(h.clone())
                    .map_err(|_| format!("hand = {h}: expected \"L\" or \"R\""))?,
            ),
            None => None,
        };
        if let Some(f) = value.pointer_mut("/task/function")
            && f.as_str() == Some("peak-wrist-height")
        {
            let hand = old.unwrap_or(Hand::L);
            *f = serde_json::to_value(TaskFunction::PeakWristHeight { hand })
                .map_err(|e| e.to_string())?;
        }
        Ok(Self(old))
    }

    /// Files written before the hand moved into the task function measured a
    /// one-dimensional task of a body with the hand by its peak wrist height: the task map
    /// `t` of such a file without a function gets that one.
    pub(crate) fn apply(self, t: &mut TaskRegression, body: &super::Body) {
        if let Some(hand) = self.0
            && t.function.is_none()
            && t.dim() == 1
            && body.has_hand(hand)
        {
            t.function = Some(TaskFunction::PeakWristHeight { hand });
        }
    }
}

impl std::str::FromStr for TaskFunction {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|f| f.name()).collect();
                format!(
                    "unknown task function '{s}'; expected one of: {}",
                    names.join(", ")
                )
            })
    }
}
