//! The rapier simulation of a robot folder as a [`RobotBackend`].

use std::time::{Duration, Instant};

use cpg_rbf_msgs::builtin_interfaces::Time;
use legged_sim::{RobotModel, SimSettings, Simulation};
use robot_bridge::{
    BridgeError, ImuReading, JointInfo, JointReading, LegInfo, Level, OdometryReading,
    RobotBackend, StatusReport,
};

/// A tilt beyond this (rad) is reported as "flipped" (the episode runner's limit, 75 deg).
const FLIPPED_TILT_RAD: f64 = 75.0 * std::f64::consts::PI / 180.0;

/// The simulation behind sim_bridge. Its clock is simulation time: `ticks x tick_ns` with
/// `tick_ns = ceil(1e9 / control_hz)`, monotonic across resets (a reset restarts the
/// physics at time 0 but `/clock` never goes back, which would stall every node on sim
/// time). Rounding the tick up makes each tick at least one controller period long, so a
/// controller ticking on `/clock` at the same rate fires on every tick (lockstep).
pub struct SimBackend {
    sim: Simulation,
    joints: Vec<JointInfo>,
    legs: Vec<LegInfo>,
    targets_rad: Vec<f64>,
    initial_rad: Vec<f64>,
    broken_pose_rad: Vec<f64>,
    tick_ns: i64,
    total_ticks: u64,
    rejected_targets: u64,
}

impl std::fmt::Debug for SimBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimBackend")
            .field("robot", &self.sim.model().spec.name)
            .field("total_ticks", &self.total_ticks)
            .finish_non_exhaustive()
    }
}

impl SimBackend {
    /// The simulation of `model` with `settings`; `broken_pose_rad` (role order, URDF
    /// angles) is the pose a leg broken by `set_leg_broken` is held at.
    pub fn new(
        model: &RobotModel,
        settings: SimSettings,
        broken_pose_rad: Vec<f64>,
    ) -> Result<SimBackend, BridgeError> {
        let sim = Simulation::new(model, settings).map_err(|e| BridgeError::BadParameter {
            name: "physics".into(),
            reason: e.to_string(),
        })?;
        let spec = &model.spec;
        let mut joints = Vec::new();
        let mut legs = Vec::new();
        for (l, leg) in spec.legs.iter().enumerate() {
            let mut idx = Vec::new();
            for j in &leg.joints {
                idx.push(joints.len());
                joints.push(JointInfo {
                    name: j.name.clone(),
                    lower_rad: j.lower_rad,
                    upper_rad: j.upper_rad,
                    leg: l,
                });
            }
            legs.push(LegInfo {
                name: leg.name.clone(),
                joints: idx,
            });
        }
        let initial_rad = spec.initial_pose_rad();
        let control_hz = sim.settings().control_hz;
        Ok(SimBackend {
            tick_ns: (1e9 / control_hz).ceil() as i64,
            targets_rad: initial_rad.clone(),
            initial_rad,
            broken_pose_rad,
            joints,
            legs,
            sim,
            total_ticks: 0,
            rejected_targets: 0,
        })
    }

    /// The simulation (for tests).
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }
}

/// `v` rotated by the inverse of unit quaternion `q` (x, y, z, w): world -> body.
pub fn rotate_inverse([x, y, z, w]: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    // v' = q* v q, with q* = (-x, -y, -z, w): t = 2 (u x v), v' = v + w t + u x t, u = -q.xyz
    let u = [-x, -y, -z];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let c = cross(u, v);
    let t = [2.0 * c[0], 2.0 * c[1], 2.0 * c[2]];
    let ut = cross(u, t);
    [
        v[0] + w * t[0] + ut[0],
        v[1] + w * t[1] + ut[1],
        v[2] + w * t[2] + ut[2],
    ]
}

impl RobotBackend for SimBackend {
    fn robot(&self) -> &str {
        &self.sim.model().spec.name
    }

    fn joints(&self) -> &[JointInfo] {
        &self.joints
    }

    fn legs(&self) -> &[LegInfo] {
        &self.legs
    }

    fn period(&self) -> Duration {
        Duration::from_secs_f64(self.sim.tick_s())
    }

    fn sim_time(&self) -> Option<Time> {
        let ns = i64::try_from(self.total_ticks)
            .unwrap_or(i64::MAX)
            .saturating_mul(self.tick_ns);
        Some(Time::from_nanos(ns))
    }

    fn apply_targets(
        &mut self,
        _now: Instant,
        targets: &[(usize, f64)],
    ) -> Result<(), BridgeError> {
        for &(j, v) in targets {
            if let Some(t) = self.targets_rad.get_mut(j) {
                *t = v;
            }
        }
        let rejected = self
            .sim
            .set_targets(&self.targets_rad)
            .map_err(|e| BridgeError::backend("set targets", e))?;
        self.rejected_targets += rejected as u64;
        Ok(())
    }

    fn step(&mut self, _now: Instant) -> Result<(), BridgeError> {
        self.sim.step();
        self.total_ticks += 1;
        Ok(())
    }

    fn joint_readings(&self) -> Vec<JointReading> {
        let s = self.sim.sensors();
        (0..self.joints.len())
            .map(|j| JointReading {
                position_rad: s.joint_position_rad.get(j).copied(),
                velocity_rad_s: s.joint_velocity_rad_s.get(j).copied(),
                effort_nm: s.joint_effort_nm.get(j).copied(),
            })
            .collect()
    }

    fn imu(&self) -> Option<ImuReading> {
        let imu = &self.sim.sensors().imu;
        Some(ImuReading {
            orientation_xyzw: imu.orientation_xyzw,
            angular_velocity_rad_s: imu.angular_velocity_rad_s,
            linear_acceleration_m_s2: imu.linear_acceleration_m_s2,
        })
    }

    fn has_imu(&self) -> bool {
        true
    }

    fn odometry(&self) -> Option<OdometryReading> {
        let s = self.sim.sensors();
        let q = s.body_orientation_xyzw;
        Some(OdometryReading {
            position_m: s.body_position_m,
            orientation_xyzw: q,
            linear_velocity_m_s: rotate_inverse(q, s.body_linear_velocity_m_s),
            angular_velocity_rad_s: rotate_inverse(q, s.body_angular_velocity_rad_s),
        })
    }

    fn has_odometry(&self) -> bool {
        true
    }

    fn reset(&mut self, _now: Instant) -> Result<String, BridgeError> {
        self.sim.reset();
        self.targets_rad.clone_from(&self.initial_rad);
        Ok(format!(
            "{} back in its initial pose, damage as configured",
            self.robot()
        ))
    }

    fn set_leg_broken(
        &mut self,
        _now: Instant,
        leg: usize,
        broken: bool,
    ) -> Result<String, BridgeError> {
        let name = self.legs[leg].name.clone();
        if broken {
            self.legs[leg].check_broken_pose(&self.joints, &self.broken_pose_rad)?;
            let pose = self.broken_pose_rad.clone();
            self.sim
                .set_leg_broken(leg, Some(&pose))
                .map_err(|e| BridgeError::Leg {
                    leg: name.clone(),
                    reason: e.to_string(),
                })?;
            Ok(format!("leg {name} broken: held at {pose:?} rad"))
        } else {
            self.sim
                .set_leg_broken(leg, None)
                .map_err(|e| BridgeError::Leg {
                    leg: name.clone(),
                    reason: e.to_string(),
                })?;
            Ok(format!("leg {name} repaired: follows its targets again"))
        }
    }

    fn broken_legs(&self) -> Vec<usize> {
        (0..self.legs.len())
            .filter(|&l| self.sim.is_leg_broken(l))
            .collect()
    }

    fn status(&self) -> Vec<StatusReport> {
        let s = self.sim.sensors();
        let settings = self.sim.settings();
        let tilt = s.tilt_rad();
        let (level, message) = if !s.is_physical() {
            (
                Level::Error,
                "the physics state is not physical: call ~/reset".to_string(),
            )
        } else if tilt > FLIPPED_TILT_RAD {
            (
                Level::Warn,
                format!(
                    "the robot flipped ({:.0} deg tilt): call ~/reset",
                    tilt.to_degrees()
                ),
            )
        } else {
            (Level::Ok, format!("simulating {}", self.robot()))
        };
        vec![StatusReport {
            name: "backend".into(),
            level,
            message,
            hardware_id: String::new(),
            values: vec![
                ("robot".into(), self.robot().to_string()),
                ("sim_time_since_reset_s".into(), format!("{:.4}", s.time_s)),
                ("total_ticks".into(), self.total_ticks.to_string()),
                ("control_hz".into(), settings.control_hz.to_string()),
                ("physics_substeps".into(), settings.substeps.to_string()),
                (
                    "physics_pgs_iterations".into(),
                    settings.pgs_iterations.to_string(),
                ),
                (
                    "physics_dt_s".into(),
                    format!("{:.6}", settings.physics_dt_s()),
                ),
                (
                    "rejected_non_finite_targets".into(),
                    self.rejected_targets.to_string(),
                ),
                (
                    "body_height_m".into(),
                    format!("{:.4}", s.body_position_m[2]),
                ),
                ("tilt_deg".into(), format!("{:.2}", tilt.to_degrees())),
            ],
        }]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_rotation_of_a_yaw() {
        // 90 deg about z: world x is body -y.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let v = rotate_inverse([0.0, 0.0, h, h], [1.0, 0.0, 0.0]);
        assert!((v[0]).abs() < 1e-12 && (v[1] + 1.0).abs() < 1e-12, "{v:?}");
        let id = rotate_inverse([0.0, 0.0, 0.0, 1.0], [1.0, 2.0, 3.0]);
        assert_eq!(id, [1.0, 2.0, 3.0]);
    }
}
