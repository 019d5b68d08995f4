//! Task targets moved while a stepper runs ([`Stepper::set_task_goal`]): the LWR 4+ flange
//! position of the rest of the movement reaches the new value within 1 cm in a run at 1 ms
//! steps; a punch height asked early is met with the goal filter made faster; a punch height
//! the rest of the movement cannot reach, and values out of range, are errors that leave the
//! stepper unchanged.

use crate::common;
use latent_dmp::dmp::{DEFAULT_ALPHA_G, GoalSwitch};
use latent_dmp::latent::Method;
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::pipeline::adapt::RETARGET_FILTER_SPEEDUP;
use latent_dmp::pipeline::stepper::demonstrated_speeds;
use latent_dmp::pipeline::{
    Demonstrations, LatentDmpModel, LoadOptions, PipelineError, Request, Stepper, StepperOptions,
    TaskFunction, TaskValue,
};
use nalgebra::DMatrix;

/// Step `st` at 1 ms until `until` seconds of the movement's own time (behind the wall
/// clock where the stepper slows it), the poses commanded.
fn run_until(st: &mut Stepper, until: f64) -> DMatrix<f64> {
    let d = st.command().positions.len();
    let mut rows = Vec::new();
    while st.dmp().time() < until {
        rows.extend_from_slice(&st.step(1e-3, None).unwrap().positions);
    }
    DMatrix::from_row_slice(rows.len() / d, d, &rows)
}

#[test]
fn a_hand_height_the_rest_of_the_punch_cannot_reach_is_refused() {
    let model = common::punch_model(40, None);
    let heights: Vec<f64> = model
        .demos
        .iter()
        .map(|d| d.task_scalar().unwrap())
        .collect();
    // the high punch asked at 30 % for the very low one's height: its rest cannot peak that
    // low (the wrist is already higher), which is said, and nothing changes
    let mut high = Stepper::new(
        &model,
        &Request::interpolate(0, 2, 0.0),
        StepperOptions::default(),
    )
    .unwrap();
    let t = high.duration();
    run_until(&mut high, 0.3 * t);
    let goal = high.dmp().goal().to_vec();
    let e = high
        .set_task_goal(&TaskValue::from(heights[2]))
        .unwrap_err();
    assert!(matches!(e, PipelineError::TaskMissed { .. }), "{e}");
    assert_eq!(high.dmp().goal(), goal.as_slice());
    let st = &mut high;

    // out of range without extrapolation: refused, the stepper unchanged
    let now = (st.time(), st.dmp().goal().to_vec());
    let e = st.set_task_goal(&TaskValue::from(5.0)).unwrap_err();
    assert!(matches!(e, PipelineError::TaskOutOfRange { .. }), "{e}");
    assert_eq!((st.time(), st.dmp().goal().to_vec()), now);
    let e = st
        .set_task_goal(&TaskValue::from(vec![0.1, 0.2]))
        .unwrap_err();
    assert!(e.to_string().contains("task value components"), "{e}");

    // The high punch asked at 5 % for the very low one's height: its own goal filter
    // alone is too slow to lower the peak in time (a stepper whose own gain is a quarter of
    // the default, trying gains up to the default, refuses), so the default stepper meets
    // it with its filter made faster, within the demonstrated speeds.
    let start = |alpha_g: f64| {
        let options = StepperOptions {
            goal_switch: GoalSwitch::filtered(alpha_g),
            ..StepperOptions::default()
        };
        let mut st = Stepper::new(&model, &Request::interpolate(0, 2, 0.0), options).unwrap();
        let t = st.duration();
        let before = run_until(&mut st, 0.05 * t);
        (st, before)
    };
    let (mut slow, _) = start(DEFAULT_ALPHA_G / 4.0);
    let e = slow
        .set_task_goal(&TaskValue::from(heights[2]))
        .unwrap_err();
    assert!(matches!(e, PipelineError::TaskMissed { .. }), "{e}");
    assert_eq!(
        slow.dmp().goal_switch(),
        GoalSwitch::filtered(DEFAULT_ALPHA_G / 4.0)
    );
    let (mut st, before) = start(DEFAULT_ALPHA_G);
    let r = st.set_task_goal(&TaskValue::from(heights[2])).unwrap();
    let GoalSwitch::Filtered { alpha_g, .. } = r.goal_switch else {
        panic!("{:?}", r.goal_switch)
    };
    assert!(
        alpha_g > DEFAULT_ALPHA_G && alpha_g <= RETARGET_FILTER_SPEEDUP * DEFAULT_ALPHA_G,
        "{alpha_g}"
    );
    assert_eq!(st.dmp().goal_switch(), r.goal_switch);
    let t = st.duration();
    let limits = demonstrated_speeds(&model);
    let mut rows = Vec::new();
    for i in 0..before.nrows() {
        rows.extend(before.row(i).iter());
    }
    let d = model.data_dim();
    while st.time() < 1.5 * t {
        let c = st.step(1e-3, None).unwrap();
        for (v, l) in c.velocities.iter().zip(&limits) {
            // rounding on channels the demonstrations never move
            assert!(
                v.abs() <= l * (1.0 + 1e-6) + 1e-12,
                "{v} over the demonstrated {l}"
            );
        }
        rows.extend_from_slice(&c.positions);
    }
    let poses = DMatrix::from_row_slice(rows.len() / d, d, &rows);
    let f = model.measured_task_function().unwrap();
    let got = f.evaluate(&model.body, &poses).unwrap().as_slice()[0];
    assert!(
        (got - heights[2]).abs() <= 0.01,
        "peak {got} against the asked {}",
        heights[2]
    );
}

#[test]
fn a_new_flange_target_at_30_percent_is_reached_at_rest() {
    use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
    let finals = [
        [0.0, 0.5, 0.0, -0.8, 0.3, 0.4, 0.0],
        [0.3, 0.6, 0.1, -0.9, 0.2, 0.3, 0.0],
        [-0.2, 0.4, 0.2, -0.7, 0.4, 0.5, 0.0],
        [0.1, 0.8, -0.1, -1.1, 0.1, 0.2, 0.0],
    ];
    let demos: Vec<DMatrix<f64>> = finals
        .iter()
        .map(|q| {
            DMatrix::from_fn(25, 7, |i, j| {
                let u = i as f64 / 24.0;
                u * u * (3.0 - 2.0 * u) * q[j]
            })
        })
        .collect();
    let d = Demonstrations::from_arrays(demos, None, &LoadOptions::default(), None)
        .unwrap()
        .with_task_function(TaskFunction::LwrFinalFlange)
        .unwrap();
    let spec = FitSpec {
        method: Method::Pca,
        latent_dim: 4,
        ..FitSpec::default()
    };
    let model =
        LatentDmpModel::fit_demonstrations(d, &spec, &Default::default(), vec![], None).unwrap();
    let lwr = Lwr4::new();
    let flange = |q: &[f64]| {
        let p = lwr
            .flange(&JointVector::from_column_slice(q))
            .translation
            .vector;
        [p.x, p.y, p.z]
    };
    let mut st = Stepper::new(
        &model,
        &Request::interpolate(0, 1, 0.0),
        StepperOptions::default(),
    )
    .unwrap();
    let t = st.duration();
    run_until(&mut st, 0.3 * t);
    let mid: Vec<f64> = finals[2]
        .iter()
        .zip(&finals[3])
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    let target = flange(&mid);
    let r = st.set_task_goal(&TaskValue::from(target.to_vec())).unwrap();
    let rest = run_until(&mut st, 4.0 * t);
    let last: Vec<f64> = rest.row(rest.nrows() - 1).iter().copied().collect();
    let got = flange(&last);
    let miss = (0..3)
        .map(|k| (got[k] - target[k]).abs())
        .fold(0.0, f64::max);
    eprintln!("flange target {target:?}: reached {got:?} ({miss} m; {r:?})");
    assert!(miss <= 0.01, "flange {miss} m from the target");

    // The same target inside a sphere of the stepper's coupling: every goal that reaches it
    // settles in the obstacle, so it is refused, said, and the stepper left unchanged.
    use latent_dmp::pipeline::coupling::{Coupling, Obstacle, Scene, TaskPoint};
    let coupling = Coupling {
        point: Some(TaskPoint::LwrFlange),
        scene: Scene::with_obstacles(vec![Obstacle::sphere(target, 0.03)]),
        ..Coupling::default()
    };
    let mut st = Stepper::new(
        &model,
        &Request::interpolate(0, 1, 0.0),
        StepperOptions {
            coupling: Some(coupling),
            ..StepperOptions::default()
        },
    )
    .unwrap();
    run_until(&mut st, 0.3 * t);
    let before = (st.time(), st.dmp().goal().to_vec());
    let e = st
        .set_task_goal(&TaskValue::from(target.to_vec()))
        .unwrap_err();
    assert!(
        matches!(&e, PipelineError::TaskMissed { achieved, .. } if achieved.contains("inside an obstacle")),
        "{e}"
    );
    assert_eq!((st.time(), st.dmp().goal().to_vec()), before);
}
