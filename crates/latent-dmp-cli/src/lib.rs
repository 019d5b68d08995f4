//! Library side of the `latent-dmp` command-line tool: the reproduce pipeline
//! ([`reproduce`]), the report renderer ([`report`]), the movement viewer ([`viewer`]) and
//! atomic file writes ([`fsio`]).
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

pub mod fsio;
pub mod report;
pub mod reproduce;
pub mod viewer;
