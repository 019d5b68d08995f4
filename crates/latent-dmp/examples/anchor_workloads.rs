//! The latent-dmp side of the anchor comparison (`bench/anchors/compare.py`).
//!
//! Usage: `anchor_workloads SPEC.json`. The spec (written by the Python driver, so that both
//! sides run on identical inputs) names the anchor data set and holds the DMP workload:
//!
//! ```json
//! {"data_csv": "...gplvm_anchor_data.csv", "seq_lengths": [33, 33, 33], "quick": false,
//!  "dmp": {"times": [...], "demo": [[...], ...], "z0": [...], "g": [...],
//!          "n_basis": 20, "alpha": 25.0, "beta": 6.25}}
//! ```
//!
//! Workloads, each timed as the median wall time of several repetitions (many for the fast
//! ones):
//!
//! * `gplvm_fit`: GPLVM (rbf + bias + white, $\mathcal N(0, I)$ prior) from the whitened PPCA
//!   start, 500 iterations of netlab SCG with both tolerances 0 (all 500 iterations run);
//! * `objective_gradient`: one objective + gradient at the PPCA start;
//! * `embeddings`: PCA (whitened), Isomap ($k = 8$), LLE ($k = 8$, ridge $10^{-3}\,\mathrm{tr}\,C_i$
//!   for every point, as scikit-learn), Laplacian eigenmaps (defaults: $k = 6$, $\sigma = 0.19$),
//!   all with $q = 2$;
//! * `dmp`: learn the demonstration; generate the reproduction and a movement with the new
//!   start and goal, with the response cache cleared before every timed generation (cold) and
//!   kept (warm).
//!
//! * `improve_rollouts`: 1000 policy-improvement rollouts of the SS-GPLVM punch model (the
//!   three training punches of CMU 13_17 at 33 frames, 59 channels, 20 basis functions per
//!   latent dimension): latent DMP through the weight responses, GP mean mapping and the
//!   punch-target cost, on one thread (the divan benchmark `improve_1000_punch_rollouts`).
//!
//! * `coupling_arm`: the arm obstacle benchmark (`latent_dmp::experiments::coupling`, the
//!   `reproduce` configuration: 100 scenes; 12 with `"quick": true`) for the latent model and
//!   the Cartesian + IK baseline, with every scene's flange path and sphere exported for the
//!   anchor's own obstacle coupling. With `"only": "coupling"` in the spec, only this
//!   workload runs.
//!
//! Prints one JSON object on standard output: times in seconds, the fitted values and the
//! embeddings / trajectories for the agreement checks.

use std::error::Error;
use std::hint::black_box;
use std::time::Instant;

use latent_dmp::Sequences;
use latent_dmp::dmp::{Dmp, DmpParams, Modulation};
use latent_dmp::init::{
    InitError, IsomapParams, LaplacianParams, LleParams, LleRegularisation, PpcaParams, isomap,
    laplacian_eigenmaps, lle, ppca,
};
use latent_dmp::latent::gplvm::{GplvmObjective, GplvmParams};
use nalgebra::DMatrix;
use serde::Deserialize;
use serde_json::{Value, json};

#[derive(Deserialize)]
struct Spec {
    data_csv: String,
    seq_lengths: Vec<usize>,
    #[serde(default)]
    quick: bool,
    /// Run only this workload (`"coupling"`; default: all).
    #[serde(default)]
    only: Option<String>,
    dmp: DmpSpec,
}

#[derive(Deserialize)]
struct DmpSpec {
    times: Vec<f64>,
    demo: Vec<Vec<f64>>,
    z0: Vec<f64>,
    g: Vec<f64>,
    n_basis: usize,
    alpha: f64,
    beta: f64,
}

/// Repetition policy: at least `min_reps` calls, more until `min_total` seconds are spent.
#[derive(Clone, Copy)]
struct Reps {
    min_reps: usize,
    min_total: f64,
}

/// Median and fastest wall time of the repetitions, in seconds.
#[derive(Clone, Copy)]
struct Timing {
    median: f64,
    fastest: f64,
}

/// Wall time of `f` in seconds (median and fastest call), the number of calls, and the last
/// result.
fn median_time<T>(reps: Reps, mut f: impl FnMut() -> T) -> (Timing, usize, T) {
    let mut times = Vec::new();
    let mut spent = 0.0;
    loop {
        let t0 = Instant::now();
        let out = black_box(f());
        let dt = t0.elapsed().as_secs_f64();
        times.push(dt);
        spent += dt;
        if times.len() >= reps.min_reps && (spent >= reps.min_total || times.len() >= 1_000_000) {
            times.sort_by(f64::total_cmp);
            let n = times.len();
            let median = if n % 2 == 1 {
                times[n / 2]
            } else {
                0.5 * (times[n / 2 - 1] + times[n / 2])
            };
            let timing = Timing {
                median,
                fastest: times[0],
            };
            return (timing, n, out);
        }
    }
}

fn read_csv(path: &str) -> Result<DMatrix<f64>, Box<dyn Error>> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)?;
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (line, rec) in rdr.records().enumerate() {
        let rec = rec?;
        let row = rec
            .iter()
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("{path}, line {}: {e}", line + 1))?;
        rows.push(row);
    }
    from_rows(&rows, path)
}

fn from_rows(rows: &[Vec<f64>], what: &str) -> Result<DMatrix<f64>, Box<dyn Error>> {
    let n = rows.len();
    let d = rows.first().map_or(0, Vec::len);
    if n == 0 || d == 0 || rows.iter().any(|r| r.len() != d) {
        return Err(format!("{what}: expected a non-empty rectangular matrix").into());
    }
    Ok(DMatrix::from_fn(n, d, |i, j| rows[i][j]))
}

fn rows_of(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

fn gplvm_workloads(seqs: &Sequences, quick: bool) -> Result<(Value, Value), Box<dyn Error>> {
    let x0 = ppca(seqs.y(), 2, &PpcaParams::default())?;
    let params = GplvmParams {
        x_tolerance: 0.0,
        f_tolerance: 0.0,
        ..GplvmParams::default()
    };
    let mut obj = GplvmObjective::new(&params, seqs, &x0)?;
    let p0 = obj.initial_point();
    let mut grad = vec![0.0; p0.len()];
    let mut eval = || obj.evaluate(&p0, Some(&mut grad));
    let reps = Reps {
        min_reps: if quick { 10 } else { 200 },
        min_total: if quick { 0.1 } else { 1.0 },
    };
    let (t_eval, n_eval, f0) = median_time(reps, &mut eval);
    let f0 = f0?;
    let grad_norm = grad.iter().map(|v| v * v).sum::<f64>().sqrt();
    let eval_json = json!({
        "median_s": t_eval.median, "min_s": t_eval.fastest, "reps": n_eval, "objective": f0, "gradient_norm": grad_norm,
    });

    let reps = Reps {
        min_reps: if quick { 1 } else { 5 },
        min_total: 0.0,
    };
    let (t_fit, n_fit, model) = median_time(reps, || params.fit(seqs, &x0, None));
    let model = model?;
    let r = model.report();
    let k = model.kernel();
    let fit_json = json!({
        "median_s": t_fit.median, "min_s": t_fit.fastest, "reps": n_fit,
        "objective": r.objective, "initial_objective": r.initial_objective,
        "iterations": r.iterations, "function_evaluations": r.function_evaluations,
        "gradient_evaluations": r.gradient_evaluations, "evaluations": r.evaluations,
        "stop": format!("{:?}", r.stop),
        "inverse_width": k.inverse_width, "rbf_variance": k.rbf_variance,
        "bias_variance": k.bias_variance, "white_variance": k.white_variance,
    });
    Ok((fit_json, eval_json))
}

/// One embedding of the anchor data.
type EmbeddingJob<'a> = dyn Fn() -> Result<DMatrix<f64>, InitError> + 'a;

fn embedding_workloads(y: &DMatrix<f64>, quick: bool) -> Result<Value, Box<dyn Error>> {
    let reps = Reps {
        min_reps: if quick { 3 } else { 50 },
        min_total: if quick { 0.05 } else { 1.0 },
    };
    let lle_params = LleParams {
        k: 8,
        reg: LleRegularisation::Always { reg: 1e-3 },
    };
    let mut out = serde_json::Map::new();
    let jobs: [(&str, Box<EmbeddingJob>); 4] = [
        ("pca", Box::new(|| ppca(y, 2, &PpcaParams::default()))),
        (
            "isomap",
            Box::new(|| isomap(y, 2, &IsomapParams::default())),
        ),
        ("lle", Box::new(|| lle(y, 2, &lle_params))),
        (
            "le",
            Box::new(|| laplacian_eigenmaps(y, 2, &LaplacianParams::default())),
        ),
    ];
    for (name, job) in jobs {
        let (t, n, x) = median_time(reps, job);
        let x = x?;
        out.insert(
            name.to_string(),
            json!({"median_s": t.median, "min_s": t.fastest, "reps": n, "x": rows_of(&x)}),
        );
    }
    Ok(Value::Object(out))
}

fn dmp_workloads(spec: &DmpSpec, quick: bool) -> Result<Value, Box<dyn Error>> {
    let demo = from_rows(&spec.demo, "dmp.demo")?;
    let n = demo.nrows();
    let params = DmpParams {
        n_basis: spec.n_basis,
        alpha_v: spec.alpha,
        beta_v: spec.beta,
        ..DmpParams::default()
    };
    let reps = Reps {
        min_reps: if quick { 10 } else { 200 },
        min_total: if quick { 0.05 } else { 1.0 },
    };
    let (t_learn, n_learn, dmp) = median_time(reps, || Dmp::learn(&params, &spec.times, &demo));
    let dmp = dmp?;
    let repro = dmp.generate(&Modulation::default(), n)?;
    let moved = Modulation::default()
        .with_start(spec.z0.clone())
        .with_goal(spec.g.clone());
    let (t_cold, n_cold, gen_traj) = median_time(reps, || {
        dmp.clear_cache();
        dmp.generate(&moved, n)
    });
    let gen_traj = gen_traj?;
    let (t_warm, n_warm, warm) = median_time(reps, || dmp.generate(&moved, n));
    let warm = warm?;
    let max_diff = (&warm.pos - &gen_traj.pos).abs().max();
    Ok(json!({
        "learn_median_s": t_learn.median, "learn_min_s": t_learn.fastest,
        "learn_reps": n_learn,
        "generate_cold_median_s": t_cold.median, "generate_cold_min_s": t_cold.fastest,
        "generate_cold_reps": n_cold,
        "generate_warm_median_s": t_warm.median, "generate_warm_min_s": t_warm.fastest,
        "generate_warm_reps": n_warm,
        "warm_cold_max_diff": max_diff,
        "degenerate_dims": dmp.degenerate_dims(),
        "repro": rows_of(&repro.pos), "gen": rows_of(&gen_traj.pos),
    }))
}

/// 1000 punch-target rollouts of the default SS-GPLVM punch model (see the module docs).
fn improve_workload(quick: bool) -> Result<Value, Box<dyn Error>> {
    use latent_dmp::data::load_punch_set;
    use latent_dmp::latent::fit::FitSpec;
    use latent_dmp::pipeline::improve::{
        Cost, LatentPolicy, PointTarget, RolloutBuffers, Selection,
    };
    use latent_dmp::pipeline::{
        DemoSource, LatentDmpModel, LoadOptions, ModelMeta, Request, load_demonstrations,
    };
    let data = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"));
    let set = load_punch_set(data.join("punches.json"))?;
    let src = DemoSource::Amc {
        asf: Some(data.join("cmu/13.asf")),
        amc: data.join("cmu/13_17.amc"),
        segments: set.training.iter().map(|p| p.window).collect(),
    };
    let opts = LoadOptions {
        frames: Some(33),
        ..LoadOptions::default()
    };
    let (seqs, meta) =
        ModelMeta::from_demonstrations(load_demonstrations(&src, &opts, None)?, vec![]);
    let m = LatentDmpModel::fit(&seqs, &FitSpec::default(), meta, None)?;
    let (z0, g, d) = m.resolve(&Request::interpolate(0, 2, 0.5))?;
    let policy = LatentPolicy::new(&m, z0, g, d, 33, Selection::default())?;
    let task = PointTarget::above_demonstrations(&m, 0.05, "punch-target")?;
    let theta0 = policy.initial();
    let std = policy.exploration(0.1)?;
    let thetas: Vec<Vec<f64>> = (0..1000)
        .map(|k| {
            theta0
                .iter()
                .zip(&std)
                .enumerate()
                .map(|(i, (t, s))| t + s * (((k * 31 + i * 17) % 13) as f64 / 6.0 - 1.0))
                .collect()
        })
        .collect();
    let mut buf = RolloutBuffers::default();
    let reps = Reps {
        min_reps: if quick { 3 } else { 10 },
        min_total: if quick { 0.0 } else { 1.0 },
    };
    let (t, n, total) = median_time(reps, || {
        let mut total = 0.0;
        for th in &thetas {
            total += policy
                .evaluate(th, &task as &dyn Cost, &mut buf)
                .map(|e| e.cost)
                .unwrap_or(f64::NAN);
        }
        total
    });
    Ok(json!({
        "median_s": t.median, "min_s": t.fastest, "reps": n, "rollouts": 1000,
        "dims": m.data_dim(), "latent_dim": m.latent_dim(), "samples": 33,
        "n_basis": m.dmp.weights().nrows(), "total_cost": total,
    }))
}

/// The arm obstacle benchmark ([`latent_dmp::experiments::coupling`]): its scenes with the
/// flange path of each request (for the Cartesian DMP of the anchor), and the latent model's
/// and the Cartesian baseline's success rates and wall time per coupled control step.
fn coupling_workload(quick: bool) -> Result<Value, Box<dyn Error>> {
    use latent_dmp::experiments::coupling::{CouplingArmConfig, arm_scenes, run_arm};
    use latent_dmp::latent::Method;
    let cfg = CouplingArmConfig {
        methods: vec![Method::SsGplvm],
        ..if quick {
            CouplingArmConfig::quick()
        } else {
            CouplingArmConfig::full()
        }
    };
    let (duration, scenes) = arm_scenes(&cfg)?;
    let result = run_arm(&cfg)?;
    let summary: Vec<Value> = result
        .summary
        .iter()
        .map(|s| {
            json!({
                "method": s.method, "success_rate": s.success_rate, "clear_rate": s.clear_rate,
                "goal_rate": s.goal_rate, "avoidable_scenes": s.avoidable_scenes,
                "seconds_per_step": s.seconds_per_step,
            })
        })
        .collect();
    let unavoidable: Vec<usize> = result
        .rows
        .iter()
        .filter(|r| r.unavoidable && r.method == result.summary[0].method)
        .map(|r| r.scene)
        .collect();
    Ok(json!({
        "duration": duration,
        "samples": cfg.samples,
        "substeps": cfg.substeps,
        "span": 1.5,
        "goal_tolerance": cfg.margins.position,
        "avoidance": serde_json::to_value(cfg.avoidance)?,
        "n_basis": latent_dmp::dmp::DmpParams::default().n_basis,
        "scenes": serde_json::to_value(&scenes)?,
        "unavoidable_scenes": unavoidable,
        "summary": summary,
    }))
}

fn main() -> Result<(), Box<dyn Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: anchor_workloads SPEC.json")?;
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
    let spec: Spec = serde_json::from_str(&text).map_err(|e| format!("{path}: {e}"))?;
    let coupling = coupling_workload(spec.quick)?;
    if spec.only.as_deref() == Some("coupling") {
        let out = json!({
            "version": format!("latent-dmp {}", env!("CARGO_PKG_VERSION")),
            "coupling_arm": coupling,
        });
        println!("{out}");
        return Ok(());
    }
    let y = read_csv(&spec.data_csv)?;
    let seqs = Sequences::from_stacked(y.clone(), spec.seq_lengths.clone())?;

    let (fit, eval) = gplvm_workloads(&seqs, spec.quick)?;
    let embeddings = embedding_workloads(&y, spec.quick)?;
    let dmp = dmp_workloads(&spec.dmp, spec.quick)?;
    let improve = improve_workload(spec.quick)?;
    let out = json!({
        "version": format!("latent-dmp {}", env!("CARGO_PKG_VERSION")),
        "gplvm_fit": fit,
        "objective_gradient": eval,
        "embeddings": embeddings,
        "dmp": dmp,
        "improve_rollouts": improve,
        "coupling_arm": coupling,
    });
    println!("{out}");
    Ok(())
}
