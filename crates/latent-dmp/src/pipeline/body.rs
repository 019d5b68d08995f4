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

    /// Whether hand vectors of `hand` can be computed.
    pub fn has_hand(&self, hand: Hand) -> bool {
        match self {
            Body::Asf { skeleton, .. } => {
                skeleton.bone_index(hand.shoulder_bone()).is_some()
                    && skeleton.bone_index(hand.wrist_bone()).is_some()
            }
            Body::Bvh { hierarchy, .. } => bvh_hand_joints(hierarchy, hand).is_some(),
            Body::None => false,
        }
    }

    /// Hand vectors $v_t = p_{\mathrm{wrist}} - p_{\mathrm{shoulder}}$ of every pose (metres).
    pub fn hand_vectors(
        &self,
        poses: &DMatrix<f64>,
        hand: Hand,
    ) -> Result<Vec<Vector3<f64>>, PipelineError> {
        match self {
            Body::Asf { skeleton, .. } => {
                let s = skeleton.require_bone(hand.shoulder_bone())?;
                let w = skeleton.require_bone(hand.wrist_bone())?;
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
                let (s, w) = bvh_hand_joints(hierarchy, hand).ok_or_else(|| {
                    DataError::Invalid(format!(
                        "the BVH hierarchy has no joints {} and {}",
                        hand.shoulder_bone(),
                        hand.wrist_bone()
                    ))
                })?;
                let bvh = self.bvh(poses, 1.0)?;
                (0..bvh.n_frames())
                    .map(|i| {
                        let (p, ends) = bvh.forward(bvh.frame(i))?;
                        let wrist = match w {
                            WristPoint::Joint(j) => p[j],
                            WristPoint::EndSite(j) => ends[j].unwrap_or(p[j]),
                        };
                        Ok(wrist - p[s])
                    })
                    .collect()
            }
            Body::None => Err(PipelineError::Body {
                what: "hand positions".into(),
                needs: "an ASF skeleton or a BVH hierarchy",
                body: "none",
            }),
        }
    }

    /// Peak wrist height above the shoulder, $\max_t v_y(t)$ (metres).
    pub fn peak_hand_height(&self, poses: &DMatrix<f64>, hand: Hand) -> Result<f64, PipelineError> {
        let v = self.hand_vectors(poses, hand)?;
        Ok(v.iter().map(|v| v.y).fold(f64::NEG_INFINITY, f64::max))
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

/// Where the wrist point of a BVH hierarchy is.
#[derive(Debug, Clone, Copy)]
enum WristPoint {
    Joint(usize),
    EndSite(usize),
}

fn bvh_hand_joints(h: &Bvh, hand: Hand) -> Option<(usize, WristPoint)> {
    let s = h.joint_index(hand.shoulder_bone())?;
    let hand_joint = match hand {
        Hand::L => "lhand",
        Hand::R => "rhand",
    };
    if let Some(j) = h.joint_index(hand_joint) {
        return Some((s, WristPoint::Joint(j)));
    }
    let w = h.joint_index(hand.wrist_bone())?;
    h.joints[w].end_site.map(|_| (s, WristPoint::EndSite(w)))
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
