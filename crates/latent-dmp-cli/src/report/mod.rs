//! The reproduce report: `results.json` → `report.md`, a self-contained `index.html` and the
//! figures under `figures/` (SVG, plus PNG rasterised with the bundled DejaVu Sans).
//!
//! Everything is rendered from [`ReproduceResults`] alone, so a report can be re-created from
//! a saved `results.json`. Figures follow the paper (Bitzer & Vijayakumar 2009):
//!
//! | file | content |
//! |---|---|
//! | `fig2` | interpolated arm movements in task space, joint-space DMP vs SS-GPLVM DMP |
//! | `fig2_joints` | the seven joint angles of the same movements |
//! | `fig5` | the arm data set: demonstrations (blue), movements to interpolate (red) |
//! | `fig6` | heat map of the success ratio, method × init rows, width columns, p-values |
//! | `fig6_margins` | success ratio against the scale of the success margins |
//! | `table2` | e_m^JS per method and init (log scale) with the paper's values |
//! | `fig7` | the six initialisations of the punch data |
//! | `fig8` | latent spaces with variance shading, learned and modulated DMPs |
//! | `fig9a` | templates of the sequence prior and e_m^JS against σ² (log-log) |
//! | `fig9b` | punch-hand trajectories of interpolated DMPs (forward x, height y) |
//! | `dmp_sensitivity` | SS-GPLVM e_m^JS and reproduction nMSE against the DMP's basis size, per derivative estimator |
//! | `coupling` | obstacle avoidance on the arm: a few scenes' flange paths around their sphere |
//! | `ground_truth` | wrist paths of a held-out real punch, the generated one and the baselines |
//! | `policy_improvement` | learning curves of PI-BB in latent and joint space (median and quartiles over seeds) |
//!
//! Tables and text report every number of the results; a non-finite number is shown as
//! `n/a`, left out of the figures, and listed under "Data checks". Sections the run did not
//! produce (quick runs) say "not run". Every file is written through
//! [`crate::fsio::write_atomic`], so readers never see a half-written file.
//!
//! The error measure is the nMSE per dimension,
//! $e_d = \frac{1}{T}\sum_t (\hat y_{td} - y_{td})^2 / \operatorname{Var}_d$ (see
//! [`latent_dmp::experiments::results`]).
//!
//! # References
//!
//! - M. Bitzer and S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   Humanoids 2009 (Figs. 2, 5–9, Table II).
//! - CMU Graphics Lab Motion Capture Database (subject 13), acknowledgement text in
//!   [`CMU_ACKNOWLEDGEMENT`].

pub mod checks;
pub mod document;
pub mod ground_truth;
pub mod html;
pub mod markdown;
pub mod names;
mod plots;
pub mod policy_improvement;
pub mod results_md;
pub mod sections;

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::Context;
use latent_dmp::experiments::results::ReproduceResults;

use crate::fsio;
pub use sections::CMU_ACKNOWLEDGEMENT;

/// A rendered figure: its stem and file names under `figures/`, and the SVG text.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureFiles {
    /// File stem (`fig6`).
    pub stem: String,
    /// SVG file name (`fig6.svg`).
    pub svg: String,
    /// PNG file name (`fig6.png`), when rasterised.
    pub png: Option<String>,
    /// The SVG document (inlined into `index.html`).
    pub svg_text: String,
}

/// A figure rendered in memory, before writing.
struct RenderedFigure {
    files: FigureFiles,
    png_bytes: Vec<u8>,
}

fn render_one<P: plots::Plot>(
    stem: &str,
    plot: Option<P>,
    problems: &mut Vec<String>,
) -> Option<RenderedFigure> {
    let plot = plot?;
    let result = plots::to_svg(&plot).and_then(|svg| Ok((svg, plots::to_png(&plot)?)));
    match result {
        Ok((svg_text, png_bytes)) => Some(RenderedFigure {
            files: FigureFiles {
                stem: stem.into(),
                svg: format!("{stem}.svg"),
                png: Some(format!("{stem}.png")),
                svg_text,
            },
            png_bytes,
        }),
        Err(e) => {
            problems.push(format!("figure {stem} could not be drawn: {e:#}"));
            None
        }
    }
}

/// Renders every figure with data; drawing failures are appended to `problems`.
fn render_figures(r: &ReproduceResults, problems: &mut Vec<String>) -> Vec<RenderedFigure> {
    let mut out = Vec::new();
    out.extend(render_one("table2", plots::table2::build(r), problems));
    out.extend(render_one("fig6", plots::fig6::build(r), problems));
    out.extend(render_one(
        "fig6_margins",
        plots::fig6_margins::build(r),
        problems,
    ));
    out.extend(render_one("fig5", plots::fig5::build(r), problems));
    out.extend(render_one("coupling", plots::coupling::build(r), problems));
    out.extend(render_one("fig2", plots::fig2::build(r), problems));
    out.extend(render_one(
        "fig2_joints",
        plots::fig2::build_joints(r),
        problems,
    ));
    out.extend(render_one("fig7", plots::fig7::build(r), problems));
    out.extend(render_one("fig8", plots::fig8::build(r), problems));
    out.extend(render_one("fig9a", plots::fig9a::build(r), problems));
    out.extend(render_one("fig9b", plots::fig9b::build(r), problems));
    out.extend(render_one(
        "dmp_sensitivity",
        plots::dmp_sensitivity::build(r),
        problems,
    ));
    out.extend(render_one(
        "ground_truth",
        plots::ground_truth::build(r),
        problems,
    ));
    out.extend(render_one(
        "policy_improvement",
        plots::policy_improvement::build(r),
        problems,
    ));
    out
}

/// Renders the report of `results` into `out_dir` (created if missing): `report.md`,
/// `index.html`, `RESULTS.md` (the generated tables of `docs/RESULTS.md`,
/// [`results_md`]) and `figures/*.svg`, `figures/*.png`. Returns the paths written.
///
/// Every file is written atomically. Sections without data say "not run"; non-finite numbers
/// are shown as `n/a` and listed under "Data checks"; a figure that cannot be drawn is listed
/// there too instead of failing the report.
///
/// # Errors
/// I/O errors creating the directories or writing a file (the message names the path).
///
/// # Example
/// ```
/// use latent_dmp::experiments::results::ReproduceResults;
/// let dir = tempfile::tempdir()?;
/// let written = latent_dmp_cli::report::render(&ReproduceResults::default(), dir.path())?;
/// assert!(written.iter().any(|p| p.ends_with("report.md")));
/// assert!(std::fs::read_to_string(dir.path().join("report.md"))?.contains("Not run"));
/// # Ok::<(), anyhow::Error>(())
/// ```
pub fn render(results: &ReproduceResults, out_dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let fig_dir = out_dir.join("figures");
    fs::create_dir_all(&fig_dir).with_context(|| format!("creating {}", fig_dir.display()))?;
    let mut problems = checks::non_finite(results);
    let figures = render_figures(results, &mut problems);
    let mut written = Vec::new();
    for f in &figures {
        let p = fig_dir.join(&f.files.svg);
        fsio::write_atomic(&p, f.files.svg_text.as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
        written.push(p);
        if let Some(png) = &f.files.png {
            let p = fig_dir.join(png);
            fsio::write_atomic(&p, &f.png_bytes)
                .with_context(|| format!("writing {}", p.display()))?;
            written.push(p);
        }
    }
    let files: Vec<FigureFiles> = figures.into_iter().map(|f| f.files).collect();
    let doc = sections::build(results, &files, &problems);
    for (name, text) in [
        ("report.md", markdown::render(&doc, &files)),
        ("index.html", html::render(&doc, &files)),
        ("RESULTS.md", results_md::render(results)),
    ] {
        let p = out_dir.join(name);
        fsio::write_atomic(&p, text.as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
        written.push(p);
    }
    Ok(written)
}
