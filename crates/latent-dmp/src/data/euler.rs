//! Euler angles: elementary rotations, composition and decomposition in any Tait–Bryan order.
//!
//! An [`EulerOrder`] names the three axes of a product **from left to right**:
//! `EulerOrder::new([Z, Y, X])` means $R = R_z(a_0)\,R_y(a_1)\,R_x(a_2)$, with the elementary
//! (active, right-handed) rotations
//!
//! $$R_x(a) = \begin{pmatrix}1&0&0\\0&\cos a&-\sin a\\0&\sin a&\cos a\end{pmatrix},\quad
//! R_y(a) = \begin{pmatrix}\cos a&0&\sin a\\0&1&0\\-\sin a&0&\cos a\end{pmatrix},\quad
//! R_z(a) = \begin{pmatrix}\cos a&-\sin a&0\\\sin a&\cos a&0\\0&0&1\end{pmatrix}.$$
//!
//! Applied to a column vector, the **rightmost** rotation acts first. The ASF `axis … XYZ`
//! line lists the axes in the order of application (X first), i.e. the product order
//! `[Z, Y, X]`; a BVH `CHANNELS … Zrotation Xrotation Yrotation` line lists them in product
//! order `[Z, X, Y]`.
//!
//! Decomposition of $R = R_i(\alpha) R_j(\beta) R_k(\gamma)$ ($i, j, k$ distinct, $s = +1$ if
//! $(i, j, k)$ is a cyclic permutation of $(x, y, z)$, else $-1$):
//! $\beta = \operatorname{atan2}(s R_{ik}, \sqrt{R_{ii}^2 + R_{ij}^2})$,
//! $\alpha = \operatorname{atan2}(-s R_{jk}, R_{kk})$,
//! $\gamma = \operatorname{atan2}(-s R_{ij}, R_{ii})$; at gimbal lock ($\cos\beta \approx 0$)
//! $\gamma = 0$ and $\alpha = \operatorname{atan2}(s R_{kj}, R_{jj})$.
//! Angles are returned with $\alpha, \gamma \in (-\pi, \pi]$, $\beta \in [-\pi/2, \pi/2]$.
//!
//! # References
//! - K. Shoemake, "Euler angle conversion", Graphics Gems IV, 1994.

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Axis {
    /// The x axis.
    X,
    /// The y axis (up in CMU data).
    Y,
    /// The z axis.
    Z,
}

impl Axis {
    /// Index 0, 1, 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// Parse `x`/`X`, `y`/`Y`, `z`/`Z`.
    pub fn from_char(c: char) -> Option<Axis> {
        match c.to_ascii_lowercase() {
            'x' => Some(Axis::X),
            'y' => Some(Axis::Y),
            'z' => Some(Axis::Z),
            _ => None,
        }
    }

    /// Upper-case letter.
    pub fn letter(self) -> char {
        ['X', 'Y', 'Z'][self.index()]
    }

    /// The elementary rotation $R_{axis}(angle)$ (radians).
    ///
    /// ```
    /// use latent_dmp::data::Axis;
    /// let r = Axis::Z.rotation(std::f64::consts::FRAC_PI_2);
    /// let v = r * nalgebra::Vector3::x();
    /// assert!((v - nalgebra::Vector3::y()).norm() < 1e-15);
    /// ```
    pub fn rotation(self, angle: f64) -> Rotation3<f64> {
        let (s, c) = angle.sin_cos();
        let m = match self {
            Axis::X => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            Axis::Y => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            Axis::Z => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
        };
        Rotation3::from_matrix_unchecked(m)
    }

    /// Unit vector along the axis.
    pub fn unit(self) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        v[self.index()] = 1.0;
        v
    }
}

/// Three distinct axes in product order (left to right), see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct EulerOrder(pub [Axis; 3]);

impl EulerOrder {
    /// An order from three axes; `None` unless they are distinct.
    pub fn new(axes: [Axis; 3]) -> Option<Self> {
        let [a, b, c] = axes;
        (a != b && b != c && a != c).then_some(Self(axes))
    }

    /// Parse a product-order string such as `"ZYX"`.
    pub fn parse(s: &str) -> Option<Self> {
        let axes: Vec<Axis> = s.chars().map(Axis::from_char).collect::<Option<_>>()?;
        if axes.len() != 3 {
            return None;
        }
        Self::new([axes[0], axes[1], axes[2]])
    }

    /// The order of the reversed product (the order of application).
    pub fn reversed(self) -> Self {
        let [a, b, c] = self.0;
        Self([c, b, a])
    }

    /// All six Tait–Bryan orders.
    pub fn all() -> [EulerOrder; 6] {
        use Axis::*;
        [
            Self([X, Y, Z]),
            Self([X, Z, Y]),
            Self([Y, X, Z]),
            Self([Y, Z, X]),
            Self([Z, X, Y]),
            Self([Z, Y, X]),
        ]
    }

    /// The product $R_{a_0}(\theta_0) R_{a_1}(\theta_1) R_{a_2}(\theta_2)$ (radians).
    ///
    /// ```
    /// use latent_dmp::data::EulerOrder;
    /// let o = EulerOrder::parse("ZXY").unwrap();
    /// let r = o.compose([0.3, -0.2, 1.1]);
    /// let back = o.decompose(&r);
    /// assert!((back[0] - 0.3).abs() < 1e-14 && (back[2] - 1.1).abs() < 1e-14);
    /// ```
    pub fn compose(self, angles: [f64; 3]) -> Rotation3<f64> {
        self.0[0].rotation(angles[0])
            * self.0[1].rotation(angles[1])
            * self.0[2].rotation(angles[2])
    }

    /// Angles $(\theta_0, \theta_1, \theta_2)$ with `compose(angles) == r`.
    pub fn decompose(self, r: &Rotation3<f64>) -> [f64; 3] {
        let m = r.matrix();
        let (i, j, k) = (self.0[0].index(), self.0[1].index(), self.0[2].index());
        let s = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
        let cb = (m[(i, i)] * m[(i, i)] + m[(i, j)] * m[(i, j)]).sqrt();
        let beta = (s * m[(i, k)]).atan2(cb);
        if cb > 1e-12 {
            let alpha = (-s * m[(j, k)]).atan2(m[(k, k)]);
            let gamma = (-s * m[(i, j)]).atan2(m[(i, i)]);
            [alpha, beta, gamma]
        } else {
            let alpha = (s * m[(k, j)]).atan2(m[(j, j)]);
            [alpha, beta, 0.0]
        }
    }

    /// The distance from gimbal lock of a rotation in this order: $|\cos\beta|$ of the middle
    /// angle (1 = far, 0 = locked).
    pub fn lock_distance(self, r: &Rotation3<f64>) -> f64 {
        let m = r.matrix();
        let (i, k) = (self.0[0].index(), self.0[2].index());
        (1.0 - m[(i, k)] * m[(i, k)]).max(0.0).sqrt()
    }
}

/// Shift `angle` by a multiple of $2\pi$ to be as close as possible to `previous`.
///
/// ```
/// use latent_dmp::data::unwrap_angle;
/// let a = unwrap_angle(-3.1, 3.1);
/// assert!((a - (-3.1 + 2.0 * std::f64::consts::PI)).abs() < 1e-15);
/// ```
pub fn unwrap_angle(angle: f64, previous: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    angle - tau * ((angle - previous) / tau).round()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn decompose_inverts_compose_in_every_order() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for order in EulerOrder::all() {
            for _ in 0..200 {
                let a = [
                    rng.random_range(-3.1..3.1),
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-3.1..3.1),
                ];
                let r = order.compose(a);
                let b = order.decompose(&r);
                for t in 0..3 {
                    assert!((a[t] - b[t]).abs() < 1e-12, "{order:?} {a:?} {b:?}");
                }
            }
            // gimbal lock: the matrix is still reproduced
            for beta in [std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2] {
                let r = order.compose([0.4, beta, -0.7]);
                let b = order.decompose(&r);
                let err = (order.compose(b).matrix() - r.matrix()).abs().max();
                assert!(err < 1e-12, "{order:?} lock err {err}");
            }
        }
    }

    #[test]
    fn elementary_rotations_are_right_handed() {
        let q = std::f64::consts::FRAC_PI_2;
        assert!((Axis::X.rotation(q) * Vector3::y() - Vector3::z()).norm() < 1e-15);
        assert!((Axis::Y.rotation(q) * Vector3::z() - Vector3::x()).norm() < 1e-15);
        assert!((Axis::Z.rotation(q) * Vector3::x() - Vector3::y()).norm() < 1e-15);
    }
}
