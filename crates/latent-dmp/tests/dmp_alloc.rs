//! The hot paths allocate nothing: a counting global allocator around `generate_into`
//! (cached responses, shaped output) and `DmpStepper::step`.
#![allow(clippy::needless_range_loop)]

use latent_dmp::dmp::{Dmp, DmpParams, Modulation, Trajectory};
use nalgebra::DMatrix;
use std::sync::atomic::Ordering;

mod common;
use common::{ALLOCS, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn generate_into_and_step_do_not_allocate() {
    let k = 33;
    let y = DMatrix::from_fn(k, 57, |i, j| ((i * (j + 1)) as f64 / 100.0).sin());
    let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &y).unwrap();
    let m = Modulation::default().with_goal(vec![1.0; 57]).with_tau(2.0);
    dmp.precompute(k).unwrap();
    let mut out = Trajectory::default();
    dmp.generate_into(&m, k, &mut out).unwrap();
    let mut st = dmp.stepper(&m).unwrap();

    let before = ALLOCS.load(Ordering::SeqCst);
    for _ in 0..10 {
        dmp.generate_into(&m, k, &mut out).unwrap();
    }
    for _ in 0..100 {
        st.step(1e-3).unwrap();
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations in the hot paths");
    // Positive control: the counter sees an allocation, so the zero above is measured.
    let probe = std::hint::black_box(vec![0u8; 64]);
    assert!(
        ALLOCS.load(Ordering::SeqCst) > after,
        "the counting allocator is not installed"
    );
    drop(probe);
    assert!(out.pos.iter().all(|v| v.is_finite()));
}
