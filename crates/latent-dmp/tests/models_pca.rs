//! PCA as a generative latent model: residuals, orthonormality, golden explained variances.

use crate::common;
use common::{anchor_sequences, models_reference};

use latent_dmp::Sequences;
use latent_dmp::latent::error::LatentError;
use latent_dmp::latent::pca::{Pca, PcaParams};
use latent_dmp::latent::{LatentModel, Method};
use nalgebra::DMatrix;

#[test]
fn full_rank_reconstruction_is_exact() {
    let seqs = anchor_sequences();
    let y = seqs.y();
    let pca = Pca::fit(&seqs, &PcaParams::with_latent_dim(57)).unwrap();
    let recon = pca.map_to_data(pca.latent_points()).unwrap();
    let res = (&recon - y).abs().max();
    assert!(res < 1e-12 * 57.0 * y.abs().max(), "residual {res}");
    let ratio_sum: f64 = pca.explained_variance_ratio().sum();
    assert!((ratio_sum - 1.0).abs() < 1e-12);
}

#[test]
fn residual_equals_discarded_eigenvalues() {
    let seqs = anchor_sequences();
    let y = seqs.y();
    let n = y.nrows() as f64;
    for q in [1, 2, 10, 30, 56] {
        let pca = Pca::fit(&seqs, &PcaParams::with_latent_dim(q)).unwrap();
        let sse = (pca.reconstruct(y).unwrap() - y).norm_squared();
        let discarded: f64 = pca.eigenvalues().iter().skip(q).sum();
        let expected = (n - 1.0) * discarded;
        let total = (n - 1.0) * pca.eigenvalues().sum();
        assert!(
            (sse - expected).abs() <= 1e-10 * total,
            "q = {q}: sse {sse} vs (N-1)·Σλ_discarded {expected}"
        );
    }
}

#[test]
fn components_orthonormal_and_eigen_residual() {
    let seqs = anchor_sequences();
    let y = seqs.y();
    let pca = Pca::fit(&seqs, &PcaParams::with_latent_dim(10)).unwrap();
    let u = pca.components();
    let gram = u.transpose() * u;
    assert!((gram - DMatrix::identity(10, 10)).abs().max() < 1e-12);
    // C U = U Λ with the sample covariance.
    let mut yc = y.clone();
    for j in 0..yc.ncols() {
        let m = yc.column(j).mean();
        yc.column_mut(j).add_scalar_mut(-m);
    }
    let c = yc.transpose() * &yc / (y.nrows() - 1) as f64;
    for j in 0..10 {
        let r = (&c * u.column(j) - u.column(j) * pca.eigenvalues()[j]).norm();
        assert!(
            r < 1e-10 * pca.eigenvalues()[0],
            "eigenpair {j}: residual {r}"
        );
    }
    for j in 1..57 {
        assert!(pca.eigenvalues()[j] <= pca.eigenvalues()[j - 1]);
    }
    // Latent coordinates are uncorrelated with variances λ_j.
    let z = pca.latent_points();
    let cz = z.transpose() * z / (y.nrows() - 1) as f64;
    for i in 0..10 {
        for j in 0..10 {
            let expected = if i == j { pca.eigenvalues()[i] } else { 0.0 };
            assert!((cz[(i, j)] - expected).abs() < 1e-10 * pca.eigenvalues()[0]);
        }
    }
}

#[test]
fn explained_variance_matches_scikit_learn() {
    let seqs = anchor_sequences();
    let golden = models_reference();
    let ev = golden["pca"]["explained_variance"].as_array().unwrap();
    let evr = golden["pca"]["explained_variance_ratio"]
        .as_array()
        .unwrap();
    let pca = Pca::fit(&seqs, &PcaParams::with_latent_dim(10)).unwrap();
    let ratio = pca.explained_variance_ratio();
    for j in 0..10 {
        let e = ev[j].as_f64().unwrap();
        assert!(
            (pca.eigenvalues()[j] - e).abs() < 1e-10 * e.max(1.0),
            "λ_{j}"
        );
        let r = evr[j].as_f64().unwrap();
        assert!(
            (ratio[j] - r).abs() < 1e-12,
            "ratio {j}: {} vs {r}",
            ratio[j]
        );
    }
}

#[test]
fn whitening_gives_unit_variance_and_the_same_reconstruction() {
    let seqs = anchor_sequences();
    let y = seqs.y();
    let plain = Pca::fit(&seqs, &PcaParams::with_latent_dim(3)).unwrap();
    let white = Pca::fit(
        &seqs,
        &PcaParams {
            latent_dim: 3,
            whiten: true,
        },
    )
    .unwrap();
    let z = white.latent_points();
    for j in 0..3 {
        let m = z.column(j).mean();
        let var = z.column(j).add_scalar(-m).norm_squared() / (y.nrows() - 1) as f64;
        assert!(
            m.abs() < 1e-12 && (var - 1.0).abs() < 1e-12,
            "dim {j}: {m} {var}"
        );
    }
    let d = (white.reconstruct(y).unwrap() - plain.reconstruct(y).unwrap())
        .abs()
        .max();
    assert!(d < 1e-10, "{d}");
    assert!((white.try_project(y).unwrap() - z).abs().max() < 1e-12);
}

#[test]
fn projection_of_training_data_is_the_latent_points() {
    let seqs = anchor_sequences();
    let pca = Pca::fit(&seqs, &PcaParams::default()).unwrap();
    assert_eq!(pca.method(), Method::Pca);
    assert_eq!((pca.latent_dim(), pca.data_dim()), (2, 57));
    assert!(
        (pca.try_project(seqs.y()).unwrap() - pca.latent_points())
            .abs()
            .max()
            < 1e-12
    );
    assert!(
        pca.predictive_variance(pca.latent_points())
            .unwrap()
            .is_none()
    );
}

#[test]
fn errors_and_validation() {
    let seqs = anchor_sequences();
    for q in [0, 58] {
        assert!(matches!(
            Pca::fit(&seqs, &PcaParams::with_latent_dim(q)),
            Err(LatentError::InvalidParameter {
                name: "latent_dim",
                ..
            })
        ));
    }
    let pca = Pca::fit(&seqs, &PcaParams::default()).unwrap();
    assert!(matches!(
        pca.try_project(&DMatrix::zeros(3, 5)),
        Err(LatentError::Shape { found_cols: 5, .. })
    ));
    let mut bad = DMatrix::zeros(2, 57);
    bad[(1, 4)] = f64::NAN;
    assert!(matches!(
        pca.try_project(&bad),
        Err(LatentError::NonFinite { row: 1, col: 4, .. })
    ));
    // Whitening a zero-variance direction is refused: 4 points in 57-D have rank ≤ 3.
    let small = Sequences::from_stacked(seqs.y().rows(0, 4).into_owned(), vec![4]).unwrap();
    assert!(matches!(
        Pca::fit(
            &small,
            &PcaParams {
                latent_dim: 5,
                whiten: true
            }
        ),
        Err(LatentError::Degenerate { .. })
    ));
}

#[test]
fn serde_round_trip_and_auto_traits() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Pca>();
    send_sync::<PcaParams>();
    let seqs = anchor_sequences();
    let pca = Pca::fit(&seqs, &PcaParams::default()).unwrap();
    let js = serde_json::to_string(&pca).unwrap();
    let back: Pca = serde_json::from_str(&js).unwrap();
    // serde_json's default float parsing may differ in the last bit.
    assert_eq!(back.params(), pca.params());
    assert!((back.latent_points() - pca.latent_points()).abs().max() < 1e-14);
    let z = DMatrix::from_row_slice(2, 2, &[0.3, -1.0, 2.0, 0.5]);
    assert!(
        (back.map_to_data(&z).unwrap() - pca.map_to_data(&z).unwrap())
            .abs()
            .max()
            < 1e-13
    );
    assert_eq!(PcaParams::default().latent_dim, 2);
    assert!(!PcaParams::default().whiten);
}
