//! The canonical system $\tau^{-1}\dot\xi = -\alpha_\xi \xi$, solved analytically.
//!
//! With the rate convention of the module ([`super`]), $\xi(t) = \exp(-\alpha_\xi \tau t)$;
//! in normalised time $u = \tau t \in [0, 1]$ over one movement, $\xi(u) = \exp(-\alpha_\xi u)$.
//! The phase is never integrated numerically: RK4 evaluates the forcing term at the exact
//! phase of each node time $t$, $t + h/2$, $t + h$.
//!
//! # References
//! * S. Schaal, "Dynamic movement primitives — a framework for motor control in humans and
//!   humanoid robotics", 2006 (canonical system).

/// $\xi(u) = \exp(-\alpha_\xi u)$ at normalised time $u = \tau t$.
///
/// # Example
/// ```
/// use latent_dmp::dmp::phase;
/// let a = -(0.01f64).ln();
/// assert!((phase(a, 1.0) - 0.01).abs() < 1e-15);
/// assert_eq!(phase(a, 0.0), 1.0);
/// ```
#[inline]
pub fn phase(alpha_xi: f64, u: f64) -> f64 {
    (-alpha_xi * u).exp()
}

/// Normalised time $u$ at which the phase equals $\xi$: $u = -\ln(\xi)/\alpha_\xi$.
#[inline]
pub fn time_of_phase(alpha_xi: f64, xi: f64) -> f64 {
    -xi.ln() / alpha_xi
}
