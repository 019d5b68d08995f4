//! The six initialisations on the 99 × 57 anchor data (3 sequences × 33 frames), q = 2.

use latent_dmp::Sequences;
use latent_dmp::init::{Init, InitParams, KnnGraph, initialise};
use nalgebra::DMatrix;

fn main() {
    divan::main();
}

fn anchor() -> Sequences {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/anchors/gplvm_anchor_data.csv"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .filter(|s| !s.trim().is_empty())
                .map(|s| s.trim().parse().unwrap())
                .collect()
        })
        .collect();
    let y = DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j]);
    Sequences::from_stacked(y, vec![33, 33, 33]).unwrap()
}

#[divan::bench(args = Init::ALL)]
fn initialise_anchor(bencher: divan::Bencher, init: Init) {
    let seqs = anchor();
    let params = InitParams::default();
    bencher.bench(|| initialise(divan::black_box(init), &seqs, 2, &params, 0).unwrap());
}

#[divan::bench(args = [6, 8])]
fn knn_graph_anchor(bencher: divan::Bencher, k: usize) {
    let seqs = anchor();
    bencher.bench(|| KnnGraph::new(divan::black_box(seqs.y()), k).unwrap());
}

#[divan::bench]
fn sym_eigen_99(bencher: divan::Bencher) {
    let seqs = anchor();
    let y = seqs.y();
    let c = y * y.transpose();
    bencher.bench(|| latent_dmp::linalg::sym_eigen(divan::black_box(&c)).unwrap());
}

#[divan::bench]
fn geodesics_anchor(bencher: divan::Bencher) {
    let seqs = anchor();
    let g = KnnGraph::new(seqs.y(), 8).unwrap();
    bencher.bench(|| latent_dmp::init::geodesic_distances(divan::black_box(&g)));
}
