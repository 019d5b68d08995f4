//! The arm obstacle-avoidance benchmark ([`latent_dmp::experiments::coupling`]): prints its
//! summary as JSON and every scene's outcome on stderr.
//! `cargo run --release --example coupling_arm [scenes|full|quick] [gamma|eta=η] [influence] [beta] [methods] [results.json]`.

use latent_dmp::experiments::coupling::{CouplingArmConfig, failure, run_arm};
use latent_dmp::pipeline::coupling::{Avoidance, DEFAULT_BETA};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mut cfg = CouplingArmConfig::default();
    match args.get(1).map(String::as_str) {
        Some("full") => cfg = CouplingArmConfig::full(),
        Some("quick") => cfg = CouplingArmConfig::quick(),
        Some(s) => cfg.scenes = s.parse()?,
        None => {}
    }
    let beta = match args.get(4) {
        Some(b) => b.parse()?,
        None => DEFAULT_BETA,
    };
    if let Some(g) = args.get(2) {
        cfg.avoidance = match g.strip_prefix("eta=") {
            Some(eta) => Avoidance::Potential { eta: eta.parse()? },
            None => Avoidance::Steering {
                gamma: g.parse()?,
                beta,
            },
        };
    }
    if let Some(r) = args.get(3) {
        cfg.influence = r.parse()?;
    }
    if let Some(m) = args.get(5) {
        cfg.cartesian = m.contains("cartesian");
        cfg.methods.retain(|x| m.contains(x.name()));
    }
    let r = run_arm(&cfg)?;
    for row in &r.rows {
        eprintln!(
            "{} scene {}: r {:.3} phase {:.2} unavoidable {} clearance {:?} (free {:.4}) goal {:?} swivel {:?} orient {:?} peak {:?} {} {}",
            row.method,
            row.scene,
            row.radius,
            row.phase,
            row.unavoidable,
            row.min_clearance,
            row.uncoupled_clearance,
            row.goal_error,
            row.max_swivel_error_deg,
            row.max_orientation_error_deg,
            row.peak_joint_velocity,
            failure(row, &cfg.margins),
            row.error
        );
    }
    if let Some(out) = args.get(6) {
        // A results.json with only this benchmark, for the report and RESULTS.md blocks.
        let all = latent_dmp::experiments::results::ReproduceResults {
            coupling: r.clone(),
            ..Default::default()
        };
        std::fs::write(out, serde_json::to_string(&all)?)?;
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&(
            &r.avoidance,
            r.influence,
            r.demonstrated_peak_joint_velocity,
            r.seconds,
            &r.summary
        ))?
    );
    Ok(())
}
