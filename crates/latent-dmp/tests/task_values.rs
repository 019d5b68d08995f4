//! Vector task parameters: the task map interpolates every demonstration, reproduces affine
//! maps, refuses values of another dimension and knots that do not determine it, and model
//! files keep numbers for one-dimensional tasks and lists for vectors.

use latent_dmp::Sequences;
use latent_dmp::latent::{Method, fit::FitSpec};
use latent_dmp::pipeline::{
    LatentDmpModel, ModelMeta, PipelineError, Request, TaskKnot, TaskRegression, TaskValue,
};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_knots(rng: &mut ChaCha8Rng, k: usize, m: usize, q: usize) -> Vec<TaskKnot> {
    (0..k)
        .map(|_| TaskKnot {
            value: (0..m)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect::<Vec<_>>()
                .into(),
            z0: (0..q).map(|_| rng.random_range(-2.0..2.0)).collect(),
            g: (0..q).map(|_| rng.random_range(-2.0..2.0)).collect(),
            duration: rng.random_range(0.5..2.0),
        })
        .collect()
}

#[test]
fn vector_map_interpolates_every_knot_on_random_data() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for trial in 0..20 {
        let m = 2 + trial % 3;
        let k = m + 1 + trial % 5;
        let knots = random_knots(&mut rng, k, m, 3);
        let reg = TaskRegression::new("v", knots.clone()).unwrap();
        assert_eq!(reg.dim(), m);
        for kn in &knots {
            let p = reg.predict(kn.value.as_slice(), false).unwrap();
            let scale = 1.0
                + kn.z0
                    .iter()
                    .chain(&kn.g)
                    .fold(0.0f64, |a, b| a.max(b.abs()));
            for (a, b) in p.z0.iter().chain(&p.g).zip(kn.z0.iter().chain(&kn.g)) {
                assert!((a - b).abs() < 1e-9 * scale, "trial {trial}: {a} vs {b}");
            }
            assert!((p.duration - kn.duration).abs() < 1e-9);
            assert!(!p.extrapolated);
        }
    }
}

#[test]
fn vector_map_reproduces_affine_maps_everywhere() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (m, k) = (3, 9);
    let a: Vec<f64> = (0..m).map(|_| rng.random_range(-1.0..1.0)).collect();
    let f = |h: &[f64]| 0.3 + h.iter().zip(&a).map(|(x, y)| x * y).sum::<f64>();
    let knots: Vec<TaskKnot> = random_knots(&mut rng, k, m, 1)
        .into_iter()
        .map(|mut kn| {
            let v = f(kn.value.as_slice());
            kn.z0 = vec![v];
            kn.g = vec![2.0 * v];
            kn.duration = 1.0 + 0.1 * v;
            kn
        })
        .collect();
    let reg = TaskRegression::new("v", knots).unwrap();
    for _ in 0..50 {
        let h: Vec<f64> = (0..m).map(|_| rng.random_range(-1.5..1.5)).collect();
        let p = reg.predict(&h, true).unwrap();
        assert!((p.z0[0] - f(&h)).abs() < 1e-9);
        assert!((p.g[0] - 2.0 * f(&h)).abs() < 1e-9);
        assert!((p.duration - (1.0 + 0.1 * f(&h))).abs() < 1e-9);
    }
}

#[test]
fn vector_map_checks_dimension_range_and_degenerate_knots() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let reg = TaskRegression::new("v", random_knots(&mut rng, 5, 2, 2)).unwrap();
    assert!(matches!(
        reg.predict(&[0.0], false),
        Err(PipelineError::Shape {
            expected: 2,
            found: 1,
            ..
        })
    ));
    crate::common::assert_err_contains(
        reg.predict(&[0.0, f64::NAN], true),
        "invalid task value = NaN",
    );
    assert!(matches!(
        reg.predict(&[5.0, 0.0], false),
        Err(PipelineError::TaskOutOfRange { value: 5.0, .. })
    ));
    assert!(reg.predict(&[5.0, 0.0], true).unwrap().extrapolated);
    // collinear knots in the plane, too few knots, mixed dimensions
    let line: Vec<TaskKnot> = (0..4)
        .map(|i| TaskKnot {
            value: vec![i as f64, 2.0 * i as f64].into(),
            z0: vec![1.0],
            g: vec![0.0],
            duration: 1.0,
        })
        .collect();
    assert!(TaskRegression::new("v", line.clone()).is_none());
    assert!(TaskRegression::new("v", line[..2].to_vec()).is_none());
    let mut mixed = random_knots(&mut rng, 4, 2, 1);
    mixed[2].value = TaskValue::from(0.5);
    assert!(TaskRegression::new("v", mixed).is_none());
}

fn model() -> LatentDmpModel {
    let demos: Vec<DMatrix<f64>> = (0..4)
        .map(|s| {
            DMatrix::from_fn(12, 3, |i, j| {
                let t = i as f64 / 11.0;
                (s as f64 * 0.3 + 1.0) * t.powi(j as i32 + 1) + 0.1 * s as f64
            })
        })
        .collect();
    let seqs = Sequences::new(&demos).unwrap();
    let spec = FitSpec {
        method: Method::Pca,
        ..FitSpec::default()
    };
    LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap()
}

#[test]
fn model_files_keep_numbers_for_scalars_and_lists_for_vectors() {
    let mut m = model();
    m.set_task_values(&[0.1, 0.2, 0.3, 0.4]).unwrap();
    let v: serde_json::Value = serde_json::from_str(&m.to_json().unwrap()).unwrap();
    assert_eq!(v["demos"][1]["task_value"], serde_json::json!(0.2));
    assert_eq!(v["task"]["knots"][1]["value"], serde_json::json!(0.2));

    let vectors = vec![
        vec![0.0, 0.0],
        vec![1.0, 0.0],
        vec![0.0, 1.0],
        vec![1.0, 1.0],
    ];
    m.set_task_values(&vectors).unwrap();
    let json = m.to_json().unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["demos"][3]["task_value"], serde_json::json!([1.0, 1.0]));
    let back = LatentDmpModel::from_json(&json, "m.json").unwrap();
    for h in [[0.25, 0.5], [1.0, 1.0], [0.9, 0.1]] {
        let a = m.generate(&Request::task(h.to_vec()), 12).unwrap();
        let b = back.generate(&Request::task(h.to_vec()), 12).unwrap();
        assert_eq!(a.joints, b.joints);
    }
    // at a demonstration's value, the demonstration's start and goal
    let (z0, g, _) = back.resolve(&Request::task(vec![0.0, 1.0])).unwrap();
    for (a, b) in z0
        .iter()
        .zip(&back.demos[2].z0)
        .chain(g.iter().zip(&back.demos[2].g))
    {
        assert!((a - b).abs() < 1e-12);
    }
    crate::common::assert_err_contains(
        back.generate(&Request::task(0.5), 12),
        "task value components: expected 2, found 1",
    );

    // bad values change nothing
    let before = m.clone().to_json().unwrap();
    crate::common::assert_err_contains(
        m.set_task_values(&[
            vec![0.0, 0.0],
            vec![1.0, 1.0],
            vec![2.0, 2.0],
            vec![3.0, 3.0],
        ]),
        "not all in one affine hyperplane",
    );
    crate::common::assert_err_contains(
        m.set_task_values(&[vec![0.0, 0.0], vec![1.0], vec![2.0, 2.0], vec![3.0, 3.0]]),
        "task value components (the first demonstration's)",
    );
    crate::common::assert_err_contains(
        m.set_task_values(&[0.0, f64::NAN, 1.0, 2.0]),
        "invalid task value = NaN",
    );
    crate::common::assert_err_contains(
        m.set_task_values(&[0.0, 1.0]),
        "task values (one per demonstration): expected 4, found 2",
    );
    assert_eq!(m.to_json().unwrap(), before);
}
