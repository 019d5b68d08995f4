//! Tuning of the policy-improvement settings on seeds and a via-point that the benchmark
//! ([`latent_dmp::experiments::policy_improvement`]) does not evaluate: the arm via-point
//! search in the SS-GPLVM latent space, the PCA latent space and joint space, for a list of
//! variants (exploration scaling, relative exploration, covariance update, parameters).
//!
//! `cargo run --release -p latent-dmp --example improve_tuning -- [--seeds 1000..1010]
//! [--via 0.62,-0.02,0.5] [--updates 100] [--quick] VARIANT...` where a VARIANT is
//! `SCALE;R;COV;PARAMS`: `SCALE` `rms` or `extent` ([`ExplorationScale`]), `R` the relative
//! exploration, `COV` `dF` (decay by F) or `aETA/MIN` (adaptation, learning rate ETA, floor
//! MIN), `PARAMS` a [`Selection`] list (e.g. `weights`, `weights,goal`). Every search stops
//! once the mean's via-point error is ≤ 1 cm, as in the benchmark.

use latent_dmp::experiments::policy_improvement::{
    PolicyConfig, Quartiles, latent_reach, via_point_search,
};
use latent_dmp::kinematics::arm_dataset::ArmDataset;
use latent_dmp::latent::Method;
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::pipeline::improve::{
    CovarianceUpdate, ExplorationScale, Improve, PiBb, Selection, ViaPoint,
};
use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request};
use nalgebra::Vector3;

type Res<T> = Result<T, Box<dyn std::error::Error + Send + Sync>>;

struct Variant {
    label: String,
    scale: ExplorationScale,
    relative: f64,
    covariance: CovarianceUpdate,
    selection: Selection,
}

fn parse_variant(s: &str) -> Res<Variant> {
    let f: Vec<&str> = s.split(';').collect();
    if f.len() != 4 {
        return Err(format!("variant {s:?}: expected SCALE;R;COV;PARAMS").into());
    }
    let scale = match f[0] {
        "rms" => ExplorationScale::WeightRms,
        "extent" => ExplorationScale::Extent,
        x => return Err(format!("scale {x:?}").into()),
    };
    let covariance = if let Some(d) = f[2].strip_prefix('d') {
        CovarianceUpdate::Decay { factor: d.parse()? }
    } else if let Some(a) = f[2].strip_prefix('a') {
        let (eta, min) = a.split_once('/').ok_or("aETA/MIN")?;
        CovarianceUpdate::Adapt {
            learning_rate: eta.parse()?,
            min_std: min.parse()?,
        }
    } else {
        return Err(format!("covariance {:?}", f[2]).into());
    };
    Ok(Variant {
        label: s.to_string(),
        scale,
        relative: f[1].parse()?,
        covariance,
        selection: f[3].parse().map_err(|e| format!("{e}"))?,
    })
}

struct Row {
    reached: usize,
    seeds: usize,
    rollouts: Quartiles,
    mean_rollouts: f64,
    mean_error: f64,
    max_orientation: f64,
    max_swivel: f64,
}

fn run(
    model: &LatentDmpModel,
    cfg: &PolicyConfig,
    via: &ViaPoint,
    v: &Variant,
    pibb: PiBb,
) -> Res<Row> {
    let n = cfg.dataset.n_samples;
    let cap = pibb.updates * pibb.rollouts_per_update;
    let one = |seed: u64| -> Res<(Option<usize>, f64, f64, f64)> {
        let opts = Improve {
            pibb: PiBb {
                covariance: v.covariance,
                ..pibb
            },
            selection: v.selection.clone(),
            exploration: v.relative,
            scale: v.scale,
            samples: Some(n),
            seed,
        };
        let r = via_point_search(model, cfg, via, &opts)?;
        let curve = &r.improvement.curve;
        let hit = curve
            .iter()
            .find(|c| c.task_error.is_some_and(|e| e <= cfg.tolerance))
            .map(|c| c.rollouts);
        let e = curve.last().and_then(|c| c.task_error).unwrap_or(f64::NAN);
        Ok((hit, e, r.orientation_deg, r.swivel_deg))
    };
    let runs: Vec<Res<_>> = std::thread::scope(|sc| {
        let hs: Vec<_> = cfg
            .seeds
            .iter()
            .map(|&seed| sc.spawn(move || one(seed)))
            .collect();
        hs.into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err("a search panicked".into())))
            .collect()
    });
    let runs: Vec<_> = runs.into_iter().collect::<Res<_>>()?;
    let counts: Vec<f64> = runs.iter().map(|r| r.0.unwrap_or(cap) as f64).collect();
    Ok(Row {
        reached: runs.iter().filter(|r| r.0.is_some()).count(),
        seeds: runs.len(),
        rollouts: Quartiles::of(&counts),
        mean_rollouts: counts.iter().sum::<f64>() / counts.len() as f64,
        mean_error: runs.iter().map(|r| r.1).sum::<f64>() / runs.len() as f64,
        max_orientation: runs.iter().map(|r| r.2).fold(0.0, f64::max),
        max_swivel: runs.iter().map(|r| r.3).fold(0.0, f64::max),
    })
}

/// The smallest flange distance from the via-point of the postures the model decodes
/// ([`latent_reach`]).
fn reach(model: &LatentDmpModel, via: &ViaPoint) -> Res<f64> {
    Ok(latent_reach(model, &[via])?[0])
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // Every search stops at the tolerance, as in the benchmark.
    let mut cfg = PolicyConfig {
        stop_at_tolerance: true,
        ..PolicyConfig::default()
    };
    let mut updates = 100;
    let mut vias: Vec<[f64; 3]> = Vec::new();
    let mut variants = Vec::new();
    let mut i = 0;
    while i < args.len() {
        let next = |i: usize| args.get(i + 1).cloned().ok_or("missing value");
        match args[i].as_str() {
            "--seeds" => {
                let s = next(i)?;
                let (a, b) = s.split_once("..").ok_or("--seeds A..B")?;
                cfg.seeds = (a.parse()?..b.parse()?).collect();
                i += 1;
            }
            "--via" => {
                let p: Vec<f64> = next(i)?
                    .split(',')
                    .map(str::parse)
                    .collect::<Result<_, _>>()?;
                vias.push([p[0], p[1], p[2]]);
                i += 1;
            }
            "--updates" => {
                updates = next(i)?.parse()?;
                i += 1;
            }
            "--quick" => {
                let q = PolicyConfig::quick();
                cfg.dataset = q.dataset;
                cfg.max_iterations = q.max_iterations;
            }
            v => variants.push(parse_variant(v)?),
        }
        i += 1;
    }
    if vias.is_empty() {
        vias.push([0.62, -0.02, 0.5]);
    }
    if !args.iter().any(|a| a == "--seeds") {
        cfg.seeds = (1000..1010).collect();
    }
    let t0 = std::time::Instant::now();
    let data = ArmDataset::generate(&cfg.dataset)?;
    let seqs = data.joint_sequences(&cfg.demos)?;
    let fps = (cfg.dataset.n_samples - 1) as f64 / cfg.dataset.duration;
    let fit = |method| -> Res<LatentDmpModel> {
        let spec = FitSpec {
            method,
            latent_dim: 2,
            max_iterations: cfg.max_iterations,
            seed: cfg.fit_seed,
            ..FitSpec::default()
        };
        Ok(LatentDmpModel::fit(
            &seqs,
            &spec,
            ModelMeta::for_trajectories(&seqs, fps),
            None,
        )?)
    };
    let models = [
        ("ss-gplvm", fit(Method::SsGplvm)?),
        ("pca", fit(Method::Pca)?),
        ("joint", fit(Method::Joint)?),
    ];
    let req = Request::interpolate(cfg.base, cfg.base, 0.0);
    let tasks: Vec<ViaPoint> = vias
        .iter()
        .map(|v| ViaPoint::new(Vector3::from(*v), cfg.at))
        .collect::<Result<_, _>>()?;
    for task in &tasks {
        for (name, m) in &models {
            let g = m.generate(&req, cfg.dataset.n_samples)?;
            let e = (task.flange_at(&g.joints)? - task.point).norm();
            println!(
                "via {:?} {name}: initial error {e:.4} m, closest decodable flange {:.4} m",
                task.point.as_slice(),
                reach(m, task)?
            );
        }
    }
    println!(
        "seeds {}..{}, cap {} rollouts, models in {:.1} s",
        cfg.seeds[0],
        cfg.seeds[cfg.seeds.len() - 1] + 1,
        updates * 10,
        t0.elapsed().as_secs_f64()
    );
    let pibb = PiBb {
        updates,
        ..PiBb::default()
    };
    println!(
        "| variant | via | space | ≤ 1 cm | rollouts median (q1–q3) | mean rollouts | mean final error [cm] | orientation max [°] | swivel max [°] |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for v in &variants {
        for (ti, task) in tasks.iter().enumerate() {
            for (name, m) in &models {
                let r = run(m, &cfg, task, v, pibb)?;
                println!(
                    "| {} | {ti} | {name} | {}/{} | {:.0} ({:.0}–{:.0}) | {:.0} | {:.2} | {:.1} | {:.1} |",
                    v.label,
                    r.reached,
                    r.seeds,
                    r.rollouts.median,
                    r.rollouts.q1,
                    r.rollouts.q3,
                    r.mean_rollouts,
                    100.0 * r.mean_error,
                    r.max_orientation,
                    r.max_swivel,
                );
            }
        }
    }
    Ok(())
}
