//! Many modulations at once.
//!
//! All modulations of one call share the cached RK4 responses of [`super::response`] (the
//! basis evaluations at every node, and the shape responses $G W$ of every dimension), so
//! each extra movement costs $O(N d)$.
//!
//! # References
//! * See [`super::response`].

use super::integrate::check_samples;
use super::{Dmp, DmpError, Modulation, Trajectory};

impl Dmp {
    /// Generate `n` samples for each modulation, in order. Every modulation is checked before
    /// anything is generated.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams, Modulation};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(20, 1, |k, _| (k as f64 / 19.0).powi(2));
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// let mods: Vec<Modulation> =
    ///     (1..=4).map(|k| Modulation::default().with_goal(vec![k as f64])).collect();
    /// let out = dmp.generate_batch(&mods, 33).unwrap();
    /// assert_eq!(out.len(), 4);
    /// assert_eq!(out[2].pos, dmp.generate(&mods[2], 33).unwrap().pos);
    /// ```
    pub fn generate_batch(
        &self,
        mods: &[Modulation],
        n: usize,
    ) -> Result<Vec<Trajectory>, DmpError> {
        let mut out = Vec::new();
        self.generate_batch_into(mods, n, &mut out)?;
        Ok(out)
    }

    /// As [`Dmp::generate_batch`], reusing the trajectories in `out` (resized to
    /// `mods.len()`).
    pub fn generate_batch_into(
        &self,
        mods: &[Modulation],
        n: usize,
        out: &mut Vec<Trajectory>,
    ) -> Result<(), DmpError> {
        check_samples(n)?;
        let taus = mods
            .iter()
            .map(|m| self.check_modulation(m))
            .collect::<Result<Vec<f64>, DmpError>>()?;
        let r = self.response(n);
        out.resize_with(mods.len(), Trajectory::default);
        for ((m, tau), tr) in mods.iter().zip(taus).zip(out.iter_mut()) {
            self.combine(&r, m, tau, tr);
        }
        Ok(())
    }
}
