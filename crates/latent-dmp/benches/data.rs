//! Benchmarks of the data family: reading CMU trial 13_17 (3.7 MB, 4840 frames), forward
//! kinematics of all its frames, pose vectors, and spline resampling.

use divan::{Bencher, black_box};
use latent_dmp::data::{
    FkOptions, PoseLayout, RootOrientation, motion_to_bvh, read_amc, read_asf, resample,
};

fn dir() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/").to_string()
}

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 20)]
fn read_asf_13(b: Bencher) {
    let p = format!("{}13.asf", dir());
    b.bench(|| read_asf(black_box(&p)).unwrap());
}

#[divan::bench(sample_count = 20)]
fn read_amc_13_17(b: Bencher) {
    let skel = read_asf(format!("{}13.asf", dir())).unwrap();
    let p = format!("{}13_17.amc", dir());
    b.bench(|| read_amc(black_box(&p), &skel).unwrap());
}

#[divan::bench(sample_count = 20)]
fn fk_all_frames_13_17(b: Bencher) {
    let skel = read_asf(format!("{}13.asf", dir())).unwrap();
    let m = read_amc(format!("{}13_17.amc", dir()), &skel).unwrap();
    b.bench(|| m.positions(&skel, black_box(FkOptions::default())).unwrap());
}

#[divan::bench(sample_count = 20)]
fn pose_vectors_13_17(b: Bencher) {
    let skel = read_asf(format!("{}13.asf", dir())).unwrap();
    let m = read_amc(format!("{}13_17.amc", dir()), &skel).unwrap();
    let layout = PoseLayout::new(&skel, RootOrientation::YawPitchRoll).unwrap();
    b.bench(|| layout.poses(&skel, black_box(&m)).unwrap());
}

#[divan::bench(sample_count = 20)]
fn amc_to_bvh_13_17(b: Bencher) {
    let skel = read_asf(format!("{}13.asf", dir())).unwrap();
    let m = read_amc(format!("{}13_17.amc", dir()), &skel).unwrap();
    b.bench(|| motion_to_bvh(&skel, black_box(&m), 1.0 / 120.0, FkOptions::default()).unwrap());
}

#[divan::bench]
fn resample_35x59_to_33(b: Bencher) {
    let skel = read_asf(format!("{}13.asf", dir())).unwrap();
    let m = read_amc(format!("{}13_17.amc", dir()), &skel)
        .unwrap()
        .window(2578, 2647)
        .unwrap()
        .subsample(2)
        .unwrap();
    let layout = PoseLayout::new(&skel, RootOrientation::YawPitchRoll).unwrap();
    let y = layout.poses(&skel, &m).unwrap();
    b.bench(|| resample(black_box(&y), 33).unwrap());
}
