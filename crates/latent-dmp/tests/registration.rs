//! Landmark registration in time: the sub-frame peak, the warp's properties on random
//! movements, and the typed errors.

use latent_dmp::pipeline::PipelineError;
use latent_dmp::pipeline::registration::{peak_time, register, warp};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn peak_time_is_exact_for_a_sampled_parabola() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..50 {
        let t = rng.random_range(5..60usize);
        let vertex = rng.random_range(1.0..(t - 2) as f64);
        let s: Vec<f64> = (0..t).map(|i| 2.0 - (i as f64 - vertex).powi(2)).collect();
        let got = peak_time(&s).unwrap();
        let want = vertex / (t - 1) as f64;
        assert!((got - want).abs() < 1e-12, "{got} against {want}");
    }
    // a peak at the edge is the edge
    assert_eq!(peak_time(&[3.0, 2.0, 1.0]).unwrap(), 0.0);
    assert_eq!(peak_time(&[1.0, 2.0, 3.0]).unwrap(), 1.0);
}

fn random_movement(rng: &mut ChaCha8Rng, t: usize, d: usize) -> DMatrix<f64> {
    DMatrix::from_fn(t, d, |_, _| rng.random_range(-1.0..1.0))
}

#[test]
fn warp_keeps_the_ends_moves_the_landmark_and_is_the_identity_without_a_shift() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..50 {
        let t = rng.random_range(3..50usize);
        let y = random_movement(&mut rng, t, 4);
        let l = rng.random_range(0.05..0.95);
        let target = rng.random_range(0.05..0.95);
        let w = warp(&y, l, target).unwrap();
        assert_eq!(w.shape(), y.shape());
        // the ends stay
        assert!((w.row(0) - y.row(0)).abs().max() < 1e-12);
        assert!((w.row(t - 1) - y.row(t - 1)).abs().max() < 1e-12);
        // the identity without a shift
        let same = warp(&y, l, l).unwrap();
        assert!((&same - &y).abs().max() < 1e-12);
        // every warped frame interpolates between the two source frames around w(u): it lies
        // inside their range, channel by channel
        let last = (t - 1) as f64;
        for r in 0..t {
            let u = r as f64 / last;
            let src = if u <= target {
                u / target * l
            } else {
                l + (u - target) / (1.0 - target) * (1.0 - l)
            } * last;
            let i = (src.floor() as usize).min(t - 2);
            for c in 0..4 {
                let (a, b) = (y[(i, c)], y[(i + 1, c)]);
                let v = w[(r, c)];
                assert!(v >= a.min(b) - 1e-12 && v <= a.max(b) + 1e-12);
            }
        }
        // a movement linear in time is read exactly: the warped ramp is the warp itself
        let ramp = DMatrix::from_fn(t, 2, |i, j| (j as f64 + 1.0) * i as f64 / last);
        let wr = warp(&ramp, l, target).unwrap();
        for r in 0..t {
            let u = r as f64 / last;
            let want = if u <= target {
                u / target * l
            } else {
                l + (u - target) / (1.0 - target) * (1.0 - l)
            };
            assert!((wr[(r, 0)] - want).abs() < 1e-12 && (wr[(r, 1)] - 2.0 * want).abs() < 1e-12);
        }
    }
}

#[test]
fn registration_moves_every_landmark_to_the_mean() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let t = 201;
    let bump = |c: f64| {
        DMatrix::from_fn(t, 1, |i, _| {
            (-((i as f64 / (t - 1) as f64 - c) / 0.15).powi(2)).exp()
        })
    };
    let centres: Vec<f64> = (0..6).map(|_| rng.random_range(0.2..0.8)).collect();
    let ys: Vec<DMatrix<f64>> = centres.iter().map(|&c| bump(c)).collect();
    let (reg, target) = register(&ys, &centres).unwrap();
    let mean = centres.iter().sum::<f64>() / 6.0;
    assert!((target - mean).abs() < 1e-15);
    for y in &reg {
        let s: Vec<f64> = y.column(0).iter().copied().collect();
        let p = peak_time(&s).unwrap();
        // a piecewise-linear warp bends the bump; its peak stays within two frames
        assert!(
            (p - target).abs() < 2.0 / (t - 1) as f64,
            "{p} against {target}"
        );
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let y = DMatrix::from_element(5, 2, 1.0);
    for (l, t) in [
        (0.0, 0.5),
        (1.0, 0.5),
        (0.5, 0.0),
        (0.5, 1.0),
        (f64::NAN, 0.5),
    ] {
        assert!(matches!(warp(&y, l, t), Err(PipelineError::Invalid { .. })));
    }
    assert!(warp(&DMatrix::zeros(1, 2), 0.5, 0.5).is_err());
    assert!(peak_time(&[1.0, 2.0]).is_err());
    assert!(peak_time(&[1.0, f64::NAN, 2.0]).is_err());
    assert!(register(&[y.clone()], &[0.5, 0.5]).is_err());
    assert!(register(&[], &[]).is_err());
}
