//! The viewer page in headless Chromium: it runs without script errors, draws what the scene
//! holds, and the screenshot shows the movements and the latent plot.
//!
//! Skipped (with a message) when `/usr/bin/chromium` is absent; set `LATENT_DMP_CHROMIUM` to
//! use another binary. The page is written to `target/viewer-check/` so that a failing run
//! leaves the page, the DOM dump and the screenshot for inspection.

use crate::common;
use common::{body_attribute, chromium};

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use latent_dmp_cli::viewer::{
    Clip, LearningCurve, SceneKind, ViewerScene, example_scene, render_html,
};

const WIDTH: u32 = 1000;
const HEIGHT: u32 = 700;
const TIMEOUT: Duration = Duration::from_secs(120);

fn output_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/viewer-check");
    std::fs::create_dir_all(&dir).expect("create target/viewer-check");
    dir
}

struct Run {
    stdout: String,
    stderr: String,
}

/// Runs headless Chromium on `page` (with URL fragment `fragment`) and extra arguments, in a
/// fresh profile, killing it after `TIMEOUT`. One browser at a time: parallel browsers on a
/// loaded machine starve the page's animation frames.
fn run_chromium(binary: &Path, page: &Path, fragment: &str, extra: &[String]) -> Run {
    static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let url = format!(
        "file://{}#{fragment}",
        page.canonicalize().expect("page path").display()
    );
    static RUNS: AtomicUsize = AtomicUsize::new(0);
    let run = RUNS.fetch_add(1, Ordering::Relaxed);
    let profile = page.with_extension(format!("profile-{}-{run}", std::process::id()));
    let mut command = Command::new(binary);
    command
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=2000",
            &format!("--window-size={WIDTH},{HEIGHT}"),
            &format!("--user-data-dir={}", profile.display()),
        ])
        .args(extra)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = command.spawn().expect("start chromium");
    let stdout = child.stdout.take().expect("stdout pipe");
    let stderr = child.stderr.take().expect("stderr pipe");
    let read = |mut pipe: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = pipe.read_to_string(&mut text);
            text
        })
    };
    let stdout = read(Box::new(stdout));
    let stderr = read(Box::new(stderr));
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait for chromium").is_some() {
            break;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish within {TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Run {
        stdout: stdout.join().expect("stdout reader"),
        stderr: {
            let _ = std::fs::remove_dir_all(&profile);
            stderr.join().expect("stderr reader")
        },
    }
}

/// Colours (`#rrggbb`) of the clip rows whose clip is visible, from a DOM dump.
fn visible_clip_colours(dom: &str) -> Vec<[u8; 3]> {
    let mut colours = Vec::new();
    for row in dom.split("<label").skip(1) {
        let tag = &row[..row.find('>').unwrap_or(row.len())];
        if !tag.contains("data-visible=\"true\"") {
            continue;
        }
        if let Some(at) = tag.find("data-color=\"#") {
            let hex = &tag[at + 13..at + 19];
            let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).expect("hex colour");
            colours.push([byte(0), byte(2), byte(4)]);
        }
    }
    colours
}

/// Console messages and script errors in Chromium's log.
fn console_lines(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.contains("CONSOLE") || l.contains("Uncaught"))
        .collect()
}

struct Image {
    width: usize,
    height: usize,
    rgb: Vec<[u8; 3]>,
}

fn decode_png(path: &Path) -> Image {
    let file = std::fs::File::open(path).expect("open screenshot");
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().expect("png header");
    let mut buffer = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buffer).expect("png data");
    let channels = info.color_type.samples();
    let rgb = buffer[..info.buffer_size()]
        .chunks_exact(channels)
        .map(|p| match channels {
            1 | 2 => [p[0]; 3],
            _ => [p[0], p[1], p[2]],
        })
        .collect();
    Image {
        width: info.width as usize,
        height: info.height as usize,
        rgb,
    }
}

/// Pixels within `tolerance` (per channel) of `colour` in columns `x0..x1`.
fn count_near(image: &Image, colour: [u8; 3], tolerance: u8, x0: usize, x1: usize) -> usize {
    (0..image.height)
        .flat_map(|y| (x0..x1.min(image.width)).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let p = image.rgb[y * image.width + x];
            (0..3).all(|c| p[c].abs_diff(colour[c]) <= tolerance)
        })
        .count()
}

/// Writes `html` as `<name>.html`, dumps its DOM after 2 s of virtual time and checks that
/// the run printed no console messages. Returns the DOM.
fn dump_dom(binary: &Path, name: &str, html: &str, fragment: &str) -> (String, Run) {
    let page = output_dir().join(format!("{name}.html"));
    std::fs::write(&page, html).expect("write page");
    let run = run_chromium(binary, &page, fragment, &["--dump-dom".into()]);
    std::fs::write(page.with_extension("dom.html"), &run.stdout).expect("write dom");
    std::fs::write(page.with_extension("dom.log"), &run.stderr).expect("write log");
    (run.stdout.clone(), run)
}

fn assert_ok(dom: &str, run: &Run) {
    assert_eq!(
        body_attribute(dom, "data-status"),
        Some("ok"),
        "page status; chromium log:\n{}",
        run.stderr
    );
    assert!(
        dom.contains("<ul id=\"errors\" class=\"errors\"></ul>"),
        "the error list is not empty"
    );
    assert_eq!(
        console_lines(&run.stderr),
        Vec::<&str>::new(),
        "console output"
    );
}

macro_rules! require_chromium {
    () => {
        match chromium() {
            Ok(binary) => binary,
            Err(path) => {
                eprintln!(
                    "SKIPPED: {} not found (install it with `apt-get install -y chromium` \
                     or set LATENT_DMP_CHROMIUM)",
                    path.display()
                );
                return;
            }
        }
    };
}

/// At t = 0.65 s (arm extended, the jabs apart), paused: the DOM reports what was drawn and
/// the screenshot shows every visible clip's colour in the 3-D view and the demonstrations'
/// colours in the latent plot.
#[test]
fn example_scene_draws_every_visible_clip() {
    let binary = require_chromium!();
    let scene = example_scene();
    scene.validate().expect("example scene is valid");
    let html = render_html(&scene);
    let fragment = "t=0.65&play=0";
    let (dom, run) = dump_dom(&binary, "example", &html, fragment);
    assert_ok(&dom, &run);
    assert_eq!(body_attribute(&dom, "data-time"), Some("0.650"));

    // Visible: both demonstrations and the generated clip the λ slider starts on (the middle
    // one, λ = 0.5).
    let visible = 3;
    assert_eq!(
        body_attribute(&dom, "data-clips-visible"),
        Some(visible.to_string().as_str())
    );
    assert_eq!(
        body_attribute(&dom, "data-bones-drawn"),
        Some((scene.bones.len() * visible).to_string().as_str())
    );
    let latent = scene.latent.as_ref().expect("example has a latent plot");
    assert_eq!(
        body_attribute(&dom, "data-latent-points"),
        Some(latent.points.len().to_string().as_str())
    );
    assert_eq!(body_attribute(&dom, "data-latent-highlights"), Some("3"));
    assert!(
        dom.contains("interpolated λ = 0.50 (λ = 0.500)"),
        "λ slider text"
    );
    assert_eq!(dom.matches("class=\"clip-row\"").count(), scene.clips.len());
    let colours = visible_clip_colours(&dom);
    assert_eq!(colours.len(), visible, "visible clip rows");

    let shot = output_dir().join("example.png");
    let _ = std::fs::remove_file(&shot);
    let page = output_dir().join("example.html");
    let run = run_chromium(
        &binary,
        &page,
        fragment,
        &[format!("--screenshot={}", shot.display())],
    );
    assert!(
        shot.exists(),
        "no screenshot; chromium log:\n{}",
        run.stderr
    );
    assert_eq!(
        console_lines(&run.stderr),
        Vec::<&str>::new(),
        "console output"
    );
    let image = decode_png(&shot);
    assert_eq!(
        (image.width, image.height),
        (WIDTH as usize, HEIGHT as usize)
    );
    let mut distinct: Vec<[u8; 3]> = image.rgb.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert!(
        distinct.len() > 100,
        "only {} distinct colours",
        distinct.len()
    );
    let panel = WIDTH as usize - 340;
    for (k, &colour) in colours.iter().enumerate() {
        let in_view = count_near(&image, colour, 8, 0, panel);
        assert!(
            in_view > 50,
            "clip colour {colour:?} covers {in_view} px of the 3-D view"
        );
        let in_plot = count_near(&image, colour, 8, panel, WIDTH as usize);
        assert!(
            in_plot > 20,
            "clip colour {colour:?} covers {in_plot} px of the side panel"
        );
        if k == 0 {
            eprintln!("first clip colour: {in_view} px in the 3-D view, {in_plot} px in the panel");
        }
    }
}

/// Playing from the start, the clock advances within the virtual time budget.
#[test]
fn animation_advances_the_clock() {
    let binary = require_chromium!();
    // Headless Chromium delivers animation frames in real time; on a loaded machine a run
    // can end before the first one, so a run that shows no frame at all is retried (the
    // page must still load cleanly every time).
    let mut time = 0.0;
    for _attempt in 0..3 {
        let (dom, run) = dump_dom(&binary, "playing", &render_html(&example_scene()), "");
        assert_ok(&dom, &run);
        time = body_attribute(&dom, "data-time")
            .expect("data-time")
            .parse()
            .expect("data-time is a number");
        if time > 0.0 {
            break;
        }
    }
    assert!(
        time > 0.0,
        "clock at {time} s after 2 s of virtual time, in 3 runs"
    );
}

/// The λ slider (set through the fragment) shows the generated clip with the nearest λ.
#[test]
fn lambda_picks_the_nearest_generated_clip() {
    let binary = require_chromium!();
    let scene = example_scene();
    let (dom, run) = dump_dom(&binary, "lambda", &render_html(&scene), "lambda=0.3&play=0");
    assert_ok(&dom, &run);
    assert!(dom.contains("λ = 0.300 → interpolated λ = 0.25 (λ = 0.250)"));
    let visible_generated = dom
        .split("<label")
        .filter(|row| row.contains("data-visible=\"true\"") && row.contains("interpolated"))
        .count();
    assert_eq!(visible_generated, 1);
    assert!(
        scene
            .clips
            .iter()
            .filter(|c| c.group == Clip::GENERATED)
            .count()
            > 1
    );
}

/// An arm scene without latent plot: links drawn, latent panel hidden.
#[test]
fn arm_scene_without_latent_plot() {
    let binary = require_chromium!();
    let frames = (0..20)
        .map(|i| {
            let q = i as f64 / 19.0;
            let elbow = [0.4 * q.cos(), 0.3 + 0.4 * q.sin(), 0.0];
            vec![
                [0.0, 0.0, 0.0],
                [0.0, 0.3, 0.0],
                elbow,
                [elbow[0] + 0.3, elbow[1], 0.1 * q],
            ]
        })
        .collect();
    let scene = ViewerScene::new("arm", SceneKind::Arm, vec![(0, 1), (1, 2), (2, 3)])
        .with_clip(Clip::demonstration("reach", 20.0, frames));
    scene.validate().expect("valid arm scene");
    let (dom, run) = dump_dom(&binary, "arm", &render_html(&scene), "play=0");
    assert_ok(&dom, &run);
    assert_eq!(body_attribute(&dom, "data-bones-drawn"), Some("3"));
    assert_eq!(body_attribute(&dom, "data-latent-points"), Some("0"));
    assert!(dom.contains("<section id=\"latent-panel\" hidden=\"\">"));
    assert!(dom.contains("<section id=\"lambda-panel\" hidden=\"\">"));
}

/// A learning curve (one point without a task error) and two featured clips: the curve panel
/// counts what it drew, and only the featured clips are visible when the page opens.
#[test]
fn learning_curve_and_featured_clips() {
    let binary = require_chromium!();
    let mut scene = example_scene();
    let frames = scene.clips[0].frames.clone();
    let points: Vec<(usize, f64, Option<f64>)> = (0..7)
        .map(|u| {
            let c = 0.2 * 0.5f64.powi(u as i32);
            (10 * u, c + 1e-3, (u != 3).then_some(c))
        })
        .collect();
    scene = scene
        .with_clip(Clip::new("improved", Clip::GENERATED, 30.0, frames.clone()).featured())
        .with_clip(Clip::new("base", Clip::GENERATED, 30.0, frames).featured())
        .with_curve(LearningCurve::new(
            "via-point",
            "distance + accelerations",
            &points,
        ));
    scene.validate().expect("valid scene");
    let (dom, run) = dump_dom(&binary, "curve", &render_html(&scene), "play=0");
    assert_ok(&dom, &run);
    assert_eq!(body_attribute(&dom, "data-curve-points"), Some("7"));
    assert_eq!(body_attribute(&dom, "data-curve-errors"), Some("6"));
    assert_eq!(body_attribute(&dom, "data-clips-visible"), Some("2"));
    assert!(
        dom.contains("<section id=\"curve-panel\">"),
        "curve panel hidden"
    );
    assert!(dom.contains("Learning curve: via-point"));
    // the task error spans a factor of 64: a logarithmic axis; the cost a factor of ~50
    assert!(
        dom.contains("task error (right, log): 0.200 → 3.13e-3"),
        "legend"
    );
    let visible: Vec<&str> = dom
        .split("<label")
        .filter(|row| row.contains("data-visible=\"true\""))
        .collect();
    assert_eq!(visible.len(), 2);
    assert!(
        visible
            .iter()
            .all(|r| r.contains(">improved<") || r.contains(">base<"))
    );

    // without a curve the panel stays hidden and the counts are 0
    let (dom, run) = dump_dom(
        &binary,
        "no-curve",
        &render_html(&example_scene()),
        "play=0",
    );
    assert_ok(&dom, &run);
    assert_eq!(body_attribute(&dom, "data-curve-points"), Some("0"));
    assert!(dom.contains("<section id=\"curve-panel\" hidden=\"\">"));
}

/// Hostile names (closing script tags, comments, U+2028) are shown as text and inject nothing.
#[test]
fn hostile_names_are_inert() {
    let binary = require_chromium!();
    let hostile = "</script><script>document.body.dataset.status='pwned'</script><!-- \u{2028}";
    let mut scene = example_scene();
    scene.title = format!("title {hostile}");
    scene.clips[0].name = format!("clip {hostile}");
    scene.latent.as_mut().expect("latent").labels[0] = format!("label {hostile}");
    let (dom, run) = dump_dom(&binary, "hostile", &render_html(&scene), "play=0");
    assert_ok(&dom, &run);
    assert_eq!(dom.matches("<script").count(), 2);
    assert!(dom.contains("clip &lt;/script&gt;&lt;script&gt;document.body"));
    assert!(dom.contains("label &lt;/script&gt;"));
}

/// Negative controls: the checks above would notice a script error and unreadable scene data.
#[test]
fn errors_are_detected() {
    let binary = require_chromium!();
    let html = render_html(&example_scene());

    let throwing = html.replacen("\"use strict\";", "\"use strict\";\nnoSuchFunction();", 1);
    assert_ne!(throwing, html);
    let (dom, run) = dump_dom(&binary, "throwing", &throwing, "");
    assert_ne!(body_attribute(&dom, "data-status"), Some("ok"));
    assert!(
        console_lines(&run.stderr)
            .iter()
            .any(|l| l.contains("noSuchFunction")),
        "the uncaught error is not in the log:\n{}",
        run.stderr
    );

    let corrupt = html.replacen("{\"title\"", "{\"title\" oops", 1);
    assert_ne!(corrupt, html);
    let (dom, _) = dump_dom(&binary, "corrupt", &corrupt, "");
    assert_eq!(body_attribute(&dom, "data-status"), Some("error"));
    assert!(dom.contains("cannot read the scene"));
}
