//! Library side of the `latent-dmp` command-line tool: the reproduce pipeline
//! ([`reproduce`]), the report renderer ([`report`]) and the movement viewer ([`viewer`]).
//!
//! The binary parses arguments and drives the experiments of the `latent_dmp` library;
//! everything it writes to disk goes through [`fsio`], so an interrupted run never leaves a
//! half-written file.
//!
//! # References
//!
//! - S. Bitzer and S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   IEEE-RAS Humanoids 2009.

#![warn(missing_docs)]

/// Atomic file writes (the library's [`latent_dmp::fsio`], shared with the Python package).
pub use latent_dmp::fsio;
pub mod report;
pub mod reproduce;
pub mod viewer;
