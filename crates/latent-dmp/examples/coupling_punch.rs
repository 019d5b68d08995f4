//! The punch obstacle scenes ([`latent_dmp::experiments::coupling_punch`]): prints the
//! summary as JSON and every scene's outcome on stderr.
//! `cargo run --release --example coupling_punch [full|quick] [gamma|eta=η] [resolve: -|o|a|oa] [data_dir] [iterations]`.

use latent_dmp::experiments::coupling_punch::{CouplingPunchConfig, run_punch};
use latent_dmp::experiments::policy_improvement::fit_punch_model;
use latent_dmp::pipeline::coupling::{Avoidance, DEFAULT_BETA};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mut cfg = match args.get(1).map(String::as_str) {
        Some("quick") => CouplingPunchConfig::quick(),
        _ => CouplingPunchConfig::default(),
    };
    if let Some(g) = args.get(2) {
        cfg.avoidance = match g.strip_prefix("eta=") {
            Some(eta) => Avoidance::Potential { eta: eta.parse()? },
            None => Avoidance::Steering {
                gamma: g.parse()?,
                beta: DEFAULT_BETA,
            },
        };
    }
    if let Some(r) = args.get(3) {
        cfg.resolve.onset = r.contains('o');
        cfg.resolve.after = r.contains('a');
    }
    let dir = std::path::PathBuf::from(args.get(4).map_or("data", String::as_str));
    let quick = args.get(5).is_some_and(|s| s == "100");
    let t = std::time::Instant::now();
    let pm = fit_punch_model(&dir, quick, 1)?;
    eprintln!("fit {:.1} s", t.elapsed().as_secs_f64());
    let r = run_punch(&pm.model, &pm.seqs, &pm.meta, &cfg)?;
    for row in &r.rows {
        eprintln!(
            "{} {} {}: h {:.3}->{:.3} r {:.3} phase {:.2} unsolvable {} clearance {:.4} (free {:.4}) task {:.4} var {:?} speed {:.2} retargets {} {} {}",
            row.method,
            row.scene,
            row.kind,
            row.initial_request,
            row.requested,
            row.radius,
            row.phase,
            row.unsolvable,
            row.min_clearance,
            row.uncoupled_clearance,
            row.task_error,
            row.variance_ratio,
            row.peak_speed_ratio,
            row.retargets,
            if row.success { "ok" } else { "FAIL" },
            row.error
        );
    }
    eprintln!(
        "family variance {:.3e}, training {:.3e}, {:.1} s",
        r.family_variance, r.training_variance, r.seconds
    );
    println!("{}", serde_json::to_string_pretty(&r.summary)?);
    Ok(())
}
