//! Renders the synthetic results fixture (`tests/data/results_fixture.json`, written by
//! `tests/data/make_fixture.py`) and checks the promised files and their content.

use std::fs;
use std::path::Path;

use latent_dmp::experiments::results::{ReproduceResults, Table2Row};
use latent_dmp_cli::report::{self, CMU_ACKNOWLEDGEMENT};

const FIGURES: [&str; 14] = [
    "table2",
    "fig6",
    "fig6_margins",
    "fig5",
    "fig2",
    "fig2_joints",
    "fig7",
    "fig8",
    "fig9a",
    "fig9b",
    "dmp_sensitivity",
    "ground_truth",
    "policy_improvement",
    "coupling",
];

fn fixture() -> ReproduceResults {
    let text = include_str!("data/results_fixture.json");
    serde_json::from_str(text).expect("fixture parses as ReproduceResults")
}

fn read(p: &Path) -> String {
    fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Every `href`/`src`/`url(` value in the page must be local (fragment or relative).
fn external_references(html: &str) -> Vec<String> {
    let mut found = Vec::new();
    for key in ["href=\"", "src=\"", "url(", "@import"] {
        let mut rest = html;
        while let Some(i) = rest.find(key) {
            let after = &rest[i + key.len()..];
            let v: String = after
                .chars()
                .take_while(|c| *c != '"' && *c != ')')
                .collect();
            if v.contains("//") || v.starts_with("data:") && v.contains("http") {
                found.push(v);
            }
            rest = after;
        }
    }
    found
}

fn check_report_dir(dir: &Path, r: &ReproduceResults) {
    let md = read(&dir.join("report.md"));
    let html = read(&dir.join("index.html"));
    // Every promised figure exists, is non-empty and looks like SVG / PNG.
    for stem in FIGURES {
        let svg_path = dir.join("figures").join(format!("{stem}.svg"));
        let svg = read(&svg_path);
        assert!(
            svg.trim_start().starts_with("<svg"),
            "{stem}.svg starts with <svg"
        );
        assert!(
            svg.trim_end().ends_with("</svg>"),
            "{stem}.svg ends with </svg>"
        );
        assert!(
            svg.contains("<text"),
            "{stem}.svg has text (titles, labels)"
        );
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "{stem}.svg is NaN-free"
        );
        let png = fs::read(dir.join("figures").join(format!("{stem}.png"))).unwrap();
        assert!(
            png.len() > 1000,
            "{stem}.png non-trivial ({} bytes)",
            png.len()
        );
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png signature");
        assert!(
            md.contains(&format!("](figures/{stem}.svg)")),
            "report.md embeds {stem}"
        );
        assert!(
            html.contains(&format!("<figure id=\"{stem}\"")),
            "index.html inlines {stem}"
        );
    }
    // Markdown content.
    assert!(md.starts_with("# "), "title");
    assert!(md.contains("## Table II"), "Table II heading");
    assert!(
        md.contains("| method | init | d | e<sub>r</sub> mean ± std |"),
        "Table II header"
    );
    assert!(md.contains(CMU_ACKNOWLEDGEMENT), "CMU acknowledgement");
    assert!(md.contains("## Fig. 6"), "Fig. 6 section");
    assert!(md.contains("| method / init | w = 1 |"), "Fig. 6 table");
    assert!(md.contains("Estimated wall time of the same GPLVM-family fits with GPy"));
    assert!(
        md.contains("0.75 ± 1.11") && md.contains("5.38 ± 7.02"),
        "paper values quoted"
    );
    assert!(md.contains("nMSE"), "definitions");
    for f in &r.findings {
        let mark = if f.holds { "✔" } else { "✘" };
        assert!(
            md.contains(&format!("**{mark} {}**", f.claim)),
            "finding {}",
            f.claim
        );
    }
    // One Table II row per fixture row, one Fig. 6 row per method × init.
    let t2_rows = md
        .lines()
        .filter(|l| {
            !l.starts_with("| method") && l.contains(" ± ") && l.matches(" | ").count() >= 10
        })
        .count();
    assert_eq!(t2_rows, r.table2.len(), "Table II rows");
    // HTML is self-contained and has the same sections.
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "no URLs in index.html"
    );
    assert!(
        external_references(&html).is_empty(),
        "{:?}",
        external_references(&html)
    );
    assert!(html.contains("<style>") && html.contains("<table>"));
    assert!(html.contains("Table II"));
    assert!(html.contains("mocap.cs.cmu.edu") && html.contains("NSF EIA-0196217"));
    assert_eq!(
        html.matches("<svg").count(),
        FIGURES.len(),
        "all SVGs inlined"
    );
    for text in [&md, &html] {
        assert!(
            !text.contains("NaN") && !text.contains("inf "),
            "NaN-free text"
        );
    }
}

#[test]
fn fixture_renders_every_file() {
    let r = fixture();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let written = report::render(&r, &out).unwrap();
    assert_eq!(written.len(), 2 * FIGURES.len() + 3, "{written:?}");
    for p in &written {
        assert!(p.starts_with(&out), "{} inside out dir", p.display());
        assert!(
            fs::metadata(p).unwrap().len() > 0,
            "{} non-empty",
            p.display()
        );
    }
    check_report_dir(&out, &r);
    let md = read(&out.join("report.md"));
    assert!(md.contains("All numbers of the results are finite"));
    assert!(!md.contains("Not run"), "fixture has every section");
    // No temporary file left anywhere.
    for d in [out.clone(), out.join("figures")] {
        for e in fs::read_dir(&d).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.contains(".tmp-"), "leftover {name}");
        }
    }
    // Rendering again replaces the files with identical content (deterministic).
    report::render(&r, &out).unwrap();
    assert_eq!(read(&out.join("report.md")), md);
    // Keep a copy to look at: target/tmp/report-fixture.
    let keep = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report-fixture");
    report::render(&r, &keep).unwrap();
}

#[test]
fn empty_results_say_not_run() {
    let dir = tempfile::tempdir().unwrap();
    let written = report::render(&ReproduceResults::default(), dir.path()).unwrap();
    assert_eq!(
        written.len(),
        3,
        "only report.md, index.html and RESULTS.md: {written:?}"
    );
    let md = read(&dir.path().join("report.md"));
    for section in ["Table II", "Fig. 6", "Fig. 9(a)", "Fig. 9(b)", "margins"] {
        assert!(md.contains("## ") && md.contains(section), "{section}");
    }
    assert!(md.matches("Not run").count() >= 7, "{md}");
    assert!(md.contains(CMU_ACKNOWLEDGEMENT));
    let html = read(&dir.path().join("index.html"));
    assert!(!html.contains("http"), "no URLs");
}

#[test]
fn non_finite_numbers_are_shown_as_na_and_flagged() {
    let mut r = fixture();
    r.table2.push(Table2Row {
        e_m_js_mean: f64::NAN,
        e_m_js_std: f64::INFINITY,
        ..Table2Row::empty(
            latent_dmp::latent::Method::Gplvm,
            latent_dmp::experiments::results::RowInit::None,
        )
    });
    r.fig6[3].success_ratio = f64::NAN;
    r.fig6_margins[0].success_ratio = f64::INFINITY;
    r.fig9b.dmp_learned[2][1] = f64::NAN;
    r.fig8[0].grid.log_variance[5] = f64::NEG_INFINITY;
    r.timing.gpy_estimate_seconds = f64::NAN;
    let dir = tempfile::tempdir().unwrap();
    report::render(&r, dir.path()).unwrap();
    let md = read(&dir.path().join("report.md"));
    assert!(md.contains("n/a ± n/a"), "NaN e_m^JS shown as n/a");
    assert!(
        md.contains("table2\\[gplvm/none\\].e_m_js_mean: not a number"),
        "flagged: {md}"
    );
    assert!(md.contains("fig9b.dmp_learned: 1 non-finite"));
    assert!(md.contains("fig8\\[gplvm/isomap\\].grid.log_variance: 1 non-finite"));
    assert!(
        md.contains("success_ratio: +∞"),
        "{}",
        &md[md.find("## Data checks").unwrap()..]
    );
    assert!(md.contains("timing.gpy_estimate_seconds: not a number"));
    // Figures still drawn, without NaN coordinates.
    for stem in FIGURES {
        let svg = read(&dir.path().join("figures").join(format!("{stem}.svg")));
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "{stem}.svg NaN-free"
        );
    }
    let html = read(&dir.path().join("index.html"));
    assert!(!html.contains("NaN"), "index.html NaN-free");
}

#[test]
fn missing_output_parent_is_created_and_file_in_the_way_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let nested = dir.path().join("a/b/c");
    report::render(&ReproduceResults::default(), &nested).unwrap();
    assert!(nested.join("report.md").is_file());
    let blocker = dir.path().join("file");
    fs::write(&blocker, b"x").unwrap();
    let e = report::render(&ReproduceResults::default(), &blocker).unwrap_err();
    assert!(format!("{e:#}").contains("file"), "{e:#}");
}

/// docs/RESULTS.md holds every block `reproduce` generates, once and filled (the numbers are
/// compared with a fresh run by scripts/check_results.sh), and its schema names every key
/// of results.json and of the ground-truth benchmark.
#[test]
fn docs_results_has_every_generated_block_and_the_whole_schema() {
    use latent_dmp::experiments::ground_truth::GroundTruth;
    use latent_dmp_cli::report::results_md;
    let doc = include_str!("../../../docs/RESULTS.md");
    for name in results_md::BLOCKS {
        assert_eq!(doc.matches(&results_md::begin(name)).count(), 1, "{name}");
        let text = results_md::extract(doc, name).unwrap_or_default();
        assert!(
            !text.trim().is_empty() && !text.contains("Not run"),
            "block {name} is empty: run scripts/check_results.sh --update"
        );
    }
    let schema = &doc[doc
        .find("## `results.json` schema")
        .expect("docs/RESULTS.md has the schema")..];
    let keys =
        |v: serde_json::Value| -> Vec<String> { v.as_object().unwrap().keys().cloned().collect() };
    let top = keys(serde_json::to_value(ReproduceResults::default()).unwrap());
    let gt = keys(serde_json::to_value(GroundTruth::default()).unwrap());
    assert!(top.len() > 10 && gt.len() > 5);
    for k in top
        .iter()
        .chain(&gt)
        .map(String::as_str)
        .chain(["real_mean", "spread_js"])
    {
        assert!(
            schema.contains(&format!("`{k}`")),
            "the schema in docs/RESULTS.md does not name `{k}`"
        );
    }
}
