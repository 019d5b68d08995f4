//! `fit --register`: demonstrations registered in time before the fit, recorded in the model
//! file; a landmark the demonstrations cannot give, or an unknown name, is refused before
//! fitting and no file is written.

use crate::common;
use common::s;

use latent_dmp::pipeline::LatentDmpModel;
use latent_dmp::pipeline::registration::{Registration, peak_speed_landmarks};
use nalgebra::DMatrix;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Three smooth two-channel steps of 41 poses, fastest at 25 %, 45 % and 70 %.
fn write_demos(dir: &Path) -> Vec<PathBuf> {
    [0.25, 0.45, 0.7]
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let p = dir.join(format!("d{k}.csv"));
            let mut text = String::from("q0,q1\n");
            for i in 0..41 {
                let u = i as f64 / 40.0;
                let x = ((u - c) / 0.08).tanh();
                text.push_str(&format!("{},{}\n", x, 0.5 * x + 0.1 * k as f64));
            }
            std::fs::write(&p, text).unwrap();
            p
        })
        .collect()
}

fn latent_dmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
        .args(args)
        .output()
        .unwrap()
}

fn fit_csv(demos: &[PathBuf], out: &Path, register: &str) -> Output {
    let mut args: Vec<&str> = vec!["fit", "--method", "pca", "--register", register];
    for d in demos {
        args.extend(["--demo", s(d)]);
    }
    args.extend(["--out", s(out)]);
    latent_dmp(&args)
}

#[test]
fn peak_speed_registers_joint_trajectories_and_the_model_file_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let demos = write_demos(dir.path());
    let out = dir.path().join("m.json");
    let o = fit_csv(&demos, &out, "peak-speed");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let model = LatentDmpModel::load(&out).unwrap();
    assert_eq!(model.provenance.registration, Registration::PeakSpeed);
    let seqs: Vec<DMatrix<f64>> = (0..3).map(|k| model.training.sequence(k)).collect();
    let l = peak_speed_landmarks(&seqs).unwrap();
    assert!(l.iter().all(|x| (x - l[0]).abs() < 0.05), "{l:?}");
    // without the option: not registered, the fastest moments where they were
    let plain = dir.path().join("plain.json");
    assert!(fit_csv(&demos, &plain, "none").status.success());
    let model = LatentDmpModel::load(&plain).unwrap();
    assert_eq!(model.provenance.registration, Registration::None);
    let seqs: Vec<DMatrix<f64>> = (0..3).map(|k| model.training.sequence(k)).collect();
    let l = peak_speed_landmarks(&seqs).unwrap();
    assert!(l[2] - l[0] > 0.4, "{l:?}");
}

#[test]
fn extension_without_a_hand_and_unknown_names_are_refused_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let demos = write_demos(dir.path());
    for (name, expect) in [
        ("extension", "task function's point"),
        ("start", "none, extension, peak-speed"),
    ] {
        let out = dir.path().join(format!("{name}.json"));
        let o = fit_csv(&demos, &out, name);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(expect), "{name}: {err}");
        assert!(!out.exists(), "{name}: a model file was written");
    }
}

#[test]
fn punches_registered_at_full_extension() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("punches.json");
    let mocap = common::mocap_args(&["2578:2647", "348:405", "3905:3970", "2020:2096"]);
    let mut args = vec!["fit"];
    args.extend(common::strs(&mocap));
    args.extend([
        "--frames",
        "33",
        "--method",
        "pca",
        "--register",
        "extension",
        "--out",
        s(&out),
    ]);
    let o = latent_dmp(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let model = LatentDmpModel::load(&out).unwrap();
    assert_eq!(model.provenance.registration, Registration::Extension);
    // the model still serves a task request
    let g = dir.path().join("g.csv");
    let h = model.task.as_ref().unwrap().range();
    let mid = format!("{}", 0.5 * (h.0 + h.1));
    common::run(&[
        "generate",
        "--model",
        s(&out),
        "--hand-height",
        &mid,
        "--out",
        s(&g),
    ]);
    assert!(g.exists());
}
