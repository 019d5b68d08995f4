//! The obstacle scenes of `reproduce` (the arm's [`CouplingArmConfig::full`] and the punches'
//! [`CouplingPunchConfig::default`]) under several speed envelopes of the stepper
//! ([`SpeedLimit`]): success, goal and task rates and the peak joint speed against the
//! demonstrated one, per method, on one line each.
//! `cargo run --release --example coupling_envelope [arm|punch|both] [off,1,1.25,...] [data_dir] [arm span] [γ,...] [acceleration limit]`
//! (the arm span: the time in durations $T$ at which the goal is judged, 1.5 in `reproduce`;
//! the same 2 ms steps; the steering gains γ of both benchmarks, default the library's; the
//! acceleration limit of both, default the demonstrated accelerations, `off` for the online
//! envelope alone).

use latent_dmp::experiments::coupling::{CouplingArmConfig, run_arm};
use latent_dmp::experiments::coupling_punch::{CouplingPunchConfig, run_punch};
use latent_dmp::experiments::policy_improvement::fit_punch_model;
use latent_dmp::pipeline::coupling::{Avoidance, DEFAULT_BETA, DEFAULT_GAMMA};
use latent_dmp::pipeline::retime::AccelerationLimit;
use latent_dmp::pipeline::{SpeedLimit, demonstrated_speeds};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let which = args.get(1).map_or("both", String::as_str);
    let limits: Vec<SpeedLimit> = args
        .get(2)
        .map_or("off,demonstrated", String::as_str)
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let dir = std::path::PathBuf::from(args.get(3).map_or("data", String::as_str));
    let span: f64 = args.get(4).map_or(Ok(1.5), |s| s.parse())?;
    let gammas: Vec<f64> = match args.get(5) {
        Some(g) => g.split(',').map(str::parse).collect::<Result<_, _>>()?,
        None => vec![DEFAULT_GAMMA],
    };
    let acceleration_limit: AccelerationLimit = match args.get(6) {
        Some(a) => a.parse()?,
        None => AccelerationLimit::default(),
    };
    if which != "punch" {
        for (&limit, &gamma) in limits
            .iter()
            .flat_map(|l| gammas.iter().map(move |g| (l, g)))
        {
            let t = Instant::now();
            let full = CouplingArmConfig::full();
            let cfg = CouplingArmConfig {
                speed_limit: limit,
                acceleration_limit,
                avoidance: Avoidance::Steering {
                    gamma,
                    beta: DEFAULT_BETA,
                },
                span,
                samples: 1 + ((full.samples - 1) as f64 * span / full.span).round() as usize,
                ..full
            };
            let r = run_arm(&cfg)?;
            for s in &r.summary {
                println!(
                    "arm {limit:?} {acceleration_limit:?} γ {gamma} span {span} {}: success {:.1} %, goal {:.1} %, clear {:.1} %, constraints {:.1} %, \
                     fails {:?}, peak/demonstrated mean {:.3} max {:.3} (uncoupled {:.3}), \
                     path ratio {:.3}, {:.2} µs/step, acceleration/demonstrated mean {:.1} max {:.1} \
                     (uncoupled {:.2})",
                    s.method,
                    100.0 * s.success_rate,
                    100.0 * s.goal_rate,
                    100.0 * s.clear_rate,
                    100.0 * s.constraint_rate,
                    s.failures,
                    s.mean_peak_velocity_ratio,
                    s.max_peak_joint_velocity / r.demonstrated_peak_joint_velocity,
                    s.uncoupled_peak_joint_velocity / r.demonstrated_peak_joint_velocity,
                    s.mean_path_length_ratio,
                    1e6 * s.seconds_per_step,
                    s.mean_acceleration_ratio,
                    s.max_acceleration_ratio,
                    s.uncoupled_max_acceleration_ratio,
                );
            }
            println!(
                "arm {limit:?} γ {gamma}: {:.1} s",
                t.elapsed().as_secs_f64()
            );
        }
    }
    if which != "arm" {
        let pm = fit_punch_model(&dir, false, 1)?;
        let demonstrated = demonstrated_speeds(&pm.model)
            .into_iter()
            .fold(0.0, f64::max);
        for (&limit, &gamma) in limits
            .iter()
            .flat_map(|l| gammas.iter().map(move |g| (l, g)))
        {
            let t = Instant::now();
            let cfg = CouplingPunchConfig {
                speed_limit: limit,
                acceleration_limit,
                avoidance: Avoidance::Steering {
                    gamma,
                    beta: DEFAULT_BETA,
                },
                ..CouplingPunchConfig::default()
            };
            let r = run_punch(&pm.model, &pm.seqs, &pm.meta, &cfg)?;
            for (s, family) in r.summary.iter().zip(&r.family_peak_speed) {
                // the joint-space model's demonstrations are the same poses
                println!(
                    "punch {limit:?} γ {gamma} {}: success {:.1} %, task {:.1} %, clear {:.1} %, fails {:?}, \
                     mean task error {:.2} cm, peak/family mean {:.3} max {:.3}, family/demonstrated {:.3}, \
                     peak/demonstrated max {:.3}, acceleration/demonstrated mean {:.2} max {:.2}",
                    s.method,
                    100.0 * s.success_rate,
                    100.0 * s.task_rate,
                    100.0 * s.clear_rate,
                    s.failures,
                    100.0 * s.mean_task_error,
                    s.mean_peak_speed_ratio,
                    s.max_peak_speed_ratio,
                    family / demonstrated,
                    s.max_peak_speed_ratio * family / demonstrated,
                    s.mean_acceleration_ratio,
                    s.max_acceleration_ratio,
                );
            }
            println!(
                "punch {limit:?} {acceleration_limit:?}: {:.1} s",
                t.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}
