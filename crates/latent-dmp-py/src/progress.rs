//! The observer of a Python fit: Ctrl-C and progress between optimiser iterations.
//!
//! The fit runs with the GIL released; after each optimiser iteration
//! ([`latent_dmp::optim::Observer`]) the observer takes the GIL back, at most every
//! [`CHECK_EVERY`] unless a `progress` callable wants every iteration, and
//! * runs Python's signal handlers (`PyErr_CheckSignals`, on the main thread only: Python
//!   delivers signals there), so Ctrl-C raises `KeyboardInterrupt`;
//! * calls the `progress` callable with `(iteration, max_iterations, objective)`, or draws a
//!   one-line bar on `sys.stderr`.
//!
//! An exception from either stops the optimiser after that iteration
//! ([`Observer::stop_requested`]); `fit` then raises it and returns no model.

use latent_dmp::optim::{Iteration, Observer};
use pyo3::prelude::*;
use std::time::{Duration, Instant};

/// Longest time between two signal checks of a fit without a `progress` callable.
const CHECK_EVERY: Duration = Duration::from_millis(20);
/// Longest time between two redraws of the progress bar.
const DRAW_EVERY: Duration = Duration::from_millis(100);

/// What a fit shows while it runs.
enum Show {
    Nothing,
    /// A bar on `sys.stderr`.
    Bar,
    /// A Python callable `(iteration, max_iterations, objective)`.
    Callback(Py<PyAny>),
}

/// The observer of a Python fit (module docs).
pub struct FitObserver {
    show: Show,
    main_thread: bool,
    started: Instant,
    last_check: Option<Instant>,
    last_draw: Option<Instant>,
    drawn: bool,
    error: Option<PyErr>,
    /// What the bar shows: the work, its unit and the value (`fit`, `iterations`,
    /// `objective`).
    label: (&'static str, &'static str, &'static str),
}

impl FitObserver {
    /// From `fit`'s `progress=` argument: `None` a bar when `sys.stderr` is a terminal,
    /// `False` nothing, `True` a bar, a callable called after every iteration.
    pub fn new(py: Python<'_>, progress: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let show = match progress {
            Some(p) if p.is_callable() => Show::Callback(p.clone().unbind()),
            Some(p) => match p.extract::<bool>() {
                Ok(true) => Show::Bar,
                Ok(false) => Show::Nothing,
                Err(_) => {
                    return Err(crate::convert::value_error(format!(
                        "progress: expected None, True, False or a callable \
                         (iteration, max_iterations, objective), found {}",
                        p.get_type().name()?
                    )));
                }
            },
            None => {
                let tty = py
                    .import("sys")?
                    .getattr("stderr")?
                    .call_method0("isatty")
                    .and_then(|t| t.extract::<bool>())
                    .unwrap_or(false);
                if tty { Show::Bar } else { Show::Nothing }
            }
        };
        let threading = py.import("threading")?;
        let main_thread = threading
            .call_method0("current_thread")?
            .is(&threading.call_method0("main_thread")?);
        Ok(Self {
            show,
            main_thread,
            started: Instant::now(),
            last_check: None,
            last_draw: None,
            drawn: false,
            error: None,
            label: ("fit", "iterations", "objective"),
        })
    }

    /// The bar's words: the work, its unit and the value shown (`improve`, `updates`,
    /// `cost`).
    pub fn labelled(mut self, label: (&'static str, &'static str, &'static str)) -> Self {
        self.label = label;
        self
    }

    /// The exception that stopped the fit, if any; clears the bar.
    pub fn finish(mut self, py: Python<'_>) -> PyResult<()> {
        if self.drawn {
            let _ = write_stderr(py, "\r\x1b[K");
        }
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn on_iteration(&mut self, py: Python<'_>, it: &Iteration, now: Instant) -> PyResult<()> {
        if self.main_thread {
            py.check_signals()?;
        }
        match &self.show {
            Show::Nothing => {}
            Show::Callback(f) => {
                f.call1(py, (it.iteration, it.max_iterations, it.objective))?;
            }
            Show::Bar => {
                if self.last_draw.is_none_or(|t| now - t >= DRAW_EVERY)
                    || it.iteration == it.max_iterations
                {
                    self.last_draw = Some(now);
                    self.drawn = true;
                    write_stderr(py, &bar(it, now - self.started, self.label))?;
                }
            }
        }
        Ok(())
    }
}

impl Observer for FitObserver {
    fn iteration(&mut self, it: &Iteration) {
        if self.error.is_some() {
            return;
        }
        let now = Instant::now();
        if matches!(self.show, Show::Nothing) && !self.main_thread {
            return;
        }
        // A callable sees every iteration, the bar its last one.
        let now_anyway = match self.show {
            Show::Callback(_) => true,
            Show::Bar => it.iteration >= it.max_iterations,
            Show::Nothing => false,
        };
        if !now_anyway && self.last_check.is_some_and(|t| now - t < CHECK_EVERY) {
            return;
        }
        self.last_check = Some(now);
        if let Err(e) = Python::attach(|py| self.on_iteration(py, it, now)) {
            self.error = Some(e);
        }
    }

    fn stop_requested(&mut self) -> bool {
        self.error.is_some()
    }
}

fn write_stderr(py: Python<'_>, text: &str) -> PyResult<()> {
    let err = py.import("sys")?.getattr("stderr")?;
    err.call_method1("write", (text,))?;
    err.call_method0("flush")?;
    Ok(())
}

/// `fit [=======>      ] 120/500 iterations, objective -1.234568e3 (ETA 12 s)`.
fn bar(it: &Iteration, elapsed: Duration, (what, unit, value): (&str, &str, &str)) -> String {
    const WIDTH: usize = 30;
    let total = it.max_iterations.max(1);
    let done = it.iteration.min(total);
    let filled = WIDTH * done / total;
    let mut b = "=".repeat(filled);
    if filled < WIDTH {
        b.push('>');
        b.push_str(&" ".repeat(WIDTH - filled - 1));
    }
    let eta = elapsed.as_secs_f64() * (total - done) as f64 / done.max(1) as f64;
    format!(
        "\r{what} [{b}] {done}/{total} {unit}, {value} {:.6e} (ETA {:.0} s)\x1b[K",
        it.objective, eta
    )
}
