//! The stepper's speed envelope (`pipeline::stepper`, `SpeedLimit`) on the CMU 13_17 punch
//! model: a request three times faster than demonstrated is slowed along its path so that
//! no channel's commanded speed exceeds its demonstrated one, with positions, velocities
//! and accelerations continuous; switched off, the stepper commands the faster movement.

use latent_dmp::pipeline::retime::AccelerationLimit;
use latent_dmp::pipeline::stepper::{acceleration_ratio, demonstrated_accelerations};
use latent_dmp::pipeline::{
    Goal, LatentDmpModel, PipelineError, Request, SpeedLimit, Stepper, StepperOptions,
    demonstrated_speeds,
};
use nalgebra::DMatrix;
use std::sync::{Arc, OnceLock};

use crate::common;

fn model() -> &'static Arc<LatentDmpModel> {
    static M: OnceLock<Arc<LatentDmpModel>> = OnceLock::new();
    M.get_or_init(|| Arc::new(common::punch_model(60, None)))
}

/// Commanded positions and velocities at every step of `dt` until the phase is done and
/// `extra` seconds more, and the smallest speed scale: the request three times faster
/// than demonstrated under the online envelope `limit`.
fn run(limit: SpeedLimit, dt: f64, extra: f64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, f64) {
    let options = StepperOptions {
        speed_limit: limit,
        acceleration_limit: AccelerationLimit::Off,
        ..StepperOptions::default()
    };
    run_with(options, dt, extra, &mut |_, _| {})
}

/// As [`run`] under `options`, `event(stepper, step)` called before every step.
fn run_with(
    options: StepperOptions,
    dt: f64,
    extra: f64,
    event: &mut dyn FnMut(&mut Stepper, usize),
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, f64) {
    let req = Request::interpolate(0, 2, 0.5).with_tau(3.0);
    let mut st = Stepper::shared(model().clone(), &req, options).unwrap();
    let (mut pos, mut vel) = (
        vec![st.command().positions.clone()],
        vec![st.command().velocities.clone()],
    );
    let mut min_scale: f64 = 1.0;
    let mut after = None;
    while after.is_none_or(|t| st.time() < t) {
        event(&mut st, pos.len() - 1);
        let c = st.step(dt, None).unwrap();
        min_scale = min_scale.min(c.speed_scale);
        pos.push(c.positions.clone());
        vel.push(c.velocities.clone());
        if after.is_none() && st.is_done() {
            after = Some(st.time() + extra);
        }
        assert!(st.time() < 20.0, "the movement never ends");
    }
    (pos, vel, min_scale)
}

/// Largest |a_k - a_{k-1}| of the accelerations a_k = (v_{k+1} - v_k)/dt.
fn max_acc_change(vel: &[Vec<f64>], dt: f64) -> f64 {
    let acc: Vec<Vec<f64>> = vel
        .windows(2)
        .map(|w| w[1].iter().zip(&w[0]).map(|(a, b)| (a - b) / dt).collect())
        .collect();
    acc.windows(2)
        .flat_map(|w| w[1].iter().zip(&w[0]).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn a_fast_request_is_slowed_within_the_demonstrated_speeds_along_the_same_path() {
    let m = model();
    let limits = demonstrated_speeds(m);
    // (at 1 ms steps the positions' differences exceed the limit by up to 1.5 % where the
    // envelope tightens by 10 % within a step: the extrapolated scale lags there)
    let dt = 0.5e-3;
    let (pos, vel, min_scale) = run(SpeedLimit::default(), dt, 1.5);
    let (free_pos, free_vel, free_scale) = run(SpeedLimit::Off, dt, 1.5);
    assert_eq!(free_scale, 1.0);
    assert!(
        min_scale < 0.6,
        "the request is 3x faster: scale {min_scale}"
    );
    // Without the envelope the request exceeds the demonstrated speeds ...
    let over = |v: &[Vec<f64>]| {
        v.iter()
            .flat_map(|r| r.iter().zip(&limits).map(|(a, l)| a.abs() / l))
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max)
    };
    assert!(over(&free_vel) > 2.0, "{}", over(&free_vel));
    // ... with it no command does, nor do the positions' first differences (to the
    // discretisation of the step).
    assert!(over(&vel) < 1.0, "{}", over(&vel));
    let fd: Vec<Vec<f64>> = pos
        .windows(2)
        .map(|w| w[1].iter().zip(&w[0]).map(|(a, b)| (a - b) / dt).collect())
        .collect();
    assert!(over(&fd) < 1.002, "{}", over(&fd));
    // The commanded velocities are those of the commanded positions.
    let mut worst: f64 = 0.0;
    for k in 1..pos.len() {
        for j in 0..limits.len() {
            let d = (pos[k][j] - pos[k - 1][j]) / dt - 0.5 * (vel[k][j] + vel[k - 1][j]);
            worst = worst.max(d.abs() / limits[j].max(1e-9));
        }
    }
    // (to 3.5 % of the limit where the envelope tightens fastest: the scale over a step is
    // extrapolated from the last two commands)
    assert!(
        worst < 0.05,
        "velocity against position differences: {worst}"
    );
    // The same path: the same end pose, reached later.
    assert!(pos.len() > free_pos.len());
    let end = pos.last().unwrap();
    let free_end = free_pos.last().unwrap();
    let diff = end
        .iter()
        .zip(free_end)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-3, "end poses differ by {diff}");
}

#[test]
fn the_slowed_commands_keep_the_acceleration_continuous() {
    // A jump in the acceleration would not shrink with the step; a continuous one changes
    // by O(dt) per step.
    // (where the envelope tightens fastest, at about 0.6 s, the changes reach their O(dt)
    // regime only below 1 ms)
    let (_, v1, _) = run(SpeedLimit::default(), 0.5e-3, 0.0);
    let (_, v2, _) = run(SpeedLimit::default(), 0.25e-3, 0.0);
    let (c1, c2) = (max_acc_change(&v1, 0.5e-3), max_acc_change(&v2, 0.25e-3));
    assert!(
        c2 < 0.75 * c1,
        "acceleration change per step {c1} at 0.5 ms, {c2} at 0.25 ms"
    );
}

#[test]
fn an_invalid_speed_factor_is_a_typed_error() {
    for factor in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let options = StepperOptions {
            speed_limit: SpeedLimit::Demonstrated { factor },
            ..StepperOptions::default()
        };
        let e = Stepper::shared(model().clone(), &Request::interpolate(0, 2, 0.5), options)
            .unwrap_err();
        assert!(
            matches!(&e, PipelineError::Invalid { .. }) && e.to_string().contains("speed_limit"),
            "{e}"
        );
    }
}

/// The largest ratio of the commanded speeds to the demonstrated ones, over the channels
/// the demonstrations move (a speed above $10^{-9}$ of the largest; the others move by
/// rounding only).
fn speed_over(vel: &[Vec<f64>], limits: &[f64]) -> f64 {
    let top = limits.iter().copied().fold(0.0, f64::max);
    vel.iter()
        .flat_map(|r| {
            r.iter()
                .zip(limits)
                .filter(|(_, l)| **l > 1e-9 * top)
                .map(|(a, l)| a.abs() / l)
        })
        .fold(0.0, f64::max)
}

fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

#[test]
fn by_default_the_slowing_is_planned_within_the_demonstrated_speeds_and_accelerations() {
    let m = model();
    let (speeds, accels) = (demonstrated_speeds(m), demonstrated_accelerations(m));
    let dt = 1e-3;
    let (pos, vel, min_scale) = run_with(StepperOptions::default(), dt, 1.5, &mut |_, _| {});
    let own = StepperOptions {
        speed_limit: SpeedLimit::Off,
        acceleration_limit: AccelerationLimit::Off,
        ..StepperOptions::default()
    };
    let (free_pos, free_vel, _) = run_with(own, dt, 1.5, &mut |_, _| {});
    // the request three times faster than demonstrated exceeds both at its own timing ...
    assert!(speed_over(&free_vel, &speeds) > 2.0);
    let free_acc = acceleration_ratio(&matrix(&free_pos), dt, &accels);
    assert!(free_acc > 4.0, "{free_acc}");
    // ... and keeps to both planned, at every command
    assert!(min_scale < 0.6, "{min_scale}");
    let v = speed_over(&vel, &speeds);
    assert!(v <= 1.0 + 1e-9, "speed {v} of the demonstrated");
    let a = acceleration_ratio(&matrix(&pos), dt, &accels);
    assert!(
        a <= 1.0,
        "acceleration {a} of the demonstrated (own timing {free_acc})"
    );
    // the commanded velocities are those of the commanded positions: with accelerations
    // within ā the trapezoid rule of the velocities gives the position differences to
    // ā dt / 4 (the plan switches between braking and accelerating within a step)
    let top = accels.iter().copied().fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for k in 1..pos.len() {
        for j in (0..speeds.len()).filter(|&j| accels[j] > 1e-9 * top) {
            let d = (pos[k][j] - pos[k - 1][j]) / dt - 0.5 * (vel[k][j] + vel[k - 1][j]);
            worst = worst.max(d.abs() / (accels[j] * dt));
        }
    }
    eprintln!(
        "planned: speed {v:.4}, acceleration {a:.4} of the demonstrated; velocity against \
         position differences {worst:.3} ā dt"
    );
    assert!(
        worst <= 0.26,
        "velocity against position differences: {worst} ā dt"
    );
    // the same path, reached later
    assert!(pos.len() > free_pos.len());
    let diff = pos
        .last()
        .unwrap()
        .iter()
        .zip(free_pos.last().unwrap())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-3, "end poses differ by {diff}");
}

#[test]
fn a_goal_switched_half_way_is_planned_again_within_the_demonstrated_accelerations() {
    // the high punch switched half-way to the very low one's goal, at the demonstrated
    // rate: the plan of the event keeps the rest within the demonstrated speeds and
    // accelerations, the commands continuous
    let m = model();
    let (speeds, accels) = (demonstrated_speeds(m), demonstrated_accelerations(m));
    let dt = 1e-3;
    let req = Request::interpolate(0, 0, 0.0);
    let mut st = Stepper::shared(m.clone(), &req, StepperOptions::default()).unwrap();
    let half = 0.5 * st.duration();
    let low = Goal::Latent(m.demos[2].g.clone());
    let (mut pos, mut vel) = (vec![st.command().positions.clone()], Vec::new());
    let mut switched = false;
    while st.time() < 3.0 * st.duration() {
        if !switched && st.dmp().time() >= half {
            st.set_goal(&low).unwrap();
            switched = true;
        }
        let c = st.step(dt, None).unwrap();
        pos.push(c.positions.clone());
        vel.push(c.velocities.clone());
    }
    assert!(switched);
    let v = speed_over(&vel, &speeds);
    assert!(v <= 1.0 + 1e-9, "speed {v} of the demonstrated");
    let a = acceleration_ratio(&matrix(&pos), dt, &accels);
    assert!(a <= 1.0, "acceleration {a} of the demonstrated");
    let excess = st.acceleration_excess().unwrap();
    assert!(excess <= 1.0 + 1e-6, "{excess}");
    // and it gets there
    while st.time() < 8.0 * st.duration() {
        st.step(dt, None).unwrap();
    }
    let g = &m.demos[2].g;
    let (start, end) = (&m.demos[0].g, &st.dmp().state().pos);
    let dist = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    assert!(
        dist(end, g) < 0.02 * dist(start, g),
        "the latent state is {} from the new goal ({} between the goals)",
        dist(end, g),
        dist(start, g)
    );
}
