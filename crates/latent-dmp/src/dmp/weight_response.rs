//! The movement's linear dependence on the forcing weights.
//!
//! For a fixed modulation, the generated movement is affine in the weights ([`super::response`]):
//! dimension $j$ at output node $u_i$ is
//!
//! $$z_{ij}(W + \Delta) = z_{ij}(W) + s_j\,(G\,\Delta)_{ij},$$
//!
//! where column $k$ of $G$ ($N \times n$) is the RK4 response to the single input
//! $\varphi_k(\xi(u))$, and likewise for the velocity ($\tau\,G_v$) and the acceleration
//! ($\tau^2 G_a$). [`Dmp::weight_response`] returns $G, G_v, G_a$ (normalised time), so that a
//! caller varying the weights (policy improvement, [`crate::pipeline::improve`]) generates every
//! variation in $O(N n d)$ from one generation with the learned weights, without building
//! responses again. [`Dmp::with_weights`] is the same DMP with other weights.
//!
//! # References
//! * See [`super::response`].

use nalgebra::DMatrix;

use super::integrate::check_samples;
use super::{Dmp, DmpError, response::ResponseCache};

/// The responses $G$, $G_v$, $G_a$ of positions, normalised velocities $dz/du$ and normalised
/// accelerations $d^2z/du^2$ to each basis function's unit weight, for `n` output samples.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightResponse {
    /// Position responses, `n × K` (one column per basis function).
    pub pos: DMatrix<f64>,
    /// Velocity responses per unit of normalised time, `n × K` (multiply by $\tau$).
    pub vel: DMatrix<f64>,
    /// Acceleration responses per unit of normalised time squared, `n × K` (multiply by
    /// $\tau^2$).
    pub acc: DMatrix<f64>,
}

impl Dmp {
    /// The responses to unit weights for `n` output samples (see the [module
    /// docs](self)).
    ///
    /// # Errors
    /// `n < 2`.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams, Modulation};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(20, 1, |k, _| (k as f64 / 19.0).powi(2));
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// let g = dmp.weight_response(33).unwrap();
    /// let mut w = dmp.weights().clone();
    /// w[(3, 0)] += 0.5;
    /// let moved = dmp.with_weights(w).unwrap().generate(&Modulation::default(), 33).unwrap();
    /// let base = dmp.generate(&Modulation::default(), 33).unwrap();
    /// assert!((moved.pos[(16, 0)] - base.pos[(16, 0)] - 0.5 * g.pos[(16, 3)]).abs() < 1e-12);
    /// ```
    pub fn weight_response(&self, n: usize) -> Result<WeightResponse, DmpError> {
        check_samples(n)?;
        let k = self.basis.len();
        let mut unit = self.clone();
        unit.weights = DMatrix::identity(k, k);
        unit.cache = ResponseCache::default();
        let r = unit.response(n);
        Ok(WeightResponse {
            pos: r.shape_z.clone(),
            vel: r.shape_v.clone(),
            acc: r.shape_a.clone(),
        })
    }

    /// The same DMP with the weights `w` (`K × d`, as [`Dmp::weights`]).
    ///
    /// # Errors
    /// [`DmpError::ShapeMismatch`] for another shape, [`DmpError::NonFinite`] for NaN or
    /// infinite weights.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(20, 2, |k, j| (k as f64 / 19.0).powi(j as i32 + 1));
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// let zero = dmp.with_weights(DMatrix::zeros(dmp.weights().nrows(), 2)).unwrap();
    /// assert!(zero.weights().iter().all(|w| *w == 0.0));
    /// assert!(dmp.with_weights(DMatrix::zeros(1, 1)).is_err());
    /// ```
    pub fn with_weights(&self, w: DMatrix<f64>) -> Result<Dmp, DmpError> {
        let (rows, cols) = self.weights.shape();
        if w.shape() != (rows, cols) {
            return Err(DmpError::ShapeMismatch {
                what: "weights",
                expected_rows: rows,
                expected_cols: cols,
                found_rows: w.nrows(),
                found_cols: w.ncols(),
            });
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(&w) {
            return Err(DmpError::NonFinite {
                what: "weights",
                row,
                col,
            });
        }
        let mut out = self.clone();
        out.weights = w;
        out.cache = ResponseCache::default();
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dmp::{DmpParams, Modulation};

    #[test]
    fn perturbed_weights_are_the_base_movement_plus_the_scaled_response() {
        let demo = DMatrix::from_fn(25, 2, |k, j| {
            let s = k as f64 / 24.0;
            (j as f64 + 1.0) * s * s + 0.2 * (3.0 * s).sin()
        });
        let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.5, &demo).unwrap();
        let n = 41;
        let g = dmp.weight_response(n).unwrap();
        let delta = DMatrix::from_fn(dmp.weights().nrows(), 2, |i, j| {
            ((i * 7 + j * 3) % 5) as f64 - 2.0
        });
        let m = Modulation::default()
            .with_start(vec![0.1, -0.3])
            .with_goal(vec![1.7, 2.9])
            .with_tau(0.8);
        let moved = dmp
            .with_weights(dmp.weights() + &delta)
            .unwrap()
            .generate(&m, n)
            .unwrap();
        let base = dmp.generate(&m, n).unwrap();
        let s = dmp.amplification(&m).unwrap();
        let tau = 0.8;
        for (j, &sj) in s.iter().enumerate() {
            let dz = &g.pos * delta.column(j) * sj;
            let dv = &g.vel * delta.column(j) * (sj * tau);
            let da = &g.acc * delta.column(j) * (sj * tau * tau);
            for i in 0..n {
                let scale = 1.0 + moved.acc[(i, j)].abs();
                assert!((moved.pos[(i, j)] - base.pos[(i, j)] - dz[i]).abs() < 1e-10);
                assert!((moved.vel[(i, j)] - base.vel[(i, j)] - dv[i]).abs() < 1e-10 * scale);
                assert!((moved.acc[(i, j)] - base.acc[(i, j)] - da[i]).abs() < 1e-9 * scale);
            }
        }
    }

    #[test]
    fn other_shapes_and_non_finite_weights_are_refused() {
        let demo = DMatrix::from_fn(10, 1, |k, _| k as f64);
        let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
        let k = dmp.weights().nrows();
        assert!(matches!(
            dmp.with_weights(DMatrix::zeros(k, 2)),
            Err(DmpError::ShapeMismatch {
                what: "weights",
                ..
            })
        ));
        let mut w = DMatrix::zeros(k, 1);
        w[(2, 0)] = f64::NAN;
        assert!(matches!(
            dmp.with_weights(w),
            Err(DmpError::NonFinite {
                what: "weights",
                row: 2,
                col: 0
            })
        ));
    }
}
