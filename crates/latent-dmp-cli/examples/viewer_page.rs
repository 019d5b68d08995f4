//! Writes the viewer page of the built-in example scene (or of a scene given as JSON).
//!
//! ```text
//! cargo run --release -p latent-dmp-cli --example viewer_page -- OUT.html [SCENE.json]
//! ```

use latent_dmp_cli::viewer::{ViewerScene, example_scene, render_html};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args_os().skip(1);
    let out = args
        .next()
        .ok_or_else(|| anyhow::anyhow!("usage: viewer_page OUT.html [SCENE.json]"))?;
    let scene = match args.next() {
        Some(path) => {
            let text = std::fs::read_to_string(&path)?;
            let scene: ViewerScene = serde_json::from_str(&text)?;
            scene.validate()?;
            scene
        }
        None => example_scene(),
    };
    std::fs::write(&out, render_html(&scene))?;
    Ok(())
}
