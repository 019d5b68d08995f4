//! Sizes a command line or a model file asks for are checked before anything is allocated:
//! `generate --frames 100000000`, `fit --latent-dim 100000`, `fit --inducing 100000000`,
//! `fit --frames 100000000`, `fit --iters 10^11` and model files declaring 10⁹ poses each
//! exit non-zero with one error line, write nothing, and no child process of this test ever
//! reaches 1 GB of resident memory (peak RSS of the children, `getrusage`).

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
}

/// Three 20-frame demonstrations of a 4-D movement as CSV files.
fn demos(dir: &Path) -> Vec<String> {
    (0..3)
        .map(|s| {
            let mut text = String::from("a,b,c,d\n");
            for i in 0..20 {
                let t = i as f64 / 19.0;
                let row: Vec<String> = (0..4)
                    .map(|j| {
                        ((1.0 + 0.3 * s as f64) * (2.0 * t + 0.7 * j as f64).sin()).to_string()
                    })
                    .collect();
                text.push_str(&row.join(","));
                text.push('\n');
            }
            let p = dir.join(format!("d{s}.csv"));
            std::fs::write(&p, text).unwrap();
            p.display().to_string()
        })
        .collect()
}

fn demo_args(files: &[String]) -> Vec<String> {
    files
        .iter()
        .flat_map(|f| ["--demo".to_string(), f.clone()])
        .collect()
}

/// Peak resident memory of every finished child of this process, bytes.
#[cfg(unix)]
fn children_peak_rss() -> u64 {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage writes a complete `rusage` into the pointer it is given.
    let rc = unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, usage.as_mut_ptr()) };
    assert_eq!(rc, 0);
    // SAFETY: initialised by the successful call above.
    let kb = unsafe { usage.assume_init() }.ru_maxrss;
    u64::try_from(kb).unwrap_or(0) * 1024
}

/// Runs the command; checks a non-zero exit, one `error:` line containing every needle and
/// that `out` was not created.
fn check_refused(args: &[String], out: &Path, needles: &[&str]) {
    let res = bin().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&res.stderr);
    assert!(!res.status.success(), "{args:?} succeeded: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: stderr is not one line: {stderr}");
    assert!(lines[0].starts_with("error:"), "{stderr}");
    for n in needles {
        assert!(lines[0].contains(n), "{args:?}: '{n}' not in: {stderr}");
    }
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn oversized_requests_are_refused_in_one_line_without_memory() {
    let dir = tempfile::tempdir().unwrap();
    let files = demos(dir.path());
    let model = dir.path().join("m.json");
    let mut fit = strings(&["fit", "--iters", "20", "--out"]);
    fit.push(model.display().to_string());
    fit.extend(demo_args(&files));
    let res = bin().args(&fit).output().unwrap();
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let m = model.display().to_string();

    let out: PathBuf = dir.path().join("out.csv");
    let o = out.display().to_string();
    let mut gen_args = strings(&["generate", "--model", &m, "--at", "0.5"]);
    gen_args.extend(strings(&["--frames", "100000000", "--out", &o]));
    check_refused(&gen_args, &out, &["100000000 frames", "memory"]);

    let out_model = dir.path().join("new.json");
    let om = out_model.display().to_string();
    for (extra, needles) in [
        (vec!["--latent-dim", "100000"], vec!["latent_dim", "100000"]),
        (
            vec!["--method", "gplvm", "--inducing", "100000000"],
            vec!["inducing_points", "100000000"],
        ),
        (
            vec!["--frames", "100000000"],
            vec!["100000000 frames", "memory"],
        ),
        (vec!["--iters", "100000000000"], vec!["iterations"]),
    ] {
        let mut args = strings(&["fit", "--out", &om]);
        args.extend(demo_args(&files));
        args.extend(strings(&extra));
        check_refused(&args, &out_model, &needles);
    }

    // model files declaring 10^9 poses: in the training lengths, in the training matrix's
    // shape and in the latent model's sequence lengths
    let text = std::fs::read_to_string(&model).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut variants = Vec::new();
    let mut a = v.clone();
    a["training"]["lengths"] = serde_json::json!([1_000_000_000u64, 20, 20]);
    variants.push(("lengths", a));
    let mut b = v.clone();
    b["training"]["y"][1] = serde_json::json!(1_000_000_000u64);
    variants.push(("matrix", b));
    let mut c = v.clone();
    c["latent"]["lengths"] = serde_json::json!([1_000_000_000u64]);
    variants.push(("latent lengths", c));
    for (name, variant) in variants {
        let f = dir
            .path()
            .join(format!("big-{}.json", name.replace(' ', "-")));
        std::fs::write(&f, variant.to_string()).unwrap();
        let args = strings(&[
            "generate",
            "--model",
            &f.display().to_string(),
            "--at",
            "0.5",
        ]);
        let mut args = args;
        args.extend(strings(&["--out", &o]));
        check_refused(&args, &out, &[&f.display().to_string()]);
    }

    #[cfg(unix)]
    {
        let peak = children_peak_rss();
        assert!(peak > 0, "getrusage reports no child memory");
        assert!(
            peak < 1_000_000_000,
            "a child reached {peak} bytes of memory"
        );
    }
}
