//! Fit time of the full (FTC) and the sparse (DTC/FITC) GPLVM against the number of frames
//! $N$ and the data dimension $D$, and a 10 000-frame fit.
//!
//! Data: the whole CMU trial 13_17 (4840 frames at 120 fps) as pose vectors ($D = 59$),
//! resampled by the not-a-knot spline to $N$ frames (the same motion sampled more or less
//! densely; $N = 10\,000$ is 248 Hz). The $D$ sweep maps the $N = 500$ poses through a
//! seeded random matrix $W$ ($59 \times D$, entries $\mathcal N(0, 1/59)$). Latent points
//! start at PPCA ($q = 2$); GPLVM defaults otherwise (SCG, $\mathcal N(0, I)$ prior).
//!
//! One run per configuration (multi-second fits). Both the wall time and the CPU time of the
//! fitting thread (`/proc/thread-self/schedstat`, Linux; the fits are sequential) are
//! reported: on a shared, oversubscribed machine the wall time measures the neighbours, the
//! CPU time the fit. Run with
//! `cargo bench -p latent-dmp --bench scaling`; set `SCALING_QUICK=1` for a short smoke run.
//! Accuracy: relative reconstruction $\lVert\mu(X) - Y\rVert_F/\lVert Y - \bar y\rVert_F$ at
//! the fitted latent points.

use latent_dmp::Sequences;
use latent_dmp::data::{PoseLayout, RootOrientation, read_amc, read_asf, resample};
use latent_dmp::init::ppca::{PpcaParams, ppca};
use latent_dmp::latent::LatentModel;
use latent_dmp::latent::gplvm::GplvmParams;
use latent_dmp::latent::gplvm::sparse::{Approximation, SparseGplvmParams};
use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::time::Instant;

fn trial_poses() -> DMatrix<f64> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/");
    let skel = read_asf(format!("{dir}13.asf")).expect("asf");
    let motion = read_amc(format!("{dir}13_17.amc"), &skel).expect("amc");
    let layout = PoseLayout::new(&skel, RootOrientation::default()).expect("layout");
    layout.poses(&skel, &motion).expect("poses")
}

/// CPU time of the current thread in seconds (Linux), if available.
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Wall and CPU seconds of `f`.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let (c0, t0) = (thread_cpu(), Instant::now());
    let out = f();
    let wall = t0.elapsed().as_secs_f64();
    let cpu = match (c0, thread_cpu()) {
        (Some(a), Some(b)) => b - a,
        _ => wall,
    };
    (out, wall, cpu)
}

fn relative_reconstruction(model: &dyn LatentModel, y: &DMatrix<f64>) -> f64 {
    let yhat = model.map_to_data(model.latent_points()).unwrap();
    let (n, d) = y.shape();
    let mut yc = y.clone();
    for j in 0..d {
        let m = y.column(j).sum() / n as f64;
        yc.column_mut(j).add_scalar_mut(-m);
    }
    (&yhat - y).norm() / yc.norm()
}

struct Row {
    model: String,
    n: usize,
    d: usize,
    iterations: usize,
    evaluations: usize,
    wall: f64,
    cpu: f64,
    recon: f64,
}

impl Row {
    fn print(&self) {
        println!(
            "| {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.1} | {:.4} |",
            self.model,
            self.n,
            self.d,
            self.iterations,
            self.evaluations,
            self.cpu,
            self.wall,
            1e3 * self.cpu / self.iterations.max(1) as f64,
            self.recon
        );
    }
}

fn fit_full(y: &DMatrix<f64>, iterations: usize) -> Row {
    let seqs = Sequences::from_stacked(y.clone(), vec![y.nrows()]).expect("seqs");
    let x0 = ppca(y, 2, &PpcaParams::default()).expect("ppca");
    let params = GplvmParams {
        max_iterations: iterations,
        ..GplvmParams::default()
    };
    let (model, wall, cpu) = timed(|| params.fit(&seqs, &x0, None).expect("full fit"));
    Row {
        model: "full (FTC)".into(),
        n: y.nrows(),
        d: y.ncols(),
        iterations: model.report().iterations,
        evaluations: model.report().evaluations,
        wall,
        cpu,
        recon: relative_reconstruction(&model, y),
    }
}

fn fit_sparse(y: &DMatrix<f64>, approx: Approximation, m: usize, iterations: usize) -> Row {
    let seqs = Sequences::from_stacked(y.clone(), vec![y.nrows()]).expect("seqs");
    let x0 = ppca(y, 2, &PpcaParams::default()).expect("ppca");
    let params = SparseGplvmParams {
        base: GplvmParams {
            max_iterations: iterations,
            ..GplvmParams::default()
        },
        approximation: approx,
        inducing_points: m,
        ..SparseGplvmParams::default()
    };
    let (model, wall, cpu) = timed(|| params.fit(&seqs, &x0, None).expect("sparse fit"));
    Row {
        model: format!("{approx:?} M = {m}"),
        n: y.nrows(),
        d: y.ncols(),
        iterations: model.report().iterations,
        evaluations: model.report().evaluations,
        wall,
        cpu,
        recon: relative_reconstruction(&model, y),
    }
}

fn header(title: &str) {
    println!("\n### {title}\n");
    println!(
        "| model | N | D | iterations | evaluations | CPU s | wall s | CPU ms / iteration | reconstruction |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
}

fn main() {
    let quick = std::env::var_os("SCALING_QUICK").is_some();
    let poses = trial_poses();
    let ns: &[usize] = if quick {
        &[99, 250]
    } else {
        &[99, 250, 500, 1000, 2000]
    };
    let sparse_iters = if quick { 20 } else { 200 };
    // Full-model iterations: 200 up to N = 500, then fewer (cubic cost).
    let full_iters = |n: usize| match n {
        0..=500 => 200,
        501..=1000 => 60,
        _ => 15,
    };
    header("Fit time vs N (D = 59)");
    for &n in ns {
        let y = resample(&poses, n).expect("resample");
        let it = if quick { 20 } else { full_iters(n) };
        fit_full(&y, it).print();
        for m in [50, 100] {
            if m < n {
                fit_sparse(&y, Approximation::Fitc, m, sparse_iters).print();
            }
        }
        if n >= 100 {
            fit_sparse(&y, Approximation::Dtc, 100.min(n - 1), sparse_iters).print();
        }
        // Same iteration budget as the full model, for the accuracy comparison.
        if full_iters(n) != sparse_iters && !quick {
            fit_sparse(&y, Approximation::Fitc, 100.min(n - 1), full_iters(n)).print();
        }
    }

    header("Fit time vs D (N = 500)");
    let y500 = resample(&poses, if quick { 250 } else { 500 }).expect("resample");
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let normal = Normal::new(0.0, (1.0f64 / 59.0).sqrt()).expect("normal");
    for d in [10, 57, 200] {
        let w = DMatrix::from_fn(59, d, |_, _| normal.sample(&mut rng));
        let y = &y500 * w;
        fit_full(&y, if quick { 20 } else { 100 }).print();
        fit_sparse(&y, Approximation::Fitc, 100, if quick { 20 } else { 100 }).print();
    }

    if !quick {
        header("10 000 frames (D = 59)");
        let y = resample(&poses, 10_000).expect("resample");
        for (m, it) in [(100, 200), (50, 300)] {
            fit_sparse(&y, Approximation::Fitc, m, it).print();
        }
        fit_sparse(&y, Approximation::Dtc, 100, 200).print();
    }
}
