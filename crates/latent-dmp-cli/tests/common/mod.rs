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
