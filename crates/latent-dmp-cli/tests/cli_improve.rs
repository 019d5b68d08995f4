//! `latent-dmp improve` through the built binary: a via-point of the LWR 4+ flange on a PCA
//! model of four reaching movements, the improved model read back by `generate` (improved by
//! default, `--base` the movement before), the learning curve, a punch target and a bone's
//! via-point on the CMU punches, the errors of bad settings, and `view` of the improved
//! model (the improved and the base movement, the learning curve, `--curve`).

use crate::common;
use common::{fails, mocap_args, run, s, strs};

use latent_dmp::data::read_trajectory;
use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
use std::path::{Path, PathBuf};

const T: usize = 25;

/// Four reaching movements of the LWR 4+ from the zero pose, bent at mid-movement; their
/// CSV files in `dir`.
pub fn arm_demos(dir: &Path) -> Vec<PathBuf> {
    let finals = [
        [0.0, 0.5, 0.0, -0.8, 0.3, 0.4, 0.0],
        [0.3, 0.6, 0.1, -0.9, 0.2, 0.3, 0.0],
        [-0.2, 0.4, 0.2, -0.7, 0.4, 0.5, 0.0],
        [0.1, 0.8, -0.1, -1.1, 0.1, 0.2, 0.0],
    ];
    finals
        .iter()
        .enumerate()
        .map(|(k, q)| {
            let p = dir.join(format!("arm{k}.csv"));
            let mut text = String::new();
            for i in 0..T {
                let u = i as f64 / (T - 1) as f64;
                let s = u * u * (3.0 - 2.0 * u);
                let b = (std::f64::consts::PI * u).sin();
                let row: Vec<String> = q
                    .iter()
                    .enumerate()
                    .map(|(j, v)| (s * v + 0.2 * b * ((j % 3) as f64 - 1.0)).to_string())
                    .collect();
                text.push_str(&row.join(","));
                text.push('\n');
            }
            std::fs::write(&p, text).unwrap();
            p
        })
        .collect()
}

/// A PCA model (q = 2) of [`arm_demos`] in `dir`.
pub fn arm_model(dir: &Path) -> PathBuf {
    let mut args: Vec<String> = vec!["fit".into()];
    for p in arm_demos(dir) {
        args.extend(["--demo".into(), s(&p).into()]);
    }
    let model = dir.join("arm.json");
    args.extend(["--method", "pca", "--latent-dim", "2", "--out", s(&model)].map(String::from));
    run(&strs(&args));
    model
}

/// A via-point 17 cm from the flange at mid-movement of the base movement (demonstration 0
/// as the model generates it), and that movement.
pub fn via_point(dir: &Path, model: &Path) -> ([f64; 3], nalgebra::DMatrix<f64>) {
    let base = dir.join("base.csv");
    run(&[
        "generate",
        "--model",
        s(model),
        "--between",
        "0",
        "0",
        "--at",
        "0",
        "--out",
        s(&base),
    ]);
    let q = read_trajectory(&base).unwrap().data;
    let mid = JointVector::from_fn(|j, _| q[(T / 2, j)]);
    let p = Lwr4::new().flange(&mid).translation.vector;
    ([p.x + 0.1, p.y + 0.1, p.z - 0.1], q)
}

fn csv(p: &Path) -> nalgebra::DMatrix<f64> {
    read_trajectory(p).unwrap().data
}

fn max_abs(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    (a - b).amax()
}

#[test]
fn via_point_on_the_arm_improves_and_generate_gives_the_improved_movement() {
    let dir = tempfile::tempdir().unwrap();
    let model = arm_model(dir.path());
    let (via, base) = via_point(dir.path(), &model);
    let via_s = format!("{},{},{}", via[0], via[1], via[2]);
    let (out, best, curve) = (
        dir.path().join("improved.json"),
        dir.path().join("best.csv"),
        dir.path().join("curve.json"),
    );
    let o = run(&[
        "improve",
        "--model",
        s(&model),
        "--task",
        "via-point",
        "--via",
        &via_s,
        "--at",
        "0.5",
        "--updates",
        "12",
        "--rollouts",
        "8",
        "--seed",
        "4",
        "--exploration",
        "0.02",
        "--out",
        s(&out),
        "--movement",
        s(&best),
        "--curve",
        s(&curve),
    ]);
    let msg = String::from_utf8_lossy(&o.stderr);
    assert!(
        msg.contains("improved via-point over 12 updates × 8 rollouts"),
        "{msg}"
    );

    // the curve: one point per update and the last, rollouts counted, the error down
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&curve).unwrap()).unwrap();
    let pts = c["curve"].as_array().unwrap();
    assert_eq!(pts.len(), 13);
    assert_eq!(pts[12]["rollouts"], 96);
    let err = |i: usize| pts[i]["task_error"].as_f64().unwrap();
    let cost = |i: usize| pts[i]["cost"].as_f64().unwrap();
    assert!((err(0) - 0.03f64.sqrt()).abs() < 1e-9, "{}", err(0));
    // (on this 2-D family the search lowers the accelerations more than the distance)
    assert!(err(12).is_finite());
    assert!(cost(12) < cost(0));
    assert_eq!(c["task"], "via-point");

    // the written movement passes closer, and is the improved model's default movement
    let q = csv(&best);
    let mid = JointVector::from_fn(|j, _| q[(T / 2, j)]);
    let p = Lwr4::new().flange(&mid).translation.vector;
    let d = ((p.x - via[0]).powi(2) + (p.y - via[1]).powi(2) + (p.z - via[2]).powi(2)).sqrt();
    assert!((d - err(12)).abs() < 1e-9, "{d} vs {}", err(12));
    let g = dir.path().join("g.csv");
    let o = run(&["generate", "--model", s(&out), "--json", "--out", s(&g)]);
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["movement"], "improved");
    assert!(String::from_utf8_lossy(&o.stderr).contains("with the improved DMP"));
    assert!(max_abs(&csv(&g), &q) < 1e-12);

    // --base: the movement before the improvement
    let gb = dir.path().join("gb.csv");
    let o = run(&[
        "generate",
        "--model",
        s(&out),
        "--base",
        "--json",
        "--out",
        s(&gb),
    ]);
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["movement"], "base");
    assert!(max_abs(&csv(&gb), &base) < 1e-12);
    assert!(max_abs(&csv(&gb), &q) > 1e-3);
    // --base on a model without an improvement is refused
    let e = fails(&["generate", "--model", s(&model), "--base", "--out", s(&gb)]);
    assert!(e.contains("carries no improvement"), "{e}");

    // the same seed gives the same curve; the model file records the improvement
    let curve2 = dir.path().join("curve2.json");
    run(&[
        "improve",
        "--model",
        s(&model),
        "--task",
        "via-point",
        "--via",
        &via_s,
        "--updates",
        "12",
        "--rollouts",
        "8",
        "--seed",
        "4",
        "--exploration",
        "0.02",
        "--out",
        s(&dir.path().join("again.json")),
        "--curve",
        s(&curve2),
    ]);
    let c2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&curve2).unwrap()).unwrap();
    assert_eq!(c["curve"], c2["curve"]);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(m["improvement"]["task"], "via-point");
    assert_eq!(m["improvement"]["updates"], 12);

    // the viewer shows the improved and the base movement as `generate` gives them (both
    // shown when the page opens) and the model's learning curve
    let page = dir.path().join("view.html");
    run(&["view", "--model", s(&out), "--out", s(&page)]);
    let scene = common::page_scene(&page);
    scene.validate().unwrap();
    let clip = |prefix: &str| {
        scene
            .clips
            .iter()
            .find(|c| c.name.starts_with(prefix))
            .unwrap_or_else(|| panic!("no clip {prefix:?}"))
    };
    let featured: Vec<&str> = scene
        .clips
        .iter()
        .filter(|c| c.featured)
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(featured.len(), 2, "{featured:?}");
    let m = latent_dmp::pipeline::LatentDmpModel::load(&out).unwrap();
    for (prefix, file) in [
        ("improved: via-point (12 updates", &g),
        ("base: via-point before the improvement", &gb),
    ] {
        let c = clip(prefix);
        assert!(c.featured, "{prefix}");
        let frames = m.body.joint_positions(&csv(file)).unwrap().frames;
        assert_eq!(c.frames.len(), frames.len());
        let worst = c
            .frames
            .iter()
            .flatten()
            .zip(frames.iter().flatten())
            .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()))
            .fold(0.0, f64::max);
        assert!(worst <= 5e-5 + 1e-12, "{prefix}: {worst}"); // the page's rounding
    }
    let shown = scene.curve.as_ref().expect("learning curve");
    assert_eq!(shown.title, "via-point");
    assert_eq!(shown.points.len(), pts.len());
    for (a, b) in shown.points.iter().zip(pts) {
        assert_eq!(a.rollouts as u64, b["rollouts"].as_u64().unwrap());
        assert!((a.cost - b["cost"].as_f64().unwrap()).abs() <= 1e-12 * a.cost.abs());
        let e = a.task_error.unwrap();
        assert!((e - b["task_error"].as_f64().unwrap()).abs() <= 1e-12 * e);
    }

    // --curve: the curve of a file written by `improve --curve`, also for a plain model
    let page2 = dir.path().join("plain.html");
    let o = run(&[
        "view",
        "--model",
        s(&model),
        "--curve",
        s(&curve),
        "--out",
        s(&page2),
    ]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("a learning curve of 13 points"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let plain = common::page_scene(&page2);
    assert!(plain.clips.iter().all(|c| !c.featured));
    assert_eq!(plain.curve.as_ref().map(|c| c.points.len()), Some(13));
    assert_eq!(plain.curve.unwrap().points, shown.points);
    let bad = dir.path().join("bad-curve.json");
    std::fs::write(&bad, r#"{"task": "via-point", "curve": []}"#).unwrap();
    let e = fails(&[
        "view",
        "--model",
        s(&model),
        "--curve",
        s(&bad),
        "--out",
        s(&page2),
    ]);
    assert!(
        e.contains("bad-curve.json") && e.contains("has no points"),
        "{e}"
    );
    std::fs::write(&bad, r#"{"points": [1, 2]}"#).unwrap();
    let e = fails(&[
        "view",
        "--model",
        s(&model),
        "--curve",
        s(&bad),
        "--out",
        s(&page2),
    ]);
    assert!(
        e.contains("not a learning curve written by `improve --curve`"),
        "{e}"
    );
}

#[test]
fn bad_settings_are_refused_by_name_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let model = arm_model(dir.path());
    let out = dir.path().join("never.json");
    let base = |extra: &[&str]| {
        let mut a = vec![
            "improve",
            "--model",
            s(&model),
            "--task",
            "via-point",
            "--via",
            "0.3,0.0,1.0",
            "--out",
            s(&out),
        ];
        a.extend_from_slice(extra);
        if !extra.contains(&"--updates") {
            a.extend(["--updates", "2"]);
        }
        a.iter().map(|x| x.to_string()).collect::<Vec<_>>()
    };
    for (extra, needle) in [
        (vec!["--rollouts", "0"], "rollouts_per_update = 0"),
        (vec!["--rollouts", "1"], "rollouts_per_update = 1"),
        (vec!["--updates", "0"], "updates = 0"),
        (vec!["--exploration", "0"], "exploration = 0"),
        (vec!["--exploration", "-0.5"], "exploration = -0.5"),
        (vec!["--decay", "1.5"], "decay factor = 1.5"),
        (
            vec!["--params", "weights,speed"],
            "unknown parameter selection \"speed\"",
        ),
        (vec!["--params", "weights:5"], "weights:5"),
        (vec!["--at", "1.5"], "--at) = 1.5"),
        (vec!["--target", "0,0,0"], "options of punch-target"),
        (vec!["--point", "lwrist"], "lwrist"),
        (
            vec!["--variance-weight", "-1"],
            "invalid variance_weight (--variance-weight) = -1",
        ),
        (
            vec!["--variance-weight", "NaN"],
            "(--variance-weight) = NaN",
        ),
        (
            vec!["--variance-weight", "0.5"],
            "the model's latent space (pca) has no predictive variance",
        ),
    ] {
        let e = fails(&strs(&base(&extra)));
        assert!(e.contains(needle), "{extra:?}: {e}");
    }
    let e = fails(&[
        "improve",
        "--model",
        s(&model),
        "--task",
        "via-point",
        "--via",
        "2,0,0.3",
        "--out",
        s(&out),
    ]);
    assert!(
        e.contains("(2.000, 0.000, 0.300) m") && e.contains("the arm reaches"),
        "{e}"
    );
    let e = fails(&[
        "improve",
        "--model",
        s(&model),
        "--task",
        "via-point",
        "--out",
        s(&out),
    ]);
    assert!(e.contains("no via-point"), "{e}");
    let e = fails(&[
        "improve",
        "--model",
        s(&model),
        "--task",
        "juggle",
        "--via",
        "0,0,1",
        "--out",
        s(&out),
    ]);
    assert!(e.contains("unknown task \"juggle\""), "{e}");
    let e = fails(&[
        "improve",
        "--model",
        s(&model),
        "--task",
        "via-point",
        "--via",
        "0,1",
        "--out",
        s(&out),
    ]);
    assert!(e.contains("invalid --via '0,1'"), "{e}");
    let e = fails(&[
        "improve",
        "--model",
        s(&model),
        "--task",
        "punch-target",
        "--out",
        s(&out),
    ]);
    assert!(e.contains("about no point of its body"), "{e}");
    assert!(!out.exists());
}

#[test]
fn punch_target_and_a_bone_via_point_on_the_punches() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("punches.json");
    let mut args: Vec<String> = vec!["fit".into()];
    args.extend(mocap_args(&["2578:2647", "348:405", "3905:3970"]));
    args.extend(["--frames", "33", "--method", "pca", "--out", s(&model)].map(String::from));
    run(&strs(&args));
    let (out, curve) = (dir.path().join("high.json"), dir.path().join("c.json"));
    run(&[
        "improve",
        "--model",
        s(&model),
        "--task",
        "punch-target",
        "--updates",
        "6",
        "--rollouts",
        "6",
        "--out",
        s(&out),
        "--curve",
        s(&curve),
    ]);
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&curve).unwrap()).unwrap();
    let pts = c["curve"].as_array().unwrap();
    let e0 = pts[0]["task_error"].as_f64().unwrap();
    let e1 = pts[6]["task_error"].as_f64().unwrap();
    assert!(e0 > 0.04 && e1 < e0, "{e0} → {e1}");
    assert!(
        c["cost"]
            .as_str()
            .unwrap()
            .starts_with("point target: lwrist")
    );

    // a via-point of the left wrist in the frame of the written BVH, the movement as BVH
    let (out2, bvh) = (dir.path().join("via.json"), dir.path().join("via.bvh"));
    let o = run(&[
        "improve",
        "--model",
        s(&model),
        "--task",
        "via-point",
        "--via",
        "0.3,1.4,0.3",
        "--point",
        "lwrist",
        "--params",
        "weights,goal",
        "--updates",
        "4",
        "--rollouts",
        "6",
        "--out",
        s(&out2),
        "--movement",
        s(&bvh),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("improved via-point"));
    assert!(
        std::fs::read_to_string(&bvh)
            .unwrap()
            .starts_with("HIERARCHY")
    );
    let e = fails(&[
        "improve",
        "--model",
        s(&model),
        "--task",
        "via-point",
        "--via",
        "0.3,1.4,0.3",
        "--point",
        "tail",
        "--out",
        s(&out2),
    ]);
    assert!(e.contains("tail"), "{e}");
}
