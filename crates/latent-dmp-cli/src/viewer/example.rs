//! A small synthetic scene: a 16-joint stick figure throwing left jabs at two heights, three
//! movements interpolated between them and a made-up latent space. It exercises every part
//! of the page (both groups of clips, the λ slider, latent sequences, trajectories and
//! links) without any model or data file.
//!
//! The jab of elevation `e` over phase `s ∈ [0, 1]` extends the arm with
//! `a(s) = sin²(π s)`: the wrist moves from its guard position to
//! `shoulder + 0.55 m · (0, sin e, cos e)` and back, the elbow to half that reach. The
//! interpolated movement with parameter `λ` is the jab of elevation `(1 − λ) e_high + λ e_low`;
//! its latent trajectory is the same blend of the two latent sequences.

use super::{Clip, LatentPlot, LatentTrack, SceneKind, ViewerScene};

/// Joint names of the example stick figure.
pub const EXAMPLE_JOINTS: [&str; 16] = [
    "pelvis",
    "chest",
    "neck",
    "head",
    "l_shoulder",
    "l_elbow",
    "l_wrist",
    "r_shoulder",
    "r_elbow",
    "r_wrist",
    "l_hip",
    "l_knee",
    "l_ankle",
    "r_hip",
    "r_knee",
    "r_ankle",
];

/// Bones of the example stick figure.
pub const EXAMPLE_BONES: [(usize, usize); 15] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (2, 4),
    (4, 5),
    (5, 6),
    (2, 7),
    (7, 8),
    (8, 9),
    (0, 10),
    (10, 11),
    (11, 12),
    (0, 13),
    (13, 14),
    (14, 15),
];

const FRAMES: usize = 40;
const FPS: f64 = 30.0;
const HIGH: f64 = 10.0;
const LOW: f64 = -12.0;
const LAMBDAS: [f64; 3] = [0.25, 0.5, 0.75];

/// The example scene: demonstrations "high jab" and "low jab" (linked to latent sequences 0
/// and 1), generated movements for λ = 0.25, 0.5, 0.75 (linked to latent trajectories 0, 1,
/// 2), 40 frames at 30 fps each.
///
/// ```
/// use latent_dmp_cli::viewer::{example_scene, render_html};
/// let scene = example_scene();
/// scene.validate()?;
/// assert_eq!(scene.clips.len(), 5);
/// assert!(render_html(&scene).contains("high jab"));
/// # Ok::<(), latent_dmp_cli::viewer::ViewerError>(())
/// ```
pub fn example_scene() -> ViewerScene {
    let mut scene = ViewerScene::new(
        "Stick figure: jabs at two heights",
        SceneKind::Skeleton,
        EXAMPLE_BONES.to_vec(),
    )
    .with_joint_names(EXAMPLE_JOINTS.iter().map(|s| (*s).to_owned()).collect());
    scene = scene
        .with_clip(
            Clip::demonstration("high jab", FPS, jab(HIGH))
                .with_latent_track(LatentTrack::Sequence(0)),
        )
        .with_clip(
            Clip::demonstration("low jab", FPS, jab(LOW))
                .with_latent_track(LatentTrack::Sequence(1)),
        );
    let mut latent = LatentPlot {
        points: Vec::new(),
        sequence: Vec::new(),
        labels: vec!["high jab".into(), "low jab".into()],
        trajectories: Vec::new(),
    };
    for (s, blend) in [0.0, 1.0].into_iter().enumerate() {
        latent.points.extend(latent_path(blend));
        latent.sequence.extend(std::iter::repeat_n(s, FRAMES));
    }
    for (k, &lambda) in LAMBDAS.iter().enumerate() {
        let elevation = (1.0 - lambda) * HIGH + lambda * LOW;
        let name = format!("interpolated λ = {lambda:.2}");
        latent
            .trajectories
            .push((name.clone(), latent_path(lambda)));
        scene = scene.with_clip(
            Clip::generated(name, lambda, FPS, jab(elevation))
                .with_latent_track(LatentTrack::Trajectory(k)),
        );
    }
    scene.with_latent(latent)
}

/// Frames of a left jab at `elevation_deg` degrees above horizontal.
fn jab(elevation_deg: f64) -> Vec<Vec<[f64; 3]>> {
    let e = elevation_deg.to_radians();
    let direction = [0.0, e.sin(), e.cos()];
    (0..FRAMES)
        .map(|i| {
            let s = i as f64 / (FRAMES - 1) as f64;
            let a = (std::f64::consts::PI * s).sin().powi(2);
            let sway = 0.03 * a;
            let pelvis = [0.0, 0.95, sway];
            let chest = [0.0, 1.3, 0.02 + sway];
            let neck = [0.0, 1.48, 0.03 + sway];
            let head = [0.0, 1.68, 0.05 + sway];
            let l_shoulder = [0.18, 1.45, 0.03 + 1.5 * sway];
            let r_shoulder = [-0.18, 1.45, 0.0];
            let reach = |length: f64| add(l_shoulder, scale(direction, length));
            let l_elbow = lerp([0.25, 1.2, 0.12], reach(0.28), a);
            let l_wrist = lerp([0.12, 1.42, 0.25], reach(0.55), a);
            let r_elbow = [-0.26, 1.2, 0.08];
            let r_wrist = [-0.12, 1.45, 0.2];
            let l_hip = [0.1, 0.92, sway];
            let r_hip = [-0.1, 0.92, sway];
            vec![
                pelvis,
                chest,
                neck,
                head,
                l_shoulder,
                l_elbow,
                l_wrist,
                r_shoulder,
                r_elbow,
                r_wrist,
                l_hip,
                [0.14, 0.5, 0.12],
                [0.15, 0.06, 0.1],
                r_hip,
                [-0.14, 0.5, -0.12],
                [-0.15, 0.06, -0.2],
            ]
        })
        .collect()
}

/// A loop in the latent plane whose height varies with `blend` ∈ [0, 1].
fn latent_path(blend: f64) -> Vec<[f64; 2]> {
    (0..FRAMES)
        .map(|i| {
            let s = i as f64 / (FRAMES - 1) as f64;
            let angle = std::f64::consts::PI * s;
            [
                -1.0 + 2.0 * s,
                (1.0 - 2.0 * blend) * angle.sin() + 0.2 * (2.0 * angle).sin(),
            ]
        })
        .collect()
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: [f64; 3], k: f64) -> [f64; 3] {
    [k * a[0], k * a[1], k * a[2]]
}

fn lerp(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    add(scale(a, 1.0 - t), scale(b, t))
}
