//! Golden values of the GPLVM family against the numpy reference of the anchors
//! (`gplvm_reference.py`, same data, same PPCA start), and a 500-iteration SCG fit against the
//! reference's and GPy's end states.

use crate::common;
use common::*;

use latent_dmp::gp::KernelParams;
use latent_dmp::latent::gplvm::{
    BackConstraint, GpdmDynamics, GplvmObjective, GplvmParams, LatentPrior, SimpleSequencePrior,
    Template,
};
use latent_dmp::latent::{LatentModel, Method};
use latent_dmp::optim::StopReason;

fn f_at_init(params: &GplvmParams) -> f64 {
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    let mut obj = GplvmObjective::new(params, &seqs, &x0).unwrap();
    let p = obj.initial_point();
    obj.evaluate(&p, None).unwrap()
}

#[test]
fn ppca_start_matches_reference() {
    let g = golden();
    let x0 = ppca(&anchor_data(), 2);
    let rows = &g["ppca_init"]["X0_first_rows"];
    for i in 0..3 {
        for j in 0..2 {
            let r = rows[i][j].as_f64().unwrap();
            assert!(
                (x0[(i, j)].abs() - r.abs()).abs() < 1e-10,
                "X0[{i},{j}] = {} vs {r}",
                x0[(i, j)]
            );
        }
    }
    // whitened: unit sample variance
    for j in 0..2 {
        let c = x0.column(j);
        let m = c.mean();
        let v = c.iter().map(|v| (v - m).powi(2)).sum::<f64>() / 98.0;
        assert!((v - 1.0).abs() < 1e-10);
    }
}

#[test]
fn gplvm_objective_and_gradient_at_init() {
    let g = golden();
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    let mut obj = GplvmObjective::new(&GplvmParams::default(), &seqs, &x0).unwrap();
    let p = obj.initial_point();
    assert_eq!(p.len(), 99 * 2 + 4);
    let mut grad = vec![0.0; p.len()];
    let f = obj.evaluate(&p, Some(&mut grad)).unwrap();
    let f_ref = g["objective_at_init"]["gplvm_gaussian_prior"]
        .as_f64()
        .unwrap();
    assert!(rel(f, f_ref) < 1e-9, "f = {f:.12} vs {f_ref:.12}");
    assert!(rel(f, 1452.951092762787) < 1e-9);
    let norm = grad.iter().map(|v| v * v).sum::<f64>().sqrt();
    let n_ref = g["gradient_at_init"]["norm"].as_f64().unwrap();
    assert!(rel(norm, n_ref) < 1e-8, "|g| = {norm} vs {n_ref}");
    assert!(rel(norm, 2134.85256941186) < 1e-8);
    let first4 = &g["gradient_at_init"]["first4"];
    for k in 0..4 {
        let r = first4[k].as_f64().unwrap();
        // X0 columns agree with the reference up to sign: compare magnitudes.
        assert!(
            (grad[k].abs() - r.abs()).abs() < 1e-7 * r.abs().max(1.0),
            "g[{k}] {} vs {r}",
            grad[k]
        );
    }
    let kg = &g["gradient_at_init"]["kernel_logparam_grads"];
    for k in 0..4 {
        let r = kg[k].as_f64().unwrap();
        let v = grad[p.len() - 4 + k];
        assert!(rel(v, r) < 1e-8, "kernel grad {k}: {v} vs {r}");
    }
}

#[test]
fn ss_prior_objective_at_init() {
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    let template = Template::mean_of(&x0, &seqs).unwrap();
    let params = GplvmParams {
        prior: LatentPrior::SimpleSequence(SimpleSequencePrior::new(template)),
        ..GplvmParams::default()
    };
    assert_eq!(params.method(), Method::SsGplvm);
    let f = f_at_init(&params);
    let r = golden()["objective_at_init"]["ss_prior"].as_f64().unwrap();
    assert!(rel(f, r) < 1e-9, "f = {f:.10} vs {r:.10}");
    assert!(rel(f, 5430.8256870014) < 1e-9);
}

#[test]
fn gpdm_objective_at_init() {
    let params = GplvmParams {
        dynamics: Some(GpdmDynamics::default()),
        ..GplvmParams::default()
    };
    assert_eq!(params.method(), Method::Gpdm);
    let f = f_at_init(&params);
    let r = golden()["objective_at_init"]["gpdm"].as_f64().unwrap();
    assert!(rel(f, r) < 1e-9, "f = {f:.10} vs {r:.10}");
    assert!(rel(f, 41399.0177551001) < 1e-9);
}

#[test]
fn back_constrained_objective_at_init() {
    let params = GplvmParams {
        back_constraint: Some(BackConstraint::default()),
        ..GplvmParams::default()
    };
    assert_eq!(params.method(), Method::GplvmBack);
    assert_eq!(params.back_constraint.unwrap().inverse_width, 1.0 / 25.0);
    let f = f_at_init(&params);
    let r = golden()["objective_at_init"]["back_constrained"]
        .as_f64()
        .unwrap();
    // The reference interpolates with a 1e-8 ridge, this with GPmat's jittered Cholesky:
    // both reproduce X0 to ~1e-9, hence the looser tolerance.
    assert!(rel(f, r) < 1e-6, "f = {f:.10} vs {r:.10}");
    assert!(rel(f, 1452.95108389576) < 1e-6);
}

#[test]
fn scg_500_iterations_reaches_reference_end_state() {
    let g = golden();
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    let t0 = std::time::Instant::now();
    let model = GplvmParams::default().fit(&seqs, &x0, None).unwrap();
    let el = t0.elapsed();
    let rep = model.report();
    let f_ref = g["D1 ref+netlab-scg forced 500 it"]["f_end"]
        .as_f64()
        .unwrap();
    let f_gpy = g["gpy_fits"]["C1 gpmat-like, paramz SCG forced 500 it"]["f_end"]
        .as_f64()
        .unwrap();
    let th_ref = &g["D1 ref+netlab-scg forced 500 it"]["theta_end"];
    let k = model.kernel();
    eprintln!(
        "500-it SCG: {:.3} ms, f_end {:.6} (ref {f_ref:.6}, GPy {f_gpy:.6}), theta {:?}, n_f {} n_g {} evals {} rejected {}",
        el.as_secs_f64() * 1e3,
        rep.objective,
        k.to_array(),
        rep.function_evaluations,
        rep.gradient_evaluations,
        rep.evaluations,
        rep.rejected_steps
    );
    assert_eq!(rep.stop, StopReason::MaxIterations);
    assert_eq!(rep.iterations, 500);
    assert_eq!(rep.function_evaluations, 501);
    assert!(
        rel(rep.objective, f_ref) < 5e-3,
        "f_end {} vs {f_ref}",
        rep.objective
    );
    assert!(rel(rep.objective, f_gpy) < 5e-3);
    let w_ref = th_ref[3].as_f64().unwrap();
    assert!(
        rel(k.white_variance, w_ref) < 0.05,
        "white {} vs {w_ref}",
        k.white_variance
    );
    // netlab on this start rejects the first 4 steps: the trace starts with 5 equal values.
    let f0 = rep.trace[0];
    assert!(rel(f0, 1452.951092762787) < 1e-9);
    for i in 1..5 {
        assert_eq!(rep.trace[i], f0, "step {i} should be rejected");
    }
    assert!(rep.trace[5] < f0, "step 5 accepted");
    // the reference's flog every 50 iterations: same trajectory within 0.5 %
    let every = g["D1 ref+netlab-scg forced 500 it"]["flog_every50"]
        .as_array()
        .unwrap();
    for (k50, v) in every.iter().enumerate() {
        let v = v.as_f64().unwrap();
        let ours = rep.trace[k50 * 50];
        assert!(rel(ours, v) < 5e-3, "flog[{}] {ours} vs {v}", k50 * 50);
    }
    assert!(!model.collapse().collapsed);
    assert_eq!(model.method(), Method::Gplvm);
    assert_eq!(model.latent_points().shape(), (99, 2));
    let _ = KernelParams::default();
}

/// SS-GPLVM and GPDM, 500 SCG iterations without the early stop (as the reference's
/// `stop_early=False` runs D3/D4): end objectives within 0.5 %.
#[test]
fn scg_500_iterations_ss_gplvm_and_gpdm_reach_reference_end_states() {
    let g = golden();
    let seqs = anchor_sequences();
    let x0 = ppca(seqs.y(), 2);
    let template = Template::mean_of(&x0, &seqs).unwrap();
    let forced = GplvmParams {
        x_tolerance: 0.0,
        f_tolerance: 0.0,
        ..GplvmParams::default()
    };
    for (label, params) in [
        (
            "D4 ref SS-GPLVM + netlab-scg forced 500 it",
            GplvmParams {
                prior: LatentPrior::SimpleSequence(SimpleSequencePrior::new(template)),
                ..forced.clone()
            },
        ),
        (
            "D3 ref GPDM + netlab-scg forced 500 it",
            GplvmParams {
                dynamics: Some(GpdmDynamics::default()),
                ..forced.clone()
            },
        ),
    ] {
        let model = params.fit(&seqs, &x0, None).unwrap();
        let rep = model.report();
        let f_ref = g[label]["f_end"].as_f64().unwrap();
        let n_f = g[label]["n_f"].as_u64().unwrap() as usize;
        eprintln!("{label}: f_end {:.6} vs {f_ref:.6}", rep.objective);
        assert_eq!(rep.iterations, 500);
        assert_eq!(rep.function_evaluations, n_f);
        assert!(
            rel(rep.objective, f_ref) < 5e-3,
            "{label}: {} vs {f_ref}",
            rep.objective
        );
        assert!(!model.collapse().collapsed);
    }
}
