//! Batch generation of a coupled movement by stepping, slowed where it must be by a planned
//! time scaling ([`crate::pipeline::retime`]) or by the stepper's online speed envelope.

use super::Coupling;
use crate::pipeline::retime::{AccelerationLimit, plan_for_output, planned_limits, upsample};
use crate::pipeline::{
    Generated, LatentDmpModel, PipelineError, Request, SpeedLimit, StepError, Stepper,
    StepperOptions,
};
use nalgebra::DMatrix;

/// A coupled movement ([`generate_coupled`]).
#[derive(Debug, Clone)]
pub struct CoupledMovement {
    /// The movement, as [`LatentDmpModel::generate`] returns it; `duration` is the
    /// wall-clock time sampled (`span` × the request's duration, or with
    /// [`BatchOptions::whole_path`] the time the slowed path of the span takes) and
    /// `frame_time` its sample spacing.
    pub generated: Generated,
    /// The task point at every sample (`n × 3`, m).
    pub task_path: DMatrix<f64>,
    /// Smallest surface distance to any obstacle at every sample (m).
    pub clearance: Vec<f64>,
    /// The request's nominal duration $T$ (s).
    pub nominal_duration: f64,
    /// The smallest slowing along the movement: 1 where it ran at its own timing, 0.5 at
    /// half its own speed (the planned scaling's $\dot s\,h$, or the envelope's
    /// [`crate::pipeline::Command::speed_scale`]).
    pub min_speed_scale: f64,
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
    /// The speed limit (default: the demonstrated speeds; the movement may then be slowed
    /// along its path and reach its goal later than $T$).
    pub speed_limit: SpeedLimit,
    /// The acceleration limit (default: the demonstrated accelerations). When set, the
    /// movement is stepped at its own timing and then slowed along its path by the
    /// time-optimal scaling under both limits, planned over the whole movement
    /// ([`TimeScaling`](crate::pipeline::retime::TimeScaling)); [`AccelerationLimit::Off`] leaves the speed limit to the stepper's
    /// online envelope, which bounds speeds but not accelerations.
    pub acceleration_limit: AccelerationLimit,
    /// With the acceleration limit: sample the whole path of the span, slowed, over the
    /// wall-clock time it then takes (the result's `duration`), instead of the span's
    /// wall-clock time (default `false`: the span, so that a slowed movement may be cut
    /// before the end of its path).
    pub whole_path: bool,
}

impl Default for BatchOptions {
    fn default() -> Self {
        Self {
            samples: 101,
            substeps: 10,
            span: 1.0,
            speed_limit: SpeedLimit::default(),
            acceleration_limit: AccelerationLimit::default(),
            whole_path: false,
        }
    }
}

/// Generate the movement of `req` under `coupling` by stepping a [`Stepper`] at
/// $\Delta t = \text{span}\,T/((n-1)\,\text{substeps})$ (the positions before joint limits:
/// none are set).
///
/// * With an acceleration limit (the default) the stepper runs at the DMP's own timing and
///   records every step; the path is then slowed by the time-optimal scaling under
///   `opts.speed_limit` and `opts.acceleration_limit` of the model's demonstrated speeds and
///   accelerations ([`TimeScaling`](crate::pipeline::retime::TimeScaling): planned ahead, never faster than the path's own
///   timing) and sampled at $n$ points of wall-clock time over the span. The path is the
///   unslowed one; it may reach its goal after $T$, or not within the span.
/// * With [`AccelerationLimit::Off`] every `substeps`-th command of the stepper is
///   recorded, under its online speed envelope `opts.speed_limit` (see
///   [`crate::pipeline::stepper`]).
///
/// With a coupling that never acts (no obstacle within the influence distance) the result
/// equals the uncoupled one's bit for bit, and, with both limits off,
/// [`LatentDmpModel::generate`]'s to the RK4 step's accuracy.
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
    opts.acceleration_limit.validate()?;
    opts.speed_limit.validate()?;
    let planned = opts.acceleration_limit.factor();
    // a planned movement records every step, the online one every `substeps`-th
    let every = if planned.is_some() { 1 } else { opts.substeps };
    let recorded = (n - 1) * (opts.substeps / every) + 1;
    crate::limits::check_memory(
        (recorded + n) as f64 * (2 * model.latent_dim() + model.data_dim() + 4) as f64,
        || format!("a coupled movement of {n} samples"),
        "; ask for fewer samples or substeps",
    )?;
    let options = StepperOptions {
        coupling: Some(coupling.clone()),
        speed_limit: if planned.is_some() {
            SpeedLimit::Off
        } else {
            opts.speed_limit
        },
        // planned here, over the whole movement, or the online envelope
        acceleration_limit: AccelerationLimit::Off,
        ..StepperOptions::default()
    };
    let mut st = Stepper::new(model, req, options)?;
    let coupler_point = |st: &Stepper, y: &[f64]| -> Result<[f64; 3], PipelineError> {
        Ok(st.coupler().expect("set above").point(y)?)
    };
    let nominal = st.duration();
    let span = opts.span * nominal;
    let dt = span / ((n - 1) * opts.substeps) as f64;
    let mut rec = record(&mut st, dt, every, recorded, opts.substeps)?;
    // the wall-clock time sampled
    let mut sampled = span;
    if let Some(factor) = planned {
        let (speed, accel) = planned_limits(model, opts.speed_limit, factor);
        // Output samples must not be closer, in the plan's time, than the path's: where the
        // plan slows the path that much, it is planned again on the path sampled finer.
        let plan = plan_for_output(
            &rec.joints,
            dt,
            (
                opts.substeps,
                n,
                2 * model.latent_dim() + model.data_dim() + 4,
            ),
            (&speed, &accel),
            |s| if opts.whole_path { s.duration() } else { span },
        )?;
        sampled = plan.until;
        let at: Vec<f64> = (0..n)
            .map(|i| sampled * i as f64 / (n - 1) as f64)
            .collect();
        let s = &plan.scaling;
        rec = Recorded {
            latent_velocity: s.sample_velocity(&upsample(&rec.latent_velocity, plan.refine), &at),
            latent: s.sample(&upsample(&rec.latent, plan.refine), &at),
            joints: s.sample(&plan.path, &at),
            min_scale: plan.slowest,
        };
    }
    let Recorded {
        latent,
        latent_velocity,
        joints,
        min_scale,
    } = rec;
    let mut task_path = DMatrix::zeros(n, 3);
    let mut clearance = vec![0.0; n];
    for i in 0..n {
        let y: Vec<f64> = joints.row(i).iter().copied().collect();
        let x = coupler_point(&st, &y)?;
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
            duration: sampled,
            frame_time: sampled / (n - 1) as f64,
            task_value: None,
            requested_task: None,
        },
        task_path,
        clearance,
        nominal_duration: nominal,
        min_speed_scale: min_scale,
    })
}

/// The commands of a stepped movement.
struct Recorded {
    latent: DMatrix<f64>,
    latent_velocity: DMatrix<f64>,
    joints: DMatrix<f64>,
    /// The smallest speed scale of the commands.
    min_scale: f64,
}

/// Step `st` at `dt`, recording the command every `every` steps, `recorded` commands from
/// the first; `per_sample` steps make one output sample (for the error's row).
fn record(
    st: &mut Stepper,
    dt: f64,
    every: usize,
    recorded: usize,
    per_sample: usize,
) -> Result<Recorded, PipelineError> {
    let (q, d) = (st.dmp().start().len(), st.command().positions.len());
    let mut out = Recorded {
        latent: DMatrix::zeros(recorded, q),
        latent_velocity: DMatrix::zeros(recorded, q),
        joints: DMatrix::zeros(recorded, d),
        min_scale: 1.0,
    };
    for i in 0..recorded {
        if i > 0 {
            for _ in 0..every {
                st.step(dt, None).map_err(|e| match e {
                    StepError::NonFinite { .. } => PipelineError::NonFinite {
                        row: (i * every).div_ceil(per_sample),
                        col: 0,
                    },
                    other => PipelineError::invalid("step", other, "a finite step"),
                })?;
            }
        }
        let c = st.command();
        out.min_scale = out.min_scale.min(c.speed_scale);
        for k in 0..q {
            out.latent[(i, k)] = c.latent[k];
            out.latent_velocity[(i, k)] = c.latent_velocity[k];
        }
        for j in 0..d {
            out.joints[(i, j)] = c.positions[j];
        }
    }
    Ok(out)
}
