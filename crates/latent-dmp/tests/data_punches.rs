//! Acceptance tests on the vendored CMU files: training punches, FK, punch heights and
//! windows, pose vectors, AMC and BVH round trips.

use latent_dmp::data::punches::{Hand, PunchWindowParams};
use latent_dmp::data::*;
use std::sync::OnceLock;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data");

struct Trial {
    skel: Skeleton,
    motion: Motion,
    pos: Positions,
    set: PunchSet,
}

fn trial() -> &'static Trial {
    static T: OnceLock<Trial> = OnceLock::new();
    T.get_or_init(|| {
        let skel = read_asf(format!("{DATA}/cmu/13.asf")).unwrap();
        let motion = read_amc(format!("{DATA}/cmu/13_17.amc"), &skel).unwrap();
        let pos = motion.positions(&skel, FkOptions::default()).unwrap();
        let set = load_punch_set(format!("{DATA}/punches.json")).unwrap();
        Trial {
            skel,
            motion,
            pos,
            set,
        }
    })
}

#[test]
fn skeleton_and_trial_shape() {
    let t = trial();
    assert_eq!(t.skel.bones.len(), 31);
    assert_eq!(t.skel.n_channels(), 62);
    assert_eq!((t.motion.first_frame, t.motion.n_frames()), (1, 4840));
    assert!((t.skel.scale() - 0.0254 / 0.45).abs() < 1e-15);
    // hip joints carry no DOF, everything else 56 rotations + 6 root channels
    let hip = t.skel.require_bone("lhipjoint").unwrap();
    assert!(t.skel.bones[hip].dofs.is_empty());
    // first value of the file: root TX of frame 1
    assert_eq!(t.motion.frame(0)[0], 4.10189);
    let ltoes = t.skel.require_bone("ltoes").unwrap();
    let off = t.skel.bones[ltoes].channel_offset;
    assert_eq!(t.motion.frame(4839)[off], 0.476608);
    assert_eq!(t.skel.channel_names()[off], "ltoes.rx");
}

#[test]
fn fk_bone_lengths_and_rest_pose() {
    let t = trial();
    let s = t.skel.scale();
    // any frame: |end - start| = scaled length (rotations are orthogonal)
    for i in [0, 1234, 4839] {
        for (b, bone) in t.skel.bones.iter().enumerate() {
            let d = (t.pos.end(i, b) - t.pos.start(i, b)).norm();
            assert!((d - bone.length * s).abs() < 1e-12, "bone {}", bone.name);
        }
    }
    // rest pose: end = start + s * length * direction, with the ASF world directions
    let rest = t
        .skel
        .forward(&vec![0.0; 62], AngleUnit::Degrees, FkOptions::default())
        .unwrap();
    for (b, bone) in t.skel.bones.iter().enumerate() {
        let e = rest.start[b] + bone.direction * bone.length * s;
        assert!((rest.end[b] - e).norm() < 1e-14);
    }
    // zeroing the root translation shifts every point by the same vector
    let z = t
        .skel
        .forward(
            t.motion.frame(7),
            t.motion.unit,
            FkOptions {
                zero_root_translation: true,
            },
        )
        .unwrap();
    let f = t
        .skel
        .forward_frame(&t.motion, 7, FkOptions::default())
        .unwrap();
    let shift = f.start[0] - z.start[0];
    assert!(z.start[0].norm() == 0.0);
    for b in 0..31 {
        assert!((f.end[b] - z.end[b] - shift).norm() < 1e-12);
    }
}

#[test]
fn forward_kinematics_of_a_few_bones_equals_the_full_skeletons() {
    let t = trial();
    let n = t.skel.bones.len();
    let (hand, shoulder) = (
        t.skel.require_bone("lwrist").unwrap(),
        t.skel.require_bone("lhumerus").unwrap(),
    );
    // recorded frames and frames perturbed far from them, every bone set of one to four
    for i in (0..t.motion.n_frames()).step_by(97) {
        let mut frame = t.motion.frame(i).to_vec();
        for (k, v) in frame.iter_mut().enumerate() {
            *v += 40.0 * ((i * 31 + k * 7) as f64).sin();
        }
        for opts in [
            FkOptions::default(),
            FkOptions {
                zero_root_translation: true,
            },
        ] {
            let full = t.skel.forward(&frame, t.motion.unit, opts).unwrap();
            let sets: [Vec<usize>; 4] = [
                vec![hand, shoulder],
                vec![(i * 13) % n],
                vec![n - 1, 0, (i * 5) % n],
                vec![3 % n, 3 % n, hand, (i * 3) % n],
            ];
            for wanted in &sets {
                let part = t
                    .skel
                    .forward_bones(&frame, t.motion.unit, opts, wanted)
                    .unwrap();
                let expected: Vec<_> = wanted
                    .iter()
                    .map(|&b| (full.start[b], full.end[b]))
                    .collect();
                // the same operations in the same order: equal to the last bit
                assert_eq!(part, expected, "frame {i}, bones {wanted:?}");
            }
        }
    }
    // a bone outside the skeleton and a frame of the wrong length are errors
    let frame = t.motion.frame(0);
    let e = t
        .skel
        .forward_bones(frame, t.motion.unit, FkOptions::default(), &[n])
        .unwrap_err();
    assert!(e.to_string().contains(&format!("bone index {n}")), "{e}");
    crate::common::assert_err_contains(
        t.skel
            .forward_bones(&frame[1..], t.motion.unit, FkOptions::default(), &[0]),
        "frame has 61 values, the skeleton 62 channels",
    );
}

#[test]
fn training_punches_load_and_resample_to_33() {
    let (seqs, layout, skel) = training_punches(DATA, 2, Some(33)).unwrap();
    assert_eq!(seqs.lengths(), &[33, 33, 33]);
    assert_eq!(seqs.dim(), 59);
    assert_eq!(layout.dim(), 59);
    assert_eq!(skel.bones.len(), 31);
    // subsampled lengths before resampling: 35, 29, 33 (data README)
    let (raw, _, _) = training_punches(DATA, 2, None).unwrap();
    assert_eq!(raw.lengths(), &[35, 29, 33]);
    // resampling keeps the endpoints; the 33-pose one is unchanged
    for s in 0..3 {
        let a = raw.sequence(s);
        let b = seqs.sequence(s);
        let n = a.nrows();
        assert!((a.row(0) - b.row(0)).abs().max() < 1e-12);
        assert!((a.row(n - 1) - b.row(32)).abs().max() < 1e-12);
    }
    assert!((raw.sequence(2) - seqs.sequence(2)).abs().max() < 1e-12);
    // constant channels: clavicles and fingers, nothing of the arms
    let constant: Vec<&str> = layout
        .names
        .iter()
        .zip(&layout.constant)
        .filter(|(_, c)| **c)
        .map(|(n, _)| n.as_str())
        .collect();
    assert!(constant.contains(&"lclavicle.ry"), "{constant:?}");
    assert!(constant.contains(&"rfingers.rx"), "{constant:?}");
    assert!(!constant.iter().any(|n| n.starts_with("lhumerus")));
    // root yaw-pitch-roll continuous: no jump above 20° between samples
    for s in 0..3 {
        let y = raw.sequence(s);
        for i in 1..y.nrows() {
            for j in 0..3 {
                let jump = (y[(i, j)] - y[(i - 1, j)]).abs().to_degrees();
                assert!(jump < 20.0, "seq {s} row {i} {}: {jump}°", layout.names[j]);
            }
        }
    }
}

#[test]
fn high_punch_peaks_higher_than_very_low() {
    let t = trial();
    let tr = &t.set.training;
    assert_eq!(
        tr.iter().map(|p| p.label.as_str()).collect::<Vec<_>>(),
        ["high", "low", "very low"]
    );
    let (_, high) = peak_wrist_height(&t.skel, &t.pos, Hand::L, tr[0].window).unwrap();
    let (_, very_low) = peak_wrist_height(&t.skel, &t.pos, Hand::L, tr[2].window).unwrap();
    assert!(
        high > very_low + 0.05,
        "high {high} m, very low {very_low} m"
    );
}

#[test]
fn elevations_match_the_data_readme() {
    // README values are rounded to 0.1°: tolerance 0.06° (half a step plus rounding slack)
    let t = trial();
    for p in t
        .set
        .training
        .iter()
        .chain(&t.set.left_jabs)
        .chain(&t.set.right_cross)
        .chain(&t.set.right_crosses)
    {
        let (frame, e) = elevation_at_extension(&t.skel, &t.pos, p.hand, p.window).unwrap();
        let want = p.elevation_deg.unwrap();
        assert!(
            (e.to_degrees() - want).abs() < 0.06,
            "{}: {} vs {want}",
            p.label,
            e.to_degrees()
        );
        assert_eq!(
            frame, p.peak,
            "{}: full extension at the peak frame",
            p.label
        );
    }
}

#[test]
fn punch_windows_follow_the_speed_rule() {
    let t = trial();
    let params = PunchWindowParams::default();
    for p in t.set.training.iter().chain(&t.set.right_cross) {
        let w = punch_window(&t.skel, &t.pos, p.hand, p.peak, params).unwrap();
        // starts agree with the published windows to 2 frames; the published ends lie at or
        // after ours (up to 20 frames into the settling phase)
        assert!(w.start.abs_diff(p.window.start) <= 2, "{}: {w:?}", p.label);
        assert!(
            w.end <= p.window.end && w.end + 20 >= p.window.end,
            "{}: {w:?}",
            p.label
        );
        assert!(w.start < p.peak && p.peak < w.end);
    }
    // the committed left-jab and right-cross windows are exactly what the function computes
    assert_eq!(t.set.right_crosses.len(), 9);
    for p in t.set.left_jabs.iter().chain(&t.set.right_crosses) {
        let w = punch_window(&t.skel, &t.pos, p.hand, p.peak, params).unwrap();
        assert_eq!(w, p.window, "{}", p.label);
    }
    crate::common::assert_err_contains(
        punch_window(&t.skel, &t.pos, Hand::L, 99999, params),
        "frame window 99999..=99999 is not inside",
    );
}

#[test]
fn amc_write_read_round_trip() {
    let t = trial();
    let clip = t.motion.window(2578, 2647).unwrap();
    let mut buf = Vec::new();
    write_amc(
        &mut buf,
        &t.skel,
        &clip,
        AmcWriteOptions::default(),
        "clip.amc",
    )
    .unwrap();
    let back = parse_amc(&buf[..], &t.skel, "clip.amc").unwrap();
    assert_eq!(back, clip, "shortest round-trip printing is exact");
    // fixed precision: exact to the printed digits
    let mut buf = Vec::new();
    let opts = AmcWriteOptions { precision: Some(6) };
    write_amc(&mut buf, &t.skel, &clip, opts, "clip.amc").unwrap();
    let back = parse_amc(&buf[..], &t.skel, "clip.amc").unwrap();
    let err = back
        .values
        .iter()
        .zip(&clip.values)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err <= 0.5e-6 * (1.0 + 1e-9), "max error {err}");
    // the whole trial reads back identically too
    let mut buf = Vec::new();
    write_amc(
        &mut buf,
        &t.skel,
        &t.motion,
        AmcWriteOptions::default(),
        "all.amc",
    )
    .unwrap();
    assert_eq!(parse_amc(&buf[..], &t.skel, "all.amc").unwrap(), t.motion);
}

#[test]
fn pose_vector_amc_frame_round_trip() {
    let t = trial();
    for root in [
        RootOrientation::YawPitchRoll,
        RootOrientation::RelativeYaw,
        RootOrientation::Dropped,
    ] {
        let layout = PoseLayout::new(&t.skel, root).unwrap();
        for p in &t.set.training {
            let clip = t.motion.window(p.window.start, p.window.end).unwrap();
            let y = layout.poses(&t.skel, &clip).unwrap();
            let base = clip.frame(0).to_vec();
            let m2 = layout
                .motion_from_poses(&t.skel, &y, &base, clip.unit, clip.first_frame)
                .unwrap();
            let y2 = layout.poses(&t.skel, &m2).unwrap();
            assert!((&y - &y2).abs().max() < 1e-10, "{root:?} {}", p.label);
            // the rebuilt frames have the same root rotation (yaw-pitch-roll kept), so the
            // same FK with the root at the origin
            if root == RootOrientation::YawPitchRoll {
                let o = FkOptions {
                    zero_root_translation: true,
                };
                for i in 0..clip.n_frames() {
                    let a = t.skel.forward_frame(&clip, i, o).unwrap();
                    let b = t.skel.forward_frame(&m2, i, o).unwrap();
                    for k in 0..31 {
                        assert!((a.end[k] - b.end[k]).norm() < 1e-12);
                    }
                }
            }
        }
        if root == RootOrientation::RelativeYaw {
            let clip = t.motion.window(348, 405).unwrap();
            let y = layout.poses(&t.skel, &clip).unwrap();
            assert_eq!(y[(0, 0)], 0.0);
        }
    }
    // the raw CMU root angles jump between samples; the yaw-pitch-roll ones do not (see
    // training_punches_load_and_resample_to_33)
    let mut raw_jump: f64 = 0.0;
    for p in &t.set.training {
        let clip = t
            .motion
            .window(p.window.start, p.window.end)
            .unwrap()
            .subsample(2)
            .unwrap();
        for i in 1..clip.n_frames() {
            for c in 3..6 {
                raw_jump = raw_jump.max((clip.frame(i)[c] - clip.frame(i - 1)[c]).abs());
            }
        }
    }
    assert!(
        raw_jump > 60.0,
        "largest raw root angle jump {raw_jump}° (data README: 77°)"
    );
}

#[test]
fn amc_to_bvh_to_fk_round_trip() {
    let t = trial();
    let clip = t.motion.window(2578, 2647).unwrap();
    for opts in [
        FkOptions::default(),
        FkOptions {
            zero_root_translation: true,
        },
    ] {
        let bvh = motion_to_bvh(&t.skel, &clip, 1.0 / 120.0, opts).unwrap();
        let mut text = Vec::new();
        write_bvh(&mut text, &bvh, "clip.bvh").unwrap();
        let back = parse_bvh(&text[..], "clip.bvh").unwrap();
        assert_eq!(back, bvh, "BVH text round trip is exact");
        let mut worst: f64 = 0.0;
        for i in 0..clip.n_frames() {
            let asf = t.skel.forward_frame(&clip, i, opts).unwrap();
            let (p, ends) = back.forward(back.frame(i)).unwrap();
            for (b, bone) in t.skel.bones.iter().enumerate() {
                let j = back.joint_index(&bone.name).unwrap();
                worst = worst.max((p[j] - asf.start[b]).norm());
                if let Some(e) = ends[j] {
                    worst = worst.max((e - asf.end[b]).norm());
                }
            }
        }
        assert!(worst < 1e-9, "BVH FK differs by {worst} m");
    }
}

#[test]
fn csv_and_npy_trajectory_round_trips() {
    let dir = std::env::temp_dir().join(format!("latent-dmp-data-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (seqs, layout, _) = training_punches(DATA, 2, Some(33)).unwrap();
    let y = seqs.sequence(0);
    let csv = dir.join("demo.csv");
    write_trajectory_csv(&csv, &y, Some(&layout.names)).unwrap();
    let t = read_trajectory(&csv).unwrap();
    assert_eq!(t.data, y);
    assert_eq!(t.names.as_deref(), Some(&layout.names[..]));
    write_trajectory_csv(&csv, &y, None).unwrap();
    assert_eq!(
        read_trajectory_csv(&csv).unwrap(),
        Trajectory {
            names: None,
            data: y.clone()
        }
    );
    let npy = dir.join("demo.npy");
    write_trajectory_npy(&npy, &y).unwrap();
    assert_eq!(read_trajectory(&npy).unwrap().data, y);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn segments_and_saved_files() {
    let t = trial();
    let w = t.motion.window(348, 405).unwrap();
    assert_eq!(w.n_frames(), 58);
    assert_eq!(w.frame(0), t.motion.frame(347));
    let s = w.subsample(2).unwrap();
    assert_eq!(
        s.n_frames(),
        FrameWindow::new(348, 405).unwrap().subsampled_len(2)
    );
    assert_eq!(s.frame(1), t.motion.frame(349));
    assert!(matches!(
        t.motion.window(4800, 4841),
        Err(DataError::WindowOutOfRange { last: 4840, .. })
    ));
    crate::common::assert_err_contains(t.motion.window(10, 9), "frame window 10..=9 is empty");
    crate::common::assert_err_contains(t.motion.subsample(0), "subsampling step must be ≥ 1");
    let dir = std::env::temp_dir().join(format!("latent-dmp-seg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    save_amc(dir.join("s.amc"), &t.skel, &s, AmcWriteOptions::default()).unwrap();
    assert_eq!(read_amc(dir.join("s.amc"), &t.skel).unwrap(), s);
    let bvh = motion_to_bvh(&t.skel, &s, 2.0 / 120.0, FkOptions::default()).unwrap();
    save_bvh(dir.join("s.bvh"), &bvh).unwrap();
    assert_eq!(read_bvh(dir.join("s.bvh")).unwrap(), bvh);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn skeleton_serde_round_trip() {
    let t = trial();
    let json = serde_json::to_string(&t.skel).unwrap();
    let back: Skeleton = serde_json::from_str(&json).unwrap();
    let a = t
        .skel
        .forward_frame(&t.motion, 100, FkOptions::default())
        .unwrap();
    let b = back
        .forward_frame(&t.motion, 100, FkOptions::default())
        .unwrap();
    // serde_json's default float parsing may differ in the last bit
    for k in 0..31 {
        assert!((a.end[k] - b.end[k]).norm() < 1e-12);
    }
    assert_eq!(back.bone_index("lhand"), t.skel.bone_index("lhand"));
}
