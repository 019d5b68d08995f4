//! L-BFGS through `argmin` (Moré–Thuente line search), as an alternative to SCG.
//!
//! The two-loop recursion approximates $H^{-1}\nabla f$ from the last $m$ pairs
//! $(s_k, y_k) = (x_{k+1} - x_k, \nabla f_{k+1} - \nabla f_k)$; the line search enforces the
//! strong Wolfe conditions. Values and gradients are cached per point (argmin asks for them
//! separately). A non-finite objective at a line-search trial point ends the run; the best
//! finite point seen so far is returned with [`StopReason::SolverExit`] (the iteration count is
//! then not known and reported as 0).
//!
//! # References
//! * J. Nocedal, S. J. Wright, *Numerical Optimization*, 2nd ed., Springer 2006, Alg. 7.5.
//! * J. J. Moré, D. J. Thuente, "Line search algorithms with guaranteed sufficient
//!   decrease", *ACM TOMS* 20(3), 1994.

use super::{Objective, OptimError, OptimReport, Optimiser, StopReason, all_finite};
use argmin::core::{CostFunction, Error, Executor, Gradient, State, TerminationReason};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

/// Options of [`lbfgs`]. Defaults: 500 iterations, memory 10, cost tolerance $10^{-4}$,
/// gradient tolerance $\sqrt{\varepsilon} \approx 1.5 \cdot 10^{-8}$ (argmin's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LbfgsOptions {
    /// Maximum iterations.
    pub max_iterations: usize,
    /// History length $m$.
    pub memory: usize,
    /// argmin's cost-change tolerance: stop when $|f_{k} - f_{k+1}|$ falls below it.
    pub f_tolerance: f64,
    /// Stop when the gradient norm falls below this.
    #[serde(default = "default_grad_tolerance")]
    pub grad_tolerance: f64,
}

fn default_grad_tolerance() -> f64 {
    f64::EPSILON.sqrt()
}

impl Default for LbfgsOptions {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            memory: 10,
            f_tolerance: 1e-4,
            grad_tolerance: default_grad_tolerance(),
        }
    }
}

struct Inner<'a, O: ?Sized> {
    obj: &'a mut O,
    last_x: Vec<f64>,
    last_f: f64,
    last_g: Vec<f64>,
    has_last: bool,
    best_x: Vec<f64>,
    best_f: f64,
    evaluations: usize,
    n_f: usize,
    n_g: usize,
    non_finite: usize,
}

impl<O: Objective + ?Sized> Inner<'_, O> {
    fn eval(&mut self, x: &[f64]) {
        if self.has_last && self.last_x.as_slice() == x {
            return;
        }
        self.last_x.clear();
        self.last_x.extend_from_slice(x);
        self.last_f = self.obj.value_and_gradient(x, &mut self.last_g);
        self.has_last = true;
        self.evaluations += 1;
        if self.last_f.is_finite() && all_finite(&self.last_g) {
            if self.last_f < self.best_f {
                self.best_f = self.last_f;
                self.best_x.clear();
                self.best_x.extend_from_slice(x);
            }
        } else {
            self.non_finite += 1;
        }
    }
}

struct Problem<'r, 'a, O: ?Sized>(&'r RefCell<Inner<'a, O>>);

impl<O: Objective + ?Sized> CostFunction for Problem<'_, '_, O> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Vec<f64>) -> Result<f64, Error> {
        let mut inner = self.0.borrow_mut();
        inner.n_f += 1;
        inner.eval(p);
        if inner.last_f.is_finite() && all_finite(&inner.last_g) {
            Ok(inner.last_f)
        } else {
            Err(argmin::core::Error::msg(
                "objective not finite at a trial point",
            ))
        }
    }
}

impl<O: Objective + ?Sized> Gradient for Problem<'_, '_, O> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, p: &Vec<f64>) -> Result<Vec<f64>, Error> {
        let mut inner = self.0.borrow_mut();
        inner.n_g += 1;
        inner.eval(p);
        if inner.last_f.is_finite() && all_finite(&inner.last_g) {
            Ok(inner.last_g.clone())
        } else {
            Err(argmin::core::Error::msg(
                "gradient not finite at a trial point",
            ))
        }
    }
}

/// Minimise `obj` from `x0` with L-BFGS.
///
/// # Example
/// ```
/// use latent_dmp::optim::{lbfgs, LbfgsOptions, Objective};
/// struct Quad;
/// impl Objective for Quad {
///     fn dim(&self) -> usize { 1 }
///     fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
///         g[0] = 2.0 * (x[0] - 3.0);
///         (x[0] - 3.0).powi(2)
///     }
/// }
/// let (x, _) = lbfgs(&mut Quad, &[0.0], &LbfgsOptions::default()).unwrap();
/// assert!((x[0] - 3.0).abs() < 1e-6);
/// ```
pub fn lbfgs<O: Objective + ?Sized>(
    obj: &mut O,
    x0: &[f64],
    opts: &LbfgsOptions,
) -> Result<(Vec<f64>, OptimReport), OptimError> {
    let n = obj.dim();
    if x0.len() != n {
        return Err(OptimError::Dimension {
            expected: n,
            found: x0.len(),
        });
    }
    if opts.memory == 0 {
        return Err(OptimError::InvalidOption {
            name: "memory",
            value: 0.0,
        });
    }
    for (name, value) in [
        ("f_tolerance", opts.f_tolerance),
        ("grad_tolerance", opts.grad_tolerance),
    ] {
        if value.is_nan() || value < 0.0 {
            return Err(OptimError::InvalidOption { name, value });
        }
    }
    let mut inner = Inner {
        obj,
        last_x: Vec::with_capacity(n),
        last_f: f64::NAN,
        last_g: vec![0.0; n],
        has_last: false,
        best_x: x0.to_vec(),
        best_f: f64::INFINITY,
        evaluations: 0,
        n_f: 0,
        n_g: 0,
        non_finite: 0,
    };
    inner.eval(x0);
    let f0 = inner.last_f;
    if !f0.is_finite() || !all_finite(&inner.last_g) {
        return Err(OptimError::NonFiniteStart { value: f0 });
    }
    let cell = RefCell::new(inner);
    let solver = LBFGS::new(MoreThuenteLineSearch::new(), opts.memory)
        .with_tolerance_grad(opts.grad_tolerance)
        .map_err(|e| OptimError::Backend(e.to_string()))?
        .with_tolerance_cost(opts.f_tolerance)
        .map_err(|e| OptimError::Backend(e.to_string()))?;
    let max_iters = opts.max_iterations as u64;
    let res = Executor::new(Problem(&cell), solver)
        .configure(|s| s.param(x0.to_vec()).max_iters(max_iters))
        .ctrlc(false)
        .run();
    let (stop, iterations) = match res {
        Ok(r) => {
            let iters = r.state().get_iter() as usize;
            let stop = match r.state().get_termination_reason() {
                Some(TerminationReason::MaxItersReached) => StopReason::MaxIterations,
                Some(TerminationReason::SolverConverged)
                | Some(TerminationReason::TargetCostReached) => StopReason::SolverConverged,
                Some(other) => StopReason::SolverExit(other.text().to_string()),
                None => StopReason::SolverExit("unknown".to_string()),
            };
            (stop, iters)
        }
        // Line-search failures (e.g. a non-finite trial point): keep the best point seen.
        Err(e) => (StopReason::SolverExit(e.to_string()), 0),
    };
    let inner = cell.into_inner();
    let report = OptimReport {
        optimiser: Optimiser::Lbfgs,
        stop,
        iterations,
        initial_objective: f0,
        objective: inner.best_f,
        function_evaluations: inner.n_f + 1,
        gradient_evaluations: inner.n_g + 1,
        evaluations: inner.evaluations,
        rejected_steps: 0,
        non_finite_steps: inner.non_finite,
        non_finite_probes: 0,
        trace: vec![f0, inner.best_f],
    };
    Ok((inner.best_x, report))
}
