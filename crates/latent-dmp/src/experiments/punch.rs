//! The motion-capture experiment (paper §IV-B): Table II, Figs. 7, 8 and 9 on three CMU
//! punches (subject 13, trial 17: high, low and very low left jabs).
//!
//! For every method × initialisation a latent model is fitted on the 3 × T poses; a DMP is
//! learned on each punch's latent trajectory in turn and modulated to the other two punches'
//! latent start and end (all ordered pairs); errors as in [`crate::eval`]. The joint-space
//! baseline runs the same DMP code on the poses themselves; PCA is run with 2 and 10 latent
//! dimensions as in the paper's text.

use super::modulation::{self, ModulationErrors, endpoints, lerp};
use super::results::{
    Fig9aEntry, Fig9b, HandTrajectory, Interpolant, LatentMap, LatentScatter, P2, P3, RowInit,
    Table2Row, VarianceGrid,
};
use super::{ExperimentError, Progress, job_seed};
use crate::dmp::DmpParams;
use crate::eval::{Summary, column_variance, varying_dims};
use crate::init::Init;
use crate::latent::fit::{AnyModel, FitSpec, TemplateKind};
use crate::latent::{LatentModel, Method};
use crate::sequences::Sequences;
use nalgebra::{DMatrix, DVector};

/// Maps a pose matrix (`T × D`) to hand positions relative to the shoulder.
pub type HandFn = Box<dyn Fn(&DMatrix<f64>) -> Vec<P3> + Send + Sync>;

/// The punch data set: poses of the three training punches and what is needed to turn poses
/// back into hand positions.
pub struct PunchData {
    /// Pose sequences (3 × T poses).
    pub seqs: Sequences,
    /// Labels of the sequences (high, low, very low).
    pub labels: Vec<String>,
    /// Maps a pose matrix (`T × D`) to the punch hand's positions relative to the shoulder.
    pub hand: HandFn,
}

/// Configuration of the punch experiment.
#[derive(Debug, Clone)]
pub struct PunchConfig {
    /// Latent models for Table II.
    pub methods: Vec<Method>,
    /// Initialisations.
    pub inits: Vec<Init>,
    /// Latent dimension.
    pub latent_dim: usize,
    /// Optimiser iterations.
    pub max_iterations: usize,
    /// σ² of the simple sequence prior.
    pub sigma2: f64,
    /// σ² grid of Fig. 9(a).
    pub fig9a_sigma2: Vec<f64>,
    /// Templates of Fig. 9(a).
    pub fig9a_templates: Vec<TemplateKind>,
    /// Number of interpolants of Fig. 9(b).
    pub n_interpolants: usize,
    /// DMP parameters.
    pub dmp: DmpParams,
    /// Seed.
    pub seed: u64,
}

impl Default for PunchConfig {
    fn default() -> Self {
        Self {
            methods: vec![
                Method::Gtm,
                Method::Ukr,
                Method::Gplvm,
                Method::GplvmBack,
                Method::Gpdm,
                Method::SsGplvm,
            ],
            inits: Init::ALL.to_vec(),
            latent_dim: 2,
            max_iterations: 500,
            sigma2: 1e-3,
            fig9a_sigma2: vec![1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0],
            fig9a_templates: TemplateKind::FIG9A.to_vec(),
            n_interpolants: 9,
            dmp: DmpParams::default(),
            seed: 1,
        }
    }
}

/// The paper's Table II e_m^JS means (method, init) → value.
pub fn paper_table2(method: Method, init: RowInit) -> Option<f64> {
    let col = match method {
        Method::Gplvm => 0,
        Method::GplvmBack => 1,
        Method::Gpdm => 2,
        Method::SsGplvm => 3,
        Method::Joint => return (init == RowInit::None).then_some(0.75),
        Method::Pca => return (init == RowInit::None).then_some(5.38),
        _ => return None,
    };
    let row: [f64; 4] = match init {
        RowInit::None => return None,
        RowInit::Init(Init::Lines) => [0.233, 0.521, 0.241, 0.022],
        RowInit::Init(Init::Random) => [2.080, 0.324, 12.461, 0.037],
        RowInit::Init(Init::Pca) => [0.649, 0.422, 0.541, 0.058],
        RowInit::Init(Init::Isomap) => [0.221, 0.748, 0.411, 0.040],
        RowInit::Init(Init::Lle) => [1.304, 0.459, 1.043, 0.019],
        RowInit::Init(Init::Le) => [0.708, 0.894, 0.419, 0.023],
    };
    Some(row[col])
}

/// One fitted model with its errors.
pub struct PunchFit {
    /// Method.
    pub method: Method,
    /// Initialisation (none where the method takes none).
    pub init: RowInit,
    /// The fitted model.
    pub model: AnyModel,
    /// Its errors.
    pub errors: ModulationErrors,
    /// Wall time of the fit, seconds.
    pub seconds: f64,
}

impl PunchFit {
    /// Table II row of this fit.
    pub fn row(&self) -> Result<Table2Row, ExperimentError> {
        let er = Summary::of(&self.errors.e_r)?;
        let ls = Summary::of(&self.errors.e_m_ls)?;
        let js = Summary::of(&self.errors.e_m_js)?;
        let report = self.model.fit_report();
        let (collapsed, stop_reason, objective) =
            (report.collapsed, report.stop_name(), report.objective);
        Ok(Table2Row {
            method: self.method,
            init: self.init,
            latent_dim: self.model.latent_dim(),
            e_r_mean: er.mean,
            e_r_std: er.std,
            e_r_median: er.median,
            e_m_ls_mean: ls.mean,
            e_m_ls_std: ls.std,
            e_m_ls_median: ls.median,
            e_m_js_mean: js.mean,
            e_m_js_std: js.std,
            e_m_js_median: js.median,
            collapsed,
            stop_reason,
            objective,
            paper_e_m_js_mean: paper_table2(self.method, self.init),
        })
    }
}

fn fit_one(
    data: &PunchData,
    cfg: &PunchConfig,
    spec: FitSpec,
    var: &DVector<f64>,
    mask: &[bool],
) -> Result<PunchFit, ExperimentError> {
    let t0 = std::time::Instant::now();
    let model = crate::latent::fit::fit(&spec, &data.seqs, None)?;
    let seconds = t0.elapsed().as_secs_f64();
    evaluate(data, cfg, &spec, model, seconds, var, mask)
}

/// Table II's errors of a model fitted by `spec` (any fit: [`table2`]'s own, or a checkpoint
/// of the convergence study), with the data variance `var` and the mask of varying
/// dimensions `mask` of [`table2`].
pub(crate) fn evaluate(
    data: &PunchData,
    cfg: &PunchConfig,
    spec: &FitSpec,
    model: AnyModel,
    seconds: f64,
    var: &DVector<f64>,
    mask: &[bool],
) -> Result<PunchFit, ExperimentError> {
    let errors = modulation::modulation_errors(&model, &data.seqs, &cfg.dmp, var, mask, None)?;
    Ok(PunchFit {
        method: spec.method,
        init: RowInit::of(spec.method, spec.init),
        model,
        errors,
        seconds,
    })
}

/// The fit of Table II's cell (`method`, `init`) for a method that takes an initialisation:
/// the configuration's latent dimension, iterations and σ², and the cell's own seed.
pub fn table2_spec(cfg: &PunchConfig, method: Method, init: Init) -> FitSpec {
    FitSpec {
        method,
        init,
        latent_dim: cfg.latent_dim,
        max_iterations: cfg.max_iterations,
        sigma2: cfg.sigma2,
        seed: job_seed(cfg.seed, &[1, method as u64, init as u64]),
        ..FitSpec::default()
    }
}

/// Table II: every method × init, plus joint space and PCA with 2 and 10 dimensions.
/// Fits run in parallel; the order of the result is fixed (joint, PCA 2, PCA 10, then
/// methods × inits in the configuration's order).
pub fn table2(
    data: &PunchData,
    cfg: &PunchConfig,
    progress: &dyn Progress,
) -> Result<Vec<PunchFit>, ExperimentError> {
    let var = column_variance(data.seqs.y());
    let mask = varying_dims(&var);
    let base = FitSpec {
        latent_dim: cfg.latent_dim,
        max_iterations: cfg.max_iterations,
        sigma2: cfg.sigma2,
        ..FitSpec::default()
    };
    let mut specs = vec![
        FitSpec {
            method: Method::Joint,
            ..base.clone()
        },
        FitSpec {
            method: Method::Pca,
            latent_dim: 2,
            ..base.clone()
        },
        FitSpec {
            method: Method::Pca,
            latent_dim: 10,
            ..base.clone()
        },
    ];
    for &m in &cfg.methods {
        if m.uses_init() {
            for &init in &cfg.inits {
                specs.push(table2_spec(cfg, m, init));
            }
        } else if !matches!(m, Method::Joint | Method::Pca) {
            specs.push(FitSpec {
                method: m,
                seed: job_seed(cfg.seed, &[1, m as u64]),
                ..base.clone()
            });
        }
    }
    progress.add_total(specs.len());
    super::map_collect(specs, |spec| {
        let r = fit_one(data, cfg, spec, &var, &mask);
        progress.inc(1);
        r
    })
}

/// Fig. 9(a): SS-GPLVM e_m^JS against σ² for every template, from the random init.
pub fn fig9a(
    data: &PunchData,
    cfg: &PunchConfig,
    progress: &dyn Progress,
) -> Result<Vec<Fig9aEntry>, ExperimentError> {
    let var = column_variance(data.seqs.y());
    let mask = varying_dims(&var);
    let mut specs = Vec::new();
    for &template in &cfg.fig9a_templates {
        for &sigma2 in &cfg.fig9a_sigma2 {
            specs.push(FitSpec {
                method: Method::SsGplvm,
                init: Init::Random,
                latent_dim: cfg.latent_dim,
                max_iterations: cfg.max_iterations,
                sigma2,
                template,
                seed: job_seed(cfg.seed, &[9, Init::Random as u64]),
                ..FitSpec::default()
            });
        }
    }
    progress.add_total(specs.len());
    super::map_collect(specs, |spec| {
        let fit = fit_one(data, cfg, spec.clone(), &var, &mask)?;
        progress.inc(1);
        let js = Summary::of(&fit.errors.e_m_js)?;
        Ok(Fig9aEntry {
            template: spec.template.name().to_string(),
            sigma2: spec.sigma2,
            e_m_js_mean: js.mean,
            e_m_js_median: js.median,
        })
    })
}

fn to_p2(m: &DMatrix<f64>) -> Vec<P2> {
    (0..m.nrows())
        .map(|i| [m[(i, 0)], if m.ncols() > 1 { m[(i, 1)] } else { 0.0 }])
        .collect()
}

/// Latent points of a model as a coloured scatter.
pub fn scatter(
    z: &DMatrix<f64>,
    seqs: &Sequences,
    labels: &[String],
    init: RowInit,
) -> LatentScatter {
    let mut sequence = Vec::with_capacity(z.nrows());
    for s in 0..seqs.n_seq() {
        sequence.extend(std::iter::repeat_n(s, seqs.lengths()[s]));
    }
    LatentScatter {
        init,
        points: to_p2(z),
        sequence,
        labels: labels.to_vec(),
    }
}

/// Fig. 8 panel: latent points, learned (on sequence 0, with the experiment's DMP
/// parameters `dmp`) and modulated DMP trajectories, and the log predictive variance on a
/// grid.
pub fn latent_map(fit: &PunchFit, data: &PunchData, dmp: &DmpParams, grid_n: usize) -> LatentMap {
    let z = fit.model.latent_points();
    // The learned DMP's own reproduction is not stored; show the DMP learned on sequence 0
    // reproduced (modulated to its own endpoints).
    let z0 = data.seqs.split_rows(z, 0);
    let learned_traj = modulation::learn(dmp, &z0)
        .and_then(|d| {
            let (a, b) = endpoints(&z0);
            modulation::generate(&d, &a, &b, z0.nrows())
        })
        .map(|m| to_p2(&m))
        .unwrap_or_default();
    let modulated = fit
        .errors
        .generated
        .iter()
        .filter(|(i, _, _)| *i == 0)
        .map(|(_, _, g)| to_p2(g))
        .collect();
    let (mut x_min, mut x_max, mut y_min, mut y_max) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for i in 0..z.nrows() {
        x_min = x_min.min(z[(i, 0)]);
        x_max = x_max.max(z[(i, 0)]);
        y_min = y_min.min(z[(i, 1)]);
        y_max = y_max.max(z[(i, 1)]);
    }
    let (mx, my) = (
        0.15 * (x_max - x_min).max(1e-6),
        0.15 * (y_max - y_min).max(1e-6),
    );
    let (x_min, x_max, y_min, y_max) = (x_min - mx, x_max + mx, y_min - my, y_max + my);
    let mut pts = DMatrix::zeros(grid_n * grid_n, z.ncols());
    for iy in 0..grid_n {
        for ix in 0..grid_n {
            let r = iy * grid_n + ix;
            pts[(r, 0)] = x_min + (x_max - x_min) * ix as f64 / (grid_n - 1) as f64;
            pts[(r, 1)] = y_min + (y_max - y_min) * iy as f64 / (grid_n - 1) as f64;
        }
    }
    let log_variance = fit
        .model
        .predictive_variance(&pts)
        .ok()
        .flatten()
        .map(|v| v.iter().map(|x| x.max(1e-300).ln()).collect())
        .unwrap_or_default();
    let js = Summary::of(&fit.errors.e_m_js)
        .map(|s| s.mean)
        .unwrap_or(f64::NAN);
    LatentMap {
        method: fit.method,
        init: fit.init,
        e_m_js_mean: js,
        scatter: scatter(z, &data.seqs, &data.labels, fit.init),
        learned: learned_traj,
        modulated,
        grid: VarianceGrid {
            x_min,
            x_max,
            y_min,
            y_max,
            nx: grid_n,
            ny: grid_n,
            log_variance,
        },
    }
}

/// Peak height (largest y, the vertical coordinate) of a hand trajectory.
pub fn peak_height(hand: &[P3]) -> f64 {
    hand.iter().map(|p| p[1]).fold(f64::MIN, f64::max)
}

/// Fig. 9(b): `n` punches interpolated between sequence `a` (the DMP is learned on it) and
/// sequence `b` at λ = 1/(n+1), …, n/(n+1).
pub fn fig9b(
    fit: &PunchFit,
    data: &PunchData,
    a: usize,
    b: usize,
    n: usize,
    dmp: &DmpParams,
) -> Result<Fig9b, ExperimentError> {
    let z = fit.model.latent_points();
    let za = data.seqs.split_rows(z, a);
    let zb = data.seqs.split_rows(z, b);
    let t = za.nrows();
    let d = modulation::learn(dmp, &za)?;
    let (a0, ag) = endpoints(&za);
    let (b0, bg) = endpoints(&zb);
    let hand_of = |zt: &DMatrix<f64>| -> Result<_, ExperimentError> {
        Ok((data.hand)(&fit.model.map_to_data(zt)?))
    };
    let mut interpolants = Vec::with_capacity(n);
    for k in 1..=n {
        let lambda = k as f64 / (n + 1) as f64;
        let zt = modulation::generate(&d, &lerp(&a0, &b0, lambda), &lerp(&ag, &bg, lambda), t)?;
        let hand = hand_of(&zt)?;
        interpolants.push(Interpolant {
            lambda,
            peak_hand_height: peak_height(&hand),
            hand,
        });
    }
    let originals = (0..data.seqs.n_seq())
        .map(|s| {
            let hand = (data.hand)(&data.seqs.sequence(s));
            HandTrajectory {
                label: data.labels[s].clone(),
                peak_hand_height: peak_height(&hand),
                hand,
            }
        })
        .collect();
    let learned = hand_of(&modulation::generate(&d, &a0, &ag, t)?)?;
    let modulated = hand_of(&modulation::generate(&d, &b0, &bg, t)?)?;
    Ok(Fig9b {
        interpolants,
        originals,
        dmp_learned: learned,
        dmp_modulated: modulated,
        templates: Vec::new(),
    })
}

/// Load the three training punches of `data_dir/punches.json` (every 2nd frame, resampled to
/// `frames` poses each) with the hand-trajectory function of the punching (left) hand:
/// wrist point relative to the shoulder, metres, Y up, root at the origin.
pub fn load_training(
    data_dir: impl AsRef<std::path::Path>,
    frames: usize,
) -> Result<PunchData, ExperimentError> {
    use crate::data::punches::Hand;
    use crate::data::{AngleUnit, FkOptions, load_punch_set, training_punches};
    let dir = data_dir.as_ref();
    let err = |e: crate::data::DataError| ExperimentError::Data(e.to_string());
    let (seqs, layout, skel) = training_punches(dir, 2, Some(frames)).map_err(err)?;
    let set = load_punch_set(dir.join("punches.json")).map_err(err)?;
    let labels = set.training.iter().map(|p| p.label.clone()).collect();
    let hand = set.training.first().map(|p| p.hand).unwrap_or(Hand::L);
    let shoulder = skel.require_bone(hand.shoulder_bone()).map_err(err)?;
    let wrist = skel.require_bone(hand.wrist_bone()).map_err(err)?;
    let base = vec![0.0; skel.n_channels()];
    let f = move |poses: &DMatrix<f64>| -> Vec<P3> {
        let run = || -> Result<Vec<P3>, crate::data::DataError> {
            let motion = layout.motion_from_poses(&skel, poses, &base, AngleUnit::Degrees, 1)?;
            let pos = motion.positions(
                &skel,
                FkOptions {
                    zero_root_translation: true,
                },
            )?;
            Ok((0..pos.n_frames())
                .map(|i| {
                    let v = pos.end(i, wrist) - pos.start(i, shoulder);
                    [v.x, v.y, v.z]
                })
                .collect())
        };
        run().unwrap_or_default()
    };
    Ok(PunchData {
        seqs,
        labels,
        hand: Box::new(f),
    })
}
