//! `latent-dmp improve`: learning by trial. PI-BB over the model's latent DMP
//! ([`latent_dmp::pipeline::improve`]) for a task preset
//! ([`latent_dmp::pipeline::improve::preset`]), the improved model written atomically, and
//! optionally the improved movement and the learning curve.

use super::generate::{Format, format_of, load_model, write_movement};
use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use latent_dmp::pipeline::Request;
use latent_dmp::pipeline::improve::preset::{TaskSpec, preset};
use latent_dmp::pipeline::improve::{
    CurvePoint, DEFAULT_EXPLORATION, ExplorationScale, Improve, PiBb, improve,
};
use latent_dmp_cli::fsio;
use serde::Serialize;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Options of `improve`.
#[derive(Debug, Clone, Args)]
pub struct ImproveArgs {
    /// Model file written by `fit` (or by `improve`: the search starts from its improved
    /// DMP).
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// Task: via-point (a task point passes --via at --at of the movement) or punch-target
    /// (the wrist reaches --target, by default 5 cm above the highest demonstration).
    #[arg(long, value_name = "NAME")]
    pub task: String,
    /// Via-point x,y,z in metres: in the robot base frame for LWR 4+ models (7 joints), in
    /// the frame of the exported AMC/BVH for skeleton models (the skeleton as written, Y up,
    /// root translation included).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub via: Option<String>,
    /// When the via-point is passed, as a fraction of the movement (default 0.5).
    #[arg(long, value_name = "FRACTION")]
    pub at: Option<f64>,
    /// Task point of the via-point: flange (LWR models) or a bone whose end is used
    /// (skeleton models, e.g. lwrist); default the point of the model's task function (the
    /// flange, or the wrist of the punching hand).
    #[arg(long, value_name = "BONE")]
    pub point: Option<String>,
    /// Punch target x,y,z in metres, the wrist relative to the shoulder (the skeleton's
    /// axes, Y up); default: --margin above the highest demonstration at full extension.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Height of the default punch target above the highest demonstrated one, metres
    /// (default 0.05).
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub margin: Option<f64>,
    /// Searched parameters, comma-separated: weights (every latent dimension's forcing
    /// weights, the default), weights:J (dimension J only; repeatable), goal, start, tau.
    #[arg(long, value_name = "LIST")]
    pub params: Option<String>,
    /// Weight (≥ 0) of the "stay natural" term: the mean GP predictive variance along the
    /// latent trajectory, added to the task's cost (default 0; GPLVM-family models only).
    #[arg(long, value_name = "W", allow_hyphen_values = true)]
    pub variance_weight: Option<f64>,
    /// The base movement: demonstration I's start, goal and duration (0-based).
    #[arg(long, value_name = "I", default_value_t = 0)]
    pub base: usize,
    /// Rollouts per update (PI-BB's K ≥ 2; dmpbbo's arm demo: 10).
    #[arg(
        long,
        visible_alias = "rollouts-per-update",
        value_name = "N",
        default_value_t = 10
    )]
    pub rollouts: usize,
    /// Updates (≥ 1).
    #[arg(long, value_name = "K", default_value_t = 30)]
    pub updates: usize,
    /// Initial exploration: standard deviation relative to each parameter's scale (> 0).
    #[arg(
        long,
        value_name = "S",
        default_value_t = DEFAULT_EXPLORATION,
        allow_hyphen_values = true
    )]
    pub exploration: f64,
    /// Scale of the forcing weights' exploration: `extent` (a fraction of the latent
    /// extent the demonstrations span) or `weight-rms` (of the root mean square of each
    /// dimension's weights, the earlier default with --exploration 0.5).
    #[arg(long, value_name = "SCALE", default_value = "extent", value_parser = ["extent", "weight-rms"])]
    pub exploration_scale: String,
    /// Eliteness h of the reward-weighted averaging (> 0).
    #[arg(
        long,
        value_name = "H",
        default_value_t = 10.0,
        allow_hyphen_values = true
    )]
    pub eliteness: f64,
    /// Decay of the exploration's standard deviation per update, in (0, 1].
    #[arg(
        long,
        value_name = "GAMMA",
        default_value_t = 0.9,
        allow_hyphen_values = true
    )]
    pub decay: f64,
    /// Seed of the search.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Improved model file to write (JSON; the improvement and its learning curve recorded).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the improved movement (.csv, .npy, .amc or .bvh by extension).
    #[arg(long, value_name = "FILE")]
    pub movement: Option<PathBuf>,
    /// Also write the learning curve as JSON: per update the exploration rollouts done, the
    /// cost and the task error (m) of the mean.
    #[arg(long, value_name = "FILE")]
    pub curve: Option<PathBuf>,
    /// No progress bar (it is drawn on stderr only when stderr is a terminal).
    #[arg(long)]
    pub quiet: bool,
}

/// The curve file.
#[derive(Debug, Serialize)]
struct CurveFile<'a> {
    task: &'a str,
    cost: &'a str,
    seed: u64,
    rollouts_per_update: usize,
    updates: usize,
    stop: latent_dmp::pipeline::improve::Stop,
    curve: &'a [CurvePoint],
}

fn triple(s: &Option<String>, what: &str) -> Result<Option<[f64; 3]>> {
    let Some(s) = s else { return Ok(None) };
    let v = super::parse_numbers(std::slice::from_ref(s), what)?;
    match v.as_slice() {
        [x, y, z] => Ok(Some([*x, *y, *z])),
        _ => bail!(
            "invalid {what} '{s}': expected three comma-separated numbers x,y,z (metres), found {}",
            v.len()
        ),
    }
}

/// Run `improve`; returns a summary line.
pub fn run(args: &ImproveArgs) -> Result<String> {
    let movement_format: Option<Format> = args
        .movement
        .as_ref()
        .map(|p| format_of(p, None))
        .transpose()?;
    let model = load_model(&args.model)?;
    let spec = TaskSpec {
        task: args.task.clone(),
        via: triple(&args.via, "--via")?,
        at: args.at,
        point: args.point.clone(),
        target: triple(&args.target, "--target")?,
        margin: args.margin,
        params: args.params.clone(),
        variance_weight: args.variance_weight,
    };
    let p = preset(&model, &spec)?;
    let opts = Improve {
        pibb: PiBb {
            rollouts_per_update: args.rollouts,
            updates: args.updates,
            eliteness: args.eliteness,
            covariance: latent_dmp::pipeline::improve::CovarianceUpdate::Decay {
                factor: args.decay,
            },
        },
        selection: p.selection.clone(),
        exploration: args.exploration,
        scale: if args.exploration_scale == "weight-rms" {
            ExplorationScale::WeightRms
        } else {
            ExplorationScale::Extent
        },
        samples: None,
        seed: args.seed,
    };
    opts.pibb.validate()?;
    if args.base >= model.demos.len() {
        bail!(
            "invalid --base {}: the model has demonstrations 0..{}",
            args.base,
            model.demos.len()
        );
    }
    let request = Request::interpolate(args.base, args.base, 0.0);
    let bar = if args.quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(args.updates as u64);
        b.set_style(
            ProgressStyle::with_template(
                "improve [{bar:30}] {pos}/{len} updates, cost {msg} (ETA {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    };
    let mut observer = |c: &CurvePoint| {
        bar.set_position(c.update as u64);
        bar.set_message(match c.task_error {
            Some(e) => format!("{:.4e}, task error {:.4} m", c.cost, e),
            None => format!("{:.4e}", c.cost),
        });
        true
    };
    let result = improve(&model, &request, &*p.cost, p.task, &opts, &mut observer);
    bar.finish_and_clear();
    let imp = result.context("improve failed")?;
    let first = imp.curve.first().copied();
    let last = imp.curve.last().copied();
    let curve_json = args
        .curve
        .as_ref()
        .map(|_| {
            serde_json::to_string_pretty(&CurveFile {
                task: &imp.task,
                cost: &imp.cost,
                seed: args.seed,
                rollouts_per_update: args.rollouts,
                updates: imp.updates,
                stop: imp.stop,
                curve: &imp.curve,
            })
        })
        .transpose()?;
    let mut improved = model;
    improved.apply_improvement(imp)?;
    // Everything is computed before the first file is written.
    let movement = match (&args.movement, movement_format) {
        (Some(path), Some(f)) => {
            let req = improved
                .improved_request()
                .context("the improved model has no demonstrations")?;
            let g = improved
                .generate(&req, improved.default_samples())
                .context("cannot generate the improved movement")?;
            Some((path, f, g))
        }
        _ => None,
    };
    let json = improved.to_json()?;
    fsio::write_atomic(&args.out, json.as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let mut wrote = vec![args.out.display().to_string()];
    if let Some((path, f, g)) = &movement {
        write_movement(&improved, g, path, *f, false)?;
        wrote.push(path.display().to_string());
    }
    if let (Some(path), Some(text)) = (&args.curve, curve_json) {
        fsio::write_atomic(path, text.as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
        wrote.push(path.display().to_string());
    }
    let err = |c: Option<CurvePoint>| match c.and_then(|c| c.task_error) {
        Some(e) => format!(", task error {e:.4} m"),
        None => String::new(),
    };
    Ok(format!(
        "improved {} over {} updates × {} rollouts: cost {:.4e}{} → {:.4e}{}; wrote {}",
        p.task,
        last.map_or(0, |c| c.update),
        args.rollouts,
        first.map_or(f64::NAN, |c| c.cost),
        err(first),
        last.map_or(f64::NAN, |c| c.cost),
        err(last),
        wrote.join(", ")
    ))
}
