use super::*;
use crate::Sequences;
use crate::data::{FrameWindow, load_punch_set};
use crate::latent::fit::FitSpec;
use crate::latent::{LatentModel, Method};
use crate::pipeline::{DemoSource, LoadOptions, ModelMeta, load_demonstrations};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

fn data() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"))
}

/// A PCA model of the three training punches (59 channels, ASF body).
pub(crate) fn punch_model(method: Method) -> LatentDmpModel {
    let set = load_punch_set(data().join("punches.json")).unwrap();
    let src = DemoSource::Amc {
        asf: Some(data().join("cmu/13.asf")),
        amc: data().join("cmu/13_17.amc"),
        segments: set
            .training
            .iter()
            .map(|p| p.window)
            .collect::<Vec<FrameWindow>>(),
    };
    let opts = LoadOptions {
        frames: Some(33),
        ..LoadOptions::default()
    };
    let (seqs, meta) =
        ModelMeta::from_demonstrations(load_demonstrations(&src, &opts, None).unwrap(), vec![]);
    let spec = FitSpec {
        method,
        max_iterations: 30,
        ..FitSpec::default()
    };
    LatentDmpModel::fit(&seqs, &spec, meta, None).unwrap()
}

/// A GPLVM of smooth 7-joint movements near the LWR's working posture.
pub(crate) fn arm_model() -> LatentDmpModel {
    let demos: Vec<DMatrix<f64>> = (0..3)
        .map(|s| {
            DMatrix::from_fn(15, 7, |i, j| {
                let u = i as f64 / 14.0;
                let base = [0.1, -0.6, 0.1, 1.3, 0.0, -0.8, 0.0][j];
                base + (0.2 + 0.1 * s as f64) * (u * 2.0 + 0.3 * j as f64).sin()
            })
        })
        .collect();
    let seqs = Sequences::new(&demos).unwrap();
    let spec = FitSpec {
        max_iterations: 30,
        ..FitSpec::default()
    };
    LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap()
}

fn check_composite(model: &LatentDmpModel, point: TaskPoint, seed: u64) {
    let coupling = Coupling {
        point: Some(point),
        ..Coupling::default()
    };
    let mut c = Coupler::new(model, &coupling).unwrap();
    let mut pm = PoseMap::new(model).unwrap();
    let (q, d) = (model.latent_dim(), model.data_dim());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut y, mut yd) = (vec![0.0; d], vec![0.0; d]);
    let zero = vec![0.0; q];
    let z_all = model.latent.latent_points();
    for _ in 0..8 {
        let row = rng.random_range(0..z_all.nrows());
        let z: Vec<f64> = (0..q)
            .map(|k| z_all[(row, k)] + rng.random_range(-0.2..0.2))
            .collect();
        pm.map(&z, &zero, &mut y, &mut yd).unwrap();
        let jac = c.composite_jacobian(&mut pm, &z, &y).unwrap().to_vec();
        let mut fd = vec![0.0; 3 * q];
        let h = 1e-6;
        for k in 0..q {
            let mut zp = z.clone();
            zp[k] += h;
            pm.map(&zp, &zero, &mut y, &mut yd).unwrap();
            let a = c.point(&y).unwrap();
            zp[k] -= 2.0 * h;
            pm.map(&zp, &zero, &mut y, &mut yd).unwrap();
            let b = c.point(&y).unwrap();
            for r in 0..3 {
                fd[r * q + k] = (a[r] - b[r]) / (2.0 * h);
            }
        }
        let scale = fd.iter().map(|v| v.abs()).fold(1e-3, f64::max);
        let err = jac
            .iter()
            .zip(&fd)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6 * scale, "{jac:?} vs {fd:?}");
    }
}

#[test]
fn composite_jacobian_matches_central_differences_of_the_decoded_point() {
    check_composite(
        &punch_model(Method::Pca),
        TaskPoint::Bone("lwrist".into()),
        1,
    );
    check_composite(
        &punch_model(Method::Gplvm),
        TaskPoint::Bone("lwrist".into()),
        2,
    );
    check_composite(&arm_model(), TaskPoint::LwrFlange, 3);
}

#[test]
fn pull_back_is_damped_least_squares_with_relative_damping() {
    let model = arm_model();
    let coupling = Coupling {
        point: Some(TaskPoint::LwrFlange),
        scene: Scene {
            obstacles: vec![Obstacle::sphere([0.0; 3], 0.01)],
            avoidance: Avoidance::Potential { eta: 1.0 },
            influence: 100.0,
        },
        latent: vec![0.5, -0.25],
        damping: 0.3,
    };
    let mut c = Coupler::new(&model, &coupling).unwrap();
    let mut pm = PoseMap::new(&model).unwrap();
    let z = model.demos[1].z0.clone();
    let (mut y, mut yd) = (vec![0.0; 7], vec![0.0; 7]);
    pm.map(&z, &[0.3, -0.1], &mut y, &mut yd).unwrap();
    let acc = c
        .latent_acceleration(&mut pm, &z, &y, &yd, 2.0)
        .unwrap()
        .to_vec();
    let a = DVector::from_column_slice(&c.report().task_acceleration);
    assert!(a.norm() > 0.0);
    let jac = c.composite_jacobian(&mut pm, &z, &y).unwrap().to_vec();
    let j = DMatrix::from_row_slice(3, 2, &jac);
    let lambda2 = 0.09 * j.norm_squared();
    let m = &j * j.transpose() + DMatrix::identity(3, 3) * lambda2;
    let want = j.transpose() * m.try_inverse().unwrap() * a;
    assert!((acc[0] - 0.5 - want[0]).abs() < 1e-10 * want.norm());
    assert!((acc[1] + 0.25 - want[1]).abs() < 1e-10 * want.norm());
    // Latent rescaling invariance of the damping: J/c gives c z̈ (checked on the formula).
    let js = &j / 3.0;
    let ms = &js * js.transpose() + DMatrix::identity(3, 3) * (0.09 * js.norm_squared());
    let a = DVector::from_column_slice(&c.report().task_acceleration);
    let scaled = js.transpose() * ms.try_inverse().unwrap() * a;
    assert!((&scaled - want * 3.0).norm() < 1e-9 * scaled.norm());
}

#[test]
fn bad_couplings_are_typed_errors() {
    let model = arm_model();
    let bad_latent = Coupling {
        latent: vec![1.0, 2.0, 3.0],
        ..Coupling::default()
    };
    assert!(matches!(
        Coupler::new(&model, &bad_latent),
        Err(PipelineError::Coupling(CouplingError::PoseLength {
            what: "latent acceleration coupling",
            expected: 2,
            found: 3
        }))
    ));
    let bad_damping = Coupling {
        damping: f64::NAN,
        ..Coupling::default()
    };
    assert!(matches!(
        Coupler::new(&model, &bad_damping),
        Err(PipelineError::Coupling(CouplingError::InvalidParameter {
            field: "damping",
            ..
        }))
    ));
    let bone = Coupling {
        point: Some(TaskPoint::Bone("lwrist".into())),
        ..Coupling::default()
    };
    let e = Coupler::new(&model, &bone).unwrap_err();
    assert!(e.to_string().contains("ASF skeleton"), "{e}");
}

#[test]
fn coupled_step_adds_the_closed_form_response_of_the_spring_damper() {
    // The difference of coupled and uncoupled runs obeys δ'' = c/τ² − αβ δ − α δ' from
    // rest (normalised time); with the default critically damped α = 25, β = 6.25:
    // δ(u) = c/(τ²αβ) (1 − e^{−αu/2}(1 + αu/2)).
    let demo = DMatrix::from_fn(20, 2, |k, j| (j as f64 + 1.0) * (k as f64 / 19.0).powi(2));
    let params = crate::dmp::DmpParams::default();
    let dmp = crate::dmp::Dmp::learn_uniform(&params, 1.0, &demo).unwrap();
    let m = crate::dmp::Modulation::default().with_tau(0.5);
    let (mut a, mut b) = (dmp.stepper(&m).unwrap(), dmp.stepper(&m).unwrap());
    let c = [0.8, -1.7];
    let dt = 1e-3;
    for _ in 0..1500 {
        a.step_coupled(dt, 1.0, &c).unwrap();
        b.step(dt).unwrap();
    }
    let (al, ab) = (params.alpha_v, params.alpha_v * params.beta_v);
    assert!(
        (ab - al * al / 4.0).abs() < 1e-12,
        "critically damped defaults"
    );
    let u = 0.5 * a.time();
    for (j, cj) in c.iter().enumerate() {
        let want = cj / (0.25 * ab) * (1.0 - (-al * u / 2.0).exp() * (1.0 + al * u / 2.0));
        let got = a.state().pos[j] - b.state().pos[j];
        assert!((got - want).abs() < 1e-9 * want.abs(), "{got} vs {want}");
    }
    // A wrong length or a non-finite coupling changes nothing.
    let before = a.state().clone();
    assert!(matches!(
        a.step_coupled(dt, 1.0, &[1.0]),
        Err(crate::dmp::DmpError::DimensionMismatch {
            what: "coupling",
            ..
        })
    ));
    assert!(matches!(
        a.step_coupled(dt, 1.0, &[f64::NAN, 0.0]),
        Err(crate::dmp::DmpError::NonFinite {
            what: "coupling",
            col: 0,
            ..
        })
    ));
    assert_eq!(a.state(), &before);
}

fn batch(samples: usize) -> BatchOptions {
    BatchOptions {
        samples,
        substeps: 10,
        span: 1.0,
        ..BatchOptions::default()
    }
}

#[test]
fn an_obstacle_beyond_the_influence_leaves_the_movement_unchanged() {
    let model = arm_model();
    let req = crate::pipeline::Request::interpolate(0, 2, 0.5);
    let free = generate_coupled(&model, &req, &Coupling::default(), &batch(41)).unwrap();
    // The flange path's bounding box, and an obstacle 0.31 m beyond it (influence 0.3).
    let path = &free.task_path;
    let top = (0..path.nrows())
        .map(|i| path[(i, 2)])
        .fold(f64::NEG_INFINITY, f64::max);
    let far = Coupling::obstacles(vec![
        Obstacle::sphere([path[(20, 0)], path[(20, 1)], top + 0.36], 0.05),
        Obstacle::point([path[(10, 0)], path[(10, 1)], top + 0.31]),
    ]);
    let coupled = generate_coupled(&model, &req, &far, &batch(41)).unwrap();
    assert!(coupled.min_clearance() > DEFAULT_INFLUENCE);
    let diff = (&coupled.generated.joints - &free.generated.joints)
        .abs()
        .max();
    assert!(diff <= 1e-12, "{diff}");
    // And the stepped movement in the DMP's own timing is the generated one.
    let own = BatchOptions {
        speed_limit: crate::pipeline::SpeedLimit::Off,
        acceleration_limit: crate::pipeline::retime::AccelerationLimit::Off,
        ..batch(41)
    };
    let stepped = generate_coupled(&model, &req, &Coupling::default(), &own).unwrap();
    let g = model.generate(&req, 41).unwrap();
    assert!((&stepped.generated.joints - &g.joints).abs().max() < 1e-6);
    // Within the influence of a potential (the steering term's reach is also bounded by its
    // speed horizon), the same obstacles change it.
    let near = Coupling {
        scene: Scene {
            influence: 1.0,
            avoidance: Avoidance::Potential { eta: DEFAULT_ETA },
            ..far.scene.clone()
        },
        ..far
    };
    let changed = generate_coupled(&model, &req, &near, &batch(41)).unwrap();
    assert!(
        (&changed.generated.joints - &free.generated.joints)
            .abs()
            .max()
            > 1e-6
    );
}

#[test]
fn an_obstacle_on_the_path_is_avoided() {
    // A 2 cm sphere centred on the uncoupled flange path at half the movement.
    let model = arm_model();
    let req = crate::pipeline::Request::interpolate(0, 2, 0.5);
    let free = generate_coupled(&model, &req, &Coupling::default(), &batch(41)).unwrap();
    let p = free.task_path.row(20);
    let coupling = Coupling::obstacles(vec![Obstacle::sphere([p[0], p[1], p[2]], 0.02)]);
    let uncoupled = (0..41)
        .map(|i| {
            let r = free.task_path.row(i);
            coupling.scene.clearance(&[r[0], r[1], r[2]])
        })
        .fold(f64::INFINITY, f64::min);
    assert!(uncoupled < -0.019);
    let coupled = generate_coupled(&model, &req, &coupling, &batch(41)).unwrap();
    assert!(coupled.min_clearance() > 0.0, "{}", coupled.min_clearance());

    // By default the slowing is planned: the commanded accelerations stay within the
    // demonstrated ones (to the differences' accuracy), the speeds too, and the path is the
    // unslowed movement's.
    use crate::pipeline::retime::AccelerationLimit;
    use crate::pipeline::stepper::{acceleration_ratio, demonstrated_accelerations};
    use crate::pipeline::{SpeedLimit, demonstrated_speeds};
    let acc = demonstrated_accelerations(&model);
    let speeds = demonstrated_speeds(&model);
    let span = BatchOptions {
        samples: 151,
        span: 1.5,
        ..batch(151)
    };
    let planned = generate_coupled(&model, &req, &coupling, &span).unwrap();
    let g = &planned.generated;
    let ratio = acceleration_ratio(&g.joints, g.frame_time, &acc);
    let unplanned = BatchOptions {
        acceleration_limit: AccelerationLimit::Off,
        speed_limit: SpeedLimit::Off,
        ..span
    };
    let own = generate_coupled(&model, &req, &coupling, &unplanned).unwrap();
    let own_ratio = acceleration_ratio(&own.generated.joints, g.frame_time, &acc);
    assert!(ratio <= 1.02, "{ratio} (own timing {own_ratio})");
    assert!(
        own_ratio > 1.5 && planned.min_speed_scale < 1.0,
        "{own_ratio}"
    );
    for i in 1..g.joints.nrows() {
        for (j, v) in speeds.iter().enumerate() {
            let s = (g.joints[(i, j)] - g.joints[(i - 1, j)]).abs() / g.frame_time;
            assert!(s <= v * 1.001, "joint {j} at {i}: {s} > {v}");
        }
    }
    let fine = generate_coupled(
        &model,
        &req,
        &coupling,
        &BatchOptions {
            substeps: 1,
            samples: 1501,
            ..unplanned
        },
    )
    .unwrap();
    let off_path = (0..planned.task_path.nrows())
        .map(|i| {
            (0..fine.task_path.nrows())
                .map(|k| (planned.task_path.row(i) - fine.task_path.row(k)).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    assert!(off_path < 1e-3, "{off_path}");
    assert!(planned.min_clearance() > 0.0);

    // The front ends' movement is the whole path of the request, slowed, over the longer
    // time it takes: it ends where the path at its own timing ends, and says so.
    let out = crate::pipeline::adapt::generate_avoiding(&model, &req, &coupling, 41).unwrap();
    let own_end = generate_coupled(
        &model,
        &req,
        &coupling,
        &BatchOptions {
            samples: 41,
            span: 1.0,
            ..unplanned
        },
    )
    .unwrap();
    let (a, b) = (&out.movement.task_path, &own_end.task_path);
    let end_gap = (a.row(a.nrows() - 1) - b.row(b.nrows() - 1)).norm();
    assert!(end_gap < 1e-9, "{end_gap}");
    let s = &out.summary;
    assert!(s.duration > 1.01 * s.requested_duration, "{s:?}");
    assert_eq!(out.movement.generated.duration, s.duration);
    assert!(out.problems().iter().any(|p| p.contains("instead of")));
}

#[test]
fn bad_stepper_couplings_are_typed_errors_and_leave_the_stepper_unchanged() {
    use crate::pipeline::{Request, StepError, Stepper, StepperOptions};
    let model = arm_model();
    let req = Request::interpolate(0, 2, 0.5);
    let with = |c: Coupling| StepperOptions {
        coupling: Some(c),
        ..StepperOptions::default()
    };
    let nan = Coupling::obstacles(vec![Obstacle::sphere([1.0, 0.0, 0.0], f64::NAN)]);
    assert!(matches!(
        Stepper::new(&model, &req, with(nan)),
        Err(PipelineError::Coupling(CouplingError::InvalidObstacle {
            field: "radius",
            index: 0,
            ..
        }))
    ));
    let st = Stepper::new(&model, &req, StepperOptions::default()).unwrap();
    let start = LwrFlange::default().point(&st.command().positions).unwrap();
    let around = Coupling::obstacles(vec![
        Obstacle::point([9.0, 9.0, 9.0]),
        Obstacle::sphere(start, 0.05),
    ]);
    assert!(matches!(
        Stepper::new(&model, &req, with(around)),
        Err(PipelineError::Coupling(CouplingError::StartInside {
            index: 1,
            ..
        }))
    ));
    let mut st = Stepper::new(&model, &req, StepperOptions::default()).unwrap();
    for _ in 0..10 {
        st.step(1e-3, None).unwrap();
    }
    let before = (st.command().clone(), st.dmp().state().clone());
    let e = st
        .set_obstacles(&[Obstacle::sphere([0.0; 3], -0.1)])
        .unwrap_err();
    assert!(e.to_string().contains("radius"), "{e}");
    let here = LwrFlange::default().point(&st.command().positions).unwrap();
    assert!(matches!(
        st.set_obstacles(&[Obstacle::sphere(here, 0.01)]),
        Err(PipelineError::Coupling(CouplingError::StartInside {
            index: 0,
            ..
        }))
    ));
    assert!(st.coupler().is_none() && st.options().coupling.is_none());
    assert_eq!((st.command().clone(), st.dmp().state().clone()), before);
    // A latent coupling so large that the state would overflow: refused when the stepper
    // is made under the acceleration limit (its plan simulates the movement), ...
    let huge = Coupling {
        latent: vec![f64::MAX, -f64::MAX],
        ..Coupling::default()
    };
    assert!(matches!(
        Stepper::new(&model, &req, with(huge.clone())),
        Err(PipelineError::NonFinite { .. })
    ));
    // ... and by the step that would overflow without it
    let online = StepperOptions {
        acceleration_limit: crate::pipeline::retime::AccelerationLimit::Off,
        ..with(huge)
    };
    let mut st = Stepper::new(&model, &req, online).unwrap();
    let start = (st.command().clone(), st.dmp().state().clone());
    assert_eq!(
        st.step(1e-3, None).unwrap_err(),
        StepError::NonFinite { what: "coupling" }
    );
    assert_eq!((st.command().clone(), st.dmp().state().clone()), start);
}
