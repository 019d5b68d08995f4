//! Pose vectors: the joint-space representation of a frame used by the latent models.
//!
//! A pose vector (radians) holds, in this order:
//!
//! 1. the root orientation as yaw, pitch, roll about the Y-up world axes,
//!    $R_{\mathrm{root}} = R_y(\psi)\,R_x(\theta)\,R_z(\phi)$ (channels `root.yaw`,
//!    `root.pitch`, `root.roll`), unless [`RootOrientation::Dropped`];
//! 2. every rotational DOF of every other bone, in skeleton channel order
//!    (`lowerback.rx`, `lowerback.ry`, …; CMU subject 13: 56 channels of 28 bones).
//!
//! The root translation is removed (the paper fixes the root at the origin).
//!
//! Why re-express the root orientation: CMU stores it as Euler angles
//! $R_{\mathrm{root}} = R_z(r_z) R_y(r_y) R_x(r_x)$ whose values drift by multiples of 360°
//! and pass near gimbal lock of that order, so the raw numbers jump between samples although
//! the body turns smoothly. For an upright subject (Y up) the decomposition
//! $R_y(\psi) R_x(\theta) R_z(\phi)$ locks only at $\theta = \pm 90°$ (lying horizontally), so
//! yaw $\psi$ (heading), pitch $\theta$ (forward lean) and roll $\phi$ (sideways lean) are
//! smooth; $\psi$ and $\phi$ are unwrapped along the frames of a segment (each shifted by the
//! multiple of $2\pi$ nearest the previous sample), starting in $(-\pi, \pi]$.
//! [`RootOrientation::RelativeYaw`] subtracts the first frame's yaw so that all segments
//! start facing the same way.
//!
//! The inverse mapping [`PoseLayout::frame_from_pose`] rebuilds an AMC frame: bone channels
//! back to the file unit, and $M_{\mathrm{root}} = C_0^\top R_y(\psi) R_x(\theta) R_z(\phi) C_0$
//! decomposed into the root's `RX RY RZ` order.
//!
//! Channels that do not move in the data (range below a tolerance, e.g. clavicles and
//! fingers in CMU subject 13's boxing trial) are marked by [`PoseLayout::mark_constant`] so
//! that normalised errors can exclude them.
//!
//! # References
//! - S. Bitzer and S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   Humanoids 2009, §IV-B (poses of Euler angles in radians, root fixed at the origin).

use super::DataError;
use super::amc::Motion;
use super::euler::{Axis, EulerOrder, unwrap_angle};
use super::skeleton::{AngleUnit, Dof, Skeleton};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// How the root orientation enters the pose vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum RootOrientation {
    /// Yaw, pitch, roll $R_y R_x R_z$, unwrapped along each segment (default).
    #[default]
    YawPitchRoll,
    /// No root orientation in the pose vector.
    Dropped,
    /// Like `YawPitchRoll`, with the yaw relative to the segment's first frame.
    RelativeYaw,
}

/// Where a pose-vector entry comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PoseSource {
    /// Root yaw $\psi$.
    RootYaw,
    /// Root pitch $\theta$.
    RootPitch,
    /// Root roll $\phi$.
    RootRoll,
    /// A skeleton channel (index into [`Skeleton::channels`]), in radians.
    Channel(usize),
}

/// Product order of the root decomposition: $R_y(\psi) R_x(\theta) R_z(\phi)$.
pub const ROOT_ORDER: EulerOrder = EulerOrder([Axis::Y, Axis::X, Axis::Z]);

/// The layout of pose vectors for a skeleton.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseLayout {
    /// Channel names (`root.yaw`, `lhumerus.rx`, …).
    pub names: Vec<String>,
    /// Source of each entry.
    pub sources: Vec<PoseSource>,
    /// Entries that are constant over the data (see [`PoseLayout::mark_constant`]).
    pub constant: Vec<bool>,
    /// Root orientation handling.
    pub root: RootOrientation,
    /// Root rotation channels (skeleton channel indices) with the product order of their
    /// Euler angles.
    root_channels: Vec<usize>,
    root_order: Option<EulerOrder>,
}

impl PoseLayout {
    /// The layout for `skel` (the root needs three distinct rotation DOFs unless dropped).
    ///
    /// ```
    /// # fn main() -> Result<(), latent_dmp::data::DataError> {
    /// use latent_dmp::data::{read_asf, PoseLayout, RootOrientation};
    /// let skel = read_asf(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/13.asf"))?;
    /// let layout = PoseLayout::new(&skel, RootOrientation::default())?;
    /// assert_eq!(layout.dim(), 59);
    /// assert_eq!(layout.names[0], "root.yaw");
    /// # Ok(()) }
    /// ```
    pub fn new(skel: &Skeleton, root: RootOrientation) -> Result<Self, DataError> {
        let mut names = Vec::new();
        let mut sources = Vec::new();
        let root_bone = &skel.bones[0];
        let mut root_channels = Vec::new();
        let mut applied = Vec::new();
        for (k, d) in root_bone.dofs.iter().enumerate() {
            if let Dof::R(a) = d {
                root_channels.push(root_bone.channel_offset + k);
                applied.push(*a);
            }
        }
        let root_order = if applied.len() == 3 {
            EulerOrder::new([applied[2], applied[1], applied[0]])
        } else {
            None
        };
        if root != RootOrientation::Dropped {
            if root_order.is_none() {
                return Err(DataError::Invalid(
                    "the root needs three distinct rotation DOFs for yaw-pitch-roll".into(),
                ));
            }
            for (n, s) in [
                ("root.yaw", PoseSource::RootYaw),
                ("root.pitch", PoseSource::RootPitch),
                ("root.roll", PoseSource::RootRoll),
            ] {
                names.push(n.to_string());
                sources.push(s);
            }
        }
        for (ci, ch) in skel.channels.iter().enumerate() {
            if ch.bone == 0 {
                continue;
            }
            if let Dof::R(_) = ch.dof {
                names.push(format!("{}.{}", skel.bones[ch.bone].name, ch.dof.name()));
                sources.push(PoseSource::Channel(ci));
            }
        }
        let constant = vec![false; names.len()];
        Ok(Self {
            names,
            sources,
            constant,
            root,
            root_channels,
            root_order,
        })
    }

    /// Length of a pose vector.
    pub fn dim(&self) -> usize {
        self.names.len()
    }

    /// Indices of the entries not marked constant.
    pub fn varying(&self) -> Vec<usize> {
        (0..self.dim()).filter(|&j| !self.constant[j]).collect()
    }

    /// Mark entries whose range (max − min) over the rows of `data` is below `tol`
    /// (the experiments use `1e-9`). Returns the number of constant entries.
    pub fn mark_constant(&mut self, data: &DMatrix<f64>, tol: f64) -> Result<usize, DataError> {
        if data.ncols() != self.dim() || data.nrows() == 0 {
            return Err(DataError::Invalid(format!(
                "data is {}×{}, pose vectors have {} entries",
                data.nrows(),
                data.ncols(),
                self.dim()
            )));
        }
        for j in 0..self.dim() {
            let c = data.column(j);
            self.constant[j] = c.max() - c.min() < tol;
        }
        Ok(self.constant.iter().filter(|&&c| c).count())
    }

    /// Root yaw, pitch, roll in $(-\pi, \pi]$, $[-\pi/2, \pi/2]$, $(-\pi, \pi]$ of one frame.
    pub fn root_angles(&self, skel: &Skeleton, frame: &[f64], unit: AngleUnit) -> [f64; 3] {
        ROOT_ORDER.decompose(&skel.local_rotation(0, frame, unit))
    }

    /// Pose vectors of all frames of `motion` (one row per frame), root angles unwrapped.
    ///
    /// ```
    /// # fn main() -> Result<(), latent_dmp::data::DataError> {
    /// use latent_dmp::data::{read_asf, read_amc, PoseLayout, RootOrientation};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
    /// let skel = read_asf(format!("{dir}13.asf"))?;
    /// let m = read_amc(format!("{dir}13_17.amc"), &skel)?.window(2578, 2647)?;
    /// let layout = PoseLayout::new(&skel, RootOrientation::YawPitchRoll)?;
    /// let y = layout.poses(&skel, &m)?;
    /// assert_eq!(y.shape(), (70, 59));
    /// # Ok(()) }
    /// ```
    pub fn poses(&self, skel: &Skeleton, motion: &Motion) -> Result<DMatrix<f64>, DataError> {
        if motion.n_channels != skel.n_channels() {
            return Err(DataError::Invalid(format!(
                "motion has {} channels, the skeleton {}",
                motion.n_channels,
                skel.n_channels()
            )));
        }
        let n = motion.n_frames();
        let mut y = DMatrix::zeros(n, self.dim());
        let mut prev: Option<[f64; 3]> = None;
        let mut yaw0 = 0.0;
        for i in 0..n {
            let f = motion.frame(i);
            let mut ang = [0.0; 3];
            if self.root != RootOrientation::Dropped {
                ang = self.root_angles(skel, f, motion.unit);
                match prev {
                    None => yaw0 = ang[0],
                    Some(p) => {
                        ang[0] = unwrap_angle(ang[0], p[0]);
                        ang[2] = unwrap_angle(ang[2], p[2]);
                    }
                }
                prev = Some(ang);
            }
            for (j, s) in self.sources.iter().enumerate() {
                y[(i, j)] = match *s {
                    PoseSource::RootYaw => {
                        if self.root == RootOrientation::RelativeYaw {
                            ang[0] - yaw0
                        } else {
                            ang[0]
                        }
                    }
                    PoseSource::RootPitch => ang[1],
                    PoseSource::RootRoll => ang[2],
                    PoseSource::Channel(c) => motion.unit.to_radians(f[c]),
                };
            }
        }
        Ok(y)
    }

    /// The skeleton frame (in `unit`) of a pose vector. Channels that the pose does not hold
    /// come from `base` (a frame in `unit`): the root translation, and the root orientation
    /// when dropped; with [`RootOrientation::RelativeYaw`] the yaw of `base` is added back.
    ///
    /// ```
    /// # fn main() -> Result<(), latent_dmp::data::DataError> {
    /// use latent_dmp::data::{read_asf, read_amc, PoseLayout, RootOrientation};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
    /// let skel = read_asf(format!("{dir}13.asf"))?;
    /// let m = read_amc(format!("{dir}13_17.amc"), &skel)?.window(364, 364)?;
    /// let layout = PoseLayout::new(&skel, RootOrientation::YawPitchRoll)?;
    /// let pose: Vec<f64> = layout.poses(&skel, &m)?.row(0).iter().copied().collect();
    /// let frame = layout.frame_from_pose(&skel, &pose, m.frame(0), m.unit)?;
    /// let again: Vec<f64> = layout
    ///     .poses(&skel, &latent_dmp::data::Motion::from_matrix(
    ///         &skel, 1, m.unit, &nalgebra::DMatrix::from_row_slice(1, frame.len(), &frame))?)?
    ///     .row(0).iter().copied().collect();
    /// assert!(pose.iter().zip(&again).all(|(a, b)| (a - b).abs() < 1e-10));
    /// # Ok(()) }
    /// ```
    pub fn frame_from_pose(
        &self,
        skel: &Skeleton,
        pose: &[f64],
        base: &[f64],
        unit: AngleUnit,
    ) -> Result<Vec<f64>, DataError> {
        if pose.len() != self.dim() || base.len() != skel.n_channels() {
            return Err(DataError::Invalid(format!(
                "pose has {} entries (expected {}), base frame {} (expected {})",
                pose.len(),
                self.dim(),
                base.len(),
                skel.n_channels()
            )));
        }
        if let Some(j) = pose.iter().position(|v| !v.is_finite()) {
            return Err(DataError::Invalid(format!(
                "non-finite pose entry {j} ({})",
                self.names[j]
            )));
        }
        let mut frame = base.to_vec();
        let mut ang = [0.0; 3];
        for (j, s) in self.sources.iter().enumerate() {
            match *s {
                PoseSource::RootYaw => ang[0] = pose[j],
                PoseSource::RootPitch => ang[1] = pose[j],
                PoseSource::RootRoll => ang[2] = pose[j],
                PoseSource::Channel(c) => frame[c] = unit.from_radians(pose[j]),
            }
        }
        if self.root != RootOrientation::Dropped {
            if self.root == RootOrientation::RelativeYaw {
                ang[0] += self.root_angles(skel, base, unit)[0];
            }
            let order = self.root_order.expect("checked in new");
            let c = skel.bones[0].axis_frame();
            let m = c.inverse() * ROOT_ORDER.compose(ang) * c;
            let e = order.decompose(&m);
            // product order is the reverse of the DOF order
            let n = self.root_channels.len();
            for (k, &ch) in self.root_channels.iter().enumerate() {
                frame[ch] = unit.from_radians(e[n - 1 - k]);
            }
        }
        Ok(frame)
    }

    /// A motion from pose vectors (one row each), missing channels from `base`.
    pub fn motion_from_poses(
        &self,
        skel: &Skeleton,
        poses: &DMatrix<f64>,
        base: &[f64],
        unit: AngleUnit,
        first_frame: usize,
    ) -> Result<Motion, DataError> {
        let mut m = Motion::new(skel, first_frame, unit);
        let mut row = vec![0.0; self.dim()];
        for i in 0..poses.nrows() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = poses[(i, j)];
            }
            m.values
                .extend(self.frame_from_pose(skel, &row, base, unit)?);
        }
        Ok(m)
    }
}
