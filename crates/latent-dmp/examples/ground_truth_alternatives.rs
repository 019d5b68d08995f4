//! Alternatives to the task-conditioned movement measured on the ground-truth benchmark's
//! leave-one-out folds and not kept (see the README, "Generated movements against real
//! ones"): leave-one-out means per set of
//!
//! * the registered blend at the mean landmark (the benchmark's baseline) and warped to the
//!   held-out movement's own landmark (an oracle: how much the unpredictable timing costs);
//! * the registered blend with local-linear instead of kernel weights;
//! * the training movement closest to the held-out one in wrist RMS, as recorded and
//!   registered at the held-out movement's own landmark (oracles: how close one real punch of
//!   the actor comes);
//! * each latent model of `methods` (default `ss-gplvm,ukr`) fitted on the registered
//!   movements: its default task request; a DMP learned per request on the kernel-weighted
//!   mean latent trajectory; and the registered, kernel-weighted average of its modulated
//!   movements with one DMP per training sequence.
//!
//! It also prints every movement's task value and landmark time of full extension.
//!
//! ```sh
//! cargo run --release -p latent-dmp --example ground_truth_alternatives -- [iterations] [methods]
//! ```
//!
//! `methods` is a comma-separated list; `-` runs none (the baselines and oracles only).

use latent_dmp::experiments::ground_truth::{load_sets, subset};
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::latent::{LatentModel, Method};
use latent_dmp::pipeline::baselines::{
    Judge, REGISTERED_BLEND_BANDWIDTH, Score, calibrate_centre, kernel_weights, mean_score,
    peak_height, registered_blend, relative_bandwidth, weighted_average,
};
use latent_dmp::pipeline::registration::{extension_landmarks, register, warp};
use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, PipelineError, Request, modulation};
use latent_dmp::sequences::Sequences;
use nalgebra::DMatrix;
use std::collections::BTreeMap;

/// Local-linear weights at `c`: kernel weights corrected for the local slope (they sum to 1
/// and reproduce a movement linear in the task value exactly).
fn local_linear_weights(values: &[f64], c: f64, bandwidth: f64) -> Vec<f64> {
    let w = kernel_weights(values, c, bandwidth);
    let s1: f64 = w.iter().zip(values).map(|(w, h)| w * (h - c)).sum();
    let s2: f64 = w.iter().zip(values).map(|(w, h)| w * (h - c).powi(2)).sum();
    if s2 <= 1e-12 {
        return w;
    }
    let l: Vec<f64> = w
        .iter()
        .zip(values)
        .map(|(w, h)| w * (s2 - (h - c) * s1))
        .collect();
    let sum: f64 = l.iter().sum();
    l.into_iter().map(|x| x / sum).collect()
}

/// The movement of `ys` closest to the judge's real movement in wrist RMS.
fn closest<'a>(
    judge: &Judge<'_>,
    ys: &'a [DMatrix<f64>],
) -> Result<&'a DMatrix<f64>, PipelineError> {
    let mut best = (f64::INFINITY, &ys[0]);
    for y in ys {
        let e = judge.score(y)?.point_rmse_cm;
        if e < best.0 {
            best = (e, y);
        }
    }
    Ok(best.1)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let iterations = args.get(1).map_or(Ok(500), |a| a.parse::<usize>())?;
    let methods: Vec<Method> = args
        .get(2)
        .map_or("ss-gplvm,ukr", String::as_str)
        .split(',')
        .filter(|m| *m != "-")
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data");
    let sets = load_sets(dir, 2, 33)?;
    let kappa = REGISTERED_BLEND_BANDWIDTH;
    for set in &sets {
        let d = &set.demos;
        let n = d.demos.len();
        let all: Vec<DMatrix<f64>> = (0..n).map(|s| d.seqs.sequence(s)).collect();
        let own_landmarks = extension_landmarks(&d.body, d.task_point().unwrap(), &all)?;
        println!(
            "{} (n = {n}): task value (m), landmark of full extension",
            set.name
        );
        for (k, y) in all.iter().enumerate() {
            let h = peak_height(&d.body.hand_vectors(y, d.task_hand())?);
            println!(
                "  {:<12} {h:>7.3} {:>6.3}",
                d.demos[k].label, own_landmarks[k]
            );
        }
        let mut res: BTreeMap<String, Vec<Score>> = BTreeMap::new();
        for k in 0..n {
            let keep: Vec<usize> = (0..n).filter(|&i| i != k).collect();
            let train = subset(d, &keep)?;
            let judge = Judge::new(
                &train.body,
                train.task_point().unwrap(),
                train.seqs.y(),
                all[k].clone(),
            )?;
            let h = judge.task_value;
            let seqs: Vec<DMatrix<f64>> = keep.iter().map(|&i| all[i].clone()).collect();
            let task =
                |y: &DMatrix<f64>| Ok(peak_height(&train.body.hand_vectors(y, train.task_hand())?));
            let values: Vec<f64> = seqs
                .iter()
                .map(&task)
                .collect::<Result<_, PipelineError>>()?;
            let bandwidth = relative_bandwidth(&values, kappa);
            let landmarks = extension_landmarks(&train.body, train.task_point().unwrap(), &seqs)?;
            let (reg, target) = register(&seqs, &landmarks)?;
            let mut push = |name: String, y: &DMatrix<f64>| -> Result<(), PipelineError> {
                res.entry(name).or_default().push(judge.score(y)?);
                Ok(())
            };
            // registered blend, at the mean landmark and at the held-out movement's own
            let (rb, _) = registered_blend(&reg, &values, h, kappa, &task)?;
            push("registered blend (baseline)".into(), &rb)?;
            push(
                "registered blend at the real landmark (oracle)".into(),
                &warp(&rb, target, own_landmarks[k])?,
            )?;
            let weights = kernel_weights(&values, h, bandwidth);
            let predicted: f64 = weights.iter().zip(&landmarks).map(|(w, l)| w * l).sum();
            push(
                "registered blend at the kernel-weighted landmark".into(),
                &warp(&rb, target, predicted)?,
            )?;
            let (ll, _) = calibrate_centre(
                &|c| weighted_average(&reg, &local_linear_weights(&values, c, bandwidth)),
                &values,
                h,
                &task,
            )?;
            push("registered blend, local-linear weights".into(), &ll)?;
            // the closest single training movement in wrist RMS (sees the answer)
            push(
                "closest training movement in wrist RMS (oracle)".into(),
                closest(&judge, &seqs)?,
            )?;
            let at_own = reg
                .iter()
                .map(|y| warp(y, target, own_landmarks[k]))
                .collect::<Result<Vec<_>, _>>()?;
            push(
                "closest registered at the real landmark (oracle)".into(),
                closest(&judge, &at_own)?,
            )?;
            // each latent model fitted on the registered movements
            for &method in &methods {
                let mut rtrain = subset(d, &keep)?;
                rtrain.seqs = Sequences::new(&reg)?;
                let (rseqs, meta) = ModelMeta::from_demonstrations(rtrain, Vec::new());
                let spec = FitSpec {
                    method,
                    max_iterations: iterations,
                    seed: k as u64,
                    ..FitSpec::default()
                };
                let model = LatentDmpModel::fit(&rseqs, &spec, meta, None)?;
                let request = Request::task(h).extrapolating();
                let name = |what: &str| format!("{} on registered, {what}", method.name());
                push(
                    name("default request"),
                    &model.generate(&request, 33)?.joints,
                )?;
                let z = model.latent.latent_points().clone();
                let latent: Vec<DMatrix<f64>> = (0..reg.len())
                    .map(|s| model.training.split_rows(&z, s))
                    .collect();
                let mut m = model.clone();
                m.dmp = modulation::learn(
                    &m.provenance.dmp,
                    &weighted_average(&latent, &kernel_weights(&values, h, bandwidth)),
                )?;
                push(
                    name("DMP on the weighted mean latent"),
                    &m.generate(&request, 33)?.joints,
                )?;
                let mut members = Vec::new();
                for zs in &latent {
                    let mut m = model.clone();
                    m.dmp = modulation::learn(&m.provenance.dmp, zs)?;
                    members.push(m.generate(&request, 33)?.joints);
                }
                let member_landmarks =
                    extension_landmarks(&train.body, train.task_point().unwrap(), &members)?;
                let (members, _) = register(&members, &member_landmarks)?;
                push(
                    name("average of one DMP per sequence"),
                    &weighted_average(&members, &kernel_weights(&values, h, bandwidth)),
                )?;
            }
        }
        for (name, v) in &res {
            let s = mean_score(v);
            println!(
                "  {name:<50} nMSE {:>5.2}  wrist RMS {:>5.1} cm  task error {:>4.2} cm  realism {:>4.2}",
                s.js, s.point_rmse_cm, s.task_error_cm, s.realism
            );
        }
    }
    Ok(())
}
