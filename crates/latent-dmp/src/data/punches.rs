//! The punches of CMU trial 13_17 ("boxing"): punch sets, punch windows, punch heights, and
//! the training data of the paper's motion capture experiment.
//!
//! Geometry (forward kinematics in metres, root translation kept): the **shoulder** is the
//! start of the `lhumerus` (`rhumerus`) bone, the **wrist point** the end of the `lwrist`
//! (`rwrist`) bone, i.e. the start of the hand. With $v = p_{\mathrm{wrist}} -
//! p_{\mathrm{shoulder}}$ (Y up):
//!
//! - **full extension** is the frame of the window maximising $\lVert v\rVert$;
//! - the **elevation** is $\operatorname{atan2}(v_y, \sqrt{v_x^2 + v_z^2})$ at full extension
//!   (the punch height as an angle; reproduces the data README's values, e.g. +9.3°, −2.4°,
//!   −11.1° for the training punches, to 0.05°);
//! - the **peak wrist height** is $\max_t v_y(t)$ over the window (metres above the
//!   shoulder).
//!
//! **Punch windows** ([`punch_window`]) run from guard to guard: with the speed
//! $u_t = \lVert v_{t+1} - v_{t-1}\rVert / (2\Delta t)$ (central differences, $\Delta t = 1/120$ s),
//! its peak $u^* = \max u_t$ within `peak_search` frames of the peak frame and the threshold
//! $\tau = f\,u^*$ ($f = 0.15$), the window is the run of frames with $u_t \ge \tau$ before the
//! low-speed instant of full extension, joined to the run after it; each side is capped at
//! `max_half_width` frames (when the retraction flows into the next movement without a rest).
//!
//! # References
//! - CMU Graphics Lab Motion Capture Database, subject 13, trial 17,
//!   <http://mocap.cs.cmu.edu>. The data used in this project was obtained from
//!   mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217.
//! - S. Bitzer and S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   Humanoids 2009, §IV-B (three punches of different heights, resampled to 33 poses).

use super::DataError;
use super::amc::{Positions, read_amc};
use super::asf::read_asf;
use super::pose::{PoseLayout, RootOrientation};
use super::segment::FrameWindow;
use super::skeleton::{FkOptions, Skeleton};
use super::spline::resample;
use crate::sequences::Sequences;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The punching hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Hand {
    /// Left hand.
    L,
    /// Right hand.
    R,
}

impl Hand {
    /// Bone whose start is the shoulder.
    pub fn shoulder_bone(self) -> &'static str {
        match self {
            Hand::L => "lhumerus",
            Hand::R => "rhumerus",
        }
    }

    /// Bone whose end is the wrist point.
    pub fn wrist_bone(self) -> &'static str {
        match self {
            Hand::L => "lwrist",
            Hand::R => "rwrist",
        }
    }
}

/// `L`/`l`/`left` or `R`/`r`/`right`, as the command line's `--hand` and the Python
/// readers' `hand=` give it.
///
/// ```
/// use latent_dmp::data::punches::Hand;
/// assert_eq!("right".parse::<Hand>(), Ok(Hand::R));
/// assert_eq!("X".parse::<Hand>().unwrap_err(), "unknown hand 'X'; expected L or R");
/// ```
impl std::str::FromStr for Hand {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "L" | "l" | "left" => Ok(Hand::L),
            "R" | "r" | "right" => Ok(Hand::R),
            other => Err(format!("unknown hand '{other}'; expected L or R")),
        }
    }
}

/// One punch of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Punch {
    /// Label (`high`, `low`, `very low`, or a description).
    pub label: String,
    /// Punching hand.
    pub hand: Hand,
    /// AMC frame of full extension.
    pub peak: usize,
    /// Frames from guard to guard.
    pub window: FrameWindow,
    /// Elevation at full extension in degrees, if recorded.
    pub elevation_deg: Option<f64>,
}

/// A set of punches of one trial (`data/punches.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PunchSet {
    /// ASF file, relative to the JSON file's folder.
    pub asf: String,
    /// AMC file, relative to the JSON file's folder.
    pub amc: String,
    /// Frames per second of the AMC file.
    pub fps: f64,
    /// How the windows were obtained.
    pub notes: String,
    /// The training triple (high, low, very low), left jabs.
    pub training: Vec<Punch>,
    /// Other straight left jabs.
    pub left_jabs: Vec<Punch>,
    /// A right-cross triple (published windows).
    pub right_cross: Vec<Punch>,
    /// All straight right crosses, windows by [`punch_window`] (empty in files without
    /// them).
    #[serde(default)]
    pub right_crosses: Vec<Punch>,
}

/// Load a punch set from JSON.
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/punches.json");
/// let set = latent_dmp::data::load_punch_set(p)?;
/// assert_eq!(set.training[0].label, "high");
/// # Ok(()) }
/// ```
pub fn load_punch_set(path: impl AsRef<Path>) -> Result<PunchSet, DataError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| DataError::io(&file, e))?;
    let set: PunchSet = serde_json::from_str(&text).map_err(|e| DataError::Json {
        file: file.clone(),
        reason: e.to_string(),
    })?;
    for p in set
        .training
        .iter()
        .chain(&set.left_jabs)
        .chain(&set.right_cross)
        .chain(&set.right_crosses)
    {
        if p.window.end < p.window.start || p.peak < p.window.start || p.peak > p.window.end {
            return Err(DataError::Json {
                file,
                reason: format!(
                    "punch {:?}: peak {} outside window {}..={}",
                    p.label, p.peak, p.window.start, p.window.end
                ),
            });
        }
    }
    Ok(set)
}

/// Parameters of [`punch_window`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PunchWindowParams {
    /// Threshold as a fraction of the peak speed. Default 0.15.
    pub fraction: f64,
    /// Frames either side of the peak frame searched for the peak speed. Default 40.
    pub peak_search: usize,
    /// Largest number of frames on either side of the peak frame. Default 60.
    pub max_half_width: usize,
    /// Frames per second. Default 120.
    pub fps: f64,
}

impl Default for PunchWindowParams {
    fn default() -> Self {
        Self {
            fraction: 0.15,
            peak_search: 40,
            max_half_width: 60,
            fps: 120.0,
        }
    }
}

impl PunchWindowParams {
    fn check(&self) -> Result<(), DataError> {
        if !(self.fraction > 0.0 && self.fraction < 1.0 && self.fps > 0.0) {
            return Err(DataError::Invalid(format!(
                "punch window parameters: fraction {} must be in (0, 1), fps {} positive",
                self.fraction, self.fps
            )));
        }
        if self.peak_search == 0 || self.max_half_width == 0 {
            return Err(DataError::Invalid(
                "punch window parameters: peak_search and max_half_width must be ≥ 1".into(),
            ));
        }
        Ok(())
    }
}

/// Wrist-minus-shoulder vectors of all frames.
fn relative_wrist(
    skel: &Skeleton,
    pos: &Positions,
    hand: Hand,
) -> Result<Vec<nalgebra::Vector3<f64>>, DataError> {
    let s = skel.require_bone(hand.shoulder_bone())?;
    let w = skel.require_bone(hand.wrist_bone())?;
    if pos.n_bones != skel.bones.len() {
        return Err(DataError::Invalid(
            "positions do not belong to this skeleton".into(),
        ));
    }
    Ok((0..pos.n_frames())
        .map(|i| pos.end(i, w) - pos.start(i, s))
        .collect())
}

fn rows_of(pos: &Positions, w: FrameWindow) -> Result<std::ops::Range<usize>, DataError> {
    let last = pos.first_frame + pos.n_frames().saturating_sub(1);
    if w.start < pos.first_frame || w.end > last || w.end < w.start || pos.n_frames() == 0 {
        return Err(DataError::WindowOutOfRange {
            start: w.start,
            end: w.end,
            first: pos.first_frame,
            last,
        });
    }
    Ok(w.start - pos.first_frame..w.end + 1 - pos.first_frame)
}

/// The guard-to-guard window around the full-extension frame `peak` (see the module
/// documentation for the rule).
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// use latent_dmp::data::{read_asf, read_amc, FkOptions, punch_window};
/// use latent_dmp::data::punches::{Hand, PunchWindowParams};
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
/// let skel = read_asf(format!("{dir}13.asf"))?;
/// let pos = read_amc(format!("{dir}13_17.amc"), &skel)?
///     .window(3800, 4000)?
///     .positions(&skel, FkOptions::default())?;
/// let w = punch_window(&skel, &pos, Hand::L, 3923, PunchWindowParams::default())?;
/// assert!(w.start.abs_diff(3905) <= 2);
/// # Ok(()) }
/// ```
pub fn punch_window(
    skel: &Skeleton,
    pos: &Positions,
    hand: Hand,
    peak: usize,
    params: PunchWindowParams,
) -> Result<FrameWindow, DataError> {
    params.check()?;
    let v = relative_wrist(skel, pos, hand)?;
    let n = v.len();
    let r = rows_of(
        pos,
        FrameWindow {
            start: peak,
            end: peak,
        },
    )?
    .start;
    if n < 3 {
        return Err(DataError::Invalid(
            "a punch window needs at least 3 frames".into(),
        ));
    }
    let speed = |i: usize| -> f64 {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        (v[b] - v[a]).norm() / ((b - a) as f64 / params.fps)
    };
    let lo = r.saturating_sub(params.peak_search);
    let hi = (r + params.peak_search).min(n - 1);
    let peak_speed = (lo..=hi).map(speed).fold(0.0, f64::max);
    let tau = params.fraction * peak_speed;
    let min_row = r.saturating_sub(params.max_half_width);
    let max_row = (r + params.max_half_width).min(n - 1);
    // backwards: through the low-speed dip at full extension, then the run above tau
    let mut a = r;
    while a > min_row && speed(a) < tau {
        a -= 1;
    }
    while a > min_row && speed(a - 1) >= tau {
        a -= 1;
    }
    let mut b = r;
    while b < max_row && speed(b) < tau {
        b += 1;
    }
    while b < max_row && speed(b + 1) >= tau {
        b += 1;
    }
    FrameWindow::new(pos.first_frame + a, pos.first_frame + b)
}

/// Frame of full extension and the elevation (radians) of the shoulder-to-wrist line above
/// the horizontal there.
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// use latent_dmp::data::{read_asf, read_amc, FkOptions, FrameWindow};
/// use latent_dmp::data::{elevation_at_extension, peak_wrist_height, punches::Hand};
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
/// let skel = read_asf(format!("{dir}13.asf"))?;
/// let pos = read_amc(format!("{dir}13_17.amc"), &skel)?.positions(&skel, FkOptions::default())?;
/// let high = FrameWindow::new(2578, 2647)?;
/// let (frame, elev) = elevation_at_extension(&skel, &pos, Hand::L, high)?;
/// assert_eq!(frame, 2597);
/// assert!((elev.to_degrees() - 9.3).abs() < 0.06);
/// let (_, height) = peak_wrist_height(&skel, &pos, Hand::L, high)?;
/// assert!(height > 0.05); // metres above the shoulder
/// # Ok(()) }
/// ```
pub fn elevation_at_extension(
    skel: &Skeleton,
    pos: &Positions,
    hand: Hand,
    window: FrameWindow,
) -> Result<(usize, f64), DataError> {
    let v = relative_wrist(skel, pos, hand)?;
    let rows = rows_of(pos, window)?;
    let best = rows
        .max_by(|&i, &j| v[i].norm().total_cmp(&v[j].norm()))
        .expect("non-empty window");
    let u = v[best];
    let elev = u.y.atan2((u.x * u.x + u.z * u.z).sqrt());
    Ok((pos.first_frame + best, elev))
}

/// Frame and value of the highest wrist point relative to the shoulder (metres, Y up) in
/// the window.
pub fn peak_wrist_height(
    skel: &Skeleton,
    pos: &Positions,
    hand: Hand,
    window: FrameWindow,
) -> Result<(usize, f64), DataError> {
    let v = relative_wrist(skel, pos, hand)?;
    let rows = rows_of(pos, window)?;
    let best = rows
        .max_by(|&i, &j| v[i].y.total_cmp(&v[j].y))
        .expect("non-empty window");
    Ok((pos.first_frame + best, v[best].y))
}

/// The paper's training data: the three training punches of `repo_data_dir/punches.json`
/// (high, low, very low), every `every`-th frame, as pose vectors (default layout: root
/// yaw-pitch-roll) resampled to `frames` samples each when given. Constant entries are
/// marked (range < 1e-9).
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data");
/// let (seqs, layout, _skel) = latent_dmp::data::training_punches(dir, 2, Some(33))?;
/// assert_eq!(seqs.lengths(), &[33, 33, 33]);
/// assert_eq!(seqs.dim(), layout.dim());
/// # Ok(()) }
/// ```
pub fn training_punches(
    repo_data_dir: impl AsRef<Path>,
    every: usize,
    frames: Option<usize>,
) -> Result<(Sequences, PoseLayout, Skeleton), DataError> {
    training_punches_with(repo_data_dir, every, frames, RootOrientation::default())
}

/// [`training_punches`] with a choice of root orientation handling.
pub fn training_punches_with(
    repo_data_dir: impl AsRef<Path>,
    every: usize,
    frames: Option<usize>,
    root: RootOrientation,
) -> Result<(Sequences, PoseLayout, Skeleton), DataError> {
    let dir = repo_data_dir.as_ref();
    let set = load_punch_set(dir.join("punches.json"))?;
    let skel = read_asf(dir.join(&set.asf))?;
    let motion = read_amc(dir.join(&set.amc), &skel)?;
    let mut layout = PoseLayout::new(&skel, root)?;
    let mut seqs = Vec::with_capacity(set.training.len());
    for p in &set.training {
        let clip = motion
            .window(p.window.start, p.window.end)?
            .subsample(every)?;
        let y = layout.poses(&skel, &clip)?;
        seqs.push(match frames {
            Some(t) => resample(&y, t)?,
            None => y,
        });
    }
    let seqs = Sequences::new(&seqs)?;
    layout.mark_constant(seqs.y(), 1e-9)?;
    Ok((seqs, layout, skel))
}

/// Forward kinematics of a whole motion with the root translation kept (the geometry used by
/// the punch functions).
pub fn punch_positions(skel: &Skeleton, motion: &super::Motion) -> Result<Positions, DataError> {
    motion.positions(skel, FkOptions::default())
}
