//! `latent-dmp fit`: fit a latent DMP model to demonstrations and save it as JSON.

use super::{DemoArgs, command_line};
use anyhow::{Context, Result, bail};
use clap::Args;
use latent_dmp::init::Init;
use latent_dmp::latent::Method;
use latent_dmp::latent::fit::{FitSpec, TemplateKind};
use latent_dmp::pipeline::{LatentDmpModel, PipelineError, load_demonstrations};
use latent_dmp_cli::fsio;
use std::path::PathBuf;

/// Options of `fit`.
#[derive(Debug, Clone, Args)]
pub struct FitArgs {
    /// Demonstrations.
    #[command(flatten)]
    pub demos: DemoArgs,
    /// Latent model: joint, pca, gtm, ukr, gplvm, gplvm-back, gpdm, ss-gplvm.
    #[arg(long, default_value = "ss-gplvm")]
    pub method: String,
    /// Initialisation of the latent points: lines, random, pca, isomap, lle, le.
    #[arg(long, default_value = "lines")]
    pub init: String,
    /// Latent dimension q.
    #[arg(long, default_value_t = 2)]
    pub latent_dim: usize,
    /// Optimiser iterations (GPLVM family, UKR).
    #[arg(long, default_value_t = 500)]
    pub iters: usize,
    /// σ² of the simple sequence prior.
    #[arg(long, default_value_t = 1e-3)]
    pub sigma2: f64,
    /// Template of the simple sequence prior: line, arc-shallow, arc-deep, s-curve.
    #[arg(long, default_value = "line")]
    pub template: String,
    /// Fit gplvm or ss-gplvm with the sparse FITC approximation and M inducing points
    /// (for long demonstrations: cost O(N M²) instead of O(N³)). Default: the full GP, as in
    /// the paper.
    #[arg(long, value_name = "M")]
    pub inducing: Option<usize>,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Model file to write (JSON).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// Run `fit`; returns a one-line summary.
pub fn run(args: &FitArgs) -> Result<String> {
    let method: Method = args.method.parse().map_err(anyhow::Error::msg)?;
    let init: Init = args.init.parse().map_err(anyhow::Error::msg)?;
    let template: TemplateKind = args.template.parse().map_err(anyhow::Error::msg)?;
    let source = args.demos.source(false)?;
    let opts = args.demos.options()?;
    let demos = load_demonstrations(&source, &opts, None)?;
    let spec = FitSpec {
        method,
        init,
        latent_dim: args.latent_dim,
        iterations: args.iters,
        sigma2: args.sigma2,
        template,
        seed: args.seed,
        inducing_points: args.inducing,
        ..FitSpec::default()
    };
    let (n_seq, n_points, dim) = (demos.seqs.n_seq(), demos.seqs.n_points(), demos.seqs.dim());
    let model = match LatentDmpModel::fit_demonstrations(demos, &spec, command_line()) {
        Err(e @ PipelineError::UnequalLengths { .. }) => bail!(e),
        other => other.context("fit failed")?,
    };
    let json = model.to_json()?;
    fsio::write_atomic(&args.out, json.as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let p = &model.provenance;
    Ok(format!(
        "fitted {}{} (q = {}) to {} demonstrations, {} poses × {} channels{}{}; wrote {}",
        method,
        match args.inducing {
            Some(m) => format!(" (sparse, {m} inducing points)"),
            None => String::new(),
        },
        model.latent_dim(),
        n_seq,
        n_points,
        dim,
        if p.stop_reason.is_empty() {
            String::new()
        } else {
            format!("; optimiser: {}", p.stop_reason)
        },
        if p.collapsed {
            "; WARNING: the latent space collapsed (signal ≪ noise)"
        } else {
            ""
        },
        args.out.display()
    ))
}
