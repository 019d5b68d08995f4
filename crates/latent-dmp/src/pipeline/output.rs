//! Writing generated movements: CSV or NPY joint trajectories, AMC motion for an ASF
//! skeleton, BVH motion for an ASF skeleton or a BVH hierarchy, chosen by the file
//! extension.
//!
//! Every movement is converted before anything is written, and every file is written
//! atomically ([`crate::fsio`]): an error never leaves a partial file. `latent-dmp generate`
//! and the Python package write through these functions, so both give identical files.

use super::{Body, LatentDmpModel, PipelineError};
use crate::data::trajectory::{write_trajectory_csv_to, write_trajectory_npy_to};
use crate::data::{AmcWriteOptions, Bvh, DataError, Motion, write_amc, write_bvh};
use nalgebra::DMatrix;
use std::path::Path;

/// Movement file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MovementFormat {
    /// Comma-separated values with a header row of channel names.
    Csv,
    /// NumPy `.npy` (float64, `n × D`).
    Npy,
    /// ASF/AMC motion (needs an ASF skeleton).
    Amc,
    /// BVH motion (needs an ASF skeleton or a BVH hierarchy).
    Bvh,
}

impl MovementFormat {
    /// The format of a file name's extension (case-insensitive).
    ///
    /// # Errors
    /// An extension other than `.csv`, `.npy`, `.amc`, `.bvh`.
    ///
    /// ```
    /// use latent_dmp::pipeline::MovementFormat;
    /// assert_eq!(MovementFormat::of_path("a/b.BVH".as_ref()).unwrap(), MovementFormat::Bvh);
    /// assert!(MovementFormat::of_path("x.txt".as_ref()).is_err());
    /// ```
    pub fn of_path(p: &Path) -> Result<Self, PipelineError> {
        let ext = p
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        Ok(match ext.as_str() {
            "csv" => Self::Csv,
            "npy" => Self::Npy,
            "amc" => Self::Amc,
            "bvh" => Self::Bvh,
            other => {
                return Err(DataError::Invalid(format!(
                    "{}: unknown output format '.{other}'; expected .csv, .npy, .amc or .bvh",
                    p.display()
                ))
                .into());
            }
        })
    }
}

/// A movement converted for its format, ready to write.
#[derive(Debug, Clone)]
pub enum Converted<'a> {
    /// Poses as they are, for CSV.
    Csv(&'a DMatrix<f64>),
    /// Poses as they are, for NPY.
    Npy(&'a DMatrix<f64>),
    /// ASF motion.
    Amc(Motion),
    /// BVH motion.
    Bvh(Bvh),
}

/// Convert poses (`n × D`, one per row) with frame time `frame_time` seconds for `format`.
///
/// # Errors
/// Poses of another dimension than the model's, a body that cannot hold the format
/// (AMC needs an ASF skeleton; BVH a skeleton or hierarchy), an invalid frame time.
pub fn convert<'a>(
    model: &LatentDmpModel,
    poses: &'a DMatrix<f64>,
    frame_time: f64,
    format: MovementFormat,
) -> Result<Converted<'a>, PipelineError> {
    if poses.ncols() != model.data_dim() {
        return Err(PipelineError::Shape {
            what: "poses to write (columns)".into(),
            expected: model.data_dim(),
            found: poses.ncols(),
        });
    }
    Ok(match format {
        MovementFormat::Csv => Converted::Csv(poses),
        MovementFormat::Npy => Converted::Npy(poses),
        MovementFormat::Amc => Converted::Amc(model.body.motion(poses)?),
        MovementFormat::Bvh => Converted::Bvh(model.body.bvh(poses, frame_time)?),
    })
}

/// Write a converted movement atomically to `path`.
///
/// # Errors
/// I/O errors (naming the file).
pub fn write_converted(
    model: &LatentDmpModel,
    movement: &Converted<'_>,
    path: &Path,
) -> Result<(), PipelineError> {
    let name = path.display().to_string();
    let io = |e: std::io::Error| DataError::Io {
        file: name.clone(),
        source: e,
    };
    let res = crate::fsio::write_atomic_with(path, |w| -> Result<(), WriteError> {
        match movement {
            Converted::Npy(p) => write_trajectory_npy_to(w, p, &name)?,
            Converted::Csv(p) => write_trajectory_csv_to(w, p, Some(&model.channel_names), &name)?,
            Converted::Amc(motion) => {
                let Body::Asf { skeleton, .. } = &model.body else {
                    return Err(WriteError::Data(DataError::Invalid(
                        "an AMC file needs an ASF skeleton".into(),
                    )));
                };
                write_amc(w, skeleton, motion, AmcWriteOptions::default(), &name)?
            }
            Converted::Bvh(bvh) => write_bvh(w, bvh, &name)?,
        }
        Ok(())
    });
    match res {
        Ok(()) => Ok(()),
        Err(WriteError::Io(e)) => Err(io(e).into()),
        Err(WriteError::Data(e)) => Err(e.into()),
    }
}

/// Write poses (`n × D`) with frame time `frame_time` seconds to `path`, in the format of its
/// extension (see the [module docs](self)).
///
/// # Errors
/// Those of [`MovementFormat::of_path`], [`convert`] and [`write_converted`].
///
/// # Example
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::{write_movement, LatentDmpModel, ModelMeta, Request};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 2, |i, j| (s as f64 + 1.0) * (i as f64 / 9.0).powi(j as i32 + 1)))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let g = model.generate(&Request::interpolate(0, 1, 0.5), 10).unwrap();
/// let dir = tempfile::tempdir().unwrap();
/// write_movement(&model, &g.joints, g.frame_time, &dir.path().join("mid.csv")).unwrap();
/// // No skeleton: BVH is a clear error and no file is left.
/// assert!(write_movement(&model, &g.joints, g.frame_time, &dir.path().join("mid.bvh")).is_err());
/// assert!(!dir.path().join("mid.bvh").exists());
/// ```
pub fn write_movement(
    model: &LatentDmpModel,
    poses: &DMatrix<f64>,
    frame_time: f64,
    path: &Path,
) -> Result<(), PipelineError> {
    let format = MovementFormat::of_path(path)?;
    let movement = convert(model, poses, frame_time, format)?;
    write_converted(model, &movement, path)
}

/// Error of the writer closure: I/O of the temporary file, or the format writer.
#[derive(Debug)]
enum WriteError {
    Io(std::io::Error),
    Data(DataError),
}

impl From<std::io::Error> for WriteError {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}

impl From<DataError> for WriteError {
    fn from(e: DataError) -> Self {
        Self::Data(e)
    }
}
