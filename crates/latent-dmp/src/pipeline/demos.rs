//! Loading demonstrations: motion capture (ASF/AMC or BVH) segments, or joint-trajectory
//! files (CSV or NPY), as stacked pose sequences with their body and provenance.
//!
//! Motion capture: each segment `start:end` (file frame numbers, inclusive) is cut from the
//! recording, every `every`-th frame kept (default 2: 120 fps → 60 fps, close to the paper's
//! rate), turned into pose vectors ([`crate::data::pose`] for ASF/AMC; all rotation channels
//! in radians, unwrapped along the segment, for BVH) and, when `frames` is given, resampled
//! to that many poses with the not-a-knot spline ([`crate::data::resample`]; the paper
//! resamples its demonstrations to 33 poses). A segment's duration is $(n-1)/\text{fps}$ over its
//! recorded frames. Trajectory files are used as they are (one demonstration per file,
//! `fps` rows per second for the duration), resampled when `frames` is given.
//!
//! Loading *like* a fitted model (for evaluation) reuses the model's skeleton and pose
//! layout, so new demonstrations have the same pose vectors, and checks the dimensions.
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §IV-B (subsampling, spline resampling to equal lengths).

use super::body::bvh_rotation_channels;
use super::registration::Registration;
use super::{Body, LatentDmpModel, PipelineError, TaskFunction, TaskValue};
use crate::data::{
    AngleUnit, DataError, FrameWindow, PoseLayout, RootOrientation, read_amc, read_asf, read_bvh,
    read_trajectory, resample, unwrap_angle,
};
use crate::sequences::{SequenceError, Sequences};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Where demonstrations come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum DemoSource {
    /// Segments of an AMC recording with its ASF skeleton (`asf: None`: the skeleton of the
    /// model the demonstrations are loaded like). No segment: the whole recording.
    Amc {
        /// Skeleton file.
        asf: Option<PathBuf>,
        /// Motion file.
        amc: PathBuf,
        /// Frame windows (AMC frame numbers, inclusive).
        segments: Vec<FrameWindow>,
    },
    /// Segments of a BVH recording (frames numbered from 1). No segment: the whole file.
    Bvh {
        /// The file.
        bvh: PathBuf,
        /// Frame windows (1-based, inclusive).
        segments: Vec<FrameWindow>,
    },
    /// One joint trajectory per file (CSV with optional header, or NPY).
    Files(Vec<PathBuf>),
}

/// Options of [`load_demonstrations`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LoadOptions {
    /// Keep every `every`-th recorded frame of motion capture (default 2).
    pub every: usize,
    /// Resample every demonstration to this many poses (default `None`: keep lengths).
    pub frames: Option<usize>,
    /// Frames per second: of AMC recordings (default 120) and of trajectory files (default
    /// 60); BVH files carry their own frame time.
    pub fps: Option<f64>,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            every: 2,
            frames: None,
            fps: None,
        }
    }
}

impl LoadOptions {
    fn validate(&self) -> Result<(), PipelineError> {
        if self.every == 0 {
            return Err(PipelineError::invalid("every", self.every, "at least 1"));
        }
        if let Some(t) = self.frames
            && t < 4
        {
            return Err(PipelineError::invalid(
                "frames",
                t,
                "at least 4 poses per demonstration",
            ));
        }
        if let Some(f) = self.fps
            && !(f > 0.0 && f.is_finite())
        {
            return Err(PipelineError::invalid(
                "fps",
                f,
                "a positive number of frames per second",
            ));
        }
        Ok(())
    }
}

/// Provenance of one demonstration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoMeta {
    /// Label (file name and segment).
    pub label: String,
    /// File it came from.
    pub source: String,
    /// Segment of the file, if one was cut.
    pub segment: Option<FrameWindow>,
    /// Poses before resampling.
    pub recorded_frames: usize,
    /// Duration of the recorded movement, seconds.
    pub duration: f64,
}

/// Demonstrations ready for fitting: pose sequences and what a model needs to keep.
#[derive(Debug, Clone)]
pub struct Demonstrations {
    /// Stacked pose sequences.
    pub seqs: Sequences,
    /// The body the poses belong to.
    pub body: Body,
    /// Names of the pose channels.
    pub channel_names: Vec<String>,
    /// One entry per demonstration.
    pub demos: Vec<DemoMeta>,
    /// Task parameter of every demonstration given by the caller or computed by
    /// [`Demonstrations::with_task_function`] (`None`: measured by `task_function` in the
    /// fit). Used by [`LatentDmpModel::fit_demonstrations`] for the task regression and by
    /// [`evaluate`](super::evaluate()) for the task-parameter reproduction.
    pub task_values: Option<Vec<TaskValue>>,
    /// The task function `task_values` were computed with, or (without values) the one the
    /// fit measures the demonstrations with ([`ModelMeta::task_function`](super::ModelMeta::task_function));
    /// loaders set [`TaskFunction::default_for`] the body. `None` when values were given.
    pub task_function: Option<TaskFunction>,
    /// How the sequences were registered in time ([`Demonstrations::registered`]).
    pub registration: Registration,
}

impl Demonstrations {
    /// Demonstrations from joint trajectories in memory (each `T_s × D`, one row per pose),
    /// treated like trajectory files: `opts.fps` rows per second (default 60) for the
    /// duration, resampled to `opts.frames` poses when given; the body is `like`'s (or none)
    /// and the channels are named `q0, q1, …` unless `names` is given.
    ///
    /// # Errors
    /// No demonstration, fewer than 4 poses, unequal column counts, non-finite values (named
    /// by demonstration, row and column), a wrong number of names, invalid options.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::pipeline::{Demonstrations, LoadOptions};
    /// use nalgebra::DMatrix;
    /// let a = DMatrix::from_fn(20, 2, |i, j| (i * (j + 1)) as f64);
    /// let b = DMatrix::from_fn(25, 2, |i, j| (i + j) as f64);
    /// let opts = LoadOptions { frames: Some(10), ..LoadOptions::default() };
    /// let d = Demonstrations::from_arrays(vec![a, b], None, &opts, None).unwrap();
    /// assert_eq!(d.seqs.lengths(), &[10, 10]);
    /// assert_eq!(d.demos[1].recorded_frames, 25);
    /// ```
    pub fn from_arrays(
        arrays: Vec<DMatrix<f64>>,
        names: Option<Vec<String>>,
        opts: &LoadOptions,
        like: Option<&LatentDmpModel>,
    ) -> Result<Self, PipelineError> {
        opts.validate()?;
        if arrays.is_empty() {
            return Err(PipelineError::invalid(
                "demonstrations",
                "none",
                "at least one",
            ));
        }
        let fps = opts.fps.unwrap_or(60.0);
        let d = arrays[0].ncols();
        let mut seqs = Vec::with_capacity(arrays.len());
        let mut demos = Vec::with_capacity(arrays.len());
        for (index, y) in arrays.into_iter().enumerate() {
            if y.ncols() != d {
                return Err(SequenceError::DimensionMismatch {
                    index,
                    expected: d,
                    found: y.ncols(),
                }
                .into());
            }
            if let Some((row, col)) = crate::linalg::find_non_finite(&y) {
                return Err(SequenceError::NonFinite { index, row, col }.into());
            }
            let label = format!("demonstration {index}");
            check_length(&label, None, y.nrows())?;
            demos.push(DemoMeta {
                label,
                source: String::new(),
                segment: None,
                recorded_frames: y.nrows(),
                duration: (y.nrows() - 1) as f64 / fps,
            });
            seqs.push(finish(y, opts.frames)?);
        }
        let names = match names {
            Some(n) if n.len() != d => {
                return Err(PipelineError::Shape {
                    what: "channel names".into(),
                    expected: d,
                    found: n.len(),
                });
            }
            Some(n) => n,
            None => (0..d).map(|j| format!("q{j}")).collect(),
        };
        let seqs = Sequences::new(&seqs)?;
        if let Some(m) = like {
            check_model_dim(m, &seqs)?;
        }
        let body = like.map_or(Body::None, |m| m.body.clone());
        Ok(Self {
            seqs,
            task_function: TaskFunction::default_for(&body),
            body,
            channel_names: names,
            demos,
            task_values: None,
            registration: Registration::None,
        })
    }

    /// The same demonstrations resampled to `frames` poses each (not-a-knot spline, as
    /// [`LoadOptions::frames`]); sequences of that length are kept as they are.
    ///
    /// # Errors
    /// `frames < 4`, spline errors.
    pub fn resampled(mut self, frames: usize) -> Result<Self, PipelineError> {
        LoadOptions {
            frames: Some(frames),
            ..LoadOptions::default()
        }
        .validate()?;
        let seqs = (0..self.seqs.n_seq())
            .map(|s| finish(self.seqs.sequence(s), Some(frames)))
            .collect::<Result<Vec<_>, _>>()?;
        self.seqs = Sequences::new(&seqs)?;
        Ok(self)
    }

    /// The demonstrations at `indices`, in that order (repeats allowed), with their body,
    /// channel names, provenance and task values; registration is kept as it was done on
    /// the whole set.
    ///
    /// # Errors
    /// No index ([`PipelineError::Invalid`] `demonstrations`), an index past the last
    /// demonstration ([`PipelineError::Invalid`] `demonstration index`).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::pipeline::{Demonstrations, LoadOptions};
    /// use nalgebra::DMatrix;
    /// let demos = (0..3).map(|s| DMatrix::from_fn(10, 2, |i, j| (s + i * j) as f64)).collect();
    /// let d = Demonstrations::from_arrays(demos, None, &LoadOptions::default(), None).unwrap();
    /// let d = d.with_task_values(vec![0.0, 1.0, 2.0]).unwrap();
    /// let two = d.select(&[2, 0]).unwrap();
    /// assert_eq!(two.seqs.sequence(0), d.seqs.sequence(2));
    /// assert_eq!(two.demos[1].label, "demonstration 0");
    /// assert_eq!(two.task_values.unwrap()[0].scalar(), Some(2.0));
    /// assert!(d.select(&[3]).is_err());
    /// ```
    pub fn select(&self, indices: &[usize]) -> Result<Self, PipelineError> {
        let n = self.seqs.n_seq();
        if indices.is_empty() {
            return Err(PipelineError::invalid(
                "demonstrations",
                "none",
                "at least one",
            ));
        }
        if let Some(&i) = indices.iter().find(|&&i| i >= n) {
            return Err(PipelineError::invalid(
                "demonstration index",
                i,
                format!("less than {n} (the number of demonstrations)"),
            ));
        }
        let seqs: Vec<DMatrix<f64>> = indices.iter().map(|&i| self.seqs.sequence(i)).collect();
        Ok(Self {
            seqs: Sequences::new(&seqs)?,
            body: self.body.clone(),
            channel_names: self.channel_names.clone(),
            demos: indices.iter().map(|&i| self.demos[i].clone()).collect(),
            task_values: self
                .task_values
                .as_ref()
                .map(|v| indices.iter().map(|&i| v[i].clone()).collect()),
            task_function: self.task_function,
            registration: self.registration,
        })
    }

    /// Set the task parameter of every demonstration: one value each, a number
    /// (`f64`) or a vector (`Vec<f64>`) of one dimension for all.
    ///
    /// # Errors
    /// A wrong count, a non-finite or empty value, values of different dimensions.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::pipeline::{Demonstrations, LoadOptions};
    /// use nalgebra::DMatrix;
    /// let demos = (0..3).map(|s| DMatrix::from_fn(10, 2, |i, j| (s + i * j) as f64)).collect();
    /// let d = Demonstrations::from_arrays(demos, None, &LoadOptions::default(), None).unwrap();
    /// let d = d.with_task_values(vec![vec![0.0, 1.0], vec![1.0, 0.0], vec![1.0, 1.0]]).unwrap();
    /// assert_eq!(d.task_values.as_ref().unwrap()[2].as_slice(), &[1.0, 1.0]);
    /// ```
    pub fn with_task_values<V: Into<TaskValue>>(
        mut self,
        values: Vec<V>,
    ) -> Result<Self, PipelineError> {
        let values: Vec<TaskValue> = values.into_iter().map(Into::into).collect();
        check_task_values(&values, self.seqs.n_seq())?;
        self.task_values = Some(values);
        self.task_function = None;
        Ok(self)
    }
}

impl Demonstrations {
    /// The point of the body these demonstrations' task function is about (task-point
    /// paths, extension landmarks, judges): that of their task function, or without one of
    /// [`TaskFunction::default_for`] the body; `None` when the function is about no point
    /// or the body lacks it.
    pub fn task_point(&self) -> Option<super::BonePoint> {
        super::task::point_function(self.task_function, &self.body).and_then(TaskFunction::point)
    }

    /// Set the task parameter of every demonstration to the value of the task function `f`
    /// on it (for example the LWR 4+ flange position at the end of an arm movement).
    ///
    /// # Errors
    /// The task function's (a body without the function's point, poses of the wrong
    /// width). The function's parameters are its own.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::pipeline::{Demonstrations, LoadOptions, TaskFunction};
    /// use nalgebra::DMatrix;
    /// let demos = (0..2).map(|s| DMatrix::from_fn(10, 7, |i, j| 0.01 * (s + i + j) as f64)).collect();
    /// let d = Demonstrations::from_arrays(demos, None, &LoadOptions::default(), None).unwrap();
    /// let d = d.with_task_function(TaskFunction::LwrFinalFlange).unwrap();
    /// assert_eq!(d.task_values.as_ref().unwrap()[0].dim(), 3);
    /// ```
    pub fn with_task_function(self, f: TaskFunction) -> Result<Self, PipelineError> {
        let values = (0..self.seqs.n_seq())
            .map(|s| f.evaluate(&self.body, &self.seqs.sequence(s)))
            .collect::<Result<Vec<_>, _>>()?;
        let mut d = self.with_task_values(values)?;
        d.task_function = Some(f);
        Ok(d)
    }
}

impl Demonstrations {
    /// The demonstrations registered in time by `r` ([`super::registration`]): every
    /// sequence warped so that its landmark falls at the mean landmark; task values computed
    /// by a task function are computed again on the registered sequences, given ones are
    /// kept. [`Registration::None`] changes nothing.
    ///
    /// # Errors
    /// The landmark's ([`Registration::landmarks`]).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::pipeline::registration::Registration;
    /// use latent_dmp::pipeline::{Demonstrations, LoadOptions};
    /// use nalgebra::DMatrix;
    /// // two reaches whose fastest moment comes at 30 % and 60 % of the movement (frames 12, 24)
    /// let reach = |c: f64| DMatrix::from_fn(41, 2, |i, j| {
    ///     let u = i as f64 / 40.0;
    ///     (1.0 + j as f64) * (1.0 + ((u - c) / 0.1).tanh())
    /// });
    /// let raw = vec![reach(0.3), reach(0.6)];
    /// let d = Demonstrations::from_arrays(raw.clone(), None, &LoadOptions::default(), None).unwrap();
    /// let d = d.registered(Registration::PeakSpeed).unwrap();
    /// // both pass their fastest pose at the mean time, 45 % (frame 18)
    /// for (s, frame) in [(0, 12), (1, 24)] {
    ///     let e = (d.seqs.sequence(s).row(18) - raw[s].row(frame)).abs().max();
    ///     assert!(e < 1e-12);
    /// }
    /// ```
    pub fn registered(mut self, r: Registration) -> Result<Self, PipelineError> {
        let seqs: Vec<DMatrix<f64>> = (0..self.seqs.n_seq())
            .map(|s| self.seqs.sequence(s))
            .collect();
        let Some(landmarks) = r.landmarks(&self.body, self.task_point(), &seqs)? else {
            return Ok(self);
        };
        let (warped, _) = super::registration::register(&seqs, &landmarks)?;
        self.seqs = Sequences::new(&warped)?;
        if let (Some(f), Some(_)) = (self.task_function, &self.task_values) {
            self = self.with_task_function(f)?;
        }
        self.registration = r;
        Ok(self)
    }
}

/// One task value per demonstration, finite, all of one dimension.
pub(crate) fn check_task_values(values: &[TaskValue], n: usize) -> Result<(), PipelineError> {
    if values.len() != n {
        return Err(PipelineError::Shape {
            what: "task values (one per demonstration)".into(),
            expected: n,
            found: values.len(),
        });
    }
    let m = values.first().map_or(1, TaskValue::dim);
    for v in values {
        TaskValue::new(v.as_slice().to_vec())?;
        if v.dim() != m {
            return Err(PipelineError::Shape {
                what: "task value components (the first demonstration's)".into(),
                expected: m,
                found: v.dim(),
            });
        }
    }
    Ok(())
}

fn check_model_dim(m: &LatentDmpModel, seqs: &Sequences) -> Result<(), PipelineError> {
    let d = m.channel_names.len();
    if seqs.dim() != d {
        return Err(PipelineError::Shape {
            what: "pose dimension of the new demonstrations (the model's)".into(),
            expected: d,
            found: seqs.dim(),
        });
    }
    Ok(())
}

fn segment_error(file: &str, e: DataError) -> PipelineError {
    match e {
        DataError::WindowOutOfRange {
            start,
            end,
            first,
            last,
        } => PipelineError::Segment {
            file: file.to_string(),
            start,
            end,
            first,
            last,
        },
        other => other.into(),
    }
}

fn finish(y: DMatrix<f64>, frames: Option<usize>) -> Result<DMatrix<f64>, PipelineError> {
    match frames {
        Some(t) if t != y.nrows() => {
            // the resampled poses, the spline's coefficients and the fit that follows
            crate::limits::check_memory(
                8.0 * t as f64 * y.ncols().max(1) as f64,
                || format!("resampling a demonstration to {t} frames"),
                "; ask for fewer frames",
            )?;
            Ok(resample(&y, t)?)
        }
        _ => Ok(y),
    }
}

fn label(file: &str, seg: Option<FrameWindow>) -> String {
    let name = std::path::Path::new(file)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| file.to_string());
    match seg {
        Some(w) => format!("{name} {}:{}", w.start, w.end),
        None => name,
    }
}

/// Load demonstrations from `src` (see the [module docs](self)); with `like`, reuse that
/// model's skeleton and layout and check that the poses have its dimension.
///
/// # Errors
/// Missing or malformed files ([`DataError`], naming file and line), segments outside the
/// recording ([`PipelineError::Segment`]), too short demonstrations, dimension mismatches.
///
/// # Example
/// ```
/// use latent_dmp::data::FrameWindow;
/// use latent_dmp::pipeline::{load_demonstrations, DemoSource, LoadOptions};
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
/// let src = DemoSource::Amc {
///     asf: Some(format!("{dir}13.asf").into()),
///     amc: format!("{dir}13_17.amc").into(),
///     segments: vec![FrameWindow::new(2578, 2647).unwrap(), FrameWindow::new(348, 405).unwrap()],
/// };
/// let opts = LoadOptions { frames: Some(33), ..LoadOptions::default() };
/// let demos = load_demonstrations(&src, &opts, None).unwrap();
/// assert_eq!(demos.seqs.lengths(), &[33, 33]);
/// assert_eq!(demos.demos[1].recorded_frames, 29);
/// ```
pub fn load_demonstrations(
    src: &DemoSource,
    opts: &LoadOptions,
    like: Option<&LatentDmpModel>,
) -> Result<Demonstrations, PipelineError> {
    opts.validate()?;
    let loaded = match src {
        DemoSource::Amc { asf, amc, segments } => {
            let (skel, layout) = amc_skeleton(asf.as_deref(), like)?;
            amc_segments(skel, layout, amc, segments, opts)?
        }
        DemoSource::Bvh { bvh, segments } => bvh_segments(bvh, segments, opts)?,
        DemoSource::Files(files) => trajectory_files(files, opts, like)?,
    };
    let Loaded {
        seqs,
        demos,
        mut body,
        names,
    } = loaded;
    let seqs = Sequences::new(&seqs)?;
    if let Some(m) = like {
        check_model_dim(m, &seqs)?;
    }
    // channels that never move in these demonstrations stay at their value when poses are
    // written (a skeleton of their own, not one reused from `like`)
    if let Body::Asf { layout, .. } = &mut body
        && like.is_none()
    {
        layout.mark_constant(seqs.y(), 1e-9)?;
    }
    Ok(Demonstrations {
        seqs,
        task_function: TaskFunction::default_for(&body),
        body,
        channel_names: names,
        demos,
        task_values: None,
        registration: Registration::None,
    })
}

/// Demonstrations read from one source, before they are stacked.
struct Loaded {
    seqs: Vec<DMatrix<f64>>,
    demos: Vec<DemoMeta>,
    body: Body,
    names: Vec<String>,
}

/// The segments to cut: each window, or the whole recording (`None`) when none is given.
fn windows(segments: &[FrameWindow]) -> Vec<Option<FrameWindow>> {
    if segments.is_empty() {
        vec![None]
    } else {
        segments.iter().copied().map(Some).collect()
    }
}

/// The skeleton of an AMC recording and its pose layout: read from `asf` (with `like`'s
/// layout when `like` has a skeleton), or `like`'s own without a file.
fn amc_skeleton(
    asf: Option<&std::path::Path>,
    like: Option<&LatentDmpModel>,
) -> Result<(crate::data::Skeleton, PoseLayout), PipelineError> {
    match (asf, like.map(|m| &m.body)) {
        (Some(a), like_body) => {
            let skel = read_asf(a)?;
            let layout = match like_body {
                Some(Body::Asf { layout, .. }) => layout.clone(),
                _ => PoseLayout::new(&skel, RootOrientation::default())?,
            };
            Ok((skel, layout))
        }
        (
            None,
            Some(Body::Asf {
                skeleton, layout, ..
            }),
        ) => Ok((skeleton.clone(), layout.clone())),
        (None, _) => Err(PipelineError::invalid(
            "skeleton",
            "none",
            "an ASF file for the AMC recording",
        )),
    }
}

/// Segments of an AMC recording as pose vectors of `layout`.
fn amc_segments(
    skel: crate::data::Skeleton,
    layout: PoseLayout,
    amc: &std::path::Path,
    segments: &[FrameWindow],
    opts: &LoadOptions,
) -> Result<Loaded, PipelineError> {
    let file = amc.display().to_string();
    let motion = read_amc(amc, &skel)?;
    let fps = opts.fps.unwrap_or(120.0);
    let mut seqs = Vec::new();
    let mut demos = Vec::new();
    for w in windows(segments) {
        let clip = match w {
            Some(w) => motion
                .window(w.start, w.end)
                .map_err(|e| segment_error(&file, e))?,
            None => motion.clone(),
        };
        let n = clip.n_frames();
        let y = layout.poses(&skel, &clip.subsample(opts.every)?)?;
        check_length(&file, w, y.nrows())?;
        demos.push(DemoMeta {
            label: label(&file, w),
            source: file.clone(),
            segment: w,
            recorded_frames: y.nrows(),
            duration: (n.max(2) - 1) as f64 / fps,
        });
        seqs.push(finish(y, opts.frames)?);
    }
    let names = layout.names.clone();
    let base = vec![0.0; skel.n_channels()];
    Ok(Loaded {
        seqs,
        demos,
        body: Body::Asf {
            skeleton: skel,
            layout,
            unit: AngleUnit::Degrees,
            base,
        },
        names,
    })
}

/// Segments of a BVH recording: its rotation channels in radians, unwrapped along each
/// segment.
fn bvh_segments(
    bvh: &std::path::Path,
    segments: &[FrameWindow],
    opts: &LoadOptions,
) -> Result<Loaded, PipelineError> {
    let file = bvh.display().to_string();
    let rec = read_bvh(bvh)?;
    let (rot, names) = bvh_rotation_channels(&rec);
    let nf = rec.n_frames();
    if nf == 0 {
        return Err(DataError::Invalid(format!("{file}: no frames")).into());
    }
    let fps = 1.0 / rec.frame_time;
    let mut seqs = Vec::new();
    let mut demos = Vec::new();
    for w in windows(segments) {
        let (a, b) = match w {
            Some(w) if w.start >= 1 && w.end <= nf && w.start <= w.end => (w.start - 1, w.end - 1),
            Some(w) => {
                return Err(PipelineError::Segment {
                    file,
                    start: w.start,
                    end: w.end,
                    first: 1,
                    last: nf,
                });
            }
            None => (0, nf - 1),
        };
        let rows: Vec<usize> = (a..=b).step_by(opts.every).collect();
        let y = bvh_rotations(&rec, &rot, &rows);
        check_length(&file, w, y.nrows())?;
        demos.push(DemoMeta {
            label: label(&file, w),
            source: file.clone(),
            segment: w,
            recorded_frames: y.nrows(),
            duration: (b - a).max(1) as f64 / fps,
        });
        seqs.push(finish(y, opts.frames)?);
    }
    let base = rec.frame(0).to_vec();
    let mut hierarchy = rec;
    hierarchy.values.clear();
    Ok(Loaded {
        seqs,
        demos,
        body: Body::Bvh {
            hierarchy,
            rotation_channels: rot,
            base,
        },
        names,
    })
}

/// The rotation channels `rot` of the BVH frames `rows`, in radians, each unwrapped against
/// the row before.
fn bvh_rotations(rec: &crate::data::Bvh, rot: &[usize], rows: &[usize]) -> DMatrix<f64> {
    let mut y = DMatrix::zeros(rows.len(), rot.len());
    for (i, &r) in rows.iter().enumerate() {
        let f = rec.frame(r);
        for (k, &c) in rot.iter().enumerate() {
            let v = f[c].to_radians();
            y[(i, k)] = if i == 0 {
                v
            } else {
                unwrap_angle(v, y[(i - 1, k)])
            };
        }
    }
    y
}

/// One demonstration per trajectory file, all of one width; the body is `like`'s (or none).
fn trajectory_files(
    files: &[PathBuf],
    opts: &LoadOptions,
    like: Option<&LatentDmpModel>,
) -> Result<Loaded, PipelineError> {
    if files.is_empty() {
        return Err(PipelineError::invalid(
            "demonstrations",
            "none",
            "at least one file",
        ));
    }
    let fps = opts.fps.unwrap_or(60.0);
    let mut seqs = Vec::new();
    let mut demos = Vec::new();
    let mut names: Option<Vec<String>> = None;
    let mut dim = None;
    for f in files {
        let file = f.display().to_string();
        let t = read_trajectory(f)?;
        if let Some(d) = dim
            && t.data.ncols() != d
        {
            return Err(PipelineError::Shape {
                what: format!("{file}: columns (those of the first demonstration)"),
                expected: d,
                found: t.data.ncols(),
            });
        }
        dim = Some(t.data.ncols());
        if names.is_none() {
            names = t.names.clone();
        }
        check_length(&file, None, t.data.nrows())?;
        demos.push(DemoMeta {
            label: label(&file, None),
            source: file,
            segment: None,
            recorded_frames: t.data.nrows(),
            duration: (t.data.nrows() - 1) as f64 / fps,
        });
        seqs.push(finish(t.data, opts.frames)?);
    }
    let d = dim.unwrap_or(0);
    let names = names.unwrap_or_else(|| (0..d).map(|j| format!("q{j}")).collect());
    let body = match like {
        Some(m) => m.body.clone(),
        None => Body::None,
    };
    Ok(Loaded {
        seqs,
        demos,
        body,
        names,
    })
}

fn check_length(file: &str, w: Option<FrameWindow>, n: usize) -> Result<(), PipelineError> {
    if n < 4 {
        return Err(PipelineError::invalid(
            "demonstration length",
            format!("{n} poses ({})", label(file, w)),
            "at least 4 poses",
        ));
    }
    Ok(())
}

/// One joint-space pose from a file (CSV with an optional header row, or NPY: exactly one
/// row of `D` values), e.g. the start or goal of a generated movement. When the CSV has a
/// header, its names must be `channel_names` (the model's).
///
/// # Errors
/// The reader's (file, line and what was expected); not exactly one row; a width or header
/// other than the model's.
///
/// # Example
/// ```
/// let dir = std::env::temp_dir().join(format!("latent-dmp-doc-pose-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let f = dir.join("goal.csv");
/// std::fs::write(&f, "q0,q1\n0.5,-0.25\n").unwrap();
/// let names = vec!["q0".to_string(), "q1".to_string()];
/// assert_eq!(latent_dmp::pipeline::read_pose(&f, &names).unwrap(), vec![0.5, -0.25]);
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn read_pose(
    path: impl AsRef<std::path::Path>,
    channel_names: &[String],
) -> Result<Vec<f64>, PipelineError> {
    let path = path.as_ref();
    let t = crate::data::trajectory::read_trajectory(path)?;
    if t.data.nrows() != 1 {
        return Err(DataError::Invalid(format!(
            "{}: expected exactly one pose (one row of values), found {} rows",
            path.display(),
            t.data.nrows()
        ))
        .into());
    }
    if t.data.ncols() != channel_names.len() {
        return Err(PipelineError::Shape {
            what: format!(
                "{}: values in the pose (the model's channels)",
                path.display()
            ),
            expected: channel_names.len(),
            found: t.data.ncols(),
        });
    }
    if let Some(names) = &t.names
        && names.as_slice() != channel_names
    {
        let k = names
            .iter()
            .zip(channel_names)
            .position(|(a, b)| a != b)
            .unwrap_or(0);
        return Err(DataError::Invalid(format!(
            "{}: header column {} is '{}', expected the model's channel '{}'",
            path.display(),
            k + 1,
            names[k],
            channel_names[k]
        ))
        .into());
    }
    Ok(t.data.row(0).iter().copied().collect())
}
