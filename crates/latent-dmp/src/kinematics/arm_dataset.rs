//! The upward-movement data set of the LWR 4+ (the paper's §IV-A, Figs. 2, 5, 6).
//!
//! # Task space
//!
//! The 2-D task space is a vertical plane $x = x_\ell$ (`line_x`) in front of the robot,
//! in the base frame: the flange position is $p = (x_\ell,\; u,\; h)$ with $u$ the horizontal
//! position along the line (the base $y$ coordinate) and $h$ the height above the base.
//! The tool orientation is fixed (`tool_orientation`, default: flange $z$ axis pointing
//! straight down, flange $x$ axis along the base $-x$, i.e. $R = R_y(\pi)$, which keeps
//! $q_7$ near zero).
//!
//! # Movements
//!
//! Movement $k = 0, \dots, K-1$ ($K = 36$) starts at
//! $u_k = u_{\text{first}} + k\,(u_{\text{last}} - u_{\text{first}})/(K-1)$ and moves straight
//! up from $h_{\text{start}}$ to $h_{\text{end}}$ with minimum-jerk timing
//!
//! $$ h(t) = h_{\text{start}} + (h_{\text{end}} - h_{\text{start}})\, s(t/\tau),\quad
//!    s(\sigma) = 10\sigma^3 - 15\sigma^4 + 6\sigma^5, $$
//!
//! sampled at $t_j = \tau\, j/(T-1)$, $j = 0, \dots, T-1$ (`n_samples`, `duration`). Every
//! flange pose is mapped to joint space by [`Lwr4::inverse`] at the fixed swivel angle
//! `swivel` and configuration `configuration`: that is the consistent redundancy resolution
//! of the data set. The same construction at any $u$ gives the ground truth of movements
//! between the demonstrations ([`ArmDatasetParams::ground_truth`]).
//!
//! # Default geometry
//!
//! $x_\ell = 0.6$ m, $u \in [-0.2, 0.2]$ m (spacing 11.4 mm), $h$ from 0.25 m to 0.55 m
//! (movement length 0.30 m), $\psi = 30°$ (elbow swung from above the shoulder–wrist line
//! towards the base $-y$ side, so that all seven joints move; at $\psi = 0$ joints 3 and 5
//! stay at zero), configuration signs (−, +, −), $T = 30$, $\tau = 1$ s. Every sample lies
//! inside the soft joint limits (the closest joint stays more than 15° inside them) and away
//! from singularities ($|\sin q_2|, |\sin q_4|, |\sin q_6| > 0.6$); the tests check both.
//! Joint ranges over the data set (degrees): $q_1 \in [-40, -1]$, $q_2 \in [-58, -38]$,
//! $q_3 \in [36, 46]$, $q_4 \in [53, 81]$, $q_5 \in [-37, -26]$, $q_6 \in [-93, -57]$,
//! $q_7 \in [-5, 39]$.
//!
//! # Example
//! ```
//! use latent_dmp::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
//! let data = ArmDataset::generate(&ArmDatasetParams::default()).unwrap();
//! assert_eq!(data.movements().len(), 36);
//! assert_eq!(data.movements()[0].joints.shape(), (30, 7));
//! // ground truth of a movement between demonstrations 3 and 4
//! let u = 0.5 * (data.position(3).unwrap() + data.position(4).unwrap());
//! let gt = data.params().ground_truth(u).unwrap();
//! assert!((gt.task[(0, 0)] - u).abs() < 1e-15);
//! ```
//!
//! # References
//!
//! - S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   IEEE-RAS Humanoids 2009, §IV-A.
//! - T. Flash, N. Hogan, "The coordination of arm movements: an experimentally confirmed
//!   mathematical model", J. Neuroscience 5(7), 1985 (minimum-jerk profile).

use super::error::{KinematicsError, LimitKind};
use super::lwr::{ArmConfiguration, IkParams, JointVector, Lwr4};
use crate::sequences::Sequences;
use nalgebra::{DMatrix, Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Geometry, timing and redundancy rule of the upward-movement data set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmDatasetParams {
    /// Number of movements $K$. Default: 36 (as in the paper).
    pub n_movements: usize,
    /// Samples per movement $T$. Default: 30.
    pub n_samples: usize,
    /// Distance $x_\ell$ of the vertical task plane in front of the base (m). Default: 0.6.
    pub line_x: f64,
    /// Horizontal position of the first movement along the line, base $y$ (m). Default: −0.2.
    pub u_first: f64,
    /// Horizontal position of the last movement (m). Default: 0.2.
    pub u_last: f64,
    /// Flange height at the start of every movement (m). Default: 0.25.
    pub h_start: f64,
    /// Flange height at the end of every movement (m); above `h_start`. Default: 0.55.
    pub h_end: f64,
    /// Duration $\tau$ of a movement (s). Default: 1.
    pub duration: f64,
    /// Fixed flange orientation in the base frame. Default: $R_y(\pi)$ (pointing down).
    pub tool_orientation: UnitQuaternion<f64>,
    /// Swivel angle $\psi$ of the redundancy resolution (rad). Default: 30° (π/6).
    pub swivel: f64,
    /// Configuration signs of the inverse kinematics. Default: [`ArmConfiguration::default`].
    pub configuration: ArmConfiguration,
    /// Limits every sample must respect. Default: [`LimitKind::Soft`].
    pub limits: LimitKind,
    /// The robot model. Default: [`Lwr4::default`].
    pub robot: Lwr4,
}

impl Default for ArmDatasetParams {
    fn default() -> Self {
        Self {
            n_movements: 36,
            n_samples: 30,
            line_x: 0.6,
            u_first: -0.2,
            u_last: 0.2,
            h_start: 0.25,
            h_end: 0.55,
            duration: 1.0,
            tool_orientation: UnitQuaternion::from_axis_angle(&Vector3::y_axis(), PI),
            swivel: PI / 6.0,
            configuration: ArmConfiguration::default(),
            limits: LimitKind::Soft,
            robot: Lwr4::default(),
        }
    }
}

/// One movement: flange poses, task-space coordinates and joint trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmMovement {
    /// Horizontal position $u$ along the line (m).
    pub u: f64,
    /// Sample times $t_j$ (s).
    pub times: Vec<f64>,
    /// Task-space trajectory, $T \times 2$: columns $(u, h)$ (m).
    pub task: DMatrix<f64>,
    /// Flange poses in the base frame, one per sample.
    pub poses: Vec<Isometry3<f64>>,
    /// Joint trajectory, $T \times 7$ (rad), one row per sample.
    pub joints: DMatrix<f64>,
}

/// Forward kinematics of one sample of a joint trajectory, expressed in the task space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TaskSample {
    /// Flange position in the base frame (m).
    pub position: Vector3<f64>,
    /// Horizontal position along the line, $p_y$ (m).
    pub u: f64,
    /// Height, $p_z$ (m).
    pub h: f64,
    /// Distance from the task plane, $p_x - x_\ell$ (m).
    pub depth: f64,
    /// Angle between the flange orientation and the tool orientation (rad).
    pub orientation_error: f64,
    /// Swivel angle (rad); `None` where it is undefined (vertical shoulder–wrist line or
    /// stretched elbow).
    pub swivel: Option<f64>,
}

/// The angle (rad, in $[0, \pi]$) of the rotation taking `a` to `b`, computed as
/// $2\,\operatorname{atan2}(\lVert \mathrm{vec} \rVert, |w|)$ of $a^{-1} b$ (accurate for small
/// angles, unlike the arccosine of $w$).
pub fn rotation_angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let d = a.inverse() * b;
    2.0 * d.imag().norm().atan2(d.w.abs())
}

/// The joint vector in row `row` of a $T \times 7$ trajectory.
pub fn joint_row(q_traj: &DMatrix<f64>, row: usize) -> JointVector {
    JointVector::from_fn(|i, _| q_traj[(row, i)])
}

fn positive(name: &'static str, value: f64) -> Result<(), KinematicsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(KinematicsError::InvalidParameter {
            name,
            value,
            expected: "finite and > 0",
        })
    }
}

fn finite(name: &'static str, value: f64) -> Result<(), KinematicsError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(KinematicsError::InvalidParameter {
            name,
            value,
            expected: "finite",
        })
    }
}

impl ArmDatasetParams {
    /// Validate the parameters (counts, finite geometry, `u_last > u_first`,
    /// `h_end > h_start`, positive duration, the robot model).
    ///
    /// ```
    /// use latent_dmp::kinematics::arm_dataset::ArmDatasetParams;
    /// assert!(ArmDatasetParams::default().check().is_ok());
    /// let bad = ArmDatasetParams { h_end: 0.1, ..ArmDatasetParams::default() };
    /// assert!(bad.check().is_err());
    /// ```
    pub fn check(&self) -> Result<(), KinematicsError> {
        if self.n_movements < 2 {
            return Err(KinematicsError::InvalidParameter {
                name: "n_movements",
                value: self.n_movements as f64,
                expected: "at least 2",
            });
        }
        if self.n_samples < 2 {
            return Err(KinematicsError::InvalidParameter {
                name: "n_samples",
                value: self.n_samples as f64,
                expected: "at least 2",
            });
        }
        finite("line_x", self.line_x)?;
        finite("u_first", self.u_first)?;
        finite("u_last", self.u_last)?;
        finite("h_start", self.h_start)?;
        finite("h_end", self.h_end)?;
        finite("swivel", self.swivel)?;
        positive("u_last - u_first", self.u_last - self.u_first)?;
        positive("h_end - h_start", self.h_end - self.h_start)?;
        positive("duration", self.duration)?;
        if let Some(c) = self.tool_orientation.coords.iter().find(|c| !c.is_finite()) {
            return Err(KinematicsError::InvalidParameter {
                name: "tool_orientation",
                value: *c,
                expected: "finite quaternion",
            });
        }
        self.robot.check()
    }

    /// Horizontal position $u_k$ of movement `index`.
    pub fn position(&self, index: usize) -> Result<f64, KinematicsError> {
        if index >= self.n_movements {
            return Err(KinematicsError::MovementIndex {
                index,
                count: self.n_movements,
            });
        }
        let step = (self.u_last - self.u_first) / (self.n_movements - 1) as f64;
        Ok(self.u_first + step * index as f64)
    }

    /// Sample times $t_j = \tau j / (T - 1)$ for `n_samples` samples.
    pub fn times(&self, n_samples: usize) -> Vec<f64> {
        let last = (n_samples.max(2) - 1) as f64;
        (0..n_samples)
            .map(|j| self.duration * j as f64 / last)
            .collect()
    }

    /// Minimum-jerk height at time `t` (clamped to $[0, \tau]$).
    pub fn height_at(&self, t: f64) -> f64 {
        let s = (t / self.duration).clamp(0.0, 1.0);
        let phase = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        self.h_start + (self.h_end - self.h_start) * phase
    }

    /// The flange pose at horizontal position `u` and height `h`.
    pub fn flange_pose(&self, u: f64, h: f64) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::new(self.line_x, u, h), self.tool_orientation)
    }

    /// The inverse-kinematics rule of the data set.
    pub fn ik_params(&self) -> IkParams {
        IkParams {
            swivel: self.swivel,
            configuration: self.configuration,
            limits: self.limits,
        }
    }

    /// The task-space trajectory $(u, h(t_j))$, $T \times 2$, of the movement at `u`
    /// sampled with `n_samples` samples.
    pub fn task_trajectory(&self, u: f64, n_samples: usize) -> DMatrix<f64> {
        let times = self.times(n_samples);
        DMatrix::from_fn(n_samples, 2, |j, c| {
            if c == 0 { u } else { self.height_at(times[j]) }
        })
    }

    /// Ground truth of the movement at any horizontal position `u` with the data set's
    /// `n_samples` samples: poses, task trajectory and the joint trajectory of the
    /// redundancy rule. At $u = u_k$ it reproduces movement $k$ exactly.
    ///
    /// ```
    /// use latent_dmp::kinematics::arm_dataset::ArmDatasetParams;
    /// let params = ArmDatasetParams::default();
    /// let gt = params.ground_truth(0.01).unwrap();
    /// assert_eq!(gt.joints.shape(), (30, 7));
    /// ```
    pub fn ground_truth(&self, u: f64) -> Result<ArmMovement, KinematicsError> {
        self.ground_truth_with_samples(u, self.n_samples)
    }

    /// [`ArmDatasetParams::ground_truth`] with another number of samples (≥ 2): the same
    /// movement (same duration and timing law) sampled more finely or coarsely.
    pub fn ground_truth_with_samples(
        &self,
        u: f64,
        n_samples: usize,
    ) -> Result<ArmMovement, KinematicsError> {
        self.check()?;
        finite("u", u)?;
        if n_samples < 2 {
            return Err(KinematicsError::InvalidParameter {
                name: "n_samples",
                value: n_samples as f64,
                expected: "at least 2",
            });
        }
        let times = self.times(n_samples);
        let task = self.task_trajectory(u, n_samples);
        let ik = self.ik_params();
        let mut poses = Vec::with_capacity(n_samples);
        let mut joints = DMatrix::zeros(n_samples, 7);
        for j in 0..n_samples {
            let pose = self.flange_pose(u, task[(j, 1)]);
            let q = self
                .robot
                .inverse(&pose, &ik)
                .map_err(|e| KinematicsError::Sample {
                    u,
                    sample: j,
                    source: Box::new(e),
                })?;
            for i in 0..7 {
                joints[(j, i)] = q[i];
            }
            poses.push(pose);
        }
        Ok(ArmMovement {
            u,
            times,
            task,
            poses,
            joints,
        })
    }

    /// Forward kinematics of a joint trajectory ($T \times 7$, one row per sample) in the
    /// task space: $(u, h)$, distance from the task plane, orientation error and swivel
    /// angle of every sample.
    ///
    /// ```
    /// use latent_dmp::kinematics::arm_dataset::ArmDatasetParams;
    /// let params = ArmDatasetParams::default();
    /// let gt = params.ground_truth(0.05).unwrap();
    /// let ts = params.task_space_of(&gt.joints).unwrap();
    /// assert!((ts[0].u - 0.05).abs() < 1e-12 && (ts[0].h - 0.25).abs() < 1e-12);
    /// assert!(ts[10].orientation_error < 1e-12);
    /// ```
    pub fn task_space_of(&self, q_traj: &DMatrix<f64>) -> Result<Vec<TaskSample>, KinematicsError> {
        if q_traj.ncols() != 7 || q_traj.nrows() < 1 {
            return Err(KinematicsError::Shape {
                rows: q_traj.nrows(),
                cols: q_traj.ncols(),
                expected_cols: 7,
                min_rows: 1,
            });
        }
        (0..q_traj.nrows())
            .map(|j| {
                let q = joint_row(q_traj, j);
                if q.iter().any(|x| !x.is_finite()) {
                    return Err(KinematicsError::NonFinite {
                        what: "joint trajectory",
                        index: j,
                    });
                }
                let pose = self.robot.flange(&q);
                let p = pose.translation.vector;
                Ok(TaskSample {
                    position: p,
                    u: p.y,
                    h: p.z,
                    depth: p.x - self.line_x,
                    orientation_error: rotation_angle(&self.tool_orientation, &pose.rotation),
                    swivel: self.robot.swivel_angle(&q).ok(),
                })
            })
            .collect()
    }
}

/// The generated data set: the parameters and the $K$ movements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmDataset {
    params: ArmDatasetParams,
    movements: Vec<ArmMovement>,
}

impl ArmDataset {
    /// Validate the parameters and generate all movements; fails with
    /// [`KinematicsError::Sample`] naming the movement position and sample when a pose is
    /// unreachable, singular or outside the limits.
    pub fn generate(params: &ArmDatasetParams) -> Result<Self, KinematicsError> {
        params.check()?;
        let movements = (0..params.n_movements)
            .map(|k| params.ground_truth(params.position(k)?))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            params: params.clone(),
            movements,
        })
    }

    /// The parameters the data set was generated with.
    pub fn params(&self) -> &ArmDatasetParams {
        &self.params
    }

    /// The movements, ordered by $u$.
    pub fn movements(&self) -> &[ArmMovement] {
        &self.movements
    }

    /// Movement `index`.
    pub fn movement(&self, index: usize) -> Result<&ArmMovement, KinematicsError> {
        self.movements
            .get(index)
            .ok_or(KinematicsError::MovementIndex {
                index,
                count: self.movements.len(),
            })
    }

    /// Horizontal position $u_k$ of movement `index`.
    pub fn position(&self, index: usize) -> Result<f64, KinematicsError> {
        self.params.position(index)
    }

    /// Ground truth of the movement at any horizontal position `u` (see
    /// [`ArmDatasetParams::ground_truth`]).
    ///
    /// ```
    /// use latent_dmp::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
    /// let data = ArmDataset::generate(&ArmDatasetParams::default()).unwrap();
    /// let gt = data.ground_truth(data.position(5).unwrap()).unwrap();
    /// assert_eq!(&gt, data.movement(5).unwrap());
    /// ```
    pub fn ground_truth(&self, u: f64) -> Result<ArmMovement, KinematicsError> {
        self.params.ground_truth(u)
    }

    /// Task-space forward kinematics of a joint trajectory (see
    /// [`ArmDatasetParams::task_space_of`]).
    pub fn task_space_of(&self, q_traj: &DMatrix<f64>) -> Result<Vec<TaskSample>, KinematicsError> {
        self.params.task_space_of(q_traj)
    }

    /// The joint trajectories of the movements `indices` stacked as [`Sequences`]
    /// ($T \times 7$ each), e.g. the demonstrations of an interpolation experiment.
    ///
    /// ```
    /// use latent_dmp::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
    /// let data = ArmDataset::generate(&ArmDatasetParams::default()).unwrap();
    /// let demos = data.joint_sequences(&[0, 6, 12]).unwrap();
    /// assert_eq!(demos.n_points(), 90);
    /// ```
    pub fn joint_sequences(&self, indices: &[usize]) -> Result<Sequences, KinematicsError> {
        let mats = indices
            .iter()
            .map(|&i| self.movement(i).map(|m| m.joints.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        Sequences::new(&mats).map_err(|_| KinematicsError::InvalidParameter {
            name: "indices",
            value: indices.len() as f64,
            expected: "at least one movement index",
        })
    }
}
