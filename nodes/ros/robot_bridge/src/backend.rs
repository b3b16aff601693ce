//! The robot behind a bridge node: what sim_bridge (rapier) and hardware_bridge (Dynamixel
//! servos) each implement, so that the ROS side ([`crate::node`]) is one piece of code and
//! the rest of the suite cannot tell them apart.
//!
//! Every per-joint vector is in the backend's *joint-vector order* ([`RobotBackend::joints`],
//! the robot spec's order: leg by leg, role by role). Angles are URDF joint angles in rad.
//! Methods are synchronous: the node calls them from its own loop (a hardware backend may
//! block for a bus transaction; the node runs it with `block_in_place`).

use std::time::{Duration, Instant};

use cpg_rbf_msgs::builtin_interfaces::Time;

use crate::error::BridgeError;

/// One actuated joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// URDF joint name (what `joint_states` and `joint_trajectory` carry).
    pub name: String,
    /// Lower position limit, rad (commands are clamped to it).
    pub lower_rad: f64,
    /// Upper position limit, rad.
    pub upper_rad: f64,
    /// Index of the joint's leg in [`RobotBackend::legs`].
    pub leg: usize,
}

/// One leg.
#[derive(Debug, Clone, PartialEq)]
pub struct LegInfo {
    /// Leg name of the robot config (e.g. `L2`), as `set_leg_broken` and `LegFaults` use it.
    pub name: String,
    /// Its joints, indices into [`RobotBackend::joints`], in role order.
    pub joints: Vec<usize>,
}

impl LegInfo {
    /// Checks the `broken_pose_rad` parameter for this leg: one finite angle per joint,
    /// each within its joint's limits (`joints` is the backend's joint vector).
    pub fn check_broken_pose(
        &self,
        joints: &[JointInfo],
        pose_rad: &[f64],
    ) -> Result<(), BridgeError> {
        let refuse = |reason: String| BridgeError::Leg {
            leg: self.name.clone(),
            reason,
        };
        if pose_rad.len() != self.joints.len() {
            return Err(refuse(format!(
                "parameter broken_pose_rad has {} angles, the leg has {} joints",
                pose_rad.len(),
                self.joints.len()
            )));
        }
        for (&j, &v) in self.joints.iter().zip(pose_rad) {
            let ji = &joints[j];
            if !(v.is_finite() && (ji.lower_rad..=ji.upper_rad).contains(&v)) {
                return Err(refuse(format!(
                    "broken_pose_rad {v} rad is outside joint {}'s limits [{}, {}]",
                    ji.name, ji.lower_rad, ji.upper_rad
                )));
            }
        }
        Ok(())
    }
}

/// The measured state of one joint; `None` where it is not measured (or not read this
/// cycle).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointReading {
    /// Position, rad.
    pub position_rad: Option<f64>,
    /// Velocity, rad/s.
    pub velocity_rad_s: Option<f64>,
    /// Effort (torque), N m.
    pub effort_nm: Option<f64>,
}

/// An IMU reading in the IMU frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    /// Orientation (world from IMU frame), quaternion x, y, z, w.
    pub orientation_xyzw: [f64; 4],
    /// Angular velocity in the IMU frame, rad/s.
    pub angular_velocity_rad_s: [f64; 3],
    /// Specific force (acceleration minus gravity) in the IMU frame, m/s^2: +9.81 z at rest.
    pub linear_acceleration_m_s2: [f64; 3],
}

/// Body odometry: pose in the `odom` frame, velocity in `base_link` (REP-105).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryReading {
    /// Position of `base_link` in `odom`, m.
    pub position_m: [f64; 3],
    /// Orientation of `base_link` in `odom`, quaternion x, y, z, w.
    pub orientation_xyzw: [f64; 4],
    /// Linear velocity of `base_link`, in `base_link`, m/s.
    pub linear_velocity_m_s: [f64; 3],
    /// Angular velocity of `base_link`, in `base_link`, rad/s.
    pub angular_velocity_rad_s: [f64; 3],
}

/// Severity of a [`StatusReport`] (the `diagnostic_msgs/DiagnosticStatus` levels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    /// All good.
    Ok,
    /// Degraded (retries, clamping, holding ...).
    Warn,
    /// Broken (a servo error, a lost servo, a failed port ...).
    Error,
    /// No recent data.
    Stale,
}

impl Level {
    /// The `DiagnosticStatus.level` byte.
    pub fn as_byte(self) -> u8 {
        use cpg_rbf_msgs::diagnostic_msgs::DiagnosticStatus as D;
        match self {
            Level::Ok => D::OK,
            Level::Warn => D::WARN,
            Level::Error => D::ERROR,
            Level::Stale => D::STALE,
        }
    }
}

/// A backend's status of one component, published as a `DiagnosticStatus` named
/// `"<node>: <name>"`.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusReport {
    /// Component, e.g. `backend` or `servo 23 (l2_ft)`.
    pub name: String,
    pub level: Level,
    /// One-line summary.
    pub message: String,
    /// Hardware identifier (e.g. `dynamixel:23`), empty if none.
    pub hardware_id: String,
    /// Key/value details.
    pub values: Vec<(String, String)>,
}

/// A leg the backend found faulty by itself (a servo hardware error, a lost servo ...).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LegFaultInfo {
    /// Index into [`RobotBackend::legs`].
    pub leg: usize,
    /// Why, one line per cause (e.g. `servo 23 (l2_ft): hardware error overload`).
    pub reasons: Vec<String>,
    /// The joints involved (URDF names).
    pub joints: Vec<String>,
}

/// A backend-specific `std_srvs/Trigger` service the node serves as `~/<name>` (e.g. the
/// hardware's `estop`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TriggerSpec {
    /// Service name under the node (`~/<name>`).
    pub name: &'static str,
    /// What it does, for the node's log and docs.
    pub description: &'static str,
}

/// Called from a signal handler task to make the robot safe at once (hardware: torque off
/// through `dynamixel_bridge::TorqueOffHandle`), even while the node's loop is busy.
pub type SignalStop = Box<dyn Fn() -> Result<(), String> + Send + Sync>;

/// A robot a bridge node can drive. See the module documentation for conventions.
pub trait RobotBackend: Send + 'static {
    /// Robot name (e.g. `morf`).
    fn robot(&self) -> &str;

    /// Actuated joints, joint-vector order.
    fn joints(&self) -> &[JointInfo];

    /// Legs, in the robot spec's order.
    fn legs(&self) -> &[LegInfo];

    /// The control period: one [`RobotBackend::step`] per period.
    fn period(&self) -> Duration;

    /// The backend's own clock (simulation time, monotonic across resets), or `None` when
    /// it runs on the node's clock (hardware). With `Some`, the node publishes `/clock`,
    /// stamps its messages with it and checks command stamps against it.
    fn sim_time(&self) -> Option<Time> {
        None
    }

    /// Sets new targets for some joints (index into [`RobotBackend::joints`], angle in
    /// rad, already checked finite and clamped to the joint's limits); the other joints
    /// keep theirs. Joints of a broken leg ignore their targets.
    fn apply_targets(&mut self, now: Instant, targets: &[(usize, f64)]) -> Result<(), BridgeError>;

    /// One control tick (simulation step, bus cycle).
    fn step(&mut self, now: Instant) -> Result<(), BridgeError>;

    /// The measured joint states, joint-vector order (one entry per joint).
    fn joint_readings(&self) -> Vec<JointReading>;

    /// The IMU, if the robot has one (published on `imu`).
    fn imu(&self) -> Option<ImuReading> {
        None
    }

    /// Body odometry, if the backend knows it (published on `odom`).
    fn odometry(&self) -> Option<OdometryReading> {
        None
    }

    /// Whether [`RobotBackend::imu`] can ever return `Some` (the `imu` publisher exists).
    fn has_imu(&self) -> bool {
        false
    }

    /// Whether [`RobotBackend::odometry`] can ever return `Some`.
    fn has_odometry(&self) -> bool {
        false
    }

    /// Back to the initial state (sim: spawn pose, damage as configured; hardware:
    /// recover faulty servos and go to the initial pose). Returns a one-line outcome.
    fn reset(&mut self, now: Instant) -> Result<String, BridgeError>;

    /// Breaks (holds the leg's joints static at a safe pose, off the ground: the paper's
    /// "virtually broken" leg) or repairs leg `leg` (index into [`RobotBackend::legs`]).
    /// Must change nothing when it fails.
    fn set_leg_broken(
        &mut self,
        now: Instant,
        leg: usize,
        broken: bool,
    ) -> Result<String, BridgeError>;

    /// Indices of the legs currently broken (virtually or by configuration).
    fn broken_legs(&self) -> Vec<usize>;

    /// Legs the backend found faulty by itself (published on `leg_faults` and as ERROR
    /// diagnostics). Default: none.
    fn faults(&self) -> Vec<LegFaultInfo> {
        Vec::new()
    }

    /// Backend statuses for `diagnostics` (at least one, named `backend`).
    fn status(&self) -> Vec<StatusReport>;

    /// Whether the robot follows the commands it is sent right now (a simulation always;
    /// hardware only once active, torque on, no e-stop). Published as
    /// `follows_commands=true|false` in the `"<node>: loop"` status, at once when it
    /// changes, so that joint tracking elsewhere (policy_manager) is not fooled by a robot
    /// that is still standing up or has torque off. Default: true.
    fn follows_commands(&self) -> bool {
        true
    }

    /// Backend-specific trigger services (`~/<name>`, std_srvs/srv/Trigger).
    fn triggers(&self) -> Vec<TriggerSpec> {
        Vec::new()
    }

    /// Runs trigger `name` (one of [`RobotBackend::triggers`]).
    fn trigger(&mut self, now: Instant, name: &str) -> Result<String, BridgeError> {
        let _ = now;
        Err(BridgeError::Unsupported {
            operation: format!("trigger {name}"),
        })
    }

    /// A hook that makes the robot safe from a signal handler (see [`SignalStop`]).
    fn signal_stop(&self) -> Option<SignalStop> {
        None
    }

    /// True if the backend's calls block on I/O (a serial bus): the node then runs them
    /// with `block_in_place`, so that DDS and the signal handler keep running.
    fn blocks(&self) -> bool {
        false
    }

    /// Called once when the node stops (hardware: torque off, close the port).
    fn shutdown(&mut self) -> Result<String, BridgeError> {
        Ok("stopped".into())
    }
}

/// Joints named `names`, all of leg 0, each with limits -1..1 rad (the unit tests' robot).
#[cfg(test)]
pub(crate) fn unit_joints(names: &[&str]) -> Vec<JointInfo> {
    names
        .iter()
        .map(|n| JointInfo {
            name: n.to_string(),
            lower_rad: -1.0,
            upper_rad: 1.0,
            leg: 0,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_broken_pose_needs_one_angle_per_joint_within_its_limits() {
        let joints = unit_joints(&["r2_tc", "r2_cf"]);
        let leg = LegInfo {
            name: "R2".into(),
            joints: vec![0, 1],
        };
        assert!(leg.check_broken_pose(&joints, &[0.0, 1.0]).is_ok());
        let reason = |pose: &[f64]| match leg.check_broken_pose(&joints, pose) {
            Err(BridgeError::Leg { leg, reason }) => {
                assert_eq!(leg, "R2");
                reason
            }
            other => panic!("{other:?}"),
        };
        assert!(reason(&[0.0]).contains("has 1 angles, the leg has 2 joints"));
        assert!(reason(&[0.0, 1.5]).contains("outside joint r2_cf's limits"));
        assert!(reason(&[f64::NAN, 0.0]).contains("r2_tc"));
    }
}
