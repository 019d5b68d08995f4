//! The error type of the kinematics family ([`super::lwr`], [`super::arm_dataset`],
//! [`super::arm_score`]).

use serde::{Deserialize, Serialize};

/// Which hard or soft joint limit a check uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LimitKind {
    /// No limit check.
    None,
    /// The mechanical limits (±170° / ±120° on the LWR 4+).
    #[default]
    Hard,
    /// The hard limits shrunk by the soft margin (10° by default).
    Soft,
}

/// A configuration in which the analytic inverse kinematics or the swivel angle is undefined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Singularity {
    /// $\sin q_2 \approx 0$: the axes of joints 1 and 3 align (upper arm along the base axis).
    Shoulder,
    /// $\sin q_4 \approx 0$: the arm is stretched (or folded); the elbow circle degenerates.
    Elbow,
    /// $\sin q_6 \approx 0$: the axes of joints 5 and 7 align.
    Wrist,
    /// The shoulder–wrist line is parallel to the base $z$ axis, so the vertical reference
    /// plane of the swivel angle is undefined.
    ReferencePlane,
}

/// Errors of the kinematics family.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The wrist point is out of reach: the shoulder–wrist distance is outside `[min, max]`.
    #[error("pose unreachable: shoulder-wrist distance {distance} m outside [{min}, {max}] m")]
    Unreachable {
        /// Shoulder–wrist distance of the requested pose (m).
        distance: f64,
        /// Smallest reachable distance (m).
        min: f64,
        /// Largest reachable distance (m).
        max: f64,
    },
    /// A joint angle lies outside its limit.
    #[error("joint {joint} at {value} rad violates its {kind:?} limit ±{limit} rad")]
    JointLimit {
        /// Joint number, 1-based (1 ..= 7).
        joint: usize,
        /// The offending angle (rad).
        value: f64,
        /// The symmetric limit that was checked (rad).
        limit: f64,
        /// Hard or soft limit.
        kind: LimitKind,
    },
    /// The configuration is singular for the analytic solution.
    #[error(
        "singular configuration ({which:?}): measure {measure:e} below tolerance {tolerance:e}"
    )]
    Singular {
        /// Which singularity.
        which: Singularity,
        /// The measure that fell below the tolerance (a sine or a normalised length).
        measure: f64,
        /// The tolerance in use.
        tolerance: f64,
    },
    /// NaN or infinity in an input.
    #[error("non-finite value in {what} at index {index}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Row (or flat) index of the first non-finite entry.
        index: usize,
    },
    /// A joint trajectory has the wrong number of columns or too few rows.
    #[error(
        "joint trajectory of shape {rows}x{cols}: expected {expected_cols} columns and at least {min_rows} rows"
    )]
    Shape {
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
        /// Columns expected.
        expected_cols: usize,
        /// Minimal number of rows.
        min_rows: usize,
    },
    /// A parameter is out of its valid range.
    #[error("invalid parameter {name} = {value}: expected {expected}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A movement index is out of range.
    #[error("movement index {index} out of range (the data set has {count} movements)")]
    MovementIndex {
        /// Requested index.
        index: usize,
        /// Number of movements.
        count: usize,
    },
    /// The inverse kinematics failed at one sample of a data-set movement.
    #[error("movement at u = {u} m, sample {sample}: {source}")]
    Sample {
        /// Horizontal position of the movement along the line (m).
        u: f64,
        /// Sample index within the movement.
        sample: usize,
        /// The underlying failure.
        source: Box<KinematicsError>,
    },
}
