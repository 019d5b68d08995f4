//! `latent-dmp`: reproduce the paper, fit latent DMP models to demonstrations, generate,
//! evaluate and view new movements.

use clap::{Parser, Subcommand};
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
    #[command(after_help = "Examples:\n  latent-dmp reproduce\n  latent-dmp reproduce --quick --out /tmp/report --seed 7")]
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
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let res = match cli.command {
        Command::Reproduce { out, quick, seed } => {
            let _ = (out, quick, seed);
            println!("latent-dmp reproduce: not implemented yet");
            Ok(())
        }
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err::<(), anyhow::Error>(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
