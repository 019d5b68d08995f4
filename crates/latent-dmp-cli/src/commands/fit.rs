//! `latent-dmp fit`: fit a latent DMP model to demonstrations and save it as JSON.

use super::{DemoArgs, command_line};
use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use latent_dmp::optim::Iteration;
use latent_dmp::pipeline::{FitOptions, FitPlan, LatentDmpModel, PipelineError};
use latent_dmp_cli::fsio;
use std::io::IsTerminal;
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
    #[arg(
        long = "iterations",
        visible_alias = "iters",
        value_name = "N",
        default_value_t = 500
    )]
    pub iters: usize,
    /// σ² of the simple sequence prior.
    #[arg(long, default_value_t = 1e-3)]
    pub sigma2: f64,
    /// Template of the simple sequence prior: line, arc-shallow, arc-deep, s-curve.
    #[arg(long, default_value = "line")]
    pub template: String,
    /// Sequence prior of the SS-GPLVM: translation (the paper's: each sequence a freely
    /// translated template) or task-aligned (the translations on a line in the
    /// demonstrations' task values, given or measured).
    #[arg(long, default_value = "translation")]
    pub sequence_prior: String,
    /// Fit gplvm or ss-gplvm with the sparse FITC approximation and M inducing points
    /// (for long demonstrations: cost O(N M²) instead of O(N³)). Default: the full GP, as in
    /// the paper.
    #[arg(long, value_name = "M")]
    pub inducing: Option<usize>,
    /// Derivative estimator of the DMP's learning: gradient2 (NumPy's gradient twice, the
    /// default), central, spline, fdP (P-point finite differences, e.g. fd7) or sgW-O
    /// (Savitzky–Golay, window W, degree O).
    #[arg(long, value_name = "NAME")]
    pub derivatives: Option<String>,
    /// Basis functions of the DMP's forcing term (default 20).
    #[arg(long, value_name = "N")]
    pub basis: Option<usize>,
    /// Transformation system of the DMP: table-i (the paper's Table I, the default) or
    /// hoffmann (Hoffmann et al. 2009: the forcing term not scaled by the start–goal gap,
    /// invariant under affine maps of the latent space). Recorded in the model file.
    #[arg(long, value_name = "NAME", default_value = "table-i")]
    pub formulation: String,
    /// Register the demonstrations in time before the fit: none (the paper's), extension
    /// (full extension of the punching hand at the mean time) or peak-speed (peak joint
    /// speed at the mean time, any joint trajectories).
    #[arg(long, value_name = "LANDMARK", default_value = "none")]
    pub register: String,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Model file to write (JSON).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// No progress bar (it is drawn on stderr only when stderr is a terminal).
    #[arg(long)]
    pub quiet: bool,
}

/// Progress of the optimiser on stderr: iterations, objective, ETA.
fn progress_bar(args: &FitArgs, iterations: usize) -> ProgressBar {
    if args.quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(iterations as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "fit [{bar:30}] {pos}/{len} iterations, objective {msg} (ETA {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}

/// Run `fit`; returns a one-line summary.
pub fn run(args: &FitArgs) -> Result<String> {
    let FitPlan {
        spec,
        dmp,
        registration,
    } = FitOptions {
        method: &args.method,
        init: &args.init,
        latent_dim: args.latent_dim,
        max_iterations: args.iters,
        sigma2: args.sigma2,
        template: &args.template,
        sequence_prior: &args.sequence_prior,
        inducing: args.inducing,
        derivatives: args.derivatives.as_deref(),
        basis: args.basis,
        formulation: &args.formulation,
        register: &args.register,
        seed: args.seed,
    }
    .resolve()?;
    let method = spec.method;
    let demos = args
        .demos
        .load(false, None)?
        .registered(registration)
        .context("fit failed")?;
    let n = demos.seqs.n_points();
    if spec.suggests_sparse(n) && !args.quiet {
        eprintln!(
            "note: a full GP of {n} poses costs O(N³) per iteration; --inducing 200 (the sparse \
             approximation) is much faster"
        );
    }
    let (n_seq, n_points, dim) = (demos.seqs.n_seq(), demos.seqs.n_points(), demos.seqs.dim());
    let bar = progress_bar(args, args.iters);
    let mut observer = |it: &Iteration| {
        bar.set_position(it.iteration as u64);
        bar.set_message(format!("{:.6e}", it.objective));
    };
    let fitted =
        LatentDmpModel::fit_demonstrations(demos, &spec, &dmp, command_line(), Some(&mut observer));
    bar.finish_and_clear();
    let model = match fitted {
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
        match &p.fit.stop {
            Some(stop) => format!("; optimiser: {}", stop.name()),
            None => String::new(),
        },
        if p.fit.collapsed {
            "; WARNING: the latent space collapsed (signal ≪ noise)"
        } else {
            ""
        },
        args.out.display()
    ))
}
