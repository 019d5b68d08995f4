//! Fits of the comparison latent models at N = 99, D = 57 (the anchor data set), and one
//! generative mapping of 33 latent points (one sequence) per model.

use divan::Bencher;
use latent_dmp::Sequences;
use latent_dmp::latent::LatentModel;
use latent_dmp::latent::gtm::{Gtm, GtmParams};
use latent_dmp::latent::pca::{Pca, PcaParams};
use latent_dmp::latent::ukr::{Ukr, UkrParams, loo_error_and_gradient};
use nalgebra::DMatrix;

// The integration tests' helpers (anchor data, PPCA start).
#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    divan::main();
}

fn ppca(seqs: &Sequences) -> DMatrix<f64> {
    let p = PcaParams {
        latent_dim: 2,
        whiten: true,
    };
    Pca::fit(seqs, &p).unwrap().latent_points().clone()
}

#[divan::bench(args = [2, 10])]
fn pca_fit(bencher: Bencher, q: usize) {
    let seqs = common::anchor_sequences();
    let p = PcaParams::with_latent_dim(q);
    bencher.bench(|| Pca::fit(divan::black_box(&seqs), &p).unwrap());
}

#[divan::bench(sample_count = 10)]
fn gtm_fit_default(bencher: Bencher) {
    let seqs = common::anchor_sequences();
    let p = GtmParams::default();
    bencher.bench(|| Gtm::fit(divan::black_box(&seqs), &p).unwrap());
}

#[divan::bench(sample_count = 10)]
fn gtm_fit_200_iterations(bencher: Bencher) {
    let seqs = common::anchor_sequences();
    let p = GtmParams {
        tol: 0.0,
        ..GtmParams::default()
    };
    bencher.bench(|| Gtm::fit(divan::black_box(&seqs), &p).unwrap());
}

#[divan::bench(sample_count = 5)]
fn ukr_fit_500_iterations(bencher: Bencher) {
    let seqs = common::anchor_sequences();
    let x0 = ppca(&seqs);
    let p = UkrParams::default();
    bencher.bench(|| Ukr::fit(divan::black_box(&seqs), &x0, &p).unwrap());
}

#[divan::bench]
fn ukr_loo_objective_and_gradient(bencher: Bencher) {
    let seqs = common::anchor_sequences();
    let x0 = ppca(&seqs);
    bencher.bench(|| loo_error_and_gradient(seqs.y(), divan::black_box(&x0)).unwrap());
}

/// 33 latent points along the first training sequence.
fn sequence_latents(m: &dyn LatentModel) -> DMatrix<f64> {
    m.latent_points().rows(0, 33).into_owned()
}

#[divan::bench]
fn map_33_points_pca(bencher: Bencher) {
    let seqs = common::anchor_sequences();
    let m = Pca::fit(&seqs, &PcaParams::default()).unwrap();
    let z = sequence_latents(&m);
    bencher.bench(|| m.map_to_data(divan::black_box(&z)).unwrap());
}

#[divan::bench]
fn map_33_points_gtm(bencher: Bencher) {
    let seqs = common::anchor_sequences();
    let m = Gtm::fit(&seqs, &GtmParams::default()).unwrap();
    let z = sequence_latents(&m);
    bencher.bench(|| m.map_to_data(divan::black_box(&z)).unwrap());
}

#[divan::bench]
fn map_33_points_ukr(bencher: Bencher) {
    let seqs = common::anchor_sequences();
    let x0 = ppca(&seqs);
    let p = UkrParams {
        max_iterations: 50,
        ..UkrParams::default()
    };
    let m = Ukr::fit(&seqs, &x0, &p).unwrap();
    let z = sequence_latents(&m);
    bencher.bench(|| m.map_to_data(divan::black_box(&z)).unwrap());
}
