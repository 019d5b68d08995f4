//! Generated movements against real ones: the baselines on hand-made data with known
//! answers, the root search and the calibrated task request, and the leave-one-out
//! benchmark's determinism across thread counts.
// Without the `parallel` feature the thread-count test is left out, and with it its helpers.
#![cfg_attr(not(feature = "parallel"), allow(dead_code, unused_imports))]

use latent_dmp::experiments::ground_truth::BANDWIDTH_GRID;
use latent_dmp::experiments::ground_truth::{
    Cell, GroundTruth, GroundTruthConfig, GroundTruthSet, load_sets, run, subset,
};
use latent_dmp::experiments::{Counter, modulation};
use latent_dmp::init::Init;
use latent_dmp::latent::Method;
use latent_dmp::latent::fit::{FitSpec, SequencePrior};
use latent_dmp::pipeline::baselines::{
    Baselines, Judge, REGISTERED_BLEND_BANDWIDTH, Score, baseline_movements, blend, bracket,
    calibrate_blend, kernel_weights, mean_score, path_and_speed, real_reference, realism_among,
    registered_blend,
};
use latent_dmp::pipeline::task::solve_nearest;
use latent_dmp::pipeline::{Demonstrations, LatentDmpModel, ModelMeta, Request, TaskMode};
use nalgebra::{DMatrix, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;
use std::sync::OnceLock;

fn sets() -> &'static [GroundTruthSet] {
    static S: OnceLock<Vec<GroundTruthSet>> = OnceLock::new();
    S.get_or_init(|| {
        let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"));
        load_sets(dir, 2, 33).unwrap()
    })
}

#[test]
fn both_sets_are_loaded_with_their_hands() {
    let s = sets();
    assert_eq!(s.len(), 2);
    assert_eq!((s[0].demos.demos.len(), s[1].demos.demos.len()), (7, 9));
    assert_eq!(s[0].demos.seqs.lengths(), &[33; 7]);
    assert_ne!(s[0].demos.task_hand(), s[1].demos.task_hand());
}

#[test]
fn solve_nearest_finds_the_root_nearest_the_nominal_value() {
    let mut f = |s: f64| Ok::<_, ()>((s - 1.0) * (s + 1.0) * (s - 3.0));
    for (nominal, root) in [(-2.0, -1.0), (0.8, 1.0), (2.6, 3.0)] {
        let (s, e) = solve_nearest(&mut f, -4.0, 4.0, 40, nominal).unwrap();
        assert!((s - root).abs() < 1e-8 && e < 1e-7, "{nominal}: {s}");
    }
    // no root: the scanned point of the smallest |f|
    let (s, e) = solve_nearest(
        &mut |s: f64| Ok::<_, ()>(1.0 + (s - 0.5).powi(2)),
        0.0,
        1.0,
        10,
        0.0,
    )
    .unwrap();
    assert!((s - 0.5).abs() < 1e-12 && (e - 1.0).abs() < 1e-12);
    // non-finite values are skipped
    let (s, _) = solve_nearest(
        &mut |s: f64| Ok::<_, ()>(if s < 0.0 { f64::NAN } else { s - 0.25 }),
        -1.0,
        1.0,
        8,
        0.0,
    )
    .unwrap();
    assert!((s - 0.25).abs() < 1e-8);
}

#[test]
fn bracket_and_blend_have_known_answers() {
    let v = [0.3, 0.1, 0.2, 0.5];
    assert_eq!(bracket(&v, 0.25), Some((2, 0, 0.5)));
    let (a, b, l) = bracket(&v, 0.4).unwrap();
    assert_eq!((a, b), (0, 3));
    assert!((l - 0.5).abs() < 1e-12);
    // outside: the end pair, λ extrapolated
    let (a, b, l) = bracket(&v, 0.0).unwrap();
    assert_eq!((a, b), (1, 2));
    assert!((l + 1.0).abs() < 1e-12);
    assert_eq!(bracket(&[0.2, 0.2], 0.1), None);
    let y = blend(
        &DMatrix::from_element(3, 2, 1.0),
        &DMatrix::from_element(3, 2, 3.0),
        0.25,
    );
    assert!(y.iter().all(|&x| (x - 1.5).abs() < 1e-15));
}

#[test]
fn calibrated_blend_solves_a_linear_task_exactly() {
    // task = largest entry of column 0; the blend of a zero movement and a ramp to 1 reaches
    // the target at λ = target (also outside [0, 1])
    let a = DMatrix::zeros(5, 2);
    let b = DMatrix::from_fn(5, 2, |i, _| i as f64 / 4.0);
    let task_p = |y: &DMatrix<f64>| Ok(y.column(0).max());
    for target in [0.2, 0.7, 1.4] {
        let (l, e) = calibrate_blend(&a, &b, 0.5, target, &task_p).unwrap();
        assert!((l - target).abs() < 1e-8 && e < 1e-8, "{target}: {l}");
    }
}

#[test]
fn kernel_weights_are_normalised_and_do_not_underflow() {
    let v = [0.0, 0.1, 0.2, 0.3];
    let w = kernel_weights(&v, 0.15, 0.05);
    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    // symmetric about the centre
    assert!((w[0] - w[3]).abs() < 1e-15 && (w[1] - w[2]).abs() < 1e-15 && w[1] > w[0]);
    // a centre far away: all weight on the nearest value, no NaN
    let far = kernel_weights(&v, 50.0, 1e-3);
    assert_eq!(far, vec![0.0, 0.0, 0.0, 1.0]);
    // no bandwidth: the plain mean
    assert_eq!(kernel_weights(&v, 0.0, 0.0), vec![0.25; 4]);
    assert_eq!(kernel_weights(&v, 0.0, f64::INFINITY), vec![0.25; 4]);
}

#[test]
fn registered_blend_of_a_linear_task_reaches_the_target_and_of_equal_movements_is_them() {
    // task = largest entry of column 0; movements 0 and a ramp to 1 with task values 0 and 1:
    // the average at centre c is w_1(c) · ramp, its task value w_1(c) ∈ (0, 1)
    let a = DMatrix::zeros(5, 2);
    let b = DMatrix::from_fn(5, 2, |i, _| i as f64 / 4.0);
    let task = |y: &DMatrix<f64>| Ok(y.column(0).max());
    for target in [0.1, 0.5, 0.93] {
        let (y, e) =
            registered_blend(&[a.clone(), b.clone()], &[0.0, 1.0], target, 1.0, &task).unwrap();
        assert!(e < 1e-8, "{target}: error {e}");
        assert!((y.column(0).max() - target).abs() < 1e-8);
        // a weighted average of the two: proportional to the ramp
        assert!((&y - &b * target).abs().max() < 1e-8);
    }
    // identical movements: the movement itself, whatever the request and bandwidth
    let c = DMatrix::from_fn(7, 3, |i, j| ((i + 2 * j) as f64).sin());
    for kappa in [0.1, 1.0, 10.0] {
        let (y, _) = registered_blend(
            &[c.clone(), c.clone(), c.clone()],
            &[0.1, 0.2, 0.4],
            0.3,
            kappa,
            &task,
        )
        .unwrap();
        assert!((&y - &c).abs().max() < 1e-12);
    }
    // shapes are checked
    crate::common::assert_err_contains(
        registered_blend(
            &[a.clone(), DMatrix::zeros(4, 2)],
            &[0.0, 1.0],
            0.5,
            1.0,
            &task,
        ),
        "invalid registered movements",
    );
    crate::common::assert_err_contains(
        registered_blend(&[a], &[0.0, 1.0], 0.5, 1.0, &task),
        "invalid registered movements",
    );
}

#[test]
fn the_registered_blend_bandwidth_is_the_leave_one_out_choice() {
    // the baselines need no fit: a run without cells computes them and the sensitivity table
    let cfg = GroundTruthConfig {
        cells: Vec::new(),
        sweep_cells: Vec::new(),
        best_modulation_cells: Vec::new(),
        ..GroundTruthConfig::quick(0)
    };
    let g = run(sets(), &cfg, &Counter::default()).unwrap();
    assert_eq!(
        g.registered_blend_sensitivity.len(),
        2 * BANDWIDTH_GRID.len()
    );
    let n_of = |set: &str| g.movements.iter().filter(|m| m.set == set).count() as f64;
    // lowest pooled nMSE among the bandwidths whose mean task error is ≤ 1 cm on both sets
    let mut best = (f64::INFINITY, f64::NAN);
    for &kappa in &BANDWIDTH_GRID {
        let rows: Vec<_> = g
            .registered_blend_sensitivity
            .iter()
            .filter(|b| b.kappa == kappa)
            .collect();
        assert_eq!(rows.len(), 2);
        if rows.iter().any(|b| b.score.task_error_cm > 1.0) {
            continue;
        }
        let total: f64 = rows.iter().map(|b| n_of(&b.set)).sum();
        let pooled: f64 = rows.iter().map(|b| b.score.js * n_of(&b.set)).sum::<f64>() / total;
        if pooled < best.0 {
            best = (pooled, kappa);
        }
    }
    assert_eq!(best.1, REGISTERED_BLEND_BANDWIDTH, "pooled nMSE {}", best.0);
}

/// Scores whose every field tells which baseline and fold it belongs to.
fn tagged(fold: usize) -> Baselines<Score> {
    let mut k = 0.0;
    Baselines::<()>::default().map(|()| {
        k += 1.0;
        let v = 10.0 * fold as f64 + k;
        Score {
            js: v,
            point_rmse_cm: v + 0.1,
            task_error_cm: v + 0.2,
            realism: v + 0.3,
            path_length_cm: v + 0.4,
            peak_speed: v + 0.5,
        }
    })
}

#[test]
fn baselines_serialise_one_key_each_and_average_field_by_field() {
    let b = tagged(0);
    // one top-level key per name, in order, holding that baseline's score
    let v = serde_json::to_value(&b).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut sorted = Baselines::<Score>::NAMES.to_vec();
    sorted.sort_unstable();
    assert_eq!(keys, sorted);
    for (k, (name, s)) in b.each().into_iter().enumerate() {
        assert_eq!(name, Baselines::<Score>::NAMES[k]);
        assert_eq!(s.js, k as f64 + 1.0);
        assert_eq!(
            serde_json::from_value::<Score>(v[name].clone()).unwrap(),
            *s
        );
    }
    assert_eq!(
        serde_json::from_value::<Baselines<Score>>(v.clone()).unwrap(),
        b
    );
    // files written before the registered blend existed still read, with a zero score there
    let mut old = v.clone();
    old.as_object_mut().unwrap().remove("registered_blend");
    let back: Baselines<Score> = serde_json::from_value(old).unwrap();
    assert_eq!(back.registered_blend, Score::default());
    assert_eq!(back.joint_dmp, b.joint_dmp);
    // any other missing key is an error naming it
    let mut broken = v;
    broken.as_object_mut().unwrap().remove("blend");
    let e = serde_json::from_value::<Baselines<Score>>(broken).unwrap_err();
    assert!(e.to_string().contains("blend"), "{e}");
    // the mean of several folds is the field-wise mean of each baseline's scores
    let folds = [tagged(0), tagged(1), tagged(3)];
    let m = Baselines::mean(folds.iter());
    for (k, (_, s)) in m.each().into_iter().enumerate() {
        let each: Vec<Score> = folds.iter().map(|f| *f.each()[k].1).collect();
        assert_eq!(*s, mean_score(&each));
        assert!((s.js - (40.0 / 3.0 + k as f64 + 1.0)).abs() < 1e-12);
    }
    // try_map stops at the first error
    let mut seen = 0;
    let r: Result<Baselines<()>, usize> = b.try_map(|s| {
        seen += 1;
        if s.js == 3.0 { Err(seen) } else { Ok(()) }
    });
    assert_eq!(r, Err(3));
}

#[test]
fn realism_among_real_movements_is_reciprocal_and_brackets_its_means() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for _ in 0..50 {
        let n = rng.random_range(2..12);
        let ps: Vec<(f64, f64)> = (0..n)
            .map(|_| {
                (
                    rng.random_range(50.0..200.0),
                    rng.random_range(100.0..600.0),
                )
            })
            .collect();
        let r = realism_among(&ps).unwrap();
        // the pair (j, k) scores the reciprocal of (k, j): min·max = 1, mean ≥ 1
        assert!((r.min * r.max - 1.0).abs() < 1e-12, "{r:?}");
        assert!(r.mean >= 1.0 - 1e-12);
        assert!(r.min <= r.held_out_mean_min && r.held_out_mean_min <= r.mean);
        assert!(r.mean <= r.held_out_mean_max && r.held_out_mean_max <= r.max);
        // it is the realism a judge gives: the longest-and-fastest judged against the slowest
        let key = |&(l, s): &(f64, f64)| l * s;
        let hi = ps.iter().copied().map(|p| key(&p)).fold(0.0, f64::max);
        let lo = ps
            .iter()
            .copied()
            .map(|p| key(&p))
            .fold(f64::INFINITY, f64::min);
        assert!((r.max - (hi / lo).sqrt()).abs() < 1e-12 * r.max);
    }
    assert_eq!(realism_among(&[(1.0, 1.0)]), None);
    // equal movements: every value is 1
    let r = realism_among(&[(3.0, 4.0); 3]).unwrap();
    assert_eq!((r.min, r.max, r.mean), (1.0, 1.0, 1.0));
}

#[test]
fn path_and_speed_of_a_straight_uniform_path() {
    // 11 points, 1 cm apart: length 10 cm, peak speed 10 cm per duration
    let v: Vec<Vector3<f64>> = (0..11)
        .map(|i| Vector3::new(0.01 * i as f64, 0.0, 0.0))
        .collect();
    let (l, s) = path_and_speed(&v);
    assert!((l - 10.0).abs() < 1e-12 && (s - 10.0).abs() < 1e-12);
    // one step twice as long: peak speed doubles, the length grows by one step
    let mut w = v.clone();
    for p in w.iter_mut().skip(6) {
        p.x += 0.01;
    }
    let (l2, s2) = path_and_speed(&w);
    assert!((l2 - 11.0).abs() < 1e-12 && (s2 - 20.0).abs() < 1e-12);
}

/// The judge of `real` against the training movements of `train`, and their measured task
/// values (peak wrist heights).
fn judge_and_task_values<'a>(
    train: &'a Demonstrations,
    real: &DMatrix<f64>,
) -> (Judge<'a>, Vec<f64>) {
    let judge = Judge::new(
        &train.body,
        train.task_point().unwrap(),
        train.seqs.y(),
        real.clone(),
    )
    .unwrap();
    let values = (0..train.seqs.n_seq())
        .map(|s| {
            train
                .body
                .peak_hand_height(&train.seqs.sequence(s), train.task_hand())
                .unwrap()
        })
        .collect();
    (judge, values)
}

#[test]
fn baselines_reproduce_a_training_movement_asked_for_at_its_own_task_value() {
    let set = &sets()[0];
    let train = subset(&set.demos, &[0, 1, 2, 3]).unwrap();
    for k in [0, 1, 3] {
        let real = train.seqs.sequence(k);
        let (judge, values) = judge_and_task_values(&train, &real);
        assert!((judge.task_value - values[k]).abs() < 1e-15);
        let moves = baseline_movements(&train.seqs, &values, &judge, &Default::default()).unwrap();
        // the nearest in task value is the movement itself; so is the best training movement
        assert_eq!(&moves.nearest_task_copy, &real);
        assert_eq!(&moves.best_demo, &real);
        let s = judge.score(&real).unwrap();
        assert!(s.js == 0.0 && s.point_rmse_cm == 0.0 && s.task_error_cm == 0.0);
        assert!((s.realism - 1.0).abs() < 1e-12);
        // the blend at λ ∈ {0, 1} of its bracketing pair is the movement itself
        let e = (&moves.blend - &real).abs().max();
        assert!(e < 1e-12, "blend differs by {e}");
        // the calibrated blend reaches the task value
        let c = judge.score(&moves.calibrated_blend).unwrap();
        assert!(c.task_error_cm < 1e-6, "{}", c.task_error_cm);
        // so does the registered blend within the benchmark's 1 cm (registration reads
        // between frames, which can lower the peak of the highest movement below its own
        // value)
        let r = judge.score(&moves.registered_blend).unwrap();
        assert!(r.task_error_cm < 1.0, "{}", r.task_error_cm);
        // the mean is the mean
        let mut mean = DMatrix::zeros(33, train.seqs.dim());
        for s in 0..4 {
            mean += train.seqs.sequence(s) / 4.0;
        }
        assert!((&moves.mean_demo - mean).abs().max() < 1e-12);
        // the joint-space DMP is the one learned on the movement itself, run between its own
        // first and last poses (the blended endpoints at λ ∈ {0, 1})
        let j = &moves.joint_dmp;
        let own = modulation::learn(&Default::default(), &real).unwrap();
        let (z0, g) = modulation::endpoints(&real);
        let want = modulation::generate(&own, &z0, &g, 33).unwrap();
        assert!((j - want).abs().max() < 1e-12);
        assert!((j.row(0) - real.row(0)).abs().max() < 1e-9);
    }
}

#[test]
fn calibrated_task_requests_reach_the_requested_value() {
    let set = &sets()[0];
    let train = subset(&set.demos, &[0, 1, 2]).unwrap();
    let (seqs, mut meta) = ModelMeta::from_demonstrations(train, Vec::new());
    meta.task_mode = TaskMode::Calibrated;
    let spec = FitSpec {
        method: Method::Pca,
        ..FitSpec::default()
    };
    let model = LatentDmpModel::fit(&seqs, &spec, meta, None).unwrap();
    let (lo, hi) = model.task.as_ref().unwrap().range();
    let mut interpolated = model.clone();
    interpolated.task.as_mut().unwrap().mode = TaskMode::Interpolated;
    let mut worst_interpolated: f64 = 0.0;
    for i in 0..=8 {
        let h = lo + (hi - lo) * i as f64 / 8.0;
        let g = model.generate(&Request::task(h), 33).unwrap();
        let got = model
            .body
            .peak_hand_height(&g.joints, model.task_hand())
            .unwrap();
        assert!(
            (got - h).abs() < 1e-4,
            "h {h}: calibrated movement peaks at {got}"
        );
        let g = interpolated.generate(&Request::task(h), 33).unwrap();
        let got = model
            .body
            .peak_hand_height(&g.joints, model.task_hand())
            .unwrap();
        worst_interpolated = worst_interpolated.max((got - h).abs());
    }
    // the uncalibrated map misses (the DMP learned on one punch, modulated to others)
    assert!(worst_interpolated > 1e-3, "{worst_interpolated}");
    // the range check stays
    crate::common::assert_err_contains(
        model.generate(&Request::task(hi + 0.1), 33),
        "is outside the demonstrated range",
    );
}

#[test]
fn real_reference_of_offset_movements_has_the_known_answer_and_obeys_the_decomposition() {
    // a real punch R, training movements R + a_k in every entry, a normalisation of variance
    // 1 in every channel: nMSE(R + a, R) = a², so the real mean is mean(a²), the mean
    // movement R + ā scores ā², and the spread is the variance of the a_k
    let set = &sets()[0];
    let real = set.demos.seqs.sequence(0);
    let d = real.ncols();
    let norm = DMatrix::from_fn(2, d, |i, _| 2.0 * i as f64);
    let judge = Judge::new(
        &set.demos.body,
        set.demos.task_point().unwrap(),
        &norm,
        real.clone(),
    )
    .unwrap();
    let a = [0.1, 0.2, 0.6];
    let moves: Vec<DMatrix<f64>> = a.iter().map(|&x| real.add_scalar(x)).collect();
    let r = real_reference(&moves, &judge).unwrap();
    let mean_sq = a.iter().map(|x| x * x).sum::<f64>() / 3.0;
    let abar = a.iter().sum::<f64>() / 3.0;
    assert!(
        (r.real_mean.js - mean_sq).abs() < 1e-12,
        "{}",
        r.real_mean.js
    );
    assert!(
        (r.spread_js - (mean_sq - abar * abar)).abs() < 1e-12,
        "{}",
        r.spread_js
    );
    // the other fields are the means of the movements' own scores
    let each: Vec<Score> = moves.iter().map(|y| judge.score(y).unwrap()).collect();
    assert_eq!(r.real_mean, mean_score(&each));
    // on real punches and a random held-out one, fold by fold: real mean = mean + spread,
    // against the benchmark's own mean movement
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for set in sets() {
        let n = set.demos.demos.len();
        let k = rng.random_range(0..n);
        let keep: Vec<usize> = (0..n).filter(|&i| i != k).collect();
        let train = subset(&set.demos, &keep).unwrap();
        let real = set.demos.seqs.sequence(k);
        let (judge, values) = judge_and_task_values(&train, &real);
        let b = baseline_movements(&train.seqs, &values, &judge, &Default::default()).unwrap();
        let seqs: Vec<DMatrix<f64>> = (0..train.seqs.n_seq())
            .map(|s| train.seqs.sequence(s))
            .collect();
        let r = real_reference(&seqs, &judge).unwrap();
        let mean_js = judge.score(&b.mean_demo).unwrap().js;
        assert!(
            (r.real_mean.js - (mean_js + r.spread_js)).abs() < 1e-10 * r.real_mean.js,
            "{}: {} against {} + {}",
            set.name,
            r.real_mean.js,
            mean_js,
            r.spread_js
        );
        // real punches differ: a real punch scores worse than their mean
        assert!(r.spread_js > 0.0 && r.real_mean.js > mean_js);
    }
    // bad input is an error naming the field
    let e = real_reference(&[], &judge).unwrap_err();
    assert!(e.to_string().contains("training movements"), "{e}");
    let e = real_reference(&[DMatrix::zeros(4, d)], &judge).unwrap_err();
    assert!(e.to_string().contains("shape"), "{e}");
}

fn small(seed: u64) -> GroundTruthConfig {
    let cell = |method| Cell::new(method, Init::Lines);
    GroundTruthConfig {
        cells: vec![
            cell(Method::Pca),
            cell(Method::SsGplvm),
            Cell {
                prior: SequencePrior::TaskAligned,
                ..cell(Method::SsGplvm)
            },
        ],
        sweep_cells: Vec::new(),
        best_modulation_cells: vec![cell(Method::SsGplvm)],
        max_iterations: 8,
        best_modulation_max_iterations: 3,
        figure_cell: cell(Method::SsGplvm),
        ..GroundTruthConfig::quick(seed)
    }
}

fn strip(mut g: GroundTruth) -> GroundTruth {
    g.seconds = 0.0;
    for r in &mut g.rows {
        r.fit_seconds = 0.0;
    }
    g
}

#[test]
#[cfg(feature = "parallel")]
fn same_seed_same_numbers_whatever_the_thread_count() {
    // the left jabs only, to keep the test short
    let one = &sets()[..1];
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let a = pool(1).install(|| run(one, &small(5), &Counter::default()).unwrap());
    let b = pool(2).install(|| run(one, &small(5), &Counter::default()).unwrap());
    let (a, b) = (strip(a), strip(b));
    assert_eq!(a, b);
    assert_eq!(a.rows.len(), 7 * 3);
    assert_eq!(a.means.len(), 3);
    for m in &a.means {
        let gap = m.real_mean.js - (m.baselines.mean_demo.js + m.spread_js);
        assert!(gap.abs() < 1e-10 * m.real_mean.js, "{gap}");
    }
    assert!(a.means.iter().any(|m| m.method == "ss-gplvm-task"));
    assert_eq!(a.figures.len(), 1);
    // the real movements' realism range is that of their path lengths and peak speeds
    let ps: Vec<(f64, f64)> = a
        .movements
        .iter()
        .map(|m| (m.path_length_cm, m.peak_speed))
        .collect();
    assert_eq!(a.real_realism.len(), 1);
    assert_eq!(a.real_realism[0].set, a.movements[0].set);
    assert_eq!(Some(a.real_realism[0].range), realism_among(&ps));
    for r in &a.rows {
        // the real-movement reference and its decomposition, in every row
        let gap = r.real_mean.js - (r.baselines.mean_demo.js + r.spread_js);
        assert!(gap.abs() < 1e-10 * r.real_mean.js, "{gap}");
        assert!(r.task.js.is_finite() && r.task.task_error_cm.is_finite());
        assert_eq!(r.variants.len(), 12);
        assert_eq!(r.best_modulation.is_some(), r.method == "ss-gplvm");
    }
}
