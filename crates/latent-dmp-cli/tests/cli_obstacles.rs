//! `generate --obstacle`/`--scene`/`--point`/`--formulation` through the built binary: the
//! obstacle frame is the exported files' (the wrist by forward kinematics of the written
//! AMC, root translation included; the LWR flange of the written joint angles), the
//! reported clearances are those of the written movements, every output format takes the
//! coupled movement, and bad obstacles are errors naming the field that leave no file.

use crate::common;
use common::{data, fails, run, s};

use latent_dmp::data::{FkOptions, read_amc, read_asf, read_trajectory};
use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
use std::path::{Path, PathBuf};

fn punch_model(dir: &Path) -> PathBuf {
    let model = dir.join("punches.json");
    let mut args = vec!["fit".to_string()];
    args.extend(common::mocap_args(&["2578:2647", "348:405", "3905:3970"]));
    args.extend(["--frames", "33", "--iters", "40", "--out", s(&model)].map(String::from));
    run(&common::strs(&args));
    model
}

/// The left wrist's end at every frame of a written AMC file, by the skeleton's forward
/// kinematics with the root translation.
fn amc_wrist(amc: &Path) -> Vec<[f64; 3]> {
    let skel = read_asf(data().join("cmu/13.asf")).unwrap();
    let m = read_amc(amc, &skel).unwrap();
    let b = skel.require_bone("lwrist").unwrap();
    (0..m.n_frames())
        .map(|i| {
            let e = skel
                .forward_bones(m.frame(i), m.unit, FkOptions::default(), &[b])
                .unwrap()[0]
                .1;
            [e.x, e.y, e.z]
        })
        .collect()
}

fn clearance(path: &[[f64; 3]], c: [f64; 3], r: f64) -> f64 {
    path.iter()
        .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt() - r)
        .fold(f64::INFINITY, f64::min)
}

fn json_of(out: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn an_obstacle_on_the_exported_wrist_path_is_reported_in_that_frame_and_avoided() {
    let dir = tempfile::tempdir().unwrap();
    let model = punch_model(dir.path());
    let m = s(&model);
    let plain = dir.path().join("plain.amc");
    run(&["generate", "--model", m, "--at", "0.5", "--out", s(&plain)]);
    let path = amc_wrist(&plain);
    // a sphere centred on the written wrist path at 40 % of the movement
    let c = path[13];
    let r = 0.03;
    assert!((clearance(&path, c, r) + r).abs() < 1e-9);
    let scene = dir.path().join("scene.json");
    std::fs::write(
        &scene,
        format!(
            "{{\"obstacles\": [{{\"centre\": [{}, {}, {}], \"radius\": {r}}}],\n \
             \"avoidance\": {{\"kind\": \"potential\", \"eta\": 20.0}}, \"influence\": 0.15}}",
            c[0], c[1], c[2]
        ),
    )
    .unwrap();
    let coupled = dir.path().join("coupled.amc");
    let out = run(&[
        "generate",
        "--model",
        m,
        "--at",
        "0.5",
        "--scene",
        s(&scene),
        "--json",
        "--out",
        s(&coupled),
    ]);
    let v = json_of(&out);
    let info = &v["movements"][0]["coupling"];
    let written = amc_wrist(&coupled);
    let measured = clearance(&written, c, r);
    let reported = info["clearance"].as_f64().unwrap();
    let uncoupled = info["uncoupled_clearance"].as_f64().unwrap();
    eprintln!("clearance: reported {reported}, written {measured}, uncoupled {uncoupled}; {info}");
    // the library's frame is the written files' (AMC text: 1e-6 degrees)
    assert!(
        (reported - measured).abs() < 1e-4,
        "{reported} vs {measured}"
    );
    assert!((uncoupled + r).abs() < 1e-4, "uncoupled {uncoupled}");
    assert_eq!(info["point"], "lwrist");
    // the accelerations and the slowing are reported beside the clearance
    assert!(
        info["acceleration_ratio"].as_f64().is_some_and(|a| a > 0.0),
        "{info}"
    );
    assert!(
        info["speed_scale"]
            .as_f64()
            .is_some_and(|k| k > 0.0 && k <= 1.0),
        "{info}"
    );
    assert!(
        info["uncoupled_acceleration_ratio"]
            .as_f64()
            .is_some_and(|a| a > 0.0),
        "{info}"
    );
    assert!(
        measured > 0.0,
        "the coupled wrist clears the sphere: {measured}"
    );
    assert_eq!(info["clear"], true);
    // the goal is judged against the uncoupled end, and a miss is said
    let offset = info["goal_offset"].as_f64().unwrap();
    assert_eq!(info["goal_reached"], offset <= 0.01);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        stderr.contains("goal is not reached"),
        offset > 0.01,
        "{stderr}"
    );

    // the same obstacle as --obstacle: every format writes the coupled movement
    let o = format!("{},{},{},{r}", c[0], c[1], c[2]);
    let csv = dir.path().join("c.csv");
    let jt = dir.path().join("c.json");
    let base = ["generate", "--model", m, "--at", "0.5", "--obstacle", &o];
    let mut a = base.to_vec();
    a.extend(["--out", s(&csv)]);
    let e = run(&a);
    assert!(String::from_utf8_lossy(&e.stderr).contains("clearance"));
    let mut a = base.to_vec();
    a.extend(["--format", "joint-trajectory", "--out", s(&jt)]);
    run(&a);
    let mut a = base.to_vec();
    let bvh = dir.path().join("c.bvh");
    a.extend(["--out", s(&bvh)]);
    run(&a);
    let y = read_trajectory(&csv).unwrap().data;
    let traj: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&jt).unwrap()).unwrap();
    let points = traj["points"].as_array().unwrap();
    assert_eq!(points.len(), y.nrows());
    for (i, p) in points.iter().enumerate() {
        let pos: Vec<f64> = p["positions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(
            pos.as_slice(),
            y.row(i).iter().copied().collect::<Vec<_>>().as_slice()
        );
    }
    // a bad limit is refused, naming the option, before anything is written
    let bad = dir.path().join("bad.csv");
    let mut a = base.to_vec();
    a.extend(["--acceleration-limit", "fast", "--out", s(&bad)]);
    let e = common::fails(&a);
    assert!(e.contains("acceleration"), "{e}");
    assert!(!bad.exists());
    let plain_csv = dir.path().join("p.csv");
    run(&[
        "generate",
        "--model",
        m,
        "--at",
        "0.5",
        "--out",
        s(&plain_csv),
    ]);
    assert_ne!(read_trajectory(&plain_csv).unwrap().data, y);
}

#[test]
fn an_obstacle_on_the_exported_flange_path_is_in_the_robot_base_frame() {
    let dir = tempfile::tempdir().unwrap();
    let finals = [
        [0.0, 0.5, 0.0, -0.8, 0.3, 0.4, 0.0],
        [0.3, 0.6, 0.1, -0.9, 0.2, 0.3, 0.0],
        [-0.2, 0.4, 0.2, -0.7, 0.4, 0.5, 0.0],
    ];
    let mut args: Vec<String> = vec!["fit".into()];
    for (k, q) in finals.iter().enumerate() {
        let p = dir.path().join(format!("arm{k}.csv"));
        let mut text = String::new();
        for i in 0..25 {
            let u = i as f64 / 24.0;
            let sm = u * u * (3.0 - 2.0 * u);
            let row: Vec<String> = q.iter().map(|v| (sm * v).to_string()).collect();
            text.push_str(&row.join(","));
            text.push('\n');
        }
        std::fs::write(&p, text).unwrap();
        args.extend(["--demo".into(), s(&p).into()]);
    }
    let model = dir.path().join("arm.json");
    args.extend(["--method", "pca", "--latent-dim", "2", "--out", s(&model)].map(String::from));
    run(&common::strs(&args));
    let lwr = Lwr4::new();
    let flange = |y: &nalgebra::DMatrix<f64>| -> Vec<[f64; 3]> {
        (0..y.nrows())
            .map(|i| {
                let q: Vec<f64> = y.row(i).iter().copied().collect();
                let p = lwr
                    .flange(&JointVector::from_column_slice(&q))
                    .translation
                    .vector;
                [p.x, p.y, p.z]
            })
            .collect()
    };
    let plain = dir.path().join("plain.csv");
    let m = s(&model);
    run(&["generate", "--model", m, "--at", "0.5", "--out", s(&plain)]);
    let path = flange(&read_trajectory(&plain).unwrap().data);
    let c = path[12];
    let r = 0.02;
    let o = format!("{},{},{},{r}", c[0], c[1], c[2]);
    let coupled = dir.path().join("coupled.csv");
    let out = run(&[
        "generate",
        "--model",
        m,
        "--at",
        "0.5",
        "--obstacle",
        &o,
        "--json",
        "--out",
        s(&coupled),
    ]);
    let info = json_of(&out)["movements"][0]["coupling"].clone();
    let written = clearance(&flange(&read_trajectory(&coupled).unwrap().data), c, r);
    eprintln!("arm: {info}; written {written}");
    assert_eq!(info["point"], "flange");
    assert!((info["clearance"].as_f64().unwrap() - written).abs() < 1e-9);
    assert!((info["uncoupled_clearance"].as_f64().unwrap() + r).abs() < 1e-9);
}

#[test]
fn bad_obstacles_and_scenes_name_the_field_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let model = punch_model(dir.path());
    let m = s(&model);
    let out = dir.path().join("x.csv");
    let o = s(&out);
    let gen_args = ["generate", "--model", m, "--at", "0.5", "--out", o];
    let with = |extra: &[&str]| {
        let mut a = gen_args.to_vec();
        a.extend_from_slice(extra);
        let e = fails(&a);
        assert!(!out.exists(), "{extra:?} left {}", out.display());
        e
    };
    let e = with(&["--obstacle", "0,1,0,nan"]);
    assert!(e.contains("radius"), "{e}");
    let e = with(&["--obstacle", "0,1,0,-0.1"]);
    assert!(e.contains("obstacle 0: invalid radius = -0.1"), "{e}");
    let e = with(&["--obstacle", "0,1,0"]);
    assert!(e.contains("4"), "{e}");
    // a sphere around the start's wrist
    let plain = dir.path().join("plain.amc");
    run(&["generate", "--model", m, "--at", "0.5", "--out", s(&plain)]);
    let w = amc_wrist(&plain)[0];
    std::fs::remove_file(&plain).unwrap();
    let e = with(&["--obstacle", &format!("{},{},{},0.05", w[0], w[1], w[2])]);
    assert!(e.contains("contains the task point"), "{e}");
    // a scene file with a missing field: file, line and field named
    let scene = dir.path().join("scene.json");
    std::fs::write(&scene, "{\"obstacles\": [\n  {\"centre\": [0, 1, 0]}\n]}\n").unwrap();
    let e = with(&["--scene", s(&scene)]);
    assert!(
        e.contains(s(&scene)) && e.contains("line 2") && e.contains("radius"),
        "{e}"
    );
    std::fs::write(
        &scene,
        "{\"obstacles\": [], \"avoidance\": {\"kind\": \"steering\", \"gamma\": 1}}",
    )
    .unwrap();
    let e = with(&["--scene", s(&scene)]);
    assert!(e.contains("beta") && e.contains("line 1"), "{e}");
    // a coupling that drives the state to non-finite values
    let near = amc_wrist(&{
        let p = dir.path().join("p1.amc");
        run(&["generate", "--model", m, "--at", "0.5", "--out", s(&p)]);
        p
    })[8];
    std::fs::write(
        &scene,
        format!(
            "{{\"obstacles\": [{{\"centre\": [{}, {}, {}], \"radius\": 0.01}}], \
             \"avoidance\": {{\"kind\": \"potential\", \"eta\": 1e308}}, \"influence\": 1.0}}",
            near[0], near[1], near[2]
        ),
    )
    .unwrap();
    let e = with(&["--scene", s(&scene)]);
    assert!(e.contains("coupling"), "{e}");
    let e = with(&["--point", "tail", "--obstacle", "0,0,0,0"]);
    assert!(e.contains("tail"), "{e}");
    // a request the coupled movement cannot meet is refused under --strict
    let on = amc_wrist(&{
        let p = dir.path().join("p2.amc");
        run(&["generate", "--model", m, "--at", "0.5", "--out", s(&p)]);
        p
    })[20];
    let e = with(&[
        "--obstacle",
        &format!("{},{},{},0.02", on[0], on[1], on[2]),
        "--scene",
        s(&{
            let p = dir.path().join("weak.json");
            std::fs::write(
                &p,
                "{\"obstacles\": [], \"avoidance\": {\"kind\": \"steering\", \"gamma\": 1e-6, \"beta\": 1}}",
            )
            .unwrap();
            p
        }),
        "--strict",
    ]);
    assert!(e.contains("does not meet the request"), "{e}");
}

#[test]
fn formulation_relearns_the_dmp_for_generation_only() {
    let dir = tempfile::tempdir().unwrap();
    let model = punch_model(dir.path());
    let before = std::fs::read(&model).unwrap();
    let m = s(&model);
    let a = dir.path().join("a.csv");
    let b = dir.path().join("b.csv");
    let t = dir.path().join("t.csv");
    run(&["generate", "--model", m, "--at", "0.5", "--out", s(&a)]);
    run(&[
        "generate",
        "--model",
        m,
        "--at",
        "0.5",
        "--formulation",
        "table-i",
        "--out",
        s(&t),
    ]);
    run(&[
        "generate",
        "--model",
        m,
        "--at",
        "0.5",
        "--formulation",
        "hoffmann",
        "--out",
        s(&b),
    ]);
    let (ya, yb) = (
        read_trajectory(&a).unwrap().data,
        read_trajectory(&b).unwrap().data,
    );
    assert_eq!(ya, read_trajectory(&t).unwrap().data);
    assert_ne!(ya, yb);
    // both end at the goal's pose (the same latent goal)
    let n = ya.nrows() - 1;
    let end = (0..ya.ncols())
        .map(|j| (ya[(n, j)] - yb[(n, j)]).abs())
        .fold(0.0, f64::max);
    assert!(end < 0.05, "ends differ by {end} rad");
    assert_eq!(std::fs::read(&model).unwrap(), before);
    let e = fails(&[
        "generate",
        "--model",
        m,
        "--at",
        "0.5",
        "--formulation",
        "pastor",
        "--out",
        s(&b),
    ]);
    assert!(e.contains("unknown DMP formulation 'pastor'"), "{e}");
}

/// The scene embedded in a page written by `view`.
fn page_scene(html: &Path) -> latent_dmp_cli::viewer::ViewerScene {
    let html = std::fs::read_to_string(html).unwrap();
    let open = format!("id=\"{}\"", latent_dmp_cli::viewer::SCENE_ELEMENT_ID);
    let start = html.find(&open).unwrap();
    let from = start + html[start..].find('>').unwrap() + 1;
    let to = from + html[from..].find("</script>").unwrap();
    serde_json::from_str(&html[from..to]).unwrap()
}

#[test]
fn view_draws_the_obstacles_and_the_coupled_path_in_the_skeletons_frame() {
    let dir = tempfile::tempdir().unwrap();
    let model = punch_model(dir.path());
    let m = s(&model);
    let plain = dir.path().join("plain.amc");
    run(&["generate", "--model", m, "--at", "0.5", "--out", s(&plain)]);
    let c = amc_wrist(&plain)[13];
    let page = dir.path().join("v.html");
    let o = format!("{},{},{},0.03", c[0], c[1], c[2]);
    run(&[
        "view",
        "--model",
        m,
        "--at",
        "0.5",
        "--obstacle",
        &o,
        "--out",
        s(&page),
    ]);
    let scene = page_scene(&page);
    assert_eq!(scene.obstacles.len(), 1);
    assert_eq!(scene.paths.len(), 1);
    assert!(
        scene
            .clips
            .iter()
            .any(|c| c.name.ends_with("avoiding obstacles"))
    );
    // the page draws the skeleton with its root at the origin: the obstacle moves with it,
    // and the drawn path starts at the drawn wrist of the coupled clip
    let clip = scene
        .clips
        .iter()
        .find(|c| c.name.ends_with("avoiding obstacles"))
        .unwrap();
    let wrist = scene
        .joint_names
        .iter()
        .position(|n| n == "lwrist")
        .unwrap();
    let (p0, w0) = (scene.paths[0].1[0], clip.frames[0][wrist]);
    assert!(
        (0..3).all(|k| (p0[k] - w0[k]).abs() < 1e-3),
        "{p0:?} vs {w0:?}"
    );
    let uncoupled = scene
        .clips
        .iter()
        .find(|c| c.name == "λ = 0.5 (0 → 2)")
        .unwrap();
    let (oc, r) = scene.obstacles[0];
    let hit = uncoupled.frames.iter().map(|f| {
        let w = f[wrist];
        ((w[0] - oc[0]).powi(2) + (w[1] - oc[1]).powi(2) + (w[2] - oc[2]).powi(2)).sqrt() - r
    });
    assert!(
        hit.fold(f64::INFINITY, f64::min) < -0.029,
        "the drawn uncoupled wrist passes through the drawn obstacle"
    );
}
