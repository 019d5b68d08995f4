//! Numerical robustness: optimiser steps whose objective or gradient is not finite are
//! rejected and counted, never accepted; kernels that are not numerically positive definite
//! (duplicate inputs, vanishing white noise) are handled by Cholesky jitter or a typed error,
//! never by NaN results.

use crate::common;

use common::{S, T, anchor_data, ppca};
use latent_dmp::Sequences;
use latent_dmp::gp::{GpError, GpPosterior, KernelParams};
use latent_dmp::latent::LatentError;
use latent_dmp::latent::LatentModel;
use latent_dmp::latent::gplvm::GplvmParams;
use latent_dmp::optim::{Objective, ScgOptions, scg};
use nalgebra::DMatrix;

fn all_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// GPLVM on the anchor data scaled by 1e100: the objective (≈ 6e202) is finite at the start,
/// but every SCG trial step overflows. Each is rejected and recorded in the report; the
/// returned model is the finite starting point, not NaN.
#[test]
fn gplvm_records_non_finite_steps_and_keeps_the_last_finite_point() {
    let y = anchor_data() * 1e100;
    let seqs = Sequences::from_stacked(y, vec![T; S]).unwrap();
    let x0 = ppca(seqs.y(), 2);
    let params = GplvmParams {
        max_iterations: 30,
        ..GplvmParams::default()
    };
    let m = params.fit(&seqs, &x0, None).unwrap();
    let r = m.report();
    assert!(
        r.initial_objective.is_finite() && r.initial_objective > 1e200,
        "{r:?}"
    );
    assert_eq!(r.iterations, 30);
    assert_eq!(r.non_finite_steps, 30, "{r:?}");
    assert!(r.rejected_steps >= r.non_finite_steps);
    assert_eq!(r.objective, r.initial_objective);
    assert!(r.trace.iter().all(|f| f.is_finite()), "{:?}", r.trace);
    assert!(all_finite(m.latent_points()));
    assert_eq!(m.latent_points(), &x0);
    let k = m.kernel();
    assert!(
        [
            k.inverse_width,
            k.rbf_variance,
            k.bias_variance,
            k.white_variance
        ]
        .iter()
        .all(|v| v.is_finite() && *v > 0.0)
    );
    assert!(all_finite(&m.map_to_data(&x0).unwrap()));
    // Scaled by 1e200, the objective overflows already at the start: a typed error.
    let y = anchor_data() * 1e200;
    let seqs = Sequences::from_stacked(y, vec![T; S]).unwrap();
    let e = params.fit(&seqs, &x0, None).unwrap_err();
    assert!(matches!(e, LatentError::Optim { .. }), "{e:?}");
}

/// A quadratic with its minimum at (3, 0) whose domain is the disc |x| < 2 (NaN outside):
/// SCG's long steps leave the domain, are rejected and counted, and the iterates stay inside
/// and approach the boundary point (2, 0).
struct FencedQuadratic {
    calls_outside: usize,
}

impl Objective for FencedQuadratic {
    fn dim(&self) -> usize {
        2
    }
    fn value_and_gradient(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
        if x[0] * x[0] + x[1] * x[1] >= 4.0 {
            self.calls_outside += 1;
            g.fill(f64::NAN);
            return f64::NAN;
        }
        g[0] = 2.0 * (x[0] - 3.0);
        g[1] = 2.0 * x[1];
        (x[0] - 3.0).powi(2) + x[1] * x[1]
    }
}

#[test]
fn scg_rejects_steps_outside_the_domain() {
    let mut f = FencedQuadratic { calls_outside: 0 };
    let opts = ScgOptions {
        max_iterations: 200,
        x_tolerance: 1e-12,
        f_tolerance: 1e-12,
    };
    let (x, r) = scg(&mut f, &[0.0, 0.5], &opts).unwrap();
    assert!(r.non_finite_steps > 0, "{r:?}");
    assert!(f.calls_outside >= r.non_finite_steps);
    assert!(x[0] * x[0] + x[1] * x[1] < 4.0, "{x:?}");
    assert!(r.objective.is_finite() && r.objective < r.initial_objective);
    assert!(r.trace.iter().all(|v| v.is_finite()));
    assert!(
        r.trace.windows(2).all(|w| w[1] <= w[0]),
        "monotone: {:?}",
        r.trace
    );
    // Inside the disc f >= 1 (the value at (2, 0)); from f = 9.25 the fit gets within 0.1
    // of it (the NaN barrier also spoils curvature probes, so SCG creeps along the edge).
    assert!(r.objective >= 1.0 && r.objective < 1.1, "{r:?}");
    assert!(r.non_finite_probes > 0, "{r:?}");
}

/// Ten identical inputs and a white variance of 1e-300: K is rank one. The Cholesky jitter
/// makes it positive definite (or the fit says why not); the posterior is finite.
#[test]
fn duplicate_inputs_with_vanishing_noise_are_jittered() {
    let x = DMatrix::from_element(10, 2, 0.5);
    let y = DMatrix::from_fn(10, 3, |i, j| (i + j) as f64 * 0.1);
    let k = KernelParams {
        white_variance: 1e-300,
        ..KernelParams::default()
    };
    match GpPosterior::fit(&x, &y, k) {
        Ok(post) => {
            assert!(post.jitter() > 0.0, "a singular K needs jitter");
            let z = DMatrix::from_fn(4, 2, |i, j| 0.5 + 0.1 * (i as f64 - j as f64));
            assert!(all_finite(&post.mean(&z).unwrap()));
            let v = post.variance(&z).unwrap();
            assert!(v.iter().all(|s| s.is_finite()), "{v:?}");
        }
        Err(e) => assert!(matches!(e, GpError::Linalg(_)), "{e:?}"),
    }
}

/// GPLVM started from duplicate latent points (all sequences on the same spot) with a tiny
/// initial white variance: the fit either succeeds with finite parameters and points, or
/// fails with a typed error; it never returns NaN.
#[test]
fn gplvm_from_duplicate_latents_and_tiny_noise_stays_finite() {
    let seqs = Sequences::from_stacked(anchor_data(), vec![T; S]).unwrap();
    let n = seqs.n_points();
    let x0 = DMatrix::from_fn(n, 2, |i, j| ((i % T) as f64 / T as f64) - 0.3 * j as f64);
    let mut params = GplvmParams {
        max_iterations: 60,
        ..GplvmParams::default()
    };
    params.initial_kernel.white_variance = 1e-300;
    match params.fit(&seqs, &x0, None) {
        Ok(m) => {
            let r = m.report();
            assert!(
                r.objective.is_finite() && r.objective <= r.initial_objective,
                "{r:?}"
            );
            assert!(all_finite(m.latent_points()));
            assert!(m.jitter().is_finite());
            assert!(all_finite(&m.map_to_data(m.latent_points()).unwrap()));
            let v = m.predictive_variance(m.latent_points()).unwrap().unwrap();
            assert!(v.iter().all(|s| s.is_finite() && *s >= 0.0));
        }
        Err(e) => assert!(
            matches!(
                e,
                LatentError::Linalg(_) | LatentError::Gp(_) | LatentError::Optim { .. }
            ),
            "{e:?}"
        ),
    }
}
