//! Policy improvement in latent and joint space: the arm via-point comparison and the punch
//! target ([`latent_dmp::experiments::policy_improvement`]).
//!
//! `cargo run --release -p latent-dmp --example policy_improvement [-- --quick] [--out FILE]`
//! prints a summary and writes the full result as JSON (default `policy_improvement.json`).

use latent_dmp::experiments::policy_improvement::{arm_via_point, fit_punch_model, punch_target};
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::pipeline::improve::PiBb;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let out = args
        .iter()
        .position(|a| a == "--out")
        .and_then(|i| args.get(i + 1))
        .map_or_else(|| PathBuf::from("policy_improvement.json"), PathBuf::from);
    let mut cfg = latent_dmp::experiments::policy_improvement::benchmark_config(quick);
    if let Some(e) = args
        .iter()
        .position(|a| a == "--exploration")
        .and_then(|i| args.get(i + 1))
    {
        cfg.exploration = e.parse()?;
    }
    if let Some(s) = args
        .iter()
        .position(|a| a == "--seeds")
        .and_then(|i| args.get(i + 1))
    {
        let (a, b) = s.split_once("..").ok_or("--seeds A..B")?;
        cfg.seeds = (a.parse()?..b.parse()?).collect();
    }
    if let Some(v) = args
        .iter()
        .position(|a| a == "--via")
        .and_then(|i| args.get(i + 1))
    {
        let p: Vec<f64> = v.split(',').map(str::parse).collect::<Result<_, _>>()?;
        cfg.via = [p[0], p[1], p[2]];
    }
    let t0 = std::time::Instant::now();
    let arm = arm_via_point(&cfg)?;
    let arm_seconds = t0.elapsed().as_secs_f64();
    println!(
        "arm via-point {:?} at {} ({} seeds, cap {} rollouts), {arm_seconds:.1} s",
        cfg.via,
        cfg.at,
        cfg.seeds.len(),
        cfg.pibb.updates * cfg.pibb.rollouts_per_update
    );
    println!("initial via-point error: {:?}", arm.initial_error);
    println!("closest decodable flange (via, outside): {:?}", arm.reach);
    for (title, rows) in [("in family", &arm.via_point), ("outside", &arm.outside)] {
        println!("-- {title}");
        for r in rows {
            println!(
                "{:18} p={:3} reached {:2}/{} rollouts q1/med/q3 {:6.0} {:6.0} {:6.0}  err med {:.4} m  cost med {:.2e}  orient med {:.2}° max {:.2}°  swivel med {:.2}° max {:.2}°  {:.2} s",
                r.space,
                r.parameters,
                r.reached,
                r.rollouts_to_tolerance.len(),
                r.rollouts.q1,
                r.rollouts.median,
                r.rollouts.q3,
                r.error.median,
                latent_dmp::experiments::policy_improvement::Quartiles::of(&r.final_cost).median,
                r.orientation.median,
                r.orientation_deg.iter().cloned().fold(f64::NAN, f64::max),
                r.swivel.median,
                r.swivel_deg.iter().cloned().fold(f64::NAN, f64::max),
                r.seconds
            );
        }
    }
    let data = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"));
    let model = fit_punch_model(&data, quick, FitSpec::default().seed)?.model;
    let t1 = std::time::Instant::now();
    let pibb = PiBb {
        updates: if quick { 30 } else { 100 },
        ..PiBb::default()
    };
    let punch = punch_target(&model, &pibb, cfg.exploration, &cfg.seeds, cfg.tolerance)?;
    println!(
        "punch target {:?} (peak {:.3} m): initial error {:.4} m, final error q1/med/q3 {:.4} {:.4} {:.4} m, reached {}/{}, final variance max {:.3e} vs family {:.3e} ({:.1} s)",
        punch.target,
        punch.demonstrated_peak,
        punch.initial_error,
        punch.error.q1,
        punch.error.median,
        punch.error.q3,
        punch.rollouts_to_tolerance.iter().flatten().count(),
        punch.rollouts_to_tolerance.len(),
        punch.final_variance.iter().cloned().fold(0.0, f64::max),
        punch.family_variance,
        t1.elapsed().as_secs_f64()
    );
    let json = serde_json::json!({ "arm": arm, "punch": punch, "arm_seconds": arm_seconds });
    latent_dmp::fsio::write_atomic(&out, serde_json::to_string_pretty(&json)?.as_bytes())?;
    Ok(())
}
