//! A simulated 1 kHz control loop running the punch model online.
//!
//! Fits the SS-GPLVM model of the three training punches of CMU 13_17 (as `latent-dmp fit`
//! with `--frames 33` does), starts the high punch, switches the goal half-way to the very
//! low punch's (by its task value, the hand height), and holds the simulated robot back for
//! 100 ms. The robot follows the commanded pose with a 10 ms first-order lag, except while
//! held, when its measured pose stays where it was. Phase stopping (Ijspeert et al. 2013)
//! slows the movement while the robot lags; joint speeds are limited to 20 rad/s.
//!
//! ```sh
//! cargo run --release -p latent-dmp --example online_loop
//! ```

use latent_dmp::data::load_punch_set;
use latent_dmp::dmp::GoalSwitch;
use latent_dmp::latent::fit::FitSpec;
use latent_dmp::pipeline::{
    DemoSource, Goal, JointLimits, LatentDmpModel, LoadOptions, ModelMeta, PoseMap, Request,
    Stepper, StepperOptions, load_demonstrations,
};
use std::path::PathBuf;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let data = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"));
    let set = load_punch_set(data.join("punches.json"))?;
    let source = DemoSource::Amc {
        asf: Some(data.join("cmu/13.asf")),
        amc: data.join("cmu/13_17.amc"),
        segments: set.training.iter().map(|p| p.window).collect(),
    };
    let opts = LoadOptions {
        frames: Some(33),
        ..LoadOptions::default()
    };
    let demos = load_demonstrations(&source, &opts, None)?;
    let (seqs, meta) = ModelMeta::from_demonstrations(demos, vec!["online_loop example".into()]);
    let t0 = Instant::now();
    let model = LatentDmpModel::fit(&seqs, &FitSpec::default(), meta, None)?;
    println!(
        "fitted the SS-GPLVM punch model in {:.2} s ({} channels, {} latent dimensions)",
        t0.elapsed().as_secs_f64(),
        model.data_dim(),
        model.latent_dim()
    );
    let heights: Vec<f64> = model
        .demos
        .iter()
        .map(|d| d.task_scalar().unwrap_or(f64::NAN))
        .collect();
    let (high, very_low) = (heights[0], heights[2]);

    let d = model.data_dim();
    let options = StepperOptions {
        // Per squared radian: an error of 0.22 rad (norm over the joints) halves the phase
        // rate.
        phase_stop_gain: 20.0,
        limits: Some(JointLimits::unlimited(d).with_max_velocity(vec![20.0; d])),
        // The very low punch's goal lies 2.5 latent units from the high punch's in the
        // second latent coordinate, where the high punch's own start and goal differ by
        // 0.03: rescaling the forcing term (Table I) would amplify it about 90-fold.
        goal_switch: GoalSwitch::KEEP,
        ..StepperOptions::default()
    };
    let mut st = Stepper::new(&model, &Request::task(high), options)?;
    let duration = st.duration();
    println!(
        "high punch (hand {high:.3} m above the shoulder), {duration:.3} s; the goal switches \
         at {:.3} s to the very low punch's ({very_low:.3} m); the robot is held from 0.100 to \
         0.200 s",
        0.5 * duration
    );

    let dt = 1e-3;
    let lag = 1.0 - (-dt / 0.010f64).exp();
    let mut measured = st.command().positions.clone();
    let (mut switched, mut step_time, mut steps, mut clamped_steps) = (false, 0.0, 0usize, 0usize);
    println!("   t (s)   phase   rate   |measured - commanded| (rad)   clamped joints");
    // Until the phase has run out, then 500 ms more to settle (at most 10 s).
    let (mut done_at, mut settle) = (None, 0);
    while settle < 500 && st.time() < 10.0 {
        let t = st.time();
        if !switched && t >= 0.5 * duration {
            st.set_goal(&Goal::Task(very_low.into()))?;
            switched = true;
            println!("   -- goal switched at {t:.3} s");
        }
        let start = Instant::now();
        let cmd = st.step(dt, Some(&measured))?;
        step_time += start.elapsed().as_secs_f64();
        steps += 1;
        clamped_steps += usize::from(cmd.clamped > 0);
        // The simulated robot: held back between 0.1 and 0.2 s, otherwise a 10 ms lag.
        let held = (0.100..0.200).contains(&t);
        if !held {
            for (m, c) in measured.iter_mut().zip(&cmd.positions) {
                *m += lag * (c - *m);
            }
        }
        if st.is_done() {
            done_at.get_or_insert(st.time());
            settle += 1;
        }
        let cmd = st.command();
        if steps.is_multiple_of(50) {
            println!(
                "  {:6.3}  {:6.4}  {:5.3}   {:10.4}                     {}",
                cmd.time, cmd.phase, cmd.phase_rate, cmd.tracking_error, cmd.clamped
            );
        }
    }
    // Where the movement ends: the pose of the new goal.
    let mut map = PoseMap::new(&model)?;
    let (mut goal_pose, mut v) = (vec![0.0; d], vec![0.0; d]);
    map.map(
        st.dmp().goal(),
        &vec![0.0; model.latent_dim()],
        &mut goal_pose,
        &mut v,
    )?;
    let off = st
        .command()
        .positions
        .iter()
        .zip(&goal_pose)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "{steps} steps in {:.3} s of loop time ({:.2} µs per step on average); speed limit \
         active in {clamped_steps} steps; nominal duration {duration:.3} s, phase done at \
         {:.3} s; final pose within {off:.2e} rad of the new goal's",
        st.time(),
        1e6 * step_time / steps as f64,
        done_at.unwrap_or(f64::NAN)
    );
    Ok(())
}
