//! Generic task values through the built binary: trajectory files fitted with `--task`
//! (numbers) and `--task-file` (vectors), generation for a new value, joint-space start and
//! goal poses, and the errors of task values that do not fit the model.
//!
//! The demonstrations are linear in their task value and lie in a plane of the three-channel
//! pose space, $y(t; h) = c + U f(t; h)$ with $f$ affine in $h$, so PCA with $q = 2$
//! represents every member of the family exactly and the model's start and goal for a new
//! value are known: the family's first and last pose.

use crate::common;
use common::{run, s};

use latent_dmp::data::read_trajectory;
use std::path::{Path, PathBuf};
use std::process::Command;

const T: usize = 30;

/// Pose `i` of the family member with task value `h`.
fn pose(h: f64, i: usize) -> [f64; 3] {
    let t = i as f64 / (T - 1) as f64;
    let f1 = h + (2.0 * t).sin() * (1.0 + h);
    let f2 = (1.0 - h) * t * t + 0.5 * h;
    [
        0.1 + f1 + 0.5 * f2,
        -0.2 + 0.3 * f1 - f2,
        0.7 * f1 + 0.2 * f2,
    ]
}

fn write_demo(dir: &Path, h: f64) -> PathBuf {
    let p = dir.join(format!("demo-{h}.csv"));
    let mut text = String::from("q0,q1,q2\n");
    for i in 0..T {
        let y = pose(h, i);
        text.push_str(&format!("{},{},{}\n", y[0], y[1], y[2]));
    }
    std::fs::write(&p, text).unwrap();
    p
}

fn fails(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
        .args(args)
        .output()
        .unwrap();
    assert!(!out.status.success(), "latent-dmp {args:?} succeeded");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn csv_demonstrations_with_task_values_generate_for_a_new_value() {
    let dir = tempfile::tempdir().unwrap();
    let values = [0.0, 0.4, 1.0];
    let demos: Vec<PathBuf> = values.iter().map(|&h| write_demo(dir.path(), h)).collect();
    let model = dir.path().join("model.json");
    let mut args: Vec<String> = vec!["fit".into()];
    for (d, h) in demos.iter().zip(values) {
        args.extend(["--demo".into(), s(d).into(), "--task".into(), h.to_string()]);
    }
    args.extend(["--method", "pca", "--out", s(&model)].map(String::from));
    run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    for (k, h) in values.iter().enumerate() {
        assert_eq!(v["demos"][k]["task_value"].as_f64(), Some(*h));
    }

    // a new value: the movement starts and ends at the family member's first and last pose
    let out = dir.path().join("new.csv");
    run(&[
        "generate",
        "--model",
        s(&model),
        "--task",
        "0.7",
        "--out",
        s(&out),
    ]);
    let y = read_trajectory(&out).unwrap().data;
    assert_eq!(y.shape(), (T, 3));
    let first: Vec<f64> = y.row(0).iter().copied().collect();
    let last: Vec<f64> = y.row(T - 1).iter().copied().collect();
    let e0 = max_abs_diff(&first, &pose(0.7, 0));
    let e1 = max_abs_diff(&last, &pose(0.7, T - 1));
    assert!(e0 < 1e-9, "start off by {e0}");
    // the DMP converges to its goal; 30 samples end within 2 % of the movement's range
    assert!(e1 < 0.02, "end off by {e1}");

    // the value at a demonstration reproduces that demonstration's endpoints, and a value
    // outside the demonstrated range needs --extrapolate
    let err = fails(&[
        "generate",
        "--model",
        s(&model),
        "--task",
        "1.5",
        "--out",
        s(&out),
    ]);
    assert!(err.contains("outside the demonstrated range"), "{err}");
    let err = fails(&[
        "generate",
        "--model",
        s(&model),
        "--task",
        "0.5,0.5",
        "--out",
        s(&out),
    ]);
    assert!(err.contains("expected 1, found 2"), "{err}");

    // joint-space start and goal poses, projected by the model's projection
    let start = dir.path().join("start.csv");
    let goal = dir.path().join("goal.npy");
    let p0 = pose(0.2, 0);
    let p1 = pose(0.2, T - 1);
    std::fs::write(&start, format!("q0,q1,q2\n{},{},{}\n", p0[0], p0[1], p0[2])).unwrap();
    latent_dmp::data::trajectory::write_trajectory_npy(
        &goal,
        &nalgebra::DMatrix::from_row_slice(1, 3, &p1),
    )
    .unwrap();
    let posed = dir.path().join("posed.csv");
    run(&[
        "generate",
        "--model",
        s(&model),
        "--start-pose",
        s(&start),
        "--goal-pose",
        s(&goal),
        "--out",
        s(&posed),
    ]);
    let y = read_trajectory(&posed).unwrap().data;
    let first: Vec<f64> = y.row(0).iter().copied().collect();
    assert!(max_abs_diff(&first, &p0) < 1e-9);
    // a pose file of the wrong width, or with a header naming other channels
    std::fs::write(&start, "q0,q1\n0,0\n").unwrap();
    let err = fails(&[
        "generate",
        "--model",
        s(&model),
        "--start-pose",
        s(&start),
        "--goal-pose",
        s(&goal),
        "--out",
        s(&posed),
    ]);
    assert!(
        err.contains("start.csv") && err.contains("expected 3, found 2"),
        "{err}"
    );
    std::fs::write(&start, "q0,x,q2\n0,0,0\n").unwrap();
    let err = fails(&[
        "generate",
        "--model",
        s(&model),
        "--start-pose",
        s(&start),
        "--goal-pose",
        s(&goal),
        "--out",
        s(&posed),
    ]);
    assert!(err.contains("header column 2 is 'x'"), "{err}");

    // one --task per demonstration
    let err = fails(&[
        "fit",
        "--demo",
        s(&demos[0]),
        "--demo",
        s(&demos[1]),
        "--task",
        "0",
        "--method",
        "pca",
        "--out",
        s(&dir.path().join("x.json")),
    ]);
    assert!(
        err.contains("1 task value(s) for 2 demonstration(s)"),
        "{err}"
    );
    assert!(!dir.path().join("x.json").exists());
}

#[test]
fn vector_task_values_from_a_file_round_trip_and_interpolate() {
    let dir = tempfile::tempdir().unwrap();
    // task vector (h, 2h + c): the second component is redundant, so the model's map must
    // still reproduce the family along the line, and the file keeps lists
    let values = [0.0, 0.4, 1.0, 0.7];
    let offsets = [0.0, 0.1, 0.0, -0.2];
    let demos: Vec<PathBuf> = values.iter().map(|&h| write_demo(dir.path(), h)).collect();
    let tasks = dir.path().join("tasks.csv");
    let mut text = String::from("h,k\n");
    for (h, c) in values.iter().zip(offsets) {
        text.push_str(&format!("{h},{}\n", 2.0 * h + c));
    }
    std::fs::write(&tasks, text).unwrap();
    let model = dir.path().join("model.json");
    let mut args: Vec<String> = vec!["fit".into()];
    for d in &demos {
        args.extend(["--demo".into(), s(d).into()]);
    }
    args.extend(
        [
            "--task-file",
            s(&tasks),
            "--method",
            "pca",
            "--out",
            s(&model),
        ]
        .map(String::from),
    );
    run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let stored: Vec<f64> = v["demos"][1]["task_value"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(stored, vec![0.4, 0.9]);

    // at a demonstrated value the model's start is that demonstration's first pose
    let out = dir.path().join("at.csv");
    run(&[
        "generate",
        "--model",
        s(&model),
        "--task",
        "0.7,1.2",
        "--out",
        s(&out),
    ]);
    let y = read_trajectory(&out).unwrap().data;
    let first: Vec<f64> = y.row(0).iter().copied().collect();
    assert!(max_abs_diff(&first, &pose(0.7, 0)) < 1e-9);
    // the start is affine in h along the family: any value of the hull gives a family pose
    let out = dir.path().join("mid.csv");
    run(&[
        "generate",
        "--model",
        s(&model),
        "--task",
        "0.5,1.0",
        "--out",
        s(&out),
    ]);
    let y = read_trajectory(&out).unwrap().data;
    let first: Vec<f64> = y.row(0).iter().copied().collect();
    let h_fit = {
        // the family member nearest the generated start
        (0..=1000)
            .map(|i| i as f64 / 1000.0)
            .min_by(|a, b| {
                max_abs_diff(&first, &pose(*a, 0)).total_cmp(&max_abs_diff(&first, &pose(*b, 0)))
            })
            .unwrap()
    };
    // an affine function of the task vector is reproduced exactly by the map
    assert!(
        (h_fit - 0.5).abs() < 1e-9,
        "start of the family member at {h_fit}"
    );
    assert!(
        max_abs_diff(&first, &pose(0.5, 0)) < 1e-9,
        "start leaves the family"
    );

    // a model file round-trips the vector task: evaluate on a new demonstration with its
    // task vector reports the list
    let new = write_demo(dir.path(), 0.55);
    let out = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
        .args([
            "evaluate",
            "--model",
            s(&model),
            "--demo",
            s(&new),
            "--task",
            "0.55,1.1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ev: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(ev["new"][0]["task_value"], serde_json::json!([0.55, 1.1]));
    assert!(ev["new"][0]["e_task_js"].as_f64().unwrap().is_finite());

    // task values of different dimensions, or too few vectors for the map
    std::fs::write(&tasks, "1,2\n3,4\n5\n6,7\n").unwrap();
    let err = fails(&[
        "fit",
        "--demo",
        s(&demos[0]),
        "--demo",
        s(&demos[1]),
        "--demo",
        s(&demos[2]),
        "--demo",
        s(&demos[3]),
        "--task-file",
        s(&tasks),
        "--method",
        "pca",
        "--out",
        s(&dir.path().join("x.json")),
    ]);
    assert!(err.contains("tasks.csv"), "{err}");
    let err = fails(&[
        "fit",
        "--demo",
        s(&demos[0]),
        "--demo",
        s(&demos[1]),
        "--task",
        "0,0",
        "--task",
        "1,1",
        "--method",
        "pca",
        "--out",
        s(&dir.path().join("x.json")),
    ]);
    assert!(err.contains("m + 1"), "{err}");
    assert!(!dir.path().join("x.json").exists());
}

#[test]
fn arm_demonstrations_with_the_flange_task_function() {
    use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
    let dir = tempfile::tempdir().unwrap();
    // four LWR 4+ reaching movements from the zero pose to four final joint vectors
    let finals = [
        [0.0, 0.5, 0.0, -0.8, 0.3, 0.4, 0.0],
        [0.3, 0.6, 0.1, -0.9, 0.2, 0.3, 0.0],
        [-0.2, 0.4, 0.2, -0.7, 0.4, 0.5, 0.0],
        [0.1, 0.8, -0.1, -1.1, 0.1, 0.2, 0.0],
    ];
    let mut args: Vec<String> = vec!["fit".into()];
    for (k, q) in finals.iter().enumerate() {
        let p = dir.path().join(format!("arm{k}.csv"));
        let mut text = String::new();
        for i in 0..25 {
            let u = i as f64 / 24.0;
            let s = u * u * (3.0 - 2.0 * u);
            let row: Vec<String> = q.iter().map(|v| (s * v).to_string()).collect();
            text.push_str(&row.join(","));
            text.push('\n');
        }
        std::fs::write(&p, text).unwrap();
        args.extend(["--demo".into(), s(&p).into()]);
    }
    let model = dir.path().join("arm.json");
    args.extend(
        [
            "--task-function",
            "lwr-final-flange",
            "--method",
            "pca",
            "--latent-dim",
            "7",
            "--out",
            s(&model),
        ]
        .map(String::from),
    );
    run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let lwr = Lwr4::new();
    let flange = |q: &[f64]| {
        let p = lwr
            .flange(&JointVector::from_column_slice(q))
            .translation
            .vector;
        [p.x, p.y, p.z]
    };
    for (k, q) in finals.iter().enumerate() {
        let stored: Vec<f64> = v["demos"][k]["task_value"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!(max_abs_diff(&stored, &flange(q)) < 1e-12);
    }
    // `generate --task` for a flange target; how far the movement's last flange position is
    let out = dir.path().join("reach.csv");
    let miss = |target: [f64; 3]| {
        run(&[
            "generate",
            "--model",
            s(&model),
            "--task",
            &format!("{},{},{}", target[0], target[1], target[2]),
            "--out",
            s(&out),
        ]);
        let y = read_trajectory(&out).unwrap().data;
        let last: Vec<f64> = y.row(y.nrows() - 1).iter().copied().collect();
        max_abs_diff(&flange(&last), &target)
    };
    // generating for a demonstrated target reaches it (within the DMP's convergence)
    let e = miss(flange(&finals[2]));
    assert!(e < 0.01, "flange {e} m from the target");
    // the model knows its task function, so requests are calibrated on generated movements
    assert_eq!(v["task"]["function"], "lwr-final-flange");
    assert_eq!(v["task"]["mode"], "calibrated");
    // a target no demonstration reaches: the flange of the mean of two final poses
    let mid: Vec<f64> = finals[0]
        .iter()
        .zip(&finals[1])
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    let target = flange(&mid);
    let nearest = finals
        .iter()
        .map(|q| max_abs_diff(&flange(q), &target))
        .fold(f64::INFINITY, f64::min);
    assert!(
        nearest > 0.02,
        "the new target is {nearest} m from a demonstrated one"
    );
    let e = miss(target);
    assert!(e < 1e-4, "calibrated: flange {e} m from a new target");

    let err = fails(&[
        "fit",
        "--demo",
        s(&dir.path().join("arm0.csv")),
        "--task-function",
        "elbow",
        "--out",
        s(&dir.path().join("x.json")),
    ]);
    assert!(err.contains("unknown task function 'elbow'"), "{err}");
}

/// `--hand R` picks the right hand of the peak-wrist-height task function, measured in the
/// fit or named with `--task-function`: the model's task values are the right wrist's peak
/// heights, and its task map keeps the hand; `--hand X` is refused.
#[test]
fn the_hand_flag_is_the_peak_wrist_height_parameter() {
    use latent_dmp::data::punches::Hand;
    use latent_dmp::pipeline::{DemoSource, LoadOptions, TaskFunction, load_demonstrations};
    let segments = ["3343:3411", "2590:2681", "2055:2149"];
    let src = DemoSource::Amc {
        asf: Some(common::data().join("cmu/13.asf")),
        amc: common::data().join("cmu/13_17.amc"),
        segments: segments.iter().map(|w| w.parse().unwrap()).collect(),
    };
    let opts = LoadOptions {
        frames: Some(33),
        ..LoadOptions::default()
    };
    let right = load_demonstrations(&src, &opts, None)
        .unwrap()
        .with_task_function(TaskFunction::PeakWristHeight { hand: Hand::R })
        .unwrap()
        .task_values
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    for named in [false, true] {
        let model = dir.path().join(format!("right-{named}.json"));
        let mut args: Vec<String> = vec!["fit".into()];
        args.extend(common::mocap_args(&segments));
        args.extend(["--frames", "33", "--method", "pca", "--hand", "R"].map(String::from));
        if named {
            args.extend(["--task-function", "peak-wrist-height"].map(String::from));
        }
        args.extend(["--out".into(), s(&model).into()]);
        run(&args.iter().map(String::as_str).collect::<Vec<_>>());
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
        assert_eq!(
            v["task"]["function"],
            serde_json::json!({"peak-wrist-height": {"hand": "R"}})
        );
        for (k, h) in right.iter().enumerate() {
            let got = v["demos"][k]["task_value"].as_f64().unwrap();
            assert!(
                (got - h.scalar().unwrap()).abs() < 1e-12,
                "{named} {k}: {got} vs {h:?}"
            );
        }
    }
    let mut args: Vec<String> = vec!["fit".into()];
    args.extend(common::mocap_args(&segments));
    let out = dir.path().join("x.json");
    args.extend(["--hand".into(), "X".into(), "--out".into(), s(&out).into()]);
    let e = fails(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(e.contains("unknown hand 'X'; expected L or R"), "{e}");
}
