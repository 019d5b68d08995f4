//! netlab's scaled conjugate gradients (`scg.m`, netlab 3.3), control flow reproduced exactly.
//!
//! Constants $\sigma_0 = 10^{-4}$, $\beta_0 = 1$, $\beta \in [10^{-15}, 10^{100}]$. With the
//! search direction $d$ (initially $-g$), each iteration:
//!
//! 1. after a successful step: $\mu = d^\top g$ (if $\mu \ge 0$ restart $d = -g$),
//!    $\kappa = d^\top d$ (stop if $\kappa < \varepsilon$), $\sigma = \sigma_0/\sqrt\kappa$,
//!    $\theta = d^\top(\nabla f(x + \sigma d) - g)/\sigma$;
//! 2. $\delta = \theta + \beta\kappa$; if $\delta \le 0$: $\delta = \beta\kappa$,
//!    $\beta \leftarrow \beta - \theta/\kappa$; step $\alpha = -\mu/\delta$;
//! 3. comparison ratio $\Delta = 2(f(x + \alpha d) - f(x))/(\alpha\mu)$; the step is accepted
//!    iff $\Delta \ge 0$;
//! 4. after an accepted step: stop if $\max|\alpha d| <$ `x_tolerance` **and**
//!    $|f_{\text{new}} - f_{\text{old}}| <$ `f_tolerance`; new gradient (stop if it is 0);
//! 5. $\Delta < 0.25 \Rightarrow \beta \leftarrow \min(4\beta, \beta_{\max})$;
//!    $\Delta > 0.75 \Rightarrow \beta \leftarrow \max(\beta/2, \beta_{\min})$;
//! 6. every $n$ successes restart with $d = -g$, otherwise after a success
//!    $d \leftarrow \frac{(g_{\text{old}} - g)^\top g}{\mu} d - g$ (Polak–Ribière).
//!
//! Robustness (as GPmat's use of it): a trial point whose value or gradient is not finite is a
//! rejected step ($\Delta < 0$, so $\beta$ grows and the next trial is shorter; it is never
//! retried at the same point) and counted in
//! [`OptimReport::non_finite_steps`](super::OptimReport); a non-finite gradient at the
//! curvature probe $x + \sigma d$ is replaced by $\theta = 0$ (step from the scaling
//! $\beta\kappa$ alone) and counted in `non_finite_probes`.
//!
//! Every trial point is evaluated together with its gradient and cached, so the gradient at
//! an accepted point costs nothing: ~`2 × iterations` objective evaluations in all, while the
//! netlab counts (`function_evaluations`, `gradient_evaluations`) are reported as netlab
//! would.
//!
//! # References
//! * M. F. Møller, "A scaled conjugate gradient algorithm for fast supervised learning",
//!   *Neural Networks* 6(4), 525–533, 1993.
//! * I. T. Nabney, *NETLAB*, Springer 2002, `scg.m` (netlab 3.3); GPmat `optimi/scg2.m`.

use super::{
    Iteration, Objective, Observer, OptimError, OptimReport, Optimiser, Silent, StopReason,
    all_finite,
};
use serde::{Deserialize, Serialize};

/// Options of [`scg`]. Defaults: 500 iterations, tolerances $10^{-4}$ (netlab/GPmat).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScgOptions {
    /// Maximum iterations (netlab `options(14)`).
    pub max_iterations: usize,
    /// Step tolerance (netlab `options(2)`).
    pub x_tolerance: f64,
    /// Function-change tolerance (netlab `options(3)`).
    pub f_tolerance: f64,
}

impl Default for ScgOptions {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            x_tolerance: 1e-4,
            f_tolerance: 1e-4,
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Minimise `obj` from `x0` with netlab's scaled conjugate gradients.
///
/// # Example
/// ```
/// use latent_dmp::optim::{scg, Objective, ScgOptions, StopReason};
/// struct Rosenbrock;
/// impl Objective for Rosenbrock {
///     fn dim(&self) -> usize { 2 }
///     fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
///         let (a, b) = (x[0], x[1]);
///         g[0] = -2.0 * (1.0 - a) - 400.0 * a * (b - a * a);
///         g[1] = 200.0 * (b - a * a);
///         (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2)
///     }
/// }
/// let opts = ScgOptions { max_iterations: 2000, x_tolerance: 1e-10, f_tolerance: 1e-14 };
/// let (x, rep) = scg(&mut Rosenbrock, &[-1.2, 1.0], &opts).unwrap();
/// assert!((x[0] - 1.0).abs() < 1e-4 && (x[1] - 1.0).abs() < 1e-4);
/// assert_ne!(rep.stop, StopReason::MaxIterations);
/// ```
pub fn scg<O: Objective + ?Sized>(
    obj: &mut O,
    x0: &[f64],
    opts: &ScgOptions,
) -> Result<(Vec<f64>, OptimReport), OptimError> {
    scg_observed(obj, x0, opts, &mut Silent)
}

/// [`scg`], reporting every iteration (its number and the current objective) to
/// `observer`; it stops with [`StopReason::Stopped`] after an iteration where
/// [`Observer::stop_requested`] is `true`.
pub fn scg_observed<O: Objective + ?Sized>(
    obj: &mut O,
    x0: &[f64],
    opts: &ScgOptions,
    observer: &mut dyn Observer,
) -> Result<(Vec<f64>, OptimReport), OptimError> {
    let n = obj.dim();
    if x0.len() != n {
        return Err(OptimError::Dimension {
            expected: n,
            found: x0.len(),
        });
    }
    for (name, v) in [
        ("x_tolerance", opts.x_tolerance),
        ("f_tolerance", opts.f_tolerance),
    ] {
        if v.is_nan() || v < 0.0 {
            return Err(OptimError::InvalidOption { name, value: v });
        }
    }
    const SIGMA0: f64 = 1.0e-4;
    const BETA_MIN: f64 = 1.0e-15;
    const BETA_MAX: f64 = 1.0e100;
    let eps = f64::EPSILON;

    let mut x = x0.to_vec();
    let mut gradnew = vec![0.0; n];
    let mut fold = obj.value_and_gradient(&x, &mut gradnew);
    let mut evaluations = 1usize;
    if !fold.is_finite() || !all_finite(&gradnew) {
        return Err(OptimError::NonFiniteStart { value: fold });
    }
    let f_start = fold;
    let mut n_f = 1usize;
    let mut n_g = 1usize;
    let mut gradold = gradnew.clone();
    let mut d: Vec<f64> = gradnew.iter().map(|g| -g).collect();
    let mut success = true;
    let mut nsuccess = 0usize;
    let mut beta = 1.0f64;
    let (mut mu, mut kappa, mut theta) = (0.0f64, 0.0f64, 0.0f64);
    let mut trace = Vec::with_capacity(opts.max_iterations.min(1 << 16) + 1);
    trace.push(fold);

    let mut xplus = vec![0.0; n];
    let mut gplus = vec![0.0; n];
    let mut xnew = vec![0.0; n];
    let mut gtrial = vec![0.0; n];
    let mut rejected = 0usize;
    let mut non_finite_steps = 0usize;
    let mut non_finite_probes = 0usize;
    let mut stop = StopReason::MaxIterations;
    let mut j = 1usize;

    while j <= opts.max_iterations {
        if success {
            mu = dot(&d, &gradnew);
            if mu >= 0.0 {
                for (di, gi) in d.iter_mut().zip(&gradnew) {
                    *di = -gi;
                }
                mu = dot(&d, &gradnew);
            }
            kappa = dot(&d, &d);
            if kappa < eps {
                stop = StopReason::ZeroDirection;
                break;
            }
            let sigma = SIGMA0 / kappa.sqrt();
            for i in 0..n {
                xplus[i] = x[i] + sigma * d[i];
            }
            let fp = obj.value_and_gradient(&xplus, &mut gplus);
            evaluations += 1;
            n_g += 1;
            if fp.is_finite() && all_finite(&gplus) {
                let mut s = 0.0;
                for i in 0..n {
                    s += d[i] * (gplus[i] - gradnew[i]);
                }
                theta = s / sigma;
            } else {
                non_finite_probes += 1;
                theta = 0.0;
            }
        }
        let mut delta = theta + beta * kappa;
        if delta <= 0.0 {
            delta = beta * kappa;
            beta -= theta / kappa;
        }
        let alpha = -mu / delta;
        for i in 0..n {
            xnew[i] = x[i] + alpha * d[i];
        }
        let fnew = obj.value_and_gradient(&xnew, &mut gtrial);
        evaluations += 1;
        n_f += 1;
        let finite = fnew.is_finite() && all_finite(&gtrial);
        let big_delta = if finite {
            2.0 * (fnew - fold) / (alpha * mu)
        } else {
            non_finite_steps += 1;
            f64::NEG_INFINITY
        };
        // A NaN ratio (alpha·mu = 0) counts as a rejection, never as a success.
        if big_delta >= 0.0 {
            success = true;
            nsuccess += 1;
            std::mem::swap(&mut x, &mut xnew);
        } else {
            success = false;
            rejected += 1;
        }
        trace.push(if success { fnew } else { fold });
        if success {
            let max_step = d.iter().fold(0.0f64, |m, di| m.max((alpha * di).abs()));
            if max_step < opts.x_tolerance && (fnew - fold).abs() < opts.f_tolerance {
                stop = StopReason::Converged;
                fold = fnew;
                break;
            }
            fold = fnew;
            std::mem::swap(&mut gradold, &mut gradnew);
            // Gradient at the accepted point: the cached trial gradient.
            gradnew.copy_from_slice(&gtrial);
            n_g += 1;
            if dot(&gradnew, &gradnew) == 0.0 {
                stop = StopReason::ZeroGradient;
                break;
            }
        }
        if big_delta < 0.25 || big_delta.is_nan() {
            beta = (4.0 * beta).min(BETA_MAX);
        }
        if big_delta > 0.75 {
            beta = (0.5 * beta).max(BETA_MIN);
        }
        if nsuccess == n {
            for (di, gi) in d.iter_mut().zip(&gradnew) {
                *di = -gi;
            }
            nsuccess = 0;
        } else if success {
            let mut s = 0.0;
            for i in 0..n {
                s += (gradold[i] - gradnew[i]) * gradnew[i];
            }
            let gamma = s / mu;
            for (di, gi) in d.iter_mut().zip(&gradnew) {
                *di = gamma * *di - gi;
            }
        }
        let it = Iteration {
            iteration: j,
            max_iterations: opts.max_iterations,
            objective: fold,
        };
        if observer.wants_checkpoint(&it) {
            // What a run limited to j iterations returns: the loop would end here.
            let report = OptimReport {
                optimiser: Optimiser::Scg,
                stop: StopReason::MaxIterations,
                iterations: j,
                initial_objective: f_start,
                objective: fold,
                function_evaluations: n_f,
                gradient_evaluations: n_g,
                evaluations,
                rejected_steps: rejected,
                non_finite_steps,
                non_finite_probes,
                trace: trace.clone(),
            };
            observer.checkpoint(&x, &report);
        }
        observer.iteration(&it);
        if observer.stop_requested() {
            stop = StopReason::Stopped;
            break;
        }
        j += 1;
    }
    let report = OptimReport {
        optimiser: Optimiser::Scg,
        stop,
        iterations: j.min(opts.max_iterations),
        initial_objective: f_start,
        objective: fold,
        function_evaluations: n_f,
        gradient_evaluations: n_g,
        evaluations,
        rejected_steps: rejected,
        non_finite_steps,
        non_finite_probes,
        trace,
    };
    Ok((x, report))
}
