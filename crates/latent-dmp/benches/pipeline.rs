//! Pipeline benchmarks on the three training punches of CMU 13_17 (3 × 33 poses, 59
//! channels): generating one new punch (DMP in latent space + GP mean mapping, allocation
//! free), the allocating `generate` API, one control-loop step of the whole model
//! (`Stepper::step`: latent DMP, GP mean and Jacobian; with phase stopping and joint limits;
//! full and sparse models; with three obstacles coupled through the wrist), a whole coupled
//! punch in batch with its slowing planned or online, fitting the SS-GPLVM model (500 iterations) and evaluating one new
//! jab.

use divan::Bencher;
use latent_dmp::Sequences;
use latent_dmp::data::{FrameWindow, load_punch_set};
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::pipeline::coupling::{
    BatchOptions, Coupling, Obstacle, TaskMap, TaskPoint, generate_coupled,
};
use latent_dmp::pipeline::retime::AccelerationLimit;
use latent_dmp::pipeline::{
    DemoSource, EvaluateOptions, Generator, JointLimits, LatentDmpModel, LoadOptions, ModelMeta,
    Request, SpeedLimit, Stepper, StepperOptions, evaluate, load_demonstrations,
};
use std::path::PathBuf;
use std::sync::OnceLock;

fn main() {
    divan::main();
}

fn data() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"))
}

fn source(windows: Vec<FrameWindow>) -> DemoSource {
    DemoSource::Amc {
        asf: Some(data().join("cmu/13.asf")),
        amc: data().join("cmu/13_17.amc"),
        segments: windows,
    }
}

fn training() -> &'static (Sequences, ModelMeta) {
    static T: OnceLock<(Sequences, ModelMeta)> = OnceLock::new();
    T.get_or_init(|| {
        let set = load_punch_set(data().join("punches.json")).unwrap();
        let src = source(set.training.iter().map(|p| p.window).collect());
        let opts = LoadOptions {
            frames: Some(33),
            ..LoadOptions::default()
        };
        ModelMeta::from_demonstrations(load_demonstrations(&src, &opts, None).unwrap(), vec![])
    })
}

fn model() -> &'static LatentDmpModel {
    static M: OnceLock<LatentDmpModel> = OnceLock::new();
    M.get_or_init(|| {
        let (seqs, meta) = training();
        LatentDmpModel::fit(seqs, &FitSpec::default(), meta.clone(), None).unwrap()
    })
}

#[divan::bench]
fn generate_one_punch(bencher: Bencher) {
    let m = model();
    let mut generator = Generator::new(m, 33).unwrap();
    let (z0, _, _) = m.resolve(&Request::interpolate(0, 2, 0.5)).unwrap();
    let (_, g, _) = m.resolve(&Request::interpolate(0, 2, 0.5)).unwrap();
    bencher.bench_local(|| {
        divan::black_box(generator.generate(&z0, &g).unwrap()[(16, 10)]);
    });
}

/// The sparse SS-GPLVM of the same punches, 30 inducing points.
fn sparse_model() -> &'static LatentDmpModel {
    static M: OnceLock<LatentDmpModel> = OnceLock::new();
    M.get_or_init(|| {
        let (seqs, meta) = training();
        let spec = FitSpec {
            inducing_points: Some(30),
            ..FitSpec::default()
        };
        LatentDmpModel::fit(seqs, &spec, meta.clone(), None).unwrap()
    })
}

#[divan::bench]
fn generate_one_punch_sparse(bencher: Bencher) {
    let m = sparse_model();
    let mut generator = Generator::new(m, 33).unwrap();
    let (z0, g, _) = m.resolve(&Request::interpolate(0, 2, 0.5)).unwrap();
    bencher.bench_local(|| {
        divan::black_box(generator.generate(&z0, &g).unwrap()[(16, 10)]);
    });
}

/// One 1 ms step; the stepper starts afresh every 500 steps (0.5 s, about one punch), and
/// the 100 samples of 50 steps run ten movements, so the steps sample the whole movement.
fn bench_steps(bencher: Bencher, m: &LatentDmpModel, options: StepperOptions, measured: bool) {
    let fresh = Stepper::new(m, &Request::interpolate(0, 2, 0.5), options).unwrap();
    let mut st = fresh.clone();
    let pose = fresh.command().positions.clone();
    let mut k = 0usize;
    bencher.bench_local(|| {
        k += 1;
        if k.is_multiple_of(500) {
            st.clone_from(&fresh);
        }
        let y = if measured { Some(&pose[..]) } else { None };
        divan::black_box(st.step(1e-3, y).unwrap().positions[10]);
    });
}

#[divan::bench(sample_count = 100, sample_size = 50)]
fn step_one_punch(bencher: Bencher) {
    bench_steps(bencher, model(), StepperOptions::default(), false);
}

#[divan::bench(sample_count = 100, sample_size = 50)]
fn step_one_punch_feedback_and_limits(bencher: Bencher) {
    let d = model().data_dim();
    let options = StepperOptions {
        phase_stop_gain: 100.0,
        limits: Some(
            JointLimits::unlimited(d)
                .with_positions(vec![-3.0; d], vec![3.0; d])
                .with_max_velocity(vec![20.0; d]),
        ),
        ..StepperOptions::default()
    };
    bench_steps(bencher, model(), options, true);
}

/// Three 5 cm spheres on the wrist path of the stepped punch (at 30, 50 and 70 % of it),
/// with the default steering term: the pull-back (wrist FK and Jacobian, decoder Jacobian,
/// damped least squares) runs whenever one is within the influence distance.
fn punch_obstacles(m: &LatentDmpModel) -> Coupling {
    let req = Request::interpolate(0, 2, 0.5);
    let mut st = Stepper::new(m, &req, StepperOptions::default()).unwrap();
    let wrist = TaskPoint::for_model(m).unwrap().task_map(m).unwrap();
    let n = (st.duration() / 1e-3).round() as usize;
    let mut obstacles = Vec::new();
    for k in 1..=n {
        st.step(1e-3, None).unwrap();
        if k == 3 * n / 10 || k == n / 2 || k == 7 * n / 10 {
            obstacles.push(Obstacle::sphere(
                wrist.point(&st.command().positions).unwrap(),
                0.05,
            ));
        }
    }
    Coupling::obstacles(obstacles)
}

#[divan::bench(sample_count = 100, sample_size = 50)]
fn step_one_punch_coupled_3_obstacles(bencher: Bencher) {
    let m = model();
    let options = StepperOptions {
        coupling: Some(punch_obstacles(m)),
        ..StepperOptions::default()
    };
    bench_steps(bencher, m, options, false);
}

/// As [`step_one_punch_coupled_3_obstacles`] without the limits, at the DMP's own timing
/// (the cost of following the plan is the difference).
#[divan::bench(sample_count = 100, sample_size = 50)]
fn step_one_punch_coupled_3_obstacles_own_timing(bencher: Bencher) {
    let m = model();
    let options = StepperOptions {
        coupling: Some(punch_obstacles(m)),
        speed_limit: SpeedLimit::Off,
        acceleration_limit: AccelerationLimit::Off,
        ..StepperOptions::default()
    };
    bench_steps(bencher, m, options, false);
}

/// As [`step_one_punch_coupled_3_obstacles`] under the online speed envelope alone.
#[divan::bench(sample_count = 100, sample_size = 50)]
fn step_one_punch_coupled_3_obstacles_online_envelope(bencher: Bencher) {
    let m = model();
    let options = StepperOptions {
        coupling: Some(punch_obstacles(m)),
        acceleration_limit: AccelerationLimit::Off,
        ..StepperOptions::default()
    };
    bench_steps(bencher, m, options, false);
}

/// One event of a stepper under the default limits: the three spheres set at a fifth of a
/// punch, ahead of the wrist, which plans the slowing of the rest of the movement.
#[divan::bench(sample_count = 20)]
fn set_obstacles_one_punch_planned(bencher: Bencher) {
    let m = model();
    let obstacles = punch_obstacles(m).scene.obstacles;
    let mut st = Stepper::new(
        m,
        &Request::interpolate(0, 2, 0.5),
        StepperOptions::default(),
    )
    .unwrap();
    while st.dmp().time() < 0.2 * st.duration() {
        st.step(1e-3, None).unwrap();
    }
    bencher.bench_local(|| {
        let mut s = st.clone();
        s.set_obstacles(&obstacles).unwrap();
        divan::black_box(s.acceleration_excess());
    });
}

/// A whole coupled punch in batch (`generate_coupled`, 33 samples, 10 steps each, the three
/// spheres above), its slowing planned under the demonstrated speeds and accelerations (the
/// default); against [`generate_coupled_punch_online_envelope`], the cost of the planning.
#[divan::bench(sample_count = 20)]
fn generate_coupled_punch_planned(bencher: Bencher) {
    bench_coupled(bencher, AccelerationLimit::default());
}

/// As [`generate_coupled_punch_planned`] under the stepper's online speed envelope alone.
#[divan::bench(sample_count = 20)]
fn generate_coupled_punch_online_envelope(bencher: Bencher) {
    bench_coupled(bencher, AccelerationLimit::Off);
}

fn bench_coupled(bencher: Bencher, acceleration_limit: AccelerationLimit) {
    let m = model();
    let c = punch_obstacles(m);
    let req = Request::interpolate(0, 2, 0.5);
    let opts = BatchOptions {
        samples: 33,
        acceleration_limit,
        ..BatchOptions::default()
    };
    bencher.bench(|| generate_coupled(m, &req, &c, &opts).unwrap());
}

#[divan::bench(sample_count = 100, sample_size = 50)]
fn step_one_punch_sparse(bencher: Bencher) {
    bench_steps(bencher, sparse_model(), StepperOptions::default(), false);
}

#[divan::bench]
fn generate_api_one_punch(bencher: Bencher) {
    let m = model();
    let req = Request::interpolate(0, 2, 0.5);
    bencher.bench_local(|| divan::black_box(m.generate(&req, 33).unwrap()));
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn fit_three_punches_ss_gplvm_500(bencher: Bencher) {
    let (seqs, meta) = training();
    let spec = FitSpec::default();
    bencher.bench_local(|| divan::black_box(LatentDmpModel::fit(seqs, &spec, meta.clone(), None)));
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn evaluate_one_new_jab(bencher: Bencher) {
    let m = model();
    let new = load_demonstrations(
        &source(vec![FrameWindow::new(3449, 3525).unwrap()]),
        &LoadOptions::default(),
        Some(m),
    )
    .unwrap();
    bencher.bench_local(|| {
        divan::black_box(evaluate(m, Some(&new), &EvaluateOptions::default()).unwrap())
    });
}

/// Policy improvement: 1000 rollouts of the punch model (latent DMP through the weight
/// responses, GP mean mapping, the punch-target cost with its forward kinematics), one
/// thread, one set of buffers.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn improve_1000_punch_rollouts(bencher: Bencher) {
    use latent_dmp::pipeline::improve::{
        Cost, LatentPolicy, PointTarget, RolloutBuffers, Selection,
    };
    let m = model();
    let (z0, g, d) = m.resolve(&Request::interpolate(0, 2, 0.5)).unwrap();
    let policy = LatentPolicy::new(m, z0, g, d, 33, Selection::default()).unwrap();
    let task = PointTarget::above_demonstrations(m, 0.05, "punch-target").unwrap();
    let theta0 = policy.initial();
    let std = policy.exploration(0.1).unwrap();
    let thetas: Vec<Vec<f64>> = (0..1000)
        .map(|k| {
            theta0
                .iter()
                .zip(&std)
                .enumerate()
                .map(|(i, (t, s))| t + s * (((k * 31 + i * 17) % 13) as f64 / 6.0 - 1.0))
                .collect()
        })
        .collect();
    let mut buf = RolloutBuffers::default();
    bencher.bench_local(|| {
        let mut total = 0.0;
        for t in &thetas {
            total += policy
                .evaluate(t, &task as &dyn Cost, &mut buf)
                .unwrap()
                .cost;
        }
        divan::black_box(total);
    });
}

/// The same 1000 rollouts without the cost (generation and decoding only).
#[divan::bench(sample_count = 10, sample_size = 1)]
fn improve_1000_punch_rollouts_without_cost(bencher: Bencher) {
    use latent_dmp::pipeline::improve::{LatentPolicy, RolloutBuffers, Selection};
    let m = model();
    let (z0, g, d) = m.resolve(&Request::interpolate(0, 2, 0.5)).unwrap();
    let policy = LatentPolicy::new(m, z0, g, d, 33, Selection::default()).unwrap();
    let theta0 = policy.initial();
    let std = policy.exploration(0.1).unwrap();
    let mut buf = RolloutBuffers::default();
    bencher.bench_local(|| {
        let mut t = theta0.clone();
        for k in 0..1000 {
            for (i, (x, s)) in t.iter_mut().zip(&std).enumerate() {
                *x = theta0[i] + s * (((k * 31 + i * 17) % 13) as f64 / 6.0 - 1.0);
            }
            policy.rollout_into(&t, &mut buf).unwrap();
        }
        divan::black_box(policy.rollout(&t, &buf).joints[(16, 3)]);
    });
}

/// One whole arm via-point improvement (dmpbbo's arm demo: 30 updates of 10 rollouts) of an
/// SS-GPLVM latent DMP of nine LWR demonstrations (30 samples each), on one thread.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn improve_arm_via_point_300_rollouts(bencher: Bencher) {
    use latent_dmp::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams};
    use latent_dmp::pipeline::improve::{Improve, NoObserver, ViaPoint, improve};
    let params = ArmDatasetParams::default();
    let data = ArmDataset::generate(&params).unwrap();
    let seqs = data
        .joint_sequences(&(0..36).step_by(4).collect::<Vec<_>>())
        .unwrap();
    let spec = FitSpec {
        method: latent_dmp::latent::Method::SsGplvm,
        latent_dim: 2,
        max_iterations: 300,
        ..FitSpec::default()
    };
    let m =
        LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 29.0), None).unwrap();
    let via = ViaPoint::new(nalgebra::Vector3::new(0.6, 0.05, 0.47), 0.5).unwrap();
    let req = Request::interpolate(4, 4, 0.0);
    #[cfg(feature = "parallel")]
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    bencher.bench_local(|| {
        let run = || {
            improve(
                &m,
                &req,
                &via,
                "via-point",
                &Improve::default(),
                &mut NoObserver,
            )
            .unwrap()
        };
        #[cfg(feature = "parallel")]
        let imp = pool.install(run);
        #[cfg(not(feature = "parallel"))]
        let imp = run();
        divan::black_box(imp.final_cost());
    });
}
