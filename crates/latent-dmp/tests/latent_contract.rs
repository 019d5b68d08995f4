//! The latent-model contract, checked for every model through `&dyn LatentModel`: wrong-shaped
//! and non-finite inputs of the mapping, the variance and the projection are typed errors
//! (`LatentError::Shape`, `LatentError::NonFinite`), never a panic or an empty result; the
//! buffered and allocating mappings agree; the fit report is consistent with the model.

use latent_dmp::Sequences;
use latent_dmp::latent::fit::{AnyModel, FitSpec, fit};
use latent_dmp::latent::{LatentError, LatentModel, MapWorkspace, Method, ProjectionOptions};
use nalgebra::DMatrix;

/// Three 12-frame demonstrations of a 4-D movement.
fn demos() -> Sequences {
    let y = DMatrix::from_fn(36, 4, |i, j| {
        let (s, t) = ((i / 12) as f64, (i % 12) as f64 / 11.0);
        (1.0 + 0.3 * s) * (2.0 * t + 0.7 * j as f64).sin() + 0.1 * s * j as f64
    });
    Sequences::from_stacked(y, vec![12, 12, 12]).unwrap()
}

/// One fitted model of every method, and the sparse variants.
fn models() -> Vec<(String, AnyModel)> {
    let seqs = demos();
    let mut out = Vec::new();
    for method in Method::ALL {
        let spec = FitSpec {
            method,
            max_iterations: 15,
            ..FitSpec::default()
        };
        out.push((method.name().to_string(), fit(&spec, &seqs, None).unwrap()));
    }
    for method in [Method::Gplvm, Method::SsGplvm] {
        let spec = FitSpec {
            method,
            max_iterations: 15,
            inducing_points: Some(8),
            ..FitSpec::default()
        };
        out.push((format!("sparse {method}"), fit(&spec, &seqs, None).unwrap()));
    }
    out
}

fn is_shape<T: std::fmt::Debug>(r: Result<T, LatentError>) -> bool {
    matches!(r, Err(LatentError::Shape { .. }))
}

fn is_non_finite<T: std::fmt::Debug>(r: Result<T, LatentError>) -> bool {
    matches!(r, Err(LatentError::NonFinite { .. }))
}

#[test]
fn wrong_shaped_and_non_finite_inputs_are_typed_errors_for_every_model() {
    let opts = ProjectionOptions {
        iterations: 5,
        ..ProjectionOptions::default()
    };
    for (name, any) in models() {
        let m: &dyn LatentModel = &any;
        let (q, d) = (m.latent_dim(), m.data_dim());
        assert_eq!(d, 4, "{name}");
        let wrong_z = DMatrix::zeros(3, q + 1);
        let mut nan_z = DMatrix::zeros(3, q);
        nan_z[(1, q - 1)] = f64::NAN;
        let mut inf_z = DMatrix::zeros(2, q);
        inf_z[(0, 0)] = f64::INFINITY;
        let (mut out, mut work) = (DMatrix::zeros(0, 0), MapWorkspace::default());

        assert!(
            is_shape(m.map_to_data(&wrong_z)),
            "{name}: map_to_data shape"
        );
        assert!(
            is_non_finite(m.map_to_data(&nan_z)),
            "{name}: map_to_data NaN"
        );
        assert!(
            is_non_finite(m.map_to_data(&inf_z)),
            "{name}: map_to_data inf"
        );
        assert!(
            is_shape(m.map_into(&wrong_z, &mut out, &mut work)),
            "{name}: map_into shape"
        );
        assert!(
            is_non_finite(m.map_into(&nan_z, &mut out, &mut work)),
            "{name}: map_into NaN"
        );
        assert!(
            is_shape(m.predictive_variance(&wrong_z)),
            "{name}: variance shape"
        );
        assert!(
            is_non_finite(m.predictive_variance(&nan_z)),
            "{name}: variance NaN"
        );

        let wrong_y = DMatrix::zeros(2, d + 2);
        let mut nan_y = DMatrix::from_element(2, d, 0.5);
        nan_y[(0, 2)] = f64::NAN;
        assert!(
            is_shape(m.project(&wrong_y, &opts)),
            "{name}: project shape"
        );
        assert!(
            is_non_finite(m.project(&nan_y, &opts)),
            "{name}: project NaN"
        );
        // a wrong column count is an error even without rows
        assert!(
            is_shape(m.project(&DMatrix::zeros(0, d + 1), &opts)),
            "{name}"
        );
    }
}

#[test]
fn the_contract_holds_on_valid_inputs_for_every_model() {
    let seqs = demos();
    let opts = ProjectionOptions {
        iterations: 20,
        ..ProjectionOptions::default()
    };
    for (name, any) in models() {
        let m: &dyn LatentModel = &any;
        let z = m.latent_points().clone();
        assert_eq!(z.shape(), (seqs.n_points(), m.latent_dim()), "{name}");
        // the buffered mapping agrees with the allocating one and reuses its buffer
        let y = m.map_to_data(&z).unwrap();
        assert_eq!(y.shape(), (z.nrows(), m.data_dim()), "{name}");
        let (mut out, mut work) = (DMatrix::zeros(0, 0), MapWorkspace::default());
        m.map_into(&z, &mut out, &mut work).unwrap();
        assert!(
            (&out - &y).abs().max() <= 1e-10 * (1.0 + y.abs().max()),
            "{name}"
        );
        let ptr = out.as_ptr();
        m.map_into(&z, &mut out, &mut work).unwrap();
        assert_eq!(out.as_ptr(), ptr, "{name}: the buffer was replaced");
        // variance: one non-negative value per latent point where the model has one
        if let Some(v) = m.predictive_variance(&z).unwrap() {
            assert_eq!(v.len(), z.nrows(), "{name}");
            assert!(v.iter().all(|s| s.is_finite() && *s >= 0.0), "{name}");
        }
        // projection: one latent point per pose, a finite one
        let poses = seqs.y().rows(3, 2).into_owned();
        let zp = m.project(&poses, &opts).unwrap();
        assert_eq!(zp.shape(), (2, m.latent_dim()), "{name}");
        assert!(zp.iter().all(|v| v.is_finite()), "{name}");
        assert_ne!(m.projection_kind(), "none", "{name}");
        // fit report: iterative fits name why they stopped, closed-form fits report nothing
        let r = m.fit_report();
        match any.method() {
            Method::Joint | Method::Pca => {
                assert_eq!(r, Default::default(), "{name}");
            }
            _ => {
                assert!(r.stop.is_some() && r.objective.is_finite(), "{name}: {r:?}");
                assert!(!r.stop_name().is_empty(), "{name}");
            }
        }
        assert_eq!(
            m.sequence_template().is_some(),
            any.method() == Method::SsGplvm,
            "{name}"
        );
    }
}
