//! Sparse GPLVM fits: the anchor data with $M = 30$ against the full model, the
//! inducing-point posterior against the dense GP posterior for $M = N$, inducing-point
//! initialisation, validation, serde, projection of new poses.

use crate::common;
use common::*;

use latent_dmp::Sequences;
use latent_dmp::gp::GpPosterior;
use latent_dmp::latent::LatentError;
use latent_dmp::latent::gplvm::sparse::{
    Approximation, InducingInit, SparseGplvm, SparseGplvmParams,
};
use latent_dmp::latent::gplvm::{
    BackConstraint, GplvmParams, LatentPrior, PointObjective, SimpleSequencePrior, Template,
};
use latent_dmp::latent::{LatentModel, Method, ProjectionOptions};
use latent_dmp::optim::Objective;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// $\lVert \mu(X) - Y\rVert_F / \lVert Y - \mathbf 1\bar y^\top\rVert_F$ at the fitted latent
/// points.
fn relative_reconstruction(model: &dyn LatentModel, y: &DMatrix<f64>) -> f64 {
    let yhat = model.map_to_data(model.latent_points()).unwrap();
    let (n, d) = y.shape();
    let mut yc = y.clone();
    for j in 0..d {
        let m = y.column(j).sum() / n as f64;
        yc.column_mut(j).add_scalar_mut(-m);
    }
    (&yhat - y).norm() / yc.norm()
}

/// Mean over the training points of the predictive variance of the model.
fn mean_variance(model: &dyn LatentModel) -> f64 {
    model
        .predictive_variance(model.latent_points())
        .unwrap()
        .unwrap()
        .mean()
}

#[test]
fn anchor_fit_with_30_inducing_points_is_close_to_the_full_model() {
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    let base = GplvmParams::default(); // 500 SCG iterations, as the paper
    let t0 = std::time::Instant::now();
    let full = base.fit(&seqs, &x0, None).unwrap();
    let t_full = t0.elapsed().as_secs_f64();
    let e_full = relative_reconstruction(&full, seqs.y());
    eprintln!(
        "full: f = {:.3}, reconstruction {e_full:.4}, mean variance {:.3e}, {t_full:.2} s",
        full.report().objective,
        mean_variance(&full)
    );
    for approx in [Approximation::Dtc, Approximation::Fitc] {
        let params = SparseGplvmParams {
            base: base.clone(),
            approximation: approx,
            inducing_points: 30,
            ..SparseGplvmParams::default()
        };
        let t0 = std::time::Instant::now();
        let model = params.fit(&seqs, &x0, None).unwrap();
        let t = t0.elapsed().as_secs_f64();
        let e = relative_reconstruction(&model, seqs.y());
        eprintln!(
            "{approx:?} M = 30: f = {:.3}, reconstruction {e:.4}, mean variance {:.3e}, noise {:.3e}, {t:.2} s, {:?} after {} iterations",
            model.report().objective,
            mean_variance(&model),
            model.kernel().white_variance,
            model.report().stop,
            model.report().iterations
        );
        assert!(model.report().objective < model.report().initial_objective);
        assert!(!model.collapse().collapsed);
        // measured: full 0.0140, DTC 0.0144, FITC 0.0143
        assert!(e < 1.25 * e_full, "{approx:?}: {e} vs full {e_full}");
    }
}

#[test]
fn m_equals_n_posterior_matches_the_dense_posterior() {
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    let n = seqs.n_points();
    let base = GplvmParams {
        max_iterations: 0,
        ..GplvmParams::default()
    };
    let dense = GpPosterior::fit(&x0, seqs.y(), base.initial_kernel).unwrap();
    let z = DMatrix::from_fn(7, 2, |i, j| (i as f64 * 0.37 + j as f64).sin() * 1.5);
    let mu_d = dense.mean(&z).unwrap();
    let var_d = dense.variance(&z).unwrap();
    for approx in [Approximation::Dtc, Approximation::Fitc] {
        let model = SparseGplvmParams {
            base: base.clone(),
            approximation: approx,
            inducing_points: n,
            kuu_jitter: 1e-9,
            ..SparseGplvmParams::default()
        }
        .fit(&seqs, &x0, None)
        .unwrap();
        assert_eq!(model.report().iterations, 0);
        assert_eq!(model.inducing_inputs(), &x0);
        let mu = model.map_to_data(&z).unwrap();
        let var = model.predictive_variance(&z).unwrap().unwrap();
        let dm = (&mu - &mu_d).abs().max() / mu_d.abs().max();
        let dv = (&var - &var_d).abs().max() / var_d.abs().max();
        eprintln!("{approx:?} M = N: relative mean gap {dm:.2e}, variance gap {dv:.2e}");
        assert!(dm < 1e-5 && dv < 1e-5, "{approx:?}: {dm} {dv}");
    }
}

#[test]
fn simple_sequence_prior_fit_and_serde_round_trip() {
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    let template = Template::mean_of(&x0, &seqs).unwrap();
    let params = SparseGplvmParams {
        base: GplvmParams {
            max_iterations: 50,
            prior: LatentPrior::SimpleSequence(SimpleSequencePrior::new(template)),
            ..GplvmParams::default()
        },
        approximation: Approximation::Fitc,
        inducing_points: 20,
        inducing_init: InducingInit::KMeansPlusPlus { seed: 7 },
        ..SparseGplvmParams::default()
    };
    let model = params.fit(&seqs, &x0, None).unwrap();
    assert_eq!(model.method(), Method::SsGplvm);
    assert_eq!((model.latent_dim(), model.data_dim()), (2, 57));
    assert_eq!(model.sequence_lengths(), &[33, 33, 33]);
    assert!(model.report().objective < model.report().initial_objective);
    // deterministic
    let again = params.fit(&seqs, &x0, None).unwrap();
    assert_eq!(again, model);
    // serde
    let js = serde_json::to_string(&model).unwrap();
    let back: SparseGplvm = serde_json::from_str(&js).unwrap();
    assert_eq!(back, model);
    let z = model.latent_points().rows(0, 5).into_owned();
    assert_eq!(
        back.map_to_data(&z).unwrap(),
        model.map_to_data(&z).unwrap()
    );
    // variance: positive, grows far from the data, bounded by k(x, x)
    let var = model
        .predictive_variance(model.latent_points())
        .unwrap()
        .unwrap();
    let far = model
        .predictive_variance(&DMatrix::from_row_slice(1, 2, &[50.0, 50.0]))
        .unwrap()
        .unwrap();
    assert!(var.min() > 0.0 && var.max() < far[0]);
    assert!(far[0] <= model.kernel().diag() * (1.0 + 1e-12));
    // invalid latent points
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
        Err(LatentError::Shape { .. })
    ));
    let nan = DMatrix::from_element(1, 2, f64::NAN);
    assert!(matches!(
        model.try_predictive_variance(&nan),
        Err(LatentError::NonFinite { .. })
    ));
}

#[test]
fn inducing_initialisation() {
    let x0 = DMatrix::from_fn(11, 2, |i, j| i as f64 + 0.5 * j as f64);
    let ev = InducingInit::EvenlySpaced.select(&x0, 3).unwrap();
    // rows ⌊(2k+1)·11/6⌋ = 1, 5, 9
    assert_eq!(ev.column(0).as_slice(), &[1.0, 5.0, 9.0]);
    assert_eq!(InducingInit::EvenlySpaced.select(&x0, 11).unwrap(), x0);
    // k-means++: distinct rows of X0, seeded
    let km = InducingInit::KMeansPlusPlus { seed: 1 }
        .select(&x0, 6)
        .unwrap();
    let mut rows: Vec<i64> = km.column(0).iter().map(|v| *v as i64).collect();
    assert_eq!(
        km,
        InducingInit::KMeansPlusPlus { seed: 1 }
            .select(&x0, 6)
            .unwrap()
    );
    rows.sort_unstable();
    rows.dedup();
    assert_eq!(rows.len(), 6);
    assert_eq!(
        InducingInit::KMeansPlusPlus { seed: 1 }
            .select(&x0, 11)
            .unwrap()
            .nrows(),
        11
    );
    // k-means++ spreads: with two far clusters and M = 2 both clusters are hit
    let two = DMatrix::from_fn(20, 1, |i, _| if i < 10 { i as f64 * 1e-3 } else { 100.0 });
    for seed in 0..10 {
        let s = InducingInit::KMeansPlusPlus { seed }
            .select(&two, 2)
            .unwrap();
        assert!((s[(0, 0)] - s[(1, 0)]).abs() > 50.0, "seed {seed}");
    }
    assert!(matches!(
        InducingInit::EvenlySpaced.select(&x0, 12),
        Err(LatentError::InvalidParameter {
            name: "inducing_points",
            ..
        })
    ));
    assert!(matches!(
        InducingInit::Given(DMatrix::zeros(3, 1)).select(&x0, 3),
        Err(LatentError::Shape { .. })
    ));
}

#[test]
fn validation_errors() {
    let y = DMatrix::from_fn(10, 2, |i, j| (i as f64 * 0.3 + j as f64).sin());
    let seqs = Sequences::from_stacked(y, vec![10]).unwrap();
    let x0 = DMatrix::from_fn(10, 2, |i, j| (i + j) as f64 * 0.1);
    let ok = SparseGplvmParams {
        inducing_points: 4,
        ..SparseGplvmParams::default()
    };
    assert!(ok.validate(&seqs, &x0).is_ok());
    let too_many = SparseGplvmParams {
        inducing_points: 11,
        ..ok.clone()
    };
    assert_eq!(
        too_many.validate(&seqs, &x0),
        Err(LatentError::InvalidParameter {
            model: "sparse-gplvm",
            name: "inducing_points",
            value: "11".into(),
            expected: "between 1 and 10 (the latent points)".into(),
        })
    );
    let back = SparseGplvmParams {
        base: GplvmParams {
            back_constraint: Some(BackConstraint::default()),
            ..GplvmParams::default()
        },
        ..ok.clone()
    };
    assert!(matches!(
        back.fit(&seqs, &x0, None),
        Err(LatentError::InvalidParameter {
            name: "back_constraint",
            ..
        })
    ));
    let jit = SparseGplvmParams {
        kuu_jitter: -1.0,
        ..ok.clone()
    };
    assert!(matches!(
        jit.validate(&seqs, &x0),
        Err(LatentError::InvalidParameter {
            name: "kuu_jitter",
            ..
        })
    ));
    let mut bad_x0 = x0.clone();
    bad_x0[(3, 1)] = f64::INFINITY;
    assert!(matches!(
        ok.fit(&seqs, &bad_x0, None),
        Err(LatentError::NonFinite { row: 3, col: 1, .. })
    ));
    // defaults
    let d = SparseGplvmParams::default();
    assert_eq!(d.approximation, Approximation::Fitc);
    assert_eq!((d.inducing_points, d.kuu_jitter), (100, 1e-6));
    assert_eq!(d.inducing_init, InducingInit::EvenlySpaced);
    assert_eq!(d.base, GplvmParams::default());
    let js = serde_json::to_string(&d).unwrap();
    assert_eq!(serde_json::from_str::<SparseGplvmParams>(&js).unwrap(), d);
}

/// A FITC model on a random problem (48 points, 12 inducing points, 60 SCG iterations).
fn small_fitc(prior: LatentPrior) -> (Sequences, SparseGplvm) {
    let (seqs, x0) = random_problem(31, 4, 12, 5);
    let params = SparseGplvmParams {
        base: GplvmParams {
            max_iterations: 60,
            prior,
            ..GplvmParams::default()
        },
        inducing_points: 12,
        ..SparseGplvmParams::default()
    };
    let model = params.fit(&seqs, &x0, None).unwrap();
    (seqs, model)
}

#[test]
fn sparse_posterior_view_matches_the_model() {
    for approx in [Approximation::Dtc, Approximation::Fitc] {
        let (seqs, x0) = random_problem(17, 3, 10, 4);
        let model = SparseGplvmParams {
            base: GplvmParams {
                max_iterations: 30,
                ..GplvmParams::default()
            },
            approximation: approx,
            inducing_points: 9,
            ..SparseGplvmParams::default()
        }
        .fit(&seqs, &x0, None)
        .unwrap();
        let post = model.posterior().unwrap();
        assert_eq!(post.inputs(), model.inducing_inputs());
        let z = DMatrix::from_fn(9, 2, |i, j| (i as f64 * 0.61 + 2.0 * j as f64).sin() * 2.0);
        let dm = (post.mean(&z).unwrap() - model.map_to_data(&z).unwrap())
            .abs()
            .max();
        let dv = (post.variance(&z).unwrap() - model.predictive_variance(&z).unwrap().unwrap())
            .abs()
            .max();
        assert!(dm < 1e-12 && dv < 1e-12, "{approx:?}: {dm:e} {dv:e}");
    }
}

/// The point-likelihood gradient holds for any symmetric positive semi-definite matrix in
/// place of $K^{-1}$, which is what the sparse projection relies on ($K_{uu}^{-1} - A^{-1}$).
/// Random well-conditioned parts are used: a fitted model's $K_{uu}^{-1} - A^{-1}$ cancels
/// several digits in the variance, which drowns central differences in rounding noise.
#[test]
fn point_gradient_holds_for_any_symmetric_precision() {
    let mut rng = ChaCha8Rng::seed_from_u64(2007);
    for trial in 0..10 {
        let m = rng.random_range(2..15);
        let q = rng.random_range(1..4);
        let d = rng.random_range(1..6);
        let kernel = random_kernel(&mut rng);
        let xu = DMatrix::from_fn(m, q, |_, _| rng.random_range(-1.5..1.5));
        let alpha = DMatrix::from_fn(m, d, |_, _| rng.random_range(-1.0..1.0));
        let mean = nalgebra::DVector::from_fn(d, |_, _| rng.random_range(-1.0..1.0));
        let s = DMatrix::from_fn(m, m, |_, _| rng.random_range(-1.0..1.0));
        let xs: Vec<f64> = (0..q).map(|_| rng.random_range(-2.0..2.0)).collect();
        let at = DMatrix::from_row_slice(1, q, &xs);
        // shrink W = c S Sᵀ until the variance at xs is at least half the prior variance
        let mut c = 1.0 / m as f64;
        let post = loop {
            let w = &s * s.transpose() * c;
            let post =
                GpPosterior::from_parts(xu.clone(), kernel, mean.clone(), alpha.clone(), w, 0.0)
                    .unwrap();
            if post.variance(&at).unwrap()[0] >= 0.5 * kernel.diag() {
                break post;
            }
            c *= 0.5;
        };
        let y: Vec<f64> = (0..d).map(|_| rng.random_range(-1.5..1.5)).collect();
        let mut obj = PointObjective::new(&post, y, trial % 2 == 0).unwrap();
        let mut g = vec![0.0; q];
        assert!(obj.value_and_gradient(&xs, &mut g).is_finite());
        let err = fd_error_over(&mut obj, &xs, &g, 0..q, 1e-6);
        assert!(err < 1e-6, "trial {trial} (M={m}, q={q}, D={d}): {err:e}");
    }
}

#[test]
fn sparse_projection_recovers_poses_of_the_mapping_and_beats_its_start() {
    for prior in [LatentPrior::Gaussian, LatentPrior::None] {
        let (seqs, model) = small_fitc(prior.clone());
        let lat = model.latent_points();
        let recon = model.map_to_data(lat).unwrap();
        // poses the mapping produces between consecutive latent points of a sequence
        let z = DMatrix::from_fn(5, 2, |r, c| {
            let i = 2 * r + 1;
            0.4 * lat[(i, c)] + 0.6 * lat[(i + 1, c)]
        });
        let targets = model.map_to_data(&z).unwrap();
        let opts = ProjectionOptions {
            iterations: 500,
            x_tolerance: 1e-10,
            f_tolerance: 1e-12,
        };
        let zp = model.project(&targets, &opts).unwrap();
        let back = model.map_to_data(&zp).unwrap();
        let post = model.posterior().unwrap();
        let gaussian = matches!(prior, LatentPrior::Gaussian);
        for r in 0..5 {
            let nearest = (0..recon.nrows())
                .min_by(|&a, &b| {
                    let da = (recon.row(a) - targets.row(r)).norm();
                    let db = (recon.row(b) - targets.row(r)).norm();
                    da.total_cmp(&db)
                })
                .unwrap();
            let y: Vec<f64> = targets.row(r).iter().copied().collect();
            let mut obj = PointObjective::new(&post, y, gaussian).unwrap();
            let mut g = vec![0.0; 2];
            let start: Vec<f64> = lat.row(nearest).iter().copied().collect();
            let x: Vec<f64> = zp.row(r).iter().copied().collect();
            let f_start = obj.value_and_gradient(&start, &mut g);
            let f_end = obj.value_and_gradient(&x, &mut g);
            assert!(f_end <= f_start, "{prior:?} pose {r}: {f_end} > {f_start}");
            let mut g0 = vec![0.0; 2];
            obj.value_and_gradient(&start, &mut g0);
            obj.value_and_gradient(&x, &mut g);
            let zt: Vec<f64> = z.row(r).iter().copied().collect();
            let f_true = obj.value_and_gradient(&zt, &mut [0.0; 2]);
            // A stationary point at least as likely as the point that generated the pose
            // (the likelihood's variance term moves the optimum slightly off it, so the
            // pose is not reproduced exactly). Measured: |g| falls by 1e-8 to 1e-13, the
            // reconstruction error by 13 to 900 times.
            assert!(
                f_end <= f_true + 1e-9 * f_true.abs(),
                "{prior:?} pose {r}: {f_end} > {f_true}"
            );
            let (gn, gn0) = (g[0].hypot(g[1]), g0[0].hypot(g0[1]));
            assert!(
                gn <= 1e-4 * gn0,
                "{prior:?} pose {r}: |g| {gn:e} from {gn0:e}"
            );
            let err = (back.row(r) - targets.row(r)).norm();
            let err0 = (recon.row(nearest) - targets.row(r)).norm();
            assert!(
                err < 0.5 * err0,
                "{prior:?} pose {r}: {err:e} vs start {err0:e}"
            );
        }
        assert_eq!(model.project(&targets, &opts).unwrap(), zp);
        assert_eq!(seqs.y().ncols(), model.data_dim());
    }
}

#[test]
fn sparse_projection_rejects_bad_poses_with_typed_errors() {
    let (_, model) = small_fitc(LatentPrior::Gaussian);
    let opts = ProjectionOptions::default();
    assert!(matches!(
        model.project(&DMatrix::zeros(1, 4), &opts),
        Err(LatentError::Shape { found_cols: 4, .. })
    ));
    let mut y = DMatrix::zeros(3, 5);
    y[(2, 1)] = f64::INFINITY;
    assert!(matches!(
        model.project(&y, &opts),
        Err(LatentError::NonFinite { row: 2, col: 1, .. })
    ));
    let bad = ProjectionOptions {
        f_tolerance: f64::NAN,
        ..opts
    };
    crate::common::assert_err_contains(
        model.project(&DMatrix::zeros(1, 5), &bad),
        "f_tolerance = NaN",
    );
}
