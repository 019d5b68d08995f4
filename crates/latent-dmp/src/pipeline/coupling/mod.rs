//! Coupling terms through the latent map: task-space accelerations on a point of the body
//! (obstacle avoidance) pulled back to the latent DMP, and plain latent accelerations.
//!
//! # Task maps
//! A [`TaskMap`] gives a point $p(y) \in \mathbb R^3$ of a pose $y$ and its analytic Jacobian
//! $P = \partial p/\partial y$ ($3 \times D$):
//!
//! * [`SkeletonPoint`]: the end of a skeleton bone (e.g. the task function's point) by the forward
//!   kinematics of [`crate::data::skeleton`], for the skeleton as written into AMC/BVH files
//!   (root translation of the body's base frame included; metres, Y up). Every rotational
//!   DOF $k$ of the chain turns everything below it about the world axis
//!   $\omega_k = R^w_{\mathrm{parent}} C_b R_{a_n}(\theta_n)\cdots R_{a_{k+1}}(\theta_{k+1})
//!   e_{a_k}$ through the bone's start $o_b$, so column $k$ is $\omega_k \times (p - o_b)$
//!   (the root's yaw, pitch, roll $R_y(\psi)R_x(\theta)R_z(\phi)$ the same way about
//!   $e_y$, $R_y e_x$, $R_yR_x e_z$ through the root); entries off the chain have zero
//!   columns.
//! * [`LwrFlange`]: the KUKA LWR 4+ flange position in the base frame, $P$ the linear rows
//!   of the geometric Jacobian.
//!
//! Both are tested against central differences of the forward kinematics on random poses.
//!
//! # Pull-back
//! With the decoder's Jacobian $J_y = \partial y/\partial z$ (the model's mean mapping,
//! [`PoseMap`], one analytic directional derivative per latent dimension) the point moves
//! with $\dot x = P\dot y$ and $J = P J_y$ ($3 \times q$). A task-space acceleration $a$ is
//! pulled back to the latent acceleration by damped least squares,
//!
//! $$\ddot z_c = J^\top (J J^\top + \lambda^2 I)^{-1} a = (J^\top J + \lambda^2 I)^{-1}
//!   J^\top a,\qquad \lambda = \lambda_{\mathrm{rel}}\lVert J\rVert_F,\
//!   \lambda_{\mathrm{rel}} = 0.1 \text{ by default } ([`DEFAULT_DAMPING`]).$$
//!
//! Why this λ: with $q < 3$ latent dimensions $JJ^\top$ is singular, so some damping is
//! needed; a λ *relative* to $\lVert J\rVert_F$ makes the pull-back independent of the
//! latent coordinates' scale (latent spaces are defined up to rotation and scale: $z \to cz$
//! gives $J \to J/c$ and $\ddot z_c \to c\ddot z_c$, the same movement), and 0.1 passes a
//! direction of singular value $\sigma$ with the gain $\sigma^2/(\sigma^2 + \lambda^2)$ of
//! the pseudo-inverse, i.e. ≥ 0.99 of it for $\sigma \ge \lVert J\rVert_F$ and at most
//! $\sigma/(2\lambda)$ of the pseudo-inverse's $1/\sigma$ where the decoder is nearly
//! singular, so that no latent acceleration grows without bound near a fold of the map.
//! A caller-given latent acceleration ([`Coupling::latent`], latent units per s²) is added.
//!
//! # Obstacles
//! [`Obstacle`]s are spheres (points for radius 0), any number, their accelerations summed.
//! The term is evaluated in the DMP's normalised time $u = t/T$ ($T$ the movement's duration
//! at the current rate), where the DMP itself lives, so that a faster execution follows the
//! same path: $x'' = C$ with $x' = T\dot x$, i.e. $\ddot x = C/T^2$.
//!
//! * **Steering angle** (Hoffmann et al. 2009; the form of movement_primitives'
//!   `obstacle_avoidance_acceleration_3d`): $C = \gamma\,R\,x'\,\theta\,e^{-\beta\theta}$,
//!   with $\theta$ the angle between the velocity and the obstacle direction $o - x$ and
//!   $R$ the rotation by 90° about $r = (o - x) \times \dot x$, so $R\dot x = \hat r \times
//!   \dot x$; in seconds $\ddot x = (\gamma/T)\,\hat r \times \dot x\,\theta e^{-\beta\theta}$
//!   (for $T = 1$ s, a point obstacle and an infinite influence exactly movement_primitives'
//!   acceleration; [`Scene::acceleration`]). Through a latent map four changes make it act
//!   on spheres placed on the path (the textbook term fails there; measured in
//!   [`crate::experiments::coupling`]):
//!   1. *Reach*: $o - x$ is replaced by its projection $P_J(o - x)$ onto the task directions
//!      the model can produce, $P_J = JJ^\top(JJ^\top + \lambda^2 I)^{-1}$ (the damping of the
//!      pull-back): a 2-D latent space moves the point only in its family's tangent plane,
//!      and an obstacle slightly off that plane would otherwise turn the velocity out of it,
//!      where the pull-back loses it. With a full-rank $J$, $P_J \approx I$.
//!   2. *Tie-break*: for an obstacle dead ahead ($r \approx 0$, where the term vanishes and
//!      its side is decided by rounding) the apparent centre is moved by [`TIE_BREAK`] ×
//!      the radius (at least [`TIE_BREAK_MIN_RADIUS`]) away from the family's interior
//!      $J(\bar z - z)$ ($\bar z$ the centroid of the latent training points), normal to
//!      the velocity: the point passes on the side of the demonstrated movements.
//!   3. *Spheres*: the angle is measured from the sphere's tangent cone of half-angle
//!      $\theta_c = \arcsin(\min(1, (1 + \text{TIE\_BREAK})\,r/\lVert o - x\rVert))$:
//!      $\theta' = \max(\theta - \theta_c, 0) + \min(\theta_c, 1/\beta)$, so a velocity on
//!      collision course steers at the peak of $\theta e^{-\beta\theta}$ and one outside the
//!      cone as for a point at $\theta - \theta_c$ (a point, $\theta_c = 0$: $\theta$).
//!   4. *Horizon*: the influence window below reaches only as far as the point travels in
//!      [`STEERING_HORIZON`] of the movement at its current speed, $\rho' =
//!      \min(\rho, h\,T\lVert\dot x\rVert)$, so the term lets go of an obstacle the point
//!      is slow to reach (near the goal it would otherwise keep turning the velocity).
//!
//!   For a sphere, the distance is measured to the surface. $\dot x = 0$ gives 0.
//! * **Distance potential**: $U(d) = \eta\,(\rho\ln(\rho/d) + d - \rho)$ for $d < \rho$,
//!   $\ddot x = -\nabla U/T^2 = (\eta/T^2)(\rho/d - 1)\,n$ with $d$ the distance to the surface
//!   (at least [`POTENTIAL_MIN_DISTANCE`]), $n$ the outward normal; $U$ and its gradient
//!   vanish at $d = \rho$.
//!
//! Both act only within the influence distance $\rho$ of the surface ([`Scene::influence`],
//! default [`DEFAULT_INFLUENCE`]): the steering term is multiplied by the window
//! $w(d) = 1 - S(d/\rho')$ ($\rho'$ of the horizon above), $S(s) = 3s^2 - 2s^3$ (continuous with its derivative, 1 in contact,
//! 0 from $\rho$ on; $\rho = \infty$ gives the textbook term everywhere). An obstacle farther
//! than $\rho$ from every point of a movement leaves it unchanged, bit for bit.
//!
//! The coupling is evaluated at the start of each control step from the state there and held
//! constant over the step's RK4 stages ([`crate::dmp::DmpStepper::step_coupled`]).
//!
//! # References
//! * H. Hoffmann, P. Pastor, D.-H. Park, S. Schaal, "Biologically-inspired dynamical systems
//!   for movement generation: automatic real-time goal adaptation and obstacle avoidance",
//!   ICRA 2009 (the steering-angle term).
//! * A. J. Ijspeert, J. Nakanishi, H. Hoffmann, P. Pastor, S. Schaal, "Dynamical movement
//!   primitives: learning attractor models for motor behaviors", Neural Computation 25(2),
//!   2013, §3.3 (coupling terms, β = 20/π).
//! * O. Khatib, "Real-time obstacle avoidance for manipulators and mobile robots", IJRR 5(1),
//!   1986 (potentials with an influence distance).
//! * C. W. Wampler, "Manipulator inverse kinematic solutions based on vector formulations and
//!   damped least-squares methods", IEEE SMC 16(1), 1986 (damped least squares).

mod batch;
mod obstacle;
mod task_map;

pub use batch::{BatchOptions, CoupledMovement, generate_coupled};
pub(crate) use obstacle::Reach;
pub use obstacle::{
    Avoidance, DEFAULT_BETA, DEFAULT_ETA, DEFAULT_GAMMA, DEFAULT_INFLUENCE, Obstacle,
    POTENTIAL_MIN_DISTANCE, STEERING_HORIZON, Scene, TIE_BREAK, TIE_BREAK_MIN_RADIUS,
};
pub use task_map::{AnyTaskMap, LwrFlange, MAX_CHAIN_DOFS, SkeletonPoint, TaskMap};

use super::{Body, LatentDmpModel, PipelineError, PoseMap};
use nalgebra::{Cholesky, Matrix3, U3, Vector3};
use serde::{Deserialize, Serialize};

/// Default relative damping $\lambda_{\mathrm{rel}}$ of the pull-back (see the
/// [module docs](self)).
pub const DEFAULT_DAMPING: f64 = 0.1;

/// Bad coupling input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CouplingError {
    /// An obstacle's field is invalid.
    #[error("obstacle {index}: invalid {field} = {value}: expected {expected}")]
    InvalidObstacle {
        /// Obstacle index.
        index: usize,
        /// `radius` or `centre`.
        field: &'static str,
        /// The value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A parameter of the scene or coupling is invalid.
    #[error("invalid {field} = {value}: expected {expected}")]
    InvalidParameter {
        /// The parameter.
        field: &'static str,
        /// The value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// An obstacle contains the point where the movement starts (or is now).
    #[error(
        "obstacle {index} contains the task point {point:?} ({distance} m from its surface); \
         an obstacle must leave the start free"
    )]
    StartInside {
        /// Obstacle index.
        index: usize,
        /// Signed surface distance (≤ 0).
        distance: f64,
        /// The task point.
        point: [f64; 3],
    },
    /// A scene file could not be read.
    #[error("scene: {message}")]
    Scene {
        /// The missing, unknown or malformed field (empty when not known).
        field: String,
        /// The parser's message.
        message: String,
    },
    /// A vector of the wrong length.
    #[error("{what} has {found} entries, expected {expected}")]
    PoseLength {
        /// What.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// The task map cannot be built for this model.
    #[error("task map: {0}")]
    TaskMap(String),
}

/// The point of the body the task-space coupling acts on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TaskPoint {
    /// The end of a skeleton bone (ASF bodies), e.g. `lwrist`.
    Bone(String),
    /// The LWR 4+ flange (7-channel poses, joint angles in radians).
    LwrFlange,
}

impl TaskPoint {
    /// The model's natural point: the bone of its task function's point for a skeleton body
    /// ([`LatentDmpModel::task_point`]), the LWR flange for 7-channel poses without a body.
    ///
    /// # Errors
    /// [`CouplingError::TaskMap`] when neither applies.
    pub fn for_model(model: &LatentDmpModel) -> Result<Self, CouplingError> {
        match (&model.body, model.data_dim()) {
            (Body::Asf { .. }, _) if let Some(p) = model.task_point() => {
                Ok(TaskPoint::Bone(p.bone.into()))
            }
            (Body::None, 7) => Ok(TaskPoint::LwrFlange),
            (b, d) => Err(CouplingError::TaskMap(format!(
                "no default task point for a {} body with {d} channels (an ASF skeleton or \
                 7 LWR joints are needed)",
                b.kind()
            ))),
        }
    }

    /// The task map of this point on `model`.
    ///
    /// # Errors
    /// [`CouplingError::TaskMap`]: a bone on a body without an ASF skeleton or an unknown
    /// bone, the flange on poses of other than 7 channels.
    pub fn task_map(&self, model: &LatentDmpModel) -> Result<AnyTaskMap, CouplingError> {
        match self {
            TaskPoint::Bone(name) => match &model.body {
                Body::Asf {
                    skeleton,
                    layout,
                    unit,
                    base,
                } => Ok(AnyTaskMap::Skeleton(SkeletonPoint::new(
                    skeleton, layout, *unit, base, name,
                )?)),
                b => Err(CouplingError::TaskMap(format!(
                    "bone {name:?} needs an ASF skeleton, the model's body is {}",
                    b.kind()
                ))),
            },
            TaskPoint::LwrFlange => {
                if model.data_dim() != 7 {
                    return Err(CouplingError::TaskMap(format!(
                        "the LWR flange needs 7 joint channels, the model has {}",
                        model.data_dim()
                    )));
                }
                Ok(AnyTaskMap::Lwr(LwrFlange::default()))
            }
        }
    }
}

/// What to couple a movement with (see the [module docs](self)).
///
/// # Example
/// ```
/// use latent_dmp::pipeline::coupling::{Coupling, Obstacle};
/// let c = Coupling::obstacles(vec![Obstacle::sphere([0.4, 0.0, 0.9], 0.05)]);
/// assert!(c.point.is_none() && c.latent.is_empty());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Coupling {
    /// The point the obstacles act on (`None`: [`TaskPoint::for_model`]).
    pub point: Option<TaskPoint>,
    /// Obstacles and avoidance term.
    pub scene: Scene,
    /// A constant latent acceleration (latent units per s², length $q$; empty: none).
    pub latent: Vec<f64>,
    /// Relative damping $\lambda_{\mathrm{rel}} > 0$ of the pull-back.
    pub damping: f64,
}

impl Default for Coupling {
    fn default() -> Self {
        Self {
            point: None,
            scene: Scene::default(),
            latent: Vec::new(),
            damping: DEFAULT_DAMPING,
        }
    }
}

impl Coupling {
    /// Obstacles with the default avoidance, point and damping.
    pub fn obstacles(obstacles: Vec<Obstacle>) -> Self {
        Self {
            scene: Scene::with_obstacles(obstacles),
            ..Self::default()
        }
    }
}

/// Task-space quantities of the last coupling evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CouplingReport {
    /// Task point $x$ (m).
    pub point: [f64; 3],
    /// Its velocity $\dot x$ (m/s).
    pub velocity: [f64; 3],
    /// Task-space acceleration $a$ asked for (m/s²).
    pub task_acceleration: [f64; 3],
    /// Smallest surface distance to an obstacle (m; `inf` without obstacles).
    pub clearance: f64,
}

/// The runtime of a [`Coupling`] on one model: the task map and the buffers of the
/// pull-back. [`Coupler::latent_acceleration`] allocates nothing.
///
/// # Example
/// ```
/// use latent_dmp::latent::{fit::FitSpec, Method};
/// use latent_dmp::pipeline::coupling::{Coupler, Coupling, Obstacle, TaskPoint};
/// use latent_dmp::pipeline::{LatentDmpModel, ModelMeta, PoseMap};
/// use latent_dmp::Sequences;
/// use nalgebra::DMatrix;
/// let demos: Vec<DMatrix<f64>> = (0..2)
///     .map(|s| DMatrix::from_fn(10, 7, |i, j| 0.1 * (s as f64 + 1.0) * (i as f64 / 9.0 + j as f64)))
///     .collect();
/// let seqs = Sequences::new(&demos).unwrap();
/// let spec = FitSpec { method: Method::Pca, latent_dim: 2, ..FitSpec::default() };
/// let model = LatentDmpModel::fit(&seqs, &spec, ModelMeta::for_trajectories(&seqs, 10.0), None).unwrap();
/// let coupling = Coupling { point: Some(TaskPoint::LwrFlange), ..Coupling::obstacles(vec![Obstacle::point([0.3, 0.0, 1.0])]) };
/// let mut c = Coupler::new(&model, &coupling).unwrap();
/// let mut map = PoseMap::new(&model).unwrap();
/// let z = model.demos[0].z0.clone();
/// let (mut y, mut yd) = (vec![0.0; 7], vec![0.0; 7]);
/// map.map(&z, &[0.1, 0.0], &mut y, &mut yd).unwrap();
/// let acc = c.latent_acceleration(&mut map, &z, &y, &yd, 1.0).unwrap();
/// assert_eq!(acc.len(), 2);
/// ```
#[derive(Debug, Clone)]
pub struct Coupler {
    map: AnyTaskMap,
    scene: Scene,
    latent: Vec<f64>,
    damping: f64,
    q: usize,
    d: usize,
    /// The pose channels the task point depends on.
    channels: Vec<usize>,
    /// $P$, `3 × D` row-major.
    jac_p: Vec<f64>,
    /// Rows `channels` of $J_y$, `|C| × q` row-major.
    jac_y: Vec<f64>,
    /// $J$, `3 × q` row-major.
    jac: Vec<f64>,
    /// Centroid of the model's latent training points (the family's interior).
    centre: Vec<f64>,
    out: Vec<f64>,
    report: CouplingReport,
}

impl Coupler {
    /// The coupling `c` on `model`.
    ///
    /// # Errors
    /// [`CouplingError`] (through [`PipelineError::Coupling`]) for an invalid scene, a
    /// latent acceleration of the wrong length or not finite, a damping not finite and
    /// positive, a task point the model's body does not have.
    pub fn new(model: &LatentDmpModel, c: &Coupling) -> Result<Self, PipelineError> {
        let (q, d) = (model.latent_dim(), model.data_dim());
        c.scene.validate()?;
        if !c.latent.is_empty() && c.latent.len() != q {
            return Err(CouplingError::PoseLength {
                what: "latent acceleration coupling",
                expected: q,
                found: c.latent.len(),
            }
            .into());
        }
        if let Some(v) = c.latent.iter().find(|v| !v.is_finite()) {
            return Err(CouplingError::InvalidParameter {
                field: "latent",
                value: *v,
                expected: "finite latent accelerations",
            }
            .into());
        }
        if !(c.damping.is_finite() && c.damping > 0.0) {
            return Err(CouplingError::InvalidParameter {
                field: "damping",
                value: c.damping,
                expected: "a finite relative damping > 0",
            }
            .into());
        }
        let point = match &c.point {
            Some(p) => p.clone(),
            None => TaskPoint::for_model(model)?,
        };
        let map = point.task_map(model)?;
        let channels = map.channels();
        // Checked once here, so that the Jacobian rows of a step cannot fail on them.
        if map.pose_dim() != d {
            return Err(CouplingError::TaskMap(format!(
                "the task map takes poses of {} channels, the model has {d}",
                map.pose_dim()
            ))
            .into());
        }
        if let Some(c) = channels.iter().find(|&&c| c >= d) {
            return Err(CouplingError::TaskMap(format!(
                "the task point depends on pose channel {c}, the model has {d}"
            ))
            .into());
        }
        let zs = crate::latent::LatentModel::latent_points(&model.latent);
        let centre = (0..q)
            .map(|k| zs.column(k).mean())
            .map(|v| if v.is_finite() { v } else { 0.0 })
            .collect();
        Ok(Self {
            map,
            scene: c.scene.clone(),
            latent: c.latent.clone(),
            damping: c.damping,
            q,
            d,
            jac_p: vec![0.0; 3 * d],
            jac_y: vec![0.0; channels.len() * q],
            channels,
            jac: vec![0.0; 3 * q],
            centre,
            out: vec![0.0; q],
            report: CouplingReport {
                clearance: f64::INFINITY,
                ..CouplingReport::default()
            },
        })
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The task map.
    pub fn task_map(&self) -> &AnyTaskMap {
        &self.map
    }

    /// The pose channels the task point depends on (ascending; for
    /// [`PoseMap::select_channels`]).
    pub fn channels(&self) -> &[usize] {
        &self.channels
    }

    /// Replace the obstacles (validated; the point `y` of the current pose must be outside
    /// every one of them). Unchanged on error.
    ///
    /// # Errors
    /// [`CouplingError::InvalidObstacle`], [`CouplingError::StartInside`].
    pub fn set_obstacles(
        &mut self,
        obstacles: &[Obstacle],
        y: &[f64],
    ) -> Result<(), CouplingError> {
        let scene = Scene {
            obstacles: obstacles.to_vec(),
            ..self.scene.clone()
        };
        scene.validate()?;
        scene.check_outside(&self.map.point(y)?)?;
        self.scene = scene;
        Ok(())
    }

    /// Check that the task point of pose `y` lies outside every obstacle.
    ///
    /// # Errors
    /// [`CouplingError::StartInside`].
    pub fn check_start(&self, y: &[f64]) -> Result<(), CouplingError> {
        self.scene.check_outside(&self.map.point(y)?)
    }

    /// The task point of pose `y`.
    ///
    /// # Errors
    /// [`CouplingError::PoseLength`].
    pub fn point(&self, y: &[f64]) -> Result<[f64; 3], CouplingError> {
        self.map.point(y)
    }

    /// The composite Jacobian $J = P\,J_y$ at latent point `z` with pose `y = y(z)`
    /// (`3 × q`, row-major), also leaving $P$ and the task point in the report.
    ///
    /// # Errors
    /// [`CouplingError::PoseLength`] for wrong lengths.
    pub fn composite_jacobian(
        &mut self,
        pose_map: &mut PoseMap,
        z: &[f64],
        y: &[f64],
    ) -> Result<&[f64], CouplingError> {
        let (q, d) = (self.q, self.d);
        if z.len() != q {
            return Err(CouplingError::PoseLength {
                what: "latent point",
                expected: q,
                found: z.len(),
            });
        }
        if pose_map.latent_dim() != q || pose_map.data_dim() != d {
            return Err(CouplingError::PoseLength {
                what: "pose map's pose",
                expected: d,
                found: pose_map.data_dim(),
            });
        }
        let mut p = [0.0; 3];
        self.map.point_and_jacobian(y, &mut p, &mut self.jac_p)?;
        self.report.point = p;
        // The lengths were checked above and the channels (all < D) in `new`, so this does
        // not fail; an error would still be reported, not dropped.
        if pose_map
            .jacobian_rows(z, &self.channels, &mut self.jac_y)
            .is_err()
        {
            return Err(CouplingError::PoseLength {
                what: "decoder Jacobian rows",
                expected: self.channels.len() * q,
                found: self.jac_y.len(),
            });
        }
        self.jac.fill(0.0);
        for (i, &ch) in self.channels.iter().enumerate() {
            let jy = &self.jac_y[i * q..(i + 1) * q];
            for r in 0..3 {
                let pc = self.jac_p[r * d + ch];
                if pc != 0.0 {
                    for (o, &v) in self.jac[r * q..(r + 1) * q].iter_mut().zip(jy) {
                        *o += pc * v;
                    }
                }
            }
        }
        Ok(&self.jac)
    }

    /// The latent acceleration $\ddot z_c$ (latent units per s²) at latent point `z` with
    /// pose `y` and joint velocity `ydot` (the model's mapping of the state), in a movement
    /// of duration `duration` seconds: the pulled-back obstacle term plus the latent term.
    /// Without obstacles in reach (all farther than the influence) the task part is exactly
    /// 0 and the Jacobians are not formed.
    ///
    /// # Errors
    /// [`CouplingError::PoseLength`] for wrong lengths.
    pub fn latent_acceleration(
        &mut self,
        pose_map: &mut PoseMap,
        z: &[f64],
        y: &[f64],
        ydot: &[f64],
        duration: f64,
    ) -> Result<&[f64], CouplingError> {
        let d = self.d;
        if y.len() != d || ydot.len() != d {
            return Err(CouplingError::PoseLength {
                what: "pose",
                expected: d,
                found: y.len().min(ydot.len()),
            });
        }
        let x = self.map.point(y)?;
        self.report.point = x;
        self.report.clearance = self.scene.clearance(&x);
        self.out.fill(0.0);
        if self.report.clearance < self.scene.influence {
            self.composite_jacobian(pose_map, z, y)?;
            // Columns of P off the task point's channels are 0.
            let mut xd = [0.0; 3];
            for (r, v) in xd.iter_mut().enumerate() {
                let row = &self.jac_p[r * d..(r + 1) * d];
                *v = self.channels.iter().map(|&c| row[c] * ydot[c]).sum();
            }
            self.report.velocity = xd;
            // One factorisation of JJᵀ + λ²I for the reach and the pull-back.
            let chol = self.damped_gram().and_then(|m| {
                let trace = m.trace();
                m.cholesky().map(|ch| (ch, trace))
            });
            let reach = self.reach(z, chol.as_ref());
            let a = self.scene.acceleration_within(&x, &xd, duration, &reach);
            self.report.task_acceleration = a;
            if a != [0.0; 3]
                && let Some((ch, _)) = &chol
            {
                self.pull_back(ch, &a);
            }
        } else {
            self.report.task_acceleration = [0.0; 3];
        }
        for (o, l) in self.out.iter_mut().zip(&self.latent) {
            *o += l;
        }
        Ok(&self.out)
    }

    /// $JJ^\top + \lambda^2 I$ for the $J$ in `jac` (`None` where $J = 0$).
    fn damped_gram(&self) -> Option<Matrix3<f64>> {
        let q = self.q;
        let jm = |r: usize, k: usize| self.jac[r * q + k];
        let mut m = Matrix3::zeros();
        let mut frob = 0.0;
        for r in 0..3 {
            for s in 0..3 {
                m[(r, s)] = (0..q).map(|k| jm(r, k) * jm(s, k)).sum();
            }
            frob += m[(r, r)];
        }
        let lambda2 = self.damping * self.damping * frob;
        if lambda2.is_nan() || lambda2 <= 0.0 {
            return None;
        }
        for r in 0..3 {
            m[(r, r)] += lambda2;
        }
        Some(m)
    }

    /// Where the task point can move at `z` (the $J$ in `jac`): the smooth projector
    /// $JJ^\top(JJ^\top + \lambda^2 I)^{-1}$ onto the range of $J$, and the direction
    /// $J(\bar z - z)$ towards the centroid $\bar z$ of the latent training points.
    ///
    /// `chol`: the Cholesky factor of $JJ^\top + \lambda^2 I$ and its trace (`None` where
    /// $J = 0$ or the factorisation failed: the point cannot move, the projector is 0).
    fn reach(&self, z: &[f64], chol: Option<&(Cholesky<f64, U3>, f64)>) -> Reach {
        let q = self.q;
        let Some((ch, trace)) = chol else {
            return Reach {
                project: Matrix3::zeros(),
                inward: Vector3::zeros(),
            };
        };
        let mut inward = Vector3::zeros();
        for r in 0..3 {
            inward[r] = (0..q)
                .map(|k| self.jac[r * q + k] * (self.centre[k] - z[k]))
                .sum();
        }
        // P = G (G + λ²I)^{-1} = I − λ²(G + λ²I)^{-1} (symmetric: the factors commute).
        let lambda2 =
            self.damping * self.damping * (trace / (1.0 + 3.0 * self.damping * self.damping));
        let project = Matrix3::identity() - ch.inverse() * lambda2;
        Reach { project, inward }
    }

    /// $\ddot z_c \mathrel{+}= J^\top (JJ^\top + \lambda^2 I)^{-1} a$ with the $J$ in `jac`
    /// and `ch` the Cholesky factor of $JJ^\top + \lambda^2 I$.
    fn pull_back(&mut self, ch: &Cholesky<f64, U3>, a: &[f64; 3]) {
        let q = self.q;
        let jm = |r: usize, k: usize| self.jac[r * q + k];
        let w = ch.solve(&Vector3::from(*a));
        for k in 0..q {
            self.out[k] += (0..3).map(|r| jm(r, k) * w[r]).sum::<f64>();
        }
    }

    /// The task-space quantities of the last [`latent_acceleration`](Self::latent_acceleration).
    pub fn report(&self) -> &CouplingReport {
        &self.report
    }
}

#[cfg(test)]
mod tests;
