//! LWR 4+ forward kinematics, Jacobian and inverse kinematics.

use latent_dmp::kinematics::lwr::{
    ArmConfiguration, BranchSign, D_BS, D_EW, D_SE, D_WF, DH, IkParams, JointLimits, JointVector,
    Lwr4,
};
use latent_dmp::kinematics::{KinematicsError, LimitKind, Singularity};
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI};

/// Homogeneous DH transform Rz(θ) Tz(d) Tx(a) Rx(α), written out as the textbook 4×4 matrix.
fn dh_matrix(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct, //
        st,
        ct * ca,
        -ct * sa,
        a * st, //
        0.0,
        sa,
        ca,
        d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

fn all_configurations() -> Vec<ArmConfiguration> {
    let s = [BranchSign::Positive, BranchSign::Negative];
    let mut out = Vec::new();
    for shoulder in s {
        for elbow in s {
            for wrist in s {
                out.push(ArmConfiguration {
                    shoulder,
                    elbow,
                    wrist,
                });
            }
        }
    }
    out
}

/// A random configuration inside the soft limits with |sin q2|, |sin q4|, |sin q6| ≥ 0.15.
fn random_regular_q(rng: &mut ChaCha8Rng) -> JointVector {
    let limits = JointLimits::default();
    loop {
        let q = JointVector::from_fn(|i, _| {
            let l = limits.limit(i, LimitKind::Soft);
            rng.random_range(-l..l)
        });
        if [1, 3, 5].iter().all(|&i| q[i].sin().abs() >= 0.15) {
            return q;
        }
    }
}

fn pose_distance(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let d = a.rotation.inverse() * b.rotation;
    (dp, 2.0 * d.imag().norm().atan2(d.w.abs()))
}

#[test]
fn zero_configuration_points_straight_up() {
    let robot = Lwr4::new();
    let frames = robot.link_frames(&JointVector::zeros());
    let heights = [
        0.0,
        D_BS,
        D_BS,
        D_BS + D_SE,
        D_BS + D_SE,
        D_BS + D_SE + D_EW,
    ];
    for (i, h) in heights.iter().enumerate() {
        let o = frames[i].translation.vector;
        assert!((o - Vector3::new(0.0, 0.0, *h)).norm() < 1e-15, "frame {i}");
    }
    let flange = robot.flange(&JointVector::zeros());
    assert!((flange.translation.vector - Vector3::new(0.0, 0.0, 1.1785)).norm() < 1e-15);
    assert!(flange.rotation.angle() < 1e-12);
}

#[test]
fn hand_derived_poses() {
    let robot = Lwr4::new();
    let cases: [([f64; 7], [f64; 3]); 4] = [
        // shoulder down to the horizontal: the arm points along -x
        (
            [0.0, FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0],
            [-0.868, 0.0, 0.3105],
        ),
        // the same turned by joint 1: along -y
        (
            [FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, -0.868, 0.3105],
        ),
        // elbow at 90°: forearm and flange along +x at elbow height
        (
            [0.0, 0.0, 0.0, FRAC_PI_2, 0.0, 0.0, 0.0],
            [0.468, 0.0, 0.7105],
        ),
        // wrist at 90°: only the 78 mm flange link bends, towards -x like joint 2
        (
            [0.0, 0.0, 0.0, 0.0, 0.0, FRAC_PI_2, 0.0],
            [-0.078, 0.0, 1.1005],
        ),
    ];
    for (q, p) in cases {
        let got = robot.flange(&JointVector::from(q)).translation.vector;
        assert!((got - Vector3::from(p)).norm() < 1e-12, "{q:?}: {got}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Every frame equals the product of the textbook 4×4 DH matrices.
    #[test]
    fn frames_match_direct_dh_product(q in prop::array::uniform7(-PI..PI)) {
        let robot = Lwr4::new();
        let q = JointVector::from(q);
        let frames = robot.link_frames(&q);
        let mut t = Matrix4::identity();
        for i in 0..7 {
            t *= dh_matrix(q[i], DH[i].d, DH[i].a, DH[i].alpha);
            let h = frames[i + 1].to_homogeneous();
            prop_assert!((h - t).amax() < 1e-12, "frame {}: {}", i + 1, (h - t).amax());
        }
        let pts = robot.arm_points(&q);
        prop_assert!((pts.flange.coords - t.fixed_view::<3, 1>(0, 3)).norm() < 1e-12);
        // link lengths
        prop_assert!(((pts.elbow - pts.shoulder).norm() - D_SE).abs() < 1e-12);
        prop_assert!(((pts.wrist - pts.elbow).norm() - D_EW).abs() < 1e-12);
        prop_assert!(((pts.flange - pts.wrist).norm() - D_WF).abs() < 1e-12);
    }

    /// Jacobian columns against central differences of position and orientation.
    #[test]
    fn jacobian_matches_finite_differences(q in prop::array::uniform7(-PI..PI)) {
        let robot = Lwr4::new();
        let q = JointVector::from(q);
        let j = robot.jacobian(&q);
        let h = 1e-6;
        for i in 0..7 {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let (tp, tm) = (robot.flange(&qp), robot.flange(&qm));
            let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            let w = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
            prop_assert!((v - j.fixed_view::<3, 1>(0, i)).amax() < 1e-8, "v col {i}");
            prop_assert!((w - j.fixed_view::<3, 1>(3, i)).amax() < 1e-8, "w col {i}");
        }
    }
}

/// IK with the swivel angle and signs of a random configuration recovers it exactly.
#[test]
fn inverse_recovers_random_configurations() {
    let robot = Lwr4::new();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        let q = random_regular_q(&mut rng);
        let pose = robot.flange(&q);
        let ik = IkParams {
            swivel: robot.swivel_angle(&q).unwrap(),
            configuration: ArmConfiguration::of(&q),
            limits: LimitKind::Hard,
        };
        let back = robot.inverse(&pose, &ik).unwrap();
        worst = worst.max((back - q).amax());
    }
    assert!(worst < 1e-9, "largest joint difference {worst:e}");
}

/// All eight branches reach the pose with the same swivel angle and their own signs, and
/// are related by the documented joint flips.
#[test]
fn eight_branches_reach_the_same_pose() {
    let robot = Lwr4::new();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for _ in 0..100 {
        let q = random_regular_q(&mut rng);
        let pose = robot.flange(&q);
        let psi = robot.swivel_angle(&q).unwrap();
        let reference = ArmConfiguration::of(&q);
        for c in all_configurations() {
            let ik = IkParams {
                swivel: psi,
                configuration: c,
                limits: LimitKind::None,
            };
            let sol = robot.inverse(&pose, &ik).unwrap();
            let (dp, dr) = pose_distance(&robot.flange(&sol), &pose);
            assert!(dp < 1e-12 && dr < 1e-12);
            assert!((robot.swivel_angle(&sol).unwrap() - psi).abs() < 1e-10);
            assert_eq!(ArmConfiguration::of(&sol), c);
            // the flips of the module documentation
            let wrap = |a: f64| (a + PI).rem_euclid(2.0 * PI) - PI;
            let mut expect = q;
            if c.shoulder != reference.shoulder {
                expect[0] += PI;
                expect[1] = -expect[1];
                expect[2] += PI;
            }
            if c.elbow != reference.elbow {
                expect[2] += PI;
                expect[3] = -expect[3];
                expect[4] += PI;
            }
            if c.wrist != reference.wrist {
                expect[4] += PI;
                expect[5] = -expect[5];
                expect[6] += PI;
            }
            for i in 0..7 {
                assert!(
                    wrap(sol[i] - expect[i]).abs() < 1e-9,
                    "joint {} of {c:?}",
                    i + 1
                );
            }
        }
    }
}

/// Shimizu's parametrisation: changing ψ rotates the shoulder frame (frame 3) about the
/// shoulder–wrist axis by the same angle, ${}^0R_3(\psi) = R_u(\psi - \psi_0)\,{}^0R_3(\psi_0)$,
/// while the flange pose stays; at ψ = 0 the reference plane is the q3 = 0 plane.
#[test]
fn swivel_rotates_the_shoulder_frame_about_the_shoulder_wrist_axis() {
    let robot = Lwr4::new();
    let pose = Isometry3::from_parts(
        Translation3::new(0.5, 0.2, 0.45),
        UnitQuaternion::from_euler_angles(2.8, 0.3, -0.4),
    );
    let solve = |psi: f64| {
        robot
            .inverse(
                &pose,
                &IkParams {
                    swivel: psi,
                    configuration: ArmConfiguration::default(),
                    limits: LimitKind::None,
                },
            )
            .unwrap()
    };
    let q0 = solve(0.0);
    assert!(q0[2].abs() < 1e-12, "q3 = {} at psi = 0", q0[2]);
    let pts = robot.arm_points(&q0);
    let u = Vector3::from(pts.wrist - pts.shoulder).normalize();
    let r3_0: Matrix3<f64> = robot.link_frames(&q0)[3]
        .rotation
        .to_rotation_matrix()
        .into_inner();
    for k in 0..=24 {
        let psi = -PI + 2.0 * PI * k as f64 / 24.0;
        let q = solve(psi);
        let (dp, dr) = pose_distance(&robot.flange(&q), &pose);
        assert!(dp < 1e-12 && dr < 1e-12, "psi {psi}");
        let r3: Matrix3<f64> = robot.link_frames(&q)[3]
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let rot_u = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(u), psi);
        assert!((r3 - rot_u.matrix() * r3_0).amax() < 1e-12, "psi {psi}");
        let got = robot.swivel_angle(&q).unwrap();
        let wrapped = (got - psi + PI).rem_euclid(2.0 * PI) - PI;
        assert!(wrapped.abs() < 1e-12);
    }
}

#[test]
fn unreachable_pose_is_reported_with_its_distance() {
    let robot = Lwr4::new();
    let pose = Isometry3::translation(1.5, 0.0, 0.3);
    match robot.inverse(&pose, &IkParams::default()) {
        Err(KinematicsError::Unreachable { distance, min, max }) => {
            assert!(distance > max && (max - 0.79).abs() < 1e-15 && (min - 0.01).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    // too close: wrist at the shoulder
    let pose = Isometry3::translation(0.0, 0.0, D_BS + D_WF);
    assert!(matches!(
        robot.inverse(&pose, &IkParams::default()),
        Err(KinematicsError::Unreachable { .. })
    ));
}

#[test]
fn singular_configurations_are_reported() {
    let robot = Lwr4::new();
    let cases = [
        ([0.0, 1e-8, 0.3, 1.2, 0.2, -0.9, 0.1], Singularity::Shoulder),
        ([0.1, -0.8, 0.3, 1e-8, 0.2, -0.9, 0.1], Singularity::Elbow),
        ([0.1, -0.8, 0.3, 1.2, 0.2, 1e-8, 0.1], Singularity::Wrist),
    ];
    for (q, which) in cases {
        let q = JointVector::from(q);
        let ik = IkParams {
            swivel: robot.swivel_angle(&q).unwrap_or(0.0),
            configuration: ArmConfiguration::of(&q),
            limits: LimitKind::Hard,
        };
        match robot.inverse(&robot.flange(&q), &ik) {
            Err(KinematicsError::Singular {
                which: w, measure, ..
            }) => {
                assert_eq!(w, which);
                assert!(measure < 1e-6);
            }
            other => panic!("{which:?}: {other:?}"),
        }
    }
    // wrist straight above the shoulder: no reference plane. With q4 = 1, the shoulder
    // angle of the triangle S-E-W is β; q2 = β tilts the upper arm back onto the vertical.
    let q4: f64 = 1.0;
    let l = (D_SE * D_SE + D_EW * D_EW + 2.0 * D_SE * D_EW * q4.cos()).sqrt();
    let beta = ((D_SE * D_SE + l * l - D_EW * D_EW) / (2.0 * D_SE * l)).acos();
    let q = JointVector::from([0.0, beta, 0.0, q4, 0.0, 0.7, 0.0]);
    let w = robot.arm_points(&q).wrist;
    assert!(w.x.abs() < 1e-15 && w.y.abs() < 1e-15, "{w}");
    assert!(matches!(
        robot.swivel_angle(&q),
        Err(KinematicsError::Singular {
            which: Singularity::ReferencePlane,
            ..
        })
    ));
    let mut up = robot.flange(&q);
    up.translation.vector = Vector3::new(0.0, 0.0, 0.9);
    up.rotation = UnitQuaternion::identity();
    assert!(matches!(
        robot.inverse(&up, &IkParams::default()),
        Err(KinematicsError::Singular {
            which: Singularity::ReferencePlane,
            ..
        })
    ));
}

#[test]
fn joint_limits_are_enforced() {
    let robot = Lwr4::new();
    // a regular configuration; its shoulder-flipped twin needs q1 + π, beyond ±170°
    let q = JointVector::from([0.1, -0.8, 0.3, 1.2, 0.2, -0.9, 0.1]);
    let mut ik = IkParams {
        swivel: robot.swivel_angle(&q).unwrap(),
        configuration: ArmConfiguration::of(&q),
        limits: LimitKind::Soft,
    };
    assert!(robot.inverse(&robot.flange(&q), &ik).is_ok());
    ik.configuration.shoulder = BranchSign::Positive;
    match robot.inverse(&robot.flange(&q), &ik) {
        Err(KinematicsError::JointLimit { joint, kind, .. }) => {
            assert_eq!((joint, kind), (1, LimitKind::Soft))
        }
        other => panic!("{other:?}"),
    }
    ik.limits = LimitKind::None;
    assert!(robot.inverse(&robot.flange(&q), &ik).is_ok());

    let limits = JointLimits::default();
    let mut q = JointVector::zeros();
    q[3] = 115f64.to_radians();
    assert!(limits.check(&q, LimitKind::Hard).is_ok());
    assert!(matches!(
        limits.check(&q, LimitKind::Soft),
        Err(KinematicsError::JointLimit { joint: 4, .. })
    ));
    assert!((limits.margin(&q, LimitKind::Hard) - 5f64.to_radians()).abs() < 1e-12);
    q[6] = f64::NAN;
    assert!(matches!(
        limits.check(&q, LimitKind::None),
        Err(KinematicsError::NonFinite { index: 6, .. })
    ));
}

#[test]
fn non_finite_inputs_are_rejected() {
    let robot = Lwr4::new();
    let pose = Isometry3::translation(f64::NAN, 0.0, 0.5);
    assert!(matches!(
        robot.inverse(&pose, &IkParams::default()),
        Err(KinematicsError::NonFinite { .. })
    ));
    let ik = IkParams {
        swivel: f64::INFINITY,
        ..IkParams::default()
    };
    assert!(matches!(
        robot.inverse(&Isometry3::translation(0.5, 0.0, 0.5), &ik),
        Err(KinematicsError::NonFinite { .. })
    ));
    let mut q = JointVector::zeros();
    q[2] = f64::NAN;
    assert!(matches!(
        robot.swivel_angle(&q),
        Err(KinematicsError::NonFinite { index: 2, .. })
    ));
    let bad = Lwr4 {
        singular_tolerance: 0.0,
        ..Lwr4::default()
    };
    crate::common::assert_err_contains(bad.check(), "invalid parameter singular_tolerance = 0");
    assert!(Lwr4::default().check().is_ok());
}

#[test]
fn model_serde_round_trip_and_auto_traits() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Lwr4>();
    send_sync::<KinematicsError>();
    let robot = Lwr4::default();
    let s = serde_json::to_string(&robot).unwrap();
    assert_eq!(serde_json::from_str::<Lwr4>(&s).unwrap(), robot);
    let ik = IkParams::default();
    let s = serde_json::to_string(&ik).unwrap();
    assert_eq!(serde_json::from_str::<IkParams>(&s).unwrap(), ik);
}
