//! `latent-dmp evaluate`: the model's errors on its own demonstrations and on new ones, as a
//! table or as JSON.

use super::DemoArgs;
use super::generate::load_model;
use anyhow::Result;
use clap::Args;
use latent_dmp::latent::LatentModel;
use latent_dmp::pipeline::{EvaluateOptions, Evaluation, evaluate};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Options of `evaluate`.
#[derive(Debug, Clone, Args)]
pub struct EvaluateArgs {
    /// Model file written by `fit`.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// New demonstrations (optional), given like `fit`'s.
    #[command(flatten)]
    pub demos: DemoArgs,
    /// L-BFGS iterations per start of the best-modulation search.
    #[arg(
        long = "fit-iterations",
        visible_alias = "fit-iters",
        value_name = "N",
        default_value_t = 100
    )]
    pub fit_iters: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Run `evaluate`; returns what to print on standard output.
pub fn run(args: &EvaluateArgs) -> Result<String> {
    if !args.demos.given() && (!args.demos.task.is_empty() || args.demos.task_file.is_some()) {
        anyhow::bail!(
            "--task and --task-file give the task values of new demonstrations, which are not given"
        );
    }
    if args.demos.given() {
        // argument errors before the model is read
        args.demos.source(true)?;
        args.demos.options()?;
    }
    let model = load_model(&args.model)?;
    let new = if args.demos.given() {
        Some(args.demos.load(true, Some(&model))?)
    } else {
        None
    };
    let opts = EvaluateOptions {
        modulation_max_iterations: args.fit_iters,
        ..EvaluateOptions::default()
    };
    let ev = evaluate(&model, new.as_ref(), &opts)?;
    if args.json {
        return Ok(serde_json::to_string_pretty(&ev)? + "\n");
    }
    Ok(table(&model, &ev))
}

fn opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(v) => format!("{v:.digits$}"),
        None => "–".into(),
    }
}

/// The human-readable report.
pub fn table(model: &latent_dmp::pipeline::LatentDmpModel, ev: &Evaluation) -> String {
    let mut s = String::new();
    let inducing = model
        .provenance
        .spec
        .as_ref()
        .and_then(|spec| spec.inducing_points);
    let _ = writeln!(
        s,
        "model: {}{} (q = {}), {} demonstrations",
        model.latent.name(),
        match inducing {
            Some(m) => format!(", sparse with {m} inducing points"),
            None => String::new(),
        },
        model.latent_dim(),
        model.demos.len()
    );
    let _ = writeln!(
        s,
        "own demonstrations (nMSE per channel; mean ± std, median):"
    );
    for (name, v) in [
        ("e_r", &ev.e_r),
        ("e_m^LS", &ev.e_m_ls),
        ("e_m^JS", &ev.e_m_js),
    ] {
        let _ = writeln!(
            s,
            "  {name:<7} {:.4} ± {:.4}  (median {:.4})",
            v.mean, v.std, v.median
        );
    }
    if ev.new.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "new demonstrations (nMSE over varying channels, training variance; task-point RMS in cm):"
    );
    let _ = writeln!(
        s,
        "  {:<22} {:>9} {:>9} {:>9} {:>9} {:>9} | {:>7} {:>7} {:>7} {:>7} {:>7}",
        "segment",
        "endpoint",
        "best-fit",
        "task",
        "copy",
        "joint-DMP",
        "endpt",
        "fit",
        "task",
        "copy",
        "joint"
    );
    for n in &ev.new {
        let _ = writeln!(
            s,
            "  {:<22} {:>9.4} {:>9.4} {:>9} {:>9.4} {:>9.4} | {:>7} {:>7} {:>7} {:>7} {:>7}",
            n.segment.clone().unwrap_or_else(|| n.label.clone()),
            n.e_m_js,
            n.e_fit_js,
            opt(n.e_task_js, 4),
            n.copy_nearest_js,
            n.joint_dmp_js,
            opt(n.point_rmse_cm, 1),
            opt(n.fit_point_rmse_cm, 1),
            opt(n.task_point_rmse_cm, 1),
            opt(n.copy_nearest_point_rmse_cm, 1),
            opt(n.joint_dmp_point_rmse_cm, 1),
        );
    }
    let _ = writeln!(
        s,
        "endpoint: projected start/end poses; best-fit: z0, g optimised; task: from the task \
         value; copy: nearest training demonstration; joint-DMP: joint-space DMP with the \
         new start and goal"
    );
    s
}
