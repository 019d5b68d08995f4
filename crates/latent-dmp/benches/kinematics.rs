//! Kinematics benchmarks: LWR 4+ forward and inverse kinematics per pose, the Jacobian,
//! generating the upward-movement data set and scoring one movement.

use divan::{Bencher, black_box};
use latent_dmp::kinematics::arm_dataset::{ArmDataset, ArmDatasetParams, joint_row};
use latent_dmp::kinematics::arm_score::{SuccessMargins, Target, score};
use latent_dmp::kinematics::lwr::{JointVector, Lwr4};
use nalgebra::Isometry3;

fn main() {
    divan::main();
}

/// The 1080 configurations and flange poses of the default data set.
fn samples() -> (Vec<JointVector>, Vec<Isometry3<f64>>) {
    let data = ArmDataset::generate(&ArmDatasetParams::default()).unwrap();
    let mut qs = Vec::new();
    let mut poses = Vec::new();
    for m in data.movements() {
        for j in 0..m.joints.nrows() {
            qs.push(joint_row(&m.joints, j));
            poses.push(m.poses[j]);
        }
    }
    (qs, poses)
}

#[divan::bench]
fn forward_flange_per_pose(bencher: Bencher) {
    let robot = Lwr4::new();
    let (qs, _) = samples();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % qs.len();
        robot.flange(black_box(&qs[i]))
    });
}

#[divan::bench]
fn forward_all_frames_per_pose(bencher: Bencher) {
    let robot = Lwr4::new();
    let (qs, _) = samples();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % qs.len();
        robot.link_frames(black_box(&qs[i]))
    });
}

#[divan::bench]
fn jacobian_per_pose(bencher: Bencher) {
    let robot = Lwr4::new();
    let (qs, _) = samples();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % qs.len();
        robot.jacobian(black_box(&qs[i]))
    });
}

#[divan::bench]
fn inverse_per_pose(bencher: Bencher) {
    let robot = Lwr4::new();
    let ik = ArmDatasetParams::default().ik_params();
    let (_, poses) = samples();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % poses.len();
        robot.inverse(black_box(&poses[i]), &ik).unwrap()
    });
}

#[divan::bench]
fn swivel_angle_per_pose(bencher: Bencher) {
    let robot = Lwr4::new();
    let (qs, _) = samples();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % qs.len();
        robot.swivel_angle(black_box(&qs[i])).unwrap()
    });
}

#[divan::bench]
fn generate_dataset_36x30(bencher: Bencher) {
    let params = ArmDatasetParams::default();
    bencher.bench_local(|| ArmDataset::generate(black_box(&params)).unwrap());
}

#[divan::bench]
fn score_one_movement(bencher: Bencher) {
    let data = ArmDataset::generate(&ArmDatasetParams::default()).unwrap();
    let q = data.movement(17).unwrap().joints.clone();
    let margins = SuccessMargins::default();
    bencher.bench_local(|| score(&data, black_box(&q), Target::Index(17), &margins).unwrap());
}
