//! Acclaim motion files (AMC): streaming reader and writer.
//!
//! Layout: optional `#` comment lines and `:` keywords (`:FULLY-SPECIFIED`, `:DEGREES` or
//! `:RADIANS`), then frames. A frame is a line holding only its frame number, followed by one
//! line per bone, `bone v1 v2 …`, the values in the bone's ASF DOF order (`root`: its
//! `:root order`, e.g. `TX TY TZ RX RY RZ`). Frame numbers must increase by one; every bone
//! with DOFs must appear exactly once per frame (bones without DOFs may appear with no
//! values). Angles are in degrees unless `:RADIANS` is given (the ASF `:units angle` is used
//! when neither keyword is present).
//!
//! A [`Motion`] stores the values as read (file units) in a row-major frame table whose
//! columns are the skeleton's [`channels`](super::Skeleton::channels).
//!
//! # References
//! - Acclaim ASF/AMC specification (Acclaim Entertainment, 1994), as distributed with the CMU
//!   Graphics Lab Motion Capture Database, <http://mocap.cs.cmu.edu>.

use super::DataError;
use super::error::Cursor;
use super::skeleton::{AngleUnit, FkOptions, Skeleton, SkeletonPose};
use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::path::Path;

/// A motion: frames of skeleton channel values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    /// Number of the first frame (AMC frame numbers, usually 1-based).
    pub first_frame: usize,
    /// Unit of the rotational values.
    pub unit: AngleUnit,
    /// Channels per frame (the skeleton's `n_channels()`).
    pub n_channels: usize,
    /// Row-major values, `n_frames × n_channels`.
    pub values: Vec<f64>,
    /// Order of the bone lines in a frame when written (bone indices; those of the file read).
    pub line_order: Vec<usize>,
}

impl Motion {
    /// An empty motion for `skel` (bone lines in skeleton order).
    pub fn new(skel: &Skeleton, first_frame: usize, unit: AngleUnit) -> Self {
        Self {
            first_frame,
            unit,
            n_channels: skel.n_channels(),
            values: Vec::new(),
            line_order: default_line_order(skel),
        }
    }

    /// Build from a frame matrix (`n_frames × n_channels`).
    pub fn from_matrix(
        skel: &Skeleton,
        first_frame: usize,
        unit: AngleUnit,
        frames: &DMatrix<f64>,
    ) -> Result<Self, DataError> {
        if frames.ncols() != skel.n_channels() {
            return Err(DataError::Invalid(format!(
                "frame matrix has {} columns, the skeleton {} channels",
                frames.ncols(),
                skel.n_channels()
            )));
        }
        if let Some((r, c)) = crate::data::first_non_finite(frames) {
            return Err(DataError::Invalid(format!(
                "non-finite value in frame row {r}, channel {c}"
            )));
        }
        let mut m = Self::new(skel, first_frame, unit);
        for r in 0..frames.nrows() {
            m.values.extend(frames.row(r).iter());
        }
        Ok(m)
    }

    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.values.len().checked_div(self.n_channels).unwrap_or(0)
    }

    /// Number of the last frame (`first_frame` if empty).
    pub fn last_frame(&self) -> usize {
        self.first_frame + self.n_frames().saturating_sub(1)
    }

    /// Values of frame row `i` (0-based row, not the frame number).
    pub fn frame(&self, i: usize) -> &[f64] {
        &self.values[i * self.n_channels..(i + 1) * self.n_channels]
    }

    /// Row of the AMC frame number `frame`, if present.
    pub fn row_of(&self, frame: usize) -> Option<usize> {
        (frame >= self.first_frame && frame <= self.last_frame() && self.n_frames() > 0)
            .then(|| frame - self.first_frame)
    }

    /// The frames as a matrix (`n_frames × n_channels`).
    pub fn to_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.n_frames(), self.n_channels, &self.values)
    }

    /// Forward kinematics of every frame.
    ///
    /// ```
    /// # fn main() -> Result<(), latent_dmp::data::DataError> {
    /// use latent_dmp::data::{read_asf, read_amc, FkOptions};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
    /// let skel = read_asf(format!("{dir}13.asf"))?;
    /// let motion = read_amc(format!("{dir}13_17.amc"), &skel)?;
    /// let clip = motion.window(2578, 2647)?;
    /// let pos = clip.positions(&skel, FkOptions { zero_root_translation: true })?;
    /// let wrist = pos.trajectory_start(skel.require_bone("lwrist")?);
    /// assert_eq!(wrist.len(), 70);
    /// # Ok(()) }
    /// ```
    pub fn positions(&self, skel: &Skeleton, opts: FkOptions) -> Result<Positions, DataError> {
        let nb = skel.bones.len();
        let mut out = Positions {
            n_bones: nb,
            first_frame: self.first_frame,
            start: Vec::with_capacity(nb * self.n_frames()),
            end: Vec::with_capacity(nb * self.n_frames()),
        };
        for i in 0..self.n_frames() {
            let SkeletonPose { start, end, .. } = skel.forward(self.frame(i), self.unit, opts)?;
            out.start.extend(start);
            out.end.extend(end);
        }
        Ok(out)
    }
}

/// Joint positions of a motion (metres), frame-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Positions {
    /// Bones per frame.
    pub n_bones: usize,
    /// AMC number of the first frame.
    pub first_frame: usize,
    /// Bone start points, `n_frames × n_bones`.
    pub start: Vec<Vector3<f64>>,
    /// Bone end points, `n_frames × n_bones`.
    pub end: Vec<Vector3<f64>>,
}

impl Positions {
    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.start.len().checked_div(self.n_bones).unwrap_or(0)
    }

    /// Start of bone `b` in frame row `i`.
    pub fn start(&self, i: usize, b: usize) -> Vector3<f64> {
        self.start[i * self.n_bones + b]
    }

    /// End of bone `b` in frame row `i`.
    pub fn end(&self, i: usize, b: usize) -> Vector3<f64> {
        self.end[i * self.n_bones + b]
    }

    /// Start point of bone `b` over all frames (e.g. the shoulder: start of `lhumerus`; the
    /// wrist: start of `lwrist`).
    pub fn trajectory_start(&self, b: usize) -> Vec<Vector3<f64>> {
        (0..self.n_frames()).map(|i| self.start(i, b)).collect()
    }

    /// End point of bone `b` over all frames.
    pub fn trajectory_end(&self, b: usize) -> Vec<Vector3<f64>> {
        (0..self.n_frames()).map(|i| self.end(i, b)).collect()
    }
}

fn default_line_order(skel: &Skeleton) -> Vec<usize> {
    (0..skel.bones.len())
        .filter(|&b| !skel.bones[b].dofs.is_empty())
        .collect()
}

/// Streaming AMC reader: one frame at a time from a [`BufRead`].
pub struct AmcReader<'s, R: BufRead> {
    reader: R,
    skel: &'s Skeleton,
    file: String,
    line: usize,
    buf: Vec<u8>,
    names: HashMap<&'s str, usize>,
    /// Frame number and line of the next frame header already read.
    pending: Option<(usize, usize)>,
    expected_next: Option<usize>,
    unit: AngleUnit,
    seen: Vec<usize>,
    stamp: usize,
    line_order: Vec<usize>,
}

fn lossy(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn trim(b: &[u8]) -> &[u8] {
    let s = b
        .iter()
        .position(|c| !c.is_ascii_whitespace())
        .unwrap_or(b.len());
    let e = b
        .iter()
        .rposition(|c| !c.is_ascii_whitespace())
        .map_or(s, |e| e + 1);
    &b[s..e]
}

fn parse_frame_number(t: &[u8]) -> Option<usize> {
    if t.is_empty() || t.len() > 18 || !t.iter().all(u8::is_ascii_digit) {
        return None;
    }
    Some(t.iter().fold(0usize, |a, &d| a * 10 + (d - b'0') as usize))
}

impl<'s, R: BufRead> AmcReader<'s, R> {
    /// Read the header (comments, keywords) up to the first frame number.
    ///
    /// ```
    /// # fn main() -> Result<(), latent_dmp::data::DataError> {
    /// use latent_dmp::data::{read_asf, AmcReader};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
    /// let skel = read_asf(format!("{dir}13.asf"))?;
    /// let file = std::fs::File::open(format!("{dir}13_17.amc")).unwrap();
    /// let mut reader = AmcReader::new(std::io::BufReader::new(file), &skel, "13_17.amc")?;
    /// let mut frame = vec![0.0; skel.n_channels()];
    /// let mut count = 0;
    /// while let Some(_number) = reader.next_frame(&mut frame)? {
    ///     count += 1; // one frame at a time, nothing else kept
    /// }
    /// assert_eq!(count, 4840);
    /// # Ok(()) }
    /// ```
    pub fn new(reader: R, skel: &'s Skeleton, file: &str) -> Result<Self, DataError> {
        let mut r = Self {
            reader,
            skel,
            file: file.to_string(),
            line: 0,
            buf: Vec::with_capacity(256),
            names: skel
                .bones
                .iter()
                .enumerate()
                .map(|(i, b)| (b.name.as_str(), i))
                .collect(),
            pending: None,
            expected_next: None,
            unit: skel.units.angle,
            seen: vec![usize::MAX; skel.bones.len()],
            stamp: 0,
            line_order: Vec::new(),
        };
        loop {
            if !r.next_line()? {
                return Ok(r);
            }
            let t = trim(&r.buf);
            if t.is_empty() || t[0] == b'#' {
                continue;
            }
            if t[0] == b':' {
                match lossy(&t[1..]).to_ascii_uppercase().as_str() {
                    "FULLY-SPECIFIED" => {}
                    "DEGREES" => r.unit = AngleUnit::Degrees,
                    "RADIANS" => r.unit = AngleUnit::Radians,
                    _ => {
                        return Err(r
                            .cur()
                            .syntax(":FULLY-SPECIFIED, :DEGREES or :RADIANS", lossy(t)));
                    }
                }
                continue;
            }
            let Some(n) = parse_frame_number(t) else {
                return Err(r.cur().syntax("a frame number", lossy(t)));
            };
            r.pending = Some((n, r.line));
            return Ok(r);
        }
    }

    fn cur(&self) -> Cursor<'_> {
        Cursor {
            file: &self.file,
            line: self.line,
        }
    }

    fn next_line(&mut self) -> Result<bool, DataError> {
        self.buf.clear();
        let n = self
            .reader
            .read_until(b'\n', &mut self.buf)
            .map_err(|e| DataError::io(&self.file, e))?;
        if n > 0 {
            self.line += 1;
        }
        Ok(n > 0)
    }

    /// Angle unit of the values (from `:DEGREES`/`:RADIANS`).
    pub fn unit(&self) -> AngleUnit {
        self.unit
    }

    /// Read the next frame into `out` (`n_channels` values, file units); returns its frame
    /// number, or `None` at the end of the file.
    pub fn next_frame(&mut self, out: &mut [f64]) -> Result<Option<usize>, DataError> {
        if out.len() != self.skel.n_channels() {
            return Err(DataError::Invalid(format!(
                "output has {} values, the skeleton {} channels",
                out.len(),
                self.skel.n_channels()
            )));
        }
        let Some((frame, header_line)) = self.pending.take() else {
            return Ok(None);
        };
        if let Some(e) = self.expected_next
            && frame != e
        {
            return Err(DataError::FrameNumber {
                file: self.file.clone(),
                line: header_line,
                expected: e,
                found: frame,
            });
        }
        self.expected_next = Some(frame + 1);
        self.stamp += 1;
        let record_order = self.line_order.is_empty();
        let skel = self.skel;
        let mut slot = 0;
        while self.next_line()? {
            let Ok(text) = std::str::from_utf8(&self.buf) else {
                return Err(self.cur().syntax("UTF-8 text", lossy(&self.buf)));
            };
            let mut toks = text.split_ascii_whitespace();
            let Some(name) = toks.next() else {
                continue;
            };
            if name.starts_with('#') {
                continue;
            }
            if name.as_bytes()[0].is_ascii_digit() && toks.clone().next().is_none() {
                let Some(n) = parse_frame_number(name.as_bytes()) else {
                    return Err(self.cur().syntax("a frame number", name.to_string()));
                };
                self.pending = Some((n, self.line));
                break;
            }
            // bone lines usually follow the order of the first frame
            let predicted = self.line_order.get(slot).copied();
            slot += 1;
            let b = match predicted {
                Some(p) if skel.bones[p].name == name => p,
                _ => match self.names.get(name) {
                    Some(&b) => b,
                    None => {
                        return Err(DataError::UnknownBone {
                            file: self.file.clone(),
                            line: self.line,
                            name: name.to_string(),
                        });
                    }
                },
            };
            if self.seen[b] == self.stamp {
                return Err(DataError::DuplicateBone {
                    file: self.file.clone(),
                    line: self.line,
                    name: name.to_string(),
                });
            }
            self.seen[b] = self.stamp;
            if record_order && !skel.bones[b].dofs.is_empty() {
                self.line_order.push(b);
            }
            let bone = &skel.bones[b];
            let off = bone.channel_offset;
            let nd = bone.dofs.len();
            let mut k = 0;
            for tok in toks {
                if k < nd {
                    let v = tok.parse::<f64>().ok().filter(|v| v.is_finite());
                    match v {
                        Some(v) => out[off + k] = v,
                        None => {
                            return Err(self.cur().not_a_number(
                                tok,
                                k + 2,
                                &format!("value {} of bone {}", k + 1, bone.name),
                            ));
                        }
                    }
                }
                k += 1;
            }
            if k != nd {
                return Err(self.cur().channel_count(
                    format!("bone {} (ASF dof line)", bone.name),
                    nd,
                    k,
                ));
            }
        }
        if let Some(missing) = (0..skel.bones.len())
            .find(|&b| !skel.bones[b].dofs.is_empty() && self.seen[b] != self.stamp)
        {
            return Err(DataError::TruncatedFrame {
                file: self.file.clone(),
                line: header_line,
                frame,
                missing: skel.bones[missing].name.clone(),
            });
        }
        Ok(Some(frame))
    }

    /// Bone line order of the first frame read.
    pub fn line_order(&self) -> &[usize] {
        &self.line_order
    }

    /// Read all remaining frames.
    pub fn read_all(mut self) -> Result<Motion, DataError> {
        let nc = self.skel.n_channels();
        let mut values = Vec::new();
        let mut frame = vec![0.0; nc];
        let mut first = None;
        while let Some(n) = self.next_frame(&mut frame)? {
            first.get_or_insert(n);
            values.extend_from_slice(&frame);
        }
        let Some(first_frame) = first else {
            return Err(self.cur().eof("at least one frame"));
        };
        let line_order = if self.line_order.is_empty() {
            default_line_order(self.skel)
        } else {
            self.line_order
        };
        Ok(Motion {
            first_frame,
            unit: self.unit,
            n_channels: nc,
            values,
            line_order,
        })
    }
}

/// Read an AMC file for `skel`.
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
/// let skel = latent_dmp::data::read_asf(format!("{dir}13.asf"))?;
/// let m = latent_dmp::data::read_amc(format!("{dir}13_17.amc"), &skel)?;
/// assert_eq!((m.first_frame, m.n_frames()), (1, 4840));
/// # Ok(()) }
/// ```
pub fn read_amc(path: impl AsRef<Path>, skel: &Skeleton) -> Result<Motion, DataError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| DataError::io(&name, e))?;
    parse_amc(std::io::BufReader::with_capacity(1 << 16, f), skel, &name)
}

/// Read AMC text from any buffered reader; `file` names it in errors.
pub fn parse_amc(reader: impl BufRead, skel: &Skeleton, file: &str) -> Result<Motion, DataError> {
    AmcReader::new(reader, skel, file)?.read_all()
}

/// Options of [`write_amc`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct AmcWriteOptions {
    /// Digits after the decimal point; `None` (default) writes the shortest text that reads
    /// back to the identical `f64`.
    pub precision: Option<usize>,
}

/// Write a motion as AMC text (`:FULLY-SPECIFIED`, its angle unit, bone lines in
/// `motion.line_order`).
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// use latent_dmp::data::{read_asf, read_amc, write_amc, parse_amc, AmcWriteOptions};
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
/// let skel = read_asf(format!("{dir}13.asf"))?;
/// let m = read_amc(format!("{dir}13_17.amc"), &skel)?.window(10, 12)?;
/// let mut text = Vec::new();
/// write_amc(&mut text, &skel, &m, AmcWriteOptions::default(), "out.amc")?;
/// let back = parse_amc(&text[..], &skel, "out.amc")?;
/// assert_eq!(back, m);
/// # Ok(()) }
/// ```
pub fn write_amc(
    mut w: impl Write,
    skel: &Skeleton,
    motion: &Motion,
    opts: AmcWriteOptions,
    file: &str,
) -> Result<(), DataError> {
    if motion.n_channels != skel.n_channels() {
        return Err(DataError::Invalid(format!(
            "motion has {} channels, the skeleton {}",
            motion.n_channels,
            skel.n_channels()
        )));
    }
    let io = |e| DataError::io(file, e);
    let mut s = String::with_capacity(1 << 12);
    s.push_str(&format!(
        "#!OML:ASF {}\n:FULLY-SPECIFIED\n{}\n",
        if skel.name.is_empty() {
            "skeleton"
        } else {
            &skel.name
        },
        match motion.unit {
            AngleUnit::Degrees => ":DEGREES",
            AngleUnit::Radians => ":RADIANS",
        }
    ));
    use std::fmt::Write as _;
    for i in 0..motion.n_frames() {
        let f = motion.frame(i);
        let _ = writeln!(s, "{}", motion.first_frame + i);
        for &b in &motion.line_order {
            let bone = &skel.bones[b];
            s.push_str(&bone.name);
            for k in 0..bone.dofs.len() {
                let v = f[bone.channel_offset + k];
                let _ = match opts.precision {
                    None => write!(s, " {v:?}"),
                    Some(p) => write!(s, " {v:.p$}"),
                };
            }
            s.push('\n');
        }
        if s.len() > 1 << 15 {
            w.write_all(s.as_bytes()).map_err(io)?;
            s.clear();
        }
    }
    w.write_all(s.as_bytes()).map_err(io)?;
    w.flush().map_err(io)
}

/// Write a motion to an AMC file.
pub fn save_amc(
    path: impl AsRef<Path>,
    skel: &Skeleton,
    motion: &Motion,
    opts: AmcWriteOptions,
) -> Result<(), DataError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let f = std::fs::File::create(path).map_err(|e| DataError::io(&name, e))?;
    write_amc(std::io::BufWriter::new(f), skel, motion, opts, &name)
}

/// The skeleton's forward kinematics helpers for a motion frame in its units.
impl Skeleton {
    /// Forward kinematics of frame row `i` of `motion`.
    pub fn forward_frame(
        &self,
        motion: &Motion,
        i: usize,
        opts: FkOptions,
    ) -> Result<SkeletonPose, DataError> {
        self.forward(motion.frame(i), motion.unit, opts)
    }
}
