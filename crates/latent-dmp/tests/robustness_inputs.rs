//! Non-finite inputs (NaN, ±Inf, overflowing literals) are rejected with their location: the
//! file, line and column of a CSV cell or an AMC/ASF/BVH value, the row and column of an NPY
//! entry, the sequence/sample/column of `Sequences`, the row/column of DMP demonstrations
//! and of latent-model inputs.

use latent_dmp::Sequences;
use latent_dmp::data::trajectory::write_trajectory_npy_to;
use latent_dmp::data::trajectory::{parse_trajectory_csv, parse_trajectory_npy};
use latent_dmp::data::{DataError, parse_amc, parse_asf, parse_bvh, read_asf};
use latent_dmp::dmp::{Dmp, DmpError, DmpParams};
use latent_dmp::gp::{GpError, GpPosterior, KernelParams};
use latent_dmp::latent::LatentError;
use latent_dmp::latent::gplvm::GplvmParams;
use latent_dmp::sequences::SequenceError;
use nalgebra::DMatrix;

const BAD: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/bad_inputs/");
const NON_FINITE: [&str; 6] = ["nan", "NaN", "inf", "-inf", "1e400", "-1e999"];

fn not_a_number(e: DataError) -> (usize, usize, String) {
    let msg = e.to_string();
    match e {
        DataError::NotANumber {
            line,
            column,
            found,
            ..
        } => {
            assert!(
                msg.contains(&format!(":{line}:")),
                "message names the line: {msg}"
            );
            assert!(msg.contains(&format!("column {column}")), "{msg}");
            (line, column, found)
        }
        other => panic!("expected NotANumber, got {other:?}"),
    }
}

#[test]
fn csv_cell_names_line_and_column() {
    for tok in NON_FINITE {
        let text = format!("# joints\nq1,q2,q3\n0,1,2\n3,4,5\n6,{tok},8\n");
        let e = parse_trajectory_csv(text.as_bytes(), "arm.csv").unwrap_err();
        assert!(e.to_string().starts_with("arm.csv:5:"), "{e}");
        assert!(
            e.to_string().contains("\"q2\""),
            "names the column header: {e}"
        );
        assert_eq!(not_a_number(e), (5, 2, tok.to_string()));
    }
    // Without a header the column is named by its number.
    let e = parse_trajectory_csv("1,2\ninf,3\n".as_bytes(), "plain.csv").unwrap_err();
    assert_eq!(not_a_number(e), (2, 1, "inf".into()));
}

#[test]
fn amc_value_names_line_column_and_bone() {
    let skel = read_asf(format!("{BAD}mini.asf")).unwrap();
    for tok in NON_FINITE {
        let text = format!(
            ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\nfemur 1 2 3\ntibia 4\n\
             2\nroot 0 0 0 0 0 0\nfemur 1 {tok} 3\ntibia 4\n"
        );
        let e = parse_amc(text.as_bytes(), &skel, "walk.amc").unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("walk.amc:9:"), "{msg}");
        assert!(msg.contains("femur"), "names the bone: {msg}");
        // column 3: the bone name is token 1, its second value token 3
        assert_eq!(not_a_number(e), (9, 3, tok.to_string()));
    }
}

#[test]
fn asf_and_bvh_values_name_the_line() {
    let asf = std::fs::read_to_string(format!("{BAD}mini.asf")).unwrap();
    let bad = asf.replacen("length 7", "length inf", 1);
    let line = bad.lines().position(|l| l.contains("length inf")).unwrap() + 1;
    let e = parse_asf(bad.as_bytes(), "mini.asf").unwrap_err();
    assert_eq!(not_a_number(e), (line, 2, "inf".into()));

    let bvh = std::fs::read_to_string(format!("{BAD}bvh_valid.bvh")).unwrap();
    let last = bvh.lines().count();
    let mut lines: Vec<String> = bvh.lines().map(str::to_string).collect();
    let mut toks: Vec<String> = lines[last - 1]
        .split_whitespace()
        .map(str::to_string)
        .collect();
    toks[4] = "NaN".into();
    lines[last - 1] = toks.join(" ");
    let e = parse_bvh(lines.join("\n").as_bytes(), "pose.bvh").unwrap_err();
    assert_eq!(not_a_number(e), (last, 5, "NaN".into()));
}

#[test]
fn npy_entry_names_row_and_column() {
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut m = DMatrix::from_fn(4, 3, |i, j| (i * 3 + j) as f64);
        m[(2, 1)] = v;
        let mut bytes = Vec::new();
        write_trajectory_npy_to(&mut bytes, &m, "x.npy").unwrap();
        let e = parse_trajectory_npy(&bytes, "x.npy").unwrap_err();
        assert!(matches!(e, DataError::Npy { .. }), "{e:?}");
        assert!(e.to_string().contains("row 2, column 1"), "{e}");
    }
}

#[test]
fn sequences_name_sequence_sample_and_column() {
    let a = DMatrix::from_fn(5, 3, |i, j| (i + j) as f64);
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut b = a.clone();
        b[(3, 2)] = v;
        let e = Sequences::new(&[a.clone(), a.clone(), b.clone()]).unwrap_err();
        assert_eq!(
            e,
            SequenceError::NonFinite {
                index: 2,
                row: 3,
                col: 2
            }
        );
        assert!(e.to_string().contains("demonstration 2"), "{e}");
        assert!(e.to_string().contains("sample 3, column 2"), "{e}");
        // The stacked constructor reports the sequence and the sample within it.
        let stacked = DMatrix::from_fn(10, 3, |i, j| if i < 5 { a[(i, j)] } else { b[(i - 5, j)] });
        let e = Sequences::from_stacked(stacked, vec![5, 5]).unwrap_err();
        assert!(
            matches!(
                e,
                SequenceError::NonFinite {
                    index: 1,
                    row: 3,
                    col: 2
                }
            ),
            "{e:?}"
        );
    }
}

#[test]
fn dmp_learn_names_row_and_column() {
    let times: Vec<f64> = (0..12).map(|i| 0.1 * i as f64).collect();
    let demo = DMatrix::from_fn(12, 2, |k, j| (k as f64 * 0.3 + j as f64).sin());
    let p = DmpParams::default();
    for v in [f64::NAN, f64::INFINITY] {
        let mut bad = demo.clone();
        bad[(7, 1)] = v;
        let e = Dmp::learn(&p, &times, &bad).unwrap_err();
        assert!(
            matches!(
                e,
                DmpError::NonFinite {
                    what: "positions",
                    row: 7,
                    col: 1
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("row 7, column 1"), "{e}");
        let mut t = times.clone();
        t[4] = v;
        let e = Dmp::learn(&p, &t, &demo).unwrap_err();
        assert!(
            matches!(
                e,
                DmpError::NonFinite {
                    what: "times",
                    row: 4,
                    ..
                }
            ),
            "{e:?}"
        );
        let e = Dmp::learn_uniform(&p, 1.0, &bad).unwrap_err();
        assert!(
            matches!(e, DmpError::NonFinite { row: 7, col: 1, .. }),
            "{e:?}"
        );
    }
}

#[test]
fn latent_model_inputs_name_row_and_column() {
    let y = DMatrix::from_fn(12, 3, |i, j| ((i % 6) as f64 * 0.5 + j as f64).cos());
    let seqs = Sequences::from_stacked(y.clone(), vec![6, 6]).unwrap();
    let mut x0 = DMatrix::from_fn(12, 2, |i, j| 0.1 * (i as f64) - 0.2 * j as f64);
    x0[(5, 1)] = f64::NAN;
    let e = GplvmParams::default().fit(&seqs, &x0, None).unwrap_err();
    assert!(
        matches!(e, LatentError::NonFinite { row: 5, col: 1, .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("row 5, column 1"), "{e}");

    let x = DMatrix::from_fn(12, 2, |i, j| 0.1 * (i as f64) - 0.2 * j as f64);
    let mut yy = y.clone();
    yy[(9, 0)] = f64::INFINITY;
    let e = GpPosterior::fit(&x, &yy, KernelParams::default()).unwrap_err();
    assert!(
        matches!(
            e,
            GpError::NonFinite {
                what: "outputs",
                row: 9,
                col: 0
            }
        ),
        "{e:?}"
    );
}
