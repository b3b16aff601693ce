//! What the bridge reports: its state, each cycle's readings and faults, and the results of
//! configure, torque-off, recovery and commands.

use super::*;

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

/// Result of a torque-off.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TorqueOffReport {
    /// IDs whose Torque Enable read back 0 or that acknowledged a torque-off write.
    pub confirmed: Vec<u8>,
    /// IDs that neither read back 0 nor acknowledged a torque-off write.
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
