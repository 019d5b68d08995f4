//! The report section "Beyond the paper: generated movements against real ones", from
//! `results.json`'s `ground_truth` (see [`latent_dmp::experiments::ground_truth`]).

use latent_dmp::experiments::ground_truth::{GroundTruth, GroundTruthMean};
use latent_dmp::experiments::results::ReproduceResults;
use latent_dmp::pipeline::baselines::{REGISTERED_BLEND_BANDWIDTH, Score};

use super::FigureFiles;
use super::document::{Align, Block, Document, Rich, Table, lit, rich};
use super::names::{fixed, init_label, method_label};

/// The method and init of the library's default fit (the SS-GPLVM from the lines).
const DEFAULT: (&str, &str) = ("ss-gplvm", "lines");

fn cells(s: &Score, n: usize) -> Vec<Rich> {
    vec![
        lit(fixed(s.js, 2)),
        lit(fixed(s.point_rmse_cm, 1)),
        lit(fixed(s.task_error_cm, 1)),
        lit(fixed(s.realism, 2)),
        lit(n.to_string()),
    ]
}

fn table_header() -> (Vec<Rich>, Vec<Align>) {
    (
        vec![
            rich("movement"),
            rich("nMSE"),
            rich("wrist RMS [cm]"),
            rich("task error [cm]"),
            rich("realism"),
            rich("n"),
        ],
        vec![
            Align::Left,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
        ],
    )
}

/// The baselines and references of a set (identical in every cell's means).
fn baselines(m: &GroundTruthMean) -> Vec<(&'static str, Score)> {
    let mut v = vec![
        ("baseline: nearest task copy", m.baselines.nearest_task_copy),
        ("baseline: blend (task λ)", m.baselines.blend),
        ("baseline: calibrated blend", m.baselines.calibrated_blend),
        (
            "baseline: registered blend (all movements, registered in time)",
            m.baselines.registered_blend,
        ),
        ("baseline: joint-space DMP", m.baselines.joint_dmp),
        (
            "reference: mean of the training movements",
            m.baselines.mean_demo,
        ),
        (
            "reference: a real training movement (mean over all of them)",
            m.real_mean,
        ),
        (
            "reference: best training movement (oracle)",
            m.baselines.best_demo,
        ),
    ];
    if let Some(b) = m.best_modulation {
        v.push(("reference: best modulation, SS-GPLVM (oracle)", b));
    }
    v
}

fn set_table(doc: &mut Document, g: &GroundTruth, set: &str) {
    let means: Vec<&GroundTruthMean> = g.means.iter().filter(|m| m.set == set).collect();
    let Some(first) = means.first() else {
        return;
    };
    let (header, align) = table_header();
    let mut rows = Vec::new();
    for m in &means {
        let mut r = vec![lit(format!(
            "{} ({}), task-conditioned",
            method_label(&m.method),
            init_label(&m.init)
        ))];
        r.extend(cells(&m.task, m.n));
        rows.push(r);
    }
    let ss = means
        .iter()
        .find(|m| (m.method.as_str(), m.init.as_str()) == DEFAULT)
        .unwrap_or(first);
    for (name, s) in baselines(ss) {
        let mut r = vec![lit(name)];
        r.extend(cells(&s, ss.n));
        rows.push(r);
    }
    doc.table(
        Some(lit(format!(
            "{set}: means over the {} held-out movements (leave-one-out). nMSE in joint space \
             (training variance), wrist-path RMS relative to the shoulder, |task value of the \
             movement − requested| and realism (1 = as long and fast as the real movement).",
            first.n
        ))),
        Table {
            header,
            align,
            rows,
        },
    );
    if !ss.variants.is_empty() {
        let (head, align) = table_header();
        let rows = ss
            .variants
            .iter()
            .map(|v| {
                let mut r = vec![lit(v.name.clone())];
                r.extend(cells(&v.score, ss.n));
                r
            })
            .collect();
        doc.table(
            Some(lit(format!(
                "{set}, {} from the lines: the ways of serving the task request from the same \
                 fits (the latent sequence the DMP is learned on / the task map, interpolated \
                 or calibrated to the requested height).",
                method_label(DEFAULT.0)
            ))),
            Table {
                header: head,
                align,
                rows,
            },
        );
    }
    // The default fit judged against real movements at that height.
    let t = ss.task;
    let copy = ss.baselines.nearest_task_copy;
    let rm = ss.real_mean;
    let real: Vec<_> = g.movements.iter().filter(|m| m.set == set).collect();
    let (lmin, lmax) = real
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, m| {
            (a.0.min(m.path_length_cm), a.1.max(m.path_length_cm))
        });
    let (smin, smax) = real
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, m| {
            (a.0.min(m.peak_speed), a.1.max(m.peak_speed))
        });
    let inside = |v: f64, lo: f64, hi: f64| {
        if v >= lo && v <= hi {
            "inside"
        } else {
            "outside"
        }
    };
    let r = ss.baselines.registered_blend;
    let realism = match g.real_realism.iter().find(|r| r.set == set) {
        Some(rr) => format!(
            "mean realism {} ({} the range of the real movements judged against one another, \
             {}–{}, and of their means per held-out movement, {}–{})",
            fixed(t.realism, 2),
            inside(
                t.realism,
                rr.range.held_out_mean_min,
                rr.range.held_out_mean_max
            ),
            fixed(rr.range.min, 2),
            fixed(rr.range.max, 2),
            fixed(rr.range.held_out_mean_min, 2),
            fixed(rr.range.held_out_mean_max, 2),
        ),
        None => format!("mean realism {}", fixed(t.realism, 2)),
    };
    doc.para(lit(format!(
        "{set}, default fit ({} from the lines): task error {} cm (goal ≤ 1 cm: {}). Against \
         a real movement at that height: nMSE {} where the nearest task copy has {} (task \
         error {} cm) and a real training movement {} on average ({} of the real mean); \
         wrist RMS {} cm against {} and {} cm. The pointwise decomposition, measured: a real \
         training movement's mean nMSE to the held-out one, {}, is the mean movement's {} \
         plus the spread of the real movements about their mean, {}. Registered blend, the \
         strongest movement made without a model: nMSE {}, \
         wrist RMS {} cm, task error {} cm, realism {}; the model is {} in nMSE and {} in \
         wrist RMS. Mean \
         path length {} cm ({} the real movements' range {}–{} cm), mean peak speed {} cm per \
         duration ({} the range {}–{}); {}. Mean of the training movements: nMSE {}, wrist RMS {} cm, task error {} cm, realism \
         {}.",
        method_label(DEFAULT.0),
        fixed(t.task_error_cm, 2),
        if t.task_error_cm <= 1.0 {
            "reached"
        } else {
            "not reached"
        },
        fixed(t.js, 2),
        fixed(copy.js, 2),
        fixed(copy.task_error_cm, 1),
        fixed(rm.js, 2),
        relative(t.js, rm.js),
        fixed(t.point_rmse_cm, 1),
        fixed(copy.point_rmse_cm, 1),
        fixed(rm.point_rmse_cm, 1),
        fixed(rm.js, 2),
        fixed(ss.baselines.mean_demo.js, 2),
        fixed(ss.spread_js, 2),
        fixed(r.js, 2),
        fixed(r.point_rmse_cm, 1),
        fixed(r.task_error_cm, 2),
        fixed(r.realism, 2),
        relative(t.js, r.js),
        relative(t.point_rmse_cm, r.point_rmse_cm),
        fixed(t.path_length_cm, 1),
        inside(t.path_length_cm, lmin, lmax),
        fixed(lmin, 1),
        fixed(lmax, 1),
        fixed(t.peak_speed, 1),
        inside(t.peak_speed, smin, smax),
        fixed(smin, 1),
        fixed(smax, 1),
        realism,
        fixed(ss.baselines.mean_demo.js, 2),
        fixed(ss.baselines.mean_demo.point_rmse_cm, 1),
        fixed(ss.baselines.mean_demo.task_error_cm, 1),
        fixed(ss.baselines.mean_demo.realism, 2),
    )));
}

/// Why pointwise error cannot rank a realistic movement above an average, with the measured
/// spread of every set, and the goal retired for it.
fn decomposition(doc: &mut Document, g: &GroundTruth, sets: &[&str]) {
    let per_set: Vec<String> = sets
        .iter()
        .filter_map(|set| {
            let m = g
                .means
                .iter()
                .find(|m| m.set == *set && (m.method.as_str(), m.init.as_str()) == DEFAULT)
                .or_else(|| g.means.iter().find(|m| m.set == *set))?;
            Some(format!(
                "{set}: spread {}, mean movement {}, a real training movement {} ({} % of it \
                 the spread)",
                fixed(m.spread_js, 2),
                fixed(m.baselines.mean_demo.js, 2),
                fixed(m.real_mean.js, 2),
                fixed(100.0 * m.spread_js / m.real_mean.js, 0)
            ))
        })
        .collect();
    if per_set.is_empty() {
        return;
    }
    doc.para(lit(format!(
        "What pointwise error can say. For any movement X judged against real movements Y_k \
         of one condition, with Ȳ their mean, the mean squared error splits as \
         (1/K) Σ_k ‖X − Y_k‖² = ‖X − Ȳ‖² + (1/K) Σ_k ‖Y_k − Ȳ‖², the second term the spread \
         of the real movements; the nMSE is such an error. So the task-blind mean, and any \
         blend of movements, wins nMSE by construction, and a realistic movement, one that \
         could have been recorded, cannot beat it: the fair reference for a generated \
         movement is a real movement at that height, the nearest task copy and the mean \
         over all real training movements of their nMSE to the held-out one (rows \
         “reference: a real training movement”). Measured per set (nMSE, means over the \
         held-out movements): {}. The benchmark's former goal of beating every baseline by \
         10 % in nMSE and wrist RMS is retired for this reason: the blends it included are \
         averages, which the decomposition favours, not better movements.",
        per_set.join("; ")
    )));
}

/// `a` against `b` as "x % lower" / "x % higher".
fn relative(a: f64, b: f64) -> String {
    let p = 100.0 * (a / b - 1.0);
    if p <= 0.0 {
        format!("{} % lower", fixed(-p, 0))
    } else {
        format!("{} % higher", fixed(p, 0))
    }
}

/// The registered blend's leave-one-out means per relative bandwidth and set.
fn sensitivity_table(doc: &mut Document, g: &GroundTruth) {
    if g.registered_blend_sensitivity.is_empty() {
        return;
    }
    let (mut header, mut align) = table_header();
    header[0] = rich("set, κ");
    header.pop();
    align.pop();
    let rows = g
        .registered_blend_sensitivity
        .iter()
        .map(|b| {
            let mut r = vec![lit(format!("{}, κ = {}", b.set, b.kappa))];
            let mut c = cells(&b.score, 0);
            c.pop();
            r.extend(c);
            r
        })
        .collect();
    doc.table(
        Some(lit(format!(
            "Registered blend by relative bandwidth κ (kernel width in standard deviations of \
             the training task values), leave-one-out means. The default κ = {} is the one of \
             lowest pooled nMSE whose mean task error stays ≤ 1 cm on both sets.",
            REGISTERED_BLEND_BANDWIDTH
        ))),
        Table {
            header,
            align,
            rows,
        },
    );
}

/// Appends the section.
pub fn section(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    doc.heading(
        2,
        "Beyond the paper: generated movements against real ones",
        "ground-truth",
    );
    let g = &r.ground_truth;
    if g.rows.is_empty() {
        doc.note("Not run: this run has no data for the ground-truth benchmark.");
        return;
    }
    doc.para(lit(
        "The paper could not judge generated punches quantitatively for want of ground truth \
         (§V). Trial 13_17 has it: 7 straight left jabs and 9 straight right crosses of one \
         actor. For each set and each movement in turn, every model is fitted on the other \
         movements (every 2nd frame, 33 poses), a movement is generated for the held-out \
         movement's measured peak wrist height with the pipeline's task request, and compared \
         with the real movement. Baselines need no latent model: the training movement nearest \
         in task value, the blend of the two bracketing movements (λ from the task values, and \
         λ calibrated so that the blend reaches the requested height), the registered blend \
         (every training movement registered in time at full extension, then averaged with \
         Gaussian weights in the task value, the kernel's centre calibrated to the requested \
         height) and a joint-space DMP with blended endpoints. The mean of the training movements ignores the task; the best \
         training movement and the best modulation see the answer (references, not \
         competitors). Realism is the geometric mean of the wrist path length and peak \
         speed ratios to the real movement: averages of misaligned movements are shorter and \
         slower, so they score below 1.",
    ));
    let mut sets: Vec<&str> = Vec::new();
    for m in &g.means {
        if !sets.contains(&m.set.as_str()) {
            sets.push(&m.set);
        }
    }
    for set in &sets {
        set_table(doc, g, set);
    }
    decomposition(doc, g, &sets);
    sensitivity_table(doc, g);
    doc.para(lit(format!(
        "{} fits in {:.1} s (wall, in parallel).",
        g.n_fits, g.seconds
    )));
    if figures.iter().any(|f| f.stem == "ground_truth") {
        doc.blocks.push(Block::Figure {
            stem: "ground_truth".into(),
            caption: Rich::from(
                "**Generated against real.** Wrist paths relative to the shoulder (forward x, \
                 height y, metres, equal scale) of the held-out movement nearest each set's \
                 median height: the real movement (black), the default model's task-conditioned \
                 movement (red), and the baselines.",
            ),
        });
    } else {
        doc.note("Figure `ground_truth`: not rendered (no data in this run).");
    }
}
