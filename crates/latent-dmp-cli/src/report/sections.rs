//! The report's content, built from [`ReproduceResults`] into a [`Document`]: run
//! configuration and timing, Table II, Fig. 6 (table and heat map), the margins sensitivity,
//! Figs. 2, 5, 7, 8, 9(a), 9(b), the findings, definitions, data checks and the CMU
//! acknowledgement. Sections whose data the run did not produce say "not run".

use latent_dmp::experiments::results::ReproduceResults;

use super::FigureFiles;
use super::document::{Align, Block, Document, Rich, Table, lit, rich};
use super::names::{
    duration, fixed, init_label, mean_std, method_label, num, ordered_methods, ordered_rows,
    row_label,
};
use super::plots::fig6_margins::method_means;

/// The acknowledgement the CMU motion capture database asks for.
pub const CMU_ACKNOWLEDGEMENT: &str = "The data used in this project was obtained from mocap.cs.cmu.edu. \
The database was created with funding from NSF EIA-0196217.";

/// The paper's statement of Table II, for the caption.
const PAPER_TABLE2: &str = "Paper (Table II): without dimensionality reduction e_{m}^{JS} = 0.75 ± 1.11, \
with PCA 5.38 ± 7.02; SS-GPLVM 0.019–0.058 over the six inits, GPLVM 0.221–2.080, \
GPLVM+back 0.324–0.894, GPDM 0.241–12.461.";

fn figure(doc: &mut Document, figures: &[FigureFiles], stem: &str, caption: Rich) {
    if figures.iter().any(|f| f.stem == stem) {
        doc.blocks.push(Block::Figure {
            stem: stem.into(),
            caption,
        });
    } else {
        doc.note(format!(
            "Figure `{stem}`: not rendered (no data in this run)."
        ));
    }
}

fn not_run(doc: &mut Document, what: &str) {
    doc.note(format!("Not run: this run has no data for {what}."));
}

fn kv(rows: Vec<(&str, String)>) -> Table {
    Table {
        header: vec![rich("setting"), rich("value")],
        align: vec![Align::Left, Align::Left],
        rows: rows
            .into_iter()
            .map(|(k, v)| vec![rich(k), lit(v)])
            .collect(),
    }
}

fn list_or_none(v: &[String]) -> String {
    if v.is_empty() {
        "–".into()
    } else {
        v.join(", ")
    }
}

/// Builds the whole document. `figures` lists the figures that were rendered; `problems`
/// are data checks and drawing failures to flag.
pub fn build(r: &ReproduceResults, figures: &[FigureFiles], problems: &[String]) -> Document {
    let mut doc = Document {
        title: "Latent Spaces for Dynamic Movement Primitives — reproduction report".into(),
        blocks: Vec::new(),
    };
    summary(&mut doc, r);
    configuration(&mut doc, r);
    timing(&mut doc, r);
    table2(&mut doc, r, figures);
    convergence(&mut doc, r);
    fig6(&mut doc, r, figures);
    margins(&mut doc, r, figures);
    floor(&mut doc, r);
    arm_figures(&mut doc, r, figures);
    coupling(&mut doc, r, figures);
    coupling_punch(&mut doc, r);
    latent_figures(&mut doc, r, figures);
    fig9a(&mut doc, r, figures);
    fig9b(&mut doc, r, figures);
    dmp_sensitivity(&mut doc, r, figures);
    super::ground_truth::section(&mut doc, r, figures);
    super::policy_improvement::section(&mut doc, r, figures);
    findings(&mut doc, r);
    definitions(&mut doc, r);
    data_checks(&mut doc, problems);
    acknowledgement(&mut doc);
    doc
}

fn summary(doc: &mut Document, r: &ReproduceResults) {
    doc.heading(2, "Summary", "summary");
    doc.para(lit(format!(
        "Reproduction of M. Bitzer and S. Vijayakumar, “Latent Spaces for Dynamic Movement \
         Primitives” (Humanoids 2009): DMPs learned and modulated in joint space and in the latent \
         spaces of PCA, GTM, UKR, GPLVM, GPLVM with back constraints, GPDM and the GPLVM with the \
         simple sequence prior (SS-GPLVM), on the 7-DoF arm data set (Figs. 2, 5, 6) and on three \
         CMU motion-capture punches (Table II, Figs. 7–9). Rendered from results.json (format \
         version {}).",
        r.format_version
    )));
    if r.config.quick {
        doc.note("Quick run: reduced sizes and iterations; the numbers check that the pipeline works and are not comparable with the paper's.");
    }
    if !r.findings.is_empty() {
        let holds = r.findings.iter().filter(|f| f.holds).count();
        doc.para(lit(format!(
            "{holds} of {} checked findings of the paper hold on this run (see Findings).",
            r.findings.len()
        )));
    }
}

fn configuration(doc: &mut Document, r: &ReproduceResults) {
    let c = &r.config;
    doc.heading(2, "Run configuration", "configuration");
    doc.table(
        None,
        kv(vec![
            (
                "quick run",
                if c.quick { "yes".into() } else { "no".into() },
            ),
            ("seed", c.seed.to_string()),
            ("optimiser iterations", c.iterations.to_string()),
            ("methods", list_or_none(&c.methods)),
            ("initialisations", list_or_none(&c.inits)),
            (
                "interpolation widths",
                if c.widths.is_empty() {
                    "–".into()
                } else {
                    c.widths
                        .iter()
                        .map(|w| w.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                },
            ),
            ("offsets per width (max)", c.max_offsets.to_string()),
            ("samples per arm movement", c.arm_samples.to_string()),
            ("frames per punch", c.punch_frames.to_string()),
            ("latent dimension", c.latent_dim.to_string()),
            ("σ² of the sequence prior", num(c.sigma2)),
            (
                "success margins",
                if c.margins.is_empty() {
                    "–".into()
                } else {
                    c.margins.clone()
                },
            ),
        ]),
    );
    if !c.notes.is_empty() {
        doc.para("Documented choices of this run:");
        doc.blocks.push(Block::List(
            c.notes.iter().map(|n| lit(n.clone())).collect(),
        ));
    }
}

fn timing(doc: &mut Document, r: &ReproduceResults) {
    let t = &r.timing;
    doc.heading(2, "Timing", "timing");
    doc.table(
        None,
        kv(vec![
            ("whole run", duration(t.total_seconds)),
            ("arm experiment (Fig. 6)", duration(t.arm_seconds)),
            (
                "punch experiments (Table II, Figs. 7–9)",
                duration(t.punch_seconds),
            ),
            ("latent-model fits", t.n_fits.to_string()),
            ("threads", t.threads.to_string()),
        ]),
    );
    if !t.mean_fit_seconds.is_empty() {
        let methods = ordered_methods(t.mean_fit_seconds.iter().map(|(m, _)| m.as_str()));
        doc.table(
            Some(rich("Mean wall time per fit:")),
            Table {
                header: vec![rich("method"), rich("seconds per fit")],
                align: vec![Align::Left, Align::Right],
                rows: methods
                    .iter()
                    .filter_map(|m| {
                        let v = t.mean_fit_seconds.iter().find(|(n, _)| n == m)?.1;
                        Some(vec![lit(method_label(m)), lit(num(v))])
                    })
                    .collect(),
            },
        );
    }
    let speed = if t.gpy_estimate_seconds.is_finite() && t.total_seconds > 0.0 {
        format!(
            " — {:.1}× the wall time of this whole run",
            t.gpy_estimate_seconds / t.total_seconds
        )
    } else {
        String::new()
    };
    doc.para(lit(format!(
        "Estimated wall time of the same GPLVM-family fits with GPy: {}{speed} (from a GPy \
         time of {} s per 500-iteration SCG fit of 99 points; the option --gpy-seconds-per-fit sets \
         the figure measured on this machine by bench/anchors/run.sh).",
        duration(t.gpy_estimate_seconds),
        num(t.gpy_seconds_per_fit)
    )));
}

fn table2(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    doc.heading(
        2,
        "Table II — reconstruction and modulation errors on the punches",
        "table2",
    );
    if r.table2.is_empty() {
        not_run(doc, "Table II (punch experiments)");
        return;
    }
    let rows = ordered_rows(r.table2.iter().map(|t| (t.method.name(), t.init.name())));
    let header = [
        "method",
        "init",
        "d",
        "e_{r} mean ± std",
        "e_{r} median",
        "e_{m}^{LS} mean ± std",
        "e_{m}^{LS} median",
        "e_{m}^{JS} mean ± std",
        "e_{m}^{JS} median",
        "paper e_{m}^{JS}",
        "ours / paper",
        "fit",
    ];
    let mut align = vec![Align::Left, Align::Left];
    align.extend([Align::Right; 9]);
    align.push(Align::Left);
    let body = rows
        .iter()
        .filter_map(|(m, i)| {
            r.table2
                .iter()
                .find(|t| t.method.name() == *m && t.init.name() == *i)
        })
        .map(|t| {
            let paper = t.paper_e_m_js_mean.map(num).unwrap_or_else(|| "–".into());
            let ratio = match t.paper_e_m_js_mean {
                Some(p) if p > 0.0 => format!("{}×", fixed(t.e_m_js_mean / p, 2)),
                _ => "–".into(),
            };
            let mut fit = Vec::new();
            if t.collapsed {
                fit.push("collapsed".to_string());
            }
            if !t.stop_reason.is_empty() {
                fit.push(t.stop_reason.clone());
            }
            vec![
                lit(method_label(t.method.name())),
                lit(init_label(t.init.name())),
                lit(t.latent_dim.to_string()),
                lit(mean_std(t.e_r_mean, t.e_r_std)),
                lit(num(t.e_r_median)),
                lit(mean_std(t.e_m_ls_mean, t.e_m_ls_std)),
                lit(num(t.e_m_ls_median)),
                Rich(vec![super::document::Inline::Strong(mean_std(
                    t.e_m_js_mean,
                    t.e_m_js_std,
                ))]),
                lit(num(t.e_m_js_median)),
                lit(paper),
                lit(ratio),
                lit(if fit.is_empty() {
                    "–".into()
                } else {
                    fit.join("; ")
                }),
            ]
        })
        .collect();
    doc.table(
        Some(rich(
            "Errors as nMSE (see Definitions) over all dimensions and, for modulation errors, all ordered pairs of punches; e_{m}^{JS} is the paper's Table II measure.",
        )),
        Table {
            header: header.iter().map(|h| rich(h)).collect(),
            align,
            rows: body,
        },
    );
    // Our per-method ranges, to set beside the paper's.
    let methods = ordered_methods(r.table2.iter().map(|t| t.method.name()));
    let ranges: Vec<String> = methods
        .iter()
        .map(|m| {
            let v: Vec<f64> = r
                .table2
                .iter()
                .filter(|t| t.method.name() == *m)
                .map(|t| t.e_m_js_mean)
                .filter(|v| v.is_finite())
                .collect();
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            match v.len() {
                0 => format!("{} n/a", method_label(m)),
                1 => format!("{} {}", method_label(m), num(lo)),
                _ => format!("{} {}–{}", method_label(m), num(lo), num(hi)),
            }
        })
        .collect();
    let caption =
        rich(&format!("{PAPER_TABLE2} This run: ")).push(lit(format!("{}.", ranges.join(", "))));
    doc.para(caption.clone());
    figure(
        doc,
        figures,
        "table2",
        rich("**Table II as a chart.** Joint-space modulation error e_{m}^{JS} (mean nMSE, log scale) per method and init; bars: this run, crosses: the paper's value. ")
            .push(caption),
    );
}

/// Table II's errors of the GPLVM family against the iteration limit (`convergence`).
fn convergence(doc: &mut Document, r: &ReproduceResults) {
    doc.heading(
        2,
        "Convergence — Table II against the optimiser's iteration limit",
        "convergence",
    );
    let c = &r.convergence;
    if c.rows.is_empty() {
        not_run(doc, "the convergence study");
        return;
    }
    let stop_label = |limit: Option<usize>| match limit {
        Some(k) if k == c.table2_iterations => format!("{k} (Table II)"),
        Some(k) => k.to_string(),
        None => format!("tolerance (≤ {})", c.tolerance_cap),
    };
    let methods = ordered_methods(
        c.means
            .iter()
            .map(|m| m.method.as_str())
            .filter(|m| *m != "all"),
    );
    let mut stops: Vec<Option<usize>> = c.limits.iter().map(|&k| Some(k)).collect();
    stops.push(None);
    let mean_of = |method: &str, limit: Option<usize>| {
        c.means
            .iter()
            .find(|m| m.method == method && m.limit == limit)
    };
    let mut header = vec![
        "stop".to_string(),
        "iterations (mean)".into(),
        "converged".into(),
        "e_{r}".into(),
        "e_{m}^{LS}".into(),
        "e_{m}^{JS}".into(),
        "e_{m}^{JS} median".into(),
    ];
    header.extend(
        methods
            .iter()
            .map(|m| format!("{} e_{{m}}^{{JS}}", method_label(m))),
    );
    let mut align = vec![Align::Left];
    align.extend(vec![Align::Right; header.len() - 1]);
    let body = stops
        .iter()
        .filter_map(|&limit| {
            let all = mean_of("all", limit)?;
            let mut row = vec![
                lit(stop_label(limit)),
                lit(fixed(all.iterations, 0)),
                lit(format!("{}/{}", all.n_converged, all.n_cells)),
                lit(num(all.e_r_mean)),
                lit(num(all.e_m_ls_mean)),
                Rich(vec![super::document::Inline::Strong(num(all.e_m_js_mean))]),
                lit(num(all.e_m_js_median)),
            ];
            row.extend(
                methods
                    .iter()
                    .map(|m| lit(mean_of(m, limit).map_or("–".into(), |x| num(x.e_m_js_mean)))),
            );
            Some(row)
        })
        .collect();
    doc.table(
        Some(lit(format!(
            "Means over the {} cells (method × init) of Table II's per-cell means (and, for the median column, medians), one SCG run per cell kept at every limit; tolerance stop: {}. {} SCG runs in {}.",
            c.n_fits,
            c.tolerance,
            c.n_fits,
            duration(c.seconds)
        ))),
        Table {
            header: header.iter().map(|h| rich(h)).collect(),
            align,
            rows: body,
        },
    );
    let cells = ordered_rows(
        c.rows
            .iter()
            .map(|x| (x.row.method.name(), x.row.init.name())),
    );
    let mut header = vec!["method".to_string(), "init".into()];
    header.extend(stops.iter().map(|&l| stop_label(l)));
    let mut align = vec![Align::Left, Align::Left];
    align.extend(vec![Align::Right; stops.len()]);
    let body = cells
        .iter()
        .map(|(m, i)| {
            let mut row = vec![lit(method_label(m)), lit(init_label(i))];
            row.extend(stops.iter().map(|&limit| {
                let cell = c.rows.iter().find(|x| {
                    x.row.method.name() == m.as_str()
                        && x.row.init.name() == i.as_str()
                        && x.limit == limit
                });
                lit(cell.map_or("–".into(), |x| match limit {
                    None => format!("{} ({} it.)", num(x.row.e_m_js_mean), x.iterations),
                    Some(_) => num(x.row.e_m_js_mean),
                }))
            }));
            row
        })
        .collect();
    doc.table(
        Some(rich(
            "Per cell: e_{m}^{JS} mean at each stop (the tolerance stop with the iterations it ran).",
        )),
        Table {
            header: header.iter().map(|h| rich(h)).collect(),
            align,
            rows: body,
        },
    );
}

fn fig6(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    doc.heading(2, "Fig. 6 — interpolation of arm movements", "fig6");
    if r.fig6.is_empty() {
        not_run(doc, "Fig. 6 (arm experiment)");
        return;
    }
    let rows = ordered_rows(r.fig6.iter().map(|e| (e.method.name(), e.init.name())));
    let mut widths: Vec<usize> = r.fig6.iter().map(|e| e.width).collect();
    widths.sort_unstable();
    widths.dedup();
    let mut header = vec![rich("method / init")];
    header.extend(widths.iter().map(|w| lit(format!("w = {w}"))));
    header.push(rich("mean"));
    header.push(rich("p-value"));
    let mut align = vec![Align::Left];
    align.extend(std::iter::repeat_n(Align::Right, widths.len() + 2));
    let body = rows
        .iter()
        .map(|(m, i)| {
            let mut row = vec![lit(row_label(m, i))];
            let mut vals = Vec::new();
            for w in &widths {
                let cell = r
                    .fig6
                    .iter()
                    .find(|e| e.method.name() == *m && e.init.name() == *i && e.width == *w);
                row.push(lit(match cell {
                    Some(e) => {
                        if e.success_ratio.is_finite() {
                            vals.push(e.success_ratio);
                        }
                        fixed(e.success_ratio, 2)
                    }
                    None => "–".into(),
                }));
            }
            row.push(lit(if vals.is_empty() {
                "–".into()
            } else {
                fixed(vals.iter().sum::<f64>() / vals.len() as f64, 2)
            }));
            let p = r
                .fig6_pvalues
                .iter()
                .find(|p| p.method.name() == *m && p.init.name() == *i);
            row.push(match p {
                Some(p) if p.p_value.is_finite() && p.p_value < 0.05 => {
                    Rich(vec![super::document::Inline::Strong(num(p.p_value))])
                }
                Some(p) => lit(num(p.p_value)),
                None => lit("–"),
            });
            row
        })
        .collect();
    let (tmin, tmax) = r.fig6.iter().fold((usize::MAX, 0), |(a, b), e| {
        (a.min(e.n_trials), b.max(e.n_trials))
    });
    doc.table(
        Some(lit(format!(
            "Ratio of successfully interpolated movements (1: all successful), {} scored movements per cell; \
             p-value of the one-sided paired t-test over widths of H0 “mean ratio ≤ joint space's” (bold: p < 0.05).",
            if tmin == tmax { tmin.to_string() } else { format!("{tmin}–{tmax}") }
        ))),
        Table { header, align, rows: body },
    );
    // The paper's claim, with this run's numbers.
    let up_to_5 = |m: &str| {
        let v: Vec<f64> = r
            .fig6
            .iter()
            .filter(|e| e.method.name() == m && e.width <= 5 && e.success_ratio.is_finite())
            .map(|e| e.success_ratio)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let methods = ordered_methods(r.fig6.iter().map(|e| e.method.name()));
    let ours: Vec<String> = methods
        .iter()
        .filter_map(|m| up_to_5(m).map(|v| format!("{} {:.2}", method_label(m), v)))
        .collect();
    let caption = Rich::from(format!(
        "**Fig. 6.** Success ratio per method × init (rows; joint space first, inits in the paper's order lines, random, PPCA, Isomap, LLE, LE) and interpolation width (columns); last column: p-value against joint space. \
         Paper: the SS-GPLVM keeps a high ratio up to width 5 and partly beyond, even from a random init; all other methods stay near joint space. \
         This run, mean ratio over widths ≤ 5: {}.",
        ours.join(", ")
    ));
    figure(doc, figures, "fig6", caption);
}

fn margins(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    doc.heading(2, "Sensitivity to the success margins", "margins");
    if r.fig6_margins.is_empty() {
        not_run(doc, "the margins sensitivity");
        return;
    }
    let means = method_means(r);
    let mut scales: Vec<f64> = means
        .iter()
        .flat_map(|(_, p)| p.iter().map(|q| q.0))
        .collect();
    scales.sort_by(f64::total_cmp);
    scales.dedup();
    let mut header = vec![rich("method")];
    header.extend(scales.iter().map(|s| lit(format!("×{s}"))));
    let mut align = vec![Align::Left];
    align.extend(std::iter::repeat_n(Align::Right, scales.len()));
    let body = means
        .iter()
        .map(|(m, pts)| {
            let mut row = vec![lit(method_label(m))];
            for s in &scales {
                row.push(lit(pts
                    .iter()
                    .find(|p| p.0 == *s)
                    .map(|p| fixed(p.1, 2))
                    .unwrap_or_else(|| "–".into())));
            }
            row
        })
        .collect();
    doc.table(
        Some(lit(format!(
            "Mean success ratio (over inits and widths) when every success margin is multiplied by the factor in the column header (×1 = Fig. 6; margins: {}).",
            if r.config.margins.is_empty() { "see Definitions" } else { r.config.margins.as_str() }
        ))),
        Table { header, align, rows: body },
    );
    figure(
        doc,
        figures,
        "fig6_margins",
        rich(
            "**Margins sensitivity.** Mean success ratio over inits and widths against the factor applied to all success margins, one line per method. A ranking that holds across scales does not depend on the exact margins.",
        ),
    );
}

/// The reproduction floor of Fig. 6: demonstrated movements reproduced by modulation alone.
fn floor(doc: &mut Document, r: &ReproduceResults) {
    if r.fig6_floor.is_empty() {
        return;
    }
    doc.heading(3, "Reproduction floor", "floor");
    let mut keys = Vec::new();
    for e in &r.fig6_floor {
        let k = (e.method, e.init);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let header = vec![
        rich("method"),
        rich("init"),
        rich("demos reproduced"),
        rich("trials"),
    ];
    let align = vec![Align::Left, Align::Left, Align::Right, Align::Right];
    let rows = keys
        .iter()
        .map(|(m, i)| {
            let cells: Vec<_> = r
                .fig6_floor
                .iter()
                .filter(|e| e.method == *m && e.init == *i)
                .collect();
            let n: usize = cells.iter().map(|e| e.n_trials).sum();
            let ok: f64 = cells
                .iter()
                .map(|e| e.success_ratio * e.n_trials as f64)
                .sum();
            vec![
                lit(method_label(m.name())),
                lit(i.to_string()),
                lit(fixed(if n == 0 { 0.0 } else { ok / n as f64 }, 2)),
                lit(n.to_string()),
            ]
        })
        .collect();
    doc.table(
        Some(lit(
            "Fraction of the demonstrated movements themselves that pass the success margins when the DMP learned on the first demonstration is modulated to their own latent start and goal (no interpolation). This bounds what interpolation can reach with these margins.".to_string(),
        )),
        Table { header, align, rows },
    );
}

fn arm_figures(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    doc.heading(2, "Fig. 2 and Fig. 5 — the arm data set", "arm");
    let has2 =
        !(r.fig2.ground_truth.is_empty() && r.fig2.joint.is_empty() && r.fig2.ss_gplvm.is_empty());
    let has5 = !(r.fig5.demos.is_empty() && r.fig5.targets.is_empty());
    if !has2 && !has5 && r.fig2.joint_angles.is_empty() {
        not_run(doc, "Figs. 2 and 5 (arm experiment)");
        return;
    }
    figure(
        doc,
        figures,
        "fig5",
        Rich::from(format!(
            "**Fig. 5.** DLR arm data set in task space (end-effector horizontal position x and height y): demonstrated upward movements (blue) and the movements to interpolate between them (red), interpolation width {} (the paper shows width 5, its Fig. 6 column 5).",
            r.fig5.width
        )),
    );
    figure(
        doc,
        figures,
        "fig2",
        Rich::from(format!(
            "**Fig. 2.** Interpolated movements (width {}) in task space: (a) DMP learned and modulated in joint space, (b) in the SS-GPLVM latent space; ground truth dashed black, generated movements red. \
             Paper: in joint space the modulated movements leave the task manifold and change shape; in the SS-GPLVM space they follow the desired straight upward movements. \
             (The paper plots the inverse-kinematics function; here the end-effector paths are shown.)",
            r.fig2.width
        )),
    );
    if !r.fig2.joint_angles.is_empty() {
        figure(
            doc,
            figures,
            "fig2_joints",
            rich(
                "**Fig. 2, joint angles.** The seven joint angles over the samples of each interpolated movement: ground truth, joint-space DMP and SS-GPLVM DMP.",
            ),
        );
    }
}

/// Obstacle avoidance through the latent map on the arm (`coupling`).
fn coupling(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    doc.heading(2, "Obstacle avoidance on the arm", "coupling");
    let c = &r.coupling;
    if c.summary.is_empty() {
        not_run(doc, "the obstacle-avoidance benchmark");
        return;
    }
    doc.para(rich(
        "Beyond the paper: one sphere (radius 3–8 cm) per scene on the unperturbed flange path of an interpolated Fig. 6 movement, at a random phase in 0.2–0.8; the coupled movement runs to 1.5 T. \
         Success: no contact, the flange at 1.5 T within 1 cm of the unperturbed end, swivel and tool orientation within 5° at every sample. \
         Methods: the SS-GPLVM latent DMP coupled through the decoder and the flange Jacobian (damped least squares), the joint-space DMP coupled through the flange Jacobian, \
         and a Cartesian flange DMP with the same coupling plus the analytic IK at the demonstrated swivel angle (`cartesian-ik`, which knows the IK; unlimited, as a movement_primitives user runs it, and `cartesian-ik-envelope`, under the same limits as the latent and joint-space rows: by default the demonstrated joint speeds and accelerations, the path slowed by a time scaling planned over the whole movement). \
         Scenes whose sphere contains the start or the end are unavoidable and left out of the rates.",
    ));
    let md = super::results_md::coupling(r);
    doc.para(lit(md.lines().next().unwrap_or_default().to_string()));
    let mut table = Table {
        header: [
            "method",
            "avoidable",
            "success",
            "no contact",
            "goal",
            "constraints",
            "fails c/g/k/e",
            "clearance mean (worst), cm",
            "path ratio",
            "peak speed / demo",
            "peak acceleration / demo, mean (max)",
            "µs per step",
        ]
        .iter()
        .map(|h| rich(h))
        .collect(),
        align: vec![Align::Left; 12],
        rows: Vec::new(),
    };
    let pct = |x: f64| format!("{:.0} %", 100.0 * x);
    for m in &c.summary {
        table.rows.push(
            [
                m.method.clone(),
                m.avoidable_scenes.to_string(),
                pct(m.success_rate),
                pct(m.clear_rate),
                pct(m.goal_rate),
                pct(m.constraint_rate),
                format!(
                    "{}/{}/{}/{}",
                    m.failures[0], m.failures[1], m.failures[2], m.failures[3]
                ),
                format!(
                    "{} ({})",
                    num(100.0 * m.mean_min_clearance),
                    num(100.0 * m.worst_min_clearance)
                ),
                num(m.mean_path_length_ratio),
                num(m.mean_peak_velocity_ratio),
                format!(
                    "{} ({})",
                    num(m.mean_acceleration_ratio),
                    num(m.max_acceleration_ratio)
                ),
                num(1e6 * m.seconds_per_step),
            ]
            .into_iter()
            .map(lit)
            .collect(),
        );
    }
    doc.table(None, table);
    figure(
        doc,
        figures,
        "coupling",
        rich(
            "**Obstacle avoidance.** A few scenes in the task plane (base y, height z): the sphere (grey disc of its radius, centred on the unperturbed path), the unperturbed flange path (dashed) and each method's coupled path.",
        ),
    );
}

/// Obstacle avoidance on the punches (`coupling.punch`).
fn coupling_punch(doc: &mut Document, r: &ReproduceResults) {
    doc.heading(2, "Obstacle avoidance on the punches", "coupling-punch");
    let Some(c) = r.coupling.punch.as_ref().filter(|c| !c.summary.is_empty()) else {
        not_run(doc, "the punch obstacle scenes");
        return;
    };
    doc.para(rich(
        "Beyond the paper: one sphere (radius 3–6 cm) per scene on the method's own uncoupled wrist path of a jab asked for a peak wrist height in the demonstrated range, at a random phase in 0.2–0.6; \
         the height-change scenes also ask for another demonstrated height while running (at 30 % and at 10 % of the movement; the wrist peaks at about 40 %). \
         Success: no wrist contact, the peak wrist height within 1 cm of the (final) request, and the largest GP predictive variance along the path at most the bound times the largest along the family's uncoupled movements (the joint-space DMP has no variance and is judged on the first two). \
         Methods: the SS-GPLVM latent DMP coupled through the decoder and the wrist's kinematic Jacobian, and the joint-space DMP coupled through the kinematic Jacobian alone; both re-solve their goal for the height under the coupling as configured. \
         Scenes whose sphere holds the start or the end, or whose height change is refused without an obstacle, are unsolvable and left out of the rates.",
    ));
    let md = super::results_md::coupling_punch(r);
    doc.para(lit(md.lines().next().unwrap_or_default().to_string()));
    let mut table = Table {
        header: [
            "method",
            "scenes (height change)",
            "success",
            "height-change success",
            "no contact",
            "height",
            "variance",
            "fails c/h/v/e",
            "clearance mean (worst), cm",
            "height error mean (max), cm",
            "variance ratio mean (max)",
            "peak speed ratio",
            "peak acceleration / demo, mean (max)",
        ]
        .iter()
        .map(|h| rich(h))
        .collect(),
        align: vec![Align::Left; 13],
        rows: Vec::new(),
    };
    let pct = |x: f64| format!("{:.0} %", 100.0 * x);
    let opt = |x: Option<f64>| x.map_or("–".to_string(), num);
    for m in &c.summary {
        table.rows.push(
            [
                m.method.clone(),
                format!("{} ({})", m.scenes, m.height_change_scenes),
                pct(m.success_rate),
                pct(m.height_change_success_rate),
                pct(m.clear_rate),
                pct(m.task_rate),
                m.variance_rate.map_or("–".to_string(), pct),
                format!(
                    "{}/{}/{}/{}",
                    m.failures[0], m.failures[1], m.failures[2], m.failures[3]
                ),
                format!(
                    "{} ({})",
                    num(100.0 * m.mean_min_clearance),
                    num(100.0 * m.worst_min_clearance)
                ),
                format!(
                    "{} ({})",
                    num(100.0 * m.mean_task_error),
                    num(100.0 * m.max_task_error)
                ),
                format!(
                    "{} ({})",
                    opt(m.mean_variance_ratio),
                    opt(m.max_variance_ratio)
                ),
                num(m.mean_peak_speed_ratio),
                format!(
                    "{} ({})",
                    num(m.mean_acceleration_ratio),
                    num(m.max_acceleration_ratio)
                ),
            ]
            .into_iter()
            .map(lit)
            .collect(),
        );
    }
    doc.table(None, table);
    let changes = super::results_md::height_changes_md(c);
    for line in changes.lines().filter(|l| !l.trim().is_empty()) {
        doc.para(lit(line.trim_start_matches("- ").to_string()));
    }
}

fn latent_figures(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    doc.heading(
        2,
        "Fig. 7 and Fig. 8 — latent spaces of the punches",
        "latent",
    );
    if r.fig7.is_empty() && r.fig8.is_empty() {
        not_run(doc, "Figs. 7 and 8 (punch experiments)");
        return;
    }
    if !r.fig7.is_empty() {
        figure(
            doc,
            figures,
            "fig7",
            rich(
                "**Fig. 7.** The initialisations of the 99 latent points of the punch data (first two dimensions). Green: high punch, blue: low punch, red: very low punch, as in the paper.",
            ),
        );
    }
    if !r.fig8.is_empty() {
        let chosen: Vec<String> = r
            .fig8
            .iter()
            .map(|m| {
                format!(
                    "{} (e_m^JS = {})",
                    row_label(m.method.name(), m.init.name()),
                    num(m.e_m_js_mean)
                )
            })
            .collect();
        figure(
            doc,
            figures,
            "fig8",
            Rich::from(format!(
                "**Fig. 8.** Selected latent spaces: {}. Dots: latent positions coloured as in Fig. 7; yellow line: DMP learned on the first punch; dark grey lines: the DMP modulated to the other punches; shading: log GP predictive variance (light: low variance, i.e. high confidence). \
                 Paper: (a) the best standard GPLVM (Isomap init) whose modulated DMPs miss the other punches, (b) the SS-GPLVM whose punches lie on regular parallel curves.",
                chosen.join("; ")
            )),
        );
    }
}

fn fig9a(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    doc.heading(2, "Fig. 9(a) — choice of template and σ²", "fig9a");
    if r.fig9a.is_empty() {
        not_run(doc, "Fig. 9(a) (σ² sweep)");
        return;
    }
    let mut templates: Vec<String> = Vec::new();
    for e in &r.fig9a {
        if !templates.contains(&e.template) {
            templates.push(e.template.clone());
        }
    }
    let mut sigmas: Vec<f64> = r.fig9a.iter().map(|e| e.sigma2).collect();
    sigmas.sort_by(f64::total_cmp);
    sigmas.dedup();
    let mut header = vec![rich("template")];
    header.extend(sigmas.iter().map(|s| lit(format!("σ² = {}", num(*s)))));
    let mut align = vec![Align::Left];
    align.extend(std::iter::repeat_n(Align::Right, sigmas.len()));
    let body = templates
        .iter()
        .map(|t| {
            let mut row = vec![lit(t.clone())];
            for s in &sigmas {
                let e = r
                    .fig9a
                    .iter()
                    .find(|e| &e.template == t && e.sigma2.total_cmp(s).is_eq());
                row.push(lit(e
                    .map(|e| format!("{} ({})", num(e.e_m_js_mean), num(e.e_m_js_median)))
                    .unwrap_or_else(|| "–".into())));
            }
            row
        })
        .collect();
    doc.table(
        Some(rich("SS-GPLVM joint-space modulation error e_{m}^{JS}, mean (median), per template and σ² of the simple sequence prior.")),
        Table { header, align, rows: body },
    );
    figure(
        doc,
        figures,
        "fig9a",
        rich(
            "**Fig. 9(a).** Left: the templates Z̄ of the simple sequence prior as latent curves; right: SS-GPLVM e_{m}^{JS} (mean) against σ² on log-log axes, one line per template. \
              Paper: errors are low as long as σ² is low enough, the exact value does not matter; one of its templates gives unacceptable results, the others show that the exact template matters little.",
        ),
    );
}

fn dmp_sensitivity(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    use latent_dmp::experiments::dmp_sensitivity::summarise;
    doc.heading(
        2,
        "DMP learning parameters — what the modulation error depends on",
        "dmp-sensitivity",
    );
    let all = summarise(&r.dmp_sensitivity);
    if all.is_empty() {
        not_run(doc, "the DMP sensitivity study");
        return;
    }
    doc.para(rich(
        "The fitted punch models of Table II, re-evaluated with other DMP learning parameters (a DMP costs microseconds; the latent models are not refitted). \
         e_{m}^{JS} is Table II's measure (one DMP modulated to the other punches); the reproduction nMSE is each punch's DMP run to its own latent start and goal, in latent space. \
         SS-GPLVM columns: mean over the initialisations of the per-fit mean e_{m}^{JS}; standard: the same over GPLVM, GPLVM+back and GPDM.",
    ));
    let default = &r.config.dmp;
    let same_rest = |s: &latent_dmp::experiments::dmp_sensitivity::ConfigSummary| {
        s.width_overlap == default.width_overlap
            && s.substeps == default.substeps
            && s.degenerate_rel == default.degenerate_rel
    };
    let mut estimators: Vec<String> = Vec::new();
    let mut bases: Vec<usize> = Vec::new();
    for c in all.iter().filter(|c| same_rest(c)) {
        if !estimators.contains(&c.derivatives) {
            estimators.push(c.derivatives.clone());
        }
        if !bases.contains(&c.n_basis) {
            bases.push(c.n_basis);
        }
    }
    bases.sort_unstable();
    let mut header = vec![rich("derivatives")];
    header.extend(bases.iter().map(|n| lit(format!("n = {n}"))));
    header.extend([
        lit(format!("SS inits ≤ 0.1 (n = {})", default.n_basis)),
        lit(format!("standard (n = {})", default.n_basis)),
        lit(format!("reproduction (n = {})", default.n_basis)),
    ]);
    let mut align = vec![Align::Left];
    align.extend(std::iter::repeat_n(Align::Right, bases.len() + 3));
    let rows = estimators
        .iter()
        .map(|e| {
            let label = if *e == default.derivatives.name() {
                format!("{e} (default)")
            } else {
                e.clone()
            };
            let mut row = vec![lit(label)];
            for n in &bases {
                let c = all
                    .iter()
                    .find(|c| same_rest(c) && &c.derivatives == e && c.n_basis == *n);
                row.push(lit(c.map(|c| num(c.ss_mean)).unwrap_or_else(|| "–".into())));
            }
            let at = all
                .iter()
                .find(|c| same_rest(c) && &c.derivatives == e && c.n_basis == default.n_basis);
            row.extend(match at {
                Some(c) => [
                    lit(format!("{} of {}", c.ss_below, c.ss_count)),
                    lit(num(c.standard_mean)),
                    lit(num(c.ss_reproduction)),
                ],
                None => [lit("–"), lit("–"), lit("–")],
            });
            row
        })
        .collect();
    doc.table(
        Some(rich(
            "SS-GPLVM e_{m}^{JS} (mean over initialisations) per derivative estimator and number of basis functions n.",
        )),
        Table {
            header,
            align,
            rows,
        },
    );
    // One field at a time around the default.
    let varied: Vec<(
        String,
        &latent_dmp::experiments::dmp_sensitivity::ConfigSummary,
    )> = all
        .iter()
        .filter(|c| c.derivatives == default.derivatives.name() && c.n_basis == default.n_basis)
        .map(|c| {
            let what = if c.width_overlap != default.width_overlap {
                format!("width overlap ρ = {}", num(c.width_overlap))
            } else if c.substeps != default.substeps {
                format!("RK4 substeps = {}", c.substeps)
            } else if c.degenerate_rel != default.degenerate_rel {
                format!("degenerate threshold = {}", num(c.degenerate_rel))
            } else {
                "default".into()
            };
            (what, c)
        })
        .collect();
    if varied.len() > 1 {
        let header = [
            "setting",
            "SS-GPLVM mean",
            "SS-GPLVM max",
            "SS inits ≤ 0.1",
            "standard",
            "joint space",
        ]
        .iter()
        .map(|h| rich(h))
        .collect();
        let rows = varied
            .iter()
            .map(|(what, c)| {
                vec![
                    lit(what.clone()),
                    lit(num(c.ss_mean)),
                    lit(num(c.ss_max)),
                    lit(format!("{} of {}", c.ss_below, c.ss_count)),
                    lit(num(c.standard_mean)),
                    lit(c.joint.map(num).unwrap_or_else(|| "–".into())),
                ]
            })
            .collect();
        doc.table(
            Some(lit(format!(
                "One parameter at a time around the default ({}, n = {}): e_m^JS means.",
                default.derivatives.name(),
                default.n_basis
            ))),
            Table {
                header,
                align: vec![
                    Align::Left,
                    Align::Right,
                    Align::Right,
                    Align::Right,
                    Align::Right,
                    Align::Right,
                ],
                rows,
            },
        );
    }
    // Random-initialisation fits against the lines fit of the same method.
    let objectives: Vec<String> = ["gplvm", "gplvm-back", "gpdm", "ss-gplvm"]
        .iter()
        .filter_map(|m| {
            let row = |i: &str| {
                r.table2
                    .iter()
                    .find(|t| t.method.name() == *m && t.init.name() == i)
            };
            let (l, x) = (row("lines")?, row("random")?);
            Some(format!(
                "{}: random {} (e_m^JS {}) against lines {} ({})",
                method_label(m),
                fixed(x.objective, 1),
                num(x.e_m_js_mean),
                fixed(l.objective, 1),
                num(l.e_m_js_mean)
            ))
        })
        .collect();
    if !objectives.is_empty() {
        doc.para(lit(format!(
            "Final objectives (−log posterior, lower is better) of the random-initialisation fits: {}.",
            objectives.join("; ")
        )));
    }
    figure(
        doc,
        figures,
        "dmp_sensitivity",
        rich(
            "**DMP sensitivity.** SS-GPLVM e_{m}^{JS} (left) and latent reproduction nMSE (right), means over initialisations, against the number of basis functions, one line per derivative estimator.",
        ),
    );
}

fn fig9b(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    doc.heading(2, "Fig. 9(b) — interpolated punches", "fig9b");
    let b = &r.fig9b;
    if b.interpolants.is_empty() && b.originals.is_empty() {
        not_run(doc, "Fig. 9(b) (punch interpolation)");
        return;
    }
    let mut rows: Vec<Vec<Rich>> = b
        .originals
        .iter()
        .map(|o| {
            vec![
                lit(format!("original: {}", o.label)),
                lit("–"),
                lit(fixed(o.peak_hand_height, 3)),
            ]
        })
        .collect();
    rows.extend(b.interpolants.iter().map(|i| {
        vec![
            lit("interpolated DMP"),
            lit(fixed(i.lambda, 3)),
            lit(fixed(i.peak_hand_height, 3)),
        ]
    }));
    doc.table(
        Some(rich("Peak height of the punch hand relative to the shoulder (metres); λ = 0 is the high punch, λ = 1 the very low punch.")),
        Table {
            header: vec![rich("trajectory"), rich("λ"), rich("peak hand height [m]")],
            align: vec![Align::Left, Align::Right, Align::Right],
            rows,
        },
    );
    // Are the interpolants ordered and between the two end punches?
    let mut verdict = String::new();
    let hi = b
        .originals
        .iter()
        .find(|o| o.label.to_lowercase().contains("high"));
    let vlo = b
        .originals
        .iter()
        .find(|o| o.label.to_lowercase().contains("very"));
    if let (Some(hi), Some(vlo)) = (hi, vlo) {
        let (lo_h, hi_h) = (
            hi.peak_hand_height.min(vlo.peak_hand_height),
            hi.peak_hand_height.max(vlo.peak_hand_height),
        );
        let tol = 0.05 * (hi_h - lo_h).abs();
        let inside = b
            .interpolants
            .iter()
            .filter(|i| i.peak_hand_height >= lo_h - tol && i.peak_hand_height <= hi_h + tol)
            .count();
        let mut sorted: Vec<_> = b.interpolants.iter().collect();
        sorted.sort_by(|a, c| a.lambda.total_cmp(&c.lambda));
        let monotone = sorted
            .windows(2)
            .all(|w| w[1].peak_hand_height <= w[0].peak_hand_height + tol);
        verdict = format!(
            " This run: {inside} of {} interpolated peaks lie between the high ({:.3} m) and very low ({:.3} m) punch peaks (5% tolerance); peak height {} with λ.",
            b.interpolants.len(),
            hi.peak_hand_height,
            vlo.peak_hand_height,
            if monotone {
                "decreases monotonically"
            } else {
                "is not monotone"
            }
        );
    }
    figure(
        doc,
        figures,
        "fig9b",
        Rich::from(format!(
            "**Fig. 9(b).** Punch-hand trajectories of DMPs interpolated in the SS-GPLVM latent space (z₀ and g linearly interpolated between the high and the very low punch), drawn in the sagittal plane: horizontal axis the forward distance x, vertical axis the height y of the hand relative to the shoulder (metres, equal scale). \
             Black dots: original high and very low punches; grey dots: original low punch; blue crosses: DMP learned on the high punch; red crosses: DMP modulated to the very low punch; dashed lines: {} interpolated punches. \
             Paper: 9 interpolated punches with intermediate heights.{verdict}",
            b.interpolants.len()
        )),
    );
}

fn findings(doc: &mut Document, r: &ReproduceResults) {
    doc.heading(2, "Findings", "findings");
    if r.findings.is_empty() {
        not_run(doc, "the findings (no claim was checked)");
        return;
    }
    doc.para("Each qualitative claim of the paper, checked on this run (✔ holds, ✘ does not):");
    doc.blocks.push(Block::List(
        r.findings
            .iter()
            .map(|f| {
                Rich(vec![super::document::Inline::Strong(format!(
                    "{} {}",
                    if f.holds { "✔" } else { "✘" },
                    f.claim
                ))])
                .push(lit(format!(" — {}", f.detail)))
            })
            .collect(),
    ));
}

fn definitions(doc: &mut Document, r: &ReproduceResults) {
    doc.heading(2, "Definitions", "definitions");
    doc.blocks.push(Block::List(vec![
        rich("**nMSE** of a trajectory ŷ against its target y, per data dimension d: e_{d} = (1/T) Σ_{t} (ŷ_{td} − y_{td})^{2} / Var_{d}, with Var_{d} the variance of dimension d over all training samples; constant dimensions are excluded. Means, standard deviations and medians are over all per-dimension values (and all ordered pairs of punches for modulation errors)."),
        rich("**Reconstruction error** e_{r}: nMSE between the data and its reconstruction from the latent points through the generative mapping."),
        rich("**Latent-space modulation error** e_{m}^{LS}: nMSE, in latent space, between a punch's latent sequence and the DMP learned on another punch with z_{0} and g set to the target's."),
        rich("**Joint-space modulation error** e_{m}^{JS}: the same after mapping the modulated DMP trajectory to joint space; it combines e_{r} and e_{m}^{LS} (Table II)."),
        lit(format!(
            "Success margins (Fig. 6): an interpolated arm movement is successful when it follows the expected task-space trajectory and resolves the redundancy as the inverse kinematics does, within these margins: {}.",
            if r.config.margins.is_empty() { "not recorded in this run" } else { r.config.margins.as_str() }
        )),
        rich("**p-value** (Fig. 6): one-sided paired t-test over the widths of H0 “the mean success ratio is smaller than or equal to joint space's”."),
    ]));
}

fn data_checks(doc: &mut Document, problems: &[String]) {
    doc.heading(2, "Data checks", "checks");
    if problems.is_empty() {
        doc.para("All numbers of the results are finite and every figure was drawn.");
    } else {
        doc.note(lit(format!(
            "{} problem(s) found; non-finite numbers are shown as “n/a” and left out of the figures:",
            problems.len()
        )));
        doc.blocks.push(Block::List(
            problems.iter().map(|p| lit(p.clone())).collect(),
        ));
    }
}

fn acknowledgement(doc: &mut Document) {
    doc.heading(2, "Acknowledgement and reference", "acknowledgement");
    doc.para(lit(CMU_ACKNOWLEDGEMENT));
    doc.para(lit(
        "M. Bitzer and S. Vijayakumar, “Latent Spaces for Dynamic Movement Primitives”, 9th IEEE-RAS International Conference on Humanoid Robots (Humanoids), 2009.",
    ));
}
