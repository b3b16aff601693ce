//! A test double of [`RobotBackend`]: joints that reach their targets at once, an optional
//! simulated clock, injectable leg faults. Its state is shared ([`MockBackend::probe`]) so
//! a test can see exactly what reached the joints.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use cpg_rbf_msgs::builtin_interfaces::Time;

use crate::backend::{
    ImuReading, JointInfo, JointReading, LegFaultInfo, LegInfo, Level, OdometryReading,
    RobotBackend, StatusReport, TriggerSpec,
};
use crate::error::BridgeError;

/// What the mock's joints and legs look like now.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MockState {
    /// Joint positions = the last applied targets, rad.
    pub positions_rad: Vec<f64>,
    /// Every `apply_targets` call, in order.
    pub applied: Vec<Vec<(usize, f64)>>,
    pub steps: u64,
    pub resets: u64,
    pub broken: Vec<bool>,
    /// Injected faults (leg index, reason).
    pub faults: Vec<(usize, String)>,
    /// Triggers run, in order.
    pub triggers: Vec<String>,
    pub shut_down: bool,
}

/// See the module documentation.
#[derive(Debug, Clone)]
pub struct MockBackend {
    joints: Vec<JointInfo>,
    legs: Vec<LegInfo>,
    initial_rad: Vec<f64>,
    period: Duration,
    simulated_clock: bool,
    state: Arc<Mutex<MockState>>,
}

impl MockBackend {
    /// `legs` legs named `L1`, `L2` ... of `joints_per_leg` joints named `<leg>_j<k>`
    /// (lowercase leg), limits -1..1 rad, initial pose 0; with a simulated clock when
    /// `simulated_clock` (one period per step).
    pub fn new(
        legs: usize,
        joints_per_leg: usize,
        period: Duration,
        simulated_clock: bool,
    ) -> Self {
        let mut joints = Vec::new();
        let mut leg_infos = Vec::new();
        for l in 0..legs {
            let name = format!("L{}", l + 1);
            let mut idx = Vec::new();
            for k in 0..joints_per_leg {
                idx.push(joints.len());
                joints.push(JointInfo {
                    name: format!("{}_j{k}", name.to_lowercase()),
                    lower_rad: -1.0,
                    upper_rad: 1.0,
                    leg: l,
                });
            }
            leg_infos.push(LegInfo { name, joints: idx });
        }
        let n = joints.len();
        MockBackend {
            joints,
            legs: leg_infos,
            initial_rad: vec![0.0; n],
            period,
            simulated_clock,
            state: Arc::new(Mutex::new(MockState {
                positions_rad: vec![0.0; n],
                broken: vec![false; legs],
                ..MockState::default()
            })),
        }
    }

    /// The shared state (clone before handing the backend to the node).
    pub fn probe(&self) -> Arc<Mutex<MockState>> {
        Arc::clone(&self.state)
    }

    fn lock(&self) -> MutexGuard<'_, MockState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl RobotBackend for MockBackend {
    fn robot(&self) -> &str {
        "mock"
    }

    fn joints(&self) -> &[JointInfo] {
        &self.joints
    }

    fn legs(&self) -> &[LegInfo] {
        &self.legs
    }

    fn period(&self) -> Duration {
        self.period
    }

    fn sim_time(&self) -> Option<Time> {
        self.simulated_clock.then(|| {
            let ns = self.lock().steps as u128 * self.period.as_nanos();
            Time::from_nanos(i64::try_from(ns).unwrap_or(i64::MAX))
        })
    }

    fn apply_targets(
        &mut self,
        _now: Instant,
        targets: &[(usize, f64)],
    ) -> Result<(), BridgeError> {
        let mut s = self.lock();
        for &(i, v) in targets {
            if !s.broken[self.joints[i].leg] {
                s.positions_rad[i] = v;
            }
        }
        s.applied.push(targets.to_vec());
        Ok(())
    }

    fn step(&mut self, _now: Instant) -> Result<(), BridgeError> {
        self.lock().steps += 1;
        Ok(())
    }

    fn joint_readings(&self) -> Vec<JointReading> {
        self.lock()
            .positions_rad
            .iter()
            .map(|&p| JointReading {
                position_rad: Some(p),
                velocity_rad_s: Some(0.0),
                effort_nm: None,
            })
            .collect()
    }

    fn imu(&self) -> Option<ImuReading> {
        Some(ImuReading {
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            angular_velocity_rad_s: [0.0; 3],
            linear_acceleration_m_s2: [0.0, 0.0, 9.81],
        })
    }

    fn has_imu(&self) -> bool {
        true
    }

    fn odometry(&self) -> Option<OdometryReading> {
        Some(OdometryReading {
            position_m: [0.0, 0.0, 0.1],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            linear_velocity_m_s: [0.0; 3],
            angular_velocity_rad_s: [0.0; 3],
        })
    }

    fn has_odometry(&self) -> bool {
        true
    }

    fn reset(&mut self, _now: Instant) -> Result<String, BridgeError> {
        let mut s = self.lock();
        s.resets += 1;
        s.positions_rad.clone_from(&self.initial_rad);
        s.broken.iter_mut().for_each(|b| *b = false);
        Ok("reset".into())
    }

    fn set_leg_broken(
        &mut self,
        _now: Instant,
        leg: usize,
        broken: bool,
    ) -> Result<String, BridgeError> {
        let mut s = self.lock();
        s.broken[leg] = broken;
        Ok(format!(
            "leg {} {}",
            self.legs[leg].name,
            if broken { "broken" } else { "repaired" }
        ))
    }

    fn broken_legs(&self) -> Vec<usize> {
        let s = self.lock();
        (0..self.legs.len()).filter(|&l| s.broken[l]).collect()
    }

    fn faults(&self) -> Vec<LegFaultInfo> {
        self.lock()
            .faults
            .iter()
            .map(|(leg, reason)| LegFaultInfo {
                leg: *leg,
                reasons: vec![reason.clone()],
                joints: self.legs[*leg]
                    .joints
                    .iter()
                    .map(|&j| self.joints[j].name.clone())
                    .collect(),
            })
            .collect()
    }

    fn status(&self) -> Vec<StatusReport> {
        vec![StatusReport {
            name: "backend".into(),
            level: Level::Ok,
            message: "mock".into(),
            hardware_id: String::new(),
            values: vec![("steps".into(), self.lock().steps.to_string())],
        }]
    }

    fn triggers(&self) -> Vec<TriggerSpec> {
        vec![TriggerSpec {
            name: "estop",
            description: "records the call",
        }]
    }

    fn trigger(&mut self, _now: Instant, name: &str) -> Result<String, BridgeError> {
        self.lock().triggers.push(name.to_string());
        Ok(format!("{name} done"))
    }

    fn shutdown(&mut self) -> Result<String, BridgeError> {
        self.lock().shut_down = true;
        Ok("mock shut down".into())
    }
}
