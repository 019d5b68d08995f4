//! UKR: LOO objective and its gradient, fitting from initial points, the mapping, projection of
//! new poses.

use crate::common;
use common::{anchor_sequences, models_reference};

use latent_dmp::Sequences;
use latent_dmp::latent::error::LatentError;
use latent_dmp::latent::pca::{Pca, PcaParams};
use latent_dmp::latent::ukr::{
    Ukr, UkrParams, UkrPointObjective, loo_error, loo_error_and_gradient,
};
use latent_dmp::latent::{LatentModel, Method, ProjectionOptions};
use latent_dmp::optim::Objective;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// GPmat's whitened PPCA embedding (the paper's PCA initialisation).
fn ppca_init(seqs: &Sequences, q: usize) -> DMatrix<f64> {
    let p = PcaParams {
        latent_dim: q,
        whiten: true,
    };
    Pca::fit(seqs, &p).unwrap().latent_points().clone()
}

/// UKR on the anchor data from the PPCA initialisation, `max_iters` L-BFGS iterations.
fn anchor_ukr(max_iters: u64) -> (Sequences, Ukr) {
    let seqs = anchor_sequences();
    let params = UkrParams {
        max_iterations: max_iters,
        ..UkrParams::default()
    };
    let ukr = Ukr::fit(&seqs, &ppca_init(&seqs, 2), &params).unwrap();
    (seqs, ukr)
}

fn randn(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| rng.sample::<f64, _>(StandardNormal))
}

#[test]
fn loo_gradient_matches_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(20050901);
    for case in 0..8 {
        let n = rng.random_range(3..15);
        let q = rng.random_range(1..4);
        let d = rng.random_range(1..6);
        let scale = [0.3, 1.0, 2.5][case % 3];
        let y = randn(&mut rng, n, d);
        let x = randn(&mut rng, n, q) * scale;
        let (r, g) = loo_error_and_gradient(&y, &x).unwrap();
        assert!((r - loo_error(&y, &x).unwrap()).abs() <= 1e-15 * r.max(1.0));
        let h = 1e-6;
        let mut max_err = 0.0f64;
        for i in 0..n {
            for c in 0..q {
                let mut xp = x.clone();
                xp[(i, c)] += h;
                let mut xm = x.clone();
                xm[(i, c)] -= h;
                let fd = (loo_error(&y, &xp).unwrap() - loo_error(&y, &xm).unwrap()) / (2.0 * h);
                let err = (fd - g[(i, c)]).abs() / (g.abs().max()).max(1e-3);
                max_err = max_err.max(err);
            }
        }
        assert!(
            max_err < 1e-6,
            "case {case} (N={n}, q={q}, D={d}): rel. error {max_err}"
        );
    }
}

#[test]
fn loo_error_matches_reference_values() {
    let seqs = anchor_sequences();
    let y = seqs.y();
    let x = ppca_init(&seqs, 2);
    let g = &models_reference()["ukr"];
    for (factor, key) in [
        (1.0, "loo_ppca2"),
        (0.5, "loo_ppca2_times_0_5"),
        (3.0, "loo_ppca2_times_3"),
    ] {
        let expected = g[key].as_f64().unwrap();
        let r = loo_error(y, &(&x * factor)).unwrap();
        assert!(
            (r - expected).abs() < 1e-10 * expected,
            "{key}: {r} vs {expected}"
        );
    }
    // Collapsed latent points: every prediction is the mean of the other points.
    let mean_only = g["loo_mean_only"].as_f64().unwrap();
    let n = y.nrows() as f64;
    let collapsed = loo_error(y, &DMatrix::zeros(99, 2)).unwrap();
    // f_{-i} = (Nȳ − y_i)/(N−1) ⇒ R = (N/(N−1))² · (1/N) Σ ‖y_i − ȳ‖².
    let expected = mean_only * (n / (n - 1.0)).powi(2);
    assert!((collapsed - expected).abs() < 1e-10 * expected);
}

#[test]
fn fit_from_pca_init_reduces_loo_and_reconstructs_better_than_the_mean() {
    let seqs = anchor_sequences();
    let y = seqs.y();
    let x0 = ppca_init(&seqs, 2);
    let ukr = Ukr::fit(&seqs, &x0, &UkrParams::default()).unwrap();
    assert_eq!(ukr.method(), Method::Ukr);
    assert_eq!((ukr.latent_dim(), ukr.data_dim()), (2, 57));
    // The 1-D scale grid contains the unit scale of whitened x0, so the search cannot lose.
    assert!(ukr.loo_scaled() <= ukr.loo_init() * (1.0 + 1e-12));
    assert!(
        ukr.loo_final() < ukr.loo_scaled(),
        "{} !< {}",
        ukr.loo_final(),
        ukr.loo_scaled()
    );
    let r = loo_error(y, ukr.latent_points()).unwrap();
    assert!((r - ukr.loo_final()).abs() < 1e-14 * r);
    assert!(ukr.iterations() > 0 && ukr.iterations() <= 500);
    // f(x_i) with all points (no leave-one-out) beats the mean by far.
    let recon = ukr.map_to_data(ukr.latent_points()).unwrap();
    let err = (&recon - y).norm_squared();
    let mut yc = y.clone();
    for j in 0..yc.ncols() {
        let m = yc.column(j).mean();
        yc.column_mut(j).add_scalar_mut(-m);
    }
    assert!(
        err < 0.5 * yc.norm_squared(),
        "{err} vs {}",
        yc.norm_squared()
    );
    assert!(
        ukr.predictive_variance(ukr.latent_points())
            .unwrap()
            .is_none()
    );
    eprintln!(
        "ukr pca-init: loo init {:.4} scaled {:.4} (scale {:.3}) final {:.4} after {} it ({})",
        ukr.loo_init(),
        ukr.loo_scaled(),
        ukr.init_scale(),
        ukr.loo_final(),
        ukr.iterations(),
        ukr.termination()
    );
}

#[test]
fn fit_from_random_init_is_deterministic_and_improves() {
    let seqs = anchor_sequences();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let x0 = randn(&mut rng, 99, 2);
    let params = UkrParams {
        max_iterations: 100,
        ..UkrParams::default()
    };
    let a = Ukr::fit(&seqs, &x0, &params).unwrap();
    let b = Ukr::fit(&seqs, &x0, &params).unwrap();
    assert_eq!(a, b);
    assert!(a.loo_final() < a.loo_scaled());
    // Without the scale search the start is x0 itself.
    let c = Ukr::fit(
        &seqs,
        &x0,
        &UkrParams {
            scale_search: false,
            max_iterations: 0,
            ..UkrParams::default()
        },
    )
    .unwrap();
    assert_eq!(c.init_scale(), 1.0);
    assert_eq!(c.loo_scaled(), c.loo_init());
    assert!(c.loo_final() <= c.loo_init());
    let js = serde_json::to_string(&a).unwrap();
    let back: Ukr = serde_json::from_str(&js).unwrap();
    assert!((back.latent_points() - a.latent_points()).abs().max() < 1e-13);
}

#[test]
fn mapping_weights_are_normalised_and_stable_far_away() {
    let (seqs, ukr) = anchor_ukr(20);
    let z = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 0.3, -0.7, 1e4, -1e4]);
    let w = ukr.weights(&z).unwrap();
    for i in 0..3 {
        assert!((w.row(i).sum() - 1.0).abs() < 1e-12);
    }
    let y = ukr.map_to_data(&z).unwrap();
    assert!(y.iter().all(|v| v.is_finite()));
    // Far away, the mapping returns the training point whose latent is nearest.
    let lat = ukr.latent_points();
    let nearest = (0..lat.nrows())
        .min_by(|&a, &b| {
            let da = (lat.row(a) - z.row(2)).norm();
            let db = (lat.row(b) - z.row(2)).norm();
            da.total_cmp(&db)
        })
        .unwrap();
    assert!((y.row(2) - seqs.y().row(nearest)).abs().max() < 1e-9);
}

#[test]
fn invalid_inputs_are_rejected() {
    let seqs = anchor_sequences();
    let p = UkrParams::default();
    assert!(matches!(
        Ukr::fit(&seqs, &DMatrix::zeros(98, 2), &p),
        Err(LatentError::Shape { found_rows: 98, .. })
    ));
    let mut x = DMatrix::zeros(99, 2);
    x[(5, 1)] = f64::INFINITY;
    assert!(matches!(
        Ukr::fit(&seqs, &x, &p),
        Err(LatentError::NonFinite { row: 5, col: 1, .. })
    ));
    assert!(matches!(
        Ukr::fit(&seqs, &DMatrix::zeros(99, 2), &p),
        Err(LatentError::Degenerate { .. })
    ));
    for bad in [
        UkrParams {
            lbfgs_memory: 0,
            ..UkrParams::default()
        },
        UkrParams {
            grad_tol: -1.0,
            ..UkrParams::default()
        },
        UkrParams {
            cost_tol: f64::NAN,
            ..UkrParams::default()
        },
    ] {
        assert!(matches!(
            Ukr::fit(&seqs, &ppca_init(&seqs, 2), &bad),
            Err(LatentError::InvalidParameter { model: "ukr", .. })
        ));
    }
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Ukr>();
    assert_eq!(UkrParams::default().max_iterations, 500);
}

#[test]
fn projection_gradient_matches_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(2005_0303);
    for case in 0..8 {
        let n = rng.random_range(3..15);
        let q = rng.random_range(1..4);
        let d = rng.random_range(1..6);
        let y = randn(&mut rng, n, d);
        let x0 = randn(&mut rng, n, q) * [0.5, 1.5][case % 2];
        let seqs = Sequences::from_stacked(y.clone(), vec![n]).unwrap();
        let params = UkrParams {
            max_iterations: 5,
            scale_search: false,
            ..UkrParams::default()
        };
        let ukr = Ukr::fit(&seqs, &x0, &params).unwrap();
        let target: Vec<f64> = (0..d).map(|_| rng.sample(StandardNormal)).collect();
        let mut obj = UkrPointObjective::new(&ukr, target.clone()).unwrap();
        assert_eq!(obj.dim(), q);
        // points near the data and well outside it
        let spread = [0.5, 1.0, 3.0][case % 3];
        let x: Vec<f64> = (0..q)
            .map(|_| spread * rng.sample::<f64, _>(StandardNormal))
            .collect();
        let mut g = vec![0.0; q];
        let e = obj.value_and_gradient(&x, &mut g);
        // E is the squared distance of the mapping's output to the target
        let f = ukr.map_to_data(&DMatrix::from_row_slice(1, q, &x)).unwrap();
        let direct: f64 = (0..d).map(|j| (f[(0, j)] - target[j]).powi(2)).sum();
        assert!(
            (e - direct).abs() <= 1e-12 * direct.max(1.0),
            "{e} vs {direct}"
        );
        let h = 1e-6;
        let mut scratch = vec![0.0; q];
        for c in 0..q {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[c] += h;
            xm[c] -= h;
            let fd = (obj.value_and_gradient(&xp, &mut scratch)
                - obj.value_and_gradient(&xm, &mut scratch))
                / (2.0 * h);
            let scale = g.iter().fold(1e-3f64, |a, v| a.max(v.abs()));
            assert!(
                (fd - g[c]).abs() / scale < 1e-6,
                "case {case} (N={n}, q={q}, D={d}) dim {c}: fd {fd} vs analytic {}",
                g[c]
            );
        }
    }
}

#[test]
fn projection_recovers_poses_of_the_mapping_and_improves_on_its_start() {
    let (_, ukr) = anchor_ukr(50);
    let lat = ukr.latent_points();
    let recon = ukr.map_to_data(lat).unwrap();
    // Poses the mapping produces between consecutive training latent points: the
    // projection finds a latent point reproducing each of them.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let picks: Vec<(usize, f64)> = (0..6)
        .map(|_| (rng.random_range(0..32), rng.random_range(0.2..0.8)))
        .collect();
    let z = DMatrix::from_fn(picks.len(), 2, |r, c| {
        let (i, t) = picks[r];
        (1.0 - t) * lat[(i, c)] + t * lat[(i + 1, c)]
    });
    let targets = ukr.map_to_data(&z).unwrap();
    let opts = ProjectionOptions {
        iterations: 500,
        x_tolerance: 1e-10,
        f_tolerance: 1e-14,
    };
    let zp = ukr.project(&targets, &opts).unwrap();
    assert_eq!(zp.shape(), (picks.len(), 2));
    let back = ukr.map_to_data(&zp).unwrap();
    for r in 0..picks.len() {
        let err = (back.row(r) - targets.row(r)).norm();
        // the best training reconstruction, the search's start, is a poorer fit
        let start = (0..recon.nrows())
            .map(|i| (recon.row(i) - targets.row(r)).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(err <= start + 1e-12, "pose {r}: {err} > start {start}");
        // measured: residuals 1e-9 to 2e-7 from starts at 0.17 to 0.46
        assert!(
            err < 1e-3 * start,
            "pose {r}: residual {err}, start {start}"
        );
    }
    // Noisy poses: never worse than the start, deterministic.
    let noisy = &targets + randn(&mut rng, picks.len(), 57) * 0.05;
    let a = ukr.project(&noisy, &ProjectionOptions::default()).unwrap();
    let b = ukr.project(&noisy, &ProjectionOptions::default()).unwrap();
    assert_eq!(a, b);
    let fa = ukr.map_to_data(&a).unwrap();
    for r in 0..picks.len() {
        let err = (fa.row(r) - noisy.row(r)).norm();
        let start = (0..recon.nrows())
            .map(|i| (recon.row(i) - noisy.row(r)).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            err <= start + 1e-12,
            "noisy pose {r}: {err} > start {start}"
        );
    }
}

#[test]
fn projection_rejects_bad_poses_with_typed_errors() {
    let (_, ukr) = anchor_ukr(0);
    let opts = ProjectionOptions::default();
    assert!(matches!(
        ukr.project(&DMatrix::zeros(2, 56), &opts),
        Err(LatentError::Shape { found_cols: 56, .. })
    ));
    let mut y = DMatrix::zeros(2, 57);
    y[(1, 4)] = f64::NAN;
    assert!(matches!(
        ukr.project(&y, &opts),
        Err(LatentError::NonFinite { row: 1, col: 4, .. })
    ));
    assert!(matches!(
        UkrPointObjective::new(&ukr, vec![0.0; 3]),
        Err(LatentError::Shape { found_cols: 3, .. })
    ));
    let bad = ProjectionOptions {
        x_tolerance: -1.0,
        ..opts
    };
    assert!(matches!(
        ukr.project(&DMatrix::zeros(1, 57), &bad),
        Err(LatentError::Optim { model: "ukr", .. })
    ));
    // no poses: no latent points
    assert_eq!(
        ukr.project(&DMatrix::zeros(0, 57), &opts).unwrap().shape(),
        (0, 2)
    );
}
