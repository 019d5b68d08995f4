//! The paper's qualitative findings, checked against a run's numbers.
//!
//! Each check states the claim as the paper makes it, the operational test used here, and
//! the numbers behind the verdict, so the report can say plainly which hold.

use super::results::{Finding, ReproduceResults, RowInit, Table2Row};
use crate::latent::Method;

/// The standard GP latent variable models the SS-GPLVM is compared with.
const STANDARD: [Method; 3] = [Method::Gplvm, Method::GplvmBack, Method::Gpdm];

fn rows(r: &ReproduceResults, method: Method) -> Vec<&Table2Row> {
    r.table2.iter().filter(|x| x.method == method).collect()
}

fn fmt(v: f64) -> String {
    if v.abs() >= 0.01 || v == 0.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.2e}")
    }
}

/// Number of Fig. 6 p-values below 0.05 for the SS-GPLVM (`ss = true`) or the other methods.
fn significant(r: &ReproduceResults, ss: bool) -> usize {
    r.fig6_pvalues
        .iter()
        .filter(|p| (p.method == Method::SsGplvm) == ss && p.p_value < 0.05)
        .count()
}

/// Check every finding that the run has the numbers for.
pub fn check(r: &ReproduceResults) -> Vec<Finding> {
    let mut out = Vec::new();
    let ss = rows(r, Method::SsGplvm);
    if !ss.is_empty() {
        out.extend(lowest_per_init(r, &ss));
        let range = SsRange::of(&ss);
        let std_best = r
            .table2
            .iter()
            .filter(|x| STANDARD.contains(&x.method))
            .min_by(|a, b| a.e_m_js_mean.total_cmp(&b.e_m_js_mean));
        if let Some(b) = std_best {
            out.push(no_standard_reaches(b, &range));
        }
        out.extend(joint_and_pca_poor(r, &range));
        if ss.len() > 1 {
            out.push(little_init_dependence(r, &ss, &range, std_best));
        }
    }
    out.extend(low_sigma2(r));
    out.extend(intermediate_heights(r));
    out.extend(arm_success(r));
    out
}

/// The SS-GPLVM's best and worst e_m^JS over its initialisations.
struct SsRange {
    best: f64,
    worst: f64,
}

impl SsRange {
    fn of(ss: &[&Table2Row]) -> Self {
        Self {
            best: ss.iter().map(|x| x.e_m_js_mean).fold(f64::MAX, f64::min),
            worst: ss.iter().map(|x| x.e_m_js_mean).fold(f64::MIN, f64::max),
        }
    }
}

/// 1. SS-GPLVM lowest e_m^JS for every initialisation.
fn lowest_per_init(r: &ReproduceResults, ss: &[&Table2Row]) -> Option<Finding> {
    let mut detail = Vec::new();
    let mut holds = true;
    for s in ss {
        let best_other = r
            .table2
            .iter()
            .filter(|x| STANDARD.contains(&x.method) && x.init == s.init)
            .map(|x| (x.e_m_js_mean, x.method))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((v, m)) = best_other {
            let ok = s.e_m_js_mean < v;
            holds &= ok;
            detail.push(format!(
                "{}: SS {} vs best standard {} ({m}){}",
                s.init,
                fmt(s.e_m_js_mean),
                fmt(v),
                if ok { "" } else { " ✘" }
            ));
        }
    }
    (!detail.is_empty()).then(|| Finding {
        claim: "The SS-GPLVM has the lowest joint-space modulation error e_m^JS for every \
                initialisation (Table II)."
            .into(),
        holds,
        detail: detail.join("; "),
    })
}

/// 2. No standard method reaches the SS-GPLVM's error.
fn no_standard_reaches(b: &Table2Row, ss: &SsRange) -> Finding {
    Finding {
        claim: "No standard method (GPLVM, back-constrained GPLVM, GPDM) from any \
                initialisation reaches the SS-GPLVM's modulation error."
            .into(),
        holds: b.e_m_js_mean > ss.worst,
        detail: format!(
            "best standard: {} ({}, {}); SS-GPLVM range {} … {}",
            fmt(b.e_m_js_mean),
            b.method,
            b.init,
            fmt(ss.best),
            fmt(ss.worst)
        ),
    }
}

/// 3. Joint space and PCA are poor.
fn joint_and_pca_poor(r: &ReproduceResults, ss: &SsRange) -> Option<Finding> {
    let j = rows(r, Method::Joint).first().map(|x| x.e_m_js_mean)?;
    let pca = rows(r, Method::Pca)
        .iter()
        .map(|x| x.e_m_js_mean)
        .fold(f64::MAX, f64::min);
    let pca_ok = pca == f64::MAX || pca > 5.0 * ss.worst;
    Some(Finding {
        claim: "Modulation in joint space and in PCA latent spaces is poor (paper: \
                0.75 ± 1.11 and 5.38 ± 7.02 against 0.02–0.06 for the SS-GPLVM)."
            .into(),
        holds: j > 5.0 * ss.worst && pca_ok,
        detail: format!(
            "joint {}; best PCA {}; worst SS-GPLVM {} (test: both > 5× the worst \
             SS-GPLVM)",
            fmt(j),
            if pca == f64::MAX {
                "not run".into()
            } else {
                fmt(pca)
            },
            fmt(ss.worst)
        ),
    })
}

/// 4. Little dependence on the initialisation.
fn little_init_dependence(
    r: &ReproduceResults,
    ss: &[&Table2Row],
    range: &SsRange,
    std_best: Option<&Table2Row>,
) -> Finding {
    let gp = rows(r, Method::Gplvm);
    let spread = |v: &[f64]| {
        let lo = v.iter().cloned().fold(f64::MAX, f64::min);
        let hi = v.iter().cloned().fold(f64::MIN, f64::max);
        hi / lo.max(1e-300)
    };
    let ss_spread = spread(&ss.iter().map(|x| x.e_m_js_mean).collect::<Vec<_>>());
    let gp_spread =
        (gp.len() > 1).then(|| spread(&gp.iter().map(|x| x.e_m_js_mean).collect::<Vec<_>>()));
    Finding {
        claim: "SS-GPLVM results depend little on the initialisation (paper: \
                0.019–0.058 over six initialisations)."
            .into(),
        holds: range.worst - range.best <= 0.5 * (std_best.map_or(f64::MAX, |b| b.e_m_js_mean))
            || ss_spread <= gp_spread.unwrap_or(f64::MAX),
        detail: format!(
            "SS-GPLVM max/min over inits {:.1}×{}; absolute range {} … {}",
            ss_spread,
            gp_spread
                .map(|g| format!(" (GPLVM {g:.1}×)"))
                .unwrap_or_default(),
            fmt(range.best),
            fmt(range.worst)
        ),
    }
}

/// 5. σ² below a threshold.
fn low_sigma2(r: &ReproduceResults) -> Option<Finding> {
    if r.fig9a.is_empty() {
        return None;
    }
    let small: Vec<f64> = r
        .fig9a
        .iter()
        .filter(|x| x.sigma2 <= 1e-3 + 1e-15)
        .map(|x| x.e_m_js_mean)
        .collect();
    let good = small.iter().filter(|&&v| v < 0.1).count();
    Some(Finding {
        claim: "With σ² low enough the SS-GPLVM's modulation error is low and the exact \
                σ² and template matter little (Fig. 9(a); the paper found one template \
                unacceptable)."
            .into(),
        holds: !small.is_empty() && good * 4 >= small.len() * 3,
        detail: format!(
            "{good} of {} (template, σ² ≤ 1e-3) cells have e_m^JS < 0.1",
            small.len()
        ),
    })
}

/// 6. Interpolated punch heights between the demonstrations'.
fn intermediate_heights(r: &ReproduceResults) -> Option<Finding> {
    if r.fig9b.interpolants.is_empty() || r.fig9b.originals.len() < 3 {
        return None;
    }
    let hi = r.fig9b.originals[0].peak_hand_height;
    let lo = r.fig9b.originals[2].peak_hand_height;
    let (a, b) = (hi.min(lo), hi.max(lo));
    let tol = 0.05 * (b - a);
    let inside = r
        .fig9b
        .interpolants
        .iter()
        .filter(|x| x.peak_hand_height >= a - tol && x.peak_hand_height <= b + tol)
        .count();
    Some(Finding {
        claim: "Punches interpolated between the high and the very low punch have \
                intermediate heights (Fig. 9(b))."
            .into(),
        holds: inside == r.fig9b.interpolants.len(),
        detail: format!(
            "{inside} of {} interpolants peak within [{:.3}, {:.3}] m (±5 %); heights {}",
            r.fig9b.interpolants.len(),
            a,
            b,
            r.fig9b
                .interpolants
                .iter()
                .map(|x| format!("{:.3}", x.peak_hand_height))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

/// 7. Arm: SS-GPLVM high up to width 5, the others near joint space.
fn arm_success(r: &ReproduceResults) -> Option<Finding> {
    if r.fig6.is_empty() {
        return None;
    }
    let mean_to5 = |method: Method, init: RowInit| {
        let v: Vec<f64> = r
            .fig6
            .iter()
            .filter(|x| x.method == method && x.init == init && x.width <= 5)
            .map(|x| x.success_ratio)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let joint = mean_to5(Method::Joint, RowInit::None).unwrap_or(0.0);
    let mut ss_vals = Vec::new();
    let mut others = Vec::new();
    let mut seen: Vec<(Method, RowInit)> = Vec::new();
    for e in &r.fig6 {
        let key = (e.method, e.init);
        if seen.contains(&key) || e.method == Method::Joint {
            continue;
        }
        seen.push(key);
        if let Some(v) = mean_to5(e.method, e.init) {
            if e.method == Method::SsGplvm {
                ss_vals.push(v);
            } else {
                others.push((v, format!("{} ({})", e.method, e.init)));
            }
        }
    }
    if ss_vals.is_empty() {
        return None;
    }
    let ss_mean = ss_vals.iter().sum::<f64>() / ss_vals.len() as f64;
    let best_other = others
        .iter()
        .cloned()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((0.0, "none".into()));
    let ss_cells = |ss: bool| {
        r.fig6_pvalues
            .iter()
            .filter(|p| (p.method == Method::SsGplvm) == ss)
            .count()
    };
    Some(Finding {
        claim: "On the arm, the SS-GPLVM keeps a high success ratio up to width 5 \
                while the other methods stay near joint space (Fig. 6)."
            .into(),
        holds: ss_mean >= 0.5 && ss_mean > best_other.0,
        detail: format!(
            "mean ratio for widths ≤ 5: SS-GPLVM {:.2} (over {} inits), joint space \
             {:.2}, best other {:.2} ({}); p < 0.05 against joint space for {} of {} \
             SS-GPLVM inits and {} of {} other method × init cells",
            ss_mean,
            ss_vals.len(),
            joint,
            best_other.0,
            best_other.1,
            significant(r, true),
            ss_cells(true),
            significant(r, false),
            ss_cells(false),
        ),
    })
}
