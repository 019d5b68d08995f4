//! Forward kinematics: ${}^0T_i = \prod_{k \le i} R_z(q_k) T_z(d_k) T_x(a_k) R_x(\alpha_k)$.

use super::{DH, JointVector, Lwr4};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The characteristic points of the arm in the base frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArmPoints {
    /// Shoulder $S$: intersection of the axes of joints 1–3.
    pub shoulder: Point3<f64>,
    /// Elbow $E$: on the axis of joint 4.
    pub elbow: Point3<f64>,
    /// Wrist $W$: intersection of the axes of joints 5–7.
    pub wrist: Point3<f64>,
    /// Flange origin $p$.
    pub flange: Point3<f64>,
}

/// $(\sin\alpha_i, \cos\alpha_i)$ of the [`DH`] twists, exact (±π/2 and 0).
const ALPHA_SIN_COS: [(f64, f64); 7] = [
    (1.0, 0.0),
    (-1.0, 0.0),
    (-1.0, 0.0),
    (1.0, 0.0),
    (1.0, 0.0),
    (-1.0, 0.0),
    (0.0, 1.0),
];

/// Rotation and translation of one DH step, ${}^{i-1}T_i$.
#[inline]
pub(super) fn dh_step(i: usize, q: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let row = &DH[i];
    let (st, ct) = q.sin_cos();
    let (sa, ca) = ALPHA_SIN_COS[i];
    // R_z(θ) R_x(α)
    let r = Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca);
    (r, Vector3::new(row.a * ct, row.a * st, row.d))
}

/// Rotations and origins of frames 0 ..= 7 (frame 0 the base).
#[inline]
pub(super) fn frames_raw(q: &JointVector) -> ([Matrix3<f64>; 8], [Vector3<f64>; 8]) {
    let mut r = [Matrix3::identity(); 8];
    let mut o = [Vector3::zeros(); 8];
    for i in 0..7 {
        let (ri, ti) = dh_step(i, q[i]);
        o[i + 1] = o[i] + r[i] * ti;
        r[i + 1] = r[i] * ri;
    }
    (r, o)
}

fn to_isometry(r: &Matrix3<f64>, o: &Vector3<f64>) -> Isometry3<f64> {
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    Isometry3::from_parts(Translation3::from(*o), rot)
}

impl Lwr4 {
    /// Poses ${}^0T_i$ of frames $i = 0, \dots, 7$ in the base frame: frame 0 is the base,
    /// frame $i$ is attached to link $i$, frame 7 is the flange.
    ///
    /// ```
    /// use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
    /// let frames = Lwr4::new().link_frames(&JointVector::zeros());
    /// assert!((frames[1].translation.vector.z - 0.3105).abs() < 1e-12);
    /// assert!((frames[7].translation.vector.z - 1.1785).abs() < 1e-12);
    /// ```
    pub fn link_frames(&self, q: &JointVector) -> [Isometry3<f64>; 8] {
        let (r, o) = frames_raw(q);
        std::array::from_fn(|i| to_isometry(&r[i], &o[i]))
    }

    /// The flange pose ${}^0T_7$.
    ///
    /// ```
    /// use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
    /// let mut q = JointVector::zeros();
    /// q[1] = std::f64::consts::FRAC_PI_2; // shoulder down to the horizontal, towards -x
    /// let p = Lwr4::new().flange(&q).translation.vector;
    /// assert!((p.x + 0.868).abs() < 1e-12 && (p.z - 0.3105).abs() < 1e-12);
    /// ```
    pub fn flange(&self, q: &JointVector) -> Isometry3<f64> {
        let (r, o) = frames_raw(q);
        to_isometry(&r[7], &o[7])
    }

    /// Shoulder, elbow, wrist and flange points.
    ///
    /// ```
    /// use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
    /// let pts = Lwr4::new().arm_points(&JointVector::zeros());
    /// assert!((pts.wrist.z - 1.1005).abs() < 1e-12);
    /// ```
    pub fn arm_points(&self, q: &JointVector) -> ArmPoints {
        let (_, o) = frames_raw(q);
        ArmPoints {
            shoulder: Point3::from(o[1]),
            elbow: Point3::from(o[3]),
            wrist: Point3::from(o[5]),
            flange: Point3::from(o[7]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_twist_table_matches_dh() {
        for (i, row) in DH.iter().enumerate() {
            let (s, c) = row.alpha.sin_cos();
            assert!((s - ALPHA_SIN_COS[i].0).abs() < 1e-15);
            assert!((c - ALPHA_SIN_COS[i].1).abs() < 1e-15);
        }
    }
}
