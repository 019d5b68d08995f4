//! The generated tables of `docs/RESULTS.md`, from `results.json` alone (no timings).
//!
//! `reproduce` writes them as `RESULTS.md` beside `report.md`: named blocks, each between
//! `<!-- BEGIN GENERATED name -->` and `<!-- END GENERATED name -->`. The repository's
//! `docs/RESULTS.md` holds the same blocks inside its prose, and `scripts/check_results.sh`
//! compares them, block by block, with a fresh run's (`--update` writes them in), so the
//! published tables cannot drift from what `reproduce` computes ([`blocks`] lists them,
//! [`extract`] reads one). Wall times vary from run to run and are left out; every other
//! number is deterministic for a seed.

use latent_dmp::experiments::dmp_sensitivity::summarise;
use latent_dmp::experiments::ground_truth::GroundTruthMean;
use latent_dmp::experiments::results::{ReproduceResults, RowInit};
use latent_dmp::latent::Method;
use latent_dmp::pipeline::baselines::Score;

use super::names::{fixed, init_label, mean_std, method_label, num, ordered_rows};

/// The names of the generated blocks, in document order.
pub const BLOCKS: [&str; 11] = [
    "table2",
    "table2-other",
    "dmp-sensitivity",
    "fig6",
    "findings",
    "ground-truth",
    "ground-truth-variants",
    "registered-blend-bandwidth",
    "policy-improvement",
    "coupling",
    "coupling-punch",
];

/// The begin marker of block `name`.
pub fn begin(name: &str) -> String {
    format!("<!-- BEGIN GENERATED {name} -->")
}

/// The end marker of block `name`.
pub fn end(name: &str) -> String {
    format!("<!-- END GENERATED {name} -->")
}

/// Every generated block of `r`: `(name, markdown)`, the markdown without markers.
pub fn blocks(r: &ReproduceResults) -> Vec<(&'static str, String)> {
    vec![
        (BLOCKS[0], table2(r)),
        (BLOCKS[1], table2_other(r)),
        (BLOCKS[2], dmp_sensitivity(r)),
        (BLOCKS[3], fig6(r)),
        (BLOCKS[4], findings(r)),
        (BLOCKS[5], ground_truth(r)),
        (BLOCKS[6], variants(r)),
        (BLOCKS[7], bandwidth(r)),
        (BLOCKS[8], super::policy_improvement::block(r)),
        (BLOCKS[9], coupling(r)),
        (BLOCKS[10], coupling_punch(r)),
    ]
}

/// The `RESULTS.md` of a run: every block between its markers.
pub fn render(r: &ReproduceResults) -> String {
    let mut s = String::from(
        "# Generated tables of this run\n\nCopy any block into docs/RESULTS.md with \
         `scripts/check_results.sh --update DIR`.\n\n",
    );
    for (name, text) in blocks(r) {
        s.push_str(&format!("{}\n{}{}\n\n", begin(name), text, end(name)));
    }
    s
}

/// The text of block `name` in `doc` (between its markers), if present once.
pub fn extract<'a>(doc: &'a str, name: &str) -> Option<&'a str> {
    let (b, e) = (begin(name), end(name));
    let start = doc.find(&b)? + b.len();
    let stop = start + doc[start..].find(&e)?;
    if doc[stop..].contains(&b) {
        return None;
    }
    Some(doc[start..stop].trim_start_matches('\n'))
}

fn row(cells: &[String]) -> String {
    format!("| {} |\n", cells.join(" | "))
}

fn header(cells: &[&str]) -> String {
    let mut s = row(&cells.iter().map(|c| c.to_string()).collect::<Vec<_>>());
    s.push_str(&format!("|{}\n", "---|".repeat(cells.len())));
    s
}

fn not_run(what: &str) -> String {
    format!("Not run: this run has no data for {what}.\n")
}

/// Table II as init rows × GPLVM-family columns, e_m^JS mean ± std (median).
fn table2(r: &ReproduceResults) -> String {
    if r.table2.is_empty() {
        return not_run("Table II");
    }
    let methods = ["gplvm", "gplvm-back", "gpdm", "ss-gplvm", "ukr"];
    let mut head = vec!["init"];
    let labels: Vec<String> = methods.iter().map(|m| method_label(m)).collect();
    head.extend(labels.iter().map(String::as_str));
    head.push("paper SS-GPLVM");
    let mut s = header(&head);
    for init in ["lines", "random", "pca", "isomap", "lle", "le"] {
        if !r.table2.iter().any(|t| t.init.name() == init) {
            continue;
        }
        let mut cells = vec![init.to_string()];
        for m in methods {
            cells.push(
                match r
                    .table2
                    .iter()
                    .find(|t| t.method.name() == m && t.init.name() == init)
                {
                    Some(t) => {
                        let v = format!(
                            "{} ({})",
                            mean_std(t.e_m_js_mean, t.e_m_js_std),
                            num(t.e_m_js_median)
                        );
                        let v = if m == "ss-gplvm" {
                            format!("**{v}**")
                        } else {
                            v
                        };
                        if t.collapsed {
                            format!("{v} collapsed")
                        } else {
                            v
                        }
                    }
                    None => "–".into(),
                },
            );
        }
        cells.push(
            r.table2
                .iter()
                .find(|t| t.method.name() == "ss-gplvm" && t.init.name() == init)
                .and_then(|t| t.paper_e_m_js_mean)
                .map(num)
                .unwrap_or_else(|| "–".into()),
        );
        s.push_str(&row(&cells));
    }
    s
}

/// The Table II rows without an initialisation (joint space, PCA, GTM) and every fit's stop.
fn table2_other(r: &ReproduceResults) -> String {
    let rows: Vec<_> = r
        .table2
        .iter()
        .filter(|t| t.init.name() == "none")
        .collect();
    if rows.is_empty() {
        return not_run("Table II's rows without an initialisation");
    }
    let mut s = header(&[
        "method",
        "d",
        "e_r mean",
        "e_m^JS mean ± std",
        "median",
        "paper e_m^JS",
    ]);
    for t in rows {
        s.push_str(&row(&[
            method_label(t.method.name()),
            t.latent_dim.to_string(),
            num(t.e_r_mean),
            mean_std(t.e_m_js_mean, t.e_m_js_std),
            num(t.e_m_js_median),
            t.paper_e_m_js_mean.map(num).unwrap_or_else(|| "–".into()),
        ]));
    }
    let family: Vec<_> = r
        .table2
        .iter()
        .filter(|t| t.init != RowInit::None && t.method != Method::Ukr)
        .collect();
    let at_limit = family
        .iter()
        .filter(|t| t.stop_reason.contains("iteration"))
        .count();
    s.push_str(&format!(
        "\nGPLVM-family fits that stopped at the iteration limit: {at_limit} of {}.\n",
        family.len()
    ));
    s
}

/// The derivative estimators at the default basis size.
fn dmp_sensitivity(r: &ReproduceResults) -> String {
    let all = summarise(&r.dmp_sensitivity);
    let d = &r.config.dmp;
    let rows: Vec<_> = all
        .iter()
        .filter(|c| {
            c.n_basis == d.n_basis
                && c.width_overlap == d.width_overlap
                && c.substeps == d.substeps
                && c.degenerate_rel == d.degenerate_rel
        })
        .collect();
    if rows.is_empty() {
        return not_run("the DMP sensitivity study");
    }
    let mut s = header(&[
        "derivative estimator",
        "SS-GPLVM mean",
        "SS inits ≤ 0.1",
        "GPLVM/back/GPDM mean",
        "reproduction (nMSE)",
    ]);
    for c in rows {
        let name = if c.derivatives == d.derivatives.name() {
            format!("{} (**default**)", c.derivatives)
        } else {
            c.derivatives.clone()
        };
        s.push_str(&row(&[
            name,
            num(c.ss_mean),
            format!("{} of {}", c.ss_below, c.ss_count),
            num(c.standard_mean),
            num(c.ss_reproduction),
        ]));
    }
    s.push_str(&format!(
        "\n{} basis functions; means of Table II's e_m^JS over the initialisations.\n",
        d.n_basis
    ));
    s
}

/// Fig. 6: success ratio per width and the p-value against joint space.
fn fig6(r: &ReproduceResults) -> String {
    if r.fig6.is_empty() {
        return not_run("Fig. 6");
    }
    let mut widths: Vec<usize> = r.fig6.iter().map(|e| e.width).collect();
    widths.sort_unstable();
    widths.dedup();
    let ws: Vec<String> = widths.iter().map(|w| w.to_string()).collect();
    let mut head = vec!["method", "init"];
    head.extend(ws.iter().map(String::as_str));
    head.push("p");
    let mut s = header(&head);
    for (m, i) in ordered_rows(r.fig6.iter().map(|e| (e.method.name(), e.init.name()))) {
        let mut cells = vec![m.clone(), i.clone()];
        for w in &widths {
            cells.push(
                r.fig6
                    .iter()
                    .find(|e| e.method.name() == m && e.init.name() == i && e.width == *w)
                    .map(|e| fixed(e.success_ratio, 2))
                    .unwrap_or_else(|| "–".into()),
            );
        }
        cells.push(
            r.fig6_pvalues
                .iter()
                .find(|p| p.method.name() == m && p.init.name() == i)
                .map(|p| num(p.p_value))
                .unwrap_or_else(|| "–".into()),
        );
        s.push_str(&row(&cells));
    }
    s
}

fn findings(r: &ReproduceResults) -> String {
    if r.findings.is_empty() {
        return not_run("the findings");
    }
    r.findings
        .iter()
        .map(|f| {
            format!(
                "- {} {} — {}\n",
                if f.holds { "✔" } else { "✘" },
                f.claim,
                f.detail
            )
        })
        .collect()
}

fn score_cells(s: Option<&Score>) -> [String; 4] {
    match s {
        Some(s) => [
            fixed(s.js, 2),
            fixed(s.point_rmse_cm, 1),
            fixed(s.task_error_cm, 1),
            fixed(s.realism, 2),
        ],
        None => ["–".into(), "–".into(), "–".into(), "–".into()],
    }
}

/// The ground-truth means of both sets side by side, with the real-movement reference and
/// the measured spread.
fn ground_truth(r: &ReproduceResults) -> String {
    let g = &r.ground_truth;
    if g.means.is_empty() {
        return not_run("the ground-truth benchmark");
    }
    let mut sets: Vec<&str> = Vec::new();
    for m in &g.means {
        if !sets.contains(&m.set.as_str()) {
            sets.push(&m.set);
        }
    }
    let mut head: Vec<String> = vec!["movement".into()];
    for set in &sets {
        for what in ["nMSE", "wrist cm", "task cm", "realism"] {
            head.push(format!("{set}: {what}"));
        }
    }
    let mut s = header(&head.iter().map(String::as_str).collect::<Vec<_>>());
    let reference = |set: &str| -> Option<&GroundTruthMean> {
        g.means
            .iter()
            .find(|m| m.set == set && m.method.as_str() == "ss-gplvm" && m.init.as_str() == "lines")
            .or_else(|| g.means.iter().find(|m| m.set == set))
    };
    // model rows: every method × init, in order of first appearance
    let mut cells: Vec<(&str, &str)> = Vec::new();
    for m in &g.means {
        if !cells.contains(&(m.method.as_str(), m.init.as_str())) {
            cells.push((&m.method, &m.init));
        }
    }
    for (method, init) in cells {
        let default = (method, init) == ("ss-gplvm", "lines");
        let label = format!(
            "{} ({}){}, calibrated task request",
            method_label(method),
            init_label(init),
            if default { ", **default**" } else { "" }
        );
        let mut c = vec![label];
        for set in &sets {
            let m = g
                .means
                .iter()
                .find(|m| m.set == *set && m.method.as_str() == method && m.init.as_str() == init);
            c.extend(score_cells(m.map(|m| &m.task)));
        }
        s.push_str(&row(&c));
    }
    type Pick = fn(&GroundTruthMean) -> Option<Score>;
    let others: [(&str, Pick); 9] = [
        ("baseline: nearest task copy", |m| {
            Some(m.baselines.nearest_task_copy)
        }),
        (
            "baseline: blend of the bracketing pair, λ from the task values",
            |m| Some(m.baselines.blend),
        ),
        (
            "baseline: the same blend, λ calibrated to the height",
            |m| Some(m.baselines.calibrated_blend),
        ),
        (
            "baseline: registered blend (all training movements registered in time, kernel-averaged in the height, calibrated)",
            |m| Some(m.baselines.registered_blend),
        ),
        ("baseline: joint-space DMP, blended endpoints", |m| {
            Some(m.baselines.joint_dmp)
        }),
        (
            "reference: a real training movement (mean over all of them)",
            |m| Some(m.real_mean),
        ),
        (
            "reference: mean of the training movements (ignores the task)",
            |m| Some(m.baselines.mean_demo),
        ),
        ("reference: best training movement (sees the answer)", |m| {
            Some(m.baselines.best_demo)
        }),
        (
            "reference: best modulation, SS-GPLVM (sees the answer)",
            |m| m.best_modulation,
        ),
    ];
    for (label, pick) in &others {
        let mut c = vec![label.to_string()];
        for set in &sets {
            let v = reference(set).and_then(pick);
            c.extend(score_cells(v.as_ref()));
        }
        s.push_str(&row(&c));
    }
    s.push('\n');
    for set in &sets {
        if let Some(m) = reference(set) {
            s.push_str(&format!(
                "- {set} ({} held-out movements): a real training movement's mean nMSE {} = the \
                 mean movement's {} + the spread {}.\n",
                m.n,
                fixed(m.real_mean.js, 3),
                fixed(m.baselines.mean_demo.js, 3),
                fixed(m.spread_js, 3)
            ));
        }
    }
    for rr in &g.real_realism {
        s.push_str(&format!(
            "- {}: realism of real movements judged against one another {}–{} (means per \
             held-out movement {}–{}).\n",
            rr.set,
            fixed(rr.range.min, 2),
            fixed(rr.range.max, 2),
            fixed(rr.range.held_out_mean_min, 2),
            fixed(rr.range.held_out_mean_max, 2)
        ));
    }
    s.push_str(&format!(
        "- {} fits of {} iterations.\n",
        g.n_fits, g.iterations
    ));
    s
}

/// Every way of serving the task request from the default fits (SS-GPLVM from the lines),
/// both sets side by side.
fn variants(r: &ReproduceResults) -> String {
    let g = &r.ground_truth;
    let defaults: Vec<&GroundTruthMean> = g
        .means
        .iter()
        .filter(|m| m.method.as_str() == "ss-gplvm" && m.init.as_str() == "lines")
        .collect();
    let Some(first) = defaults.first().filter(|m| !m.variants.is_empty()) else {
        return not_run("the task-request variants of the default fit");
    };
    let mut head: Vec<String> = vec!["SS-GPLVM (lines): DMP learned on / task map".into()];
    for m in &defaults {
        for what in ["nMSE", "wrist cm", "task cm", "realism"] {
            head.push(format!("{}: {what}", m.set));
        }
    }
    let mut s = header(&head.iter().map(String::as_str).collect::<Vec<_>>());
    for v in &first.variants {
        let mut c = vec![v.name.clone()];
        for m in &defaults {
            let score = m
                .variants
                .iter()
                .find(|w| w.name == v.name)
                .map(|w| &w.score);
            c.extend(score_cells(score));
        }
        s.push_str(&row(&c));
    }
    s
}

fn bandwidth(r: &ReproduceResults) -> String {
    let g = &r.ground_truth;
    if g.registered_blend_sensitivity.is_empty() {
        return not_run("the registered blend's bandwidth table");
    }
    let mut s = header(&["set", "κ", "nMSE", "wrist cm", "task cm", "realism"]);
    for b in &g.registered_blend_sensitivity {
        let [a, w, t, re] = score_cells(Some(&b.score));
        s.push_str(&row(&[b.set.clone(), num(b.kappa), a, w, t, re]));
    }
    s
}

/// The limits of a benchmark's movements: the factors on the demonstrated speeds and
/// accelerations (`None`: not limited), and how an acceleration limit is kept.
fn limits_text(speed: Option<f64>, accel: Option<f64>, planned: &str) -> String {
    let limit = |f: Option<f64>, what: &str| match f {
        Some(f) => format!("{} × the demonstrated {what}", num(f)),
        None => format!("{what} not limited"),
    };
    format!(
        "{}, {} ({})",
        limit(speed, "speeds"),
        limit(accel, "accelerations"),
        if accel.is_some() {
            planned
        } else {
            "the speed online"
        }
    )
}

/// The obstacle-avoidance benchmark: one row per method.
pub fn coupling(r: &ReproduceResults) -> String {
    let c = &r.coupling;
    if c.summary.is_empty() {
        return not_run("the obstacle-avoidance benchmark");
    }
    let mut s = format!(
        "Avoidance {}, influence {} m; {} scenes; demonstrated peak joint speed {} rad/s. \
         Limited rows: {}.\n\n",
        serde_json::to_string(&c.avoidance).unwrap_or_default(),
        num(c.influence),
        c.rows.len() / c.summary.len(),
        num(c.demonstrated_peak_joint_velocity),
        limits_text(
            c.speed_limit,
            c.acceleration_limit,
            "planned over each movement"
        ),
    );
    s.push_str(&header(&[
        "method",
        "avoidable",
        "success",
        "no contact",
        "goal ≤ 1 cm",
        "swivel, orientation ≤ 5°",
        "fails: contact / goal / constraints / error",
        "min clearance mean (worst), cm",
        "path-length ratio",
        "peak joint speed / demonstrated (mean)",
        "peak joint acceleration / demonstrated, mean (max)",
        "unavoidable: mean clearance cm, goal error cm",
    ]));
    let pct = |x: f64| format!("{:.0} %", 100.0 * x);
    for m in &c.summary {
        s.push_str(&row(&[
            m.method.clone(),
            m.avoidable_scenes.to_string(),
            format!("**{}**", pct(m.success_rate)),
            pct(m.clear_rate),
            pct(m.goal_rate),
            pct(m.constraint_rate),
            format!(
                "{} / {} / {} / {}",
                m.failures[0], m.failures[1], m.failures[2], m.failures[3]
            ),
            format!(
                "{:.2} ({:.2})",
                100.0 * m.mean_min_clearance,
                100.0 * m.worst_min_clearance
            ),
            format!("{:.3}", m.mean_path_length_ratio),
            format!(
                "{:.2} (uncoupled {:.2})",
                m.mean_peak_velocity_ratio,
                m.uncoupled_peak_joint_velocity / c.demonstrated_peak_joint_velocity.max(1e-300)
            ),
            format!(
                "{:.1} ({:.1}; uncoupled {:.2})",
                m.mean_acceleration_ratio,
                m.max_acceleration_ratio,
                m.uncoupled_max_acceleration_ratio
            ),
            format!(
                "{}: {:.2}, {:.2}",
                m.unavoidable_scenes,
                100.0 * m.unavoidable_mean_min_clearance,
                100.0 * m.unavoidable_mean_goal_error
            ),
        ]));
    }
    s
}

/// The punch obstacle scenes: one row per method.
pub fn coupling_punch(r: &ReproduceResults) -> String {
    let Some(c) = r.coupling.punch.as_ref().filter(|c| !c.summary.is_empty()) else {
        return not_run("the punch obstacle scenes");
    };
    let mut s = format!(
        "Avoidance {}, influence {} m; {} scenes per method; re-solve on onset {}, after the \
         obstacle {}; family variance {} (training points {}); task tolerance {} cm, variance \
         bound {}×. Every movement: {}.\n\n",
        serde_json::to_string(&c.avoidance).unwrap_or_default(),
        num(c.influence),
        c.rows.len() / c.summary.len(),
        c.resolve.onset,
        c.resolve.after,
        sci(c.family_variance),
        sci(c.training_variance),
        num(100.0 * c.tolerance),
        num(c.variance_bound),
        limits_text(
            c.speed_limit,
            c.acceleration_limit,
            "planned by the stepper on its events"
        ),
    );
    s.push_str(&header(&[
        "method",
        "solvable (height change)",
        "success",
        "height-change success",
        "no contact",
        "height ≤ 1 cm",
        "variance ≤ bound",
        "fails: contact / height / variance / error",
        "min clearance mean (worst), cm",
        "height error mean (max), cm",
        "variance ratio mean (max)",
        "peak joint speed ratio mean (max)",
        "peak acceleration / demonstrated, mean (max)",
        "unsolvable",
    ]));
    let pct = |x: f64| format!("{:.0} %", 100.0 * x);
    let opt = |x: Option<f64>| x.map_or("–".to_string(), |v| format!("{v:.2}"));
    for m in &c.summary {
        s.push_str(&row(&[
            m.method.clone(),
            format!("{} ({})", m.scenes, m.height_change_scenes),
            format!("**{}**", pct(m.success_rate)),
            pct(m.height_change_success_rate),
            pct(m.clear_rate),
            pct(m.task_rate),
            m.variance_rate.map_or("–".to_string(), pct),
            format!(
                "{} / {} / {} / {}",
                m.failures[0], m.failures[1], m.failures[2], m.failures[3]
            ),
            format!(
                "{:.2} ({:.2})",
                100.0 * m.mean_min_clearance,
                100.0 * m.worst_min_clearance
            ),
            format!(
                "{:.2} ({:.2})",
                100.0 * m.mean_task_error,
                100.0 * m.max_task_error
            ),
            format!(
                "{} ({})",
                opt(m.mean_variance_ratio),
                opt(m.max_variance_ratio)
            ),
            format!(
                "{:.2} ({:.2})",
                m.mean_peak_speed_ratio, m.max_peak_speed_ratio
            ),
            format!(
                "{:.1} ({:.1})",
                m.mean_acceleration_ratio, m.max_acceleration_ratio
            ),
            m.unsolvable_scenes.to_string(),
        ]));
    }
    s.push_str(&height_changes_md(c));
    s
}

/// One line per method: the height changes asked at each phase, refused (the wrist already
/// above the new height) and met.
pub(crate) fn height_changes_md(
    c: &latent_dmp::experiments::coupling_punch::CouplingPunchResult,
) -> String {
    let mut s = String::new();
    if c.summary.iter().all(|m| m.height_changes.is_empty()) {
        return s;
    }
    s.push_str(&format!(
        "\nThe family's wrist peaks at {:.0} % of the movement on average. Height changes, per phase of the change:\n\n",
        100.0 * c.family_peak_phase
    ));
    for m in &c.summary {
        let parts: Vec<String> = m
            .height_changes
            .iter()
            .map(|h| {
                format!(
                    "at {:.0} %: {} asked, {} refused ({} with the wrist already above the new height), {} of {} solvable met",
                    100.0 * h.phase,
                    h.scenes,
                    h.refused,
                    h.already_above,
                    h.successes,
                    h.solvable
                )
            })
            .collect();
        s.push_str(&format!("- {}: {}.\n", m.method, parts.join("; ")));
    }
    s
}

/// A number in scientific notation with three digits.
fn sci(x: f64) -> String {
    format!("{x:.2e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_block_is_extracted_from_the_rendered_file() {
        let r = ReproduceResults::default();
        let run = render(&r);
        for (name, text) in blocks(&r) {
            assert_eq!(extract(&run, name), Some(text.as_str()), "{name}");
            assert!(text.contains("Not run"), "{name}: {text}");
        }
        // a block given twice, or not closed, is not extracted
        let doc = format!("prose\n{}\ntable\n{}\n", begin("fig6"), end("fig6"));
        assert_eq!(extract(&doc, "fig6"), Some("table\n"));
        assert_eq!(extract(&format!("{doc}{doc}"), "fig6"), None);
        assert_eq!(extract(&begin("fig6"), "fig6"), None);
    }
}
