//! The KUKA LWR 4+ (product version of the DLR LWR-III): a 7-DoF S-R-S arm.
//!
//! # Forward kinematics
//!
//! Standard Denavit–Hartenberg parameters (metres, radians; base at the base link, the
//! flange as tool):
//!
//! | i | a | α | d | θ |
//! |---|---|---|---|---|
//! | 1 | 0 | +π/2 | $d_{bs}$ = 0.3105 | $q_1$ |
//! | 2 | 0 | −π/2 | 0 | $q_2$ |
//! | 3 | 0 | −π/2 | $d_{se}$ = 0.400 | $q_3$ |
//! | 4 | 0 | +π/2 | 0 | $q_4$ |
//! | 5 | 0 | +π/2 | $d_{ew}$ = 0.390 | $q_5$ |
//! | 6 | 0 | −π/2 | 0 | $q_6$ |
//! | 7 | 0 | 0 | $d_{wf}$ = 0.078 | $q_7$ |
//!
//! ${}^{i-1}T_i = R_z(\theta_i)\, T_z(d_i)\, T_x(a_i)\, R_x(\alpha_i)$ and
//! ${}^0T_i = {}^0T_1 \cdots {}^{i-1}T_i$ ([`Lwr4::link_frames`], [`Lwr4::flange`]).
//! At $q = 0$ the arm points straight up, the flange at $d_{bs} + d_{se} + d_{ew} + d_{wf}$
//! = 1.1785 m. The axes of joints 1–3 meet in the shoulder
//! $S = (0, 0, d_{bs})$ (origin of frame 1), joint 4 sits in the elbow $E$ (origin of
//! frame 3), the axes of joints 5–7 meet in the wrist $W$ (origin of frame 5), and the
//! flange is $p = W + d_{wf}\, z_7$.
//!
//! # Jacobian
//!
//! The geometric Jacobian ([`Lwr4::jacobian`]) maps $\dot q$ to the flange twist
//! $(v, \omega)$ in the base frame: column $i$ is
//! $\big(z_{i-1} \times (p - o_{i-1}),\; z_{i-1}\big)$, with $z_{i-1}$, $o_{i-1}$ the axis and
//! origin of frame $i-1$.
//!
//! # Inverse kinematics with a fixed swivel angle
//!
//! The redundancy is the rotation of the elbow about the shoulder–wrist line. Following
//! Shimizu et al. (2008) it is parametrised by the **swivel (arm) angle** $\psi$: the angle,
//! measured right-handedly about $u = (W - S)/\lVert W - S \rVert$, from the **reference
//! plane** to the arm plane $(S, E, W)$. The reference plane is the arm plane of the same
//! wrist point with $q_3 = 0$, which for this kinematic structure is the vertical plane
//! through $S$ and $W$ (it contains the base $z$ axis). Its in-plane direction is
//! $v = \dfrac{e_z - (e_z^\top u) u}{\lVert e_z - (e_z^\top u) u \rVert}$, so $\psi = 0$ puts
//! the elbow *above* the shoulder–wrist line in the vertical plane and
//! $\psi = \operatorname{atan2}(e_\perp^\top (u \times v),\; e_\perp^\top v)$ with
//! $e_\perp = (I - u u^\top)(E - S)$ ([`Lwr4::swivel_angle`]). It is undefined when $u$ is
//! parallel to $e_z$ ([`Singularity::ReferencePlane`](super::Singularity::ReferencePlane)).
//!
//! Given the flange pose $(R, p)$, $\psi$ and the three configuration signs of
//! [`ArmConfiguration`] ([`Lwr4::inverse`]):
//!
//! 1. $W = p - d_{wf} R e_z$, $L = \lVert W - S \rVert$,
//!    $\cos q_4 = \dfrac{L^2 - d_{se}^2 - d_{ew}^2}{2 d_{se} d_{ew}}$,
//!    $q_4 = \sigma_4 \arccos(\cdot)$ (unreachable when $|\cos q_4| > 1$).
//! 2. The elbow lies on the circle of centre $S + a u$, radius $r$,
//!    $a = \dfrac{d_{se}^2 - d_{ew}^2 + L^2}{2L}$, $r = \sqrt{d_{se}^2 - a^2}$:
//!    $E = S + a u + r(\cos\psi\, v + \sin\psi\, u \times v)$.
//! 3. Shoulder: $z_2 = (E - S)/d_{se} = (-c_1 s_2, -s_1 s_2, c_2)$, so
//!    $q_2 = \sigma_2 \arccos z_{2,z}$, $q_1 = \operatorname{atan2}(-z_{2,y}/s_2, -z_{2,x}/s_2)$.
//! 4. ${}^0R_2^\top (W - S) = (d_{ew} s_4 c_3,\; d_{ew} s_4 s_3,\; d_{se} + d_{ew} c_4)$ gives
//!    $q_3 = \operatorname{atan2}$ of the first two components divided by $d_{ew} s_4$.
//! 5. Wrist: $M = {}^0R_4^\top R = R_z(q_5) R_x(\tfrac{\pi}{2}) R_z(q_6) R_x(-\tfrac{\pi}{2})
//!    R_z(q_7)$ has third column $(-c_5 s_6, -s_5 s_6, c_6)$ and third row
//!    $(s_6 c_7, -s_6 s_7, c_6)$: $q_6 = \sigma_6 \arccos M_{33}$,
//!    $q_5 = \operatorname{atan2}(-M_{23}/s_6, -M_{13}/s_6)$,
//!    $q_7 = \operatorname{atan2}(-M_{32}/s_6, M_{31}/s_6)$.
//!
//! The signs $\sigma_2, \sigma_4, \sigma_6$ (the global configuration parameters
//! $GC_2, GC_4, GC_6$ of Shimizu et al.) select one of the eight solutions; each other
//! solution is reached by flipping a sign and turning its two neighbouring roll joints by
//! $\pi$: shoulder $(q_1, q_2, q_3) \to (q_1 + \pi, -q_2, q_3 + \pi)$, elbow
//! $(q_3, q_4, q_5) \to (q_3 + \pi, -q_4, q_5 + \pi)$, wrist
//! $(q_5, q_6, q_7) \to (q_5 + \pi, -q_6, q_7 + \pi)$ (angles wrapped to $(-\pi, \pi]$). Fixing $\psi$ and the signs makes the
//! map pose ↦ $q$ a function, continuous away from the singularities $s_2 = 0$, $s_4 = 0$,
//! $s_6 = 0$, $u \parallel e_z$ (where an error is returned) and from the $\pm\pi$ wrap of
//! $q_1, q_3, q_5, q_7$ (outside the joint limits anyway).
//!
//! # Joint limits
//!
//! Hard limits ±170° (joints 1, 3, 5, 7) and ±120° (joints 2, 4, 6); soft limits 10° inside
//! ([`JointLimits`]).
//!
//! # Example
//! ```
//! use latent_dmp::kinematics::lwr::{IkParams, JointVector, Lwr4};
//! let robot = Lwr4::default();
//! let q = JointVector::from([0.2, -0.6, 0.3, 1.2, -0.4, -0.9, 0.5]);
//! let pose = robot.flange(&q);
//! let psi = robot.swivel_angle(&q).unwrap();
//! let ik = IkParams { swivel: psi, ..IkParams::default() };
//! let back = robot.inverse(&pose, &ik).unwrap();
//! assert!((back - q).amax() < 1e-9);
//! ```
//!
//! # References
//!
//! - M. Shimizu, H. Kakuya, W.-K. Yoon, K. Kitagaki, K. Kosuge, "Analytical inverse
//!   kinematic computation for 7-DOF redundant manipulators with joint limits and its
//!   application to redundancy resolution", IEEE Transactions on Robotics 24(5),
//!   pp. 1131–1142, 2008.
//! - DH table: `kuka_lwr.urdf.xacro` of the CentroEPiaggio/kuka-lwr robot description.
//! - B. Siciliano, L. Sciavicco, L. Villani, G. Oriolo, *Robotics: Modelling, Planning and
//!   Control*, Springer 2009, §2.8 (DH convention), §3.1 (geometric Jacobian).

mod fk;
mod ik;
mod jacobian;

pub use fk::ArmPoints;
pub use jacobian::Jacobian;

use super::error::{KinematicsError, LimitKind};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// A joint configuration $q \in \mathbb{R}^7$ (radians).
pub type JointVector = SVector<f64, 7>;

/// Base to shoulder height $d_{bs}$ (m).
pub const D_BS: f64 = 0.3105;
/// Shoulder to elbow length $d_{se}$ (m).
pub const D_SE: f64 = 0.400;
/// Elbow to wrist length $d_{ew}$ (m).
pub const D_EW: f64 = 0.390;
/// Wrist to flange length $d_{wf}$ (m).
pub const D_WF: f64 = 0.078;

/// One row of a standard DH table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DhRow {
    /// Link length $a_i$ (m).
    pub a: f64,
    /// Link twist $\alpha_i$ (rad).
    pub alpha: f64,
    /// Link offset $d_i$ (m).
    pub d: f64,
}

/// The standard DH table of the LWR 4+ ($\theta_i = q_i$, no offsets).
pub const DH: [DhRow; 7] = [
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: D_BS,
    },
    DhRow {
        a: 0.0,
        alpha: -FRAC_PI_2,
        d: 0.0,
    },
    DhRow {
        a: 0.0,
        alpha: -FRAC_PI_2,
        d: D_SE,
    },
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: 0.0,
    },
    DhRow {
        a: 0.0,
        alpha: FRAC_PI_2,
        d: D_EW,
    },
    DhRow {
        a: 0.0,
        alpha: -FRAC_PI_2,
        d: 0.0,
    },
    DhRow {
        a: 0.0,
        alpha: 0.0,
        d: D_WF,
    },
];

/// Symmetric joint limits $|q_i| \le \bar q_i$ with a soft margin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Hard limits $\bar q_i$ (rad). Default: 170°, 120°, 170°, 120°, 170°, 120°, 170°.
    pub hard: [f64; 7],
    /// Soft margin inside the hard limits (rad). Default: 10°.
    pub soft_margin: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        let (a, b) = (170f64.to_radians(), 120f64.to_radians());
        Self {
            hard: [a, b, a, b, a, b, a],
            soft_margin: 10f64.to_radians(),
        }
    }
}

impl JointLimits {
    /// The limit of joint `i` (0-based) of the given kind (`f64::INFINITY` for
    /// [`LimitKind::None`]).
    pub fn limit(&self, i: usize, kind: LimitKind) -> f64 {
        match kind {
            LimitKind::None => f64::INFINITY,
            LimitKind::Hard => self.hard[i],
            LimitKind::Soft => self.hard[i] - self.soft_margin,
        }
    }

    /// Check $|q_i| \le$ limit for every joint; the first violation is returned as
    /// [`KinematicsError::JointLimit`], a non-finite angle as [`KinematicsError::NonFinite`].
    ///
    /// ```
    /// use latent_dmp::kinematics::{lwr::{JointLimits, JointVector}, LimitKind};
    /// let limits = JointLimits::default();
    /// let mut q = JointVector::zeros();
    /// q[1] = 115f64.to_radians();
    /// assert!(limits.check(&q, LimitKind::Hard).is_ok());
    /// assert!(limits.check(&q, LimitKind::Soft).is_err());
    /// ```
    pub fn check(&self, q: &JointVector, kind: LimitKind) -> Result<(), KinematicsError> {
        for (i, &v) in q.iter().enumerate() {
            if !v.is_finite() {
                return Err(KinematicsError::NonFinite {
                    what: "joint vector",
                    index: i,
                });
            }
            let limit = self.limit(i, kind);
            if v.abs() > limit {
                return Err(KinematicsError::JointLimit {
                    joint: i + 1,
                    value: v,
                    limit,
                    kind,
                });
            }
        }
        Ok(())
    }

    /// Smallest distance (rad) of any joint to its limit of the given kind (negative when
    /// a limit is violated).
    pub fn margin(&self, q: &JointVector, kind: LimitKind) -> f64 {
        q.iter()
            .enumerate()
            .map(|(i, v)| self.limit(i, kind) - v.abs())
            .fold(f64::INFINITY, f64::min)
    }
}

/// Sign of a configuration parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BranchSign {
    /// The joint angle is positive.
    Positive,
    /// The joint angle is negative.
    Negative,
}

impl BranchSign {
    /// +1 or −1.
    pub fn value(self) -> f64 {
        match self {
            BranchSign::Positive => 1.0,
            BranchSign::Negative => -1.0,
        }
    }

    /// The sign of `x` (`Positive` for `x >= 0`).
    pub fn of(x: f64) -> Self {
        if x >= 0.0 {
            BranchSign::Positive
        } else {
            BranchSign::Negative
        }
    }
}

/// The global configuration: the signs of $q_2$ (shoulder), $q_4$ (elbow), $q_6$ (wrist).
///
/// The default (shoulder negative, elbow positive, wrist negative) is the branch in which
/// the arm works in front of the base (towards $+x$) with $q_1, q_3, q_5, q_7$ near zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArmConfiguration {
    /// Sign of $q_2$. Default: negative.
    pub shoulder: BranchSign,
    /// Sign of $q_4$. Default: positive.
    pub elbow: BranchSign,
    /// Sign of $q_6$. Default: negative.
    pub wrist: BranchSign,
}

impl Default for ArmConfiguration {
    fn default() -> Self {
        Self {
            shoulder: BranchSign::Negative,
            elbow: BranchSign::Positive,
            wrist: BranchSign::Negative,
        }
    }
}

impl ArmConfiguration {
    /// The configuration signs of a joint vector.
    pub fn of(q: &JointVector) -> Self {
        Self {
            shoulder: BranchSign::of(q[1]),
            elbow: BranchSign::of(q[3]),
            wrist: BranchSign::of(q[5]),
        }
    }
}

/// The redundancy rule and checks of [`Lwr4::inverse`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IkParams {
    /// Swivel angle $\psi$ (rad). Default: 0 (elbow up in the vertical plane).
    pub swivel: f64,
    /// Configuration signs. Default: [`ArmConfiguration::default`].
    pub configuration: ArmConfiguration,
    /// Limits the solution must respect. Default: [`LimitKind::Hard`].
    pub limits: LimitKind,
}

impl Default for IkParams {
    fn default() -> Self {
        Self {
            swivel: 0.0,
            configuration: ArmConfiguration::default(),
            limits: LimitKind::Hard,
        }
    }
}

/// The LWR 4+ model: the fixed DH geometry of [`DH`] plus joint limits and the
/// singularity tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lwr4 {
    /// Joint limits. Default: [`JointLimits::default`].
    pub limits: JointLimits,
    /// Singularity tolerance on $|\sin q_2|$, $|\sin q_4|$, $|\sin q_6|$ and on the
    /// horizontal part of the unit shoulder–wrist vector. Default: 1e-6.
    pub singular_tolerance: f64,
}

impl Default for Lwr4 {
    fn default() -> Self {
        Self {
            limits: JointLimits::default(),
            singular_tolerance: 1e-6,
        }
    }
}

impl Lwr4 {
    /// The model with default limits and tolerance.
    ///
    /// ```
    /// use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
    /// let p = Lwr4::new().flange(&JointVector::zeros()).translation.vector;
    /// assert!((p.z - 1.1785).abs() < 1e-12);
    /// ```
    pub fn new() -> Self {
        Self::default()
    }

    /// Validate the model parameters.
    pub fn check(&self) -> Result<(), KinematicsError> {
        for &l in &self.limits.hard {
            if !(l.is_finite() && l > 0.0) {
                return Err(KinematicsError::InvalidParameter {
                    name: "limits.hard",
                    value: l,
                    expected: "finite and > 0",
                });
            }
            if !(self.limits.soft_margin.is_finite()
                && self.limits.soft_margin >= 0.0
                && self.limits.soft_margin < l)
            {
                return Err(KinematicsError::InvalidParameter {
                    name: "limits.soft_margin",
                    value: self.limits.soft_margin,
                    expected: "finite, >= 0 and below every hard limit",
                });
            }
        }
        if !(self.singular_tolerance.is_finite() && self.singular_tolerance > 0.0) {
            return Err(KinematicsError::InvalidParameter {
                name: "singular_tolerance",
                value: self.singular_tolerance,
                expected: "finite and > 0",
            });
        }
        Ok(())
    }
}
