//! Parameters of a discrete DMP, with documented defaults and validation.
//!
//! | field | default | meaning |
//! |---|---|---|
//! | `n_basis` | 20 | number $n$ of basis functions $\Psi_i$ |
//! | `alpha_v` | 25 | $\alpha_v$, damping of the transformation system |
//! | `beta_v` | 6.25 | $\beta_v = \alpha_v / 4$ (critical damping) |
//! | `alpha_xi` | $-\ln 0.01 \approx 4.605$ | $\alpha_\xi$: the phase falls from 1 to $0.01$ over the demo |
//! | `width_overlap` | 0.8 | $\rho$ in $h_i = -4 \ln\rho / (c_{i+1} - c_i)^2$ |
//! | `ridge` | $10^{-9}$ | relative ridge $\lambda$: $\lambda_{\text{eff}} = \lambda \operatorname{tr}(\Phi^\top\Phi)/n$ |
//! | `substeps` | 4 | RK4 steps per output interval |
//! | `degenerate_rel` | $10^{-2}$ | a dimension is degenerate when $\lvert g^* - z_0^*\rvert \le \max(\text{rel}\cdot\text{range}, \text{abs})$ |
//! | `degenerate_abs` | $10^{-10}$ | absolute floor of that test (constant dimensions) |
//! | `degenerate_scaling` | [`DegenerateScaling::Translate`] | the scaling used by degenerate dimensions |
//! | `derivatives` | 7-point finite differences | velocity/acceleration estimator of `learn` |
//!
//! Why $\alpha_\xi = -\ln 0.01$: the forcing term carries the factor $\xi$, so at the end of
//! the demonstration it keeps 1 % of its authority. A faster decay (the common
//! $\alpha_\xi = 25/3$, $\xi(T^*) = 2.4\cdot 10^{-4}$) needs weights ~40× larger to represent
//! a demo that is not exactly at rest at its end, which worsens the conditioning of the
//! least-squares problem; a slower one leaves a large forcing term after $T^*$.
//!
//! Why $\rho = 0.8$ and 7-point finite differences: on smooth random 57-dimensional,
//! 33-sample demonstrations (tests/dmp_properties.rs) the reproduction nMSE is 1.7e-5 with the
//! cubic spline and $\rho = 0.5$, 1.3e-5 with the spline and $\rho = 0.8$, and 3e-7 with 7-point
//! differences and $\rho = 0.8$ (1.4e-7 with exact derivatives). The $O(\Delta^2)$ error of
//! the spline's second derivative dominates; broader basis functions make the forcing term
//! between samples well determined by the samples. High-order differences amplify noise:
//! smooth noisy data first, or use [`Derivatives::Spline`].
//!
//! Why `degenerate_rel` = 1 %: with the plain scaling a non-degenerate dimension is stretched
//! by $s = (g - z_0)/(g^* - z_0^*)$; the test bounds that stretch to at most
//! $100 \cdot \lvert g - z_0 \rvert / \text{range}$, while the near-degenerate
//! dimensions that occur in practice (a nearly closed loop, gap $10^{-3}$ of the range) are
//! caught with margin.
//!
//! # References
//! * A. J. Ijspeert, J. Nakanishi, S. Schaal, "Learning attractor landscapes for learning motor
//!   primitives", NIPS 2002.
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids 2009,
//!   Table I.

use serde::{Deserialize, Serialize};

use super::DmpError;

/// Scaling used by dimensions whose demonstrated start and goal (nearly) coincide.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DegenerateScaling {
    /// $s = 1$: the learned shape is moved with the new start, never stretched.
    #[default]
    Translate,
    /// $s = \max(1, \lvert g - z_0 \rvert / \text{range}^*)$: the shape is stretched by the
    /// new gap relative to the demonstrated range of the dimension, never shrunk.
    Range,
}

/// How [`Dmp::learn`](super::Dmp::learn) estimates velocities and accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Derivatives {
    /// Not-a-knot cubic spline ([`super::spline_derivatives`]; second derivatives
    /// $O(\Delta^2)$).
    Spline,
    /// Finite differences on `points` consecutive samples with Fornberg weights
    /// ([`super::finite_difference_derivatives`]; second derivatives $O(\Delta^{p-2})$).
    FiniteDifference {
        /// Stencil width $p \ge 3$.
        points: usize,
    },
}

impl Default for Derivatives {
    fn default() -> Self {
        Self::FiniteDifference { points: 7 }
    }
}

/// Parameters of [`Dmp`](super::Dmp) learning and integration. See the module docs for the
/// defaults and their justification.
///
/// # Example
/// ```
/// use latent_dmp::dmp::DmpParams;
/// let p = DmpParams { n_basis: 30, ..DmpParams::default() };
/// assert!(p.validate().is_ok());
/// assert!(DmpParams { alpha_v: -1.0, ..p }.validate().is_err());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DmpParams {
    /// Number of basis functions $n \ge 1$ (default 20).
    pub n_basis: usize,
    /// $\alpha_v > 0$ (default 25).
    pub alpha_v: f64,
    /// $\beta_v > 0$ (default $\alpha_v / 4 = 6.25$, critical damping).
    pub beta_v: f64,
    /// $\alpha_\xi > 0$ (default $-\ln 0.01$, so that $\xi(T^*) = 0.01$).
    pub alpha_xi: f64,
    /// Overlap $\rho \in (0, 1)$ of neighbouring basis functions (default 0.8).
    pub width_overlap: f64,
    /// Relative ridge $\lambda \ge 0$ of the weight fit (default $10^{-9}$).
    pub ridge: f64,
    /// RK4 steps per output interval, $\ge 1$ (default 4).
    pub substeps: usize,
    /// Relative degeneracy threshold $\ge 0$ (default $10^{-2}$).
    pub degenerate_rel: f64,
    /// Absolute degeneracy floor $\ge 0$ (default $10^{-10}$).
    pub degenerate_abs: f64,
    /// Scaling of degenerate dimensions (default [`DegenerateScaling::Translate`]).
    pub degenerate_scaling: DegenerateScaling,
    /// Derivative estimator of [`Dmp::learn`](super::Dmp::learn) (default 7-point finite
    /// differences).
    pub derivatives: Derivatives,
}

impl Default for DmpParams {
    fn default() -> Self {
        Self {
            n_basis: 20,
            alpha_v: 25.0,
            beta_v: 6.25,
            alpha_xi: -(0.01f64).ln(),
            width_overlap: 0.8,
            ridge: 1e-9,
            substeps: 4,
            degenerate_rel: 1e-2,
            degenerate_abs: 1e-10,
            degenerate_scaling: DegenerateScaling::Translate,
            derivatives: Derivatives::default(),
        }
    }
}

impl DmpParams {
    /// Largest accepted `n_basis` (a bound on the work a model file can ask for; far above
    /// any useful basis for demonstrations of a few hundred samples).
    pub const MAX_BASIS: usize = 10_000;
    /// Largest accepted `substeps` (RK4 with 4 substeps is already exact to ~1e-10 on
    /// the DMP's smooth dynamics).
    pub const MAX_SUBSTEPS: usize = 1_000;

    /// Check every field; the first violation is returned as [`DmpError::InvalidParam`].
    pub fn validate(&self) -> Result<(), DmpError> {
        let bad = |name: &'static str, value: f64, expected: &'static str| {
            Err(DmpError::InvalidParam {
                name,
                value,
                expected,
            })
        };
        if !(1..=Self::MAX_BASIS).contains(&self.n_basis) {
            return bad("n_basis", self.n_basis as f64, "an integer in 1..=10000");
        }
        if !(1..=Self::MAX_SUBSTEPS).contains(&self.substeps) {
            return bad("substeps", self.substeps as f64, "an integer in 1..=1000");
        }
        for (name, v) in [
            ("alpha_v", self.alpha_v),
            ("beta_v", self.beta_v),
            ("alpha_xi", self.alpha_xi),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v, "a finite value > 0");
            }
        }
        if !(self.width_overlap.is_finite() && self.width_overlap > 0.0 && self.width_overlap < 1.0)
        {
            return bad("width_overlap", self.width_overlap, "a value in (0, 1)");
        }
        for (name, v) in [
            ("ridge", self.ridge),
            ("degenerate_rel", self.degenerate_rel),
            ("degenerate_abs", self.degenerate_abs),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "a finite value >= 0");
            }
        }
        if let Derivatives::FiniteDifference { points } = self.derivatives
            && points < 3
        {
            return bad(
                "derivatives.points",
                points as f64,
                "a stencil of >= 3 points",
            );
        }
        Ok(())
    }
}
