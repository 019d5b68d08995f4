//! The body a model's poses belong to: how pose vectors become motion files, joint positions
//! and hand trajectories.
//!
//! * [`Body::Asf`]: an ASF skeleton with its [`PoseLayout`] (pose vectors as in
//!   [`crate::data::pose`]: root yaw-pitch-roll + bone rotations, radians). Poses become AMC
//!   frames through [`PoseLayout::motion_from_poses`] (channels outside the pose vector, i.e.
//!   the root translation, from `base`: zero, the root at the origin as in the paper) and
//!   joint positions through the skeleton's forward kinematics.
//! * [`Body::Bvh`]: a BVH hierarchy; the pose vector holds every rotation channel in radians,
//!   the position channels come from `base` (the first recorded frame).
//! * [`Body::None`]: joint trajectories without kinematics. For display only, such poses are
//!   drawn as a generic planar chain: $k = \min(D, 12)$ links of length $1/k$, link $i$
//!   turned by the cumulative angle $\sum_{l \le i} y_l$ in the x–y plane. The chain is a
//!   picture of the first $k$ channels, not a model of any robot.
//!
//! The **hand vector** of a frame is $v = p_{\mathrm{wrist}} - p_{\mathrm{shoulder}}$ (Y up,
//! metres; [`crate::data::punches`]): ASF: end of `lwrist` minus start of `lhumerus` (right
//! hand: `rwrist`, `rhumerus`); BVH: the joint `lhand` (or the end site of `lwrist`) minus the
//! joint `lhumerus`. The task parameter of a punch is $\max_t v_y(t)$.
//!
//! # References
//! * CMU Graphics Lab Motion Capture Database, <http://mocap.cs.cmu.edu> (ASF/AMC
//!   conventions).
//! * M. Meredith and S. Maddock, "Motion capture file formats explained", University of
//!   Sheffield, 2001 (BVH).

use super::PipelineError;
use crate::data::punches::Hand;
use crate::data::{
    AngleUnit, Bvh, BvhChannel, DataError, FkOptions, Motion, PoseLayout, Skeleton, motion_to_bvh,
};
use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};

/// Kinematic structure of a model's poses (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
#[allow(clippy::large_enum_variant)]
pub enum Body {
    /// Plain joint trajectories.
    None,
    /// An ASF skeleton and the pose layout.
    Asf {
        /// The skeleton.
        skeleton: Skeleton,
        /// Pose-vector layout.
        layout: PoseLayout,
        /// Angle unit of written AMC frames.
        unit: AngleUnit,
        /// Values of the skeleton channels not in the pose vector (one per channel).
        base: Vec<f64>,
    },
    /// A BVH hierarchy (its `values` empty).
    Bvh {
        /// Joints and channels.
        hierarchy: Bvh,
        /// Channel index of every pose entry (the rotation channels).
        rotation_channels: Vec<usize>,
        /// Values of all channels for entries outside the pose vector (degrees / file units).
        base: Vec<f64>,
    },
}

/// Joint positions of a sequence of poses, for display.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPositions {
    /// Joint names.
    pub names: Vec<String>,
    /// Pairs of joints connected by a bone or link.
    pub edges: Vec<(usize, usize)>,
    /// `frames[i][j]`: position of joint `j` in frame `i` (metres, Y up).
    pub frames: Vec<Vec<[f64; 3]>>,
}

/// A point of a skeleton, measured from a point of the same skeleton: the end of bone
/// `bone` minus the start of bone `origin` (metres, Y up, in the root's frame with the root
/// translation cancelled). In a BVH hierarchy the end is the joint `bvh_end_joint` when
/// given and present, else the end site of the joint `bone`; the origin is the joint
/// `origin`.
///
/// ```
/// use latent_dmp::data::punches::Hand;
/// use latent_dmp::pipeline::BonePoint;
/// let p = BonePoint::wrist(Hand::R);
/// assert_eq!((p.bone, p.origin), ("rwrist", "rhumerus"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub struct BonePoint {
    /// The bone whose end the point is.
    pub bone: &'static str,
    /// The bone whose start the point is measured from.
    pub origin: &'static str,
    /// BVH: the joint at the bone's end, when the hierarchy has one.
    pub bvh_end_joint: Option<&'static str>,
}

impl BonePoint {
    /// The wrist of `hand` relative to its shoulder: the end of `lwrist` minus the start of
    /// `lhumerus` (right hand: `rwrist`, `rhumerus`); BVH: the joint `lhand` (`rhand`) or
    /// the end site of the wrist, minus the joint of the humerus.
    pub fn wrist(hand: Hand) -> Self {
        Self {
            bone: hand.wrist_bone(),
            origin: hand.shoulder_bone(),
            bvh_end_joint: Some(match hand {
                Hand::L => "lhand",
                Hand::R => "rhand",
            }),
        }
    }
}

/// Largest number of links of the generic chain of [`Body::None`].
pub const CHAIN_LINKS: usize = 12;

impl Body {
    /// Short name of the variant (`none`, `asf`, `bvh`).
    pub fn kind(&self) -> &'static str {
        match self {
            Body::None => "none",
            Body::Asf { .. } => "asf",
            Body::Bvh { .. } => "bvh",
        }
    }

    /// The ASF motion of pose vectors (one per row), first frame numbered 1.
    pub fn motion(&self, poses: &DMatrix<f64>) -> Result<Motion, PipelineError> {
        match self {
            Body::Asf {
                skeleton,
                layout,
                unit,
                base,
            } => Ok(layout.motion_from_poses(skeleton, poses, base, *unit, 1)?),
            other => Err(PipelineError::Body {
                what: "an AMC file".into(),
                needs: "an ASF skeleton",
                body: other.kind(),
            }),
        }
    }

    /// A BVH file of pose vectors with frame time `frame_time` seconds.
    pub fn bvh(&self, poses: &DMatrix<f64>, frame_time: f64) -> Result<Bvh, PipelineError> {
        match self {
            Body::Asf { skeleton, .. } => Ok(motion_to_bvh(
                skeleton,
                &self.motion(poses)?,
                frame_time,
                FkOptions::default(),
            )?),
            Body::Bvh {
                hierarchy,
                rotation_channels,
                base,
            } => {
                if !(frame_time > 0.0 && frame_time.is_finite()) {
                    return Err(PipelineError::invalid(
                        "frame time",
                        frame_time,
                        "a positive number of seconds",
                    ));
                }
                check_dim(poses, rotation_channels.len())?;
                let mut out = hierarchy.clone();
                out.frame_time = frame_time;
                out.values = Vec::with_capacity(poses.nrows() * base.len());
                for i in 0..poses.nrows() {
                    let start = out.values.len();
                    out.values.extend_from_slice(base);
                    for (k, &c) in rotation_channels.iter().enumerate() {
                        out.values[start + c] = poses[(i, k)].to_degrees();
                    }
                }
                Ok(out)
            }
            Body::None => Err(PipelineError::Body {
                what: "a BVH file".into(),
                needs: "an ASF skeleton or a BVH hierarchy",
                body: "none",
            }),
        }
    }

    /// Whether the path of `point` can be computed.
    pub fn has_point(&self, point: BonePoint) -> bool {
        match self {
            Body::Asf { skeleton, .. } => {
                skeleton.bone_index(point.origin).is_some()
                    && skeleton.bone_index(point.bone).is_some()
            }
            Body::Bvh { hierarchy, .. } => bvh_point_joints(hierarchy, point).is_some(),
            Body::None => false,
        }
    }

    /// Whether hand vectors of `hand` can be computed.
    pub fn has_hand(&self, hand: Hand) -> bool {
        self.has_point(BonePoint::wrist(hand))
    }

    /// The path of `point` over every pose, $p_{\mathrm{end}}(t) - p_{\mathrm{origin}}(t)$
    /// (metres; see [`BonePoint`]).
    pub fn point_path(
        &self,
        poses: &DMatrix<f64>,
        point: BonePoint,
    ) -> Result<Vec<Vector3<f64>>, PipelineError> {
        match self {
            Body::Asf { skeleton, .. } => {
                let s = skeleton.require_bone(point.origin)?;
                let w = skeleton.require_bone(point.bone)?;
                // only the two bones' chains: a few of the skeleton's bones per frame
                let motion = self.motion(poses)?;
                (0..motion.n_frames())
                    .map(|i| {
                        let p = skeleton.forward_bones(
                            motion.frame(i),
                            motion.unit,
                            FkOptions::default(),
                            &[s, w],
                        )?;
                        Ok(p[1].1 - p[0].0)
                    })
                    .collect()
            }
            Body::Bvh { hierarchy, .. } => {
                let (s, w) = bvh_point_joints(hierarchy, point).ok_or_else(|| {
                    DataError::Invalid(format!(
                        "the BVH hierarchy has no joints {} and {}",
                        point.origin, point.bone
                    ))
                })?;
                let bvh = self.bvh(poses, 1.0)?;
                (0..bvh.n_frames())
                    .map(|i| {
                        let (p, ends) = bvh.forward(bvh.frame(i))?;
                        let end = match w {
                            EndPoint::Joint(j) => p[j],
                            EndPoint::EndSite(j) => ends[j].unwrap_or(p[j]),
                        };
                        Ok(end - p[s])
                    })
                    .collect()
            }
            Body::None => Err(PipelineError::Body {
                what: format!("{} positions", point.bone),
                needs: "an ASF skeleton or a BVH hierarchy",
                body: "none",
            }),
        }
    }

    /// Hand vectors $v_t = p_{\mathrm{wrist}} - p_{\mathrm{shoulder}}$ of every pose (metres):
    /// the path of [`BonePoint::wrist`].
    pub fn hand_vectors(
        &self,
        poses: &DMatrix<f64>,
        hand: Hand,
    ) -> Result<Vec<Vector3<f64>>, PipelineError> {
        self.point_path(poses, BonePoint::wrist(hand))
    }

    /// The hand vectors of `hand` passed to `f(t, v_t)`:
    /// [`for_each_point`](Self::for_each_point) of [`BonePoint::wrist`].
    ///
    /// ```
    /// # fn main() -> Result<(), Box<dyn std::error::Error>> {
    /// use latent_dmp::data::{read_asf, read_amc, PoseLayout, RootOrientation, punches::Hand};
    /// use latent_dmp::pipeline::Body;
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
    /// let skeleton = read_asf(format!("{dir}13.asf"))?;
    /// let m = read_amc(format!("{dir}13_17.amc"), &skeleton)?.window(2578, 2590)?;
    /// let layout = PoseLayout::new(&skeleton, RootOrientation::YawPitchRoll)?;
    /// let poses = layout.poses(&skeleton, &m)?;
    /// let base = vec![0.0; skeleton.n_channels()];
    /// let body = Body::Asf { skeleton, layout, unit: m.unit, base };
    /// let all = body.hand_vectors(&poses, Hand::L)?;
    /// body.for_each_hand_vector(&poses, Hand::L, |t, v| assert!((v - all[t]).norm() < 1e-12))?;
    /// # Ok(()) }
    /// ```
    ///
    /// # Errors
    /// As [`for_each_point`](Self::for_each_point).
    pub fn for_each_hand_vector(
        &self,
        poses: &DMatrix<f64>,
        hand: Hand,
        f: impl FnMut(usize, Vector3<f64>),
    ) -> Result<(), PipelineError> {
        self.for_each_point(poses, BonePoint::wrist(hand), f)
    }

    /// The path of `point` at every pose (row `t` of `poses`) passed to `f(t, v_t)`, the
    /// same numbers as [`point_path`](Self::point_path) (to rounding) without
    /// allocating: for an ASF body only the bones from the root to the origin and to the
    /// point's bone are computed, straight from the pose vector (each bone's local rotation
    /// $C_b M_b C_b^\top$ as the product of its elementary rotations about the axes $C_b e_a$,
    /// by Rodrigues' formula; the root translation cancels in $v_t$). BVH bodies and
    /// skeletons with chains of more than [`MAX_HAND_CHAIN`] bones take the general path.
    ///
    /// # Errors
    /// As [`point_path`](Self::point_path): no origin or end bone, poses of another
    /// width, non-finite poses, a body without kinematics.
    #[allow(clippy::needless_range_loop)]
    pub fn for_each_point(
        &self,
        poses: &DMatrix<f64>,
        point: BonePoint,
        mut f: impl FnMut(usize, Vector3<f64>),
    ) -> Result<(), PipelineError> {
        if let Body::Asf {
            skeleton,
            layout,
            unit,
            base,
        } = self
            && let Some(chain) = HandChain::new(skeleton, layout, *unit, base, point)?
        {
            check_dim(poses, layout.dim())?;
            if let Some((row, col)) = crate::linalg::find_non_finite(poses) {
                return Err(DataError::Invalid(format!(
                    "non-finite pose entry {col} ({}) in pose {row}",
                    layout.names[col]
                ))
                .into());
            }
            let n = poses.nrows();
            let mut v = [[0.0; LANES]; 3];
            let mut t0 = 0;
            while t0 < n {
                let m = (n - t0).min(LANES);
                chain_block(&chain, poses.as_slice(), n, t0, &mut v);
                for l in 0..m {
                    f(t0 + l, Vector3::new(v[0][l], v[1][l], v[2][l]));
                }
                t0 += m;
            }
            return Ok(());
        }
        for (t, v) in self.point_path(poses, point)?.into_iter().enumerate() {
            f(t, v);
        }
        Ok(())
    }

    /// Peak height of `point` above its origin, $\max_t v_y(t)$ (metres).
    pub fn peak_point_height(
        &self,
        poses: &DMatrix<f64>,
        point: BonePoint,
    ) -> Result<f64, PipelineError> {
        let v = self.point_path(poses, point)?;
        Ok(v.iter().map(|v| v.y).fold(f64::NEG_INFINITY, f64::max))
    }

    /// Peak wrist height above the shoulder, $\max_t v_y(t)$ (metres).
    pub fn peak_hand_height(&self, poses: &DMatrix<f64>, hand: Hand) -> Result<f64, PipelineError> {
        self.peak_point_height(poses, BonePoint::wrist(hand))
    }

    /// Joint positions of every pose (see the [module docs](self) for the generic chain).
    pub fn joint_positions(&self, poses: &DMatrix<f64>) -> Result<JointPositions, PipelineError> {
        match self {
            Body::Asf { skeleton, .. } => {
                let pos = self.motion(poses)?.positions(
                    skeleton,
                    FkOptions {
                        zero_root_translation: true,
                    },
                )?;
                let nb = skeleton.bones.len();
                let edges = skeleton
                    .bones
                    .iter()
                    .enumerate()
                    .filter_map(|(b, bone)| bone.parent.map(|p| (p, b)))
                    .collect();
                let frames = (0..pos.n_frames())
                    .map(|i| {
                        (0..nb)
                            .map(|b| {
                                let e = pos.end(i, b);
                                [e.x, e.y, e.z]
                            })
                            .collect()
                    })
                    .collect();
                Ok(JointPositions {
                    names: skeleton.bones.iter().map(|b| b.name.clone()).collect(),
                    edges,
                    frames,
                })
            }
            Body::Bvh { hierarchy, .. } => {
                let bvh = self.bvh(poses, 1.0)?;
                let edges = hierarchy
                    .joints
                    .iter()
                    .enumerate()
                    .filter_map(|(j, joint)| joint.parent.map(|p| (p, j)))
                    .collect();
                let frames = (0..bvh.n_frames())
                    .map(|i| {
                        let (p, _) = bvh.forward(bvh.frame(i))?;
                        let p0 = p.first().copied().unwrap_or_else(Vector3::zeros);
                        Ok(p.iter()
                            .map(|v| [v.x - p0.x, v.y, v.z - p0.z])
                            .collect::<Vec<_>>())
                    })
                    .collect::<Result<Vec<_>, PipelineError>>()?;
                Ok(JointPositions {
                    names: hierarchy.joints.iter().map(|j| j.name.clone()).collect(),
                    edges,
                    frames,
                })
            }
            Body::None => {
                let k = poses.ncols().min(CHAIN_LINKS);
                let len = 1.0 / k.max(1) as f64;
                let frames = (0..poses.nrows())
                    .map(|i| {
                        let mut p = [0.0, 0.0, 0.0];
                        let mut a = std::f64::consts::FRAC_PI_2;
                        let mut out = vec![p];
                        for l in 0..k {
                            a += poses[(i, l)];
                            p = [p[0] + len * a.cos(), p[1] + len * a.sin(), 0.0];
                            out.push(p);
                        }
                        out
                    })
                    .collect();
                Ok(JointPositions {
                    names: (0..=k).map(|l| format!("link {l}")).collect(),
                    edges: (0..k).map(|l| (l, l + 1)).collect(),
                    frames,
                })
            }
        }
    }
}

/// Most bones on the root–shoulder and root–wrist chains that
/// [`Body::for_each_point`] computes without allocating.
pub const MAX_HAND_CHAIN: usize = 16;

/// A pose-vector column or a constant angle (radians).
#[derive(Debug, Clone, Copy)]
enum Angle {
    Column(usize),
    Constant(f64),
}

/// One bone of a hand chain: its parent's slot, its rest-pose offset $s\,\ell_b d_b$ and
/// its rotational DOFs as axes $C_b e_a$ with their angles, in DOF order.
#[derive(Debug, Clone, Copy)]
struct ChainLink {
    parent: Option<usize>,
    offset: Vector3<f64>,
    axes: [Vector3<f64>; 3],
    angles: [Angle; 3],
    n_dofs: usize,
}

/// The bones from the root to the shoulder and to the wrist of one hand, parents first, on
/// the stack.
#[derive(Debug, Clone)]
struct HandChain {
    links: [ChainLink; MAX_HAND_CHAIN],
    n: usize,
    /// Root rotation: yaw, pitch, roll angles ($R_y R_x R_z$), or a fixed rotation.
    root: RootRotation,
    shoulder_parent: Option<usize>,
    wrist: usize,
}

#[derive(Debug, Clone, Copy)]
enum RootRotation {
    YawPitchRoll([Angle; 3], f64),
    Fixed(nalgebra::Rotation3<f64>),
}

impl HandChain {
    /// `None` when the chains are longer than [`MAX_HAND_CHAIN`] or a bone has more than
    /// three rotational DOFs (the general path then serves).
    fn new(
        skel: &Skeleton,
        layout: &crate::data::PoseLayout,
        unit: AngleUnit,
        base: &[f64],
        point: BonePoint,
    ) -> Result<Option<Self>, PipelineError> {
        use crate::data::skeleton::Dof;
        use crate::data::{PoseSource, RootOrientation};
        let s_bone = skel.require_bone(point.origin)?;
        let w_bone = skel.require_bone(point.bone)?;
        if base.len() != skel.n_channels() {
            return Ok(None);
        }
        let nb = skel.bones.len();
        // bones needed, in index order (parents before children, as the skeleton stores them)
        let mut needed = [usize::MAX; MAX_HAND_CHAIN];
        let mut count = 0usize;
        for start in [w_bone, s_bone] {
            let mut b = Some(start);
            while let Some(i) = b {
                if i >= nb || i == 0 {
                    break;
                }
                if !needed[..count].contains(&i) {
                    if count == MAX_HAND_CHAIN {
                        return Ok(None);
                    }
                    needed[count] = i;
                    count += 1;
                }
                b = skel.bones[i].parent;
            }
        }
        needed[..count].sort_unstable();
        let column = |src: PoseSource| layout.sources.iter().position(|s| *s == src);
        let zero = ChainLink {
            parent: None,
            offset: Vector3::zeros(),
            axes: [Vector3::zeros(); 3],
            angles: [Angle::Constant(0.0); 3],
            n_dofs: 0,
        };
        let mut links = [zero; MAX_HAND_CHAIN];
        let scale = skel.scale();
        for (slot, &b) in needed[..count].iter().enumerate() {
            let bone = &skel.bones[b];
            let parent = match bone.parent {
                Some(0) | None => None,
                Some(p) => match needed[..slot].iter().position(|&x| x == p) {
                    Some(k) => Some(k),
                    None => return Ok(None),
                },
            };
            let c = skel.axis_frame(b);
            let mut link = ChainLink {
                parent,
                offset: bone.direction * (bone.length * scale),
                ..zero
            };
            for (k, dof) in bone.dofs.iter().enumerate() {
                if let Dof::R(a) = dof {
                    if link.n_dofs == 3 {
                        return Ok(None);
                    }
                    let ch = bone.channel_offset + k;
                    link.axes[link.n_dofs] = c * a.unit();
                    link.angles[link.n_dofs] = match column(PoseSource::Channel(ch)) {
                        Some(j) => Angle::Column(j),
                        None => Angle::Constant(unit.to_radians(base[ch])),
                    };
                    link.n_dofs += 1;
                }
            }
            links[slot] = link;
        }
        let root = match layout.root {
            RootOrientation::Dropped => RootRotation::Fixed(skel.local_rotation(0, base, unit)),
            r => {
                let cols = [
                    PoseSource::RootYaw,
                    PoseSource::RootPitch,
                    PoseSource::RootRoll,
                ]
                .map(|s| column(s).map_or(Angle::Constant(0.0), Angle::Column));
                let yaw0 = if r == RootOrientation::RelativeYaw {
                    layout.root_angles(skel, base, unit)[0]
                } else {
                    0.0
                };
                RootRotation::YawPitchRoll(cols, yaw0)
            }
        };
        let slot_of = |b: usize| needed[..count].iter().position(|&x| x == b);
        let Some(wrist) = slot_of(w_bone) else {
            return Ok(None);
        };
        let shoulder_parent = match skel.bones[s_bone].parent {
            Some(0) | None => None,
            Some(p) => match slot_of(p) {
                Some(k) => Some(k),
                None => return Ok(None),
            },
        };
        Ok(Some(Self {
            links,
            n: count,
            root,
            shoulder_parent,
            wrist,
        }))
    }
}

/// Frames computed together by [`chain_block`] (one AVX-512 vector).
const LANES: usize = 8;
type Lanes = [f64; LANES];

impl Angle {
    /// The angle at frames `t0 .. t0 + LANES` (the last frame repeated past `n`).
    #[inline(always)]
    fn lanes(self, data: &[f64], n: usize, t0: usize) -> Lanes {
        match self {
            Angle::Column(j) => {
                let col = &data[j * n..(j + 1) * n];
                std::array::from_fn(|l| col[(t0 + l).min(n - 1)])
            }
            Angle::Constant(a) => [a; LANES],
        }
    }
}

/// $(\sin x, \cos x)$ without branches, so that lanes vectorise: $x = k\pi/2 + r$ with
/// $|r| \le \pi/4$ (Cody–Waite reduction with a three-part $\pi/2$), Taylor polynomials of
/// degree 15 and 16 in $r$ (truncation below $10^{-16}$), the quadrant by $k \bmod 4$.
/// Accurate to a few ulps for $|x| < 10^5$ (tested against `f64::sin_cos`).
#[inline(always)]
fn sin_cos_poly(x: f64) -> (f64, f64) {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    const P1: f64 = 1.570_796_326_734_125_6; // π/2 in three parts (fdlibm's pio2_1, _2, _3)
    const P2: f64 = 6.077_100_506_303_966e-11;
    const P3: f64 = 2.022_266_248_711_166_5e-21;
    let t = x * std::f64::consts::FRAC_2_PI + SHIFT;
    let kf = t - SHIFT;
    let k = (t.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    let r = ((x - kf * P1) - kf * P2) - kf * P3;
    let r2 = r * r;
    // sin r = r (1 - r²/3! + r⁴/5! - ...), cos r = 1 - r²/2! + r⁴/4! - ...
    let s = r
        * (1.0
            + r2 * (-1.0 / 6.0
                + r2 * (1.0 / 120.0
                    + r2 * (-1.0 / 5_040.0
                        + r2 * (1.0 / 362_880.0
                            + r2 * (-1.0 / 39_916_800.0
                                + r2 * (1.0 / 6_227_020_800.0
                                    + r2 * (-1.0 / 1_307_674_368_000.0))))))));
    let c = 1.0
        + r2 * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0
                    + r2 * (1.0 / 40_320.0
                        + r2 * (-1.0 / 3_628_800.0
                            + r2 * (1.0 / 479_001_600.0
                                + r2 * (-1.0 / 87_178_291_200.0
                                    + r2 * (1.0 / 20_922_789_888_000.0))))))));
    let q = k & 3;
    let (sin, cos) = if q & 1 == 0 { (s, c) } else { (c, -s) };
    if q & 2 == 0 { (sin, cos) } else { (-sin, -cos) }
}

crate::simd::multiversion! {
    /// The hand vectors of frames `t0 .. t0 + LANES` of the column-major `n`-row poses
    /// `data` into `out` (`out[i][l]`: coordinate `i` of frame `t0 + l`).
    fn chain_block(
        chain: &HandChain,
        data: &[f64],
        n: usize,
        t0: usize,
        out: &mut [Lanes; 3],
    ) => chain_block_body
}

#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn chain_block_body(chain: &HandChain, data: &[f64], n: usize, t0: usize, out: &mut [Lanes; 3]) {
    let mut rot = [[[0.0; LANES]; 9]; MAX_HAND_CHAIN];
    let mut end = [[[0.0; LANES]; 3]; MAX_HAND_CHAIN];
    let mut r0 = [[0.0; LANES]; 9];
    match chain.root {
        RootRotation::Fixed(r) => {
            for (i, e) in r0.iter_mut().enumerate() {
                *e = [r.matrix()[(i / 3, i % 3)]; LANES];
            }
        }
        RootRotation::YawPitchRoll(a, yaw0) => {
            let (yaw, pitch, roll) = (
                a[0].lanes(data, n, t0),
                a[1].lanes(data, n, t0),
                a[2].lanes(data, n, t0),
            );
            for l in 0..LANES {
                let (sy, cy) = sin_cos_poly(yaw[l] + yaw0);
                let (sp, cp) = sin_cos_poly(pitch[l]);
                let (sr, cr) = sin_cos_poly(roll[l]);
                // R_y(yaw) R_x(pitch) R_z(roll), row-major
                let m = [
                    cy * cr + sy * sp * sr,
                    -cy * sr + sy * sp * cr,
                    sy * cp,
                    cp * sr,
                    cp * cr,
                    -sp,
                    -sy * cr + cy * sp * sr,
                    sy * sr + cy * sp * cr,
                    cy * cp,
                ];
                for (e, v) in r0.iter_mut().zip(m) {
                    e[l] = v;
                }
            }
        }
    }
    for k in 0..chain.n {
        let link = &chain.links[k];
        let (mut r, e) = match link.parent {
            Some(p) => (rot[p], end[p]),
            None => (r0, [[0.0; LANES]; 3]),
        };
        // local rotation R(u_last) ... R(u_first): right-multiply from the last DOF
        for d in (0..link.n_dofs).rev() {
            let u = link.axes[d];
            let (x, y, z) = (u.x, u.y, u.z);
            let ang = link.angles[d].lanes(data, n, t0);
            for l in 0..LANES {
                let (s, c) = sin_cos_poly(ang[l]);
                let v = 1.0 - c;
                // Rodrigues: c I + s [u]x + (1 - c) u u^T, row-major
                let a = [
                    c + v * x * x,
                    v * x * y - s * z,
                    v * x * z + s * y,
                    v * x * y + s * z,
                    c + v * y * y,
                    v * y * z - s * x,
                    v * x * z - s * y,
                    v * y * z + s * x,
                    c + v * z * z,
                ];
                let old = [
                    r[0][l], r[1][l], r[2][l], r[3][l], r[4][l], r[5][l], r[6][l], r[7][l], r[8][l],
                ];
                for i in 0..3 {
                    for j in 0..3 {
                        r[3 * i + j][l] = old[3 * i] * a[j]
                            + old[3 * i + 1] * a[3 + j]
                            + old[3 * i + 2] * a[6 + j];
                    }
                }
            }
        }
        let o = link.offset;
        let mut e2 = e;
        for i in 0..3 {
            for l in 0..LANES {
                e2[i][l] += r[3 * i][l] * o.x + r[3 * i + 1][l] * o.y + r[3 * i + 2][l] * o.z;
            }
        }
        rot[k] = r;
        end[k] = e2;
    }
    let w = &end[chain.wrist];
    for i in 0..3 {
        for l in 0..LANES {
            let sh = chain.shoulder_parent.map_or(0.0, |p| end[p][i][l]);
            out[i][l] = w[i][l] - sh;
        }
    }
}

/// Where the end of a [`BonePoint`] is in a BVH hierarchy.
#[derive(Debug, Clone, Copy)]
enum EndPoint {
    Joint(usize),
    EndSite(usize),
}

fn bvh_point_joints(h: &Bvh, point: BonePoint) -> Option<(usize, EndPoint)> {
    let s = h.joint_index(point.origin)?;
    if let Some(j) = point.bvh_end_joint.and_then(|name| h.joint_index(name)) {
        return Some((s, EndPoint::Joint(j)));
    }
    let w = h.joint_index(point.bone)?;
    h.joints[w].end_site.map(|_| (s, EndPoint::EndSite(w)))
}

fn check_dim(poses: &DMatrix<f64>, d: usize) -> Result<(), PipelineError> {
    if poses.ncols() != d {
        return Err(PipelineError::Shape {
            what: "pose vectors (columns)".into(),
            expected: d,
            found: poses.ncols(),
        });
    }
    Ok(())
}

/// Rotation channels of a BVH hierarchy (channel indices), in file order, with names
/// `joint.Xrotation`.
pub(crate) fn bvh_rotation_channels(h: &Bvh) -> (Vec<usize>, Vec<String>) {
    let mut idx = Vec::new();
    let mut names = Vec::new();
    for j in &h.joints {
        for (k, c) in j.channels.iter().enumerate() {
            if let BvhChannel::Rotation(_) = c {
                idx.push(j.channel_offset + k);
                names.push(format!("{}.{}", j.name, c.name()));
            }
        }
    }
    (idx, names)
}

#[cfg(test)]
mod chain_tests {
    use super::sin_cos_poly;

    #[test]
    fn polynomial_sin_cos_matches_the_standard_library() {
        let mut worst: f64 = 0.0;
        for i in 0..200_001 {
            // dense over joint angles, and far out (unwrapped yaws)
            let x = if i % 2 == 0 {
                (i as f64 / 200_000.0 - 0.5) * 20.0
            } else {
                (i as f64 / 200_000.0 - 0.5) * 2.0e4
            };
            let (s, c) = sin_cos_poly(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst < 2e-15, "worst absolute error {worst:e}");
        assert_eq!(sin_cos_poly(0.0), (0.0, 1.0));
    }
}
