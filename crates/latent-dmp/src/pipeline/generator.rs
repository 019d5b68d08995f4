//! The hot path of generation: DMP in latent space, then the generative mapping, into
//! preallocated buffers.
//!
//! For `n` samples, [`Generator::new`] caches the DMP's unit responses for `n`
//! ([`Dmp::precompute`](crate::dmp::Dmp::precompute)) and allocates the latent trajectory
//! (`n × q`), the cross-covariance $k(Z_*, X)$ (`n × N`) and the poses (`n × D`). Each
//! [`Generator::generate`] then runs the DMP with the given $z_0, g$ and maps the trajectory
//! through the model's [`LatentModel::map_into`] into the preallocated poses, with the
//! model's temporaries in a [`MapWorkspace`] sized by a first mapping in
//! [`Generator::new`]: for the GPLVM family
//! $\hat Y = k(Z_*, X)\alpha + \mathbf 1\bar y^\top$
//! ([`GpPosterior::mean_into`](crate::gp::GpPosterior::mean_into)) and joint space
//! (identity) without allocating, sparse models the same way through their posterior on the
//! inducing inputs ($k(Z_*, X_u)$, `n × M`); PCA, GTM and UKR compute their mapping into a
//! temporary.
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §III (the DMP runs in latent space; the GPLVM mean maps it to joint space).

use super::{LatentDmpModel, PipelineError};
use crate::dmp::{Modulation, Trajectory};
use crate::latent::fit::AnyModel;
use crate::latent::{LatentModel, MapWorkspace};
use nalgebra::DMatrix;

/// Preallocated generation of `n`-sample movements from one model.
///
/// # Example
/// ```
/// use latent_dmp::latent::fit::FitSpec;
/// use latent_dmp::pipeline::{Generator, LatentDmpModel, ModelMeta};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 3, |i, j| (1.0 + s as f64) * (i as f64 / 9.0 + j as f64).sin()))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { max_iterations: 20, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let mut generator = Generator::new(&model, 10).unwrap();
/// let (z0, g) = (model.demos[1].z0.clone(), model.demos[1].g.clone());
/// let poses = generator.generate(&z0, &g).unwrap();
/// assert_eq!(poses.shape(), (10, 3));
/// ```
#[derive(Debug)]
pub struct Generator<'a, M = AnyModel> {
    model: &'a LatentDmpModel<M>,
    n: usize,
    modulation: Modulation,
    traj: Trajectory,
    work: MapWorkspace,
    out: DMatrix<f64>,
}

impl<'a, M: LatentModel> Generator<'a, M> {
    /// A generator of `n`-sample movements (`n ≥ 2`).
    ///
    /// # Errors
    /// `n < 2`; [`PipelineError::Limit`] when the buffers for `n` samples (estimated as
    /// $n \times (N + D + 6q + 2K)$ numbers for $N$ training poses and $K$ DMP basis
    /// functions) would exceed [`MEMORY_BUDGET`](crate::limits::MEMORY_BUDGET); mapping
    /// errors.
    pub fn new(model: &'a LatentDmpModel<M>, n: usize) -> Result<Self, PipelineError> {
        let q = model.dmp.dim();
        let per_sample = model.latent.latent_points().nrows()
            + model.latent.data_dim()
            + 6 * q
            + 2 * model.dmp.weights().nrows().max(model.dmp.weights().ncols());
        crate::limits::check_memory(
            n as f64 * per_sample as f64,
            || format!("a movement of {n} frames"),
            "; ask for fewer frames",
        )?;
        model.dmp.precompute(n)?;
        let modulation = Modulation::default()
            .with_start(vec![0.0; q])
            .with_goal(vec![0.0; q]);
        let mut traj = Trajectory::default();
        // Shapes the output once.
        model.dmp.generate_into(&modulation, n, &mut traj)?;
        // Sizes the mapping's output and temporaries once.
        let mut out = DMatrix::zeros(n, model.latent.data_dim());
        let mut work = MapWorkspace::default();
        model.latent.map_into(&traj.pos, &mut out, &mut work)?;
        Ok(Self {
            model,
            n,
            modulation,
            traj,
            work,
            out,
        })
    }

    /// Number of samples per movement.
    pub fn samples(&self) -> usize {
        self.n
    }

    /// Generate the movement from latent start `z0` to goal `g`; returns the poses
    /// (`n × D`). The latent trajectory is then in [`Generator::latent`].
    pub fn generate(&mut self, z0: &[f64], g: &[f64]) -> Result<&DMatrix<f64>, PipelineError> {
        let q = self.model.dmp.dim();
        for (what, v) in [("latent start z0", z0), ("latent goal g", g)] {
            if v.len() != q {
                return Err(PipelineError::Shape {
                    what: what.into(),
                    expected: q,
                    found: v.len(),
                });
            }
        }
        if let Some(s) = self.modulation.z0.as_mut() {
            s.copy_from_slice(z0);
        }
        if let Some(s) = self.modulation.g.as_mut() {
            s.copy_from_slice(g);
        }
        self.model
            .dmp
            .generate_into(&self.modulation, self.n, &mut self.traj)?;
        self.model
            .latent
            .map_into(&self.traj.pos, &mut self.out, &mut self.work)?;
        if self.out.shape() != (self.n, self.model.latent.data_dim()) {
            return Err(PipelineError::Shape {
                what: "mapped poses (rows)".into(),
                expected: self.n,
                found: self.out.nrows(),
            });
        }
        if let Some((row, col)) = crate::linalg::find_non_finite(&self.out) {
            return Err(PipelineError::NonFinite { row, col });
        }
        Ok(&self.out)
    }

    /// Latent trajectory of the last movement (`n × q`).
    pub fn latent(&self) -> &DMatrix<f64> {
        &self.traj.pos
    }

    /// Latent velocity of the last movement per unit of normalised time, $dz/du$ (`n × q`;
    /// divide by the duration for velocities per second).
    pub fn latent_velocities(&self) -> &DMatrix<f64> {
        &self.traj.vel
    }

    /// Poses of the last movement (`n × D`).
    pub fn poses(&self) -> &DMatrix<f64> {
        &self.out
    }
}
