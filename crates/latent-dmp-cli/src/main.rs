//! `latent-dmp`: reproduce the paper, fit latent DMP models to demonstrations, generate,
//! improve by trial, evaluate and view new movements.

mod commands;

use clap::{Parser, Subcommand};
use commands::evaluate::EvaluateArgs;
use commands::fit::FitArgs;
use commands::generate::GenerateArgs;
use commands::improve::ImproveArgs;
use commands::view::ViewArgs;
use latent_dmp_cli::reproduce::{self, ReproduceOptions};
use std::path::PathBuf;
use std::process::ExitCode;

/// Dynamic movement primitives in latent spaces (Bitzer & Vijayakumar 2009).
#[derive(Debug, Parser)]
#[command(name = "latent-dmp", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Regenerate every table and figure of the paper on the shipped data.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  latent-dmp reproduce\n  latent-dmp reproduce --quick --out /tmp/report --seed 7"
    )]
    Reproduce {
        /// Output folder (results.json, report.md, index.html, figures/, models/).
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// Reduced-size run (fewer widths, inits and iterations), under a minute.
        #[arg(long)]
        quick: bool,
        /// Seed of every random choice.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Folder with the vendored data (punches.json, cmu/); default `data/` of the
        /// repository.
        #[arg(long)]
        data: Option<PathBuf>,
        /// GPy's time for one 500-iteration SCG fit of the 99 × 57 anchor problem on this
        /// machine, for the report's GPy estimate (measure it with bench/anchors/run.sh;
        /// default: the anchors' recorded 6.3 s).
        #[arg(long, default_value_t = reproduce::GPY_SECONDS_PER_FIT)]
        gpy_seconds_per_fit: f64,
    },
    /// Fit a latent DMP model to demonstrations (motion capture or joint trajectories).
    #[command(allow_negative_numbers = true)]
    #[command(after_help = "Examples:
  latent-dmp fit --asf data/cmu/13.asf --amc data/cmu/13_17.amc \\
      --segment 2578:2647 --segment 348:405 --segment 3905:3970 --frames 33 --out punches.json
  latent-dmp fit --bvh recording.bvh --segment 10:80 --segment 120:190 --frames 33 --out m.json
  latent-dmp fit --demo a.csv --demo b.csv --demo c.npy --method gplvm --init pca --out m.json

The ss-gplvm prior needs demonstrations of equal length: give --frames T to resample them.")]
    Fit(FitArgs),
    /// Generate new movements from a fitted model (.csv, .npy, .amc or .bvh by extension).
    #[command(allow_negative_numbers = true)]
    #[command(after_help = "Examples:
  latent-dmp generate --model punches.json --between 0 2 --at 0.5 --out mid.amc
  latent-dmp generate --model punches.json --at 0,0.25,0.5 --out punch.bvh
      (writes punch.lambda-0.bvh, punch.lambda-0.25.bvh, punch.lambda-0.5.bvh)
  latent-dmp generate --model punches.json --hand-height 0.1 --tau 2 --out fast.bvh
  latent-dmp generate --model m.json --z0 -1.5,0.2 --goal 1.6,0.1 --frames 50 --out new.csv")]
    Generate(GenerateArgs),
    /// Learn a movement by trial: policy improvement (PI-BB) of the model's latent DMP for a
    /// via-point or a punch target; writes the improved model.
    #[command(allow_negative_numbers = true)]
    #[command(after_help = "Examples:
  latent-dmp improve --model arm.json --task via-point --via 0.6,0.05,0.47 --at 0.5 \\
      --out arm-via.json --movement via.csv --curve curve.json
  latent-dmp improve --model punches.json --task via-point --via 0.35,1.45,0.2 --point lwrist \\
      --params weights,goal --out punch-via.json --movement via.bvh
  latent-dmp improve --model punches.json --task punch-target --margin 0.05 --updates 60 \\
      --out high.json
  latent-dmp generate --model arm-via.json --out via.csv          (the improved movement)
  latent-dmp generate --model arm-via.json --base --out base.csv  (the movement before it)

Coordinates are metres: --via in the robot base frame for LWR 4+ models (7 joint angles,
the flange), in the frame of the exported AMC/BVH for skeleton models (the skeleton as
written, Y up, root translation included; the end of --point, default the punching hand's
wrist); --target is the wrist relative to the shoulder.")]
    Improve(ImproveArgs),
    /// Errors of a model on its demonstrations and on new ones (table or --json).
    #[command(allow_negative_numbers = true)]
    #[command(after_help = "Examples:
  latent-dmp evaluate --model punches.json
  latent-dmp evaluate --model punches.json --amc data/cmu/13_17.amc \\
      --segment 3449:3525 --segment 2020:2096 --json")]
    Evaluate(EvaluateArgs),
    /// Write a self-contained HTML viewer of a model's movements and latent space.
    #[command(allow_negative_numbers = true)]
    #[command(after_help = "Examples:
  latent-dmp view --model punches.json --out punches.html
  latent-dmp view --model punches.json --input mid.amc --at 0,0.5,1 --out page.html")]
    View(ViewArgs),
}

/// `data/` in the current folder if it holds the punch windows, else the repository's.
fn default_data_dir() -> PathBuf {
    let here = PathBuf::from("data");
    if here.join("punches.json").exists() {
        return here;
    }
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let res = match cli.command {
        Command::Reproduce {
            out,
            quick,
            seed,
            data,
            gpy_seconds_per_fit,
        } => reproduce::run(&ReproduceOptions {
            out: out.clone(),
            gpy_seconds_per_fit,
            quick,
            seed,
            data_dir: data.unwrap_or_else(default_data_dir),
            progress: true,
        })
        .map(|r| {
            eprintln!(
                "reproduce finished in {:.1} s ({} fits); wrote {}",
                r.timing.total_seconds,
                r.timing.n_fits,
                out.join("index.html").display()
            );
        }),
        Command::Fit(args) => commands::fit::run(&args).map(|s| eprintln!("{s}")),
        Command::Generate(args) => commands::generate::run(&args).map(|s| eprintln!("{s}")),
        Command::Improve(args) => commands::improve::run(&args).map(|s| eprintln!("{s}")),
        Command::Evaluate(args) => commands::evaluate::run(&args).map(|s| print!("{s}")),
        Command::View(args) => commands::view::run(&args).map(|s| eprintln!("{s}")),
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}
