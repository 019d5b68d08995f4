//! Kinematics: the 7-DoF KUKA LWR 4+ arm and the upward-movement data set of the paper's
//! §IV-A.
//!
//! * [`lwr`] — forward kinematics from the DH table, geometric Jacobian, joint limits, the
//!   analytic inverse kinematics of the S-R-S arm at a fixed swivel angle, the swivel angle
//!   of a configuration.
//! * [`arm_dataset`] — 36 straight upward flange movements along a horizontal line, their
//!   joint trajectories and task-space ground truth for any position on the line.
//! * [`arm_score`] — success of a generated joint trajectory: does it follow the expected
//!   task-space trajectory and resolve the redundancy as defined?
//!
//! # References
//!
//! - S. Bitzer, S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   IEEE-RAS Humanoids 2009, §IV-A.
//! - M. Shimizu et al., "Analytical inverse kinematic computation for 7-DOF redundant
//!   manipulators with joint limits and its application to redundancy resolution",
//!   IEEE T-RO 24(5), 2008.

pub mod arm_dataset;
pub mod arm_score;
pub mod error;
pub mod lwr;

pub use error::{KinematicsError, LimitKind, Singularity};
