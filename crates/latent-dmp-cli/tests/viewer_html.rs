//! The generated page without a browser: the scene is embedded as JSON that parses back to
//! the scene, nothing is loaded from the network, and hostile strings cannot end the script
//! element or inject markup.

use latent_dmp_cli::viewer::{
    Clip, LatentPlot, LatentTrack, LearningCurve, SCENE_ELEMENT_ID, SceneKind, ViewerError,
    ViewerScene, example_scene, frames_from_matrix, render_html,
};
use nalgebra::DMatrix;
use serde_json::Value;

const HOSTILE: &str = "</script><script>alert(1)</script><!-- & </SCRIPT > \u{2028}";

/// The text of the JSON scene element.
fn embedded_json(html: &str) -> &str {
    let open = format!("<script type=\"application/json\" id=\"{SCENE_ELEMENT_ID}\">");
    let start = html.find(&open).expect("scene element") + open.len();
    let end = start
        + html[start..]
            .find("</script>")
            .expect("end of scene element");
    &html[start..end]
}

/// Equality of JSON values with numbers compared to a relative 1e-15 (serde_json's default
/// float parser may differ from the shortest round-trip representation in the last bit).
fn assert_json_close(a: &Value, b: &Value, path: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-15 * x.abs().max(y.abs()),
                "{path}: {x} != {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}: lengths");
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                assert_json_close(u, v, &format!("{path}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{path}: keys"
            );
            for (k, u) in x {
                assert_json_close(u, &y[k], &format!("{path}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

fn hostile_scene() -> ViewerScene {
    let mut scene = example_scene();
    scene.title = format!("title {HOSTILE}");
    scene.joint_names[0] = format!("joint {HOSTILE}");
    scene.clips[0].name = format!("clip {HOSTILE}");
    let latent = scene.latent.as_mut().unwrap();
    latent.labels[1] = format!("label {HOSTILE}");
    latent.trajectories[0].0 = format!("trajectory {HOSTILE}");
    scene
}

#[test]
fn page_embeds_the_scene_as_json() {
    let scene = example_scene();
    let html = render_html(&scene);
    let json = embedded_json(&html);
    let from_page: Value = serde_json::from_str(json).expect("embedded JSON parses");
    assert_json_close(&from_page, &serde_json::to_value(&scene).unwrap(), "scene");
    let back: ViewerScene = serde_json::from_str(json).expect("embedded JSON is a scene");
    assert_eq!(back.clips.len(), scene.clips.len());
    assert_eq!(back.clips[2].latent_track, Some(LatentTrack::Trajectory(0)));
    assert_eq!(back.kind, SceneKind::Skeleton);
}

#[test]
fn page_loads_nothing_from_outside() {
    let html = render_html(&example_scene());
    for needle in [
        "http://", "https://", "//cdn", "src=", "href=", "url(", "@import",
    ] {
        assert!(!html.contains(needle), "page contains {needle:?}");
    }
    assert!(html.contains("Content-Security-Policy\" content=\"default-src 'none';"));
    assert_eq!(
        html.matches("<script").count(),
        2,
        "one data and one code element"
    );
    assert!(html.contains("<canvas id=\"view3d\""));
    assert!(html.contains("<canvas id=\"latent\""));
}

#[test]
fn hostile_strings_stay_inside_the_json() {
    let scene = hostile_scene();
    let html = render_html(&scene);
    let lower = html.to_ascii_lowercase();
    // Only the two script elements the page itself emits open or close.
    assert_eq!(lower.matches("<script").count(), 2);
    assert_eq!(lower.matches("</script").count(), 2);
    assert!(!html.contains("<!--"));
    let json = embedded_json(&html);
    for raw in ['<', '>', '&', '\u{2028}'] {
        assert!(!json.contains(raw), "raw {raw:?} in the embedded JSON");
    }
    // The title is HTML-escaped where it appears as markup.
    assert!(html.contains("<title>title &lt;/script&gt;&lt;script&gt;alert(1)"));
    // And every string comes back intact from the JSON.
    let back: ViewerScene = serde_json::from_str(embedded_json(&html)).unwrap();
    assert_eq!(back.title, scene.title);
    assert_eq!(back.joint_names[0], scene.joint_names[0]);
    assert_eq!(back.clips[0].name, scene.clips[0].name);
    let (a, b) = (back.latent.unwrap(), scene.latent.unwrap());
    assert_eq!(a.labels, b.labels);
    assert_eq!(a.trajectories[0].0, b.trajectories[0].0);
}

#[test]
fn rendering_is_deterministic() {
    assert_eq!(render_html(&example_scene()), render_html(&example_scene()));
}

#[test]
fn non_finite_positions_render_as_null_and_fail_validation() {
    let mut scene = example_scene();
    scene.clips[1].frames[3][5] = [f64::NAN, 0.0, f64::INFINITY];
    let html = render_html(&scene);
    assert!(embedded_json(&html).contains("[null,0.0,null]"));
    let error = scene.validate().unwrap_err();
    assert!(
        matches!(
            &error,
            ViewerError::NonFinitePosition { clip, frame: 3, joint: 5, value }
                if clip == "low jab" && value.is_nan()
        ),
        "{error:?}"
    );
}

#[test]
fn validation_reports_each_inconsistency() {
    assert_eq!(example_scene().validate(), Ok(()));

    let check = |edit: &dyn Fn(&mut ViewerScene), expected: &dyn Fn(&ViewerError) -> bool| {
        let mut scene = example_scene();
        edit(&mut scene);
        let error = scene.validate().expect_err("invalid scene");
        assert!(expected(&error), "unexpected error {error:?}");
        assert!(!error.to_string().is_empty());
    };
    check(&|s| s.bones.push((0, 16)), &|e| {
        matches!(
            e,
            ViewerError::BoneOutOfRange {
                bone: 15,
                to: 16,
                joints: 16,
                ..
            }
        )
    });
    check(
        &|s| {
            s.clips[2].frames[7].pop();
        },
        &|e| matches!(e, ViewerError::JointCount { frame: 7, expected: 16, found: 15, clip } if clip.contains("0.25")),
    );
    check(
        &|s| s.clips[0].fps = 0.0,
        &|e| matches!(e, ViewerError::FrameRate { fps, .. } if *fps == 0.0),
    );
    check(
        &|s| s.clips[0].frames.clear(),
        &|e| matches!(e, ViewerError::EmptyClip { clip } if clip == "high jab"),
    );
    check(&|s| s.clips[3].lambda = Some(f64::NAN), &|e| {
        matches!(e, ViewerError::NonFiniteLambda { .. })
    });
    check(
        &|s| s.clips[0].group = "demo".into(),
        &|e| matches!(e, ViewerError::UnknownGroup { group, .. } if group == "demo"),
    );
    check(
        &|s| s.clips[0].latent_track = Some(LatentTrack::Sequence(2)),
        &|e| {
            matches!(
                e,
                ViewerError::LatentTrackOutOfRange {
                    track: LatentTrack::Sequence(2),
                    ..
                }
            )
        },
    );
    check(
        &|s| s.clips[2].latent_track = Some(LatentTrack::Trajectory(3)),
        &|e| matches!(e, ViewerError::LatentTrackOutOfRange { .. }),
    );
    check(
        &|s| {
            s.latent.as_mut().unwrap().sequence.pop();
        },
        &|e| {
            matches!(
                e,
                ViewerError::LatentSequenceLength {
                    points: 80,
                    sequence: 79
                }
            )
        },
    );
    check(
        &|s| {
            s.latent.as_mut().unwrap().labels.pop();
        },
        &|e| {
            matches!(
                e,
                ViewerError::LatentLabelMissing {
                    point: 40,
                    sequence: 1,
                    labels: 1
                }
            )
        },
    );
    check(
        &|s| s.latent.as_mut().unwrap().points[9] = [0.0, f64::NAN],
        &|e| matches!(e, ViewerError::NonFiniteLatent { what, index: 9 } if what == "points"),
    );
    check(
        &|s| s.latent.as_mut().unwrap().trajectories[1].1[4] = [f64::INFINITY, 0.0],
        &|e| matches!(e, ViewerError::NonFiniteLatent { index: 4, .. }),
    );
}

#[test]
fn matrix_helpers_keep_rows_and_columns() {
    let m = DMatrix::from_fn(4, 9, |r, c| (10 * r + c) as f64);
    let frames = frames_from_matrix(&m).unwrap();
    assert_eq!(frames.len(), 4);
    assert_eq!(frames[2][1], [23.0, 24.0, 25.0]);
    assert_eq!(
        frames_from_matrix(&DMatrix::zeros(2, 4)),
        Err(ViewerError::FlatColumns { columns: 4 })
    );

    let x = DMatrix::from_fn(5, 3, |r, c| (r + 10 * c) as f64);
    let plot = LatentPlot::from_sequences(&x, &[2, 3], vec![]).with_trajectory("t", &x);
    assert_eq!(plot.sequence, vec![0, 0, 1, 1, 1]);
    assert_eq!(plot.points[4], [4.0, 14.0]);
    assert_eq!(plot.trajectories[0].1.len(), 5);
    let scene = ViewerScene::new("s", SceneKind::Arm, vec![(0, 1), (1, 2)])
        .with_clip(Clip::demonstration("m", 10.0, frames))
        .with_latent(plot);
    assert_eq!(scene.validate(), Ok(()));
}

#[test]
fn scene_round_trips_through_serde() {
    let scene = example_scene();
    let text = serde_json::to_string(&scene).unwrap();
    let back: ViewerScene = serde_json::from_str(&text).unwrap();
    assert_json_close(
        &serde_json::to_value(&back).unwrap(),
        &serde_json::to_value(&scene).unwrap(),
        "scene",
    );
    // A clip without a latent link deserialises from JSON that omits the field.
    let clip: Clip = serde_json::from_str(
        r#"{"name":"a","group":"generated","lambda":0.5,"fps":30.0,"frames":[[[0.0,1.0,2.0]]]}"#,
    )
    .unwrap();
    assert_eq!(clip.latent_track, None);
    assert_eq!(clip.lambda, Some(0.5));
}

#[test]
fn rounding_bounds_the_error_and_shortens_the_page() {
    let scene = example_scene();
    let rounded = scene.clone().rounded(4);
    let mut worst = 0.0f64;
    for (a, b) in scene.clips.iter().zip(&rounded.clips) {
        assert_eq!(a.fps, b.fps);
        for (p, q) in a.frames.iter().flatten().zip(b.frames.iter().flatten()) {
            for k in 0..3 {
                worst = worst.max((p[k] - q[k]).abs());
            }
        }
    }
    assert!(worst <= 0.5e-4 + 1e-12, "rounding error {worst}");
    let (full, short) = (render_html(&scene).len(), render_html(&rounded).len());
    assert!(short < full, "{short} >= {full}");
    assert_eq!(rounded.validate(), Ok(()));
}

#[test]
fn learning_curve_is_validated_embedded_and_not_rounded() {
    let curve = LearningCurve::new(
        "via-point",
        "distance",
        &[(0, 0.123456789, Some(1.5e-7)), (8, 0.01, None)],
    );
    let scene = example_scene().with_curve(curve.clone()).rounded(4);
    assert_eq!(scene.curve.as_ref(), Some(&curve));
    assert_eq!(scene.validate(), Ok(()));
    let back: ViewerScene = serde_json::from_str(embedded_json(&render_html(&scene))).unwrap();
    assert_eq!(back.curve, Some(curve.clone()));
    // a scene without a curve omits the field
    assert!(!embedded_json(&render_html(&example_scene())).contains("\"curve\""));

    let with = |points: &[(usize, f64, Option<f64>)]| {
        example_scene()
            .with_curve(LearningCurve::new("t", "", points))
            .validate()
    };
    assert_eq!(
        with(&[]),
        Err(ViewerError::EmptyCurve { title: "t".into() })
    );
    assert!(matches!(
        with(&[(0, 1.0, None), (4, f64::INFINITY, None)]),
        Err(ViewerError::CurvePoint {
            index: 1,
            what: "cost",
            ..
        })
    ));
    assert!(matches!(
        with(&[(0, 1.0, Some(f64::NAN))]),
        Err(ViewerError::CurvePoint {
            index: 0,
            what: "task error",
            ..
        })
    ));
    let e = with(&[(8, 1.0, None), (4, 0.5, None)]).unwrap_err();
    assert!(
        matches!(e, ViewerError::CurvePoint { index: 1, what: "rollouts", value, .. } if value == 4.0),
        "{e:?}"
    );
    assert!(e.to_string().contains("rollouts 4"), "{e}");
}
