//! GPLVM benchmarks on the anchor data (N = 99, D = 57, q = 2): one objective + gradient and
//! full 500-iteration SCG fits (GPLVM, SS-GPLVM, GPDM), and the dense kernels of one evaluation
//! at N = 99 (Cholesky, inverse from the factor, α = K⁻¹M, ½ααᵀ) to show the linear-algebra floor.

use divan::Bencher;
use latent_dmp::Sequences;
use latent_dmp::latent::gplvm::{
    GpdmDynamics, GplvmObjective, GplvmParams, LatentPrior, SimpleSequencePrior, Template,
};
use latent_dmp::linalg::{CholeskyWorkspace, Op, gemm_into, syrk_lower_into};
use nalgebra::DMatrix;

// The integration tests' helpers (anchor data, PPCA start).
#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    divan::main();
}

/// The anchor sequences and their PPCA start (GPmat's `ppcaEmbed`).
fn anchor() -> (Sequences, DMatrix<f64>) {
    let seqs = common::anchor_sequences();
    let x0 = common::ppca(seqs.y(), 2);
    (seqs, x0)
}

#[divan::bench]
fn objective_and_gradient(b: Bencher) {
    let (seqs, x0) = anchor();
    let mut obj = GplvmObjective::new(&GplvmParams::default(), &seqs, &x0).unwrap();
    let p = obj.initial_point();
    let mut g = vec![0.0; p.len()];
    b.bench_local(|| obj.evaluate(divan::black_box(&p), Some(&mut g)).unwrap());
}

#[divan::bench]
fn objective_and_gradient_gpdm(b: Bencher) {
    let (seqs, x0) = anchor();
    let params = GplvmParams {
        dynamics: Some(GpdmDynamics::default()),
        ..GplvmParams::default()
    };
    let mut obj = GplvmObjective::new(&params, &seqs, &x0).unwrap();
    let p = obj.initial_point();
    let mut g = vec![0.0; p.len()];
    b.bench_local(|| obj.evaluate(divan::black_box(&p), Some(&mut g)).unwrap());
}

#[divan::bench(sample_count = 10)]
fn fit_gplvm_scg_500(b: Bencher) {
    let (seqs, x0) = anchor();
    let params = GplvmParams::default();
    b.bench_local(|| params.fit(&seqs, &x0, None).unwrap());
}

#[divan::bench(sample_count = 10)]
fn fit_ss_gplvm_scg_500(b: Bencher) {
    let (seqs, x0) = anchor();
    let template = Template::mean_of(&x0, &seqs).unwrap();
    let params = GplvmParams {
        prior: LatentPrior::SimpleSequence(SimpleSequencePrior::new(template)),
        ..GplvmParams::default()
    };
    b.bench_local(|| params.fit(&seqs, &x0, None).unwrap());
}

#[divan::bench(sample_count = 10)]
fn fit_gpdm_scg_500(b: Bencher) {
    let (seqs, x0) = anchor();
    let params = GplvmParams {
        dynamics: Some(GpdmDynamics::default()),
        ..GplvmParams::default()
    };
    b.bench_local(|| params.fit(&seqs, &x0, None).unwrap());
}

/// A well-conditioned covariance of the anchor size (rbf + bias + white at the PPCA start).
fn anchor_k() -> (DMatrix<f64>, DMatrix<f64>) {
    let (seqs, x0) = anchor();
    let p = latent_dmp::gp::KernelParams::default();
    (p.train(&x0), seqs.y().clone())
}

#[divan::bench]
fn dense_cholesky_99(b: Bencher) {
    let (k, _) = anchor_k();
    let mut ws = CholeskyWorkspace::new(k.nrows());
    b.bench_local(|| ws.factor(divan::black_box(&k), 10).unwrap());
}

#[divan::bench]
fn dense_inverse_from_factor_99(b: Bencher) {
    let (k, _) = anchor_k();
    let mut ws = CholeskyWorkspace::new(k.nrows());
    ws.factor(&k, 10).unwrap();
    let mut inv = DMatrix::zeros(k.nrows(), k.nrows());
    b.bench_local(|| ws.inverse_into(divan::black_box(&mut inv)));
}

#[divan::bench]
fn dense_spd_block_inverse_99(b: Bencher) {
    let (k, _) = anchor_k();
    let mut ws = latent_dmp::linalg::SpdInverseWorkspace::new(k.nrows());
    b.bench_local(|| ws.invert(divan::black_box(&k), 10).unwrap());
}

#[divan::bench]
fn dense_alpha_gemm_99x57(b: Bencher) {
    let (k, y) = anchor_k();
    let mut ws = CholeskyWorkspace::new(k.nrows());
    ws.factor(&k, 10).unwrap();
    let mut inv = DMatrix::zeros(k.nrows(), k.nrows());
    ws.inverse_into(&mut inv);
    let mut alpha = DMatrix::zeros(y.nrows(), y.ncols());
    b.bench_local(|| {
        gemm_into(
            &mut alpha,
            false,
            1.0,
            &inv,
            Op::N,
            divan::black_box(&y),
            Op::N,
        )
    });
}

#[divan::bench]
fn dense_syrk_lower_99x57(b: Bencher) {
    let (k, y) = anchor_k();
    let mut c = DMatrix::zeros(k.nrows(), k.nrows());
    b.bench_local(|| syrk_lower_into(&mut c, false, 0.5, divan::black_box(&y)));
}
