//! Stepwise execution for control loops.
//!
//! [`DmpStepper`] advances all dimensions by one classical RK4 step of the caller's `dt`
//! (any positive value, may change from step to step): in normalised time $H = \tau\, dt$,
//! with the forcing term $s f(\xi)$ evaluated at $u$, $u + H/2$, $u + H$ from the analytic
//! phase (see [`super::integrate`]). The forcing term at the end of a step is kept for the
//! start of the next. Buffers are allocated once at construction; a step allocates nothing.
//! The movement is *done* when $t \ge T = 1/\tau$ (to a relative $10^{-12}$); stepping may
//! continue past it (the system then converges to $g$).
//!
//! # References
//! * See [`super::integrate`].

use super::integrate::rk4_step;
use super::{Dmp, DmpError, Modulation};

/// Current state of a [`DmpStepper`] (caller's time unit).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time since the start $t$.
    pub t: f64,
    /// Phase $\xi(t) = \exp(-\alpha_\xi \tau t)$.
    pub phase: f64,
    /// Positions $z$.
    pub pos: Vec<f64>,
    /// Velocities $\dot z = \tau v$.
    pub vel: Vec<f64>,
    /// Accelerations $\ddot z = \tau \dot v$.
    pub acc: Vec<f64>,
}

/// Allocation-free RK4 stepping of a modulated [`Dmp`].
///
/// # Example
/// ```
/// use latent_dmp::dmp::{Dmp, DmpParams, Modulation};
/// use nalgebra::DMatrix;
/// let demo = DMatrix::from_fn(20, 2, |k, j| (j as f64 + 1.0) * (k as f64 / 19.0).powi(2));
/// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
/// let mut st = dmp.stepper(&Modulation::default().with_goal(vec![2.0, 4.0])).unwrap();
/// while !st.is_done() {
///     st.step(1e-3).unwrap();
/// }
/// assert!((st.state().pos[1] - 4.0).abs() < 0.1);
/// ```
#[derive(Debug, Clone)]
pub struct DmpStepper<'a> {
    dmp: &'a Dmp,
    tau: f64,
    u: f64,
    g: Vec<f64>,
    s: Vec<f64>,
    v: Vec<f64>,
    phi: Vec<f64>,
    f0: Vec<f64>,
    fh: Vec<f64>,
    f1: Vec<f64>,
    state: State,
}

impl Dmp {
    /// A stepper starting at $t = 0$ in the initial state of `m`.
    pub fn stepper(&self, m: &Modulation) -> Result<DmpStepper<'_>, DmpError> {
        let tau = self.check_modulation(m)?;
        let d = self.dim();
        let mut st = DmpStepper {
            dmp: self,
            tau,
            u: 0.0,
            g: vec![0.0; d],
            s: vec![0.0; d],
            v: vec![0.0; d],
            phi: vec![0.0; self.basis.len()],
            f0: vec![0.0; d],
            fh: vec![0.0; d],
            f1: vec![0.0; d],
            state: State {
                t: 0.0,
                phase: 1.0,
                pos: vec![0.0; d],
                vel: vec![0.0; d],
                acc: vec![0.0; d],
            },
        };
        for j in 0..d {
            let (z0, g, s, v0) = self.resolve(m, j);
            st.g[j] = g;
            st.s[j] = s;
            st.v[j] = v0;
            st.state.pos[j] = z0;
        }
        let mut f0 = std::mem::take(&mut st.f0);
        st.forcing(0.0, &mut f0);
        st.f0 = f0;
        st.update_state();
        Ok(st)
    }
}

impl DmpStepper<'_> {
    /// $s_j f_j(\xi(u))$ for every dimension into `out`.
    fn forcing(&mut self, u: f64, out: &mut [f64]) {
        let dmp = self.dmp;
        dmp.basis
            .regressors(super::phase(dmp.params.alpha_xi, u), &mut self.phi);
        let n = self.phi.len();
        for ((o, w), s) in out
            .iter_mut()
            .zip(dmp.weights.as_slice().chunks_exact(n))
            .zip(&self.s)
        {
            let f: f64 = self.phi.iter().zip(w).map(|(p, w)| p * w).sum();
            *o = s * f;
        }
    }

    fn update_state(&mut self) {
        let p = &self.dmp.params;
        let (a, ab) = (p.alpha_v, p.alpha_v * p.beta_v);
        let (tau, tau2) = (self.tau, self.tau * self.tau);
        self.state.phase = super::phase(p.alpha_xi, self.u);
        for j in 0..self.g.len() {
            let z = self.state.pos[j];
            self.state.vel[j] = tau * self.v[j];
            self.state.acc[j] = tau2 * (ab * (self.g[j] - z) - a * self.v[j] + self.f0[j]);
        }
    }

    /// Advance by `dt > 0` (caller's time unit) with one RK4 step.
    pub fn step(&mut self, dt: f64) -> Result<&State, DmpError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DmpError::InvalidModulation {
                what: "dt",
                value: dt,
                expected: "a finite step > 0",
            });
        }
        let h = self.tau * dt;
        let (uh, u1) = (self.u + 0.5 * h, self.u + h);
        let mut fh = std::mem::take(&mut self.fh);
        let mut f1 = std::mem::take(&mut self.f1);
        self.forcing(uh, &mut fh);
        self.forcing(u1, &mut f1);
        let p = &self.dmp.params;
        let (a, ab) = (p.alpha_v, p.alpha_v * p.beta_v);
        for j in 0..self.g.len() {
            let rg = ab * self.g[j];
            let (z, v) = rk4_step(
                self.state.pos[j],
                self.v[j],
                rg + self.f0[j],
                rg + fh[j],
                rg + f1[j],
                h,
                ab,
                a,
            );
            self.state.pos[j] = z;
            self.v[j] = v;
        }
        self.fh = fh;
        self.f1 = std::mem::replace(&mut self.f0, f1);
        self.u = u1;
        self.state.t += dt;
        self.update_state();
        Ok(&self.state)
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Current phase $\xi$.
    pub fn phase(&self) -> f64 {
        self.state.phase
    }

    /// Time since the start.
    pub fn time(&self) -> f64 {
        self.state.t
    }

    /// Duration $T = 1/\tau$ of the movement.
    pub fn duration(&self) -> f64 {
        1.0 / self.tau
    }

    /// Whether $t \ge T$ (to a relative $10^{-12}$).
    pub fn is_done(&self) -> bool {
        self.u >= 1.0 - 1e-12
    }
}
