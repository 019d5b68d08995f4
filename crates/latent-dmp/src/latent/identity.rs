//! The identity "latent model": latent space = data space. It lets joint-space DMPs (the
//! paper's baseline without dimensionality reduction) run through the same code as every
//! latent model.

use super::{
    LatentError, LatentModel, MapWorkspace, Method, ProjectionOptions, check_latent_points,
    check_poses, shape_output,
};
use crate::sequences::Sequences;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Latent points are the data themselves; the generative mapping is the identity.
///
/// # Example
/// ```
/// use latent_dmp::latent::{identity::Identity, LatentModel};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let seqs = Sequences::new(&[DMatrix::from_element(3, 2, 1.0)]).unwrap();
/// let m = Identity::fit(&seqs);
/// assert_eq!(m.map_to_data(m.latent_points()).unwrap(), *seqs.y());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identity {
    y: DMatrix<f64>,
}

impl Identity {
    /// Shapes and values of a deserialised model (see `AnyModel::check_consistency`).
    pub(crate) fn check_consistency(&self) -> Result<(), String> {
        super::error::expect_finite("training data", self.y.as_slice())
    }

    /// The method: [`Method::Joint`].
    pub fn method(&self) -> Method {
        Method::Joint
    }

    /// "Fit" on the training sequences.
    pub fn fit(seqs: &Sequences) -> Self {
        Self {
            y: seqs.y().clone(),
        }
    }
}

impl LatentModel for Identity {
    fn name(&self) -> &'static str {
        Method::Joint.name()
    }
    fn latent_dim(&self) -> usize {
        self.y.ncols()
    }
    fn data_dim(&self) -> usize {
        self.y.ncols()
    }
    fn latent_points(&self) -> &DMatrix<f64> {
        &self.y
    }
    fn map_into(
        &self,
        z: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        _work: &mut MapWorkspace,
    ) -> Result<(), LatentError> {
        check_latent_points(self, z)?;
        shape_output(out, z.nrows(), z.ncols());
        out.copy_from(z);
        Ok(())
    }

    /// The poses themselves.
    fn project(
        &self,
        y: &DMatrix<f64>,
        _opts: &ProjectionOptions,
    ) -> Result<DMatrix<f64>, LatentError> {
        check_poses(self, y)?;
        Ok(y.clone())
    }

    fn projection_kind(&self) -> &'static str {
        "identity"
    }
}
