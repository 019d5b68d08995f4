//! The `fit`, `generate`, `improve`, `evaluate` and `view` commands, one file each, and the options
//! they share (demonstration inputs, name parsing, output paths).

pub mod coupled;
pub mod evaluate;
pub mod fit;
pub mod generate;
pub mod improve;
pub mod view;

use anyhow::{Context, Result, bail};
use clap::Args;
use latent_dmp::data::FrameWindow;
use latent_dmp::data::punches::Hand;
use latent_dmp::pipeline::{
    DemoSource, Demonstrations, LatentDmpModel, LoadOptions, TaskFunction, TaskValue,
    load_demonstrations, read_task_values,
};
use std::path::{Path, PathBuf};

/// Demonstrations given on the command line (shared by `fit` and `evaluate`).
#[derive(Debug, Clone, Args)]
pub struct DemoArgs {
    /// ASF skeleton of the AMC recording (`evaluate`: default the model's skeleton).
    #[arg(long, value_name = "FILE")]
    pub asf: Option<PathBuf>,
    /// AMC motion capture recording; cut into demonstrations with --segment.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["bvh", "demos"])]
    pub amc: Option<PathBuf>,
    /// BVH recording; cut into demonstrations with --segment (frames numbered from 1).
    #[arg(long, value_name = "FILE", conflicts_with = "demos")]
    pub bvh: Option<PathBuf>,
    /// Joint-trajectory file (CSV with optional header row, or NPY), one demonstration per
    /// file; repeat for several.
    #[arg(long = "demo", value_name = "FILE")]
    pub demos: Vec<PathBuf>,
    /// Frame window START:END (inclusive file frame numbers) of one demonstration; repeat.
    #[arg(long = "segment", value_name = "START:END")]
    pub segments: Vec<String>,
    /// Keep every K-th recorded frame of motion capture.
    #[arg(long, value_name = "K", default_value_t = 2)]
    pub every: usize,
    /// Resample every demonstration to T poses (needed by the ss-gplvm prior when the
    /// demonstrations have different lengths).
    #[arg(long, value_name = "T")]
    pub frames: Option<usize>,
    /// Frames per second of AMC recordings (default 120) or trajectory files (default 60).
    #[arg(long)]
    pub fps: Option<f64>,
    /// Punching hand whose peak height is the task parameter: L or R.
    #[arg(long, default_value = "L")]
    pub hand: String,
    /// Task parameter of one demonstration, in the order the demonstrations are given: a
    /// number, or comma-separated numbers for a vector task; once per demonstration.
    /// Replaces the measured hand height.
    #[arg(
        long = "task",
        visible_alias = "task-values",
        value_name = "V1,V2,…",
        allow_hyphen_values = true,
        conflicts_with_all = ["task_file", "task_function"]
    )]
    pub task: Vec<String>,
    /// Task parameters from a file (CSV with optional header, or NPY): one row per
    /// demonstration, one column per component.
    #[arg(long, value_name = "FILE", conflicts_with = "task_function")]
    pub task_file: Option<PathBuf>,
    /// Task parameter computed from every demonstration by a named function:
    /// peak-wrist-height (punches: the hand's peak height above the shoulder, m; the default
    /// for skeletons with the hand) or lwr-final-flange (KUKA LWR 4+ joint angles: the
    /// flange position x,y,z at the last pose, m).
    #[arg(long, value_name = "NAME")]
    pub task_function: Option<String>,
}

impl DemoArgs {
    /// Whether any demonstration input was given.
    pub fn given(&self) -> bool {
        self.amc.is_some() || self.bvh.is_some() || !self.demos.is_empty()
    }

    /// The demonstration source; `asf_optional` lets `evaluate` use the model's skeleton.
    pub fn source(&self, asf_optional: bool) -> Result<DemoSource> {
        let segments = self
            .segments
            .iter()
            .map(|s| parse_segment(s))
            .collect::<Result<Vec<_>>>()?;
        for p in self
            .asf
            .iter()
            .chain(&self.amc)
            .chain(&self.bvh)
            .chain(&self.demos)
        {
            require_file(p)?;
        }
        if let Some(amc) = &self.amc {
            if self.asf.is_none() && !asf_optional {
                bail!("--amc needs its skeleton: add --asf FILE");
            }
            return Ok(DemoSource::Amc {
                asf: self.asf.clone(),
                amc: amc.clone(),
                segments,
            });
        }
        if self.asf.is_some() {
            bail!("--asf is given without --amc");
        }
        if let Some(bvh) = &self.bvh {
            return Ok(DemoSource::Bvh {
                bvh: bvh.clone(),
                segments,
            });
        }
        if !segments.is_empty() {
            bail!("--segment applies to --amc or --bvh recordings, not to --demo files");
        }
        if self.demos.is_empty() {
            bail!("no demonstrations: give --asf F --amc F --segment S:E, --bvh F, or --demo F");
        }
        Ok(DemoSource::Files(self.demos.clone()))
    }

    /// The task values given with `--task` or `--task-file`, if any.
    pub fn task_values(&self) -> Result<Option<Vec<TaskValue>>> {
        if let Some(f) = &self.task_file {
            require_file(f)?;
            return Ok(Some(read_task_values(f)?));
        }
        if self.task.is_empty() {
            return Ok(None);
        }
        self.task
            .iter()
            .map(|t| {
                let v = parse_numbers(std::slice::from_ref(t), "task value")?;
                Ok(TaskValue::new(v)?)
            })
            .collect::<Result<Vec<_>>>()
            .map(Some)
    }

    /// Load the demonstrations (checked against `like`, the model of `evaluate`) with the
    /// task values given on the command line.
    pub fn load(
        &self,
        asf_optional: bool,
        like: Option<&LatentDmpModel>,
    ) -> Result<Demonstrations> {
        let source = self.source(asf_optional)?;
        let opts = self.options()?;
        let hand = self.hand()?;
        let tasks = self.task_values()?;
        let function: Option<TaskFunction> = self
            .task_function
            .as_deref()
            .map(str::parse::<TaskFunction>)
            .transpose()
            .map_err(anyhow::Error::msg)?
            .map(|f| f.for_hand(hand));
        let mut demos = load_demonstrations(&source, &opts, like)?;
        demos.task_function = demos.task_function.map(|f| f.for_hand(hand));
        if let Some(f) = function {
            demos = demos
                .with_task_function(f)
                .with_context(|| format!("task function {}", f.name()))?;
        }
        if let Some(v) = tasks {
            let (n, k) = (demos.seqs.n_seq(), v.len());
            if n != k {
                bail!(
                    "{k} task value(s) for {n} demonstration(s): give --task once per \
                     demonstration (or one row each in --task-file)"
                );
            }
            demos = demos.with_task_values(v)?;
        }
        Ok(demos)
    }

    /// Loading options.
    pub fn options(&self) -> Result<LoadOptions> {
        self.hand()?;
        Ok(LoadOptions {
            every: self.every,
            frames: self.frames,
            fps: self.fps,
        })
    }

    /// The punching hand of `--hand`: the hand of the peak-wrist-height task function.
    pub fn hand(&self) -> Result<Hand> {
        self.hand.parse().map_err(anyhow::Error::msg)
    }
}

/// `START:END` as a frame window.
pub fn parse_segment(s: &str) -> Result<FrameWindow> {
    s.parse().map_err(anyhow::Error::msg)
}

/// An error naming `p` unless it is an existing file.
pub fn require_file(p: &Path) -> Result<()> {
    if !p.is_file() {
        bail!("{}: no such file", p.display());
    }
    Ok(())
}

/// Comma-separated numbers (also accepted repeated).
pub fn parse_numbers(items: &[String], what: &str) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for item in items {
        for tok in item.split(',').map(str::trim).filter(|t| !t.is_empty()) {
            let v: f64 = tok
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .with_context(|| format!("invalid {what} '{tok}': expected a finite number"))?;
            out.push(v);
        }
    }
    Ok(out)
}

/// The command line, for provenance.
pub fn command_line() -> Vec<String> {
    std::env::args().collect()
}

/// Lower-case extension of a path.
pub fn extension(p: &Path) -> String {
    p.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}
