//! JSON files of learned DMPs.
//!
//! A file is one JSON object with a `format_version` field ([`FORMAT_VERSION`]), the
//! parameters, the weights (`n × d`, nalgebra's serde layout) and the demonstrated start,
//! goal, range, scaling, start velocity (normalised time) and rate $\tau^*$. The basis is
//! recomputed from the parameters on load; the response cache is not stored. Loading checks
//! the version first ([`DmpError::VersionMismatch`]) and then every invariant (lengths,
//! finiteness, validated parameters) as [`DmpError::Format`].
//!
//! # References
//! * serde data model, <https://serde.rs/data-model.html>.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::{Basis, Dmp, DmpError, DmpParams, Scaling, response::ResponseCache};

/// Version of the JSON layouts written and read by this library: DMP files and model files
/// ([`LatentDmpModel`](crate::pipeline::LatentDmpModel)) carry it as `format_version`.
pub const FORMAT_VERSION: u32 = 1;

/// The serialised layout of a [`Dmp`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct DmpFile {
    format_version: u32,
    params: DmpParams,
    tau: f64,
    start: Vec<f64>,
    goal: Vec<f64>,
    range: Vec<f64>,
    scaling: Vec<Scaling>,
    start_velocity: Vec<f64>,
    weights: DMatrix<f64>,
}

impl From<Dmp> for DmpFile {
    fn from(d: Dmp) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            params: d.params,
            tau: d.tau,
            start: d.start,
            goal: d.goal,
            range: d.range,
            scaling: d.scaling,
            start_velocity: d.start_velocity,
            weights: d.weights,
        }
    }
}

impl TryFrom<DmpFile> for Dmp {
    type Error = DmpError;

    fn try_from(f: DmpFile) -> Result<Self, DmpError> {
        if f.format_version != FORMAT_VERSION {
            return Err(DmpError::VersionMismatch {
                found: Some(u64::from(f.format_version)),
                expected: FORMAT_VERSION,
            });
        }
        let bad = |message: String| Err(DmpError::Format { message });
        if let Err(e) = f.params.validate() {
            return bad(format!("params: {e}"));
        }
        let d = f.start.len();
        if d == 0 {
            return bad("no dimensions".into());
        }
        for (name, len) in [
            ("goal", f.goal.len()),
            ("range", f.range.len()),
            ("scaling", f.scaling.len()),
            ("start_velocity", f.start_velocity.len()),
        ] {
            if len != d {
                return bad(format!("{name} has {len} entries, start has {d}"));
            }
        }
        if f.weights.shape() != (f.params.n_basis, d) {
            return bad(format!(
                "weights are {}x{}, expected {}x{d}",
                f.weights.nrows(),
                f.weights.ncols(),
                f.params.n_basis
            ));
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(f.tau.is_finite() && f.tau > 0.0) {
            return bad(format!("tau = {} is not a finite rate > 0", f.tau));
        }
        for (name, v) in [
            ("start", &f.start[..]),
            ("goal", &f.goal[..]),
            ("range", &f.range[..]),
            ("start_velocity", &f.start_velocity[..]),
            ("weights", f.weights.as_slice()),
        ] {
            if !finite(v) {
                return bad(format!("{name} has a non-finite entry"));
            }
        }
        let table_i = f.params.formulation == super::Formulation::TableI;
        for j in 0..d {
            if table_i && f.scaling[j] == Scaling::Gap && f.goal[j] == f.start[j] {
                return bad(format!("dimension {j} has the gap scaling but g* = z0*"));
            }
        }
        Ok(Dmp {
            basis: Basis::new(&f.params),
            params: f.params,
            weights: f.weights,
            start: f.start,
            goal: f.goal,
            range: f.range,
            scaling: f.scaling,
            start_velocity: f.start_velocity,
            tau: f.tau,
            cache: ResponseCache::default(),
        })
    }
}

impl Dmp {
    /// Serialise to pretty JSON (with `format_version`).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(10, 2, |k, j| (k * (j + 1)) as f64);
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// let json = dmp.to_json().unwrap();
    /// let back = Dmp::from_json(&json).unwrap();
    /// assert_eq!(back.weights(), dmp.weights());
    /// ```
    pub fn to_json(&self) -> Result<String, DmpError> {
        serde_json::to_string_pretty(self).map_err(|e| DmpError::Format {
            message: e.to_string(),
        })
    }

    /// Load from JSON written by [`Dmp::to_json`]; a file of another `format_version` is a
    /// [`DmpError::VersionMismatch`].
    pub fn from_json(json: &str) -> Result<Self, DmpError> {
        let value: serde_json::Value =
            serde_json::from_str(json).map_err(|e| DmpError::Format {
                message: format!("line {}, column {}: {e}", e.line(), e.column()),
            })?;
        crate::json::check_matrix_shapes(&value).map_err(|message| DmpError::Format { message })?;
        let found = value.get("format_version").and_then(|v| v.as_u64());
        if found != Some(u64::from(FORMAT_VERSION)) {
            return Err(DmpError::VersionMismatch {
                found,
                expected: FORMAT_VERSION,
            });
        }
        let file: DmpFile = serde_json::from_value(value).map_err(|e| DmpError::Format {
            message: e.to_string(),
        })?;
        Dmp::try_from(file)
    }
}
