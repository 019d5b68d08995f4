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
//! | `derivatives` | [`Derivatives::RepeatedGradient`] | velocity/acceleration estimator of `learn` |
//! | `formulation` | [`Formulation::TableI`] | transformation system ([`Formulation`]; see [`super`]) |
//!
//! Why $\alpha_\xi = -\ln 0.01$: the forcing term carries the factor $\xi$, so at the end of
//! the demonstration it keeps 1 % of its authority. A faster decay (the common
//! $\alpha_\xi = 25/3$, $\xi(T^*) = 2.4\cdot 10^{-4}$) needs weights ~40× larger to represent
//! a demo that is not exactly at rest at its end, which worsens the conditioning of the
//! least-squares problem; a slower one leaves a large forcing term after $T^*$.
//!
//! ## Why the repeated gradient, 20 basis functions and $\rho = 0.8$
//!
//! The DMP exists to be *modulated*: learned on one demonstration and run to another start
//! and goal. The defaults are chosen on that measure — Table II's $e_m^{JS}$ of every fitted
//! punch model of `reproduce` (the study of [`crate::experiments::dmp_sensitivity`], in the
//! report and in `results.json` under `dmp_sensitivity`) — and not on the reproduction of the
//! demonstration itself. Measured (seed 1, the 34 fitted models of Table II; SS-GPLVM columns
//! are the six initialisations' mean $e_m^{JS}$; "standard" is the mean over GPLVM,
//! back-constrained GPLVM and GPDM × six inits; "smooth" the worst reproduction nMSE of 16
//! smooth synthetic 57 × 33 demonstrations, tests/dmp_properties.rs):
//!
//! | derivatives | n = 10 | 15 | 20 | 30 | 50 | SS inits ≤ 0.1 (n = 20) | standard (n = 20) | smooth |
//! |---|---|---|---|---|---|---|---|---|
//! | repeated gradient (default) | 0.148 | 0.150 | **0.149** | 0.150 | 0.149 | 4 of 6 | 0.875 | 3.6e-4 |
//! | Savitzky–Golay 7/3 | 0.150 | 0.152 | 0.153 | 0.153 | 0.153 | 3 | 0.873 | 1.3e-3 |
//! | central differences | 0.165 | 0.164 | 0.160 | 0.165 | 0.166 | 3 | 0.879 | 1.5e-4 |
//! | not-a-knot spline | 0.177 | 0.176 | 0.169 | 0.180 | 0.186 | 1 | 0.877 | 1.7e-5 |
//! | 5-point differences | 0.199 | 0.191 | 0.181 | 0.184 | 0.187 | 1 | 0.886 | 1.3e-6 |
//! | 7-point differences (earlier default) | 0.317 | 0.281 | 0.255 | 0.246 | 0.252 | 0 | 0.912 | 4.3e-7 |
//!
//! The ranking is the same at every basis size and for the standard methods, and it is the
//! *inverse* of the ranking on smooth demonstrations: the more accurate a stencil on smooth
//! data, the larger its gain on the sample-to-sample wiggles of a fitted latent trajectory
//! (the 7-point stencil's one-sided end rows most of all), which the forcing term learns and
//! the modulation factor $s = (g - z_0)/(g^* - z_0^*)$ stretches. The repeated gradient —
//! NumPy's `gradient` applied twice, as the common DMP libraries do — is blind to the
//! highest frequency and wins on the measure the DMP is for, at a reproduction nMSE of
//! $4\cdot 10^{-4}$ on smooth data (the 7-point stencil stays available for accurate
//! reproduction, [`Derivatives::FiniteDifference`]). The number of basis functions barely
//! matters between 10 and 50 (±1 %), nor do the RK4 substeps (1–8); the width overlap and the
//! degenerate threshold are swept in the study too. So the paper's "a wide range of choices
//! gives good results" holds for $n$, $\rho$ and the integrator, and does not hold for the
//! derivative estimator, which alone moves the SS-GPLVM's modulation error by 1.7×.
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

/// The transformation system of a [`Dmp`](super::Dmp) (see the [module docs](super) for the
/// equations).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Formulation {
    /// Table I of Bitzer & Vijayakumar (2009): the forcing term scaled by
    /// $s = (g - z_0)/(g^* - z_0^*)$ per dimension (default; the paper's experiments).
    #[default]
    TableI,
    /// Hoffmann, Pastor, Park & Schaal (2009): the forcing term unscaled, the start–goal
    /// gap removed along the phase, $K(g - z) - Dv - K(g - z_0)\xi + K f(\xi)$; invariant
    /// under invertible affine maps of the coordinates, no division by $g^* - z_0^*$.
    Hoffmann,
}

impl Formulation {
    /// Whether this is the default ([`Formulation::TableI`]; such parameters are written
    /// without the field, as before it existed).
    pub fn is_table_i(&self) -> bool {
        *self == Self::TableI
    }

    /// Name used on the command line and in Python: `table-i` or `hoffmann`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::TableI => "table-i",
            Self::Hoffmann => "hoffmann",
        }
    }
}

impl std::str::FromStr for Formulation {
    type Err = String;
    /// Parse a [`Formulation::name`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "table-i" => Ok(Self::TableI),
            "hoffmann" => Ok(Self::Hoffmann),
            _ => Err(format!(
                "unknown DMP formulation '{s}': expected table-i (the paper's Table I) or hoffmann \
                 (Hoffmann et al. 2009)"
            )),
        }
    }
}

/// How [`Dmp::learn`](super::Dmp::learn) estimates velocities and accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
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
    /// Second-order central differences: three-point centred stencils inside, second-order
    /// one-sided stencils at the ends ([`super::derivatives`]).
    CentralDifference,
    /// NumPy's `gradient(·, edge_order=2)` applied twice, $D_2 = D_1 D_1$ (the estimator of
    /// DMP libraries that differentiate with `np.gradient`). The default (see the module
    /// docs for why).
    #[default]
    RepeatedGradient,
    /// Savitzky–Golay smoothing differentiator: derivatives of the local least-squares
    /// polynomial of degree `order` over `window` samples.
    SavitzkyGolay {
        /// Samples per local fit, `order + 2 ..= 1001`.
        window: usize,
        /// Polynomial degree, `2 ..= 10`.
        order: usize,
    },
}

impl Derivatives {
    /// Short name used in reports and on the command line: `spline`, `fd7`, `central`,
    /// `gradient2`, `sg7-3`.
    pub fn name(&self) -> String {
        match *self {
            Self::Spline => "spline".into(),
            Self::FiniteDifference { points } => format!("fd{points}"),
            Self::CentralDifference => "central".into(),
            Self::RepeatedGradient => "gradient2".into(),
            Self::SavitzkyGolay { window, order } => format!("sg{window}-{order}"),
        }
    }
}

impl std::str::FromStr for Derivatives {
    type Err = String;
    /// Parse a [`Derivatives::name`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || {
            format!(
                "unknown derivative estimator '{s}': expected spline, central, gradient2, fdP \
                 (P >= 3 points) or sgW-O (window W, polynomial order O)"
            )
        };
        match s {
            "spline" => return Ok(Self::Spline),
            "central" => return Ok(Self::CentralDifference),
            "gradient2" => return Ok(Self::RepeatedGradient),
            _ => {}
        }
        if let Some(p) = s.strip_prefix("fd") {
            return p
                .parse()
                .map(|points| Self::FiniteDifference { points })
                .map_err(|_| bad());
        }
        if let Some((w, o)) = s.strip_prefix("sg").and_then(|r| r.split_once('-')) {
            return match (w.parse(), o.parse()) {
                (Ok(window), Ok(order)) => Ok(Self::SavitzkyGolay { window, order }),
                _ => Err(bad()),
            };
        }
        Err(bad())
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
    /// Derivative estimator of [`Dmp::learn`](super::Dmp::learn) (default
    /// [`Derivatives::RepeatedGradient`]).
    pub derivatives: Derivatives,
    /// Transformation system (default [`Formulation::TableI`]; not written when default, so
    /// files of Table I DMPs are unchanged).
    #[serde(skip_serializing_if = "Formulation::is_table_i")]
    pub formulation: Formulation,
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
            formulation: Formulation::TableI,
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
        match self.derivatives {
            Derivatives::FiniteDifference { points } if !(3..=1001).contains(&points) => {
                return bad(
                    "derivatives.points",
                    points as f64,
                    "a stencil of 3..=1001 points",
                );
            }
            Derivatives::SavitzkyGolay { order, .. } if !(2..=10).contains(&order) => {
                return bad("derivatives.order", order as f64, "a degree in 2..=10");
            }
            Derivatives::SavitzkyGolay { window, order }
                if !(order + 2..=1001).contains(&window) =>
            {
                return bad(
                    "derivatives.window",
                    window as f64,
                    "order + 2 ..= 1001 samples",
                );
            }
            _ => {}
        }
        Ok(())
    }
}
