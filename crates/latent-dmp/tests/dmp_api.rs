//! DMP API contracts: typed errors, defaults, serialisation, batch generation, the Range
//! fallback, auto traits.
#![allow(clippy::needless_range_loop)]

use latent_dmp::dmp::{
    DegenerateScaling, Derivatives, Dmp, DmpError, DmpParams, FORMAT_VERSION, Modulation, Scaling,
    StartVelocity, Trajectory,
};
use nalgebra::DMatrix;

fn demo(k: usize, d: usize) -> (Vec<f64>, DMatrix<f64>) {
    let times: Vec<f64> = (0..k).map(|i| 0.5 * i as f64 / (k - 1) as f64).collect();
    let y = DMatrix::from_fn(k, d, |i, j| {
        let s = i as f64 / (k - 1) as f64;
        (j as f64 + 1.0) * s * s * (3.0 - 2.0 * s) + 0.1 * (j as f64) * (6.0 * s).sin()
    });
    (times, y)
}

#[test]
fn defaults_are_the_documented_ones() {
    let p = DmpParams::default();
    assert_eq!(p.n_basis, 20);
    assert_eq!(p.alpha_v, 25.0);
    assert_eq!(p.beta_v, 6.25);
    assert!((p.alpha_xi - 100f64.ln()).abs() < 1e-15);
    assert_eq!(p.width_overlap, 0.8);
    assert_eq!(p.ridge, 1e-9);
    assert_eq!(p.substeps, 4);
    assert_eq!(p.degenerate_rel, 1e-2);
    assert_eq!(p.degenerate_abs, 1e-10);
    assert_eq!(p.degenerate_scaling, DegenerateScaling::Translate);
    assert_eq!(p.derivatives, Derivatives::RepeatedGradient);
    assert!(p.validate().is_ok());
    let m = Modulation::default();
    assert!(m.z0.is_none() && m.g.is_none() && m.tau.is_none());
    assert_eq!(m.start_velocity, StartVelocity::Zero);
}

#[test]
fn invalid_params_are_typed_errors() {
    let base = DmpParams::default();
    let cases: Vec<(DmpParams, &str)> = vec![
        (
            DmpParams {
                n_basis: 0,
                ..base.clone()
            },
            "n_basis",
        ),
        (
            DmpParams {
                substeps: 0,
                ..base.clone()
            },
            "substeps",
        ),
        (
            DmpParams {
                substeps: DmpParams::MAX_SUBSTEPS + 1,
                ..base.clone()
            },
            "substeps",
        ),
        (
            DmpParams {
                n_basis: DmpParams::MAX_BASIS + 1,
                ..base.clone()
            },
            "n_basis",
        ),
        (
            DmpParams {
                alpha_v: 0.0,
                ..base.clone()
            },
            "alpha_v",
        ),
        (
            DmpParams {
                beta_v: f64::NAN,
                ..base.clone()
            },
            "beta_v",
        ),
        (
            DmpParams {
                alpha_xi: f64::INFINITY,
                ..base.clone()
            },
            "alpha_xi",
        ),
        (
            DmpParams {
                width_overlap: 1.0,
                ..base.clone()
            },
            "width_overlap",
        ),
        (
            DmpParams {
                ridge: -1.0,
                ..base.clone()
            },
            "ridge",
        ),
        (
            DmpParams {
                degenerate_rel: f64::NAN,
                ..base.clone()
            },
            "degenerate_rel",
        ),
        (
            DmpParams {
                degenerate_abs: -1e-3,
                ..base.clone()
            },
            "degenerate_abs",
        ),
        (
            DmpParams {
                derivatives: Derivatives::FiniteDifference { points: 2 },
                ..base.clone()
            },
            "derivatives.points",
        ),
    ];
    let (t, y) = demo(10, 2);
    for (p, field) in cases {
        match Dmp::learn(&p, &t, &y) {
            Err(DmpError::InvalidParam { name, .. }) => assert_eq!(name, field),
            other => panic!("{field}: expected InvalidParam, got {other:?}"),
        }
    }
}

#[test]
fn bad_demonstrations_are_typed_errors() {
    let p = DmpParams::default();
    let (t, y) = demo(10, 3);
    assert!(matches!(
        Dmp::learn(&p, &t[..3], &y.rows(0, 3).into_owned()),
        Err(DmpError::TooFewSamples { found: 3, min: 4 })
    ));
    let mut t2 = t.clone();
    t2[5] = t2[4];
    assert!(matches!(
        Dmp::learn(&p, &t2, &y),
        Err(DmpError::NonMonotonicTimes { index: 5, .. })
    ));
    let mut y2 = y.clone();
    y2[(6, 2)] = f64::NAN;
    assert_eq!(
        Dmp::learn(&p, &t, &y2).unwrap_err(),
        DmpError::NonFinite {
            what: "positions",
            row: 6,
            col: 2
        }
    );
    let mut t3 = t.clone();
    t3[2] = f64::INFINITY;
    assert!(matches!(
        Dmp::learn(&p, &t3, &y),
        Err(DmpError::NonFinite {
            what: "times",
            row: 2,
            ..
        })
    ));
    assert!(matches!(
        Dmp::learn(&p, &t, &y.rows(0, 9).into_owned()),
        Err(DmpError::ShapeMismatch {
            what: "positions",
            ..
        })
    ));
    let v = DMatrix::zeros(10, 2);
    assert!(matches!(
        Dmp::learn_with_derivatives(&p, &t, &y, &v, &DMatrix::zeros(10, 3)),
        Err(DmpError::ShapeMismatch {
            what: "velocities",
            ..
        })
    ));
    assert!(matches!(
        Dmp::learn_uniform(&p, 0.0, &y),
        Err(DmpError::InvalidModulation {
            what: "duration",
            ..
        })
    ));
}

#[test]
fn bad_modulations_are_typed_errors() {
    let (t, y) = demo(12, 3);
    let dmp = Dmp::learn(&DmpParams::default(), &t, &y).unwrap();
    assert_eq!(
        dmp.generate(&Modulation::default().with_goal(vec![1.0; 2]), 10)
            .unwrap_err(),
        DmpError::DimensionMismatch {
            what: "g",
            expected: 3,
            found: 2
        }
    );
    assert!(matches!(
        dmp.generate(&Modulation::default().with_start(vec![0.0; 4]), 10),
        Err(DmpError::DimensionMismatch { what: "z0", .. })
    ));
    assert!(matches!(
        dmp.generate(
            &Modulation::default().with_start(vec![0.0, f64::NAN, 0.0]),
            10
        ),
        Err(DmpError::NonFinite {
            what: "z0",
            col: 1,
            ..
        })
    ));
    for tau in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            dmp.generate(&Modulation::default().with_tau(tau), 10),
            Err(DmpError::InvalidModulation { what: "tau", .. })
        ));
    }
    assert!(matches!(
        dmp.generate(&Modulation::default(), 1),
        Err(DmpError::InvalidModulation {
            what: "samples",
            ..
        })
    ));
    let mut st = dmp.stepper(&Modulation::default()).unwrap();
    assert!(matches!(
        st.step(-0.1),
        Err(DmpError::InvalidModulation { what: "dt", .. })
    ));
    assert_eq!(st.time(), 0.0);
    // A bad modulation anywhere in a batch fails the whole batch.
    let mods = vec![Modulation::default(), Modulation::default().with_tau(-1.0)];
    crate::common::assert_err_contains(dmp.generate_batch(&mods, 10), "invalid tau = -1");
}

#[test]
fn json_round_trip_and_version_check() {
    let (t, y) = demo(15, 4);
    let p = DmpParams {
        degenerate_scaling: DegenerateScaling::Range,
        ..DmpParams::default()
    };
    let dmp = Dmp::learn(&p, &t, &y).unwrap();
    let json = dmp.to_json().unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["format_version"], FORMAT_VERSION);
    let back = Dmp::from_json(&json).unwrap();
    assert_eq!(back.weights(), dmp.weights());
    assert_eq!(back.params(), dmp.params());
    assert_eq!(back.scaling(), dmp.scaling());
    assert_eq!(back.basis(), dmp.basis());
    let m = Modulation::default()
        .with_goal(vec![2.0, -1.0, 0.5, 3.0])
        .with_start_velocity(StartVelocity::Demo);
    assert_eq!(
        dmp.generate(&m, 40).unwrap(),
        back.generate(&m, 40).unwrap()
    );
    // Plain serde works too (the same layout).
    let again: Dmp = serde_json::from_str(&serde_json::to_string(&dmp).unwrap()).unwrap();
    assert_eq!(again.weights(), dmp.weights());

    let mut wrong = v.clone();
    wrong["format_version"] = serde_json::json!(FORMAT_VERSION + 1);
    assert_eq!(
        Dmp::from_json(&wrong.to_string()).unwrap_err(),
        DmpError::VersionMismatch {
            found: Some(u64::from(FORMAT_VERSION + 1)),
            expected: FORMAT_VERSION
        }
    );
    crate::common::assert_err_contains(
        serde_json::from_str::<Dmp>(&wrong.to_string()),
        "format_version Some(2)",
    );
    let mut missing = v.clone();
    missing.as_object_mut().unwrap().remove("format_version");
    assert!(matches!(
        Dmp::from_json(&missing.to_string()),
        Err(DmpError::VersionMismatch { found: None, .. })
    ));
    let mut inconsistent = v.clone();
    inconsistent["goal"] = serde_json::json!([1.0]);
    assert!(matches!(
        Dmp::from_json(&inconsistent.to_string()),
        Err(DmpError::Format { .. })
    ));
    assert!(matches!(
        Dmp::from_json("{ not json"),
        Err(DmpError::Format { .. })
    ));
    // A file asking for unbounded integration work is refused, not run.
    let mut costly = v.clone();
    costly["params"]["substeps"] = serde_json::json!(1_000_000_000u64);
    match Dmp::from_json(&costly.to_string()) {
        Err(DmpError::Format { message }) => assert!(message.contains("substeps"), "{message}"),
        other => panic!("expected a format error, got {other:?}"),
    }
}

#[test]
fn batch_equals_single_generations() {
    let (t, y) = demo(20, 5);
    let dmp = Dmp::learn(&DmpParams::default(), &t, &y).unwrap();
    let mods: Vec<Modulation> = (0..6)
        .map(|k| {
            Modulation::default()
                .with_start(vec![0.1 * k as f64; 5])
                .with_goal(vec![1.0 + k as f64; 5])
                .with_tau(1.0 + 0.5 * k as f64)
        })
        .collect();
    let batch = dmp.generate_batch(&mods, 25).unwrap();
    assert_eq!(batch.len(), 6);
    for (m, tr) in mods.iter().zip(&batch) {
        assert_eq!(tr, &dmp.generate(m, 25).unwrap());
    }
    let mut reuse = vec![Trajectory::default(); 2];
    dmp.generate_batch_into(&mods, 25, &mut reuse).unwrap();
    assert_eq!(reuse, batch);
    // The cache does not change results.
    dmp.clear_cache();
    assert_eq!(dmp.generate(&mods[3], 25).unwrap(), batch[3]);
}

#[test]
fn range_fallback_stretches_by_new_gap_over_range() {
    let k = 33;
    let t: Vec<f64> = (0..k).map(|i| i as f64 / (k - 1) as f64).collect();
    // Closed loop: start = goal, range 1 (a sin² bump).
    let y = DMatrix::from_fn(k, 1, |i, _| (std::f64::consts::PI * t[i]).sin().powi(2));
    let p = DmpParams {
        degenerate_scaling: DegenerateScaling::Range,
        ..DmpParams::default()
    };
    let dmp = Dmp::learn(&p, &t, &y).unwrap();
    assert_eq!(dmp.scaling(), &[Scaling::Range]);
    assert_eq!(dmp.degenerate_dims(), vec![0]);
    let r = dmp.range()[0];
    for (gap, expect) in [(0.5, 1.0), (3.0, 3.0 / r), (-4.0, 4.0 / r)] {
        let m = Modulation::default().with_goal(vec![gap]);
        let s = dmp.amplification(&m).unwrap()[0];
        assert!((s - expect).abs() < 1e-12, "gap {gap}: s {s}");
        let tr = dmp.generate(&m, k).unwrap();
        assert!(tr.pos.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn learned_dmp_is_send_and_sync_and_thread_independent() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Dmp>();
    assert_send_sync::<DmpParams>();
    assert_send_sync::<Trajectory>();
    let (t, y) = demo(20, 3);
    let dmp = Dmp::learn(&DmpParams::default(), &t, &y).unwrap();
    let here = dmp.generate(&Modulation::default(), 33).unwrap();
    let there = std::thread::scope(|s| {
        s.spawn(|| {
            let again = Dmp::learn(&DmpParams::default(), &t, &y).unwrap();
            again.generate(&Modulation::default(), 33).unwrap()
        })
        .join()
        .unwrap()
    });
    assert_eq!(here, there);
}
