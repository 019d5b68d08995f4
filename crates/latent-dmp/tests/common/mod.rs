//! Helpers shared by the integration tests (and included by the benchmarks): the anchor data
//! and its PPCA start, golden and reference values, random GPLVM problems and central finite
//! differences.
#![allow(dead_code)]

use latent_dmp::Sequences;
use latent_dmp::gp::KernelParams;
use latent_dmp::linalg::sym_eigen;
use latent_dmp::optim::Objective;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub const S: usize = 3;
pub const T: usize = 33;

pub fn data_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/anchors")
}

/// A headerless CSV file of numbers as a matrix (one row a line; blank lines and trailing
/// commas ignored).
pub fn read_csv(path: &std::path::Path) -> DMatrix<f64> {
    let text = std::fs::read_to_string(path).expect("csv file");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .filter(|s| !s.trim().is_empty())
                .map(|s| s.trim().parse().expect("number"))
                .collect()
        })
        .collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// The 99 × 57 anchor data (3 sequences × 33 frames).
pub fn anchor_data() -> DMatrix<f64> {
    read_csv(&data_dir().join("gplvm_anchor_data.csv"))
}

pub fn anchor_sequences() -> Sequences {
    Sequences::from_stacked(anchor_data(), vec![T; S]).expect("sequences")
}

pub fn golden() -> serde_json::Value {
    let s = std::fs::read_to_string(data_dir().join("gplvm_anchor_golden.json")).expect("golden");
    serde_json::from_str(&s).expect("json")
}

/// GPmat ppcaEmbed (N ≥ d branch): eigenvectors of cov(Y) (N − 1 normalisation),
/// X = Y_c U_q diag(λ_q^{-1/2}); signs fixed so that the first row is positive.
pub fn ppca(y: &DMatrix<f64>, q: usize) -> DMatrix<f64> {
    let (n, d) = y.shape();
    let mut yc = y.clone();
    for j in 0..d {
        let m = y.column(j).sum() / n as f64;
        yc.column_mut(j).add_scalar_mut(-m);
    }
    let c = (yc.transpose() * &yc) / (n as f64 - 1.0);
    let (vals, vecs) = sym_eigen(&c).expect("eigen");
    let mut x = DMatrix::zeros(n, q);
    for k in 0..q {
        let idx = d - 1 - k;
        let u = vecs.column(idx);
        let scale = 1.0 / vals[idx].max(0.0).sqrt();
        let col = &yc * u * scale;
        x.set_column(k, &col);
    }
    for k in 0..q {
        if x[(0, k)] < 0.0 {
            x.column_mut(k).neg_mut();
        }
    }
    x
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Reference values of the comparison models (`tests/data/models/models_reference.json`).
pub fn models_reference() -> serde_json::Value {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/models/models_reference.json");
    serde_json::from_str(&std::fs::read_to_string(path).expect("reference")).expect("json")
}

/// A JSON array of numbers.
pub fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// `n_seq` sequences of `t` frames of `d`-dimensional smooth data from random 2-D latent
/// points, and a perturbed copy of those points as the start.
pub fn random_problem(seed: u64, n_seq: usize, t: usize, d: usize) -> (Sequences, DMatrix<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = n_seq * t;
    let x: DMatrix<f64> = DMatrix::from_fn(n, 2, |_, _| rng.random_range(-1.5..1.5));
    let w = DMatrix::from_fn(2, d, |_, _| rng.random_range(-1.0..1.0));
    let noise = DMatrix::from_fn(n, d, |_, _| rng.random_range(-0.1..0.1));
    let y = (&x * &w).map(|v: f64| v.sin()) + noise;
    let x0 = x + DMatrix::from_fn(n, 2, |_, _| rng.random_range(-0.2..0.2));
    (Sequences::from_stacked(y, vec![t; n_seq]).unwrap(), x0)
}

/// Kernel parameters drawn from moderate ranges.
pub fn random_kernel(rng: &mut ChaCha8Rng) -> KernelParams {
    KernelParams {
        inverse_width: rng.random_range(0.3..2.0),
        rbf_variance: rng.random_range(0.3..2.0),
        bias_variance: rng.random_range(0.05..0.5),
        white_variance: rng.random_range(0.01..0.2),
    }
}

/// Worst relative error of the gradient `g` at `p` against central differences with step
/// `h`, over the coordinates in `range`: $|g_{fd} - g| / \max(1, |g|, |g_{fd}|)$.
pub fn fd_error_over(
    obj: &mut dyn Objective,
    p: &[f64],
    g: &[f64],
    range: std::ops::Range<usize>,
    h: f64,
) -> f64 {
    let mut scratch = vec![0.0; p.len()];
    let mut worst = 0.0f64;
    for i in range {
        let mut pp = p.to_vec();
        pp[i] += h;
        let fp = obj.value_and_gradient(&pp, &mut scratch);
        pp[i] -= 2.0 * h;
        let fm = obj.value_and_gradient(&pp, &mut scratch);
        let fd = (fp - fm) / (2.0 * h);
        let err = (fd - g[i]).abs() / 1f64.max(fd.abs()).max(g[i].abs());
        worst = worst.max(err);
    }
    worst
}

/// Allocations and reallocations made through [`CountingAllocator`].
pub static ALLOCS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// The system allocator, counting allocations and reallocations in [`ALLOCS`]; a test crate
/// installs it with `#[global_allocator] static GLOBAL: CountingAllocator = CountingAllocator;`.
pub struct CountingAllocator;

// SAFETY: every call is forwarded unchanged to the system allocator.
unsafe impl std::alloc::GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, l: std::alloc::Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        unsafe { std::alloc::System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: std::alloc::Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        unsafe { std::alloc::System.realloc(p, l, n) }
    }
}

/// The repository's `data/` folder.
pub fn repo_data_dir() -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"))
}

/// The three training punches of CMU 13_17 (`data/punches.json`), resampled to 33 poses, as
/// the README's `fit` command loads them.
pub fn training_punches() -> latent_dmp::pipeline::Demonstrations {
    use latent_dmp::pipeline::{DemoSource, LoadOptions, load_demonstrations};
    let d = repo_data_dir();
    let set = latent_dmp::data::load_punch_set(d.join("punches.json")).expect("punch set");
    let src = DemoSource::Amc {
        asf: Some(d.join("cmu/13.asf")),
        amc: d.join("cmu/13_17.amc"),
        segments: set.training.iter().map(|p| p.window).collect(),
    };
    let opts = LoadOptions {
        frames: Some(33),
        ..LoadOptions::default()
    };
    load_demonstrations(&src, &opts, None).expect("training punches")
}

/// The SS-GPLVM punch model of [`training_punches`] (`iterations` SCG iterations, seed 3;
/// `inducing`: a sparse fit with that many inducing points).
pub fn punch_model(
    iterations: usize,
    inducing: Option<usize>,
) -> latent_dmp::pipeline::LatentDmpModel {
    use latent_dmp::latent::fit::FitSpec;
    use latent_dmp::pipeline::{LatentDmpModel, ModelMeta};
    let (seqs, meta) = ModelMeta::from_demonstrations(training_punches(), vec!["test".into()]);
    let spec = FitSpec {
        max_iterations: iterations,
        seed: 3,
        inducing_points: inducing,
        ..FitSpec::default()
    };
    LatentDmpModel::fit(&seqs, &spec, meta, None).expect("punch model")
}

/// The text of an expected error (the test fails if `r` is `Ok`).
#[track_caller]
pub fn err_text<T, E: std::fmt::Display>(r: Result<T, E>) -> String {
    match r {
        Ok(_) => panic!("expected an error, got Ok"),
        Err(e) => e.to_string(),
    }
}

/// Asserts that `r` is an error whose message contains `needle` — the error the test
/// provokes, not any error at all.
#[track_caller]
pub fn assert_err_contains<T, E: std::fmt::Display>(r: Result<T, E>, needle: &str) {
    let text = err_text(r);
    assert!(
        text.contains(needle),
        "expected an error containing {needle:?}, got {text:?}"
    );
}
