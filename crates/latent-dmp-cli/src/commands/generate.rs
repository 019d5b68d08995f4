//! `latent-dmp generate`: new movements from a fitted model, written by the extension of
//! `--out` (`.csv`, `.npy`, `.amc`, `.bvh`).
//!
//! Several λ give one file per λ: `punch.amc` with `--at 0.25,0.75` writes
//! `punch.lambda-0.25.amc` and `punch.lambda-0.75.amc`. Every movement is generated before
//! the first file is written, and each file is written atomically.

use super::{extension, parse_numbers, require_file};
use anyhow::{Context, Result, bail};
use clap::Args;
use latent_dmp::data::trajectory::{write_trajectory_csv_to, write_trajectory_npy_to};
use latent_dmp::data::{AmcWriteOptions, write_amc, write_bvh};
use latent_dmp::pipeline::{Generated, LatentDmpModel, Request};
use latent_dmp_cli::fsio;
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
    /// Explicit latent start a,b,… (with --goal).
    #[arg(long, value_name = "A,B", allow_hyphen_values = true)]
    pub z0: Option<String>,
    /// Explicit latent goal c,d,… (with --z0).
    #[arg(long, value_name = "C,D", allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// Task parameter: peak wrist height above the shoulder, metres (models fitted by this
    /// version solve for a movement that peaks at H; older model files interpolate).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    pub hand_height: Option<f64>,
    /// Rate factor τ: the movement lasts (demonstrated duration) / τ.
    #[arg(long)]
    pub tau: Option<f64>,
    /// Poses per movement (default: the training demonstrations' length).
    #[arg(long, value_name = "N")]
    pub frames: Option<usize>,
    /// Allow λ outside [0, 1] and hand heights outside the demonstrated range.
    #[arg(long)]
    pub extrapolate: bool,
    /// Output file; the extension selects the format (.csv, .npy, .amc, .bvh).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Csv,
    Npy,
    Amc,
    Bvh,
}

fn format_of(p: &Path) -> Result<Format> {
    Ok(match extension(p).as_str() {
        "csv" => Format::Csv,
        "npy" => Format::Npy,
        "amc" => Format::Amc,
        "bvh" => Format::Bvh,
        other => bail!(
            "{}: unknown output format '.{other}'; expected .csv, .npy, .amc or .bvh",
            p.display()
        ),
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

/// Write one movement to `path` in `format`.
fn write(model: &LatentDmpModel, g: &Generated, path: &Path, format: Format) -> Result<()> {
    let name = path.display().to_string();
    // Convert first, so that a conversion error leaves no file behind.
    match format {
        Format::Csv => fsio::write_atomic_with(path, |w| -> Result<()> {
            Ok(write_trajectory_csv_to(
                w,
                &g.joints,
                Some(&model.channel_names),
                &name,
            )?)
        }),
        Format::Npy => fsio::write_atomic_with(path, |w| -> Result<()> {
            Ok(write_trajectory_npy_to(w, &g.joints, &name)?)
        }),
        Format::Amc => {
            let motion = model.body.motion(&g.joints)?;
            let latent_dmp::pipeline::Body::Asf { skeleton, .. } = &model.body else {
                unreachable!("motion() succeeds only for ASF bodies")
            };
            fsio::write_atomic_with(path, |w| -> Result<()> {
                Ok(write_amc(
                    w,
                    skeleton,
                    &motion,
                    AmcWriteOptions::default(),
                    &name,
                )?)
            })
        }
        Format::Bvh => {
            let bvh = model.body.bvh(&g.joints, g.frame_time)?;
            fsio::write_atomic_with(path, |w| -> Result<()> { Ok(write_bvh(w, &bvh, &name)?) })
        }
    }
    .with_context(|| format!("cannot write {name}"))
}

/// Run `generate`; returns a summary line.
pub fn run(args: &GenerateArgs) -> Result<String> {
    let format = format_of(&args.out)?;
    let lambdas = parse_numbers(&args.at, "λ")?;
    let explicit = args.z0.is_some() || args.goal.is_some();
    let modes = [!lambdas.is_empty(), explicit, args.hand_height.is_some()]
        .iter()
        .filter(|&&b| b)
        .count();
    if modes != 1 {
        bail!(
            "give exactly one of: --at LAMBDA [--between I J], --z0 A,B --goal C,D, \
             --hand-height H"
        );
    }
    if args.between.is_some() && lambdas.is_empty() {
        bail!("--between needs --at LAMBDA");
    }
    if !args.extrapolate
        && let Some(l) = lambdas.iter().find(|l| !(0.0..=1.0).contains(*l))
    {
        bail!("λ = {l} is outside [0, 1]; pass --extrapolate to extrapolate");
    }
    let model = load_model(&args.model)?;
    let n = match args.frames.or(model.frames()) {
        Some(n) => n,
        None => model.training.lengths()[0],
    };
    let with = |r: Request| {
        let r = match args.tau {
            Some(t) => r.with_tau(t),
            None => r,
        };
        if args.extrapolate {
            r.extrapolating()
        } else {
            r
        }
    };
    let mut jobs: Vec<(PathBuf, Request, String)> = Vec::new();
    if !lambdas.is_empty() {
        let (i, j) = match &args.between {
            Some(v) => (v[0], v[1]),
            None => (0, model.demos.len() - 1),
        };
        for &l in &lambdas {
            let path = if lambdas.len() == 1 {
                args.out.clone()
            } else {
                lambda_path(&args.out, l)
            };
            jobs.push((
                path,
                with(Request::interpolate(i, j, l)),
                format!("λ = {l} between {i} and {j}"),
            ));
        }
    } else if explicit {
        let (Some(z0), Some(g)) = (&args.z0, &args.goal) else {
            bail!("--z0 and --goal must be given together");
        };
        let z0 = parse_numbers(std::slice::from_ref(z0), "latent coordinate")?;
        let g = parse_numbers(std::slice::from_ref(g), "latent coordinate")?;
        jobs.push((
            args.out.clone(),
            with(Request::explicit(z0, g)),
            "explicit z0, g".into(),
        ));
    } else if let Some(h) = args.hand_height {
        jobs.push((
            args.out.clone(),
            with(Request::task(h)),
            format!("hand height {h} m"),
        ));
    }
    let mut done = Vec::with_capacity(jobs.len());
    for (path, req, what) in jobs {
        let g = model
            .generate(&req, n)
            .with_context(|| format!("cannot generate {what}"))?;
        // Conversions are checked for every movement before anything is written.
        match format {
            Format::Amc => {
                model.body.motion(&g.joints)?;
            }
            Format::Bvh => {
                model.body.bvh(&g.joints, g.frame_time)?;
            }
            _ => {}
        }
        done.push((path, g));
    }
    let mut names = Vec::new();
    for (path, g) in &done {
        write(&model, g, path, format)?;
        names.push(path.display().to_string());
    }
    Ok(format!(
        "generated {} movement(s) of {n} poses ({:.3} s); wrote {}",
        done.len(),
        done[0].1.duration,
        names.join(", ")
    ))
}
