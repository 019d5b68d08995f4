//! Malformed ASF, AMC, BVH, CSV and NPY files (tests/bad_inputs/): each must give its
//! specific error variant at the right line, and nothing may panic.

use latent_dmp::data::trajectory::parse_trajectory_npy;
use latent_dmp::data::*;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/bad_inputs/");

fn path(name: &str) -> String {
    format!("{DIR}{name}")
}

fn mini() -> Skeleton {
    read_asf(path("mini.asf")).unwrap()
}

/// The error's variant name (the `Debug` text up to the first space or brace).
fn variant(e: &DataError) -> String {
    let d = format!("{e:?}");
    d.split([' ', '{', '(']).next().unwrap().to_string()
}

fn check(
    result: Result<impl std::fmt::Debug, DataError>,
    want: &str,
    line: Option<usize>,
    file: &str,
) {
    let e = match result {
        Ok(v) => panic!("{file}: expected {want}, got Ok({v:?})"),
        Err(e) => e,
    };
    assert_eq!(variant(&e), want, "{file}: {e}");
    assert_eq!(e.line(), line, "{file}: {e}");
    let msg = e.to_string();
    assert!(msg.contains(file), "message names the file: {msg}");
}

#[test]
fn valid_companions_parse() {
    let s = mini();
    assert_eq!(s.n_channels(), 10);
    let m = read_amc(path("amc_valid.amc"), &s).unwrap();
    assert_eq!(m.n_frames(), 3);
    let b = read_bvh(path("bvh_valid.bvh")).unwrap();
    assert_eq!((b.n_frames(), b.n_channels), (2, 9));
    let f = read_trajectory_npy(path("npy_valid_fortran.npy")).unwrap();
    assert_eq!(f[(1, 0)], 3.0);
    assert_eq!(f[(0, 2)], 2.0);
}

#[test]
fn malformed_asf() {
    let cases: &[(&str, &str, Option<usize>)] = &[
        ("asf_missing_hierarchy.asf", "MissingSection", None),
        ("asf_duplicate_bone.asf", "DuplicateBone", Some(34)),
        ("asf_bad_dof.asf", "BadDof", Some(27)),
        ("asf_unknown_bone_in_hierarchy.asf", "UnknownBone", Some(45)),
        ("asf_not_a_number.asf", "NotANumber", Some(36)),
        ("asf_unterminated_bone.asf", "Syntax", Some(40)),
        ("asf_orphan_bone.asf", "Hierarchy", Some(45)),
        ("asf_bad_axis_order.asf", "Syntax", Some(26)),
    ];
    for &(f, want, line) in cases {
        check(read_asf(path(f)), want, line, f);
    }
    let e = read_asf(path("asf_missing_hierarchy.asf")).unwrap_err();
    assert!(e.to_string().contains(":hierarchy"));
}

#[test]
fn malformed_amc() {
    let s = mini();
    let cases: &[(&str, &str, Option<usize>)] = &[
        ("amc_unknown_bone.amc", "UnknownBone", Some(7)),
        ("amc_channel_count.amc", "ChannelCount", Some(10)),
        ("amc_not_a_number.amc", "NotANumber", Some(10)),
        ("amc_truncated_frame.amc", "TruncatedFrame", Some(8)),
        ("amc_frame_sequence.amc", "FrameNumber", Some(8)),
        ("amc_duplicate_bone.amc", "DuplicateBone", Some(12)),
        ("amc_nan.amc", "NotANumber", Some(7)),
        ("amc_missing_frame_number.amc", "Syntax", Some(4)),
    ];
    for &(f, want, line) in cases {
        check(read_amc(path(f), &s), want, line, f);
    }
    match read_amc(path("amc_truncated_frame.amc"), &s).unwrap_err() {
        DataError::TruncatedFrame { frame, missing, .. } => {
            assert_eq!((frame, missing.as_str()), (2, "tibia"));
        }
        e => panic!("{e}"),
    }
    match read_amc(path("amc_channel_count.amc"), &s).unwrap_err() {
        DataError::ChannelCount {
            expected, found, ..
        } => assert_eq!((expected, found), (3, 2)),
        e => panic!("{e}"),
    }
    // the vendored CMU motion does not fit the small skeleton: first unknown bone (lowerback), line 6
    let cmu = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/13_17.amc");
    check(read_amc(cmu, &s), "UnknownBone", Some(6), "13_17.amc");
}

#[test]
fn malformed_bvh() {
    let cases: &[(&str, &str, Option<usize>)] = &[
        ("bvh_bad_channel.bvh", "BadDof", Some(9)),
        ("bvh_frame_values.bvh", "ChannelCount", Some(20)),
        ("bvh_missing_brace.bvh", "Syntax", Some(7)),
        ("bvh_too_few_frames.bvh", "FrameNumber", Some(20)),
        ("bvh_no_motion.bvh", "MissingSection", None),
        ("bvh_not_a_number.bvh", "NotANumber", Some(20)),
        ("bvh_duplicate_joint.bvh", "DuplicateBone", Some(6)),
    ];
    for &(f, want, line) in cases {
        check(read_bvh(path(f)), want, line, f);
    }
}

#[test]
fn malformed_csv_and_npy() {
    let cases: &[(&str, &str, Option<usize>)] = &[
        ("csv_ragged.csv", "ChannelCount", Some(3)),
        ("csv_not_a_number.csv", "NotANumber", Some(4)),
        ("csv_empty.csv", "UnexpectedEof", Some(1)),
        ("csv_nan.csv", "NotANumber", Some(2)),
    ];
    for &(f, want, line) in cases {
        check(read_trajectory_csv(path(f)), want, line, f);
    }
    match read_trajectory_csv(path("csv_not_a_number.csv")).unwrap_err() {
        DataError::NotANumber { column, found, .. } => {
            assert_eq!((column, found.as_str()), (2, "zwei"))
        }
        e => panic!("{e}"),
    }
    for f in [
        "npy_not_npy.npy",
        "npy_int32.npy",
        "npy_3d.npy",
        "npy_inf.npy",
    ] {
        check(read_trajectory_npy(path(f)), "Npy", None, f);
    }
    assert!(
        read_trajectory_npy(path("npy_int32.npy"))
            .unwrap_err()
            .to_string()
            .contains("float64")
    );
    check(
        read_asf(path("does_not_exist.asf")),
        "Io",
        None,
        "does_not_exist.asf",
    );
}

/// Every prefix and many single-byte corruptions of the valid files give an error or a
/// value, never a panic.
#[test]
fn truncations_and_corruptions_never_panic() {
    let s = mini();
    let files = ["mini.asf", "amc_valid.amc", "bvh_valid.bvh"];
    for f in files {
        let bytes = std::fs::read(path(f)).unwrap();
        let run = |b: &[u8]| {
            let _ = match f {
                "mini.asf" => parse_asf(b, f).map(|_| ()),
                "amc_valid.amc" => parse_amc(b, &s, f).map(|_| ()),
                _ => parse_bvh(b, f).map(|_| ()),
            };
        };
        for n in 0..bytes.len() {
            run(&bytes[..n]);
        }
        for (k, i) in (0..bytes.len()).step_by(3).enumerate() {
            let mut b = bytes.clone();
            b[i] = [b'x', b' ', b'\n', b'9', b'-', b'{', 0xff][k % 7];
            run(&b);
        }
    }
    let npy = std::fs::read(path("npy_valid_fortran.npy")).unwrap();
    for n in 0..npy.len() {
        let _ = parse_trajectory_npy(&npy[..n], "t.npy");
    }
}
