//! `latent-dmp`: reproduce the paper, fit latent DMP models to demonstrations, generate,
//! evaluate and view new movements.

use clap::{Parser, Subcommand};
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
    },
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
        } => reproduce::run(&ReproduceOptions {
            out: out.clone(),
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
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
