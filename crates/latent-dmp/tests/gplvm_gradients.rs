//! Every analytic gradient of the GPLVM family against central finite differences on random
//! inputs (seeded).
//!
//! Tolerance: $|g_{fd} - g| \le 10^{-6}\max(1, |g|, |g_{fd}|)$ with step $h = 10^{-6}$ (the
//! truncation error is $O(h^2 f''')$, the rounding error about $\varepsilon |f| / h \approx
//! 10^{-8}$ for $|f| \sim 100$).

use crate::common;
use common::{fd_error_over, random_kernel, random_problem};

use latent_dmp::gp::{GpPosterior, Transform};
use latent_dmp::latent::gplvm::{
    BackConstraint, GpdmDynamics, GplvmObjective, GplvmParams, LatentPrior, PointObjective,
    SimpleSequencePrior, Template,
};
use latent_dmp::optim::Objective;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const H: f64 = 1e-6;
const TOL: f64 = 1e-6;

/// Max relative FD error over all coordinates.
fn fd_error(obj: &mut dyn Objective, p: &[f64]) -> f64 {
    let n = obj.dim();
    let mut g = vec![0.0; n];
    let f0 = obj.value_and_gradient(p, &mut g);
    assert!(f0.is_finite());
    fd_error_over(obj, p, &g, 0..n, H)
}

fn check(params: GplvmParams, seed: u64) {
    check_tol(params, seed, TOL);
}

fn check_tol(params: GplvmParams, seed: u64, tol: f64) {
    let (seqs, x0) = random_problem(seed, 2, 6, 4);
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1000);
    let params = GplvmParams {
        initial_kernel: random_kernel(&mut rng),
        ..params
    };
    let mut obj = GplvmObjective::new(&params, &seqs, &x0).unwrap();
    let p = obj.initial_point();
    let err = fd_error(&mut obj, &p);
    eprintln!(
        "{:?} {:?} seed {seed}: max FD error {err:.2e}",
        params.method(),
        params.transform
    );
    assert!(
        err < tol,
        "seed {seed}: FD error {err:e} for {:?}",
        params.method()
    );
}

#[test]
fn gplvm_gradients_all_priors_both_transforms() {
    for seed in 0..4 {
        for transform in [Transform::Exp, Transform::SoftPlus] {
            for prior in [LatentPrior::None, LatentPrior::Gaussian] {
                check(
                    GplvmParams {
                        transform,
                        prior,
                        ..GplvmParams::default()
                    },
                    seed,
                );
            }
        }
    }
}

#[test]
fn simple_sequence_prior_gradient() {
    for seed in 10..14 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let template =
            Template::from_matrix(DMatrix::from_fn(6, 2, |_, _| rng.random_range(-1.0..1.0)))
                .unwrap();
        for sigma2 in [1e-3, 0.1] {
            for transform in [Transform::Exp, Transform::SoftPlus] {
                check(
                    GplvmParams {
                        transform,
                        prior: LatentPrior::SimpleSequence(SimpleSequencePrior {
                            template: template.clone(),
                            sigma2,
                            task: None,
                        }),
                        ..GplvmParams::default()
                    },
                    seed,
                );
            }
        }
    }
}

#[test]
fn gpdm_gradient() {
    for seed in 20..24 {
        for transform in [Transform::Exp, Transform::SoftPlus] {
            // The paper's dynamics kernel (white 1e-6, condition number ~1e4 here) amplifies
            // the FD rounding error: 1e-5 for it (the numpy reference reports 2e-6 on the
            // anchor data), 1e-6 for a well-conditioned dynamics kernel.
            for (dynamics, tol) in [
                (GpdmDynamics::default(), 1e-5),
                (
                    GpdmDynamics {
                        inverse_width: 0.7,
                        variance: 0.5,
                        white_variance: 0.05,
                    },
                    TOL,
                ),
            ] {
                check_tol(
                    GplvmParams {
                        transform,
                        dynamics: Some(dynamics),
                        ..GplvmParams::default()
                    },
                    seed,
                    tol,
                );
            }
        }
    }
}

#[test]
fn back_constraint_gradient() {
    for seed in 30..34 {
        for transform in [Transform::Exp, Transform::SoftPlus] {
            check(
                GplvmParams {
                    transform,
                    back_constraint: Some(BackConstraint { inverse_width: 0.5 }),
                    ..GplvmParams::default()
                },
                seed,
            );
        }
    }
}

#[test]
fn back_constraint_interpolates_initial_points() {
    let (seqs, x0) = random_problem(40, 2, 6, 4);
    let params = GplvmParams {
        back_constraint: Some(BackConstraint { inverse_width: 0.5 }),
        ..GplvmParams::default()
    };
    let obj = GplvmObjective::new(&params, &seqs, &x0).unwrap();
    let (x, k) = obj.unpack(&obj.initial_point()).unwrap();
    assert!((x - &x0).abs().max() < 1e-8);
    assert!((k.rbf_variance - 1.0).abs() < 1e-15);
}

#[test]
fn projection_objective_gradient() {
    for seed in 50..54 {
        let (seqs, x0) = random_problem(seed, 2, 6, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let k = random_kernel(&mut rng);
        let post = GpPosterior::fit(&x0, seqs.y(), k).unwrap();
        for gaussian in [false, true] {
            let y: Vec<f64> = (0..4).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut obj = PointObjective::new(&post, y, gaussian).unwrap();
            let xs = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            let err = fd_error(&mut obj, &xs);
            eprintln!("projection seed {seed}: max FD error {err:.2e}");
            assert!(err < TOL, "seed {seed}: projection FD error {err:e}");
            let mut g1 = [0.0; 1];
            crate::common::assert_err_contains(
                post.point_log_likelihood(&xs, &[0.0; 4], &mut g1),
                "gradient buffer: expected 2, found 1",
            );
        }
        crate::common::assert_err_contains(
            PointObjective::new(&post, vec![0.0; 3], true),
            "pose: expected 4, found 3",
        );
    }
}

#[test]
fn transforms_round_trip_and_grad_factor() {
    for t in [Transform::Exp, Transform::SoftPlus] {
        for theta in [1e-6, 1e-3, 0.1, 1.0, 7.5, 30.0] {
            let a = t.to_unconstrained(theta);
            assert!((t.to_param(a) - theta).abs() < 1e-12 * theta.max(1.0));
            let fd = (t.to_param(a + 1e-6) - t.to_param(a - 1e-6)) / 2e-6;
            let gf = t.grad_factor(theta);
            assert!(
                (fd - gf).abs() < 1e-6 * gf.max(1e-6),
                "{t:?} θ={theta}: {fd} vs {gf}"
            );
        }
    }
    // GPmat clamps.
    assert_eq!(Transform::Exp.to_param(100.0), 36f64.exp());
    assert_eq!(Transform::Exp.to_param(-100.0), (-36f64).exp());
    assert_eq!(Transform::SoftPlus.to_param(50.0), 50.0);
    assert_eq!(Transform::SoftPlus.to_param(-50.0), f64::EPSILON);
}
