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
//! posterior), [`optim`] (netlab's scaled conjugate gradients, L-BFGS).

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
pub mod limits;
pub mod linalg;
pub mod optim;
pub mod pipeline;
pub mod sequences;
mod simd;

pub use sequences::{SequenceError, Sequences};
