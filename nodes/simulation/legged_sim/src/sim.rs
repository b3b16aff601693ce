//! A running simulation: servos, sensors, damage. One [`Simulation::step`] is one control
//! tick (several physics substeps).

use nalgebra::{UnitQuaternion, Vector3};
use rapier3d::prelude::*;
use robot_model::RobotModel;
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::world::{self, Layout, PhysicsState};

/// Physics settings. Defaults: see each field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSettings {
    /// Control rate, Hz (paper: 60).
    pub control_hz: f64,
    /// Physics steps per control tick (2 at 60 Hz = dt 1/120 s). [`SimSettings::for_robot`]
    /// takes the robot folder's recommendation (every shipped robot: 1; see the
    /// legged_sim README's benchmark).
    pub substeps: usize,
    /// rapier solver iterations (its substeps) per physics step (1 is enough for multibody joints).
    pub solver_iterations: usize,
    /// Projected Gauss-Seidel sweeps per solver iteration (contacts, friction and the servo
    /// motors, solved together). [`SimSettings::for_robot`] takes the robot folder's
    /// `physics_pgs_iterations` (Laikago: 16).
    pub pgs_iterations: usize,
    /// Coulomb friction coefficient of feet, legs and body on the ground.
    pub ground_friction: f64,
    /// Restitution of every collider (0: contacts do not bounce).
    pub restitution: f64,
    /// Stiffness of a contact with the ground, as the natural frequency of rapier's
    /// contact spring, Hz (rapier's default for contacts with a fixed body: 60). Contact
    /// stiffness scales with its square: x2 stiffness is x sqrt(2) here.
    pub contact_natural_frequency_hz: f64,
    /// Damping ratio of that contact spring (rapier's default: 10).
    pub contact_damping_ratio: f64,
    /// rapier generates contact points this far before shapes touch (speculative
    /// contacts), m (rapier's default: 0.02). Such a point is not a touch: see
    /// `contact_distance_m`.
    pub prediction_distance_m: f64,
    /// A foot or the body "touches" the ground when one of its contact points is at most
    /// this far from the ground (m; a gap of about a millimetre, not the prediction
    /// distance).
    pub contact_distance_m: f64,
    /// Viscous damping on every leg joint, N m s/rad, besides the servo's own (rapier adds
    /// 0.1 to every multibody joint unless told otherwise; declared here with that value).
    pub joint_damping_nm_s_per_rad: f64,
    /// Viscous damping on the free base's rotation, N m s/rad (rapier's default: 0.1).
    pub base_angular_damping_nm_s_per_rad: f64,
    /// Every link's mass and inertia is multiplied by this (1; robustness checks).
    pub mass_scale: f64,
    /// Gravity, m/s^2 (along -z).
    pub gravity_m_s2: f64,
    /// Height of the lowest collision shape above the ground at spawn, m.
    pub spawn_clearance_m: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            control_hz: 60.0,
            substeps: 2,
            solver_iterations: 1,
            pgs_iterations: 2,
            ground_friction: 0.9,
            restitution: 0.0,
            contact_natural_frequency_hz: 60.0,
            contact_damping_ratio: 10.0,
            prediction_distance_m: 0.02,
            contact_distance_m: 0.001,
            joint_damping_nm_s_per_rad: 0.1,
            base_angular_damping_nm_s_per_rad: 0.1,
            mass_scale: 1.0,
            gravity_m_s2: 9.81,
            spawn_clearance_m: crate::world::SPAWN_CLEARANCE_M,
        }
    }
}

impl SimSettings {
    /// The defaults with the robot folder's recommended `physics_substeps` and
    /// `physics_pgs_iterations` (robot.yaml), where it gives them.
    pub fn for_robot(model: &RobotModel) -> SimSettings {
        let d = SimSettings::default();
        SimSettings {
            substeps: model.physics_substeps.unwrap_or(d.substeps),
            pgs_iterations: model.physics_pgs_iterations.unwrap_or(d.pgs_iterations),
            ..d
        }
    }

    pub fn physics_dt_s(&self) -> f64 {
        1.0 / (self.control_hz * self.substeps as f64)
    }

    /// Highest `control_hz` accepted (the paper: 60 Hz; a servo bus runs at 100-400 Hz).
    pub const MAX_CONTROL_HZ: f64 = 1000.0;

    /// The physics variations a gait should survive, each named: physics step halved,
    /// contact stiffness x2 (natural frequency x sqrt 2), ground friction 0.6 and 1.2,
    /// every link's mass -10 % and +10 %. `cpg-rbf sim2sim --robustness` reports them and
    /// `cpg-rbf export-policies` ships the candidate that keeps its gait under most of them.
    pub fn physics_variants(&self) -> Vec<(&'static str, SimSettings)> {
        let with = |f: &dyn Fn(&mut SimSettings)| {
            let mut s = self.clone();
            f(&mut s);
            s
        };
        vec![
            ("dt/2", with(&|s| s.substeps *= 2)),
            (
                "contact x2",
                with(&|s| s.contact_natural_frequency_hz *= std::f64::consts::SQRT_2),
            ),
            ("friction 0.6", with(&|s| s.ground_friction = 0.6)),
            ("friction 1.2", with(&|s| s.ground_friction = 1.2)),
            ("mass -10 %", with(&|s| s.mass_scale = 0.9)),
            ("mass +10 %", with(&|s| s.mass_scale = 1.1)),
        ]
    }

    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |field: &str, reason: String| SimError::InvalidSetting {
            field: format!("sim.{field}"),
            reason,
        };
        if !(self.control_hz.is_finite()
            && self.control_hz > 0.0
            && self.control_hz <= Self::MAX_CONTROL_HZ)
        {
            return Err(bad(
                "control_hz",
                format!(
                    "{} must be in (0, {}] (the limit keeps an episode's tick count bounded)",
                    self.control_hz,
                    Self::MAX_CONTROL_HZ
                ),
            ));
        }
        if !(1..=64).contains(&self.substeps) {
            return Err(bad(
                "substeps",
                format!("{} must be in 1..=64", self.substeps),
            ));
        }
        if !(1..=64).contains(&self.solver_iterations) {
            return Err(bad(
                "solver_iterations",
                format!("{} must be in 1..=64", self.solver_iterations),
            ));
        }
        if !(1..=64).contains(&self.pgs_iterations) {
            return Err(bad(
                "pgs_iterations",
                format!("{} must be in 1..=64", self.pgs_iterations),
            ));
        }
        if !(self.ground_friction.is_finite() && self.ground_friction >= 0.0) {
            return Err(bad(
                "ground_friction",
                format!("{} must be >= 0", self.ground_friction),
            ));
        }
        let in_range = |field: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(bad(field, format!("{v} must be in [{lo}, {hi}]")))
            }
        };
        in_range("restitution", self.restitution, 0.0, 1.0)?;
        in_range(
            "contact_natural_frequency_hz",
            self.contact_natural_frequency_hz,
            1.0,
            10_000.0,
        )?;
        in_range(
            "contact_damping_ratio",
            self.contact_damping_ratio,
            0.0,
            1000.0,
        )?;
        in_range(
            "prediction_distance_m",
            self.prediction_distance_m,
            1e-4,
            1.0,
        )?;
        in_range("contact_distance_m", self.contact_distance_m, 0.0, 0.1)?;
        if self.contact_distance_m > self.prediction_distance_m {
            return Err(bad(
                "contact_distance_m",
                format!(
                    "{} m is beyond prediction_distance_m {} m: no contact point is generated that far",
                    self.contact_distance_m, self.prediction_distance_m
                ),
            ));
        }
        in_range(
            "joint_damping_nm_s_per_rad",
            self.joint_damping_nm_s_per_rad,
            0.0,
            1000.0,
        )?;
        in_range(
            "base_angular_damping_nm_s_per_rad",
            self.base_angular_damping_nm_s_per_rad,
            0.0,
            1000.0,
        )?;
        in_range("mass_scale", self.mass_scale, 0.1, 10.0)?;
        if !(self.gravity_m_s2.is_finite() && self.gravity_m_s2 >= 0.0) {
            return Err(bad(
                "gravity_m_s2",
                format!("{} must be >= 0", self.gravity_m_s2),
            ));
        }
        if !(self.spawn_clearance_m.is_finite() && self.spawn_clearance_m >= 0.0) {
            return Err(bad(
                "spawn_clearance_m",
                format!("{} must be >= 0", self.spawn_clearance_m),
            ));
        }
        Ok(())
    }
}

/// The IMU: what a body-mounted BNO055-like unit at the base link origin measures.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Imu {
    /// Orientation, quaternion x, y, z, w (world from body).
    pub orientation_xyzw: [f64; 4],
    /// Angular velocity in the body frame, rad/s.
    pub angular_velocity_rad_s: [f64; 3],
    /// Specific force in the body frame (acceleration minus gravity), m/s^2: +9.81 z at rest.
    pub linear_acceleration_m_s2: [f64; 3],
}

/// Everything measured at a control tick. Vectors are per joint (joint-vector order) or
/// per leg (leg order of the robot spec).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Sensors {
    /// Simulated time since the last reset, s.
    pub time_s: f64,
    pub joint_position_rad: Vec<f64>,
    pub joint_velocity_rad_s: Vec<f64>,
    /// Servo torque (the PD law of the servo model at the measured state, clamped to the
    /// torque-speed envelope), N m.
    pub joint_effort_nm: Vec<f64>,
    /// Base link origin in the world, m.
    pub body_position_m: [f64; 3],
    /// Base orientation, quaternion x, y, z, w.
    pub body_orientation_xyzw: [f64; 4],
    /// Roll, pitch, yaw (ZYX), rad.
    pub body_rpy_rad: [f64; 3],
    /// Base link origin velocity, world frame, m/s.
    pub body_linear_velocity_m_s: [f64; 3],
    /// Angular velocity, world frame, rad/s.
    pub body_angular_velocity_rad_s: [f64; 3],
    pub imu: Imu,
    pub foot_in_contact: Vec<bool>,
    /// Foot point position, world frame, m.
    pub foot_position_m: Vec<[f64; 3]>,
    /// Velocity of the foot's material point at the bottom of its sphere (where it touches
    /// the ground), world frame, m/s: what slips when the foot slips, zero when it rolls.
    pub foot_velocity_m_s: Vec<[f64; 3]>,
    /// The body (base link and what is welded to it) touches the ground.
    pub body_ground_contact: bool,
    /// Smallest distance between two different legs' collision geometry, m, with each link
    /// taken as a capsule around its longest axis (what the reward's collision term uses).
    pub min_leg_distance_m: f64,
    /// Two different legs touch: their exact collision shapes are at most
    /// `contact_distance_m` apart, as a foot touches the ground.
    pub legs_touching: bool,
}

impl Sensors {
    /// Every number is finite.
    pub fn is_finite(&self) -> bool {
        let f = |s: &[f64]| s.iter().all(|v| v.is_finite());
        self.time_s.is_finite()
            && f(&self.joint_position_rad)
            && f(&self.joint_velocity_rad_s)
            && f(&self.joint_effort_nm)
            && f(&self.body_position_m)
            && f(&self.body_orientation_xyzw)
            && f(&self.body_linear_velocity_m_s)
            && f(&self.body_angular_velocity_rad_s)
            && f(&self.imu.linear_acceleration_m_s2)
            && self.foot_position_m.iter().all(|p| f(p))
            && self.foot_velocity_m_s.iter().all(|p| f(p))
            && !self.min_leg_distance_m.is_nan()
    }

    /// Finite and not exploded: body within 10 km of the origin and slower than 100 m/s,
    /// joints slower than 1000 rad/s. A diverging solver can stay finite for a long time
    /// while throwing the robot kilometres away.
    pub fn is_physical(&self) -> bool {
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        self.is_finite()
            && norm(&self.body_position_m) < 1e4
            && norm(&self.body_linear_velocity_m_s) < 100.0
            && self.joint_velocity_rad_s.iter().all(|w| w.abs() < 1e3)
    }

    /// Angle between the body's up axis and the world's, rad (0 upright, pi upside down).
    pub fn tilt_rad(&self) -> f64 {
        let [x, y, _, _] = self.body_orientation_xyzw;
        // z component of the rotated z axis: 1 - 2 (x^2 + y^2)
        (1.0 - 2.0 * (x * x + y * y)).clamp(-1.0, 1.0).acos()
    }
}

/// Per joint servo state and limits, joint-vector order.
#[derive(Debug, Clone)]
struct Servos {
    lower_rad: Vec<f64>,
    upper_rad: Vec<f64>,
    kp: Vec<f64>,
    kd: Vec<f64>,
    torque_nm: Vec<f64>,
    no_load_rad_s: Vec<f64>,
    speed_rad_s: Vec<f64>,
    /// What the controller asked for (rad, clamped to the limits).
    target_rad: Vec<f64>,
    /// The rate-limited position command actually given to the servo.
    command_rad: Vec<f64>,
    /// Per joint: `Some(angle)` while its leg is broken (held static).
    held_rad: Vec<Option<f64>>,
    /// Per joint: at the end of the last tick the command had not reached the target.
    rate_limited: Vec<bool>,
}

impl Servos {
    /// Joint `j` at angle `q` (rad) and speed `w` (rad/s): the servo's torque (its PD law on
    /// the command, clamped to the envelope) and the envelope itself, N m. The torque
    /// available in the direction of motion falls linearly from the stall torque to 0 at the
    /// no-load speed; a braking servo has the stall torque.
    fn torque_nm_at(&self, j: usize, q: f64, w: f64) -> (f64, f64) {
        let push = self.kp[j] * (self.command_rad[j] - q) - self.kd[j] * w;
        let available = if push * w > 0.0 {
            self.torque_nm[j] * (1.0 - w.abs() / self.no_load_rad_s[j]).max(0.0)
        } else {
            self.torque_nm[j]
        };
        (push.clamp(-available, available), available)
    }
}

/// A robot in its world. Build once, [`reset`](Simulation::reset) between episodes.
pub struct Simulation {
    model: RobotModel,
    settings: SimSettings,
    initial_state: PhysicsState,
    state: PhysicsState,
    layout: Layout,
    pipeline: PhysicsPipeline,
    ccd: CCDSolver,
    params: IntegrationParameters,
    gravity: Vector,
    servos: Servos,
    /// The spawn pose, broken legs at their held pose.
    initial_rad: Vec<f64>,
    sensors: Sensors,
    /// Scratch: per leg, its distance segments in world coordinates.
    segments_world: Vec<Vec<WorldSegment>>,
    prev_linvel: Vector3<f64>,
    ticks: u64,
    physics_steps: u64,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("robot", &self.model.spec.name)
            .field("settings", &self.settings)
            .field("ticks", &self.ticks)
            .finish_non_exhaustive()
    }
}

impl Simulation {
    /// Builds the world of `model` in its initial static pose (broken legs at their pose).
    pub fn new(model: &RobotModel, settings: SimSettings) -> Result<Simulation, SimError> {
        settings.validate()?;
        let initial_rad = model.spec.initial_pose_rad();
        let (state, layout) = world::build(model, &initial_rad, &settings)?;
        let mut params = IntegrationParameters {
            dt: settings.physics_dt_s() as f32,
            ..IntegrationParameters::default()
        };
        params.num_solver_iterations = settings.solver_iterations;
        // Recycling keeps a pair's contact points while it moved less than 5 cm, which a
        // foot in stance never does: its points would go stale. Off; it changed nothing
        // measurable in these scenes either way.
        params.contact_recycling = false;
        // Friction solved in the biased pass too, and two PGS sweeps per iteration: with
        // rapier's defaults (friction in the relax pass only, one sweep) a standing hexapod's
        // feet creep outwards under the servos' load, ~3 cm and 0.03 rad of yaw in 5 s; with
        // these it stays within 2 mm, for < 1 % more instructions per step (callgrind).
        params.friction_in_bias_pass = true;
        params.num_internal_pgs_iterations = settings.pgs_iterations;
        // Contacts: declared stiffness against the ground (a fixed body); contacts between
        // two legs get half that natural frequency, rapier's own ratio of the two.
        params.static_contact_softness = SpringCoefficients::new(
            settings.contact_natural_frequency_hz as f32,
            settings.contact_damping_ratio as f32,
        );
        params.contact_softness = SpringCoefficients::new(
            settings.contact_natural_frequency_hz as f32 / 2.0,
            settings.contact_damping_ratio as f32,
        );
        params.length_unit = 1.0;
        params.normalized_prediction_distance = settings.prediction_distance_m as f32;
        let n = model.spec.num_joints();
        let joints: Vec<_> = model.spec.joints().collect();
        let servos = Servos {
            lower_rad: joints.iter().map(|j| j.lower_rad).collect(),
            upper_rad: joints.iter().map(|j| j.upper_rad).collect(),
            kp: model
                .actuators
                .iter()
                .map(|a| a.stiffness_nm_per_rad)
                .collect(),
            kd: model
                .actuators
                .iter()
                .map(|a| a.damping_nm_s_per_rad)
                .collect(),
            torque_nm: model.actuators.iter().map(|a| a.torque_limit_nm).collect(),
            no_load_rad_s: model
                .actuators
                .iter()
                .map(|a| a.no_load_speed_rad_s)
                .collect(),
            speed_rad_s: model
                .actuators
                .iter()
                .map(|a| a.speed_limit_rad_s)
                .collect(),
            target_rad: initial_rad.clone(),
            command_rad: initial_rad.clone(),
            held_rad: vec![None; n],
            rate_limited: vec![false; n],
        };
        let nf = model.spec.legs.len();
        let sensors = Sensors {
            joint_position_rad: vec![0.0; n],
            joint_velocity_rad_s: vec![0.0; n],
            joint_effort_nm: vec![0.0; n],
            foot_in_contact: vec![false; nf],
            foot_position_m: vec![[0.0; 3]; nf],
            foot_velocity_m_s: vec![[0.0; 3]; nf],
            ..Sensors::default()
        };
        let segments_world = layout
            .leg_segments
            .iter()
            .map(|l| vec![([0.0; 3], [0.0; 3], 0.0); l.len()])
            .collect();
        let mut sim = Simulation {
            model: model.clone(),
            gravity: Vector::new(0.0, 0.0, -settings.gravity_m_s2 as f32),
            settings,
            initial_state: state.clone(),
            state,
            layout,
            pipeline: PhysicsPipeline::new(),
            ccd: CCDSolver::new(),
            params,
            servos,
            initial_rad,
            sensors,
            segments_world,
            prev_linvel: Vector3::zeros(),
            ticks: 0,
            physics_steps: 0,
        };
        sim.apply_spec_damage();
        sim.read_sensors();
        Ok(sim)
    }

    /// Loads `robots/<name>` and builds its simulation.
    pub fn for_robot(name: &str, settings: SimSettings) -> Result<Simulation, SimError> {
        Self::new(&RobotModel::load_by_name(name)?, settings)
    }

    /// Loads `robots/<name>` and builds its simulation with [`SimSettings::for_robot`].
    pub fn for_robot_recommended(name: &str) -> Result<Simulation, SimError> {
        let model = RobotModel::load_by_name(name)?;
        Self::new(&model, SimSettings::for_robot(&model))
    }

    fn apply_spec_damage(&mut self) {
        for (leg, l) in self.model.spec.legs.iter().enumerate() {
            let range = self.model.leg_joint_range(leg);
            for (k, j) in range.enumerate() {
                self.servos.held_rad[j] = l.broken_pose_rad.as_ref().map(|p| p[k]);
            }
        }
    }

    /// Back to the state right after [`Simulation::new`]: spawn pose, time 0, servo
    /// commands at the initial pose, damage as in the robot's configuration. Bit-identical
    /// to a freshly built simulation.
    pub fn reset(&mut self) {
        self.state.clone_from(&self.initial_state);
        self.pipeline = PhysicsPipeline::new();
        self.ccd = CCDSolver::new();
        self.servos.target_rad.copy_from_slice(&self.initial_rad);
        self.servos.command_rad.copy_from_slice(&self.initial_rad);
        self.apply_spec_damage();
        self.prev_linvel = Vector3::zeros();
        self.ticks = 0;
        self.physics_steps = 0;
        self.read_sensors();
    }

    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    pub fn sensors(&self) -> &Sensors {
        &self.sensors
    }

    pub fn num_joints(&self) -> usize {
        self.servos.target_rad.len()
    }

    /// Duration of one control tick, s.
    pub fn tick_s(&self) -> f64 {
        1.0 / self.settings.control_hz
    }

    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Physics steps since the last reset.
    pub fn physics_steps(&self) -> u64 {
        self.physics_steps
    }

    /// The rate-limited servo commands (rad), joint order.
    pub fn servo_commands_rad(&self) -> &[f64] {
        &self.servos.command_rad
    }

    /// Per joint (joint order): the servo's speed limit cut the command towards its target
    /// in the last tick: at its end the command has not reached the target (it moved, or
    /// stood, farther than speed x tick away), whatever the physics substeps.
    pub fn rate_limited(&self) -> &[bool] {
        &self.servos.rate_limited
    }

    /// Sets the joint targets (rad, joint-vector order) for the next ticks. Targets are
    /// clamped to the joint limits; a non-finite target leaves that joint's previous target
    /// in place; joints of broken legs ignore their targets. Returns how many entries were
    /// rejected as non-finite. A vector of the wrong length changes nothing.
    pub fn set_targets(&mut self, targets_rad: &[f64]) -> Result<usize, SimError> {
        let s = &mut self.servos;
        if targets_rad.len() != s.target_rad.len() {
            return Err(SimError::TargetLength {
                got: targets_rad.len(),
                expected: s.target_rad.len(),
            });
        }
        let mut rejected = 0;
        for (j, &t) in targets_rad.iter().enumerate() {
            if t.is_finite() {
                s.target_rad[j] = t.clamp(s.lower_rad[j], s.upper_rad[j]);
            } else {
                rejected += 1;
            }
        }
        Ok(rejected)
    }

    /// Breaks (`Some(pose)`, rad in role order, held static by the servos from now on) or
    /// repairs (`None`) a leg.
    pub fn set_leg_broken(&mut self, leg: usize, pose_rad: Option<&[f64]>) -> Result<(), SimError> {
        let legs = &self.model.spec.legs;
        let Some(l) = legs.get(leg) else {
            return Err(SimError::InvalidLeg {
                leg: leg.to_string(),
                reason: format!("the robot has {} legs", legs.len()),
            });
        };
        let range = self.model.leg_joint_range(leg);
        match pose_rad {
            None => range.for_each(|j| self.servos.held_rad[j] = None),
            Some(p) => {
                if p.len() != range.len() {
                    return Err(SimError::InvalidLeg {
                        leg: l.name.clone(),
                        reason: format!("{} angles for {} joints", p.len(), range.len()),
                    });
                }
                for (k, j) in range.clone().enumerate() {
                    let (lo, hi) = (self.servos.lower_rad[j], self.servos.upper_rad[j]);
                    if !(p[k].is_finite() && (lo..=hi).contains(&p[k])) {
                        return Err(SimError::InvalidLeg {
                            leg: l.name.clone(),
                            reason: format!("{} rad is outside [{lo}, {hi}]", p[k]),
                        });
                    }
                }
                for (k, j) in range.enumerate() {
                    self.servos.held_rad[j] = Some(p[k]);
                }
            }
        }
        Ok(())
    }

    /// The smallest distance (m, 0 when touching) between a collision shape of a leg
    /// beyond its first link (which is hinged to the body) and one of the body (what the
    /// simulation does not collide: a real robot's leg must never reach its body), and
    /// between shapes of two different legs, in the current pose. For checking that a
    /// robot's joint ranges keep its legs free.
    pub fn clearances_m(&self) -> (f64, f64) {
        let mut body = f64::INFINITY;
        for leg in &self.layout.leg_colliders {
            for &(c, first_link) in leg {
                if !first_link {
                    for &b in &self.layout.body_colliders {
                        body = body.min(self.collider_distance_m(c, b));
                    }
                }
            }
        }
        (body, self.leg_to_leg_m())
    }

    /// The smallest exact distance (m, 0 when touching) between collision shapes of two
    /// different legs.
    fn leg_to_leg_m(&self) -> f64 {
        let legs = &self.layout.leg_colliders;
        let mut best = f64::INFINITY;
        for (i, leg) in legs.iter().enumerate() {
            for &(c, _) in leg {
                for other in &legs[i + 1..] {
                    for &(o, _) in other {
                        best = best.min(self.collider_distance_m(c, o));
                    }
                }
            }
        }
        best
    }

    /// Exact distance between two robot colliders in the current pose, m (0 when touching).
    fn collider_distance_m(&self, a: ColliderHandle, b: ColliderHandle) -> f64 {
        let st = &self.state;
        let pose = |c: ColliderHandle| {
            let col = &st.colliders[c];
            let parent = col.parent().expect("robot colliders have a body");
            (
                *st.bodies[parent].position() * *col.position_wrt_parent().expect("attached"),
                col.shape(),
            )
        };
        let ((pa, sa), (pb, sb)) = (pose(a), pose(b));
        rapier3d::parry::query::distance(&pa, sa, &pb, sb)
            .map_or(f64::INFINITY, |d| d.distance as f64)
    }

    /// Whether leg `leg` is currently broken.
    pub fn is_leg_broken(&self, leg: usize) -> bool {
        self.model
            .leg_joint_range(leg)
            .any(|j| self.servos.held_rad[j].is_some())
    }

    /// One control tick: `substeps` physics steps with the servo model, then the sensors.
    pub fn step(&mut self) {
        let dt = self.params.dt as f64;
        for _ in 0..self.settings.substeps {
            self.drive_servos(dt);
            let st = &mut self.state;
            self.pipeline.step(
                self.gravity,
                &self.params,
                &mut st.islands,
                &mut st.broad_phase,
                &mut st.narrow_phase,
                &mut st.bodies,
                &mut st.colliders,
                &mut st.impulse_joints,
                &mut st.multibody_joints,
                &mut st.soft_bodies,
                &mut self.ccd,
                &(),
                &(),
            );
            self.physics_steps += 1;
        }
        // Rate-limited: the command has not reached the target by the end of the tick (the
        // target moved, or stood, farther than speed x tick away), whatever the substeps.
        let s = &mut self.servos;
        for (j, flag) in s.rate_limited.iter_mut().enumerate() {
            let goal = s.held_rad[j].unwrap_or(s.target_rad[j]);
            *flag = (goal - s.command_rad[j]).abs() > 1e-9;
        }
        self.ticks += 1;
        self.read_sensors();
    }

    /// Servo model, per physics step: the position command moves towards the target at
    /// most at the speed limit; the torque available in the direction of motion falls
    /// linearly from the stall torque to 0 at the no-load speed (braking gets the stall
    /// torque); rapier's implicit PD motor (force based, servo units) does the rest.
    fn drive_servos(&mut self, dt: f64) {
        let s = &mut self.servos;
        let mb = self
            .state
            .multibody_joints
            .get_multibody_mut_internal(self.layout.multibody)
            .expect("the robot's multibody");
        for (j, &link_id) in self.layout.joint_links.iter().enumerate() {
            let goal = s.held_rad[j].unwrap_or(s.target_rad[j]);
            let max_step = s.speed_rad_s[j] * dt;
            s.command_rad[j] = (s.command_rad[j]
                + (goal - s.command_rad[j]).clamp(-max_step, max_step))
            .clamp(s.lower_rad[j], s.upper_rad[j]);
            let link = mb.link(link_id).expect("link");
            let q = link.joint.coords()[3] as f64;
            let w = mb.joint_velocity(link)[0] as f64;
            let (_, available) = s.torque_nm_at(j, q, w);
            let data = &mut mb.link_mut(link_id).expect("link").joint.data;
            data.set_motor_position(
                JointAxis::AngX,
                s.command_rad[j] as f32,
                s.kp[j] as f32,
                s.kd[j] as f32,
            );
            data.set_motor_max_force(JointAxis::AngX, available as f32);
        }
    }

    fn read_sensors(&mut self) {
        let st = &self.state;
        let s = &self.servos;
        let out = &mut self.sensors;
        out.time_s = self.ticks as f64 / self.settings.control_hz;
        let mb = st
            .multibody_joints
            .get_multibody(self.layout.multibody)
            .expect("multibody");
        for (j, &link_id) in self.layout.joint_links.iter().enumerate() {
            let link = mb.link(link_id).expect("link");
            let q = link.joint.coords()[3] as f64;
            let w = mb.joint_velocity(link)[0] as f64;
            out.joint_position_rad[j] = q;
            out.joint_velocity_rad_s[j] = w;
            out.joint_effort_nm[j] = s.torque_nm_at(j, q, w).0;
        }
        let root = &st.bodies[self.layout.root];
        let p = root.translation();
        let r = root.rotation();
        let q = UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
            r.w as f64, r.x as f64, r.y as f64, r.z as f64,
        ));
        let origin = root.position().transform_point(Vector::ZERO);
        let lin = root.velocity_at_point(origin);
        let ang = root.angvel();
        let v3 = |v: Vector| Vector3::new(v.x as f64, v.y as f64, v.z as f64);
        let linvel = v3(lin);
        let angvel = v3(ang);
        out.body_position_m = [p.x as f64, p.y as f64, p.z as f64];
        out.body_orientation_xyzw = [q.i, q.j, q.k, q.w];
        let (roll, pitch, yaw) = q.euler_angles();
        out.body_rpy_rad = [roll, pitch, yaw];
        out.body_linear_velocity_m_s = linvel.into();
        out.body_angular_velocity_rad_s = angvel.into();
        let accel_world = if self.ticks == 0 {
            Vector3::zeros()
        } else {
            (linvel - self.prev_linvel) * self.settings.control_hz
        };
        self.prev_linvel = linvel;
        let specific = accel_world + Vector3::new(0.0, 0.0, self.settings.gravity_m_s2);
        out.imu = Imu {
            orientation_xyzw: out.body_orientation_xyzw,
            angular_velocity_rad_s: q.inverse_transform_vector(&angvel).into(),
            linear_acceleration_m_s2: q.inverse_transform_vector(&specific).into(),
        };
        // Touching: the shape is at most `contact_distance_m` from the ground, measured on
        // the poses after the step. rapier keeps contact points up to its prediction
        // distance (2 cm) for its solver, measured before the step; such a pair is not a
        // touch (a body held 9 mm above the floor would be "on the ground"), it only says
        // the exact distance is worth computing.
        let touch_m = self.settings.contact_distance_m as f32;
        let ground = &st.colliders[self.layout.ground];
        let touching = |c: ColliderHandle| {
            let near = st
                .narrow_phase
                .contact_pair(c, self.layout.ground)
                .is_some_and(|pair| pair.manifolds().iter().any(|m| !m.points.is_empty()));
            if !near {
                return false;
            }
            let col = &st.colliders[c];
            let (Some(parent), Some(local)) = (col.parent(), col.position_wrt_parent()) else {
                return false;
            };
            let pose = *st.bodies[parent].position() * *local;
            rapier3d::parry::query::distance(&pose, col.shape(), ground.position(), ground.shape())
                .is_ok_and(|d| d.distance <= touch_m)
        };
        for (i, foot) in self.layout.feet.iter().enumerate() {
            let rb = &st.bodies[foot.body];
            let local = Vector::new(
                foot.local.x as f32,
                foot.local.y as f32,
                foot.local.z as f32,
            );
            let world = rb.position().transform_point(local);
            out.foot_position_m[i] = [world.x as f64, world.y as f64, world.z as f64];
            // Velocity of the foot's material point at the ground (the bottom of its sphere):
            // a foot rolling without slipping has none, though its centre moves.
            let bottom = world - Vector::new(0.0, 0.0, foot.radius_m as f32);
            let v = rb.velocity_at_point(bottom);
            out.foot_velocity_m_s[i] = [v.x as f64, v.y as f64, v.z as f64];
            out.foot_in_contact[i] = foot.colliders.iter().any(|&c| touching(c));
        }
        out.body_ground_contact = self.layout.body_colliders.iter().any(|&c| touching(c));
        out.min_leg_distance_m =
            min_leg_distance(&st.bodies, &self.layout, &mut self.segments_world);
        // Only legs whose capsules are that close need the exact shapes' distance.
        self.sensors.legs_touching = self.sensors.min_leg_distance_m <= LEGS_NEAR_M
            && self.leg_to_leg_m() <= self.settings.contact_distance_m;
    }
}

/// Capsule distance between two legs (m) below which [`Sensors::legs_touching`] checks the
/// exact shapes: a box taken as a capsule around its longest axis differs from it by at
/// most its corners' overhang (Laikago's 0.25 x 0.045 x 0.05 m thigh: 0.009 m).
const LEGS_NEAR_M: f64 = 0.03;

/// A leg segment in world coordinates: end points (m) and radius (m).
type WorldSegment = ([f64; 3], [f64; 3], f64);

/// Smallest distance between the collision geometry of two different legs, m.
fn min_leg_distance(
    bodies: &RigidBodySet,
    layout: &Layout,
    world: &mut [Vec<WorldSegment>],
) -> f64 {
    for (leg, segs) in layout.leg_segments.iter().enumerate() {
        for (k, seg) in segs.iter().enumerate() {
            let pose = bodies[seg.body].position();
            let w = |p: &Vector3<f64>| {
                let v = pose.transform_point(Vector::new(p.x as f32, p.y as f32, p.z as f32));
                [v.x as f64, v.y as f64, v.z as f64]
            };
            world[leg][k] = (w(&seg.a), w(&seg.b), seg.radius);
        }
    }
    let mut best = f64::INFINITY;
    for i in 0..world.len() {
        for j in i + 1..world.len() {
            for &(a0, a1, ra) in &world[i] {
                for &(b0, b1, rb) in &world[j] {
                    best = best.min(cpg_rbf::reward::segment_distance(a0, a1, b0, b1) - ra - rb);
                }
            }
        }
    }
    best
}
