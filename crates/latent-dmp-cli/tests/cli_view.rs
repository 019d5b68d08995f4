//! `latent-dmp view`: the page is written and holds the scene (skeleton model with generated
//! inputs, joint-trajectory model as a generic chain), and in headless Chromium a fitted
//! punch model's page draws without console errors on a non-blank canvas.
//!
//! The Chromium case is skipped (with a message) when `/usr/bin/chromium` is absent; set
//! `LATENT_DMP_CHROMIUM` to use another binary.

use crate::common;
use common::{body_attribute, chromium, run, s};

use latent_dmp_cli::viewer::{SCENE_ELEMENT_ID, ViewerScene};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn fit_punches(dir: &Path) -> PathBuf {
    let model = dir.join("punches.json");
    let mocap = common::mocap_args(&["2578:2647", "348:405", "3905:3970"]);
    let mut args = vec!["fit"];
    args.extend(common::strs(&mocap));
    args.extend(["--frames", "33", "--iters", "50", "--out", s(&model)]);
    run(&args);
    model
}

/// The scene embedded in a page.
fn scene_of(html: &str) -> ViewerScene {
    let open = format!("id=\"{SCENE_ELEMENT_ID}\"");
    let start = html.find(&open).expect("scene element");
    let from = start + html[start..].find('>').unwrap() + 1;
    let to = from + html[from..].find("</script>").unwrap();
    // render_html escapes '<' inside the JSON as \u003c, which JSON decodes.
    serde_json::from_str(&html[from..to]).expect("scene JSON")
}

#[test]
fn view_writes_the_scene_of_a_punch_model() {
    let dir = tempfile::tempdir().unwrap();
    let model = fit_punches(dir.path());
    let amc = dir.path().join("mid.amc");
    let bvh = dir.path().join("mid.bvh");
    let csv = dir.path().join("mid.csv");
    for out in [&amc, &bvh, &csv] {
        run(&[
            "generate",
            "--model",
            s(&model),
            "--at",
            "0.5",
            "--out",
            s(out),
        ]);
    }
    let page = dir.path().join("page.html");
    run(&[
        "view",
        "--model",
        s(&model),
        "--input",
        s(&amc),
        "--input",
        s(&bvh),
        "--input",
        s(&csv),
        "--at",
        "0,0.5,1",
        "--out",
        s(&page),
    ]);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    let scene = scene_of(&html);
    scene.validate().unwrap();
    // 3 demonstrations, 3 generated at λ, 3 inputs
    assert_eq!(scene.clips.len(), 9);
    assert_eq!(scene.joint_names.len(), 31);
    assert!(scene.joint_names.iter().any(|n| n == "lhand"));
    assert!(scene.clips.iter().any(|c| c.name.starts_with("λ = 0.5")));
    let latent = scene.latent.as_ref().unwrap();
    assert_eq!(latent.points.len(), 99);
    assert_eq!(latent.trajectories.len(), 3);
    // The three inputs are the λ = 0.5 movement: equal frames (up to the page's rounding).
    let by_name = |n: &str| scene.clips.iter().find(|c| c.name == n).unwrap();
    let generated = scene
        .clips
        .iter()
        .find(|c| c.name.starts_with("λ = 0.5"))
        .unwrap();
    for input in ["mid.amc", "mid.bvh", "mid.csv"] {
        let c = by_name(input);
        assert_eq!(c.frames.len(), generated.frames.len());
        for (a, b) in c
            .frames
            .iter()
            .flatten()
            .zip(generated.frames.iter().flatten())
        {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 2e-4, "{input}: {a:?} vs {b:?}");
            }
        }
    }
}

#[test]
fn joint_trajectory_models_show_a_chain_and_the_latent_plot() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["fit".to_string()];
    for k in 0..3 {
        let f = dir.path().join(format!("d{k}.csv"));
        let mut text = String::from("a,b,c\n");
        for i in 0..20 {
            let t = i as f64 / 19.0;
            let amp = 1.0 + 0.2 * k as f64;
            text += &format!(
                "{},{},{}\n",
                amp * (3.0 * t).sin(),
                t * amp,
                (2.0 * t).cos() * 0.5
            );
        }
        std::fs::write(&f, text).unwrap();
        args.push("--demo".into());
        args.push(s(&f).into());
    }
    let model = dir.path().join("m.json");
    args.extend(["--iters", "30", "--out", s(&model)].map(String::from));
    run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let page = dir.path().join("v.html");
    run(&["view", "--model", s(&model), "--out", s(&page)]);
    let scene = scene_of(&std::fs::read_to_string(&page).unwrap());
    assert_eq!(
        serde_json::to_value(scene.kind).unwrap(),
        serde_json::json!("arm")
    );
    assert_eq!(scene.joint_names.len(), 4); // 3 links
    assert_eq!(scene.clips.len(), 3 + 5);
    assert_eq!(scene.latent.unwrap().points.len(), 60);
}

/// Headless Chromium on `page` with `extra` arguments; (stdout, stderr).
fn chromium_run(binary: &Path, page: &Path, extra: &str) -> (String, String) {
    let profile = page.with_extension("profile");
    let mut child = Command::new(binary)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=2000",
            "--window-size=1000,700",
            &format!("--user-data-dir={}", profile.display()),
            extra,
        ])
        .arg(format!(
            "file://{}#t=0.3&play=0",
            page.canonicalize().unwrap().display()
        ))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start chromium");
    // Read both pipes while the browser runs (a full pipe would block it).
    let read = |mut pipe: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = pipe.read_to_string(&mut text);
            text
        })
    };
    let stdout = read(Box::new(child.stdout.take().expect("stdout pipe")));
    let stderr = read(Box::new(child.stderr.take().expect("stderr pipe")));
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish within 120 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = std::fs::remove_dir_all(&profile);
    (stdout.join().unwrap(), stderr.join().unwrap())
}

#[test]
fn punch_model_page_draws_in_chromium() {
    let binary = match chromium() {
        Ok(b) => b,
        Err(p) => {
            eprintln!(
                "SKIPPED: {} not found (install chromium or set LATENT_DMP_CHROMIUM)",
                p.display()
            );
            return;
        }
    };
    let dir = tempfile::tempdir().unwrap();
    let model = fit_punches(dir.path());
    let page = dir.path().join("punches.html");
    run(&["view", "--model", s(&model), "--out", s(&page)]);
    let (dom, log) = chromium_run(&binary, &page, "--dump-dom");
    assert_eq!(body_attribute(&dom, "data-status"), Some("ok"), "{log}");
    assert!(dom.contains("<ul id=\"errors\" class=\"errors\"></ul>"));
    let console: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught"))
        .collect();
    assert!(console.is_empty(), "console output: {console:?}");
    let bones: usize = body_attribute(&dom, "data-bones-drawn")
        .unwrap()
        .parse()
        .unwrap();
    assert!(bones >= 30, "{bones} bones drawn");
    assert_eq!(body_attribute(&dom, "data-latent-points"), Some("99"));

    let shot = dir.path().join("shot.png");
    chromium_run(&binary, &page, &format!("--screenshot={}", shot.display()));
    let mut decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&shot).expect("screenshot"),
    ));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let mut colours: Vec<&[u8]> = buf[..info.buffer_size()]
        .chunks_exact(ch)
        .map(|p| &p[..3.min(ch)])
        .collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 100,
        "only {} distinct colours",
        colours.len()
    );
}
