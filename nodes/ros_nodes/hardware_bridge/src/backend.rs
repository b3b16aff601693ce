//! MORF's Dynamixel servos (dynamixel_bridge's [`Bridge`]) as a [`RobotBackend`].
//!
//! Joint-vector order is the robot spec's (robot.yaml); the bridge's configuration order
//! may differ and is mapped by joint name. Joint limits are the intersection of the
//! spec's and hardware.yaml's (the tighter one wins), so the node clamps (and counts)
//! before the bridge clamps again.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use dynamixel_bridge::{
    Bridge, BridgeState, CommStatus, ConfigureTorque, CycleReport, LegFaultReason, WatchdogState,
};
use robot_bridge::{
    BridgeError, JointInfo, JointReading, LegFaultInfo, LegInfo, Level, RobotBackend, SignalStop,
    StatusReport, TriggerSpec,
};
use robot_model::RobotModel;

/// How the backend behaves around the bridge (node parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct HardwareOptions {
    /// Until the first command after an activation (start-up, `~/reset`), re-command the
    /// initial pose every cycle so that the watchdog keeps the robot standing while the
    /// controller starts. The watchdog applies from the first command on.
    pub hold_until_first_command: bool,
    /// Role-order pose (rad) a leg broken by `~/set_leg_broken` is held at.
    pub broken_pose_rad: Vec<f64>,
}

/// The servos behind hardware_bridge.
#[derive(Debug)]
pub struct HardwareBackend {
    bridge: Bridge,
    robot: String,
    joints: Vec<JointInfo>,
    legs: Vec<LegInfo>,
    /// Spec joint index -> bridge joint index.
    to_bridge: Vec<usize>,
    /// Bridge joint index -> spec joint index.
    from_bridge: Vec<usize>,
    leg_of_joint: HashMap<String, usize>,
    initial_rad: Vec<f64>,
    targets_rad: Vec<f64>,
    options: HardwareOptions,
    virtually_broken: Vec<bool>,
    commanded: bool,
    last_report: Option<CycleReport>,
    last_error: Option<String>,
    activation_error: Option<String>,
    torque_per_amp_nm: f64,
}

fn backend_err(operation: &str, e: impl std::fmt::Display) -> BridgeError {
    BridgeError::backend(operation, e)
}

impl HardwareBackend {
    /// Maps `bridge` (not yet configured) onto `model`'s joints and legs. Every joint of
    /// the robot must be driven by the bridge and the other way round.
    pub fn new(
        bridge: Bridge,
        model: &RobotModel,
        options: HardwareOptions,
    ) -> Result<HardwareBackend, BridgeError> {
        let spec = &model.spec;
        let bridge_index: HashMap<&str, usize> = bridge
            .joint_names()
            .into_iter()
            .enumerate()
            .map(|(i, n)| (n, i))
            .collect();
        let mut joints = Vec::new();
        let mut legs = Vec::new();
        let mut to_bridge = Vec::new();
        let mut leg_of_joint = HashMap::new();
        for (l, leg) in spec.legs.iter().enumerate() {
            let mut idx = Vec::new();
            for j in &leg.joints {
                let Some(&b) = bridge_index.get(j.name.as_str()) else {
                    return Err(BridgeError::BadParameter {
                        name: "hardware_config".into(),
                        reason: format!(
                            "{}: joint {} of robot {} has no servo",
                            bridge.config_path().display(),
                            j.name,
                            spec.name
                        ),
                    });
                };
                let c = &bridge.joints()[b].calibration;
                let (lower_rad, upper_rad) =
                    (j.lower_rad.max(c.min_rad), j.upper_rad.min(c.max_rad));
                if lower_rad > upper_rad {
                    return Err(BridgeError::BadParameter {
                        name: "hardware_config".into(),
                        reason: format!(
                            "joint {}: the robot's limits [{}, {}] and the servo's [{}, {}] do not overlap",
                            j.name, j.lower_rad, j.upper_rad, c.min_rad, c.max_rad
                        ),
                    });
                }
                idx.push(joints.len());
                leg_of_joint.insert(j.name.clone(), l);
                to_bridge.push(b);
                joints.push(JointInfo {
                    name: j.name.clone(),
                    lower_rad,
                    upper_rad,
                    leg: l,
                });
            }
            legs.push(LegInfo {
                name: leg.name.clone(),
                joints: idx,
            });
        }
        if to_bridge.len() != bridge.joints().len() {
            return Err(BridgeError::BadParameter {
                name: "hardware_config".into(),
                reason: format!(
                    "{} drives {} joints, robot {} has {}",
                    bridge.config_path().display(),
                    bridge.joints().len(),
                    spec.name,
                    to_bridge.len()
                ),
            });
        }
        let mut from_bridge = vec![0; to_bridge.len()];
        for (s, &b) in to_bridge.iter().enumerate() {
            from_bridge[b] = s;
        }
        let initial_rad = spec.initial_pose_rad();
        for (j, &q) in joints.iter().zip(&initial_rad) {
            if !(j.lower_rad..=j.upper_rad).contains(&q) {
                return Err(BridgeError::BadParameter {
                    name: "hardware_config".into(),
                    reason: format!(
                        "{}: joint {}'s limits [{}, {}] rad do not hold the robot's initial pose {} rad ({})",
                        bridge.config_path().display(),
                        j.name,
                        j.lower_rad,
                        j.upper_rad,
                        q,
                        model.config_path.display()
                    ),
                });
            }
        }
        let torque_per_amp_nm = bridge.config().servo_model.torque_per_amp_nm();
        Ok(HardwareBackend {
            robot: spec.name.clone(),
            targets_rad: initial_rad.clone(),
            initial_rad,
            virtually_broken: vec![false; legs.len()],
            joints,
            legs,
            to_bridge,
            from_bridge,
            leg_of_joint,
            options,
            commanded: false,
            last_report: None,
            last_error: None,
            activation_error: None,
            torque_per_amp_nm,
            bridge,
        })
    }

    /// The bridge (for tests and diagnostics).
    pub fn bridge(&self) -> &Bridge {
        &self.bridge
    }

    /// The initial pose in the bridge's joint order.
    fn initial_bridge_order(&self) -> Vec<f64> {
        let mut v = vec![0.0; self.to_bridge.len()];
        for (s, &b) in self.to_bridge.iter().enumerate() {
            v[b] = self.initial_rad[s];
        }
        v
    }

    /// Start-up: open the port, check and set up every servo, torque on and the slow move
    /// to the initial pose (the move runs in the following cycles). Servos whose torque is
    /// on (a restart while the robot was held) keep it when their EEPROM settings match,
    /// and the move starts from the goal they hold; a setting that differs is written with
    /// torque off (logged). A failed activation (a servo error, a joint lying outside its
    /// limits) leaves the bridge inactive, torque off, with the reason in diagnostics: fix
    /// it and call `~/reset`. A failed configuration is an error. The start-up move starts
    /// after configuration (its time is read then), and advances one capped step per cycle.
    pub fn start_up(&mut self) -> Result<String, BridgeError> {
        let report = self
            .bridge
            .configure_with(ConfigureTorque::KeepIfSettingsMatch)
            .map_err(|e| backend_err("configure the servo bus", e))?;
        let kept = report.torque_kept_on.len();
        log::info!(
            "{} servos configured ({} EEPROM writes; torque kept on for {kept}: {}); {}",
            report.firmware.len(),
            report.eeprom_writes,
            if kept == 0 {
                "none was on with matching settings".to_string()
            } else {
                format!(
                    "held at their own goal, [{}]",
                    report.torque_kept_on.join(", ")
                )
            },
            self.bridge.bus_budget()
        );
        let outcome = self.activate(Instant::now());
        if self.activation_error.is_some() && kept > 0 {
            // Inactive means torque off: nothing would feed or watch the held servos.
            match self.bridge.deactivate() {
                Ok(r) => log::warn!(
                    "activation refused: torque off on the {kept} servos configure had kept \
                     on ({} confirmed, unconfirmed {:?})",
                    r.confirmed.len(),
                    r.unconfirmed
                ),
                Err(e) => log::error!("activation refused, and torque off failed: {e}"),
            }
        }
        Ok(outcome)
    }

    fn activate(&mut self, now: Instant) -> String {
        let initial = self.initial_bridge_order();
        match self.bridge.activate(&initial, now) {
            Ok(()) => {
                self.activation_error = None;
                self.targets_rad.clone_from(&self.initial_rad);
                self.commanded = false;
                "torque on, moving slowly to the initial pose".into()
            }
            Err(e) => {
                let msg = format!("activation refused: {e}");
                log::error!("{msg}");
                self.activation_error = Some(msg.clone());
                msg
            }
        }
    }

    /// Names and values for `bridge.command` of spec joints `idx` at `values`, with
    /// virtually broken legs at their pose.
    fn command_now(&mut self, now: Instant, idx: &[usize]) -> Result<(), BridgeError> {
        let names: Vec<&str> = idx.iter().map(|&j| self.joints[j].name.as_str()).collect();
        let values: Vec<f64> = idx.iter().map(|&j| self.targets_rad[j]).collect();
        self.bridge
            .command(now, &names, &values)
            .map(|_| ())
            .map_err(|e| backend_err("command", e))
    }

    fn apply_broken_poses(&mut self) {
        for (l, leg) in self.legs.iter().enumerate() {
            if self.virtually_broken[l] {
                for (k, &j) in leg.joints.iter().enumerate() {
                    if let Some(&v) = self.options.broken_pose_rad.get(k) {
                        self.targets_rad[j] = v;
                    }
                }
            }
        }
    }

    fn all_joints(&self) -> Vec<usize> {
        (0..self.joints.len()).collect()
    }
}

fn comm_text(c: &CommStatus) -> String {
    match c {
        CommStatus::Ok { attempts } => format!("ok ({attempts} attempt(s))"),
        CommStatus::Missing { error, attempts } => {
            format!("missing after {attempts} attempt(s): {error}")
        }
        CommStatus::Excluded { missed_cycles } => {
            format!("excluded after {missed_cycles} missed cycles (pinged periodically)")
        }
    }
}

impl RobotBackend for HardwareBackend {
    fn robot(&self) -> &str {
        &self.robot
    }

    fn joints(&self) -> &[JointInfo] {
        &self.joints
    }

    fn legs(&self) -> &[LegInfo] {
        &self.legs
    }

    fn period(&self) -> Duration {
        self.bridge.period()
    }

    fn blocks(&self) -> bool {
        true
    }

    fn apply_targets(&mut self, now: Instant, targets: &[(usize, f64)]) -> Result<(), BridgeError> {
        let mut next = self.targets_rad.clone();
        for &(j, v) in targets {
            if let Some(t) = next.get_mut(j) {
                *t = v;
            }
        }
        let previous = std::mem::replace(&mut self.targets_rad, next);
        self.apply_broken_poses();
        let idx: Vec<usize> = targets.iter().map(|&(j, _)| j).collect();
        match self.command_now(now, &idx) {
            Ok(()) => {
                self.commanded = true;
                Ok(())
            }
            Err(e) => {
                self.targets_rad = previous;
                Err(e)
            }
        }
    }

    fn step(&mut self, now: Instant) -> Result<(), BridgeError> {
        if self.options.hold_until_first_command
            && !self.commanded
            && self.bridge.state() == BridgeState::Active
        {
            // Standing until the controller's first command (feeds the watchdog).
            self.apply_broken_poses();
            let all = self.all_joints();
            if let Err(e) = self.command_now(now, &all) {
                log::warn!("holding the initial pose: {e}");
            }
        }
        match self.bridge.cycle(now) {
            Ok(report) => {
                self.last_error = None;
                self.last_report = Some(report);
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                if self.last_error.as_deref() != Some(msg.as_str()) {
                    log::error!("bus cycle failed: {msg}");
                }
                self.last_error = Some(msg.clone());
                Err(backend_err("bus cycle", msg))
            }
        }
    }

    fn joint_readings(&self) -> Vec<JointReading> {
        let mut out = vec![JointReading::default(); self.joints.len()];
        if let Some(r) = &self.last_report {
            for (b, j) in r.joints.iter().enumerate() {
                if let Some(&s) = self.from_bridge.get(b) {
                    out[s] = JointReading {
                        position_rad: j.position_rad,
                        velocity_rad_s: j.velocity_rad_s,
                        effort_nm: j.current_a.map(|a| a * self.torque_per_amp_nm),
                    };
                }
            }
        }
        out
    }

    fn reset(&mut self, now: Instant) -> Result<String, BridgeError> {
        let state = self.bridge.state();
        if state == BridgeState::EStopped {
            return Err(BridgeError::Backend {
                operation: "reset".into(),
                reason: "the e-stop is latched: call ~/reset_estop first".into(),
            });
        }
        if state == BridgeState::Unconfigured {
            return self.start_up();
        }
        let mut notes = Vec::new();
        let faulty = self
            .last_report
            .as_ref()
            .is_some_and(|r| !r.faulty_legs.is_empty());
        if faulty {
            let rec = self
                .bridge
                .recover(now)
                .map_err(|e| backend_err("recover faulty servos", e))?;
            notes.push(format!(
                "recovered [{}], failed [{}]",
                rec.recovered.join(", "),
                rec.failed
                    .iter()
                    .map(|(j, why)| format!("{j}: {why}"))
                    .collect::<Vec<_>>()
                    .join("; ")
            ));
        }
        self.virtually_broken.iter_mut().for_each(|b| *b = false);
        match self.bridge.state() {
            BridgeState::Inactive => notes.push(self.activate(now)),
            BridgeState::Active => {
                self.targets_rad.clone_from(&self.initial_rad);
                self.commanded = false;
                let all = self.all_joints();
                self.command_now(now, &all)?;
                notes.push("moving to the initial pose".into());
            }
            other => notes.push(format!("bridge {other}")),
        }
        if let Some(e) = &self.activation_error {
            return Err(BridgeError::Backend {
                operation: "reset".into(),
                reason: e.clone(),
            });
        }
        Ok(notes.join("; "))
    }

    fn set_leg_broken(
        &mut self,
        now: Instant,
        leg: usize,
        broken: bool,
    ) -> Result<String, BridgeError> {
        let name = self.legs[leg].name.clone();
        if !broken {
            self.virtually_broken[leg] = false;
            return Ok(format!("leg {name} repaired: follows the commands again"));
        }
        self.legs[leg].check_broken_pose(&self.joints, &self.options.broken_pose_rad)?;
        self.virtually_broken[leg] = true;
        self.apply_broken_poses();
        if self.bridge.state() == BridgeState::Active {
            let idx = self.legs[leg].joints.clone();
            self.command_now(now, &idx)?;
            Ok(format!(
                "leg {name} broken: held at {:?} rad",
                self.options.broken_pose_rad
            ))
        } else {
            Ok(format!(
                "leg {name} broken: held at {:?} rad once the bridge is active (now {})",
                self.options.broken_pose_rad,
                self.bridge.state()
            ))
        }
    }

    fn broken_legs(&self) -> Vec<usize> {
        (0..self.legs.len())
            .filter(|&l| self.virtually_broken[l])
            .collect()
    }

    fn faults(&self) -> Vec<LegFaultInfo> {
        let Some(r) = &self.last_report else {
            return Vec::new();
        };
        let mut out: Vec<LegFaultInfo> = Vec::new();
        for f in &r.faulty_legs {
            for reason in &f.reasons {
                let (joint, text) = match reason {
                    LegFaultReason::HardwareError { joint, error } => {
                        (joint, format!("hardware error {error}"))
                    }
                    LegFaultReason::Lost { joint } => (joint, "lost (no answer)".to_string()),
                    LegFaultReason::TorqueLost { joint } => {
                        (joint, "torque went off by itself".to_string())
                    }
                };
                let Some(&leg) = self.leg_of_joint.get(joint) else {
                    continue;
                };
                let id = r
                    .joints
                    .iter()
                    .find(|j| &j.name == joint)
                    .map(|j| j.id)
                    .unwrap_or_default();
                let line = format!("servo {id} ({joint}): {text}");
                match out.iter_mut().find(|o| o.leg == leg) {
                    Some(o) => {
                        o.reasons.push(line);
                        if !o.joints.contains(joint) {
                            o.joints.push(joint.clone());
                        }
                    }
                    None => out.push(LegFaultInfo {
                        leg,
                        reasons: vec![line],
                        joints: vec![joint.clone()],
                    }),
                }
            }
        }
        out
    }

    fn follows_commands(&self) -> bool {
        self.bridge.state() == BridgeState::Active
            && self.bridge.watchdog() != WatchdogState::TorqueOff
            && self.last_error.is_none()
    }

    fn status(&self) -> Vec<StatusReport> {
        let state = self.bridge.state();
        let watchdog = self.bridge.watchdog();
        let c = self.bridge.config();
        let bus_missed = self.last_report.as_ref().map_or(0, |r| r.bus_missed_cycles);
        let (level, message) = if let Some(e) = &self.last_error {
            (Level::Error, format!("bus failed: {e}"))
        } else if bus_missed > 0 {
            (
                Level::Error,
                format!(
                    "no servo answers ({bus_missed} cycles): check the adapter, the cable and \
                     the servo power"
                ),
            )
        } else if let Some(e) = &self.activation_error {
            (Level::Error, format!("{e}; fix it and call ~/reset"))
        } else {
            match (state, watchdog) {
                (BridgeState::EStopped, _) => (
                    Level::Error,
                    "e-stop latched, torque off: ~/reset_estop then ~/reset".to_string(),
                ),
                (BridgeState::Unconfigured, _) => {
                    (Level::Error, "not configured: call ~/reset".to_string())
                }
                (BridgeState::Inactive, WatchdogState::TorqueOff) => (
                    Level::Warn,
                    "watchdog: no command for too long, torque off: call ~/reset".to_string(),
                ),
                (BridgeState::Inactive, _) => (
                    Level::Warn,
                    "torque off: call ~/reset to stand up".to_string(),
                ),
                (BridgeState::Activating, _) => {
                    (Level::Ok, "moving slowly to the initial pose".to_string())
                }
                (BridgeState::Active, WatchdogState::Holding) => (
                    Level::Warn,
                    "watchdog: no command, holding the position".to_string(),
                ),
                (BridgeState::Active, _) if !self.commanded => (
                    Level::Ok,
                    "active, standing until the first command".to_string(),
                ),
                (BridgeState::Active, _) => (Level::Ok, "active, following commands".to_string()),
            }
        };
        let report = self.last_report.as_ref();
        let mut out = vec![StatusReport {
            name: "backend".into(),
            level,
            message,
            hardware_id: c.port.display().to_string(),
            values: vec![
                ("robot".into(), self.robot.clone()),
                ("state".into(), state.to_string()),
                (
                    "watchdog".into(),
                    match watchdog {
                        WatchdogState::Fed => "fed",
                        WatchdogState::Holding => "holding",
                        WatchdogState::TorqueOff => "torque_off",
                    }
                    .into(),
                ),
                (
                    "cycle".into(),
                    report.map(|r| r.cycle).unwrap_or(0).to_string(),
                ),
                (
                    "all_servos_read".into(),
                    report.is_some_and(|r| r.all_read()).to_string(),
                ),
                ("bus_missed_cycles".into(), bus_missed.to_string()),
                ("port".into(), c.port.display().to_string()),
                ("baud_rate".into(), c.baud_rate.to_string()),
                ("control_rate_hz".into(), c.control_rate_hz.to_string()),
                (
                    "bus_cycle_ms".into(),
                    format!("{:.3}", self.bridge.bus_budget().cycle_s * 1e3),
                ),
                ("commanded".into(), self.commanded.to_string()),
                (
                    "hardware_config".into(),
                    self.bridge.config_path().display().to_string(),
                ),
            ],
        }];
        if let Some(r) = report {
            for j in &r.joints {
                let level = if !j.hardware_error.is_empty() || !j.comm.is_ok() {
                    Level::Error
                } else if matches!(j.comm, CommStatus::Ok { attempts } if attempts > 1) {
                    Level::Warn
                } else {
                    Level::Ok
                };
                let message = if !j.hardware_error.is_empty() {
                    format!("hardware error {}", j.hardware_error)
                } else {
                    comm_text(&j.comm)
                };
                out.push(StatusReport {
                    name: format!("servo {} ({})", j.id, j.name),
                    level,
                    message,
                    hardware_id: format!("dynamixel:{}", j.id),
                    values: vec![
                        ("joint".into(), j.name.clone()),
                        (
                            "leg".into(),
                            self.leg_of_joint
                                .get(&j.name)
                                .map(|&l| self.legs[l].name.clone())
                                .unwrap_or_else(|| j.leg.clone()),
                        ),
                        ("id".into(), j.id.to_string()),
                        ("comm".into(), comm_text(&j.comm)),
                        (
                            "position_rad".into(),
                            j.position_rad
                                .map(|p| format!("{p:.4}"))
                                .unwrap_or_else(|| "unknown".into()),
                        ),
                        ("goal_rad".into(), format!("{:.4}", j.goal_rad)),
                        ("hardware_error".into(), j.hardware_error.to_string()),
                        ("torque_enabled".into(), j.torque_enabled.to_string()),
                    ],
                });
            }
        }
        out
    }

    fn triggers(&self) -> Vec<TriggerSpec> {
        vec![
            TriggerSpec {
                name: "estop",
                description: "e-stop: torque off on every servo, latched until ~/reset_estop",
            },
            TriggerSpec {
                name: "reset_estop",
                description: "clear the e-stop latch (torque stays off: ~/reset stands up)",
            },
        ]
    }

    fn trigger(&mut self, _now: Instant, name: &str) -> Result<String, BridgeError> {
        match name {
            "estop" => {
                let r = self.bridge.estop().map_err(|e| backend_err("e-stop", e))?;
                if r.unconfirmed.is_empty() {
                    Ok(format!(
                        "e-stop latched: torque off confirmed on {} servos",
                        r.confirmed.len()
                    ))
                } else {
                    Err(BridgeError::Backend {
                        operation: "e-stop".into(),
                        reason: format!(
                            "latched and torque off sent, but not confirmed by servos {:?}",
                            r.unconfirmed
                        ),
                    })
                }
            }
            "reset_estop" => {
                self.bridge
                    .reset_estop()
                    .map_err(|e| backend_err("reset the e-stop", e))?;
                Ok("e-stop cleared; torque stays off: call ~/reset to stand up".into())
            }
            other => Err(BridgeError::Unsupported {
                operation: format!("trigger {other}"),
            }),
        }
    }

    fn signal_stop(&self) -> Option<SignalStop> {
        let handle = self.bridge.torque_off_handle()?;
        Some(Box::new(move || match handle.torque_off() {
            Ok(report) if report.unconfirmed.is_empty() => Ok(()),
            Ok(report) => Err(format!(
                "torque off not confirmed for servo ids {:?}",
                report.unconfirmed
            )),
            Err(e) => Err(e.to_string()),
        }))
    }

    fn shutdown(&mut self) -> Result<String, BridgeError> {
        let r = self
            .bridge
            .shutdown()
            .map_err(|e| backend_err("shutdown", e))?;
        Ok(format!(
            "torque off ({} confirmed, unconfirmed {:?}), port closed",
            r.confirmed.len(),
            r.unconfirmed
        ))
    }
}
