//! The hot path of generation: DMP in latent space, then the generative mapping, into
//! preallocated buffers.
//!
//! For `n` samples, [`Generator::new`] caches the DMP's unit responses for `n`
//! ([`Dmp::precompute`](crate::dmp::Dmp::precompute)) and allocates the latent trajectory
//! (`n × q`), the cross-covariance $k(Z_*, X)$ (`n × N`) and the poses (`n × D`). Each
//! [`Generator::generate`] then runs the DMP with the given $z_0, g$ and maps the trajectory
//! with $\hat Y = k(Z_*, X)\alpha + \mathbf 1\bar y^\top$
//! ([`GpPosterior::mean_into`](crate::gp::GpPosterior::mean_into)) without allocating, for the
//! GPLVM family and joint space (identity); sparse models the same way through their
//! posterior on the inducing inputs ([`SparseGplvm::posterior`], $k(Z_*, X_u)$, `n × M`,
//! built once by [`Generator::new`]). PCA, GTM and UKR models go through
//! [`LatentModel::map_to_data`], which allocates its result.
//!
//! [`SparseGplvm::posterior`]: crate::latent::gplvm::sparse::SparseGplvm::posterior
//!
//! # References
//! * S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives", Humanoids
//!   2009, §III (the DMP runs in latent space; the GPLVM mean maps it to joint space).

use super::{LatentDmpModel, PipelineError};
use crate::dmp::{Modulation, Trajectory};
use crate::gp::GpPosterior;
use crate::latent::LatentModel;
use crate::latent::fit::AnyModel;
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
/// let spec = FitSpec { iterations: 20, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0)).unwrap();
/// let mut generator = Generator::new(&model, 10).unwrap();
/// let (z0, g) = (model.demos[1].z0.clone(), model.demos[1].g.clone());
/// let poses = generator.generate(&z0, &g).unwrap();
/// assert_eq!(poses.shape(), (10, 3));
/// ```
#[derive(Debug)]
pub struct Generator<'a> {
    model: &'a LatentDmpModel,
    n: usize,
    modulation: Modulation,
    traj: Trajectory,
    ks: DMatrix<f64>,
    out: DMatrix<f64>,
    /// The posterior of a sparse model on its inducing inputs.
    sparse: Option<GpPosterior>,
}

impl<'a> Generator<'a> {
    /// A generator of `n`-sample movements (`n ≥ 2`).
    pub fn new(model: &'a LatentDmpModel, n: usize) -> Result<Self, PipelineError> {
        model.dmp.precompute(n)?;
        let q = model.dmp.dim();
        let modulation = Modulation::default()
            .with_start(vec![0.0; q])
            .with_goal(vec![0.0; q]);
        let mut traj = Trajectory::default();
        // Shapes the output once.
        model.dmp.generate_into(&modulation, n, &mut traj)?;
        let sparse = match &model.latent {
            AnyModel::SparseGplvm(m) => Some(m.posterior()?),
            _ => None,
        };
        let nt = match &sparse {
            Some(p) => p.inputs().nrows(),
            None => model.latent.latent_points().nrows(),
        };
        Ok(Self {
            model,
            n,
            modulation,
            traj,
            ks: DMatrix::zeros(n, nt),
            out: DMatrix::zeros(n, model.latent.data_dim()),
            sparse,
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
        let posterior = match &self.model.latent {
            AnyModel::Gplvm(m) => Some(m.posterior()),
            _ => self.sparse.as_ref(),
        };
        match (posterior, &self.model.latent) {
            (Some(post), _) => post.mean_into(&self.traj.pos, &mut self.ks, &mut self.out)?,
            (None, AnyModel::Identity(_)) => self.out.copy_from(&self.traj.pos),
            (None, other) => {
                let y = other.map_to_data(&self.traj.pos);
                if y.shape() != self.out.shape() {
                    return Err(PipelineError::Shape {
                        what: "mapped poses (rows)".into(),
                        expected: self.n,
                        found: y.nrows(),
                    });
                }
                self.out.copy_from(&y);
            }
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
