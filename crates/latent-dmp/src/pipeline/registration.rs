//! Landmark registration of movements in time.
//!
//! Movements of one kind differ in timing as well as in shape: a reaching movement gets
//! furthest out earlier in one recording than in another. Averaging them frame by frame then mixes
//! different phases, and the average is slower and shorter than any of them (the `mean_demo`
//! reference of [`super::baselines`] has realism ≈ 0.5–0.8). Landmark registration removes
//! the timing difference at one chosen event before averaging.
//!
//! # Maths
//! A movement $Y$ of $T$ frames is sampled at normalised times $u_t = t/(T-1)$ and read
//! between frames by linear interpolation, $Y(u)$. Its landmark $\ell \in (0, 1)$ is the
//! time of an event (e.g. full extension, the peak of the task point's distance from its
//! origin), located to sub-frame precision by the vertex of the parabola through the
//! largest sample of a per-frame signal $s_t$ and its two neighbours ([`peak_time`]):
//! $$\ell = \frac{t^\* + \tfrac12\,(s_{t^\*-1} - s_{t^\*+1})/(s_{t^\*-1} - 2 s_{t^\*} +
//! s_{t^\*+1})}{T-1}.$$
//! The registered movement on a target landmark $\ell^\*$ is $\tilde Y(u) = Y(w(u))$ with
//! the piecewise-linear warp $w(0) = 0$, $w(\ell^\*) = \ell$, $w(1) = 1$ ([`warp`]): start
//! and end stay, the landmark moves to $\ell^\*$, each phase is stretched uniformly.
//! [`register`] takes $\ell^\*$ as the mean landmark of a set, the structural mean of
//! Kneip & Gasser.
//!
//! Landmarks ([`Registration`]): **full extension**, the peak of the task point's distance
//! from its origin $\lVert v_t\rVert$ ([`extension_landmarks`], for a task function about a
//! point of the body, [`TaskFunction::point`](super::TaskFunction::point)), or **peak speed**, the peak of the joint-space speed $\lVert y_{t+1} -
//! y_{t-1}\rVert$ ([`peak_speed_landmarks`], for any joint trajectories). Either is kept at
//! least half a frame inside the movement, so that the warp is defined. The warp moves the
//! pose at the landmark to $\ell^\*$ exactly; a landmark defined by a speed can come out a
//! frame or two away, since stretching one phase and compressing the other changes the
//! speeds on either side.
//!
//! Written here: one landmark with linear warps is a dozen lines, and no crate of the
//! dependency list does functional-data registration.
//!
//! # References
//! * A. Kneip, T. Gasser, "Statistical tools to analyze data representing a sample of
//!   curves", Annals of Statistics 20(3), 1992 (landmark registration, structural mean).
//! * J. O. Ramsay, B. W. Silverman, *Functional Data Analysis*, 2nd ed., Springer 2005,
//!   ch. 7 (registration).
//!
//! # Example
//! ```
//! use latent_dmp::pipeline::registration::{peak_time, register};
//! use nalgebra::DMatrix;
//! // two bumps peaking at 30 % and 50 % of the movement, registered on their mean, 40 %
//! let bump = |c: f64| DMatrix::from_fn(41, 1, |t, _| (-((t as f64 / 40.0 - c) / 0.1).powi(2)).exp());
//! let (reg, target) = register(&[bump(0.3), bump(0.5)], &[0.3, 0.5]).unwrap();
//! assert!((target - 0.4).abs() < 1e-12);
//! for y in &reg {
//!     let s: Vec<f64> = y.column(0).iter().copied().collect();
//!     assert!((peak_time(&s).unwrap() - 0.4).abs() < 0.01);
//! }
//! ```

use super::{Body, BonePoint, PipelineError};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// How demonstrations are registered in time before a fit
/// ([`Demonstrations::registered`](super::Demonstrations::registered)).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Registration {
    /// Not registered (the paper's; the default).
    #[default]
    None,
    /// Landmark: full extension of the task point ([`extension_landmarks`]).
    Extension,
    /// Landmark: peak joint-space speed ([`peak_speed_landmarks`]).
    PeakSpeed,
}

impl Registration {
    /// Every registration, in the order of their names' listing.
    pub const ALL: [Registration; 3] = [
        Registration::None,
        Registration::Extension,
        Registration::PeakSpeed,
    ];

    /// Name as on the command line (`none`, `extension`, `peak-speed`).
    pub fn name(self) -> &'static str {
        match self {
            Registration::None => "none",
            Registration::Extension => "extension",
            Registration::PeakSpeed => "peak-speed",
        }
    }

    /// The landmark of every movement (`None` for [`Registration::None`]); `point` is the
    /// task point full extension is measured on.
    ///
    /// # Errors
    /// [`Registration::Extension`] without a task point or on a body without it; the
    /// errors of [`peak_time`].
    pub fn landmarks(
        self,
        body: &Body,
        point: Option<BonePoint>,
        seqs: &[DMatrix<f64>],
    ) -> Result<Option<Vec<f64>>, PipelineError> {
        match self {
            Registration::None => Ok(None),
            Registration::Extension => {
                let Some(point) = point.filter(|&p| body.has_point(p)) else {
                    return Err(PipelineError::invalid(
                        "registration",
                        "extension",
                        "a skeleton with the task function's point (ASF or BVH \
                         demonstrations); peak-speed registers joint trajectories",
                    ));
                };
                extension_landmarks(body, point, seqs).map(Some)
            }
            Registration::PeakSpeed => peak_speed_landmarks(seqs).map(Some),
        }
    }
}

impl std::str::FromStr for Registration {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|r| r.name()).collect();
                format!("unknown registration {s:?} (expected {})", names.join(", "))
            })
    }
}

fn inside(t: f64, frames: usize) -> f64 {
    let edge = 0.5 / (frames.max(2) - 1) as f64;
    t.clamp(edge, 1.0 - edge)
}

/// Landmark of full extension of each movement: the peak time of the distance of `point`
/// from its origin ([`peak_time`]), kept at least half a frame inside the movement.
///
/// # Errors
/// A body without the point, poses of the wrong width, fewer than 3 frames.
pub fn extension_landmarks(
    body: &Body,
    point: BonePoint,
    seqs: &[DMatrix<f64>],
) -> Result<Vec<f64>, PipelineError> {
    seqs.iter()
        .map(|y| {
            let v = body.point_path(y, point)?;
            let d: Vec<f64> = v.iter().map(|p| p.norm()).collect();
            Ok(inside(peak_time(&d)?, y.nrows()))
        })
        .collect()
}

/// Landmark of peak speed of each movement: the peak time of the central-difference
/// joint-space speed $\lVert y_{t+1} - y_{t-1}\rVert$ (one-sided at the ends), kept at least
/// half a frame inside the movement.
///
/// # Errors
/// Fewer than 3 frames, non-finite poses.
pub fn peak_speed_landmarks(seqs: &[DMatrix<f64>]) -> Result<Vec<f64>, PipelineError> {
    seqs.iter()
        .map(|y| {
            let t = y.nrows();
            let speed: Vec<f64> = (0..t)
                .map(|i| {
                    let (a, b) = (i.saturating_sub(1), (i + 1).min(t.saturating_sub(1)));
                    (y.row(b) - y.row(a)).norm() / (b - a).max(1) as f64
                })
                .collect();
            Ok(inside(peak_time(&speed)?, t))
        })
        .collect()
}

/// Normalised time in $[0, 1]$ of the largest value of the per-frame signal `s`, refined by
/// the vertex of the parabola through it and its neighbours (see the [module docs](self)).
///
/// # Errors
/// Fewer than 3 samples, or a non-finite sample.
pub fn peak_time(s: &[f64]) -> Result<f64, PipelineError> {
    if s.len() < 3 {
        return Err(PipelineError::invalid(
            "landmark signal",
            format!("{} samples", s.len()),
            "at least 3",
        ));
    }
    if let Some(i) = s.iter().position(|v| !v.is_finite()) {
        return Err(PipelineError::invalid(
            "landmark signal",
            format!("non-finite sample {i}"),
            "finite values",
        ));
    }
    let last = s.len() - 1;
    let mut k = 0;
    for (i, &v) in s.iter().enumerate() {
        if v > s[k] {
            k = i;
        }
    }
    let mut t = k as f64;
    if k > 0 && k < last {
        let (a, b, c) = (s[k - 1], s[k], s[k + 1]);
        let d = a - 2.0 * b + c;
        if d < 0.0 {
            t += 0.5 * (a - c) / d;
        }
    }
    Ok(t / last as f64)
}

fn check_inside(name: &'static str, v: f64) -> Result<(), PipelineError> {
    if v.is_finite() && v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        Err(PipelineError::invalid(
            name,
            v,
            "a normalised time strictly between 0 and 1",
        ))
    }
}

/// The movement `y` (`T × D`, one frame per row) with its landmark moved from `landmark`
/// to `target` by the piecewise-linear warp of the [module docs](self); `T` frames out.
///
/// # Errors
/// Fewer than 2 frames, or a landmark or target not strictly inside $(0, 1)$.
pub fn warp(y: &DMatrix<f64>, landmark: f64, target: f64) -> Result<DMatrix<f64>, PipelineError> {
    let t = y.nrows();
    if t < 2 {
        return Err(PipelineError::invalid(
            "movement",
            format!("{t} frames"),
            "at least 2 to warp",
        ));
    }
    check_inside("landmark", landmark)?;
    check_inside("target landmark", target)?;
    let last = (t - 1) as f64;
    Ok(DMatrix::from_fn(t, y.ncols(), |r, c| {
        let u = r as f64 / last;
        let w = if u <= target {
            u / target * landmark
        } else {
            landmark + (u - target) / (1.0 - target) * (1.0 - landmark)
        };
        let x = (w * last).clamp(0.0, last);
        let i = (x.floor() as usize).min(t - 2);
        let a = x - i as f64;
        (1.0 - a) * y[(i, c)] + a * y[(i + 1, c)]
    }))
}

/// Every movement warped so that its landmark lies at the mean landmark; returns the
/// registered movements and that mean.
///
/// # Errors
/// No movements, a count of landmarks other than of movements, or the errors of [`warp`].
pub fn register(
    ys: &[DMatrix<f64>],
    landmarks: &[f64],
) -> Result<(Vec<DMatrix<f64>>, f64), PipelineError> {
    if ys.is_empty() || ys.len() != landmarks.len() {
        return Err(PipelineError::invalid(
            "landmarks",
            format!("{} for {} movements", landmarks.len(), ys.len()),
            "one per movement, at least one movement",
        ));
    }
    let target = landmarks.iter().sum::<f64>() / landmarks.len() as f64;
    let out = ys
        .iter()
        .zip(landmarks)
        .map(|(y, &l)| warp(y, l, target))
        .collect::<Result<_, _>>()?;
    Ok((out, target))
}
