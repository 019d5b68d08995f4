//! The pipeline on the three training punches of CMU 13_17: fit, generate, save/load, task
//! regression and evaluation, checked by properties (reproduction of the demonstrations,
//! agreement with the generic mapping, recovery of a known modulation).

use latent_dmp::data::punches::Hand;
use latent_dmp::data::{FrameWindow, load_punch_set};
use latent_dmp::latent::LatentModel;
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::pipeline::{
    DemoSource, Demonstrations, EvaluateOptions, Generator, LatentDmpModel, LoadOptions, ModelMeta,
    PipelineError, Request, RequestParts, TASK_TOLERANCE, Target, TaskFunction, TaskMode, evaluate,
    load_demonstrations,
};
use std::path::PathBuf;
use std::sync::OnceLock;

fn data_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"))
}

fn source(windows: Vec<FrameWindow>) -> DemoSource {
    let d = data_dir();
    DemoSource::Amc {
        asf: Some(d.join("cmu/13.asf")),
        amc: d.join("cmu/13_17.amc"),
        segments: windows,
    }
}

fn training_windows() -> Vec<FrameWindow> {
    let set = load_punch_set(data_dir().join("punches.json")).unwrap();
    set.training.iter().map(|p| p.window).collect()
}

/// The three training punches, resampled to 33 frames.
fn training_demos() -> Demonstrations {
    let opts = LoadOptions {
        frames: Some(33),
        ..LoadOptions::default()
    };
    load_demonstrations(&source(training_windows()), &opts, None).unwrap()
}

fn model() -> &'static LatentDmpModel {
    static M: OnceLock<LatentDmpModel> = OnceLock::new();
    M.get_or_init(|| {
        let demos = training_demos();
        let (seqs, meta) = ModelMeta::from_demonstrations(demos, vec!["test".into()]);
        let spec = FitSpec {
            max_iterations: 60,
            seed: 3,
            ..FitSpec::default()
        };
        LatentDmpModel::fit(&seqs, &spec, meta, None).unwrap()
    })
}

#[test]
fn model_holds_demonstrations_and_task_values() {
    let m = model();
    assert_eq!(m.demos.len(), 3);
    assert_eq!(m.data_dim(), 59);
    assert_eq!(m.latent_dim(), 2);
    assert_eq!(m.frames(), Some(33));
    // Recorded punch windows at 60 Hz: 35, 29, 33 poses (data README).
    let rec: Vec<usize> = m.demos.iter().map(|d| d.meta.recorded_frames).collect();
    assert_eq!(rec, vec![35, 29, 33]);
    let h: Vec<f64> = m.demos.iter().map(|d| d.task_scalar().unwrap()).collect();
    // high > low > very low
    assert!(h[0] > h[1] && h[1] > h[2], "{h:?}");
    let reg = m.task.as_ref().expect("task regression");
    assert_eq!(reg.knots.len(), 3);
    assert!((m.demos[0].meta.duration - 69.0 / 120.0).abs() < 1e-12);
}

#[test]
fn generator_agrees_with_the_generic_mapping() {
    let m = model();
    let mut g = Generator::new(m, 33).unwrap();
    let r = &m.demos[2];
    let fast = g.generate(&r.z0, &r.g).unwrap().clone();
    let slow = m.latent.map_to_data(g.latent()).unwrap();
    let diff = (&fast - &slow).abs().max();
    assert!(diff < 1e-10, "{diff}");
}

#[test]
fn interpolation_endpoints_are_the_modulated_demonstrations() {
    let m = model();
    for (i, j) in [(0, 2), (1, 0)] {
        let a = m.generate(&Request::interpolate(i, j, 0.0), 33).unwrap();
        let b = m.generate(&Request::interpolate(j, i, 1.0), 33).unwrap();
        assert!((&a.joints - &b.joints).abs().max() < 1e-12);
        assert_eq!(a.z0, m.demos[i].z0);
        assert_eq!(a.g, m.demos[i].g);
        // The DMP starts and ends at the latent start and goal.
        let last = a.latent.nrows() - 1;
        for k in 0..2 {
            assert!((a.latent[(0, k)] - m.demos[i].z0[k]).abs() < 1e-12);
            assert!((a.latent[(last, k)] - m.demos[i].g[k]).abs() < 0.05);
        }
    }
    // Learned on demo 0: λ = 0 from demo 0 reproduces its latent trajectory closely.
    let a = m.generate(&Request::interpolate(0, 1, 0.0), 33).unwrap();
    let z0 = m.training.split_rows(m.latent.latent_points(), 0);
    let var = latent_dmp::eval::column_variance(m.latent.latent_points());
    let e = latent_dmp::eval::nmse_per_dim(&a.latent, &z0, &var, None).unwrap();
    let e = e.iter().sum::<f64>() / e.len() as f64;
    assert!(e < 1e-2, "latent reproduction nMSE {e}");
}

#[test]
fn tau_changes_the_duration_only() {
    let m = model();
    let a = m.generate(&Request::interpolate(0, 2, 0.5), 33).unwrap();
    let b = m
        .generate(&Request::interpolate(0, 2, 0.5).with_tau(2.0), 33)
        .unwrap();
    assert_eq!(a.joints, b.joints);
    assert!((a.duration - 2.0 * b.duration).abs() < 1e-12);
    let d = 0.5 * (m.demos[0].meta.duration + m.demos[2].meta.duration);
    assert!((a.duration - d).abs() < 1e-12);
    assert!((a.frame_time - d / 32.0).abs() < 1e-12);
}

#[test]
fn task_regression_reproduces_each_demonstration_and_orders_heights() {
    let m = model();
    let reg = m.task.as_ref().unwrap();
    for r in &m.demos {
        let v = r.task_scalar().unwrap();
        let p = reg.predict(&[v], false).unwrap();
        let (z0, g) = (p.z0, p.g);
        for k in 0..2 {
            assert!((z0[k] - r.z0[k]).abs() < 1e-12);
            assert!((g[k] - r.g[k]).abs() < 1e-12);
        }
    }
    let (lo, hi) = m.task.as_ref().unwrap().range();
    assert!(matches!(
        m.resolve(&Request::task(hi + 0.1)),
        Err(PipelineError::TaskOutOfRange { .. })
    ));
    assert!(m.resolve(&Request::task(lo - 0.1).extrapolating()).is_ok());
}

#[test]
fn interpolated_punch_height_lies_between_the_demonstrations() {
    let m = model();
    let g = m.generate(&Request::interpolate(0, 2, 0.5), 33).unwrap();
    let h = m.body.peak_hand_height(&g.joints, Hand::L).unwrap();
    let (h0, h2) = (
        m.demos[0].task_scalar().unwrap(),
        m.demos[2].task_scalar().unwrap(),
    );
    assert!(h < h0 && h > h2, "{h2} < {h} < {h0}");
}

#[test]
fn bad_requests_are_errors() {
    let m = model();
    assert!(matches!(
        m.generate(&Request::interpolate(0, 2, 1.5), 33),
        Err(PipelineError::LambdaOutOfRange { .. })
    ));
    assert!(
        m.generate(&Request::interpolate(0, 2, 1.5).extrapolating(), 33)
            .is_ok()
    );
    assert!(matches!(
        m.generate(&Request::interpolate(0, 7, 0.5), 33),
        Err(PipelineError::DemoIndex { index: 7, count: 3 })
    ));
    assert!(matches!(
        m.generate(&Request::explicit(vec![0.0], vec![0.0, 0.0]), 33),
        Err(PipelineError::Shape { .. })
    ));
    crate::common::assert_err_contains(
        m.generate(&Request::interpolate(0, 1, 0.5).with_tau(0.0), 33),
        "invalid tau = 0",
    );
    crate::common::assert_err_contains(
        m.generate(&Request::interpolate(0, 1, 0.5), 1),
        "invalid samples = 1",
    );
}

#[test]
fn json_round_trip_and_format_version() {
    let m = model();
    let text = m.to_json().unwrap();
    let back = LatentDmpModel::from_json(&text, "m.json").unwrap();
    let req = Request::interpolate(0, 2, 0.3);
    assert_eq!(
        m.generate(&req, 33).unwrap().joints,
        back.generate(&req, 33).unwrap().joints
    );
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["format_version"] = serde_json::json!(99);
    let e = LatentDmpModel::from_json(&v.to_string(), "old.json").unwrap_err();
    assert!(matches!(e, PipelineError::FormatVersion { .. }), "{e}");
    assert!(e.to_string().contains("old.json") && e.to_string().contains("99"));
    v.as_object_mut().unwrap().remove("format_version");
    let e = LatentDmpModel::from_json(&v.to_string(), "x.json").unwrap_err();
    assert!(e.to_string().contains("none"), "{e}");
    crate::common::assert_err_contains(
        LatentDmpModel::from_json("{", "y.json"),
        "not a JSON model file",
    );
}

/// Model files written when the punching hand was a top-level field (`"hand": "L"`, the task
/// map's function absent, or `"peak-wrist-height"` by name) load with the hand in the task
/// function; new files keep it there.
#[test]
fn old_model_files_fold_their_hand_into_the_task_function() {
    let m = model();
    let pwh = |hand| Some(TaskFunction::PeakWristHeight { hand });
    assert_eq!(m.measured_task_function(), pwh(Hand::L));
    let text = m.to_json().unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v.get("hand").is_none());
    assert_eq!(
        v["task"]["function"],
        serde_json::json!({"peak-wrist-height": {"hand": "L"}})
    );
    assert_eq!(
        LatentDmpModel::from_json(&text, "new.json")
            .unwrap()
            .measured_task_function(),
        pwh(Hand::L)
    );
    for (hand, function) in [
        ("L", None),
        ("R", None),
        ("R", Some(serde_json::json!("peak-wrist-height"))),
    ] {
        let mut old = v.clone();
        old["hand"] = serde_json::json!(hand);
        let task = old["task"].as_object_mut().unwrap();
        task.remove("function");
        if let Some(f) = function {
            task.insert("function".into(), f);
        }
        let back = LatentDmpModel::from_json(&old.to_string(), "old.json").unwrap();
        let hand: Hand = hand.parse().unwrap();
        assert_eq!(back.measured_task_function(), pwh(hand));
        assert_eq!(back.task_hand(), hand);
        let req = Request::interpolate(0, 2, 0.3);
        assert_eq!(
            m.generate(&req, 33).unwrap().joints,
            back.generate(&req, 33).unwrap().joints
        );
    }
    let mut bad = v.clone();
    bad["hand"] = serde_json::json!("X");
    crate::common::assert_err_contains(
        LatentDmpModel::from_json(&bad.to_string(), "bad.json"),
        "hand = \"X\"",
    );
}

#[test]
fn best_modulation_recovers_a_movement_of_the_model() {
    // A "new demonstration" generated by the model itself from known (z0, g): the best
    // modulation must find an equally good fit (nMSE ~ 0), the endpoint projection must be
    // close, and the copy baseline cannot be exact.
    let m = model();
    let z0 = vec![
        0.6 * m.demos[0].z0[0] + 0.4 * m.demos[1].z0[0],
        0.6 * m.demos[0].z0[1] + 0.4 * m.demos[1].z0[1],
    ];
    let g = vec![
        0.3 * m.demos[0].g[0] + 0.7 * m.demos[2].g[0],
        0.3 * m.demos[0].g[1] + 0.7 * m.demos[2].g[1],
    ];
    let target = m.generate(&Request::explicit(z0, g), 30).unwrap().joints;
    let mut demos = load_demonstrations(
        &source(vec![FrameWindow::new(3449, 3525).unwrap()]),
        &LoadOptions::default(),
        Some(m),
    )
    .unwrap();
    demos.seqs = latent_dmp::Sequences::new(&[target]).unwrap();
    let ev = evaluate(m, Some(&demos), &EvaluateOptions::default()).unwrap();
    let n = &ev.new[0];
    assert!(n.e_fit_js < 1e-6, "best modulation {}", n.e_fit_js);
    assert!(n.e_fit_js <= n.e_m_js);
    assert!(n.copy_nearest_js > 10.0 * n.e_fit_js);
    assert!(n.fit_point_rmse_cm.unwrap() < 0.5);
}

#[test]
fn evaluation_of_new_jabs_is_finite_and_consistent() {
    let m = model();
    let demos = load_demonstrations(
        &source(vec![
            FrameWindow::new(3449, 3525).unwrap(),
            FrameWindow::new(1172, 1241).unwrap(),
        ]),
        &LoadOptions::default(),
        Some(m),
    )
    .unwrap();
    let ev = evaluate(m, Some(&demos), &EvaluateOptions::default()).unwrap();
    assert!(ev.e_r.mean.is_finite() && ev.e_m_ls.mean.is_finite());
    assert_eq!(ev.new.len(), 2);
    for n in &ev.new {
        assert_eq!(n.projection, "gplvm-projection");
        for v in [
            n.e_m_js,
            n.e_fit_js,
            n.e_task_js.unwrap(),
            n.copy_nearest_js,
            n.joint_dmp_js,
            n.point_rmse_cm.unwrap(),
            n.fit_point_rmse_cm.unwrap(),
            n.copy_nearest_point_rmse_cm.unwrap(),
            n.task_peak_error_cm.unwrap(),
            n.task_realism.unwrap(),
            n.mean_demo_js.unwrap(),
            n.nearest_task_copy_js.unwrap(),
            n.blend_js.unwrap(),
            n.calibrated_blend_js.unwrap(),
            n.calibrated_blend_task_error_cm.unwrap(),
            n.joint_dmp_realism.unwrap(),
        ] {
            assert!(v.is_finite() && v >= 0.0, "{n:?}");
        }
        // the task-conditioned movement is the model's default request: calibrated to the
        // new jab's height when that lies inside the training range
        if !n.task_extrapolated {
            assert!(n.task_peak_error_cm.unwrap() < 0.5, "{n:?}");
        }
        // the optimum starts from the projection and from every training (z0, g)
        assert!(n.e_fit_js <= n.e_m_js + 1e-12);
        assert!(n.e_fit_js <= n.e_fit_translation_js.unwrap() + 1e-12);
    }
}

#[test]
fn segments_outside_the_recording_name_the_file() {
    let e = load_demonstrations(
        &source(vec![FrameWindow::new(4800, 4900).unwrap()]),
        &LoadOptions::default(),
        None,
    )
    .unwrap_err();
    let s = e.to_string();
    assert!(
        s.contains("13_17.amc") && s.contains("4800:4900") && s.contains("4840"),
        "{s}"
    );
}

#[test]
fn joint_pca_gtm_and_ukr_models_generate_and_evaluate_through_the_same_api() {
    use latent_dmp::latent::Method;
    let demos = training_demos();
    for method in [Method::Joint, Method::Pca, Method::Gtm, Method::Ukr] {
        let (seqs, meta) = ModelMeta::from_demonstrations(demos.clone(), vec![]);
        let spec = FitSpec {
            method,
            ..FitSpec::default()
        };
        let m = LatentDmpModel::fit(&seqs, &spec, meta, None).unwrap();
        let g = m.generate(&Request::interpolate(0, 2, 0.5), 33).unwrap();
        assert_eq!(g.joints.shape(), (33, 59));
        let new = load_demonstrations(
            &source(vec![FrameWindow::new(4423, 4477).unwrap()]),
            &LoadOptions::default(),
            Some(&m),
        )
        .unwrap();
        let ev = evaluate(
            &m,
            Some(&new),
            &EvaluateOptions {
                modulation_max_iterations: 20,
                ..EvaluateOptions::default()
            },
        )
        .unwrap();
        assert!(ev.new[0].e_fit_js <= ev.new[0].e_m_js + 1e-12);
        assert!(ev.new[0].e_m_js.is_finite(), "{method:?}");
        let expected = match method {
            Method::Joint => "identity",
            Method::Pca => "pca-projection",
            Method::Gtm => "gtm-posterior",
            Method::Ukr => "ukr-projection",
            _ => "gplvm-projection",
        };
        assert_eq!(ev.new[0].projection, expected);
        if method == Method::Joint {
            // joint space: the projection is the poses, and the model's DMP is the baseline
            assert_eq!(ev.new[0].projection, "identity");
            assert!((ev.new[0].e_m_js - ev.new[0].joint_dmp_js).abs() < 1e-9);
        }
    }
}

#[test]
fn sparse_ss_gplvm_fits_generates_and_evaluates_like_the_full_model() {
    use latent_dmp::latent::LatentError;
    use latent_dmp::latent::Method;
    use latent_dmp::latent::fit::AnyModel;
    let demos = training_demos();
    let (seqs, meta) = ModelMeta::from_demonstrations(demos.clone(), vec![]);
    let spec = FitSpec {
        max_iterations: 60,
        seed: 3,
        inducing_points: Some(30),
        ..FitSpec::default()
    };
    let m = LatentDmpModel::fit(&seqs, &spec, meta, None).unwrap();
    assert!(matches!(m.latent, AnyModel::SparseGplvm(_)));
    assert_eq!(m.latent.method(), Method::SsGplvm);
    assert_eq!(m.latent.latent_points().shape(), (99, 2));
    // the interpolated punch lies between the demonstrations, as with the full model
    let g = m.generate(&Request::interpolate(0, 2, 0.5), 33).unwrap();
    let h = m.body.peak_hand_height(&g.joints, Hand::L).unwrap();
    let (h0, h2) = (
        m.demos[0].task_scalar().unwrap(),
        m.demos[2].task_scalar().unwrap(),
    );
    assert!(h < h0 && h > h2, "{h2} < {h} < {h0}");
    // the generator's preallocated path agrees with the generic mapping
    let mut generator = Generator::new(&m, 33).unwrap();
    let fast = generator
        .generate(&m.demos[1].z0, &m.demos[2].g)
        .unwrap()
        .clone();
    let slow = m.latent.map_to_data(generator.latent()).unwrap();
    assert!((&fast - &slow).abs().max() < 1e-10);
    let back = LatentDmpModel::from_json(&m.to_json().unwrap(), "sparse.json").unwrap();
    assert_eq!(back.latent, m.latent);
    let new = load_demonstrations(
        &source(vec![FrameWindow::new(3449, 3525).unwrap()]),
        &LoadOptions::default(),
        Some(&m),
    )
    .unwrap();
    let ev = evaluate(&m, Some(&new), &EvaluateOptions::default()).unwrap();
    let n = &ev.new[0];
    assert_eq!(n.projection, "sparse-gplvm-projection");
    assert!(n.e_m_js.is_finite() && n.e_fit_js <= n.e_m_js + 1e-12);
    // the template's translations are candidates, as for the full SS-GPLVM
    assert!(n.e_fit_js <= n.e_fit_translation_js.unwrap() + 1e-12);

    // methods without a sparse form, and impossible inducing counts, are errors
    for (method, count) in [(Method::Gpdm, 30), (Method::Pca, 30), (Method::SsGplvm, 0)] {
        let (seqs, meta) = ModelMeta::from_demonstrations(demos.clone(), vec![]);
        let spec = FitSpec {
            method,
            max_iterations: 5,
            inducing_points: Some(count),
            ..FitSpec::default()
        };
        match LatentDmpModel::fit(&seqs, &spec, meta, None) {
            Err(PipelineError::Latent(LatentError::SparseUnavailable { method: m })) => {
                assert_eq!(m, method)
            }
            Err(PipelineError::Latent(LatentError::InvalidParameter { name, .. })) => {
                assert_eq!((name, count), ("inducing_points", 0))
            }
            other => panic!("{method:?} with {count}: {other:?}"),
        }
    }
    let (seqs, meta) = ModelMeta::from_demonstrations(demos, vec![]);
    let spec = FitSpec {
        max_iterations: 5,
        inducing_points: Some(100),
        ..FitSpec::default()
    };
    let e = LatentDmpModel::fit(&seqs, &spec, meta, None).unwrap_err();
    assert!(e.to_string().contains("inducing_points = 100"), "{e}");
}

/// Task values above the demonstrated range, with extrapolation: either a movement whose
/// measured peak height is the request (within 1 cm) and is reported as achieved, or a
/// refusal naming the range the model's movements reach; never the highest demonstration
/// passed off as the request.
#[test]
fn extrapolated_task_values_are_met_or_refused_with_the_reachable_range() {
    let m = model();
    let (lo, hi) = m.task.as_ref().unwrap().range();
    assert!(hi < 0.095, "demonstrated {lo} … {hi}");
    let highest = m.generate(&Request::interpolate(0, 2, 0.0), 33).unwrap();
    for h in [0.095, 0.1, 0.2, 5.0] {
        let req = Request::task(h).extrapolating();
        match m.generate(&req, 33) {
            Ok(g) => {
                let got = g.task_value.as_ref().unwrap().scalar().unwrap();
                let measured = m.body.peak_hand_height(&g.joints, m.task_hand()).unwrap();
                assert_eq!(
                    got, measured,
                    "h = {h}: the reported value is the measured one"
                );
                assert!((got - h).abs() <= TASK_TOLERANCE, "h = {h}: achieved {got}");
                assert_eq!(g.task_error(), Some((got - h).abs()));
                assert_ne!(
                    g.joints, highest.joints,
                    "h = {h}: the highest demonstration"
                );
                eprintln!("h = {h}: achieved {got:.4} m");
            }
            Err(PipelineError::TaskUnreachable {
                value,
                min,
                max,
                miss,
                ..
            }) => {
                assert_eq!(value, h);
                assert!(min <= max && min.is_finite() && max.is_finite());
                assert!(
                    h > max + TASK_TOLERANCE,
                    "h = {h} is refused but {max} is reached"
                );
                assert!(
                    (miss - (h - max)).abs() < 1e-9,
                    "miss {miss}, h - max {}",
                    h - max
                );
                // the same refusal from resolve, with the range in the message
                let e = m.resolve(&req).unwrap_err().to_string();
                assert!(
                    e.contains("cannot be reached") && e.contains(&format!("{max:.4}")),
                    "{e}"
                );
                eprintln!("h = {h}: refused, reachable {min:.4} … {max:.4} m");
            }
            Err(e) => panic!("h = {h}: {e}"),
        }
    }
    // far beyond any reach: refused
    assert!(matches!(
        m.generate(&Request::task(5.0).extrapolating(), 33),
        Err(PipelineError::TaskUnreachable { .. })
    ));
    // without extrapolation the range check comes first
    assert!(matches!(
        m.generate(&Request::task(0.2), 33),
        Err(PipelineError::TaskOutOfRange { .. })
    ));
}

/// `resolve` returns the start, goal and duration `generate` uses, for every request form,
/// and an explicit request of them generates the same movement.
#[test]
fn resolve_is_what_generate_uses_for_every_request_form() {
    let m = model();
    let (lo, hi) = m.task.as_ref().unwrap().range();
    let start = m
        .training
        .sequence(1)
        .row(0)
        .iter()
        .copied()
        .collect::<Vec<f64>>();
    let end = m
        .training
        .sequence(2)
        .row(32)
        .iter()
        .copied()
        .collect::<Vec<f64>>();
    let forms = [
        RequestParts {
            at: Some(vec![0.3]),
            ..RequestParts::default()
        },
        RequestParts {
            at: Some(vec![1.2]),
            between: Some((1, 2)),
            extrapolate: true,
            ..RequestParts::default()
        },
        RequestParts {
            z0: Some(m.demos[1].z0.clone()),
            goal: Some(m.demos[0].g.clone()),
            ..RequestParts::default()
        },
        RequestParts {
            start_pose: Some(start.clone()),
            goal_pose: Some(end.clone()),
            duration: Some(0.7),
            ..RequestParts::default()
        },
        RequestParts {
            z0: Some(m.demos[2].z0.clone()),
            goal_pose: Some(end),
            tau: Some(1.5),
            ..RequestParts::default()
        },
        RequestParts {
            task: Some((0.5 * (lo + hi)).into()),
            ..RequestParts::default()
        },
        RequestParts {
            hand_height: Some(0.05),
            tau: Some(0.8),
            ..RequestParts::default()
        },
        RequestParts {
            task: Some((lo - 0.01).into()),
            extrapolate: true,
            ..RequestParts::default()
        },
    ];
    for parts in forms {
        let what = format!("{parts:?}");
        let req = parts.build(m).unwrap();
        let (z0, g, duration) = m.resolve(&req).unwrap();
        for n in [33, 50] {
            let a = m.generate(&req, n).unwrap();
            assert_eq!((&a.z0, &a.g), (&z0, &g), "{what}");
            assert!((a.duration - duration).abs() <= 1e-12, "{what}");
            let explicit = RequestParts {
                z0: Some(z0.clone()),
                goal: Some(g.clone()),
                duration: Some(duration),
                ..RequestParts::default()
            }
            .build(m)
            .unwrap();
            let b = m.generate(&explicit, n).unwrap();
            assert!((&a.joints - &b.joints).abs().max() <= 1e-12, "{what}");
            assert!((a.duration - b.duration).abs() <= 1e-12, "{what}");
        }
    }
    // a task request: the calibrated start and goal, not the task map's
    let h = 0.05;
    let (z0, _, _) = m.resolve(&Request::task(h)).unwrap();
    let map = m.task.as_ref().unwrap().predict(&[h], false).unwrap();
    assert_ne!(z0, map.z0);
}

/// The 1 cm rule: a task request whose movement's measured value misses the request by more
/// than 1 cm is a `TaskMiss` (an error under `strict`) naming both values; one within 1 cm is
/// not. Served by the plain task map (what older model files do), the punches miss.
#[test]
fn task_misses_beyond_one_centimetre_are_reported() {
    let mut m = model().clone();
    m.task.as_mut().unwrap().mode = TaskMode::Interpolated;
    let (lo, hi) = m.task.as_ref().unwrap().range();
    let mut missed = 0;
    for k in 1..20 {
        let h = lo + (hi - lo) * k as f64 / 20.0;
        let g = m.generate(&Request::task(h), 33).unwrap();
        let e = g.task_error().unwrap();
        let got = g.task_value.as_ref().unwrap().scalar().unwrap();
        assert!((e - (got - h).abs()).abs() < 1e-15);
        match g.check_task(false).unwrap() {
            Some(miss) => {
                assert!(e > TASK_TOLERANCE);
                assert_eq!(
                    (miss.requested.scalar(), miss.achieved.scalar()),
                    (Some(h), Some(got))
                );
                let strict = g.check_task(true).unwrap_err();
                assert!(
                    matches!(strict, PipelineError::TaskMissed { .. }),
                    "{strict}"
                );
                let text = strict.to_string();
                assert!(
                    text.contains(&h.to_string()) && text.contains(&got.to_string()),
                    "{text}"
                );
                missed += 1;
            }
            None => {
                assert!(e <= TASK_TOLERANCE);
                assert!(g.check_task(true).unwrap().is_none());
            }
        }
    }
    eprintln!("interpolated task map: {missed} of 19 requests miss by more than 1 cm");
    assert!(missed > 0, "no request missed: the test checks nothing");
    // the calibrated model meets them all
    let c = model();
    for k in 1..20 {
        let h = lo + (hi - lo) * k as f64 / 20.0;
        assert!(
            c.generate(&Request::task(h), 33)
                .unwrap()
                .check_task(true)
                .unwrap()
                .is_none()
        );
    }
    // no task request, nothing to miss; the measured value is still reported
    let g = c.generate(&Request::interpolate(0, 2, 0.5), 33).unwrap();
    assert!(g.task_value.is_some() && g.requested_task.is_none());
    assert!(g.check_task(true).unwrap().is_none());
}

/// The request builder's rules, on the punch model (the messages are the command line's and
/// the Python package's).
#[test]
fn request_parts_that_do_not_go_together_are_refused() {
    let m = model();
    let z = Some(vec![0.0, 0.0]);
    let pose = Some(
        m.training
            .sequence(0)
            .row(0)
            .iter()
            .copied()
            .collect::<Vec<f64>>(),
    );
    let msg = |p: RequestParts| match p.requests(m) {
        Err(PipelineError::Request { reason }) => reason,
        other => panic!("{other:?}"),
    };
    assert!(msg(RequestParts::default()).starts_with("give exactly one of"));
    assert!(
        msg(RequestParts {
            at: Some(vec![0.5]),
            task: Some(0.05.into()),
            ..RequestParts::default()
        })
        .starts_with("give exactly one of")
    );
    assert!(
        msg(RequestParts {
            task: Some(0.05.into()),
            hand_height: Some(0.05),
            ..RequestParts::default()
        })
        .starts_with("give exactly one of")
    );
    assert_eq!(
        msg(RequestParts {
            z0: z.clone(),
            start_pose: pose.clone(),
            goal: z.clone(),
            ..RequestParts::default()
        }),
        "give z0 or start_pose, not both"
    );
    assert_eq!(
        msg(RequestParts {
            z0: z.clone(),
            ..RequestParts::default()
        }),
        "a start needs a goal: goal or goal_pose"
    );
    assert_eq!(
        msg(RequestParts {
            goal_pose: pose.clone(),
            ..RequestParts::default()
        }),
        "a goal needs a start: z0 or start_pose"
    );
    assert_eq!(
        msg(RequestParts {
            between: Some((0, 1)),
            task: Some(0.05.into()),
            ..RequestParts::default()
        }),
        "between (i, j) needs at (λ)"
    );
    assert!(
        msg(RequestParts {
            at: Some(vec![0.5]),
            duration: Some(1.0),
            ..RequestParts::default()
        })
        .starts_with("duration applies to a start and a goal")
    );
    assert_eq!(
        msg(RequestParts {
            at: Some(vec![]),
            ..RequestParts::default()
        }),
        "at: no λ given"
    );
    assert!(matches!(
        RequestParts {
            at: Some(vec![0.1, 0.2]),
            ..RequestParts::default()
        }
        .build(m),
        Err(PipelineError::Request { .. })
    ));
    // a non-positive duration is refused where the request is resolved
    let req = RequestParts {
        z0: z.clone(),
        goal: z.clone(),
        duration: Some(-1.0),
        ..RequestParts::default()
    }
    .build(m)
    .unwrap();
    assert!(matches!(
        m.resolve(&req),
        Err(PipelineError::Invalid {
            name: "duration",
            ..
        })
    ));
    // hand_height is the punch's task: on the punch model it is `task`
    let a = RequestParts {
        hand_height: Some(0.05),
        ..RequestParts::default()
    }
    .build(m)
    .unwrap();
    assert_eq!(a.target, Target::Task { value: 0.05.into() });
}

/// The allocation-free hand vectors (only the root–shoulder and root–wrist chains, straight
/// from the pose vector) equal the full forward kinematics through AMC frames, for both
/// hands, on the demonstrations and on poses perturbed by up to ±0.6 rad in every channel.
#[test]
fn chain_hand_vectors_equal_the_full_forward_kinematics() {
    let m = model();
    let y = m.training.sequence(0);
    let perturbed = nalgebra::DMatrix::from_fn(y.nrows(), y.ncols(), |i, j| {
        y[(i, j)] + 0.6 * ((i * 7 + j * 13) as f64).sin()
    });
    for poses in [&y, &perturbed] {
        for hand in [Hand::L, Hand::R] {
            let full = m.body.hand_vectors(poses, hand).unwrap();
            let mut seen = 0;
            m.body
                .for_each_hand_vector(poses, hand, |t, v| {
                    assert!(
                        (v - full[t]).norm() < 1e-12,
                        "{hand:?} frame {t}: {v} vs {}",
                        full[t]
                    );
                    seen += 1;
                })
                .unwrap();
            assert_eq!(seen, poses.nrows());
        }
    }
    let mut bad = y.clone();
    bad[(3, 5)] = f64::NAN;
    let e = m
        .body
        .for_each_hand_vector(&bad, Hand::L, |_, _| {})
        .unwrap_err();
    assert!(e.to_string().contains("non-finite pose entry 5"), "{e}");
}
