//! The generative mapping of one latent point and its velocity, for control loops.
//!
//! Every mapping of the models is a weighted sum of a few fixed rows, with weights
//! ("features") $b(z) \in \mathbb R^{n_b}$ that depend on the latent point:
//!
//! $$y(z) = c + W^\top b(z), \qquad \dot y = J(z)\,\dot z = W^\top \big(\nabla b(z)\,\dot
//!   z\big),$$
//!
//! so one pass over the $n_b \times D$ rows gives both the pose and the joint velocity
//! (two multiply–adds per entry, vectorised with the wider instruction sets the CPU has).
//! Only $\nabla b\,\dot z$ is formed, never the $D \times q$ Jacobian.
//!
//! | model | $b_i(z)$ | $(\nabla b\,\dot z)_i$ | $W$, $c$ |
//! |---|---|---|---|
//! | GPLVM family (posterior mean) | $k(z, x_i) = \sigma_f^2 e^{-\gamma r_i^2/2} + \sigma_b^2$ | $-\gamma\,\sigma_f^2 e^{-\gamma r_i^2/2}\,(z - x_i)^\top\dot z$ | $\alpha = K^{-1}(Y - \mathbf 1\bar y^\top)$, $\bar y$ |
//! | sparse GPLVM | the same on the inducing inputs $x_u$ | the same | $\alpha_u$ of its posterior on $x_u$ |
//! | PCA | $w_k z_k$ ($w_k = \sqrt{\lambda_k}$ when whitened, else 1) | $w_k \dot z_k$ | components, mean |
//! | GTM | $\phi_m = e^{-\lVert z - \mu_m\rVert^2/2\sigma^2}$, and 1 (bias) | $-\phi_m (z - \mu_m)^\top\dot z/\sigma^2$, 0 | $W$, 0 |
//! | UKR | $w_i = K_i/\sum_j K_j$, $K_i = e^{-\lVert z - x_i\rVert^2/2}$ | $w_i(g_i - \sum_j w_j g_j)$, $g_i = -(z - x_i)^\top \dot z$ | $Y$, 0 |
//! | joint space | $z$ | $\dot z$ | $I$, 0 |
//!
//! with $r_i = \lVert z - x_i\rVert$. All Jacobians are analytic (tested against central
//! differences). UKR weights are computed relative to the nearest training point, as in
//! [`Ukr::weights`](crate::latent::ukr::Ukr::weights), so they never underflow to 0/0.
//!
//! # References
//! * C. E. Rasmussen, C. K. I. Williams, *Gaussian Processes for Machine Learning*, MIT
//!   Press 2006, eq. (2.25) (the posterior mean) and §9.4 (derivatives of GPs).
//! * C. M. Bishop, M. Svensén, C. K. I. Williams, "GTM: the generative topographic mapping",
//!   Neural Computation 10, 1998.
//! * P. Meinicke, S. Klanke, R. Memisevic, H. Ritter, "Principal surfaces from unsupervised
//!   kernel regression", IEEE TPAMI 27, 2005.

use super::{LatentDmpModel, PipelineError};
use crate::latent::LatentModel;
use crate::latent::fit::AnyModel;
use nalgebra::DMatrix;

/// How the features $b(z)$ are computed.
#[derive(Debug, Clone)]
enum Features {
    /// RBF + bias kernel on `x` (`n_b × q`, row-major).
    Gp {
        x: Vec<f64>,
        rbf_variance: f64,
        inverse_width: f64,
        bias_variance: f64,
    },
    /// $w_k z_k$.
    Linear { scale: Vec<f64> },
    /// Gaussian RBFs on `centres` (`M × 2`, row-major) with variance `variance`, and a bias.
    Gtm { centres: Vec<f64>, variance: f64 },
    /// Nadaraya–Watson weights on `x` (`N × q`, row-major).
    Ukr { x: Vec<f64> },
    /// $y = z$.
    Identity,
}

/// The mapping of one latent point and its velocity to a pose and a joint velocity, owning
/// its data and scratch buffers (see the [module docs](self)); [`PoseMap::map`] allocates
/// nothing.
///
/// # Example
/// ```
/// use latent_dmp::latent::{fit::FitSpec, LatentModel, Method};
/// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, PoseMap};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 3, |i, j| (1.0 + s as f64) * (i as f64 / 9.0 + j as f64).sin()))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { max_iterations: 20, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let mut map = PoseMap::new(&model).unwrap();
/// let z = model.demos[0].z0.clone();
/// let (mut y, mut ydot) = (vec![0.0; 3], vec![0.0; 3]);
/// map.map(&z, &[0.0, 0.0], &mut y, &mut ydot).unwrap();
/// let reference = model.latent.map_to_data(&DMatrix::from_row_slice(1, 2, &z)).unwrap();
/// assert!((y[1] - reference[(0, 1)]).abs() < 1e-12 && ydot == vec![0.0; 3]);
/// ```
#[derive(Debug, Clone)]
pub struct PoseMap {
    features: Features,
    q: usize,
    d: usize,
    /// $W$, `n_b × D`, row-major (row $i$ multiplies $b_i$).
    rows: Vec<f64>,
    offset: Vec<f64>,
    b: Vec<f64>,
    db: Vec<f64>,
    /// $\nabla b$, `n_b × q` row-major, for [`PoseMap::jacobian_rows`].
    grad: Vec<f64>,
    /// Pose-sized scratch of the directional fallback of [`PoseMap::jacobian_rows`].
    y_scratch: Vec<f64>,
    yd_scratch: Vec<f64>,
    unit: Vec<f64>,
    /// Channels selected by [`PoseMap::select_channels`] (empty: none).
    sel_channels: Vec<usize>,
    /// Their entries of $W$, `n_b × |C|` row-major.
    sel_rows: Vec<f64>,
    /// Accumulator of the selected rows of $J_y$, `q × |C|` row-major.
    sel_acc: Vec<f64>,
}

/// Row-major copy of a column-major matrix.
fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

impl PoseMap {
    /// The mapping of `model`'s latent model (for sparse models: through their posterior on
    /// the inducing inputs).
    ///
    /// # Errors
    /// The sparse posterior could not be formed.
    pub fn new(model: &LatentDmpModel) -> Result<Self, PipelineError> {
        let (q, d) = (model.latent.latent_dim(), model.latent.data_dim());
        let gp = |post: &crate::gp::GpPosterior| {
            let p = post.params();
            (
                Features::Gp {
                    x: row_major(post.inputs()),
                    rbf_variance: p.rbf_variance,
                    inverse_width: p.inverse_width,
                    bias_variance: p.bias_variance,
                },
                row_major(post.alpha()),
                post.output_mean().as_slice().to_vec(),
            )
        };
        let (features, rows, offset) = match &model.latent {
            AnyModel::Gplvm(m) => gp(m.posterior()),
            AnyModel::SparseGplvm(m) => gp(&m.posterior()?),
            AnyModel::Pca(m) => {
                let scale = (0..q)
                    .map(|k| {
                        if m.params().whiten {
                            m.eigenvalues()[k].sqrt()
                        } else {
                            1.0
                        }
                    })
                    .collect();
                // Column-major D × q components: column k is row k of W.
                (
                    Features::Linear { scale },
                    m.components().as_slice().to_vec(),
                    m.mean().as_slice().to_vec(),
                )
            }
            AnyModel::Gtm(m) => (
                Features::Gtm {
                    centres: row_major(m.rbf_centres()),
                    variance: m.rbf_variance(),
                },
                row_major(m.weights()),
                vec![0.0; d],
            ),
            AnyModel::Ukr(m) => (
                Features::Ukr {
                    x: row_major(m.latent_points()),
                },
                row_major(m.training_data()),
                vec![0.0; d],
            ),
            AnyModel::Identity(_) => (Features::Identity, Vec::new(), vec![0.0; d]),
        };
        let nb = if matches!(features, Features::Identity) {
            0
        } else {
            rows.len() / d.max(1)
        };
        Ok(Self {
            features,
            q,
            d,
            rows,
            offset,
            b: vec![0.0; nb],
            db: vec![0.0; nb],
            grad: vec![0.0; nb * q],
            y_scratch: vec![0.0; d],
            yd_scratch: vec![0.0; d],
            unit: vec![0.0; q],
            sel_channels: Vec::new(),
            sel_rows: Vec::new(),
            sel_acc: Vec::new(),
        })
    }

    /// Keep a contiguous copy of the entries of $W$ on `channels`, so that
    /// [`PoseMap::jacobian_rows`] for exactly these channels (a task point's, called every
    /// control step) reads $n_b \times |C|$ contiguous numbers instead of gathering them
    /// from the $n_b \times D$ rows; the result is the same, bit for bit (the same products
    /// summed in the same order). Allocates; replaces an earlier selection.
    ///
    /// # Errors
    /// [`PipelineError::Shape`] for a channel ≥ $D$.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::fit::FitSpec;
    /// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, PoseMap};
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let demos: Vec<DMatrix<f64>> = (0..2)
    ///     .map(|s| DMatrix::from_fn(10, 4, |i, j| (1.0 + s as f64) * (i as f64 / 9.0 + j as f64).sin()))
    ///     .collect();
    /// let seqs = Sequences::new(&demos).unwrap();
    /// let spec = FitSpec { max_iterations: 20, ..FitSpec::default() };
    /// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
    /// let mut map = PoseMap::new(&model).unwrap();
    /// let z = model.demos[0].z0.clone();
    /// let (mut a, mut b) = (vec![0.0; 4], vec![0.0; 4]);
    /// map.jacobian_rows(&z, &[1, 3], &mut a).unwrap();
    /// map.select_channels(&[1, 3]).unwrap();
    /// map.jacobian_rows(&z, &[1, 3], &mut b).unwrap();
    /// assert_eq!(a, b);
    /// assert!(map.select_channels(&[4]).is_err());
    /// ```
    pub fn select_channels(&mut self, channels: &[usize]) -> Result<(), PipelineError> {
        let (q, d) = (self.q, self.d);
        if let Some(&c) = channels.iter().find(|&&c| c >= d) {
            return Err(PipelineError::Shape {
                what: "selected channel".into(),
                expected: d,
                found: c,
            });
        }
        self.sel_channels = channels.to_vec();
        self.sel_rows = if d == 0 {
            Vec::new()
        } else {
            self.rows
                .chunks_exact(d)
                .flat_map(|row| channels.iter().map(move |&c| row[c]))
                .collect()
        };
        self.sel_acc = vec![0.0; q * channels.len()];
        Ok(())
    }

    /// Rows `channels` of the decoder's Jacobian $J_y = \partial y/\partial z$ at `z`:
    /// `out[i * q + k]` $= \partial y_{c_i}/\partial z_k$ for $c_i$ = `channels[i]`
    /// (`out` of length `channels.len()` × $q$). For the GPLVM family, PCA and joint
    /// space the feature gradient $\nabla b$ is formed once and combined on the given
    /// channels only ($n_b \times |C| \times q$ multiply–adds, against $2 n_b D q$ for $q$
    /// directional derivatives over all channels); GTM and UKR take the directional
    /// derivatives. Allocates nothing.
    ///
    /// # Errors
    /// [`PipelineError::Shape`] for `z` or `out` of the wrong length, a channel ≥ $D$.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::latent::{fit::FitSpec, Method};
    /// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, PoseMap};
    /// use latent_dmp::Sequences;
    /// use nalgebra::DMatrix;
    /// let demos: Vec<DMatrix<f64>> = (0..2)
    ///     .map(|s| DMatrix::from_fn(10, 3, |i, j| (1.0 + s as f64) * (i as f64 / 9.0 + j as f64).sin()))
    ///     .collect();
    /// let seqs = Sequences::new(&demos).unwrap();
    /// let spec = FitSpec { max_iterations: 20, ..FitSpec::default() };
    /// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
    /// let mut map = PoseMap::new(&model).unwrap();
    /// let z = model.demos[0].z0.clone();
    /// let mut rows = vec![0.0; 2];
    /// map.jacobian_rows(&z, &[2], &mut rows).unwrap();
    /// let (mut y, mut yd) = (vec![0.0; 3], vec![0.0; 3]);
    /// map.map(&z, &[1.0, 0.0], &mut y, &mut yd).unwrap();
    /// assert!((rows[0] - yd[2]).abs() < 1e-12);
    /// ```
    pub fn jacobian_rows(
        &mut self,
        z: &[f64],
        channels: &[usize],
        out: &mut [f64],
    ) -> Result<(), PipelineError> {
        let (q, d) = (self.q, self.d);
        for (what, expected, found) in [
            ("latent point", q, z.len()),
            ("Jacobian rows buffer", channels.len() * q, out.len()),
        ] {
            if expected != found {
                return Err(PipelineError::Shape {
                    what: what.into(),
                    expected,
                    found,
                });
            }
        }
        if let Some(&c) = channels.iter().find(|&&c| c >= d) {
            return Err(PipelineError::Shape {
                what: "Jacobian channel".into(),
                expected: d,
                found: c,
            });
        }
        match &self.features {
            Features::Identity => {
                out.fill(0.0);
                for (i, &c) in channels.iter().enumerate() {
                    out[i * q + c] = 1.0;
                }
                return Ok(());
            }
            Features::Gp {
                x,
                rbf_variance,
                inverse_width,
                ..
            } => {
                // Differences and squared distances, the kernel factors in one vectorisable
                // pass (in `b`, scratch here), then the gradient rows.
                for ((xi, g), r2) in x
                    .chunks_exact(q)
                    .zip(self.grad.chunks_exact_mut(q))
                    .zip(self.b.iter_mut())
                {
                    let mut a = 0.0;
                    for k in 0..q {
                        let t = z[k] - xi[k];
                        g[k] = t;
                        a += t * t;
                    }
                    *r2 = a;
                }
                gp_gradient_factors(&mut self.b, *rbf_variance, *inverse_width);
                for (g, &e) in self.grad.chunks_exact_mut(q).zip(&self.b) {
                    for gk in g.iter_mut() {
                        *gk *= e;
                    }
                }
            }
            Features::Linear { scale } => {
                self.grad.fill(0.0);
                for (k, s) in scale.iter().enumerate() {
                    self.grad[k * q + k] = *s;
                }
            }
            Features::Gtm { .. } | Features::Ukr { .. } => {
                for k in 0..q {
                    self.unit.fill(0.0);
                    self.unit[k] = 1.0;
                    let unit = std::mem::take(&mut self.unit);
                    let (mut ys, mut yds) = (
                        std::mem::take(&mut self.y_scratch),
                        std::mem::take(&mut self.yd_scratch),
                    );
                    let r = self.map(z, &unit, &mut ys, &mut yds);
                    for (i, &ch) in channels.iter().enumerate() {
                        out[i * q + k] = yds[ch];
                    }
                    self.unit = unit;
                    self.y_scratch = ys;
                    self.yd_scratch = yds;
                    r?;
                }
                return Ok(());
            }
        }
        let nc = channels.len();
        if nc > 0 && self.sel_channels == channels {
            // The selected channels: contiguous rows, accumulated per latent dimension.
            accumulate_rows(&self.sel_rows, &self.grad, &mut self.sel_acc, nc, q);
            for (i, o) in out.chunks_exact_mut(q).enumerate() {
                for (k, v) in o.iter_mut().enumerate() {
                    *v = self.sel_acc[k * nc + i];
                }
            }
            return Ok(());
        }
        out.fill(0.0);
        for (row, g) in self.rows.chunks_exact(d).zip(self.grad.chunks_exact(q)) {
            for (i, &ch) in channels.iter().enumerate() {
                let w = row[ch];
                let o = &mut out[i * q..(i + 1) * q];
                for k in 0..q {
                    o[k] += w * g[k];
                }
            }
        }
        Ok(())
    }

    /// Latent dimension $q$.
    pub fn latent_dim(&self) -> usize {
        self.q
    }

    /// Pose dimension $D$.
    pub fn data_dim(&self) -> usize {
        self.d
    }

    /// Pose $y(z)$ into `y` and joint velocity $J(z)\dot z$ into `ydot` (both length $D$)
    /// for the latent point `z` and latent velocity `zdot` (length $q$).
    ///
    /// # Errors
    /// [`PipelineError::Shape`] for a wrong length; the outputs are then untouched.
    pub fn map(
        &mut self,
        z: &[f64],
        zdot: &[f64],
        y: &mut [f64],
        ydot: &mut [f64],
    ) -> Result<(), PipelineError> {
        for (what, expected, found) in [
            ("latent point", self.q, z.len()),
            ("latent velocity", self.q, zdot.len()),
            ("pose buffer", self.d, y.len()),
            ("joint velocity buffer", self.d, ydot.len()),
        ] {
            if expected != found {
                return Err(PipelineError::Shape {
                    what: what.into(),
                    expected,
                    found,
                });
            }
        }
        let q = self.q;
        match &self.features {
            Features::Identity => {
                y.copy_from_slice(z);
                ydot.copy_from_slice(zdot);
                return Ok(());
            }
            Features::Gp {
                x,
                rbf_variance,
                inverse_width,
                bias_variance,
            } => {
                // Squared distances and directional terms first, then the kernel values in
                // one vectorisable pass.
                distances(x, z, zdot, &mut self.b, &mut self.db);
                gp_features(
                    &mut self.b,
                    &mut self.db,
                    *rbf_variance,
                    *inverse_width,
                    *bias_variance,
                );
            }
            Features::Linear { scale } => {
                for k in 0..q {
                    self.b[k] = scale[k] * z[k];
                    self.db[k] = scale[k] * zdot[k];
                }
            }
            Features::Gtm { centres, variance } => {
                let m = centres.len() / 2;
                for (c, (b, db)) in centres
                    .chunks_exact(2)
                    .zip(self.b.iter_mut().zip(self.db.iter_mut()))
                {
                    let (dx, dy) = (z[0] - c[0], z[1] - c[1]);
                    let phi = (-(dx * dx + dy * dy) / (2.0 * variance)).exp();
                    *b = phi;
                    *db = -phi * (dx * zdot[0] + dy * zdot[1]) / variance;
                }
                self.b[m] = 1.0;
                self.db[m] = 0.0;
            }
            Features::Ukr { x } => {
                // b holds squared distances, db the directional terms g_i, first.
                distances(x, z, zdot, &mut self.b, &mut self.db);
                let mut dmin = f64::INFINITY;
                for (b, db) in self.b.iter().zip(&mut self.db) {
                    *db = -*db;
                    dmin = dmin.min(*b);
                }
                let mut sum = 0.0;
                for b in &mut self.b {
                    *b = (-0.5 * (*b - dmin)).exp();
                    sum += *b;
                }
                let mut gbar = 0.0;
                for (b, db) in self.b.iter_mut().zip(&self.db) {
                    *b /= sum;
                    gbar += *b * db;
                }
                for (b, db) in self.b.iter().zip(&mut self.db) {
                    *db = b * (*db - gbar);
                }
            }
        }
        combine(&self.rows, &self.b, &self.db, &self.offset, y, ydot);
        Ok(())
    }

    /// Poses and joint velocities of a sampled latent trajectory: `latent` and `latent_vel`
    /// (`n × q`), results `n × D` each (allocates them).
    ///
    /// # Errors
    /// [`PipelineError::Shape`] for inputs of another width or length.
    pub fn map_rows(
        &mut self,
        latent: &DMatrix<f64>,
        latent_vel: &DMatrix<f64>,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>), PipelineError> {
        if latent.shape() != latent_vel.shape() {
            return Err(PipelineError::Shape {
                what: "latent velocities (rows)".into(),
                expected: latent.nrows(),
                found: latent_vel.nrows(),
            });
        }
        let n = latent.nrows();
        let (mut pos, mut vel) = (DMatrix::zeros(n, self.d), DMatrix::zeros(n, self.d));
        let (mut z, mut zd) = (vec![0.0; latent.ncols()], vec![0.0; latent.ncols()]);
        let (mut y, mut yd) = (vec![0.0; self.d], vec![0.0; self.d]);
        for i in 0..n {
            for k in 0..z.len() {
                z[k] = latent[(i, k)];
                zd[k] = latent_vel[(i, k)];
            }
            self.map(&z, &zd, &mut y, &mut yd)?;
            for j in 0..self.d {
                pos[(i, j)] = y[j];
                vel[(i, j)] = yd[j];
            }
        }
        Ok((pos, vel))
    }
}

/// $r_i^2 = \lVert z - x_i\rVert^2$ into `r2` and $(z - x_i)^\top\dot z$ into `dot`, for the
/// rows $x_i$ of the row-major `x`.
#[inline]
fn distances(x: &[f64], z: &[f64], zdot: &[f64], r2: &mut [f64], dot: &mut [f64]) {
    let q = z.len();
    for ((xi, r), d) in x.chunks_exact(q).zip(r2).zip(dot) {
        let (mut a, mut b) = (0.0, 0.0);
        for k in 0..q {
            let t = z[k] - xi[k];
            a += t * t;
            b += t * zdot[k];
        }
        *r = a;
        *d = b;
    }
}

crate::simd::multiversion! {
    /// GP features from the squared distances in `b` and directional terms in `db`:
    /// $b_i = \sigma_f^2 e^{-\gamma r_i^2/2} + \sigma_b^2$,
    /// $\dot b_i = -\gamma\,\sigma_f^2 e^{-\gamma r_i^2/2}\,(z - x_i)^\top\dot z$.
    fn gp_features(
        b: &mut [f64],
        db: &mut [f64],
        rbf_variance: f64,
        inverse_width: f64,
        bias_variance: f64,
    ) => gp_features_body
}

#[inline(always)]
fn gp_features_body(
    b: &mut [f64],
    db: &mut [f64],
    rbf_variance: f64,
    inverse_width: f64,
    bias_variance: f64,
) {
    let c = -0.5 * inverse_width;
    for (bi, dbi) in b.iter_mut().zip(db.iter_mut()) {
        let k = rbf_variance * crate::gp::exp_nonpositive(c * *bi);
        *bi = k + bias_variance;
        *dbi *= -inverse_width * k;
    }
}

crate::simd::multiversion! {
    /// The factors $-\gamma\,\sigma_f^2 e^{-\gamma r_i^2/2}$ of the GP feature gradient
    /// $\nabla b_i = -\gamma\,\sigma_f^2 e^{-\gamma r_i^2/2}\,(z - x_i)$ from the squared
    /// distances in `r2` (overwritten).
    fn gp_gradient_factors(r2: &mut [f64], rbf_variance: f64, inverse_width: f64) =>
        gp_gradient_factors_body
}

#[inline(always)]
fn gp_gradient_factors_body(r2: &mut [f64], rbf_variance: f64, inverse_width: f64) {
    let c = -0.5 * inverse_width;
    for v in r2.iter_mut() {
        *v = -inverse_width * rbf_variance * crate::gp::exp_nonpositive(c * *v);
    }
}

crate::simd::multiversion! {
    /// `acc[k * nc + i]` $= \sum_n$ `rows[n * nc + i]` `grad[n * q + k]` (the selected rows
    /// of $J_y$, transposed; vectorised across the channels).
    fn accumulate_rows(rows: &[f64], grad: &[f64], acc: &mut [f64], nc: usize, q: usize) =>
        accumulate_rows_body
}

#[inline(always)]
fn accumulate_rows_body(rows: &[f64], grad: &[f64], acc: &mut [f64], nc: usize, q: usize) {
    acc.fill(0.0);
    for (w, g) in rows.chunks_exact(nc).zip(grad.chunks_exact(q)) {
        for (a, &gk) in acc.chunks_exact_mut(nc).zip(g) {
            for (ai, &wi) in a.iter_mut().zip(w) {
                *ai += wi * gk;
            }
        }
    }
}

crate::simd::multiversion! {
    /// $y = c + \sum_i b_i W_i$, $\dot y = \sum_i \dot b_i W_i$ over the rows $W_i$ of the
    /// row-major `rows` (vectorised across the pose dimension).
    fn combine(
        rows: &[f64],
        b: &[f64],
        db: &[f64],
        offset: &[f64],
        y: &mut [f64],
        ydot: &mut [f64],
    ) => combine_body
}

#[inline(always)]
fn combine_body(
    rows: &[f64],
    b: &[f64],
    db: &[f64],
    offset: &[f64],
    y: &mut [f64],
    ydot: &mut [f64],
) {
    let d = y.len();
    y.copy_from_slice(offset);
    ydot.fill(0.0);
    for ((row, bi), dbi) in rows.chunks_exact(d).zip(b).zip(db) {
        for ((yj, vj), w) in y.iter_mut().zip(ydot.iter_mut()).zip(row) {
            *yj += bi * w;
            *vj += dbi * w;
        }
    }
}
