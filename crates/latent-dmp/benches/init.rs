//! The six initialisations on the 99 × 57 anchor data (3 sequences × 33 frames), q = 2.

use latent_dmp::init::{Init, InitParams, KnnGraph, initialise};

// The integration tests' helpers (anchor data, PPCA start).
#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    divan::main();
}

#[divan::bench(args = Init::ALL)]
fn initialise_anchor(bencher: divan::Bencher, init: Init) {
    let seqs = common::anchor_sequences();
    let params = InitParams::default();
    bencher.bench(|| initialise(divan::black_box(init), &seqs, 2, &params, 0).unwrap());
}

#[divan::bench(args = [6, 8])]
fn knn_graph_anchor(bencher: divan::Bencher, k: usize) {
    let seqs = common::anchor_sequences();
    bencher.bench(|| KnnGraph::new(divan::black_box(seqs.y()), k).unwrap());
}

#[divan::bench]
fn sym_eigen_99(bencher: divan::Bencher) {
    let seqs = common::anchor_sequences();
    let y = seqs.y();
    let c = y * y.transpose();
    bencher.bench(|| latent_dmp::linalg::sym_eigen(divan::black_box(&c)).unwrap());
}

#[divan::bench]
fn geodesics_anchor(bencher: divan::Bencher) {
    let seqs = common::anchor_sequences();
    let g = KnnGraph::new(seqs.y(), 8).unwrap();
    bencher.bench(|| latent_dmp::init::geodesic_distances(divan::black_box(&g)));
}
