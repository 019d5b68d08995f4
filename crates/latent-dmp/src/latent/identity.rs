//! The identity "latent model": latent space = data space. It lets joint-space DMPs (the
//! paper's baseline without dimensionality reduction) run through the same code as every
//! latent model.

use super::{LatentModel, Method};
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
/// assert_eq!(m.map_to_data(m.latent_points()), *seqs.y());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identity {
    y: DMatrix<f64>,
}

impl Identity {
    /// Shapes and values of a deserialised model (see `AnyModel::check_consistency`).
    pub(crate) fn check_consistency(&self) -> Result<(), String> {
        super::fit::expect_finite("training data", self.y.as_slice())
    }

    /// "Fit" on the training sequences.
    pub fn fit(seqs: &Sequences) -> Self {
        Self {
            y: seqs.y().clone(),
        }
    }
}

impl LatentModel for Identity {
    fn method(&self) -> Method {
        Method::Joint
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
    fn map_to_data(&self, z: &DMatrix<f64>) -> DMatrix<f64> {
        z.clone()
    }
}
