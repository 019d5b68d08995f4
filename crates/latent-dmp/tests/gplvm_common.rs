//! Shared helpers of the GPLVM integration tests (anchor data, PPCA start).
#![allow(dead_code)]

use latent_dmp::Sequences;
use latent_dmp::linalg::sym_eigen;
use nalgebra::DMatrix;

pub const S: usize = 3;
pub const T: usize = 33;

pub fn data_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/anchors")
}

/// The 99 × 57 anchor data (3 sequences × 33 frames).
pub fn anchor_data() -> DMatrix<f64> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(data_dir().join("gplvm_anchor_data.csv"))
        .expect("anchor data");
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.expect("record");
        rows.push(
            rec.iter()
                .map(|v| v.trim().parse::<f64>().expect("number"))
                .collect(),
        );
    }
    let (n, d) = (rows.len(), rows[0].len());
    DMatrix::from_fn(n, d, |i, j| rows[i][j])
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
