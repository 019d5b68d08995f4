//! Motion capture data: file formats, forward kinematics, segments and pose vectors.
//!
//! ```text
//! ASF ─▶ Skeleton ──┐                         ┌─▶ forward kinematics (metres)
//! AMC ─▶ Motion ────┴─▶ window ─▶ subsample ──┼─▶ pose vectors ─▶ resample (spline) ─▶ Sequences
//!                                             └─▶ BVH
//! ```
//!
//! - [`asf`]: Acclaim skeleton reader; [`skeleton`]: the bone tree and forward kinematics
//!   $R^w_b = R^w_{\mathrm{parent}} C_b M_b C_b^\top$,
//!   $p^{\mathrm{end}}_b = p^{\mathrm{start}}_b + s\,\ell_b R^w_b d_b$.
//! - [`amc`]: streaming AMC reader and writer.
//! - [`bvh`]: Biovision hierarchy reader, writer, FK, and ASF/AMC → BVH conversion.
//! - [`segment`]: frame windows and subsampling; [`spline`]: not-a-knot cubic splines and
//!   resampling.
//! - [`pose`]: pose vectors (root yaw-pitch-roll + 56 bone rotations, radians) and back.
//! - [`trajectory`]: joint trajectories as CSV or NPY.
//! - [`punches`]: the boxing punches of CMU trial 13_17, punch windows and punch heights.
//!
//! Every failure is a [`DataError`] naming the file, the line and what was expected.
//!
//! # References
//! - CMU Graphics Lab Motion Capture Database, <http://mocap.cs.cmu.edu> (ASF/AMC). The data
//!   used in this project was obtained from mocap.cs.cmu.edu. The database was created with
//!   funding from NSF EIA-0196217.
//! - M. Meredith and S. Maddock, "Motion capture file formats explained", University of
//!   Sheffield, 2001 (BVH).
//! - S. Bitzer and S. Vijayakumar, "Latent Spaces for Dynamic Movement Primitives",
//!   Humanoids 2009, §IV-B.

pub mod amc;
pub mod asf;
pub mod bvh;
pub mod error;
pub mod euler;
pub mod pose;
pub mod punches;
pub mod segment;
pub mod skeleton;
pub mod spline;
pub mod trajectory;

pub use amc::{
    AmcReader, AmcWriteOptions, Motion, Positions, parse_amc, read_amc, save_amc, write_amc,
};
pub use asf::{parse_asf, read_asf};
pub use bvh::{
    Bvh, BvhChannel, BvhJoint, BvhPose, motion_to_bvh, parse_bvh, read_bvh, save_bvh, write_bvh,
};
pub use error::DataError;
pub use euler::{Axis, EulerOrder, unwrap_angle};
pub use pose::{PoseLayout, PoseSource, RootOrientation};
pub use punches::{
    Punch, PunchSet, elevation_at_extension, load_punch_set, peak_wrist_height, punch_window,
    training_punches,
};
pub use segment::FrameWindow;
pub use skeleton::{
    AngleUnit, Bone, BoneEnds, Channel, Dof, FkOptions, Skeleton, SkeletonPose, Units,
};
pub use spline::{CubicSpline, resample};
pub use trajectory::{
    Trajectory, read_trajectory, read_trajectory_csv, read_trajectory_npy, write_trajectory_csv,
    write_trajectory_npy,
};

use nalgebra::DMatrix;

/// Row and column of the first non-finite entry.
pub(crate) fn first_non_finite(m: &DMatrix<f64>) -> Option<(usize, usize)> {
    for r in 0..m.nrows() {
        for c in 0..m.ncols() {
            if !m[(r, c)].is_finite() {
                return Some((r, c));
            }
        }
    }
    None
}
