//! Batch generation of a coupled movement by stepping.

use super::Coupling;
use crate::pipeline::{
    Generated, LatentDmpModel, PipelineError, Request, SpeedLimit, StepError, Stepper,
    StepperOptions,
};
use nalgebra::DMatrix;

/// A coupled movement ([`generate_coupled`]).
#[derive(Debug, Clone)]
pub struct CoupledMovement {
    /// The movement, as [`LatentDmpModel::generate`] returns it; `duration` is the span
    /// sampled (`span` × the request's duration) and `frame_time` its sample spacing.
    pub generated: Generated,
    /// The task point at every sample (`n × 3`, m).
    pub task_path: DMatrix<f64>,
    /// Smallest surface distance to any obstacle at every sample (m).
    pub clearance: Vec<f64>,
    /// The request's nominal duration $T$ (s).
    pub nominal_duration: f64,
}

impl CoupledMovement {
    /// Smallest clearance over the samples (m).
    pub fn min_clearance(&self) -> f64 {
        self.clearance.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// Options of [`generate_coupled`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchOptions {
    /// Samples $n \ge 2$ over the span.
    pub samples: usize,
    /// Control steps per sample interval (≥ 1; default 10).
    pub substeps: usize,
    /// Span sampled, in units of the request's duration $T$ (default 1; e.g. 1.5 to see
    /// the movement settle).
    pub span: f64,
    /// The stepper's speed envelope (default: the demonstrated speeds; the movement may then
    /// be slowed along its path and reach its goal later than $T$).
    pub speed_limit: SpeedLimit,
}

impl Default for BatchOptions {
    fn default() -> Self {
        Self {
            samples: 101,
            substeps: 10,
            span: 1.0,
            speed_limit: SpeedLimit::default(),
        }
    }
}

/// Generate the movement of `req` under `coupling` by stepping a [`Stepper`] at
/// $\Delta t = \text{span}\,T/((n-1)\,\text{substeps})$ and recording every `substeps`-th
/// command (the positions before joint limits: none are set), under the speed envelope of
/// `opts.speed_limit` (see [`crate::pipeline::stepper`]). With a coupling that never
/// acts (no obstacle within the influence distance) the result equals the uncoupled
/// stepper's bit for bit, and, with [`SpeedLimit::Off`], [`LatentDmpModel::generate`]'s to
/// the RK4 step's accuracy.
///
/// # Example
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::coupling::{generate_coupled, BatchOptions, Coupling, Obstacle};
/// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, Request};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 7, |i, j| 0.1 * (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let far = Coupling::obstacles(vec![Obstacle::sphere([5.0, 5.0, 5.0], 0.1)]);
/// let opts = BatchOptions { samples: 10, ..BatchOptions::default() };
/// let a = generate_coupled(&model, &Request::interpolate(0, 1, 0.5), &far, &opts).unwrap();
/// let b = generate_coupled(&model, &Request::interpolate(0, 1, 0.5), &Coupling::default(), &opts).unwrap();
/// assert_eq!(a.generated.joints, b.generated.joints);
/// assert!(a.min_clearance() > 4.0);
/// ```
///
/// # Errors
/// Invalid requests or couplings (as [`Stepper::new`]), `samples < 2`, `substeps == 0`, a
/// span not finite and positive, a step that would not be finite
/// ([`PipelineError::NonFinite`] at its sample).
pub fn generate_coupled(
    model: &LatentDmpModel,
    req: &Request,
    coupling: &Coupling,
    opts: &BatchOptions,
) -> Result<CoupledMovement, PipelineError> {
    let n = opts.samples;
    if n < 2 {
        return Err(PipelineError::invalid("samples", n, "at least 2"));
    }
    if opts.substeps == 0 {
        return Err(PipelineError::invalid("substeps", 0, "at least 1"));
    }
    if !(opts.span.is_finite() && opts.span > 0.0) {
        return Err(PipelineError::invalid(
            "span",
            opts.span,
            "a finite multiple > 0 of the duration",
        ));
    }
    crate::limits::check_memory(
        n as f64 * (2 * model.latent_dim() + model.data_dim() + 4) as f64,
        || format!("a coupled movement of {n} samples"),
        "; ask for fewer samples",
    )?;
    let options = StepperOptions {
        coupling: Some(coupling.clone()),
        speed_limit: opts.speed_limit,
        ..StepperOptions::default()
    };
    let mut st = Stepper::new(model, req, options)?;
    let coupler_point = |st: &Stepper, y: &[f64]| -> Result<[f64; 3], PipelineError> {
        Ok(st.coupler().expect("set above").point(y)?)
    };
    let (q, d) = (model.latent_dim(), model.data_dim());
    let nominal = st.duration();
    let span = opts.span * nominal;
    let dt = span / ((n - 1) * opts.substeps) as f64;
    let mut latent = DMatrix::zeros(n, q);
    let mut latent_velocity = DMatrix::zeros(n, q);
    let mut joints = DMatrix::zeros(n, d);
    let mut task_path = DMatrix::zeros(n, 3);
    let mut clearance = vec![0.0; n];
    for i in 0..n {
        if i > 0 {
            for _ in 0..opts.substeps {
                st.step(dt, None).map_err(|e| match e {
                    StepError::NonFinite { .. } => PipelineError::NonFinite { row: i, col: 0 },
                    other => PipelineError::invalid("step", other, "a finite step"),
                })?;
            }
        }
        let c = st.command();
        for k in 0..q {
            latent[(i, k)] = c.latent[k];
            latent_velocity[(i, k)] = c.latent_velocity[k];
        }
        for j in 0..d {
            joints[(i, j)] = c.positions[j];
        }
        let x = coupler_point(&st, &c.positions)?;
        for r in 0..3 {
            task_path[(i, r)] = x[r];
        }
        clearance[i] = st.coupler().expect("set above").scene().clearance(&x);
    }
    let dmp = st.dmp();
    Ok(CoupledMovement {
        generated: Generated {
            latent,
            latent_velocity,
            joints,
            z0: dmp.start().to_vec(),
            g: dmp.goal().to_vec(),
            duration: span,
            frame_time: span / (n - 1) as f64,
            task_value: None,
            requested_task: None,
        },
        task_path,
        clearance,
        nominal_duration: nominal,
    })
}
