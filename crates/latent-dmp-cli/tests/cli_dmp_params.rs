//! `fit --derivatives`, `--basis` and `--formulation`: the DMP's learning parameters from the command line are
//! recorded in the model file and change the learned DMP; invalid ones are refused before
//! fitting, and no file is written.

use crate::common;
use common::{run, s};

use latent_dmp::data::read_trajectory;
use latent_dmp::dmp::{Derivatives, DmpParams, Formulation};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Three smooth two-channel demonstrations of 30 poses.
fn write_demos(dir: &Path) -> Vec<PathBuf> {
    (0..3)
        .map(|k| {
            let a = 1.0 + 0.4 * k as f64;
            let p = dir.join(format!("d{k}.csv"));
            let mut text = String::from("q0,q1\n");
            for i in 0..30 {
                let t = i as f64 / 29.0;
                text.push_str(&format!("{},{}\n", (a * 2.0 * t).sin(), a * t * t));
            }
            std::fs::write(&p, text).unwrap();
            p
        })
        .collect()
}

fn fit(demos: &[PathBuf], out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args: Vec<&str> = vec!["fit", "--method", "pca", "--latent-dim", "2"];
    for d in demos {
        args.extend(["--demo", s(d)]);
    }
    args.extend(extra);
    args.extend(["--out", s(out)]);
    Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
        .args(&args)
        .output()
        .unwrap()
}

fn dmp_of(model: &Path) -> DmpParams {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(model).unwrap()).unwrap();
    serde_json::from_value(v["provenance"]["dmp"].clone()).unwrap()
}

#[test]
fn derivative_estimator_and_basis_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let demos = write_demos(dir.path());
    let (plain, fd7) = (dir.path().join("plain.json"), dir.path().join("fd7.json"));
    assert!(fit(&demos, &plain, &[]).status.success());
    assert!(
        fit(&demos, &fd7, &["--derivatives", "fd7", "--basis", "15"])
            .status
            .success()
    );
    assert_eq!(dmp_of(&plain), DmpParams::default());
    let got = dmp_of(&fd7);
    assert_eq!(got.derivatives, Derivatives::FiniteDifference { points: 7 });
    assert_eq!(got.n_basis, 15);
    assert_eq!(
        got,
        DmpParams {
            derivatives: Derivatives::FiniteDifference { points: 7 },
            n_basis: 15,
            ..DmpParams::default()
        }
    );
    // the learned DMP differs, so the generated movements do
    let generated = |model: &Path, name: &str| {
        let out = dir.path().join(name);
        run(&[
            "generate",
            "--model",
            s(model),
            "--at",
            "0.5",
            "--out",
            s(&out),
        ]);
        read_trajectory(&out).unwrap().data
    };
    let (a, b) = (generated(&plain, "a.csv"), generated(&fd7, "b.csv"));
    let shape = a.shape();
    assert_eq!(shape, b.shape());
    assert!((a - b).abs().max() > 1e-9);
    // The Hoffmann transformation system, recorded in the model file (Table I, the
    // default, is written without the field).
    let hoffmann = dir.path().join("hoffmann.json");
    assert!(
        fit(&demos, &hoffmann, &["--formulation", "hoffmann"])
            .status
            .success()
    );
    assert_eq!(dmp_of(&hoffmann).formulation, Formulation::Hoffmann);
    assert!(
        !std::fs::read_to_string(&plain)
            .unwrap()
            .contains("formulation")
    );
    let c = generated(&hoffmann, "c.csv");
    assert_eq!(c.shape(), shape);

    for (extra, message) in [
        (["--derivatives", "fd2"], "derivatives.points"),
        (
            ["--derivatives", "wiggle"],
            "unknown derivative estimator 'wiggle'",
        ),
        (["--basis", "0"], "n_basis"),
        (
            ["--formulation", "pastor"],
            "unknown DMP formulation 'pastor'",
        ),
    ] {
        let bad = dir.path().join("bad.json");
        let out = fit(&demos, &bad, &extra);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{extra:?} succeeded");
        assert!(err.contains(message), "{extra:?}: {err}");
        assert!(!bad.exists(), "{extra:?} wrote a model file");
    }
}
