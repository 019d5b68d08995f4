//! Task costs: the arm via-point and the task-point target (see the [module docs](super)).

use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};

use super::{Cost, CostFailure, ImproveError, Rollout};
use crate::kinematics::lwr::{D_BS, D_EW, D_SE, D_WF, JointVector, Lwr4};
use crate::pipeline::{Body, BonePoint, LatentDmpModel};

/// dmpbbo's arm demo weight of the mean squared acceleration.
pub const ACCELERATION_WEIGHT: f64 = 1e-4;

/// The KUKA LWR 4+ flange passes the Cartesian point `point` (robot base frame, metres) at
/// the fraction `at` of the movement:
///
/// $$J = \lVert p_{\text{flange}}(q(t_{\text{at}})) - p_{\text{via}} \rVert + w_a
///   \frac{1}{N\,7}\sum_{i,j} \ddot q_{ij}^2,$$
///
/// with $q(t_{\text{at}})$ interpolated linearly between the nearest samples and $w_a =
/// 10^{-4}$, as in dmpbbo's arm demo (`TaskViapoint`: the distance itself, not its square;
/// dmpbbo takes the DMP's accelerations, here second differences of the decoded poses).
/// With the squared distance the acceleration term outweighs the via-point below a few
/// centimetres on the LWR data set (mean squared accelerations of ~10 rad²/s⁴), so 1 cm
/// would not be the optimum. The task error is the distance. The
/// end stays the searched DMP's goal: without `goal` in the [`Selection`](super::Selection)
/// the movement ends at the demonstrated (requested) goal.
///
/// # Example
/// ```
/// use latent_dmp::pipeline::improve::ViaPoint;
/// use nalgebra::Vector3;
/// let v = ViaPoint::new(Vector3::new(0.6, 0.0, 0.45), 0.5).unwrap();
/// assert!(ViaPoint::new(Vector3::new(2.0, 0.0, 0.3), 0.5).is_err());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViaPoint {
    /// The via-point (m, base frame).
    pub point: Vector3<f64>,
    /// When, as a fraction of the movement in $[0, 1]$.
    pub at: f64,
    /// Weight $w_a$ of the mean squared joint acceleration.
    pub acceleration_weight: f64,
    /// The robot.
    pub robot: Lwr4,
}

/// The LWR 4+'s reach from the shoulder (m): $d_{se} + d_{ew} + d_{wf}$.
pub const LWR_REACH: f64 = D_SE + D_EW + D_WF;

impl ViaPoint {
    /// The via-point `point` at fraction `at`, with dmpbbo's acceleration weight.
    ///
    /// # Errors
    /// A non-finite point or `at` outside $[0, 1]$ ([`ImproveError::InvalidSetting`]); a
    /// point farther from the shoulder $(0, 0, d_{bs})$ than [`LWR_REACH`]
    /// ([`ImproveError::Unreachable`]).
    pub fn new(point: Vector3<f64>, at: f64) -> Result<Self, ImproveError> {
        if let Some(x) = point.iter().find(|x| !x.is_finite()) {
            return Err(ImproveError::InvalidSetting {
                name: "via-point coordinate",
                value: *x,
                expected: "finite metres",
            });
        }
        if !(0.0..=1.0).contains(&at) {
            return Err(ImproveError::InvalidSetting {
                name: "via-point time (--at)",
                value: at,
                expected: "a fraction of the movement in [0, 1]",
            });
        }
        let distance = (point - Vector3::new(0.0, 0.0, D_BS)).norm();
        if distance > LWR_REACH {
            return Err(ImproveError::Unreachable {
                what: "via-point",
                x: point.x,
                y: point.y,
                z: point.z,
                distance,
                reach: LWR_REACH,
            });
        }
        Ok(Self {
            point,
            at,
            acceleration_weight: ACCELERATION_WEIGHT,
            robot: Lwr4::default(),
        })
    }

    /// The flange position at the via-point time of the joint trajectory `q` (`N × 7`).
    ///
    /// # Errors
    /// Another number of columns or fewer than 2 rows.
    pub fn flange_at(&self, q: &DMatrix<f64>) -> Result<Vector3<f64>, CostFailure> {
        if q.ncols() != 7 || q.nrows() < 2 {
            return Err(format!(
                "the via-point task needs 7-joint LWR movements of at least 2 poses, got {}x{}",
                q.nrows(),
                q.ncols()
            )
            .into());
        }
        let x = self.at * (q.nrows() - 1) as f64;
        let i = (x.floor() as usize).min(q.nrows() - 2);
        let f = x - i as f64;
        let row = JointVector::from_fn(|j, _| (1.0 - f) * q[(i, j)] + f * q[(i + 1, j)]);
        Ok(self.robot.flange(&row).translation.vector)
    }

    fn distance(&self, r: &Rollout<'_>) -> Result<f64, CostFailure> {
        Ok((self.flange_at(r.joints)? - self.point).norm())
    }
}

impl Cost for ViaPoint {
    fn cost(&self, r: &Rollout<'_>) -> Result<f64, CostFailure> {
        Ok(self.cost_and_error(r)?.0)
    }

    fn cost_and_error(&self, r: &Rollout<'_>) -> Result<(f64, Option<f64>), CostFailure> {
        let d = self.distance(r)?;
        Ok((
            d + self.acceleration_weight * r.mean_squared_acceleration(),
            Some(d),
        ))
    }

    fn task_error(&self, r: &Rollout<'_>) -> Option<f64> {
        self.distance(r).ok()
    }

    fn describe(&self) -> String {
        format!(
            "via-point ({:.4}, {:.4}, {:.4}) m at {} of the movement: distance + {:e} · mean squared joint acceleration",
            self.point.x, self.point.y, self.point.z, self.at, self.acceleration_weight
        )
    }
}

/// The task point `point` (a [`BonePoint`], relative to its origin; metres, the skeleton's
/// frame, Y up) reaches `target`:
///
/// $$J = \min_t \lVert v_t - v^\dagger \rVert + w_a \overline{\ddot q^2} / \overline{\ddot q^{*2}}
///   + w_\sigma \overline{\sigma^2(z_t)},$$
///
/// with $v_t$ the point's path ([`Body::point_path`]), the mean squared joint acceleration
/// relative to the demonstrations' ($\overline{\ddot q^{*2}}$, so that the term does not
/// depend on the angle unit), and the mean GP predictive variance along the latent
/// trajectory (the "stay natural" term; 0 for models without a variance). The task error is
/// $\min_t \lVert v_t - v^\dagger\rVert$.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointTarget {
    /// The target, the point relative to its origin (m).
    pub target: Vector3<f64>,
    /// The task point.
    pub point: BonePoint,
    /// The body whose forward kinematics places the point.
    pub body: Body,
    /// Weight $w_a$ of the mean squared joint acceleration (default [`ACCELERATION_WEIGHT`]).
    pub acceleration_weight: f64,
    /// Weight $w_\sigma$ of the mean predictive variance (default 0).
    pub variance_weight: f64,
    /// The demonstrations' mean squared joint acceleration $\overline{\ddot q^{*2}}$.
    pub demonstrated_acceleration: f64,
}

impl PointTarget {
    /// The target `margin` metres above the highest demonstration of the model's task point
    /// ([`LatentDmpModel::task_point`]): the point at full extension (largest $\lVert v_t
    /// \rVert$) of the demonstration whose point peaks highest, its height raised to that
    /// peak + `margin`. `task` names the task in errors.
    ///
    /// # Errors
    /// A model without a task point in its body, a non-finite margin.
    pub fn above_demonstrations<M>(
        model: &LatentDmpModel<M>,
        margin: f64,
        task: &'static str,
    ) -> Result<Self, ImproveError> {
        if !margin.is_finite() {
            return Err(ImproveError::InvalidSetting {
                name: "target margin",
                value: margin,
                expected: "finite metres",
            });
        }
        let Some(point) = model.task_point() else {
            return Err(ImproveError::Task {
                task,
                reason: "the model's task function is about no point of its body".into(),
            });
        };
        let mut best: Option<(f64, Vector3<f64>)> = None;
        let (mut acc_sum, mut acc_n) = (0.0, 0usize);
        let mut acc = DMatrix::zeros(0, 0);
        for (s, demo) in model.demos.iter().enumerate() {
            let y = model.training.sequence(s);
            let dt = demo.meta.duration / (y.nrows().max(2) - 1) as f64;
            super::policy::second_differences(&y, dt, &mut acc);
            acc_sum += acc.iter().map(|a| a * a).sum::<f64>();
            acc_n += acc.len();
            let v = model.body.point_path(&y, point)?;
            let peak = v.iter().map(|v| v.y).fold(f64::NEG_INFINITY, f64::max);
            let ext = v
                .iter()
                .copied()
                .max_by(|a, b| a.norm().total_cmp(&b.norm()))
                .unwrap_or_default();
            if best.is_none_or(|(p, _)| peak > p) {
                best = Some((peak, ext));
            }
        }
        let (peak, mut target) = best.ok_or(ImproveError::Task {
            task,
            reason: "the model has no demonstrations".into(),
        })?;
        target.y = peak + margin;
        Ok(Self {
            target,
            point,
            body: model.body.clone(),
            acceleration_weight: ACCELERATION_WEIGHT,
            variance_weight: 0.0,
            demonstrated_acceleration: if acc_n > 0 && acc_sum > 0.0 {
                acc_sum / acc_n as f64
            } else {
                1.0
            },
        })
    }

    /// $\min_t \lVert v_t - v^\dagger \rVert$ of the joint trajectory `q` (`N × D`), through
    /// [`Body::for_each_point`] (no allocation for ASF bodies).
    ///
    /// # Errors
    /// Poses the body cannot place (another width, non-finite entries).
    pub fn distance_of(&self, q: &DMatrix<f64>) -> Result<f64, CostFailure> {
        let mut best = f64::INFINITY;
        self.body.for_each_point(q, self.point, |_, v| {
            best = best.min((v - self.target).norm());
        })?;
        Ok(best)
    }

    fn distance(&self, r: &Rollout<'_>) -> Result<f64, CostFailure> {
        self.distance_of(r.joints)
    }
}

impl Cost for PointTarget {
    fn cost(&self, r: &Rollout<'_>) -> Result<f64, CostFailure> {
        Ok(self.cost_and_error(r)?.0)
    }

    fn cost_and_error(&self, r: &Rollout<'_>) -> Result<(f64, Option<f64>), CostFailure> {
        let d = self.distance(r)?;
        let mut c = d + self.acceleration_weight * r.mean_squared_acceleration()
            / self.demonstrated_acceleration;
        if self.variance_weight > 0.0
            && let Some(var) = r.predictive_variance()?
        {
            c += self.variance_weight * var.mean();
        }
        Ok((c, Some(d)))
    }

    fn task_error(&self, r: &Rollout<'_>) -> Option<f64> {
        self.distance(r).ok()
    }

    fn describe(&self) -> String {
        format!(
            "point target: {} at ({:.4}, {:.4}, {:.4}) m from {}: min distance + {:e} · mean squared joint acceleration / the demonstrations' + {:e} · mean predictive variance",
            self.point.bone,
            self.target.x,
            self.target.y,
            self.target.z,
            self.point.origin,
            self.acceleration_weight,
            self.variance_weight
        )
    }
}
