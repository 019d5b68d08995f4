//! Helpers shared by the command-line integration tests: the vendored data, running the
//! built binary, and finding and reading headless Chromium.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository's `data/` folder.
pub fn data() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"))
}

/// Run the built `latent-dmp` with `args`; panics with its stderr unless it succeeds.
pub fn run(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
        .args(args)
        .output()
        .expect("run latent-dmp");
    assert!(
        out.status.success(),
        "latent-dmp {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Run the built `latent-dmp` with `args`, which must fail; its stderr.
pub fn fails(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
        .args(args)
        .output()
        .expect("run latent-dmp");
    assert!(!out.status.success(), "latent-dmp {args:?} succeeded");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// `--asf`/`--amc` of the vendored CMU trial 13_17 and one `--segment` per frame window
/// (`"start:end"`).
pub fn mocap_args<S: AsRef<str>>(segments: &[S]) -> Vec<String> {
    let mut a = vec![
        "--asf".to_string(),
        data().join("cmu/13.asf").display().to_string(),
        "--amc".to_string(),
        data().join("cmu/13_17.amc").display().to_string(),
    ];
    for seg in segments {
        a.push("--segment".into());
        a.push(seg.as_ref().to_string());
    }
    a
}

/// `owned` as the `&str` arguments [`run`] takes.
pub fn strs(owned: &[String]) -> Vec<&str> {
    owned.iter().map(String::as_str).collect()
}

/// A path as `&str` (the test paths are UTF-8).
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The Chromium binary (`LATENT_DMP_CHROMIUM`, default `/usr/bin/chromium`), or the path
/// where it was looked for.
pub fn chromium() -> Result<PathBuf, PathBuf> {
    let path = std::env::var_os("LATENT_DMP_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    if path.exists() { Ok(path) } else { Err(path) }
}

/// Value of attribute `name` in the `<body …>` start tag of a DOM dump.
pub fn body_attribute<'a>(dom: &'a str, name: &str) -> Option<&'a str> {
    let start = dom.find("<body")?;
    let tag = &dom[start..start + dom[start..].find('>')?];
    let key = format!("{name}=\"");
    let from = tag.find(&key)? + key.len();
    Some(&tag[from..from + tag[from..].find('"')?])
}

/// The scene embedded in a page written by `view` (the JSON of its scene element; the page
/// escapes `<` inside it as `\u003c`, which JSON decodes).
pub fn page_scene(html: &Path) -> latent_dmp_cli::viewer::ViewerScene {
    let html = std::fs::read_to_string(html).expect("read page");
    let open = format!("id=\"{}\"", latent_dmp_cli::viewer::SCENE_ELEMENT_ID);
    let start = html.find(&open).expect("scene element");
    let from = start + html[start..].find('>').expect("scene element tag") + 1;
    let to = from
        + html[from..]
            .find("</script>")
            .expect("end of the scene element");
    serde_json::from_str(&html[from..to]).expect("scene JSON")
}
