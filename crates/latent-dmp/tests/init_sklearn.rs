//! The spectral initialisations against scikit-learn 1.9.1 (numbers generated once by
//! `scripts/sklearn_reference.py`, committed in `tests/data/sklearn/reference.json`).
//!
//! Embeddings are defined up to column signs and scales, and (for repeated eigenvalues) a
//! rotation. Both are compared after standardising scikit-learn's columns:
//! * `procrustes`: $\min_{s, R^\top R = I} \lVert A - s B R \rVert_F / \lVert A \rVert_F$;
//! * `max_abs`: the largest entry of $|A - B|$ after applying our sign convention to $B$.

use crate::common;
use common::read_csv;

use latent_dmp::init::{
    IsomapParams, KnnGraph, LaplacianParams, LleParams, LleRegularisation, PpcaParams, fix_signs,
    geodesic_distances, heat_kernel_weights, isomap, laplacian_eigenmaps, lle, ppca, standardise,
};
use latent_dmp::linalg::thin_svd;
use nalgebra::DMatrix;
use serde_json::Value;
use std::path::PathBuf;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn reference() -> Value {
    let text = std::fs::read_to_string(data_dir().join("sklearn/reference.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn dataset(name: &str) -> DMatrix<f64> {
    match name {
        "anchor" => read_csv(&data_dir().join("anchors/gplvm_anchor_data.csv")),
        "anchor40" => {
            let y = read_csv(&data_dir().join("anchors/gplvm_anchor_data.csv"));
            y.rows(0, 40).into_owned()
        }
        "swiss_roll" => read_csv(&data_dir().join("sklearn/swiss_roll.csv")),
        _ => unreachable!(),
    }
}

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows = v.as_array().unwrap();
    let q = rows[0].as_array().unwrap().len();
    DMatrix::from_fn(rows.len(), q, |i, j| rows[i][j].as_f64().unwrap())
}

/// Relative residual after the optimal similarity transform of `b` onto `a`.
fn procrustes(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let m = b.transpose() * a;
    let (u, s, v) = thin_svd(&m).unwrap();
    let r = &u * v.transpose();
    let scale = s.sum() / b.norm_squared();
    (a - b * r * scale).norm() / a.norm()
}

struct Cmp {
    procrustes: f64,
    max_abs: f64,
}

fn compare(ours: &DMatrix<f64>, sk: &DMatrix<f64>) -> Cmp {
    assert_eq!(ours.shape(), sk.shape());
    let mut b = sk.clone();
    standardise(&mut b);
    let p = procrustes(ours, &b);
    fix_signs(&mut b);
    Cmp {
        procrustes: p,
        max_abs: (ours - b).abs().max(),
    }
}

fn check(label: &str, ours: &DMatrix<f64>, sk: &DMatrix<f64>, (tol, tol_abs): (f64, f64)) {
    let c = compare(ours, sk);
    eprintln!(
        "{label:<28} procrustes {:.2e}  max_abs {:.2e}",
        c.procrustes, c.max_abs
    );
    assert!(
        c.procrustes < tol,
        "{label}: Procrustes residual {:e} ≥ {tol:e}",
        c.procrustes
    );
    assert!(
        c.max_abs < tol_abs,
        "{label}: max |Δ| {:e} ≥ {tol_abs:e}",
        c.max_abs
    );
}

// Thresholds (relative Procrustes residual, element-wise max |Δ|), about 10–100× the measured
// agreement. LLE is the loosest: its bottom eigenvalues of M are tiny and close together, so
// the eigenvectors are determined to ~ε/gap only.
const TOL_PCA: (f64, f64) = (1e-13, 1e-12);
const TOL_ISOMAP: (f64, f64) = (1e-13, 1e-12);
const TOL_LLE: (f64, f64) = (1e-9, 1e-7);
const TOL_LE: (f64, f64) = (1e-11, 1e-10);

#[test]
fn pca_matches_sklearn_whitened_pca() {
    let r = reference();
    for ds in ["anchor", "anchor40", "swiss_roll"] {
        let y = dataset(ds);
        for q in [2usize, 3] {
            let sk = matrix(&r["datasets"][ds][format!("q{q}")]["pca"]);
            let ours = ppca(&y, q, &PpcaParams::default()).unwrap();
            check(&format!("pca {ds} q={q}"), &ours, &sk, TOL_PCA);
        }
    }
}

#[test]
fn pca_small_n_branch_is_gpmat_scaling() {
    // N < D: GPmat returns sqrt(N)·V_q, i.e. sklearn's whitened scores × sqrt(N/(N−1)).
    let r = reference();
    let y = dataset("anchor40");
    let n = 40.0f64;
    let raw = ppca(&y, 3, &PpcaParams { standardise: false }).unwrap();
    let mut sk = matrix(&r["datasets"]["anchor40"]["q3"]["pca"]) * (n / (n - 1.0)).sqrt();
    fix_signs(&mut sk);
    let err = (&raw - &sk).abs().max();
    eprintln!("pca anchor40 unstandardised vs sqrt(N/(N-1))·sklearn: {err:.2e}");
    assert!(err < 1e-10);
    for j in 0..3 {
        let var = raw.column(j).norm_squared() / (n - 1.0);
        assert!((var - n / (n - 1.0)).abs() < 1e-12);
    }
}

#[test]
fn isomap_matches_sklearn() {
    let r = reference();
    for ds in ["anchor", "swiss_roll"] {
        let y = dataset(ds);
        let geo_ref = &r["datasets"][ds]["geodesic"];
        let g = geodesic_distances(&KnnGraph::new(&y, 8).unwrap());
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        let sum_err = rel(g.sum(), geo_ref["sum"].as_f64().unwrap());
        let max_err = rel(g.max(), geo_ref["max"].as_f64().unwrap());
        let n = y.nrows();
        let mut row_err = 0.0f64;
        for (i, key) in [(0, "row0"), (n - 1, "row_last")] {
            for (j, v) in geo_ref[key].as_array().unwrap().iter().enumerate() {
                row_err = row_err.max((g[(i, j)] - v.as_f64().unwrap()).abs());
            }
        }
        eprintln!(
            "geodesics {ds}: rel sum {sum_err:.1e}, rel max {max_err:.1e}, rows {row_err:.1e}"
        );
        assert!(sum_err < 1e-13 && max_err < 1e-13 && row_err < 1e-12 * g.max());
        for q in [2usize, 3] {
            let sk = matrix(&r["datasets"][ds][format!("q{q}")]["isomap"]);
            let ours = isomap(&y, q, &IsomapParams::default()).unwrap();
            check(&format!("isomap {ds} q={q}"), &ours, &sk, TOL_ISOMAP);
        }
    }
}

#[test]
fn lle_matches_sklearn_with_always_reg() {
    let r = reference();
    let params = LleParams {
        k: 8,
        reg: LleRegularisation::Always { reg: 1e-3 },
    };
    for ds in ["anchor", "swiss_roll"] {
        let y = dataset(ds);
        for q in [2usize, 3] {
            let sk = matrix(&r["datasets"][ds][format!("q{q}")]["lle"]);
            let ours = lle(&y, q, &params).unwrap();
            check(&format!("lle {ds} q={q}"), &ours, &sk, TOL_LLE);
        }
    }
    // k = 8 > D = 3: Roweis' rule regularises exactly like scikit-learn.
    let y = dataset("swiss_roll");
    let roweis = lle(&y, 2, &LleParams::default()).unwrap();
    assert_eq!(roweis, lle(&y, 2, &params).unwrap());
    // k = 8 ≤ D = 57: Roweis' rule does not regularise; a different (but valid) embedding.
    let y = dataset("anchor");
    let roweis = lle(&y, 2, &LleParams::default()).unwrap();
    let sk = matrix(&r["datasets"]["anchor"]["q2"]["lle"]);
    let c = compare(&roweis, &sk);
    eprintln!(
        "lle anchor q=2, Roweis (no reg) vs sklearn: procrustes {:.3}",
        c.procrustes
    );
    assert!(c.procrustes > 0.1);
}

#[test]
fn laplacian_affinity_and_embedding_match_sklearn() {
    let r = reference();
    let params = LaplacianParams::default();
    for ds in ["anchor", "swiss_roll"] {
        let y = dataset(ds);
        let aff = &r["datasets"][ds]["le_affinity"];
        let w = heat_kernel_weights(&y, &KnnGraph::new(&y, 6).unwrap(), &params).unwrap();
        let trip = aff["triplets"].as_array().unwrap();
        let ours_edges = (0..w.ncols())
            .flat_map(|j| (0..j).map(move |i| (i, j)))
            .filter(|&(i, j)| w[(i, j)] > 0.0)
            .count();
        assert_eq!(ours_edges, trip.len());
        let mut werr = 0.0f64;
        for t in trip {
            let (i, j) = (
                t[0].as_u64().unwrap() as usize,
                t[1].as_u64().unwrap() as usize,
            );
            werr = werr.max((w[(i, j)] - t[2].as_f64().unwrap()).abs());
        }
        eprintln!(
            "le affinity {ds}: {} edges, min weight {:.2e}, max |Δw| {werr:.1e}",
            trip.len(),
            aff["min"].as_f64().unwrap()
        );
        // scikit-learn's distances use the Gram expansion ‖a‖² + ‖b‖² − 2aᵀb (≈1e-14 error);
        // ours are direct differences.
        assert!(werr < 1e-12);
        for q in [2usize, 3] {
            let sk = matrix(&r["datasets"][ds][format!("q{q}")]["le"]);
            let ours = laplacian_eigenmaps(&y, q, &params).unwrap();
            check(&format!("le {ds} q={q}"), &ours, &sk, TOL_LE);
        }
    }
}
