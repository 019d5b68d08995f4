//! Generation through the linear response of the RK4 map.
//!
//! For a fixed phase schedule, Table I is linear in the state $x = (z, v)$ and in the inputs
//! $g$ and $s w$. One RK4 step ([`super::integrate`]) is therefore
//! $x_{k+1} = P x_k + q_0 r(u_k) + q_{1/2} r(u_k + H/2) + q_1 r(u_k + H)$, and after any
//! number of steps every dimension $j$ satisfies, at the output nodes $u_i = i/(N-1)$,
//!
//! $$z_{ij} = a_i z_{0j} + b_i v_{0j} + c_i g_j + s_j R_{ij}, \qquad R = G W,$$
//!
//! where $a, b, c$ are the RK4 responses to a unit start position, a unit start velocity and
//! a unit goal, and column $k$ of $G$ ($N \times n$) is the RK4 response to the single input
//! $r = \varphi_k(\xi(u))$. Likewise for $v$ and $dv/du$. These depend only on
//! $(N, \text{substeps}, \alpha_v, \beta_v, \alpha_\xi, \text{basis})$ — not on $\tau$, which
//! only rescales time — and the shape responses $R$ on the weights; they are computed by
//! RK4 once per sample count and cached in the [`Dmp`] (a few entries; thread-safe). Every
//! later generation with that sample count costs $O(N d)$ and allocates nothing.
//!
//! The Hoffmann system ([`super::Formulation::Hoffmann`]) is affine in the same inputs with
//! other input signals: $r = K\xi\, z_0 + K(1 - \xi)\, g + K \sum_k \varphi_k w_k$, so
//! $a$ and $c$ are the responses to a unit start (initial position 1 and input $K\xi$) and
//! to the input $K(1 - \xi)$, column $k$ of $G$ the response to $K\varphi_k$, and $s_j = 1$.
//!
//! The result equals [`super::integrate::integrate_direct`] up to rounding (tested).
//!
//! # References
//! * The superposition principle for linear ODEs, applied to the discrete RK4 map; see e.g.
//!   E. Hairer, S. P. Nørsett, G. Wanner, *Solving ODEs I*, §II.1.

use std::sync::{Arc, Mutex};

use nalgebra::DMatrix;

use super::integrate::{check_samples, fill_times, rk4_step};
use super::{Dmp, DmpError, Formulation, Modulation, Trajectory};
use crate::linalg::{self, Op};

/// Most sample counts kept in a DMP's response cache.
pub const CACHE_ENTRIES: usize = 8;

/// Responses for one output sample count.
#[derive(Debug)]
pub(crate) struct Response {
    pub(crate) n: usize,
    /// Position, velocity (normalised), acceleration (normalised) responses to a unit
    /// start position `[0]`, start velocity `[1]` and goal `[2]`; each length `n`.
    pub(crate) unit_z: [Vec<f64>; 3],
    pub(crate) unit_v: [Vec<f64>; 3],
    pub(crate) unit_a: [Vec<f64>; 3],
    /// Shape responses $G W$ (`n × d`) of position, velocity, acceleration.
    pub(crate) shape_z: DMatrix<f64>,
    pub(crate) shape_v: DMatrix<f64>,
    pub(crate) shape_a: DMatrix<f64>,
}

/// Thread-safe cache of [`Response`]s, not serialised; cloning shares the entries.
#[derive(Debug, Default)]
pub(crate) struct ResponseCache(Mutex<Vec<Arc<Response>>>);

impl Clone for ResponseCache {
    fn clone(&self) -> Self {
        let v = self.0.lock().map(|v| v.clone()).unwrap_or_default();
        Self(Mutex::new(v))
    }
}

impl ResponseCache {
    fn get(&self, n: usize) -> Option<Arc<Response>> {
        let v = self.0.lock().ok()?;
        v.iter().find(|r| r.n == n).cloned()
    }

    fn insert(&self, r: Arc<Response>) {
        if let Ok(mut v) = self.0.lock()
            && v.iter().all(|e| e.n != r.n)
        {
            if v.len() >= CACHE_ENTRIES {
                v.remove(0);
            }
            v.push(r);
        }
    }

    fn clear(&self) {
        if let Ok(mut v) = self.0.lock() {
            v.clear();
        }
    }
}

fn build(dmp: &Dmp, n: usize) -> Response {
    let p = &dmp.params;
    let (a, ab) = (p.alpha_v, p.alpha_v * p.beta_v);
    let nb = dmp.basis.len();
    let m = p.substeps;
    let steps = (n - 1) * m;
    let h = 1.0 / steps as f64;
    let cols = nb + 3;
    // Inputs at the 2·steps + 1 nodes u_q = q / (2·steps). Table I: column 2 (goal) is ab,
    // columns 3.. the regressors; columns 0, 1 have no input. Hoffmann: column 0 (start)
    // ab·ξ, column 2 (goal) ab·(1 − ξ), columns 3.. ab times the regressors.
    let hoffmann = p.formulation == Formulation::Hoffmann;
    let mut phi = vec![0.0; nb];
    let mut input = |q: usize, out: &mut [f64]| {
        let u = q as f64 / (2 * steps) as f64;
        let xi = super::phase(p.alpha_xi, u);
        dmp.basis.regressors(xi, &mut phi);
        out[1] = 0.0;
        if hoffmann {
            out[0] = ab * xi;
            out[2] = ab * (1.0 - xi);
            for (o, f) in out[3..].iter_mut().zip(&phi) {
                *o = ab * f;
            }
        } else {
            out[0] = 0.0;
            out[2] = ab;
            out[3..].copy_from_slice(&phi);
        }
    };
    let mut z = vec![0.0; cols];
    let mut v = vec![0.0; cols];
    z[0] = 1.0;
    v[1] = 1.0;
    let mut gz = DMatrix::zeros(n, cols);
    let mut gv = DMatrix::zeros(n, cols);
    let mut ga = DMatrix::zeros(n, cols);
    let mut r0 = vec![0.0; cols];
    let mut rh = vec![0.0; cols];
    let mut r1 = vec![0.0; cols];
    input(0, &mut r0);
    let record = |gz: &mut DMatrix<f64>,
                  gv: &mut DMatrix<f64>,
                  ga: &mut DMatrix<f64>,
                  i: usize,
                  z: &[f64],
                  v: &[f64],
                  r: &[f64]| {
        for c in 0..cols {
            gz[(i, c)] = z[c];
            gv[(i, c)] = v[c];
            ga[(i, c)] = r[c] - ab * z[c] - a * v[c];
        }
    };
    record(&mut gz, &mut gv, &mut ga, 0, &z, &v, &r0);
    for k in 0..steps {
        input(2 * k + 1, &mut rh);
        input(2 * k + 2, &mut r1);
        for c in 0..cols {
            (z[c], v[c]) = rk4_step(z[c], v[c], r0[c], rh[c], r1[c], h, ab, a);
        }
        std::mem::swap(&mut r0, &mut r1);
        if (k + 1) % m == 0 {
            record(&mut gz, &mut gv, &mut ga, (k + 1) / m, &z, &v, &r0);
        }
    }
    let unit = |g: &DMatrix<f64>| -> [Vec<f64>; 3] {
        [0, 1, 2].map(|c| g.column(c).iter().copied().collect())
    };
    let shape = |g: &DMatrix<f64>| {
        let basis_part = g.columns(3, nb).into_owned();
        linalg::matmul(&basis_part, Op::N, &dmp.weights, Op::N)
    };
    Response {
        n,
        unit_z: unit(&gz),
        unit_v: unit(&gv),
        unit_a: unit(&ga),
        shape_z: shape(&gz),
        shape_v: shape(&gv),
        shape_a: shape(&ga),
    }
}

impl Dmp {
    /// The cached response for `n` output samples, built on first use.
    pub(crate) fn response(&self, n: usize) -> Arc<Response> {
        if let Some(r) = self.cache.get(n) {
            return r;
        }
        let r = Arc::new(build(self, n));
        self.cache.insert(r.clone());
        r
    }

    /// Build and cache the responses for `n` output samples now (e.g. before a real-time
    /// loop), so that the next [`Dmp::generate_into`] with `n` samples allocates nothing.
    pub fn precompute(&self, n: usize) -> Result<(), DmpError> {
        check_samples(n)?;
        self.response(n);
        Ok(())
    }

    /// Drop all cached responses.
    pub fn clear_cache(&self) {
        self.cache.clear();
    }

    /// Generate `n` samples of the movement under `m` (see the module docs of [`super`]).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams, Modulation};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(20, 1, |k, _| (k as f64 / 19.0).powi(2));
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// let tr = dmp.generate(&Modulation::default().with_start(vec![-1.0]), 50).unwrap();
    /// assert_eq!(tr.len(), 50);
    /// assert_eq!(tr.pos[(0, 0)], -1.0);
    /// assert_eq!(tr.times[49], 1.0);
    /// ```
    pub fn generate(&self, m: &Modulation, n: usize) -> Result<Trajectory, DmpError> {
        let mut out = Trajectory::default();
        self.generate_into(m, n, &mut out)?;
        Ok(out)
    }

    /// As [`Dmp::generate`], writing into `out`; allocation-free once `out` has the shape
    /// `n × d` and the responses for `n` are cached ([`Dmp::precompute`]).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams, Modulation, Trajectory};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(20, 2, |k, j| (k as f64 / 19.0).powi(j as i32 + 1));
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// dmp.precompute(33).unwrap();
    /// let mut out = Trajectory::default();
    /// for g in [1.0, 2.0, 3.0] {
    ///     dmp.generate_into(&Modulation::default().with_goal(vec![g, g]), 33, &mut out).unwrap();
    ///     assert!((out.pos[(32, 0)] - g).abs() < 0.05 * g);
    /// }
    /// ```
    pub fn generate_into(
        &self,
        m: &Modulation,
        n: usize,
        out: &mut Trajectory,
    ) -> Result<(), DmpError> {
        let tau = self.check_modulation(m)?;
        check_samples(n)?;
        let r = self.response(n);
        self.combine(&r, m, tau, out);
        Ok(())
    }

    /// Combine cached responses into `out` for one checked modulation.
    pub(crate) fn combine(&self, r: &Response, m: &Modulation, tau: f64, out: &mut Trajectory) {
        let n = r.n;
        let d = self.dim();
        out.reshape(n, d);
        fill_times(&mut out.times, 1.0 / tau);
        let tau2 = tau * tau;
        let [az, bz, cz] = &r.unit_z;
        let [av, bv, cv] = &r.unit_v;
        let [aa, ba, ca] = &r.unit_a;
        for j in 0..d {
            let (z0, g, s, v0) = self.resolve(m, j);
            let (sz, sv, sa) = (
                r.shape_z.column(j),
                r.shape_v.column(j),
                r.shape_a.column(j),
            );
            let mut pz = out.pos.column_mut(j);
            for i in 0..n {
                pz[i] = az[i] * z0 + bz[i] * v0 + cz[i] * g + s * sz[i];
            }
            let mut pv = out.vel.column_mut(j);
            for i in 0..n {
                pv[i] = tau * (av[i] * z0 + bv[i] * v0 + cv[i] * g + s * sv[i]);
            }
            let mut pa = out.acc.column_mut(j);
            for i in 0..n {
                pa[i] = tau2 * (aa[i] * z0 + ba[i] * v0 + ca[i] * g + s * sa[i]);
            }
        }
    }
}
