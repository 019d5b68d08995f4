//! Success scoring of generated arm movements.

use latent_dmp::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
use latent_dmp::kinematics::arm_score::{
    SuccessMargins, Target, TrajectoryErrors, score, success_ratio, trajectory_errors, wrap_angle,
};
use latent_dmp::kinematics::{KinematicsError, LimitKind};
use nalgebra::DMatrix;
use proptest::prelude::*;
use std::f64::consts::PI;
use std::sync::OnceLock;

fn data() -> &'static ArmDataset {
    static DATA: OnceLock<ArmDataset> = OnceLock::new();
    DATA.get_or_init(|| ArmDataset::generate(&ArmDatasetParams::default()).unwrap())
}

/// The joint trajectory of the movement at `u` with another swivel angle (same flange poses).
fn with_swivel(u: f64, swivel: f64) -> DMatrix<f64> {
    let p = ArmDatasetParams {
        swivel,
        limits: LimitKind::Hard,
        ..data().params().clone()
    };
    p.ground_truth(u).unwrap().joints
}

#[test]
fn demonstrations_score_perfectly() {
    let d = data();
    let m = SuccessMargins::default();
    for k in 0..36 {
        let s = score(d, &d.movement(k).unwrap().joints, Target::Index(k), &m).unwrap();
        assert!(s.success);
        let e = s.errors;
        assert!(e.max_position_error < 1e-9 && e.max_path_error < 1e-9);
        assert!(e.max_orientation_error < 1e-9 && e.max_swivel_error < 1e-9);
        assert!(e.max_joint_error < 1e-12 && e.swivel_undefined == 0);
        assert_eq!(e.n_samples, 30);
    }
}

#[test]
fn a_neighbouring_movement_fails_on_position_only() {
    let d = data();
    let q = &d.movement(10).unwrap().joints;
    let e = score(d, q, Target::Index(11), &SuccessMargins::default())
        .unwrap()
        .errors;
    let spacing = d.position(11).unwrap() - d.position(10).unwrap();
    assert!((e.max_position_error - spacing).abs() < 1e-9);
    assert!((e.rms_position_error - spacing).abs() < 1e-9);
    assert!(e.max_swivel_error < 1e-9 && e.max_orientation_error < 1e-9);
    assert!(!e.within(&SuccessMargins::default()));
    let loose = SuccessMargins {
        position: 0.012,
        ..SuccessMargins::default()
    };
    assert!(e.within(&loose));
}

/// Self-motion: the same flange poses with another swivel angle pass or fail on the swivel
/// margin alone.
#[test]
fn swivel_deviation_is_detected_under_self_motion() {
    let d = data();
    let p = d.params();
    let u = d.position(20).unwrap();
    for (delta_deg, ok) in [(4.0f64, true), (6.0, false), (-6.0, false), (-4.0, true)] {
        let q = with_swivel(u, p.swivel + delta_deg.to_radians());
        let e = score(d, &q, Target::Position(u), &SuccessMargins::default())
            .unwrap()
            .errors;
        assert!(e.max_position_error < 1e-9 && e.max_orientation_error < 1e-9);
        assert!((e.max_swivel_error - delta_deg.abs().to_radians()).abs() < 1e-9);
        assert!(e.max_joint_error > 1e-3);
        assert_eq!(e.within(&SuccessMargins::default()), ok, "{delta_deg}°");
    }
}

/// Joint 7 turns the flange about its own axis: orientation error only.
#[test]
fn orientation_deviation_is_detected() {
    let d = data();
    for (delta_deg, ok) in [(4.0f64, true), (6.0, false)] {
        let mut q = d.movement(3).unwrap().joints.clone();
        q.column_mut(6).add_scalar_mut(delta_deg.to_radians());
        let e = score(d, &q, Target::Index(3), &SuccessMargins::default())
            .unwrap()
            .errors;
        assert!(e.max_position_error < 1e-9 && e.max_swivel_error < 1e-9);
        assert!((e.max_orientation_error - delta_deg.to_radians()).abs() < 1e-9);
        assert_eq!(e.within(&SuccessMargins::default()), ok);
    }
}

/// The expectation is time-aligned: the right path with linear instead of minimum-jerk
/// timing has no path error but a position error.
#[test]
fn timing_is_part_of_the_expectation() {
    let d = data();
    let p = d.params();
    let u = d.position(5).unwrap();
    let t = 30;
    let mut q = DMatrix::zeros(t, 7);
    for j in 0..t {
        let h = p.h_start + (p.h_end - p.h_start) * j as f64 / (t - 1) as f64;
        let qj = p
            .robot
            .inverse(&p.flange_pose(u, h), &p.ik_params())
            .unwrap();
        q.row_mut(j).copy_from(&qj.transpose());
    }
    let e = trajectory_errors(p, &q, u).unwrap();
    assert!(e.max_path_error < 1e-9 && e.max_swivel_error < 1e-9);
    // largest gap between linear and minimum-jerk profiles: |s(σ) − σ| peaks near 0.058·Δh
    assert!(e.max_position_error > 0.05 * (p.h_end - p.h_start));
    assert!(!e.within(&SuccessMargins::default()));
}

/// Any number of samples: the ground truth is resampled to the generated length.
#[test]
fn other_lengths_are_compared_with_resampled_ground_truth() {
    let d = data();
    let p = d.params();
    let u = 0.5 * (d.position(8).unwrap() + d.position(9).unwrap());
    for t in [2, 17, 100] {
        let q = p.ground_truth_with_samples(u, t).unwrap().joints;
        let s = score(d, &q, Target::Position(u), &SuccessMargins::default()).unwrap();
        assert!(s.success && s.errors.max_position_error < 1e-9);
        assert_eq!(s.errors.n_samples, t);
    }
}

/// Properties of the data set that make it a test for latent spaces (the paper's Fig. 2):
/// averaging neighbouring demonstrations in joint space is almost exact, but the
/// joint-space affine modulation of the first demonstration's shape (the DMP start/goal
/// change (g − z0)/(g* − z0*)) misses most movements between demonstrations 6 apart.
#[test]
fn joint_space_modulation_leaves_the_task_manifold() {
    let d = data();
    let m = SuccessMargins::default();
    let (a, b) = (
        &d.movement(0).unwrap().joints,
        &d.movement(2).unwrap().joints,
    );
    let avg = (a + b) * 0.5;
    let e = score(d, &avg, Target::Index(1), &m).unwrap();
    assert!(e.success && e.errors.max_position_error < 1e-3);

    let (first, last) = (a, &d.movement(6).unwrap().joints);
    let t = first.nrows();
    let mut errors = Vec::new();
    for k in 1..6 {
        let s = k as f64 / 6.0;
        let q = DMatrix::from_fn(t, 7, |j, i| {
            let z0 = (1.0 - s) * first[(0, i)] + s * last[(0, i)];
            let g = (1.0 - s) * first[(t - 1, i)] + s * last[(t - 1, i)];
            let (z0s, gs) = (first[(0, i)], first[(t - 1, i)]);
            z0 + (g - z0) / (gs - z0s) * (first[(j, i)] - z0s)
        });
        errors.push(score(d, &q, Target::Index(k), &m).unwrap().errors);
    }
    assert!(success_ratio(&errors, &m) < 0.5, "{errors:#?}");
    assert!(errors.iter().any(|e| e.max_position_error > 0.02));
}

#[test]
fn undefined_swivel_angle_fails() {
    let d = data();
    let mut q = d.movement(0).unwrap().joints.clone();
    q.row_mut(4).fill(0.0); // arm straight up at one sample
    let e = score(d, &q, Target::Index(0), &SuccessMargins::default())
        .unwrap()
        .errors;
    assert_eq!(e.swivel_undefined, 1);
    let huge = SuccessMargins {
        position: 10.0,
        swivel: 10.0,
        orientation: 10.0,
    };
    assert!(!e.within(&huge));
}

#[test]
fn invalid_inputs_are_rejected() {
    let d = data();
    let m = SuccessMargins::default();
    let q = d.movement(0).unwrap().joints.clone();
    assert!(matches!(
        score(d, &q, Target::Index(36), &m),
        Err(KinematicsError::MovementIndex { .. })
    ));
    assert!(matches!(
        score(d, &q.columns(0, 6).into_owned(), Target::Index(0), &m),
        Err(KinematicsError::Shape { .. })
    ));
    assert!(matches!(
        score(d, &q.rows(0, 1).into_owned(), Target::Index(0), &m),
        Err(KinematicsError::Shape { .. })
    ));
    let mut bad = q.clone();
    bad[(7, 3)] = f64::INFINITY;
    assert!(matches!(
        score(d, &bad, Target::Index(0), &m),
        Err(KinematicsError::NonFinite { index: 7, .. })
    ));
    for bad_m in [
        SuccessMargins { position: 0.0, ..m },
        SuccessMargins {
            swivel: f64::NAN,
            ..m
        },
        SuccessMargins {
            orientation: -1.0,
            ..m
        },
    ] {
        assert!(matches!(
            score(d, &q, Target::Index(0), &bad_m),
            Err(KinematicsError::InvalidParameter { .. })
        ));
    }
    crate::common::assert_err_contains(
        score(d, &q, Target::Position(f64::NAN), &m),
        "invalid parameter u = NaN",
    );
    assert_eq!(success_ratio(&[], &m), 0.0);
}

#[test]
fn default_margins_and_serde() {
    let m = SuccessMargins::default();
    assert_eq!(m.position, 0.01);
    assert!((m.swivel - 5f64.to_radians()).abs() < 1e-15);
    assert!((m.orientation - 5f64.to_radians()).abs() < 1e-15);
    let json = serde_json::to_string(&m).unwrap();
    assert_eq!(serde_json::from_str::<SuccessMargins>(&json).unwrap(), m);
    let d = data();
    let s = score(d, &d.movement(0).unwrap().joints, Target::Index(0), &m).unwrap();
    let back: TrajectoryErrors =
        serde_json::from_str(&serde_json::to_string(&s.errors).unwrap()).unwrap();
    // serde_json round-trips floats to the last bit or one ulp off
    assert_eq!(back.n_samples, s.errors.n_samples);
    assert!((back.max_position_error - s.errors.max_position_error).abs() < 1e-30);
    assert!((back.u - s.errors.u).abs() < 1e-15);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn wrap_angle_lands_in_range_and_keeps_the_angle(a in -50.0f64..50.0) {
        let w = wrap_angle(a);
        prop_assert!(w > -PI && w <= PI);
        let k = (a - w) / (2.0 * PI);
        prop_assert!((k - k.round()).abs() < 1e-9);
    }

    /// Looser margins never lower the success ratio.
    #[test]
    fn success_ratio_is_monotone_in_the_margins(scale in 0.2f64..5.0, shift in 0.0f64..0.03) {
        let d = data();
        let q = &d.movement(12).unwrap().joints;
        let errors: Vec<_> = (0..36)
            .step_by(5)
            .map(|k| trajectory_errors(d.params(), q, d.position(k).unwrap() + shift).unwrap())
            .collect();
        let m = SuccessMargins::default();
        let looser = SuccessMargins {
            position: m.position * scale.max(1.0),
            swivel: m.swivel * scale.max(1.0),
            orientation: m.orientation * scale.max(1.0),
        };
        let tighter = SuccessMargins {
            position: m.position * scale.min(1.0),
            swivel: m.swivel * scale.min(1.0),
            orientation: m.orientation * scale.min(1.0),
        };
        let (lo, mid, hi) = (
            success_ratio(&errors, &tighter),
            success_ratio(&errors, &m),
            success_ratio(&errors, &looser),
        );
        prop_assert!(lo <= mid && mid <= hi);
    }
}
