//! Numerical properties of the DMP engine: reproduction accuracy, the affine goal scaling,
//! time rescaling, sampling, degenerate dimensions, RK4 order and the weight fit.
#![allow(clippy::needless_range_loop)]

use latent_dmp::dmp::{
    Basis, DegenerateScaling, Derivatives, Dmp, DmpParams, Formulation, Modulation, Scaling,
    StartVelocity, finite_difference_derivatives, integrate::integrate_direct, phase,
    spline_derivatives,
};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// nMSE of a reproduction against its demonstration (same shapes, finite).
fn nmse(reference: &DMatrix<f64>, estimate: &DMatrix<f64>) -> f64 {
    latent_dmp::eval::nmse(reference, estimate).expect("same shapes, finite values")
}

const K: usize = 33;
const D: usize = 57;

/// Smooth random demo, family A: min-jerk transition plus a windowed sum of two sinusoids
/// (window $64 s^3 (1-s)^3$: starts and ends at rest).
fn demo_a(seed: u64, times: &[f64]) -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (t0, dur) = (times[0], times[times.len() - 1] - times[0]);
    let mut y = DMatrix::zeros(times.len(), D);
    for j in 0..D {
        let z0: f64 = rng.random_range(-1.0..1.0);
        let gap: f64 = rng.random_range(0.3..2.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let waves: Vec<(f64, f64)> = (0..2)
            .map(|_| (rng.random_range(-0.5..0.5), rng.random_range(0.0..2.0 * PI)))
            .collect();
        for (i, t) in times.iter().enumerate() {
            let s = (t - t0) / dur;
            let mj = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
            let w = 64.0 * (s * (1.0 - s)).powi(3);
            let b: f64 = waves
                .iter()
                .enumerate()
                .map(|(k, (a, p))| a * (2.0 * PI * (k + 1) as f64 * s + p).sin())
                .sum();
            y[(i, j)] = z0 + gap * mj + w * b;
        }
    }
    y
}

/// Family B: a sum of three Gaussian bumps on a min-jerk transition, started with a nonzero
/// velocity (bumps are not windowed).
fn demo_b(seed: u64, times: &[f64]) -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xB);
    let (t0, dur) = (times[0], times[times.len() - 1] - times[0]);
    let mut y = DMatrix::zeros(times.len(), D);
    for j in 0..D {
        let z0: f64 = rng.random_range(-1.0..1.0);
        let gap: f64 = rng.random_range(0.3..2.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let bumps: Vec<(f64, f64, f64)> = (0..3)
            .map(|_| {
                (
                    rng.random_range(-0.4..0.4),
                    rng.random_range(0.1..0.9),
                    rng.random_range(0.1..0.25),
                )
            })
            .collect();
        for (i, t) in times.iter().enumerate() {
            let s = (t - t0) / dur;
            let mj = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
            let b: f64 = bumps
                .iter()
                .map(|(a, c, w)| a * (-(s - c) * (s - c) / (2.0 * w * w)).exp())
                .sum();
            y[(i, j)] = z0 + gap * mj + b;
        }
    }
    y
}

fn uniform_times(k: usize, dur: f64) -> Vec<f64> {
    (0..k).map(|i| dur * i as f64 / (k - 1) as f64).collect()
}

/// Non-uniform times: uniform grid jittered by up to ±30 % of a step, offset start.
fn jittered_times(seed: u64, k: usize, dur: f64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1000);
    let h = dur / (k - 1) as f64;
    (0..k)
        .map(|i| {
            let j = if i == 0 || i == k - 1 {
                0.0
            } else {
                rng.random_range(-0.3..0.3)
            };
            5.0 + h * (i as f64 + j)
        })
        .collect()
}

fn random_modulation(dmp: &Dmp, rng: &mut ChaCha8Rng) -> Modulation {
    // New start anywhere near the old one; new gap = old gap × ratio in [0.71, 1.90].
    let z0: Vec<f64> = dmp
        .start()
        .iter()
        .map(|z| z + rng.random_range(-0.5..0.5))
        .collect();
    let g: Vec<f64> = (0..dmp.dim())
        .map(|j| z0[j] + (dmp.goal()[j] - dmp.start()[j]) * rng.random_range(0.71..1.90))
        .collect();
    Modulation::default().with_start(z0).with_goal(g)
}

/// Parameters with the 7-point stencil: the tests of the transformation system's properties
/// (affine modulation, degenerate dimensions, non-uniform times) check bounds of 1e-5 that
/// the default second-order estimator (reproduction nMSE ~4e-4 on these demonstrations, see
/// `every_derivative_estimator_reproduces_smooth_demos_at_its_documented_accuracy`) does
/// not resolve.
fn accurate() -> DmpParams {
    DmpParams {
        derivatives: Derivatives::FiniteDifference { points: 7 },
        ..DmpParams::default()
    }
}

#[test]
fn reproduction_of_smooth_demos_reaches_1e_5() {
    let p = accurate();
    let mut worst: f64 = 0.0;
    for seed in 0..8 {
        let dur = 0.5 + seed as f64;
        let times = if seed % 2 == 0 {
            uniform_times(K, dur)
        } else {
            jittered_times(seed, K, dur)
        };
        for (name, y) in [("A", demo_a(seed, &times)), ("B", demo_b(seed, &times))] {
            let dmp = Dmp::learn(&p, &times, &y).unwrap();
            let sv = if name == "B" {
                StartVelocity::Demo
            } else {
                StartVelocity::Zero
            };
            let m = Modulation::default().with_start_velocity(sv);
            let (repro, t_eval) = if seed % 2 == 0 {
                (dmp.generate(&m, K).unwrap().pos, times.clone())
            } else {
                // Non-uniform demo: compare at its own times with the stepper (exact times).
                let mut st = dmp.stepper(&m).unwrap();
                let mut pos = DMatrix::zeros(K, D);
                pos.row_mut(0).copy_from_slice(&st.state().pos);
                for i in 1..K {
                    let dt = (times[i] - times[i - 1]) / 8.0;
                    for _ in 0..8 {
                        st.step(dt).unwrap();
                    }
                    pos.row_mut(i).copy_from_slice(&st.state().pos);
                }
                (pos, times.clone())
            };
            assert_eq!(t_eval.len(), K);
            let e = nmse(&y, &repro);
            assert!(e <= 1e-5, "family {name} seed {seed}: repro nMSE {e:e}");
            worst = worst.max(e);
        }
    }
    println!("worst reproduction nMSE (57 x 33, 16 demos): {worst:e}");
}

/// Worst reproduction nMSE of the 16 smooth demonstrations of
/// `reproduction_of_smooth_demos_reaches_1e_5` (uniform sample times) under `p`.
fn worst_uniform_reproduction(p: &DmpParams) -> f64 {
    let mut worst: f64 = 0.0;
    for seed in 0..8 {
        let times = uniform_times(K, 0.5 + seed as f64);
        for (y, sv) in [
            (demo_a(seed, &times), StartVelocity::Zero),
            (demo_b(seed, &times), StartVelocity::Demo),
        ] {
            let dmp = Dmp::learn(p, &times, &y).unwrap();
            let m = Modulation::default().with_start_velocity(sv);
            let repro = dmp.generate(&m, K).unwrap().pos;
            worst = worst.max(nmse(&y, &repro));
        }
    }
    worst
}

#[test]
fn every_derivative_estimator_reproduces_smooth_demos_at_its_documented_accuracy() {
    // The accuracies documented in dmp/params.rs, measured with these demonstrations (57
    // dimensions x 33 uniform samples): the second-order estimators (the default among them)
    // reach a few 1e-4, the smoothing differentiator ~1e-3, the high-order stencils 1e-6.
    // Each bound is the measured worst case rounded up to the next 1-2-5 step.
    for (der, bound) in [
        (Derivatives::RepeatedGradient, 5e-4),
        (Derivatives::CentralDifference, 2e-4),
        (
            Derivatives::SavitzkyGolay {
                window: 7,
                order: 3,
            },
            2e-3,
        ),
        (Derivatives::FiniteDifference { points: 5 }, 2e-6),
        (Derivatives::FiniteDifference { points: 7 }, 1e-6),
        (Derivatives::Spline, 2e-5),
    ] {
        let p = DmpParams {
            derivatives: der,
            ..DmpParams::default()
        };
        let e = worst_uniform_reproduction(&p);
        println!("{}: worst reproduction nMSE {e:e}", der.name());
        assert!(e <= bound, "{}: {e:e} > {bound:e}", der.name());
    }
}

#[test]
fn spline_derivatives_option_is_close_and_documented_worse() {
    let p = DmpParams {
        derivatives: Derivatives::Spline,
        ..DmpParams::default()
    };
    let times = uniform_times(K, 1.0);
    let y = demo_a(3, &times);
    let e_spline = nmse(
        &y,
        &Dmp::learn(&p, &times, &y)
            .unwrap()
            .generate(&Modulation::default(), K)
            .unwrap()
            .pos,
    );
    let e_fd = nmse(
        &y,
        &Dmp::learn(&accurate(), &times, &y)
            .unwrap()
            .generate(&Modulation::default(), K)
            .unwrap()
            .pos,
    );
    println!("repro nMSE: spline {e_spline:e}, 7-point differences {e_fd:e}");
    assert!(e_spline < 1e-4);
    assert!(e_fd < e_spline);
}

#[test]
fn new_start_and_goal_is_the_affine_map_of_the_reproduction() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for seed in 0..4 {
        let times = uniform_times(K, 1.0 + seed as f64);
        let y = demo_a(seed, &times);
        let dmp = Dmp::learn(&accurate(), &times, &y).unwrap();
        assert!(dmp.degenerate_dims().is_empty());
        let repro = dmp.generate(&Modulation::default(), K).unwrap();
        let e_repro = nmse(&y, &repro.pos);
        let m = random_modulation(&dmp, &mut rng);
        let s = dmp.amplification(&m).unwrap();
        let gen_ = dmp.generate(&m, K).unwrap();
        let (z0, g) = (m.z0.clone().unwrap(), m.g.clone().unwrap());
        let mut affine_repro = repro.pos.clone();
        let mut affine_demo = y.clone();
        for j in 0..D {
            assert!((s[j] - (g[j] - z0[j]) / (dmp.goal()[j] - dmp.start()[j])).abs() < 1e-12);
            for i in 0..K {
                affine_repro[(i, j)] = z0[j] + s[j] * (repro.pos[(i, j)] - dmp.start()[j]);
                affine_demo[(i, j)] = z0[j] + s[j] * (y[(i, j)] - dmp.start()[j]);
            }
        }
        // Exact superposition: equal to rounding.
        let dev = (&gen_.pos - &affine_repro).abs().max();
        assert!(dev < 1e-11, "seed {seed}: |gen - affine(repro)| = {dev:e}");
        // Against the affine-scaled demonstration (the anchors' "gen nMSE"): within the
        // reproduction error times the largest squared stretch.
        let e_gen = nmse(&affine_demo, &gen_.pos);
        let smax = s.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        assert!(
            e_gen <= 4.0 * smax * smax * e_repro.max(1e-12),
            "gen {e_gen:e} repro {e_repro:e}"
        );
        assert!(e_gen < 1e-5, "gen nMSE {e_gen:e}");
        println!("seed {seed}: repro nMSE {e_repro:e}, gen nMSE {e_gen:e}, max s {smax:.2}");
        // Velocities and accelerations scale likewise.
        for j in 0..D {
            for i in 0..K {
                assert!((gen_.vel[(i, j)] - s[j] * repro.vel[(i, j)]).abs() < 1e-9);
                assert!((gen_.acc[(i, j)] - s[j] * repro.acc[(i, j)]).abs() < 1e-7);
            }
        }
    }
}

#[test]
fn tau_rescales_time_only() {
    let times = uniform_times(K, 2.0);
    let y = demo_b(7, &times);
    let dmp = Dmp::learn(&DmpParams::default(), &times, &y).unwrap();
    let repro = dmp.generate(&Modulation::default(), K).unwrap();
    for k in [0.25, 0.5, 2.0, 3.7] {
        let tr = dmp
            .generate(&Modulation::default().with_tau(k * dmp.tau()), K)
            .unwrap();
        for i in 0..K {
            assert!((tr.times[i] - repro.times[i] / k).abs() < 1e-14 * repro.times[i].max(1.0));
        }
        assert!((&tr.pos - &repro.pos).abs().max() < 1e-12);
        assert!((&tr.vel - &repro.vel * k).abs().max() < 1e-10 * k);
        assert!((&tr.acc - &repro.acc * (k * k)).abs().max() < 1e-9 * k * k);
        // The duration view is the same modulation.
        let by_duration = dmp
            .generate(&Modulation::default().with_duration(dmp.duration() / k), K)
            .unwrap();
        assert!((&by_duration.pos - &tr.pos).abs().max() < 1e-12);
    }
}

#[test]
fn sample_count_and_endpoints_are_exact() {
    let times = uniform_times(K, 1.3);
    let y = demo_a(1, &times);
    let dmp = Dmp::learn(&DmpParams::default(), &times, &y).unwrap();
    for n in [2, 3, 7, 33, 100, 257] {
        for dur in [0.1, 1.3, 7.0] {
            let tr = dmp
                .generate(&Modulation::default().with_duration(dur), n)
                .unwrap();
            assert_eq!(tr.len(), n);
            assert_eq!(tr.pos.shape(), (n, D));
            assert_eq!(tr.vel.shape(), (n, D));
            assert_eq!(tr.acc.shape(), (n, D));
            assert_eq!(tr.times[0], 0.0);
            assert_eq!(tr.times[n - 1], dur);
            for i in 1..n {
                let expect = i as f64 * dur / (n - 1) as f64;
                assert!((tr.times[i] - expect).abs() <= 1e-15 * dur);
            }
            for j in 0..D {
                assert_eq!(tr.pos[(0, j)], dmp.start()[j]);
                assert_eq!(tr.vel[(0, j)], 0.0);
            }
        }
    }
}

/// Range of one column.
fn col_range(m: &DMatrix<f64>, j: usize) -> f64 {
    m.column(j).max() - m.column(j).min()
}

#[test]
fn degenerate_dimension_is_reported_finite_and_bounded() {
    let times = uniform_times(K, 1.0);
    let mut y = demo_a(5, &times);
    // Dimension 3: gap 1e-3 with a bump of amplitude ~1; dimension 4: constant.
    for i in 0..K {
        let s = times[i];
        y[(i, 3)] = 0.2 + 1e-3 * s + (PI * s).sin().powi(3);
        y[(i, 4)] = -0.7;
    }
    let demo_range = col_range(&y, 3);
    let mut g: Vec<f64> = (0..D).map(|j| y[(K - 1, j)]).collect();
    g[3] = y[(0, 3)] + 0.5;
    g[4] = -0.2;
    let m = Modulation::default().with_goal(g.clone());

    let mut report = Vec::new();
    for (policy, expect) in [
        (DegenerateScaling::Translate, Scaling::Translate),
        (DegenerateScaling::Range, Scaling::Range),
    ] {
        let p = DmpParams {
            degenerate_scaling: policy,
            ..accurate()
        };
        let dmp = Dmp::learn(&p, &times, &y).unwrap();
        assert_eq!(dmp.degenerate_dims(), vec![3, 4]);
        assert_eq!(dmp.scaling()[3], expect);
        assert_eq!(dmp.scaling()[0], Scaling::Gap);
        // Reproduction is unaffected by the fallback.
        let repro = dmp.generate(&Modulation::default(), K).unwrap();
        let e = nmse(&y, &repro.pos);
        assert!(e < 1e-5, "repro nMSE {e:e}");
        let tr = dmp.generate(&m, K).unwrap();
        assert!(latent_dmp::linalg::find_non_finite(&tr.pos).is_none());
        assert!(latent_dmp::linalg::find_non_finite(&tr.acc).is_none());
        let s = dmp.amplification(&m).unwrap();
        assert!(s[3] <= 1.0 + 1e-12 && s[4] == 1.0, "s = {} {}", s[3], s[4]);
        let amp = col_range(&tr.pos, 3) / demo_range;
        // The movement spans at most the demo's extent plus the new gap.
        assert!(
            amp <= (demo_range + 0.5) / demo_range + 0.05,
            "amplification {amp}"
        );
        // The constant dimension moves from its start towards the new goal, monotonically.
        for i in 1..K {
            assert!(tr.pos[(i, 4)] >= tr.pos[(i - 1, 4)] - 1e-12);
        }
        report.push((policy, amp));
    }
    // Without the test (threshold 0) the plain scaling amplifies ~500x, as the anchors do.
    let plain = DmpParams {
        degenerate_rel: 0.0,
        ..DmpParams::default()
    };
    let dmp = Dmp::learn(&plain, &times, &y).unwrap();
    assert_eq!(dmp.degenerate_dims(), vec![4]);
    let tr = dmp.generate(&m, K).unwrap();
    let amp_plain = col_range(&tr.pos, 3) / demo_range;
    assert!(amp_plain > 100.0);
    println!("degenerate amplification: {report:?}; plain gap scaling {amp_plain:.0}x");
}

#[test]
fn response_generation_equals_direct_rk4() {
    let times = uniform_times(K, 1.7);
    let y = demo_b(11, &times);
    for policy in [DegenerateScaling::Translate, DegenerateScaling::Range] {
        let p = DmpParams {
            degenerate_scaling: policy,
            degenerate_rel: 0.3, // make some dimensions degenerate
            ..DmpParams::default()
        };
        let dmp = Dmp::learn(&p, &times, &y).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for n in [2, 33, 61] {
            let m = random_modulation(&dmp, &mut rng)
                .with_tau(0.8)
                .with_start_velocity(StartVelocity::Demo);
            let a = dmp.generate(&m, n).unwrap();
            let b = integrate_direct(&dmp, &m, n, p.substeps).unwrap();
            let scale = a.acc.abs().max();
            let dp = (&a.pos - &b.pos).abs().max();
            assert!(
                dp < 1e-11 * a.pos.abs().max(),
                "n {n}: pos deviation {dp:e}"
            );
            assert!((&a.vel - &b.vel).abs().max() < 1e-11 * a.vel.abs().max());
            assert!((&a.acc - &b.acc).abs().max() < 1e-11 * scale);
            assert_eq!(a.times, b.times);
        }
    }
}

#[test]
fn rk4_global_error_is_fourth_order() {
    let times = uniform_times(K, 1.0);
    let y = demo_a(2, &times);
    let dmp = Dmp::learn(&DmpParams::default(), &times, &y).unwrap();
    let m = Modulation::default();
    let reference = integrate_direct(&dmp, &m, K, 256).unwrap().pos;
    let err = |sub| {
        (integrate_direct(&dmp, &m, K, sub).unwrap().pos - &reference)
            .abs()
            .max()
    };
    let (e1, e2, e4) = (err(1), err(2), err(4));
    let (r1, r2) = (e1 / e2, e2 / e4);
    println!("RK4 max error: {e1:e} {e2:e} {e4:e}; ratios {r1:.1} {r2:.1}");
    assert!(r1 > 10.0 && r1 < 24.0, "ratio {r1}");
    assert!(r2 > 12.0 && r2 < 20.0, "ratio {r2}");
}

#[test]
fn stepper_matches_generation() {
    let times = uniform_times(K, 1.5);
    let y = demo_b(4, &times);
    let p = DmpParams::default();
    let dmp = Dmp::learn(&p, &times, &y).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let m = random_modulation(&dmp, &mut rng).with_tau(0.5);
    let tr = dmp.generate(&m, K).unwrap();
    let mut st = dmp.stepper(&m).unwrap();
    let dt = 1.0 / 0.5 / ((K - 1) * p.substeps) as f64;
    for i in 1..K {
        for _ in 0..p.substeps {
            assert!(!st.is_done());
            st.step(dt).unwrap();
        }
        let s = st.state();
        for j in 0..D {
            assert!((s.pos[j] - tr.pos[(i, j)]).abs() < 1e-12);
            assert!((s.vel[j] - tr.vel[(i, j)]).abs() < 1e-11);
            assert!((s.acc[j] - tr.acc[(i, j)]).abs() < 1e-9);
        }
        assert!((s.phase - phase(p.alpha_xi, tr.times[i] * 0.5)).abs() < 1e-14);
    }
    assert!(st.is_done());
    assert!((st.time() - 2.0).abs() < 1e-12);
}

#[test]
fn weights_satisfy_the_ridge_normal_equations() {
    // Φᵀ(ΦW − F) + λ_eff W = 0 with Φ, F rebuilt from the public building blocks.
    let times = uniform_times(K, 2.0);
    let y = demo_a(9, &times);
    for (ridge, der) in [(1e-9, Derivatives::default()), (1e-3, Derivatives::Spline)] {
        let p = DmpParams {
            ridge,
            derivatives: der,
            ..DmpParams::default()
        };
        let dmp = Dmp::learn(&p, &times, &y).unwrap();
        let u: Vec<f64> = times.iter().map(|t| t / 2.0).collect();
        let (dz, ddz) = match der {
            Derivatives::Spline => spline_derivatives(&u, &y),
            Derivatives::FiniteDifference { points } => {
                finite_difference_derivatives(&u, &y, points)
            }
            other => {
                let (d1, d2) = latent_dmp::dmp::derivative_operators(&u, other);
                (&d1 * &y, &d2 * &y)
            }
        };
        let basis = Basis::new(&p);
        let n = basis.len();
        let mut phi = DMatrix::zeros(K, n);
        let mut row = vec![0.0; n];
        for k in 0..K {
            basis.regressors(phase(p.alpha_xi, u[k]), &mut row);
            phi.row_mut(k).copy_from_slice(&row);
        }
        let f = DMatrix::from_fn(K, D, |k, j| {
            ddz[(k, j)] - p.alpha_v * (p.beta_v * (y[(K - 1, j)] - y[(k, j)]) - dz[(k, j)])
        });
        let gram = phi.transpose() * &phi;
        let lambda = ridge * gram.trace() / n as f64;
        let w = dmp.weights();
        let resid = phi.transpose() * (&phi * w - &f) + w * lambda;
        let scale = (phi.transpose() * &f).abs().max();
        let r = resid.abs().max() / scale;
        assert!(
            r < 1e-9,
            "ridge {ridge}: relative normal-equation residual {r:e}"
        );
    }
}

#[test]
fn derivative_estimators_converge_at_their_order() {
    // y = sin(3u) on uniform grids of K and 2K - 1 points: the max error of the second
    // derivative falls by ~4x (spline) and ~32x (7-point differences) when the step halves.
    let f = |u: f64| (3.0 * u).sin();
    let ddf = |u: f64| -9.0 * (3.0 * u).sin();
    let errs = |k: usize| {
        let u: Vec<f64> = (0..k).map(|i| i as f64 / (k - 1) as f64).collect();
        let y = DMatrix::from_fn(k, 1, |i, _| f(u[i]));
        let (_, a) = spline_derivatives(&u, &y);
        let (_, b) = finite_difference_derivatives(&u, &y, 7);
        let e = |m: &DMatrix<f64>| {
            (0..k)
                .map(|i| (m[(i, 0)] - ddf(u[i])).abs())
                .fold(0.0f64, f64::max)
        };
        (e(&a), e(&b))
    };
    let (s1, d1) = errs(33);
    let (s2, d2) = errs(65);
    println!("u'' max error: spline {s1:e} -> {s2:e}, fd7 {d1:e} -> {d2:e}");
    assert!(s1 / s2 > 3.0, "spline order: {}", s1 / s2);
    assert!(d1 / d2 > 20.0, "fd7 order: {}", d1 / d2);
    assert!(d1 < s1);
}

#[test]
fn basis_layout_follows_the_documented_rules() {
    let p = DmpParams::default();
    let b = Basis::new(&p);
    let n = b.len();
    assert_eq!(n, 20);
    for i in 0..n {
        let u = i as f64 / (n - 1) as f64;
        assert!((b.centres()[i] - phase(p.alpha_xi, u)).abs() < 1e-15);
    }
    assert!((b.centres()[n - 1] - 0.01).abs() < 1e-15);
    for i in 0..n - 1 {
        // Ψ_i falls to ρ half-way to the next centre.
        let mid = 0.5 * (b.centres()[i] + b.centres()[i + 1]);
        let psi = (-b.widths()[i] * (mid - b.centres()[i]).powi(2)).exp();
        assert!((psi - p.width_overlap).abs() < 1e-12);
    }
    let mut phi = vec![0.0; n];
    for xi in [1.0, 0.3, 0.01, 1e-6, 0.0, 2.0] {
        b.regressors(xi, &mut phi);
        let sum: f64 = phi.iter().sum();
        assert!((sum - xi).abs() < 1e-14 * xi.max(1.0), "xi {xi}: {sum}");
        assert!(phi.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn derivative_estimators_are_exact_on_polynomials_on_random_grids() {
    // Not-a-knot splines reproduce cubics; p-point differences reproduce degree p - 1.
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    for k in [4, 5, 9, 33] {
        let mut u: Vec<f64> = (0..k)
            .map(|i| i as f64 + rng.random_range(-0.35..0.35))
            .collect();
        u[0] = 0.0;
        let scale = u[k - 1];
        u.iter_mut().for_each(|x| *x /= scale);
        let c: Vec<f64> = (0..7).map(|_| rng.random_range(-1.0..1.0)).collect();
        let poly = |x: f64, deg: usize| -> (f64, f64, f64) {
            let (mut y, mut dy, mut ddy) = (0.0, 0.0, 0.0);
            for (p, &cp) in c.iter().enumerate().take(deg + 1) {
                y += cp * x.powi(p as i32);
                if p >= 1 {
                    dy += cp * p as f64 * x.powi(p as i32 - 1);
                }
                if p >= 2 {
                    ddy += cp * (p * (p - 1)) as f64 * x.powi(p as i32 - 2);
                }
            }
            (y, dy, ddy)
        };
        for (deg, spline) in [(3, true), (6, false)] {
            let y = DMatrix::from_fn(k, 2, |i, j| poly(u[i], deg).0 * (j as f64 + 1.0));
            let (dy, ddy) = if spline {
                spline_derivatives(&u, &y)
            } else {
                finite_difference_derivatives(&u, &y, 7)
            };
            if !spline && k < 7 {
                continue; // fewer samples than the stencil: lower order, not exact
            }
            for i in 0..k {
                let (_, d1, d2) = poly(u[i], deg);
                for j in 0..2 {
                    let f = j as f64 + 1.0;
                    assert!((dy[(i, j)] - f * d1).abs() < 1e-8, "k {k} spline {spline}");
                    assert!((ddy[(i, j)] - f * d2).abs() < 1e-6, "k {k} spline {spline}");
                }
            }
        }
    }
}

#[test]
fn second_order_and_smoothing_estimators_are_exact_on_quadratics_and_converge_at_order_two() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let estimators = [
        Derivatives::CentralDifference,
        Derivatives::RepeatedGradient,
        Derivatives::SavitzkyGolay {
            window: 7,
            order: 3,
        },
        Derivatives::SavitzkyGolay {
            window: 9,
            order: 2,
        },
    ];
    // Exact on quadratics, on random non-uniform grids.
    for trial in 0..6 {
        let k = 8 + 5 * trial;
        let mut u: Vec<f64> = vec![0.0];
        for _ in 1..k {
            let last = u[u.len() - 1];
            u.push(last + rng.random_range(0.5..1.5));
        }
        let end = u[k - 1];
        u.iter_mut().for_each(|x| *x /= end);
        let (a, b, c) = (
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
        );
        let y = DMatrix::from_fn(k, 1, |i, _| a * u[i] * u[i] + b * u[i] + c);
        for der in estimators {
            let (d1, d2) = latent_dmp::dmp::derivative_operators(&u, der);
            let (dy, ddy) = (&d1 * &y, &d2 * &y);
            for i in 0..k {
                assert!(
                    (dy[(i, 0)] - (2.0 * a * u[i] + b)).abs() < 1e-8,
                    "{der:?} k {k}"
                );
                assert!((ddy[(i, 0)] - 2.0 * a).abs() < 1e-6, "{der:?} k {k}");
            }
        }
    }
    // Order of y'' for sin(3u): the max error falls by about 4x when the step halves
    // (second order), inside and at the ends; the repeated gradient (D1 D1 divides the
    // O(h^2) error of the first pass by h there) and the quadratic Savitzky-Golay fit (whose
    // constant y'' is read off-centre there) are first order in their end rows.
    let f = |u: f64| (3.0 * u).sin();
    let ddf = |u: f64| -9.0 * (3.0 * u).sin();
    for der in estimators {
        let err = |k: usize, skip: usize| {
            let u: Vec<f64> = (0..k).map(|i| i as f64 / (k - 1) as f64).collect();
            let y = DMatrix::from_fn(k, 1, |i, _| f(u[i]));
            let (_, d2) = latent_dmp::dmp::derivative_operators(&u, der);
            let ddy = &d2 * &y;
            (skip..k - skip)
                .map(|i| (ddy[(i, 0)] - ddf(u[i])).abs())
                .fold(0.0f64, f64::max)
        };
        // Rows at least 2 samples (4 at the finer grid: the same u) from the ends.
        let inside = err(33, 4) / err(65, 8);
        let whole = err(33, 0) / err(65, 0);
        println!(
            "{}: y'' error ratio on halving the step: inside {inside:.2}, whole {whole:.2}",
            der.name()
        );
        assert!(
            (3.0..6.0).contains(&inside),
            "{der:?}: inside ratio {inside}"
        );
        let first_order_ends = matches!(
            der,
            Derivatives::RepeatedGradient | Derivatives::SavitzkyGolay { order: 2, .. }
        );
        let whole_range = if first_order_ends { 1.7..2.5 } else { 3.0..6.0 };
        assert!(whole_range.contains(&whole), "{der:?}: whole ratio {whole}");
    }
}

/// [`accurate`] with the Hoffmann/Pastor transformation system.
fn hoffmann() -> DmpParams {
    DmpParams {
        formulation: Formulation::Hoffmann,
        ..accurate()
    }
}

#[test]
fn hoffmann_reproduces_the_demonstration_and_matches_direct_rk4() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut worst = 0.0f64;
    for seed in 0..4 {
        let times = uniform_times(K, 0.5 + seed as f64);
        let y = demo_a(seed, &times);
        let tab = Dmp::learn(&accurate(), &times, &y).unwrap();
        let dmp = Dmp::learn(&hoffmann(), &times, &y).unwrap();
        assert!(dmp.degenerate_dims().is_empty());
        let repro = dmp.generate(&Modulation::default(), K).unwrap();
        let e = nmse(&y, &repro.pos);
        // As accurate as Table I on the same demonstration (same input on the demo).
        let e_tab = nmse(&y, &tab.generate(&Modulation::default(), K).unwrap().pos);
        assert!(e <= 1e-5, "seed {seed}: repro nMSE {e:e}");
        assert!(
            e <= 1.5 * e_tab + 1e-12,
            "seed {seed}: {e:e} vs Table I {e_tab:e}"
        );
        worst = worst.max(e);
        // The cached response against the plain RK4 loop, modulated, with a demo start
        // velocity and another rate.
        for n in [2, 33, 61] {
            let m = random_modulation(&dmp, &mut rng)
                .with_tau(0.8)
                .with_start_velocity(StartVelocity::Demo);
            let a = dmp.generate(&m, n).unwrap();
            let b = integrate_direct(&dmp, &m, n, dmp.params().substeps).unwrap();
            for (x, y, what) in [
                (&a.pos, &b.pos, "pos"),
                (&a.vel, &b.vel, "vel"),
                (&a.acc, &b.acc, "acc"),
            ] {
                let dev = (x - y).abs().max();
                assert!(
                    dev < 1e-10 * x.abs().max().max(1.0),
                    "seed {seed} n {n} {what}: {dev:e}"
                );
            }
        }
        // The weights are the ridge solution of the documented target, as fitted with
        // given derivatives (the same estimator's derivatives).
        let (d1, d2) = latent_dmp::dmp::derivative_operators(
            &times
                .iter()
                .map(|t| (t - times[0]) / (times[K - 1] - times[0]))
                .collect::<Vec<_>>(),
            accurate().derivatives,
        );
        let dur = times[K - 1] - times[0];
        let (v, a) = (&d1 * &y / dur, &d2 * &y / (dur * dur));
        let direct = Dmp::learn_with_derivatives(&hoffmann(), &times, &y, &v, &a).unwrap();
        let dw = (direct.weights() - dmp.weights()).abs().max();
        assert!(
            dw < 1e-8 * dmp.weights().abs().max(),
            "seed {seed}: weights differ by {dw:e}"
        );
    }
    // The stepper matches generation.
    let times = uniform_times(K, 1.5);
    let y = demo_b(4, &times);
    let dmp = Dmp::learn(&hoffmann(), &times, &y).unwrap();
    let m = random_modulation(&dmp, &mut rng).with_tau(0.5);
    let tr = dmp.generate(&m, K).unwrap();
    let mut st = dmp.stepper(&m).unwrap();
    let sub = dmp.params().substeps;
    let dt = 1.0 / 0.5 / ((K - 1) * sub) as f64;
    for i in 1..K {
        for _ in 0..sub {
            st.step(dt).unwrap();
        }
        let s = st.state();
        for j in 0..D {
            assert!((s.pos[j] - tr.pos[(i, j)]).abs() < 1e-11);
            assert!((s.vel[j] - tr.vel[(i, j)]).abs() < 1e-10);
            assert!((s.acc[j] - tr.acc[(i, j)]).abs() < 1e-8 * tr.acc.abs().max());
        }
    }
    println!("Hoffmann: worst reproduction nMSE {worst:e}");
}

/// A random invertible matrix (condition number bounded: identity plus a small random part,
/// then a random rotation-like mixing) and offset.
fn random_affine(rng: &mut ChaCha8Rng, d: usize) -> (DMatrix<f64>, Vec<f64>) {
    loop {
        let a = DMatrix::from_fn(d, d, |i, j| {
            rng.random_range(-1.0..1.0) + if i == j { 1.5 } else { 0.0 }
        });
        let sv = a.clone().svd(false, false).singular_values;
        if sv.min() > 0.2 {
            let b = (0..d).map(|_| rng.random_range(-2.0..2.0)).collect();
            return (a, b);
        }
    }
}

/// Rows `y A^T + b^T`.
fn apply_affine(y: &DMatrix<f64>, a: &DMatrix<f64>, b: &[f64]) -> DMatrix<f64> {
    let mut out = y * a.transpose();
    for mut row in out.row_iter_mut() {
        for (x, c) in row.iter_mut().zip(b) {
            *x += c;
        }
    }
    out
}

#[test]
fn hoffmann_is_affine_invariant_and_table_i_is_not() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let d = 6;
    let mut table_dev = Vec::new();
    for seed in 0..4u64 {
        let times = uniform_times(K, 1.0 + seed as f64);
        let y = demo_a(seed, &times).columns(0, d).into_owned();
        let (a, b) = random_affine(&mut rng, d);
        let ya = apply_affine(&y, &a, &b);
        for (params, name) in [(hoffmann(), "Hoffmann"), (accurate(), "Table I")] {
            let dmp = Dmp::learn(&params, &times, &y).unwrap();
            let dmp_a = Dmp::learn(&params, &times, &ya).unwrap();
            assert!(dmp.degenerate_dims().is_empty() && dmp_a.degenerate_dims().is_empty());
            let m = random_modulation(&dmp, &mut rng).with_start_velocity(StartVelocity::Demo);
            let tr = dmp.generate(&m, K).unwrap();
            let (z0, g) = (m.z0.clone().unwrap(), m.g.clone().unwrap());
            let map = |v: &[f64]| -> Vec<f64> {
                (0..d)
                    .map(|i| (0..d).map(|k| a[(i, k)] * v[k]).sum::<f64>() + b[i])
                    .collect()
            };
            let ma = Modulation::default()
                .with_start(map(&z0))
                .with_goal(map(&g))
                .with_start_velocity(StartVelocity::Demo);
            let tra = dmp_a.generate(&ma, K).unwrap();
            let expect = apply_affine(&tr.pos, &a, &b);
            let dev = (&tra.pos - &expect).abs().max();
            let scale = expect.abs().max();
            let dv = (&tra.vel - tr.vel.clone() * a.transpose()).abs().max();
            if name == "Hoffmann" {
                assert!(
                    dev < 1e-9 * scale.max(1.0),
                    "seed {seed}: {name} deviates by {dev:e}"
                );
                assert!(
                    dv < 1e-9 * tra.vel.abs().max().max(1.0),
                    "seed {seed}: velocity {dv:e}"
                );
                // The reproduction too (no modulation).
                let r = dmp.generate(&Modulation::default(), K).unwrap();
                let ra = dmp_a.generate(&Modulation::default(), K).unwrap();
                let e = (&ra.pos - apply_affine(&r.pos, &a, &b)).abs().max();
                assert!(e < 1e-9 * scale.max(1.0), "seed {seed}: reproduction {e:e}");
            } else {
                // Table I scales each coordinate by its own gap ratio: a mixing map changes
                // the movement by far more than rounding (a sizeable fraction of its extent).
                let span = (0..d).map(|j| col_range(&expect, j)).fold(0.0, f64::max);
                assert!(
                    dev > 1e-3 * span,
                    "seed {seed}: Table I deviates by only {dev:e}"
                );
                table_dev.push(dev / span);
            }
        }
    }
    // Table I is invariant under a per-coordinate scaling and translation (diagonal A).
    let times = uniform_times(K, 1.0);
    let y = demo_a(9, &times).columns(0, d).into_owned();
    let a = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(d, |i, _| {
        if i % 2 == 0 { 1.7 } else { -0.6 }
    }));
    let b: Vec<f64> = (0..d).map(|i| 0.3 * i as f64).collect();
    let dmp = Dmp::learn(&accurate(), &times, &y).unwrap();
    let dmp_a = Dmp::learn(&accurate(), &times, &apply_affine(&y, &a, &b)).unwrap();
    let m = random_modulation(&dmp, &mut rng);
    let (z0, g) = (m.z0.clone().unwrap(), m.g.clone().unwrap());
    let map = |v: &[f64]| -> Vec<f64> { (0..d).map(|i| a[(i, i)] * v[i] + b[i]).collect() };
    let tra = dmp_a
        .generate(
            &Modulation::default()
                .with_start(map(&z0))
                .with_goal(map(&g)),
            K,
        )
        .unwrap();
    let expect = apply_affine(&dmp.generate(&m, K).unwrap().pos, &a, &b);
    assert!((&tra.pos - &expect).abs().max() < 1e-9 * expect.abs().max());
    println!("Table I under a mixing map: relative deviation {table_dev:.3?}");
}

#[test]
fn hoffmann_needs_no_degenerate_case() {
    let times = uniform_times(K, 1.0);
    let mut y = demo_a(5, &times);
    // Dimension 3: start = goal exactly with a bump of amplitude ~1; dimension 4: constant.
    for i in 0..K {
        let s = times[i];
        y[(i, 3)] = 0.2 + (PI * s).sin().powi(3);
        y[(i, 4)] = -0.7;
    }
    let demo_range = col_range(&y, 3);
    let dmp = Dmp::learn(&hoffmann(), &times, &y).unwrap();
    assert!(dmp.degenerate_dims().is_empty());
    assert!(dmp.scaling().iter().all(|s| *s == Scaling::Gap));
    let repro = dmp.generate(&Modulation::default(), K).unwrap();
    assert!(nmse(&y, &repro.pos) < 1e-5);
    // A new goal 0.5 away in the degenerate dimension, and g = z0 in a regular one.
    let mut g: Vec<f64> = (0..D).map(|j| y[(K - 1, j)]).collect();
    g[3] = y[(0, 3)] + 0.5;
    g[4] = -0.2;
    g[0] = y[(0, 0)];
    let m = Modulation::default().with_goal(g.clone());
    assert!(dmp.amplification(&m).unwrap().iter().all(|&s| s == 1.0));
    let tr = dmp.generate(&m, 2 * K).unwrap();
    assert!(latent_dmp::linalg::find_non_finite(&tr.pos).is_none());
    assert!(latent_dmp::linalg::find_non_finite(&tr.acc).is_none());
    // The forcing term is not amplified: the bump keeps its shape and the goal shift is
    // added on top, so the extent is at most the demo's plus the shift (5 % slack for the
    // spring's overshoot of the shift).
    let amp = col_range(&tr.pos, 3) / demo_range;
    assert!(
        amp <= (demo_range + 0.5) / demo_range + 0.05,
        "extent ratio {amp}"
    );
    // Ends at its goals, the constant dimension monotonically.
    for j in [0, 3, 4] {
        let e = (tr.pos[(2 * K - 1, j)] - g[j]).abs();
        assert!(e < 0.05, "dimension {j} ends {e} from its goal");
    }
    for i in 1..2 * K {
        assert!(tr.pos[(i, 4)] >= tr.pos[(i - 1, 4)] - 1e-12);
    }
    // Saved and loaded (no gap-scaling check applies), the same movement.
    let back = Dmp::from_json(&dmp.to_json().unwrap()).unwrap();
    assert_eq!(back.params().formulation, Formulation::Hoffmann);
    assert_eq!(back.generate(&m, 2 * K).unwrap().pos, tr.pos);
}

#[test]
fn files_without_the_formulation_are_table_i_and_table_i_files_do_not_change() {
    let times = uniform_times(K, 1.0);
    let y = demo_a(1, &times).columns(0, 3).into_owned();
    let dmp = Dmp::learn(&DmpParams::default(), &times, &y).unwrap();
    let json = dmp.to_json().unwrap();
    // A Table I DMP is written without the field, as before the field existed ...
    assert!(!json.contains("formulation"), "{json}");
    let back = Dmp::from_json(&json).unwrap();
    assert_eq!(back.params().formulation, Formulation::TableI);
    assert_eq!(back.params(), dmp.params());
    // ... and parameters without it read as Table I.
    let p: DmpParams = serde_json::from_str(r#"{"n_basis": 12}"#).unwrap();
    assert_eq!(p.formulation, Formulation::TableI);
    let h = Dmp::learn(&hoffmann(), &times, &y)
        .unwrap()
        .to_json()
        .unwrap();
    assert!(h.contains(r#""formulation": "hoffmann""#));
    let bad = h.replace(r#""formulation": "hoffmann""#, r#""formulation": "pastor""#);
    match Dmp::from_json(&bad) {
        Err(latent_dmp::dmp::DmpError::Format { message }) => {
            assert!(message.contains("pastor"), "{message}")
        }
        other => panic!("expected a format error, got {other:?}"),
    }
    assert_eq!("hoffmann".parse::<Formulation>(), Ok(Formulation::Hoffmann));
    assert_eq!("table-i".parse::<Formulation>(), Ok(Formulation::TableI));
    let e = "tablei".parse::<Formulation>().unwrap_err();
    assert!(e.contains("tablei") && e.contains("hoffmann"), "{e}");
}

/// Past the end of the learned movement the stepper fades the forcing term out: from
/// $u = 1 +$ `FORCING_FADE` on the acceleration is the spring–damper's alone, and across the
/// fade it stays continuous (its step-to-step change halves with the step).
#[test]
fn forcing_term_fades_out_after_the_movement_with_a_continuous_acceleration() {
    use latent_dmp::dmp::stepwise::FORCING_FADE;
    // A demonstration that ends at full speed (a ramp): large weights at the end.
    let times = uniform_times(K, 1.0);
    let y = DMatrix::from_fn(K, 1, |k, _| times[k]);
    for p in [DmpParams::default(), hoffmann()] {
        let dmp = Dmp::learn(&p, &times, &y).unwrap();
        let m = Modulation::default();
        let (a, ab) = (p.alpha_v, p.alpha_v * p.beta_v);
        // The spring–damper's acceleration (τ = 1; Hoffmann's start term decays with ξ).
        let spring = |st: &latent_dmp::dmp::DmpStepper| {
            let s = st.state();
            let (g, z0) = (st.goal()[0], st.start()[0]);
            let hoff = if p.formulation == Formulation::Hoffmann {
                ab * (g - z0) * s.phase
            } else {
                0.0
            };
            ab * (g - s.pos[0]) - a * s.vel[0] - hoff
        };
        let largest_change = |dt: f64| -> (f64, f64) {
            let mut st = dmp.stepper(&m).unwrap();
            let (mut prev, mut worst, mut forcing_at_end) = (None::<f64>, 0.0f64, 0.0);
            while st.time() < 1.0 + 1.5 * FORCING_FADE {
                st.step(dt).unwrap();
                let acc = st.state().acc[0];
                if st.time() > 0.98 {
                    if let Some(b) = prev {
                        worst = worst.max((acc - b).abs());
                    }
                    prev = Some(acc);
                }
                if (st.time() - 1.0).abs() < 0.5 * dt {
                    forcing_at_end = (acc - spring(&st)).abs();
                }
            }
            (worst, forcing_at_end)
        };
        let ((coarse, forcing_at_end), (fine, _)) = (largest_change(2e-4), largest_change(1e-4));
        // The test means something: at T the forcing term is far from negligible.
        assert!(
            forcing_at_end > 1.0,
            "{:?}: {forcing_at_end}",
            p.formulation
        );
        assert!(
            fine < 0.6 * coarse,
            "{:?}: acceleration change per step {coarse:.3e} at dt = 2e-4, {fine:.3e} at 1e-4",
            p.formulation
        );
        let mut st = dmp.stepper(&m).unwrap();
        while st.time() < 1.0 + FORCING_FADE + 0.05 {
            st.step(1e-3).unwrap();
        }
        let want = spring(&st);
        assert!(
            (st.state().acc[0] - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{:?}: {} vs {want}",
            p.formulation,
            st.state().acc[0]
        );
    }
}
