//! GTM: EM monotonicity, stable responsibilities, continuous mapping, golden EM trace.

use crate::common;
use common::{anchor_sequences, floats, models_reference};

use latent_dmp::Sequences;
use latent_dmp::latent::StopReason;
use latent_dmp::latent::error::LatentError;
use latent_dmp::latent::gtm::{Gtm, GtmLatentPosition, GtmParams};
use latent_dmp::latent::{LatentModel, Method};
use nalgebra::DMatrix;

/// Each entry at least the previous one, up to `rel` of its magnitude.
fn assert_non_decreasing(h: &[f64], rel: f64, what: &str) {
    for t in 1..h.len() {
        let slack = rel * h[t - 1].abs().max(1.0);
        assert!(
            h[t] >= h[t - 1] - slack,
            "{what} decreased at iteration {t}: {} -> {}",
            h[t - 1],
            h[t]
        );
    }
}

#[test]
fn default_fit_matches_reference_em_trace() {
    let seqs = anchor_sequences();
    let gtm = Gtm::fit(&seqs, &GtmParams::default()).unwrap();
    let golden = &models_reference()["gtm"];
    let hist = floats(&golden["loglik_history"]);
    let iters = golden["iterations"].as_u64().unwrap() as usize;
    assert_eq!(gtm.iterations(), iters);
    assert_eq!(gtm.termination(), StopReason::Converged);
    assert_eq!(gtm.log_likelihood_history().len(), hist.len());
    for (t, (a, b)) in gtm.log_likelihood_history().iter().zip(&hist).enumerate() {
        assert!((a - b).abs() < 1e-8 * b.abs().max(1.0), "L_{t}: {a} vs {b}");
    }
    let rv = golden["rbf_variance"].as_f64().unwrap();
    assert!((gtm.rbf_variance() - rv).abs() < 1e-15);
    let beta = golden["beta_final"].as_f64().unwrap();
    assert!((gtm.beta() - beta).abs() < 1e-8 * beta);
    let z0 = golden["latent_first_rows"].as_array().unwrap();
    for (i, row) in z0.iter().enumerate() {
        let row = floats(row);
        for (c, v) in row.iter().take(2).enumerate() {
            assert!((gtm.latent_points()[(i, c)] - v).abs() < 1e-8);
        }
    }
    let at = floats(&golden["map_at"]);
    let y = gtm
        .map_to_data(&DMatrix::from_row_slice(1, 2, &at))
        .unwrap();
    for (j, v) in floats(&golden["map_value_first5"]).iter().enumerate() {
        assert!((y[(0, j)] - v).abs() < 1e-8 * v.abs().max(1.0), "y_{j}");
    }
}

#[test]
fn em_never_decreases_the_penalised_log_likelihood() {
    let seqs = anchor_sequences();
    for (k, m, s, lambda) in [(16, 4, 0.3, 0.1), (10, 3, 1.0, 1.0), (6, 5, 0.5, 0.01)] {
        let params = GtmParams {
            grid_size: k,
            rbf_grid_size: m,
            rbf_width_factor: s,
            regularisation: lambda,
            tol: 0.0,
            max_iterations: 40,
            ..GtmParams::default()
        };
        let gtm = Gtm::fit(&seqs, &params).unwrap();
        assert_eq!(gtm.penalised_history().len(), gtm.iterations() + 1);
        assert_non_decreasing(gtm.penalised_history(), 1e-9, "penalised log-likelihood");
    }
}

#[test]
fn em_without_regularisation_never_decreases_the_log_likelihood() {
    let seqs = anchor_sequences();
    let params = GtmParams {
        grid_size: 8,
        regularisation: 0.0,
        max_iterations: 50,
        ..GtmParams::default()
    };
    let gtm = Gtm::fit(&seqs, &params).unwrap();
    assert_non_decreasing(gtm.log_likelihood_history(), 1e-9, "log-likelihood");
    let golden = floats(&models_reference()["gtm_lambda0_k8"]["loglik_history"]);
    assert_eq!(gtm.log_likelihood_history().len(), golden.len());
    let last = *golden.last().unwrap();
    assert!((gtm.log_likelihood_history().last().unwrap() - last).abs() < 1e-7 * last.abs());
}

#[test]
fn responsibilities_are_stable_distributions() {
    // Scaling the data by 1e3 makes β‖y − c‖² huge: exp would underflow without log-sum-exp.
    let seqs = anchor_sequences();
    let big = Sequences::from_stacked(seqs.y() * 1e3, seqs.lengths().to_vec()).unwrap();
    for s in [&seqs, &big] {
        let gtm = Gtm::fit(
            s,
            &GtmParams {
                max_iterations: 30,
                ..GtmParams::default()
            },
        )
        .unwrap();
        let r = gtm.responsibilities();
        assert_eq!(r.shape(), (99, 256));
        for i in 0..r.nrows() {
            assert!((r.row(i).sum() - 1.0).abs() < 1e-12);
            assert!(r.row(i).iter().all(|v| v.is_finite() && *v >= 0.0));
        }
        let z = gtm.latent_points();
        assert!(z.iter().all(|v| v.is_finite() && v.abs() <= 1.0 + 1e-12));
        // Latent mean = Rᵀ-weighted nodes.
        let zm = r * gtm.nodes();
        assert!((zm - z).abs().max() < 1e-12);
        assert!(gtm.log_likelihood_history().iter().all(|v| v.is_finite()));
    }
}

#[test]
fn mapping_is_continuous_and_agrees_with_the_mixture_centres() {
    let seqs = anchor_sequences();
    let gtm = Gtm::fit(&seqs, &GtmParams::default()).unwrap();
    assert_eq!(gtm.method(), Method::Gtm);
    assert_eq!((gtm.latent_dim(), gtm.data_dim()), (2, 57));
    // At the grid nodes the mapping gives Φ W.
    let centres = gtm.basis(gtm.nodes()) * gtm.weights();
    assert!(
        (gtm.map_to_data(gtm.nodes()).unwrap() - centres)
            .abs()
            .max()
            < 1e-12
    );
    // Between nodes: Lipschitz-continuous, ‖f(x + h) − f(x)‖ = O(h).
    let x = DMatrix::from_row_slice(1, 2, &[0.137, -0.291]);
    let f0 = gtm.map_to_data(&x).unwrap();
    let mut prev = f64::INFINITY;
    for h in [1e-2, 1e-3, 1e-4] {
        let xh = x.add_scalar(h);
        let d = (gtm.map_to_data(&xh).unwrap() - &f0).norm() / h;
        assert!(d.is_finite());
        if prev.is_finite() {
            assert!(
                (d - prev).abs() < 0.1 * prev.max(1.0),
                "difference quotient {d} vs {prev}"
            );
        }
        prev = d;
    }
    let var = gtm.predictive_variance(&x).unwrap().unwrap();
    assert!((var[0] - 1.0 / gtm.beta()).abs() < 1e-15);
    // Projection of the training data reproduces the stored latent points.
    let (_, z) = gtm.posterior(seqs.y()).unwrap();
    assert!((z - gtm.latent_points()).abs().max() < 1e-12);
}

#[test]
fn mode_positions_are_grid_nodes() {
    let seqs = anchor_sequences();
    let gtm = Gtm::fit(
        &seqs,
        &GtmParams {
            latent_position: GtmLatentPosition::Mode,
            ..GtmParams::default()
        },
    )
    .unwrap();
    for i in 0..99 {
        let z = gtm.latent_points().row(i);
        let on_grid = (0..gtm.nodes().nrows()).any(|k| (gtm.nodes().row(k) - z).norm() == 0.0);
        assert!(on_grid);
        let kmax = gtm.responsibilities().row(i).transpose().imax();
        assert_eq!(gtm.nodes().row(kmax), z);
    }
}

#[test]
fn invalid_parameters_are_rejected() {
    let seqs = anchor_sequences();
    let bad = [
        GtmParams {
            grid_size: 1,
            ..Default::default()
        },
        GtmParams {
            rbf_grid_size: 0,
            ..Default::default()
        },
        GtmParams {
            rbf_width_factor: 0.0,
            ..Default::default()
        },
        GtmParams {
            regularisation: -1.0,
            ..Default::default()
        },
        GtmParams {
            tol: f64::NAN,
            ..Default::default()
        },
        GtmParams {
            converged_after: 0,
            ..Default::default()
        },
    ];
    for p in bad {
        assert!(matches!(
            Gtm::fit(&seqs, &p),
            Err(LatentError::InvalidParameter { model: "gtm", .. })
        ));
    }
    let gtm = Gtm::fit(
        &seqs,
        &GtmParams {
            max_iterations: 2,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(gtm.termination(), StopReason::MaxIterations);
    assert!(matches!(
        gtm.posterior(&DMatrix::zeros(1, 3)),
        Err(LatentError::Shape { .. })
    ));
}

#[test]
fn defaults_serde_and_determinism() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Gtm>();
    let d = GtmParams::default();
    assert_eq!(
        (
            d.grid_size,
            d.rbf_grid_size,
            d.max_iterations,
            d.converged_after
        ),
        (16, 4, 200, 4)
    );
    assert_eq!(
        (d.rbf_width_factor, d.regularisation, d.tol),
        (0.3, 0.1, 1e-4)
    );
    let seqs = anchor_sequences();
    let params = GtmParams {
        max_iterations: 10,
        ..GtmParams::default()
    };
    let a = Gtm::fit(&seqs, &params).unwrap();
    let b = Gtm::fit(&seqs, &params).unwrap();
    assert_eq!(a, b);
    let js = serde_json::to_string(&a).unwrap();
    let back: Gtm = serde_json::from_str(&js).unwrap();
    assert_eq!(back.params(), a.params());
    assert!((back.latent_points() - a.latent_points()).abs().max() < 1e-14);
    let z = DMatrix::from_row_slice(1, 2, &[0.5, 0.25]);
    assert!(
        (back.map_to_data(&z).unwrap() - a.map_to_data(&z).unwrap())
            .abs()
            .max()
            < 1e-12
    );
    let pj = serde_json::to_string(&params).unwrap();
    assert_eq!(serde_json::from_str::<GtmParams>(&pj).unwrap(), params);
}
