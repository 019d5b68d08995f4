//! Generating a new movement (DMP in latent space + GP mean mapping) allocates nothing after
//! warm-up: a counting global allocator around `Generator::generate` for a 33-frame,
//! 57-dimensional movement of an SS-GPLVM model.

use latent_dmp::Sequences;
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::pipeline::{Generator, LatentDmpModel, ModelMeta};
use nalgebra::DMatrix;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    let spec = FitSpec {
        iterations: 20,
        ..FitSpec::default()
    };
    let model =
        LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 60.0)).unwrap();
    let mut generator = Generator::new(&model, t).unwrap();
    let (z0, g) = (model.demos[1].z0.clone(), model.demos[2].g.clone());
    generator.generate(&z0, &g).unwrap();

    let before = ALLOCS.load(Ordering::SeqCst);
    for _ in 0..20 {
        generator.generate(&z0, &g).unwrap();
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations while generating");
    assert_eq!(generator.poses().shape(), (t, d));
    assert!(generator.poses().iter().all(|v| v.is_finite()));
}
