//! A control-loop step of the whole model (latent DMP, GP mean and Jacobian, phase stopping,
//! joint limits) allocates nothing: a counting global allocator around `Stepper::step` for a
//! 57-dimensional SS-GPLVM model, full and sparse, Table I and Hoffmann, with the goal
//! filter running, and around a coupled step (three obstacles on the flange path of a 7-joint
//! model and a latent acceleration; three obstacles on the wrist path of the 59-channel
//! skeleton punch model, as in the `step_one_punch_coupled_3_obstacles` benchmark).

use latent_dmp::Sequences;
use latent_dmp::dmp::Formulation;
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::pipeline::{
    Goal, JointLimits, LatentDmpModel, ModelMeta, Request, StepError, Stepper, StepperOptions,
};
use nalgebra::DMatrix;
use std::sync::atomic::Ordering;

mod common;
use common::{ALLOCS, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// The counter is global over the threads, so the checks run one after the other in one
/// test (the harness allocates while reporting a finished test).
#[test]
fn steps_do_not_allocate() {
    a_step_does_not_allocate();
    a_coupled_step_does_not_allocate();
    a_coupled_punch_step_does_not_allocate();
}

fn a_step_does_not_allocate() {
    let (t, d) = (33, 57);
    let demos: Vec<DMatrix<f64>> = (0..3)
        .map(|s| {
            let a = 1.0 + 0.25 * s as f64;
            DMatrix::from_fn(t, d, |i, j| {
                let u = i as f64 / (t - 1) as f64;
                a * (std::f64::consts::PI * u + 0.1 * j as f64).sin() + 0.05 * (j as f64 * u)
            })
        })
        .collect();
    let seqs = Sequences::new(&demos).unwrap();
    for (inducing_points, formulation) in [
        (None, Formulation::TableI),
        (Some(20), Formulation::TableI),
        (None, Formulation::Hoffmann),
    ] {
        let spec = FitSpec {
            max_iterations: 20,
            inducing_points,
            ..FitSpec::default()
        };
        let mut meta = ModelMeta::for_trajectories(&seqs, 60.0);
        meta.dmp.formulation = formulation;
        let model = LatentDmpModel::fit(&seqs, &spec, meta, None).unwrap();
        let limits = JointLimits::unlimited(d)
            .with_positions(vec![-1.0; d], vec![1.0; d])
            .with_max_velocity(vec![5.0; d]);
        let options = StepperOptions {
            phase_stop_gain: 50.0,
            limits: Some(limits),
            ..StepperOptions::default()
        };
        let mut st = Stepper::new(&model, &Request::interpolate(0, 2, 0.5), options).unwrap();
        let measured = vec![0.1; d];
        st.step(1e-3, Some(&measured)).unwrap();
        // A goal switch (the default: filtered), so that the counted steps run the filter.
        let g: Vec<f64> = model.demos[0].g.clone();
        st.set_goal(&Goal::Latent(g)).unwrap();
        assert_ne!(st.dmp().filtered_goal(), st.dmp().goal());

        let before = ALLOCS.load(Ordering::SeqCst);
        for k in 0..500usize {
            let dt = if k.is_multiple_of(2) { 1e-3 } else { 0.7e-3 };
            let m = if k.is_multiple_of(3) {
                None
            } else {
                Some(&measured[..])
            };
            st.step(dt, m).unwrap();
        }
        // Refused input allocates nothing either.
        assert!(matches!(
            st.step(-1.0, None),
            Err(StepError::InvalidDt { .. })
        ));
        assert!(matches!(
            st.step(1e-3, Some(&measured[..3])),
            Err(StepError::MeasuredLength { found: 3, .. })
        ));
        let after = ALLOCS.load(Ordering::SeqCst);
        assert_eq!(after - before, 0, "allocations while stepping");
        // The filter was running throughout.
        assert_ne!(st.dmp().filtered_goal(), st.dmp().goal());
        // Positive control: the counter sees an allocation, so the zero above is measured.
        let probe = std::hint::black_box(vec![0u8; 64]);
        assert!(
            ALLOCS.load(Ordering::SeqCst) > after,
            "the counting allocator is not installed"
        );
        drop(probe);
        assert!(st.command().positions.iter().all(|v| v.is_finite()));
        assert!(st.command().clamped > 0 || st.command().phase_rate < 1.0);
    }
}

fn a_coupled_step_does_not_allocate() {
    use latent_dmp::pipeline::coupling::{Coupling, Obstacle, TaskPoint};
    // 7 joints near the LWR's working posture; three obstacles on the flange path, so the
    // pull-back runs in most steps.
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
        max_iterations: 20,
        ..FitSpec::default()
    };
    let model =
        LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
    let req = Request::interpolate(0, 2, 0.5);
    let probe = Stepper::new(&model, &req, StepperOptions::default()).unwrap();
    let mut st = probe.clone();
    let robot = latent_dmp::kinematics::lwr::Lwr4::default();
    let mut obstacles = Vec::new();
    for k in 0..1400usize {
        st.step(1e-3, None).unwrap();
        if k == 400 || k == 700 || k == 1000 {
            let q = latent_dmp::kinematics::lwr::JointVector::from_column_slice(
                &st.command().positions,
            );
            let p = robot.arm_points(&q).flange;
            obstacles.push(Obstacle::sphere([p.x, p.y, p.z], 0.02));
        }
    }
    let options = StepperOptions {
        coupling: Some(Coupling {
            point: Some(TaskPoint::LwrFlange),
            latent: vec![0.01, -0.02],
            ..Coupling::obstacles(obstacles)
        }),
        ..StepperOptions::default()
    };
    let mut st = Stepper::new(&model, &req, options).unwrap();
    st.step(1e-3, None).unwrap();
    let before = ALLOCS.load(Ordering::SeqCst);
    let mut active = 0;
    for _ in 0..1400 {
        st.step(1e-3, None).unwrap();
        active += usize::from(st.coupling_report().unwrap().task_acceleration != [0.0; 3]);
    }
    assert!(matches!(
        st.step(f64::NAN, None),
        Err(StepError::InvalidDt { .. })
    ));
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(
        after - before,
        0,
        "allocations while stepping with coupling"
    );
    let probe = std::hint::black_box(vec![0u8; 64]);
    assert!(ALLOCS.load(Ordering::SeqCst) > after);
    drop(probe);
    assert!(active > 100, "the obstacles acted in {active} steps");
}

fn a_coupled_punch_step_does_not_allocate() {
    use latent_dmp::data::load_punch_set;
    use latent_dmp::pipeline::coupling::{Coupling, Obstacle, TaskMap, TaskPoint};
    use latent_dmp::pipeline::{DemoSource, LoadOptions, load_demonstrations};
    // The three training punches of CMU 13_17 (33 frames, 59 channels, ASF skeleton), a
    // short fit; the wrist is the task point.
    let data = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"));
    let set = load_punch_set(data.join("punches.json")).unwrap();
    let src = DemoSource::Amc {
        asf: Some(data.join("cmu/13.asf")),
        amc: data.join("cmu/13_17.amc"),
        segments: set.training.iter().map(|p| p.window).collect(),
    };
    let opts = LoadOptions {
        frames: Some(33),
        ..LoadOptions::default()
    };
    let (seqs, meta) =
        ModelMeta::from_demonstrations(load_demonstrations(&src, &opts, None).unwrap(), vec![]);
    let spec = FitSpec {
        max_iterations: 30,
        ..FitSpec::default()
    };
    let model = LatentDmpModel::fit(&seqs, &spec, meta, None).unwrap();
    assert_eq!(model.data_dim(), 59);
    // 5 cm spheres on the wrist path at 30, 50 and 70 % of the movement.
    let req = Request::interpolate(0, 2, 0.5);
    let mut st = Stepper::new(&model, &req, StepperOptions::default()).unwrap();
    let wrist = TaskPoint::for_model(&model)
        .unwrap()
        .task_map(&model)
        .unwrap();
    let n = (st.duration() / 1e-3).round() as usize;
    let mut obstacles = Vec::new();
    let mut free_path = vec![[0.0; 3]; n + 1];
    for (k, p) in free_path.iter_mut().enumerate().skip(1) {
        st.step(1e-3, None).unwrap();
        *p = wrist.point(&st.command().positions).unwrap();
        if k == 3 * n / 10 || k == n / 2 || k == 7 * n / 10 {
            obstacles.push(Obstacle::sphere(
                wrist.point(&st.command().positions).unwrap(),
                0.05,
            ));
        }
    }
    let options = StepperOptions {
        coupling: Some(Coupling::obstacles(obstacles)),
        ..StepperOptions::default()
    };
    let mut st = Stepper::new(&model, &req, options).unwrap();
    st.step(1e-3, None).unwrap();
    let before = ALLOCS.load(Ordering::SeqCst);
    let (mut active, mut moved) = (0, 0.0f64);
    for free in &free_path[2..] {
        st.step(1e-3, None).unwrap();
        active += usize::from(st.coupling_report().unwrap().task_acceleration != [0.0; 3]);
        let p = wrist.point(&st.command().positions).unwrap();
        moved = moved.max((0..3).map(|r| (p[r] - free[r]).powi(2)).sum::<f64>().sqrt());
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(
        after - before,
        0,
        "allocations while stepping the coupled punch"
    );
    let probe = std::hint::black_box(vec![0u8; 64]);
    assert!(ALLOCS.load(Ordering::SeqCst) > after);
    drop(probe);
    // The coupling acted in most steps and moved the wrist off the uncoupled path.
    assert!(
        active > n / 4,
        "the obstacles acted in {active} of {n} steps"
    );
    assert!(
        moved > 1e-3,
        "the coupled wrist came {moved} m off the uncoupled path"
    );
}
