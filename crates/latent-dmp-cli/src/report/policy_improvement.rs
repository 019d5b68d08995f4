//! The report section "Beyond the paper: learning by trial", from `results.json`'s
//! `policy_improvement` (see [`latent_dmp::experiments::policy_improvement`]), and its
//! generated block of `docs/RESULTS.md`.

use latent_dmp::experiments::policy_improvement::{PolicyImprovement, Quartiles, SpaceResult};
use latent_dmp::experiments::results::ReproduceResults;

use super::FigureFiles;
use super::document::{Align, Block, Document, Table, lit, rich};
use super::names::{duration, fixed, method_label};

/// Display name of a searched space (`ss-gplvm+residual` → "SS-GPLVM + joint residual").
fn space_label(name: &str) -> String {
    match name.strip_suffix("+residual") {
        Some(base) => format!("{} + joint residual", method_label(base)),
        None => method_label(name),
    }
}

fn max(v: &[f64]) -> f64 {
    v.iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max)
}

fn rollouts(q: &Quartiles) -> String {
    format!(
        "{} ({}–{})",
        fixed(q.median, 0),
        fixed(q.q1, 0),
        fixed(q.q3, 0)
    )
}

const HEADER: [&str; 9] = [
    "case",
    "space",
    "parameters",
    "≤ 1 cm",
    "rollouts to 1 cm, median (quartiles)",
    "final error [cm], median",
    "final cost, median",
    "orientation [°], median / max",
    "swivel [°], median / max",
];

/// One table row per (case, space) of the arm comparison, as plain strings.
fn arm_rows(p: &PolicyImprovement) -> Vec<[String; 9]> {
    let Some(arm) = &p.arm else {
        return Vec::new();
    };
    let row = |case: &str, r: &SpaceResult| {
        [
            case.to_string(),
            space_label(&r.space),
            r.parameters.to_string(),
            format!("{}/{}", r.reached, r.rollouts_to_tolerance.len()),
            rollouts(&r.rollouts),
            fixed(100.0 * r.error.median, 2),
            fixed(Quartiles::of(&r.final_cost).median, 4),
            format!(
                "{} / {}",
                fixed(r.orientation.median, 1),
                fixed(max(&r.orientation_deg), 1)
            ),
            format!(
                "{} / {}",
                fixed(r.swivel.median, 1),
                fixed(max(&r.swivel_deg), 1)
            ),
        ]
    };
    arm.via_point
        .iter()
        .map(|r| row("arm via-point", r))
        .chain(
            arm.outside
                .iter()
                .map(|r| row("arm, outside the family", r)),
        )
        .collect()
}

/// The punch target in words.
fn punch_line(p: &PolicyImprovement) -> Option<String> {
    let t = p.punch.as_ref()?;
    let reached = t.rollouts_to_tolerance.iter().flatten().count();
    let var = max(&t.final_variance);
    Some(format!(
        "Punch target (SS-GPLVM latent, wrist {} cm above the highest demonstrated punch at full extension): \
         initial error {} cm; final error median {} cm (quartiles {}–{}); ≤ 1 cm in {reached}/{} seeds, \
         rollouts to it {} of at most {}; largest GP variance along the final punches {} = {}× the largest \
         along the demonstrated family ({}).",
        fixed(100.0 * (t.target[1] - t.demonstrated_peak), 0),
        fixed(100.0 * t.initial_error, 2),
        fixed(100.0 * t.error.median, 2),
        fixed(100.0 * t.error.q1, 2),
        fixed(100.0 * t.error.q3, 2),
        t.rollouts_to_tolerance.len(),
        t.rollouts.as_ref().map_or("–".into(), rollouts),
        t.cap,
        fixed(var, 4),
        fixed(var / t.family_variance, 2),
        fixed(t.family_variance, 4),
    ))
}

/// The generated block `policy-improvement` of `docs/RESULTS.md`.
pub fn block(r: &ReproduceResults) -> String {
    let p = &r.policy_improvement;
    let rows = arm_rows(p);
    if rows.is_empty() {
        return "Not run: this run has no data for the policy-improvement benchmark.\n".into();
    }
    let mut s = format!(
        "| {} |\n|{}\n",
        HEADER.join(" | "),
        "---|".repeat(HEADER.len())
    );
    for row in rows {
        s.push_str(&format!("| {} |\n", row.join(" | ")));
    }
    if let Some(line) = punch_line(p) {
        s.push_str(&format!("\n{line}\n"));
    }
    s
}

/// The report section.
pub fn section(doc: &mut Document, r: &ReproduceResults, figures: &[FigureFiles]) {
    doc.heading(
        2,
        "Beyond the paper: learning by trial (policy improvement)",
        "policy-improvement",
    );
    let p = &r.policy_improvement;
    let rows = arm_rows(p);
    if rows.is_empty() {
        doc.note("Not run: this run has no data for the policy-improvement benchmark.");
        return;
    }
    let arm = p.arm.as_ref();
    let (seeds, cap, tol) = arm.map_or((0, 0, 0.01), |a| {
        (
            a.config.seeds.len(),
            a.config.pibb.updates * a.config.pibb.rollouts_per_update,
            a.config.tolerance,
        )
    });
    doc.para(lit(format!(
        "PI-BB with dmpbbo's arm-demo settings (10 rollouts per update, eliteness 10, covariance \
         decay 0.9; cost = via-point distance + 10⁻⁴ · mean squared joint acceleration) on the \
         forcing weights of the DMP in the SS-GPLVM latent space, a 2-D PCA latent space and joint \
         space, {seeds} seeds, each search stopped once the mean's task error is ≤ {} cm or at \
         {cap} rollouts. Orientation and swivel: largest deviation of the final movement from the \
         demonstrated tool orientation and swivel angle (Fig. 6's constraints, 5° margins). \
         Benchmark time {}.",
        fixed(100.0 * tol, 0),
        duration(p.seconds)
    )));
    let mut align = vec![Align::Left, Align::Left];
    align.extend(vec![Align::Right; HEADER.len() - 2]);
    doc.table(
        None,
        Table {
            header: HEADER.iter().map(|h| rich(h)).collect(),
            align,
            rows: rows
                .into_iter()
                .map(|row| row.into_iter().map(lit).collect())
                .collect(),
        },
    );
    if let Some(line) = punch_line(p) {
        doc.para(lit(line));
    }
    if figures.iter().any(|f| f.stem == "policy_improvement") {
        doc.blocks.push(Block::Figure {
            stem: "policy_improvement".into(),
            caption: rich(
                "**Learning curves.** Task error of the search mean (cm, log scale) against the \
                 exploration rollouts: median over the seeds (line) and quartiles (band), per space; \
                 a search stopped at 1 cm holds its last value.",
            ),
        });
    }
}
