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
//! * **Goal, filtered** ([`DmpStepper::set_goal`] under [`GoalSwitch::Filtered`], the
//!   default): the new goal is a target $g_t$, and the goal $g$ of the transformation system
//!   follows it through the low-pass filter of Ijspeert et al. (2013, §3.1),
//!   $\tau\dot g = \alpha_g(g_t - g)$, i.e. $g' = \alpha_g(g_t - g)$ in normalised time
//!   (the filter runs with $\tau$, not with a slowed phase). Its solution is analytic,
//!   $g(u + \delta) = g_t + (g(u) - g_t)e^{-\alpha_g\delta}$, so RK4 evaluates the goal exactly
//!   at its node times, as it does the phase. At the switch $g$, $s$ and the input are
//!   unchanged: position, velocity **and acceleration** are exactly continuous. Over the
//!   next step of $H = \tau\,dt$ the input $r$ (acceleration $\tau^2(r - Kz - Dv)$) moves by at
//!   most $K(1 - e^{-\alpha_g H})\lvert g_t - g\rvert$ per dimension (Hoffmann: times
//!   $(1 - \xi) \le 1$; Table I with the kept scale: exactly that, $K = \alpha_v\beta_v$): the
//!   acceleration changes by $O(dt)$, at a rate bounded by
//!   $\tau^3 K\alpha_g\lvert g_t - g\rvert$. Table I's forcing scale $s$ is kept
//!   ([`GoalScaling::Keep`], default) or follows the filtered goal ([`GoalScaling::Rescale`],
//!   as in Ijspeert et al.); a Hoffmann DMP has no such scale.
//! * **Goal, immediate** ([`GoalSwitch::Immediate`], [`DmpStepper::set_goal_with`]): $g$ and the forcing scale $s = (g - z_0)/(g^* -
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
//!
//!   With the Hoffmann system ([`super::Formulation::Hoffmann`]) an immediate change moves
//!   the acceleration by $\tau^2 K(1 - \xi)\Delta g$ (no forcing-term amplification).
//!
//! ## Choosing the switch: measurements
//! Peak joint speed of the whole model ([`crate::pipeline::Stepper`], 1 ms steps) after a
//! switch from the goal of one extreme demonstration to the other's, at 10, 25, 50 and 75 %
//! of the movement, both directions, on the SS-GPLVM models (60 iterations, seed 3) of
//! both punch triples of CMU 13_17 (left jabs high/very low, right crosses 4.5°/15.6°): 16
//! switches per setting, as the ratio to the larger peak of the two *recorded*
//! demonstrations (32.4 and 21.0 rad/s), and the time after the switch until the latent
//! state stays within 2 % of the goal change of the new goal, in movement durations $T$
//! (`goal_switch_study` in `tests/online_stepper.rs`):
//!
//! | setting | Table I: mean peak ratio | worst | > 1.5× | time to goal | Hoffmann: mean | worst | > 1.5× | time to goal |
//! |---|---|---|---|---|---|---|---|---|
//! | immediate, rescale (earlier default) | 56.5 | 141 | 16/16 | 2.18 | 2.25 | 4.05 | 13/16 | 1.30 |
//! | immediate, keep | 3.46 | 8.08 | 14/16 | 1.38 | 2.25 | 4.05 | 13/16 | 1.30 |
//! | filter $\alpha_g = 1$, keep | 2.29 | 7.30 | 5/16 | > 4 | 1.11 | 2.04 | 2/16 | > 4 |
//! | **filter $\alpha_g = 2$, keep (default)** | 2.31 | 7.30 | 5/16 | 2.08 | 1.29 | 2.41 | 4/16 | 2.13 |
//! | filter $\alpha_g = 3$, keep | 2.42 | 7.30 | 8/16 | 1.44 | 1.44 | 2.63 | 8/16 | 1.46 |
//! | filter $\alpha_g = 4$, keep | 2.52 | 7.30 | 8/16 | 1.35 | 1.51 | 2.93 | 8/16 | 1.31 |
//! | filter $\alpha_g = 8$, keep | 2.70 | 7.30 | 11/16 | 1.37 | 1.73 | 2.91 | 9/16 | 1.28 |
//! | filter $\alpha_g = 2$, rescale | 29.0 | 91.5 | 16/16 | 2.40 | 1.29 | 2.41 | 4/16 | 2.13 |
//! | filter $\alpha_g = 8$, rescale | 50.7 | 137 | 16/16 | 2.18 | 1.73 | 2.91 | 9/16 | 1.28 |
//!
//! What the table says:
//! * Rescaling Table I's forcing term is what commands the extreme speeds (the very low
//!   punch's goal lies 2.5 latent units from the high punch's start in a coordinate where
//!   the learned demonstration moves 0.026: $s \approx -95$), filtered or not; the filtered
//!   goal must not drive $s$.
//! * The filter removes the acceleration jump (the step-to-step change of the latent
//!   acceleration at the switch is at most 1.0–1.9× the largest before it at $\alpha_g = 2$,
//!   against 190–2400× for the immediate switches) and lowers the peak speed the more, the slower it is; what it costs is the
//!   time to reach the new goal ($\approx 3.9/\alpha_g$ durations for 2 %). $\alpha_g = 2$ is
//!   the fastest gain whose mean stays well inside 1.5× on the Hoffmann system;
//!   $\alpha_g = 1$ does not settle within 4 durations.
//! * The bound of 1.5× the demonstrations' peak is *not* met by every switch: with the
//!   Hoffmann system 4 of 16 exceed it (up to 2.4×: the left jab switched from the very low
//!   to the high punch at 10, 50 and 75 %, and the right cross switched up at 10 %). With Table I, 4 of the 5 are movements that start
//!   on the very low punch: Table I's own generation of that demonstration from the high
//!   punch's DMP peaks at 237 rad/s (7.3× the recorded 32.4) before any switch, while the
//!   Hoffmann system's peaks at 49 rad/s. The joint speed is $J(z)\dot z$: a switch
//!   crosses latent regions between the demonstrations where the mapping is steeper, which
//!   no goal filter can see.
//!
//! The default is therefore the filter with $\alpha_g = 2$ and the scale kept, for both
//! formulations; [`GoalSwitch::RESCALE`] is the earlier behaviour (a switch at $t = 0$ then
//! gives exactly the movement generated for the new goal).
//!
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
//! # After the movement: the forcing term faded out
//! The forcing term is learned on $u \in [0, 1]$ only; past it, Table I's $\xi f(\xi)$
//! would go on as the last basis function's weight times a phase that still decays with
//! $e^{-\alpha_\xi u}$ (0.01 at $u = 1$, a time constant of $1/\alpha_\xi \approx 0.22$
//! durations), a push the demonstration never showed. A demonstration that stops abruptly
//! at its last sample makes that weight large: in a latent space the points of a
//! sequence are spread evenly along the path (the sequence prior's template) while the
//! poses come to rest, so the latent trajectory ends at full speed. The SS-GPLVM model of
//! the arm's obstacle benchmark (500 iterations) then left its goal after $T$, its flange
//! 13 cm away at $1.2\,T$ before returning at $1.6\,T$. The stepper therefore multiplies
//! the forcing term by [`forcing_gate`]: 1 up to $u = 1$, faded to 0 over
//! [`FORCING_FADE`] = 0.1 durations with a smoothstep, so that from $u = 1.1$ on the
//! system is the spring–damper towards $g$ alone. The gate and its derivative are
//! continuous, so position, velocity and acceleration stay continuous. On $[0, T]$ nothing
//! changes (the movement of [`super::integrate`], the paper's experiments); the same arm
//! flange stays within 2.3 cm of its goal after $T$ and settles by $1.3\,T$. (Measured:
//! with the default speed envelope the arm benchmark's latent success at γ = 4000 goes
//! from 22.6 to 25.8 % with the reproduce fit and from 0 to 16.1 % with the 500-iteration
//! fit; the punch scenes are unchanged. The fade time was chosen among 0.02, 0.05, 0.1,
//! 0.2 and 0.4 on those means: all within 1.6 points.)
//!
//! # References
//! * See [`super::integrate`].
//! * A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor, S. Schaal, "Dynamical movement
//!   primitives: learning attractor models for motor behaviors", Neural Computation 25(2),
//!   2013, §2.4 (phase stopping) and §3.1 (goal changes, the goal filter).
//! * H. Hoffmann, P. Pastor, D.-H. Park, S. Schaal, "Biologically-inspired dynamical systems
//!   for movement generation: automatic real-time goal adaptation and obstacle avoidance",
//!   IEEE ICRA 2009.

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
    /// $s = (g - z_0)/(g^* - z_0^*)$ for the new goal (Table I): a switch at $t = 0$
    /// gives exactly the movement generated for that goal.
    #[default]
    Rescale,
    /// $s$ kept: the forcing term keeps its amplitude and only the attractor moves. Where
    /// $\lvert g^* - z_0^*\rvert$ is small, rescaling multiplies the forcing term by a large
    /// factor; keeping it avoids that.
    Keep,
}

/// Default goal-filter gain $\alpha_g$ of [`GoalSwitch::Filtered`] (per unit of normalised
/// time: the filtered goal covers $1 - e^{-\alpha_g}$ of a switch in one movement
/// duration; chosen by the measurements in the [module docs](self)).
pub const DEFAULT_ALPHA_G: f64 = 2.0;

/// What [`DmpStepper::set_goal`] does with a new goal (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GoalSwitch {
    /// The goal $g$ the transformation system uses follows the new target $g_t$ through the
    /// low-pass filter $\tau\dot g = \alpha_g(g_t - g)$ (Ijspeert et al. 2013), so position,
    /// velocity and acceleration stay continuous; `scaling` says whether Table I's forcing
    /// scale $s$ follows the filtered goal ([`GoalScaling::Rescale`]) or is kept.
    Filtered {
        /// Gain $\alpha_g > 0$ (normalised time; default [`DEFAULT_ALPHA_G`]).
        alpha_g: f64,
        /// What Table I's forcing scale does (no effect on a Hoffmann DMP).
        scaling: GoalScaling,
    },
    /// The goal jumps to the new target; position and velocity stay continuous, the
    /// acceleration jumps ([`DmpStepper::set_goal_with`]).
    Immediate(GoalScaling),
}

impl Default for GoalSwitch {
    /// [`GoalSwitch::Filtered`] with [`DEFAULT_ALPHA_G`] and the forcing scale kept.
    fn default() -> Self {
        Self::Filtered {
            alpha_g: DEFAULT_ALPHA_G,
            scaling: GoalScaling::Keep,
        }
    }
}

impl GoalSwitch {
    /// The old immediate switch with Table I rescaling.
    pub const RESCALE: Self = Self::Immediate(GoalScaling::Rescale);
    /// The immediate switch keeping the forcing scale.
    pub const KEEP: Self = Self::Immediate(GoalScaling::Keep);

    /// The filter with gain `alpha_g`, the forcing scale kept (as the default).
    pub fn filtered(alpha_g: f64) -> Self {
        Self::Filtered {
            alpha_g,
            scaling: GoalScaling::Keep,
        }
    }

    /// Check the gain: [`DmpError::InvalidModulation`] unless finite and > 0.
    pub fn validate(&self) -> Result<(), DmpError> {
        match *self {
            Self::Filtered { alpha_g, .. } if !(alpha_g.is_finite() && alpha_g > 0.0) => {
                Err(DmpError::InvalidModulation {
                    what: "alpha_g",
                    value: alpha_g,
                    expected: "a finite goal-filter gain > 0",
                })
            }
            _ => Ok(()),
        }
    }

    /// What the forcing scale does.
    pub fn scaling(&self) -> GoalScaling {
        match *self {
            Self::Filtered { scaling, .. } | Self::Immediate(scaling) => scaling,
        }
    }
}

/// Saved integration state of a [`DmpStepper`] (restored without allocating).
#[derive(Debug, Clone, Default)]
pub(crate) struct Snapshot {
    u: f64,
    t: f64,
    pos: Vec<f64>,
    v: Vec<f64>,
    f0: Vec<f64>,
    g: Vec<f64>,
    s: Vec<f64>,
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
    /// The goal the transformation system uses now (the filter's state).
    g: Vec<f64>,
    /// The goal set last (the filter's target; equal to `g` without filtering).
    target: Vec<f64>,
    s: Vec<f64>,
    switch: GoalSwitch,
    /// Whether `g` still differs from `target`.
    filtering: bool,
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

/// Normalised time after $T$ over which the forcing term is faded out
/// ([`forcing_gate`]).
pub const FORCING_FADE: f64 = 0.1;

/// The factor of the forcing term at normalised time `u`: 1 up to the end of the learned
/// movement ($u \le 1$), then $1 - S((u - 1)/\delta)$ with $S(x) = 3x^2 - 2x^3$ and
/// $\delta$ = [`FORCING_FADE`], 0 from $u = 1 + \delta$ on (see the [module docs](self)).
///
/// # Example
/// ```
/// use latent_dmp::dmp::stepwise::{forcing_gate, FORCING_FADE};
/// assert_eq!(forcing_gate(0.7), 1.0);
/// assert_eq!(forcing_gate(1.0), 1.0);
/// assert!((forcing_gate(1.0 + 0.5 * FORCING_FADE) - 0.5).abs() < 1e-12);
/// assert_eq!(forcing_gate(1.0 + FORCING_FADE), 0.0);
/// ```
#[inline]
pub fn forcing_gate(u: f64) -> f64 {
    if u <= 1.0 {
        1.0
    } else if u >= 1.0 + FORCING_FADE {
        0.0
    } else {
        let x = (u - 1.0) / FORCING_FADE;
        1.0 - x * x * (3.0 - 2.0 * x)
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
            target: vec![0.0; d],
            s: vec![0.0; d],
            switch: GoalSwitch::default(),
            filtering: false,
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
            st.target[j] = g;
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
            target: self.target,
            s: self.s,
            switch: self.switch,
            filtering: self.filtering,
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
    ///
    /// While the goal is filtered, `w` is the filter's factor $e^{-\alpha_g \Delta}$ from the
    /// start of the step to the node: the node's goal is $g_t + (g - g_t) w$ (and Table I's
    /// $s$ follows it under [`GoalScaling::Rescale`]); `w = 1` uses $g$ and $s$ as they are.
    fn forcing(&mut self, u: f64, w: f64, out: &mut [f64]) {
        let dmp: &Dmp = &self.dmp;
        let rescale = self.switch.scaling() == GoalScaling::Rescale;
        let p = &dmp.params;
        let ab = p.alpha_v * p.beta_v;
        let xi = super::phase(p.alpha_xi, u);
        dmp.basis.regressors(xi, &mut self.phi);
        let gate = forcing_gate(u);
        if gate != 1.0 {
            for x in self.phi.iter_mut() {
                *x *= gate;
            }
        }
        let n = self.phi.len();
        let hoffmann = p.formulation == Formulation::Hoffmann;
        for (j, (o, wj)) in out
            .iter_mut()
            .zip(dmp.weights.as_slice().chunks_exact(n))
            .enumerate()
        {
            let f: f64 = self.phi.iter().zip(wj).map(|(p, w)| p * w).sum();
            let (g, s) = if w == 1.0 {
                (self.g[j], self.s[j])
            } else {
                let g = self.target[j] + (self.g[j] - self.target[j]) * w;
                let s = if rescale {
                    dmp.scale_of(j, self.z0[j], g)
                } else {
                    self.s[j]
                };
                (g, s)
            };
            *o = if hoffmann {
                ab * (g - (g - self.z0[j]) * xi + f)
            } else {
                ab * g + s * f
            };
        }
    }

    fn refresh_f0(&mut self) {
        let mut f0 = std::mem::take(&mut self.f0);
        self.forcing(self.u, 1.0, &mut f0);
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
        // The goal filter runs in normalised time over H (not slowed with the phase).
        let (wh, w1) = match self.switch {
            GoalSwitch::Filtered { alpha_g, .. } if self.filtering => {
                ((-0.5 * alpha_g * h).exp(), (-alpha_g * h).exp())
            }
            _ => (1.0, 1.0),
        };
        self.forcing(uh, wh, &mut fh);
        self.forcing(u1, w1, &mut f1);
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
        if w1 != 1.0 {
            self.advance_goal(w1);
        }
        self.f1 = std::mem::replace(&mut self.f0, f1);
        self.u = u1;
        self.state.t += dt;
        self.update_state();
        Ok(&self.state)
    }

    /// Change the goal to `g` from the next step on, as the [`GoalSwitch`] setting says
    /// (default: low-pass filtered, so position, velocity and acceleration are continuous;
    /// see the [module docs](self)). [`DmpStepper::goal`] is then `g`,
    /// [`DmpStepper::filtered_goal`] the goal the system follows now.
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
    /// assert_eq!(st.state(), &before);
    /// for _ in 0..6000 { st.step(1e-3).unwrap(); }
    /// assert!((st.state().pos[0] - 3.0).abs() < 1e-3);
    /// ```
    pub fn set_goal(&mut self, g: &[f64]) -> Result<(), DmpError> {
        self.check_goal(g)?;
        match self.switch {
            GoalSwitch::Filtered { .. } => {
                // g, s and the input at the current node are unchanged: the state and its
                // acceleration are exactly continuous.
                self.target.copy_from_slice(g);
                self.filtering = self.target != self.g;
                Ok(())
            }
            GoalSwitch::Immediate(scaling) => self.set_goal_with(g, scaling),
        }
    }

    /// Filter factor `w` applied to the goal (and Table I's rescaled `s`) at the end of a
    /// step; the filter stops once the goal equals its target to rounding.
    fn advance_goal(&mut self, w: f64) {
        let rescale = self.switch.scaling() == GoalScaling::Rescale;
        let mut done = true;
        for j in 0..self.g.len() {
            let t = self.target[j];
            let mut g = t + (self.g[j] - t) * w;
            if (g - t).abs() <= 4.0 * f64::EPSILON * t.abs().max(f64::MIN_POSITIVE) {
                g = t;
            }
            done &= g == t;
            self.g[j] = g;
            if rescale {
                self.s[j] = self.dmp.scale_of(j, self.z0[j], g);
            }
        }
        self.filtering = !done;
    }

    /// How [`DmpStepper::set_goal`] switches goals from now on (default
    /// [`GoalSwitch::default`], the filter). A filter in progress continues with the new
    /// setting; switching to [`GoalSwitch::Immediate`] moves the goal to its target now.
    ///
    /// # Errors
    /// [`DmpError::InvalidModulation`] for a gain not finite or not positive; the stepper
    /// is then unchanged.
    ///
    /// # Example
    /// ```
    /// use latent_dmp::dmp::{Dmp, DmpParams, GoalSwitch, Modulation};
    /// use nalgebra::DMatrix;
    /// let demo = DMatrix::from_fn(20, 1, |k, _| (k as f64 / 19.0).powi(2));
    /// let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    /// let mut st = dmp.stepper(&Modulation::default()).unwrap();
    /// st.set_goal_switch(GoalSwitch::filtered(4.0)).unwrap();
    /// st.step(0.01).unwrap();
    /// let acc = st.state().acc[0];
    /// st.set_goal(&[3.0]).unwrap();
    /// assert_eq!(st.state().acc[0], acc); // continuous: the filtered goal has not moved yet
    /// assert_eq!((st.goal()[0], st.filtered_goal()[0]), (3.0, 1.0));
    /// assert!(st.set_goal_switch(GoalSwitch::filtered(-1.0)).is_err());
    /// ```
    pub fn set_goal_switch(&mut self, switch: GoalSwitch) -> Result<(), DmpError> {
        switch.validate()?;
        self.switch = switch;
        if let GoalSwitch::Immediate(scaling) = switch
            && self.filtering
        {
            let t = self.target.clone();
            self.set_goal_with(&t, scaling)?;
        }
        Ok(())
    }

    /// The goal-switch setting ([`DmpStepper::set_goal_switch`]).
    pub fn goal_switch(&self) -> GoalSwitch {
        self.switch
    }

    fn check_goal(&self, g: &[f64]) -> Result<(), DmpError> {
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
        Ok(())
    }

    /// As [`DmpStepper::set_goal`], with the forcing scale rescaled to the new goal (Table I)
    /// or kept ([`GoalScaling`]).
    ///
    /// # Errors
    /// As [`DmpStepper::set_goal`].
    pub fn set_goal_with(&mut self, g: &[f64], scaling: GoalScaling) -> Result<(), DmpError> {
        self.check_goal(g)?;
        self.filtering = false;
        for (j, &gj) in g.iter().enumerate() {
            self.g[j] = gj;
            self.target[j] = gj;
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
            (&mut s.g, &self.g),
            (&mut s.s, &self.s),
        ] {
            dst.clear();
            dst.extend_from_slice(src);
        }
    }

    /// Restore a state saved by [`DmpStepper::save`] (the filtered goal as saved; the
    /// target goal and the rate as they are now).
    pub(crate) fn restore(&mut self, s: &Snapshot) {
        self.u = s.u;
        self.state.t = s.t;
        self.state.pos.copy_from_slice(&s.pos);
        self.v.copy_from_slice(&s.v);
        self.f0.copy_from_slice(&s.f0);
        self.g.copy_from_slice(&s.g);
        self.s.copy_from_slice(&s.s);
        self.filtering = self.g != self.target;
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

    /// The goal set last, $g_t$ (the filter's target; see [`DmpStepper::filtered_goal`]).
    pub fn goal(&self) -> &[f64] {
        &self.target
    }

    /// The goal $g$ the transformation system uses now: the filter's state under
    /// [`GoalSwitch::Filtered`] (equal to [`DmpStepper::goal`] once it has converged, and
    /// always under [`GoalSwitch::Immediate`]).
    pub fn filtered_goal(&self) -> &[f64] {
        &self.g
    }

    /// Nominal duration $T = 1/\tau$ of the movement at the current rate.
    pub fn duration(&self) -> f64 {
        1.0 / self.tau
    }

    /// The phase clock $u \in [0, 1]$ of the movement ($\xi = e^{-\alpha_\xi u}$; 1 at its
    /// end, then held).
    pub fn phase_clock(&self) -> f64 {
        self.u.min(1.0)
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
