//! Analytic inverse kinematics of the S-R-S arm with a fixed swivel angle and the swivel
//! angle of a configuration (the formulas are in the parent module documentation).

use super::fk::{dh_step, frames_raw};
use super::{D_BS, D_EW, D_SE, D_WF, IkParams, JointVector, Lwr4};
use crate::kinematics::error::{KinematicsError, Singularity};
use nalgebra::{Isometry3, Matrix3, Vector3};

/// The unit shoulder–wrist direction $u$ and the reference-plane direction $v$
/// (unit, $\perp u$, in the vertical plane through $u$, with $v_z > 0$).
fn reference_frame(
    sw: &Vector3<f64>,
    tolerance: f64,
) -> Result<(Vector3<f64>, Vector3<f64>), KinematicsError> {
    let u = sw.normalize();
    let ez = Vector3::z();
    let v = ez - u * u.z;
    let n = v.norm();
    if n < tolerance {
        return Err(KinematicsError::Singular {
            which: Singularity::ReferencePlane,
            measure: n,
            tolerance,
        });
    }
    Ok((u, v / n))
}

fn singular(which: Singularity, measure: f64, tolerance: f64) -> Result<(), KinematicsError> {
    if measure.abs() < tolerance {
        Err(KinematicsError::Singular {
            which,
            measure: measure.abs(),
            tolerance,
        })
    } else {
        Ok(())
    }
}

impl Lwr4 {
    /// The joint configuration reaching the flange pose `pose` with swivel angle
    /// `ik.swivel` on the branch `ik.configuration`, checked against `ik.limits`.
    ///
    /// Errors: [`KinematicsError::Unreachable`] when the wrist point is out of reach,
    /// [`KinematicsError::Singular`] at a shoulder, elbow, wrist or reference-plane
    /// singularity, [`KinematicsError::JointLimit`] when the solution violates the limits,
    /// [`KinematicsError::NonFinite`] for a non-finite pose or swivel angle.
    ///
    /// ```
    /// use latent_dmp::kinematics::lwr::{IkParams, Lwr4};
    /// use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    /// let robot = Lwr4::new();
    /// // flange 0.6 m in front, 0.4 m high, pointing down
    /// let pose = Isometry3::from_parts(
    ///     Translation3::new(0.6, 0.0, 0.4),
    ///     UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    /// );
    /// let ik = IkParams { swivel: 0.3, ..IkParams::default() };
    /// let q = robot.inverse(&pose, &ik).unwrap();
    /// let back = robot.flange(&q);
    /// assert!((back.translation.vector - pose.translation.vector).norm() < 1e-12);
    /// assert!((robot.swivel_angle(&q).unwrap() - 0.3).abs() < 1e-12);
    /// ```
    pub fn inverse(
        &self,
        pose: &Isometry3<f64>,
        ik: &IkParams,
    ) -> Result<JointVector, KinematicsError> {
        let tol = self.singular_tolerance;
        let p = pose.translation.vector;
        let q_coords = pose.rotation.coords;
        if let Some(index) = p.iter().chain(q_coords.iter()).position(|x| !x.is_finite()) {
            return Err(KinematicsError::NonFinite {
                what: "flange pose",
                index,
            });
        }
        if !ik.swivel.is_finite() {
            return Err(KinematicsError::NonFinite {
                what: "swivel angle",
                index: 0,
            });
        }
        let r: Matrix3<f64> = pose.rotation.to_rotation_matrix().into_inner();
        let shoulder = Vector3::new(0.0, 0.0, D_BS);
        let wrist = p - r.column(2) * D_WF;
        let sw = wrist - shoulder;
        let l = sw.norm();

        // 1. elbow angle
        let c4 = (l * l - D_SE * D_SE - D_EW * D_EW) / (2.0 * D_SE * D_EW);
        if !(-1.0..=1.0).contains(&c4) {
            return Err(KinematicsError::Unreachable {
                distance: l,
                min: (D_SE - D_EW).abs(),
                max: D_SE + D_EW,
            });
        }
        let q4 = ik.configuration.elbow.value() * c4.acos();
        let s4 = q4.sin();
        singular(Singularity::Elbow, s4, tol)?;

        // 2. elbow point on its circle
        let (u, v) = reference_frame(&sw, tol)?;
        let w = u.cross(&v);
        let a = (D_SE * D_SE - D_EW * D_EW + l * l) / (2.0 * l);
        let rc = (D_SE * D_SE - a * a).max(0.0).sqrt();
        let (sp, cp) = ik.swivel.sin_cos();
        let upper = (u * a + (v * cp + w * sp) * rc) / D_SE;

        // 3. shoulder
        let q2 = ik.configuration.shoulder.value() * upper.z.clamp(-1.0, 1.0).acos();
        let s2 = q2.sin();
        singular(Singularity::Shoulder, s2, tol)?;
        let q1 = (-upper.y / s2).atan2(-upper.x / s2);

        // 4. upper-arm roll
        let (r01, _) = dh_step(0, q1);
        let (r12, _) = dh_step(1, q2);
        let r02 = r01 * r12;
        let local = r02.transpose() * sw;
        let q3 = (local.y / (D_EW * s4)).atan2(local.x / (D_EW * s4));

        // 5. wrist
        let (r23, _) = dh_step(2, q3);
        let (r34, _) = dh_step(3, q4);
        let m = (r02 * r23 * r34).transpose() * r;
        let q6 = ik.configuration.wrist.value() * m[(2, 2)].clamp(-1.0, 1.0).acos();
        let s6 = q6.sin();
        singular(Singularity::Wrist, s6, tol)?;
        let q5 = (-m[(1, 2)] / s6).atan2(-m[(0, 2)] / s6);
        let q7 = (-m[(2, 1)] / s6).atan2(m[(2, 0)] / s6);

        let q = JointVector::from([q1, q2, q3, q4, q5, q6, q7]);
        self.limits.check(&q, ik.limits)?;
        Ok(q)
    }

    /// The swivel angle $\psi \in (-\pi, \pi]$ of a configuration: the angle about the
    /// shoulder–wrist line from the vertical reference plane to the arm plane.
    ///
    /// Errors: [`Singularity::ReferencePlane`] when the shoulder–wrist line is vertical,
    /// [`Singularity::Elbow`] when the elbow lies on that line (stretched arm).
    ///
    /// ```
    /// use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
    /// let robot = Lwr4::new();
    /// // planar arm (q3 = 0) with the elbow above the shoulder-wrist line: psi = 0
    /// let q = JointVector::from([0.0, -0.5, 0.0, 1.5, 0.0, -1.0, 0.0]);
    /// assert!(robot.swivel_angle(&q).unwrap().abs() < 1e-12);
    /// ```
    pub fn swivel_angle(&self, q: &JointVector) -> Result<f64, KinematicsError> {
        if let Some(index) = q.iter().position(|x| !x.is_finite()) {
            return Err(KinematicsError::NonFinite {
                what: "joint vector",
                index,
            });
        }
        let tol = self.singular_tolerance;
        let (_, o) = frames_raw(q);
        let sw = o[5] - o[1];
        let (u, v) = reference_frame(&sw, tol)?;
        let e = o[3] - o[1];
        let e_perp = e - u * u.dot(&e);
        singular(Singularity::Elbow, e_perp.norm() / D_SE, tol)?;
        Ok(e_perp.dot(&u.cross(&v)).atan2(e_perp.dot(&v)))
    }
}
