//! DMP benchmarks: learn from a 57-dimensional, 33-sample demonstration with 20 basis
//! functions (warm: learn operator cached for these times; cold: including its build), generate one 33-sample movement with a new start and goal (warm: responses
//! cached; cold: including the one-off response build), a batch of 100 modulations, and
//! one stepper step (Table I; the Hoffmann system; Hoffmann with the goal filter running).
#![allow(clippy::needless_range_loop)]

use divan::{Bencher, black_box};
use latent_dmp::dmp::{Dmp, DmpParams, Formulation, Modulation, Trajectory};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const K: usize = 33;
const D: usize = 57;

fn main() {
    divan::main();
}

fn demo() -> (Vec<f64>, DMatrix<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let times: Vec<f64> = (0..K).map(|i| i as f64 / (K - 1) as f64).collect();
    let mut y = DMatrix::zeros(K, D);
    for j in 0..D {
        let (z0, gap, a): (f64, f64, f64) = (
            rng.random_range(-1.0..1.0),
            rng.random_range(0.3..2.0),
            rng.random_range(-0.5..0.5),
        );
        for i in 0..K {
            let s = times[i];
            let mj = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
            y[(i, j)] = z0 + gap * mj + a * 64.0 * (s * (1.0 - s)).powi(3);
        }
    }
    (times, y)
}

fn modulation(dmp: &Dmp, seed: u64) -> Modulation {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let z0: Vec<f64> = dmp
        .start()
        .iter()
        .map(|z| z + rng.random_range(-0.5..0.5))
        .collect();
    let g = (0..dmp.dim())
        .map(|j| z0[j] + (dmp.goal()[j] - dmp.start()[j]) * rng.random_range(0.71..1.90))
        .collect();
    Modulation::default().with_start(z0).with_goal(g)
}

#[divan::bench]
fn learn(b: Bencher) {
    let (t, y) = demo();
    let p = DmpParams::default();
    b.bench(|| Dmp::learn(black_box(&p), black_box(&t), black_box(&y)).unwrap());
}

#[divan::bench]
fn learn_cold(b: Bencher) {
    // Including the one-off build of the learn operator for these times and parameters.
    let (t, y) = demo();
    let p = DmpParams::default();
    b.bench_local(|| {
        Dmp::clear_learn_cache();
        Dmp::learn(black_box(&p), black_box(&t), black_box(&y)).unwrap()
    });
}

#[divan::bench]
fn generate_warm(b: Bencher) {
    let (t, y) = demo();
    let dmp = Dmp::learn(&DmpParams::default(), &t, &y).unwrap();
    let m = modulation(&dmp, 2);
    dmp.precompute(K).unwrap();
    let mut out = Trajectory::default();
    b.bench_local(|| dmp.generate_into(black_box(&m), K, &mut out).unwrap());
}

#[divan::bench]
fn generate_alloc(b: Bencher) {
    let (t, y) = demo();
    let dmp = Dmp::learn(&DmpParams::default(), &t, &y).unwrap();
    let m = modulation(&dmp, 2);
    dmp.precompute(K).unwrap();
    b.bench(|| dmp.generate(black_box(&m), K).unwrap());
}

#[divan::bench]
fn generate_cold(b: Bencher) {
    let (t, y) = demo();
    let dmp = Dmp::learn(&DmpParams::default(), &t, &y).unwrap();
    let m = modulation(&dmp, 2);
    b.bench_local(|| {
        dmp.clear_cache();
        dmp.generate(black_box(&m), K).unwrap()
    });
}

#[divan::bench]
fn learn_and_generate(b: Bencher) {
    let (t, y) = demo();
    let p = DmpParams::default();
    let m = {
        let dmp = Dmp::learn(&p, &t, &y).unwrap();
        modulation(&dmp, 2)
    };
    b.bench(|| {
        let dmp = Dmp::learn(black_box(&p), &t, &y).unwrap();
        dmp.generate(black_box(&m), K).unwrap()
    });
}

#[divan::bench]
fn generate_batch_100(b: Bencher) {
    let (t, y) = demo();
    let dmp = Dmp::learn(&DmpParams::default(), &t, &y).unwrap();
    let mods: Vec<Modulation> = (0..100).map(|s| modulation(&dmp, s)).collect();
    dmp.precompute(K).unwrap();
    let mut out = Vec::new();
    b.bench_local(|| {
        dmp.generate_batch_into(black_box(&mods), K, &mut out)
            .unwrap()
    });
}

#[divan::bench]
fn stepper_step(b: Bencher) {
    let (t, y) = demo();
    let dmp = Dmp::learn(&DmpParams::default(), &t, &y).unwrap();
    let m = modulation(&dmp, 2);
    let mut st = dmp.stepper(&m).unwrap();
    b.bench_local(|| {
        st.step(black_box(1e-4)).unwrap();
    });
}

#[divan::bench(args = [false, true])]
fn stepper_step_hoffmann(b: Bencher, filtering: bool) {
    let (t, y) = demo();
    let p = DmpParams {
        formulation: Formulation::Hoffmann,
        ..DmpParams::default()
    };
    let dmp = Dmp::learn(&p, &t, &y).unwrap();
    let m = modulation(&dmp, 2);
    let mut st = dmp.stepper(&m).unwrap();
    if filtering {
        // A filtered switch: its gap shrinks by e^{-2·1e-4} per step, so the filter runs for
        // about 170 000 steps before the goal equals its target to rounding.
        let g: Vec<f64> = st.goal().iter().map(|g| g + 1.0).collect();
        st.set_goal(&g).unwrap();
    }
    b.bench_local(|| {
        st.step(black_box(1e-4)).unwrap();
    });
}

#[divan::bench]
fn stepper_full_movement(b: Bencher) {
    // 32 output intervals × 4 RK4 steps, as `generate` with the default substeps.
    let (t, y) = demo();
    let dmp = Dmp::learn(&DmpParams::default(), &t, &y).unwrap();
    let m = modulation(&dmp, 2);
    let dt = 1.0 / (32.0 * 4.0);
    b.bench_local(|| {
        let mut st = dmp.stepper(black_box(&m)).unwrap();
        for _ in 0..128 {
            st.step(dt).unwrap();
        }
        st.state().pos[0]
    });
}
