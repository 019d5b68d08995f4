//! Task maps: a point $p(y) \in \mathbb R^3$ of a pose $y$ and its analytic Jacobian
//! $\partial p/\partial y$ (see the [module docs](super) for the maths).

use super::CouplingError;
use crate::data::euler::Axis;
use crate::data::{AngleUnit, Dof, PoseLayout, PoseSource, RootOrientation, Skeleton};
use crate::kinematics::lwr::{JointVector, Lwr4};
use nalgebra::{Matrix3, Vector3};

/// Most rotational degrees of freedom on the chain from the root to a task bone (the CMU
/// wrist has 11 with the root).
pub const MAX_CHAIN_DOFS: usize = 64;

/// A differentiable point of a pose: $p(y)$ (metres) and $\partial p/\partial y$
/// (`3 × D`, row-major: entry $(r, j)$ at `jac[r * D + j]`). Implementations allocate
/// nothing.
///
/// # Example
/// ```
/// use latent_dmp::pipeline::coupling::{LwrFlange, TaskMap};
/// let map = LwrFlange::default();
/// let (mut p, mut jac) = ([0.0; 3], vec![0.0; 21]);
/// map.point_and_jacobian(&[0.0; 7], &mut p, &mut jac).unwrap();
/// assert!((p[2] - 1.1785).abs() < 1e-12);
/// ```
pub trait TaskMap {
    /// Pose dimension $D$.
    fn pose_dim(&self) -> usize;

    /// $p(y)$ into `p` and $\partial p/\partial y$ into `jac` (length $3D$, row-major).
    ///
    /// # Errors
    /// [`CouplingError::PoseLength`] for `y` or `jac` of the wrong length.
    fn point_and_jacobian(
        &self,
        y: &[f64],
        p: &mut [f64; 3],
        jac: &mut [f64],
    ) -> Result<(), CouplingError>;

    /// $p(y)$ alone.
    ///
    /// # Errors
    /// [`CouplingError::PoseLength`] for `y` of the wrong length.
    fn point(&self, y: &[f64]) -> Result<[f64; 3], CouplingError>;
}

fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), CouplingError> {
    if expected == found {
        Ok(())
    } else {
        Err(CouplingError::PoseLength {
            what,
            expected,
            found,
        })
    }
}

/// The flange position of the KUKA LWR 4+ ([`Lwr4`]) in the robot base frame; the pose is
/// the joint vector $q$ (radians), and $\partial p/\partial q$ the linear rows of the
/// geometric Jacobian ([`Lwr4::jacobian`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LwrFlange {
    /// The robot.
    pub robot: Lwr4,
}

impl TaskMap for LwrFlange {
    fn pose_dim(&self) -> usize {
        7
    }

    fn point_and_jacobian(
        &self,
        y: &[f64],
        p: &mut [f64; 3],
        jac: &mut [f64],
    ) -> Result<(), CouplingError> {
        check_len("joint vector", 7, y.len())?;
        check_len("task Jacobian buffer", 21, jac.len())?;
        let q = JointVector::from_column_slice(y);
        let f = self.robot.arm_points(&q).flange;
        let j = self.robot.jacobian(&q);
        *p = [f.x, f.y, f.z];
        for r in 0..3 {
            for c in 0..7 {
                jac[r * 7 + c] = j[(r, c)];
            }
        }
        Ok(())
    }

    fn point(&self, y: &[f64]) -> Result<[f64; 3], CouplingError> {
        check_len("joint vector", 7, y.len())?;
        let f = self
            .robot
            .arm_points(&JointVector::from_column_slice(y))
            .flange;
        Ok([f.x, f.y, f.z])
    }
}

/// Pose index, world rotation axis and pivot of each pose-sourced DOF on a chain.
type ChainAxes = [(usize, Vector3<f64>, Vector3<f64>); MAX_CHAIN_DOFS];

/// Where the angle of a rotational DOF comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Angle {
    /// Pose entry (radians).
    Pose(usize),
    /// Fixed (radians; from the body's base frame).
    Fixed(f64),
}

impl Angle {
    #[inline]
    fn value(self, y: &[f64]) -> f64 {
        match self {
            Angle::Pose(j) => y[j],
            Angle::Fixed(v) => v,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum RootRotation {
    /// $R_y(\psi + \psi_0) R_x(\theta) R_z(\phi)$ from the pose entries (yaw, pitch, roll).
    YawPitchRoll {
        entries: [usize; 3],
        yaw_offset: f64,
    },
    /// Fixed (root orientation not in the pose).
    Fixed(Matrix3<f64>),
}

#[derive(Debug, Clone, PartialEq)]
struct ChainBone {
    c: Matrix3<f64>,
    ct: Matrix3<f64>,
    /// $s\,\ell_b d_b$ (metres).
    offset: Vector3<f64>,
    /// Rotational DOFs in order of application.
    dofs: Vec<(Axis, Angle)>,
}

/// The end point of a skeleton bone by forward kinematics of the skeleton as written into
/// AMC/BVH files (root translation of the body's base frame included), for pose vectors of a
/// [`PoseLayout`]; metres, Y up.
///
/// # Example
/// ```
/// use latent_dmp::data::{read_asf, PoseLayout, RootOrientation, AngleUnit};
/// use latent_dmp::pipeline::coupling::{SkeletonPoint, TaskMap};
/// let skel = read_asf(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/13.asf")).unwrap();
/// let layout = PoseLayout::new(&skel, RootOrientation::YawPitchRoll).unwrap();
/// let base = vec![0.0; skel.n_channels()];
/// let wrist = SkeletonPoint::new(&skel, &layout, AngleUnit::Degrees, &base, "lwrist").unwrap();
/// let p = wrist.point(&vec![0.0; layout.dim()]).unwrap();
/// assert!(p[1] > 0.0); // arms up in the rest pose
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SkeletonPoint {
    bone: String,
    pose_dim: usize,
    root: RootRotation,
    root_position: Vector3<f64>,
    chain: Vec<ChainBone>,
}

#[inline]
fn axis_rotation(a: Axis, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    match a {
        Axis::X => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        Axis::Y => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        Axis::Z => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

impl SkeletonPoint {
    /// The end of `bone` for poses of `layout` on `skeleton`; channels outside the pose come
    /// from `base` (a skeleton frame in `unit`, as [`crate::pipeline::Body::Asf`] holds it).
    ///
    /// # Errors
    /// [`CouplingError::TaskMap`] for an unknown bone, a base frame of the wrong length, or a
    /// chain of more than [`MAX_CHAIN_DOFS`] rotational DOFs.
    pub fn new(
        skeleton: &Skeleton,
        layout: &PoseLayout,
        unit: AngleUnit,
        base: &[f64],
        bone: &str,
    ) -> Result<Self, CouplingError> {
        let target = skeleton
            .require_bone(bone)
            .map_err(|e| CouplingError::TaskMap(e.to_string()))?;
        if base.len() != skeleton.n_channels() {
            return Err(CouplingError::TaskMap(format!(
                "base frame has {} values, the skeleton {} channels",
                base.len(),
                skeleton.n_channels()
            )));
        }
        let mut of_channel = vec![None; skeleton.n_channels()];
        let mut root_entries = [usize::MAX; 3];
        for (j, s) in layout.sources.iter().enumerate() {
            match *s {
                PoseSource::Channel(c) if c < of_channel.len() => of_channel[c] = Some(j),
                PoseSource::Channel(_) => {}
                PoseSource::RootYaw => root_entries[0] = j,
                PoseSource::RootPitch => root_entries[1] = j,
                PoseSource::RootRoll => root_entries[2] = j,
            }
        }
        let root = if layout.root == RootOrientation::Dropped {
            RootRotation::Fixed(*skeleton.local_rotation(0, base, unit).matrix())
        } else {
            if root_entries.contains(&usize::MAX) {
                return Err(CouplingError::TaskMap(
                    "the pose layout lacks a root yaw, pitch or roll entry".into(),
                ));
            }
            let yaw_offset = if layout.root == RootOrientation::RelativeYaw {
                layout.root_angles(skeleton, base, unit)[0]
            } else {
                0.0
            };
            RootRotation::YawPitchRoll {
                entries: root_entries,
                yaw_offset,
            }
        };
        let s = skeleton.scale();
        let root_bone = &skeleton.bones[0];
        let mut t = Vector3::zeros();
        for (k, d) in root_bone.dofs.iter().enumerate() {
            if let Dof::T(a) = d {
                t[a.index()] += base[root_bone.channel_offset + k];
            }
        }
        let root_position = (skeleton.root_position + t) * s;
        let mut path = Vec::new();
        let mut b = Some(target);
        while let Some(i) = b {
            if i != 0 {
                path.push(i);
            }
            b = skeleton.bones[i].parent;
        }
        path.reverse();
        let mut n_dofs = 3;
        let chain: Vec<ChainBone> = path
            .iter()
            .map(|&i| {
                let bone = &skeleton.bones[i];
                let c = *skeleton.axis_frame(i).matrix();
                let dofs: Vec<(Axis, Angle)> = bone
                    .dofs
                    .iter()
                    .enumerate()
                    .filter_map(|(k, d)| match d {
                        Dof::R(a) => {
                            let ch = bone.channel_offset + k;
                            Some((
                                *a,
                                match of_channel[ch] {
                                    Some(j) => Angle::Pose(j),
                                    None => Angle::Fixed(unit.to_radians(base[ch])),
                                },
                            ))
                        }
                        Dof::T(_) => None,
                    })
                    .collect();
                n_dofs += dofs.len();
                ChainBone {
                    c,
                    ct: c.transpose(),
                    offset: bone.direction * (bone.length * s),
                    dofs,
                }
            })
            .collect();
        if n_dofs > MAX_CHAIN_DOFS {
            return Err(CouplingError::TaskMap(format!(
                "bone {bone:?} has {n_dofs} rotational DOFs on its chain, at most {MAX_CHAIN_DOFS} are supported"
            )));
        }
        Ok(Self {
            bone: bone.to_string(),
            pose_dim: layout.dim(),
            root,
            root_position,
            chain,
        })
    }

    /// The bone whose end is the point.
    pub fn bone(&self) -> &str {
        &self.bone
    }

    /// The pose entries the point depends on (the root orientation's and the chain's
    /// rotational DOFs), ascending: every other column of $\partial p/\partial y$ is 0.
    pub fn channels(&self) -> Vec<usize> {
        let mut c: Vec<usize> = match &self.root {
            RootRotation::Fixed(_) => Vec::new(),
            RootRotation::YawPitchRoll { entries, .. } => entries.to_vec(),
        };
        for b in &self.chain {
            for &(_, ang) in &b.dofs {
                if let Angle::Pose(j) = ang {
                    c.push(j);
                }
            }
        }
        c.sort_unstable();
        c.dedup();
        c
    }

    /// The point, and (when `axes` is given) the rotation axis $\omega_k$ and pivot $o_k$ of
    /// every pose-sourced DOF on the chain, with its pose index; returns the number of them.
    fn forward(&self, y: &[f64], mut axes: Option<&mut ChainAxes>) -> (Vector3<f64>, usize) {
        let mut n = 0;
        let mut push = |j: usize, w: Vector3<f64>, o: Vector3<f64>| {
            if let Some(a) = axes.as_deref_mut() {
                a[n] = (j, w, o);
                n += 1;
            }
        };
        let pos = self.root_position;
        let mut r = match &self.root {
            RootRotation::Fixed(m) => *m,
            RootRotation::YawPitchRoll {
                entries,
                yaw_offset,
            } => {
                let ry = axis_rotation(Axis::Y, y[entries[0]] + yaw_offset);
                let rx = axis_rotation(Axis::X, y[entries[1]]);
                let rz = axis_rotation(Axis::Z, y[entries[2]]);
                push(entries[0], Vector3::y(), pos);
                push(entries[1], ry * Vector3::x(), pos);
                let ryx = ry * rx;
                push(entries[2], ryx * Vector3::z(), pos);
                ryx * rz
            }
        };
        let mut pos = pos;
        for b in &self.chain {
            // M = R_{a_n}(θ_n) ⋯ R_{a_1}(θ_1); the world axis of DOF k is
            // R_parent C R_{a_n} ⋯ R_{a_{k+1}} e_{a_k}, all pivoting at the bone's start.
            let mut left = r * b.c;
            for &(a, ang) in b.dofs.iter().rev() {
                if let Angle::Pose(j) = ang {
                    push(j, left.column(a.index()).into_owned(), pos);
                }
                left *= axis_rotation(a, ang.value(y));
            }
            r = left * b.ct;
            pos += r * b.offset;
        }
        (pos, n)
    }
}

impl TaskMap for SkeletonPoint {
    fn pose_dim(&self) -> usize {
        self.pose_dim
    }

    fn point_and_jacobian(
        &self,
        y: &[f64],
        p: &mut [f64; 3],
        jac: &mut [f64],
    ) -> Result<(), CouplingError> {
        let d = self.pose_dim;
        check_len("pose", d, y.len())?;
        check_len("task Jacobian buffer", 3 * d, jac.len())?;
        let mut axes: ChainAxes = [(0usize, Vector3::zeros(), Vector3::zeros()); MAX_CHAIN_DOFS];
        let (x, n) = self.forward(y, Some(&mut axes));
        jac.fill(0.0);
        for &(j, w, o) in &axes[..n] {
            let col = w.cross(&(x - o));
            for r in 0..3 {
                jac[r * d + j] += col[r];
            }
        }
        *p = [x.x, x.y, x.z];
        Ok(())
    }

    fn point(&self, y: &[f64]) -> Result<[f64; 3], CouplingError> {
        check_len("pose", self.pose_dim, y.len())?;
        let (x, _) = self.forward(y, None);
        Ok([x.x, x.y, x.z])
    }
}

/// The task maps a model can be coupled through (see [`super::TaskPoint`]).
#[derive(Debug, Clone, PartialEq)]
pub enum AnyTaskMap {
    /// A skeleton bone's end.
    Skeleton(SkeletonPoint),
    /// The LWR 4+ flange.
    Lwr(LwrFlange),
}

impl AnyTaskMap {
    /// The pose entries the point depends on, ascending (all 7 joints for the flange).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::pipeline::coupling::{AnyTaskMap, LwrFlange};
    /// assert_eq!(AnyTaskMap::Lwr(LwrFlange::default()).channels(), (0..7).collect::<Vec<_>>());
    /// ```
    pub fn channels(&self) -> Vec<usize> {
        match self {
            AnyTaskMap::Skeleton(m) => m.channels(),
            AnyTaskMap::Lwr(_) => (0..7).collect(),
        }
    }
}

impl TaskMap for AnyTaskMap {
    fn pose_dim(&self) -> usize {
        match self {
            AnyTaskMap::Skeleton(m) => m.pose_dim(),
            AnyTaskMap::Lwr(m) => m.pose_dim(),
        }
    }

    fn point_and_jacobian(
        &self,
        y: &[f64],
        p: &mut [f64; 3],
        jac: &mut [f64],
    ) -> Result<(), CouplingError> {
        match self {
            AnyTaskMap::Skeleton(m) => m.point_and_jacobian(y, p, jac),
            AnyTaskMap::Lwr(m) => m.point_and_jacobian(y, p, jac),
        }
    }

    fn point(&self, y: &[f64]) -> Result<[f64; 3], CouplingError> {
        match self {
            AnyTaskMap::Skeleton(m) => m.point(y),
            AnyTaskMap::Lwr(m) => m.point(y),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{FkOptions, read_asf};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Central differences of `f` at `y`, step `h`, into a 3 × D row-major matrix.
    fn central(f: impl Fn(&[f64]) -> [f64; 3], y: &[f64], h: f64) -> Vec<f64> {
        let d = y.len();
        let mut out = vec![0.0; 3 * d];
        let mut yp = y.to_vec();
        for j in 0..d {
            yp[j] = y[j] + h;
            let a = f(&yp);
            yp[j] = y[j] - h;
            let b = f(&yp);
            yp[j] = y[j];
            for r in 0..3 {
                out[r * d + j] = (a[r] - b[r]) / (2.0 * h);
            }
        }
        out
    }

    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn lwr_flange_jacobian_matches_central_differences() {
        let map = LwrFlange::default();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..20 {
            let y: Vec<f64> = (0..7).map(|_| rng.random_range(-2.0..2.0)).collect();
            let (mut p, mut jac) = ([0.0; 3], vec![0.0; 21]);
            map.point_and_jacobian(&y, &mut p, &mut jac).unwrap();
            assert_eq!(p, map.point(&y).unwrap());
            let fd = central(|y| map.point(y).unwrap(), &y, 1e-6);
            assert!(max_abs_diff(&jac, &fd) < 1e-8, "{jac:?} vs {fd:?}");
        }
    }

    #[test]
    fn skeleton_point_matches_written_fk_and_its_jacobian_central_differences() {
        let skel = read_asf(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/cmu/13.asf"
        ))
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for root in [
            RootOrientation::YawPitchRoll,
            RootOrientation::RelativeYaw,
            RootOrientation::Dropped,
        ] {
            let layout = PoseLayout::new(&skel, root).unwrap();
            // A base frame with a root translation and orientation, as written files have.
            let mut base = vec![0.0; skel.n_channels()];
            for (k, v) in base.iter_mut().enumerate().take(6) {
                *v = [3.0, 17.0, -5.0, 10.0, 40.0, -7.0][k];
            }
            for bone in ["lwrist", "rwrist", "head"] {
                let map =
                    SkeletonPoint::new(&skel, &layout, AngleUnit::Degrees, &base, bone).unwrap();
                let b = skel.require_bone(bone).unwrap();
                let fk = |y: &[f64]| {
                    let frame = layout
                        .frame_from_pose(&skel, y, &base, AngleUnit::Degrees)
                        .unwrap();
                    let e = skel
                        .forward_bones(&frame, AngleUnit::Degrees, FkOptions::default(), &[b])
                        .unwrap()[0]
                        .1;
                    [e.x, e.y, e.z]
                };
                for _ in 0..5 {
                    let y: Vec<f64> = (0..layout.dim())
                        .map(|_| rng.random_range(-0.6..0.6))
                        .collect();
                    let (mut p, mut jac) = ([0.0; 3], vec![0.0; 3 * layout.dim()]);
                    map.point_and_jacobian(&y, &mut p, &mut jac).unwrap();
                    let want = fk(&y);
                    assert!(max_abs_diff(&p, &want) < 1e-9, "{bone}: {p:?} vs {want:?}");
                    let fd = central(fk, &y, 1e-6);
                    assert!(
                        max_abs_diff(&jac, &fd) < 1e-7,
                        "{bone} {root:?}: {}",
                        max_abs_diff(&jac, &fd)
                    );
                    // Entries off the chain have zero columns.
                    assert!(jac.contains(&0.0));
                }
            }
        }
    }

    #[test]
    fn wrong_lengths_and_unknown_bones_are_typed_errors() {
        let map = LwrFlange::default();
        let mut p = [0.0; 3];
        assert_eq!(
            map.point_and_jacobian(&[0.0; 6], &mut p, &mut [0.0; 21]),
            Err(CouplingError::PoseLength {
                what: "joint vector",
                expected: 7,
                found: 6
            })
        );
        let skel = read_asf(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/cmu/13.asf"
        ))
        .unwrap();
        let layout = PoseLayout::new(&skel, RootOrientation::YawPitchRoll).unwrap();
        let err = SkeletonPoint::new(
            &skel,
            &layout,
            AngleUnit::Degrees,
            &vec![0.0; skel.n_channels()],
            "tail",
        )
        .unwrap_err();
        assert!(err.to_string().contains("tail"), "{err}");
    }
}
