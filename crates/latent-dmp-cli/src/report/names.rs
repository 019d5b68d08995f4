//! Display names, the paper's row order, and number formatting shared by all renderers.

/// Paper order of the method rows (`joint` first, as Fig. 6's first line).
const METHOD_ORDER: [&str; 8] = [
    "joint",
    "pca",
    "gtm",
    "ukr",
    "gplvm",
    "gplvm-back",
    "gpdm",
    "ss-gplvm",
];

/// Paper order of the initialisations (`none` for methods without one).
const INIT_ORDER: [&str; 7] = ["none", "lines", "random", "pca", "isomap", "lle", "le"];

/// Human-readable method name (unknown names are shown as given).
pub fn method_label(name: &str) -> String {
    match name {
        "joint" => "joint space".into(),
        "pca" => "PCA".into(),
        "gtm" => "GTM".into(),
        "ukr" => "UKR".into(),
        "gplvm" => "GPLVM".into(),
        "gplvm-back" => "GPLVM+back".into(),
        "gpdm" => "GPDM".into(),
        "ss-gplvm" => "SS-GPLVM".into(),
        "ss-gplvm-task" => "SS-GPLVM, task-aligned prior".into(),
        other => other.into(),
    }
}

/// Human-readable init name (unknown names are shown as given; `none` is "–").
pub fn init_label(name: &str) -> String {
    match name {
        "none" | "" => "–".into(),
        "lines" => "lines".into(),
        "random" => "random".into(),
        "pca" => "PPCA".into(),
        "isomap" => "Isomap".into(),
        "lle" => "LLE".into(),
        "le" => "LE".into(),
        other => other.into(),
    }
}

/// `"GPLVM / lines"`, or just the method for init-free methods.
pub fn row_label(method: &str, init: &str) -> String {
    if init == "none" || init.is_empty() {
        method_label(method)
    } else {
        format!("{} / {}", method_label(method), init_label(init))
    }
}

fn rank(order: &[&str], name: &str) -> usize {
    order.iter().position(|m| *m == name).unwrap_or(order.len())
}

/// The distinct `(method, init)` pairs of `pairs`, in the paper's order (unknown names after
/// the known ones, in order of first appearance).
pub fn ordered_rows<'a>(
    pairs: impl IntoIterator<Item = (&'a str, &'a str)>,
) -> Vec<(String, String)> {
    let mut rows: Vec<(String, String)> = Vec::new();
    for (m, i) in pairs {
        if !rows.iter().any(|(rm, ri)| rm == m && ri == i) {
            rows.push((m.to_string(), i.to_string()));
        }
    }
    // Stable sort keeps first-appearance order among unknown names.
    rows.sort_by_key(|(m, i)| (rank(&METHOD_ORDER, m), rank(&INIT_ORDER, i)));
    rows
}

/// The distinct methods of `names`, in the paper's order.
pub fn ordered_methods<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    ordered_rows(names.into_iter().map(|m| (m, "none")))
        .into_iter()
        .map(|(m, _)| m)
        .collect()
}

/// Formats a number for a table: `n/a` when not finite, scientific notation when very small
/// or large, three decimals otherwise.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        "n/a".into()
    } else if x == 0.0 {
        "0".into()
    } else if x.abs() < 1e-3 || x.abs() >= 1e5 {
        format!("{x:.2e}")
    } else {
        format!("{x:.3}")
    }
}

/// Formats a number with `digits` decimals (`n/a` when not finite).
pub fn fixed(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "n/a".into()
    }
}

/// `mean ± std` with [`num`].
pub fn mean_std(mean: f64, std: f64) -> String {
    format!("{} ± {}", num(mean), num(std))
}

/// Formats seconds as `1.23 s`, `4 min 05 s` or `1 h 02 min`.
pub fn duration(seconds: f64) -> String {
    if !seconds.is_finite() || seconds < 0.0 {
        return "n/a".into();
    }
    if seconds < 60.0 {
        format!("{seconds:.2} s")
    } else if seconds < 3600.0 {
        let m = (seconds / 60.0).floor();
        format!("{m:.0} min {:02.0} s", seconds - 60.0 * m)
    } else {
        let h = (seconds / 3600.0).floor();
        format!("{h:.0} h {:02.0} min", (seconds - 3600.0 * h) / 60.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_follow_the_paper_order() {
        let rows = ordered_rows([
            ("ss-gplvm", "random"),
            ("zzz", "lines"),
            ("gplvm", "le"),
            ("gplvm", "lines"),
            ("joint", "none"),
            ("gplvm", "lines"),
        ]);
        let got: Vec<String> = rows.iter().map(|(m, i)| format!("{m}/{i}")).collect();
        assert_eq!(
            got,
            [
                "joint/none",
                "gplvm/lines",
                "gplvm/le",
                "ss-gplvm/random",
                "zzz/lines"
            ]
        );
    }

    #[test]
    fn numbers_are_never_nan_text() {
        assert_eq!(num(f64::NAN), "n/a");
        assert_eq!(num(f64::INFINITY), "n/a");
        assert_eq!(fixed(f64::NEG_INFINITY, 2), "n/a");
        assert_eq!(num(0.2334), "0.233");
        assert_eq!(num(3e-6), "3.00e-6");
        assert_eq!(mean_std(0.75, 1.11), "0.750 ± 1.110");
        assert_eq!(duration(125.0), "2 min 05 s");
        assert_eq!(duration(f64::NAN), "n/a");
    }
}
