//! Stepwise execution for control loops.
//!
//! [`DmpStepper`] advances all dimensions by one classical RK4 step of the caller's `dt`
//! (any positive value, may change from step to step): in normalised time $H = \tau\, dt$,
//! with the forcing term $s f(\xi)$ evaluated at the start, middle and end of the step from
//! the phase (see [`super::integrate`]). The forcing term at the end of a step is kept for
//! the start of the next. Buffers are allocated once at construction; a step allocates
//! nothing. A step whose result would not be finite is refused and changes nothing.
//!
//! # Changes while running
//! * **Goal** ([`DmpStepper::set_goal`]): $g$ and the forcing scale $s = (g - z_0)/(g^* -
//!   z_0^*)$ (with $z_0$ the movement's start, kept) change; the state $(z, v)$ is kept, so the
//!   position and the velocity $\dot z = \tau v$ are continuous. The acceleration
//!   $\ddot z = \tau^2(\alpha_v\beta_v(g - z) - \alpha_v v + s f(\xi))$ jumps by
//!   $\tau^2(\alpha_v\beta_v\,\Delta g + \Delta s\, f(\xi))$ with
//!   $\Delta s = \Delta g/(g^* - z_0^*)$: linear in the goal change, bounded by
//!   $\tau^2\lvert\Delta g\rvert(\alpha_v\beta_v + \max_\xi\lvert f\rvert/\lvert g^* -
//!   z_0^*\rvert)$ per dimension (degenerate dimensions: $\Delta s = 0$ for the translation,
//!   $\lvert\Delta s\rvert \le \lvert\Delta g\rvert/\text{range}^*$ for the range rule), and
//!   never unbounded.
//!
//!   Rescaling amplifies the forcing term by $(g - z_0)/(g^* - z_0^*)$, large when the
//!   demonstration's start and goal nearly coincide in a dimension (but not within the
//!   degenerate threshold), and a switch late in the movement then makes a large excursion.
//!   [`GoalScaling::Keep`] ([`DmpStepper::set_goal_with`]) keeps $s$: the acceleration then
//!   jumps by $\tau^2\alpha_v\beta_v\,\Delta g$ only and the system converges to the new goal
//!   along the spring–damper.
//! * **Rate** ([`DmpStepper::set_tau`]): the scaled velocity is rescaled,
//!   $v \leftarrow v\,\tau_{\text{old}}/\tau_{\text{new}}$, so that the velocity
//!   $\dot z = \tau v$ is continuous; the acceleration changes with $\tau^2$. The phase keeps
//!   its value and runs at the new rate from there on.
//!
//! # Phase stopping
//! The canonical system of Ijspeert et al. (2013, §2.4) slows down when the controlled system
//! cannot follow: $\tau\dot\xi = -\alpha_\xi\xi\,c$ with $c = 1/(1 + \alpha_e\lVert\tilde y -
//! y\rVert^2)$ ($\tilde y$ measured, $y$ commanded; [`phase_stop_factor`]).
//! [`DmpStepper::step_slowed`] takes $c \ge 0$, held constant over the step, so the phase is
//! still analytic within it: with the phase clock $u$ ($\xi = e^{-\alpha_\xi u}$) the forcing
//! term is evaluated at $u$, $u + cH/2$, $u + cH$ while the transformation system integrates
//! over $H$. $c = 1$ is [`DmpStepper::step`]; $c = 0$ holds the phase (the forcing term is then
//! frozen and the transformation system relaxes towards $g + s f(\xi)/(\alpha_v\beta_v)$).
//! The movement is *done* when the phase clock reaches $u = 1$ (to a relative $10^{-12}$):
//! without slowing, at $t = T = 1/\tau$. Stepping may continue past it (the system then
//! converges to $g$).
//!
//! # References
//! * See [`super::integrate`].
//! * A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor, S. Schaal, "Dynamical movement
//!   primitives: learning attractor models for motor behaviors", Neural Computation 25(2),
//!   2013, §2.4 (phase stopping) and §3.1 (goal changes).

use std::borrow::Cow;

use super::integrate::rk4_step;
use super::{Dmp, DmpError, Formulation, Modulation};

/// Current state of a [`DmpStepper`] (caller's time unit).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time since the start $t$.
    pub t: f64,
    /// Phase $\xi = \exp(-\alpha_\xi u)$ ($u = \tau t$ when the phase was never slowed).
    pub phase: f64,
    /// Positions $z$.
    pub pos: Vec<f64>,
    /// Velocities $\dot z = \tau v$.
    pub vel: Vec<f64>,
    /// Accelerations $\ddot z = \tau \dot v$.
    pub acc: Vec<f64>,
}

/// The phase-stopping factor $c = 1/(1 + \alpha_e e^2)$ of Ijspeert et al. (2013) for the
/// squared tracking error $e^2 = \lVert\tilde y - y\rVert^2$ (see the [module docs](self)).
///
/// # Example
/// ```
/// use latent_dmp::dmp::phase_stop_factor;
/// assert_eq!(phase_stop_factor(100.0, 0.0), 1.0);
/// assert!((phase_stop_factor(100.0, 0.01) - 0.5).abs() < 1e-15);
/// ```
#[inline]
pub fn phase_stop_factor(alpha_e: f64, err2: f64) -> f64 {
    1.0 / (1.0 + alpha_e * err2)
}

/// What a goal change does to the forcing scale $s$ (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum GoalScaling {
    /// $s = (g - z_0)/(g^* - z_0^*)$ for the new goal (Table I; default): a switch at $t = 0$
    /// gives exactly the movement generated for that goal.
    #[default]
    Rescale,
    /// $s$ kept: the forcing term keeps its amplitude and only the attractor moves. Where
    /// $\lvert g^* - z_0^*\rvert$ is small, rescaling multiplies the forcing term by a large
    /// factor; keeping it avoids that.
    Keep,
}

/// Saved integration state of a [`DmpStepper`] (restored without allocating).
#[derive(Debug, Clone, Default)]
pub(crate) struct Snapshot {
    u: f64,
    t: f64,
    pos: Vec<f64>,
    v: Vec<f64>,
    f0: Vec<f64>,
}

/// Allocation-free RK4 stepping of a modulated [`Dmp`], borrowed ([`Dmp::stepper`]) or
/// owned ([`Dmp::into_stepper`], `DmpStepper<'static>`).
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
    dmp: Cow<'a, Dmp>,
    tau: f64,
    /// Phase clock $u$: $\xi = e^{-\alpha_\xi u}$.
    u: f64,
    z0: Vec<f64>,
    g: Vec<f64>,
    s: Vec<f64>,
    v: Vec<f64>,
    phi: Vec<f64>,
    f0: Vec<f64>,
    fh: Vec<f64>,
    f1: Vec<f64>,
    next_z: Vec<f64>,
    next_v: Vec<f64>,
    state: State,
}

impl Dmp {
    /// A stepper borrowing this DMP, starting at $t = 0$ in the initial state of `m`.
    pub fn stepper(&self, m: &Modulation) -> Result<DmpStepper<'_>, DmpError> {
        DmpStepper::new(Cow::Borrowed(self), m)
    }

    /// A stepper owning this DMP (no lifetime), starting at $t = 0$ in the initial state of
    /// `m`.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams, DmpStepper, Modulation};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(20, 1, |k, _| (k as f64 / 19.0).powi(2));
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// let mut st: DmpStepper<'static> = dmp.into_stepper(&Modulation::default()).unwrap();
    /// st.step(0.01).unwrap();
    /// assert!(st.state().vel[0] > 0.0);
    /// ```
    pub fn into_stepper(self, m: &Modulation) -> Result<DmpStepper<'static>, DmpError> {
        DmpStepper::new(Cow::Owned(self), m)
    }
}

impl<'a> DmpStepper<'a> {
    fn new(dmp: Cow<'a, Dmp>, m: &Modulation) -> Result<Self, DmpError> {
        let tau = dmp.check_modulation(m)?;
        let d = dmp.dim();
        let nb = dmp.basis.len();
        let mut st = DmpStepper {
            tau,
            u: 0.0,
            z0: vec![0.0; d],
            g: vec![0.0; d],
            s: vec![0.0; d],
            v: vec![0.0; d],
            phi: vec![0.0; nb],
            f0: vec![0.0; d],
            fh: vec![0.0; d],
            f1: vec![0.0; d],
            next_z: vec![0.0; d],
            next_v: vec![0.0; d],
            state: State {
                t: 0.0,
                phase: 1.0,
                pos: vec![0.0; d],
                vel: vec![0.0; d],
                acc: vec![0.0; d],
            },
            dmp,
        };
        for j in 0..d {
            let (z0, g, s, v0) = st.dmp.resolve(m, j);
            st.z0[j] = z0;
            st.g[j] = g;
            st.s[j] = s;
            st.v[j] = v0;
            st.state.pos[j] = z0;
        }
        st.refresh_f0();
        st.update_state();
        Ok(st)
    }

    /// The same stepper owning its DMP (clones it if borrowed).
    pub fn into_owned(self) -> DmpStepper<'static> {
        DmpStepper {
            dmp: Cow::Owned(self.dmp.into_owned()),
            tau: self.tau,
            u: self.u,
            z0: self.z0,
            g: self.g,
            s: self.s,
            v: self.v,
            phi: self.phi,
            f0: self.f0,
            fh: self.fh,
            f1: self.f1,
            next_z: self.next_z,
            next_v: self.next_v,
            state: self.state,
        }
    }

    /// The input $r_j(u)$ of every dimension into `out`: $K g_j + s_j f_j(\xi(u))$ (Table I)
    /// or $K(g_j - (g_j - z_{0j})\xi + f_j(\xi))$ (Hoffmann), $K = \alpha_v\beta_v$; the
    /// acceleration in normalised time is $r - Kz - Dv$.
    fn forcing(&mut self, u: f64, out: &mut [f64]) {
        let dmp: &Dmp = &self.dmp;
        let p = &dmp.params;
        let ab = p.alpha_v * p.beta_v;
        let xi = super::phase(p.alpha_xi, u);
        dmp.basis.regressors(xi, &mut self.phi);
        let n = self.phi.len();
        let hoffmann = p.formulation == Formulation::Hoffmann;
        for (j, (o, w)) in out
            .iter_mut()
            .zip(dmp.weights.as_slice().chunks_exact(n))
            .enumerate()
        {
            let f: f64 = self.phi.iter().zip(w).map(|(p, w)| p * w).sum();
            let g = self.g[j];
            *o = if hoffmann {
                ab * (g - (g - self.z0[j]) * xi + f)
            } else {
                ab * g + self.s[j] * f
            };
        }
    }

    fn refresh_f0(&mut self) {
        let mut f0 = std::mem::take(&mut self.f0);
        self.forcing(self.u, &mut f0);
        self.f0 = f0;
    }

    fn update_state(&mut self) {
        let p = &self.dmp.params;
        let (a, ab) = (p.alpha_v, p.alpha_v * p.beta_v);
        let (tau, tau2) = (self.tau, self.tau * self.tau);
        self.state.phase = super::phase(p.alpha_xi, self.u);
        for j in 0..self.g.len() {
            let z = self.state.pos[j];
            self.state.vel[j] = tau * self.v[j];
            self.state.acc[j] = tau2 * (self.f0[j] - ab * z - a * self.v[j]);
        }
    }

    /// Advance by `dt > 0` (caller's time unit) with one RK4 step.
    ///
    /// # Errors
    /// [`DmpError::InvalidModulation`] for `dt` not finite or not positive,
    /// [`DmpError::NonFinite`] if the step would overflow; the state is then unchanged.
    pub fn step(&mut self, dt: f64) -> Result<&State, DmpError> {
        self.step_slowed(dt, 1.0)
    }

    /// Advance by `dt > 0` with the phase running at `rate` ($c \ge 0$) times its nominal
    /// speed over the step (phase stopping, see the [module docs](self)).
    ///
    /// # Errors
    /// As [`DmpStepper::step`], and [`DmpError::InvalidModulation`] for a negative or
    /// non-finite `rate`; the state is then unchanged.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams, Modulation};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(20, 1, |k, _| (k as f64 / 19.0).powi(2));
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// let mut st = dmp.stepper(&Modulation::default()).unwrap();
    /// st.step_slowed(0.1, 0.0).unwrap(); // phase held
    /// assert_eq!(st.phase(), 1.0);
    /// ```
    pub fn step_slowed(&mut self, dt: f64, rate: f64) -> Result<&State, DmpError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DmpError::InvalidModulation {
                what: "dt",
                value: dt,
                expected: "a finite step > 0",
            });
        }
        if !(rate.is_finite() && rate >= 0.0) {
            return Err(DmpError::InvalidModulation {
                what: "phase rate",
                value: rate,
                expected: "a finite factor >= 0",
            });
        }
        let h = self.tau * dt;
        let hp = rate * h;
        let (uh, u1) = (self.u + 0.5 * hp, self.u + hp);
        let mut fh = std::mem::take(&mut self.fh);
        let mut f1 = std::mem::take(&mut self.f1);
        self.forcing(uh, &mut fh);
        self.forcing(u1, &mut f1);
        let p = &self.dmp.params;
        let (a, ab) = (p.alpha_v, p.alpha_v * p.beta_v);
        let mut finite = true;
        for j in 0..self.g.len() {
            let (z, v) = rk4_step(
                self.state.pos[j],
                self.v[j],
                self.f0[j],
                fh[j],
                f1[j],
                h,
                ab,
                a,
            );
            finite &= z.is_finite() && v.is_finite();
            self.next_z[j] = z;
            self.next_v[j] = v;
        }
        self.fh = fh;
        if !finite || !(self.state.t + dt).is_finite() {
            self.f1 = f1;
            let col = (0..self.g.len())
                .find(|&j| !(self.next_z[j].is_finite() && self.next_v[j].is_finite()))
                .unwrap_or(0);
            return Err(DmpError::NonFinite {
                what: "stepped state",
                row: 0,
                col,
            });
        }
        self.state.pos.copy_from_slice(&self.next_z);
        self.v.copy_from_slice(&self.next_v);
        self.f1 = std::mem::replace(&mut self.f0, f1);
        self.u = u1;
        self.state.t += dt;
        self.update_state();
        Ok(&self.state)
    }

    /// Change the goal to `g` from the next step on; position and velocity are kept (see the
    /// [module docs](self) for what the acceleration does).
    ///
    /// # Errors
    /// [`DmpError::DimensionMismatch`] or [`DmpError::NonFinite`]; the stepper is then
    /// unchanged.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams, Modulation};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(20, 1, |k, _| (k as f64 / 19.0).powi(2));
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// let mut st = dmp.stepper(&Modulation::default()).unwrap();
    /// for _ in 0..300 { st.step(1e-3).unwrap(); }
    /// let before = st.state().clone();
    /// st.set_goal(&[3.0]).unwrap();
    /// assert_eq!((st.state().pos[0], st.state().vel[0]), (before.pos[0], before.vel[0]));
    /// for _ in 0..3000 { st.step(1e-3).unwrap(); }
    /// assert!((st.state().pos[0] - 3.0).abs() < 1e-3);
    /// ```
    pub fn set_goal(&mut self, g: &[f64]) -> Result<(), DmpError> {
        self.set_goal_with(g, GoalScaling::Rescale)
    }

    /// As [`DmpStepper::set_goal`], with the forcing scale rescaled to the new goal (Table I)
    /// or kept ([`GoalScaling`]).
    ///
    /// # Errors
    /// As [`DmpStepper::set_goal`].
    pub fn set_goal_with(&mut self, g: &[f64], scaling: GoalScaling) -> Result<(), DmpError> {
        let d = self.g.len();
        if g.len() != d {
            return Err(DmpError::DimensionMismatch {
                what: "g",
                expected: d,
                found: g.len(),
            });
        }
        if let Some(col) = g.iter().position(|x| !x.is_finite()) {
            return Err(DmpError::NonFinite {
                what: "g",
                row: 0,
                col,
            });
        }
        for (j, &gj) in g.iter().enumerate() {
            self.g[j] = gj;
            if scaling == GoalScaling::Rescale {
                self.s[j] = self.dmp.scale_of(j, self.z0[j], gj);
            }
        }
        self.refresh_f0();
        self.update_state();
        Ok(())
    }

    /// Change the rate to `tau` from the next step on; the velocity $\dot z$ is kept (see
    /// the [module docs](self)).
    ///
    /// # Errors
    /// [`DmpError::InvalidModulation`] for `tau` not finite or not positive; the stepper is
    /// then unchanged.
    pub fn set_tau(&mut self, tau: f64) -> Result<(), DmpError> {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(DmpError::InvalidModulation {
                what: "tau",
                value: tau,
                expected: "a finite rate > 0 (duration = 1/tau)",
            });
        }
        let r = self.tau / tau;
        for v in &mut self.v {
            *v *= r;
        }
        self.tau = tau;
        self.update_state();
        Ok(())
    }

    /// Save the integration state into `s` (allocates only when its sizes differ).
    pub(crate) fn save(&self, s: &mut Snapshot) {
        s.u = self.u;
        s.t = self.state.t;
        for (dst, src) in [
            (&mut s.pos, &self.state.pos),
            (&mut s.v, &self.v),
            (&mut s.f0, &self.f0),
        ] {
            dst.clear();
            dst.extend_from_slice(src);
        }
    }

    /// Restore a state saved by [`DmpStepper::save`] (goal and rate as they are now).
    pub(crate) fn restore(&mut self, s: &Snapshot) {
        self.u = s.u;
        self.state.t = s.t;
        self.state.pos.copy_from_slice(&s.pos);
        self.v.copy_from_slice(&s.v);
        self.f0.copy_from_slice(&s.f0);
        self.update_state();
    }

    /// The DMP being stepped.
    pub fn dmp(&self) -> &Dmp {
        &self.dmp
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

    /// Current rate $\tau$.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// The movement's start $z_0$.
    pub fn start(&self) -> &[f64] {
        &self.z0
    }

    /// The current goal $g$.
    pub fn goal(&self) -> &[f64] {
        &self.g
    }

    /// Nominal duration $T = 1/\tau$ of the movement at the current rate.
    pub fn duration(&self) -> f64 {
        1.0 / self.tau
    }

    /// Whether the phase clock has reached the end of the movement, $u \ge 1$ (to a
    /// relative $10^{-12}$; without phase slowing and rate changes, $t \ge T$).
    pub fn is_done(&self) -> bool {
        self.u >= 1.0 - 1e-12
    }

    /// As [`DmpStepper::step_slowed`], with an additive acceleration coupling: $\ddot z
    /// \mathrel{+}= c$ (`coupling`, per dimension, caller's units per time², held constant
    /// over the step's RK4 stages).
    ///
    /// The transformation system is linear in the state with the spring–damper
    /// $-\alpha_v\beta_v z - \alpha_v v$, and RK4 is linear in its input, so the coupled step
    /// is the uncoupled step plus the RK4 response of the spring–damper from rest to the
    /// constant input $c/\tau^2$ (normalised time): $(z, v) \mathrel{+}= (c/\tau^2)\,(\zeta,
    /// \nu)$ with $(\zeta, \nu)$ one RK4 step of $z'' = 1 - \alpha_v\beta_v z - \alpha_v z'$
    /// from $(0, 0)$. That is the same RK4 step with $c$ added at every stage (to rounding),
    /// and it holds for whatever inputs [`DmpStepper::step_slowed`] integrates. `coupling`
    /// = 0 gives exactly `step_slowed`. The reported acceleration includes $c$. Allocates
    /// nothing.
    ///
    /// # Errors
    /// As [`DmpStepper::step_slowed`]; [`DmpError::DimensionMismatch`] for a coupling of the
    /// wrong length and [`DmpError::NonFinite`] for a non-finite coupling or response, both
    /// before anything changes. Only if adding the response overflowed a finite state would
    /// the stepper be left after the uncoupled step, with [`DmpError::NonFinite`] (the
    /// pipeline's stepper restores its snapshot then).
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams, Modulation};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(20, 1, |k, _| (k as f64 / 19.0).powi(2));
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// let (mut a, mut b) = (dmp.stepper(&Modulation::default()).unwrap(), dmp.stepper(&Modulation::default()).unwrap());
    /// a.step_coupled(1e-2, 1.0, &[0.0]).unwrap();
    /// b.step(1e-2).unwrap();
    /// assert_eq!(a.state().pos, b.state().pos);
    /// a.step_coupled(1e-2, 1.0, &[5.0]).unwrap();
    /// b.step(1e-2).unwrap();
    /// assert!(a.state().pos[0] > b.state().pos[0]);
    /// ```
    pub fn step_coupled(
        &mut self,
        dt: f64,
        rate: f64,
        coupling: &[f64],
    ) -> Result<&State, DmpError> {
        let d = self.g.len();
        if coupling.len() != d {
            return Err(DmpError::DimensionMismatch {
                what: "coupling",
                expected: d,
                found: coupling.len(),
            });
        }
        if let Some(col) = coupling.iter().position(|c| !c.is_finite()) {
            return Err(DmpError::NonFinite {
                what: "coupling",
                row: 0,
                col,
            });
        }
        let p = &self.dmp.params;
        let (a, ab) = (p.alpha_v, p.alpha_v * p.beta_v);
        let (h, tau2) = (self.tau * dt, self.tau * self.tau);
        let (zeta, nu) = rk4_step(0.0, 0.0, 1.0, 1.0, 1.0, h, ab, a);
        if let Some(col) = coupling
            .iter()
            .position(|c| !((c / tau2) * zeta).is_finite() || !((c / tau2) * nu).is_finite())
        {
            return Err(DmpError::NonFinite {
                what: "coupling response",
                row: 0,
                col,
            });
        }
        self.step_slowed(dt, rate)?;
        if coupling.iter().all(|c| *c == 0.0) {
            return Ok(&self.state);
        }
        let mut finite = true;
        for (j, c) in coupling.iter().enumerate() {
            let k = c / tau2;
            self.state.pos[j] += k * zeta;
            self.v[j] += k * nu;
            finite &= self.state.pos[j].is_finite() && self.v[j].is_finite();
        }
        self.update_state();
        for (acc, c) in self.state.acc.iter_mut().zip(coupling) {
            *acc += c;
        }
        if !finite {
            return Err(DmpError::NonFinite {
                what: "coupled state",
                row: 0,
                col: 0,
            });
        }
        Ok(&self.state)
    }
}
