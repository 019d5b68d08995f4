//! Biovision hierarchy (BVH) files: reader, writer, forward kinematics, and conversion from
//! ASF/AMC that preserves forward kinematics.
//!
//! Layout: `HIERARCHY`, one `ROOT name { … }` of nested `JOINT name { … }` and
//! `End Site { OFFSET x y z }` blocks, each joint with `OFFSET x y z` and
//! `CHANNELS n c1 … cn` (`Xposition Yposition Zposition Xrotation Yrotation Zrotation`);
//! then `MOTION`, `Frames: N`, `Frame Time: dt` and `N` lines of all channel values (joints
//! in file order), angles in degrees. Joints nest at most [`BVH_MAX_DEPTH`] levels; the
//! frame count of the header is checked against the frames present, never reserved up front.
//!
//! Forward kinematics: the local rotation of joint $j$ is the product of its rotation
//! channels in the listed order, $Q_j = R_{c_1}(\theta_1) R_{c_2}(\theta_2) \cdots$;
//! $W_j = W_{\mathrm{parent}} Q_j$ and $P_j = P_{\mathrm{parent}} + W_{\mathrm{parent}}
//! (o_j + t_j)$ with the offset $o_j$ and the position channels $t_j$ (root:
//! $W_{\mathrm{parent}} = I$, $P_{\mathrm{parent}} = 0$); an end site is at
//! $P_j + W_j\, o_{\mathrm{end}}$.
//!
//! Conversion from ASF/AMC ([`motion_to_bvh`]): one joint per bone at the bone's start,
//! offsets in metres. Because ASF directions are given in world coordinates of the rest
//! pose, a BVH rest pose (all angles zero) with offsets equal to the parent's bone vector
//! $s\,\ell_p d_p$ reproduces the ASF rest pose, and the BVH local rotation that reproduces
//! $R^w_b = R^w_{\mathrm{parent}} C_b M_b C_b^\top$ is $Q_b = C_b M_b C_b^\top$ (the axis frame
//! baked in). $Q_b$ is decomposed into Euler angles in, per joint, the order (of the six)
//! farthest from gimbal lock over all frames; leaf bones get an end site at their bone
//! vector. Values are written in shortest round-trip form, so FK of the written file equals
//! FK of the original up to rounding of the Euler decomposition (≈ 1e-15 m).
//!
//! # References
//! - M. Meredith and S. Maddock, "Motion capture file formats explained", Department of
//!   Computer Science, University of Sheffield, 2001.

use super::DataError;
use super::amc::Motion;
use super::error::Cursor;
use super::euler::{Axis, EulerOrder};
use super::skeleton::{FkOptions, Skeleton};
use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, VecDeque};
use std::io::{BufRead, Write};
use std::path::Path;

/// A BVH channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BvhChannel {
    /// Translation along an axis.
    Position(Axis),
    /// Rotation about an axis (degrees).
    Rotation(Axis),
}

impl BvhChannel {
    /// Parse `Xposition` … `Zrotation` (case-insensitive).
    pub fn parse(s: &str) -> Option<Self> {
        let l = s.to_ascii_lowercase();
        let mut c = l.chars();
        let axis = Axis::from_char(c.next()?)?;
        match c.as_str() {
            "position" => Some(Self::Position(axis)),
            "rotation" => Some(Self::Rotation(axis)),
            _ => None,
        }
    }

    /// The BVH name.
    pub fn name(self) -> String {
        match self {
            Self::Position(a) => format!("{}position", a.letter()),
            Self::Rotation(a) => format!("{}rotation", a.letter()),
        }
    }
}

/// A BVH joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BvhJoint {
    /// Name.
    pub name: String,
    /// Parent joint (`None` for the root).
    pub parent: Option<usize>,
    /// Offset from the parent joint, in the parent's frame.
    pub offset: Vector3<f64>,
    /// Channels in file order.
    pub channels: Vec<BvhChannel>,
    /// Offset of the end site, if the joint has one.
    pub end_site: Option<Vector3<f64>>,
    /// Index of the joint's first channel in a frame.
    pub channel_offset: usize,
}

/// Joint positions and end-site positions (`None` for joints without one) of a frame.
pub type BvhPose = (Vec<Vector3<f64>>, Vec<Option<Vector3<f64>>>);

/// A BVH file: hierarchy and motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bvh {
    /// Joints, parents before children (file order).
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Channels per frame.
    pub n_channels: usize,
    /// Row-major values, `n_frames × n_channels`.
    pub values: Vec<f64>,
}

impl Bvh {
    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.values.len().checked_div(self.n_channels).unwrap_or(0)
    }

    /// Values of frame row `i`.
    pub fn frame(&self, i: usize) -> &[f64] {
        &self.values[i * self.n_channels..(i + 1) * self.n_channels]
    }

    /// Index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Forward kinematics of one frame: joint positions and end-site positions.
    pub fn forward(&self, frame: &[f64]) -> Result<BvhPose, DataError> {
        if frame.len() != self.n_channels {
            return Err(DataError::Invalid(format!(
                "frame has {} values, the BVH {} channels",
                frame.len(),
                self.n_channels
            )));
        }
        let n = self.joints.len();
        let mut w: Vec<Rotation3<f64>> = Vec::with_capacity(n);
        let mut p: Vec<Vector3<f64>> = Vec::with_capacity(n);
        let mut ends = Vec::with_capacity(n);
        for j in &self.joints {
            let mut q = Rotation3::identity();
            let mut t = Vector3::zeros();
            for (k, c) in j.channels.iter().enumerate() {
                let v = frame[j.channel_offset + k];
                match c {
                    BvhChannel::Position(a) => t[a.index()] += v,
                    BvhChannel::Rotation(a) => q *= a.rotation(v.to_radians()),
                }
            }
            let (wp, pp) = match j.parent {
                None => (Rotation3::identity(), Vector3::zeros()),
                Some(pi) => (w[pi], p[pi]),
            };
            let pos = pp + wp * (j.offset + t);
            let wj = wp * q;
            ends.push(j.end_site.map(|e| pos + wj * e));
            w.push(wj);
            p.push(pos);
        }
        Ok((p, ends))
    }
}

/// Tokens of a text file with their line numbers, read one line at a time.
struct Tokens<R: BufRead> {
    reader: R,
    line: usize,
    buf: String,
    queue: VecDeque<(String, usize)>,
    file: String,
}

impl<R: BufRead> Tokens<R> {
    fn cur(&self, line: usize) -> Cursor<'_> {
        Cursor {
            file: &self.file,
            line,
        }
    }

    fn fill(&mut self) -> Result<bool, DataError> {
        while self.queue.is_empty() {
            self.buf.clear();
            let n = self
                .reader
                .read_line(&mut self.buf)
                .map_err(|e| DataError::io(&self.file, e))?;
            if n == 0 {
                return Ok(false);
            }
            self.line += 1;
            let l = self.line;
            self.queue
                .extend(self.buf.split_whitespace().map(|t| (t.to_string(), l)));
        }
        Ok(true)
    }

    fn next(&mut self, expected: &str) -> Result<(String, usize), DataError> {
        if !self.fill()? {
            return Err(self.cur(self.line).eof(expected));
        }
        Ok(self.queue.pop_front().expect("filled"))
    }

    fn expect(&mut self, word: &str) -> Result<usize, DataError> {
        let (t, l) = self.next(&format!("{word:?}"))?;
        if t != word {
            return Err(self.cur(l).syntax(format!("{word:?}"), t));
        }
        Ok(l)
    }

    fn number(&mut self, what: &str) -> Result<f64, DataError> {
        let (t, l) = self.next(what)?;
        self.cur(l).number(&t, 0, what)
    }
}

/// Deepest joint nesting accepted (the root is depth 0); deeper files are rejected rather
/// than recursed into.
pub const BVH_MAX_DEPTH: usize = 256;

#[allow(clippy::too_many_arguments)]
fn parse_joint<R: BufRead>(
    tk: &mut Tokens<R>,
    name: String,
    name_line: usize,
    parent: Option<usize>,
    joints: &mut Vec<BvhJoint>,
    names: &mut HashMap<String, usize>,
    n_channels: &mut usize,
    depth: usize,
) -> Result<(), DataError> {
    if depth > BVH_MAX_DEPTH {
        return Err(tk.cur(name_line).syntax(
            format!("joints nested at most {BVH_MAX_DEPTH} deep"),
            format!("JOINT {name}"),
        ));
    }
    if names.contains_key(&name) {
        return Err(DataError::DuplicateBone {
            file: tk.file.clone(),
            line: name_line,
            name,
        });
    }
    tk.expect("{")?;
    tk.expect("OFFSET")?;
    let offset = Vector3::new(
        tk.number("OFFSET x")?,
        tk.number("OFFSET y")?,
        tk.number("OFFSET z")?,
    );
    let me = joints.len();
    names.insert(name.clone(), me);
    joints.push(BvhJoint {
        name,
        parent,
        offset,
        channels: Vec::new(),
        end_site: None,
        channel_offset: *n_channels,
    });
    loop {
        let (t, l) = tk.next("CHANNELS, JOINT, End Site or \"}\"")?;
        match t.as_str() {
            "CHANNELS" => {
                let (nt, nl) = tk.next("the number of channels")?;
                let n: usize = nt
                    .parse()
                    .map_err(|_| tk.cur(nl).syntax("a channel count", nt.clone()))?;
                if n > 6 || !joints[me].channels.is_empty() {
                    return Err(tk
                        .cur(nl)
                        .syntax("one CHANNELS line with at most 6 channels", nt));
                }
                for _ in 0..n {
                    let (ct, cl) = tk.next("a channel name")?;
                    match BvhChannel::parse(&ct).filter(|c| !joints[me].channels.contains(c)) {
                        Some(c) => joints[me].channels.push(c),
                        None => {
                            return Err(DataError::BadDof {
                                file: tk.file.clone(),
                                line: cl,
                                dof: ct,
                                expected: "distinct Xposition … Zrotation".into(),
                            });
                        }
                    }
                }
                *n_channels += n;
            }
            "JOINT" => {
                let (jn, jl) = tk.next("a joint name")?;
                parse_joint(tk, jn, jl, Some(me), joints, names, n_channels, depth + 1)?;
            }
            "End" => {
                tk.expect("Site")?;
                tk.expect("{")?;
                tk.expect("OFFSET")?;
                let e = Vector3::new(
                    tk.number("End Site OFFSET x")?,
                    tk.number("End Site OFFSET y")?,
                    tk.number("End Site OFFSET z")?,
                );
                tk.expect("}")?;
                if joints[me].end_site.is_some() {
                    return Err(tk
                        .cur(l)
                        .syntax("at most one End Site per joint", "End Site"));
                }
                joints[me].end_site = Some(e);
            }
            "}" => return Ok(()),
            _ => return Err(tk.cur(l).syntax("CHANNELS, JOINT, End Site or \"}\"", t)),
        }
    }
}

/// Read a BVH file.
pub fn read_bvh(path: impl AsRef<Path>) -> Result<Bvh, DataError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| DataError::io(&name, e))?;
    parse_bvh(std::io::BufReader::new(f), &name)
}

/// Parse BVH text from any buffered reader; `file` names it in errors.
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// let text = "HIERARCHY\nROOT hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n \
///             End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n1 2 3\n";
/// let bvh = latent_dmp::data::parse_bvh(text.as_bytes(), "a.bvh")?;
/// let (p, ends) = bvh.forward(bvh.frame(0))?;
/// assert_eq!(p[0].y, 2.0);
/// assert_eq!(ends[0].unwrap().y, 3.0);
/// # Ok(()) }
/// ```
pub fn parse_bvh(reader: impl BufRead, file: &str) -> Result<Bvh, DataError> {
    let mut tk = Tokens {
        reader,
        line: 0,
        buf: String::new(),
        queue: VecDeque::new(),
        file: file.to_string(),
    };
    tk.expect("HIERARCHY")?;
    tk.expect("ROOT")?;
    let (rn, rl) = tk.next("the root name")?;
    let mut joints = Vec::new();
    let mut names = HashMap::new();
    let mut n_channels = 0;
    parse_joint(
        &mut tk,
        rn,
        rl,
        None,
        &mut joints,
        &mut names,
        &mut n_channels,
        0,
    )?;
    if !tk.fill()? {
        return Err(DataError::MissingSection {
            file: file.into(),
            section: "MOTION".into(),
        });
    }
    tk.expect("MOTION")?;
    tk.expect("Frames:")?;
    let (ft, fl) = tk.next("the number of frames")?;
    let n_frames: usize = ft
        .parse()
        .map_err(|_| tk.cur(fl).syntax("a frame count", ft.clone()))?;
    tk.expect("Frame")?;
    tk.expect("Time:")?;
    let frame_time = tk.number("the frame time")?;
    if frame_time <= 0.0 {
        return Err(tk
            .cur(tk.line)
            .syntax("a positive frame time", frame_time.to_string()));
    }
    if let Some((t, l)) = tk.queue.pop_front() {
        return Err(tk.cur(l).syntax("end of the Frame Time line", t));
    }
    let total = n_frames.checked_mul(n_channels).ok_or_else(|| {
        tk.cur(fl)
            .syntax("a frame count that fits in memory", ft.clone())
    })?;
    // The header is untrusted: grow with the frames actually read beyond a modest reserve.
    let mut values = Vec::with_capacity(total.min(1 << 16));
    let mut got = 0;
    loop {
        tk.buf.clear();
        let n = tk
            .reader
            .read_line(&mut tk.buf)
            .map_err(|e| DataError::io(file, e))?;
        if n == 0 {
            break;
        }
        tk.line += 1;
        let cur = Cursor {
            file,
            line: tk.line,
        };
        let line = tk.buf.trim();
        if line.is_empty() {
            continue;
        }
        if got == n_frames {
            return Err(DataError::FrameNumber {
                file: file.into(),
                line: tk.line,
                expected: n_frames,
                found: got + 1,
            });
        }
        let mut k = 0;
        for t in line.split_whitespace() {
            if k < n_channels {
                values.push(cur.number(t, k + 1, "a channel value")?);
            }
            k += 1;
        }
        if k != n_channels {
            return Err(cur.channel_count(format!("frame {}", got + 1), n_channels, k));
        }
        got += 1;
    }
    if got != n_frames {
        return Err(DataError::FrameNumber {
            file: file.into(),
            line: tk.line,
            expected: n_frames,
            found: got,
        });
    }
    Ok(Bvh {
        joints,
        frame_time,
        n_channels,
        values,
    })
}

/// Write BVH text (tab-indented, values in shortest round-trip form).
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// use latent_dmp::data::{read_asf, read_amc, motion_to_bvh, write_bvh, parse_bvh, FkOptions};
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
/// let skel = read_asf(format!("{dir}13.asf"))?;
/// let m = read_amc(format!("{dir}13_17.amc"), &skel)?.window(1, 3)?;
/// let bvh = motion_to_bvh(&skel, &m, 1.0 / 120.0, FkOptions::default())?;
/// let mut text = Vec::new();
/// write_bvh(&mut text, &bvh, "out.bvh")?;
/// assert_eq!(parse_bvh(&text[..], "out.bvh")?, bvh);
/// # Ok(()) }
/// ```
pub fn write_bvh(mut w: impl Write, bvh: &Bvh, file: &str) -> Result<(), DataError> {
    use std::fmt::Write as _;
    let io = |e| DataError::io(file, e);
    let mut s = String::from("HIERARCHY\n");
    let n = bvh.joints.len();
    let mut children = vec![Vec::new(); n];
    for (i, j) in bvh.joints.iter().enumerate() {
        match j.parent {
            Some(p) if p < i => children[p].push(i),
            None if i == 0 => {}
            _ => {
                return Err(DataError::Invalid(format!(
                    "joint {:?} must follow its parent (root first)",
                    j.name
                )));
            }
        }
    }
    // the file's channel order is the depth-first order; require it to match the layout
    fn emit(
        bvh: &Bvh,
        children: &[Vec<usize>],
        j: usize,
        depth: usize,
        s: &mut String,
        next: &mut usize,
    ) -> bool {
        let ind = "\t".repeat(depth);
        let jt = &bvh.joints[j];
        let ok = jt.channel_offset == *next;
        *next += jt.channels.len();
        let kw = if jt.parent.is_none() { "ROOT" } else { "JOINT" };
        let _ = writeln!(s, "{ind}{kw} {}\n{ind}{{", jt.name);
        let o = jt.offset;
        let _ = writeln!(s, "{ind}\tOFFSET {:?} {:?} {:?}", o.x, o.y, o.z);
        if !jt.channels.is_empty() {
            let names: Vec<String> = jt.channels.iter().map(|c| c.name()).collect();
            let _ = writeln!(s, "{ind}\tCHANNELS {} {}", names.len(), names.join(" "));
        }
        let mut all_ok = ok;
        for &c in &children[j] {
            all_ok &= emit(bvh, children, c, depth + 1, s, next);
        }
        if let Some(e) = jt.end_site {
            let _ = writeln!(
                s,
                "{ind}\tEnd Site\n{ind}\t{{\n{ind}\t\tOFFSET {:?} {:?} {:?}\n{ind}\t}}",
                e.x, e.y, e.z
            );
        }
        let _ = writeln!(s, "{ind}}}");
        all_ok
    }
    let mut next = 0;
    if n == 0 || !emit(bvh, &children, 0, 0, &mut s, &mut next) || next != bvh.n_channels {
        return Err(DataError::Invalid(
            "BVH channel offsets must follow the depth-first joint order".into(),
        ));
    }
    let _ = write!(
        s,
        "MOTION\nFrames: {}\nFrame Time: {:?}\n",
        bvh.n_frames(),
        bvh.frame_time
    );
    w.write_all(s.as_bytes()).map_err(io)?;
    let mut line = String::new();
    for i in 0..bvh.n_frames() {
        line.clear();
        for (k, v) in bvh.frame(i).iter().enumerate() {
            if k > 0 {
                line.push(' ');
            }
            let _ = write!(line, "{v:?}");
        }
        line.push('\n');
        w.write_all(line.as_bytes()).map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Write a BVH file.
pub fn save_bvh(path: impl AsRef<Path>, bvh: &Bvh) -> Result<(), DataError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let f = std::fs::File::create(path).map_err(|e| DataError::io(&name, e))?;
    write_bvh(std::io::BufWriter::new(f), bvh, &name)
}

/// Convert an ASF/AMC motion to BVH with identical forward kinematics (metres; see the
/// module documentation). Joints are ordered depth-first from the root, as BVH requires.
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// use latent_dmp::data::{read_asf, read_amc, motion_to_bvh, FkOptions};
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
/// let skel = read_asf(format!("{dir}13.asf"))?;
/// let m = read_amc(format!("{dir}13_17.amc"), &skel)?.window(1, 5)?;
/// let bvh = motion_to_bvh(&skel, &m, 1.0 / 120.0, FkOptions::default())?;
/// let (p, _) = bvh.forward(bvh.frame(0))?;
/// let asf = skel.forward(m.frame(0), m.unit, FkOptions::default())?;
/// let b = bvh.joint_index("lhand").unwrap();
/// assert!((p[b] - asf.start[skel.bone_index("lhand").unwrap()]).norm() < 1e-9);
/// # Ok(()) }
/// ```
pub fn motion_to_bvh(
    skel: &Skeleton,
    motion: &Motion,
    frame_time: f64,
    opts: FkOptions,
) -> Result<Bvh, DataError> {
    if motion.n_channels != skel.n_channels() {
        return Err(DataError::Invalid(
            "motion does not belong to this skeleton".into(),
        ));
    }
    if !(frame_time > 0.0 && frame_time.is_finite()) {
        return Err(DataError::Invalid(format!(
            "frame time {frame_time} must be positive"
        )));
    }
    let s = skel.scale();
    // depth-first bone order
    let mut order = Vec::with_capacity(skel.bones.len());
    let mut stack = vec![0usize];
    while let Some(b) = stack.pop() {
        order.push(b);
        stack.extend(skel.bones[b].children.iter().rev().copied());
    }
    let mut joint_of = vec![0; skel.bones.len()];
    for (j, &b) in order.iter().enumerate() {
        joint_of[b] = j;
    }
    let nf = motion.n_frames();
    // local rotations per bone and frame
    let local: Vec<Vec<Rotation3<f64>>> = order
        .iter()
        .map(|&b| {
            (0..nf)
                .map(|i| skel.local_rotation(b, motion.frame(i), motion.unit))
                .collect()
        })
        .collect();
    let preferred = [
        EulerOrder([Axis::Z, Axis::Y, Axis::X]),
        EulerOrder([Axis::Z, Axis::X, Axis::Y]),
    ];
    let candidates: Vec<EulerOrder> = preferred
        .iter()
        .copied()
        .chain(
            EulerOrder::all()
                .into_iter()
                .filter(|o| !preferred.contains(o)),
        )
        .collect();
    let mut joints = Vec::with_capacity(order.len());
    let mut orders = Vec::with_capacity(order.len());
    let mut n_channels = 0;
    for (j, &b) in order.iter().enumerate() {
        let bone = &skel.bones[b];
        let mut best = (candidates[0], -1.0);
        for &o in &candidates {
            let d = local[j]
                .iter()
                .map(|r| o.lock_distance(r))
                .fold(1.0, f64::min);
            if d > best.1 + 1e-12 {
                best = (o, d);
            }
        }
        let o = best.0;
        orders.push(o);
        let mut channels = Vec::new();
        if bone.parent.is_none() {
            channels.extend([Axis::X, Axis::Y, Axis::Z].map(BvhChannel::Position));
        }
        channels.extend(o.0.map(BvhChannel::Rotation));
        let offset = match bone.parent {
            None => Vector3::zeros(),
            Some(p) => skel.bones[p].direction * (skel.bones[p].length * s),
        };
        joints.push(BvhJoint {
            name: bone.name.clone(),
            parent: bone.parent.map(|p| joint_of[p]),
            offset,
            end_site: bone
                .children
                .is_empty()
                .then(|| bone.direction * (bone.length * s)),
            channel_offset: n_channels,
            channels: channels.clone(),
        });
        n_channels += channels.len();
    }
    let mut values = Vec::with_capacity(nf * n_channels);
    for i in 0..nf {
        let frame = motion.frame(i);
        for ((j, &b), local_j) in order.iter().enumerate().zip(&local) {
            if b == 0 {
                let t = if opts.zero_root_translation {
                    Vector3::zeros()
                } else {
                    let mut t = skel.root_position;
                    for (k, d) in skel.bones[0].dofs.iter().enumerate() {
                        if let super::Dof::T(a) = d {
                            t[a.index()] += frame[k];
                        }
                    }
                    t * s
                };
                values.extend(t.iter());
            }
            let e = orders[j].decompose(&local_j[i]);
            values.extend(e.iter().map(|a| a.to_degrees()));
        }
    }
    Ok(Bvh {
        joints,
        frame_time,
        n_channels,
        values,
    })
}
