//! Learning, modulating and interpolating DMPs on the latent trajectories of a fitted model:
//! the operations the pipeline and every experiment of the paper are built from.
//!
//! Time convention: every demonstrated sequence is parametrised by normalised time
//! $t_i = i/(T-1) \in [0, 1]$, so a DMP learned on one sequence and modulated to another
//! compares sample by sample (the demonstrations were resampled to a common length; the paper does
//! the same). Only $z_0$ and $g$ are modulated; $\tau$ stays the learned one.
//!
//! * *learn*: the DMP is learned on the latent trajectory of one sequence;
//! * *modulate*: $z_0$, $g$ set to the first and last latent points of another sequence;
//! * *interpolate*: $z_0 = (1-\lambda) z_0^{(a)} + \lambda z_0^{(b)}$, likewise $g$.

use crate::dmp::{Dmp, DmpParams, Modulation};
use crate::eval::nmse_per_dim;
use crate::latent::LatentModel;
use crate::sequences::Sequences;
use nalgebra::{DMatrix, DVector};

use super::PipelineError;

/// Normalised sample times $i/(T-1)$.
pub fn unit_times(t: usize) -> Vec<f64> {
    let d = (t.max(2) - 1) as f64;
    (0..t).map(|i| i as f64 / d).collect()
}

/// Learn a DMP on a trajectory (`T × d`) sampled at normalised times.
pub fn learn(params: &DmpParams, traj: &DMatrix<f64>) -> Result<Dmp, PipelineError> {
    Ok(Dmp::learn(params, &unit_times(traj.nrows()), traj)?)
}

/// Generate `n` samples from `dmp` with start `z0` and goal `g` over the learned duration.
pub fn generate(
    dmp: &Dmp,
    z0: &DVector<f64>,
    g: &DVector<f64>,
    n: usize,
) -> Result<DMatrix<f64>, PipelineError> {
    let m = Modulation::default()
        .with_start(z0.as_slice().to_vec())
        .with_goal(g.as_slice().to_vec());
    Ok(dmp.generate(&m, n)?.pos)
}

/// First and last rows of a trajectory.
pub fn endpoints(traj: &DMatrix<f64>) -> (DVector<f64>, DVector<f64>) {
    let last = traj.nrows() - 1;
    (
        traj.row(0).transpose().into_owned(),
        traj.row(last).transpose().into_owned(),
    )
}

/// Linear interpolation $(1-\lambda) a + \lambda b$.
pub fn lerp(a: &DVector<f64>, b: &DVector<f64>, lambda: f64) -> DVector<f64> {
    a * (1.0 - lambda) + b * lambda
}

/// Per-dimension errors of the paper's three measures, pooled over sequences and pairs.
#[derive(Debug, Clone, Default)]
pub struct ModulationErrors {
    /// Reconstruction error $e_r$ per data dimension (all training points).
    pub e_r: Vec<f64>,
    /// Latent-space modulation error $e_m^{LS}$, per latent dimension and ordered pair.
    pub e_m_ls: Vec<f64>,
    /// Joint-space modulation error $e_m^{JS}$, per data dimension and ordered pair.
    pub e_m_js: Vec<f64>,
    /// Generated latent trajectories: `(learned on, modulated to, trajectory)`.
    pub generated: Vec<(usize, usize, DMatrix<f64>)>,
}

/// The paper's errors of a latent model on its own training sequences: a DMP learned on
/// each sequence in turn (or only on `learn_on`), modulated to every other sequence.
///
/// `data_var` and `mask` normalise joint-space errors (variance of every data dimension
/// over the training set, and which dimensions are not constant).
pub fn modulation_errors(
    model: &dyn LatentModel,
    seqs: &Sequences,
    params: &DmpParams,
    data_var: &DVector<f64>,
    mask: &[bool],
    learn_on: Option<usize>,
) -> Result<ModulationErrors, PipelineError> {
    let z = model.latent_points();
    let recon = model.map_to_data(z)?;
    let e_r = nmse_per_dim(&recon, seqs.y(), data_var, Some(mask))?;
    let latent_var = crate::eval::column_variance(z);
    let latent_mask = vec![true; z.ncols()];
    let mut out = ModulationErrors {
        e_r,
        ..Default::default()
    };
    let learners: Vec<usize> = match learn_on {
        Some(i) => vec![i],
        None => (0..seqs.n_seq()).collect(),
    };
    for &i in &learners {
        let zi = seqs.split_rows(z, i);
        let dmp = learn(params, &zi)?;
        for j in 0..seqs.n_seq() {
            if j == i {
                continue;
            }
            let zj = seqs.split_rows(z, j);
            let (z0, g) = endpoints(&zj);
            let gen_z = generate(&dmp, &z0, &g, zj.nrows())?;
            out.e_m_ls
                .extend(nmse_per_dim(&gen_z, &zj, &latent_var, Some(&latent_mask))?);
            let gen_y = model.map_to_data(&gen_z)?;
            out.e_m_js.extend(nmse_per_dim(
                &gen_y,
                &seqs.sequence(j),
                data_var,
                Some(mask),
            )?);
            out.generated.push((i, j, gen_z));
        }
    }
    Ok(out)
}
