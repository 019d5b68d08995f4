//! Sparse GPLVM (DTC, FITC): every analytic gradient against central finite differences on
//! random inputs (seeded), and the reduction to the full (FTC) objective for $M = N$,
//! $X_u = X$.
//!
//! FD tolerance: $|g_{fd} - g| \le 10^{-6}\max(1, |g|, |g_{fd}|)$ with step $h = 10^{-6}$, per
//! coordinate, reported separately for the blocks $X$, $X_u$ and each kernel parameter.

use crate::common;
use common::{fd_error_over, random_kernel, random_problem};

use latent_dmp::Sequences;
use latent_dmp::gp::{KernelParams, Transform};
use latent_dmp::latent::gplvm::sparse::{
    Approximation, InducingInit, SparseGplvmParams, SparseObjective,
};
use latent_dmp::latent::gplvm::{
    GplvmObjective, GplvmParams, LatentPrior, SimpleSequencePrior, Template,
};
use latent_dmp::linalg::Cholesky;
use latent_dmp::optim::Objective;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const H: f64 = 1e-6;
const TOL: f64 = 1e-6;

/// Worst relative FD error over the coordinates in `range`.
fn fd_error(obj: &mut dyn Objective, p: &[f64], g: &[f64], range: std::ops::Range<usize>) -> f64 {
    fd_error_over(obj, p, g, range, H)
}

fn check(approx: Approximation, prior: LatentPrior, transform: Transform, seed: u64) {
    let (n_seq, t, d, m) = (2, 6, 4, 5);
    let (seqs, x0) = random_problem(seed, n_seq, t, d);
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1000);
    let xu = DMatrix::from_fn(m, 2, |_, _| rng.random_range(-1.5..1.5));
    let params = SparseGplvmParams {
        base: GplvmParams {
            initial_kernel: random_kernel(&mut rng),
            prior,
            transform,
            ..GplvmParams::default()
        },
        approximation: approx,
        inducing_points: m,
        inducing_init: InducingInit::Given(xu),
        ..SparseGplvmParams::default()
    };
    let mut obj = SparseObjective::new(&params, &seqs, &x0).unwrap();
    let p = obj.initial_point();
    let mut g = vec![0.0; p.len()];
    let f = obj.value_and_gradient(&p, &mut g);
    assert!(f.is_finite());
    // value-only evaluation agrees with the gradient evaluation
    let f2 = obj.evaluate(&p, None).unwrap();
    assert!((f - f2).abs() <= 1e-12 * f.abs().max(1.0), "{f} vs {f2}");
    let (nq, mq) = (seqs.n_points() * 2, m * 2);
    let blocks = [
        ("X", 0..nq),
        ("X_u", nq..nq + mq),
        ("gamma", nq + mq..nq + mq + 1),
        ("rbf_variance", nq + mq + 1..nq + mq + 2),
        ("bias_variance", nq + mq + 2..nq + mq + 3),
        ("white_variance", nq + mq + 3..nq + mq + 4),
    ];
    for (name, range) in blocks {
        let err = fd_error(&mut obj, &p, &g, range);
        eprintln!("{approx:?} {transform:?} seed {seed} {name}: max FD error {err:.2e}");
        assert!(
            err < TOL,
            "{approx:?} seed {seed} {name}: FD error {err:.2e}"
        );
    }
}

#[test]
fn dtc_gradients_gaussian_prior() {
    for seed in [1, 2, 3] {
        check(
            Approximation::Dtc,
            LatentPrior::Gaussian,
            Transform::Exp,
            seed,
        );
    }
}

#[test]
fn fitc_gradients_gaussian_prior() {
    for seed in [4, 5, 6] {
        check(
            Approximation::Fitc,
            LatentPrior::Gaussian,
            Transform::Exp,
            seed,
        );
    }
}

#[test]
fn gradients_simple_sequence_prior_and_softplus() {
    let prior = || {
        LatentPrior::SimpleSequence(SimpleSequencePrior {
            template: Template::line(6, 2).unwrap(),
            sigma2: 0.5,
            task: None,
        })
    };
    for (approx, seed) in [(Approximation::Dtc, 7), (Approximation::Fitc, 8)] {
        check(approx, prior(), Transform::Exp, seed);
        check(approx, LatentPrior::None, Transform::SoftPlus, seed + 10);
    }
}

/// $\epsilon\,(\tfrac D2\operatorname{tr}K^{-1} + \tfrac12\lVert K^{-1}Y\rVert_F^2)$: the
/// first-order change of the full objective when $K$ moves by at most $\epsilon I$ (the
/// sparse covariances with $X_u = X$ are $K - \Delta$, $0 \preceq \Delta \preceq \epsilon I$).
fn jitter_bound(seqs: &Sequences, x: &DMatrix<f64>, k: &KernelParams, eps: f64) -> f64 {
    let y = seqs.y();
    let (n, d) = y.shape();
    let mut m = y.clone();
    for j in 0..d {
        let mu = y.column(j).sum() / n as f64;
        m.column_mut(j).add_scalar_mut(-mu);
    }
    let chol = Cholesky::new(&k.train(x)).unwrap();
    let kinv = chol.inverse();
    let alpha = &kinv * &m;
    eps * (0.5 * d as f64 * kinv.trace() + 0.5 * alpha.norm_squared())
}

#[test]
fn m_equals_n_reduces_to_the_full_objective() {
    let (seqs, x0) = random_problem(21, 2, 6, 4);
    let n = seqs.n_points();
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let kernel = random_kernel(&mut rng);
    let base = GplvmParams {
        initial_kernel: kernel,
        ..GplvmParams::default()
    };
    let mut full = GplvmObjective::new(&base, &seqs, &x0).unwrap();
    let pf = full.initial_point();
    let mut gf = vec![0.0; pf.len()];
    let f_full = full.value_and_gradient(&pf, &mut gf);
    for approx in [Approximation::Dtc, Approximation::Fitc] {
        for eps in [1e-6, 1e-8] {
            let params = SparseGplvmParams {
                base: base.clone(),
                approximation: approx,
                inducing_points: n,
                inducing_init: InducingInit::EvenlySpaced,
                kuu_jitter: eps,
            };
            let mut obj = SparseObjective::new(&params, &seqs, &x0).unwrap();
            let p = obj.initial_point();
            let (_, xu, _) = obj.unpack(&p).unwrap();
            assert_eq!(xu, x0, "M = N evenly spaced must give X_u = X");
            let mut g = vec![0.0; p.len()];
            let f = obj.value_and_gradient(&p, &mut g);
            let bound = jitter_bound(&seqs, &x0, &kernel, eps);
            let gap = (f - f_full).abs();
            eprintln!(
                "{approx:?} eps {eps:e}: |f_sparse − f_full| = {gap:.3e} (bound {bound:.3e}, f = {f_full:.6})"
            );
            assert!(
                gap <= 2.0 * bound,
                "{approx:?} eps {eps}: gap {gap} > 2·{bound}"
            );
            // ∂f/∂x_i of the full model = ∂f/∂x_i + ∂f/∂x_u,i of the sparse one; kernel
            // gradients agree.
            let nq = n * 2;
            let mut worst = 0.0f64;
            for i in 0..nq {
                let gs = g[i] + g[nq + i];
                worst = worst.max((gs - gf[i]).abs() / gf[i].abs().max(1.0));
            }
            for k in 0..4 {
                let (a, b) = (g[2 * nq + k], gf[nq + k]);
                worst = worst.max((a - b).abs() / b.abs().max(1.0));
            }
            eprintln!("{approx:?} eps {eps:e}: max relative gradient gap {worst:.3e}");
            // First order in ε as well (measured: DTC 149ε, FITC 0.03ε).
            assert!(
                worst < 1e3 * eps,
                "{approx:?} eps {eps}: gradient gap {worst}"
            );
        }
    }
}
