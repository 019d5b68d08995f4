//! Self-contained HTML viewer for movements: an animated 3-D skeleton (or robot arm) and the
//! latent space the movements were generated from.
//!
//! A [`ViewerScene`] holds the kinematic structure (joints and the bones between them), any
//! number of [`Clip`]s (joint positions over time, grouped into demonstrations, generated
//! movements and ground truth) and optionally a [`LatentPlot`] (the latent points of the
//! training sequences and latent trajectories of generated movements). [`render_html`] turns
//! a scene into one HTML page with inline CSS and JavaScript and the scene embedded as JSON:
//! it opens offline, loads nothing from the network and needs no server.
//!
//! # What the page shows
//!
//! Joint positions are in metres with the Y axis up. The 3-D view uses an orbiting pinhole
//! camera at distance `d` from the orbit target `c`, in direction
//! `(sin ψ cos φ, sin φ, cos ψ cos φ)` for yaw `ψ` and pitch `φ`. A point `p` with
//! `q = p − c` has camera coordinates (right, up, depth)
//!
//! ```text
//! x₁ = cos ψ q_x − sin ψ q_z,   z₁ = sin ψ q_x + cos ψ q_z,
//! u  = x₁,   v = cos φ q_y − sin φ z₁,   w = d − (sin φ q_y + cos φ z₁),
//! ```
//!
//! (right, up and the direction back to the camera form a right-handed frame, so the view is
//! not mirrored) and is drawn at pixel `(W/2 + f u / w, H/2 − f v / w)` with focal length
//! `f = ½ min(W, H) / tan(θ/2)` for a vertical field of view `θ = 50°`. Segments are
//! clipped against the near plane `w = 10⁻³ d`, drawn far to near, and their shadows are
//! drawn on the ground plane `y = min y` under a grid whose spacing is a 1-2-5 step of about
//! an eighth of the scene's extent.
//!
//! All clips share one clock `t` (seconds); clip `k` with `n_k` frames at `fps_k` shows frame
//! `min(⌊t · fps_k⌋, n_k − 1)`, and the clock loops over the longest visible clip. The λ
//! slider selects, among generated clips with an interpolation parameter, the one whose λ is
//! nearest the slider value. A clip linked to the latent plot (see [`LatentTrack`]) highlights
//! the latent point at the same phase `i/(n_k − 1)` of its latent sequence or trajectory.
//!
//! Featured clips ([`Clip::featured()`]: the improved movement of a model written by
//! `latent-dmp improve` and its base movement) are the ones visible when the page opens;
//! otherwise every clip without λ is, when there are at most 6 of them (else the first of
//! each group), and the λ slider shows one clip with λ.
//!
//! # Learning curve
//!
//! A scene with a [`LearningCurve`] (the search mean's cost and task error per update of
//! policy improvement) shows it in a panel: the cost `J_u` against the exploration rollouts
//! done `r_u`, and the task error `e_u` on its own axis, each scaled to its panel height as
//! `y = (log₁₀ v − log₁₀ v_min) / (log₁₀ v_max − log₁₀ v_min)` when all its values are
//! positive and span more than a factor of 10 (a logarithmic axis), else linearly between its
//! minimum and maximum. The axes are labelled with the first and last values.
//!
//! # Status
//!
//! After drawing the first frame the page sets `data-status="ok"` on `<body>` together with
//! counts of what it drew (`data-bones-drawn`, `data-latent-points`, `data-clips-visible`,
//! `data-obstacles-drawn`, and `data-curve-points` / `data-curve-errors`: the learning
//! curve's points with a finite cost / task error, 0 without a curve); any script error sets
//! `data-status="error"` and is listed in the `#errors` element.
//!
//! # Example
//!
//! ```
//! use latent_dmp_cli::viewer::{render_html, Clip, SceneKind, ViewerScene};
//!
//! let frames: Vec<Vec<[f64; 3]>> = (0..30)
//!     .map(|i| {
//!         let a = i as f64 / 29.0;
//!         vec![[0.0, 0.0, 0.0], [0.0, 0.3, 0.0], [0.3 * a.cos(), 0.3 + 0.3 * a.sin(), 0.0]]
//!     })
//!     .collect();
//! let scene = ViewerScene::new("two-link arm", SceneKind::Arm, vec![(0, 1), (1, 2)])
//!     .with_joint_names(vec!["base".into(), "elbow".into(), "hand".into()])
//!     .with_clip(Clip::demonstration("reach", 30.0, frames));
//! scene.validate()?;
//! let html = render_html(&scene);
//! assert!(html.starts_with("<!DOCTYPE html>"));
//! # Ok::<(), latent_dmp_cli::viewer::ViewerError>(())
//! ```
//!
//! # References
//!
//! - S. Bitzer and S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Proc.
//!   IEEE-RAS Int. Conf. on Humanoid Robots, 2009 (Figs. 6, 8 and 9 show the arm, the
//!   punching skeleton and the latent spaces this viewer animates).
//! - R. Hartley and A. Zisserman, "Multiple View Geometry in Computer Vision", 2nd ed.,
//!   Cambridge University Press, 2004, ch. 6 (the pinhole camera model).

mod example;

pub use example::{EXAMPLE_BONES, EXAMPLE_JOINTS, example_scene};

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Style sheet of the page, embedded verbatim.
pub const VIEWER_CSS: &str = include_str!("assets/viewer.css");

/// Script of the page, embedded verbatim.
pub const VIEWER_JS: &str = include_str!("assets/viewer.js");

/// Id of the `<script type="application/json">` element that carries the scene.
pub const SCENE_ELEMENT_ID: &str = "scene-data";

/// Errors found by [`ViewerScene::validate`] and [`frames_from_matrix`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ViewerError {
    /// A bone refers to a joint index that does not exist.
    #[error("bone {bone} ({from}, {to}) refers to a joint beyond the {joints} joints")]
    BoneOutOfRange {
        /// Index of the bone in [`ViewerScene::bones`].
        bone: usize,
        /// First joint of the bone.
        from: usize,
        /// Second joint of the bone.
        to: usize,
        /// Number of joints of the scene.
        joints: usize,
    },
    /// A frame does not have the scene's number of joints.
    #[error("clip {clip:?} frame {frame} has {found} joints, expected {expected}")]
    JointCount {
        /// Name of the clip.
        clip: String,
        /// Index of the frame in the clip.
        frame: usize,
        /// Number of joints expected.
        expected: usize,
        /// Number of joints found.
        found: usize,
    },
    /// A joint coordinate is NaN or infinite.
    #[error("clip {clip:?} frame {frame} joint {joint} has a non-finite coordinate {value}")]
    NonFinitePosition {
        /// Name of the clip.
        clip: String,
        /// Index of the frame in the clip.
        frame: usize,
        /// Index of the joint.
        joint: usize,
        /// The offending value.
        value: f64,
    },
    /// A clip has a frame rate that is not a positive finite number.
    #[error("clip {clip:?} has frame rate {fps}, expected a positive finite number")]
    FrameRate {
        /// Name of the clip.
        clip: String,
        /// The offending frame rate.
        fps: f64,
    },
    /// A clip has no frames.
    #[error("clip {clip:?} has no frames")]
    EmptyClip {
        /// Name of the clip.
        clip: String,
    },
    /// A clip's interpolation parameter is NaN or infinite.
    #[error("clip {clip:?} has a non-finite interpolation parameter {lambda}")]
    NonFiniteLambda {
        /// Name of the clip.
        clip: String,
        /// The offending value.
        lambda: f64,
    },
    /// A clip's group is not one of the three known groups.
    #[error("clip {clip:?} has group {group:?}, expected one of {expected:?}")]
    UnknownGroup {
        /// Name of the clip.
        clip: String,
        /// The group found.
        group: String,
        /// The accepted groups.
        expected: [&'static str; 3],
    },
    /// A clip links to a latent sequence or trajectory that does not exist.
    #[error("clip {clip:?} links to {track:?}, which the latent plot does not have")]
    LatentTrackOutOfRange {
        /// Name of the clip.
        clip: String,
        /// The link.
        track: LatentTrack,
    },
    /// The latent plot's `sequence` does not have one entry per point.
    #[error("latent plot has {points} points but {sequence} sequence indices")]
    LatentSequenceLength {
        /// Number of points.
        points: usize,
        /// Number of sequence indices.
        sequence: usize,
    },
    /// A latent point's sequence index has no label.
    #[error("latent point {point} belongs to sequence {sequence}, but only {labels} labels exist")]
    LatentLabelMissing {
        /// Index of the point.
        point: usize,
        /// Its sequence index.
        sequence: usize,
        /// Number of labels.
        labels: usize,
    },
    /// A latent point or trajectory point is NaN or infinite.
    #[error("latent {what} has a non-finite coordinate at index {index}")]
    NonFiniteLatent {
        /// `"points"` or the name of the trajectory.
        what: String,
        /// Index of the point.
        index: usize,
    },
    /// A learning curve has no points.
    #[error("the learning curve {title:?} has no points")]
    EmptyCurve {
        /// The curve's title.
        title: String,
    },
    /// A learning curve's cost or task error is NaN or infinite, or its rollouts decrease.
    #[error("learning curve point {index} has {what} {value}, expected {expected}")]
    CurvePoint {
        /// Index of the point.
        index: usize,
        /// `"cost"`, `"task error"` or `"rollouts"`.
        what: &'static str,
        /// The offending value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A matrix of flattened joint positions does not have a multiple of 3 columns.
    #[error("matrix has {columns} columns, expected 3 per joint (x, y, z)")]
    FlatColumns {
        /// Number of columns found.
        columns: usize,
    },
}

/// Which kind of body the scene shows; it only changes how the page draws it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SceneKind {
    /// A human skeleton: thin bones, small joints, a trail of joint 0 (the root).
    #[default]
    Skeleton,
    /// A serial robot arm: thick links, joint 0 drawn as the base, a trail of the last joint
    /// (the end effector).
    Arm,
}

/// Link from a clip to the latent plot, used to highlight the clip's current latent point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "index", rename_all = "snake_case")]
pub enum LatentTrack {
    /// The latent points whose [`LatentPlot::sequence`] equals this index, in order.
    Sequence(usize),
    /// The trajectory at this index of [`LatentPlot::trajectories`].
    Trajectory(usize),
}

/// One movement: joint positions over time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Clip {
    /// Name shown in the clip selector.
    pub name: String,
    /// [`Clip::DEMONSTRATION`], [`Clip::GENERATED`] or [`Clip::GROUND_TRUTH`]; selects the
    /// colour family and the section of the clip selector.
    pub group: String,
    /// Interpolation parameter λ of a generated clip; the page's λ slider picks among the
    /// clips that have one.
    pub lambda: Option<f64>,
    /// Frames per second.
    pub fps: f64,
    /// `frames[i][j]` is the position of joint `j` in frame `i`, in metres, Y up.
    pub frames: Vec<Vec<[f64; 3]>>,
    /// Optional link to the latent plot (default `None`: no highlight).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latent_track: Option<LatentTrack>,
    /// Shown when the page opens, in place of the default selection (see the
    /// [module docs](self)); default `false`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub featured: bool,
}

impl Clip {
    /// Group of recorded demonstrations.
    pub const DEMONSTRATION: &'static str = "demonstration";
    /// Group of movements generated by a model.
    pub const GENERATED: &'static str = "generated";
    /// Group of held-out recordings a generated movement is compared with.
    pub const GROUND_TRUTH: &'static str = "ground truth";
    /// The three groups, in the order the page lists them.
    pub const GROUPS: [&'static str; 3] =
        [Self::DEMONSTRATION, Self::GENERATED, Self::GROUND_TRUTH];

    /// A clip of any group, without λ and latent link.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::Clip;
    /// let clip = Clip::new("jab", Clip::GROUND_TRUTH, 60.0, vec![vec![[0.0, 1.0, 0.0]]]);
    /// assert_eq!(clip.group, "ground truth");
    /// ```
    pub fn new(
        name: impl Into<String>,
        group: impl Into<String>,
        fps: f64,
        frames: Vec<Vec<[f64; 3]>>,
    ) -> Self {
        Self {
            name: name.into(),
            group: group.into(),
            lambda: None,
            fps,
            frames,
            latent_track: None,
            featured: false,
        }
    }

    /// A recorded demonstration.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::Clip;
    /// let clip = Clip::demonstration("high punch", 60.0, vec![vec![[0.0, 1.0, 0.0]]]);
    /// assert_eq!(clip.group, Clip::DEMONSTRATION);
    /// ```
    pub fn demonstration(name: impl Into<String>, fps: f64, frames: Vec<Vec<[f64; 3]>>) -> Self {
        Self::new(name, Self::DEMONSTRATION, fps, frames)
    }

    /// A generated movement with interpolation parameter `lambda`.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::Clip;
    /// let clip = Clip::generated("λ = 0.5", 0.5, 60.0, vec![vec![[0.0, 1.0, 0.0]]]);
    /// assert_eq!(clip.lambda, Some(0.5));
    /// ```
    pub fn generated(
        name: impl Into<String>,
        lambda: f64,
        fps: f64,
        frames: Vec<Vec<[f64; 3]>>,
    ) -> Self {
        Self {
            lambda: Some(lambda),
            ..Self::new(name, Self::GENERATED, fps, frames)
        }
    }

    /// A held-out recording to compare generated movements with.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::Clip;
    /// let clip = Clip::ground_truth("low punch", 60.0, vec![vec![[0.0, 1.0, 0.0]]]);
    /// assert_eq!(clip.group, Clip::GROUND_TRUTH);
    /// ```
    pub fn ground_truth(name: impl Into<String>, fps: f64, frames: Vec<Vec<[f64; 3]>>) -> Self {
        Self::new(name, Self::GROUND_TRUTH, fps, frames)
    }

    /// The same clip linked to a latent sequence or trajectory.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{Clip, LatentTrack};
    /// let clip = Clip::demonstration("high", 60.0, vec![vec![[0.0; 3]]])
    ///     .with_latent_track(LatentTrack::Sequence(0));
    /// assert_eq!(clip.latent_track, Some(LatentTrack::Sequence(0)));
    /// ```
    pub fn with_latent_track(mut self, track: LatentTrack) -> Self {
        self.latent_track = Some(track);
        self
    }

    /// The same clip shown when the page opens.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::Clip;
    /// let clip = Clip::new("improved", Clip::GENERATED, 60.0, vec![vec![[0.0; 3]]]).featured();
    /// assert!(clip.featured);
    /// ```
    pub fn featured(mut self) -> Self {
        self.featured = true;
        self
    }

    /// Duration in seconds from the first to the last frame (`(n − 1) / fps`).
    ///
    /// ```
    /// use latent_dmp_cli::viewer::Clip;
    /// let clip = Clip::demonstration("a", 10.0, vec![vec![[0.0; 3]]; 11]);
    /// assert_eq!(clip.duration(), 1.0);
    /// ```
    pub fn duration(&self) -> f64 {
        self.frames.len().saturating_sub(1) as f64 / self.fps
    }
}

/// The 2-D latent space: the latent points of the training sequences and latent trajectories.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LatentPlot {
    /// Latent positions of all training samples (the first two latent dimensions).
    pub points: Vec<[f64; 2]>,
    /// `sequence[i]` is the index of the training sequence point `i` belongs to; points of one
    /// sequence are in time order.
    pub sequence: Vec<usize>,
    /// `labels[s]` names sequence `s` in the legend (may be empty: sequences are numbered).
    pub labels: Vec<String>,
    /// Named latent trajectories (e.g. of generated movements), drawn as polylines.
    pub trajectories: Vec<(String, Vec<[f64; 2]>)>,
}

impl LatentPlot {
    /// Latent plot of stacked sequences: `latent` has one row per sample (at least 2 columns,
    /// the first two are plotted) and `lengths[s]` consecutive rows belong to sequence `s`.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::LatentPlot;
    /// use nalgebra::DMatrix;
    /// let x = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 1.0, 0.0, 5.0, 5.0]);
    /// let plot = LatentPlot::from_sequences(&x, &[2, 1], vec!["a".into(), "b".into()]);
    /// assert_eq!(plot.sequence, vec![0, 0, 1]);
    /// assert_eq!(plot.points[2], [5.0, 5.0]);
    /// ```
    pub fn from_sequences(latent: &DMatrix<f64>, lengths: &[usize], labels: Vec<String>) -> Self {
        let second = |r: usize| {
            if latent.ncols() > 1 {
                latent[(r, 1)]
            } else {
                0.0
            }
        };
        let n = latent.nrows().min(lengths.iter().sum());
        let points = (0..n).map(|r| [latent[(r, 0)], second(r)]).collect();
        let sequence = lengths
            .iter()
            .enumerate()
            .flat_map(|(s, &len)| std::iter::repeat_n(s, len))
            .take(n)
            .collect();
        Self {
            points,
            sequence,
            labels,
            trajectories: Vec::new(),
        }
    }

    /// The same plot with one more named trajectory (rows of `latent`, first two columns).
    ///
    /// ```
    /// use latent_dmp_cli::viewer::LatentPlot;
    /// use nalgebra::DMatrix;
    /// let plot = LatentPlot::default()
    ///     .with_trajectory("λ = 0.5", &DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 1.0, 1.0]));
    /// assert_eq!(plot.trajectories[0].1, vec![[0.0, 0.0], [1.0, 1.0]]);
    /// ```
    pub fn with_trajectory(mut self, name: impl Into<String>, latent: &DMatrix<f64>) -> Self {
        let points = (0..latent.nrows())
            .map(|r| {
                let y = if latent.ncols() > 1 {
                    latent[(r, 1)]
                } else {
                    0.0
                };
                [latent[(r, 0)], y]
            })
            .collect();
        self.trajectories.push((name.into(), points));
        self
    }
}

/// One point of a [`LearningCurve`]: the search mean after `update` updates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CurveSample {
    /// Updates done.
    pub update: usize,
    /// Exploration rollouts done.
    pub rollouts: usize,
    /// Cost of the search mean.
    pub cost: f64,
    /// Task error of the search mean (e.g. metres), when the cost defines one.
    #[serde(default)]
    pub task_error: Option<f64>,
}

/// The learning curve of a policy improvement, drawn in the page's learning-curve panel
/// (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LearningCurve {
    /// Heading of the panel (e.g. the task).
    pub title: String,
    /// The cost's description, shown under the plot.
    pub cost: String,
    /// The points, in update order.
    pub points: Vec<CurveSample>,
}

impl LearningCurve {
    /// A curve from `(rollouts, cost, task error)` triples, numbered as updates 0, 1, ….
    ///
    /// ```
    /// use latent_dmp_cli::viewer::LearningCurve;
    /// let c = LearningCurve::new("via-point", "distance", &[(0, 1.0, Some(0.2)), (10, 0.5, None)]);
    /// assert_eq!((c.points[1].update, c.points[1].rollouts), (1, 10));
    /// ```
    pub fn new(
        title: impl Into<String>,
        cost: impl Into<String>,
        points: &[(usize, f64, Option<f64>)],
    ) -> Self {
        Self {
            title: title.into(),
            cost: cost.into(),
            points: points
                .iter()
                .enumerate()
                .map(|(update, &(rollouts, cost, task_error))| CurveSample {
                    update,
                    rollouts,
                    cost,
                    task_error,
                })
                .collect(),
        }
    }

    /// Checks that the curve has points, finite costs and task errors, and rollouts that
    /// never decrease.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{LearningCurve, ViewerError};
    /// let c = LearningCurve::new("t", "", &[(0, 1.0, None), (5, f64::NAN, None)]);
    /// assert!(matches!(c.validate(), Err(ViewerError::CurvePoint { index: 1, what: "cost", .. })));
    /// ```
    pub fn validate(&self) -> Result<(), ViewerError> {
        if self.points.is_empty() {
            return Err(ViewerError::EmptyCurve {
                title: self.title.clone(),
            });
        }
        let mut last = 0;
        for (index, p) in self.points.iter().enumerate() {
            let bad = |what, value, expected| ViewerError::CurvePoint {
                index,
                what,
                value,
                expected,
            };
            if !p.cost.is_finite() {
                return Err(bad("cost", p.cost, "a finite number"));
            }
            if let Some(e) = p.task_error.filter(|e| !e.is_finite()) {
                return Err(bad("task error", e, "a finite number or none"));
            }
            if p.rollouts < last {
                return Err(bad(
                    "rollouts",
                    p.rollouts as f64,
                    "at least the previous point's",
                ));
            }
            last = p.rollouts;
        }
        Ok(())
    }
}

/// Everything the page shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewerScene {
    /// Page title and heading.
    pub title: String,
    /// Skeleton or arm.
    pub kind: SceneKind,
    /// Bones as pairs of joint indices.
    pub bones: Vec<(usize, usize)>,
    /// Joint names (may be empty; if not, every frame has exactly this many joints).
    pub joint_names: Vec<String>,
    /// The movements.
    pub clips: Vec<Clip>,
    /// The latent space, if any.
    pub latent: Option<LatentPlot>,
    /// Sphere obstacles drawn in the 3-D view (centre in the scene's frame, radius; metres).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<([f64; 3], f64)>,
    /// Named paths of a point (e.g. the task point of a movement coupled to the obstacles),
    /// drawn as polylines in the 3-D view.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub paths: Vec<(String, Vec<[f64; 3]>)>,
    /// The learning curve of a policy improvement, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve: Option<LearningCurve>,
}

impl ViewerScene {
    /// A scene without joint names, clips and latent plot.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{SceneKind, ViewerScene};
    /// let scene = ViewerScene::new("arm", SceneKind::Arm, vec![(0, 1)]);
    /// assert!(scene.clips.is_empty());
    /// ```
    pub fn new(title: impl Into<String>, kind: SceneKind, bones: Vec<(usize, usize)>) -> Self {
        Self {
            title: title.into(),
            kind,
            bones,
            joint_names: Vec::new(),
            clips: Vec::new(),
            latent: None,
            obstacles: Vec::new(),
            paths: Vec::new(),
            curve: None,
        }
    }

    /// The same scene with a sphere obstacle (a point for radius 0).
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{SceneKind, ViewerScene};
    /// let scene = ViewerScene::new("arm", SceneKind::Arm, vec![])
    ///     .with_obstacle([0.3, 1.0, 0.2], 0.05)
    ///     .with_path("wrist", vec![[0.0; 3], [0.3, 1.0, 0.1]]);
    /// assert_eq!((scene.obstacles.len(), scene.paths.len()), (1, 1));
    /// ```
    pub fn with_obstacle(mut self, centre: [f64; 3], radius: f64) -> Self {
        self.obstacles.push((centre, radius));
        self
    }

    /// The same scene with a named path.
    pub fn with_path(mut self, name: impl Into<String>, points: Vec<[f64; 3]>) -> Self {
        self.paths.push((name.into(), points));
        self
    }

    /// The same scene with a learning curve.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{LearningCurve, SceneKind, ViewerScene};
    /// let curve = LearningCurve::new("via-point", "distance", &[(0, 1.0, Some(0.1))]);
    /// let scene = ViewerScene::new("arm", SceneKind::Arm, vec![]).with_curve(curve);
    /// assert_eq!(scene.curve.unwrap().points.len(), 1);
    /// ```
    pub fn with_curve(mut self, curve: LearningCurve) -> Self {
        self.curve = Some(curve);
        self
    }

    /// The same scene with joint names.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{SceneKind, ViewerScene};
    /// let scene = ViewerScene::new("arm", SceneKind::Arm, vec![(0, 1)])
    ///     .with_joint_names(vec!["base".into(), "tip".into()]);
    /// assert_eq!(scene.joint_names.len(), 2);
    /// ```
    pub fn with_joint_names(mut self, names: Vec<String>) -> Self {
        self.joint_names = names;
        self
    }

    /// The same scene with one more clip.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{Clip, SceneKind, ViewerScene};
    /// let scene = ViewerScene::new("arm", SceneKind::Arm, vec![(0, 1)])
    ///     .with_clip(Clip::demonstration("a", 30.0, vec![vec![[0.0; 3], [1.0, 0.0, 0.0]]]));
    /// assert_eq!(scene.clips.len(), 1);
    /// ```
    pub fn with_clip(mut self, clip: Clip) -> Self {
        self.clips.push(clip);
        self
    }

    /// The same scene with a latent plot.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{LatentPlot, SceneKind, ViewerScene};
    /// let scene = ViewerScene::new("arm", SceneKind::Arm, vec![(0, 1)])
    ///     .with_latent(LatentPlot::default());
    /// assert!(scene.latent.is_some());
    /// ```
    pub fn with_latent(mut self, latent: LatentPlot) -> Self {
        self.latent = Some(latent);
        self
    }

    /// The same scene with joint positions, λ values and latent coordinates rounded to
    /// `decimals` decimal places (e.g. 4: 0.1 mm for positions in metres), which shortens the
    /// embedded JSON roughly threefold. Frame rates and the learning curve are kept exactly;
    /// non-finite values stay non-finite.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{Clip, SceneKind, ViewerScene};
    /// let scene = ViewerScene::new("arm", SceneKind::Arm, vec![])
    ///     .with_clip(Clip::demonstration("a", 30.0, vec![vec![[0.123456, 1.0, -2.0 / 3.0]]]))
    ///     .rounded(4);
    /// assert_eq!(scene.clips[0].frames[0][0], [0.1235, 1.0, -0.6667]);
    /// ```
    pub fn rounded(mut self, decimals: i32) -> Self {
        let scale = 10f64.powi(decimals);
        let round = |v: &mut f64| {
            if v.is_finite() {
                let r = (*v * scale).round() / scale;
                if r.is_finite() {
                    *v = r;
                }
            }
        };
        for (c, r) in &mut self.obstacles {
            c.iter_mut().for_each(round);
            round(r);
        }
        for (_, path) in &mut self.paths {
            path.iter_mut().flatten().for_each(round);
        }
        for clip in &mut self.clips {
            clip.lambda.iter_mut().for_each(round);
            clip.frames.iter_mut().flatten().flatten().for_each(round);
        }
        if let Some(latent) = &mut self.latent {
            latent.points.iter_mut().flatten().for_each(round);
            for (_, trajectory) in &mut latent.trajectories {
                trajectory.iter_mut().flatten().for_each(round);
            }
        }
        self
    }

    /// Number of joints: the number of joint names, or else the joint count of the first
    /// frame of the first clip that has one, or else 0.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{Clip, SceneKind, ViewerScene};
    /// let scene = ViewerScene::new("arm", SceneKind::Arm, vec![(0, 1)])
    ///     .with_clip(Clip::demonstration("a", 30.0, vec![vec![[0.0; 3], [1.0, 0.0, 0.0]]]));
    /// assert_eq!(scene.joint_count(), 2);
    /// ```
    pub fn joint_count(&self) -> usize {
        if !self.joint_names.is_empty() {
            return self.joint_names.len();
        }
        self.clips
            .iter()
            .find_map(|c| c.frames.first())
            .map_or(0, Vec::len)
    }

    /// Checks that the scene is consistent: bones within the joints, every frame with the
    /// same number of joints and finite positions, positive finite frame rates, non-empty
    /// clips in a known group, finite λ, latent plot with one sequence index per point and a
    /// label per sequence (if labels are given), finite latent coordinates, latent links
    /// that exist, and a valid learning curve ([`LearningCurve::validate`]). [`render_html`] renders any scene (the page skips what it cannot draw);
    /// call this first to report bad data instead.
    ///
    /// ```
    /// use latent_dmp_cli::viewer::{Clip, SceneKind, ViewerError, ViewerScene};
    /// let scene = ViewerScene::new("arm", SceneKind::Arm, vec![(0, 2)])
    ///     .with_clip(Clip::demonstration("a", 30.0, vec![vec![[0.0; 3], [1.0, 0.0, 0.0]]]));
    /// assert!(matches!(scene.validate(), Err(ViewerError::BoneOutOfRange { bone: 0, .. })));
    /// ```
    pub fn validate(&self) -> Result<(), ViewerError> {
        let joints = self.joint_count();
        for (bone, &(from, to)) in self.bones.iter().enumerate() {
            if from >= joints || to >= joints {
                return Err(ViewerError::BoneOutOfRange {
                    bone,
                    from,
                    to,
                    joints,
                });
            }
        }
        for clip in &self.clips {
            validate_clip(clip, joints, self.latent.as_ref())?;
        }
        if let Some(latent) = &self.latent {
            validate_latent(latent)?;
        }
        if let Some(curve) = &self.curve {
            curve.validate()?;
        }
        Ok(())
    }
}

fn validate_clip(
    clip: &Clip,
    joints: usize,
    latent: Option<&LatentPlot>,
) -> Result<(), ViewerError> {
    let name = || clip.name.clone();
    if !Clip::GROUPS.contains(&clip.group.as_str()) {
        return Err(ViewerError::UnknownGroup {
            clip: name(),
            group: clip.group.clone(),
            expected: Clip::GROUPS,
        });
    }
    if !(clip.fps.is_finite() && clip.fps > 0.0) {
        return Err(ViewerError::FrameRate {
            clip: name(),
            fps: clip.fps,
        });
    }
    if let Some(lambda) = clip.lambda.filter(|l| !l.is_finite()) {
        return Err(ViewerError::NonFiniteLambda {
            clip: name(),
            lambda,
        });
    }
    if clip.frames.is_empty() {
        return Err(ViewerError::EmptyClip { clip: name() });
    }
    for (frame, positions) in clip.frames.iter().enumerate() {
        if positions.len() != joints {
            return Err(ViewerError::JointCount {
                clip: name(),
                frame,
                expected: joints,
                found: positions.len(),
            });
        }
        for (joint, p) in positions.iter().enumerate() {
            if let Some(&value) = p.iter().find(|v| !v.is_finite()) {
                return Err(ViewerError::NonFinitePosition {
                    clip: name(),
                    frame,
                    joint,
                    value,
                });
            }
        }
    }
    if let Some(track) = clip.latent_track {
        let exists = latent.is_some_and(|l| match track {
            LatentTrack::Sequence(s) => l.sequence.contains(&s),
            LatentTrack::Trajectory(k) => k < l.trajectories.len(),
        });
        if !exists {
            return Err(ViewerError::LatentTrackOutOfRange {
                clip: name(),
                track,
            });
        }
    }
    Ok(())
}

fn validate_latent(latent: &LatentPlot) -> Result<(), ViewerError> {
    if latent.sequence.len() != latent.points.len() {
        return Err(ViewerError::LatentSequenceLength {
            points: latent.points.len(),
            sequence: latent.sequence.len(),
        });
    }
    if !latent.labels.is_empty()
        && let Some((point, &sequence)) = latent
            .sequence
            .iter()
            .enumerate()
            .find(|&(_, &s)| s >= latent.labels.len())
    {
        return Err(ViewerError::LatentLabelMissing {
            point,
            sequence,
            labels: latent.labels.len(),
        });
    }
    let finite = |p: &[f64; 2]| p.iter().all(|v| v.is_finite());
    if let Some(index) = latent.points.iter().position(|p| !finite(p)) {
        return Err(ViewerError::NonFiniteLatent {
            what: "points".into(),
            index,
        });
    }
    for (name, trajectory) in &latent.trajectories {
        if let Some(index) = trajectory.iter().position(|p| !finite(p)) {
            return Err(ViewerError::NonFiniteLatent {
                what: name.clone(),
                index,
            });
        }
    }
    Ok(())
}

/// Frames from a matrix with one row per frame holding the joints' positions flattened as
/// `x₁ y₁ z₁ x₂ y₂ z₂ …` (3 columns per joint).
///
/// ```
/// use latent_dmp_cli::viewer::frames_from_matrix;
/// use nalgebra::DMatrix;
/// let m = DMatrix::from_row_slice(1, 6, &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
/// assert_eq!(frames_from_matrix(&m)?, vec![vec![[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]]]);
/// # Ok::<(), latent_dmp_cli::viewer::ViewerError>(())
/// ```
pub fn frames_from_matrix(positions: &DMatrix<f64>) -> Result<Vec<Vec<[f64; 3]>>, ViewerError> {
    if !positions.ncols().is_multiple_of(3) {
        return Err(ViewerError::FlatColumns {
            columns: positions.ncols(),
        });
    }
    let joints = positions.ncols() / 3;
    Ok((0..positions.nrows())
        .map(|r| {
            (0..joints)
                .map(|j| {
                    [
                        positions[(r, 3 * j)],
                        positions[(r, 3 * j + 1)],
                        positions[(r, 3 * j + 2)],
                    ]
                })
                .collect()
        })
        .collect())
}

/// The page for `scene`: one self-contained HTML document (inline CSS and JavaScript, the
/// scene as JSON in a `<script type="application/json" id="scene-data">` element, a
/// Content-Security-Policy that forbids every network load).
///
/// The JSON is made safe to embed by writing `<`, `>`, `&`, U+2028 and U+2029 as `\uXXXX`
/// escapes (they can only occur inside JSON strings, so the JSON value is unchanged); the
/// title is HTML-escaped. Non-finite numbers become `null`, which the page skips.
///
/// ```
/// use latent_dmp_cli::viewer::{render_html, Clip, SceneKind, ViewerScene};
/// let scene = ViewerScene::new("a </script> title", SceneKind::Skeleton, vec![(0, 1)])
///     .with_clip(Clip::demonstration("walk", 30.0, vec![vec![[0.0; 3], [0.0, 1.0, 0.0]]]));
/// let html = render_html(&scene);
/// assert!(html.contains("a &lt;/script&gt; title"));
/// assert_eq!(html.matches("</script>").count(), 2);
/// ```
pub fn render_html(scene: &ViewerScene) -> String {
    // Serialising these plain data types cannot fail (no maps, no custom serialisers); the
    // fallback keeps the function total and lets the page report the missing scene.
    let json = serde_json::to_string(scene).unwrap_or_else(|_| "null".to_owned());
    let title = crate::report::html::escape(&scene.title);
    let mut html = String::with_capacity(json.len() + VIEWER_JS.len() + VIEWER_CSS.len() + 4096);
    html.push_str(concat!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n",
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; ",
        "script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:\">\n",
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n",
    ));
    html.push_str(&format!("<title>{title}</title>\n<style>\n"));
    html.push_str(VIEWER_CSS);
    html.push_str("</style>\n</head>\n");
    html.push_str(&BODY.replace("{title}", &title));
    html.push_str(&format!(
        "<script type=\"application/json\" id=\"{SCENE_ELEMENT_ID}\">"
    ));
    html.push_str(&escape_json_for_script(&json));
    html.push_str("</script>\n<script>\n");
    html.push_str(VIEWER_JS);
    html.push_str("</script>\n</body>\n</html>\n");
    html
}

/// Markup of the page body before the scripts; `{title}` is replaced by the escaped title.
const BODY: &str = r#"<body data-status="loading">
<header>
  <h1>{title}</h1>
  <span id="status" class="status">loading…</span>
</header>
<main>
  <section class="stage">
    <canvas id="view3d" aria-label="3-D view of the movements"></canvas>
    <div class="controls">
      <button id="play" type="button" title="Play or pause (space)">Pause</button>
      <input id="scrubber" type="range" min="0" max="1000" step="1" value="0" aria-label="Time">
      <span id="time-label" class="time-label"></span>
    </div>
  </section>
  <aside class="panel">
    <section>
      <h2>Movements</h2>
      <div id="clip-list"></div>
    </section>
    <section id="lambda-panel" hidden>
      <h2>Interpolation λ</h2>
      <input id="lambda" type="range" min="0" max="1" step="any" value="0" aria-label="λ">
      <output id="lambda-value" for="lambda"></output>
    </section>
    <section id="curve-panel" hidden>
      <h2 id="curve-title">Learning curve</h2>
      <canvas id="curve" aria-label="Learning curve"></canvas>
      <div id="curve-legend" class="legend"></div>
      <div id="curve-cost" class="curve-cost"></div>
    </section>
    <section id="latent-panel" hidden>
      <h2>Latent space</h2>
      <canvas id="latent" aria-label="Latent space"></canvas>
      <div id="latent-legend" class="legend"></div>
    </section>
    <section class="help">Drag to orbit · wheel to zoom · double-click to reset · space to play or pause</section>
    <ul id="errors" class="errors"></ul>
  </aside>
</main>
"#;

/// Rewrites characters that could end or confuse a `<script>` element as JSON `\uXXXX`
/// escapes. In serialised JSON they occur only inside strings, where the escape denotes the
/// same character.
fn escape_json_for_script(json: &str) -> String {
    let mut out = String::with_capacity(json.len());
    for c in json.chars() {
        match c {
            '<' => out.push_str("\\u003c"),
            '>' => out.push_str("\\u003e"),
            '&' => out.push_str("\\u0026"),
            '\u{2028}' => out.push_str("\\u2028"),
            '\u{2029}' => out.push_str("\\u2029"),
            _ => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaped_json_parses_to_the_same_value() {
        let text = "a</script><!-- & \u{2028} \"q\" \\ é";
        let json = serde_json::to_string(&text).unwrap();
        let escaped = escape_json_for_script(&json);
        assert!(!escaped.contains('<') && !escaped.contains('>') && !escaped.contains('&'));
        let back: String = serde_json::from_str(&escaped).unwrap();
        assert_eq!(back, text);
    }

    #[test]
    fn html_escape_covers_markup_characters() {
        assert_eq!(
            crate::report::html::escape(r#"<a href="x">'&'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;"
        );
    }

    #[test]
    fn assets_cannot_end_their_elements_or_load_resources() {
        assert!(!VIEWER_JS.to_ascii_lowercase().contains("</script"));
        assert!(!VIEWER_CSS.to_ascii_lowercase().contains("</style"));
        for asset in [VIEWER_JS, VIEWER_CSS, BODY] {
            assert!(!asset.contains("http://") && !asset.contains("https://"));
            assert!(!asset.contains("url("));
        }
    }
}
