//! Calibrated requests for a task function of any dimension: a model fitted with
//! `lwr-final-flange` (the KUKA LWR 4+ flange position at the last pose) generates, for random
//! targets inside the demonstrated final poses' convex hull, movements whose measured flange
//! position is the target; the plain interpolation of the task map does not. The stepper
//! starts from the same calibrated start and goal.

use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
use latent_dmp::latent::{Method, fit::FitSpec};
use latent_dmp::pipeline::{
    Demonstrations, LatentDmpModel, LoadOptions, Request, Stepper, StepperOptions, TaskFunction,
    TaskMode,
};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const FINALS: [[f64; 7]; 4] = [
    [0.0, 0.5, 0.0, -0.8, 0.3, 0.4, 0.0],
    [0.3, 0.6, 0.1, -0.9, 0.2, 0.3, 0.0],
    [-0.2, 0.4, 0.2, -0.7, 0.4, 0.5, 0.0],
    [0.1, 0.8, -0.1, -1.1, 0.1, 0.2, 0.0],
];

fn flange(q: &[f64]) -> [f64; 3] {
    let p = Lwr4::new()
        .flange(&JointVector::from_column_slice(q))
        .translation
        .vector;
    [p.x, p.y, p.z]
}

fn reach(q: &[f64; 7]) -> DMatrix<f64> {
    DMatrix::from_fn(25, 7, |i, j| {
        let u = i as f64 / 24.0;
        u * u * (3.0 - 2.0 * u) * q[j]
    })
}

fn model() -> LatentDmpModel {
    let arrays = FINALS.iter().map(reach).collect();
    let d = Demonstrations::from_arrays(arrays, None, &LoadOptions::default(), None)
        .unwrap()
        .with_task_function(TaskFunction::LwrFinalFlange)
        .unwrap();
    let spec = FitSpec {
        method: Method::Pca,
        latent_dim: 7,
        ..FitSpec::default()
    };
    LatentDmpModel::fit_demonstrations(d, &spec, &Default::default(), vec![], None).unwrap()
}

fn miss(model: &LatentDmpModel, target: &[f64; 3]) -> f64 {
    let y = model
        .generate(&Request::task(target.to_vec()).extrapolating(), 25)
        .unwrap()
        .joints;
    let last: Vec<f64> = y.row(y.nrows() - 1).iter().copied().collect();
    let got = flange(&last);
    (0..3)
        .map(|k| (got[k] - target[k]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn calibrated_flange_requests_reach_random_targets() {
    let calibrated = model();
    let task = calibrated.task.as_ref().unwrap();
    assert_eq!(task.function, Some(TaskFunction::LwrFinalFlange));
    assert_eq!(task.mode, TaskMode::Calibrated);
    let mut interpolated = calibrated.clone();
    interpolated.task.as_mut().unwrap().mode = TaskMode::Interpolated;

    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut worst_calibrated, mut worst_interpolated) = (0.0_f64, 0.0_f64);
    for _ in 0..20 {
        let w: Vec<f64> = (0..4).map(|_| rng.random::<f64>() + 0.05).collect();
        let total: f64 = w.iter().sum();
        let q: Vec<f64> = (0..7)
            .map(|j| (0..4).map(|k| w[k] / total * FINALS[k][j]).sum())
            .collect();
        let target = flange(&q);
        worst_calibrated = worst_calibrated.max(miss(&calibrated, &target));
        worst_interpolated = worst_interpolated.max(miss(&interpolated, &target));
    }
    assert!(
        worst_calibrated < 1e-6,
        "calibrated requests miss by up to {worst_calibrated} m"
    );
    // the interpolated map is off by millimetres (the flange is not affine in the joints)
    assert!(
        worst_interpolated > 100.0 * worst_calibrated,
        "interpolated {worst_interpolated} m, calibrated {worst_calibrated} m"
    );
    eprintln!(
        "worst miss: calibrated {worst_calibrated:.2e} m, interpolated {worst_interpolated:.2e} m"
    );
}

#[test]
fn the_stepper_starts_from_the_calibrated_request() {
    let model = model();
    let target = flange(
        &FINALS[0]
            .iter()
            .zip(&FINALS[3])
            .map(|(a, b)| 0.5 * (a + b))
            .collect::<Vec<_>>(),
    );
    let req = Request::task(target.to_vec());
    let (z0, g, duration) = model.resolve(&req).unwrap();
    assert_ne!(
        (z0.clone(), g.clone()),
        {
            let p = model
                .task
                .as_ref()
                .unwrap()
                .predict(&target, false)
                .unwrap();
            (p.z0, p.g)
        },
        "calibration changed nothing"
    );
    let generated = model.generate(&req, 25).unwrap();
    assert_eq!((generated.z0, generated.g), (z0, g));
    let mut st = Stepper::new(&model, &req, StepperOptions::default()).unwrap();
    let dt = duration / 2400.0;
    for _ in 0..2400 {
        st.step(dt, None).unwrap();
    }
    let last = generated.joints.row(24);
    let e = st
        .command()
        .positions
        .iter()
        .zip(last.iter())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        e < 1e-3,
        "stepper end {e} rad from the generated movement's"
    );
}
