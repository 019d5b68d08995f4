//! The task-aligned sequence prior of the SS-GPLVM: its density against the dense
//! multivariate normal, its gradient against central differences (alone and inside the
//! GPLVM objective), determinism of a seeded fit, and the option through a model file.

use crate::common;
use common::{fd_error_over, random_kernel, random_problem};

use latent_dmp::Sequences;
use latent_dmp::gp::LN_2PI;
use latent_dmp::latent::Method;
use latent_dmp::latent::fit::{FitSpec, SequencePrior};
use latent_dmp::latent::gplvm::{
    GplvmObjective, GplvmParams, LatentPrior, SimpleSequencePrior, TaskAlignment, Template,
};
use latent_dmp::optim::Objective;
use latent_dmp::pipeline::{LatentDmpModel, ModelMeta};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_prior(rng: &mut ChaCha8Rng, t: usize, q: usize, n_seq: usize) -> SimpleSequencePrior {
    let template =
        Template::from_matrix(DMatrix::from_fn(t, q, |_, _| rng.random_range(-1.0..1.0))).unwrap();
    SimpleSequencePrior {
        template,
        sigma2: rng.random_range(0.01..0.3),
        task: Some(TaskAlignment {
            values: (0..n_seq).map(|_| rng.random_range(-0.2..0.4)).collect(),
            translation_variance: rng.random_range(0.005..0.5),
            slope_variance: rng.random_range(0.2..2.0),
        }),
    }
}

/// log N(e; 0, C ⊗ 11ᵀ + σ² I) with the covariance formed densely.
fn dense_log_prob(p: &SimpleSequencePrior, x: &DMatrix<f64>) -> f64 {
    let z = p.template.matrix();
    let t = z.nrows();
    let a = p.task.as_ref().unwrap();
    let s = a.values.len();
    let c = a.translation_covariance();
    let n = s * t;
    let k = DMatrix::from_fn(n, n, |i, j| {
        c[(i / t, j / t)] + if i == j { p.sigma2 } else { 0.0 }
    });
    let chol = k.cholesky().unwrap();
    let logdet = 2.0 * chol.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
    let mut ll = 0.0;
    for j in 0..x.ncols() {
        let e = DVector::from_fn(n, |i, _| x[(i, j)] - z[(i % t, j)]);
        ll += -0.5 * e.dot(&chol.solve(&e)) - 0.5 * logdet - 0.5 * n as f64 * LN_2PI;
    }
    ll
}

#[test]
fn density_is_the_dense_normal() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for (t, q, n_seq) in [(5, 2, 3), (7, 3, 4), (4, 1, 6)] {
        let p = random_prior(&mut rng, t, q, n_seq);
        let x = DMatrix::from_fn(n_seq * t, q, |_, _| rng.random_range(-2.0..2.0));
        let mut g = DMatrix::zeros(x.nrows(), q);
        let ll = p.log_prob_acc(&x, &mut g);
        let want = dense_log_prob(&p, &x);
        assert!(
            (ll - want).abs() < 1e-9 * want.abs().max(1.0),
            "{ll} vs {want}"
        );
    }
}

#[test]
fn prior_gradient_matches_central_differences() {
    for seed in 0..6 {
        let mut rng = ChaCha8Rng::seed_from_u64(100 + seed);
        let (t, q, n_seq) = (6, 2, 2 + seed as usize);
        let p = random_prior(&mut rng, t, q, n_seq);
        let x = DMatrix::from_fn(n_seq * t, q, |_, _| rng.random_range(-2.0..2.0));
        let mut g = DMatrix::zeros(x.nrows(), q);
        p.log_prob_acc(&x, &mut g);
        let h = 1e-6;
        let mut scratch = DMatrix::zeros(x.nrows(), q);
        for k in 0..x.len() {
            let mut xp = x.clone();
            xp[k] += h;
            let fp = p.log_prob_acc(&xp, &mut scratch);
            xp[k] -= 2.0 * h;
            let fm = p.log_prob_acc(&xp, &mut scratch);
            let fd = (fp - fm) / (2.0 * h);
            let err = (fd - g[k]).abs() / 1f64.max(fd.abs()).max(g[k].abs());
            assert!(err < 1e-6, "seed {seed}, coordinate {k}: {fd} vs {}", g[k]);
        }
    }
}

#[test]
fn gplvm_objective_gradient_with_the_task_prior() {
    for seed in 30..33 {
        let (seqs, x0) = random_problem(seed, 3, 6, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 1000);
        let params = GplvmParams {
            initial_kernel: random_kernel(&mut rng),
            prior: LatentPrior::SimpleSequence(random_prior(&mut rng, 6, 2, 3)),
            ..GplvmParams::default()
        };
        assert_eq!(params.method(), Method::SsGplvm);
        let mut obj = GplvmObjective::new(&params, &seqs, &x0).unwrap();
        let p = obj.initial_point();
        let mut g = vec![0.0; p.len()];
        assert!(obj.value_and_gradient(&p, &mut g).is_finite());
        let err = fd_error_over(&mut obj, &p, &g, 0..p.len(), 1e-6);
        assert!(err < 1e-6, "seed {seed}: FD error {err:e}");
    }
}

#[test]
fn wrong_task_value_count_is_rejected() {
    let (seqs, x0) = random_problem(1, 3, 6, 4);
    let prior =
        SimpleSequencePrior::new(Template::line(6, 2).unwrap()).task_aligned(vec![0.1, 0.2]);
    let params = GplvmParams {
        prior: LatentPrior::SimpleSequence(prior),
        max_iterations: 2,
        ..GplvmParams::default()
    };
    crate::common::assert_err_contains(
        params.fit(&seqs, &x0, None),
        "task values of the sequence prior (one per sequence) has shape 2x1, expected 3x1",
    );
    let spec = FitSpec {
        sequence_prior: SequencePrior::TaskAligned,
        max_iterations: 2,
        ..FitSpec::default()
    };
    crate::common::assert_err_contains(
        latent_dmp::latent::fit::fit(&spec, &seqs, None),
        "invalid task_values = None",
    );
}

fn punches() -> (Sequences, ModelMeta) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data");
    let sets = latent_dmp::experiments::ground_truth::load_sets(dir, 2, 33).unwrap();
    let d = latent_dmp::experiments::ground_truth::subset(&sets[0].demos, &[0, 2, 4, 6]).unwrap();
    ModelMeta::from_demonstrations(d, Vec::new())
}

#[test]
fn seeded_fit_is_deterministic_and_round_trips_through_a_model_file() {
    let (seqs, meta) = punches();
    let spec = FitSpec {
        sequence_prior: SequencePrior::TaskAligned,
        max_iterations: 15,
        seed: 4,
        ..FitSpec::default()
    };
    let a = LatentDmpModel::fit(&seqs, &spec, meta.clone(), None).unwrap();
    let b = LatentDmpModel::fit(&seqs, &spec, meta.clone(), None).unwrap();
    assert_eq!(a.latent, b.latent);
    assert_eq!(a.to_json().unwrap(), b.to_json().unwrap());
    // the task values reached the prior: the measured peak heights
    let got = a.provenance.spec.as_ref().unwrap();
    let measured: Vec<f64> = a.demos.iter().map(|r| r.task_scalar().unwrap()).collect();
    assert_eq!(got.task_values.as_deref(), Some(&measured[..]));
    assert_eq!(got.sequence_prior, SequencePrior::TaskAligned);
    let prior = match &a.latent.as_gplvm().unwrap().params().prior {
        LatentPrior::SimpleSequence(p) => p.clone(),
        other => panic!("{other:?}"),
    };
    assert_eq!(prior.task.as_ref().unwrap().values, measured);
    // through a model file
    let json = a.to_json().unwrap();
    let back = LatentDmpModel::from_json(&json, "model.json").unwrap();
    assert_eq!(back.to_json().unwrap(), json);
    assert_eq!(back.provenance.spec, a.provenance.spec);
    // a different prior gives different numbers
    let paper = LatentDmpModel::fit(
        &seqs,
        &FitSpec {
            sequence_prior: SequencePrior::Translation,
            ..spec.clone()
        },
        meta,
        None,
    )
    .unwrap();
    assert_ne!(paper.latent, a.latent);
}

#[test]
fn model_files_without_the_new_fields_still_load() {
    let (seqs, meta) = punches();
    let spec = FitSpec {
        max_iterations: 5,
        ..FitSpec::default()
    };
    let m = LatentDmpModel::fit(&seqs, &spec, meta, None).unwrap();
    let json = m.to_json().unwrap();
    // the paper's prior writes no task field
    assert!(!json.contains("\"task\":{\"values\""));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let s = v["provenance"]["spec"].as_object_mut().unwrap();
    for key in ["sequence_prior", "translation_variance", "task_values"] {
        assert!(s.remove(key).is_some(), "{key}");
    }
    let old = serde_json::to_string(&v).unwrap();
    let back = LatentDmpModel::from_json(&old, "old.json").unwrap();
    assert_eq!(back.provenance.spec, m.provenance.spec);
}
