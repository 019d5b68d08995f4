//! Hostile headers and structures: readers and model loaders reject them with a typed error,
//! without allocating what the header claims, overflowing, or recursing without bound
//! (regressions of the fuzzing findings, see docs/FUZZING.md), and every committed fuzz
//! corpus file replays without a panic.

use latent_dmp::data::bvh::BVH_MAX_DEPTH;
use latent_dmp::data::trajectory::parse_trajectory_csv;
use latent_dmp::data::trajectory::{NPY_MAX_HEADER, parse_trajectory_npy};
use latent_dmp::data::{DataError, parse_amc, parse_asf, parse_bvh};
use latent_dmp::dmp::{Dmp, DmpError, DmpParams};
use latent_dmp::latent::error::LatentError;
use latent_dmp::latent::fit::AnyModel;
use nalgebra::DMatrix;

/// An NPY v1 file with the given header dictionary and raw data bytes.
fn npy(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut h = dict.to_string();
    while !(10 + h.len() + 1).is_multiple_of(64) {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out.extend_from_slice(data);
    out
}

fn npy_reason(bytes: &[u8]) -> String {
    match parse_trajectory_npy(bytes, "x.npy") {
        Err(DataError::Npy { reason, .. }) => reason,
        other => panic!("expected an NPY error, got {other:?}"),
    }
}

#[test]
fn npy_header_shapes_cannot_overflow_or_allocate() {
    let f8 = 1.5f64.to_le_bytes();
    // product overflows u64
    let r = npy_reason(&npy(
        "{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296), }",
        &f8,
    ));
    assert!(r.contains("more values than memory"), "{r}");
    // product fits, but would be 2^62 values: no reservation, a count mismatch instead
    let r = npy_reason(&npy(
        "{'descr': '<f8', 'fortran_order': False, 'shape': (2147483648, 2147483648), }",
        &f8,
    ));
    assert!(!r.is_empty());
    // 10^12 frames claimed, one value present
    let r = npy_reason(&npy(
        "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000, 1), }",
        &f8,
    ));
    assert!(r.contains("truncated") || r.contains("expected"), "{r}");
    // the well-formed file still reads
    let ok = npy(
        "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 1), }",
        &f8,
    );
    assert_eq!(
        parse_trajectory_npy(&ok, "x.npy").unwrap(),
        DMatrix::from_element(1, 1, 1.5)
    );
}

#[test]
fn npy_header_length_and_nesting_are_bounded() {
    // v2 header announcing 4 GiB
    let mut b = b"\x93NUMPY\x02\x00".to_vec();
    b.extend_from_slice(&u32::MAX.to_le_bytes());
    b.extend_from_slice(b"{}");
    assert!(npy_reason(&b).contains("accepted"));
    // announced length beyond the file
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend_from_slice(&500u16.to_le_bytes());
    b.extend_from_slice(b"{'descr'");
    assert!(npy_reason(&b).contains("truncated header"));
    // a header longer than NumPy's limit
    let long = format!("{{'descr': '<f8', 'x': '{}'}}", "a".repeat(NPY_MAX_HEADER));
    let mut b = b"\x93NUMPY\x02\x00".to_vec();
    b.extend_from_slice(&(long.len() as u32).to_le_bytes());
    b.extend_from_slice(long.as_bytes());
    assert!(npy_reason(&b).contains("accepted"));
    // deep nesting inside the Python literal
    let deep = format!("{{'descr': {}'<f8'{}}}", "(".repeat(3000), ")".repeat(3000));
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend_from_slice(&(deep.len() as u16).to_le_bytes());
    b.extend_from_slice(deep.as_bytes());
    assert!(npy_reason(&b).contains("levels deep"));
    // short preambles
    assert!(npy_reason(b"\x93NUMPY\x02\x00\x01").contains("preamble"));
    assert!(npy_reason(b"\x93NUM").contains("magic"));
}

fn bvh_chain(depth: usize, frames: &str) -> String {
    let mut s = String::from(
        "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n",
    );
    for k in 1..=depth {
        s.push_str(&format!("JOINT j{k}\n{{\nOFFSET 0 1 0\n"));
    }
    s.push_str("End Site\n{\nOFFSET 0 1 0\n}\n");
    for _ in 0..=depth {
        s.push_str("}\n");
    }
    s.push_str(&format!("MOTION\nFrames: {frames}\nFrame Time: 0.01\n"));
    s
}

#[test]
fn bvh_frame_count_is_not_trusted() {
    // 10^12 frames claimed, one present: a frame-count error, no reservation
    let text = bvh_chain(0, "1000000000000") + "1 2 3\n";
    match parse_bvh(text.as_bytes(), "big.bvh") {
        Err(DataError::FrameNumber {
            expected, found, ..
        }) => assert_eq!((expected, found), (1_000_000_000_000, 1)),
        other => panic!("{other:?}"),
    }
    // frames × channels overflows usize
    let text = bvh_chain(0, &u64::MAX.to_string()) + "1 2 3\n";
    let e = parse_bvh(text.as_bytes(), "big.bvh").unwrap_err();
    assert!(matches!(e, DataError::Syntax { line: 12, .. }), "{e:?}");
}

#[test]
fn bvh_nesting_is_bounded() {
    let ok = bvh_chain(BVH_MAX_DEPTH, "1") + "0 0 0\n";
    let b = parse_bvh(ok.as_bytes(), "deep.bvh").unwrap();
    assert_eq!(b.joints.len(), BVH_MAX_DEPTH + 1);
    let text = bvh_chain(BVH_MAX_DEPTH + 1, "1") + "0 0 0\n";
    let e = parse_bvh(text.as_bytes(), "deeper.bvh").unwrap_err();
    assert!(e.to_string().contains("nested at most"), "{e}");
    // far deeper than any stack would take if recursed into
    let text = bvh_chain(200_000, "1");
    crate::common::assert_err_contains(
        parse_bvh(text.as_bytes(), "deepest.bvh"),
        "nested at most 256 deep",
    );
}

#[test]
fn json_matrix_shapes_cannot_overflow() {
    let e =
        AnyModel::from_json(r#"{"kind":"identity","y":[[],4294967296,4294967296]}"#).unwrap_err();
    assert!(matches!(e, LatentError::Format { .. }), "{e:?}");
    assert!(
        e.to_string().contains("y claims 4294967296 x 4294967296"),
        "{e}"
    );
    // exact length mismatch is nalgebra's own check
    let e = AnyModel::from_json(r#"{"kind":"identity","y":[[1.0],2,2]}"#).unwrap_err();
    assert!(e.to_string().contains("components"), "{e}");
    crate::common::assert_err_contains(AnyModel::from_json("{"), "EOF while parsing");

    let demo = DMatrix::from_fn(10, 2, |k, j| (k * (j + 1)) as f64);
    let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&dmp.to_json().unwrap()).unwrap();
    v["params"]["n_basis"] = serde_json::json!(1u64 << 63);
    v["weights"] = serde_json::json!([[], 1u64 << 63, 2]);
    let e = Dmp::from_json(&v.to_string()).unwrap_err();
    assert!(matches!(e, DmpError::Format { .. }), "{e:?}");
    assert!(e.to_string().contains("weights"), "{e}");
}

#[test]
fn asf_amc_csv_pathological_lines() {
    // long lines, odd bytes and truncations are errors, not panics
    let long = "x".repeat(1 << 16);
    crate::common::assert_err_contains(
        parse_asf(long.as_bytes(), "a.asf"),
        "a.asf:1: expected a section keyword",
    );
    crate::common::assert_err_contains(
        parse_asf(&b":root\n order \xff\n"[..], "a.asf"),
        "did not contain valid UTF-8",
    );
    crate::common::assert_err_contains(
        parse_trajectory_csv(&b"1,2\n\"3\n"[..], "a.csv"),
        "a.csv:2: row 2 has 1 values, expected 2",
    );
    let skel = latent_dmp::data::read_asf(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/bad_inputs/mini.asf"
    ))
    .unwrap();
    // the largest frame number the reader takes, then one that would overflow the sequence
    let e = parse_amc(
        &b"999999999999999999\nroot 0 0 0 0 0 0\n"[..],
        &skel,
        "a.amc",
    );
    crate::common::assert_err_contains(e, "is truncated: bone");
    crate::common::assert_err_contains(
        parse_amc(&b"9999999999999999999\n"[..], &skel, "a.amc"),
        "a.amc:1: expected a frame number",
    );
}

/// Every committed fuzz corpus file, through the reader of its target.
#[test]
fn fuzz_corpora_replay_without_panic() {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fuzz/corpus"));
    let Ok(dirs) = std::fs::read_dir(root) else {
        return;
    };
    let skel = latent_dmp::data::read_asf(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/cmu/13.asf"
    ))
    .unwrap();
    let mut replayed = 0;
    for dir in dirs {
        let dir = dir.unwrap().path();
        let target = dir.file_name().unwrap().to_string_lossy().to_string();
        for f in std::fs::read_dir(&dir).unwrap() {
            let bytes = std::fs::read(f.unwrap().path()).unwrap();
            let text = String::from_utf8_lossy(&bytes);
            match target.as_str() {
                "asf" => drop(parse_asf(&bytes[..], "f")),
                "amc" => drop(parse_amc(&bytes[..], &skel, "f")),
                "bvh" => drop(parse_bvh(&bytes[..], "f")),
                "csv" => drop(parse_trajectory_csv(&bytes[..], "f")),
                "npy" => drop(parse_trajectory_npy(&bytes, "f")),
                "dmp_json" => drop(Dmp::from_json(&text)),
                "model_json" => {
                    // A model that decodes maps its own latent points without panicking.
                    if let Ok(m) = AnyModel::from_json(&text) {
                        use latent_dmp::latent::LatentModel;
                        let z = m.latent_points().clone();
                        if let Ok(y) = m.map_to_data(&z) {
                            assert_eq!(y.ncols(), m.data_dim());
                        }
                        let _ = m.predictive_variance(&z);
                    }
                }
                "results_json" => drop(serde_json::from_str::<
                    latent_dmp::experiments::results::ReproduceResults,
                >(&text)),
                _ => continue,
            }
            replayed += 1;
        }
    }
    assert!(replayed > 0, "corpora present but nothing replayed");
}

/// Writes the generated seeds of the fuzz corpora (`fuzz/corpus/<target>/seed_*`): a BVH
/// converted from three CMU frames, small valid CSV/NPY trajectories, a learned DMP, one
/// small fitted model per method family and reproduction results with one Table II row.
/// Run with `cargo test --release -p latent-dmp --test robustness_readers -- --ignored`.
#[test]
#[ignore = "writes the fuzz seed corpora"]
fn write_fuzz_seeds() {
    use latent_dmp::data::{FkOptions, motion_to_bvh, read_amc, read_asf, write_bvh};
    use latent_dmp::experiments::results::{ReproduceResults, Table2Row};
    use latent_dmp::latent::Method;
    use latent_dmp::latent::fit::{FitSpec, fit};
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fuzz/corpus"));
    let put = |target: &str, name: &str, bytes: &[u8]| {
        let dir = root.join(target);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(format!("seed_{name}")), bytes).unwrap();
    };
    let cmu = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
    let skel = read_asf(format!("{cmu}13.asf")).unwrap();
    let m = read_amc(format!("{cmu}13_17.amc"), &skel)
        .unwrap()
        .window(2578, 2580)
        .unwrap();
    let bvh = motion_to_bvh(&skel, &m, 1.0 / 120.0, FkOptions::default()).unwrap();
    let mut text = Vec::new();
    write_bvh(&mut text, &bvh, "seed.bvh").unwrap();
    put("bvh", "13_17.bvh", &text);

    let y = DMatrix::from_fn(6, 3, |i, j| (i as f64 * 0.4 + j as f64).sin());
    let mut csv = Vec::new();
    let names: Vec<String> = ["q1", "q2", "q3"].map(String::from).to_vec();
    latent_dmp::data::trajectory::write_trajectory_csv_to(&mut csv, &y, Some(&names), "s").unwrap();
    put("csv", "header.csv", &csv);
    let mut npy = Vec::new();
    latent_dmp::data::trajectory::write_trajectory_npy_to(&mut npy, &y, "s").unwrap();
    put("npy", "c_order.npy", &npy);

    let dmp = Dmp::learn_uniform(
        &DmpParams {
            n_basis: 5,
            ..DmpParams::default()
        },
        1.0,
        &y,
    )
    .unwrap();
    put("dmp_json", "dmp.json", dmp.to_json().unwrap().as_bytes());

    let y = DMatrix::from_fn(16, 5, |i, j| {
        ((i % 8) as f64 * 0.37 * (j + 1) as f64 + j as f64).cos()
    });
    let seqs = latent_dmp::Sequences::from_stacked(y, vec![8, 8]).unwrap();
    for method in [
        Method::Joint,
        Method::Pca,
        Method::Gtm,
        Method::Ukr,
        Method::SsGplvm,
    ] {
        let spec = FitSpec {
            method,
            max_iterations: 5,
            ..FitSpec::default()
        };
        let model = fit(&spec, &seqs, None).unwrap();
        put(
            "model_json",
            method.name(),
            model.to_json().unwrap().as_bytes(),
        );
    }
    let sparse = FitSpec {
        method: Method::SsGplvm,
        max_iterations: 5,
        inducing_points: Some(4),
        ..FitSpec::default()
    };
    put(
        "model_json",
        "sparse-ss-gplvm",
        fit(&sparse, &seqs, None)
            .unwrap()
            .to_json()
            .unwrap()
            .as_bytes(),
    );

    let results = ReproduceResults {
        table2: vec![Table2Row {
            e_m_js_mean: 0.02,
            ..Table2Row::empty(
                latent_dmp::latent::Method::SsGplvm,
                latent_dmp::init::Init::Lines.into(),
            )
        }],
        ..ReproduceResults::default()
    };
    put(
        "results_json",
        "results.json",
        serde_json::to_string(&results).unwrap().as_bytes(),
    );
}

/// Model files whose parts parse but do not fit together (a hand-edited or truncated model):
/// for every method (and the sparse GPLVM and SS-GPLVM), every matrix of the file with its
/// last row or last column dropped
/// either is rejected with a typed error, or loads into a model that still maps its own
/// latent points to data space without panicking; for the models with several parts, the
/// mismatches are caught (at least one rejection naming the inconsistency).
#[test]
fn inconsistent_model_files_are_rejected() {
    use latent_dmp::Sequences;
    use latent_dmp::latent::fit::{FitSpec, fit};
    use latent_dmp::latent::{LatentModel, Method};
    let y = DMatrix::from_fn(24, 4, |i, j| {
        ((i % 12) as f64 * 0.3 + j as f64).sin() + (i / 12) as f64
    });
    let seqs = Sequences::from_stacked(y, vec![12, 12]).unwrap();
    let mut specs: Vec<FitSpec> = Method::ALL
        .into_iter()
        .map(|method| FitSpec {
            method,
            max_iterations: 5,
            ..FitSpec::default()
        })
        .collect();
    // the sparse variants
    for method in [Method::Gplvm, Method::SsGplvm] {
        specs.push(FitSpec {
            method,
            max_iterations: 5,
            inducing_points: Some(6),
            ..FitSpec::default()
        });
    }
    for spec in specs {
        let method = spec.method;
        let model = fit(&spec, &seqs, None).unwrap();
        assert_eq!(
            matches!(model, AnyModel::SparseGplvm(_)),
            spec.inducing_points.is_some()
        );
        let json = model.to_json().unwrap();
        let back = AnyModel::from_json(&json).unwrap();
        assert_eq!(back.latent_dim(), model.latent_dim(), "{method:?}");
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        let mut paths = Vec::new();
        matrices(&v, &mut Vec::new(), &mut paths);
        assert!(!paths.is_empty(), "{method:?}");
        let mut rejected = 0;
        for path in &paths {
            for drop_col in [false, true] {
                let mut w = v.clone();
                if !truncate(pointer_mut(&mut w, path), drop_col) {
                    continue;
                }
                match AnyModel::from_json(&w.to_string()) {
                    Err(LatentError::Format { message }) => {
                        assert!(!message.is_empty());
                        rejected += 1;
                    }
                    Err(other) => panic!("{method:?} {path:?}: unexpected error {other:?}"),
                    Ok(m) => {
                        let z = m.latent_points().clone();
                        let out = std::panic::catch_unwind(|| {
                            let _ = m.predictive_variance(&z);
                            m.map_to_data(&z)
                        });
                        let out = out.unwrap_or_else(|_| {
                            panic!(
                                "{method:?}: {path:?} (drop column {drop_col}) loads, then panics"
                            )
                        });
                        if let Ok(out) = out {
                            assert_eq!(out.ncols(), m.data_dim(), "{method:?} {path:?}");
                        }
                    }
                }
            }
        }
        if method != Method::Joint {
            assert!(rejected > 0, "{method:?}: no truncation was caught");
        }
    }
}

/// Paths (object keys) to every nalgebra matrix `[data, rows, cols]` in a JSON value.
fn matrices(v: &serde_json::Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        serde_json::Value::Object(map) => {
            for (k, x) in map {
                path.push(k.clone());
                matrices(x, path, out);
                path.pop();
            }
        }
        serde_json::Value::Array(a)
            if a.len() == 3 && a[0].is_array() && a[1].is_u64() && a[2].is_u64() =>
        {
            out.push(path.clone());
        }
        _ => {}
    }
}

/// Drop the last row (or column) of a column-major `[data, rows, cols]` matrix; false when
/// it has only one.
fn truncate(m: &mut serde_json::Value, drop_col: bool) -> bool {
    let (rows, cols) = (
        m[1].as_u64().unwrap() as usize,
        m[2].as_u64().unwrap() as usize,
    );
    let data: Vec<f64> = m[0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    if drop_col {
        if cols < 2 {
            return false;
        }
        *m = serde_json::json!([data[..rows * (cols - 1)].to_vec(), rows, cols - 1]);
    } else {
        if rows < 2 {
            return false;
        }
        let kept: Vec<f64> = (0..cols)
            .flat_map(|c| data[c * rows..c * rows + rows - 1].to_vec())
            .collect();
        *m = serde_json::json!([kept, rows - 1, cols]);
    }
    true
}

fn pointer_mut<'a>(v: &'a mut serde_json::Value, path: &[String]) -> &'a mut serde_json::Value {
    path.iter().fold(v, |v, k| &mut v[k.as_str()])
}

/// Sequence lengths that overflow when added are an inconsistency, not a panic.
#[test]
fn overflowing_sequence_lengths_are_rejected() {
    use latent_dmp::Sequences;
    use latent_dmp::latent::Method;
    use latent_dmp::latent::fit::{FitSpec, fit};
    let y = DMatrix::from_fn(16, 3, |i, j| ((i % 8) as f64 * 0.4 + j as f64).sin());
    let seqs = Sequences::from_stacked(y, vec![8, 8]).unwrap();
    let spec = FitSpec {
        method: Method::SsGplvm,
        max_iterations: 3,
        ..FitSpec::default()
    };
    let json = fit(&spec, &seqs, None).unwrap().to_json().unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    fn set_lengths(v: &mut serde_json::Value) -> bool {
        match v {
            serde_json::Value::Object(map) => {
                if let Some(l) = map.get_mut("lengths") {
                    *l = serde_json::json!([u64::MAX, 17]);
                    return true;
                }
                map.values_mut().any(set_lengths)
            }
            _ => false,
        }
    }
    assert!(set_lengths(&mut v), "the model file has sequence lengths");
    match AnyModel::from_json(&v.to_string()) {
        Err(LatentError::Format { message }) => assert!(message.contains("lengths"), "{message}"),
        other => panic!("expected a format error, got {other:?}"),
    }
}
