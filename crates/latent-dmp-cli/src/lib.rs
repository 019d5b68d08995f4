//! Library side of the `latent-dmp` command-line tool: the reproduce report renderer
//! ([`report`]) and atomic file writes ([`fsio`]).
//!
//! The binary parses arguments and drives experiments of the `latent_dmp` library; everything
//! it writes to disk goes through [`fsio`], so an interrupted run never leaves a half-written
//! file.
//!
//! # References
//!
//! - M. Bitzer and S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   Humanoids 2009.

#![warn(missing_docs)]

pub mod fsio;
pub mod report;
