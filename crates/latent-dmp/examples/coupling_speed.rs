//! Where the arm benchmark's uncoupled latent movements exceed the demonstrated joint speed
//! ([`latent_dmp::experiments::coupling`] reports the peak joint speed against the
//! demonstrations'): per demonstration, the peak speed (finite differences) of
//!
//! 1. the demonstration (30 samples over $T$),
//! 2. the decoder's mean at the fitted latent points of that demonstration (the fit),
//! 3. the latent DMP's reproduction of it, decoded, at the same 30 samples (the DMP replay),
//! 4. the same reproduction at 301 samples (the sampling step),
//!
//! and of the benchmark's requests (interpolations between neighbouring demonstrations) as
//! the coupled generator runs them without obstacles and without the speed envelope, as
//! `generate` samples them, and their
//! ground-truth movements; for the benchmark's fit and a 500-iteration one; prints the
//! largest ratio to the demonstrated peak at each stage.
//! `cargo run --release --example coupling_speed`.

use latent_dmp::experiments::coupling::CouplingArmConfig;
use latent_dmp::experiments::job_seed;
use latent_dmp::kinematics::arm_dataset::ArmDataset;
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::latent::{LatentModel, Method};
use latent_dmp::pipeline::coupling::{BatchOptions, Coupling, TaskPoint, generate_coupled};
use latent_dmp::pipeline::retime::AccelerationLimit;
use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request, SpeedLimit};
use nalgebra::DMatrix;

fn peak(q: &DMatrix<f64>, dt: f64) -> f64 {
    let mut m: f64 = 0.0;
    for i in 1..q.nrows() {
        for j in 0..q.ncols() {
            m = m.max((q[(i, j)] - q[(i - 1, j)]).abs() / dt);
        }
    }
    m
}

/// Time (s) and joint of the peak finite-difference speed.
fn peak_at(q: &DMatrix<f64>, dt: f64) -> (f64, usize) {
    let (mut m, mut at) = (0.0, (0.0, 0));
    for i in 1..q.nrows() {
        for j in 0..q.ncols() {
            let v = (q[(i, j)] - q[(i - 1, j)]).abs() / dt;
            if v > m {
                m = v;
                at = (i as f64 * dt, j);
            }
        }
    }
    at
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let cfg = CouplingArmConfig::full();
    let data = ArmDataset::generate(&cfg.dataset)?;
    let demos: Vec<usize> = (0..data.movements().len()).step_by(cfg.width + 1).collect();
    let seqs = data.joint_sequences(&demos)?;
    let t = cfg.dataset.n_samples;
    let duration = cfg.dataset.duration;
    let fps = (t - 1) as f64 / duration;
    let dt = 1.0 / fps;
    let demo_peaks: Vec<f64> = demos
        .iter()
        .map(|&k| peak(&data.movements()[k].joints, dt))
        .collect();
    let demonstrated = demo_peaks.iter().copied().fold(0.0, f64::max);
    println!(
        "demonstrations: {}, peak joint speed {demonstrated:.3} rad/s",
        demos.len()
    );
    for iterations in [cfg.max_iterations, 500] {
        let method = Method::SsGplvm;
        let spec = FitSpec {
            method,
            latent_dim: 2,
            max_iterations: iterations,
            seed: job_seed(cfg.seed, &[21, method as u64]),
            grow_k_until_connected: true,
            ..FitSpec::default()
        };
        let model =
            LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, fps), None)?;
        let zs = model.latent.latent_points().clone();
        let decoded = model.latent.map_to_data(&zs)?;
        let (mut fit_r, mut replay_r, mut dense_r) = (0.0f64, 0.0f64, 0.0f64);
        let mut worst = (0, 0.0, 0.0, 0.0);
        for i in 0..demos.len() {
            let rows = decoded.rows(i * t, t).into_owned();
            let f = peak(&rows, dt) / demonstrated;
            let (a, b, lambda) = if i + 1 < demos.len() {
                (i, i + 1, 0.0)
            } else {
                (i - 1, i, 1.0)
            };
            let req = Request::interpolate(a, b, lambda);
            let g = model.generate(&req, t)?;
            let r = peak(&g.joints, g.frame_time) / demonstrated;
            let gd = model.generate(&req, 301)?;
            let d = peak(&gd.joints, gd.frame_time) / demonstrated;
            if d > worst.3 {
                worst = (i, f, r, d);
            }
            fit_r = fit_r.max(f);
            replay_r = replay_r.max(r);
            dense_r = dense_r.max(d);
        }
        // The benchmark's requests: interpolations between neighbouring demonstrations, run
        // by the coupled generator without obstacles (2 ms steps to 1.5 T), against the
        // ground-truth movement at the same interpolated position.
        let batch = BatchOptions {
            samples: cfg.samples,
            substeps: cfg.substeps,
            span: 1.5,
            speed_limit: SpeedLimit::Off,
            acceleration_limit: AccelerationLimit::Off,
            whole_path: false,
        };
        let coupling = Coupling {
            point: Some(TaskPoint::LwrFlange),
            ..Coupling::obstacles(Vec::new())
        };
        let p = data.params();
        let (mut interp_r, mut gt_r, mut gen_r) = (0.0f64, 0.0f64, 0.0f64);
        let mut worst_interp = (0, 0.0, 0.0, 0.0, 0);
        for pair in 0..demos.len() - 1 {
            for lambda in [0.25, 0.5, 0.75] {
                let req = Request::interpolate(pair, pair + 1, lambda);
                let m = generate_coupled(&model, &req, &coupling, &batch)?;
                let r = peak(&m.generated.joints, m.generated.frame_time) / demonstrated;
                let g = model.generate(&req, 301)?;
                gen_r = gen_r.max(peak(&g.joints, g.frame_time) / demonstrated);
                let (ua, ub) = (data.position(demos[pair])?, data.position(demos[pair + 1])?);
                let gt = p.ground_truth((1.0 - lambda) * ua + lambda * ub)?;
                let gtr = peak(&gt.joints, dt) / demonstrated;
                gt_r = gt_r.max(gtr);
                if r > interp_r {
                    interp_r = r;
                    let (at, joint) = peak_at(&m.generated.joints, m.generated.frame_time);
                    worst_interp = (pair, lambda, gtr, at, joint);
                    // Latent speed at the peak against the largest before T.
                    let lv = &m.generated.latent_velocity;
                    let speed = |i: usize| lv.row(i).norm();
                    let k = (at / m.generated.frame_time).round() as usize;
                    let before_t = 2 * (cfg.samples - 1) / 3;
                    let max_before = (0..=before_t).map(speed).fold(0.0, f64::max);
                    let z = m.generated.latent.row(k);
                    println!(
                        "  {iterations} iterations, pair {pair}, λ {lambda}: latent speed at the peak \
                         {:.4} (largest up to T {max_before:.4}); z there {:?}, goal {:?}",
                        speed(k),
                        z.iter()
                            .map(|v| (v * 1e3).round() / 1e3)
                            .collect::<Vec<_>>(),
                        m.generated
                            .g
                            .iter()
                            .map(|v| (v * 1e3).round() / 1e3)
                            .collect::<Vec<_>>()
                    );
                }
            }
        }
        println!(
            "{iterations} iterations: interpolated requests (λ = 0.25, 0.5, 0.75): stepped to 1.5 T \
             {interp_r:.3}, generated at 301 samples {gen_r:.3}, their ground truth {gt_r:.3} \
             (worst: pair {}, λ {}, its ground truth {:.3}; the peak at t = {:.3} s, joint {})",
            worst_interp.0, worst_interp.1, worst_interp.2, worst_interp.3, worst_interp.4
        );
        println!(
            "{iterations} iterations: peak / demonstrated peak: decoded training points {fit_r:.3}, \
             DMP reproduction at {t} samples {replay_r:.3}, at 301 samples {dense_r:.3} \
             (worst demonstration {}: {:.3}, {:.3}, {:.3}; its own peak {:.3})",
            worst.0,
            worst.1,
            worst.2,
            worst.3,
            demo_peaks[worst.0] / demonstrated
        );
    }
    Ok(())
}
