//! End to end through the built binary: fit the three training punches, generate at λ = 0.5
//! to AMC and BVH, re-read both with the project's readers and check the punch height;
//! evaluate on the four other left jabs; several λ, CSV/NPY output, a BVH-recorded model and
//! a joint-trajectory model; a sparse model.

use crate::common;
use common::{data, run, s};

use latent_dmp::data::punches::Hand;
use latent_dmp::data::{
    FkOptions, FrameWindow, load_punch_set, motion_to_bvh, peak_wrist_height, read_amc, read_asf,
    read_bvh, read_trajectory, save_bvh,
};
use std::path::Path;

fn segments(which: &str) -> Vec<String> {
    let set = load_punch_set(data().join("punches.json")).unwrap();
    let list = match which {
        "training" => set.training,
        _ => set.left_jabs,
    };
    list.iter()
        .map(|p| format!("{}:{}", p.window.start, p.window.end))
        .collect()
}

fn mocap_args(which: &str) -> Vec<String> {
    common::mocap_args(&segments(which))
}

/// Peak height of the left wrist above the left shoulder in a BVH file (joints `lhand`
/// and `lhumerus` of a file converted from the CMU skeleton).
fn bvh_peak_height(p: &Path) -> f64 {
    let b = read_bvh(p).unwrap();
    let (hand, shoulder) = (
        b.joint_index("lhand").unwrap(),
        b.joint_index("lhumerus").unwrap(),
    );
    (0..b.n_frames())
        .map(|i| {
            let (pos, _) = b.forward(b.frame(i)).unwrap();
            pos[hand].y - pos[shoulder].y
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn fit_generate_reread_and_evaluate_punches() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("punches.json");
    let mut fit: Vec<String> = vec!["fit".into()];
    fit.extend(mocap_args("training"));
    fit.extend(
        [
            "--frames",
            "33",
            "--iters",
            "50",
            "--seed",
            "1",
            "--out",
            s(&model),
        ]
        .map(String::from),
    );
    run(&fit.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(model.exists());

    let amc = dir.path().join("mid.amc");
    let bvh = dir.path().join("mid.bvh");
    for out in [&amc, &bvh] {
        run(&[
            "generate",
            "--model",
            s(&model),
            "--between",
            "0",
            "2",
            "--at",
            "0.5",
            "--out",
            s(out),
        ]);
    }

    // Heights of the recorded high (0) and very low (2) punches, from the raw recording.
    let skel = read_asf(data().join("cmu/13.asf")).unwrap();
    let rec = read_amc(data().join("cmu/13_17.amc"), &skel).unwrap();
    let pos = rec.positions(&skel, FkOptions::default()).unwrap();
    let set = load_punch_set(data().join("punches.json")).unwrap();
    let height = |w: FrameWindow| peak_wrist_height(&skel, &pos, Hand::L, w).unwrap().1;
    let (high, very_low) = (
        height(set.training[0].window),
        height(set.training[2].window),
    );
    assert!(high > very_low);

    // Re-read the AMC with the project's reader.
    let m = read_amc(&amc, &skel).unwrap();
    assert_eq!(m.n_frames(), 33);
    let p = m.positions(&skel, FkOptions::default()).unwrap();
    let w = FrameWindow::new(m.first_frame, m.last_frame()).unwrap();
    let h_amc = peak_wrist_height(&skel, &p, Hand::L, w).unwrap().1;
    assert!(
        h_amc < high && h_amc > very_low,
        "{very_low} < {h_amc} < {high}"
    );
    // The BVH holds the same movement.
    let h_bvh = bvh_peak_height(&bvh);
    assert!((h_bvh - h_amc).abs() < 1e-6, "BVH {h_bvh} vs AMC {h_amc}");
    let b = read_bvh(&bvh).unwrap();
    assert_eq!(b.n_frames(), 33);
    assert!(b.frame_time > 0.005 && b.frame_time < 0.05);

    // Evaluate on the other straight left jabs.
    let mut ev: Vec<String> = vec!["evaluate".into(), "--model".into(), s(&model).into()];
    ev.extend(mocap_args("left_jabs").into_iter().skip(2)); // the model's skeleton
    ev.push("--json".into());
    let out = run(&ev.iter().map(String::as_str).collect::<Vec<_>>());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON output");
    for key in ["e_r", "e_m_ls", "e_m_js"] {
        for stat in ["mean", "std"] {
            let x = v[key][stat].as_f64().unwrap_or(f64::NAN);
            assert!(x.is_finite() && x >= 0.0, "{key}.{stat} = {x}");
        }
    }
    let new = v["new"].as_array().expect("new demonstrations");
    assert_eq!(new.len(), 4);
    let peaks = ["3449:3525", "2020:2096", "4423:4477", "1172:1241"];
    for (n, seg) in new.iter().zip(peaks) {
        assert_eq!(n["segment"], seg);
        assert!(n["source"].as_str().unwrap().ends_with("13_17.amc"));
        for key in [
            "e_m_js",
            "e_fit_js",
            "e_task_js",
            "copy_nearest_js",
            "joint_dmp_js",
            "point_rmse_cm",
            "fit_point_rmse_cm",
            "copy_nearest_point_rmse_cm",
            "task_peak_error_cm",
            "task_realism",
            "mean_demo_js",
            "mean_demo_point_rmse_cm",
            "nearest_task_copy_js",
            "nearest_task_copy_point_rmse_cm",
            "blend_js",
            "blend_point_rmse_cm",
            "calibrated_blend_js",
            "calibrated_blend_point_rmse_cm",
            "calibrated_blend_task_error_cm",
            "calibrated_blend_realism",
            "registered_blend_js",
            "registered_blend_point_rmse_cm",
            "registered_blend_task_error_cm",
            "registered_blend_realism",
            "joint_dmp_realism",
        ] {
            let x = n[key].as_f64().unwrap_or(f64::NAN);
            assert!(x.is_finite() && x >= 0.0, "{seg}: {key} = {}", n[key]);
        }
        assert!(n["e_fit_js"].as_f64() <= n["e_m_js"].as_f64());
    }

    // The table names every way and baseline.
    let mut table = ev.clone();
    table.pop();
    let out = run(&table.iter().map(String::as_str).collect::<Vec<_>>());
    let text = String::from_utf8(out.stdout).unwrap();
    for word in [
        "e_r",
        "endpoint",
        "best-fit",
        "task",
        "copy",
        "joint-DMP",
        "3449:3525",
    ] {
        assert!(text.contains(word), "{word} missing in\n{text}");
    }
}

#[test]
fn several_lambdas_and_trajectory_formats() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.json");
    let mut fit: Vec<String> = vec!["fit".into()];
    fit.extend(mocap_args("training"));
    fit.extend(["--frames", "33", "--iters", "30", "--out", s(&model)].map(String::from));
    run(&fit.iter().map(String::as_str).collect::<Vec<_>>());
    let out = dir.path().join("p.csv");
    run(&[
        "generate",
        "--model",
        s(&model),
        "--at",
        "0,0.5",
        "--at",
        "1",
        "--frames",
        "40",
        "--out",
        s(&out),
    ]);
    assert!(!out.exists());
    for l in ["0", "0.5", "1"] {
        let f = dir.path().join(format!("p.lambda-{l}.csv"));
        let t = read_trajectory(&f).unwrap();
        assert_eq!(t.data.shape(), (40, 59));
        assert_eq!(t.names.unwrap()[0], "root.yaw");
    }
    let npy = dir.path().join("h.npy");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let h0 = v["demos"][0]["task_value"].as_f64().unwrap();
    let h1 = v["demos"][1]["task_value"].as_f64().unwrap();
    let h = format!("{}", 0.5 * (h0 + h1));
    run(&[
        "generate",
        "--model",
        s(&model),
        "--hand-height",
        &h,
        "--tau",
        "2",
        "--out",
        s(&npy),
    ]);
    assert_eq!(read_trajectory(&npy).unwrap().data.shape(), (33, 59));
    task_values_are_reported_and_misses_warn(&model, &v, dir.path());
    let z = dir.path().join("z.csv");
    let (z0, g) = (&v["demos"][1]["z0"], &v["demos"][2]["g"]);
    run(&[
        "generate",
        "--model",
        s(&model),
        "--z0",
        &format!("{},{}", z0[0], z0[1]),
        "--goal",
        &format!("{},{}", g[0], g[1]),
        "--out",
        s(&z),
    ]);
    assert_eq!(read_trajectory(&z).unwrap().data.nrows(), 33);
}

#[test]
fn bvh_recording_and_trajectory_files_fit_and_generate() {
    let dir = tempfile::tempdir().unwrap();
    // A BVH recording of frames 300..=4000 of the trial, converted with the library.
    let skel = read_asf(data().join("cmu/13.asf")).unwrap();
    let rec = read_amc(data().join("cmu/13_17.amc"), &skel)
        .unwrap()
        .window(300, 4000)
        .unwrap();
    let bvh = dir.path().join("rec.bvh");
    save_bvh(
        &bvh,
        &motion_to_bvh(&skel, &rec, 1.0 / 120.0, FkOptions::default()).unwrap(),
    )
    .unwrap();
    let model = dir.path().join("bvh.json");
    let set = load_punch_set(data().join("punches.json")).unwrap();
    let mut fit: Vec<String> = vec!["fit".into(), "--bvh".into(), s(&bvh).into()];
    for p in &set.training {
        fit.push("--segment".into());
        fit.push(format!("{}:{}", p.window.start - 299, p.window.end - 299));
    }
    fit.extend(["--frames", "33", "--iters", "30", "--out", s(&model)].map(String::from));
    run(&fit.iter().map(String::as_str).collect::<Vec<_>>());
    let out = dir.path().join("mid.bvh");
    run(&[
        "generate",
        "--model",
        s(&model),
        "--at",
        "0.5",
        "--out",
        s(&out),
    ]);
    let h = bvh_peak_height(&out);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let (h0, h2) = (
        v["demos"][0]["task_value"].as_f64().unwrap(),
        v["demos"][2]["task_value"].as_f64().unwrap(),
    );
    assert!(h < h0 && h > h2, "{h2} < {h} < {h0}");

    // Joint-trajectory files (the generated CSVs of the BVH model) with PCA.
    let mut demo_args = vec!["fit".to_string()];
    for l in ["0", "0.5", "1"] {
        let f = dir.path().join(format!("t.lambda-{l}.csv"));
        demo_args.push("--demo".into());
        demo_args.push(s(&f).into());
    }
    run(&[
        "generate",
        "--model",
        s(&model),
        "--at",
        "0,0.5,1",
        "--out",
        s(&dir.path().join("t.csv")),
    ]);
    let pca = dir.path().join("pca.json");
    demo_args.extend(["--method", "pca", "--out", s(&pca)].map(String::from));
    run(&demo_args.iter().map(String::as_str).collect::<Vec<_>>());
    let out = dir.path().join("pca.csv");
    run(&[
        "generate",
        "--model",
        s(&pca),
        "--at",
        "0.3",
        "--out",
        s(&out),
    ]);
    assert_eq!(read_trajectory(&out).unwrap().data.nrows(), 33);
}

#[test]
fn sparse_model_fits_generates_and_evaluates_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("sparse.json");
    let mut fit: Vec<String> = vec!["fit".into()];
    fit.extend(mocap_args("training"));
    fit.extend(
        [
            "--frames",
            "33",
            "--iters",
            "40",
            "--inducing",
            "30",
            "--out",
            s(&model),
        ]
        .map(String::from),
    );
    let out = run(&fit.iter().map(String::as_str).collect::<Vec<_>>());
    let summary = String::from_utf8_lossy(&out.stderr);
    assert!(summary.contains("sparse, 30 inducing points"), "{summary}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(v["latent"]["kind"], "sparse-gplvm");
    assert_eq!(v["provenance"]["spec"]["inducing_points"], 30);
    let bvh = dir.path().join("mid.bvh");
    run(&[
        "generate",
        "--model",
        s(&model),
        "--between",
        "0",
        "2",
        "--at",
        "0.5",
        "--out",
        s(&bvh),
    ]);
    assert_eq!(read_bvh(&bvh).unwrap().n_frames(), 33);
    // one new jab: the recording and its first segment, the model's skeleton
    let mut eval: Vec<String> = vec!["evaluate".into(), "--model".into(), s(&model).into()];
    eval.extend(mocap_args("left_jabs").into_iter().skip(2).take(4));
    eval.push("--json".into());
    let out = run(&eval.iter().map(String::as_str).collect::<Vec<_>>());
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON output");
    let new = r["new"].as_array().unwrap();
    assert_eq!(new.len(), 1);
    assert_eq!(new[0]["projection"], "sparse-gplvm-projection");
}

/// `generate` reports the measured task value (stderr and `--json`); a height the model's
/// movements do not reach is refused with the reachable range, even with `--extrapolate`;
/// a miss of more than 1 cm (the plain task map of older model files) warns, and fails
/// under `--strict`.
fn task_values_are_reported_and_misses_warn(model: &Path, v: &serde_json::Value, dir: &Path) {
    let gen_ = |m: &Path, extra: &[&str]| {
        let out = dir.join("t.npy");
        let mut args = vec!["generate", "--model", s(m), "--out", s(&out)];
        args.extend_from_slice(extra);
        std::process::Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
            .args(&args)
            .output()
            .unwrap()
    };
    let h0 = v["demos"][0]["task_value"].as_f64().unwrap();
    let h2 = v["demos"][2]["task_value"].as_f64().unwrap();
    let mid = format!("{}", 0.5 * (h0 + h2));
    let o = gen_(model, &["--task", &mid, "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let got = info["movements"][0]["task_value"].as_f64().unwrap();
    assert!((got - 0.5 * (h0 + h2)).abs() < 1e-6, "{got}");
    assert_eq!(
        info["movements"][0]["requested_task"].as_f64(),
        Some(0.5 * (h0 + h2))
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("measured task value {got} (requested {mid})")),
        "{err}"
    );
    // far above any reach, even extrapolating: refused, not the highest demonstration
    let o = gen_(model, &["--hand-height", "5", "--extrapolate"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("task value 5 cannot be reached"),
        "{err}"
    );
    assert!(err.contains("the model's movements reach"), "{err}");
    // the plain task map misses: a warning, or a failure under --strict
    let mut plain = v.clone();
    plain["task"]["mode"] = serde_json::json!("interpolated");
    let pm = dir.join("plain.json");
    std::fs::write(&pm, plain.to_string()).unwrap();
    let mut misses = 0;
    for k in 1..10 {
        let h = format!("{}", h2 + (h0 - h2) * k as f64 / 10.0);
        let o = gen_(&pm, &["--task", &h, "--json"]);
        assert!(o.status.success());
        let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let e = info["movements"][0]["task_error"].as_f64().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let strict = gen_(&pm, &["--task", &h, "--strict"]);
        if e > 0.01 {
            misses += 1;
            assert!(
                err.contains("warning: the generated movement's task value is"),
                "{err}"
            );
            assert!(err.contains(&format!("not the requested {h}")), "{err}");
            let serr = String::from_utf8_lossy(&strict.stderr);
            assert!(
                !strict.status.success() && serr.contains(&format!("not the requested {h}")),
                "{serr}"
            );
        } else {
            assert!(!err.contains("warning"), "{err}");
            assert!(strict.status.success());
        }
    }
    assert!(
        misses > 0,
        "the plain task map met every height: nothing was checked"
    );
}
