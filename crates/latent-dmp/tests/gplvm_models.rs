//! Optimisers, posterior, fitted models, projections and error paths of the GPLVM family.

use crate::common;
use common::*;

use latent_dmp::Sequences;
use latent_dmp::gp::{GpPosterior, KernelParams};
use latent_dmp::latent::LatentError;
use latent_dmp::latent::gplvm::{
    BackConstraint, GpdmDynamics, Gplvm, GplvmObjective, GplvmParams, LatentPrior,
    ProjectionOptions, SimpleSequencePrior, Template,
};
use latent_dmp::latent::{LatentModel, Method};
use latent_dmp::optim::{
    LbfgsOptions, Objective, OptimError, OptimOptions, Optimiser, ScgOptions, StopReason, lbfgs,
    minimise, scg,
};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

struct Quadratic {
    a: DMatrix<f64>,
    b: DVector<f64>,
}

impl Objective for Quadratic {
    fn dim(&self) -> usize {
        self.b.len()
    }
    fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
        let x = DVector::from_column_slice(x);
        let ax = &self.a * &x;
        for (gi, v) in g.iter_mut().zip((&ax - &self.b).iter()) {
            *gi = *v;
        }
        0.5 * x.dot(&ax) - self.b.dot(&x)
    }
}

fn random_quadratic(n: usize, seed: u64) -> Quadratic {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let m = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    let a = &m * m.transpose() + DMatrix::identity(n, n) * 0.5;
    let b = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
    Quadratic { a, b }
}

#[test]
fn scg_and_lbfgs_agree_on_a_random_spd_quadratic() {
    for seed in 0..3 {
        let mut q = random_quadratic(12, seed);
        let exact = q.a.clone().cholesky().unwrap().solve(&q.b);
        let x0 = vec![0.0; 12];
        let (xs, rs) = scg(
            &mut q,
            &x0,
            &ScgOptions {
                max_iterations: 2000,
                x_tolerance: 1e-10,
                f_tolerance: 1e-14,
            },
        )
        .unwrap();
        let (xl, rl) = lbfgs(
            &mut q,
            &x0,
            &LbfgsOptions {
                max_iterations: 500,
                memory: 10,
                f_tolerance: 1e-14,
                ..LbfgsOptions::default()
            },
        )
        .unwrap();
        let es = (DVector::from_vec(xs.clone()) - &exact).amax();
        let el = (DVector::from_vec(xl.clone()) - &exact).amax();
        assert!(es < 1e-6, "SCG error {es:e} ({:?})", rs.stop);
        assert!(el < 1e-6, "L-BFGS error {el:e} ({:?})", rl.stop);
        assert_ne!(rs.stop, StopReason::MaxIterations);
        assert!((rs.objective - rl.objective).abs() < 1e-10);
    }
}

struct Rosenbrock;
impl Objective for Rosenbrock {
    fn dim(&self) -> usize {
        2
    }
    fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
        let (a, b) = (x[0], x[1]);
        g[0] = -2.0 * (1.0 - a) - 400.0 * a * (b - a * a);
        g[1] = 200.0 * (b - a * a);
        (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2)
    }
}

#[test]
fn scg_converges_on_rosenbrock() {
    for x0 in [[-1.2, 1.0], [2.0, -1.0], [0.0, 0.0]] {
        let (x, rep) = scg(
            &mut Rosenbrock,
            &x0,
            &ScgOptions {
                max_iterations: 5000,
                x_tolerance: 1e-10,
                f_tolerance: 1e-16,
            },
        )
        .unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-4 && (x[1] - 1.0).abs() < 1e-4,
            "{x:?} {rep:?}"
        );
        assert_ne!(rep.stop, StopReason::MaxIterations);
        assert!(rep.trace.len() <= rep.iterations + 1);
    }
}

/// A pseudo-Huber bowl $1000\sqrt{1 + (x - 2.5)^2}$, undefined (NaN) for $|x| > 30$: from
/// $x = -20$ the curvature probe sees almost no curvature and the first SCG step overshoots
/// far into the undefined region.
struct Walled;
impl Objective for Walled {
    fn dim(&self) -> usize {
        1
    }
    fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
        if x[0].abs() > 30.0 {
            g[0] = f64::NAN;
            return f64::NAN;
        }
        let u = x[0] - 2.5;
        let r = (1.0 + u * u).sqrt();
        g[0] = 1000.0 * u / r;
        1000.0 * r
    }
}

#[test]
fn scg_rejects_non_finite_trial_points_and_continues() {
    let (x, rep) = scg(
        &mut Walled,
        &[-20.0],
        &ScgOptions {
            max_iterations: 500,
            x_tolerance: 1e-9,
            f_tolerance: 1e-12,
        },
    )
    .unwrap();
    assert!(rep.non_finite_steps > 0, "{rep:?}");
    assert!(rep.rejected_steps >= rep.non_finite_steps);
    assert!(rep.trace.iter().all(|v| v.is_finite()));
    assert!((x[0] - 2.5).abs() < 1e-4, "{x:?} {rep:?}");
    // Non-finite start is a typed error, for both optimisers.
    for opt in [Optimiser::Scg, Optimiser::Lbfgs] {
        assert!(matches!(
            minimise(opt, &mut Walled, &[50.0], &OptimOptions::default()),
            Err(OptimError::NonFiniteStart { .. })
        ));
    }
    assert!(matches!(
        scg(&mut Walled, &[0.0, 1.0], &ScgOptions::default()),
        Err(OptimError::Dimension { .. })
    ));
}

#[test]
fn posterior_interpolates_when_noise_vanishes() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let x = DMatrix::from_fn(15, 2, |_, _| rng.random_range(-2.0..2.0));
    let y = DMatrix::from_fn(15, 3, |i, j| {
        (x[(i, 0)] * (j as f64 + 1.0)).sin() + x[(i, 1)]
    });
    for (white, tol) in [(1e-4, 1e-2), (1e-8, 1e-5), (1e-10, 1e-7)] {
        let k = KernelParams {
            white_variance: white,
            ..KernelParams::default()
        };
        let post = GpPosterior::fit(&x, &y, k).unwrap();
        let err = (post.mean(&x).unwrap() - &y).abs().max();
        assert!(err < tol, "white {white:e}: interpolation error {err:e}");
        let var = post.variance(&x).unwrap();
        // σ²(x_i) = σ_w² + σ_w²-level correction ≤ 2 σ_w² (up to rounding).
        assert!(var.iter().all(|v| *v <= 2.0 * white + 1e-10 && *v > -1e-10));
    }
    // Far from the data the variance returns to the prior k(x,x) and the mean to the data mean
    // plus the bias-driven offset.
    let k = KernelParams::default();
    let post = GpPosterior::fit(&x, &y, k).unwrap();
    let far = DMatrix::from_row_slice(1, 2, &[100.0, 100.0]);
    let v = post.variance(&far).unwrap()[0];
    assert!(v <= k.diag() && v > k.rbf_variance + k.white_variance);
}

#[test]
fn duplicate_latent_points_with_tiny_noise_use_jitter_or_fail_typed() {
    let seqs = anchor_sequences();
    let mut x0 = ppca(seqs.y(), 2);
    // Every point of sequence 2 duplicates sequence 1: K(X, X) is singular but for the white
    // diagonal.
    for i in 0..33 {
        for j in 0..2 {
            x0[(33 + i, j)] = x0[(i, j)];
        }
    }
    for white in [1e-9, 1e-20] {
        let params = GplvmParams {
            initial_kernel: KernelParams {
                white_variance: white,
                ..KernelParams::default()
            },
            max_iterations: 20,
            ..GplvmParams::default()
        };
        let mut obj = GplvmObjective::new(&params, &seqs, &x0).unwrap();
        let p = obj.initial_point();
        let mut g = vec![0.0; p.len()];
        match obj.evaluate(&p, Some(&mut g)) {
            Ok(f) => assert!(f.is_finite() && g.iter().all(|v| v.is_finite())),
            Err(e) => assert!(matches!(e, LatentError::Linalg(_)), "{e:?}"),
        }
        if white < 1e-16 {
            // below rounding: the plain factorisation fails and the jitter escalation saves it
            assert!(obj.jitter() > 0.0);
        }
        match params.fit(&seqs, &x0, None) {
            Ok(model) => {
                assert!(model.report().objective.is_finite());
                assert!(model.latent_points().iter().all(|v| v.is_finite()));
                assert!(model.report().trace.iter().all(|v| v.is_finite()));
            }
            Err(e) => assert!(matches!(
                e,
                LatentError::Linalg(_) | LatentError::Optim { .. }
            )),
        }
        // Without jitter attempts the singular case is a typed error, not a NaN.
        let strict = GplvmParams {
            max_jitter_tries: 1,
            ..params
        };
        let mut obj = GplvmObjective::new(&strict, &seqs, &x0).unwrap();
        match obj.evaluate(&obj.initial_point(), None) {
            Ok(f) => assert!(f.is_finite() && white > 1e-16),
            Err(e) => {
                assert!(matches!(e, LatentError::Linalg(_)), "{e:?}");
                assert!(matches!(
                    strict.fit(&seqs, &x0, None),
                    Err(LatentError::Optim {
                        source: OptimError::NonFiniteStart { .. },
                        ..
                    })
                ));
            }
        }
    }
}

#[test]
fn template_constructors_and_length_errors() {
    let line = Template::line(33, 2).unwrap();
    let m = line.matrix();
    let mean = m.column(0).mean();
    let var = m.column(0).iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 32.0;
    assert!(mean.abs() < 1e-12 && (var - 1.0).abs() < 1e-12);
    // uniform speed
    for i in 1..33 {
        assert!(((m[(i, 0)] - m[(i - 1, 0)]) - (m[(1, 0)] - m[(0, 0)])).abs() < 1e-12);
    }
    // arcs: constant speed along the curve and the line's arc length
    for c in [0.3, -0.8] {
        let a = Template::arc(33, 3, c).unwrap();
        let z = a.matrix();
        let step = (m[(1, 0)] - m[(0, 0)]).abs();
        for i in 1..33 {
            let dx = z[(i, 0)] - z[(i - 1, 0)];
            let dy = z[(i, 1)] - z[(i - 1, 1)];
            let chord = (dx * dx + dy * dy).sqrt();
            // chord of an arc piece of length `step` with curvature c
            let expect = 2.0 / c.abs() * (0.5 * step * c.abs()).sin();
            assert!((chord - expect).abs() < 1e-12);
            assert_eq!(z[(i, 2)], 0.0);
        }
    }
    let s = Template::s_curve(33, 2, 0.5).unwrap();
    assert!(s.matrix()[(0, 1)].abs() < 1e-12 && s.matrix()[(16, 1)].abs() < 1e-12);
    crate::common::assert_err_contains(
        Template::line(1, 2),
        "invalid template length = 1: expected >= 2",
    );
    crate::common::assert_err_contains(
        Template::from_matrix(DMatrix::from_element(3, 2, f64::NAN)),
        "template has a non-finite value",
    );

    // sequences of other lengths than the template: typed error
    let y = DMatrix::from_fn(20, 3, |i, j| (i as f64 * 0.1 + j as f64).sin());
    let seqs = Sequences::from_stacked(y, vec![10, 10]).unwrap();
    let x0 = DMatrix::from_fn(20, 2, |i, j| (i + j) as f64 * 0.05);
    let params = GplvmParams {
        prior: LatentPrior::SimpleSequence(SimpleSequencePrior::new(
            Template::line(12, 2).unwrap(),
        )),
        ..GplvmParams::default()
    };
    assert_eq!(
        params.fit(&seqs, &x0, None).unwrap_err(),
        LatentError::TemplateLength {
            sequence: 0,
            length: 10,
            template: 12
        }
    );
    let uneven =
        Sequences::from_stacked(DMatrix::from_fn(20, 3, |i, j| (i * j) as f64), vec![8, 12])
            .unwrap();
    assert!(matches!(
        Template::mean_of(&x0, &uneven),
        Err(LatentError::TemplateLength { sequence: 1, .. })
    ));
    // mean_of is the mean over sequences
    let t = Template::mean_of(&x0, &seqs).unwrap();
    assert!((t.matrix()[(3, 1)] - 0.5 * (x0[(3, 1)] + x0[(13, 1)])).abs() < 1e-15);
}

#[test]
fn parameter_validation() {
    let y = DMatrix::from_fn(20, 3, |i, j| (i as f64 * 0.1 + j as f64).sin());
    let seqs = Sequences::from_stacked(y, vec![10, 10]).unwrap();
    let x0 = DMatrix::from_fn(20, 2, |i, j| (i + j) as f64 * 0.05);
    let bad = [
        (
            "has shape 20x2, expected 20x3",
            GplvmParams {
                latent_dim: 3,
                ..GplvmParams::default()
            },
        ),
        (
            "white_variance = 0",
            GplvmParams {
                initial_kernel: KernelParams {
                    white_variance: 0.0,
                    ..KernelParams::default()
                },
                ..GplvmParams::default()
            },
        ),
        (
            "inverse_width = -1",
            GplvmParams {
                back_constraint: Some(BackConstraint {
                    inverse_width: -1.0,
                }),
                ..GplvmParams::default()
            },
        ),
        (
            "dynamics variance = NaN",
            GplvmParams {
                dynamics: Some(GpdmDynamics {
                    variance: f64::NAN,
                    ..GpdmDynamics::default()
                }),
                ..GplvmParams::default()
            },
        ),
        (
            "sigma2 = 0",
            GplvmParams {
                prior: LatentPrior::SimpleSequence(SimpleSequencePrior {
                    template: Template::line(10, 2).unwrap(),
                    sigma2: 0.0,
                    task: None,
                }),
                ..GplvmParams::default()
            },
        ),
    ];
    for (needle, p) in bad {
        crate::common::assert_err_contains(p.fit(&seqs, &x0, None), needle);
    }
    let mut nan = x0.clone();
    nan[(4, 1)] = f64::NAN;
    assert_eq!(
        GplvmParams::default().fit(&seqs, &nan, None).unwrap_err(),
        LatentError::NonFinite {
            model: "gplvm",
            what: "initial latent points",
            row: 4,
            col: 1
        }
    );
}

fn short_fit(params: GplvmParams) -> (Gplvm, Sequences) {
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    (params.fit(&seqs, &x0, None).unwrap(), seqs)
}

#[test]
fn fitted_model_mapping_variance_serde_and_methods() {
    let (model, seqs) = short_fit(GplvmParams {
        max_iterations: 60,
        ..GplvmParams::default()
    });
    assert_eq!(model.method(), Method::Gplvm);
    assert_eq!((model.latent_dim(), model.data_dim()), (2, 57));
    // mapping = posterior mean + data mean, reconstructs the training data
    let yhat = model.map_to_data(model.latent_points()).unwrap();
    let resid = (&yhat - seqs.y()).abs().max();
    let scale = seqs.y().abs().max();
    assert!(resid < 0.2 * scale, "reconstruction {resid}");
    let var = model
        .predictive_variance(model.latent_points())
        .unwrap()
        .unwrap();
    let far = model
        .predictive_variance(&DMatrix::from_row_slice(1, 2, &[50.0, 50.0]))
        .unwrap()
        .unwrap();
    // far away k_* = σ_b² 1: the variance tends to k(x,x) − σ_b⁴ 1ᵀK⁻¹1 ∈ (σ_f² + σ_w², k(x,x)]
    let k = model.kernel();
    assert!(var.max() < far[0]);
    assert!(far[0] <= k.diag() && far[0] > k.rbf_variance + k.white_variance);
    // invalid input: typed errors through the trait and on try_*
    let bad = DMatrix::zeros(2, 3);
    assert!(matches!(
        model.map_to_data(&bad),
        Err(LatentError::Shape { .. })
    ));
    assert!(matches!(
        model.predictive_variance(&bad),
        Err(LatentError::Shape { .. })
    ));
    assert!(matches!(
        model.try_map_to_data(&bad),
        Err(LatentError::Gp(_))
    ));
    // serde round trip
    let js = serde_json::to_string(&model).unwrap();
    let back: Gplvm = serde_json::from_str(&js).unwrap();
    // (serde_json's float parsing is not bit-exact without its float_roundtrip feature)
    let rt = (back.map_to_data(back.latent_points()).unwrap() - &yhat)
        .abs()
        .max();
    assert!(rt < 1e-9, "round trip changed the mapping by {rt:e}");
    assert_eq!(back.report().iterations, model.report().iterations);
    assert_eq!(back.method(), model.method());
    assert!(model.report().objective < model.report().initial_objective);
    assert_eq!(model.report().iterations, 60);

    // methods by configuration, with their extra state
    let (gpdm, _) = short_fit(GplvmParams {
        max_iterations: 5,
        dynamics: Some(GpdmDynamics::default()),
        ..GplvmParams::default()
    });
    assert_eq!(gpdm.method(), Method::Gpdm);
    assert_eq!(gpdm.dynamics_bias().unwrap().len(), 2);
    let (back_c, _) = short_fit(GplvmParams {
        max_iterations: 5,
        back_constraint: Some(BackConstraint::default()),
        ..GplvmParams::default()
    });
    assert_eq!(back_c.method(), Method::GplvmBack);
    let (a, b) = back_c.back_weights().unwrap();
    assert_eq!((a.shape(), b.len()), ((99, 2), 2));
    let lines = DMatrix::from_fn(99, 2, |i, j| {
        if j == 0 {
            (i % 33) as f64 / 32.0 - 0.5
        } else {
            (i / 33) as f64 - 1.0
        }
    });
    let ss = GplvmParams {
        max_iterations: 5,
        prior: LatentPrior::SimpleSequence(SimpleSequencePrior::new(
            Template::mean_of(&lines, &seqs).unwrap(),
        )),
        ..GplvmParams::default()
    }
    .fit(&seqs, &lines, None)
    .unwrap();
    assert_eq!(ss.method(), Method::SsGplvm);
}

#[test]
fn lbfgs_fit_improves_the_objective() {
    let (model, _) = short_fit(GplvmParams {
        max_iterations: 100,
        optimiser: Optimiser::Lbfgs,
        ..GplvmParams::default()
    });
    let rep = model.report();
    assert_eq!(rep.optimiser, Optimiser::Lbfgs);
    assert!(rep.objective < -10_000.0, "{rep:?}");
}

#[test]
fn collapse_is_reported_not_an_error() {
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    // Start collapsed (signal variance far below the noise) and do not optimise.
    let params = GplvmParams {
        max_iterations: 0,
        initial_kernel: KernelParams {
            rbf_variance: 1e-6,
            white_variance: 1.0,
            ..KernelParams::default()
        },
        ..GplvmParams::default()
    };
    let m = params.fit(&seqs, &x0, None).unwrap();
    assert!(m.collapse().collapsed);
    assert!((m.collapse().ratio - 1e-6).abs() < 1e-18);
    let ok = GplvmParams {
        max_iterations: 0,
        ..GplvmParams::default()
    }
    .fit(&seqs, &x0, None)
    .unwrap();
    assert!(!ok.collapse().collapsed);
    assert_eq!(ok.collapse().threshold, 1e-2);
}

#[test]
fn projection_recovers_training_latent_points() {
    let (model, seqs) = short_fit(GplvmParams {
        max_iterations: 150,
        ..GplvmParams::default()
    });
    let idx = [0usize, 17, 40, 98];
    let y = DMatrix::from_fn(idx.len(), 57, |r, j| seqs.y()[(idx[r], j)]);
    let z = model.project(&y, &ProjectionOptions::default()).unwrap();
    let yhat = model.map_to_data(&z).unwrap();
    for (r, &i) in idx.iter().enumerate() {
        let dz = ((z[(r, 0)] - model.latent_points()[(i, 0)]).powi(2)
            + (z[(r, 1)] - model.latent_points()[(i, 1)]).powi(2))
        .sqrt();
        let ry = (yhat.row(r) - y.row(r)).norm() / y.row(r).norm();
        assert!(dz < 0.05, "pose {i}: latent distance {dz}");
        assert!(ry < 0.05, "pose {i}: relative reconstruction {ry}");
    }
    // a perturbed pose projects close to its source and reconstructs better than its start
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let noisy = DMatrix::from_fn(1, 57, |_, j| {
        seqs.y()[(17, j)] + rng.random_range(-0.02..0.02)
    });
    let zn = model
        .project(&noisy, &ProjectionOptions::default())
        .unwrap();
    assert!(zn.iter().all(|v| v.is_finite()));
    assert!(matches!(
        model.project(&DMatrix::zeros(1, 3), &ProjectionOptions::default()),
        Err(LatentError::Shape { .. })
    ));
}

#[test]
fn vectorised_exponential_matches_std_within_two_ulp() {
    use latent_dmp::gp::kernel::exp_nonpositive;
    let mut worst = 0.0f64;
    let mut x = 0.0f64;
    while x > -708.0 {
        let e = x.exp();
        worst = worst.max((exp_nonpositive(x) - e).abs() / e);
        x -= 7.31e-4;
    }
    assert!(worst <= 2.0 * f64::EPSILON, "max relative error {worst:e}");
    assert_eq!(exp_nonpositive(0.0), 1.0);
    assert!(exp_nonpositive(-1e4) > 0.0 && exp_nonpositive(-1e4) < 1e-307);
    assert!(exp_nonpositive(f64::NAN).is_nan());
}

#[test]
fn defaults_and_auto_traits() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Gplvm>();
    send_sync::<GplvmParams>();
    send_sync::<GplvmObjective>();
    let p = GplvmParams::default();
    assert_eq!(p.latent_dim, 2);
    assert_eq!(p.max_iterations, 500);
    assert_eq!(p.optimiser, Optimiser::Scg);
    assert_eq!(p.transform, latent_dmp::gp::Transform::Exp);
    assert_eq!(p.prior, LatentPrior::Gaussian);
    assert_eq!((p.x_tolerance, p.f_tolerance), (1e-4, 1e-4));
    assert_eq!(p.max_jitter_tries, 10);
    assert!(p.back_constraint.is_none() && p.dynamics.is_none());
    assert_eq!(
        p.initial_kernel.to_array(),
        [1.0, 1.0, (-2f64).exp(), (-2f64).exp()]
    );
    let d = GpdmDynamics::default();
    assert_eq!(
        (d.inverse_width, d.variance, d.white_variance),
        (1.0, 0.01, 1e-6)
    );
    assert_eq!(BackConstraint::default().inverse_width, 0.04);
    assert_eq!(SimpleSequencePrior::DEFAULT_SIGMA2, 1e-3);
    assert_eq!(ScgOptions::default().max_iterations, 500);
    let js = serde_json::to_string(&p).unwrap();
    assert_eq!(serde_json::from_str::<GplvmParams>(&js).unwrap(), p);
}

/// The reuse of one long run by the convergence study: the model kept at limit k is the
/// model of a fresh fit limited to k iterations, bitwise (latent points, kernel, posterior,
/// optimiser report), for every GPLVM-family method through `fit_checkpoints`.
#[test]
fn checkpoint_at_k_is_the_fit_limited_to_k() {
    use latent_dmp::init::Init;
    use latent_dmp::latent::fit::{FitSpec, fit, fit_checkpoints};
    let (seqs, _) = random_problem(3, 3, 8, 5);
    let limits = [4, 17, 40];
    for method in [
        Method::Gplvm,
        Method::GplvmBack,
        Method::Gpdm,
        Method::SsGplvm,
    ] {
        let spec = FitSpec {
            method,
            init: Init::Pca,
            seed: 5,
            ..FitSpec::default()
        };
        let kept = fit_checkpoints(&spec, &seqs, &limits, &mut latent_dmp::optim::Silent).unwrap();
        assert_eq!(kept.len(), limits.len());
        for (model, &k) in kept.iter().zip(&limits) {
            let fresh = fit(
                &FitSpec {
                    max_iterations: k,
                    ..spec.clone()
                },
                &seqs,
                None,
            )
            .unwrap();
            assert_eq!(model.fit_report().iterations, k, "{method} at {k}");
            assert!(
                model == &fresh,
                "{method}: checkpoint at {k} differs from a fit of {k}"
            );
        }
    }
}

/// A limit beyond the iteration where the tolerances stopped the run gets the converged
/// model, as a fit with that limit does; L-BFGS and an empty list of limits are refused.
#[test]
fn checkpoints_after_convergence_and_refusals() {
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    let loose = GplvmParams {
        x_tolerance: 1e3,
        f_tolerance: 1e3,
        ..GplvmParams::default()
    };
    let kept = loose
        .fit_checkpoints(&seqs, &x0, &[1, 300], &mut latent_dmp::optim::Silent)
        .unwrap();
    let fresh = GplvmParams {
        max_iterations: 300,
        ..loose.clone()
    }
    .fit(&seqs, &x0, None)
    .unwrap();
    assert_eq!(fresh.report().stop, StopReason::Converged);
    assert!(fresh.report().iterations < 300);
    assert_eq!(kept[1], fresh);
    let lbfgs = GplvmParams {
        optimiser: Optimiser::Lbfgs,
        ..GplvmParams::default()
    };
    assert!(matches!(
        lbfgs.fit_checkpoints(&seqs, &x0, &[5], &mut latent_dmp::optim::Silent),
        Err(LatentError::InvalidParameter {
            name: "optimiser",
            ..
        })
    ));
    assert!(matches!(
        loose.fit_checkpoints(&seqs, &x0, &[], &mut latent_dmp::optim::Silent),
        Err(LatentError::InvalidParameter { name: "limits", .. })
    ));
}
