//! Skeletons (ASF) and their forward kinematics.
//!
//! A [`Skeleton`] is a tree of bones; bone 0 is the root. Each bone $b$ has a unit
//! `direction` $d_b$ and a `length` $\ell_b$ given in world coordinates of the rest pose, an
//! `axis` frame $C_b$ (the ASF `axis ax ay az XYZ` line: $C_b = R_z(a_z) R_y(a_y) R_x(a_x)$
//! for the order `XYZ`, in general the listed axes applied left to right), and its degrees of
//! freedom in the order of the AMC values. A frame of motion gives each DOF a value; the
//! motion rotation of the bone is the product of the elementary rotations in DOF order,
//! applied first to last: for `dof rx ry rz`, $M_b = R_z(r_z) R_y(r_y) R_x(r_x)$ (missing
//! DOFs are 0).
//!
//! Forward kinematics (the CMU/Acclaim convention), parents before children:
//!
//! $$R^{w}_b = R^{w}_{\mathrm{parent}(b)}\, C_b\, M_b\, C_b^\top, \qquad
//!   p^{\mathrm{end}}_b = p^{\mathrm{start}}_b + s\,\ell_b\, R^{w}_b\, d_b, \qquad
//!   p^{\mathrm{start}}_b = p^{\mathrm{end}}_{\mathrm{parent}(b)},$$
//!
//! and for the root $R^w_0 = C_0 M_0 C_0^\top$ (from `:root orientation`, usually the
//! identity) and $p^{\mathrm{start}}_0 = p^{\mathrm{end}}_0 = s\,(\text{position} + t)$ with
//! the AMC translation $t = (t_x, t_y, t_z)$, or $0$ when the root translation is zeroed
//! ([`FkOptions::zero_root_translation`]). The scale $s$ converts ASF length units to metres:
//! $s = 0.0254 / u$ for `:units length u` (CMU: lengths are inches × $u$; $u = 0.45$ gives
//! $s = 0.05644$ m per unit).
//!
//! # References
//! - Acclaim skeleton file definition (ASF), Acclaim Entertainment, 1994; as used by the
//!   CMU Graphics Lab Motion Capture Database, <http://mocap.cs.cmu.edu>, and its
//!   `amc_to_bvh`/viewer code.

use super::DataError;
use super::euler::Axis;
use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Unit of angles in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum AngleUnit {
    /// Degrees (CMU default).
    #[default]
    Degrees,
    /// Radians.
    Radians,
}

impl AngleUnit {
    /// Convert a value in this unit to radians.
    pub fn to_radians(self, v: f64) -> f64 {
        match self {
            AngleUnit::Degrees => v.to_radians(),
            AngleUnit::Radians => v,
        }
    }

    /// Convert radians to this unit.
    pub fn from_radians(self, v: f64) -> f64 {
        match self {
            AngleUnit::Degrees => v.to_degrees(),
            AngleUnit::Radians => v,
        }
    }
}

/// The `:units` section of an ASF file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Units {
    /// `mass` (unused by kinematics). Default 1.
    pub mass: f64,
    /// `length`: ASF length units per inch (CMU: 0.45). Default 1.
    pub length: f64,
    /// `angle`: unit of `axis`, `orientation` and `limits`. Default degrees.
    pub angle: AngleUnit,
}

impl Default for Units {
    fn default() -> Self {
        Self {
            mass: 1.0,
            length: 1.0,
            angle: AngleUnit::Degrees,
        }
    }
}

impl Units {
    /// Metres per ASF length unit: $0.0254 / \text{length}$.
    pub fn metres_per_unit(&self) -> f64 {
        0.0254 / self.length
    }
}

/// A degree of freedom of a bone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Dof {
    /// Translation along an axis (root only).
    T(Axis),
    /// Rotation about an axis.
    R(Axis),
}

impl Dof {
    /// Parse an ASF dof name: `rx ry rz` (bones) or `TX TY TZ RX RY RZ` (root), any case.
    pub fn parse(s: &str) -> Option<Dof> {
        let mut c = s.chars();
        let (k, a, rest) = (c.next()?, c.next()?, c.next());
        if rest.is_some() {
            return None;
        }
        let axis = Axis::from_char(a)?;
        match k.to_ascii_lowercase() {
            't' => Some(Dof::T(axis)),
            'r' => Some(Dof::R(axis)),
            _ => None,
        }
    }

    /// Lower-case name (`rx`, `tz`, …).
    pub fn name(self) -> String {
        match self {
            Dof::T(a) => format!("t{}", a.letter().to_ascii_lowercase()),
            Dof::R(a) => format!("r{}", a.letter().to_ascii_lowercase()),
        }
    }
}

/// One bone of a [`Skeleton`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bone {
    /// Name (`root`, `lhumerus`, …).
    pub name: String,
    /// ASF `id` (0 for the root).
    pub id: usize,
    /// Unit direction in world coordinates of the rest pose (zero for the root).
    pub direction: Vector3<f64>,
    /// Length in ASF units (zero for the root).
    pub length: f64,
    /// Axis angles $(a_x, a_y, a_z)$ in radians (`:root orientation` for the root).
    pub axis: Vector3<f64>,
    /// Axes of `axis` in the order of application (ASF `XYZ` = `[X, Y, Z]`).
    pub axis_order: [Axis; 3],
    /// Degrees of freedom in the order of the AMC values.
    pub dofs: Vec<Dof>,
    /// Limits per DOF, in radians for rotations (ASF units for translations).
    pub limits: Vec<(f64, f64)>,
    /// Parent bone index (`None` for the root).
    pub parent: Option<usize>,
    /// Child bone indices in hierarchy order.
    pub children: Vec<usize>,
    /// Index of the first channel of this bone in a skeleton frame.
    pub channel_offset: usize,
}

impl Bone {
    /// The axis frame $C_b$ (product of the axis rotations in the order of application).
    pub fn axis_frame(&self) -> Rotation3<f64> {
        let mut c = Rotation3::identity();
        for a in self.axis_order {
            c = a.rotation(self.axis[a.index()]) * c;
        }
        c
    }
}

/// One channel of a skeleton frame: a DOF of a bone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Channel {
    /// Bone index.
    pub bone: usize,
    /// The degree of freedom.
    pub dof: Dof,
}

/// A skeleton read from an ASF file (see the module documentation for the kinematics).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    /// `:name`.
    pub name: String,
    /// `:units`.
    pub units: Units,
    /// `:root position` in ASF units.
    pub root_position: Vector3<f64>,
    /// Bones; index 0 is the root; parents always precede their children.
    pub bones: Vec<Bone>,
    /// All channels of a frame: root DOFs, then each bone's DOFs, in bone order.
    pub channels: Vec<Channel>,
    #[serde(skip)]
    index: HashMap<String, usize>,
    /// Cached axis frames $C_b$ (recomputed when empty, e.g. after deserialisation).
    #[serde(skip)]
    axis_frames: Vec<Rotation3<f64>>,
}

/// Options of [`Skeleton::forward`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FkOptions {
    /// Put the root at the origin, ignoring `:root position` and the AMC translation (the
    /// paper fixes the root at the origin). Default `false`.
    pub zero_root_translation: bool,
}

/// Result of forward kinematics for one frame (positions in metres).
#[derive(Debug, Clone, PartialEq)]
pub struct SkeletonPose {
    /// World rotation $R^w_b$ of each bone.
    pub rotation: Vec<Rotation3<f64>>,
    /// Start point of each bone.
    pub start: Vec<Vector3<f64>>,
    /// End point of each bone.
    pub end: Vec<Vector3<f64>>,
}

/// Start and end point of one bone (metres), as [`Skeleton::forward_bones`] gives them.
pub type BoneEnds = (Vector3<f64>, Vector3<f64>);

impl Skeleton {
    /// Assemble a skeleton from bones whose `parent`/`children` are set, the root first.
    /// Reorders nothing; checks that parents precede children and names are unique, and
    /// computes the channel layout.
    pub fn from_bones(
        name: String,
        units: Units,
        root_position: Vector3<f64>,
        mut bones: Vec<Bone>,
    ) -> Result<Self, DataError> {
        if bones.is_empty() {
            return Err(DataError::Invalid("a skeleton needs a root bone".into()));
        }
        let mut index = HashMap::new();
        for (i, b) in bones.iter().enumerate() {
            if index.insert(b.name.clone(), i).is_some() {
                return Err(DataError::Invalid(format!(
                    "bone {:?} defined twice",
                    b.name
                )));
            }
            match b.parent {
                None if i != 0 => {
                    return Err(DataError::Invalid(format!(
                        "bone {:?} has no parent",
                        b.name
                    )));
                }
                Some(p) if p >= i => {
                    return Err(DataError::Invalid(format!(
                        "bone {:?} comes before its parent",
                        b.name
                    )));
                }
                _ => {}
            }
            if b.limits.len() != b.dofs.len() && !b.limits.is_empty() {
                return Err(DataError::Invalid(format!(
                    "bone {:?} has {} limits for {} dofs",
                    b.name,
                    b.limits.len(),
                    b.dofs.len()
                )));
            }
        }
        let mut channels = Vec::new();
        for (i, b) in bones.iter_mut().enumerate() {
            b.channel_offset = channels.len();
            channels.extend(b.dofs.iter().map(|&dof| Channel { bone: i, dof }));
        }
        let axis_frames = bones.iter().map(Bone::axis_frame).collect();
        Ok(Self {
            name,
            units,
            root_position,
            bones,
            channels,
            index,
            axis_frames,
        })
    }

    /// Index of the bone called `name`.
    pub fn bone_index(&self, name: &str) -> Option<usize> {
        if self.index.is_empty() {
            // after deserialisation the map is empty: fall back to a scan
            return self.bones.iter().position(|b| b.name == name);
        }
        self.index.get(name).copied()
    }

    /// The bone called `name`, or a [`DataError::Invalid`] naming it.
    pub fn require_bone(&self, name: &str) -> Result<usize, DataError> {
        self.bone_index(name)
            .ok_or_else(|| DataError::Invalid(format!("skeleton has no bone {name:?}")))
    }

    /// Number of channels of a frame (CMU: 62).
    pub fn n_channels(&self) -> usize {
        self.channels.len()
    }

    /// Names `bone.dof` of all channels (e.g. `root.tx`, `lhumerus.rz`).
    pub fn channel_names(&self) -> Vec<String> {
        self.channels
            .iter()
            .map(|c| format!("{}.{}", self.bones[c.bone].name, c.dof.name()))
            .collect()
    }

    /// The axis frame $C_b$ of bone `b`.
    pub fn axis_frame(&self, b: usize) -> Rotation3<f64> {
        match self.axis_frames.get(b) {
            Some(c) => *c,
            None => self.bones[b].axis_frame(),
        }
    }

    /// Metres per ASF length unit.
    pub fn scale(&self) -> f64 {
        self.units.metres_per_unit()
    }

    /// Motion rotation $M_b$ and translation of bone `b` from a frame (angles in `unit`).
    fn motion_of(
        &self,
        b: usize,
        frame: &[f64],
        unit: AngleUnit,
    ) -> (Rotation3<f64>, Vector3<f64>) {
        let bone = &self.bones[b];
        let mut m = Rotation3::identity();
        let mut t = Vector3::zeros();
        for (k, dof) in bone.dofs.iter().enumerate() {
            let v = frame[bone.channel_offset + k];
            match dof {
                Dof::R(a) => m = a.rotation(unit.to_radians(v)) * m,
                Dof::T(a) => t[a.index()] += v,
            }
        }
        (m, t)
    }

    /// Local rotation $C_b M_b C_b^\top$ of bone `b` (its world rotation relative to its
    /// parent's), angles of `frame` in `unit`.
    pub fn local_rotation(&self, b: usize, frame: &[f64], unit: AngleUnit) -> Rotation3<f64> {
        let c = self.axis_frame(b);
        let (m, _) = self.motion_of(b, frame, unit);
        c * m * c.inverse()
    }

    /// Forward kinematics of one frame (`frame.len() == n_channels()`, angles in `unit`).
    ///
    /// ```
    /// # fn main() -> Result<(), latent_dmp::data::DataError> {
    /// use latent_dmp::data::{read_asf, AngleUnit, FkOptions};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/13.asf");
    /// let skel = read_asf(dir)?;
    /// let rest = vec![0.0; skel.n_channels()];
    /// let pose = skel.forward(&rest, AngleUnit::Degrees, FkOptions::default())?;
    /// let hand = skel.bone_index("lhand").unwrap();
    /// assert!(pose.end[hand].y > 0.0); // arms up in the rest pose
    /// # Ok(()) }
    /// ```
    pub fn forward(
        &self,
        frame: &[f64],
        unit: AngleUnit,
        opts: FkOptions,
    ) -> Result<SkeletonPose, DataError> {
        self.check_frame(frame)?;
        let n = self.bones.len();
        let mut pose = SkeletonPose {
            rotation: Vec::with_capacity(n),
            start: Vec::with_capacity(n),
            end: Vec::with_capacity(n),
        };
        for b in 0..n {
            let parent = self.bones[b]
                .parent
                .map(|p| (pose.rotation[p], pose.end[p]));
            let (rot, start, end) = self.bone_step(b, frame, unit, opts, parent);
            pose.rotation.push(rot);
            pose.start.push(start);
            pose.end.push(end);
        }
        Ok(pose)
    }

    /// Start and end points of the bones `wanted` (in that order) in one frame, computing
    /// only them and their ancestors: the same numbers as [`forward`](Self::forward) at a
    /// fraction of its cost for a short chain (a wrist and a shoulder need 9 of the 31 CMU
    /// bones).
    ///
    /// ```
    /// # fn main() -> Result<(), latent_dmp::data::DataError> {
    /// use latent_dmp::data::{read_asf, AngleUnit, FkOptions};
    /// let skel = read_asf(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/13.asf"))?;
    /// let frame: Vec<f64> = (0..skel.n_channels()).map(|k| (k as f64).sin() * 20.0).collect();
    /// let hand = skel.require_bone("lhand")?;
    /// let full = skel.forward(&frame, AngleUnit::Degrees, FkOptions::default())?;
    /// let part = skel.forward_bones(&frame, AngleUnit::Degrees, FkOptions::default(), &[hand])?;
    /// assert_eq!(part, vec![(full.start[hand], full.end[hand])]);
    /// # Ok(()) }
    /// ```
    ///
    /// # Errors
    /// [`DataError::Invalid`] for a frame of the wrong length or a bone index out of range.
    pub fn forward_bones(
        &self,
        frame: &[f64],
        unit: AngleUnit,
        opts: FkOptions,
        wanted: &[usize],
    ) -> Result<Vec<BoneEnds>, DataError> {
        self.check_frame(frame)?;
        let n = self.bones.len();
        let mut needed = vec![false; n];
        for &w in wanted {
            if w >= n {
                return Err(DataError::Invalid(format!(
                    "bone index {w} of a skeleton of {n} bones"
                )));
            }
            let mut b = Some(w);
            while let Some(i) = b {
                if needed[i] {
                    break;
                }
                needed[i] = true;
                b = self.bones[i].parent;
            }
        }
        let zero = (Rotation3::identity(), Vector3::zeros(), Vector3::zeros());
        let mut done = vec![zero; n];
        for b in (0..n).filter(|&b| needed[b]) {
            let parent = self.bones[b].parent.map(|p| (done[p].0, done[p].2));
            done[b] = self.bone_step(b, frame, unit, opts, parent);
        }
        Ok(wanted.iter().map(|&w| (done[w].1, done[w].2)).collect())
    }

    /// A frame of this skeleton's channel count.
    fn check_frame(&self, frame: &[f64]) -> Result<(), DataError> {
        if frame.len() != self.n_channels() {
            return Err(DataError::Invalid(format!(
                "frame has {} values, the skeleton {} channels",
                frame.len(),
                self.n_channels()
            )));
        }
        Ok(())
    }

    /// World rotation, start and end of bone `b` given its parent's world rotation and end
    /// point (`None` for the root).
    fn bone_step(
        &self,
        b: usize,
        frame: &[f64],
        unit: AngleUnit,
        opts: FkOptions,
        parent: Option<(Rotation3<f64>, Vector3<f64>)>,
    ) -> (Rotation3<f64>, Vector3<f64>, Vector3<f64>) {
        let bone = &self.bones[b];
        let s = self.scale();
        let c = self.axis_frame(b);
        let (m, t) = self.motion_of(b, frame, unit);
        let local = c * m * c.inverse();
        let (rot, start) = match parent {
            None => {
                let p = if opts.zero_root_translation {
                    Vector3::zeros()
                } else {
                    (self.root_position + t) * s
                };
                (local, p)
            }
            Some((r, e)) => (r * local, e),
        };
        (
            rot,
            start,
            start + rot * (bone.direction * (bone.length * s)),
        )
    }
}
