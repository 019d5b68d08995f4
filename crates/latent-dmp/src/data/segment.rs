//! Segments of a trial: frame windows, subsampling and resampling to a common length.
//!
//! A [`FrameWindow`] `start..=end` selects AMC frames by their (1-based) frame numbers, both
//! ends included. [`Motion::subsample`] keeps every $K$-th frame starting with the first
//! (CMU captures at 120 Hz; $K = 2$ gives 60 Hz, close to the paper's rate). A window of
//! $L$ frames subsampled by $K$ has $\lceil L / K \rceil$ frames. Resampling to $T$ samples
//! uses the not-a-knot cubic spline of [`super::spline`] on the pose vectors, keeping the
//! first and last pose (the paper resamples 27 and 37 poses to 33).
//!
//! # References
//! - S. Bitzer and S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   Humanoids 2009, §IV-B.

use super::DataError;
use super::amc::Motion;
use serde::{Deserialize, Serialize};

/// A window of AMC frame numbers, both ends included.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct FrameWindow {
    /// First frame number.
    pub start: usize,
    /// Last frame number (included).
    pub end: usize,
}

impl FrameWindow {
    /// A window `start..=end`; errors if `end < start`.
    pub fn new(start: usize, end: usize) -> Result<Self, DataError> {
        if end < start {
            return Err(DataError::Invalid(format!(
                "frame window {start}..={end} is empty"
            )));
        }
        Ok(Self { start, end })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.end + 1 - self.start
    }

    /// Always false for a constructed window (kept for clippy's `len_without_is_empty`).
    pub fn is_empty(&self) -> bool {
        self.end < self.start
    }

    /// Number of frames after keeping every `every`-th: $\lceil L/K \rceil$.
    pub fn subsampled_len(&self, every: usize) -> usize {
        self.len().div_ceil(every.max(1))
    }
}

/// `START:END` (frame numbers, `START ≤ END`, spaces around either allowed), as the
/// command line's `--segment` and the Python readers' string segments give it.
///
/// ```
/// use latent_dmp::data::FrameWindow;
/// let w: FrameWindow = "2578: 2647".parse().unwrap();
/// assert_eq!((w.start, w.end), (2578, 2647));
/// let e = "50:20".parse::<FrameWindow>().unwrap_err();
/// assert_eq!(e, "invalid segment '50:20': expected START:END with frame numbers START ≤ END");
/// ```
impl std::str::FromStr for FrameWindow {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad =
            || format!("invalid segment '{s}': expected START:END with frame numbers START ≤ END");
        let (a, b) = s.split_once(':').ok_or_else(bad)?;
        let a: usize = a.trim().parse().map_err(|_| bad())?;
        let b: usize = b.trim().parse().map_err(|_| bad())?;
        FrameWindow::new(a, b).map_err(|_| bad())
    }
}

impl Motion {
    /// The frames `start..=end` (AMC frame numbers).
    ///
    /// ```
    /// # fn main() -> Result<(), latent_dmp::data::DataError> {
    /// use latent_dmp::data::{read_asf, read_amc};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
    /// let skel = read_asf(format!("{dir}13.asf"))?;
    /// let m = read_amc(format!("{dir}13_17.amc"), &skel)?;
    /// let w = m.window(348, 405)?.subsample(2)?;
    /// assert_eq!((w.first_frame, w.n_frames()), (348, 29));
    /// # Ok(()) }
    /// ```
    pub fn window(&self, start: usize, end: usize) -> Result<Motion, DataError> {
        let w = FrameWindow::new(start, end)?;
        let out_of_range = || DataError::WindowOutOfRange {
            start,
            end,
            first: self.first_frame,
            last: self.last_frame(),
        };
        let a = self.row_of(w.start).ok_or_else(out_of_range)?;
        let b = self.row_of(w.end).ok_or_else(out_of_range)?;
        let nc = self.n_channels;
        Ok(Motion {
            first_frame: start,
            unit: self.unit,
            n_channels: nc,
            values: self.values[a * nc..(b + 1) * nc].to_vec(),
            line_order: self.line_order.clone(),
        })
    }

    /// Keep every `every`-th frame, starting with the first. The result is renumbered
    /// consecutively from `first_frame` (AMC requires consecutive numbers).
    pub fn subsample(&self, every: usize) -> Result<Motion, DataError> {
        if every == 0 {
            return Err(DataError::Invalid("subsampling step must be ≥ 1".into()));
        }
        let nc = self.n_channels;
        let mut values = Vec::with_capacity(self.values.len() / every + nc);
        for i in (0..self.n_frames()).step_by(every) {
            values.extend_from_slice(self.frame(i));
        }
        Ok(Motion {
            first_frame: self.first_frame,
            unit: self.unit,
            n_channels: nc,
            values,
            line_order: self.line_order.clone(),
        })
    }
}
