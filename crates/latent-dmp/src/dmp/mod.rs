//! Discrete dynamic movement primitives (Table I of Bitzer & Vijayakumar 2009).
//!
//! One transformation system per dimension $j$, all driven by one phase $\xi$:
//!
//! $$\frac{1}{\tau}\dot v = \alpha_v\big(\beta_v (g - z) - v\big) + s\, f(\xi), \qquad
//!   \frac{1}{\tau}\dot z = v, \qquad \frac{1}{\tau}\dot\xi = -\alpha_\xi \xi,$$
//!
//! $$f(\xi) = \xi\,\frac{\sum_{i=1}^n \Psi_i(\xi) w_i}{\sum_i \Psi_i(\xi)}, \qquad
//!   \Psi_i(\xi) = \exp\!\big(-h_i (\xi - c_i)^2\big), \qquad
//!   s = \frac{g - z_0}{g^* - z_0^*},$$
//!
//! where $z_0^*, g^*$ are the first and last demonstrated samples (Table I; the default
//! [`Formulation::TableI`]; the alternative [`Formulation::Hoffmann`] is below). Files:
//! [`phase`](mod@phase) (the
//! canonical system), [`basis`] ($c_i$, $h_i$, regressors), [`derivatives`] (not-a-knot
//! spline, finite differences), [`learn`] (weights), [`projection`] (the cached learn
//! operator), [`integrate`] (RK4), [`response`] (the RK4 map as a linear response, used for
//! fast generation), [`batch`], [`stepwise`], [`serialise`].
//!
//! # Time convention
//! Table I's $\tau$ is a **rate** (1/s). Learning from a demonstration of duration $T^*$ sets
//! $\tau^* = 1/T^*$, so that the phase $\xi(t) = \exp(-\alpha_\xi \tau t)$ — always the
//! analytic solution, never integrated — runs from 1 to $e^{-\alpha_\xi}$ over the demo,
//! whatever its duration. A movement of duration $T$ is the same thing as $\tau = 1/T$
//! ([`Modulation::with_duration`] / [`Modulation::with_tau`]); changing $\tau$ rescales time
//! and nothing else: $\tau = 2\tau^*$ traces the same path in half the time. Internally
//! everything runs in normalised time $u = \tau t \in [0, 1]$, where $v = dz/du$; reported
//! velocities and accelerations are in the caller's time unit ($\dot z = \tau v$,
//! $\ddot z = \tau^2\, dv/du$).
//!
//! # The Hoffmann/Pastor transformation system
//! With [`Formulation::Hoffmann`] (`DmpParams::formulation`) the transformation system is
//! that of Hoffmann, Pastor, Park & Schaal (ICRA 2009) as used by Pastor, Hoffmann, Asfour &
//! Schaal (ICRA 2009),
//!
//! $$\frac{1}{\tau}\dot v = K(g - z) - D v - K(g - z_0)\xi + K f(\xi), \qquad
//!   \frac{1}{\tau}\dot z = v,$$
//!
//! with $K = \alpha_v\beta_v$ and $D = \alpha_v$ (the same spring and damper as Table I, whose
//! $\alpha_v(\beta_v(g - z) - v)$ is $K(g - z) - Dv$), the same phase and basis, and the
//! papers' $\tau\dot x = v$ written in the rate convention below. The forcing term is not
//! scaled: the term $-K(g - z_0)\xi$ removes the start–goal gap from the spring at the start
//! and fades with the phase, so a goal far from the start needs no amplified forcing term.
//! Solved for $f$ on the demonstration (normalised time), the learning target is
//!
//! $$f_{\text{target}} = \frac{z'' + D z'}{K} - (g^* - z) + (g^* - z_0^*)\xi,$$
//!
//! fitted by the same ridge problem. Since the regressors sum to $\xi$ ([`Basis`]), the
//! extra term is representable exactly, and the Hoffmann weights are the Table I weights
//! divided by $K$ plus the fit of $\xi (g^* - z_0^*)^\top$: on the demonstration both systems
//! have the same input and reproduce it equally well.
//!
//! Properties (tested in `tests/dmp_properties.rs`):
//! * **Affine invariance.** The system is linear in $(z, v, z_0, g, f)$ with no
//!   per-dimension factor, so a DMP learned on $A z + b$ (any invertible $A$) and run from
//!   $A z_0 + b$ to $A g + b$ generates exactly $A\,z(t) + b$. Table I is invariant only
//!   under per-dimension (diagonal) scalings and translations: its
//!   $s_j = (g_j - z_{0j})/(g^*_j - z^*_{0j})$ is taken per coordinate, so a rotation of the
//!   coordinates changes the generated movement. Latent coordinates are defined only up to
//!   such a rotation.
//! * **No singular scaling.** Nothing divides by $g^* - z_0^*$, so a dimension with
//!   $g^* = z_0^*$ (or $g = z_0$) needs no special case: the degenerate-dimension fallback
//!   below applies to Table I only, and a Hoffmann DMP reports no degenerate dimensions
//!   ($s = 1$ everywhere, [`Dmp::amplification`]).
//! * **Goal changes.** A goal change $\Delta g$ changes the acceleration by
//!   $\tau^2 K (1 - \xi)\Delta g$, without the amplification $\Delta s\, f$ of Table I
//!   ([`stepwise`]).
//!
//! The system is affine in $(z_0, v_0, g, w)$ for a given phase, so generation uses the
//! same cached responses ([`response`]) with the inputs $K\xi$ (start), $K(1 - \xi)$ (goal)
//! and $K\varphi_i$ (weights); [`integrate::integrate_direct`] is its plain reference.
//!
//! # Learning
//! Velocities and accelerations come from finite differences (7 points by default) or a
//! not-a-knot cubic spline through the samples (non-uniform times allowed; [`derivatives`])
//! unless given. With $s^* = 1$ at the demo,
//! the target forcing is
//! $f_{\text{target}}(t) = \tau^{*-2}\ddot z - \alpha_v(\beta_v(g^* - z) - \dot z/\tau^*)$, and
//! all dimensions share one ridge least-squares problem
//! $W = (\Phi^\top\Phi + \lambda_{\text{eff}} I)^{-1}\Phi^\top F$ ($\Phi_{ki} = \varphi_i(\xi_k)$,
//! one $n\times n$ Cholesky factorisation; [`learn`]). With estimated derivatives the solution
//! is one cached linear operator of the positions ([`projection`]).
//!
//! # Degenerate dimensions
//! When $\lvert g^* - z_0^*\rvert \le \max(\rho\,\text{range}^*, \epsilon)$ (range = max − min
//! of the demonstrated dimension; $\rho$ = `degenerate_rel`, $\epsilon$ = `degenerate_abs`)
//! the plain scaling $s$ would divide by (almost) zero (Table I only; the Hoffmann system has
//! no such division and needs no fallback). Such a dimension is flagged at learn
//! time ([`Dmp::degenerate_dims`], [`Dmp::scaling`]) and uses the fallback
//! [`DegenerateScaling`] instead: a translation ($s = 1$, default) or a stretch by the new gap
//! relative to the demonstrated range, $s = \max(1, \lvert g - z_0\rvert/\text{range}^*)$.
//! Both equal 1 for the demonstration itself, so the reproduction is unaffected.
//!
//! # Generation
//! Output samples are at exactly $t_i = i\,T/(N-1)$, $i = 0, \dots, N-1$, $T = 1/\tau$ (both
//! endpoints, exactly $N$ samples). Classical RK4 with `substeps` steps per output interval
//! evaluates the forcing term at $t$, $t + h/2$, $t + h$ from the analytic phase. The initial
//! state is $z = z_0$, $v = 0$, or $v = s\, v^*(0)$ (the demo's start velocity, scaled like the
//! shape) with [`StartVelocity::Demo`]. Since Table I is linear in $(z, v)$ for a given phase,
//! the RK4 map is affine in $(z_0, v_0, g, s\,w)$; [`Dmp::generate`] therefore evaluates RK4
//! once per sample count on unit inputs ([`response`]) and combines the cached responses per
//! dimension and modulation. [`integrate::integrate_direct`] is the plain per-dimension RK4
//! loop it is tested against.
//!
//! # Error measure
//! $\text{nMSE}(Y, \hat Y) = \frac{1}{d}\sum_j \frac{\frac1N\sum_i (y_{ij}-\hat y_{ij})^2}
//! {\operatorname{var}_i(y_{ij})}$ (population variance; numerically constant dimensions are
//! skipped), see [`eval::nmse`](crate::eval::nmse).
//!
//! # Example
//! ```
//! use latent_dmp::dmp::{Dmp, DmpParams, Modulation};
//! use nalgebra::DMatrix;
//! let times: Vec<f64> = (0..33).map(|i| i as f64 / 32.0 * 2.0).collect();
//! let demo = DMatrix::from_fn(33, 2, |k, j| {
//!     let s = times[k] / 2.0;
//!     let mj = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
//!     (j as f64 + 1.0) * mj + 0.3 * (std::f64::consts::PI * s).sin().powi(3)
//! });
//! let dmp = Dmp::learn(&DmpParams::default(), &times, &demo).unwrap();
//! let repro = dmp.generate(&Modulation::default(), 33).unwrap();
//! assert!(latent_dmp::eval::nmse(&demo, &repro.pos).unwrap() < 1e-5);
//! let moved = dmp
//!     .generate(&Modulation::default().with_goal(vec![0.5, 3.0]).with_duration(1.0), 33)
//!     .unwrap();
//! assert_eq!(moved.times[32], 1.0);
//! ```
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", IEEE-RAS
//!   Humanoids 2009, Table I.
//! * A. J. Ijspeert, J. Nakanishi, S. Schaal, "Learning attractor landscapes for learning motor
//!   primitives", NIPS 2002.
//! * A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor, S. Schaal, "Dynamical movement
//!   primitives: learning attractor models for motor behaviors", Neural Computation 25, 2013.
//! * H. Hoffmann, P. Pastor, D.-H. Park, S. Schaal, "Biologically-inspired dynamical systems
//!   for movement generation: automatic real-time goal adaptation and obstacle avoidance",
//!   IEEE ICRA 2009 (the transformation system of [`Formulation::Hoffmann`]).
//! * P. Pastor, H. Hoffmann, T. Asfour, S. Schaal, "Learning and generalization of motor
//!   skills by learning from demonstration", IEEE ICRA 2009.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::linalg::LinalgError;

pub mod basis;
pub mod batch;
pub mod derivatives;
pub mod integrate;
pub mod learn;
pub mod params;
pub mod phase;
pub mod projection;
pub mod response;
pub mod serialise;
pub mod stepwise;
pub mod weight_response;

pub use basis::Basis;
pub use derivatives::{derivative_operators, finite_difference_derivatives, spline_derivatives};
pub use params::{DegenerateScaling, Derivatives, DmpParams, Formulation};
pub use phase::{phase, time_of_phase};
pub use serialise::FORMAT_VERSION;
pub use stepwise::{
    DEFAULT_ALPHA_G, DmpStepper, GoalScaling, GoalSwitch, State, phase_stop_factor,
};
pub use weight_response::WeightResponse;

/// Errors of DMP learning, generation and loading.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DmpError {
    /// A parameter is out of its range.
    #[error("invalid DMP parameter {name} = {value}: expected {expected}")]
    InvalidParam {
        /// Field name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The demonstration has too few samples.
    #[error("demonstration has {found} samples; at least {min} are needed")]
    TooFewSamples {
        /// Samples given.
        found: usize,
        /// Minimum.
        min: usize,
    },
    /// Times are not strictly increasing.
    #[error("times must be strictly increasing: t[{index}] = {value} follows {previous}")]
    NonMonotonicTimes {
        /// Index of the offending time.
        index: usize,
        /// The time before it.
        previous: f64,
        /// The offending time.
        value: f64,
    },
    /// NaN or infinity in an input.
    #[error("{what} has a non-finite value at row {row}, column {col}")]
    NonFinite {
        /// Which input ("times", "positions", "velocities", "accelerations", "z0", "g").
        what: &'static str,
        /// Row (sample) index.
        row: usize,
        /// Column (dimension) index.
        col: usize,
    },
    /// A matrix has the wrong shape.
    #[error("{what} is {found_rows}x{found_cols}, expected {expected_rows}x{expected_cols}")]
    ShapeMismatch {
        /// Which input.
        what: &'static str,
        /// Expected rows.
        expected_rows: usize,
        /// Expected columns.
        expected_cols: usize,
        /// Rows found.
        found_rows: usize,
        /// Columns found.
        found_cols: usize,
    },
    /// A modulation vector has the wrong length.
    #[error("{what} has {found} entries but the DMP has {expected} dimensions")]
    DimensionMismatch {
        /// "z0" or "g".
        what: &'static str,
        /// Dimension of the DMP.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A modulation or generation setting is out of range.
    #[error("invalid {what} = {value}: expected {expected}")]
    InvalidModulation {
        /// Which setting ("tau", "duration", "samples", "dt").
        what: &'static str,
        /// Offending value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A saved DMP has another format version.
    #[error("DMP file has format_version {found:?} (None: missing); this version reads {expected}")]
    VersionMismatch {
        /// Version in the file (`None` when the field is missing).
        found: Option<u64>,
        /// Version this library reads and writes.
        expected: u32,
    },
    /// A saved DMP could not be parsed or is inconsistent.
    #[error("invalid DMP file: {message}")]
    Format {
        /// Parser message or the violated invariant.
        message: String,
    },
    /// The weight fit failed in the linear-algebra layer.
    #[error("weight fit failed: {0}")]
    Linalg(#[from] LinalgError),
}

/// How the forcing term of one dimension is scaled under modulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scaling {
    /// The paper's $s = (g - z_0)/(g^* - z_0^*)$ (every dimension of a
    /// [`Formulation::Hoffmann`] DMP, which does not scale its forcing term: $s = 1$).
    Gap,
    /// Degenerate dimension, $s = 1$ (translation).
    Translate,
    /// Degenerate dimension, $s = \max(1, \lvert g - z_0\rvert/\text{range}^*)$.
    Range,
}

/// Initial velocity of a generated movement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StartVelocity {
    /// $v(0) = 0$ (default; the movement starts at rest).
    #[default]
    Zero,
    /// $v(0) = s\, v^*(0)$: the demonstration's start velocity, scaled like its shape.
    Demo,
}

/// Start, goal and time scale of a generated movement; `None` fields take the learned values.
///
/// # Example
/// ```
/// use latent_dmp::dmp::Modulation;
/// let m = Modulation::default().with_goal(vec![1.0, 2.0]).with_duration(0.5);
/// assert_eq!(m.tau, Some(2.0));
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Modulation {
    /// Start $z_0$ (default: the demo's first sample $z_0^*$).
    pub z0: Option<Vec<f64>>,
    /// Goal $g$ (default: the demo's last sample $g^*$).
    pub g: Option<Vec<f64>>,
    /// Rate $\tau > 0$ (default $\tau^* = 1/T^*$); the movement lasts $1/\tau$.
    pub tau: Option<f64>,
    /// Initial velocity (default [`StartVelocity::Zero`]).
    pub start_velocity: StartVelocity,
}

impl Modulation {
    /// Set the start $z_0$.
    pub fn with_start(mut self, z0: Vec<f64>) -> Self {
        self.z0 = Some(z0);
        self
    }

    /// Set the goal $g$.
    pub fn with_goal(mut self, g: Vec<f64>) -> Self {
        self.g = Some(g);
        self
    }

    /// Set the rate $\tau$ (1/duration).
    pub fn with_tau(mut self, tau: f64) -> Self {
        self.tau = Some(tau);
        self
    }

    /// Set the duration $T$, i.e. $\tau = 1/T$.
    pub fn with_duration(mut self, duration: f64) -> Self {
        self.tau = Some(1.0 / duration);
        self
    }

    /// Set the initial velocity.
    pub fn with_start_velocity(mut self, v: StartVelocity) -> Self {
        self.start_velocity = v;
        self
    }
}

/// A sampled movement: `N` times and `N × d` positions, velocities, accelerations.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Sample times $t_i = i\,T/(N-1)$.
    pub times: Vec<f64>,
    /// Positions, one row per sample.
    pub pos: DMatrix<f64>,
    /// Velocities $\dot z$.
    pub vel: DMatrix<f64>,
    /// Accelerations $\ddot z$.
    pub acc: DMatrix<f64>,
}

impl Trajectory {
    /// Number of samples `N`.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether the trajectory has no samples.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Dimension `d`.
    pub fn dim(&self) -> usize {
        self.pos.ncols()
    }

    /// Resize to `n × d` (reallocating only when the shape changes).
    pub(crate) fn reshape(&mut self, n: usize, d: usize) {
        if self.times.len() != n {
            self.times.resize(n, 0.0);
        }
        for m in [&mut self.pos, &mut self.vel, &mut self.acc] {
            if m.shape() != (n, d) {
                *m = DMatrix::zeros(n, d);
            }
        }
    }
}

/// A learned discrete DMP: weights, demonstrated start/goal/rate and per-dimension scaling.
///
/// Build with [`Dmp::learn`]; generate with [`Dmp::generate`], [`Dmp::generate_into`],
/// [`Dmp::generate_batch`] or step with [`Dmp::stepper`]; save with [`Dmp::to_json`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(into = "serialise::DmpFile", try_from = "serialise::DmpFile")]
pub struct Dmp {
    pub(crate) params: DmpParams,
    pub(crate) basis: Basis,
    /// `n × d`, column `j` the weights of dimension `j`.
    pub(crate) weights: DMatrix<f64>,
    pub(crate) start: Vec<f64>,
    pub(crate) goal: Vec<f64>,
    pub(crate) range: Vec<f64>,
    pub(crate) scaling: Vec<Scaling>,
    /// $v^*(0) = dz/du$ at the start of the demo (normalised time).
    pub(crate) start_velocity: Vec<f64>,
    pub(crate) tau: f64,
    pub(crate) cache: response::ResponseCache,
}

impl Dmp {
    /// Parameters used to learn this DMP.
    pub fn params(&self) -> &DmpParams {
        &self.params
    }

    /// The basis functions.
    pub fn basis(&self) -> &Basis {
        &self.basis
    }

    /// Dimension $d$.
    pub fn dim(&self) -> usize {
        self.start.len()
    }

    /// Weights, `n × d` (column `j` belongs to dimension `j`).
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.weights
    }

    /// Demonstrated start $z_0^*$.
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// Demonstrated goal $g^*$.
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }

    /// Demonstrated rate $\tau^* = 1/T^*$.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// Demonstrated duration $T^* = 1/\tau^*$.
    pub fn duration(&self) -> f64 {
        1.0 / self.tau
    }

    /// Demonstrated range (max − min) per dimension.
    pub fn range(&self) -> &[f64] {
        &self.range
    }

    /// Scaling rule of each dimension.
    pub fn scaling(&self) -> &[Scaling] {
        &self.scaling
    }

    /// Indices of the dimensions that were found degenerate at learn time (Table I; a
    /// [`Formulation::Hoffmann`] DMP has none: it needs no fallback).
    pub fn degenerate_dims(&self) -> Vec<usize> {
        (0..self.dim())
            .filter(|&j| self.scaling[j] != Scaling::Gap)
            .collect()
    }

    /// The demonstration's start velocity $\dot z^*(0)$ (caller's time unit).
    pub fn demo_start_velocity(&self) -> Vec<f64> {
        self.start_velocity.iter().map(|v| v * self.tau).collect()
    }

    /// Forcing-term scale $s_j$ of every dimension under `m` (Table I; always 1 for
    /// [`Formulation::Hoffmann`], whose forcing term is not scaled).
    ///
    /// # Example
    /// ```
    /// # use latent_dmp::dmp::{Dmp, DmpParams, Modulation};
    /// # use nalgebra::DMatrix;
    /// let times: Vec<f64> = (0..10).map(|i| i as f64).collect();
    /// let demo = DMatrix::from_fn(10, 1, |k, _| (k as f64 / 9.0).powi(2));
    /// let dmp = Dmp::learn(&DmpParams::default(), &times, &demo).unwrap();
    /// let s = dmp.amplification(&Modulation::default().with_goal(vec![2.0])).unwrap();
    /// assert!((s[0] - 2.0).abs() < 1e-12);
    /// ```
    pub fn amplification(&self, m: &Modulation) -> Result<Vec<f64>, DmpError> {
        self.check_modulation(m)?;
        Ok((0..self.dim()).map(|j| self.resolve(m, j).2).collect())
    }

    /// Validate the lengths and values of a modulation; returns $\tau$.
    pub(crate) fn check_modulation(&self, m: &Modulation) -> Result<f64, DmpError> {
        let d = self.dim();
        for (what, v) in [("z0", &m.z0), ("g", &m.g)] {
            if let Some(v) = v {
                if v.len() != d {
                    return Err(DmpError::DimensionMismatch {
                        what,
                        expected: d,
                        found: v.len(),
                    });
                }
                if let Some(col) = v.iter().position(|x| !x.is_finite()) {
                    return Err(DmpError::NonFinite { what, row: 0, col });
                }
            }
        }
        let tau = m.tau.unwrap_or(self.tau);
        if !(tau.is_finite() && tau > 0.0) {
            return Err(DmpError::InvalidModulation {
                what: "tau",
                value: tau,
                expected: "a finite rate > 0 (duration = 1/tau)",
            });
        }
        Ok(tau)
    }

    /// $(z_0, g, s, v_0)$ of dimension `j` under a checked modulation ($v_0$ normalised).
    #[inline]
    pub(crate) fn resolve(&self, m: &Modulation, j: usize) -> (f64, f64, f64, f64) {
        let z0 = m.z0.as_ref().map_or(self.start[j], |v| v[j]);
        let g = m.g.as_ref().map_or(self.goal[j], |v| v[j]);
        let s = self.scale_of(j, z0, g);
        let v0 = match m.start_velocity {
            StartVelocity::Zero => 0.0,
            StartVelocity::Demo => s * self.start_velocity[j],
        };
        (z0, g, s, v0)
    }

    /// Forcing-term scale $s_j$ of dimension `j` for start `z0` and goal `g`.
    #[inline]
    pub(crate) fn scale_of(&self, j: usize, z0: f64, g: f64) -> f64 {
        if self.params.formulation == Formulation::Hoffmann {
            return 1.0;
        }
        match self.scaling[j] {
            Scaling::Gap => (g - z0) / (self.goal[j] - self.start[j]),
            Scaling::Translate => 1.0,
            Scaling::Range => {
                if self.range[j] > self.params.degenerate_abs {
                    ((g - z0).abs() / self.range[j]).max(1.0)
                } else {
                    1.0
                }
            }
        }
    }
}
