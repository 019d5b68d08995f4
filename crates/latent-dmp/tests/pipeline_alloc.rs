//! Generating a new movement (DMP in latent space + GP mean mapping) allocates nothing after
//! warm-up: a counting global allocator around `Generator::generate` for a 33-frame,
//! 57-dimensional movement of an SS-GPLVM model, full and sparse.

use latent_dmp::Sequences;
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::pipeline::{Generator, LatentDmpModel, ModelMeta};
use nalgebra::DMatrix;
use std::sync::atomic::Ordering;

mod common;
use common::{ALLOCS, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn generating_a_movement_does_not_allocate() {
    let (t, d) = (33, 57);
    let demos: Vec<DMatrix<f64>> = (0..3)
        .map(|s| {
            let a = 1.0 + 0.25 * s as f64;
            DMatrix::from_fn(t, d, |i, j| {
                let u = i as f64 / (t - 1) as f64;
                a * (std::f64::consts::PI * u + 0.1 * j as f64).sin() + 0.05 * (j as f64 * u)
            })
        })
        .collect();
    let seqs = Sequences::new(&demos).unwrap();
    for inducing_points in [None, Some(20)] {
        let spec = FitSpec {
            max_iterations: 20,
            inducing_points,
            ..FitSpec::default()
        };
        let model =
            LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 60.0), None)
                .unwrap();
        check_no_allocation(&model, t, d);
    }
}

fn check_no_allocation(model: &LatentDmpModel, t: usize, d: usize) {
    let mut generator = Generator::new(model, t).unwrap();
    let (z0, g) = (model.demos[1].z0.clone(), model.demos[2].g.clone());
    generator.generate(&z0, &g).unwrap();

    let before = ALLOCS.load(Ordering::SeqCst);
    for _ in 0..20 {
        generator.generate(&z0, &g).unwrap();
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations while generating");
    // Positive control: the counter sees an allocation, so the zero above is measured.
    let probe = std::hint::black_box(vec![0u8; 64]);
    assert!(
        ALLOCS.load(Ordering::SeqCst) > after,
        "the counting allocator is not installed"
    );
    drop(probe);
    assert_eq!(generator.poses().shape(), (t, d));
    assert!(generator.poses().iter().all(|v| v.is_finite()));
}
