//! Transforms of positive parameters to unconstrained optimisation variables.
//!
//! * [`Transform::Exp`] (GPmat `expTransform`, the default of current GPmat):
//!   $\theta = e^{a}$ with $a$ clamped to $[-36, 36]$, $a = \log\theta$,
//!   $d\theta/da = \theta$.
//! * [`Transform::SoftPlus`] (GPmat `negLogLogitTransform`, the default of KERN ≤ 0.163 and of
//!   GPy's `Logexp`): $\theta = \log(1 + e^{a})$ ($\theta = a$ for $a > 36$,
//!   $\theta = \varepsilon$ for $a < -36$), $a = \log(e^\theta - 1)$,
//!   $d\theta/da = 1 - e^{-\theta}$.
//!
//! As in GPmat the gradient factor is evaluated at the (clamped) parameter value, so inside
//! the clamped regions it is not the derivative of the clamped map.
//!
//! # References
//! * GPmat `optimi/expTransform.m`, `optimi/negLogLogitTransform.m`,
//!   `optimi/optimiDefaultConstraint.m`.

use serde::{Deserialize, Serialize};

/// Clamp of the unconstrained variable used by both transforms.
pub const TRANSFORM_LIMIT: f64 = 36.0;

/// How a positive parameter is mapped to an unconstrained optimisation variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Transform {
    /// $\theta = e^a$ (GPmat `exp`, default).
    #[default]
    Exp,
    /// $\theta = \log(1 + e^a)$ (GPmat `negLogLogit`, GPy `Logexp`).
    SoftPlus,
}

impl Transform {
    /// Unconstrained variable → parameter ($a \mapsto \theta$).
    ///
    /// ```
    /// use latent_dmp::gp::Transform;
    /// let t = Transform::SoftPlus;
    /// assert!((t.to_param(t.to_unconstrained(0.3)) - 0.3).abs() < 1e-14);
    /// ```
    pub fn to_param(self, a: f64) -> f64 {
        match self {
            Transform::Exp => a.clamp(-TRANSFORM_LIMIT, TRANSFORM_LIMIT).exp(),
            Transform::SoftPlus => {
                if a > TRANSFORM_LIMIT {
                    a
                } else if a < -TRANSFORM_LIMIT {
                    f64::EPSILON
                } else {
                    a.exp().ln_1p()
                }
            }
        }
    }

    /// Parameter → unconstrained variable ($\theta \mapsto a$).
    pub fn to_unconstrained(self, theta: f64) -> f64 {
        match self {
            Transform::Exp => theta.ln(),
            Transform::SoftPlus => {
                if theta > TRANSFORM_LIMIT {
                    theta
                } else {
                    theta.exp_m1().ln()
                }
            }
        }
    }

    /// $d\theta / da$ expressed through $\theta$ (GPmat's `gradfact`).
    pub fn grad_factor(self, theta: f64) -> f64 {
        match self {
            Transform::Exp => theta,
            Transform::SoftPlus => -(-theta).exp_m1(),
        }
    }
}
