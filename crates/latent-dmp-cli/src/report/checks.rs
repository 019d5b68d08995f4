//! Data checks before rendering: every non-finite number of the results, by location, so the
//! report can flag what it shows as `n/a`.

use latent_dmp::experiments::results::{LatentScatter, P2, P3, ReproduceResults};

struct Scan(Vec<String>);

/// Words for a non-finite value (the report never prints `NaN`/`inf` tokens).
fn describe(x: f64) -> &'static str {
    if x.is_nan() {
        "not a number"
    } else if x > 0.0 {
        "+∞"
    } else {
        "−∞"
    }
}

impl Scan {
    fn num(&mut self, at: impl FnOnce() -> String, x: f64) {
        if !x.is_finite() {
            self.0.push(format!("{}: {}", at(), describe(x)));
        }
    }

    fn count(&mut self, at: impl FnOnce() -> String, xs: impl IntoIterator<Item = f64>) {
        let n = xs.into_iter().filter(|x| !x.is_finite()).count();
        if n > 0 {
            self.0.push(format!("{}: {n} non-finite value(s)", at()));
        }
    }

    fn p2(&mut self, at: impl FnOnce() -> String, pts: &[P2]) {
        self.count(at, pts.iter().flatten().copied());
    }

    fn p3(&mut self, at: impl FnOnce() -> String, pts: &[P3]) {
        self.count(at, pts.iter().flatten().copied());
    }

    fn scatter(&mut self, at: &str, s: &LatentScatter) {
        self.p2(|| format!("{at}.points"), &s.points);
    }
}

/// Locations and values of all non-finite numbers in `r` (empty when all are finite).
pub fn non_finite(r: &ReproduceResults) -> Vec<String> {
    let mut s = Scan(Vec::new());
    s.num(|| "config.sigma2".into(), r.config.sigma2);
    let t = &r.timing;
    for (name, v) in [
        ("total_seconds", t.total_seconds),
        ("arm_seconds", t.arm_seconds),
        ("punch_seconds", t.punch_seconds),
        ("gpy_estimate_seconds", t.gpy_estimate_seconds),
        ("gpy_seconds_per_fit", t.gpy_seconds_per_fit),
    ] {
        s.num(|| format!("timing.{name}"), v);
    }
    for (m, v) in &t.mean_fit_seconds {
        s.num(|| format!("timing.mean_fit_seconds[{m}]"), *v);
    }
    for e in &r.fig6 {
        s.num(
            || format!("fig6[{}/{}/w{}].success_ratio", e.method, e.init, e.width),
            e.success_ratio,
        );
    }
    for e in &r.fig6_pvalues {
        s.num(
            || format!("fig6_pvalues[{}/{}]", e.method, e.init),
            e.p_value,
        );
    }
    for e in &r.fig6_margins {
        s.num(
            || {
                format!(
                    "fig6_margins[×{}, {}/{}/w{}].success_ratio",
                    e.margin_scale, e.method, e.init, e.width
                )
            },
            e.success_ratio,
        );
    }
    for row in &r.table2 {
        let at = format!("table2[{}/{}]", row.method, row.init);
        for (name, v) in [
            ("e_r_mean", row.e_r_mean),
            ("e_r_std", row.e_r_std),
            ("e_r_median", row.e_r_median),
            ("e_m_ls_mean", row.e_m_ls_mean),
            ("e_m_ls_std", row.e_m_ls_std),
            ("e_m_ls_median", row.e_m_ls_median),
            ("e_m_js_mean", row.e_m_js_mean),
            ("e_m_js_std", row.e_m_js_std),
            ("e_m_js_median", row.e_m_js_median),
            ("objective", row.objective),
        ] {
            s.num(|| format!("{at}.{name}"), v);
        }
        if let Some(p) = row.paper_e_m_js_mean {
            s.num(|| format!("{at}.paper_e_m_js_mean"), p);
        }
    }
    for e in &r.fig9a {
        s.num(|| format!("fig9a[{}].sigma2", e.template), e.sigma2);
        s.num(
            || format!("fig9a[{}, σ²={}].e_m_js_mean", e.template, e.sigma2),
            e.e_m_js_mean,
        );
        s.num(
            || format!("fig9a[{}, σ²={}].e_m_js_median", e.template, e.sigma2),
            e.e_m_js_median,
        );
    }
    let b = &r.fig9b;
    for (k, i) in b.interpolants.iter().enumerate() {
        s.num(|| format!("fig9b.interpolants[{k}].lambda"), i.lambda);
        s.num(
            || format!("fig9b.interpolants[{k}].peak_hand_height"),
            i.peak_hand_height,
        );
        s.p3(|| format!("fig9b.interpolants[{k}].hand"), &i.hand);
    }
    for o in &b.originals {
        s.num(
            || format!("fig9b.originals[{}].peak_hand_height", o.label),
            o.peak_hand_height,
        );
        s.p3(|| format!("fig9b.originals[{}].hand", o.label), &o.hand);
    }
    s.p3(|| "fig9b.dmp_learned".into(), &b.dmp_learned);
    s.p3(|| "fig9b.dmp_modulated".into(), &b.dmp_modulated);
    for (name, t) in &b.templates {
        s.p2(|| format!("fig9b.templates[{name}]"), t);
    }
    let f2 = &r.fig2;
    for (name, set) in [
        ("ground_truth", &f2.ground_truth),
        ("joint", &f2.joint),
        ("ss_gplvm", &f2.ss_gplvm),
    ] {
        for (k, t) in set.iter().enumerate() {
            s.p2(|| format!("fig2.{name}[{k}]"), t);
        }
    }
    for (name, ms) in &f2.joint_angles {
        s.count(
            || format!("fig2.joint_angles[{name}]"),
            ms.iter().flatten().flatten().copied(),
        );
    }
    for (name, set) in [("demos", &r.fig5.demos), ("targets", &r.fig5.targets)] {
        for (k, t) in set.iter().enumerate() {
            s.p2(|| format!("fig5.{name}[{k}]"), t);
        }
    }
    for sc in &r.fig7 {
        s.scatter(&format!("fig7[{}]", sc.init), sc);
    }
    for m in &r.fig8 {
        let at = format!("fig8[{}/{}]", m.method, m.init);
        s.num(|| format!("{at}.e_m_js_mean"), m.e_m_js_mean);
        s.scatter(&format!("{at}.scatter"), &m.scatter);
        s.p2(|| format!("{at}.learned"), &m.learned);
        for (k, t) in m.modulated.iter().enumerate() {
            s.p2(|| format!("{at}.modulated[{k}]"), t);
        }
        let g = &m.grid;
        s.count(
            || format!("{at}.grid"),
            [g.x_min, g.x_max, g.y_min, g.y_max],
        );
        s.count(
            || format!("{at}.grid.log_variance"),
            g.log_variance.iter().copied(),
        );
    }
    s.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use latent_dmp::experiments::results::Table2Row;

    #[test]
    fn finds_nan_in_table2_and_none_in_default() {
        let mut r = ReproduceResults::default();
        assert!(non_finite(&r).is_empty());
        r.table2.push(Table2Row {
            e_m_js_std: f64::NAN,
            ..Table2Row::empty(
                latent_dmp::latent::Method::Gplvm,
                latent_dmp::init::Init::Lle.into(),
            )
        });
        r.fig9b.dmp_learned.push([0.0, f64::INFINITY, 0.0]);
        let found = non_finite(&r);
        assert_eq!(found.len(), 2, "{found:?}");
        assert_eq!(found[0], "table2[gplvm/lle].e_m_js_std: not a number");
        assert!(found[1].contains("fig9b.dmp_learned: 1"));
    }
}
