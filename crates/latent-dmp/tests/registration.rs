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
        // the warp w(u) of the module docs, written out independently of the library
        let w_of = |u: f64| {
            if u <= target {
                u / target * l
            } else {
                l + (u - target) / (1.0 - target) * (1.0 - l)
            }
        };
        for r in 0..t {
            let src = w_of(r as f64 / last) * last;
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
            let want = w_of(r as f64 / last);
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
    crate::common::assert_err_contains(
        warp(&DMatrix::zeros(1, 2), 0.5, 0.5),
        "invalid movement = 1 frames",
    );
    crate::common::assert_err_contains(
        peak_time(&[1.0, 2.0]),
        "invalid landmark signal = 2 samples",
    );
    crate::common::assert_err_contains(peak_time(&[1.0, f64::NAN, 2.0]), "non-finite sample 1");
    crate::common::assert_err_contains(
        register(std::slice::from_ref(&y), &[0.5, 0.5]),
        "invalid landmarks = 2 for 1 movements",
    );
    crate::common::assert_err_contains(register(&[], &[]), "invalid landmarks = 0 for 0 movements");
}

use crate::common;

use latent_dmp::data::punches::Hand;
use latent_dmp::experiments::ground_truth::load_sets;
use latent_dmp::latent::Method;
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::pipeline::registration::{Registration, extension_landmarks, peak_speed_landmarks};
use latent_dmp::pipeline::{Demonstrations, LatentDmpModel, LoadOptions, TaskFunction};

fn sequences(d: &Demonstrations) -> Vec<DMatrix<f64>> {
    (0..d.seqs.n_seq()).map(|s| d.seqs.sequence(s)).collect()
}

#[test]
fn registered_punches_reach_full_extension_together_and_the_fit_records_it() {
    // the 7 straight left jabs of 13_17: full extension at 21–57 % of the movement
    let raw = load_sets(common::repo_data_dir(), 2, 33)
        .unwrap()
        .remove(0)
        .demos;
    let before =
        extension_landmarks(&raw.body, raw.task_point().unwrap(), &sequences(&raw)).unwrap();
    let spread = |l: &[f64]| {
        l.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - l.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let frame = 1.0 / 32.0;
    assert!(spread(&before) > 2.0 * frame, "{before:?}");
    let reg = raw
        .clone()
        .with_task_function(TaskFunction::PeakWristHeight { hand: Hand::L })
        .unwrap()
        .registered(Registration::Extension)
        .unwrap();
    assert_eq!(reg.registration, Registration::Extension);
    let after =
        extension_landmarks(&reg.body, reg.task_point().unwrap(), &sequences(&reg)).unwrap();
    let mean = before.iter().sum::<f64>() / before.len() as f64;
    for l in &after {
        assert!((l - mean).abs() < frame, "{after:?} against {mean}");
    }
    // task values of a task function are measured again on the registered movements
    for (s, v) in reg.task_values.as_ref().unwrap().iter().enumerate() {
        let want = reg
            .body
            .peak_hand_height(&reg.seqs.sequence(s), reg.task_hand())
            .unwrap();
        assert_eq!(v.scalar(), Some(want));
    }
    // the model file says how its training movements were registered
    let spec = FitSpec {
        method: Method::Pca,
        ..FitSpec::default()
    };
    let model =
        LatentDmpModel::fit_demonstrations(reg, &spec, &Default::default(), Vec::new(), None)
            .unwrap();
    assert_eq!(model.provenance.registration, Registration::Extension);
    let back = LatentDmpModel::from_json(&model.to_json().unwrap(), "model.json").unwrap();
    assert_eq!(back.provenance.registration, Registration::Extension);
    // no registration: the same demonstrations, bit for bit
    let same = raw.clone().registered(Registration::None).unwrap();
    assert_eq!(same.seqs.y(), raw.seqs.y());
    assert_eq!(same.registration, Registration::None);
}

#[test]
fn peak_speed_registers_plain_trajectories_and_extension_needs_a_hand() {
    // smooth steps whose fastest moment comes at 25 %, 50 % and 70 % of the movement
    let step = |c: f64| {
        DMatrix::from_fn(51, 3, |i, j| {
            let u = i as f64 / 50.0;
            (1.0 + j as f64) * ((u - c) / 0.08).tanh()
        })
    };
    let d = Demonstrations::from_arrays(
        vec![step(0.25), step(0.5), step(0.7)],
        None,
        &LoadOptions::default(),
        None,
    )
    .unwrap();
    let before = peak_speed_landmarks(&sequences(&d)).unwrap();
    for (l, c) in before.iter().zip([0.25, 0.5, 0.7]) {
        assert!((l - c).abs() < 0.02, "{l} against {c}");
    }
    let reg = d.clone().registered(Registration::PeakSpeed).unwrap();
    let after = peak_speed_landmarks(&sequences(&reg)).unwrap();
    for l in &after {
        assert!((l - after[0]).abs() < 0.04, "{after:?}");
    }
    let err = d
        .registered(Registration::Extension)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("task function's point") && err.contains("peak-speed"),
        "{err}"
    );
    // names
    for r in Registration::ALL {
        assert_eq!(r.name().parse::<Registration>().unwrap(), r);
    }
    let e = "start".parse::<Registration>().unwrap_err();
    assert!(e.contains("none, extension, peak-speed"), "{e}");
}
