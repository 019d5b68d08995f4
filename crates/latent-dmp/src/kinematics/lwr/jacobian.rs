//! Geometric Jacobian: $J_i = \big(z_{i-1} \times (p - o_{i-1}),\; z_{i-1}\big)$.

use super::fk::frames_raw;
use super::{JointVector, Lwr4};
use nalgebra::SMatrix;

/// The $6 \times 7$ Jacobian matrix type.
pub type Jacobian = SMatrix<f64, 6, 7>;

impl Lwr4 {
    /// The geometric Jacobian $J(q) \in \mathbb{R}^{6 \times 7}$ of the flange, in the base
    /// frame: rows 0–2 the linear velocity of the flange origin, rows 3–5 the angular
    /// velocity, $(v, \omega) = J \dot q$.
    ///
    /// ```
    /// use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
    /// let j = Lwr4::new().jacobian(&JointVector::zeros());
    /// // joint 2 turns about -y at height 0.3105: the flange (z = 1.1785) moves towards -x
    /// assert!((j[(0, 1)] + (1.1785 - 0.3105)).abs() < 1e-12);
    /// assert!((j[(4, 1)] + 1.0).abs() < 1e-12);
    /// ```
    pub fn jacobian(&self, q: &JointVector) -> Jacobian {
        let (r, o) = frames_raw(q);
        let p = o[7];
        let mut j = Jacobian::zeros();
        for i in 0..7 {
            let z = r[i].column(2).into_owned();
            let v = z.cross(&(p - o[i]));
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
        }
        j
    }
}
