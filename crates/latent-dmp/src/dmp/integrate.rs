//! Classical RK4 on the transformation system, in normalised time.
//!
//! With $u = \tau t$ and $v = dz/du$, one dimension obeys
//! $z' = v$, $v' = \alpha_v(\beta_v(g - z) - v) + r_F(u)$ with $r_F(u) = s f(\xi(u))$ (Table I;
//! Hoffmann: $r_F(u) = K(f(\xi(u)) - (g - z_0)\xi(u))$, see [`super`]). One RK4
//! step of length $H$ from $u$ uses the input at $u$, $u + H/2$ and $u + H$ (the phase is
//! analytic, so the forcing term is evaluated exactly at the node times):
//!
//! $$k_1 = F(x, r_0),\ k_2 = F(x + \tfrac H2 k_1, r_{1/2}),\ k_3 = F(x + \tfrac H2 k_2, r_{1/2}),\
//!   k_4 = F(x + H k_3, r_1),\quad x \leftarrow x + \tfrac H6(k_1 + 2k_2 + 2k_3 + k_4).$$
//!
//! [`integrate_direct`] runs this per dimension with the forcing term evaluated on the fly;
//! it is the reference for the response-based generator of [`super::response`].
//!
//! # References
//! * E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential Equations I*,
//!   Springer 1993, §II.1 (classical Runge–Kutta).

use super::{Dmp, DmpError, Modulation, Trajectory};

/// One RK4 step of $z' = v$, $v' = \alpha_v(\beta_v (g - z) - v) + r$ where `r0`, `rh`, `r1`
/// are the inputs $\alpha_v\beta_v g + s f$ at the start, middle and end of the step
/// (so the spring term is $-\alpha_v\beta_v z - \alpha_v v + r$).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn rk4_step(
    z: f64,
    v: f64,
    r0: f64,
    rh: f64,
    r1: f64,
    h: f64,
    ab: f64,
    a: f64,
) -> (f64, f64) {
    let acc = |z: f64, v: f64, r: f64| r - ab * z - a * v;
    let h2 = 0.5 * h;
    let k1z = v;
    let k1v = acc(z, v, r0);
    let k2z = v + h2 * k1v;
    let k2v = acc(z + h2 * k1z, v + h2 * k1v, rh);
    let k3z = v + h2 * k2v;
    let k3v = acc(z + h2 * k2z, v + h2 * k2v, rh);
    let k4z = v + h * k3v;
    let k4v = acc(z + h * k3z, v + h * k3v, r1);
    let h6 = h / 6.0;
    (
        z + h6 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z),
        v + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
    )
}

/// Output times $t_i = i\,T/(N-1)$ with both endpoints exact.
pub(crate) fn fill_times(times: &mut [f64], duration: f64) {
    let n = times.len();
    for (i, t) in times.iter_mut().enumerate() {
        *t = i as f64 * duration / (n - 1) as f64;
    }
    times[0] = 0.0;
    times[n - 1] = duration;
}

pub(crate) fn check_samples(n: usize) -> Result<(), DmpError> {
    if n < 2 {
        return Err(DmpError::InvalidModulation {
            what: "samples",
            value: n as f64,
            expected: "at least 2 output samples (both endpoints)",
        });
    }
    Ok(())
}

/// Plain RK4 integration, dimension by dimension, with `substeps` steps per output interval
/// and the forcing term evaluated at every node; `n` output samples.
///
/// # Example
/// ```
/// use latent_dmp::dmp::{Dmp, DmpParams, Modulation, integrate::integrate_direct};
/// use nalgebra::DMatrix;
/// let demo = DMatrix::from_fn(12, 2, |k, j| (j as f64 + 1.0) * (k as f64 / 11.0).powi(2));
/// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
/// let m = Modulation::default().with_goal(vec![3.0, -1.0]);
/// let a = integrate_direct(&dmp, &m, 12, 4).unwrap();
/// let b = dmp.generate(&m, 12).unwrap();
/// assert!((a.pos - b.pos).abs().max() < 1e-12);
/// ```
pub fn integrate_direct(
    dmp: &Dmp,
    m: &Modulation,
    n: usize,
    substeps: usize,
) -> Result<Trajectory, DmpError> {
    let tau = dmp.check_modulation(m)?;
    check_samples(n)?;
    let substeps = substeps.max(1);
    let d = dmp.dim();
    let p = &dmp.params;
    let (a, ab) = (p.alpha_v, p.alpha_v * p.beta_v);
    let steps = (n - 1) * substeps;
    let h = 1.0 / steps as f64;
    let mut out = Trajectory::default();
    out.reshape(n, d);
    fill_times(&mut out.times, 1.0 / tau);
    let mut phi = vec![0.0; dmp.basis.len()];
    let mut forcing = |u: f64, j: usize| -> f64 {
        dmp.basis.regressors(super::phase(p.alpha_xi, u), &mut phi);
        phi.iter()
            .zip(dmp.weights.column(j).iter())
            .map(|(x, w)| x * w)
            .sum()
    };
    let hoffmann = p.formulation == super::Formulation::Hoffmann;
    for j in 0..d {
        let (z0, g, s, v0) = dmp.resolve(m, j);
        let (mut z, mut v) = (z0, v0);
        let node = |q: usize| q as f64 / (2 * steps) as f64;
        // Table I: r = K g + s f(ξ); Hoffmann: r = K (g − (g − z0) ξ + f(ξ)).
        let mut input = |u: f64| {
            if hoffmann {
                let xi = super::phase(p.alpha_xi, u);
                ab * (g - (g - z0) * xi + forcing(u, j))
            } else {
                ab * g + s * forcing(u, j)
            }
        };
        let mut r0 = input(0.0);
        let record = |out: &mut Trajectory, i: usize, z: f64, v: f64, r: f64| {
            out.pos[(i, j)] = z;
            out.vel[(i, j)] = tau * v;
            out.acc[(i, j)] = tau * tau * (r - ab * z - a * v);
        };
        record(&mut out, 0, z, v, r0);
        for k in 0..steps {
            let rh = input(node(2 * k + 1));
            let r1 = input(node(2 * k + 2));
            (z, v) = rk4_step(z, v, r0, rh, r1, h, ab, a);
            r0 = r1;
            if (k + 1) % substeps == 0 {
                record(&mut out, (k + 1) / substeps, z, v, r1);
            }
        }
    }
    Ok(out)
}
