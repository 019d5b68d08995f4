//! `latent-dmp reproduce --quick` end to end: the command runs on the vendored data, writes
//! every promised file, and `results.json` follows its schema.

use latent_dmp::experiments::ground_truth::BANDWIDTH_GRID;
use latent_dmp::experiments::results::{RESULTS_FORMAT_VERSION, ReproduceResults};
use serde_json::Value;
use std::path::Path;
use std::process::Command;

const METHODS: [&str; 8] = [
    "joint",
    "pca",
    "gtm",
    "ukr",
    "gplvm",
    "gplvm-back",
    "gpdm",
    "ss-gplvm",
];
const INITS: [&str; 7] = ["none", "lines", "random", "pca", "isomap", "lle", "le"];

fn finite(v: &Value, what: &str) -> f64 {
    let x = v
        .as_f64()
        .unwrap_or_else(|| panic!("{what} is not a number: {v}"));
    assert!(x.is_finite(), "{what} = {x}");
    x
}

fn check_schema(js: &Value) {
    for key in [
        "format_version",
        "config",
        "timing",
        "fig6",
        "fig6_pvalues",
        "table2",
        "fig9a",
        "fig9b",
        "findings",
    ] {
        assert!(js.get(key).is_some(), "results.json lacks key {key}");
    }
    assert_eq!(js["format_version"], RESULTS_FORMAT_VERSION);
    assert!(finite(&js["timing"]["gpy_seconds_per_fit"], "gpy_seconds_per_fit") > 0.0);
    let fig6 = js["fig6"].as_array().expect("fig6 is a list");
    assert!(!fig6.is_empty());
    for e in fig6 {
        assert!(METHODS.contains(&e["method"].as_str().unwrap()));
        assert!(INITS.contains(&e["init"].as_str().unwrap()));
        assert!(e["width"].as_u64().unwrap() >= 1);
        let r = finite(&e["success_ratio"], "success_ratio");
        assert!((0.0..=1.0).contains(&r));
    }
    for p in js["fig6_pvalues"].as_array().unwrap() {
        assert!(METHODS.contains(&p["method"].as_str().unwrap()));
        let v = finite(&p["p_value"], "p_value");
        assert!((0.0..=1.0).contains(&v));
    }
    let table2 = js["table2"].as_array().expect("table2 is a list");
    let mut methods_seen = Vec::new();
    for row in table2 {
        let m = row["method"].as_str().unwrap();
        assert!(METHODS.contains(&m), "method {m}");
        assert!(INITS.contains(&row["init"].as_str().unwrap()));
        for k in [
            "e_r_mean",
            "e_r_std",
            "e_m_ls_mean",
            "e_m_ls_std",
            "e_m_js_mean",
            "e_m_js_std",
        ] {
            assert!(finite(&row[k], k) >= 0.0, "{k} negative");
        }
        methods_seen.push(m.to_string());
    }
    for m in ["joint", "pca", "ss-gplvm", "gplvm"] {
        assert!(methods_seen.iter().any(|x| x == m), "Table II lacks {m}");
    }
    for e in js["fig9a"].as_array().unwrap() {
        assert!(e["template"].is_string());
        assert!(finite(&e["sigma2"], "sigma2") > 0.0);
        finite(&e["e_m_js_mean"], "fig9a e_m_js_mean");
    }
    let interp = js["fig9b"]["interpolants"].as_array().unwrap();
    assert_eq!(interp.len(), 9);
    for i in interp {
        let l = finite(&i["lambda"], "lambda");
        assert!(l > 0.0 && l < 1.0);
        finite(&i["peak_hand_height"], "peak_hand_height");
    }
    assert!(finite(&js["timing"]["total_seconds"], "total_seconds") > 0.0);
    check_ground_truth(&js["ground_truth"]);
}

/// The leave-one-out benchmark on real punches: both sets, every held-out movement once per
/// cell, finite scores, and per-cell means over them.
fn check_ground_truth(g: &Value) {
    let rows = g["rows"].as_array().expect("ground_truth.rows is a list");
    let moves = g["movements"].as_array().expect("ground_truth.movements");
    let count = |set: &str| moves.iter().filter(|m| m["set"] == set).count();
    assert_eq!((count("left-jabs"), count("right-crosses")), (7, 9));
    for r in rows {
        assert!(METHODS.contains(&r["method"].as_str().unwrap()));
        assert!(INITS.contains(&r["init"].as_str().unwrap()));
        for k in [
            "task_value",
            "task_peak_error_cm",
            "e_task_js",
            "task_hand_rmse_cm",
            "realism",
        ] {
            finite(&r[k], k);
        }
        for b in [
            "nearest_task_copy",
            "blend",
            "calibrated_blend",
            "registered_blend",
            "joint_dmp",
            "mean_demo",
            "best_demo",
        ] {
            for k in ["js", "hand_rmse_cm", "task_error_cm", "realism"] {
                assert!(finite(&r[b][k], k) >= 0.0, "{b}.{k}");
            }
        }
        // the real-movement reference: a real punch's mean nMSE is the mean punch's plus
        // the spread
        let (real, mean, spread) = (
            finite(&r["real_mean"]["js"], "real_mean.js"),
            finite(&r["mean_demo"]["js"], "mean_demo.js"),
            finite(&r["spread_js"], "spread_js"),
        );
        assert!(spread > 0.0 && (real - mean - spread).abs() < 1e-9 * real);
    }
    let means = g["means"].as_array().expect("ground_truth.means");
    assert!(!means.is_empty());
    for m in means {
        let n = m["n"].as_u64().unwrap() as usize;
        let set = m["set"].as_str().unwrap();
        let held = rows
            .iter()
            .filter(|r| r["set"] == set && r["method"] == m["method"] && r["init"] == m["init"])
            .count();
        assert_eq!(
            (n, held),
            (count(set), count(set)),
            "{set}: one row per movement"
        );
    }
    assert!(rows.iter().any(|r| r["method"] == "ss-gplvm"));
    assert_eq!(g["figures"].as_array().unwrap().len(), 2);
    // the registered blend's bandwidth table: every bandwidth on both sets
    let sens = g["registered_blend_sensitivity"]
        .as_array()
        .expect("ground_truth.registered_blend_sensitivity");
    assert_eq!(sens.len(), 2 * BANDWIDTH_GRID.len());
    for b in sens {
        assert!(finite(&b["kappa"], "kappa") > 0.0);
        assert!(finite(&b["score"]["js"], "js") > 0.0);
    }
}

/// The policy-improvement benchmark: the key exists, every space ran every seed within the
/// cap, errors and constraints are finite and non-negative, curves have one point per update,
/// and the latent searches keep the tool orientation within Fig. 6's 5°.
fn check_policy_improvement(js: &Value, typed: &ReproduceResults) {
    assert!(
        js.get("policy_improvement").is_some(),
        "results.json lacks key policy_improvement"
    );
    let p = &typed.policy_improvement;
    let arm = p.arm.as_ref().expect("arm via-point ran");
    let cap = arm.config.pibb.updates * arm.config.pibb.rollouts_per_update;
    let seeds = arm.config.seeds.len();
    assert_eq!(arm.via_point.len(), 3);
    assert_eq!(arm.outside.len(), 5);
    for r in arm.via_point.iter().chain(&arm.outside) {
        assert_eq!(r.final_error.len(), seeds, "{}", r.space);
        assert!(r.rollouts_to_tolerance.iter().flatten().all(|&n| n <= cap));
        assert!(r.rollouts.median >= 0.0 && r.rollouts.median <= cap as f64);
        assert!(r.final_error.iter().all(|e| e.is_finite() && *e >= 0.0));
        assert!(r.orientation_deg.iter().all(|o| o.is_finite() && *o >= 0.0));
        assert_eq!(r.curve.len(), arm.config.pibb.updates + 1, "{}", r.space);
    }
    let ss = &arm.via_point[0];
    assert_eq!(ss.space, "ss-gplvm");
    assert!(ss.orientation.median < 5.0, "{:?}", ss.orientation);
    let initial = arm.initial_error[0].1;
    assert!(
        ss.error.median < initial,
        "{} vs {initial}",
        ss.error.median
    );
    let punch = p.punch.as_ref().expect("punch target ran");
    assert_eq!(punch.final_error.len(), seeds);
    assert!(punch.error.median < punch.initial_error);
    assert!(punch.family_variance > 0.0 && punch.final_variance.iter().all(|v| *v > 0.0));
    assert!(p.seconds > 0.0);
}

/// The obstacle-avoidance benchmark: the key exists, every method has sane rates, the
/// Cartesian baseline and a figure are there.
fn check_coupling(js: &Value, typed: &ReproduceResults) {
    assert!(
        js.get("coupling").is_some(),
        "results.json lacks key coupling"
    );
    let c = &typed.coupling;
    let names: Vec<&str> = c.summary.iter().map(|m| m.method.as_str()).collect();
    assert_eq!(
        names,
        ["ss-gplvm", "joint", "cartesian-ik", "cartesian-ik-envelope"]
    );
    for m in &c.summary {
        assert!(m.avoidable_scenes > 0 && m.avoidable_scenes <= 12, "{m:?}");
        for r in [m.success_rate, m.clear_rate, m.goal_rate, m.constraint_rate] {
            assert!((0.0..=1.0).contains(&r), "{m:?}");
        }
        assert!(m.success_rate <= m.clear_rate.min(m.goal_rate));
        assert!(m.mean_path_length_ratio.is_finite() && m.mean_path_length_ratio > 0.5);
        assert!(m.seconds_per_step > 0.0 && m.seconds_per_step < 1e-2);
    }
    assert_eq!(c.rows.len(), 4 * 12);
    // Under the limits (the latent, joint-space and limited Cartesian rows) no movement is
    // faster, nor accelerates faster, than the demonstrations (the planned slowing, to the
    // accuracy of the differences); the unlimited baseline may.
    assert_eq!(
        (c.speed_limit, c.acceleration_limit),
        (Some(1.0), Some(1.0))
    );
    for m in &c.summary {
        assert!(
            m.mean_acceleration_ratio > 0.0
                && m.mean_acceleration_ratio <= m.max_acceleration_ratio
                && m.uncoupled_max_acceleration_ratio > 0.0,
            "{m:?}"
        );
        if m.method != "cartesian-ik" {
            assert!(m.max_acceleration_ratio <= 1.02, "{m:?}");
        }
    }
    for m in c.summary.iter().filter(|m| m.method != "cartesian-ik") {
        assert!(
            m.max_peak_joint_velocity <= c.demonstrated_peak_joint_velocity * 1.01,
            "{m:?}"
        );
    }
    // Every coupled movement collides without coupling (the sphere is on its path).
    assert!(c.rows.iter().all(|r| r.uncoupled_clearance < 0.0));
    assert!(!c.figure.is_empty());
    // The punch scenes: 4 spheres and 2 height changes at each of 2 phases per method.
    assert!(
        js["coupling"].get("punch").is_some(),
        "results.json lacks coupling.punch"
    );
    let p = c.punch.as_ref().expect("punch scenes");
    let names: Vec<&str> = p.summary.iter().map(|m| m.method.as_str()).collect();
    assert_eq!(names, ["ss-gplvm", "joint"]);
    assert_eq!(p.rows.len(), 2 * 8);
    assert!(p.family_peak_phase > 0.0 && p.family_peak_phase < 1.0);
    assert_eq!(
        (p.speed_limit, p.acceleration_limit),
        (Some(1.0), Some(1.0))
    );
    assert!(p.family_variance > p.training_variance && p.training_variance > 0.0);
    for r in p.rows.iter().filter(|r| !r.unsolvable) {
        assert!(r.uncoupled_clearance < 0.0, "{r:?}");
        // a height change refused under the sphere is a failed scene without a movement
        if r.error.is_empty() {
            assert_eq!(r.variance_ratio.is_some(), r.method == "ss-gplvm", "{r:?}");
        }
    }
    for m in &p.summary {
        assert!(m.scenes + m.unsolvable_scenes == 8, "{m:?}");
        // per phase of the change: what was asked, refused and met adds up
        let phases: Vec<f64> = m.height_changes.iter().map(|h| h.phase).collect();
        assert_eq!(phases, [0.3, 0.1], "{m:?}");
        for h in &m.height_changes {
            assert_eq!(h.scenes, 2, "{h:?}");
            assert!(
                h.already_above <= h.refused && h.refused + h.solvable <= h.scenes,
                "{h:?}"
            );
            assert!(h.successes <= h.solvable, "{h:?}");
        }
        assert_eq!(
            m.height_change_scenes,
            m.height_changes.iter().map(|h| h.solvable).sum::<usize>(),
            "{m:?}"
        );
        for r in [m.success_rate, m.clear_rate, m.task_rate] {
            assert!((0.0..=1.0).contains(&r), "{m:?}");
        }
        assert!(m.success_rate <= m.clear_rate.min(m.task_rate), "{m:?}");
    }
}

/// The convergence study: the key exists, limits increase, every value is finite, and the
/// row at Table II's own limit is Table II's row for that cell (same fit, kept at that
/// iteration of the study's longer run).
fn check_convergence(js: &Value, typed: &ReproduceResults) {
    assert!(
        js.get("convergence").is_some(),
        "results.json lacks key convergence"
    );
    let c = &typed.convergence;
    assert!(!c.limits.is_empty());
    assert!(c.limits.windows(2).all(|w| w[0] < w[1]), "{:?}", c.limits);
    assert_eq!(c.table2_iterations, typed.config.iterations);
    assert!(c.limits.contains(&c.table2_iterations));
    assert!(c.n_fits > 0 && c.seconds.is_finite());
    assert_eq!(c.rows.len(), c.n_fits * (c.limits.len() + 1));
    for r in &c.rows {
        for v in [
            r.row.e_r_mean,
            r.row.e_r_median,
            r.row.e_m_ls_mean,
            r.row.e_m_ls_median,
            r.row.e_m_js_mean,
            r.row.e_m_js_median,
            r.row.objective,
        ] {
            assert!(v.is_finite(), "{r:?}");
        }
        assert!(r.iterations <= r.limit.unwrap_or(c.tolerance_cap));
    }
    for m in &c.means {
        assert!(m.e_m_js_mean.is_finite() && m.e_r_mean.is_finite(), "{m:?}");
    }
    let mut compared = 0;
    for r in c
        .rows
        .iter()
        .filter(|r| r.limit == Some(c.table2_iterations))
    {
        let t = typed
            .table2
            .iter()
            .find(|t| t.method == r.row.method && t.init == r.row.init)
            .expect("Table II has the cell");
        assert_eq!(&r.row, t, "{} {}", t.method, t.init);
        compared += 1;
    }
    assert_eq!(compared, c.n_fits);
}

#[test]
fn quick_reproduce_writes_a_valid_report() {
    let out = std::env::temp_dir().join(format!("latent-dmp-quick-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_latent-dmp"))
        .args(["reproduce", "--quick", "--seed", "3", "--out"])
        .arg(&out)
        .status()
        .expect("the binary runs");
    assert!(status.success(), "reproduce --quick failed: {status}");
    for f in ["results.json", "report.md", "index.html", "RESULTS.md"] {
        let p = out.join(f);
        assert!(
            std::fs::metadata(&p).map(|m| m.len() > 0).unwrap_or(false),
            "{} missing or empty",
            p.display()
        );
    }
    assert!(Path::new(&out.join("figures/fig6.svg")).exists());
    assert!(Path::new(&out.join("figures/ground_truth.svg")).exists());
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Beyond the paper: generated movements against real ones"));
    assert!(
        std::fs::read_dir(out.join("models")).unwrap().count() > 0,
        "no fitted models written"
    );
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    let js: Value = serde_json::from_str(&text).unwrap();
    check_schema(&js);
    // The typed schema parses too, and fitted models re-load.
    let typed: ReproduceResults = serde_json::from_str(&text).unwrap();
    assert!(typed.config.quick);
    // RESULTS.md: every generated block of docs/RESULTS.md, as rendered from results.json
    let generated = std::fs::read_to_string(out.join("RESULTS.md")).unwrap();
    for (name, text) in latent_dmp_cli::report::results_md::blocks(&typed) {
        assert_eq!(
            latent_dmp_cli::report::results_md::extract(&generated, name),
            Some(text.as_str()),
            "{name}"
        );
        assert!(!text.contains("Not run"), "{name} has data in a quick run");
    }
    // The DMP sensitivity study: every parameter set of the quick grid for every Table II
    // model, the run's own DMP parameters among them, and its section and figure rendered.
    let grid = latent_dmp::experiments::dmp_sensitivity::grid(&typed.config.dmp, true);
    assert_eq!(typed.dmp_sensitivity.len(), grid.len() * typed.table2.len());
    let summaries = latent_dmp::experiments::dmp_sensitivity::summarise(&typed.dmp_sensitivity);
    assert!(summaries.iter().any(|c| c.is(&typed.config.dmp)));
    for row in &typed.dmp_sensitivity {
        assert!(
            row.e_m_js_mean.is_finite() && row.e_m_js_mean >= 0.0,
            "{row:?}"
        );
        assert!(row.reproduction_nmse.is_finite() && row.reproduction_nmse >= 0.0);
    }
    // The study's default row equals Table II's value for the same model.
    for t in &typed.table2 {
        let row = typed
            .dmp_sensitivity
            .iter()
            .find(|r| {
                r.method == t.method
                    && r.init == t.init
                    && r.latent_dim == t.latent_dim
                    && r.derivatives == typed.config.dmp.derivatives.name()
                    && r.n_basis == typed.config.dmp.n_basis
            })
            .expect("default row");
        assert_eq!(row.e_m_js_mean, t.e_m_js_mean, "{} {}", t.method, t.init);
    }
    check_convergence(&js, &typed);
    check_policy_improvement(&js, &typed);
    check_coupling(&js, &typed);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("DMP learning parameters"));
    assert!(report.contains("Convergence — Table II against the optimiser's iteration limit"));
    assert!(report.contains("Beyond the paper: learning by trial (policy improvement)"));
    assert!(Path::new(&out.join("figures/policy_improvement.svg")).exists());
    assert!(Path::new(&out.join("figures/dmp_sensitivity.svg")).exists());
    let model = std::fs::read_dir(out.join("models"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let m: latent_dmp::latent::fit::AnyModel =
        serde_json::from_str(&std::fs::read_to_string(model).unwrap()).unwrap();
    let _ = latent_dmp::latent::LatentModel::latent_dim(&m);
    let _ = std::fs::remove_dir_all(&out);
}
