//! The arm obstacle-avoidance benchmark ([`latent_dmp::experiments::coupling`]): prints its
//! summary as JSON. `cargo run --release --example coupling_arm [scenes] [gamma] [influence]`.

use latent_dmp::experiments::coupling::{CouplingArmConfig, run_arm};
use latent_dmp::pipeline::coupling::{Avoidance, DEFAULT_BETA, DEFAULT_ETA};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mut cfg = CouplingArmConfig::default();
    if let Some(s) = args.get(1) {
        cfg.scenes = s.parse()?;
    }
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
        cfg.influence = r.parse()?;
    }
    let _ = DEFAULT_ETA;
    let r = run_arm(&cfg)?;
    for row in &r.rows {
        eprintln!(
            "{} scene {}: r {:.3} phase {:.2} unavoidable {} clearance {:.4} (free {:.4}) goal {:.4} swivel {:.2} orient {:.2} peak {:.2} {}",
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
            row.error
        );
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&(
            &r.avoidance,
            r.influence,
            r.demonstrated_peak_joint_velocity,
            &r.summary
        ))?
    );
    Ok(())
}
