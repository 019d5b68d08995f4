//! The leave-one-out ground-truth benchmark on its own: the 7 straight left jabs and the 9
//! right crosses of CMU 13_17, every movement held out once, a model fitted on the others
//! and a movement generated for the held-out one's task value (see
//! `latent_dmp::experiments::ground_truth`). Prints the means per set and method: the
//! model's task-conditioned movement, every way of serving the request, and the baselines.
//!
//! ```sh
//! cargo run --release -p latent-dmp --example ground_truth -- [iterations] [cells]
//! ```
//! `iterations` defaults to 500 (the library's default); `cells` is a comma-separated list
//! of `ss-gplvm`, `ss-gplvm-task` (the task-aligned sequence prior), `ukr`, `pca`, `gplvm`,
//! … (default `ss-gplvm,ss-gplvm-task`), any with `-registered` appended (fitted on the
//! movements registered in time), all from the lines initialisation. The
//! environment variables `TRANSLATION_VARIANCE` and `SLOPE_VARIANCE` set $\sigma_b^2$ and
//! $\beta^2$ of the task-aligned prior.

use latent_dmp::experiments::Counter;
use latent_dmp::experiments::ground_truth::{Cell, GroundTruthConfig, load_sets, run};
use latent_dmp::init::Init;
use latent_dmp::latent::Method;
use latent_dmp::latent::fit::{FitSpec, SequencePrior};
use latent_dmp::pipeline::baselines::Score;

fn cell(name: &str) -> Cell {
    let (name, registered) = match name.strip_suffix("-registered") {
        Some(m) => (m, true),
        None => (name, false),
    };
    let (method, prior) = match name.strip_suffix("-task") {
        Some(m) => (m, SequencePrior::TaskAligned),
        None => (name, SequencePrior::Translation),
    };
    let method: Method = method
        .parse()
        .unwrap_or_else(|e| panic!("unknown method {method}: {e}"));
    Cell {
        prior,
        registered,
        ..Cell::new(method, Init::Lines)
    }
}

fn line(name: &str, s: &Score) {
    println!(
        "  {name:<34} nMSE {:>6.3}  wrist RMS {:>6.2} cm  task error {:>6.2} cm  realism {:>5.3}",
        s.js, s.point_rmse_cm, s.task_error_cm, s.realism
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let iterations = args.get(1).map_or(500, |a| a.parse().expect("iterations"));
    let cells: Vec<Cell> = args
        .get(2)
        .map_or("ss-gplvm,ss-gplvm-task", String::as_str)
        .split(',')
        .map(cell)
        .collect();
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data");
    let sets = load_sets(dir, 2, 33).expect("data/punches.json and its AMC file");
    let mut base_spec = FitSpec::default();
    let env = |k: &str| std::env::var(k).ok().map(|v| v.parse::<f64>().expect(k));
    if let Some(v) = env("TRANSLATION_VARIANCE") {
        base_spec.translation_variance = v;
    }
    if let Some(v) = env("SLOPE_VARIANCE") {
        base_spec.slope_variance = v;
    }
    let cfg = GroundTruthConfig {
        base_spec,
        cells: cells.clone(),
        sweep_cells: Vec::new(),
        best_modulation_cells: Vec::new(),
        max_iterations: iterations,
        figure_cell: cells[0],
        ..GroundTruthConfig::full(0)
    };
    let g = run(&sets, &cfg, &Counter::default()).expect("benchmark");
    let mut baselines_shown = Vec::new();
    for m in &g.means {
        if !baselines_shown.contains(&m.set) {
            println!("{} (n = {}): baselines and references", m.set, m.n);
            line("nearest task copy", &m.baselines.nearest_task_copy);
            line("blend", &m.baselines.blend);
            line("calibrated blend", &m.baselines.calibrated_blend);
            line("registered blend", &m.baselines.registered_blend);
            line("joint DMP", &m.baselines.joint_dmp);
            line("mean demonstration (reference)", &m.baselines.mean_demo);
            baselines_shown.push(m.set.clone());
        }
        println!("{} {} ({}):", m.set, m.method, m.init);
        line("default", &m.task);
        for v in &m.variants {
            line(&v.name, &v.score);
        }
    }
    println!("registered blend by relative bandwidth κ:");
    for b in &g.registered_blend_sensitivity {
        line(&format!("{} κ = {}", b.set, b.kappa), &b.score);
    }
    println!("{} fits in {:.1} s", g.n_fits, g.seconds);
}
