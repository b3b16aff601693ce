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
//!
//! One file per job: this one holds the bridge's state, its bus access and the reads that
//! several transitions share, and [`Bridge::command`]; `configure.rs` the EEPROM set-up,
//! `lifecycle.rs` activate / deactivate / e-stop / recovery / shutdown, `cycle.rs` the
//! control cycle's phases, `report.rs` the types the bridge reports.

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

mod configure;
mod cycle;
mod lifecycle;
mod report;

pub use report::*;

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

/// The one torque-off of the crate: Torque Enable = 0 for every servo of `ids`, confirmed.
/// A SYNC_WRITE (sent twice) has no reply, so nothing says it was executed (a process
/// exiting right after it cannot know): every servo's Torque Enable is then read back, and a servo not
/// read back 0 gets an acknowledged WRITE (up to `retries` + 1 tries). `Err` only when the
/// port itself fails; a servo that neither reads back 0 nor acknowledges is `unconfirmed`.
pub(crate) fn torque_off_confirmed(
    bus: &mut DxlBus,
    ids: &[u8],
    retries: u32,
) -> Result<TorqueOffReport, DxlError> {
    let a = port::sync_write_u8_all(bus, reg::TORQUE_ENABLE, ids, 0);
    let b = port::sync_write_u8_all(bus, reg::TORQUE_ENABLE, ids, 0);
    a.or(b).map_err(|e| DxlError::BusWrite {
        operation: "torque off",
        source: e,
    })?;
    let read_back =
        port::sync_read_accounted(bus, ids, reg::TORQUE_ENABLE, 1, retries).map_err(|e| {
            DxlError::BusRead {
                operation: "read torque enable",
                source: e,
            }
        })?;
    let mut report = TorqueOffReport {
        confirmed: Vec::new(),
        unconfirmed: Vec::new(),
    };
    for (&id, outcome) in ids.iter().zip(read_back) {
        let off = matches!(&outcome, ReadOutcome::Ok { data, .. } if data[0] == 0)
            || (0..=retries).any(|_| bus.write_u8(id, reg::TORQUE_ENABLE, 0).is_ok());
        if off {
            report.confirmed.push(id);
        } else {
            report.unconfirmed.push(id);
        }
    }
    Ok(report)
}

/// A register's bytes (1..=4, little-endian) as a number.
fn le_u32(bytes: &[u8]) -> u32 {
    bytes
        .iter()
        .take(4)
        .rev()
        .fold(0, |acc, &b| (acc << 8) | u32::from(b))
}

/// Turns all torque off from another thread (a SIGINT/SIGTERM handler, a watchdog of the
/// node) and latches the e-stop, so that the bridge refuses to turn torque on again until
/// [`Bridge::reset_estop`]. Cheap to clone.
#[derive(Debug, Clone)]
pub struct TorqueOffHandle {
    bus: Arc<Mutex<DxlBus>>,
    ids: Vec<u8>,
    retries: u32,
    latch: Arc<AtomicBool>,
}

fn lock_bus(bus: &Mutex<DxlBus>) -> MutexGuard<'_, DxlBus> {
    // A panic elsewhere must not stop us from turning torque off.
    bus.lock().unwrap_or_else(|e| e.into_inner())
}

impl TorqueOffHandle {
    /// Latches the e-stop and turns torque off on every servo, confirmed
    /// ([`torque_off_confirmed`]). Waits for a transaction in progress (at most a few tens
    /// of ms).
    pub fn torque_off(&self) -> Result<TorqueOffReport, DxlError> {
        self.latch.store(true, Ordering::SeqCst);
        let mut bus = lock_bus(&self.bus);
        torque_off_confirmed(&mut bus, &self.ids, self.retries)
    }

    /// Whether the e-stop latch is set.
    pub fn is_latched(&self) -> bool {
        self.latch.load(Ordering::SeqCst)
    }
}

/// Present readings of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Reading {
    position_rad: Option<f64>,
    velocity_rad_s: Option<f64>,
    current_a: Option<f64>,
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
            retries: self.config.comm.retries,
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
}

impl Drop for Bridge {
    /// Best effort: a bridge that goes away leaves no servo under torque.
    fn drop(&mut self) {
        if let Some(bus) = &self.bus {
            let mut bus = lock_bus(bus);
            let _ = torque_off_confirmed(&mut bus, &self.ids, self.config.comm.retries);
        }
    }
}
