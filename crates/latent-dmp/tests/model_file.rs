//! The model file: a saved model round-trips, and a file of the layout before
//! `provenance.fit` (the stop reason, objective and collapse flag as loose provenance
//! fields) still loads, with the latent model's own report.

use latent_dmp::Sequences;
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::latent::{LatentModel, StopReason};
use latent_dmp::pipeline::{LatentDmpModel, ModelMeta};
use nalgebra::DMatrix;

fn small_model() -> LatentDmpModel {
    let demos: Vec<DMatrix<f64>> = (0..3)
        .map(|s| {
            let a = 1.0 + 0.3 * s as f64;
            DMatrix::from_fn(12, 3, |i, j| a * ((i as f64 / 11.0) * 2.0 + j as f64).sin())
        })
        .collect();
    let seqs = Sequences::new(&demos).unwrap();
    let spec = FitSpec {
        max_iterations: 8,
        ..FitSpec::default()
    };
    LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap()
}

#[test]
fn a_saved_model_round_trips_with_its_fit_report() {
    let model = small_model();
    let report = model.fit_report().clone();
    assert_eq!(report.stop, Some(StopReason::MaxIterations));
    assert_eq!(report.iterations, 8);
    assert!(report.objective.is_finite() && report.objective != 0.0);
    assert_eq!(report, model.latent.fit_report());
    let json = model.to_json().unwrap();
    let back = LatentDmpModel::from_json(&json, "model.json").unwrap();
    assert_eq!(back.fit_report(), &report);
    assert_eq!(back.provenance, model.provenance);
    assert_eq!(back.to_json().unwrap(), json);
}

#[test]
fn a_model_file_of_the_earlier_layout_loads_with_the_latent_models_report() {
    let model = small_model();
    let mut value: serde_json::Value = serde_json::from_str(&model.to_json().unwrap()).unwrap();
    let provenance = value["provenance"].as_object_mut().unwrap();
    assert!(provenance.remove("fit").is_some());
    // The earlier layout: the report's parts as loose provenance fields.
    provenance.insert("stop_reason".into(), "MaxIterations".into());
    provenance.insert("objective".into(), model.fit_report().objective.into());
    provenance.insert("collapsed".into(), false.into());
    let old = serde_json::to_string(&value).unwrap();
    assert!(old.contains(r#""stop_reason":"MaxIterations""#), "{old}");
    let back = LatentDmpModel::from_json(&old, "old-model.json").unwrap();
    assert_eq!(back.fit_report(), model.fit_report());
    assert_eq!(back.provenance, model.provenance);
}

/// Files written before the iteration limit had one name still load, with the value in
/// `max_iterations`; what is written now uses the new name.
#[test]
fn old_spellings_of_the_iteration_limit_load() {
    use latent_dmp::latent::gplvm::GplvmParams;
    use latent_dmp::latent::gtm::GtmParams;
    use latent_dmp::latent::ukr::UkrParams;
    use latent_dmp::pipeline::EvaluateOptions;
    let spec: FitSpec = serde_json::from_str(r#"{"iterations": 17}"#).unwrap();
    assert_eq!(spec.max_iterations, 17);
    let gplvm: GplvmParams = with_old_name(GplvmParams::default(), "iterations", 23);
    assert_eq!(gplvm.max_iterations, 23);
    let ukr: UkrParams = with_old_name(UkrParams::default(), "max_iters", 5);
    assert_eq!(ukr.max_iterations, 5);
    let gtm: GtmParams = with_old_name(GtmParams::default(), "max_iter", 9);
    assert_eq!(gtm.max_iterations, 9);
    let opts: EvaluateOptions =
        serde_json::from_str(r#"{"fit_iterations": 7, "fit_runs": 2}"#).unwrap();
    assert_eq!(
        (opts.modulation_max_iterations, opts.modulation_runs),
        (7, 2)
    );
}

/// `params` as written, then with its `max_iterations` (which must be written under that
/// name) renamed to `old` and set to `value`, read back.
fn with_old_name<T: serde::Serialize + serde::de::DeserializeOwned>(
    params: T,
    old: &str,
    value: u64,
) -> T {
    let mut json = serde_json::to_value(params).unwrap();
    let o = json.as_object_mut().unwrap();
    o.remove("max_iterations")
        .expect("written as max_iterations");
    o.insert(old.into(), value.into());
    serde_json::from_value(json).unwrap()
}
