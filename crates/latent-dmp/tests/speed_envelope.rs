//! The stepper's speed envelope (`pipeline::stepper`, `SpeedLimit`) on the CMU 13_17 punch
//! model: a request three times faster than demonstrated is slowed along its path so that
//! no channel's commanded speed exceeds its demonstrated one, with positions, velocities
//! and accelerations continuous; switched off, the stepper commands the faster movement.

use latent_dmp::pipeline::{
    LatentDmpModel, PipelineError, Request, SpeedLimit, Stepper, StepperOptions,
    demonstrated_speeds,
};
use std::sync::{Arc, OnceLock};

use crate::common;

fn model() -> &'static Arc<LatentDmpModel> {
    static M: OnceLock<Arc<LatentDmpModel>> = OnceLock::new();
    M.get_or_init(|| Arc::new(common::punch_model(60, None)))
}

/// Commanded positions and velocities at every step of `dt` until the phase is done and
/// `extra` seconds more, and the smallest speed scale.
fn run(limit: SpeedLimit, dt: f64, extra: f64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, f64) {
    let req = Request::interpolate(0, 2, 0.5).with_tau(3.0);
    let options = StepperOptions {
        speed_limit: limit,
        ..StepperOptions::default()
    };
    let mut st = Stepper::shared(model().clone(), &req, options).unwrap();
    let (mut pos, mut vel) = (
        vec![st.command().positions.clone()],
        vec![st.command().velocities.clone()],
    );
    let mut min_scale: f64 = 1.0;
    let mut after = None;
    while after.is_none_or(|t| st.time() < t) {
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
