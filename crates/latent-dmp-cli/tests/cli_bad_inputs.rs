//! Bad inputs: each gives a non-zero exit, one error line on stderr naming the problem, and
//! no output file (a pre-existing output file is left unchanged).

use crate::common;
use common::data;

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

fn asf() -> String {
    data().join("cmu/13.asf").display().to_string()
}

fn amc() -> String {
    data().join("cmu/13_17.amc").display().to_string()
}

/// A small valid model (PCA on the three training punches), fitted once.
fn model() -> &'static PathBuf {
    static M: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &M.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("model.json");
        let out = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
            .args([
                "fit",
                "--asf",
                &asf(),
                "--amc",
                &amc(),
                "--segment",
                "2578:2647",
                "--segment",
                "348:405",
                "--segment",
                "3905:3970",
                "--frames",
                "33",
                "--method",
                "pca",
                "--out",
            ])
            .arg(&p)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (dir, p)
    })
    .1
}

/// Runs `args` (with `--out <out>` appended when `out` is given) twice: without an output
/// file, and with a pre-existing one. Checks the exit code, that stderr is one line
/// starting with `error:` and containing every `needle`, and that the output is untouched.
fn check_fails(args: &[String], out_name: Option<&str>, needles: &[&str]) {
    for pre_existing in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let out = out_name.map(|n| dir.path().join(n));
        if let (Some(o), true) = (&out, pre_existing) {
            std::fs::write(o, b"previous content").unwrap();
        }
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_latent-dmp"));
        cmd.args(args);
        if let Some(o) = &out {
            cmd.arg("--out").arg(o);
        }
        let res = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&res.stderr);
        assert!(!res.status.success(), "{args:?} succeeded");
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(
            lines.len(),
            1,
            "{args:?}: stderr is not one line:\n{stderr}"
        );
        assert!(lines[0].starts_with("error: "), "{}", lines[0]);
        for n in needles {
            assert!(
                lines[0].contains(n),
                "{args:?}: {n:?} not in {:?}",
                lines[0]
            );
        }
        if let Some(o) = &out {
            if pre_existing {
                assert_eq!(std::fs::read(o).unwrap(), b"previous content");
            } else {
                assert!(!o.exists(), "{} was created", o.display());
            }
            let names: Vec<String> = std::fs::read_dir(dir.path())
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            let expected = usize::from(pre_existing);
            assert_eq!(names.len(), expected, "left in the folder: {names:?}");
        }
    }
}

fn v(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

fn fit_args(extra: &[&str]) -> Vec<String> {
    let mut a = v(&["fit", "--asf", &asf(), "--amc", &amc()]);
    a.extend(v(extra));
    a
}

#[test]
fn missing_files() {
    check_fails(
        &v(&[
            "fit",
            "--asf",
            "/no/such/13.asf",
            "--amc",
            &amc(),
            "--segment",
            "1:50",
        ]),
        Some("m.json"),
        &["/no/such/13.asf", "no such file"],
    );
    check_fails(
        &v(&["fit", "--demo", "/no/such/demo.csv"]),
        Some("m.json"),
        &["/no/such/demo.csv"],
    );
    check_fails(
        &v(&["generate", "--model", "/no/such/model.json", "--at", "0.5"]),
        Some("g.csv"),
        &["/no/such/model.json"],
    );
    check_fails(
        &v(&["view", "--model", "/no/such/model.json"]),
        Some("v.html"),
        &["/no/such/model.json"],
    );
}

#[test]
fn malformed_trajectory_file_names_file_and_line() {
    let ragged = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../latent-dmp/tests/bad_inputs/csv_ragged.csv"
    ));
    check_fails(
        &v(&["fit", "--demo", ragged.to_str().unwrap(), "--method", "pca"]),
        Some("m.json"),
        &["csv_ragged.csv:"],
    );
}

#[test]
fn segments_outside_the_trial() {
    check_fails(
        &fit_args(&[
            "--segment",
            "2578:2647",
            "--segment",
            "4800:4900",
            "--frames",
            "33",
        ]),
        Some("m.json"),
        &["13_17.amc", "4800:4900", "1..=4840"],
    );
    check_fails(
        &fit_args(&["--segment", "50:20"]),
        Some("m.json"),
        &["invalid segment '50:20'"],
    );
}

#[test]
fn unequal_lengths_without_frames() {
    check_fails(
        &fit_args(&["--segment", "2578:2647", "--segment", "348:405"]),
        Some("m.json"),
        &["different lengths", "[35, 29]", "--frames"],
    );
}

#[test]
fn model_of_another_format_version() {
    let text = std::fs::read_to_string(model()).unwrap();
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    value["format_version"] = serde_json::json!(7);
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join("old.json");
    std::fs::write(&old, value.to_string()).unwrap();
    let old = old.to_str().unwrap();
    check_fails(
        &v(&["generate", "--model", old, "--at", "0.5"]),
        Some("g.amc"),
        &["old.json", "format_version 7", "reads 1"],
    );
    check_fails(
        &v(&["evaluate", "--model", old]),
        None,
        &["old.json", "format_version 7"],
    );
    let garbage = dir.path().join("garbage.json");
    std::fs::write(&garbage, "{\"format_version\": 1, \"latent\": 3}").unwrap();
    check_fails(
        &v(&["view", "--model", garbage.to_str().unwrap()]),
        Some("v.html"),
        &["garbage.json", "not a latent-dmp model"],
    );
}

#[test]
fn lambda_outside_the_unit_interval() {
    let m = model().to_str().unwrap().to_string();
    check_fails(
        &v(&["generate", "--model", &m, "--at", "1.5"]),
        Some("g.csv"),
        &["1.5", "outside [0, 1]", "--extrapolate"],
    );
    check_fails(
        &v(&["generate", "--model", &m, "--at", "0.5,-0.25"]),
        Some("g.csv"),
        &["-0.25", "outside [0, 1]"],
    );
    // With --extrapolate it works.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let st = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
        .args([
            "generate",
            "--model",
            &m,
            "--at",
            "1.5",
            "--extrapolate",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success() && out.exists());
}

#[test]
fn other_bad_requests() {
    let m = model().to_str().unwrap().to_string();
    check_fails(
        &v(&[
            "generate",
            "--model",
            &m,
            "--between",
            "0",
            "5",
            "--at",
            "0.5",
        ]),
        Some("g.csv"),
        &["demonstration 5 does not exist"],
    );
    check_fails(
        &v(&["generate", "--model", &m, "--at", "0.5"]),
        Some("g.xyz"),
        &["unknown output format '.xyz'"],
    );
    check_fails(
        &v(&["generate", "--model", &m, "--hand-height", "3.0"]),
        Some("g.csv"),
        &["task value 3", "outside the demonstrated range"],
    );
    check_fails(
        &v(&["generate", "--model", &m, "--z0", "1,2,3", "--goal", "1,2"]),
        Some("g.csv"),
        &["latent start z0", "expected 2, found 3"],
    );
}

#[test]
fn unknown_method_and_init_names() {
    check_fails(
        &fit_args(&["--segment", "2578:2647", "--method", "magic"]),
        Some("m.json"),
        &["unknown method 'magic'", "ss-gplvm"],
    );
    check_fails(
        &fit_args(&["--segment", "2578:2647", "--init", "guess"]),
        Some("m.json"),
        &["unknown initialisation 'guess'", "isomap"],
    );
    check_fails(
        &fit_args(&["--segment", "2578:2647", "--template", "zigzag"]),
        Some("m.json"),
        &["unknown template 'zigzag'"],
    );
    check_fails(
        &fit_args(&["--segment", "2578:2647", "--sequence-prior", "free"]),
        Some("m.json"),
        &["unknown sequence prior 'free'", "task-aligned"],
    );
}

#[test]
fn inducing_points_without_a_sparse_form_or_out_of_range() {
    check_fails(
        &fit_args(&[
            "--segment",
            "2578:2647",
            "--method",
            "gpdm",
            "--inducing",
            "10",
        ]),
        Some("m.json"),
        &["available for gplvm and ss-gplvm", "not for gpdm"],
    );
    check_fails(
        &fit_args(&["--segment", "2578:2647", "--inducing", "0"]),
        Some("m.json"),
        &["inducing_points = 0", "at least 1"],
    );
    check_fails(
        &fit_args(&["--segment", "2578:2647", "--inducing", "1000"]),
        Some("m.json"),
        &["inducing points", "1000"],
    );
}

#[test]
fn help_shows_examples_for_each_command() {
    for cmd in ["fit", "generate", "evaluate", "view"] {
        let out = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
            .args([cmd, "--help"])
            .output()
            .unwrap();
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains("Examples:") && text.contains(&format!("latent-dmp {cmd} ")),
            "{cmd}: {text}"
        );
    }
}

#[test]
fn one_demonstration_for_the_sequence_prior() {
    check_fails(
        &fit_args(&["--segment", "2578:2647", "--frames", "33"]),
        Some("m.json"),
        &[
            "simple sequence prior needs at least 2 demonstrations, found 1",
            "gplvm or joint",
        ],
    );
}

#[test]
fn negative_numbers_reach_the_library() {
    let m = model().to_str().unwrap().to_string();
    check_fails(
        &v(&["generate", "--model", &m, "--at", "0.5", "--tau", "-1"]),
        Some("g.csv"),
        &["invalid tau = -1"],
    );
    check_fails(
        &fit_args(&[
            "--segment",
            "2578:2647",
            "--segment",
            "348:405",
            "--frames",
            "33",
            "--sigma2",
            "-1",
        ]),
        Some("m.json"),
        &["invalid sigma2 = -1"],
    );
}

/// The options that are keywords of the Python API have their names (the older CLI
/// spellings stay as aliases).
#[test]
fn option_names_are_the_python_keywords() {
    let help = |cmd: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
            .args([cmd, "--help"])
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let fit = help("fit");
    assert!(
        fit.contains("--iterations <N>") && fit.contains("[alias: --iters]"),
        "{fit}"
    );
    assert!(fit.contains("[alias: --task-values]"), "{fit}");
    let evaluate = help("evaluate");
    assert!(
        evaluate.contains("--fit-iterations <N>") && evaluate.contains("[alias: --fit-iters]"),
        "{evaluate}"
    );
    assert!(help("generate").contains("-n, --frames <N>"));
    // both spellings parse: the run gets as far as the method name
    for spelling in ["--iterations", "--iters"] {
        check_fails(
            &fit_args(&["--segment", "2578:2647", spelling, "5", "--method", "magic"]),
            Some("m.json"),
            &["unknown method 'magic'"],
        );
    }
    let m = model().to_str().unwrap().to_string();
    for spelling in ["--fit-iterations", "--fit-iters"] {
        let out = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
            .args(["evaluate", "--model", &m, spelling, "5", "--json"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{spelling}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
