//! `latent-dmp view`: a self-contained HTML page with the model's demonstrations, movements
//! generated at several λ, the improved movement of a model written by `improve` (its
//! clip named with the task and the learning curve's first and last cost), optional
//! generated files, and the latent space.
//!
//! Joint positions: ASF models show the skeleton (bone end points by forward kinematics, root
//! at the origin), BVH models their hierarchy; models of plain joint trajectories have no
//! kinematics and are drawn as the generic planar chain of
//! [`Body`] (a picture of the first channels, not a robot).
//! `--input` files: `.csv`/`.npy` pose trajectories, `.amc` (ASF models) and `.bvh` (BVH
//! models, or ASF models for BVH files converted from their motions: joints matched by
//! bone name).

use super::generate::load_model;
use super::{extension, parse_numbers, require_file};
use anyhow::{Context, Result, bail};
use clap::Args;
use latent_dmp::data::{Bvh, Skeleton, read_amc, read_bvh, read_trajectory};
use latent_dmp::latent::LatentModel;
use latent_dmp::pipeline::{Body, LatentDmpModel, Request};
use latent_dmp_cli::fsio;
use latent_dmp_cli::viewer::{Clip, LatentPlot, LatentTrack, SceneKind, ViewerScene, render_html};
use nalgebra::DMatrix;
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
    /// Page to write.
    #[arg(long, value_name = "FILE", default_value = "view.html")]
    pub out: PathBuf,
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

/// The scene of a model (see the [module docs](self)).
pub fn scene(
    model: &LatentDmpModel,
    between: (usize, usize),
    lambdas: &[f64],
    inputs: &[PathBuf],
) -> Result<ViewerScene> {
    let kind = match model.body {
        Body::None => SceneKind::Arm,
        _ => SceneKind::Skeleton,
    };
    let first = model.body.joint_positions(&model.training.sequence(0))?;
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
        let jp = model.body.joint_positions(&poses)?;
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
        let g = model.generate(&Request::interpolate(i, j, l).extrapolating(), n)?;
        let jp = model.body.joint_positions(&g.joints)?;
        let name = format!("λ = {l} ({i} → {j})");
        plot = plot.with_trajectory(name.clone(), &g.latent);
        scene = scene.with_clip(
            Clip::generated(name, l, fps_of(n, g.duration), jp.frames)
                .with_latent_track(LatentTrack::Trajectory(k)),
        );
    }
    if let (Some(req), Some(imp)) = (model.improved_request(), model.improvement.as_ref()) {
        // the improved movement of a model written by `improve`
        let g = model
            .generate(&req, n)
            .context("cannot generate the improved movement")?;
        let jp = model.body.joint_positions(&g.joints)?;
        let name = format!(
            "improved: {} ({} updates, cost {:.3e} → {:.3e})",
            imp.task,
            imp.updates,
            imp.curve.first().map_or(f64::NAN, |c| c.cost),
            imp.final_cost()
        );
        plot = plot.with_trajectory(name.clone(), &g.latent);
        scene = scene.with_clip(
            Clip::new(name, Clip::GENERATED, fps_of(n, g.duration), jp.frames)
                .with_latent_track(LatentTrack::Trajectory(lambdas.len())),
        );
    }
    for p in inputs {
        let frames = match input_poses(model, p)? {
            InputFrames::Poses(y) => model.body.joint_positions(&y)?.frames,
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
    let model = load_model(&args.model)?;
    let between = match &args.between {
        Some(v) => (v[0], v[1]),
        None => (0, model.demos.len() - 1),
    };
    let scene = scene(&model, between, &lambdas, &args.input)?;
    let html = render_html(&scene);
    fsio::write_atomic(&args.out, html.as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    Ok(format!(
        "wrote {} ({} clips)",
        args.out.display(),
        scene.clips.len()
    ))
}
