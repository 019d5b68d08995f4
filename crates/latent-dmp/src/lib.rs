//! # latent-dmp
//!
//! Dynamic movement primitives learned and modulated in latent spaces, after
//! S. Bitzer and S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//! IEEE-RAS Humanoids 2009.
//!
//! The pipeline, module by module:
//!
//! ```text
//! demonstrations ─▶ pose vectors ─▶ latent model ─▶ latent trajectories ─▶ DMP ─▶ modulation
//! (data)            (data)          (latent, init)  (Sequences)            (dmp)   (z0, g, τ)
//!                                                                                    │
//! report ◀─ evaluation ◀─ joint-space movement ◀─ generative mapping latent → data ◀┘
//! (cli)     (eval, experiments)  (kinematics)       (latent)
//! ```
//!
//! Numerical building blocks: [`linalg`] (the only module calling `faer`), [`gp`] (kernels,
//! posterior), [`optim`] (netlab's scaled conjugate gradients, L-BFGS). The layers and who
//! may import whom: `docs/ARCHITECTURE.md`; the usual names: [`prelude`]; the size limits:
//! [`limits`].
//!
//! Cargo features: `parallel` (default) fits the paper's experiments in parallel with rayon.

#![warn(missing_docs)]

pub mod data;
pub mod dmp;
pub mod eval;
pub mod experiments;
pub mod fsio;
pub mod gp;
pub mod init;
mod json;
pub mod kinematics;
pub mod latent;
#[cfg(test)]
mod layers;
pub mod limits;
pub mod linalg;
pub mod optim;
pub mod pipeline;
pub mod sequences;
mod simd;

pub use sequences::{SequenceError, Sequences};

/// The names most programs need: fit a model to demonstrations, generate, evaluate.
///
/// ```
/// use latent_dmp::prelude::*;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 3, |i, j| (1.0 + s as f64) * (i as f64 / 9.0 + j as f64).sin()))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let movement = model.generate(&Request::interpolate(0, 1, 0.5), 10).unwrap();
/// assert_eq!(movement.joints.shape(), (10, 3));
/// ```
pub mod prelude {
    pub use crate::Sequences;
    pub use crate::dmp::{Dmp, DmpParams, Modulation};
    pub use crate::init::Init;
    pub use crate::latent::fit::{AnyModel, FitSpec, fit};
    pub use crate::latent::{
        FitReport, LatentError, LatentModel, MapWorkspace, Method, ProjectionOptions, StopReason,
    };
    pub use crate::pipeline::{
        EvaluateOptions, Evaluation, Generated, Generator, LatentDmpModel, ModelMeta,
        PipelineError, Request, evaluate, load_demonstrations,
    };
}
