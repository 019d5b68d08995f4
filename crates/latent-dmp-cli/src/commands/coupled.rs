//! The online-adaptation options of `generate`: obstacles (`--obstacle`, `--scene`), the
//! task point they act on (`--point`), the DMP's transformation system (`--formulation`)
//! and the coupled movement's limits (`--speed-limit`, `--acceleration-limit`). The rules are the library's ([`latent_dmp::pipeline::adapt`]).

use anyhow::{Context, Result};
use clap::Args;
use latent_dmp::dmp::Formulation;
use latent_dmp::pipeline::adapt::{CouplingSummary, coupling_of, generate_avoiding_with};
use latent_dmp::pipeline::coupling::{Coupling, Obstacle, Scene, TaskPoint};
use latent_dmp::pipeline::retime::AccelerationLimit;
use latent_dmp::pipeline::{Generated, LatentDmpModel, Request, SpeedLimit};
use std::path::PathBuf;

/// Obstacle and formulation options (flattened into `generate`).
#[derive(Debug, Clone, Default, Args)]
pub struct CouplingArgs {
    /// A sphere obstacle X,Y,Z,R in metres (R = 0 for a point); repeat for several. The
    /// coordinates are those of the exported movement: for skeleton models the frame of the
    /// AMC/BVH files `generate` writes (the skeleton as written, root translation included,
    /// Y up), for LWR 4+ models (7 joint channels) the robot base frame. The movement is
    /// then stepped with the obstacles' avoidance term on the task point (--point) pulled
    /// back to the latent DMP; stderr and --json report its clearance and whether the goal
    /// and the task value are still reached (a miss warns; --strict refuses).
    #[arg(long = "obstacle", value_name = "X,Y,Z,R", allow_hyphen_values = true)]
    pub obstacles: Vec<String>,
    /// A JSON scene file: {"obstacles": [{"centre": [x, y, z], "radius": r}, …]} and
    /// optionally "avoidance" ({"kind": "steering", "gamma": G, "beta": B} or {"kind":
    /// "potential", "eta": E}) and "influence" (m); coordinates as --obstacle, which adds to
    /// the file's obstacles.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// The point the obstacles act on: a skeleton bone's end (e.g. lwrist, rwrist; default
    /// the punching hand's wrist) or flange (the LWR 4+ flange, the default for 7-channel
    /// models without a body).
    #[arg(long, value_name = "BONE")]
    pub point: Option<String>,
    /// Transformation system of the DMP for this generation: table-i or hoffmann (default:
    /// the model's, recorded by `fit --formulation`). Another than the model's relearns the
    /// DMP on the model's own latent demonstration (the latent model, demonstrations and
    /// task map stay; task requests are calibrated on the relearned DMP). The model file is
    /// not changed.
    #[arg(long, value_name = "NAME")]
    pub formulation: Option<Formulation>,
    /// Speed limit of the coupled movement: demonstrated (the default: no channel faster
    /// than in the model's demonstrations; where the obstacles would make the movement
    /// faster it follows the same path more slowly, and then takes longer than its
    /// duration, which the report says), a factor on the demonstrated speeds (e.g. 1.2), or
    /// off.
    #[arg(
        long,
        value_name = "demonstrated|off|FACTOR",
        default_value = "demonstrated"
    )]
    pub speed_limit: SpeedLimit,
    /// Acceleration limit of the coupled movement: demonstrated (the default: no channel
    /// accelerates faster than in the model's demonstrations; the slowing is planned over
    /// the whole movement, time-optimally under both limits), a factor on the demonstrated
    /// accelerations, or off (the speed limit is then applied online, step by step, and
    /// does not bound accelerations). Both off: the DMP's own timing.
    #[arg(
        long,
        value_name = "demonstrated|off|FACTOR",
        default_value = "demonstrated"
    )]
    pub acceleration_limit: AccelerationLimit,
}

impl CouplingArgs {
    /// The limits of the coupled movement.
    pub fn limits(&self) -> (SpeedLimit, AccelerationLimit) {
        (self.speed_limit, self.acceleration_limit)
    }
}

impl CouplingArgs {
    /// Relearn the model's DMP for `--formulation` (if another than the model's).
    pub fn apply_formulation(&self, model: &mut LatentDmpModel) -> Result<()> {
        if let Some(f) = self.formulation {
            model.use_formulation(f).context("--formulation")?;
        }
        Ok(())
    }

    /// The coupling of the options (`None`: none given).
    pub fn coupling(&self) -> Result<Option<Coupling>> {
        let scene = match &self.scene {
            Some(p) => {
                super::require_file(p)?;
                Some(Scene::read(p)?)
            }
            None => None,
        };
        let rows = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let o = Obstacle::parse(i, t).context("--obstacle")?;
                Ok(vec![o.centre[0], o.centre[1], o.centre[2], o.radius])
            })
            .collect::<Result<Vec<_>>>()?;
        let point = self.point.as_deref().map(TaskPoint::named);
        Ok(coupling_of(&rows, scene, point)?)
    }
}

/// The movement of `req`: coupled when `coupling` is given (with what it measured), else
/// the model's; misses are printed as warnings, or refused under `strict`. The coupled
/// movement keeps to the `limits` (speed, acceleration).
pub fn generate(
    model: &LatentDmpModel,
    req: &Request,
    n: usize,
    coupling: Option<&Coupling>,
    strict: bool,
    (speed_limit, acceleration_limit): (SpeedLimit, AccelerationLimit),
) -> Result<(Generated, Option<CouplingSummary>)> {
    let Some(c) = coupling else {
        let g = model.generate(req, n)?;
        if let Some(miss) = g.check_task(strict)? {
            eprintln!("warning: {miss}");
        }
        return Ok((g, None));
    };
    let out = generate_avoiding_with(model, req, c, n, speed_limit, acceleration_limit)?;
    let s = &out.summary;
    eprintln!(
        "coupled movement: {} obstacle(s) on the {}: clearance {:.4} m (uncoupled {:.4} m), \
         end {:.4} m from the uncoupled end, slowed to {:.2} of its own speed at most ({:.3} s \
         for the requested {:.3} s), peak acceleration {:.2}x a channel's demonstrated \
         (uncoupled {:.2}x)",
        s.obstacles,
        s.point,
        s.clearance,
        s.uncoupled_clearance,
        s.goal_offset,
        s.speed_scale,
        s.duration,
        s.requested_duration,
        s.acceleration_ratio,
        s.uncoupled_acceleration_ratio
    );
    for p in out.check(strict)? {
        eprintln!("warning: {p}");
    }
    Ok((out.movement.generated, Some(out.summary)))
}
