//! Determinism: a seed fixes every random choice, and results do not depend on the number of
//! threads. The same fits run inside rayon pools of 1 and of 2 threads must give bitwise
//! identical serialised models (GPLVM and SS-GPLVM on the three training punches) and
//! identical Table II rows (`experiments::punch::table2` on a reduced configuration). Needs the
//! `parallel` feature (the thread pools are rayon's).
#![cfg(feature = "parallel")]

use latent_dmp::experiments::Counter;
use latent_dmp::experiments::punch::{PunchConfig, PunchData, load_training, table2};
use latent_dmp::experiments::results::Table2Row;
use latent_dmp::init::Init;
use latent_dmp::latent::Method;
use latent_dmp::latent::fit::{AnyModel, FitSpec, fit};
use std::sync::OnceLock;

fn punches() -> &'static PunchData {
    static DATA: OnceLock<PunchData> = OnceLock::new();
    DATA.get_or_init(|| {
        load_training(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"), 33)
            .expect("vendored punches load")
    })
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

fn fit_json(spec: &FitSpec) -> String {
    let model = fit(spec, &punches().seqs, None).expect("fit");
    serde_json::to_string(&model).expect("serialise")
}

fn assert_thread_independent(spec: FitSpec) {
    let one = in_pool(1, || fit_json(&spec));
    let two = in_pool(2, || fit_json(&spec));
    assert!(
        one == two,
        "{:?}/{:?}: serialised models differ between 1 and 2 threads",
        spec.method,
        spec.init
    );
    // Same seed, same pool: the same bytes again (no hidden global state).
    assert_eq!(one, in_pool(2, || fit_json(&spec)));
    // The fit really ran: the optimiser moved away from the start.
    let model: AnyModel = serde_json::from_str(&one).expect("decode");
    let report = model.as_gplvm().expect("a GPLVM-family model").report();
    assert!(report.iterations > 10, "{report:?}");
    assert!(report.objective < report.initial_objective, "{report:?}");
}

#[test]
fn gplvm_fit_is_bitwise_identical_across_thread_counts() {
    assert_thread_independent(FitSpec {
        method: Method::Gplvm,
        init: Init::Pca,
        max_iterations: 200,
        seed: 7,
        ..FitSpec::default()
    });
}

#[test]
fn ss_gplvm_fit_is_bitwise_identical_across_thread_counts() {
    assert_thread_independent(FitSpec {
        method: Method::SsGplvm,
        init: Init::Random,
        max_iterations: 200,
        seed: 11,
        ..FitSpec::default()
    });
}

#[test]
fn different_seeds_give_different_random_fits() {
    // The seed is really used: a random initialisation with another seed changes the model.
    let spec = FitSpec {
        method: Method::SsGplvm,
        init: Init::Random,
        max_iterations: 20,
        seed: 11,
        ..FitSpec::default()
    };
    let other = FitSpec {
        seed: 12,
        ..spec.clone()
    };
    assert_ne!(fit_json(&spec), fit_json(&other));
}

fn table2_rows(cfg: &PunchConfig) -> Vec<Table2Row> {
    table2(punches(), cfg, &Counter::default())
        .expect("table2")
        .iter()
        .map(|f| f.row().expect("row"))
        .collect()
}

#[test]
fn table2_rows_are_identical_across_thread_counts() {
    let cfg = PunchConfig {
        methods: vec![Method::Gplvm, Method::SsGplvm],
        inits: vec![Init::Lines, Init::Random],
        max_iterations: 40,
        ..PunchConfig::default()
    };
    let one = in_pool(1, || table2_rows(&cfg));
    let two = in_pool(2, || table2_rows(&cfg));
    // joint, PCA 2, PCA 10, then 2 methods × 2 inits
    assert_eq!(one.len(), 7);
    for (a, b) in one.iter().zip(&two) {
        // Bitwise: compare the serialised rows (shortest round-trip floats).
        assert_eq!(
            serde_json::to_string(a).unwrap(),
            serde_json::to_string(b).unwrap(),
            "{}/{}",
            a.method,
            a.init
        );
    }
    assert!(one.iter().all(|r| r.e_m_js_mean.is_finite()));
}
