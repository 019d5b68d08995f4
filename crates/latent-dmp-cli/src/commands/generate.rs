//! `latent-dmp generate`: new movements from a fitted model, written by the extension of
//! `--out` (`.csv`, `.npy`, `.amc`, `.bvh`) or by `--format`.
//!
//! `--format joint-trajectory` writes, for a robot controller, JSON in the layout of ROS
//! `trajectory_msgs/JointTrajectory`: `{"joint_names": [...], "points": [{"positions": [...],
//! "velocities": [...], "time_from_start": {"sec": S, "nanosec": N}}, ...]}` with positions
//! in radians (the pose channels), velocities in radians per second (the model's mean mapping
//! applied to the latent velocity through its analytic Jacobian, $\dot y = J(z)\dot z$) and
//! `time_from_start` as ROS 2's `builtin_interfaces/Duration` (whole seconds and
//! nanoseconds, $t_i = i\,T/(n-1)$ rounded to the nanosecond). `--time-column` adds a first
//! column `time` (seconds) to CSV output.
//!
//! The movement is asked for by exactly one of: `--at λ` (interpolation between two
//! demonstrations), a start and a goal (each a latent point, `--z0`/`--goal`, or a
//! joint-space pose from a file, `--start-pose`/`--goal-pose`, projected by the model's own
//! projection; `--duration` sets their duration), `--task V` (the task regression at a value
//! of the fit's task parameter; a comma list for a vector task) or `--hand-height H` (the
//! same as `--task H` on a model whose task parameter is the punch's peak wrist height).
//! The options are the parts of [`RequestParts`], whose one set of rules (and messages) the
//! Python package shares.
//!
//! The measured task value of every movement (for a model that measures its task) is
//! printed on stderr, and with `--json` on stdout with the start, goal and duration. A task
//! request whose movement misses the requested value by more than 1 cm
//! ([`latent_dmp::pipeline::TASK_TOLERANCE`]) prints a warning, or fails under `--strict`.
//!
//! On a model written by `latent-dmp improve`, a command without a request (none of the
//! forms above) gives the improved movement; `--base` gives the movement before the
//! improvement ([`improved_generation`]). Which one is printed on stderr and in `--json`
//! (`"movement": "improved"`, `"base"` or `"plain"`).
//!
//! `--obstacle X,Y,Z,R` (repeatable) and `--scene FILE` step the movement with the
//! obstacles' avoidance term on a task point (`--point`), and `--formulation` relearns the
//! DMP with another transformation system for this generation (see `commands/coupled.rs`
//! and [`latent_dmp::pipeline::adapt`]).
//!
//! Several λ give one file per λ: `punch.amc` with `--at 0.25,0.75` writes
//! `punch.lambda-0.25.amc` and `punch.lambda-0.75.amc`. Every movement is generated before
//! the first file is written, and each file is written atomically.

use super::{extension, parse_numbers, require_file};
use anyhow::{Context, Result, bail};
use clap::Args;
use latent_dmp::data::trajectory::write_trajectory_csv_to;
use latent_dmp::pipeline::improve::preset::{Generation, improved_generation};
use latent_dmp::pipeline::{
    Generated, LatentDmpModel, MovementFormat, PoseMap, RequestParts, Target, TaskValue, convert,
    read_pose, write_converted,
};
use latent_dmp_cli::fsio;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options of `generate`.
#[derive(Debug, Clone, Args)]
pub struct GenerateArgs {
    /// Model file written by `fit`.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// Interpolate between demonstrations I and J (0-based; default the first and the last).
    #[arg(long, num_args = 2, value_names = ["I", "J"])]
    pub between: Option<Vec<usize>>,
    /// Interpolation parameter(s) λ (comma list or repeated; 0 = demonstration I, 1 = J).
    #[arg(long = "at", value_name = "LAMBDA", allow_hyphen_values = true)]
    pub at: Vec<String>,
    /// Explicit latent start a,b,… (with --goal or --goal-pose).
    #[arg(long, value_name = "A,B", allow_hyphen_values = true)]
    pub z0: Option<String>,
    /// Explicit latent goal c,d,… (with --z0 or --start-pose).
    #[arg(long, value_name = "C,D", allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// Joint-space start pose from a file (CSV with optional header, or NPY: one row of the
    /// model's channels), projected into the latent space by the model's own projection.
    #[arg(long, value_name = "FILE")]
    pub start_pose: Option<PathBuf>,
    /// Joint-space goal pose from a file, as --start-pose.
    #[arg(long, value_name = "FILE")]
    pub goal_pose: Option<PathBuf>,
    /// Task parameter value: a number, or comma-separated numbers for a vector task (the
    /// values given to `fit --task`; for punches the peak wrist height, as --hand-height).
    #[arg(long = "task", value_name = "V1,V2,…", allow_hyphen_values = true)]
    pub task: Option<String>,
    /// Task parameter: peak wrist height above the shoulder, metres; `--task H` on a model
    /// whose task parameter is the peak wrist height, refused by any other (models fitted by
    /// this version solve for a movement that peaks at H; older model files interpolate).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    pub hand_height: Option<f64>,
    /// Duration in seconds (before τ) of an explicit start and goal (default: the first
    /// demonstration's).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Fail when the movement's measured task value misses the requested one by more than
    /// 1 cm (default: a warning).
    #[arg(long)]
    pub strict: bool,
    /// Print the movements' start, goal, duration and measured task value as JSON on
    /// stdout.
    #[arg(long)]
    pub json: bool,
    /// Rate factor τ: the movement lasts (demonstrated duration) / τ.
    #[arg(long)]
    pub tau: Option<f64>,
    /// Poses per movement (default: the training demonstrations' length); `-n` as Python's
    /// `generate(n=…)`.
    #[arg(short = 'n', long, value_name = "N")]
    pub frames: Option<usize>,
    /// Allow λ outside [0, 1] and task values (hand heights) outside the demonstrated range.
    #[arg(long)]
    pub extrapolate: bool,
    /// Output file; the extension selects the format (.csv, .npy, .amc, .bvh) unless
    /// --format is given.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Output format: csv, npy, amc, bvh, or joint-trajectory (JSON in the layout of ROS
    /// trajectory_msgs/JointTrajectory: joint names, positions, velocities, time from start).
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<String>,
    /// CSV output: add a first column `time` (seconds from the start).
    #[arg(long)]
    pub time_column: bool,
    /// On a model written by `improve`: the movement before the improvement (the original
    /// DMP weights; without a request, the improvement's base movement). By default an
    /// improved model gives its improved movement when no movement is named, and uses the
    /// improved weights for any request.
    #[arg(long)]
    pub base: bool,
    /// Obstacles, their task point and the DMP's formulation.
    #[command(flatten)]
    pub coupling: super::coupled::CouplingArgs,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Csv,
    Npy,
    Amc,
    Bvh,
    JointTrajectory,
}

/// The output format of `p` (by its extension) or `given`.
pub fn format_of(p: &Path, given: Option<&str>) -> Result<Format> {
    if let Some(f) = given {
        return Ok(match f.to_ascii_lowercase().as_str() {
            "csv" => Format::Csv,
            "npy" => Format::Npy,
            "amc" => Format::Amc,
            "bvh" => Format::Bvh,
            "joint-trajectory" => Format::JointTrajectory,
            other => {
                bail!("unknown --format '{other}'; expected csv, npy, amc, bvh or joint-trajectory")
            }
        });
    }
    Ok(match extension(p).as_str() {
        "csv" => Format::Csv,
        "npy" => Format::Npy,
        "amc" => Format::Amc,
        "bvh" => Format::Bvh,
        "json" => bail!(
            "{}: for JSON output give --format joint-trajectory",
            p.display()
        ),
        other => bail!(
            "{}: unknown output format '.{other}'; expected .csv, .npy, .amc or .bvh \
             (or --format joint-trajectory)",
            p.display()
        ),
    })
}

/// `time_from_start` of a trajectory point: ROS 2 `builtin_interfaces/Duration`.
#[derive(Debug, Serialize)]
struct Duration {
    sec: u64,
    nanosec: u32,
}

impl Duration {
    /// `t ≥ 0` seconds, rounded to the nanosecond.
    fn from_seconds(t: f64) -> Self {
        let ns = (t * 1e9).round() as u64;
        Self {
            sec: ns / 1_000_000_000,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// One point of a `trajectory_msgs/JointTrajectory`.
#[derive(Debug, Serialize)]
struct TrajectoryPoint {
    positions: Vec<f64>,
    velocities: Vec<f64>,
    time_from_start: Duration,
}

/// The layout of `trajectory_msgs/JointTrajectory` (without the header).
#[derive(Debug, Serialize)]
struct JointTrajectory<'a> {
    joint_names: &'a [String],
    points: Vec<TrajectoryPoint>,
}

/// The joint trajectory of a generated movement (velocities through the model's Jacobian).
fn joint_trajectory<'a>(model: &'a LatentDmpModel, g: &Generated) -> Result<JointTrajectory<'a>> {
    let (_, vel) = PoseMap::new(model)?.map_rows(&g.latent, &g.latent_velocity)?;
    if let Some((r, c)) = (0..vel.nrows())
        .flat_map(|r| (0..vel.ncols()).map(move |c| (r, c)))
        .find(|&(r, c)| !vel[(r, c)].is_finite())
    {
        bail!("the joint velocity is not finite at sample {r}, channel {c}");
    }
    let points = (0..g.joints.nrows())
        .map(|i| TrajectoryPoint {
            positions: g.joints.row(i).iter().copied().collect(),
            velocities: vel.row(i).iter().copied().collect(),
            time_from_start: Duration::from_seconds(i as f64 * g.frame_time),
        })
        .collect();
    Ok(JointTrajectory {
        joint_names: &model.channel_names,
        points,
    })
}

/// `dir/stem.lambda-<λ>.ext`.
pub fn lambda_path(out: &Path, lambda: f64) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = out
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    out.with_file_name(format!("{stem}.lambda-{lambda}.{ext}"))
}

/// Load a model file (existence checked first for a clear message).
pub fn load_model(p: &Path) -> Result<LatentDmpModel> {
    require_file(p)?;
    Ok(LatentDmpModel::load(p)?)
}

/// Write one movement to `path` in `format` (CSV with a time column if `time_column`).
pub fn write_movement(
    model: &LatentDmpModel,
    g: &Generated,
    path: &Path,
    format: Format,
    time_column: bool,
) -> Result<()> {
    let name = path.display().to_string();
    // Convert first, so that a conversion error leaves no file behind.
    match format {
        Format::Csv if time_column => {
            let n = g.joints.nrows();
            let mut data = g.joints.clone().insert_column(0, 0.0);
            for i in 0..n {
                data[(i, 0)] = i as f64 * g.frame_time;
            }
            let names: Vec<String> = std::iter::once("time".to_string())
                .chain(model.channel_names.iter().cloned())
                .collect();
            fsio::write_atomic_with(path, |w| -> Result<()> {
                Ok(write_trajectory_csv_to(w, &data, Some(&names), &name)?)
            })
        }
        Format::JointTrajectory => {
            let traj = joint_trajectory(model, g)?;
            fsio::write_atomic_with(path, |w| -> Result<()> {
                serde_json::to_writer(&mut *w, &traj)?;
                w.write_all(b"\n")?;
                Ok(())
            })
        }
        Format::Csv | Format::Npy | Format::Amc | Format::Bvh => {
            let f = match format {
                Format::Csv => MovementFormat::Csv,
                Format::Npy => MovementFormat::Npy,
                Format::Amc => MovementFormat::Amc,
                _ => MovementFormat::Bvh,
            };
            let movement = convert(model, &g.joints, g.frame_time, f)?;
            write_converted(model, &movement, path).map_err(anyhow::Error::from)
        }
    }
    .with_context(|| format!("cannot write {name}"))
}

/// What `--json` prints of one movement.
#[derive(Debug, Serialize)]
struct MovementInfo<'a> {
    file: String,
    z0: &'a [f64],
    goal: &'a [f64],
    duration: f64,
    frame_time: f64,
    poses: usize,
    task_value: Option<&'a TaskValue>,
    requested_task: Option<&'a TaskValue>,
    task_error: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    coupling: Option<&'a latent_dmp::pipeline::adapt::CouplingSummary>,
}

/// The request parts of the command line (files read, numbers parsed).
fn request_parts(args: &GenerateArgs, model: &LatentDmpModel) -> Result<RequestParts> {
    let at = if args.at.is_empty() {
        None
    } else {
        Some(parse_numbers(&args.at, "λ")?)
    };
    let latent = |s: &Option<String>| -> Result<Option<Vec<f64>>> {
        s.as_ref()
            .map(|v| parse_numbers(std::slice::from_ref(v), "latent coordinate"))
            .transpose()
    };
    let pose = |p: &Option<PathBuf>| -> Result<Option<Vec<f64>>> {
        p.as_ref()
            .map(|p| -> Result<Vec<f64>> {
                require_file(p)?;
                Ok(read_pose(p, &model.channel_names)?)
            })
            .transpose()
    };
    let task = match &args.task {
        Some(t) => Some(TaskValue::new(parse_numbers(
            std::slice::from_ref(t),
            "task value",
        )?)?),
        None => None,
    };
    Ok(RequestParts {
        between: args.between.as_ref().map(|v| (v[0], v[1])),
        at,
        z0: latent(&args.z0)?,
        goal: latent(&args.goal)?,
        start_pose: pose(&args.start_pose)?,
        goal_pose: pose(&args.goal_pose)?,
        task,
        hand_height: args.hand_height,
        duration: args.duration,
        tau: args.tau,
        extrapolate: args.extrapolate,
    })
}

/// Run `generate`; returns a summary line.
pub fn run(args: &GenerateArgs) -> Result<String> {
    let format = format_of(&args.out, args.format.as_deref())?;
    if args.time_column && format != Format::Csv {
        bail!("--time-column applies to CSV output only");
    }
    let loaded = load_model(&args.model)?;
    let parts = request_parts(args, &loaded)?;
    let (base_model, reqs, which) = improved_generation(&loaded, &parts, args.base)?;
    let mut model = base_model.unwrap_or(loaded);
    args.coupling.apply_formulation(&mut model)?;
    let coupling = args.coupling.coupling()?;
    let n = args.frames.unwrap_or_else(|| model.default_samples());
    let several = reqs.len() > 1;
    let mut done = Vec::with_capacity(reqs.len());
    for req in reqs {
        let (path, what) = match &req.target {
            Target::Interpolate { i, j, lambda } => (
                if several {
                    lambda_path(&args.out, *lambda)
                } else {
                    args.out.clone()
                },
                format!("λ = {lambda} between {i} and {j}"),
            ),
            Target::Task { value } => (args.out.clone(), format!("task value {value}")),
            _ if which == Generation::Improved => {
                (args.out.clone(), "the improved movement".into())
            }
            _ if which == Generation::Base => (args.out.clone(), "the base movement".into()),
            _ => (args.out.clone(), "the given start and goal".into()),
        };
        let (g, summary) = super::coupled::generate(
            &model,
            &req,
            n,
            coupling.as_ref(),
            args.strict,
            args.coupling.limits(),
        )
        .with_context(|| format!("cannot generate {what}"))?;
        // Conversions are checked for every movement before anything is written.
        match format {
            Format::Amc => {
                model.body.motion(&g.joints)?;
            }
            Format::Bvh => {
                model.body.bvh(&g.joints, g.frame_time)?;
            }
            Format::JointTrajectory => {
                joint_trajectory(&model, &g)?;
            }
            _ => {}
        }
        done.push((path, g, summary));
    }
    let mut names = Vec::new();
    for (path, g, _) in &done {
        write_movement(&model, g, path, format, args.time_column)?;
        names.push(path.display().to_string());
    }
    if args.json {
        let info: Vec<MovementInfo<'_>> = done
            .iter()
            .map(|(path, g, summary)| MovementInfo {
                file: path.display().to_string(),
                z0: &g.z0,
                goal: &g.g,
                duration: g.duration,
                frame_time: g.frame_time,
                poses: g.joints.nrows(),
                task_value: g.task_value.as_ref(),
                requested_task: g.requested_task.as_ref(),
                task_error: g.task_error(),
                coupling: summary.as_ref(),
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({ "movements": info, "movement": which.name() })
        );
    }
    let achieved: Vec<String> = done
        .iter()
        .filter_map(|(_, g, _)| {
            let v = g.task_value.as_ref()?;
            Some(match &g.requested_task {
                Some(r) => format!("{v} (requested {r})"),
                None => v.to_string(),
            })
        })
        .collect();
    let task = if achieved.is_empty() {
        String::new()
    } else {
        format!("; measured task value {}", achieved.join(", "))
    };
    let kind = match which {
        Generation::Plain => "",
        Generation::Improved => " with the improved DMP",
        Generation::Base => " with the DMP before the improvement (--base)",
    };
    Ok(format!(
        "generated {} movement(s){kind} of {n} poses ({:.3} s){task}; wrote {}",
        done.len(),
        done[0].1.duration,
        names.join(", ")
    ))
}
