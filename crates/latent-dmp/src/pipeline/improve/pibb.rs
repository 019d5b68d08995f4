//! PI-BB: reward-weighted averaging of Gaussian samples (see the [module docs](super)).

use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::ImproveError;

/// How the search covariance changes after each update.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum CovarianceUpdate {
    /// $C \leftarrow \gamma^2 C$: the standard deviations shrink by `factor` $\gamma \in (0, 1]$
    /// per update (dmpbbo's `UpdaterCovarDecay`; its arm demo uses 0.9).
    Decay {
        /// Factor $\gamma$ applied to the standard deviations.
        factor: f64,
    },
    /// CMA-style adaptation (PI²-CMA, Stulp & Sigaud 2012):
    /// $C \leftarrow (1-\eta) C + \eta \sum_k P_k (\theta_k - \mu)(\theta_k - \mu)^\top$ around
    /// the mean before the update, with every diagonal entry raised to at least
    /// $\sigma_{\min}^2$ against premature convergence.
    Adapt {
        /// Learning rate $\eta \in (0, 1]$.
        learning_rate: f64,
        /// Floor $\sigma_{\min} \ge 0$ of the standard deviations, relative to the
        /// initial standard deviation of each parameter.
        min_std: f64,
    },
}

/// Settings of PI-BB.
///
/// # Example
/// ```
/// use latent_dmp::pipeline::improve::PiBb;
/// let p = PiBb::default();
/// assert_eq!((p.rollouts_per_update, p.eliteness), (10, 10.0));
/// p.validate().unwrap();
/// assert!(PiBb { updates: 0, ..p }.validate().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PiBb {
    /// Rollouts per update $K \ge 2$. Default 10 (dmpbbo's arm demo).
    pub rollouts_per_update: usize,
    /// Updates $U \ge 1$. Default 30 (dmpbbo's arm demo: 300 rollouts).
    pub updates: usize,
    /// Eliteness $h > 0$ of the weights $P_k \propto e^{-h (J_k - J_{\min})/(J_{\max} -
    /// J_{\min})}$. Default 10.
    pub eliteness: f64,
    /// Covariance update. Default: decay by 0.9.
    pub covariance: CovarianceUpdate,
}

impl Default for PiBb {
    fn default() -> Self {
        Self {
            rollouts_per_update: 10,
            updates: 30,
            eliteness: 10.0,
            covariance: CovarianceUpdate::Decay { factor: 0.9 },
        }
    }
}

/// Most rollouts of one improvement ([`PiBb::rollouts_per_update`] × [`PiBb::updates`]).
pub const MAX_ROLLOUTS: usize = 10_000_000;

impl PiBb {
    /// Check every field.
    ///
    /// # Errors
    /// [`ImproveError::InvalidSetting`] naming the field.
    pub fn validate(&self) -> Result<(), ImproveError> {
        let bad = |name, value: f64, expected| {
            Err(ImproveError::InvalidSetting {
                name,
                value,
                expected,
            })
        };
        if self.rollouts_per_update < 2 {
            return bad(
                "rollouts_per_update",
                self.rollouts_per_update as f64,
                "at least 2 rollouts per update",
            );
        }
        if self.updates < 1 {
            return bad("updates", self.updates as f64, "at least 1 update");
        }
        if self.rollouts_per_update.saturating_mul(self.updates) > MAX_ROLLOUTS {
            return bad(
                "rollouts_per_update × updates",
                self.rollouts_per_update as f64 * self.updates as f64,
                "at most 10 000 000 rollouts",
            );
        }
        if !(self.eliteness.is_finite() && self.eliteness > 0.0) {
            return bad("eliteness", self.eliteness, "a finite number > 0");
        }
        match self.covariance {
            CovarianceUpdate::Decay { factor } => {
                if !(factor > 0.0 && factor <= 1.0) {
                    return bad("covariance decay factor", factor, "a number in (0, 1]");
                }
            }
            CovarianceUpdate::Adapt {
                learning_rate,
                min_std,
            } => {
                if !(learning_rate > 0.0 && learning_rate <= 1.0) {
                    return bad(
                        "covariance learning_rate",
                        learning_rate,
                        "a number in (0, 1]",
                    );
                }
                if !(min_std.is_finite() && min_std >= 0.0) {
                    return bad("covariance min_std", min_std, "a finite number >= 0");
                }
            }
        }
        Ok(())
    }
}

/// The PI-BB weights $P_k = e^{-h (J_k - J_{\min})/(J_{\max} - J_{\min})} / \sum_l (\cdot)$
/// of the costs (all equal when the costs are); they sum to 1.
///
/// # Example
/// ```
/// use latent_dmp::pipeline::improve::pibb::cost_weights;
/// let p = cost_weights(&[1.0, 2.0, 3.0], 10.0);
/// assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-15);
/// assert!((p[2] / p[0] - (-10.0f64).exp()).abs() < 1e-15);
/// ```
pub fn cost_weights(costs: &[f64], eliteness: f64) -> Vec<f64> {
    let lo = costs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = costs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let range = hi - lo;
    let raw: Vec<f64> = if range > 0.0 {
        costs
            .iter()
            .map(|c| (-eliteness * (c - lo) / range).exp())
            .collect()
    } else {
        vec![1.0; costs.len()]
    };
    let sum: f64 = raw.iter().sum();
    raw.into_iter().map(|w| w / sum).collect()
}

/// The cost of one parameter vector and, when the cost knows one, its task error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Cost $J$.
    pub cost: f64,
    /// Task error (e.g. metres to the via-point), when defined.
    pub task_error: Option<f64>,
}

/// One point of the learning curve: the distribution mean before update `update`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Updates done before this evaluation.
    pub update: usize,
    /// Exploration rollouts done before this evaluation.
    pub rollouts: usize,
    /// Cost of the mean.
    pub cost: f64,
    /// Task error of the mean, when the cost defines one.
    pub task_error: Option<f64>,
    /// Lowest cost among this update's rollouts (the last point: the last update's).
    pub best_rollout_cost: f64,
    /// Root mean of the covariance diagonal, $\sqrt{\operatorname{tr} C / p}$.
    pub exploration: f64,
}

/// Progress of an improvement, called after every update; return `false` to stop.
pub trait Observer {
    /// The mean after an update was evaluated (`point.update` updates done).
    fn on_update(&mut self, point: &CurvePoint) -> bool;
}

impl<F: FnMut(&CurvePoint) -> bool> Observer for F {
    fn on_update(&mut self, point: &CurvePoint) -> bool {
        self(point)
    }
}

/// An observer that never stops.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn on_update(&mut self, _: &CurvePoint) -> bool {
        true
    }
}

/// Why a search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stop {
    /// All updates were done.
    Completed,
    /// The observer asked to stop.
    Observer,
}

/// The outcome of [`minimise`].
#[derive(Debug, Clone, PartialEq)]
pub struct Minimised {
    /// Final mean $\mu$.
    pub mean: Vec<f64>,
    /// Final covariance.
    pub covariance: DMatrix<f64>,
    /// Learning curve, from the initial mean to the final one.
    pub curve: Vec<CurvePoint>,
    /// Why it stopped.
    pub stop: Stop,
}

/// Minimise by PI-BB from the Gaussian $\mathcal N(\mu_0, \operatorname{diag}(\sigma_0^2))$.
///
/// Each update draws `rollouts_per_update` samples $\theta_k = \mu + L\varepsilon_k$
/// ($LL^\top = C$, $\varepsilon_k \sim \mathcal N(0, I)$ from one ChaCha8 stream seeded by
/// `seed`), evaluates them together with the current mean in one call of `evaluate`
/// (`evaluate(batch, out)` fills `out[i]` for `batch[i]`; the mean is `batch[0]`), then sets
/// $\mu \leftarrow \sum_k P_k \theta_k$ ([`cost_weights`]) and updates $C$
/// ([`CovarianceUpdate`]). The samples depend only on the seed and the costs, so an
/// evaluator that computes each cost independently gives the same curve on any number of
/// threads.
///
/// # Errors
/// Invalid settings or initial distribution ([`ImproveError::InvalidSetting`]), a
/// non-finite cost ([`ImproveError::NonFiniteCost`]), the evaluator's errors.
///
/// # Example
/// ```
/// use latent_dmp::pipeline::improve::pibb::{minimise, Evaluation, NoObserver};
/// use latent_dmp::pipeline::improve::PiBb;
/// let pibb = PiBb { updates: 60, ..PiBb::default() };
/// let out = minimise(&pibb, &[3.0, -2.0], &[1.0, 1.0], 7, &mut NoObserver, |batch, out| {
///     for (x, e) in batch.iter().zip(out.iter_mut()) {
///         let c = (x[0] - 1.0).powi(2) + (x[1] - 0.5).powi(2);
///         *e = Evaluation { cost: c, task_error: None };
///     }
///     Ok(())
/// })
/// .unwrap();
/// assert!((out.mean[0] - 1.0).abs() < 0.05 && (out.mean[1] - 0.5).abs() < 0.05);
/// ```
pub fn minimise<E>(
    pibb: &PiBb,
    mean: &[f64],
    std: &[f64],
    seed: u64,
    observer: &mut dyn Observer,
    mut evaluate: E,
) -> Result<Minimised, ImproveError>
where
    E: FnMut(&[Vec<f64>], &mut [Evaluation]) -> Result<(), ImproveError>,
{
    pibb.validate()?;
    let p = mean.len();
    if p == 0 {
        return Err(ImproveError::InvalidSetting {
            name: "parameters",
            value: 0.0,
            expected: "at least one parameter to search",
        });
    }
    if std.len() != p {
        return Err(ImproveError::InvalidSetting {
            name: "exploration (standard deviations)",
            value: std.len() as f64,
            expected: "one standard deviation per parameter",
        });
    }
    if let Some(x) = mean.iter().find(|x| !x.is_finite()) {
        return Err(ImproveError::InvalidSetting {
            name: "initial mean",
            value: *x,
            expected: "finite parameters",
        });
    }
    if let Some(s) = std.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
        return Err(ImproveError::InvalidSetting {
            name: "exploration",
            value: *s,
            expected: "a finite standard deviation > 0",
        });
    }
    let k = pibb.rollouts_per_update;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut mu = DVector::from_column_slice(mean);
    let mut cov = DMatrix::from_diagonal(&DVector::from_iterator(p, std.iter().map(|s| s * s)));
    let floor: Vec<f64> = match pibb.covariance {
        CovarianceUpdate::Adapt { min_std, .. } => {
            std.iter().map(|s| (min_std * s).powi(2)).collect()
        }
        CovarianceUpdate::Decay { .. } => vec![0.0; p],
    };
    let mut batch: Vec<Vec<f64>> = vec![vec![0.0; p]; k + 1];
    let mut evals = vec![
        Evaluation {
            cost: f64::NAN,
            task_error: None
        };
        k + 1
    ];
    let mut curve = Vec::with_capacity(pibb.updates + 1);
    let mut stop = Stop::Completed;
    let spread = |c: &DMatrix<f64>| (c.trace() / p as f64).max(0.0).sqrt();
    for update in 0..=pibb.updates {
        let last = update == pibb.updates;
        let chol = factor(&cov, &floor)?;
        batch[0].copy_from_slice(mu.as_slice());
        let rollouts = if last { 0 } else { k };
        for sample in batch.iter_mut().skip(1).take(rollouts) {
            let eps = DVector::from_iterator(p, (0..p).map(|_| StandardNormal.sample(&mut rng)));
            let theta = &mu + &chol * eps;
            sample.copy_from_slice(theta.as_slice());
        }
        evaluate(&batch[..=rollouts], &mut evals[..=rollouts])?;
        for (i, e) in evals[..=rollouts].iter().enumerate() {
            if !e.cost.is_finite() {
                return Err(ImproveError::NonFiniteCost {
                    update,
                    rollout: i.checked_sub(1),
                    value: e.cost,
                });
            }
        }
        let best = if last {
            curve
                .last()
                .map_or(f64::NAN, |c: &CurvePoint| c.best_rollout_cost)
        } else {
            evals[1..=k]
                .iter()
                .map(|e| e.cost)
                .fold(f64::INFINITY, f64::min)
        };
        let point = CurvePoint {
            update,
            rollouts: update * k,
            cost: evals[0].cost,
            task_error: evals[0].task_error,
            best_rollout_cost: best,
            exploration: spread(&cov),
        };
        curve.push(point);
        if update > 0 && !observer.on_update(&point) {
            stop = Stop::Observer;
            break;
        }
        if last {
            break;
        }
        let costs: Vec<f64> = evals[1..=k].iter().map(|e| e.cost).collect();
        let w = cost_weights(&costs, pibb.eliteness);
        let mut new_mu = DVector::zeros(p);
        for (wk, s) in w.iter().zip(&batch[1..=k]) {
            new_mu.axpy(*wk, &DVector::from_column_slice(s), 1.0);
        }
        match pibb.covariance {
            CovarianceUpdate::Decay { factor } => cov *= factor * factor,
            CovarianceUpdate::Adapt { learning_rate, .. } => {
                let mut c = DMatrix::zeros(p, p);
                for (wk, s) in w.iter().zip(&batch[1..=k]) {
                    let e = DVector::from_column_slice(s) - &mu;
                    c.ger(*wk, &e, &e, 1.0);
                }
                cov = cov * (1.0 - learning_rate) + c * learning_rate;
            }
        }
        mu = new_mu;
    }
    Ok(Minimised {
        mean: mu.as_slice().to_vec(),
        covariance: cov,
        curve,
        stop,
    })
}

/// Cholesky factor of the covariance after raising its diagonal to `floor` (and, should
/// rounding leave it indefinite, adding the floor — or $10^{-12}\operatorname{tr}C/p$ —
/// to the diagonal once).
fn factor(cov: &DMatrix<f64>, floor: &[f64]) -> Result<DMatrix<f64>, ImproveError> {
    let mut c = cov.clone();
    for (i, f) in floor.iter().enumerate() {
        if c[(i, i)] < *f {
            c[(i, i)] = *f;
        }
    }
    if let Some(ch) = c.clone().cholesky() {
        return Ok(ch.l());
    }
    let p = c.nrows();
    let jitter = 1e-12 * c.trace().abs() / p as f64;
    for i in 0..p {
        c[(i, i)] += floor[i].max(jitter);
    }
    c.cholesky()
        .map(|ch| ch.l())
        .ok_or(ImproveError::InvalidSetting {
            name: "search covariance",
            value: cov.trace(),
            expected: "a positive definite covariance (raise min_std)",
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quadratic(
        opt: &'static [f64],
    ) -> impl FnMut(&[Vec<f64>], &mut [Evaluation]) -> Result<(), ImproveError> {
        move |batch, out| {
            for (x, e) in batch.iter().zip(out.iter_mut()) {
                // an ill-conditioned quadratic with a known optimum
                let c: f64 = x
                    .iter()
                    .zip(opt)
                    .enumerate()
                    .map(|(i, (a, b))| (1.0 + i as f64) * (a - b) * (a - b))
                    .sum();
                *e = Evaluation {
                    cost: c,
                    task_error: Some(c.sqrt()),
                };
            }
            Ok(())
        }
    }

    const OPT: [f64; 4] = [1.5, -0.5, 2.0, 0.25];

    #[test]
    fn decay_and_adaptation_converge_on_a_quadratic_from_several_seeds() {
        for covariance in [
            CovarianceUpdate::Decay { factor: 0.95 },
            CovarianceUpdate::Adapt {
                learning_rate: 0.5,
                min_std: 1e-3,
            },
        ] {
            let pibb = PiBb {
                updates: 150,
                covariance,
                ..PiBb::default()
            };
            for seed in 0..5 {
                let out = minimise(
                    &pibb,
                    &[0.0; 4],
                    &[1.0; 4],
                    seed,
                    &mut NoObserver,
                    quadratic(&OPT),
                )
                .unwrap();
                let err: f64 = out
                    .mean
                    .iter()
                    .zip(OPT)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(err < 0.05, "{covariance:?} seed {seed}: {:?}", out.mean);
                let first = out.curve[0].cost;
                let last = out.curve.last().unwrap().cost;
                assert!(last < 1e-3 * first, "{first} -> {last}");
                assert_eq!(out.curve.len(), 151);
                assert_eq!(out.curve[150].rollouts, 1500);
            }
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_curve_and_another_seed_another() {
        let pibb = PiBb::default();
        let run = |seed| {
            minimise(
                &pibb,
                &[0.0; 4],
                &[1.0; 4],
                seed,
                &mut NoObserver,
                quadratic(&OPT),
            )
            .unwrap()
            .curve
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }

    #[test]
    fn weights_follow_the_eliteness_formula() {
        let costs = [2.0, 5.0, 3.0, 5.0];
        let h = 4.0;
        let p = cost_weights(&costs, h);
        let raw: Vec<f64> = costs.iter().map(|c| (-h * (c - 2.0) / 3.0).exp()).collect();
        let s: f64 = raw.iter().sum();
        for (a, b) in p.iter().zip(&raw) {
            assert!((a - b / s).abs() < 1e-15);
        }
        assert_eq!(cost_weights(&[1.0; 3], h), vec![1.0 / 3.0; 3]);
    }

    #[test]
    fn decay_shrinks_the_exploration_by_the_factor_per_update() {
        let pibb = PiBb {
            updates: 5,
            covariance: CovarianceUpdate::Decay { factor: 0.8 },
            ..PiBb::default()
        };
        let out = minimise(
            &pibb,
            &[0.0; 4],
            &[2.0; 4],
            1,
            &mut NoObserver,
            quadratic(&OPT),
        )
        .unwrap();
        for (u, c) in out.curve.iter().enumerate() {
            assert!((c.exploration - 2.0 * 0.8f64.powi(u as i32)).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_settings_and_costs_are_typed_errors() {
        let ok = PiBb::default();
        let cases: [(PiBb, &str); 5] = [
            (
                PiBb {
                    rollouts_per_update: 0,
                    ..ok
                },
                "rollouts_per_update",
            ),
            (
                PiBb {
                    rollouts_per_update: 1,
                    ..ok
                },
                "rollouts_per_update",
            ),
            (PiBb { updates: 0, ..ok }, "updates"),
            (
                PiBb {
                    eliteness: -1.0,
                    ..ok
                },
                "eliteness",
            ),
            (
                PiBb {
                    covariance: CovarianceUpdate::Decay { factor: 0.0 },
                    ..ok
                },
                "covariance decay factor",
            ),
        ];
        for (p, field) in cases {
            match minimise(&p, &[0.0], &[1.0], 0, &mut NoObserver, quadratic(&OPT)) {
                Err(ImproveError::InvalidSetting { name, .. }) => assert_eq!(name, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        for s in [0.0, -1.0, f64::NAN] {
            match minimise(&ok, &[0.0], &[s], 0, &mut NoObserver, quadratic(&OPT)) {
                Err(ImproveError::InvalidSetting { name, .. }) => assert_eq!(name, "exploration"),
                other => panic!("{s}: {other:?}"),
            }
        }
        let mut calls = 0;
        let nan = |batch: &[Vec<f64>], out: &mut [Evaluation]| {
            calls += 1;
            for (i, e) in out.iter_mut().enumerate().take(batch.len()) {
                e.cost = if calls == 2 && i == 3 { f64::NAN } else { 1.0 };
            }
            Ok(())
        };
        match minimise(&ok, &[0.0], &[1.0], 0, &mut NoObserver, nan) {
            Err(ImproveError::NonFiniteCost {
                update, rollout, ..
            }) => assert_eq!((update, rollout), (1, Some(2))),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_observer_stops_the_search() {
        let mut seen = 0;
        let mut stop_at_3 = |p: &CurvePoint| {
            seen = p.update;
            p.update < 3
        };
        let out = minimise(
            &PiBb::default(),
            &[0.0; 4],
            &[1.0; 4],
            0,
            &mut stop_at_3,
            quadratic(&OPT),
        )
        .unwrap();
        assert_eq!((out.stop, out.curve.len(), seen), (Stop::Observer, 4, 3));
    }
}
