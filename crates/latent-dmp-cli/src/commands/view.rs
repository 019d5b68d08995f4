//! `latent-dmp view`: a self-contained HTML page with the model's demonstrations, movements
//! generated at several λ, optional generated files, and the latent space.
//!
//! A model written by `improve` adds its improved movement (the clip named with the task and
//! the learning curve's first and last cost, as `generate --model` gives it) and the base
//! movement before the improvement (as `generate --base` gives it), both shown when the page
//! opens, and the learning curve of its provenance in the learning-curve panel. `--curve`
//! shows the curve of a file written by `improve --curve` instead (also for a model without
//! an improvement).
//!
//! Joint positions: ASF models show the skeleton (bone end points by forward kinematics, root
//! at the origin), BVH models their hierarchy; models of plain joint trajectories have no
//! kinematics and are drawn as the generic planar chain of
//! [`Body`] (a picture of the first channels, not a robot).
//! `--input` files: `.csv`/`.npy` pose trajectories, `.amc` (ASF models) and `.bvh` (BVH
//! models, or ASF models for BVH files converted from their motions: joints matched by
//! bone name).
//!
//! With `--obstacle`/`--scene` (as `generate`'s) the page also shows the obstacles, one
//! movement per λ coupled to them and the path of its task point. The obstacles are given
//! in the exported files' frame and drawn in the page's (skeleton models: shifted with the
//! root to the origin, as the skeleton is drawn); a model of 7 joint channels without a body
//! is then drawn as the KUKA LWR 4+ (base, shoulder, elbow, wrist, flange by its forward
//! kinematics; the robot's Z up drawn as the page's Y up).

use super::generate::load_model;
use super::{extension, parse_numbers, require_file};
use anyhow::{Context, Result, bail};
use clap::Args;
use latent_dmp::data::{Bvh, Skeleton, read_amc, read_bvh, read_trajectory};
use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
use latent_dmp::latent::LatentModel;
use latent_dmp::pipeline::adapt::generate_avoiding_with;
use latent_dmp::pipeline::coupling::Coupling;
use latent_dmp::pipeline::improve::preset::improved_generation;
use latent_dmp::pipeline::retime::AccelerationLimit;
use latent_dmp::pipeline::{Body, LatentDmpModel, Request, RequestParts, SpeedLimit};
use latent_dmp_cli::fsio;
use latent_dmp_cli::viewer::{
    Clip, CurveSample, LatentPlot, LatentTrack, LearningCurve, SceneKind, ViewerScene, render_html,
};
use nalgebra::DMatrix;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Options of `view`.
#[derive(Debug, Clone, Args)]
pub struct ViewArgs {
    /// Model file written by `fit`.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// Generated movement file(s) to show as well (.csv, .npy, .amc, .bvh); repeat.
    #[arg(long, value_name = "FILE")]
    pub input: Vec<PathBuf>,
    /// Interpolate between demonstrations I and J (default the first and the last).
    #[arg(long, num_args = 2, value_names = ["I", "J"])]
    pub between: Option<Vec<usize>>,
    /// λ values of the generated movements shown (comma list or repeated).
    #[arg(
        long = "at",
        value_name = "LAMBDA",
        default_value = "0,0.25,0.5,0.75,1"
    )]
    pub at: Vec<String>,
    /// Learning curve to show, a file written by `improve --curve` (default: the curve of the
    /// model's improvement, if it has one).
    #[arg(long, value_name = "FILE")]
    pub curve: Option<PathBuf>,
    /// Page to write.
    #[arg(long, value_name = "FILE", default_value = "view.html")]
    pub out: PathBuf,
    /// Obstacles to draw and avoid (as `generate`'s options).
    #[command(flatten)]
    pub coupling: super::coupled::CouplingArgs,
}

/// The LWR 4+ drawn for a coupled view: base, shoulder, elbow, wrist and flange of every
/// pose, the robot's Z up as the page's Y up.
fn lwr_frames(poses: &DMatrix<f64>) -> Vec<Vec<[f64; 3]>> {
    let lwr = Lwr4::new();
    (0..poses.nrows())
        .map(|i| {
            let q = JointVector::from_iterator(poses.row(i).iter().copied());
            let a = lwr.arm_points(&q);
            std::iter::once([0.0, 0.0, 0.0])
                .chain(
                    [a.shoulder, a.elbow, a.wrist, a.flange]
                        .iter()
                        .map(|p| lwr_to_view([p.x, p.y, p.z])),
                )
                .collect()
        })
        .collect()
}

/// The robot base frame (Z up) in the page's frame (Y up).
fn lwr_to_view(p: [f64; 3]) -> [f64; 3] {
    [p[0], p[2], -p[1]]
}

fn fps_of(n: usize, duration: f64) -> f64 {
    let f = (n.max(2) - 1) as f64 / duration;
    if f.is_finite() && f > 0.0 { f } else { 30.0 }
}

/// Poses of an input file for `model`.
fn input_poses(model: &LatentDmpModel, p: &Path) -> Result<InputFrames> {
    require_file(p)?;
    let d = model.data_dim();
    let poses = match (extension(p).as_str(), &model.body) {
        ("csv" | "npy", _) => read_trajectory(p)?.data,
        (
            "amc",
            Body::Asf {
                skeleton, layout, ..
            },
        ) => layout.poses(skeleton, &read_amc(p, skeleton)?)?,
        (
            "bvh",
            Body::Bvh {
                rotation_channels, ..
            },
        ) => {
            let b = read_bvh(p)?;
            DMatrix::from_fn(b.n_frames(), rotation_channels.len(), |i, k| {
                b.frame(i)[rotation_channels[k]].to_radians()
            })
        }
        ("bvh", Body::Asf { skeleton, .. }) => {
            return Ok(InputFrames::Positions(bvh_bone_ends(
                &read_bvh(p)?,
                skeleton,
                p,
            )?));
        }
        (ext, body) => bail!(
            "{}: cannot show a .{ext} file with a model whose body is {}",
            p.display(),
            body.kind()
        ),
    };
    if poses.ncols() != d {
        bail!(
            "{}: {} columns, the model's poses have {d}",
            p.display(),
            poses.ncols()
        );
    }
    Ok(InputFrames::Poses(poses))
}

enum InputFrames {
    Poses(DMatrix<f64>),
    Positions(Vec<Vec<[f64; 3]>>),
}

/// Bone end points of an ASF skeleton from a BVH file with one joint per bone (as written by
/// `generate --out x.bvh`): the end of bone `b` is its end site, else the start of a child.
fn bvh_bone_ends(bvh: &Bvh, skel: &Skeleton, p: &Path) -> Result<Vec<Vec<[f64; 3]>>> {
    let idx: Vec<usize> = skel
        .bones
        .iter()
        .map(|b| {
            bvh.joint_index(&b.name)
                .with_context(|| format!("{}: no joint named {}", p.display(), b.name))
        })
        .collect::<Result<_>>()?;
    (0..bvh.n_frames())
        .map(|i| {
            let (pos, ends) = bvh.forward(bvh.frame(i))?;
            let root = pos[idx[0]];
            Ok(skel
                .bones
                .iter()
                .enumerate()
                .map(|(b, bone)| {
                    let j = idx[b];
                    let e = ends[j]
                        .or_else(|| bone.children.first().map(|&c| pos[idx[c]]))
                        .unwrap_or(pos[j]);
                    [e.x - root.x, e.y, e.z - root.z]
                })
                .collect())
        })
        .collect()
}

/// A curve file of `improve --curve` (its other fields are not shown).
#[derive(Debug, Deserialize)]
struct CurveFile {
    #[serde(default)]
    task: String,
    #[serde(default)]
    cost: String,
    curve: Vec<CurveSample>,
}

/// The learning curve of a file written by `improve --curve`.
pub fn read_curve(path: &Path) -> Result<LearningCurve> {
    require_file(path)?;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let f: CurveFile = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: not a learning curve written by `improve --curve` (expected an object with \
             \"curve\": [{{\"update\", \"rollouts\", \"cost\", \"task_error\"}}, …])",
            path.display()
        )
    })?;
    let curve = LearningCurve {
        title: f.task,
        cost: f.cost,
        points: f.curve,
    };
    curve
        .validate()
        .with_context(|| format!("{}: bad learning curve", path.display()))?;
    Ok(curve)
}

/// The learning curve of a model's improvement.
fn model_curve(model: &LatentDmpModel) -> Option<LearningCurve> {
    let imp = model.improvement.as_ref()?;
    Some(LearningCurve {
        title: imp.task.clone(),
        cost: imp.cost.clone(),
        points: imp
            .curve
            .iter()
            .map(|c| CurveSample {
                update: c.update,
                rollouts: c.rollouts,
                cost: c.cost,
                task_error: c.task_error,
            })
            .collect(),
    })
}

/// The scene of a model (see the [module docs](self)).
pub fn scene(
    model: &LatentDmpModel,
    between: (usize, usize),
    lambdas: &[f64],
    inputs: &[PathBuf],
    coupling: Option<(&Coupling, (SpeedLimit, AccelerationLimit))>,
    curve: Option<&LearningCurve>,
) -> Result<ViewerScene> {
    let kind = match model.body {
        Body::None => SceneKind::Arm,
        _ => SceneKind::Skeleton,
    };
    let lwr = coupling.is_some() && matches!(model.body, Body::None) && model.data_dim() == 7;
    let joint_positions = |y: &DMatrix<f64>| -> Result<latent_dmp::pipeline::JointPositions> {
        if lwr {
            Ok(latent_dmp::pipeline::JointPositions {
                names: ["base", "shoulder", "elbow", "wrist", "flange"]
                    .map(String::from)
                    .to_vec(),
                edges: vec![(0, 1), (1, 2), (2, 3), (3, 4)],
                frames: lwr_frames(y),
            })
        } else {
            Ok(model.body.joint_positions(y)?)
        }
    };
    let first = joint_positions(&model.training.sequence(0))?;
    let mut scene = ViewerScene::new(
        format!(
            "{} latent DMP: {} demonstrations",
            model.latent.name(),
            model.demos.len()
        ),
        kind,
        first.edges.clone(),
    )
    .with_joint_names(first.names.clone());
    let labels = model.demos.iter().map(|d| d.meta.label.clone()).collect();
    let mut plot = LatentPlot::from_sequences(
        model.latent.latent_points(),
        model.training.lengths(),
        labels,
    );
    for (s, d) in model.demos.iter().enumerate() {
        let poses = model.training.sequence(s);
        let jp = joint_positions(&poses)?;
        scene = scene.with_clip(
            Clip::demonstration(
                d.meta.label.clone(),
                fps_of(poses.nrows(), d.meta.duration),
                jp.frames,
            )
            .with_latent_track(LatentTrack::Sequence(s)),
        );
    }
    let n = model.frames().unwrap_or(model.training.lengths()[0]);
    let (i, j) = between;
    for (k, &l) in lambdas.iter().enumerate() {
        let req = Request::interpolate(i, j, l).extrapolating();
        let g = model.generate(&req, n)?;
        let jp = joint_positions(&g.joints)?;
        let name = format!("λ = {l} ({i} → {j})");
        let track = plot.trajectories.len();
        plot = plot.with_trajectory(name.clone(), &g.latent);
        scene = scene.with_clip(
            Clip::generated(name.clone(), l, fps_of(n, g.duration), jp.frames)
                .with_latent_track(LatentTrack::Trajectory(track)),
        );
        let Some((c, (speed_limit, acceleration_limit))) = coupling else {
            continue;
        };
        let out = generate_avoiding_with(model, &req, c, n, speed_limit, acceleration_limit)?;
        let cg = &out.movement.generated;
        let cjp = joint_positions(&cg.joints)?;
        // the exported files' frame to the page's: the LWR's axes, or the skeleton's root
        // shift (the task point's position against its bone's drawn end at the first pose)
        let shift = match cjp.names.iter().position(|b| *b == out.summary.point) {
            Some(b) if !lwr => {
                let p = cjp.frames[0][b];
                [0, 1, 2].map(|r| out.movement.task_path[(0, r)] - p[r])
            }
            _ => [0.0; 3],
        };
        let to_view = |p: [f64; 3]| {
            if lwr {
                lwr_to_view(p)
            } else {
                [p[0] - shift[0], p[1] - shift[1], p[2] - shift[2]]
            }
        };
        if k == 0 {
            for o in &c.scene.obstacles {
                scene = scene.with_obstacle(to_view(o.centre), o.radius);
            }
        }
        let cname = format!("{name}, avoiding obstacles");
        let path = (0..out.movement.task_path.nrows())
            .map(|r| to_view([0, 1, 2].map(|a| out.movement.task_path[(r, a)])))
            .collect();
        let track = plot.trajectories.len();
        plot = plot.with_trajectory(cname.clone(), &cg.latent);
        scene = scene
            .with_path(format!("{cname}: {}", out.summary.point), path)
            .with_clip(
                Clip::generated(cname, l, fps_of(n, cg.duration), cjp.frames)
                    .with_latent_track(LatentTrack::Trajectory(track)),
            );
    }
    if let Some(imp) = model.improvement.as_ref() {
        // the improved movement of a model written by `improve` and its base movement, as
        // `generate` gives them without and with `--base`
        let name = format!(
            "improved: {} ({} updates, cost {:.3e} → {:.3e})",
            imp.task,
            imp.updates,
            imp.curve.first().map_or(f64::NAN, |c| c.cost),
            imp.final_cost()
        );
        let base_name = format!("base: {} before the improvement", imp.task);
        for (base, name) in [(false, name), (true, base_name)] {
            let (m, reqs, _) = improved_generation(model, &RequestParts::default(), base)?;
            let m = m.as_ref().unwrap_or(model);
            let req = reqs
                .first()
                .context("the improvement gives no movement to show")?;
            let g = m.generate(req, n).with_context(|| {
                format!(
                    "cannot generate the {} movement",
                    if base { "base" } else { "improved" }
                )
            })?;
            let jp = joint_positions(&g.joints)?;
            let track = plot.trajectories.len();
            plot = plot.with_trajectory(name.clone(), &g.latent);
            scene = scene.with_clip(
                Clip::new(name, Clip::GENERATED, fps_of(n, g.duration), jp.frames)
                    .with_latent_track(LatentTrack::Trajectory(track))
                    .featured(),
            );
        }
    }
    if let Some(c) = curve.cloned().or_else(|| model_curve(model)) {
        scene = scene.with_curve(c);
    }
    for p in inputs {
        let frames = match input_poses(model, p)? {
            InputFrames::Poses(y) => joint_positions(&y)?.frames,
            InputFrames::Positions(f) => f,
        };
        let fps = fps_of(n, model.demos[0].meta.duration);
        scene = scene.with_clip(Clip::new(
            p.file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            Clip::GENERATED,
            fps,
            frames,
        ));
    }
    let scene = scene.with_latent(plot).rounded(4);
    scene.validate()?;
    Ok(scene)
}

/// Run `view`; returns a summary line.
pub fn run(args: &ViewArgs) -> Result<String> {
    let lambdas = parse_numbers(&args.at, "λ")?;
    let mut model = load_model(&args.model)?;
    args.coupling.apply_formulation(&mut model)?;
    let coupling = args.coupling.coupling()?;
    let between = match &args.between {
        Some(v) => (v[0], v[1]),
        None => (0, model.demos.len() - 1),
    };
    let curve = args.curve.as_deref().map(read_curve).transpose()?;
    let scene = scene(
        &model,
        between,
        &lambdas,
        &args.input,
        coupling.as_ref().map(|c| (c, args.coupling.limits())),
        curve.as_ref(),
    )?;
    let html = render_html(&scene);
    fsio::write_atomic(&args.out, html.as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    Ok(format!(
        "wrote {} ({} clips{})",
        args.out.display(),
        scene.clips.len(),
        scene.curve.as_ref().map_or(String::new(), |c| format!(
            ", a learning curve of {} points",
            c.points.len()
        ))
    ))
}
