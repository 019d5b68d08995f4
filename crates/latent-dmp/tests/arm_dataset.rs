//! The upward-movement data set: geometry, round trips, limits, redundancy rule, continuity.

use latent_dmp::kinematics::arm_dataset::{
    ArmDataset, ArmDatasetParams, joint_row, rotation_angle,
};
use latent_dmp::kinematics::lwr::ArmConfiguration;
use latent_dmp::kinematics::{KinematicsError, LimitKind};
use nalgebra::DMatrix;
use std::sync::OnceLock;

fn data() -> &'static ArmDataset {
    static DATA: OnceLock<ArmDataset> = OnceLock::new();
    DATA.get_or_init(|| ArmDataset::generate(&ArmDatasetParams::default()).unwrap())
}

fn max_step(joints: &DMatrix<f64>) -> f64 {
    (1..joints.nrows())
        .map(|j| (joint_row(joints, j) - joint_row(joints, j - 1)).amax())
        .fold(0.0, f64::max)
}

#[test]
fn layout_matches_the_parameters() {
    let d = data();
    let p = d.params();
    assert_eq!(d.movements().len(), 36);
    let spacing = (p.u_last - p.u_first) / 35.0;
    for (k, m) in d.movements().iter().enumerate() {
        assert!((m.u - (p.u_first + spacing * k as f64)).abs() < 1e-15);
        assert_eq!(m.joints.shape(), (30, 7));
        assert_eq!(m.task.shape(), (30, 2));
        assert_eq!(m.poses.len(), 30);
        assert_eq!(m.times.len(), 30);
        assert!((m.times[29] - p.duration).abs() < 1e-15);
        assert!((m.task[(0, 1)] - p.h_start).abs() < 1e-15);
        assert!((m.task[(29, 1)] - p.h_end).abs() < 1e-15);
        for j in 0..30 {
            assert_eq!(m.task[(j, 0)], m.u);
            if j > 0 {
                assert!(m.task[(j, 1)] > m.task[(j - 1, 1)], "heights rise");
            }
            let t = m.poses[j].translation.vector;
            assert_eq!((t.x, t.y, t.z), (p.line_x, m.u, m.task[(j, 1)]));
        }
    }
    assert!(matches!(
        d.movement(36),
        Err(KinematicsError::MovementIndex {
            index: 36,
            count: 36
        })
    ));
}

/// Minimum-jerk timing: h(τ/2) is the midpoint, the profile is point-symmetric, and the
/// velocity and acceleration (central differences) vanish at both ends.
#[test]
fn timing_is_minimum_jerk() {
    let p = ArmDatasetParams::default();
    let mid = 0.5 * (p.h_start + p.h_end);
    assert!((p.height_at(0.5 * p.duration) - mid).abs() < 1e-15);
    for k in 0..=20 {
        let t = p.duration * k as f64 / 20.0;
        let sym = p.height_at(t) + p.height_at(p.duration - t) - 2.0 * mid;
        assert!(sym.abs() < 1e-14);
    }
    let h = 1e-4;
    for t in [0.0, p.duration] {
        let v = (p.height_at(t + h) - p.height_at(t - h)) / (2.0 * h);
        assert!(v.abs() < 1e-6, "velocity {v} at {t}");
    }
    // one-sided second difference at the start: a = 60 Δh σ (1 − σ)(1 − 2σ)/τ² → 0
    let a0 = (p.height_at(2.0 * h) - 2.0 * p.height_at(h) + p.height_at(0.0)) / (h * h);
    assert!(a0.abs() < 1e-2, "acceleration {a0}");
    // peak velocity 15/8 Δh/τ at the middle
    let vmid = (p.height_at(0.5 + h) - p.height_at(0.5 - h)) / (2.0 * h);
    assert!((vmid - 1.875 * (p.h_end - p.h_start) / p.duration).abs() < 1e-6);
}

/// FK(IK(x)) = x to 1e-9 m and 1e-9 rad at every sample, inside the soft limits, away from
/// singularities, on one configuration branch, and with the swivel angle of the rule.
#[test]
fn every_sample_round_trips_and_respects_the_rule() {
    let d = data();
    let p = d.params();
    let robot = &p.robot;
    let (mut worst_p, mut worst_r, mut worst_psi) = (0.0f64, 0.0f64, 0.0f64);
    let mut margin = f64::INFINITY;
    let mut sing = f64::INFINITY;
    for m in d.movements() {
        for j in 0..m.joints.nrows() {
            let q = joint_row(&m.joints, j);
            let pose = robot.flange(&q);
            worst_p = worst_p.max((pose.translation.vector - m.poses[j].translation.vector).norm());
            worst_r = worst_r.max(rotation_angle(&pose.rotation, &p.tool_orientation));
            worst_psi = worst_psi.max((robot.swivel_angle(&q).unwrap() - p.swivel).abs());
            margin = margin.min(robot.limits.margin(&q, LimitKind::Soft));
            sing = [1, 3, 5]
                .iter()
                .map(|&i| q[i].sin().abs())
                .fold(sing, f64::min);
            assert_eq!(ArmConfiguration::of(&q), p.configuration);
        }
        let ts = p.task_space_of(&m.joints).unwrap();
        for (j, s) in ts.iter().enumerate() {
            assert!((s.u - m.task[(j, 0)]).abs() < 1e-9 && (s.h - m.task[(j, 1)]).abs() < 1e-9);
            assert!(s.depth.abs() < 1e-9 && s.orientation_error < 1e-9);
            assert!((s.swivel.unwrap() - p.swivel).abs() < 1e-9);
        }
    }
    assert!(worst_p < 1e-9, "position {worst_p:e}");
    assert!(worst_r < 1e-9, "orientation {worst_r:e}");
    assert!(worst_psi < 1e-9, "swivel {worst_psi:e}");
    // documented: more than 15° inside the soft limits, |sin q2|, |sin q4|, |sin q6| > 0.6
    assert!(
        margin > 15f64.to_radians(),
        "margin {}°",
        margin.to_degrees()
    );
    assert!(sing > 0.6, "smallest |sin| {sing}");
}

/// No branch flips: joint steps are small, and sampling 10× finer shrinks the largest step
/// about 10× (a jump would not shrink). Neighbouring movements are close in joint space.
#[test]
fn trajectories_are_continuous() {
    let d = data();
    let p = d.params();
    let mut coarse = 0.0f64;
    let mut fine = 0.0f64;
    for (k, m) in d.movements().iter().enumerate() {
        coarse = coarse.max(max_step(&m.joints));
        if k % 7 == 0 {
            let dense = p.ground_truth_with_samples(m.u, 291).unwrap();
            fine = fine.max(max_step(&dense.joints));
            // the coarse samples are every 10th dense sample
            for j in 0..30 {
                let diff = joint_row(&dense.joints, 10 * j) - joint_row(&m.joints, j);
                assert!(diff.amax() < 1e-12);
            }
        }
    }
    assert!(
        coarse < 4f64.to_radians(),
        "largest step {}°",
        coarse.to_degrees()
    );
    assert!(fine < 0.15 * coarse, "fine {fine} vs coarse {coarse}");
    for k in 1..36 {
        let a = &d.movements()[k - 1].joints;
        let b = &d.movements()[k].joints;
        assert!((a - b).amax() < 2f64.to_radians());
    }
}

#[test]
fn ground_truth_reproduces_demonstrations_and_interpolates_smoothly() {
    let d = data();
    let p = d.params();
    for k in 0..36 {
        let gt = p.ground_truth(d.position(k).unwrap()).unwrap();
        assert_eq!(&gt, d.movement(k).unwrap());
    }
    // midway between movements k and k+1 the joints are within O(Δu²) of the average
    for k in [0, 17, 34] {
        let (a, b) = (d.movement(k).unwrap(), d.movement(k + 1).unwrap());
        let mid = p.ground_truth(0.5 * (a.u + b.u)).unwrap();
        let avg = (&a.joints + &b.joints) * 0.5;
        assert!((&mid.joints - &avg).amax() < 1e-3);
        assert!((&mid.joints - &a.joints).amax() > 1e-3);
        let ts = p.task_space_of(&mid.joints).unwrap();
        assert!(ts.iter().all(|s| (s.u - mid.u).abs() < 1e-9));
    }
}

#[test]
fn generation_is_deterministic_and_serialisable() {
    let a = ArmDataset::generate(&ArmDatasetParams::default()).unwrap();
    assert_eq!(&a, data());
    let json = serde_json::to_string(&a).unwrap();
    let back: ArmDataset = serde_json::from_str(&json).unwrap();
    for (x, y) in back.movements().iter().zip(a.movements()) {
        assert!((&x.joints - &y.joints).amax() < 1e-15);
    }
    let params: ArmDatasetParams =
        serde_json::from_str(&serde_json::to_string(a.params()).unwrap()).unwrap();
    assert_eq!(params.n_movements, 36);
    let seqs = a.joint_sequences(&[0, 5, 35]).unwrap();
    assert_eq!(seqs.n_points(), 90);
    crate::common::assert_err_contains(
        a.joint_sequences(&[]),
        "expected at least one movement index",
    );
    crate::common::assert_err_contains(a.joint_sequences(&[36]), "movement index 36 out of range");
}

#[test]
fn invalid_parameters_are_rejected() {
    let base = ArmDatasetParams::default();
    let cases = [
        ArmDatasetParams {
            n_movements: 1,
            ..base.clone()
        },
        ArmDatasetParams {
            n_samples: 1,
            ..base.clone()
        },
        ArmDatasetParams {
            u_last: base.u_first,
            ..base.clone()
        },
        ArmDatasetParams {
            h_end: base.h_start - 0.1,
            ..base.clone()
        },
        ArmDatasetParams {
            duration: 0.0,
            ..base.clone()
        },
        ArmDatasetParams {
            line_x: f64::NAN,
            ..base.clone()
        },
        ArmDatasetParams {
            swivel: f64::INFINITY,
            ..base.clone()
        },
    ];
    for c in cases {
        assert!(matches!(
            ArmDataset::generate(&c),
            Err(KinematicsError::InvalidParameter { .. })
        ));
    }
    crate::common::assert_err_contains(base.ground_truth(f64::NAN), "invalid parameter u = NaN");
    crate::common::assert_err_contains(
        base.ground_truth_with_samples(0.0, 1),
        "invalid parameter n_samples = 1",
    );
}

#[test]
fn infeasible_geometry_names_the_failing_sample() {
    let far = ArmDatasetParams {
        line_x: 0.8,
        ..ArmDatasetParams::default()
    };
    match ArmDataset::generate(&far) {
        Err(KinematicsError::Sample { u, sample, source }) => {
            assert_eq!((u, sample), (far.u_first, 0));
            assert!(matches!(*source, KinematicsError::Unreachable { .. }));
        }
        other => panic!("{other:?}"),
    }
    // a large swivel angle pushes joints past the soft limits
    let twisted = ArmDatasetParams {
        swivel: 2.5,
        ..ArmDatasetParams::default()
    };
    match ArmDataset::generate(&twisted) {
        Err(KinematicsError::Sample { source, .. }) => assert!(matches!(
            *source,
            KinematicsError::JointLimit {
                kind: LimitKind::Soft,
                ..
            }
        )),
        other => panic!("{other:?}"),
    }
}

#[test]
fn task_space_of_validates_its_input() {
    let p = ArmDatasetParams::default();
    assert!(matches!(
        p.task_space_of(&DMatrix::zeros(5, 6)),
        Err(KinematicsError::Shape { .. })
    ));
    let mut q = p.ground_truth(0.0).unwrap().joints;
    q[(3, 2)] = f64::NAN;
    assert!(matches!(
        p.task_space_of(&q),
        Err(KinematicsError::NonFinite { index: 3, .. })
    ));
    // q = 0 (arm up): the swivel angle is undefined and reported as None
    let ts = p.task_space_of(&DMatrix::zeros(1, 7)).unwrap();
    assert!(ts[0].swivel.is_none());
    assert!((ts[0].h - 1.1785).abs() < 1e-12);
}
