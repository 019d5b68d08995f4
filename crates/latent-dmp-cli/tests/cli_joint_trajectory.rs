//! `generate --format joint-trajectory` and `--time-column` through the built binary: the
//! JSON layout of `trajectory_msgs/JointTrajectory` (joint names, positions, velocities,
//! `time_from_start` as seconds and nanoseconds) agrees with the CSV output of the same
//! movement and its velocities with the positions' finite differences; bad combinations are
//! errors that leave no file.

use crate::common;
use common::{data, run, s};

use latent_dmp::data::load_punch_set;
use std::process::Command;

fn fit_model(dir: &std::path::Path) -> std::path::PathBuf {
    let model = dir.join("punches.json");
    let set = load_punch_set(data().join("punches.json")).unwrap();
    let windows: Vec<String> = set
        .training
        .iter()
        .map(|p| format!("{}:{}", p.window.start, p.window.end))
        .collect();
    let mut args = vec!["fit".to_string()];
    args.extend(common::mocap_args(&windows));
    args.extend(["--frames", "33", "--iters", "40", "--out", s(&model)].map(String::from));
    run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    model
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn joint_trajectory_json_and_csv_with_time() {
    let dir = tempfile::tempdir().unwrap();
    let model = fit_model(dir.path());
    let json = dir.path().join("mid.json");
    let csv = dir.path().join("mid.csv");
    let common = [
        "generate",
        "--model",
        s(&model),
        "--at",
        "0.5",
        "--frames",
        "400",
    ];
    let mut a = common.to_vec();
    a.extend(["--format", "joint-trajectory", "--out", s(&json)]);
    run(&a);
    let mut a = common.to_vec();
    a.extend(["--time-column", "--out", s(&csv)]);
    run(&a);

    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(v["joint_names"], m["channel_names"]);
    let d = v["joint_names"].as_array().unwrap().len();
    assert_eq!(d, 59);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 400);
    let time = |p: &serde_json::Value| {
        let t = &p["time_from_start"];
        let ns = t["nanosec"].as_u64().unwrap();
        assert!(ns < 1_000_000_000);
        t["sec"].as_u64().unwrap() as f64 + ns as f64 * 1e-9
    };
    // Duration half-way between the high (69/120 s) and the very low punch (65/120 s).
    let duration = 0.5 * (69.0 + 65.0) / 120.0;
    assert_eq!(time(&points[0]), 0.0);
    assert!((time(&points[399]) - duration).abs() < 1e-9);

    // CSV: a time column, then the same positions.
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    assert_eq!(header.len(), d + 1);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 400);
    let pos: Vec<Vec<f64>> = points.iter().map(|p| numbers(&p["positions"])).collect();
    let vel: Vec<Vec<f64>> = points.iter().map(|p| numbers(&p["velocities"])).collect();
    for (i, r) in rows.iter().enumerate() {
        assert!((r[0] - time(&points[i])).abs() < 1e-9, "row {i} time");
        assert_eq!(&r[1..], pos[i].as_slice(), "row {i} positions");
    }
    // Velocities against central differences of the positions.
    let h = duration / 399.0;
    let vmax = vel.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(vmax > 1.0, "largest joint speed {vmax} rad/s");
    let mut worst = 0.0f64;
    for i in 1..399 {
        for j in 0..d {
            let fd = (pos[i + 1][j] - pos[i - 1][j]) / (2.0 * h);
            worst = worst.max((fd - vel[i][j]).abs());
        }
    }
    // (The fastest channel, the right wrist, turns at over 100 rad/s for a few ms: the
    // differences need the fine sampling.)
    assert!(
        worst < 0.01 * vmax,
        "velocity vs differences: {worst} of {vmax}"
    );
    // At rest at the start.
    assert!(vel[0].iter().all(|v| v.abs() < 1e-9));
}

#[test]
fn bad_format_combinations_are_errors_without_files() {
    let dir = tempfile::tempdir().unwrap();
    let model = fit_model(dir.path());
    let cases: [(&[&str], &str, &str); 4] = [
        (
            &["--time-column"],
            "mid.bvh",
            "--time-column applies to CSV",
        ),
        (&["--format", "yaml"], "mid.yaml", "unknown --format 'yaml'"),
        (&[], "mid.json", "--format joint-trajectory"),
        (
            &["--format", "joint-trajectory", "--time-column"],
            "mid.json",
            "--time-column applies to CSV",
        ),
    ];
    for (extra, name, needle) in cases {
        let out_path = dir.path().join(name);
        let out = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
            .args(["generate", "--model", s(&model), "--at", "0.5", "--out"])
            .arg(&out_path)
            .args(extra)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{extra:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{extra:?}: {err}");
        assert!(!out_path.exists(), "{extra:?} left {name}");
    }
}
