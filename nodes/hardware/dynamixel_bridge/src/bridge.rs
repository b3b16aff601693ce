//! The bridge: lifecycle, start-up sequence, control cycle, watchdog, e-stop, recovery.
//!
//! ```text
//!  Unconfigured --configure--> Inactive --activate--> Activating --(move done)--> Active
//!        ^                       ^  ^                                                |
//!        |                       |  +------ deactivate / watchdog torque off --------+
//!     shutdown              reset_estop
//!                                |
//!                            EStopped <--- estop (any state), TorqueOffHandle
//! ```
//! A thin node calls [`Bridge::cycle`] at `control_rate_hz` in every state but
//! `Unconfigured` (positions are read even when inactive, so `joint_states` keeps flowing),
//! and [`Bridge::command`] for each trajectory point. Time is passed in (`now`), so the
//! watchdog and the start-up move are deterministic in tests.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::budget::BusBudget;
use crate::config::{HardwareConfig, JointMap};
use crate::error::DxlError;
use crate::goals::{GoalRules, Goals};
use crate::model::{HardwareError, reg};
use crate::port::{self, CommError, DxlBus, ReadOutcome};

pub use crate::goals::WatchdogState;

/// Lifecycle state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BridgeState {
    /// No port open.
    Unconfigured,
    /// Port open, servos checked and set up, torque off (or, after
    /// [`ConfigureTorque::KeepIfSettingsMatch`], on where it was on, the servo holding its
    /// own goal until [`Bridge::activate`] or [`Bridge::deactivate`]).
    Inactive,
    /// Torque on, moving slowly to the initial pose; commands refused.
    Activating,
    /// Following commands.
    Active,
    /// Torque off and latched until [`Bridge::reset_estop`].
    EStopped,
}

impl std::fmt::Display for BridgeState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            BridgeState::Unconfigured => "unconfigured",
            BridgeState::Inactive => "inactive",
            BridgeState::Activating => "activating",
            BridgeState::Active => "active",
            BridgeState::EStopped => "e-stopped",
        })
    }
}

/// Communication result of one servo in one cycle.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CommStatus {
    /// Read this cycle (`attempts` > 1: after retries).
    Ok { attempts: u32 },
    /// Not read this cycle: every attempt failed.
    Missing { error: CommError, attempts: u32 },
    /// Left out of the sync read after repeated misses; pinged periodically.
    Excluded { missed_cycles: u32 },
}

impl CommStatus {
    pub fn is_ok(&self) -> bool {
        matches!(self, CommStatus::Ok { .. })
    }
}

/// One joint in one cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointStatus {
    pub name: String,
    pub id: u8,
    pub leg: String,
    /// Present position (rad); `None` when not read this cycle.
    pub position_rad: Option<f64>,
    /// Present velocity (rad/s), if configured and read.
    pub velocity_rad_s: Option<f64>,
    /// Present current (A), if configured and read.
    pub current_a: Option<f64>,
    /// Goal sent this cycle (rad), always within the limits.
    pub goal_rad: f64,
    pub comm: CommStatus,
    /// Last Hardware Error Status read from the servo.
    pub hardware_error: HardwareError,
    /// Torque enable as last read (periodic status read).
    pub torque_enabled: bool,
}

/// Why a leg is faulty.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LegFaultReason {
    /// A servo latched a hardware error (register 70); it shut down.
    HardwareError { joint: String, error: HardwareError },
    /// A servo is excluded for not answering.
    Lost { joint: String },
    /// A servo's torque went off by itself while active (rebooted, power loss).
    TorqueLost { joint: String },
}

/// A faulty leg, for policy_manager (e.g. swap to a policy for a broken leg).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LegFault {
    pub leg: String,
    pub reasons: Vec<LegFaultReason>,
}

/// The result of one cycle: every configured joint, in configuration order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleReport {
    pub cycle: u64,
    pub state: BridgeState,
    pub watchdog: WatchdogState,
    pub joints: Vec<JointStatus>,
    pub faulty_legs: Vec<LegFault>,
    /// Whether the hardware error / torque status was read this cycle.
    pub status_read: bool,
    /// Consecutive cycles in which no polled servo answered at all (0: the bus answers).
    /// Such a cycle is taken as a bus or timing fault (adapter, cable, power, this
    /// process stalled), not as every servo going silent: no servo's miss count advances
    /// and none is excluded; the read is retried at once on the first such cycle, and
    /// every cycle after.
    pub bus_missed_cycles: u32,
}

impl CycleReport {
    /// True when every joint was read this cycle.
    pub fn all_read(&self) -> bool {
        self.joints.iter().all(|j| j.comm.is_ok())
    }
}

/// What [`Bridge::configure`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConfigureReport {
    /// Per joint: firmware version reported on ping.
    pub firmware: Vec<(String, u8)>,
    /// Present pose (rad), configuration order.
    pub present_rad: Vec<f64>,
    /// EEPROM registers actually rewritten (those already right are left alone).
    pub eeprom_writes: usize,
    /// Those registers: what was found, what was written.
    pub eeprom_changes: Vec<EepromWrite>,
    /// Joints whose servo kept its torque on ([`ConfigureTorque::KeepIfSettingsMatch`]:
    /// torque was on and every EEPROM setting matched), holding the servo's own goal.
    pub torque_kept_on: Vec<String>,
}

/// What [`Bridge::configure_with`] does with a servo whose torque is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ConfigureTorque {
    /// Torque off on every servo (the check and calibration tools; a first start).
    Off,
    /// A servo whose torque is on and whose EEPROM settings all match keeps it (a bridge
    /// restarted while it held the robot: the legs stay up); a servo with a setting to
    /// write gets torque off first (the X series writes EEPROM only with torque off).
    KeepIfSettingsMatch,
}

/// An EEPROM register of one servo that differed from the configuration and was written.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct EepromWrite {
    pub joint: String,
    pub id: u8,
    /// e.g. `"max position limit"`.
    pub register: &'static str,
    /// The value read (little-endian, as the register holds it).
    pub found: u32,
    pub written: u32,
    /// Torque was on before configure turned it off for this write (the joint went limp).
    pub torque_was_on: bool,
}

impl std::fmt::Display for EepromWrite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "servo {} ({}): {} {} -> {} written with torque off",
            self.id, self.joint, self.register, self.found, self.written
        )?;
        if self.torque_was_on {
            f.write_str(" (torque was on: turned off for the write)")?;
        }
        Ok(())
    }
}

/// What the set-up of one servo did.
#[derive(Debug)]
struct ServoSetup {
    writes: Vec<EepromWrite>,
    torque_kept_on: bool,
}

/// Reads a 4-byte position register (ticks) of `ids` (SYNC_READ, then retries); per ID the
/// value or why it was not read.
fn read_ticks(
    bus: &mut DxlBus,
    ids: &[u8],
    address: u16,
    retries: u32,
    operation: &'static str,
) -> Result<Vec<Result<i32, CommError>>, DxlError> {
    let out = port::sync_read_accounted(bus, ids, address, 4, retries).map_err(|e| {
        DxlError::BusRead {
            operation,
            source: e,
        }
    })?;
    Ok(out
        .into_iter()
        .map(|o| match o {
            ReadOutcome::Ok { data, .. } => {
                Ok(i32::from_le_bytes([data[0], data[1], data[2], data[3]]))
            }
            ReadOutcome::Missing { error, .. } => Err(error),
        })
        .collect())
}

/// A register's bytes (1..=4, little-endian) as a number.
fn le_u32(bytes: &[u8]) -> u32 {
    bytes
        .iter()
        .take(4)
        .rev()
        .fold(0, |acc, &b| (acc << 8) | u32::from(b))
}

/// Result of a torque-off.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TorqueOffReport {
    /// IDs whose Torque Enable read back 0.
    pub confirmed: Vec<u8>,
    /// IDs that could not be read back.
    pub unconfirmed: Vec<u8>,
}

/// Result of [`Bridge::recover`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecoveryReport {
    pub recovered: Vec<String>,
    /// Joint and why it could not be recovered.
    pub failed: Vec<(String, String)>,
}

/// What [`Bridge::command`] did with a command.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct CommandOutcome {
    /// Joints whose value was outside the limits and was clamped.
    pub clamped: Vec<String>,
}

/// What phase 3 of a cycle read.
#[derive(Debug)]
struct BlockRead {
    /// Every servo, configuration order.
    comm: Vec<CommStatus>,
    /// A reply carried the alert bit (a hardware error to read).
    alert: bool,
    /// No polled servo answered at all.
    bus_silent: bool,
}

/// No servo of several answered (every one timed out): a bus or timing fault.
fn no_servo_answered(ids: &[u8], out: &[ReadOutcome]) -> bool {
    ids.len() > 1
        && out.iter().all(|o| {
            matches!(
                o,
                ReadOutcome::Missing {
                    error: CommError::Timeout,
                    ..
                }
            )
        })
}

/// Present readings of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Reading {
    position_rad: Option<f64>,
    velocity_rad_s: Option<f64>,
    current_a: Option<f64>,
}

/// Turns all torque off from another thread (a SIGINT/SIGTERM handler, a watchdog of the
/// node) and latches the e-stop, so that the bridge refuses to turn torque on again until
/// [`Bridge::reset_estop`]. Cheap to clone.
#[derive(Debug, Clone)]
pub struct TorqueOffHandle {
    bus: Arc<Mutex<DxlBus>>,
    ids: Vec<u8>,
    latch: Arc<AtomicBool>,
}

fn lock_bus(bus: &Mutex<DxlBus>) -> MutexGuard<'_, DxlBus> {
    // A panic elsewhere must not stop us from turning torque off.
    bus.lock().unwrap_or_else(|e| e.into_inner())
}

impl TorqueOffHandle {
    /// Latches the e-stop and sends Torque Enable = 0 to every servo (twice, in case one
    /// packet is lost). Waits for a transaction in progress (at most a few tens of ms).
    pub fn torque_off(&self) -> Result<(), DxlError> {
        self.latch.store(true, Ordering::SeqCst);
        let mut bus = lock_bus(&self.bus);
        let first = port::sync_write_u8_all(&mut bus, reg::TORQUE_ENABLE, &self.ids, 0);
        let second = port::sync_write_u8_all(&mut bus, reg::TORQUE_ENABLE, &self.ids, 0);
        first.or(second).map_err(|e| DxlError::BusWrite {
            operation: "torque off",
            source: e,
        })
    }

    /// Whether the e-stop latch is set.
    pub fn is_latched(&self) -> bool {
        self.latch.load(Ordering::SeqCst)
    }
}

/// The hardware bridge.
#[derive(Debug)]
pub struct Bridge {
    config: HardwareConfig,
    config_path: PathBuf,
    joints: Vec<JointMap>,
    index: HashMap<String, usize>,
    ids: Vec<u8>,
    budget: BusBudget,
    bus: Option<Arc<Mutex<DxlBus>>>,
    latch: Arc<AtomicBool>,
    state: BridgeState,
    cycle: u64,
    /// Goals, targets, start-up move, watchdog (phase 1 of the cycle).
    goals: Goals,
    reading: Vec<Reading>,
    hw_error: Vec<HardwareError>,
    torque_on: Vec<bool>,
    missed: Vec<u32>,
    excluded: Vec<bool>,
    /// Which excluded servo the next probe pings (round robin).
    probe_turn: usize,
    /// Consecutive cycles in which no polled servo answered.
    bus_missed: u32,
    /// The cycle since which a probe ping waits for room in a period.
    probe_due_since: Option<u64>,
    status_due: bool,
}

impl Bridge {
    /// A bridge for a validated configuration (see [`HardwareConfig::load`]); no I/O.
    /// `config_path` is used in error messages. Logs the bus budget.
    pub fn new(config: HardwareConfig, config_path: &Path) -> Result<Self, DxlError> {
        config.validate(config_path, None)?;
        let joints = config.joint_maps();
        let n = joints.len();
        let budget = config.bus_budget();
        log::info!("{budget}");
        log::info!(
            "control rate {} Hz uses {:.0}% of the bus",
            config.control_rate_hz,
            100.0 * budget.cycle_s * config.control_rate_hz
        );
        Ok(Self {
            index: joints
                .iter()
                .enumerate()
                .map(|(i, j)| (j.name.clone(), i))
                .collect(),
            ids: joints.iter().map(|j| j.id).collect(),
            goals: Goals::new(
                joints.iter().map(|j| j.calibration).collect(),
                GoalRules {
                    period: config.period(),
                    startup_speed_rad_s: config.startup_speed_rad_s,
                    max_speed_rad_s: config.max_speed_rad_s,
                    watchdog: config.watchdog,
                },
            ),
            joints,
            budget,
            config,
            config_path: config_path.to_path_buf(),
            bus: None,
            latch: Arc::new(AtomicBool::new(false)),
            state: BridgeState::Unconfigured,
            cycle: 0,
            reading: vec![Reading::default(); n],
            hw_error: vec![HardwareError::default(); n],
            torque_on: vec![false; n],
            missed: vec![0; n],
            excluded: vec![false; n],
            probe_turn: 0,
            bus_missed: 0,
            probe_due_since: None,
            status_due: false,
        })
    }

    /// Reads, validates (against the robot's joints and ranges) and builds.
    pub fn from_file(
        path: &Path,
        robot: Option<&[crate::config::RobotJoint<'_>]>,
    ) -> Result<Self, DxlError> {
        let config = HardwareConfig::load(path, robot)?;
        Self::new(config, path)
    }

    pub fn config(&self) -> &HardwareConfig {
        &self.config
    }

    pub fn config_path(&self) -> &Path {
        &self.config_path
    }

    pub fn bus_budget(&self) -> &BusBudget {
        &self.budget
    }

    pub fn state(&self) -> BridgeState {
        self.state
    }

    pub fn watchdog(&self) -> WatchdogState {
        self.goals.watchdog()
    }

    /// Joint names in configuration order (the order of every per-joint vector).
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    pub fn joints(&self) -> &[JointMap] {
        &self.joints
    }

    /// The control period (s).
    pub fn period(&self) -> Duration {
        self.config.period()
    }

    /// A handle to turn torque off from elsewhere; `None` before `configure`.
    pub fn torque_off_handle(&self) -> Option<TorqueOffHandle> {
        self.bus.as_ref().map(|bus| TorqueOffHandle {
            bus: Arc::clone(bus),
            ids: self.ids.clone(),
            latch: Arc::clone(&self.latch),
        })
    }

    fn bus(&self, operation: &'static str) -> Result<Arc<Mutex<DxlBus>>, DxlError> {
        self.bus.clone().ok_or(DxlError::WrongState {
            operation,
            state: self.state,
        })
    }

    fn servo_err(&self, i: usize, operation: &'static str, message: String) -> DxlError {
        DxlError::Servo {
            id: self.joints[i].id,
            joint: self.joints[i].name.clone(),
            operation,
            message,
        }
    }

    /// How long the control cycle waits for each reply (`comm.reply_timeout_us`).
    fn reply_timing(&self) -> port::ReplyTiming {
        port::ReplyTiming {
            baud_rate: self.config.baud_rate,
            return_delay: Duration::from_micros(u64::from(self.config.return_delay_us)),
            usb_latency: Duration::from_secs_f64(self.config.usb_latency_ms.max(0.0) * 1e-3),
            slack: Duration::from_micros(u64::from(self.config.comm.reply_timeout_us)),
        }
    }

    /// Writes one register and checks the servo's reply.
    fn write_checked(
        &self,
        bus: &mut DxlBus,
        i: usize,
        address: u16,
        data: &[u8],
        operation: &'static str,
    ) -> Result<(), DxlError> {
        let id = self.joints[i].id;
        let mut last = String::new();
        for _ in 0..=self.config.comm.retries {
            match bus.write(id, address, data) {
                Ok(_) => return Ok(()),
                Err(e) => last = CommError::from(&e).to_string(),
            }
        }
        Err(self.servo_err(i, operation, last))
    }

    /// Reads `len` bytes from one servo, with retries.
    fn read_checked(
        &self,
        bus: &mut DxlBus,
        i: usize,
        address: u16,
        len: u16,
        operation: &'static str,
    ) -> Result<Vec<u8>, DxlError> {
        let id = self.joints[i].id;
        let mut last = String::new();
        for _ in 0..=self.config.comm.retries {
            match bus.read(id, address, len) {
                Ok(r) => return Ok(r.data),
                Err(e) => last = CommError::from(&e).to_string(),
            }
        }
        Err(self.servo_err(i, operation, last))
    }

    /// The EEPROM settings the configuration wants on servo `i`: (register name, address,
    /// bytes). Operating mode, return delay and, with `write_position_limits`, the
    /// position limits.
    fn eeprom_wanted(&self, i: usize) -> Vec<(&'static str, u16, Vec<u8>)> {
        let rd = (self.config.return_delay_us / 2) as u8;
        let mut wanted = vec![
            (
                "operating mode",
                reg::OPERATING_MODE,
                vec![reg::MODE_POSITION],
            ),
            ("return delay time", reg::RETURN_DELAY_TIME, vec![rd]),
        ];
        if self.config.write_position_limits {
            let (lo, hi) = self.joints[i].calibration.limit_ticks();
            wanted.push((
                "min position limit",
                reg::MIN_POSITION_LIMIT,
                (lo as u32).to_le_bytes().to_vec(),
            ));
            wanted.push((
                "max position limit",
                reg::MAX_POSITION_LIMIT,
                (hi as u32).to_le_bytes().to_vec(),
            ));
        }
        wanted
    }

    /// Per-servo set-up after ping: reply to everything; reads the EEPROM settings
    /// (operating mode, return delay, position limits), which the X series lets us write
    /// only with torque off; torque off (always with [`ConfigureTorque::Off`], else only
    /// when a setting differs or torque is off anyway), the differing settings written
    /// (EEPROM wears out: those already right are left alone); RAM (profile velocity).
    fn setup_servo(
        &self,
        bus: &mut DxlBus,
        i: usize,
        torque: ConfigureTorque,
    ) -> Result<ServoSetup, DxlError> {
        let id = self.joints[i].id;
        // Status Return Level first: at a lower level the servo does not answer writes.
        // Its own reply may therefore be missing: read it back instead.
        let _ = bus.write_u8(id, reg::STATUS_RETURN_LEVEL, reg::STATUS_RETURN_ALL);
        let srl = self.read_checked(
            bus,
            i,
            reg::STATUS_RETURN_LEVEL,
            1,
            "read status return level",
        )?;
        if srl != [reg::STATUS_RETURN_ALL] {
            return Err(self.servo_err(
                i,
                "set status return level",
                format!("reads back {srl:?}"),
            ));
        }
        let torque_was_on = match torque {
            ConfigureTorque::Off => false,
            ConfigureTorque::KeepIfSettingsMatch => {
                self.read_checked(bus, i, reg::TORQUE_ENABLE, 1, "read torque enable")? == [1]
            }
        };
        let mut differ = Vec::new();
        for (name, address, data) in self.eeprom_wanted(i) {
            let found = self.read_checked(bus, i, address, data.len() as u16, name)?;
            if found != data {
                differ.push((name, address, data, found));
            }
        }
        let keep = torque_was_on && differ.is_empty();
        if !keep {
            self.write_checked(bus, i, reg::TORQUE_ENABLE, &[0], "torque off")?;
        }
        let mut writes = Vec::with_capacity(differ.len());
        for (name, address, data, found) in differ {
            self.write_checked(bus, i, address, &data, name)?;
            let change = EepromWrite {
                joint: self.joints[i].name.clone(),
                id,
                register: name,
                found: le_u32(&found),
                written: le_u32(&data),
                torque_was_on,
            };
            if torque_was_on {
                log::warn!("{change}");
            } else {
                log::info!("{change}");
            }
            writes.push(change);
        }
        // Profile Velocity (RAM): the servo itself caps its speed at or just below the
        // bridge's rate limit, a second guard that is never looser than the first.
        let pv = self.config.profile_velocity_units();
        self.write_checked(
            bus,
            i,
            reg::PROFILE_VELOCITY,
            &pv.to_le_bytes(),
            "write profile velocity",
        )?;
        Ok(ServoSetup {
            writes,
            torque_kept_on: keep,
        })
    }

    /// [`Self::configure_with`] with [`ConfigureTorque::Off`]: torque off on every servo
    /// (the check and calibration tools).
    pub fn configure(&mut self) -> Result<ConfigureReport, DxlError> {
        self.configure_with(ConfigureTorque::Off)
    }

    /// Opens the port, pings every ID (checking the model), reads the EEPROM settings and
    /// writes those that differ (with torque off: the X series refuses EEPROM writes with
    /// torque on), RAM settings. `torque`: whether a servo whose torque is on and whose
    /// settings all match keeps it (a restarted bridge: the legs do not drop; the servo
    /// holds its own goal until [`Self::activate`] ramps from there, or
    /// [`Self::deactivate`]). Every servo is tried; all failures are reported together
    /// (torque off on every servo then). State `Inactive`.
    pub fn configure_with(&mut self, torque: ConfigureTorque) -> Result<ConfigureReport, DxlError> {
        if self.state != BridgeState::Unconfigured {
            return Err(DxlError::WrongState {
                operation: "configure",
                state: self.state,
            });
        }
        let mut bus = port::open(&self.config.port, self.config.baud_rate).map_err(|source| {
            DxlError::OpenPort {
                port: self.config.port.clone(),
                source,
            }
        })?;
        let expected = self.config.servo_model.model_number();
        let mut failures = Vec::new();
        let mut firmware = Vec::new();
        for i in 0..self.joints.len() {
            let id = self.joints[i].id;
            let mut last = String::new();
            let mut ping = None;
            for _ in 0..=self.config.comm.retries.max(2) {
                match bus.ping(id) {
                    Ok(p) => {
                        ping = Some(p);
                        break;
                    }
                    Err(e) => last = CommError::from(&e).to_string(),
                }
            }
            match ping {
                None => failures.push(self.servo_err(i, "ping", last)),
                Some(p) if p.data.model != expected => failures.push(DxlError::WrongModel {
                    id,
                    joint: self.joints[i].name.clone(),
                    found: p.data.model,
                    expected,
                    model: self.config.servo_model.name(),
                }),
                Some(p) => firmware.push((self.joints[i].name.clone(), p.data.firmware)),
            }
        }
        if !failures.is_empty() {
            return Err(DxlError::Servos {
                operation: "ping",
                failures,
            });
        }
        let mut eeprom_changes = Vec::new();
        let mut kept = vec![false; self.joints.len()];
        for (i, kept) in kept.iter_mut().enumerate() {
            match self.setup_servo(&mut bus, i, torque) {
                Ok(setup) => {
                    eeprom_changes.extend(setup.writes);
                    *kept = setup.torque_kept_on;
                }
                Err(e) => failures.push(e),
            }
        }
        if !failures.is_empty() {
            let _ = port::sync_write_u8_all(&mut bus, reg::TORQUE_ENABLE, &self.ids, 0);
            return Err(DxlError::Servos {
                operation: "set up",
                failures,
            });
        }
        self.bus = Some(Arc::new(Mutex::new(bus)));
        self.state = BridgeState::Inactive;
        self.torque_on.clone_from(&kept);
        let present = self.read_present_all("read present position")?;
        let torque_kept_on: Vec<String> = (0..self.joints.len())
            .filter(|&i| kept[i])
            .map(|i| self.joints[i].name.clone())
            .collect();
        if !torque_kept_on.is_empty() {
            // What the servos hold now (their own goal), for the reports until activate.
            let held = self.read_ticks_all(reg::GOAL_POSITION, "read goal position")?;
            for (i, t) in held.into_iter().enumerate() {
                if let (true, Ok(t)) = (kept[i], t) {
                    self.goals
                        .set_goal(i, self.joints[i].calibration.ticks_to_rad(t));
                }
            }
        }
        Ok(ConfigureReport {
            firmware,
            present_rad: present,
            eeprom_writes: eeprom_changes.len(),
            eeprom_changes,
            torque_kept_on,
        })
    }

    /// Reads a 4-byte position register (ticks) of every servo; per servo the value or
    /// why it was not read.
    fn read_ticks_all(
        &mut self,
        address: u16,
        operation: &'static str,
    ) -> Result<Vec<Result<i32, CommError>>, DxlError> {
        let bus = self.bus(operation)?;
        let mut bus = lock_bus(&bus);
        read_ticks(
            &mut bus,
            &self.ids,
            address,
            self.config.comm.retries,
            operation,
        )
    }

    /// Reads every present position; error unless all are read.
    fn read_present_all(&mut self, operation: &'static str) -> Result<Vec<f64>, DxlError> {
        let ticks = self.read_ticks_all(reg::PRESENT_POSITION, operation)?;
        let mut failures = Vec::new();
        let mut pose = Vec::with_capacity(ticks.len());
        for (i, t) in ticks.into_iter().enumerate() {
            match t {
                Ok(t) => {
                    let rad = self.joints[i].calibration.ticks_to_rad(t);
                    self.reading[i].position_rad = Some(rad);
                    pose.push(rad);
                }
                Err(error) => {
                    failures.push(self.servo_err(i, operation, error.to_string()));
                    pose.push(f64::NAN);
                }
            }
        }
        if failures.is_empty() {
            Ok(pose)
        } else {
            Err(DxlError::Servos {
                operation,
                failures,
            })
        }
    }

    /// Reads Torque Enable .. Hardware Error Status (64..=70) of every non-excluded servo:
    /// in the control cycle (`in_cycle`) with its bounded reply timeouts, else (activation,
    /// recovery) with the library's, so that late replies on a loaded machine are not left
    /// on the bus for the writes that follow.
    fn read_status(&mut self, bus: &mut DxlBus, in_cycle: bool) -> Result<(), DxlError> {
        let (idx, ids): (Vec<usize>, Vec<u8>) = (0..self.joints.len())
            .filter(|&i| !self.excluded[i])
            .map(|i| (i, self.joints[i].id))
            .unzip();
        let (address, len, retries) = (
            reg::TORQUE_ENABLE,
            crate::budget::STATUS_READ_LEN,
            self.config.comm.retries,
        );
        let out = if in_cycle {
            port::sync_read_bounded(
                bus,
                &ids,
                address,
                len,
                retries,
                retries,
                &self.reply_timing(),
            )
        } else {
            port::sync_read_accounted(bus, &ids, address, len, retries)
        }
        .map_err(|e| DxlError::BusRead {
            operation: "read hardware error status",
            source: e,
        })?;
        for (k, o) in out.into_iter().enumerate() {
            if let ReadOutcome::Ok { data, .. } = o {
                let i = idx[k];
                self.torque_on[i] = data[0] == 1;
                self.hw_error[i] = HardwareError(data[6]);
            }
        }
        Ok(())
    }

    /// Turns torque on and starts the slow move from the present pose (read now, after
    /// torque on is checked) to `initial_rad` (configuration order, within the limits). The
    /// move advances one step of at most `startup_speed_rad_s x period` per
    /// [`Self::cycle`], whatever the time between cycles (or since `configure`). Commands are
    /// accepted once the move is done (state `Active`), which [`Self::cycle`] reports. `now`
    /// is the watchdog's reference until the first cycle.
    pub fn activate(&mut self, initial_rad: &[f64], now: Instant) -> Result<(), DxlError> {
        if self.latch.load(Ordering::SeqCst) {
            return Err(DxlError::EStopped {
                operation: "activate",
            });
        }
        if self.state != BridgeState::Inactive {
            return Err(DxlError::WrongState {
                operation: "activate",
                state: self.state,
            });
        }
        if initial_rad.len() != self.joints.len() {
            return Err(DxlError::LengthMismatch {
                names: self.joints.len(),
                values: initial_rad.len(),
            });
        }
        for (j, &v) in self.joints.iter().zip(initial_rad) {
            let c = &j.calibration;
            if !(v.is_finite() && (c.min_rad..=c.max_rad).contains(&v)) {
                return Err(DxlError::OutOfLimit {
                    joint: j.name.clone(),
                    value: v,
                    limit: (c.min_rad, c.max_rad),
                });
            }
        }
        let present = self.read_present_all("read present position")?;
        // A joint far outside its limits (put down folded) must be moved by hand first:
        // the first goal would otherwise jump.
        const TOLERANCE_RAD: f64 = 0.05;
        for (j, &p) in self.joints.iter().zip(&present) {
            let c = &j.calibration;
            if p < c.min_rad - TOLERANCE_RAD || p > c.max_rad + TOLERANCE_RAD {
                return Err(DxlError::OutOfLimit {
                    joint: j.name.clone(),
                    value: p,
                    limit: (c.min_rad, c.max_rad),
                });
            }
        }
        let bus = self.bus("activate")?;
        let mut bus = lock_bus(&bus);
        self.read_status(&mut bus, false)?;
        let faulty: Vec<DxlError> = (0..self.joints.len())
            .filter(|&i| !self.hw_error[i].is_empty())
            .map(|i| {
                self.servo_err(
                    i,
                    "activate",
                    format!("hardware error {}: call recover first", self.hw_error[i]),
                )
            })
            .collect();
        if !faulty.is_empty() {
            return Err(DxlError::Servos {
                operation: "activate",
                failures: faulty,
            });
        }
        // A servo whose torque is on (kept by configure: a restarted bridge) starts from
        // the goal it holds: writing its present position instead would let a loaded joint
        // give way by its tracking error, in one step. The others start from the present
        // position.
        let held = if self.torque_on.iter().any(|&t| t) {
            read_ticks(
                &mut bus,
                &self.ids,
                reg::GOAL_POSITION,
                self.config.comm.retries,
                "read goal position",
            )?
        } else {
            Vec::new()
        };
        let start: Vec<f64> = (0..self.joints.len())
            .map(|i| {
                let (c, p) = (&self.joints[i].calibration, present[i]);
                match held.get(i) {
                    Some(Ok(t)) if self.torque_on[i] => c.clamp_rad(c.ticks_to_rad(*t), p),
                    _ => c.clamp_rad(p, p),
                }
            })
            .collect();
        // Goal = the start before torque on, so that no servo jumps to a stale goal.
        let goals: Vec<(u8, u32)> = self
            .joints
            .iter()
            .zip(&start)
            .map(|(j, &r)| (j.id, j.calibration.goal_ticks(r, r) as u32))
            .collect();
        port::sync_write_u32(&mut bus, reg::GOAL_POSITION, &goals).map_err(|e| {
            DxlError::BusWrite {
                operation: "write goal position",
                source: e,
            }
        })?;
        if self.latch.load(Ordering::SeqCst) {
            return Err(DxlError::EStopped {
                operation: "activate",
            });
        }
        let mut failures = Vec::new();
        for i in 0..self.joints.len() {
            if let Err(e) = self.write_checked(&mut bus, i, reg::TORQUE_ENABLE, &[1], "torque on") {
                failures.push(e);
            }
        }
        if !failures.is_empty() {
            let _ = port::sync_write_u8_all(&mut bus, reg::TORQUE_ENABLE, &self.ids, 0);
            return Err(DxlError::Servos {
                operation: "torque on",
                failures,
            });
        }
        drop(bus);
        self.torque_on.iter_mut().for_each(|t| *t = true);
        self.goals.start_up(start, initial_rad, now);
        self.state = BridgeState::Activating;
        Ok(())
    }

    /// [`Self::activate`], then cycles at the control rate until `Active` (or `timeout`).
    pub fn activate_blocking(
        &mut self,
        initial_rad: &[f64],
        timeout: Duration,
    ) -> Result<CycleReport, DxlError> {
        let t0 = Instant::now();
        self.activate(initial_rad, t0)?;
        // The suite's tick rule (ticker): cycles on a fixed grid from t0; after a stall one
        // late cycle, never a burst (the move advances per cycle, so a burst would not move
        // faster, but it would crowd the bus).
        let mut schedule = ticker::TickSchedule::new(self.period(), 0);
        loop {
            let now = Instant::now();
            schedule.fire(ticker::nanos_since(t0, now));
            let report = self.cycle(now)?;
            if report.state != BridgeState::Activating {
                return Ok(report);
            }
            if now.duration_since(t0) > timeout {
                return Err(DxlError::WrongState {
                    operation: "finish the start-up move in time",
                    state: self.state,
                });
            }
            ticker::sleep_until_ns(t0, schedule.next_ns());
        }
    }

    /// A position command (e.g. one `joint_trajectory` point): joint names and angles
    /// (rad). Joints not named keep their target. Values are clamped to the limits
    /// (reported); NaN rejects the whole command. Feeds the watchdog.
    pub fn command<S: AsRef<str>>(
        &mut self,
        now: Instant,
        names: &[S],
        positions_rad: &[f64],
    ) -> Result<CommandOutcome, DxlError> {
        if self.latch.load(Ordering::SeqCst) || self.state == BridgeState::EStopped {
            return Err(DxlError::EStopped {
                operation: "command",
            });
        }
        if self.state != BridgeState::Active {
            return Err(DxlError::WrongState {
                operation: "accept commands",
                state: self.state,
            });
        }
        if names.len() != positions_rad.len() {
            return Err(DxlError::LengthMismatch {
                names: names.len(),
                values: positions_rad.len(),
            });
        }
        let mut idx = Vec::with_capacity(names.len());
        for (n, &v) in names.iter().zip(positions_rad) {
            let n = n.as_ref();
            let i = *self.index.get(n).ok_or_else(|| DxlError::NoSuchJoint {
                joint: n.to_string(),
            })?;
            if v.is_nan() {
                return Err(DxlError::NonFinite {
                    joint: n.to_string(),
                    value: v,
                });
            }
            idx.push(i);
        }
        let clamped = self
            .goals
            .command(now, idx.into_iter().zip(positions_rad.iter().copied()));
        Ok(CommandOutcome {
            clamped: clamped
                .into_iter()
                .map(|i| self.joints[i].name.clone())
                .collect(),
        })
    }

    /// Torque off for every servo (sync write, twice), then reads Torque Enable back.
    fn torque_off_all(&mut self) -> Result<TorqueOffReport, DxlError> {
        let bus = self.bus("torque off")?;
        let mut bus = lock_bus(&bus);
        let a = port::sync_write_u8_all(&mut bus, reg::TORQUE_ENABLE, &self.ids, 0);
        let b = port::sync_write_u8_all(&mut bus, reg::TORQUE_ENABLE, &self.ids, 0);
        a.or(b).map_err(|e| DxlError::BusWrite {
            operation: "torque off",
            source: e,
        })?;
        let out = port::sync_read_accounted(
            &mut bus,
            &self.ids,
            reg::TORQUE_ENABLE,
            1,
            self.config.comm.retries,
        )
        .map_err(|e| DxlError::BusRead {
            operation: "read torque enable",
            source: e,
        })?;
        let mut report = TorqueOffReport {
            confirmed: Vec::new(),
            unconfirmed: Vec::new(),
        };
        for (i, o) in out.into_iter().enumerate() {
            match o {
                ReadOutcome::Ok { data, .. } if data[0] == 0 => {
                    self.torque_on[i] = false;
                    report.confirmed.push(self.ids[i]);
                }
                _ => report.unconfirmed.push(self.ids[i]),
            }
        }
        Ok(report)
    }

    /// Torque off, state `Inactive`.
    pub fn deactivate(&mut self) -> Result<TorqueOffReport, DxlError> {
        if self.state == BridgeState::Unconfigured {
            return Err(DxlError::WrongState {
                operation: "deactivate",
                state: self.state,
            });
        }
        let report = self.torque_off_all()?;
        if self.state != BridgeState::EStopped {
            self.state = BridgeState::Inactive;
        }
        self.goals.cancel_start_up();
        Ok(report)
    }

    /// E-stop: latch, torque off; commands and activation are refused until
    /// [`Self::reset_estop`]. Works in every state (without a port it only latches).
    pub fn estop(&mut self) -> Result<TorqueOffReport, DxlError> {
        self.latch.store(true, Ordering::SeqCst);
        self.goals.cancel_start_up();
        if self.bus.is_none() {
            self.state = BridgeState::EStopped;
            return Ok(TorqueOffReport {
                confirmed: Vec::new(),
                unconfirmed: self.ids.clone(),
            });
        }
        self.state = BridgeState::EStopped;
        self.torque_off_all()
    }

    /// Clears the e-stop latch; the bridge is `Inactive` (torque stays off: activate again).
    pub fn reset_estop(&mut self) -> Result<(), DxlError> {
        if self.state != BridgeState::EStopped && !self.latch.load(Ordering::SeqCst) {
            return Err(DxlError::WrongState {
                operation: "reset the e-stop",
                state: self.state,
            });
        }
        self.latch.store(false, Ordering::SeqCst);
        self.state = if self.bus.is_some() {
            BridgeState::Inactive
        } else {
            BridgeState::Unconfigured
        };
        Ok(())
    }

    /// Recovers faulty servos: REBOOT those with a hardware error (only a reboot clears
    /// it), re-ping and re-set-up excluded or rebooted ones; when the bridge is active, turns
    /// their torque back on with goal = present and brings them to their target at the
    /// start-up speed. The other servos keep going. Blocks while a servo boots: up to
    /// about 2 s for one that does not come back (it is then listed in `failed`).
    pub fn recover(&mut self, now: Instant) -> Result<RecoveryReport, DxlError> {
        let _ = now;
        if matches!(
            self.state,
            BridgeState::Unconfigured | BridgeState::EStopped
        ) {
            return Err(DxlError::WrongState {
                operation: "recover",
                state: self.state,
            });
        }
        let bus = self.bus("recover")?;
        let mut bus = lock_bus(&bus);
        self.read_status(&mut bus, false)?;
        let active = matches!(self.state, BridgeState::Active | BridgeState::Activating);
        let faulty: Vec<usize> = (0..self.joints.len())
            .filter(|&i| {
                !self.hw_error[i].is_empty() || self.excluded[i] || (active && !self.torque_on[i])
            })
            .collect();
        let mut report = RecoveryReport {
            recovered: Vec::new(),
            failed: Vec::new(),
        };
        for i in faulty {
            let id = self.joints[i].id;
            let name = self.joints[i].name.clone();
            let result = (|| -> Result<f64, DxlError> {
                if !self.hw_error[i].is_empty() {
                    bus.reboot(id).map_err(|e| {
                        self.servo_err(i, "reboot", CommError::from(&e).to_string())
                    })?;
                }
                // Wait for the servo to come back (a real one boots in well under 1 s).
                let mut back = false;
                for _ in 0..20 {
                    if bus.ping(id).is_ok() {
                        back = true;
                        break;
                    }
                    std::thread::sleep(Duration::from_millis(50));
                }
                if !back {
                    return Err(self.servo_err(i, "ping after reboot", "no answer".into()));
                }
                self.setup_servo(&mut bus, i, ConfigureTorque::Off)?;
                let data = self.read_checked(
                    &mut bus,
                    i,
                    reg::TORQUE_ENABLE,
                    crate::budget::STATUS_READ_LEN,
                    "read status",
                )?;
                if data[6] != 0 {
                    return Err(self.servo_err(
                        i,
                        "recover",
                        format!("hardware error {} persists", HardwareError(data[6])),
                    ));
                }
                let data = self.read_checked(
                    &mut bus,
                    i,
                    reg::PRESENT_POSITION,
                    4,
                    "read present position",
                )?;
                let ticks = i32::from_le_bytes([data[0], data[1], data[2], data[3]]);
                Ok(self.joints[i].calibration.ticks_to_rad(ticks))
            })();
            match result {
                Ok(present) => {
                    self.hw_error[i] = HardwareError::default();
                    self.excluded[i] = false;
                    self.missed[i] = 0;
                    self.reading[i].position_rad = Some(present);
                    let c = self.joints[i].calibration;
                    let start = c.clamp_rad(present, present);
                    if active && !self.latch.load(Ordering::SeqCst) {
                        let goal = c.goal_ticks(start, start) as u32;
                        let on = self
                            .write_checked(
                                &mut bus,
                                i,
                                reg::GOAL_POSITION,
                                &goal.to_le_bytes(),
                                "write goal position",
                            )
                            .and_then(|_| {
                                self.write_checked(
                                    &mut bus,
                                    i,
                                    reg::TORQUE_ENABLE,
                                    &[1],
                                    "torque on",
                                )
                            });
                        if let Err(e) = on {
                            report.failed.push((name, e.to_string()));
                            continue;
                        }
                        self.torque_on[i] = true;
                        self.goals.rejoin(i, start);
                    } else {
                        self.goals.set_goal(i, start);
                    }
                    report.recovered.push(name);
                }
                Err(e) => report.failed.push((name, e.to_string())),
            }
        }
        Ok(report)
    }

    /// Torque off and close the port (state `Unconfigured`). Safe to call in any state.
    pub fn shutdown(&mut self) -> Result<TorqueOffReport, DxlError> {
        let report = if self.bus.is_some() {
            self.torque_off_all()
        } else {
            Ok(TorqueOffReport {
                confirmed: Vec::new(),
                unconfirmed: Vec::new(),
            })
        };
        self.bus = None;
        self.goals.cancel_start_up();
        if self.state != BridgeState::EStopped {
            self.state = BridgeState::Unconfigured;
        }
        report
    }

    /// One control cycle at time `now`: start-up move / watchdog / rate limiting, one
    /// SYNC_WRITE of goal positions (when torque is meant to be on), one SYNC_READ of the
    /// configured registers (replies matched by ID, each waited for at most
    /// `comm.reply_timeout_us` beyond its wire time; retries only for corrupt replies), a
    /// bounded probe ping of one excluded servo every `comm.probe_period_cycles`, and the
    /// periodic status read. A silent servo costs at most one reply timeout per cycle until
    /// it is excluded (`comm.exclude_after_missed_cycles`), then nothing but the probe.
    /// Per-servo problems are reported in the result, not as `Err`; `Err` means the port
    /// itself failed or the bridge is not configured.
    pub fn cycle(&mut self, now: Instant) -> Result<CycleReport, DxlError> {
        // Wall time, for the room left in this period (`now` may be synthetic in tests).
        let started = Instant::now();
        if self.state == BridgeState::Unconfigured {
            return Err(DxlError::WrongState {
                operation: "cycle",
                state: self.state,
            });
        }
        self.take_latched_estop();
        self.cycle += 1;

        // 1. What the goals should be (pure: `goals.rs`).
        let measured: Vec<Option<f64>> = self.reading.iter().map(|r| r.position_rad).collect();
        let step = self.goals.step(self.state, now, &measured);
        if step.started_up {
            self.state = BridgeState::Active;
        }

        let bus = self.bus("cycle")?;
        let mut bus = lock_bus(&bus);
        // 2. One sync write of goal positions (or torque off for the watchdog).
        if step.torque_off {
            self.watchdog_torque_off(&mut bus)?;
        } else {
            self.write_goals(&mut bus)?;
        }
        // 3. One sync read of the configured block, every ID accounted for.
        let read = self.read_block(&mut bus)?;
        // 4. Hardware error status: periodically, and at once on an alert bit.
        let status_read = self.read_status_if_due(&mut bus, read.alert)?;
        // 5. Now and then a probe ping of one excluded servo.
        self.probe_excluded(&mut bus, &read, started);
        drop(bus);

        Ok(self.report(read.comm, status_read))
    }

    /// Torque was turned off through a [`TorqueOffHandle`]: the bridge is e-stopped.
    fn take_latched_estop(&mut self) {
        if self.latch.load(Ordering::SeqCst) && self.state != BridgeState::EStopped {
            self.state = BridgeState::EStopped;
            self.goals.cancel_start_up();
            self.torque_on.iter_mut().for_each(|t| *t = false);
        }
    }

    /// Phase 2 when the watchdog asks: torque off on every servo (sync write, twice),
    /// state `Inactive`.
    fn watchdog_torque_off(&mut self, bus: &mut DxlBus) -> Result<(), DxlError> {
        let a = port::sync_write_u8_all(bus, reg::TORQUE_ENABLE, &self.ids, 0);
        let b = port::sync_write_u8_all(bus, reg::TORQUE_ENABLE, &self.ids, 0);
        a.or(b).map_err(|e| DxlError::BusWrite {
            operation: "watchdog torque off",
            source: e,
        })?;
        log::warn!(
            "watchdog: no command for {} ms, torque off",
            self.config.watchdog.torque_off_after_ms
        );
        self.goals.torque_turned_off();
        self.state = BridgeState::Inactive;
        self.torque_on.iter_mut().for_each(|t| *t = false);
        self.status_due = true;
        Ok(())
    }

    /// Phase 2: one sync write of every goal (ticks, within the limits) while torque is
    /// meant to be on (`Activating`, `Active`, no e-stop latched); nothing otherwise.
    fn write_goals(&mut self, bus: &mut DxlBus) -> Result<(), DxlError> {
        if !matches!(self.state, BridgeState::Activating | BridgeState::Active)
            || self.latch.load(Ordering::SeqCst)
        {
            return Ok(());
        }
        let goals: Vec<(u8, u32)> = self
            .joints
            .iter()
            .zip(self.goals.goal_rad())
            .map(|(j, &g)| (j.id, j.calibration.goal_ticks(g, g) as u32))
            .collect();
        port::sync_write_u32(bus, reg::GOAL_POSITION, &goals).map_err(|e| DxlError::BusWrite {
            operation: "write goal position",
            source: e,
        })
    }

    /// Phase 3: one sync read of the configured block of every servo not excluded, and
    /// each servo's reading or miss accounted. When no servo answered at all (a bus or
    /// timing fault, not 18 silent servos) the read is retried at once the first time (a
    /// hiccup of the adapter or of this process), and no servo's miss count advances
    /// while it lasts.
    fn read_block(&mut self, bus: &mut DxlBus) -> Result<BlockRead, DxlError> {
        let (idx, ids): (Vec<usize>, Vec<u8>) = (0..self.joints.len())
            .filter(|&i| !self.excluded[i])
            .map(|i| (i, self.joints[i].id))
            .unzip();
        let mut out = self.sync_read_block(bus, &ids)?;
        if no_servo_answered(&ids, &out) && self.bus_missed == 0 {
            out = self.sync_read_block(bus, &ids)?;
        }
        let bus_silent = no_servo_answered(&ids, &out);
        self.count_bus_silence(bus_silent);
        let (comm, alert) = self.account_reads(&idx, out, bus_silent);
        Ok(BlockRead {
            comm,
            alert,
            bus_silent,
        })
    }

    /// The sync read of the configured block of `ids`, each reply waited for at most
    /// `comm.reply_timeout_us` beyond its wire time.
    fn sync_read_block(&self, bus: &mut DxlBus, ids: &[u8]) -> Result<Vec<ReadOutcome>, DxlError> {
        let (address, len) = self.config.read.block();
        let retries = self.config.comm.retries;
        port::sync_read_bounded(
            bus,
            ids,
            address,
            len,
            retries,
            retries,
            &self.reply_timing(),
        )
        .map_err(|e| DxlError::BusRead {
            operation: "read present position",
            source: e,
        })
    }

    /// Counts (and logs) consecutive cycles in which no servo answered.
    fn count_bus_silence(&mut self, bus_silent: bool) {
        if bus_silent {
            self.bus_missed += 1;
            if self.bus_missed == 1 || self.bus_missed.is_power_of_two() {
                log::error!(
                    "no servo answers ({} cycles): bus, adapter or servo power",
                    self.bus_missed
                );
            }
        } else if self.bus_missed > 0 {
            log::info!("the bus answers again after {} cycles", self.bus_missed);
            self.bus_missed = 0;
        }
    }

    /// Each polled servo's reading (`out[k]` is servo `idx[k]`'s), its miss count and its
    /// exclusion after `comm.exclude_after_missed_cycles` misses (not while the whole bus
    /// is silent); the excluded ones have no reading. Returns every servo's comm status
    /// and whether a reply carried the alert bit.
    fn account_reads(
        &mut self,
        idx: &[usize],
        out: Vec<ReadOutcome>,
        bus_silent: bool,
    ) -> (Vec<CommStatus>, bool) {
        let mut comm: Vec<CommStatus> = (0..self.joints.len())
            .map(|i| CommStatus::Excluded {
                missed_cycles: self.missed[i],
            })
            .collect();
        let mut alert = false;
        for (&i, o) in idx.iter().zip(out) {
            match o {
                ReadOutcome::Ok {
                    data,
                    alert: a,
                    attempts,
                } => {
                    alert |= a;
                    self.missed[i] = 0;
                    self.reading[i] = self.decode_reading(i, &data);
                    comm[i] = CommStatus::Ok { attempts };
                }
                ReadOutcome::Missing { error, attempts } => {
                    self.reading[i] = Reading::default();
                    if !bus_silent {
                        log::warn!(
                            "servo {} ({}): no reading ({error})",
                            self.joints[i].id,
                            self.joints[i].name
                        );
                    }
                    comm[i] = CommStatus::Missing { error, attempts };
                    if !bus_silent {
                        self.count_miss(i);
                    }
                }
            }
        }
        for (i, c) in comm.iter().enumerate() {
            if self.excluded[i] && !matches!(c, CommStatus::Missing { .. }) {
                self.reading[i] = Reading::default();
            }
        }
        (comm, alert)
    }

    /// Servo `i`'s configured block (`config.read`: [current,] [velocity,] position,
    /// little-endian) in joint units.
    fn decode_reading(&self, i: usize, data: &[u8]) -> Reading {
        let c = self.joints[i].calibration;
        let (_, len) = self.config.read.block();
        let le32 = |o: usize| i32::from_le_bytes([data[o], data[o + 1], data[o + 2], data[o + 3]]);
        let pos_off = usize::from(len) - 4;
        let mut r = Reading {
            position_rad: Some(c.ticks_to_rad(le32(pos_off))),
            ..Reading::default()
        };
        if self.config.read.velocity || self.config.read.current {
            r.velocity_rad_s = Some(c.velocity_rad_s(le32(pos_off - 4)));
        }
        if self.config.read.current {
            r.current_a = Some(c.current_a(i16::from_le_bytes([data[0], data[1]])));
        }
        r
    }

    /// One more missed cycle of servo `i`; excluded after `comm.exclude_after_missed_cycles`.
    fn count_miss(&mut self, i: usize) {
        self.missed[i] += 1;
        if self.missed[i] >= self.config.comm.exclude_after_missed_cycles.max(1) {
            self.excluded[i] = true;
            log::error!(
                "servo {} ({}): excluded after {} missed cycles",
                self.joints[i].id,
                self.joints[i].name,
                self.missed[i]
            );
        }
    }

    /// Phase 4: Torque Enable .. Hardware Error Status, every `hardware_error_period_cycles`,
    /// at once on an alert bit, and after a torque change. Returns whether it was read.
    fn read_status_if_due(&mut self, bus: &mut DxlBus, alert: bool) -> Result<bool, DxlError> {
        let hw_period = u64::from(self.config.hardware_error_period_cycles);
        let due =
            alert || self.status_due || (hw_period > 0 && self.cycle.is_multiple_of(hw_period));
        if due {
            self.status_due = false;
            self.read_status(bus, true)?;
        }
        Ok(due)
    }

    /// Phase 5: one bounded ping of one excluded servo (in turn) every
    /// `comm.probe_period_cycles`, in the part of the period the cycle left free (so that
    /// it delays no cycle), or, when no cycle left room for a fifth of a probe period,
    /// anyway (at most one reply timeout then). None while the whole bus is silent. A servo
    /// that answers is polled again from the next cycle.
    fn probe_excluded(&mut self, bus: &mut DxlBus, read: &BlockRead, started: Instant) {
        let probe = u64::from(self.config.comm.probe_period_cycles.max(1));
        if self.cycle.is_multiple_of(probe) && self.probe_due_since.is_none() {
            self.probe_due_since = Some(self.cycle);
        }
        let Some(since) = self.probe_due_since else {
            return;
        };
        if read.bus_silent {
            return;
        }
        let candidates: Vec<usize> = (0..self.joints.len())
            .filter(|&i| self.excluded[i] && !matches!(read.comm[i], CommStatus::Missing { .. }))
            .collect();
        let timing = self.reply_timing();
        let fits = started.elapsed() + timing.ping_wait() <= self.period();
        if candidates.is_empty() {
            self.probe_due_since = None;
        } else if fits || self.cycle - since >= probe.div_ceil(5) {
            self.probe_due_since = None;
            let i = candidates[self.probe_turn % candidates.len()];
            self.probe_turn = self.probe_turn.wrapping_add(1);
            if port::ping_bounded(bus, self.joints[i].id, &timing).is_ok() {
                log::info!(
                    "servo {} ({}) answers again",
                    self.joints[i].id,
                    self.joints[i].name
                );
                self.excluded[i] = false;
                self.missed[i] = 0;
                self.status_due = true;
            }
        }
    }

    fn report(&self, comm: Vec<CommStatus>, status_read: bool) -> CycleReport {
        let active = matches!(self.state, BridgeState::Active | BridgeState::Activating);
        let mut legs: Vec<LegFault> = Vec::new();
        let mut joints = Vec::with_capacity(self.joints.len());
        for (i, (j, comm)) in self.joints.iter().zip(comm).enumerate() {
            let mut reasons = Vec::new();
            if !self.hw_error[i].is_empty() {
                reasons.push(LegFaultReason::HardwareError {
                    joint: j.name.clone(),
                    error: self.hw_error[i],
                });
            }
            if self.excluded[i] {
                reasons.push(LegFaultReason::Lost {
                    joint: j.name.clone(),
                });
            } else if active && !self.torque_on[i] && self.hw_error[i].is_empty() {
                reasons.push(LegFaultReason::TorqueLost {
                    joint: j.name.clone(),
                });
            }
            if !reasons.is_empty() {
                match legs.iter_mut().find(|l| l.leg == j.leg) {
                    Some(l) => l.reasons.extend(reasons),
                    None => legs.push(LegFault {
                        leg: j.leg.clone(),
                        reasons,
                    }),
                }
            }
            let r = self.reading[i];
            joints.push(JointStatus {
                name: j.name.clone(),
                id: j.id,
                leg: j.leg.clone(),
                position_rad: r.position_rad,
                velocity_rad_s: r.velocity_rad_s,
                current_a: r.current_a,
                goal_rad: self.goals.goal_rad()[i],
                comm,
                hardware_error: self.hw_error[i],
                torque_enabled: self.torque_on[i],
            });
        }
        CycleReport {
            cycle: self.cycle,
            state: self.state,
            watchdog: self.goals.watchdog(),
            joints,
            faulty_legs: legs,
            status_read,
            bus_missed_cycles: self.bus_missed,
        }
    }
}

impl Drop for Bridge {
    /// Best effort: a bridge that goes away leaves no servo under torque.
    fn drop(&mut self) {
        if let Some(bus) = &self.bus {
            let mut bus = lock_bus(bus);
            let _ = port::sync_write_u8_all(&mut bus, reg::TORQUE_ENABLE, &self.ids, 0);
        }
    }
}
