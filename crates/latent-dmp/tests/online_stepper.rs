//! Online execution (`pipeline::Stepper`) on the three training punches of CMU 13_17 and on
//! small models of every method: reproduction of `generate` at 1 ms steps and at varying
//! steps, the analytic Jacobians of every mapping against central differences, goal and τ
//! changes (continuity of the commanded position and velocity, convergence), phase stopping,
//! joint limits, and bad input leaving the state unchanged.

#![allow(clippy::needless_range_loop)]

use latent_dmp::Sequences;
use latent_dmp::dmp::{Dmp, DmpParams, Formulation, GoalScaling, GoalSwitch};
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::latent::{LatentModel, Method};
use latent_dmp::pipeline::retime::AccelerationLimit;
use latent_dmp::pipeline::{
    Goal, JointLimits, LatentDmpModel, ModelMeta, PoseMap, Request, SpeedLimit, StepError, Stepper,
    StepperOptions,
};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::{Arc, OnceLock};

use crate::common;

fn model() -> &'static Arc<LatentDmpModel> {
    static M: OnceLock<Arc<LatentDmpModel>> = OnceLock::new();
    M.get_or_init(|| Arc::new(common::punch_model(60, None)))
}

fn stepper(req: &Request, options: StepperOptions) -> Stepper {
    Stepper::shared(model().clone(), req, options).unwrap()
}

/// The default options without the speed envelope: the latent DMP's own timing, which
/// `generate` samples (the envelope has its tests in `speed_envelope`).
fn own_timing() -> StepperOptions {
    StepperOptions {
        speed_limit: SpeedLimit::Off,
        acceleration_limit: AccelerationLimit::Off,
        ..StepperOptions::default()
    }
}

fn max_abs_diff(a: &[f64], b: impl IntoIterator<Item = f64>) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// A request half-way between the high and the very low punch whose duration is a whole
/// number `k` of milliseconds; returns it and `k`.
fn whole_ms_request() -> (Request, usize) {
    let m = model();
    let base = Request::interpolate(0, 2, 0.5);
    let (_, _, d) = m.resolve(&base).unwrap();
    let k = (d / 1e-3).round() as usize;
    (base.with_tau(d / (k as f64 * 1e-3)), k)
}

#[test]
fn stepping_at_one_millisecond_reproduces_generate() {
    let m = model();
    let (req, k) = whole_ms_request();
    let generated = m.generate(&req, k + 1).unwrap();
    assert!((generated.frame_time - 1e-3).abs() < 1e-15);
    let (_, gen_vel) = PoseMap::new(m)
        .unwrap()
        .map_rows(&generated.latent, &generated.latent_velocity)
        .unwrap();
    let mut st = stepper(&req, own_timing());
    let mut worst = max_abs_diff(
        &st.command().positions,
        generated.joints.row(0).iter().copied(),
    );
    let mut worst_vel = 0.0f64;
    for i in 1..=k {
        let cmd = st.step(1e-3, None).unwrap();
        worst = worst.max(max_abs_diff(
            &cmd.positions,
            generated.joints.row(i).iter().copied(),
        ));
        worst_vel = worst_vel.max(max_abs_diff(
            &cmd.velocities,
            gen_vel.row(i).iter().copied(),
        ));
    }
    eprintln!(
        "{k} steps of 1 ms: max position difference {worst:e} rad, velocity {worst_vel:e} rad/s"
    );
    assert!(st.is_done(), "phase clock at the end of {k} steps");
    assert!(worst < 1e-6, "max |stepped - generated| = {worst:e} rad");
    // Velocities: the generator's RK4 velocity through the same Jacobian.
    assert!(
        worst_vel < 1e-5,
        "max velocity difference {worst_vel:e} rad/s"
    );
    // The joints really move (the comparison is not trivially met).
    let span = (0..m.data_dim())
        .map(|j| {
            let c = generated.joints.column(j);
            c.max() - c.min()
        })
        .fold(0.0, f64::max);
    assert!(span > 0.5, "largest joint excursion {span} rad");
}

#[test]
fn varying_steps_reach_the_generated_end_pose() {
    let m = model();
    let req = Request::interpolate(0, 1, 0.3);
    let generated = m.generate(&req, 33).unwrap();
    let mut st = stepper(&req, own_timing());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut dts: Vec<f64> = Vec::new();
    let mut total = 0.0;
    while total < generated.duration {
        let dt = rng.random_range(0.4e-3..1.6e-3);
        dts.push(dt);
        total += dt;
    }
    // Scale so that the steps end exactly at the duration.
    let scale = generated.duration / total;
    for dt in dts {
        st.step(dt * scale, None).unwrap();
    }
    assert!((st.time() - generated.duration).abs() < 1e-12);
    let last = generated.joints.row(32);
    let e = max_abs_diff(&st.command().positions, last.iter().copied());
    eprintln!("varying steps: end pose within {e:e} rad");
    assert!(
        e < 1e-6,
        "end pose differs by {e:e} rad after varying steps"
    );
}

/// A model of `method` on small smooth data (3 sequences × 12 frames × 4 channels).
fn small_model(method: Method, inducing: Option<usize>) -> LatentDmpModel {
    let demos: Vec<DMatrix<f64>> = (0..3)
        .map(|s| {
            let a = 1.0 + 0.3 * s as f64;
            DMatrix::from_fn(12, 4, |i, j| {
                let u = i as f64 / 11.0;
                a * (2.0 * u + 0.7 * j as f64).sin() + 0.2 * u * j as f64
            })
        })
        .collect();
    let seqs = Sequences::new(&demos).unwrap();
    let spec = FitSpec {
        method,
        latent_dim: 2,
        max_iterations: 30,
        inducing_points: inducing,
        ..FitSpec::default()
    };
    LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap()
}

#[test]
fn every_mapping_and_its_jacobian_agree_with_the_model_and_central_differences() {
    let cases = [
        (Method::Joint, None),
        (Method::Pca, None),
        (Method::Gtm, None),
        (Method::Ukr, None),
        (Method::Gplvm, None),
        (Method::SsGplvm, None),
        (Method::SsGplvm, Some(8)),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (method, inducing) in cases {
        let m = small_model(method, inducing);
        let (q, d) = (m.latent_dim(), m.data_dim());
        let mut map = PoseMap::new(&m).unwrap();
        let pts = m.latent.latent_points();
        let (mut y, mut yd) = (vec![0.0; d], vec![0.0; d]);
        let (mut yp, mut ym, mut scratch) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
        for trial in 0..20 {
            // Near the training points (where the mappings vary), perturbed.
            let r = rng.random_range(0..pts.nrows());
            let z: Vec<f64> = (0..q)
                .map(|k| pts[(r, k)] + 0.3 * rng.random_range(-1.0..1.0))
                .collect();
            let zd: Vec<f64> = (0..q).map(|_| rng.random_range(-1.0..1.0)).collect();
            map.map(&z, &zd, &mut y, &mut yd).unwrap();
            let reference = m
                .latent
                .map_to_data(&DMatrix::from_row_slice(1, q, &z))
                .unwrap();
            let e = max_abs_diff(&y, reference.row(0).iter().copied());
            assert!(
                e < 1e-10,
                "{method:?}/{inducing:?} trial {trial}: mean {e:e}"
            );
            let h = 1e-5;
            let zp: Vec<f64> = z.iter().zip(&zd).map(|(a, b)| a + h * b).collect();
            let zm: Vec<f64> = z.iter().zip(&zd).map(|(a, b)| a - h * b).collect();
            map.map(&zp, &zd, &mut yp, &mut scratch).unwrap();
            map.map(&zm, &zd, &mut ym, &mut scratch).unwrap();
            for j in 0..d {
                let fd = (yp[j] - ym[j]) / (2.0 * h);
                let err = (fd - yd[j]).abs() / 1f64.max(fd.abs());
                assert!(
                    err < 1e-6,
                    "{method:?}/{inducing:?} trial {trial} channel {j}: J z' = {} vs {fd}",
                    yd[j]
                );
            }
        }
        // Wrong lengths are errors.
        common::assert_err_contains(
            map.map(&vec![0.0; q + 1], &zd0(q), &mut y, &mut yd),
            &format!("latent point: expected {q}, found {}", q + 1),
        );
    }
}

fn zd0(q: usize) -> Vec<f64> {
    vec![0.0; q]
}

#[test]
fn every_method_steps_and_reproduces_its_generate() {
    for (method, inducing) in [
        (Method::Joint, None),
        (Method::Pca, None),
        (Method::Gtm, None),
        (Method::Ukr, None),
        (Method::SsGplvm, Some(8)),
    ] {
        let m = small_model(method, inducing);
        let base = Request::interpolate(0, 2, 0.5);
        let (_, _, d) = m.resolve(&base).unwrap();
        let k = (d / 1e-3).round() as usize;
        let req = base.with_tau(d / (k as f64 * 1e-3));
        let generated = m.generate(&req, k + 1).unwrap();
        let mut st = Stepper::new(&m, &req, own_timing()).unwrap();
        let mut worst = 0.0f64;
        for i in 1..=k {
            let cmd = st.step(1e-3, None).unwrap();
            worst = worst.max(max_abs_diff(
                &cmd.positions,
                generated.joints.row(i).iter().copied(),
            ));
        }
        eprintln!("{method:?}: {worst:e}");
        assert!(worst < 1e-6, "{method:?}: {worst:e}");
    }
}

/// Largest change of the commanded positions and velocities from one step to the next over
/// `steps` steps of `dt`, with `change` applied before step `at`: `(at the change, before
/// it)` for positions and for velocities.
fn jumps(
    st: &mut Stepper,
    dt: f64,
    steps: usize,
    at: usize,
    change: &mut dyn FnMut(&mut Stepper),
) -> ((f64, f64), (f64, f64)) {
    let (mut p_at, mut p_before, mut v_at, mut v_before) = (0.0, 0.0f64, 0.0, 0.0f64);
    let mut prev = st.command().clone();
    for i in 0..steps {
        if i == at {
            change(st);
        }
        let cmd = st.step(dt, None).unwrap().clone();
        let dp = max_abs_diff(&cmd.positions, prev.positions.iter().copied());
        let dv = max_abs_diff(&cmd.velocities, prev.velocities.iter().copied());
        if i == at {
            (p_at, v_at) = (dp, dv);
        } else if i < at {
            p_before = p_before.max(dp);
            v_before = v_before.max(dv);
        }
        prev = cmd;
    }
    ((p_at, p_before), (v_at, v_before))
}

/// Switch the goal of the first punch half-way to `new_goal` with `scaling`, at 1 ms and at
/// 0.5 ms steps: checks continuity and convergence; returns the largest latent distance
/// from the new goal after the switch.
fn check_goal_switch(new_goal: &[f64], scaling: GoalScaling, name: &str) -> f64 {
    check_goal_switch_with(new_goal, GoalSwitch::Immediate(scaling), name)
}

fn check_goal_switch_with(new_goal: &[f64], switch: GoalSwitch, name: &str) -> f64 {
    let m = model();
    let req = Request::interpolate(0, 0, 0.0);
    let duration = m.resolve(&req).unwrap().2;
    let options = StepperOptions {
        goal_switch: switch,
        ..own_timing()
    };
    let mut results = Vec::new();
    let mut excursion = 0.0f64;
    for dt in [1e-3, 0.5e-3] {
        let mut st = stepper(&req, options.clone());
        let half = (0.5 * duration / dt).round() as usize;
        let g = new_goal.to_vec();
        let r = jumps(&mut st, dt, half + 1, half, &mut |s: &mut Stepper| {
            s.set_goal(&Goal::Latent(g.clone())).unwrap()
        });
        results.push(r);
        assert_eq!(st.dmp().goal(), new_goal);
        // Converges to the new goal's pose.
        for _ in 0..(6.0 * duration / dt) as usize {
            let c = st.step(dt, None).unwrap();
            excursion = excursion.max(max_abs_diff(&c.latent, new_goal.iter().copied()));
        }
        let mut map = PoseMap::new(m).unwrap();
        let (mut y, mut yd) = (vec![0.0; m.data_dim()], vec![0.0; m.data_dim()]);
        map.map(new_goal, &[0.0, 0.0], &mut y, &mut yd).unwrap();
        let e = max_abs_diff(&st.command().positions, y.iter().copied());
        assert!(
            e < 1e-3,
            "{name}, dt {dt}: {e} rad from the new goal's pose"
        );
    }
    let (((p1, pb1), (v1, vb1)), ((p2, _), (v2, _))) = (results[0], results[1]);
    eprintln!(
        "{name}: change at the switch {p1:.3e} rad (before: up to {pb1:.3e}), \
         {v1:.3e} rad/s (before: up to {vb1:.3e}); at dt/2 {p2:.3e}, {v2:.3e}; \
         latent excursion {excursion:.3}"
    );
    // At the switch the position changes by no more than a step's worth ...
    assert!(p1 <= 1.5 * pb1, "{name}: position change {p1} vs {pb1}");
    // ... and both changes shrink with the step: O(dt), no jump.
    assert!(
        p2 < 0.6 * p1 && v2 < 0.6 * v1,
        "{name}: {p1} -> {p2}, {v1} -> {v2}"
    );
    excursion
}

#[test]
fn a_goal_switch_is_continuous_and_converges_to_the_new_goal() {
    let m = model();
    // Table I rescaling, a goal moved along the first latent dimension.
    let mut g = m.demos[0].g.clone();
    g[0] += 0.4;
    check_goal_switch(&g, GoalScaling::Rescale, "rescaled");
    // The very low punch's goal: its second latent coordinate differs by 2.5 while the first
    // punch's start and goal differ there by 0.026, so rescaling multiplies the forcing term
    // by about -95; keeping the scale converges without that excursion.
    let g2 = m.demos[2].g.clone();
    let kept = check_goal_switch(&g2, GoalScaling::Keep, "kept scale");
    let rescaled = check_goal_switch(&g2, GoalScaling::Rescale, "rescaled, far goal");
    let start_gap = max_abs_diff(&m.demos[0].g, g2.iter().copied());
    assert!(
        kept <= 1.5 * start_gap,
        "kept: excursion {kept} vs gap {start_gap}"
    );
    assert!(
        rescaled > 5.0 * kept,
        "rescaled excursion {rescaled} vs kept {kept}"
    );
    // The default (the filtered goal) is continuous and converges too, without the excursion.
    let filtered = check_goal_switch_with(&g2, GoalSwitch::default(), "filtered");
    assert!(
        filtered <= 1.5 * start_gap,
        "filtered: excursion {filtered} vs gap {start_gap}"
    );
}

#[test]
fn goals_from_a_pose_and_a_task_value() {
    let m = model();
    let req = Request::interpolate(0, 1, 0.5);
    // A joint-space goal: the very low punch's last training pose.
    let last = m.training.sequence(2);
    let pose: Vec<f64> = last.row(last.nrows() - 1).iter().copied().collect();
    let mut st = stepper(&req, StepperOptions::default());
    st.step(1e-3, None).unwrap();
    st.set_goal(&Goal::Pose(pose.clone())).unwrap();
    for _ in 0..3000 {
        st.step(1e-3, None).unwrap();
    }
    let (z, _) = m
        .project_poses(
            &DMatrix::from_row_slice(1, pose.len(), &pose),
            &Default::default(),
        )
        .unwrap();
    let e = max_abs_diff(st.dmp().goal(), z.row(0).iter().copied());
    assert!(e < 1e-12);
    // A task value: the goal `generate` uses for it (calibrated on generated movements).
    let h = m.demos[2].task_scalar().unwrap();
    st.set_goal(&Goal::Task(h.into())).unwrap();
    let g = m.resolve(&Request::task(h)).unwrap().1;
    assert_eq!(st.dmp().goal(), g.as_slice());
    assert_eq!(m.generate(&Request::task(h), 33).unwrap().g, g);
    // Out of range without extrapolation: an error, the goal unchanged.
    common::assert_err_contains(st.set_goal(&Goal::Task((h - 1.0).into())), "range");
    common::assert_err_contains(
        st.set_goal(&Goal::Pose(vec![0.0; 3])),
        "goal pose: expected 59, found 3",
    );
    common::assert_err_contains(
        st.set_goal(&Goal::Latent(vec![f64::NAN, 0.0])),
        "g has a non-finite value at row 0, column 0",
    );
    assert_eq!(st.dmp().goal(), g.as_slice());
}

#[test]
fn a_start_pose_request_starts_at_its_projection() {
    let m = model();
    let s0 = m.training.sequence(1);
    let start: Vec<f64> = s0.row(0).iter().copied().collect();
    let goal: Vec<f64> = s0.row(s0.nrows() - 1).iter().copied().collect();
    let req = Request::poses(start.clone(), goal);
    let st = stepper(&req, StepperOptions::default());
    let (z0, _, _) = m.resolve(&req).unwrap();
    assert_eq!(st.dmp().start(), z0.as_slice());
    // The commanded start is the model's reconstruction of the start pose: close to it.
    let e = max_abs_diff(&st.command().positions, start.iter().copied());
    assert!(e < 0.2, "start pose reconstructed within {e} rad");
    assert!(m.generate(&req, 33).is_ok());
    common::assert_err_contains(
        m.resolve(&Request::poses(vec![0.0; 3], vec![0.0; 3])),
        "start pose: expected 59, found 3",
    );
}

#[test]
fn a_tau_change_keeps_the_velocity_and_rescales_the_rest() {
    let req = Request::interpolate(0, 2, 0.25);
    let duration = model().resolve(&req).unwrap().2;
    let mut results = Vec::new();
    for dt in [1e-3, 0.5e-3] {
        // the DMP's own rate change (the speed envelope would slow the faster half)
        let mut st = stepper(&req, own_timing());
        let half = (0.5 * duration / dt).round() as usize;
        let r = jumps(&mut st, dt, half + 10, half, &mut |s: &mut Stepper| {
            s.set_tau(2.0).unwrap()
        });
        results.push(r);
        assert_eq!(st.tau(), 2.0);
        assert!((st.duration() - duration / 2.0).abs() < 1e-12);
        // The second half now takes a quarter of the original duration.
        let mut n = 10;
        while !st.is_done() {
            st.step(dt, None).unwrap();
            n += 1;
        }
        let rest = n as f64 * dt;
        assert!(
            (rest - 0.25 * duration).abs() < 2.0 * dt,
            "rest {rest} s of {duration}"
        );
    }
    let (((p1, pe1), (v1, _)), ((p2, _), (v2, _))) = (results[0], results[1]);
    assert!(
        p1 <= 2.5 * pe1,
        "position change at the τ change {p1} vs {pe1}"
    );
    assert!(p2 < 0.6 * p1 && v2 < 0.6 * v1, "{p1} -> {p2}, {v1} -> {v2}");
    common::assert_err_contains(
        stepper(&req, StepperOptions::default()).set_tau(f64::NAN),
        "invalid tau = NaN",
    );
}

#[test]
fn phase_stopping_holds_the_phase_while_held_back_and_resumes() {
    let req = Request::interpolate(0, 2, 0.5);
    // (at the DMP's own timing: slowed, the commanded pose moves away from a held one more
    // slowly, and the phase stopping acts later)
    let options = StepperOptions {
        phase_stop_gain: 1e3,
        ..own_timing()
    };
    let mut st = stepper(&req, options);
    let mut free = stepper(&req, own_timing());
    let dt = 1e-3;
    // 150 ms tracking perfectly, then held at that pose for 100 ms, then released.
    for _ in 0..150 {
        let y = st.command().positions.clone();
        st.step(dt, Some(&y)).unwrap();
        free.step(dt, None).unwrap();
    }
    assert!(
        (st.phase() - free.phase()).abs() < 1e-12,
        "no slowing when tracking"
    );
    let held = st.command().positions.clone();
    let (xi0, u0) = (st.phase(), -st.phase().ln());
    let mut worst_rate = 0.0f64;
    for i in 0..100 {
        let c = st.step(dt, Some(&held)).unwrap();
        if i >= 20 {
            worst_rate = worst_rate.max(c.phase_rate);
        }
    }
    let alpha = model().dmp.params().alpha_xi;
    let nominal = 0.1 / st.duration(); // phase-clock advance without slowing
    let advanced = (-st.phase().ln() - u0) / alpha;
    assert!(
        advanced < 0.1 * nominal,
        "phase clock advanced {advanced} while held (nominal {nominal}; ξ {xi0} -> {})",
        st.phase()
    );
    eprintln!(
        "held 100 ms: phase clock advanced {advanced:e} (nominal {nominal:e}), rate <= {worst_rate:e}"
    );
    assert!(worst_rate < 0.05, "phase rate while held {worst_rate}");
    // Released: the robot follows again and the phase runs at its nominal rate.
    let mut rates = Vec::new();
    for _ in 0..50 {
        let y = st.command().positions.clone();
        rates.push(st.step(dt, Some(&y)).unwrap().phase_rate);
    }
    assert!(rates.iter().all(|&r| r == 1.0), "resumed rates {rates:?}");
    let mut n = 0;
    while !st.is_done() {
        let y = st.command().positions.clone();
        st.step(dt, Some(&y)).unwrap();
        n += 1;
    }
    assert!(n < 2 * (st.duration() / dt) as usize);
}

#[test]
fn joint_limits_are_respected_and_reported() {
    let m = model();
    let req = Request::interpolate(0, 2, 0.5);
    let d = m.data_dim();
    let generated = m.generate(&req, 200).unwrap();
    // Position limits cutting the middle 60 % of every joint's excursion, speed limits at
    // half of the largest generated speed.
    let (mut lo, mut hi) = (vec![0.0; d], vec![0.0; d]);
    for j in 0..d {
        let c = generated.joints.column(j);
        let (a, b) = (c.min(), c.max());
        lo[j] = a + 0.2 * (b - a);
        hi[j] = b - 0.2 * (b - a);
    }
    let mut free = stepper(&req, StepperOptions::default());
    let mut vmax = vec![0.0f64; d];
    while !free.is_done() {
        let c = free.step(1e-3, None).unwrap();
        for j in 0..d {
            vmax[j] = vmax[j].max(0.5 * c.velocities[j].abs());
        }
    }
    for v in &mut vmax {
        *v = v.max(1e-3);
    }
    let limits = JointLimits::unlimited(d)
        .with_positions(lo.clone(), hi.clone())
        .with_max_velocity(vmax.clone());
    let options = StepperOptions {
        limits: Some(limits),
        ..StepperOptions::default()
    };
    let mut st = stepper(&req, options);
    let dt = 1e-3;
    let (mut clamped_steps, mut prev) = (0, st.command().positions.clone());
    for j in 0..d {
        assert!(prev[j] >= lo[j] && prev[j] <= hi[j]);
    }
    for _ in 0..2000 {
        let c = st.step(dt, None).unwrap();
        let flagged = (0..d)
            .filter(|&j| c.position_clamped[j] || c.velocity_clamped[j])
            .count();
        assert_eq!(flagged, c.clamped);
        clamped_steps += usize::from(c.clamped > 0);
        for j in 0..d {
            let p = c.positions[j];
            assert!(p >= lo[j] && p <= hi[j], "joint {j}: {p} outside limits");
            assert!(c.velocities[j].abs() <= vmax[j], "joint {j} speed");
            assert!(
                (p - prev[j]).abs() <= vmax[j] * dt * (1.0 + 1e-12),
                "joint {j} moved faster than its limit"
            );
        }
        prev = c.positions.clone();
    }
    assert!(clamped_steps > 100, "{clamped_steps} steps with clamping");
    // Invalid limits are refused.
    for bad in [
        JointLimits::unlimited(d - 1),
        JointLimits::unlimited(d).with_positions(hi.clone(), lo.clone()),
        JointLimits::unlimited(d).with_max_velocity(vec![0.0; d]),
    ] {
        let o = StepperOptions {
            limits: Some(bad),
            ..StepperOptions::default()
        };
        common::assert_err_contains(Stepper::shared(m.clone(), &req, o), "limit");
    }
}

#[test]
fn bad_input_is_a_typed_error_and_changes_nothing() {
    let req = Request::interpolate(0, 2, 0.5);
    let options = StepperOptions {
        phase_stop_gain: 10.0,
        ..StepperOptions::default()
    };
    let mut st = stepper(&req, options);
    for _ in 0..100 {
        st.step(1e-3, None).unwrap();
    }
    let d = model().data_dim();
    let before = st.clone();
    let good = st.command().positions.clone();
    let mut nan = good.clone();
    nan[7] = f64::NAN;
    let mut inf = good.clone();
    inf[0] = f64::INFINITY;
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            st.step(dt, None),
            Err(StepError::InvalidDt { .. })
        ));
    }
    assert_eq!(
        st.step(1e-3, Some(&good[..d - 1])),
        Err(StepError::MeasuredLength {
            expected: d,
            found: d - 1
        })
    );
    assert!(matches!(
        st.step(1e-3, Some(&nan)),
        Err(StepError::MeasuredNonFinite { index: 7, .. })
    ));
    assert!(matches!(
        st.step(1e-3, Some(&inf)),
        Err(StepError::MeasuredNonFinite { index: 0, .. })
    ));
    common::assert_err_contains(st.set_tau(0.0), "invalid tau = 0");
    common::assert_err_contains(
        st.set_goal(&Goal::Latent(vec![1.0])),
        "g has 1 entries but the DMP has 2 dimensions",
    );
    // Nothing changed: the same command, and the next step equals that of the copy.
    assert_eq!(st.command(), before.command());
    assert_eq!(st.dmp().state(), before.dmp().state());
    let mut copy = before.clone();
    let a = st.step(1e-3, Some(&good)).unwrap().clone();
    let b = copy.step(1e-3, Some(&good)).unwrap().clone();
    assert_eq!(a, b);
    // Bad options are refused up front.
    let o = StepperOptions {
        phase_stop_gain: f64::NAN,
        ..StepperOptions::default()
    };
    common::assert_err_contains(Stepper::shared(model().clone(), &req, o), "phase_stop_gain");
}

#[test]
fn dmp_stepper_changes_at_the_start_equal_a_fresh_start() {
    use latent_dmp::dmp::Modulation;
    let demo = DMatrix::from_fn(25, 2, |k, j| {
        let u = k as f64 / 24.0;
        (j as f64 + 1.0) * u * u * (3.0 - 2.0 * u) + 0.2 * (3.0 * u).sin()
    });
    let dmp = Dmp::learn_uniform(&DmpParams::default(), 1.0, &demo).unwrap();
    let (g, tau) = (vec![2.5, -1.0], 1.7);
    // Goal and rate changed before the first step (Table I rescaling) ...
    let mut a = dmp.clone().into_stepper(&Modulation::default()).unwrap();
    a.set_goal_with(&g, GoalScaling::Rescale).unwrap();
    a.set_tau(tau).unwrap();
    // ... equal a stepper started with them.
    let mut b = dmp
        .stepper(&Modulation::default().with_goal(g.clone()).with_tau(tau))
        .unwrap();
    for _ in 0..700 {
        let (sa, sb) = (a.step(1e-3).unwrap().clone(), b.step(1e-3).unwrap().clone());
        assert!(max_abs_diff(&sa.pos, sb.pos.iter().copied()) < 1e-12);
        assert!(max_abs_diff(&sa.vel, sb.vel.iter().copied()) < 1e-12);
    }
    // A held phase stays; a step with a negative rate is refused.
    let xi = a.phase();
    a.step_slowed(1e-3, 0.0).unwrap();
    assert_eq!(a.phase(), xi);
    let before = a.state().clone();
    common::assert_err_contains(a.step_slowed(1e-3, -1.0), "phase rate");
    common::assert_err_contains(a.step_slowed(1e-3, f64::NAN), "phase rate");
    assert_eq!(a.state(), &before);
}

#[test]
fn the_stepper_owns_its_data() {
    // No lifetime: it can be moved into another thread or a foreign object.
    fn owned<T: Send + Sync + 'static>() {}
    owned::<Stepper>();
    owned::<latent_dmp::dmp::DmpStepper<'static>>();
    let mut st = stepper(&Request::interpolate(0, 2, 0.5), StepperOptions::default());
    let handle = std::thread::spawn(move || {
        st.step(1e-3, None).unwrap();
        st.time()
    });
    assert_eq!(handle.join().unwrap(), 1e-3);
}

/// The right-cross triple of CMU 13_17 (`data/punches.json`, `right_cross`: 4.5°, 7.9°,
/// 15.6°), resampled to 33 poses, right hand.
fn right_cross_model(iterations: usize) -> LatentDmpModel {
    use latent_dmp::data::punches::Hand;
    use latent_dmp::pipeline::{DemoSource, LoadOptions, TaskFunction, load_demonstrations};
    let d = common::repo_data_dir();
    let set = latent_dmp::data::load_punch_set(d.join("punches.json")).unwrap();
    let src = DemoSource::Amc {
        asf: Some(d.join("cmu/13.asf")),
        amc: d.join("cmu/13_17.amc"),
        segments: set.right_cross.iter().map(|p| p.window).collect(),
    };
    let opts = LoadOptions {
        frames: Some(33),
        ..LoadOptions::default()
    };
    let mut demos = load_demonstrations(&src, &opts, None).unwrap();
    demos.task_function = Some(TaskFunction::PeakWristHeight { hand: Hand::R });
    let (seqs, meta) = ModelMeta::from_demonstrations(demos, vec!["test".into()]);
    let spec = FitSpec {
        max_iterations: iterations,
        seed: 3,
        ..FitSpec::default()
    };
    LatentDmpModel::fit(&seqs, &spec, meta, None).unwrap()
}

/// `m` with its DMP learned again (on the same latent sequence) with `formulation`.
fn with_formulation(m: &LatentDmpModel, formulation: Formulation) -> Arc<LatentDmpModel> {
    let mut out = m.clone();
    let params = DmpParams {
        formulation,
        ..m.dmp.params().clone()
    };
    let z = m.training.split_rows(m.latent.latent_points(), 0);
    let times = latent_dmp::pipeline::modulation::unit_times(z.nrows());
    out.dmp = Dmp::learn(&params, &times, &z).unwrap();
    Arc::new(out)
}

/// One goal switch: the movement of demonstration `from`, its goal switched to that of `to`
/// at `frac` of its duration, run to 4 durations after the switch at 1 ms.
#[derive(Debug, Clone, Copy)]
struct SwitchRun {
    /// Peak joint speed (max over joints and steps), per second.
    peak: f64,
    /// Time from the switch until the latent state stays within 2 % of the goal change
    /// of the new goal, in movement durations (infinite if never).
    reach: f64,
    /// Largest step-to-step change of the latent acceleration at the switch, relative to
    /// the largest one before it.
    acc_jump: f64,
}

fn run_switch(
    m: &Arc<LatentDmpModel>,
    from: usize,
    to: usize,
    frac: Option<f64>,
    switch: GoalSwitch,
) -> SwitchRun {
    let req = Request::interpolate(from, from, 0.0);
    let options = StepperOptions {
        goal_switch: switch,
        ..own_timing()
    };
    let mut st = Stepper::shared(m.clone(), &req, options).unwrap();
    let t_end = st.duration();
    let dt = 1e-3;
    let at = frac.map(|f| (f * t_end / dt).round() as usize);
    let steps = at.unwrap_or(0) + (4.0 * t_end / dt) as usize;
    let g_new = m.demos[to].g.clone();
    let dist0 = max_abs_diff(&m.demos[from].g, g_new.iter().copied()).max(1e-12);
    let (mut peak, mut last_far, mut acc_before, mut acc_at) = (0.0f64, 0usize, 0.0f64, 0.0f64);
    let mut prev_acc = st.dmp().state().acc.clone();
    for i in 0..steps {
        if Some(i) == at {
            st.set_goal(&Goal::Latent(g_new.clone())).unwrap();
        }
        let c = st.step(dt, None).unwrap();
        peak = c.velocities.iter().fold(peak, |a, v| a.max(v.abs()));
        let acc = &st.dmp().state().acc;
        let da = max_abs_diff(acc, prev_acc.iter().copied());
        match at {
            Some(a) if i == a => acc_at = da,
            Some(a) if i < a && i > 0 => acc_before = acc_before.max(da),
            _ => {}
        }
        prev_acc.copy_from_slice(acc);
        if let Some(a) = at
            && i >= a
            && max_abs_diff(&st.dmp().state().pos, g_new.iter().copied()) > 0.02 * dist0
        {
            last_far = i;
        }
    }
    let reach = match at {
        Some(a) if last_far + 1 < steps => (last_far + 1 - a) as f64 * dt / t_end,
        Some(_) => f64::INFINITY,
        None => 0.0,
    };
    SwitchRun {
        peak,
        reach,
        acc_jump: acc_at / acc_before.max(1e-300),
    }
}

/// The measurements behind the default goal switch (module docs of `dmp::stepwise`): every
/// setting over switches at 10, 25, 50 and 75 % of the movement between the extreme
/// demonstrations of both punch sets (both directions), both formulations. Slow (two model
/// fits); run with `--ignored --nocapture`.
#[test]
#[ignore]
fn goal_switch_study() {
    let sets: Vec<(&str, LatentDmpModel)> = vec![
        ("left jabs", common::punch_model(60, None)),
        ("right crosses", right_cross_model(60)),
    ];
    let mut settings: Vec<(String, GoalSwitch)> = vec![
        ("rescale".into(), GoalSwitch::RESCALE),
        ("keep".into(), GoalSwitch::KEEP),
    ];
    for a in [1.0, 2.0, 3.0, 4.0, 8.0, 16.0, 32.0] {
        settings.push((format!("filter {a} keep"), GoalSwitch::filtered(a)));
        settings.push((
            format!("filter {a} rescale"),
            GoalSwitch::Filtered {
                alpha_g: a,
                scaling: GoalScaling::Rescale,
            },
        ));
    }
    for formulation in [Formulation::TableI, Formulation::Hoffmann] {
        println!("== {}", formulation.name());
        // (setting, peak ratios, times to the goal, switches over 1.5x, worst acc jump)
        type Row = (String, Vec<f64>, Vec<f64>, usize, f64);
        let mut table: Vec<Row> = settings
            .iter()
            .map(|(n, _)| (n.clone(), Vec::new(), Vec::new(), 0, 0.0))
            .collect();
        for (set, model) in &sets {
            let m = with_formulation(model, formulation);
            let pk: Vec<f64> = [0, 2]
                .iter()
                .map(|&i| run_switch(&m, i, i, None, GoalSwitch::KEEP).peak)
                .collect();
            // The recorded demonstrations' peak joint speed (central differences of the
            // training poses at their frame time).
            let rec: Vec<f64> = [0, 2].iter().map(|&i| recorded_peak(&m, i)).collect();
            println!(
                "{set}: peak joint speed of the generated movements {pk:.2?}, of the recorded \
                 demonstrations {rec:.2?}"
            );
            let bound = rec[0].max(rec[1]);
            for (k, (_, sw)) in settings.iter().enumerate() {
                for (a, b) in [(0, 2), (2, 0)] {
                    for frac in [0.1, 0.25, 0.5, 0.75] {
                        let r = run_switch(&m, a, b, Some(frac), *sw);
                        let ratio = r.peak / bound;
                        if std::env::var("SWITCH_DETAIL").is_ok_and(|v| settings[k].0.contains(&v))
                        {
                            println!(
                                "  {set} {a}->{b} at {frac}: {} peak {:.1} ({ratio:.2}x), reach {:.2} T",
                                settings[k].0, r.peak, r.reach
                            );
                        }
                        table[k].1.push(ratio);
                        table[k].2.push(r.reach);
                        table[k].3 += usize::from(ratio > 1.5);
                        table[k].4 = table[k].4.max(r.acc_jump);
                    }
                }
            }
        }
        println!(
            "setting | mean peak / larger demo peak | worst | over 1.5x | mean time to 2 % (T) | worst | acc jump"
        );
        for (name, ratios, reach, over, acc) in &table {
            let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
            let worst = ratios.iter().fold(0.0f64, |a, &b| a.max(b));
            let rmean = reach.iter().sum::<f64>() / reach.len() as f64;
            let rworst = reach.iter().fold(0.0f64, |a, &b| a.max(b));
            println!(
                "{name} | {mean:.2} | {worst:.2} | {over}/{} | {rmean:.2} | {rworst:.2} | {acc:.1}",
                ratios.len()
            );
        }
    }
}

/// A smooth two-dimensional demonstration for the DMP-level switch tests.
fn small_dmp(formulation: Formulation) -> Dmp {
    let demo = DMatrix::from_fn(25, 2, |k, j| {
        let u = k as f64 / 24.0;
        (j as f64 + 1.0) * u * u * (3.0 - 2.0 * u) + 0.2 * (3.0 * u).sin()
    });
    let p = DmpParams {
        formulation,
        ..DmpParams::default()
    };
    Dmp::learn_uniform(&p, 0.6, &demo).unwrap()
}

#[test]
fn a_filtered_goal_switch_keeps_the_acceleration_continuous_within_the_derived_bound() {
    use latent_dmp::dmp::Modulation;
    let target = [2.5, -1.0];
    for formulation in [Formulation::TableI, Formulation::Hoffmann] {
        let dmp = small_dmp(formulation);
        let p = dmp.params().clone();
        let (kk, dd) = (p.alpha_v * p.beta_v, p.alpha_v);
        for alpha_g in [2.0, 8.0] {
            let mut sizes = Vec::new();
            for dt in [1e-3, 0.5e-3] {
                let mut st = dmp.stepper(&Modulation::default()).unwrap();
                st.set_goal_switch(GoalSwitch::filtered(alpha_g)).unwrap();
                let tau = st.tau();
                for _ in 0..(0.4 / tau / dt) as usize {
                    st.step(dt).unwrap();
                }
                let mut free = st.clone();
                let before = st.state().clone();
                let g = st.filtered_goal().to_vec();
                st.set_goal(&target).unwrap();
                // At the switch nothing moves: position, velocity, acceleration exact.
                assert_eq!(st.state(), &before);
                assert_eq!(st.goal(), &target[..]);
                assert_eq!(st.filtered_goal(), &g[..]);
                let (a, b) = (st.step(dt).unwrap().clone(), free.step(dt).unwrap().clone());
                let h = tau * dt;
                let xi = a.phase;
                for j in 0..2 {
                    // Input change at the end of the step: K (1 - e^{-α_g H}) (g_t - g), times
                    // (1 - ξ) for Hoffmann; the state has moved by it for one step only, which
                    // changes the acceleration by at most D H + K H² of it.
                    let weight = if formulation == Formulation::Hoffmann {
                        1.0 - xi
                    } else {
                        1.0
                    };
                    let rho = kk * (1.0 - (-alpha_g * h).exp()) * (target[j] - g[j]).abs() * weight;
                    let da = (a.acc[j] - b.acc[j]).abs();
                    let (lo, hi) = (
                        tau * tau * rho * (1.0 - dd * h - kk * h * h),
                        tau * tau * rho * (1.0 + dd * h + kk * h * h),
                    );
                    assert!(
                        da >= lo && da <= hi,
                        "{formulation:?} α_g {alpha_g} dt {dt} dim {j}: Δacc {da:e} outside [{lo:e}, {hi:e}]"
                    );
                    assert!((a.pos[j] - b.pos[j]).abs() <= 0.5 * tau * tau * dt * dt * rho * 1.1);
                    if j == 0 {
                        sizes.push(da);
                    }
                }
            }
            // O(dt): halving the step halves the acceleration change.
            let r = sizes[1] / sizes[0];
            assert!(
                (r - 0.5).abs() < 0.05,
                "{formulation:?} α_g {alpha_g}: ratio {r}"
            );
        }
        // The filtered goal converges to the target at the filter's rate, in normalised time.
        let mut st = dmp.stepper(&Modulation::default()).unwrap();
        let g0 = st.filtered_goal().to_vec();
        st.set_goal(&target).unwrap();
        let tau = st.tau();
        let n = (0.5 / tau / 1e-3).round() as usize;
        for _ in 0..n {
            st.step(1e-3).unwrap();
        }
        let u = n as f64 * 1e-3 * tau;
        for j in 0..2 {
            let expect =
                target[j] + (g0[j] - target[j]) * (-latent_dmp::dmp::DEFAULT_ALPHA_G * u).exp();
            assert!((st.filtered_goal()[j] - expect).abs() < 1e-12 * expect.abs().max(1.0));
        }
        // Switching to an immediate setting moves the goal to its target now.
        st.set_goal_switch(GoalSwitch::KEEP).unwrap();
        assert_eq!(st.filtered_goal(), &target[..]);
        assert!(matches!(
            st.set_goal_switch(GoalSwitch::filtered(f64::NAN)),
            Err(latent_dmp::dmp::DmpError::InvalidModulation {
                what: "alpha_g",
                ..
            })
        ));
        assert_eq!(st.goal_switch(), GoalSwitch::KEEP);
    }
}

#[test]
fn the_default_goal_switch_keeps_punch_switches_near_the_demonstrated_speed() {
    // Switches at 10, 25, 50, 75 % between the extreme demonstrations of both punch sets,
    // both directions (16 per setting), peak joint speed against the larger peak of the two
    // recorded demonstrations; the numbers of the table in the `dmp::stepwise` docs.
    let sets = [model().as_ref().clone(), right_cross_model(60)];
    let mut ratios = std::collections::HashMap::<(&str, &str), Vec<f64>>::new();
    for formulation in [Formulation::TableI, Formulation::Hoffmann] {
        for m in &sets {
            let m = with_formulation(m, formulation);
            let bound = recorded_peak(&m, 0).max(recorded_peak(&m, 2));
            for (name, sw) in [
                ("default", GoalSwitch::default()),
                ("rescale", GoalSwitch::RESCALE),
            ] {
                for (a, b) in [(0, 2), (2, 0)] {
                    for frac in [0.1, 0.25, 0.5, 0.75] {
                        let r = run_switch(&m, a, b, Some(frac), sw);
                        assert!(
                            r.reach.is_finite(),
                            "{formulation:?} {name} {a}->{b} at {frac}"
                        );
                        if name == "default" {
                            // Continuous acceleration: no step changes it by more than twice
                            // the largest change before the switch.
                            assert!(
                                r.acc_jump < 2.0,
                                "{formulation:?} {a}->{b} at {frac}: {}",
                                r.acc_jump
                            );
                        }
                        ratios
                            .entry((formulation.name(), name))
                            .or_default()
                            .push(r.peak / bound);
                    }
                }
            }
        }
    }
    let mean = |k: (&str, &str)| ratios[&k].iter().sum::<f64>() / ratios[&k].len() as f64;
    let (h, t, t_old) = (
        mean(("hoffmann", "default")),
        mean(("table-i", "default")),
        mean(("table-i", "rescale")),
    );
    eprintln!(
        "mean peak / demonstrated peak: Hoffmann filtered {h:.2}, Table I filtered {t:.2}, Table I rescaled (earlier default) {t_old:.2}"
    );
    // The Hoffmann system with the filter stays within 1.5x on the mean of the switches
    // (not in every one: see the docs) ...
    assert!(h <= 1.5, "Hoffmann, filtered: mean ratio {h}");
    // ... and Table I's filtered switch removes most of the rescaled one's excess.
    assert!(t < 0.1 * t_old, "Table I: filtered {t} vs rescaled {t_old}");
    for k in ratios.keys().filter(|k| k.1 == "default") {
        assert_eq!(ratios[k].len(), 16);
    }
}

/// Peak joint speed of recorded demonstration `i` (central differences of its training
/// poses at its frame time).
fn recorded_peak(m: &LatentDmpModel, i: usize) -> f64 {
    let y = m.training.sequence(i);
    let h = m.demos[i].meta.duration / (y.nrows() - 1) as f64;
    let mut p = 0.0f64;
    for r in 1..y.nrows() - 1 {
        for j in 0..y.ncols() {
            p = p.max(((y[(r + 1, j)] - y[(r - 1, j)]) / (2.0 * h)).abs());
        }
    }
    p
}
