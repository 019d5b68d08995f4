//! Planned time scaling: a sampled path slowed, where it must be, so that every channel keeps
//! within a speed and an acceleration limit, as fast as those limits allow and never faster
//! than the path's own timing.
//!
//! The online speed envelope of [`crate::pipeline::stepper`] slows a movement from its
//! current state alone, so it can bound speeds but not accelerations: a sharp turn of the
//! coupled path needs slowing *before* it. A batch movement knows its whole path, and this
//! module plans the slowing ahead. Given the path $q(s)$ sampled at $s_i = i$, $i = 0, \dots,
//! N$ (one sample per step $h$ of the path's own time), with central differences
//! $q'_i = (q_{i+1} - q_{i-1})/2$ and $q''_i = q_{i+1} - 2q_i + q_{i-1}$ (one-sided at the
//! ends), a time scaling
//! $s(t)$ commands $\dot q = q'\dot s$ and $\ddot q = q''\dot s^2 + q'\ddot s$. With
//! $x = \dot s^2$ and $u = \ddot s$ both limits are linear (Bobrow, Dubowsky & Gibson 1985;
//! Verscheure et al. 2009):
//!
//! $$x_i\,q'^2_{ij} \le \bar v_j^2, \qquad \lvert q'_{ij}\,u_i + q''_{ij}\,x_i\rvert \le
//! \bar a_j, \qquad 0 \le x_i \le (k/h)^2, \qquad x_{i+1} = x_i + 2u_i,$$
//!
//! the last being constant $\ddot s$ over each step of $s$ (the acceleration limit is imposed
//! at both ends of each step, $x_{i+1}$ included: the interpolation scheme of Pham & Pham
//! §VI), and $k$ the largest rate against
//! the path's own ($k = 1$ here: the movement is only ever slowed, as by the online
//! envelope). The time-optimal scaling is found by reachability analysis (Pham & Pham 2018,
//! "A new approach to time-optimal path parameterization based on reachability analysis",
//! IEEE T-RO 34(3)): backwards from the end, the controllable set $K_i = [0, \bar x_i]$ of
//! every sample (the squared rates from which some admissible $u$ reaches $K_{i+1}$; an
//! interval, the projection of a convex polygon that contains $x = 0$, so $\bar x_i$ is found
//! by bisection of its feasibility), then forwards from the start the greedy
//! $u_i = \max\{u \text{ admissible at } x_i : x_i + 2u \in K_{i+1}\}$. The start keeps the
//! path's own rate if it can ($x_0 = \bar x_0$: a path that starts at rest starts the same);
//! the end is free (the path may be cut before it settles). The wall-clock time of sample $i$
//! is $t_i = \sum_{l < i} 2/(\sqrt{x_l} + \sqrt{x_{l+1}})$.
//!
//! The limits hold at the samples: where a kink of the path between two samples makes the
//! planned second differences exceed a limit by more than 1 %, the limit is tightened there
//! and the plan repeated (at most 12 times); a batch movement whose plan slows it below two
//! path steps per output sample is planned again on its path sampled finer (cubic Hermite,
//! the interpolation of [`TimeScaling::sample`]), so that the output never samples the path
//! finer than it is known. No crate of the dependencies does this; it is written here.
//!
//! [`TimeScaling::plan_bspline`] plans instead the uniform quadratic B-spline whose
//! control points are the samples, for a path that is commanded as that spline (the online
//! stepper, [`crate::pipeline::stepper`]): its samples are the spline's knots, its $q'$ there
//! the samples' first differences and its $q''$ constant between two knots, the samples'
//! second difference. With $\ddot s$ constant between knots, $q'u + q''x$ is linear along
//! each segment, so the limit imposed at both of its ends holds all along it: exact, without
//! refinement, however finely the spline is sampled. A plan may also start from a given
//! slowing ([`TimeScaling::plan_from`]; a running movement); a start faster than the limits
//! allow for the turn ahead brakes as hard as they allow, and
//! [`TimeScaling::acceleration_excess`] says by how much the limits are then exceeded.
//!
//! # Measured
//! The arm obstacle benchmark of `reproduce` ([`crate::experiments::coupling`], 100 spheres
//! on the flange paths, 2 ms steps): planned under the demonstrated joint speeds and
//! accelerations, every latent, joint-space and limited Cartesian + IK movement keeps to 1.0×
//! the demonstrated peak acceleration (second differences at $T/100$; 15.6×, 7.0× and 15.1×
//! under the online speed envelope alone) and to 0.53–0.67× the demonstrated peak speed on
//! average, on the same paths (no contact). The price is time: the latent movements reach
//! their goals within 1 cm in none of the 60 avoidable scenes by $1.5\,T$ (16 % under the
//! online envelope), 45 % by $2.25\,T$ and 72 % by $3\,T$; Cartesian + IK under the same
//! limits 0 %, 58 % and 98 %. The binding joint is nearly always the last wrist joint, whose
//! demonstrated peak acceleration is the smallest. The cost of planning is a few tens of µs
//! per control step of the path (docs/RESULTS.md).
//!
//! # Example
//! ```
//! use latent_dmp::pipeline::retime::TimeScaling;
//! use nalgebra::DMatrix;
//! // a straight path at 2 units/s sampled every 10 ms, limited to 1 unit/s
//! let path = DMatrix::from_fn(101, 1, |i, _| 0.02 * i as f64);
//! let s = TimeScaling::plan(&path, 0.01, &[1.0], &[f64::INFINITY]).unwrap();
//! assert!((s.duration() - 2.0).abs() < 1e-6); // twice as long
//! ```

use super::stepper::{demonstrated_accelerations, parse_limit};
use super::{LatentDmpModel, PipelineError, SpeedLimit, demonstrated_speeds};
use nalgebra::DMatrix;

/// Whether a limit limits (finite and positive).
fn usable(l: f64) -> bool {
    l.is_finite() && l > 0.0
}

/// Bisection steps of a controllable set's bound (relative accuracy $2^{-30}$).
const BISECTIONS: usize = 30;
/// Re-plans with the limit tightened where the planned accelerations exceed it.
const REFINEMENTS: usize = 12;
/// Relative excess of a planned acceleration over its limit that is tightened.
const TOLERANCE: f64 = 0.01;

/// Which accelerations a planned batch movement keeps to ([`TimeScaling`]).
///
/// # Example
/// ```
/// use latent_dmp::pipeline::retime::AccelerationLimit;
/// assert_eq!("off".parse::<AccelerationLimit>().unwrap(), AccelerationLimit::Off);
/// assert_eq!("2".parse::<AccelerationLimit>().unwrap(), AccelerationLimit::Demonstrated { factor: 2.0 });
/// assert!("-1".parse::<AccelerationLimit>().unwrap_err().to_string().contains("acceleration_limit"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AccelerationLimit {
    /// Every channel at most `factor` times its largest demonstrated acceleration
    /// ([`crate::pipeline::stepper::demonstrated_accelerations`]); the movement is slowed
    /// along its path, planned ahead, where it would be faster.
    Demonstrated {
        /// Factor $> 0$ on the demonstrated accelerations (default 1).
        factor: f64,
    },
    /// No acceleration limit.
    Off,
}

impl Default for AccelerationLimit {
    /// [`AccelerationLimit::Demonstrated`] with factor 1.
    fn default() -> Self {
        Self::Demonstrated { factor: 1.0 }
    }
}

impl AccelerationLimit {
    /// Check the factor.
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] naming `acceleration_limit` for a factor not finite or not
    /// positive.
    pub fn validate(&self) -> Result<(), PipelineError> {
        match *self {
            Self::Demonstrated { factor } if !(factor.is_finite() && factor > 0.0) => {
                Err(PipelineError::invalid(
                    "acceleration_limit",
                    factor,
                    "a finite factor > 0 (or off)",
                ))
            }
            _ => Ok(()),
        }
    }

    /// The factor, `None` when off.
    pub fn factor(&self) -> Option<f64> {
        match *self {
            Self::Demonstrated { factor } => Some(factor),
            Self::Off => None,
        }
    }
}

impl std::str::FromStr for AccelerationLimit {
    type Err = PipelineError;

    /// `demonstrated` (factor 1), `off`, or a factor on the demonstrated accelerations.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let l = match parse_limit(s, "acceleration_limit", "accelerations", 1.0)? {
            None => Self::Off,
            Some(factor) => Self::Demonstrated { factor },
        };
        l.validate()?;
        Ok(l)
    }
}

/// A planned time scaling of a sampled path (see the [module docs](self)): the wall-clock
/// time and rate of every sample.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeScaling {
    /// Wall-clock time of every path sample (s), from 0.
    times: Vec<f64>,
    /// $\dot s$ at every sample (path samples per second).
    rates: Vec<f64>,
    /// The path's own step (s).
    step: f64,
    /// The largest planned acceleration over its limit.
    excess: f64,
}

/// `f(i, r)` for every inner sample `i` of `path` planned at the wall-clock `times`, `r` the
/// largest ratio over the limited channels of the planned acceleration (second differences
/// over the times) to its limit.
fn planned_ratios(
    path: &DMatrix<f64>,
    times: &[f64],
    accel: &[f64],
    mut f: impl FnMut(usize, f64),
) {
    let n = path.nrows();
    for i in 1..n.saturating_sub(1) {
        let (h0, h1) = (times[i] - times[i - 1], times[i + 1] - times[i]);
        let mut r: f64 = 0.0;
        for (j, &l) in accel.iter().enumerate() {
            if usable(l) {
                let a = 2.0
                    * ((path[(i + 1, j)] - path[(i, j)]) / h1
                        - (path[(i, j)] - path[(i - 1, j)]) / h0)
                    / (h0 + h1);
                r = r.max(a.abs() / l);
            }
        }
        f(i, r);
    }
}

impl TimeScaling {
    /// Plan the time-optimal scaling of `path` (rows: samples every `step` seconds of its own
    /// time) under the per-channel speed limits `speed` and acceleration limits `accel`
    /// (one per column; an infinite, NaN or zero entry leaves the channel unlimited), never
    /// faster than the path's own timing.
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] for fewer than 2 samples, a step not finite and positive,
    /// limits of the wrong length, or a path that is not finite.
    pub fn plan(
        path: &DMatrix<f64>,
        step: f64,
        speed: &[f64],
        accel: &[f64],
    ) -> Result<Self, PipelineError> {
        Self::plan_from(path, step, speed, accel, None)
    }

    /// [`plan`](Self::plan) from a given slowing at the first sample: `start` = $\dot s\,h$
    /// there (the slowing a running movement has now; `None`: the path's own rate if the
    /// limits allow it, as [`plan`](Self::plan)). A start faster than the limits allow for
    /// what follows (a new turn of the path just ahead) brakes as hard as the acceleration
    /// limits allow until the plan is back within them: the speed stays continuous, and the
    /// limits of the path are exceeded until then.
    ///
    /// # Errors
    /// As [`plan`](Self::plan); a `start` not finite and positive.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::pipeline::retime::TimeScaling;
    /// use nalgebra::DMatrix;
    /// // a straight path of 0.1 units at 0.1 units/s, at a quarter of its speed now,
    /// // accelerations ≤ 0.01: v² = 0.025² + 2 · 0.01 · 0.1 at the end, half its own speed
    /// let path = DMatrix::from_fn(101, 1, |i, _| 0.001 * i as f64);
    /// let s = TimeScaling::plan_from(&path, 0.01, &[f64::INFINITY], &[0.01], Some(0.25)).unwrap();
    /// assert!((s.scale()[0] - 0.25).abs() < 1e-12);
    /// assert!((s.scale()[100] - 0.002625f64.sqrt() / 0.1).abs() < 0.01);
    /// ```
    pub fn plan_from(
        path: &DMatrix<f64>,
        step: f64,
        speed: &[f64],
        accel: &[f64],
        start: Option<f64>,
    ) -> Result<Self, PipelineError> {
        check(path, 2, step, speed, accel, start)?;
        let n = path.nrows();
        // the start as x = ṡ², samples² per s²
        let start = start.map(|k| (k / step).powi(2));
        let mut shrink = vec![1.0; n];
        let mut best = solve(path, step, speed, accel, &shrink, start, false)?;
        for _ in 0..REFINEMENTS {
            // where a path's kink is not resolved by its samples the planned accelerations
            // exceed the limit, which is then tightened there and the plan repeated
            let mut over = false;
            planned_ratios(path, &best.0, accel, |i, r| {
                if r > 1.0 + TOLERANCE {
                    over = true;
                    let tighter = shrink[i] / r;
                    for k in shrink.iter_mut().take(i + 2).skip(i - 1) {
                        *k = k.min(tighter);
                    }
                }
            });
            if !over {
                break;
            }
            best = solve(path, step, speed, accel, &shrink, start, false)?;
        }
        let (times, rates) = best;
        let mut excess: f64 = 0.0;
        planned_ratios(path, &times, accel, |_, r| excess = excess.max(r));
        Ok(Self {
            times,
            rates,
            step,
            excess,
        })
    }

    /// The smallest slowing ([`scale`](Self::scale)) of the samples up to wall-clock time `t`.
    pub fn slowest_until(&self, t: f64) -> f64 {
        let reached = (self.locate(t).0 + 1).min(self.rates.len() - 1);
        self.rates[..=reached]
            .iter()
            .map(|r| r * self.step)
            .fold(1.0, f64::min)
    }

    /// The time-optimal scaling of the uniform quadratic B-spline whose control points are
    /// the rows of `path` (every `step` seconds of its own time), under the same limits and
    /// from the same `start` as [`plan_from`](Self::plan_from). Its samples are the
    /// spline's knots, midway between the rows (one fewer): there its velocity is the first
    /// difference of the rows, and between two knots its acceleration is constant, the
    /// rows' second difference. With constant $\ddot s$ between knots the acceleration
    /// constraint is then linear along each segment, so imposed at both of its ends it holds
    /// all along it: the spline keeps the acceleration limits exactly however finely it is
    /// sampled, and needs no refinement (the speed limit holds at the knots; between them
    /// to the product of two linear functions). This is the plan of the online stepper,
    /// which commands that spline.
    ///
    /// # Errors
    /// As [`plan_from`](Self::plan_from); fewer than 3 rows.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::pipeline::retime::TimeScaling;
    /// use nalgebra::DMatrix;
    /// // a parabola, acceleration 2 at its own timing, limited to 0.5: half its own speed
    /// let path = DMatrix::from_fn(101, 1, |i, _| (0.01 * i as f64).powi(2));
    /// let s = TimeScaling::plan_bspline(&path, 0.01, &[f64::INFINITY], &[0.5], None).unwrap();
    /// assert_eq!(s.scale().len(), 100);
    /// assert!(s.scale().iter().all(|k| (k - 0.5).abs() < 1e-6));
    /// assert!(s.acceleration_excess() <= 1.0 + 1e-9);
    /// ```
    pub fn plan_bspline(
        path: &DMatrix<f64>,
        step: f64,
        speed: &[f64],
        accel: &[f64],
        start: Option<f64>,
    ) -> Result<Self, PipelineError> {
        check(path, 3, step, speed, accel, start)?;
        let start = start.map(|k| (k / step).powi(2));
        let (times, rates) = solve(path, step, speed, accel, &[], start, true)?;
        // the constraint at both ends of every segment, with its planned u
        let mut excess: f64 = 0.0;
        for i in 0..rates.len() - 1 {
            let (x0, x1) = (rates[i] * rates[i], rates[i + 1] * rates[i + 1]);
            let u = 0.5 * (x1 - x0);
            for (j, &a) in accel.iter().enumerate() {
                if !usable(a) {
                    continue;
                }
                let seg = path[(i + 2, j)] - 2.0 * path[(i + 1, j)] + path[(i, j)];
                let (d0, d1) = (
                    path[(i + 1, j)] - path[(i, j)],
                    path[(i + 2, j)] - path[(i + 1, j)],
                );
                let worst = (d0 * u + seg * x0).abs().max((d1 * u + seg * x1).abs());
                excess = excess.max(worst / a);
            }
        }
        Ok(Self {
            times,
            rates,
            step,
            excess,
        })
    }

    /// The largest planned acceleration of any limited channel over its limit (second
    /// differences of the path over the planned times; for [`plan_bspline`](Self::plan_bspline)
    /// the spline's own acceleration at the ends of its segments): at most 1.01 (the
    /// spline's: 1) when the plan keeps the limits, above when it cannot — a start faster than the limits allow for the
    /// turn ahead ([`plan_from`](Self::plan_from)), or a kink the refinements did not
    /// resolve.
    pub fn acceleration_excess(&self) -> f64 {
        self.excess
    }

    /// Wall-clock duration of the whole path (s).
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Wall-clock time of every path sample (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The slowing at every sample: $\dot s\,h$, 1 where the path runs at its own rate.
    pub fn scale(&self) -> Vec<f64> {
        self.rates.iter().map(|r| r * self.step).collect()
    }

    /// Where the path is at wall-clock time `t` (clamped to the path): the segment `i`, the
    /// fraction `w` ∈ [0, 1] of the way from sample `i` to `i + 1` (constant $\ddot s$ over
    /// the segment), and $\dot s$ there (samples per second).
    pub fn locate(&self, t: f64) -> (usize, f64, f64) {
        let n = self.times.len();
        if n < 2 || t <= 0.0 {
            return (0, 0.0, self.rates.first().copied().unwrap_or(0.0));
        }
        if t >= self.times[n - 1] {
            return (n - 2, 1.0, self.rates[n - 1]);
        }
        let i = self.times.partition_point(|&v| v <= t).clamp(1, n - 1) - 1;
        let tau = t - self.times[i];
        let (r0, r1) = (self.rates[i], self.rates[i + 1]);
        // constant s̈ = (r1² − r0²)/2 over a segment of Δs = 1
        let u = 0.5 * (r1 * r1 - r0 * r0);
        let w = (r0 * tau + 0.5 * u * tau * tau).clamp(0.0, 1.0);
        (i, w, (r0 + u * tau).max(0.0))
    }

    /// $\dot s$ at sample `i` (samples per second).
    pub fn rate(&self, i: usize) -> f64 {
        self.rates[i]
    }

    /// The wall-clock time at which the plan reaches the path parameter `sigma` (in
    /// samples from the first; clamped to the path): the inverse of
    /// [`locate`](Self::locate).
    pub fn time_at(&self, sigma: f64) -> f64 {
        let n = self.times.len();
        if n < 2 || sigma.is_nan() || sigma <= 0.0 {
            return 0.0;
        }
        if sigma >= (n - 1) as f64 {
            return self.times[n - 1];
        }
        let i = (sigma.floor() as usize).min(n - 2);
        let w = sigma - i as f64;
        let (r0, r1) = (self.rates[i], self.rates[i + 1]);
        // r0 τ + u τ² / 2 = w with u = (r1² − r0²)/2
        let u = 0.5 * (r1 * r1 - r0 * r0);
        let tau = if u.abs() <= 1e-12 * r0 * r0 {
            if r0 > 0.0 { w / r0 } else { 0.0 }
        } else {
            let disc = (r0 * r0 + 2.0 * u * w).max(0.0);
            2.0 * w / (r0 + disc.sqrt())
        };
        (self.times[i] + tau).min(self.times[i + 1])
    }

    /// Row-wise samples of the path `m` (rows: the path's samples) at the wall-clock times
    /// `at`: cubic Hermite in the path parameter between samples, with the central
    /// differences as tangents, so that the sampled positions have a continuous velocity
    /// however finely they are sampled.
    pub fn sample(&self, m: &DMatrix<f64>, at: &[f64]) -> DMatrix<f64> {
        DMatrix::from_fn(at.len(), m.ncols(), |r, c| {
            let (i, w, _) = self.locate(at[r]);
            hermite(m, i, w, c)
        })
    }

    /// Row-wise samples of `m`, velocities in the path's own time (rows: the path's
    /// samples), at the wall-clock times `at` as wall-clock velocities: linear in the path
    /// parameter, times the slowing $\dot s\,h$.
    pub fn sample_velocity(&self, m: &DMatrix<f64>, at: &[f64]) -> DMatrix<f64> {
        DMatrix::from_fn(at.len(), m.ncols(), |r, c| {
            let (i, w, sd) = self.locate(at[r]);
            ((1.0 - w) * m[(i, c)] + w * m[(i + 1, c)]) * sd * self.step
        })
    }
}

/// The input checks of [`TimeScaling::plan_from`] and [`TimeScaling::plan_bspline`]
/// (`least` samples).
fn check(
    path: &DMatrix<f64>,
    least: usize,
    step: f64,
    speed: &[f64],
    accel: &[f64],
    start: Option<f64>,
) -> Result<(), PipelineError> {
    let (n, d) = (path.nrows(), path.ncols());
    if n < least {
        return Err(PipelineError::invalid(
            "path",
            n,
            format!("at least {least} samples"),
        ));
    }
    if !(step.is_finite() && step > 0.0) {
        return Err(PipelineError::invalid("step", step, "a finite step > 0 s"));
    }
    if speed.len() != d || accel.len() != d {
        return Err(PipelineError::invalid(
            "limits",
            format!("{} speeds and {} accelerations", speed.len(), accel.len()),
            format!("one of each per channel ({d})"),
        ));
    }
    if let Some(k) = path.iter().position(|v| !v.is_finite()) {
        return Err(PipelineError::NonFinite {
            row: k % n,
            col: k / n,
        });
    }
    if let Some(k) = start
        && !(k.is_finite() && k > 0.0)
    {
        return Err(PipelineError::invalid(
            "start",
            k,
            "a finite slowing > 0 of the path's own rate",
        ));
    }
    Ok(())
}

/// The reachability analysis of [`TimeScaling::plan`] with the acceleration limits of sample
/// `i` multiplied by `shrink[i]`, from $x_0$ = `start` (`None`: the largest controllable):
/// the times and rates of the samples.
fn solve(
    path: &DMatrix<f64>,
    step: f64,
    speed: &[f64],
    accel: &[f64],
    shrink: &[f64],
    start: Option<f64>,
    bspline: bool,
) -> Result<(Vec<f64>, Vec<f64>), PipelineError> {
    let (m, d) = (path.nrows(), path.ncols());
    // the plan's samples: the path's (central differences), or the knots of its
    // B-spline, midway between its samples (first differences at the knots, each
    // segment's second difference)
    let n = if bspline { m - 1 } else { m };
    let d1 = |i: usize, j: usize| match i {
        _ if bspline => path[(i + 1, j)] - path[(i, j)],
        0 => path[(1, j)] - path[(0, j)],
        _ if i == n - 1 => path[(n - 1, j)] - path[(n - 2, j)],
        _ => 0.5 * (path[(i + 1, j)] - path[(i - 1, j)]),
    };
    // one-sided at the ends (a DMP starts at rest but accelerating); for the B-spline,
    // the segment from knot i (the last knot: the segment before it)
    let d2 = |i: usize, j: usize| {
        if m < 3 {
            return 0.0;
        }
        let c = if bspline {
            i.min(m - 3) + 1
        } else {
            i.clamp(1, m - 2)
        };
        path[(c + 1, j)] - 2.0 * path[(c, j)] + path[(c - 1, j)]
    };
    // x ≤ cap: never faster than the path's own rate, 1/step samples per second
    let cap = step.powi(-2);
    let mut top = vec![cap; n];
    let shrink = |i: usize| shrink.get(i).copied().unwrap_or(1.0);
    // The acceleration rows (c_u, c_x, ā), |c_u u + c_x x| ≤ ā, of the step from sample
    // i: each limited channel at sample i, (q'_i, q''_i), and at sample i + 1 reached
    // with the same u, (q'_{i+1} + 2 q''_{i+1}, q''_{i+1}) (the interpolation scheme of
    // Pham & Pham 2018, §VI: without it the greedy u may cancel q'' x at one sample
    // only, and the sampled movement chatters past the limit).
    let mut rows: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..d {
            let q1 = d1(i, j);
            if usable(speed[j]) && q1 != 0.0 {
                top[i] = top[i].min((speed[j] / q1).powi(2));
            }
            if usable(accel[j]) {
                // a row that cannot bind for any x ≤ cap and |u| ≤ cap/2 (the range the
                // rate's own bounds leave) is left out: the same plan, sooner
                let binds = |cu: f64, cx: f64, a: f64| (cx.abs() + 0.5 * cu.abs()) * cap > a;
                let (cu, cx, a) = (q1, d2(i, j), accel[j] * shrink(i));
                if binds(cu, cx, a) {
                    rows[i].push((cu, cx, a));
                }
                if i + 1 < n {
                    // the B-spline's segment keeps its own second difference to its end
                    let n2 = if bspline { d2(i, j) } else { d2(i + 1, j) };
                    let n1 = d1(i + 1, j);
                    let (cu, cx, a) = (n1 + 2.0 * n2, n2, accel[j] * shrink(i + 1));
                    if binds(cu, cx, a) {
                        rows[i].push((cu, cx, a));
                    }
                }
            }
        }
    }
    // admissible u of the step from sample i at x (an empty interval has lo > hi)
    let interval = |i: usize, x: f64| -> (f64, f64) {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for &(cu, cx, a) in &rows[i] {
            if cu == 0.0 {
                if (cx * x).abs() > a {
                    return (1.0, -1.0);
                }
                continue;
            }
            let (l, u) = ((-a - cx * x) / cu, (a - cx * x) / cu);
            let (l, u) = if cu > 0.0 { (l, u) } else { (u, l) };
            lo = lo.max(l);
            hi = hi.min(u);
        }
        (lo, hi)
    };
    // the largest x in [0, top] for which `ok` holds (ok(0) holds)
    let largest = |ok: &dyn Fn(f64) -> bool, top: f64| {
        if ok(top) {
            return top;
        }
        let (mut a, mut b) = (0.0, top);
        for _ in 0..BISECTIONS {
            let m = 0.5 * (a + b);
            if ok(m) {
                a = m;
            } else {
                b = m;
            }
        }
        a
    };
    // backward: controllable sets [0, k_i]; the end is free
    let mut k = vec![0.0; n];
    k[n - 1] = largest(
        &|x| {
            let (lo, hi) = interval(n - 1, x);
            lo <= hi
        },
        top[n - 1],
    );
    for i in (0..n - 1).rev() {
        let next = k[i + 1];
        k[i] = largest(
            &|x| {
                let (lo, hi) = interval(i, x);
                lo.max(-0.5 * x) <= hi.min(0.5 * (next - x))
            },
            top[i],
        );
    }
    // forward: the greedy largest admissible u; from a start above the controllable set,
    // the hardest admissible braking until back in it (never below it)
    let mut x = vec![0.0; n];
    x[0] = match start {
        Some(x0) => x0,
        // the spline's start: the fastest from which it need not brake (u = 0
        // admissible): a path that starts at rest has q' ≈ 0 there, so the fastest
        // controllable start would be braked to a standstill at once
        None if bspline => largest(
            &|x| {
                let (lo, hi) = interval(0, x);
                lo <= 0.0 && 0.0 <= hi && x <= k[1.min(n - 1)]
            },
            k[0],
        ),
        None => k[0],
    };
    for i in 0..n - 1 {
        let (lo, hi) = interval(i, x[i]);
        x[i + 1] = if x[i] <= k[i] {
            let u = hi.min(0.5 * (k[i + 1] - x[i])).max(lo.max(-0.5 * x[i]));
            (x[i] + 2.0 * u).clamp(0.0, k[i + 1])
        } else {
            // no u may be admissible here: the lower bound, never accelerating
            let u = lo.min(hi).min(0.0).max(-0.5 * x[i]);
            (x[i] + 2.0 * u).max(k[i + 1])
        };
    }
    let rates: Vec<f64> = x.iter().map(|v| v.sqrt()).collect();
    let mut times = vec![0.0; n];
    for i in 1..n {
        let r = rates[i - 1] + rates[i];
        if r <= 0.0 {
            return Err(PipelineError::invalid(
                "path",
                format!("a standstill forced at sample {i}"),
                "a path the limits let move",
            ));
        }
        times[i] = times[i - 1] + 2.0 / r;
    }
    Ok((times, rates))
}

/// Smallest number of the path's steps between two output samples, in the plan's time, of a
/// planned movement (below it the path is sampled finer, [`upsample`]).
const MIN_STEPS_PER_SAMPLE: f64 = 2.0;
/// Largest refinement of the step of a planned movement's path.
const MAX_REFINEMENT: usize = 16;

/// The finer refinement of the path's step (a divisor of the step, above `refine`) that a
/// plan slowed to `slowest` needs so that `steps_per_sample` of the path's own steps stay at
/// least [`MIN_STEPS_PER_SAMPLE`] steps apart in the plan's time (the output is then never
/// sampled finer than the path, where interpolation would make accelerations of its own);
/// `None` when none is needed or the step is refined [`MAX_REFINEMENT`] times already.
pub(crate) fn finer_refinement(
    slowest: f64,
    steps_per_sample: usize,
    refine: usize,
) -> Option<usize> {
    let per_sample = (steps_per_sample * refine) as f64 * slowest;
    (per_sample < MIN_STEPS_PER_SAMPLE && refine < MAX_REFINEMENT).then(|| {
        ((MIN_STEPS_PER_SAMPLE / (steps_per_sample as f64 * slowest)).ceil() as usize)
            .clamp(refine + 1, MAX_REFINEMENT)
    })
}

/// A plan fit for sampling ([`plan_for_output`]).
pub(crate) struct OutputPlan {
    /// The plan, of the path upsampled `refine` times.
    pub scaling: TimeScaling,
    /// The refinement of the path's step: every other matrix of the path to be sampled by
    /// `scaling` is [`upsample`]d by it.
    pub refine: usize,
    /// The path, upsampled `refine` times.
    pub path: DMatrix<f64>,
    /// The wall-clock time to be sampled (s).
    pub until: f64,
    /// The smallest slowing up to `until`.
    pub slowest: f64,
}

/// [`TimeScaling::plan`] of `path` (its own step `step`, `steps_per_sample` of its steps
/// between two of the `output_rows` output samples), planned again on the path upsampled
/// while [`finer_refinement`] asks for it; `until` gives a plan's wall-clock time to be
/// sampled. Each refinement is checked against the memory budget, counting `width` values
/// per row of the refined path and of the output.
///
/// # Errors
/// As [`TimeScaling::plan`]; a refinement beyond the memory budget.
pub(crate) fn plan_for_output(
    path: &DMatrix<f64>,
    step: f64,
    (steps_per_sample, output_rows, width): (usize, usize, usize),
    (speed, accel): (&[f64], &[f64]),
    until: impl Fn(&TimeScaling) -> f64,
) -> Result<OutputPlan, PipelineError> {
    let mut refine = 1;
    let mut fine = path.clone();
    loop {
        let scaling = TimeScaling::plan(&fine, step / refine as f64, speed, accel)?;
        let t = until(&scaling);
        let slowest = scaling.slowest_until(t);
        let Some(finer) = finer_refinement(slowest, steps_per_sample, refine) else {
            return Ok(OutputPlan {
                scaling,
                refine,
                path: fine,
                until: t,
                slowest,
            });
        };
        refine = finer;
        crate::limits::check_memory(
            ((path.nrows() - 1) * refine + output_rows) as f64 * width as f64,
            || format!("a coupled movement of {output_rows} samples slowed to {slowest:.3}"),
            "; ask for fewer samples or substeps",
        )?;
        fine = upsample(path, refine);
    }
}

/// `m` (rows: samples of a path) with `factor − 1` samples inserted between each two, cubic
/// Hermite in the path parameter with central-difference tangents (the interpolation of
/// [`TimeScaling::sample`]); the original samples are kept exactly.
pub(crate) fn upsample(m: &DMatrix<f64>, factor: usize) -> DMatrix<f64> {
    let n = m.nrows();
    if factor <= 1 || n < 2 {
        return m.clone();
    }
    DMatrix::from_fn((n - 1) * factor + 1, m.ncols(), |r, c| {
        let (i, k) = (r / factor, r % factor);
        if i == n - 1 {
            return m[(n - 1, c)];
        }
        hermite(m, i, k as f64 / factor as f64, c)
    })
}

/// Column `c` of the path `m` (rows: samples; at least 2) the fraction `w` of the way from
/// sample `i` to `i + 1`: cubic Hermite with the central differences (one-sided at the
/// ends) as tangents, so that the interpolation has a continuous first derivative.
fn hermite(m: &DMatrix<f64>, i: usize, w: f64, c: usize) -> f64 {
    let n = m.nrows();
    let tangent = |i: usize| match i {
        0 => m[(1, c)] - m[(0, c)],
        _ if i == n - 1 => m[(n - 1, c)] - m[(n - 2, c)],
        _ => 0.5 * (m[(i + 1, c)] - m[(i - 1, c)]),
    };
    let (w2, w3) = (w * w, w * w * w);
    (2.0 * w3 - 3.0 * w2 + 1.0) * m[(i, c)]
        + (w3 - 2.0 * w2 + w) * tangent(i)
        + (-2.0 * w3 + 3.0 * w2) * m[(i + 1, c)]
        + (w3 - w2) * tangent(i + 1)
}

/// The per-channel speed and acceleration limits of a planned movement of `model`: the
/// demonstrated speeds times the factor of `speed` (unlimited when off) and the
/// demonstrated accelerations times `accel_factor`. Channels the demonstrations never move
/// or accelerate are not limited, as in the envelope: a speed at most $10^{-9}$ of the
/// largest, an acceleration at most $10^{-9}$ of the largest or of the largest speed over
/// the shortest demonstration (demonstrations at constant speed show no acceleration but
/// rounding's).
pub(crate) fn planned_limits(
    model: &LatentDmpModel,
    speed: SpeedLimit,
    accel_factor: f64,
) -> (Vec<f64>, Vec<f64>) {
    let of = |peaks: Vec<f64>, floor: f64, factor: f64| {
        peaks
            .into_iter()
            .map(|p| {
                if p.is_finite() && p > floor {
                    factor * p
                } else {
                    f64::INFINITY
                }
            })
            .collect::<Vec<f64>>()
    };
    let top = |v: &[f64]| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max)
    };
    let speeds = demonstrated_speeds(model);
    let accels = demonstrated_accelerations(model);
    let shortest = model
        .demos
        .iter()
        .map(|d| d.meta.duration)
        .filter(|t| t.is_finite() && *t > 0.0)
        .fold(f64::INFINITY, f64::min);
    let (top_speed, top_accel) = (top(&speeds), top(&accels));
    let accel_floor = 1e-9
        * top_accel.max(if shortest.is_finite() {
            top_speed / shortest
        } else {
            0.0
        });
    let v = match speed {
        SpeedLimit::Demonstrated { factor } => of(speeds, 1e-9 * top_speed, factor),
        SpeedLimit::Off => vec![f64::INFINITY; model.data_dim()],
    };
    (v, of(accels, accel_floor, accel_factor))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Peak |second difference| / limit over the channels of `q` sampled every `dt`.
    fn acc_ratio(q: &DMatrix<f64>, dt: f64, a: &[f64]) -> f64 {
        let mut m: f64 = 0.0;
        for i in 1..q.nrows() - 1 {
            for (j, aj) in a.iter().enumerate() {
                let v = (q[(i + 1, j)] - 2.0 * q[(i, j)] + q[(i - 1, j)]) / (dt * dt);
                m = m.max(v.abs() / aj);
            }
        }
        m
    }

    #[test]
    fn a_path_within_its_limits_keeps_its_own_timing() {
        let n = 201;
        let h = 1.0 / 200.0;
        let path = DMatrix::from_fn(n, 2, |i, j| {
            let t = i as f64 * h;
            (j as f64 + 1.0) * (t * t * (3.0 - 2.0 * t))
        });
        let s = TimeScaling::plan(&path, h, &[10.0, 10.0], &[100.0, 100.0]).unwrap();
        assert!((s.duration() - 1.0).abs() < 1e-12);
        assert!(s.scale().iter().all(|&k| (k - 1.0).abs() < 1e-12));
    }

    #[test]
    fn a_turn_is_slowed_ahead_and_the_limits_hold() {
        // a path with a sharp (smoothed) corner at its own speed, channels limited to half
        // its peak acceleration and 80 % of its speed
        let n = 2001;
        let h = 1e-3;
        let path = DMatrix::from_fn(n, 2, |i, j| {
            let t = i as f64 * h;
            let corner = 0.5 * (1.0 + ((t - 1.0) / 0.02).tanh());
            if j == 0 {
                t * (1.0 - corner) + corner
            } else {
                (t - 1.0) * corner
            }
        });
        let own_acc = acc_ratio(&path, h, &[1.0, 1.0]);
        let (v, a) = ([0.8, 0.8], [0.5 * own_acc, 0.5 * own_acc]);
        let s = TimeScaling::plan(&path, h, &v, &a).unwrap();
        assert!(s.duration() > 2.0, "slowed: {}", s.duration());
        // resampled at 1 ms of wall-clock time
        let at: Vec<f64> = (0..(s.duration() / h) as usize)
            .map(|i| i as f64 * h)
            .collect();
        let q = s.sample(&path, &at);
        assert!(acc_ratio(&q, h, &a) <= 1.02, "{}", acc_ratio(&q, h, &a));
        let mut vmax: f64 = 0.0;
        for i in 1..q.nrows() {
            for j in 0..2 {
                vmax = vmax.max((q[(i, j)] - q[(i - 1, j)]).abs() / h / v[j]);
            }
        }
        assert!(vmax <= 1.0 + 1e-3, "{vmax}");
        // the slowing starts before the corner
        let before = s.locate(0.95 * s.times()[1000]);
        assert!(before.2 * h < 0.99);
        // the velocity samples are the path's own times the rate
        let vel = DMatrix::from_element(n, 1, 1.0);
        let r = s.sample_velocity(&vel, &[0.0, s.times()[1000]]);
        assert!((r[(1, 0)] - s.scale()[1000]).abs() < 1e-9);
    }

    #[test]
    fn a_kink_between_samples_is_planned_within_the_limit() {
        // a velocity reversal of one channel within one sample: the planned second
        // differences at the plan's own times stay within 1 % of the limit
        let n = 401;
        let h = 1e-2;
        let path = DMatrix::from_fn(n, 2, |i, j| {
            let t = i as f64 * h;
            if j == 0 { t } else { (t - 2.0).abs() * 0.5 }
        });
        let a = [1.0, 1.0];
        let s = TimeScaling::plan(&path, h, &[10.0, 10.0], &a).unwrap();
        let t = s.times();
        let mut worst: f64 = 0.0;
        for i in 1..n - 1 {
            let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
            for j in 0..2 {
                let acc = 2.0
                    * ((path[(i + 1, j)] - path[(i, j)]) / h1
                        - (path[(i, j)] - path[(i - 1, j)]) / h0)
                    / (h0 + h1);
                worst = worst.max(acc.abs() / a[j]);
            }
        }
        assert!(worst <= 1.0 + TOLERANCE + 1e-9, "{worst}");
        assert!(s.slowest_until(s.duration()) < 0.5);
    }

    #[test]
    fn upsampling_keeps_the_samples_and_refines_only_when_slowed() {
        let m = DMatrix::from_fn(5, 2, |i, j| (i * i + j) as f64);
        let u = upsample(&m, 4);
        assert_eq!(u.nrows(), 17);
        for i in 0..5 {
            assert_eq!(u.row(4 * i), m.row(i));
        }
        // a straight line stays one
        let line = DMatrix::from_fn(5, 1, |i, _| 2.0 * i as f64);
        assert!((upsample(&line, 3)[(4, 0)] - 8.0 / 3.0).abs() < 1e-12);
        assert_eq!(finer_refinement(1.0, 10, 1), None);
        assert_eq!(finer_refinement(0.1, 10, 1), Some(2));
        assert_eq!(finer_refinement(0.01, 10, 1), Some(MAX_REFINEMENT));
        assert_eq!(finer_refinement(0.0, 10, MAX_REFINEMENT), None);
    }

    #[test]
    fn bad_input_is_named() {
        let p = DMatrix::from_element(1, 1, 0.0);
        assert!(TimeScaling::plan(&p, 0.1, &[1.0], &[1.0]).is_err());
        let p = DMatrix::from_element(3, 1, f64::NAN);
        assert!(matches!(
            TimeScaling::plan(&p, 0.1, &[1.0], &[1.0]),
            Err(PipelineError::NonFinite { .. })
        ));
        let p = DMatrix::from_element(3, 2, 0.0);
        let e = TimeScaling::plan(&p, 0.1, &[1.0], &[1.0]).unwrap_err();
        assert!(e.to_string().contains("limits"), "{e}");
        assert!(TimeScaling::plan(&p, 0.0, &[1.0; 2], &[1.0; 2]).is_err());
    }
}
