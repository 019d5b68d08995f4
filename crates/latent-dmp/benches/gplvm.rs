//! GPLVM benchmarks on the anchor data (N = 99, D = 57, q = 2): one objective + gradient and
//! full 500-iteration SCG fits (GPLVM, SS-GPLVM, GPDM).

use divan::Bencher;
use latent_dmp::Sequences;
use latent_dmp::latent::gplvm::{
    GpdmDynamics, GplvmObjective, GplvmParams, LatentPrior, SimpleSequencePrior, Template,
};
use latent_dmp::linalg::sym_eigen;
use nalgebra::DMatrix;

fn main() {
    divan::main();
}

fn anchor() -> (Sequences, DMatrix<f64>) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/anchors/gplvm_anchor_data.csv");
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .expect("anchor data");
    let rows: Vec<Vec<f64>> = rdr
        .records()
        .map(|r| {
            r.expect("record")
                .iter()
                .map(|v| v.trim().parse().expect("number"))
                .collect()
        })
        .collect();
    let y = DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j]);
    let (n, d) = y.shape();
    let mut yc = y.clone();
    for j in 0..d {
        let m = y.column(j).sum() / n as f64;
        yc.column_mut(j).add_scalar_mut(-m);
    }
    let c = (yc.transpose() * &yc) / (n as f64 - 1.0);
    let (vals, vecs) = sym_eigen(&c).expect("eigen");
    let mut x0 = DMatrix::zeros(n, 2);
    for k in 0..2 {
        let idx = d - 1 - k;
        let col = &yc * vecs.column(idx) / vals[idx].sqrt();
        x0.set_column(k, &col);
    }
    (
        Sequences::from_stacked(y, vec![33; 3]).expect("sequences"),
        x0,
    )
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
    b.bench_local(|| params.fit(&seqs, &x0).unwrap());
}

#[divan::bench(sample_count = 10)]
fn fit_ss_gplvm_scg_500(b: Bencher) {
    let (seqs, x0) = anchor();
    let template = Template::mean_of(&x0, &seqs).unwrap();
    let params = GplvmParams {
        prior: LatentPrior::SimpleSequence(SimpleSequencePrior::new(template)),
        ..GplvmParams::default()
    };
    b.bench_local(|| params.fit(&seqs, &x0).unwrap());
}

#[divan::bench(sample_count = 10)]
fn fit_gpdm_scg_500(b: Bencher) {
    let (seqs, x0) = anchor();
    let params = GplvmParams {
        dynamics: Some(GpdmDynamics::default()),
        ..GplvmParams::default()
    };
    b.bench_local(|| params.fit(&seqs, &x0).unwrap());
}
