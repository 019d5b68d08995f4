//! Success of a generated arm movement (the criterion of the paper's Fig. 6).
//!
//! A generated joint trajectory $q_j$, $j = 0, \dots, T'-1$, is compared with the ground
//! truth of the movement at horizontal position $u$ ([`ArmDatasetParams::ground_truth`]
//! sampled at the same $T'$ samples, so the timing law is part of the expectation) through
//! forward kinematics:
//!
//! * position error $e_p = \max_j \lVert p(q_j) - p^*_j \rVert$ (3-D, time-aligned);
//! * orientation error $e_R = \max_j \angle\big(R(q_j), R^*\big)$;
//! * swivel error $e_\psi = \max_j |\operatorname{wrap}(\psi(q_j) - \psi^*)|$, the redundancy
//!   rule of the data set; a sample whose swivel angle is undefined counts as a failure.
//!
//! The movement is **successful** when $e_p \le$ `position`, $e_R \le$ `orientation` and
//! $e_\psi \le$ `swivel` ([`SuccessMargins`], defaults 1 cm, 5°, 5°): it follows the
//! expected task-space trajectory and resolves the redundancy as defined. The 1 cm default
//! is 3.3 % of the 0.30 m movement and slightly less than the 11.4 mm spacing of neighbouring
//! movements, so a reproduction of the wrong neighbour fails. For reports,
//! [`TrajectoryErrors`] also carries the RMS position error, the distance from the straight
//! segment regardless of timing and the largest joint-space deviation.
//!
//! # Example
//! ```
//! use latent_dmp::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
//! use latent_dmp::kinematics::arm_score::{score, SuccessMargins, Target};
//! let data = ArmDataset::generate(&ArmDatasetParams::default()).unwrap();
//! let demo = &data.movement(7).unwrap().joints;
//! let s = score(&data, demo, Target::Index(7), &SuccessMargins::default()).unwrap();
//! assert!(s.success && s.errors.max_position_error < 1e-9);
//! // the neighbouring movement is 11.4 mm away: not a success for movement 8
//! let s = score(&data, demo, Target::Index(8), &SuccessMargins::default()).unwrap();
//! assert!(!s.success);
//! ```
//!
//! # References
//!
//! - S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   IEEE-RAS Humanoids 2009, §IV-A and Fig. 6.

use super::arm_dataset::{ArmDataset, ArmDatasetParams, joint_row};
use super::error::KinematicsError;
use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Margins of a successful movement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SuccessMargins {
    /// Largest time-aligned flange position error (m). Default: 0.01.
    pub position: f64,
    /// Largest swivel-angle deviation (rad). Default: 5°.
    pub swivel: f64,
    /// Largest orientation error (rad). Default: 5°.
    pub orientation: f64,
}

impl Default for SuccessMargins {
    fn default() -> Self {
        Self {
            position: 0.01,
            swivel: 5f64.to_radians(),
            orientation: 5f64.to_radians(),
        }
    }
}

impl SuccessMargins {
    /// The default margins with the position margin set to `fraction` of the movement
    /// length $h_{\text{end}} - h_{\text{start}}$.
    ///
    /// ```
    /// use latent_dmp::kinematics::arm_dataset::ArmDatasetParams;
    /// use latent_dmp::kinematics::arm_score::SuccessMargins;
    /// let m = SuccessMargins::with_position_fraction(&ArmDatasetParams::default(), 0.05);
    /// assert!((m.position - 0.015).abs() < 1e-15);
    /// ```
    pub fn with_position_fraction(params: &ArmDatasetParams, fraction: f64) -> Self {
        Self {
            position: fraction * (params.h_end - params.h_start),
            ..Self::default()
        }
    }

    /// Validate: every margin finite and > 0.
    pub fn check(&self) -> Result<(), KinematicsError> {
        for (name, value) in [
            ("margins.position", self.position),
            ("margins.swivel", self.swivel),
            ("margins.orientation", self.orientation),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(KinematicsError::InvalidParameter {
                    name,
                    value,
                    expected: "finite and > 0",
                });
            }
        }
        Ok(())
    }
}

/// Which movement a generated trajectory should reproduce.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Target {
    /// Movement `k` of the data set.
    Index(usize),
    /// The movement at horizontal position `u` (m), anywhere on the line.
    Position(f64),
}

/// Measured deviations of a generated movement from its ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryErrors {
    /// Horizontal position $u$ of the target movement (m).
    pub u: f64,
    /// Number of samples compared.
    pub n_samples: usize,
    /// $\max_j \lVert p(q_j) - p^*_j \rVert$ (m).
    pub max_position_error: f64,
    /// $\sqrt{\frac{1}{T'} \sum_j \lVert p(q_j) - p^*_j \rVert^2}$ (m).
    pub rms_position_error: f64,
    /// Largest distance of a flange position from the straight target segment, ignoring
    /// timing (m).
    pub max_path_error: f64,
    /// Largest orientation error (rad).
    pub max_orientation_error: f64,
    /// Largest swivel-angle deviation over the samples where it is defined (rad).
    pub max_swivel_error: f64,
    /// Samples at which the swivel angle is undefined.
    pub swivel_undefined: usize,
    /// Largest joint-angle deviation from the ground-truth joint trajectory (rad).
    pub max_joint_error: f64,
}

impl TrajectoryErrors {
    /// Whether the errors are within the margins (and the swivel angle defined everywhere).
    pub fn within(&self, margins: &SuccessMargins) -> bool {
        self.swivel_undefined == 0
            && self.max_position_error <= margins.position
            && self.max_orientation_error <= margins.orientation
            && self.max_swivel_error <= margins.swivel
    }
}

/// Errors and the success decision.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// The measured errors.
    pub errors: TrajectoryErrors,
    /// `errors.within(margins)`.
    pub success: bool,
}

/// Wrap an angle to $(-\pi, \pi]$.
pub fn wrap_angle(a: f64) -> f64 {
    let r = (a + PI).rem_euclid(2.0 * PI) - PI;
    if r == -PI { PI } else { r }
}

fn segment_distance(params: &ArmDatasetParams, u: f64, p: &Vector3<f64>) -> f64 {
    let h = p.z.clamp(params.h_start, params.h_end);
    (p - Vector3::new(params.line_x, u, h)).norm()
}

/// The errors of the joint trajectory `q_traj` ($T' \times 7$, $T' \ge 2$) against the
/// ground truth of the movement at `u` under the rule of `params`.
///
/// ```
/// use latent_dmp::kinematics::arm_dataset::ArmDatasetParams;
/// use latent_dmp::kinematics::arm_score::trajectory_errors;
/// let params = ArmDatasetParams::default();
/// let gt = params.ground_truth_with_samples(0.03, 50).unwrap();
/// let e = trajectory_errors(&params, &gt.joints, 0.0).unwrap();
/// assert!((e.max_position_error - 0.03).abs() < 1e-9); // shifted by 3 cm along the line
/// assert!(e.max_path_error > 0.029);
/// ```
pub fn trajectory_errors(
    params: &ArmDatasetParams,
    q_traj: &DMatrix<f64>,
    u: f64,
) -> Result<TrajectoryErrors, KinematicsError> {
    let t = q_traj.nrows();
    if q_traj.ncols() != 7 || t < 2 {
        return Err(KinematicsError::Shape {
            rows: t,
            cols: q_traj.ncols(),
            expected_cols: 7,
            min_rows: 2,
        });
    }
    let truth = params.ground_truth_with_samples(u, t)?;
    let samples = params.task_space_of(q_traj)?;
    let mut e = TrajectoryErrors {
        u,
        n_samples: t,
        max_position_error: 0.0,
        rms_position_error: 0.0,
        max_path_error: 0.0,
        max_orientation_error: 0.0,
        max_swivel_error: 0.0,
        swivel_undefined: 0,
        max_joint_error: 0.0,
    };
    let mut sq = 0.0;
    for (j, s) in samples.iter().enumerate() {
        let target = truth.poses[j].translation.vector;
        let d = (s.position - target).norm();
        sq += d * d;
        e.max_position_error = e.max_position_error.max(d);
        e.max_path_error = e
            .max_path_error
            .max(segment_distance(params, u, &s.position));
        e.max_orientation_error = e.max_orientation_error.max(s.orientation_error);
        match s.swivel {
            Some(psi) => {
                e.max_swivel_error = e
                    .max_swivel_error
                    .max(wrap_angle(psi - params.swivel).abs())
            }
            None => e.swivel_undefined += 1,
        }
        let dq = joint_row(q_traj, j) - joint_row(&truth.joints, j);
        e.max_joint_error = e.max_joint_error.max(dq.amax());
    }
    e.rms_position_error = (sq / t as f64).sqrt();
    Ok(e)
}

/// Score a generated joint trajectory against movement `target` of `data`.
pub fn score(
    data: &ArmDataset,
    q_traj: &DMatrix<f64>,
    target: Target,
    margins: &SuccessMargins,
) -> Result<Score, KinematicsError> {
    margins.check()?;
    let u = match target {
        Target::Index(k) => data.position(k)?,
        Target::Position(u) => u,
    };
    let errors = trajectory_errors(data.params(), q_traj, u)?;
    Ok(Score {
        errors,
        success: errors.within(margins),
    })
}

/// Fraction of `errors` within `margins` (0 for an empty slice): the success ratio of
/// Fig. 6, re-evaluable under other margins without regenerating the movements.
///
/// ```
/// use latent_dmp::kinematics::arm_dataset::ArmDatasetParams;
/// use latent_dmp::kinematics::arm_score::{success_ratio, trajectory_errors, SuccessMargins};
/// let params = ArmDatasetParams::default();
/// let gt = params.ground_truth(0.0).unwrap();
/// let errs: Vec<_> = [0.0, 0.005, 0.02]
///     .iter()
///     .map(|&u| trajectory_errors(&params, &gt.joints, u).unwrap())
///     .collect();
/// let ratio = success_ratio(&errs, &SuccessMargins::default());
/// assert!((ratio - 2.0 / 3.0).abs() < 1e-12);
/// ```
pub fn success_ratio(errors: &[TrajectoryErrors], margins: &SuccessMargins) -> f64 {
    if errors.is_empty() {
        return 0.0;
    }
    errors.iter().filter(|e| e.within(margins)).count() as f64 / errors.len() as f64
}
