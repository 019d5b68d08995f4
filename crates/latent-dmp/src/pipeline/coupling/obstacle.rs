//! Obstacles, scenes and the task-space avoidance accelerations (see the
//! [module docs](super) for the formulas).

use super::CouplingError;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A sphere obstacle (a point for radius 0), metres in the task frame: the robot base frame
/// for the LWR, the frame of the exported AMC/BVH (root translation included, Y up) for
/// skeleton models.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Centre $c$ (m).
    pub centre: [f64; 3],
    /// Radius $r \ge 0$ (m; 0: a point obstacle).
    pub radius: f64,
}

impl Obstacle {
    /// A sphere.
    pub fn sphere(centre: [f64; 3], radius: f64) -> Self {
        Self { centre, radius }
    }

    /// A point obstacle.
    pub fn point(centre: [f64; 3]) -> Self {
        Self {
            centre,
            radius: 0.0,
        }
    }

    /// Signed distance of `x` to the surface (negative inside), m.
    pub fn distance(&self, x: &[f64; 3]) -> f64 {
        let c = Vector3::from(self.centre);
        (Vector3::from(*x) - c).norm() - self.radius
    }

    fn validate(&self, index: usize) -> Result<(), CouplingError> {
        if !(self.radius.is_finite() && self.radius >= 0.0) {
            return Err(CouplingError::InvalidObstacle {
                index,
                field: "radius",
                value: self.radius,
                expected: "a finite radius >= 0 (metres; 0 for a point)",
            });
        }
        if let Some(v) = self.centre.iter().find(|v| !v.is_finite()) {
            return Err(CouplingError::InvalidObstacle {
                index,
                field: "centre",
                value: *v,
                expected: "finite coordinates (metres)",
            });
        }
        Ok(())
    }
}

/// Default steering gain $\gamma$ of [`Avoidance::Steering`] (dimensionless, normalised
/// time). Chosen on the means over both obstacle benchmarks of `reproduce` (the arm's 100
/// scenes, [`crate::experiments::coupling`], and the punches' 26,
/// [`crate::experiments::coupling_punch`], both judged over $1.5\,T$) under the library's
/// defaults (the stepper's speed envelope, the forcing term faded out after $T$), among
/// 1000–8000: first no contact with an obstacle in any scene of either benchmark (a
/// collision is what the coupling is for), then the highest mean success of the latent
/// model. Latent success, arm / punch, and the scenes with a contact (arm + punch):
///
/// | γ | 1000 | 2000 | 3000 | 4000 | 5000 | 6000 | **7000** | 8000 |
/// |---|---|---|---|---|---|---|---|---|
/// | arm | 41.9 % | 38.7 % | 25.8 % | 25.8 % | 21.0 % | 19.4 % | **16.1 %** | 16.1 % |
/// | punch | 50 % | 40 % | 45 % | 40 % | 40 % | 40 % | **45 %** | 40 % |
/// | mean | 46.0 % | 39.4 % | 35.4 % | 32.9 % | 30.5 % | 29.7 % | **30.6 %** | 28.1 % |
/// | contacts | 10 + 2 | 2 + 4 | 0 + 1 | 0 + 2 | 0 + 1 | 0 + 2 | **0 + 0** | 0 + 0 |
///
/// The lower gains reach the arm's goals sooner (the detour is smaller) and touch more
/// spheres (the punch contacts come after $T$); 7000 and 8000 differ by one punch scene.
/// Without the envelope ([`crate::pipeline::SpeedLimit::Off`]) 7000 gives 76.3 % on the
/// arm and 30 % on the punches. movement_primitives' default of 1000 avoids few of these
/// spheres with its textbook term.
pub const DEFAULT_GAMMA: f64 = 7000.0;
/// Default angular decay $\beta = 20/\pi$ of [`Avoidance::Steering`] (per radian;
/// Ijspeert et al. 2013, movement_primitives). Kept after a sweep on both obstacle
/// benchmarks under the defaults (the rule of [`DEFAULT_GAMMA`]): a larger β narrows the
/// angles the term acts on, so the detours are smaller and the arm's latent success rises
/// (β = 8, 10, 12, 15 with γ = 7000: 29.0, 37.1, 40.3, 46.8 % against 16.1 %), but every
/// pair of β ∈ {8, 10, 12, 15} and γ ∈ {2000, …, 20000} tried touches 1–6 punch spheres.
pub const DEFAULT_BETA: f64 = 20.0 / std::f64::consts::PI;
/// Default gain $\eta$ of [`Avoidance::Potential`] (metres, normalised time).
pub const DEFAULT_ETA: f64 = 1.0;
/// Default influence distance $\rho$ (m from the obstacle's surface).
///
/// Kept after a sweep with [`STEERING_HORIZON`] on both obstacle benchmarks under the
/// defaults (γ = 7000, the speed envelope; latent success, arm / punch, and the spheres
/// touched on either): $\rho \in \{0.1, 0.15, 0.2, 0.3, 0.5\}$ m against horizons
/// $\{0.1, 0.15, 0.25, 0.4\}$. The default (0.3, 0.25) gives 16.1 % / 50.0 %, no contact.
/// The best contact-free pair, (0.15, 0.15), gives 19.4 % / 54.2 % (two arm scenes and one
/// punch scene more), but its neighbours (0.15, 0.1) and (0.2, 0.15) touch 1–2 punch
/// spheres, and every $\rho = 0.1$ touches 3–4: too fragile a gain to change the default
/// for. A shorter horizon alone helps the arm (24.2 % at 0.1 for every $\rho$) and touches a
/// punch sphere at $\rho$ 0.15–0.3.
pub const DEFAULT_INFLUENCE: f64 = 0.3;
/// Smallest surface distance the potential is evaluated at (m), so that it stays finite
/// in contact.
pub const POTENTIAL_MIN_DISTANCE: f64 = 1e-3;

/// The task-space avoidance term.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Avoidance {
    /// Hoffmann's steering angle, $C = \gamma R\dot x\,\theta e^{-\beta\theta}$.
    Steering {
        /// Gain $\gamma$ (dimensionless).
        gamma: f64,
        /// Angular decay $\beta$ (per radian).
        beta: f64,
    },
    /// A repulsive distance potential,
    /// $\ddot x = (\eta/T^2)(\rho/d - 1)\,n$ inside the influence distance.
    Potential {
        /// Gain $\eta$ (metres).
        eta: f64,
    },
}

impl Default for Avoidance {
    fn default() -> Self {
        Avoidance::Steering {
            gamma: DEFAULT_GAMMA,
            beta: DEFAULT_BETA,
        }
    }
}

fn default_influence() -> f64 {
    DEFAULT_INFLUENCE
}

/// Obstacles and the avoidance term acting on them. As JSON:
/// `{"obstacles": [{"centre": [0.5, 0.0, 0.8], "radius": 0.05}], "avoidance": {"kind":
/// "steering", "gamma": 1000, "beta": 6.366}, "influence": 0.3}` (`avoidance` and
/// `influence` optional, defaults [`Avoidance::default`] and [`DEFAULT_INFLUENCE`]).
///
/// # Example
/// ```
/// use latent_dmp::pipeline::coupling::Scene;
/// let s = Scene::from_json(r#"{"obstacles": [{"centre": [0.5, 0, 0.8], "radius": 0.05}]}"#).unwrap();
/// assert_eq!(s.obstacles.len(), 1);
/// let err = Scene::from_json(r#"{"obstacles": [{"centre": [0.5, 0, 0.8]}]}"#).unwrap_err();
/// assert!(err.to_string().contains("radius"));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The obstacles (any number, all acting at once: their accelerations add).
    pub obstacles: Vec<Obstacle>,
    /// The avoidance term.
    #[serde(default)]
    pub avoidance: Avoidance,
    /// Influence distance $\rho$ (m from the surface): beyond it an obstacle exerts nothing
    /// (`inf`: the steering term everywhere, as in its textbook form; the potential needs a
    /// finite one).
    #[serde(default = "default_influence")]
    pub influence: f64,
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            obstacles: Vec::new(),
            avoidance: Avoidance::default(),
            influence: DEFAULT_INFLUENCE,
        }
    }
}

impl Scene {
    /// Obstacles with the default avoidance term and influence.
    pub fn with_obstacles(obstacles: Vec<Obstacle>) -> Self {
        Self {
            obstacles,
            ..Self::default()
        }
    }

    /// Parse and [validate](Self::validate) a JSON scene.
    ///
    /// # Errors
    /// [`CouplingError::Scene`] naming the missing or malformed field, or the validation's
    /// errors.
    pub fn from_json(text: &str) -> Result<Self, CouplingError> {
        let s: Scene = serde_json::from_str(text).map_err(|e| {
            let message = e.to_string();
            let field = ["missing field `", "unknown field `"]
                .iter()
                .find_map(|p| {
                    let i = message.find(p)? + p.len();
                    Some(message[i..].split('`').next()?.to_string())
                })
                .unwrap_or_default();
            CouplingError::Scene { field, message }
        })?;
        s.validate()?;
        Ok(s)
    }

    /// Check every obstacle and parameter.
    ///
    /// # Errors
    /// [`CouplingError::InvalidObstacle`] (NaN, infinite or negative radius, non-finite
    /// centre) or [`CouplingError::InvalidParameter`] (gains, β or influence not finite and
    /// positive; the potential with an infinite influence).
    pub fn validate(&self) -> Result<(), CouplingError> {
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate(i)?;
        }
        let positive = |field: &'static str, v: f64, allow_inf: bool| {
            if v > 0.0 && (v.is_finite() || (allow_inf && v == f64::INFINITY)) {
                Ok(())
            } else {
                Err(CouplingError::InvalidParameter {
                    field,
                    value: v,
                    expected: if allow_inf {
                        "a number > 0 (inf allowed)"
                    } else {
                        "a finite number > 0"
                    },
                })
            }
        };
        match self.avoidance {
            Avoidance::Steering { gamma, beta } => {
                positive("gamma", gamma, false)?;
                positive("beta", beta, false)?;
                positive("influence", self.influence, true)?;
            }
            Avoidance::Potential { eta } => {
                positive("eta", eta, false)?;
                positive("influence", self.influence, false)?;
            }
        }
        Ok(())
    }

    /// Smallest signed surface distance of `x` to any obstacle (m; `inf` without obstacles).
    pub fn clearance(&self, x: &[f64; 3]) -> f64 {
        self.obstacles
            .iter()
            .map(|o| o.distance(x))
            .fold(f64::INFINITY, f64::min)
    }

    /// The first obstacle containing `x` (surface distance ≤ 0).
    ///
    /// # Errors
    /// [`CouplingError::StartInside`] naming it.
    pub fn check_outside(&self, x: &[f64; 3]) -> Result<(), CouplingError> {
        for (index, o) in self.obstacles.iter().enumerate() {
            let distance = o.distance(x);
            if distance <= 0.0 || distance.is_nan() {
                return Err(CouplingError::StartInside {
                    index,
                    distance,
                    point: *x,
                });
            }
        }
        Ok(())
    }

    /// The task-space acceleration (m/s²) on a point at `x` moving at `xd` (m/s) in a
    /// movement of duration `duration` (s): the sum over the obstacles of the
    /// [`Avoidance`] term, windowed by the influence distance, for a point free to move in
    /// every direction (for point obstacles and an infinite influence the textbook
    /// steering term).
    pub fn acceleration(&self, x: &[f64; 3], xd: &[f64; 3], duration: f64) -> [f64; 3] {
        self.acceleration_within(x, xd, duration, &Reach::FREE)
    }

    /// [`Scene::acceleration`] for a point that moves only within `reach` (the steering
    /// term evaluated in the directions the model can produce, a tie dead ahead broken
    /// towards the demonstrated family's interior; see the [module docs](super)).
    pub(crate) fn acceleration_within(
        &self,
        x: &[f64; 3],
        xd: &[f64; 3],
        duration: f64,
        reach: &Reach,
    ) -> [f64; 3] {
        let (x, xd) = (Vector3::from(*x), Vector3::from(*xd));
        let mut a = Vector3::zeros();
        // The in-reach part of the interior direction normal to the velocity.
        let inward = {
            let v2 = xd.norm_squared();
            let w = reach.inward
                - if v2 > 0.0 {
                    xd * (reach.inward.dot(&xd) / v2)
                } else {
                    Vector3::zeros()
                };
            let n = w.norm();
            if n > 0.0 && n.is_finite() {
                w / n
            } else {
                Vector3::zeros()
            }
        };
        for o in &self.obstacles {
            let to = Vector3::from(o.centre) - x;
            let dist = to.norm();
            let d = dist - o.radius;
            if d >= self.influence {
                continue;
            }
            match self.avoidance {
                Avoidance::Steering { gamma, beta } => {
                    // The window reaches as far as the point travels in STEERING_HORIZON
                    // of the movement at its current speed (and at most ρ).
                    let w = if self.influence == f64::INFINITY {
                        1.0
                    } else {
                        let reach_d = (xd.norm() * duration * STEERING_HORIZON).min(self.influence);
                        if d <= 0.0 {
                            1.0
                        } else if reach_d > d {
                            window(d, reach_d)
                        } else {
                            continue;
                        }
                    };
                    // The obstacle direction as the point can move, its apparent centre
                    // moved away from the interior by a fraction of the radius.
                    let to = reach.project * to
                        - inward * (TIE_BREAK * o.radius.max(TIE_BREAK_MIN_RADIUS));
                    let r = to.cross(&xd);
                    let rn = r.norm();
                    // ẋ = 0 (or an obstacle exactly ahead of a point free in every
                    // direction): the term vanishes (θ e^{-βθ} → 0).
                    if rn.is_nan() || rn <= 0.0 {
                        continue;
                    }
                    let theta = rn.atan2(to.dot(&xd));
                    // A sphere: the angle from its tangent cone (half-angle θ_c, with a
                    // margin of TIE_BREAK r), so that a velocity on collision course
                    // steers as at the peak of θe^{-βθ} and one outside the cone as a
                    // point obstacle at θ − θ_c would; a point (θ_c = 0): θ itself.
                    let theta_c = ((1.0 + TIE_BREAK) * o.radius / dist).min(1.0).asin();
                    let theta = (theta - theta_c).max(0.0) + theta_c.min(1.0 / beta);
                    // R ẋ: ẋ turned by 90° about r̂ (ẋ ⊥ r̂).
                    let rxd = (r / rn).cross(&xd);
                    a += rxd * (w * gamma / duration * theta * (-beta * theta).exp());
                }
                Avoidance::Potential { eta } => {
                    if dist.is_nan() || dist <= 0.0 {
                        continue;
                    }
                    let n = -to / dist;
                    let d = d.max(POTENTIAL_MIN_DISTANCE);
                    a += n * (eta / (duration * duration) * (self.influence / d - 1.0));
                }
            }
        }
        [a.x, a.y, a.z]
    }
}

/// The horizon of the steering term (normalised time): an obstacle acts only while the
/// point would reach it within this fraction of the movement at its current speed.
pub const STEERING_HORIZON: f64 = 0.25;

/// The fraction of a sphere's radius by which the steering term moves its apparent centre
/// away from the demonstrated family's interior (see the [module docs](super)).
pub const TIE_BREAK: f64 = 0.25;
/// The radius the tie-break uses for smaller spheres and points (m).
pub const TIE_BREAK_MIN_RADIUS: f64 = 0.01;

/// Where a task point can move: the projector onto the task directions the model can
/// produce and the direction towards the demonstrated family's interior.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Reach {
    /// Projector (smooth) onto the range of the composite Jacobian.
    pub project: nalgebra::Matrix3<f64>,
    /// Task-space direction towards the interior (any length; 0: none).
    pub inward: Vector3<f64>,
}

impl Reach {
    /// A point free in every direction, without a preferred side.
    pub const FREE: Reach = Reach {
        project: nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        inward: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// $w(d) = 1 - S(d/\rho)$ with $S(s) = 3s^2 - 2s^3$ on $[0, 1]$ (1 for $\rho = \infty$).
#[inline]
fn window(d: f64, rho: f64) -> f64 {
    if rho == f64::INFINITY {
        return 1.0;
    }
    let s = (d / rho).clamp(0.0, 1.0);
    1.0 - s * s * (3.0 - 2.0 * s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steering_matches_the_textbook_formula_with_an_explicit_rotation() {
        // θ by arccos, R by Rodrigues' formula about r = (o − x) × ẋ, as movement_primitives
        // computes them.
        let s = Scene {
            obstacles: vec![Obstacle::point([0.3, 0.1, -0.05])],
            avoidance: Avoidance::Steering {
                gamma: 1000.0,
                beta: DEFAULT_BETA,
            },
            influence: f64::INFINITY,
        };
        let (x, xd) = ([0.0, 0.0, 0.0], [1.0, 0.2, 0.1]);
        let a = s.acceleration(&x, &xd, 1.0);
        let (o, v) = (Vector3::new(0.3, 0.1, -0.05), Vector3::from(xd));
        let theta = (o.dot(&v) / (o.norm() * v.norm())).acos();
        let axis = nalgebra::Unit::new_normalize(o.cross(&v));
        let rot = nalgebra::Rotation3::from_axis_angle(&axis, std::f64::consts::FRAC_PI_2);
        let want = rot * v * (1000.0 * theta * (-DEFAULT_BETA * theta).exp());
        for k in 0..3 {
            assert!(
                (a[k] - want[k]).abs() < 1e-9 * want.norm(),
                "{a:?} vs {want:?}"
            );
        }
        // It turns the velocity away from the obstacle.
        assert!(Vector3::from(a).dot(&o) < 0.0);
        // Twice the duration: half the acceleration (normalised time).
        let half = s.acceleration(&x, &xd, 2.0);
        assert!((half[0] - 0.5 * a[0]).abs() < 1e-12 * a[0].abs());
    }

    #[test]
    fn a_sphere_dead_ahead_is_passed_on_the_interior_side_within_the_reach() {
        let s = Scene {
            obstacles: vec![Obstacle::sphere([0.0, 0.0, 0.2], 0.05)],
            avoidance: Avoidance::default(),
            influence: 0.3,
        };
        let (x, xd) = ([0.0; 3], [0.0, 0.0, 1.0]);
        // Dead ahead of a free point the term vanishes.
        assert_eq!(s.acceleration(&x, &xd, 1.0), [0.0; 3]);
        // The point moves in the y–z plane only, the interior lies towards −y.
        let reach = Reach {
            project: nalgebra::Matrix3::new(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
            inward: Vector3::new(0.0, -1.0, 0.0),
        };
        let a = s.acceleration_within(&x, &xd, 1.0, &reach);
        assert!(
            a[0] == 0.0 && a[1] < 0.0 && a[2].abs() < 1e-12 * a[1].abs(),
            "{a:?}"
        );
        // An obstacle off the plane does not turn the velocity out of it.
        let off = Scene {
            obstacles: vec![Obstacle::sphere([0.01, 0.0, 0.2], 0.05)],
            ..s.clone()
        };
        let b = off.acceleration_within(&x, &xd, 1.0, &reach);
        assert!(b[0] == 0.0 && b[1] < 0.0, "{b:?}");
        // Too slow to reach the sphere within the horizon: nothing.
        let slow = [0.0, 0.0, 0.5];
        assert_eq!(s.acceleration_within(&x, &slow, 1.0, &reach), [0.0; 3]);
    }

    #[test]
    fn potential_pushes_out_and_vanishes_beyond_the_influence() {
        let s = Scene {
            obstacles: vec![Obstacle::sphere([0.0, 0.0, 0.1], 0.05)],
            avoidance: Avoidance::Potential { eta: 2.0 },
            influence: 0.2,
        };
        let a = s.acceleration(&[0.0; 3], &[0.0; 3], 1.0);
        // d = 0.05: (0.2/0.05 − 1) = 3, pointing away (−z).
        assert!((a[2] + 6.0).abs() < 1e-12 && a[0] == 0.0 && a[1] == 0.0);
        let far = s.acceleration(&[0.0, 0.0, -0.2], &[0.0, 0.0, 1.0], 1.0);
        assert_eq!(far, [0.0; 3]);
    }

    #[test]
    fn bad_scenes_name_the_field() {
        let mut s = Scene::with_obstacles(vec![Obstacle::sphere([0.0; 3], f64::NAN)]);
        assert!(matches!(
            s.validate(),
            Err(CouplingError::InvalidObstacle {
                index: 0,
                field: "radius",
                ..
            })
        ));
        s.obstacles[0].radius = -0.1;
        assert!(s.validate().unwrap_err().to_string().contains("radius"));
        s.obstacles[0].radius = 0.1;
        assert_eq!(
            s.check_outside(&[0.05, 0.0, 0.0]).unwrap_err(),
            CouplingError::StartInside {
                index: 0,
                distance: 0.05 - 0.1,
                point: [0.05, 0.0, 0.0]
            }
        );
        let e = Scene::from_json(r#"{"obstacles": [{"radius": 0.1}]}"#).unwrap_err();
        assert!(
            matches!(&e, CouplingError::Scene { field, .. } if field == "centre"),
            "{e}"
        );
        let e = Scene::from_json(r#"{"avoidance": {"kind": "steering", "gamma": 1}}"#).unwrap_err();
        assert!(
            matches!(&e, CouplingError::Scene { field, .. } if field == "obstacles" || field == "beta"),
            "{e}"
        );
        let e = Scene::from_json(
            r#"{"obstacles": [], "avoidance": {"kind": "potential", "eta": 1}, "influence": 0}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("influence"), "{e}");
        let round = Scene::from_json(&serde_json::to_string(&Scene::default()).unwrap()).unwrap();
        assert_eq!(round, Scene::default());
    }
}
