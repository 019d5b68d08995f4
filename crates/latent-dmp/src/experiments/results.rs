//! The machine-readable results of `latent-dmp reproduce` (`results.json`).
//!
//! Every number of the report is in [`ReproduceResults`]; the report (Markdown, HTML, SVG/PNG
//! figures) is rendered from this structure alone, so any figure can be re-plotted from
//! `results.json`. Method names are those of [`crate::latent::Method`] plus `joint` (DMP in
//! joint space, no dimensionality reduction); init names are those of [`crate::init::Init`]
//! plus `none` for methods that take no initialisation (`joint`, `pca`, `gtm`).
//!
//! Error measures (see [`crate::eval`]): nMSE of a trajectory against its target, per data
//! dimension $d$: $e_d = \frac{1}{T}\sum_t (\hat y_{td} - y_{td})^2 / \operatorname{Var}_d$,
//! with $\operatorname{Var}_d$ the variance of dimension $d$ over all training samples;
//! constant dimensions are excluded. Means, standard deviations and medians are taken over
//! all per-dimension values (and all ordered pairs of punches for modulation errors).

use crate::data::FrameWindow;
use crate::pipeline::baselines::{Baselines, RealismRange, Score};
use serde::{Deserialize, Serialize};

/// Version of the `results.json` schema.
pub const RESULTS_FORMAT_VERSION: u32 = 1;

/// The init name of a row whose method takes no initialisation (`joint`, `pca`, `gtm`).
pub const NO_INIT: &str = "none";

/// The initialisation of a result row: one of the paper's six, or none for a method that
/// takes none (`joint`, `pca`, `gtm`). Written in `results.json` as the initialisation's
/// name or [`NO_INIT`].
///
/// # Example
/// ```
/// use latent_dmp::experiments::results::RowInit;
/// use latent_dmp::init::Init;
/// use latent_dmp::latent::Method;
/// assert_eq!(RowInit::of(Method::Pca, Init::Lines), RowInit::None);
/// assert_eq!(RowInit::of(Method::SsGplvm, Init::Lines).name(), "lines");
/// assert_eq!("none".parse::<RowInit>().unwrap(), RowInit::None);
/// assert_eq!(serde_json::to_string(&RowInit::Init(Init::Le)).unwrap(), "\"le\"");
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RowInit {
    /// The method takes no initialisation.
    #[default]
    None,
    /// One of the paper's initialisations.
    Init(crate::init::Init),
}

impl RowInit {
    /// `init` where `method` takes one, else [`RowInit::None`].
    pub fn of(method: crate::latent::Method, init: crate::init::Init) -> Self {
        if method.uses_init() {
            Self::Init(init)
        } else {
            Self::None
        }
    }

    /// The name in files: the initialisation's, or [`NO_INIT`].
    pub fn name(self) -> &'static str {
        match self {
            Self::None => NO_INIT,
            Self::Init(i) => i.name(),
        }
    }
}

impl From<crate::init::Init> for RowInit {
    fn from(i: crate::init::Init) -> Self {
        Self::Init(i)
    }
}

impl std::fmt::Display for RowInit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for RowInit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == NO_INIT {
            Ok(Self::None)
        } else {
            s.parse()
                .map(Self::Init)
                .map_err(|e| format!("{e} or {NO_INIT}"))
        }
    }
}

impl Serialize for RowInit {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for RowInit {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// A 2-D point `[x, y]`.
pub type P2 = [f64; 2];
/// A 3-D point `[x, y, z]`.
pub type P3 = [f64; 3];

/// Everything `reproduce` computes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReproduceResults {
    /// Schema version ([`RESULTS_FORMAT_VERSION`]).
    pub format_version: u32,
    /// What was run.
    pub config: RunConfig,
    /// How long it took.
    pub timing: Timing,
    /// Fig. 6: success ratio of interpolated arm movements per method, init and width.
    pub fig6: Vec<Fig6Entry>,
    /// Fig. 6, last column: one-sided paired t-test p-values against joint space.
    pub fig6_pvalues: Vec<Fig6PValue>,
    /// Fig. 6 under scaled success margins (sensitivity of the ratios to the margins).
    pub fig6_margins: Vec<Fig6MarginEntry>,
    /// The floor of Fig. 6: fraction of the *demonstrated* movements that the DMP learned on
    /// the first demonstration reproduces within the margins when modulated to their own
    /// latent start and goal (no interpolation involved).
    #[serde(default)]
    pub fig6_floor: Vec<Fig6Entry>,
    /// Table II: reconstruction and modulation errors on the punches.
    pub table2: Vec<Table2Row>,
    /// Fig. 9(a): SS-GPLVM modulation error against the prior's σ² per template.
    pub fig9a: Vec<Fig9aEntry>,
    /// Fig. 9(b): interpolated punches between the high and the very low punch.
    pub fig9b: Fig9b,
    /// Fig. 2: arm trajectories generated in joint space vs in the SS-GPLVM latent space.
    pub fig2: Fig2,
    /// Fig. 5: the arm data set in task space (demonstrations vs movements to interpolate).
    pub fig5: Fig5,
    /// Fig. 7: the six initialisations of the punch data.
    pub fig7: Vec<LatentScatter>,
    /// Fig. 8: latent spaces of the best standard GPLVM and of the SS-GPLVM.
    pub fig8: Vec<LatentMap>,
    /// The paper's qualitative findings, checked on this run.
    pub findings: Vec<Finding>,
    /// DMP learning parameters against the modulation error of every fitted punch model
    /// ([`super::dmp_sensitivity`]).
    #[serde(default)]
    pub dmp_sensitivity: Vec<DmpSensitivityRow>,
    /// Beyond the paper: generated movements against real ones (leave-one-out over the
    /// straight left jabs and right crosses of 13_17; empty in results written before it).
    #[serde(default)]
    pub ground_truth: GroundTruth,
    /// Beyond the paper: Table II's errors of the GPLVM family against the optimiser's
    /// iteration limit (250 … 5000) and at netlab's tolerance stop
    /// ([`super::convergence`]): `limits`, `tolerance` (the rule in words),
    /// `tolerance_cap`, `table2_iterations` (Table II's own limit, whose rows equal Table
    /// II's), `rows` (per cell and stop: `limit` or `null` for the tolerance stop,
    /// `iterations` run, `row` a [`Table2Row`]), `means` (per method and `all`, per stop:
    /// means over cells of the per-cell means and medians, iterations, cells converged),
    /// `n_fits` and `seconds`. Empty in results written before it.
    #[serde(default)]
    pub convergence: Convergence,
    /// Beyond the paper: learning by trial, PI-BB in the SS-GPLVM latent space, a PCA latent
    /// space and joint space ([`super::policy_improvement::PolicyImprovement`]). Empty in
    /// results written before it.
    #[serde(default)]
    pub policy_improvement: super::policy_improvement::PolicyImprovement,
    /// Beyond the paper: obstacle avoidance through the latent map on the Fig. 6 arm
    /// ([`super::coupling`]): per method the success over the avoidable scenes, clearance,
    /// path length, joint speed, constraint violations, and a few scenes' paths.
    #[serde(default)]
    pub coupling: CouplingArmResult,
}

/// One (DMP parameter set, fitted punch model) cell of the DMP sensitivity study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DmpSensitivityRow {
    /// Derivative estimator ([`Derivatives::name`](crate::dmp::Derivatives::name)).
    pub derivatives: String,
    /// Number of basis functions.
    pub n_basis: usize,
    /// Overlap of neighbouring basis functions.
    pub width_overlap: f64,
    /// RK4 steps per output interval.
    pub substeps: usize,
    /// Relative degenerate-dimension threshold.
    pub degenerate_rel: f64,
    /// Latent method.
    pub method: crate::latent::Method,
    /// Initialisation (`none` where the method takes none).
    pub init: RowInit,
    /// Latent dimension (PCA appears with 2 and 10).
    pub latent_dim: usize,
    /// Mean $e_m^{JS}$ over data dimensions and ordered pairs.
    pub e_m_js_mean: f64,
    /// Median $e_m^{JS}$.
    pub e_m_js_median: f64,
    /// Reproduction nMSE in latent space (each sequence's DMP to its own endpoints).
    pub reproduction_nmse: f64,
    /// Held-out joint-space nMSE of the ground-truth benchmark, where it was run.
    pub held_out_js: Option<f64>,
}

/// Configuration of a `reproduce` run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// Reduced-size run.
    pub quick: bool,
    /// Seed of every random choice.
    pub seed: u64,
    /// Optimiser iterations for iterative methods.
    pub iterations: usize,
    /// Methods run (names).
    pub methods: Vec<String>,
    /// Initialisations run (names).
    pub inits: Vec<String>,
    /// Interpolation widths of the arm experiment.
    pub widths: Vec<usize>,
    /// Offsets used per width (how many of the w + 1 possible selections).
    pub max_offsets: usize,
    /// Samples per arm movement.
    pub arm_samples: usize,
    /// Frames per punch after resampling.
    pub punch_frames: usize,
    /// Latent dimension of the latent models.
    pub latent_dim: usize,
    /// σ² of the simple sequence prior.
    pub sigma2: f64,
    /// Success margins of the arm experiment, in words.
    pub margins: String,
    /// Free-form notes on choices made (documented deviations).
    pub notes: Vec<String>,
    /// DMP parameters of every experiment (results written before this field existed read
    /// as [`DmpParams::default`](crate::dmp::DmpParams)).
    #[serde(default)]
    pub dmp: crate::dmp::DmpParams,
}

/// Wall-clock timing of the run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Whole run, seconds.
    pub total_seconds: f64,
    /// Arm experiment, seconds.
    pub arm_seconds: f64,
    /// Punch experiments (Table II, Figs. 7–9), seconds.
    pub punch_seconds: f64,
    /// Number of latent-model fits.
    pub n_fits: usize,
    /// Mean seconds per fit, per method.
    pub mean_fit_seconds: Vec<(String, f64)>,
    /// Estimated wall time of the run's GPLVM-family fits with GPy (on the same threads):
    /// their time here times the measured per-fit ratio, GPy's time per 500-iteration fit
    /// of 99 points (`gpy_seconds_per_fit`) over this run's mean plain-GPLVM punch fit (99
    /// points).
    pub gpy_estimate_seconds: f64,
    /// GPy's seconds per 500-iteration fit of the 99 × 57 anchor problem used for the
    /// estimate (the benchmark's recorded 6.3 s unless measured and given; also the value
    /// read from results written before the field existed).
    #[serde(default = "default_gpy_seconds_per_fit")]
    pub gpy_seconds_per_fit: f64,
    /// Threads used by the parallel fits.
    pub threads: usize,
}

/// GPy's seconds per fit read from results written before `gpy_seconds_per_fit` existed:
/// the anchors' record then (the `reproduce` command's default).
fn default_gpy_seconds_per_fit() -> f64 {
    6.3
}

/// One cell of Fig. 6.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig6Entry {
    /// Method name.
    pub method: crate::latent::Method,
    /// Init name.
    pub init: RowInit,
    /// Interpolation width (number of skipped movements between two demonstrations).
    pub width: usize,
    /// Fraction of interpolated movements scored successful.
    pub success_ratio: f64,
    /// Number of interpolated movements scored.
    pub n_trials: usize,
}

/// One p-value of Fig. 6's last column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig6PValue {
    /// Method name.
    pub method: crate::latent::Method,
    /// Init name.
    pub init: RowInit,
    /// p-value of H0 "mean ratio ≤ joint space's" (one-sided paired t-test over widths).
    pub p_value: f64,
}

/// Fig. 6 cell under a scaled margin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig6MarginEntry {
    /// Factor applied to every success margin.
    pub margin_scale: f64,
    /// Method name.
    pub method: crate::latent::Method,
    /// Init name.
    pub init: RowInit,
    /// Interpolation width.
    pub width: usize,
    /// Success ratio under the scaled margins.
    pub success_ratio: f64,
}

/// One row of Table II.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table2Row {
    /// Method name.
    pub method: crate::latent::Method,
    /// Init name.
    pub init: RowInit,
    /// Latent dimension.
    pub latent_dim: usize,
    /// Reconstruction error e_r: mean nMSE.
    pub e_r_mean: f64,
    /// e_r: standard deviation.
    pub e_r_std: f64,
    /// e_r: median.
    pub e_r_median: f64,
    /// Latent-space modulation error e_m^LS: mean nMSE.
    pub e_m_ls_mean: f64,
    /// e_m^LS: standard deviation.
    pub e_m_ls_std: f64,
    /// e_m^LS: median.
    pub e_m_ls_median: f64,
    /// Joint-space modulation error e_m^JS: mean nMSE.
    pub e_m_js_mean: f64,
    /// e_m^JS: standard deviation.
    pub e_m_js_std: f64,
    /// e_m^JS: median.
    pub e_m_js_median: f64,
    /// Whether the fit collapsed (signal explained as noise).
    pub collapsed: bool,
    /// Optimiser stop reason (empty for non-iterative methods).
    pub stop_reason: String,
    /// Final objective of the fit (NaN-free; 0 for non-iterative methods).
    pub objective: f64,
    /// The paper's e_m^JS mean for this cell, where it reports one.
    pub paper_e_m_js_mean: Option<f64>,
}

impl Table2Row {
    /// A row of `method` and `init` with every error 0, no stop reason and no paper value
    /// (to be filled in).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::experiments::results::{RowInit, Table2Row};
    /// use latent_dmp::latent::Method;
    /// let row = Table2Row { e_m_js_mean: 0.02, ..Table2Row::empty(Method::Pca, RowInit::None) };
    /// assert_eq!((row.method.name(), row.init.name()), ("pca", "none"));
    /// ```
    pub fn empty(method: crate::latent::Method, init: RowInit) -> Self {
        Self {
            method,
            init,
            latent_dim: 0,
            e_r_mean: 0.0,
            e_r_std: 0.0,
            e_r_median: 0.0,
            e_m_ls_mean: 0.0,
            e_m_ls_std: 0.0,
            e_m_ls_median: 0.0,
            e_m_js_mean: 0.0,
            e_m_js_std: 0.0,
            e_m_js_median: 0.0,
            collapsed: false,
            stop_reason: String::new(),
            objective: 0.0,
            paper_e_m_js_mean: None,
        }
    }
}

/// One point of Fig. 9(a).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig9aEntry {
    /// Template name.
    pub template: String,
    /// σ² of the prior.
    pub sigma2: f64,
    /// Mean e_m^JS.
    pub e_m_js_mean: f64,
    /// Median e_m^JS.
    pub e_m_js_median: f64,
}

/// Fig. 9(a) templates and Fig. 9(b) interpolations.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Fig9b {
    /// Interpolated punches.
    pub interpolants: Vec<Interpolant>,
    /// The demonstrated punches (hand trajectories from the data).
    pub originals: Vec<HandTrajectory>,
    /// DMP learned on the high punch, and modulated to the very low one (hand trajectories).
    pub dmp_learned: Vec<P3>,
    /// DMP modulated to the very low punch.
    pub dmp_modulated: Vec<P3>,
    /// The templates of Fig. 9(a), as latent curves.
    pub templates: Vec<(String, Vec<P2>)>,
}

/// One interpolated punch of Fig. 9(b).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Interpolant {
    /// Interpolation parameter λ (0 = high punch, 1 = very low punch).
    pub lambda: f64,
    /// Peak height of the punch hand relative to the shoulder, metres.
    pub peak_hand_height: f64,
    /// Hand trajectory relative to the shoulder (metres), one point per frame.
    pub hand: Vec<P3>,
}

/// A demonstrated punch's hand trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandTrajectory {
    /// Punch label (high, low, very low).
    pub label: String,
    /// Peak height of the punch hand relative to the shoulder, metres.
    pub peak_hand_height: f64,
    /// Hand trajectory relative to the shoulder (metres).
    pub hand: Vec<P3>,
}

/// Fig. 2: task-space (horizontal position, height) trajectories of interpolated arm
/// movements.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Fig2 {
    /// Interpolation width used.
    pub width: usize,
    /// Ground truth of the interpolated movements.
    pub ground_truth: Vec<Vec<P2>>,
    /// Generated by a DMP modulated in joint space.
    pub joint: Vec<Vec<P2>>,
    /// Generated by a DMP modulated in the SS-GPLVM latent space.
    pub ss_gplvm: Vec<Vec<P2>>,
    /// Joint angles (per movement, per sample, 7 values) of the ground truth, joint-space DMP
    /// and SS-GPLVM DMP, for the joint-angle panels.
    pub joint_angles: Vec<(String, Vec<Vec<Vec<f64>>>)>,
}

/// Fig. 5: the arm data set in task space.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Fig5 {
    /// Interpolation width shown.
    pub width: usize,
    /// Demonstrated movements.
    pub demos: Vec<Vec<P2>>,
    /// Movements to be interpolated.
    pub targets: Vec<Vec<P2>>,
}

/// Latent points coloured by sequence (Fig. 7).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LatentScatter {
    /// Init name.
    pub init: RowInit,
    /// Latent points (first two dimensions).
    pub points: Vec<P2>,
    /// Sequence index of each point.
    pub sequence: Vec<usize>,
    /// Sequence labels.
    pub labels: Vec<String>,
}

/// A latent space with DMP trajectories and the GP predictive variance (Fig. 8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatentMap {
    /// Method name.
    pub method: crate::latent::Method,
    /// Init name.
    pub init: RowInit,
    /// e_m^JS of this model (why it was chosen).
    pub e_m_js_mean: f64,
    /// Latent points and their sequences.
    pub scatter: LatentScatter,
    /// DMP trajectory learned on the first sequence.
    pub learned: Vec<P2>,
    /// DMP trajectories modulated to the other sequences.
    pub modulated: Vec<Vec<P2>>,
    /// Background shading.
    pub grid: VarianceGrid,
}

/// Log predictive variance on a regular grid, row-major in y then x.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct VarianceGrid {
    /// Smallest x.
    pub x_min: f64,
    /// Largest x.
    pub x_max: f64,
    /// Smallest y.
    pub y_min: f64,
    /// Largest y.
    pub y_max: f64,
    /// Grid points along x.
    pub nx: usize,
    /// Grid points along y.
    pub ny: usize,
    /// `ny × nx` values of log σ²(x*), index `iy * nx + ix`.
    pub log_variance: Vec<f64>,
}

/// A qualitative claim of the paper, checked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// The claim, as the paper makes it.
    pub claim: String,
    /// Whether it holds on this run.
    pub holds: bool,
    /// The numbers behind the verdict.
    pub detail: String,
}

// The ground-truth benchmark's results ([`super::ground_truth`]).

/// A way of serving the task request, scored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variant {
    /// `dmp-<source>/<mode>`: the latent sequence the DMP is learned on
    /// ([`DmpSource`](crate::pipeline::DmpSource): `first`, `median-task`, `mean-latent`) and the task mode
    /// ([`TaskMode`](crate::pipeline::TaskMode): `interpolated`, `calibrated`), with `/line` appended for the task map
    /// [`TaskMap::TranslationLine`](crate::pipeline::TaskMap::TranslationLine) (mean latent trajectory plus a translation linear in
    /// the task value).
    pub name: String,
    /// Its scores.
    pub score: Score,
}

/// One held-out movement under one method × initialisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroundTruthRow {
    /// Set name.
    pub set: String,
    /// Method name.
    pub method: String,
    /// Init name.
    pub init: String,
    /// Label of the held-out movement.
    pub held_out: String,
    /// Its measured task value (peak wrist height above the shoulder, m).
    pub task_value: f64,
    /// Whether the task value lies outside the training movements' range.
    pub extrapolated: bool,
    /// Task error of the model's task-conditioned movement, cm.
    pub task_peak_error_cm: f64,
    /// nMSE of the model's task-conditioned movement.
    pub e_task_js: f64,
    /// Wrist-path RMS of the model's task-conditioned movement, cm.
    pub task_hand_rmse_cm: f64,
    /// Realism of the model's task-conditioned movement.
    pub realism: f64,
    /// All scores of the model's task-conditioned movement (the library's defaults,
    /// [`DmpSource::DEFAULT`](crate::pipeline::DmpSource::DEFAULT) and [`TaskMode::DEFAULT`](crate::pipeline::TaskMode::DEFAULT)).
    pub task: Score,
    /// Every way of serving the request, from the same fit.
    pub variants: Vec<Variant>,
    /// Scores of the baselines and references (one key each: `nearest_task_copy`, `blend`,
    /// `calibrated_blend`, `registered_blend`, `joint_dmp`, `mean_demo`, `best_demo`).
    #[serde(flatten)]
    pub baselines: Baselines<Score>,
    /// Reference: the mean over every real training movement of its scores against the
    /// held-out one ([`RealReference::real_mean`](crate::pipeline::baselines::RealReference::real_mean)): what a realistic movement scores
    /// (zero in files written before it existed).
    #[serde(default)]
    pub real_mean: Score,
    /// Spread of the training movements about their mean, in this fold's nMSE
    /// ([`RealReference::spread_js`](crate::pipeline::baselines::RealReference::spread_js)): `real_mean.js = mean_demo.js + spread_js`.
    #[serde(default)]
    pub spread_js: f64,
    /// Reference: best modulation of the model (oracle), when computed.
    pub best_modulation: Option<Score>,
    /// Fit time, seconds.
    pub fit_seconds: f64,
}

/// Means over the held-out movements of one set, method and initialisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroundTruthMean {
    /// Set name.
    pub set: String,
    /// Method name.
    pub method: String,
    /// Init name.
    pub init: String,
    /// Held-out movements.
    pub n: usize,
    /// The model's task-conditioned movement.
    pub task: Score,
    /// Every way of serving the request (means, as in [`GroundTruthRow::variants`]).
    pub variants: Vec<Variant>,
    /// Baselines and references, as in [`GroundTruthRow`].
    #[serde(flatten)]
    pub baselines: Baselines<Score>,
    /// Mean of [`GroundTruthRow::real_mean`] over the held-out movements.
    #[serde(default)]
    pub real_mean: Score,
    /// Mean of [`GroundTruthRow::spread_js`] over the held-out movements: the spread term
    /// of the set (`real_mean.js = mean_demo.js + spread_js` holds for the means too).
    #[serde(default)]
    pub spread_js: f64,
    /// Best modulation (oracle), when computed for every held-out movement.
    pub best_modulation: Option<Score>,
}

/// One real movement of a set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RealMovement {
    /// Set name.
    pub set: String,
    /// Label.
    pub label: String,
    /// AMC frame of full extension.
    pub peak_frame: usize,
    /// Window (AMC frames).
    pub window: Option<FrameWindow>,
    /// Task value (m).
    pub task_value: f64,
    /// Wrist path length, cm.
    pub path_length_cm: f64,
    /// Peak wrist speed in normalised time, cm per movement duration.
    pub peak_speed: f64,
}

/// Hand-space paths of one held-out movement (the report's figure).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GroundTruthFigure {
    /// Set name.
    pub set: String,
    /// Method and init of the generated movement.
    pub method: String,
    /// Init name.
    pub init: String,
    /// The held-out movement.
    pub held_out: String,
    /// Its task value (m).
    pub task_value: f64,
    /// `(name, wrist points relative to the shoulder, m)`: `real`, `generated` and the
    /// baselines.
    pub paths: Vec<(String, Vec<P3>)>,
}

/// Leave-one-out mean of the registered blend at one relative bandwidth
/// ([`GroundTruth::registered_blend_sensitivity`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandwidthScore {
    /// Set name.
    pub set: String,
    /// Relative bandwidth κ (kernel width in standard deviations of the training task values).
    pub kappa: f64,
    /// Mean scores over the held-out movements.
    pub score: Score,
}

/// The realism of a set's real movements against one another
/// ([`GroundTruth::real_realism`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetRealism {
    /// Set name.
    pub set: String,
    /// Range and means ([`realism_among`](crate::pipeline::baselines::realism_among)).
    #[serde(flatten)]
    pub range: RealismRange,
}

/// The benchmark's results (`results.json` key `ground_truth`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GroundTruth {
    /// The real movements of every set.
    pub movements: Vec<RealMovement>,
    /// Every held-out movement × method × init.
    pub rows: Vec<GroundTruthRow>,
    /// Means per set × method × init.
    pub means: Vec<GroundTruthMean>,
    /// Hand-space paths for the figure, one per set.
    pub figures: Vec<GroundTruthFigure>,
    /// The registered blend's leave-one-out means for every relative bandwidth of
    /// [`BANDWIDTH_GRID`](super::ground_truth::BANDWIDTH_GRID), per set: the table
    /// [`REGISTERED_BLEND_BANDWIDTH`](crate::pipeline::baselines::REGISTERED_BLEND_BANDWIDTH)
    /// is chosen on.
    #[serde(default)]
    pub registered_blend_sensitivity: Vec<BandwidthScore>,
    /// Per set, the realism of every real movement judged against every other: the range
    /// of real movements' own values that goal (iii) sets the generated movements against.
    #[serde(default)]
    pub real_realism: Vec<SetRealism>,
    /// Optimiser iterations of the fits.
    pub iterations: usize,
    /// Fits run.
    pub n_fits: usize,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// The convergence study's results ([`super::convergence`]; `results.json` key `convergence`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Convergence {
    /// Iteration limits, increasing.
    pub limits: Vec<usize>,
    /// The tolerance stop, in words.
    pub tolerance: String,
    /// Iteration cap of the tolerance stop.
    pub tolerance_cap: usize,
    /// Table II's iteration limit in this run (its rows equal the study's at that limit).
    pub table2_iterations: usize,
    /// One row per cell and stop, cells in the order method × init, stops in the order of
    /// `limits` then the tolerance stop.
    pub rows: Vec<ConvergenceRow>,
    /// Means over cells per method and over all cells (`method = "all"`), per stop.
    pub means: Vec<ConvergenceMean>,
    /// SCG runs (one per cell).
    pub n_fits: usize,
    /// Wall time of the study, seconds.
    pub seconds: f64,
}

/// Table II's errors of one cell at one stop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceRow {
    /// The iteration limit, or `None` for the tolerance stop.
    pub limit: Option<usize>,
    /// Iterations the fit ran (below the limit if the tolerances stopped it first).
    pub iterations: usize,
    /// Table II's row of the fit stopped there (method, init, errors, stop reason, objective).
    pub row: Table2Row,
}

/// Means over cells of Table II's per-cell means and medians at one stop.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceMean {
    /// Method name, or `all` for every cell of the study.
    pub method: String,
    /// The iteration limit, or `None` for the tolerance stop.
    pub limit: Option<usize>,
    /// Cells averaged.
    pub n_cells: usize,
    /// Mean iterations run.
    pub iterations: f64,
    /// Cells whose fit met the tolerances by then (stop reason `Converged`).
    pub n_converged: usize,
    /// Mean over cells of $e_r$ means.
    pub e_r_mean: f64,
    /// Mean over cells of $e_r$ medians.
    pub e_r_median: f64,
    /// Mean over cells of $e_m^{LS}$ means.
    pub e_m_ls_mean: f64,
    /// Mean over cells of $e_m^{LS}$ medians.
    pub e_m_ls_median: f64,
    /// Mean over cells of $e_m^{JS}$ means.
    pub e_m_js_mean: f64,
    /// Mean over cells of $e_m^{JS}$ medians.
    pub e_m_js_median: f64,
}

// The obstacle-avoidance benchmark's results ([`super::coupling`]).

/// A scene metric that has no value (the movement could not be generated, or the swivel
/// is undefined) is $\pm\infty$ in memory and `null` in JSON, which holds no infinities;
/// these read `null` back as $+\infty$ (errors, ratios, speeds) or $-\infty$ (clearance).
fn null_as_infinity<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// See [`null_as_infinity`].
fn null_as_neg_infinity<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NEG_INFINITY))
}

/// A drawn scene: its label, the uncoupled and the coupled task-point paths (m).
pub type ScenePaths = (String, Vec<[f64; 3]>, Vec<[f64; 3]>);

/// One scene of one method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplingSceneRow {
    /// Method name.
    pub method: String,
    /// Scene index.
    pub scene: usize,
    /// Demonstration pair and λ of the request.
    pub pair: usize,
    /// λ.
    pub lambda: f64,
    /// Phase of the obstacle on the unperturbed path.
    pub phase: f64,
    /// Sphere radius (m).
    pub radius: f64,
    /// Smallest clearance of the unperturbed movement (m, < 0: it collides).
    pub uncoupled_clearance: f64,
    /// Smallest clearance of the coupled movement (m; `None`, JSON `null`, where it could
    /// not be generated, as for the other measures of the coupled movement).
    pub min_clearance: Option<f64>,
    /// Flange distance at $1.5\,T$ to the unperturbed movement's at $1.5\,T$ (m).
    pub goal_error: Option<f64>,
    /// Largest swivel deviation (degrees; `inf` in memory and `null` in JSON where the
    /// swivel is undefined at a sample).
    pub max_swivel_error_deg: Option<f64>,
    /// Largest tool-orientation error (degrees).
    pub max_orientation_error_deg: Option<f64>,
    /// Coupled / unperturbed flange path length over $[0, 1.5\,T]$.
    pub path_length_ratio: Option<f64>,
    /// Peak joint speed (rad/s).
    pub peak_joint_velocity: Option<f64>,
    /// The largest over the joints of the peak joint acceleration (second differences of
    /// the samples) over the joint's demonstrated peak
    /// ([`crate::pipeline::stepper::demonstrated_accelerations`]); the speed envelope does
    /// not bound it.
    #[serde(default)]
    pub acceleration_ratio: Option<f64>,
    /// The sphere contains the start or the unperturbed end (the scene cannot be solved
    /// by any movement to that goal; excluded from the rates).
    pub unavoidable: bool,
    /// Why the coupled movement could not be generated (empty when it was).
    pub error: String,
    /// All criteria met.
    pub success: bool,
}

/// Means of one method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplingMethodSummary {
    /// Method name.
    pub method: String,
    /// Scenes counted (sphere around neither the start nor the end).
    pub avoidable_scenes: usize,
    /// Fraction of the avoidable scenes with success.
    pub success_rate: f64,
    /// Fraction without contact.
    pub clear_rate: f64,
    /// Fraction reaching the goal within the tolerance.
    pub goal_rate: f64,
    /// Fraction within the swivel and orientation margins throughout.
    pub constraint_rate: f64,
    /// Avoidable scenes failing by contact, goal, constraints, error (the first failed
    /// criterion of each).
    pub failures: [usize; 4],
    /// Mean of the per-scene minimum clearance (m).
    pub mean_min_clearance: f64,
    /// Smallest minimum clearance (m).
    pub worst_min_clearance: f64,
    /// Mean path-length ratio.
    pub mean_path_length_ratio: f64,
    /// Mean over the scenes of the peak joint speed / the demonstrations' peak.
    pub mean_peak_velocity_ratio: f64,
    /// Largest peak joint speed (rad/s).
    pub max_peak_joint_velocity: f64,
    /// Peak joint speed of the unperturbed movements (rad/s).
    pub uncoupled_peak_joint_velocity: f64,
    /// Mean of the rows' `acceleration_ratio` over the generated movements.
    #[serde(default)]
    pub mean_acceleration_ratio: f64,
    /// Largest `acceleration_ratio`.
    #[serde(default)]
    pub max_acceleration_ratio: f64,
    /// Largest `acceleration_ratio` of the unperturbed movements.
    #[serde(default)]
    pub uncoupled_max_acceleration_ratio: f64,
    /// Scenes whose sphere contains the start or the end.
    pub unavoidable_scenes: usize,
    /// Of those, the mean clearance and goal error reached (what happens there: the
    /// movement is deflected, touches the sphere and ends at its goal inside it).
    pub unavoidable_mean_min_clearance: f64,
    /// Mean goal error over the unavoidable scenes (m).
    pub unavoidable_mean_goal_error: f64,
    /// Mean wall time of one coupled control step (s), the coupling, the DMP and the
    /// mapping (and the IK for the Cartesian baseline).
    pub seconds_per_step: f64,
}

/// The paths of one scene for the figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplingFigureScene {
    /// Scene index.
    pub scene: usize,
    /// Sphere centre (m, base frame).
    pub centre: [f64; 3],
    /// Sphere radius (m).
    pub radius: f64,
    /// Per method: its name, the unperturbed and the coupled flange paths (rows of
    /// $(x, y, z)$, m).
    pub paths: Vec<ScenePaths>,
}

/// The arm obstacle-avoidance benchmark's result ([`super::coupling`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CouplingArmResult {
    /// Avoidance term used.
    pub avoidance: crate::pipeline::coupling::Avoidance,
    /// Influence distance (m).
    pub influence: f64,
    /// Peak joint speed of the demonstrations (rad/s).
    pub demonstrated_peak_joint_velocity: f64,
    /// Factor on the demonstrated speeds of the limited rows (`None`: not limited).
    #[serde(default)]
    pub speed_limit: Option<f64>,
    /// Factor on the demonstrated accelerations of the limited rows, planned over each
    /// movement (`None`: the speed limit is the stepper's online envelope).
    #[serde(default)]
    pub acceleration_limit: Option<f64>,
    /// Per method.
    pub summary: Vec<CouplingMethodSummary>,
    /// Per scene and method.
    pub rows: Vec<CouplingSceneRow>,
    /// A few scenes' paths.
    pub figure: Vec<CouplingFigureScene>,
    /// Wall time of the benchmark (s).
    pub seconds: f64,
    /// The punch scenes ([`super::coupling_punch`]; `None`: not run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub punch: Option<CouplingPunchResult>,
}

/// When the latent goal is re-solved for the height under the coupling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Resolve {
    /// When the coupling first acts (an obstacle comes within reach).
    pub onset: bool,
    /// When every obstacle lies behind the wrist, after the coupling has acted.
    pub after: bool,
}

/// One punch scene of one method ([`super::coupling_punch`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplingPunchRow {
    /// Method name (`ss-gplvm`, `joint`, …).
    pub method: String,
    /// Scene index.
    pub scene: usize,
    /// `obstacle` (one sphere) or `height-change` (one sphere and a new height at
    /// `change_phase`).
    pub kind: String,
    /// Phase of the height change, of $T$ (`None`: no change).
    #[serde(default)]
    pub change_phase: Option<f64>,
    /// Peak wrist height requested at the start (m above the shoulder).
    pub initial_request: f64,
    /// Peak wrist height requested at the end (m; the same as `initial_request` without a
    /// height change).
    pub requested: f64,
    /// Phase of the obstacle on the uncoupled path.
    pub phase: f64,
    /// Sphere radius (m).
    pub radius: f64,
    /// Smallest clearance of the uncoupled movement (m, < 0: it collides; `inf`: not
    /// generated).
    #[serde(deserialize_with = "null_as_infinity")]
    pub uncoupled_clearance: f64,
    /// Smallest wrist clearance of the coupled movement (m).
    #[serde(deserialize_with = "null_as_neg_infinity")]
    pub min_clearance: f64,
    /// |measured − requested| peak wrist height of the coupled movement (m).
    #[serde(deserialize_with = "null_as_infinity")]
    pub task_error: f64,
    /// Largest GP predictive variance along the coupled latent path / the largest along the
    /// uncoupled movements of the family (`None`: the model has no predictive variance).
    pub variance_ratio: Option<f64>,
    /// Peak joint speed / the largest of the family's uncoupled movements.
    #[serde(deserialize_with = "null_as_infinity")]
    pub peak_speed_ratio: f64,
    /// The largest over the channels of the peak acceleration over the channel's
    /// demonstrated peak, as the arm's rows (`None`: not generated).
    #[serde(default)]
    pub acceleration_ratio: Option<f64>,
    /// Latent goals re-solved for the task value while running.
    pub retargets: usize,
    /// The sphere contains the start or the end of the uncoupled movement, or the height
    /// change is refused on the uncoupled movement (excluded from the rates).
    pub unsolvable: bool,
    /// Why the coupled movement could not be generated (empty when it was).
    pub error: String,
    /// All criteria met.
    pub success: bool,
}

/// Means of one method over the solvable punch scenes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CouplingPunchSummary {
    /// Method name.
    pub method: String,
    /// Solvable scenes counted.
    pub scenes: usize,
    /// Of those, the height-change scenes.
    pub height_change_scenes: usize,
    /// Fraction with success.
    pub success_rate: f64,
    /// Success rate over the height-change scenes.
    pub height_change_success_rate: f64,
    /// Fraction without contact.
    pub clear_rate: f64,
    /// Fraction with the task value within the tolerance.
    pub task_rate: f64,
    /// Fraction with the variance ratio within the bound (`None`: no variance).
    pub variance_rate: Option<f64>,
    /// Scenes failing by contact, task, variance, error (the first failed criterion).
    pub failures: [usize; 4],
    /// Mean of the per-scene minimum clearance (m).
    #[serde(deserialize_with = "null_as_infinity")]
    pub mean_min_clearance: f64,
    /// Smallest minimum clearance (m).
    #[serde(deserialize_with = "null_as_infinity")]
    pub worst_min_clearance: f64,
    /// Mean task error (m).
    #[serde(deserialize_with = "null_as_infinity")]
    pub mean_task_error: f64,
    /// Largest task error (m).
    #[serde(deserialize_with = "null_as_infinity")]
    pub max_task_error: f64,
    /// Mean variance ratio.
    pub mean_variance_ratio: Option<f64>,
    /// Largest variance ratio.
    pub max_variance_ratio: Option<f64>,
    /// Mean peak joint speed ratio.
    #[serde(deserialize_with = "null_as_infinity")]
    pub mean_peak_speed_ratio: f64,
    /// Largest peak joint speed ratio.
    #[serde(deserialize_with = "null_as_infinity")]
    pub max_peak_speed_ratio: f64,
    /// Mean of the rows' `acceleration_ratio`.
    #[serde(default)]
    pub mean_acceleration_ratio: f64,
    /// Largest `acceleration_ratio`.
    #[serde(default)]
    pub max_acceleration_ratio: f64,
    /// Scenes left out as unsolvable.
    pub unsolvable_scenes: usize,
    /// The height-change scenes per phase of the change.
    #[serde(default)]
    pub height_changes: Vec<HeightChangeRate>,
}

/// The height changes of one method at one phase ([`super::coupling_punch`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeightChangeRate {
    /// Phase of the change, of $T$.
    pub phase: f64,
    /// Height changes asked (ordered pairs of demonstrated heights).
    pub scenes: usize,
    /// Refused on the uncoupled movement ([`crate::pipeline::Stepper::set_task_goal`]):
    /// no goal brings the rest of the movement within the tolerance.
    pub refused: usize,
    /// Of those refused, the ones whose wrist had already risen above the new height (by
    /// more than the tolerance) before the change: no rest of the movement can meet it.
    pub already_above: usize,
    /// Solvable scenes (not refused, sphere clear of the start and the end).
    pub solvable: usize,
    /// Of those, the ones with success.
    pub successes: usize,
}

/// The punch obstacle scenes ([`super::coupling_punch`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CouplingPunchResult {
    /// Avoidance term used.
    pub avoidance: crate::pipeline::coupling::Avoidance,
    /// Influence distance (m).
    pub influence: f64,
    /// Task tolerance (m).
    pub tolerance: f64,
    /// Bound on the variance ratio.
    pub variance_bound: f64,
    /// When the latent goal is re-solved for the task value under the coupling.
    pub resolve: Resolve,
    /// Factor on the demonstrated speeds of every movement (`None`: not limited).
    #[serde(default)]
    pub speed_limit: Option<f64>,
    /// Factor on the demonstrated accelerations, planned by the stepper on its events
    /// (`None`: the speed limit is the stepper's online envelope).
    #[serde(default)]
    pub acceleration_limit: Option<f64>,
    /// Largest GP predictive variance along the family's uncoupled movements.
    pub family_variance: f64,
    /// GP predictive variance at the latent training points (mean).
    pub training_variance: f64,
    /// Per method (in the order of `summary`), the largest peak joint speed of the
    /// family's uncoupled movements (rad/s).
    pub family_peak_speed: Vec<f64>,
    /// Mean phase, of $T$, at which the latent model's uncoupled movements of the family
    /// reach their peak wrist height (a height change after it cannot change the peak).
    #[serde(default)]
    pub family_peak_phase: f64,
    /// Per method.
    pub summary: Vec<CouplingPunchSummary>,
    /// Per scene and method.
    pub rows: Vec<CouplingPunchRow>,
    /// Wall time (s).
    pub seconds: f64,
}
