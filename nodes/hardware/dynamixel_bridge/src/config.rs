//! The bridge's configuration (`robots/<robot>/hardware.yaml`), validated before the port
//! is opened.
//!
//! Units: angles in rad in the URDF's joint convention (what `joint_states` carries),
//! speeds in rad/s, times in ms (watchdog) or us (return delay). `zero_offset_ticks` is in
//! servo ticks (4096 per revolution): the servo's reading with the joint at 0 rad, minus
//! 2048. `direction: -1` for a servo that turns against the joint's axis.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::budget::{BudgetInput, BusBudget};
use crate::convert::{Direction, JointCalibration};
use crate::error::DxlError;
use crate::model::ServoModel;

/// Baud rates an X-series servo can be set to.
pub const SUPPORTED_BAUD_RATES: [u32; 8] = [
    9_600, 57_600, 115_200, 1_000_000, 2_000_000, 3_000_000, 4_000_000, 4_500_000,
];

/// Which registers are read every cycle (position always).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReadConfig {
    /// Also read Present Velocity (128).
    #[serde(default)]
    pub velocity: bool,
    /// Also read Present Current (126).
    #[serde(default)]
    pub current: bool,
}

impl ReadConfig {
    /// Start address and length of the one contiguous block read by SYNC_READ:
    /// position only = 132..=135; with velocity = 128..=135; with current = 126..=135.
    pub fn block(&self) -> (u16, u16) {
        use crate::model::reg;
        if self.current {
            (reg::PRESENT_CURRENT, 10)
        } else if self.velocity {
            (reg::PRESENT_VELOCITY, 8)
        } else {
            (reg::PRESENT_POSITION, 4)
        }
    }
}

/// Communication error handling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommConfig {
    /// In the control cycle: individual READ retries for a servo whose sync-read reply was
    /// unusable (CRC, status error), and follow-up SYNC_READs of the servos left unanswered
    /// after a reply timeout (see `port::sync_read_bounded`); a servo that did not answer is
    /// not asked again in the same cycle. Start-up and recovery also retry this many times.
    #[serde(default = "default_retries")]
    pub retries: u32,
    /// In the control cycle, each reply (sync read, retry, probe ping) is waited for at most
    /// its wire time + return delay + USB latency + this (us). A servo that does not answer
    /// costs at most that once per cycle. 0..=100000.
    #[serde(default = "default_reply_timeout_us")]
    pub reply_timeout_us: u32,
    /// After this many consecutive cycles without a reading, a servo is left out of the
    /// sync read (reported `Excluded` each cycle).
    #[serde(default = "default_exclude_after")]
    pub exclude_after_missed_cycles: u32,
    /// Every this many cycles one excluded servo (in turn) gets one bounded ping, and is
    /// taken back when it answers.
    #[serde(default = "default_probe_period")]
    pub probe_period_cycles: u32,
}

fn default_retries() -> u32 {
    1
}
fn default_reply_timeout_us() -> u32 {
    3000
}
fn default_exclude_after() -> u32 {
    5
}
fn default_probe_period() -> u32 {
    50
}

impl Default for CommConfig {
    fn default() -> Self {
        Self {
            retries: default_retries(),
            reply_timeout_us: default_reply_timeout_us(),
            exclude_after_missed_cycles: default_exclude_after(),
            probe_period_cycles: default_probe_period(),
        }
    }
}

/// Command watchdog.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WatchdogConfig {
    /// No command for this long: hold the present position.
    pub hold_after_ms: u64,
    /// No command for this long: torque off (re-activation needed).
    pub torque_off_after_ms: u64,
}

impl Default for WatchdogConfig {
    fn default() -> Self {
        Self {
            hold_after_ms: 200,
            torque_off_after_ms: 2000,
        }
    }
}

/// How servo IDs follow from joint names when a joint gives no `id`: `legs[leg] x 10 +
/// joints[role]`, leg and role taken from the name `<leg>_<role>` (MORF: `l1_tc` -> 11,
/// `r3_ft` -> 63). The leg numbers are a setting (default L1..L3 -> 1..3, R1..R3 -> 4..6).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdScheme {
    pub legs: BTreeMap<String, u8>,
    pub joints: BTreeMap<String, u8>,
}

impl Default for IdScheme {
    fn default() -> Self {
        let legs = [
            ("L1", 1),
            ("L2", 2),
            ("L3", 3),
            ("R1", 4),
            ("R2", 5),
            ("R3", 6),
        ];
        let joints = [("tc", 1), ("cf", 2), ("ft", 3)];
        Self {
            legs: legs.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
            joints: joints.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        }
    }
}

/// One joint and its servo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointConfig {
    /// Joint name as in the URDF, e.g. `l1_tc`.
    pub name: String,
    /// Servo ID; default from [`IdScheme`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<u8>,
    /// Leg the joint belongs to (for fault reports); default: the name before the last
    /// `_`, upper case (`l1_tc` -> `L1`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg: Option<String>,
    /// `1` or `-1`.
    pub direction: Direction,
    /// Calibration (ticks): servo reading at the joint's zero minus 2048.
    #[serde(default)]
    pub zero_offset_ticks: i32,
    /// Joint limits (rad). Loaded for a robot, they default to the robot's joint range
    /// (its URDF `<limit>`s, the one home of a joint's range) and may only tighten it;
    /// give them only for a bus without a robot (e.g. `dxl_bridge_check`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_rad: Option<f64>,
}

/// A joint of the robot the servos drive, with its range (rad), as the robot folder
/// declares it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotJoint<'a> {
    pub name: &'a str,
    pub lower_rad: f64,
    pub upper_rad: f64,
}

impl RobotJoint<'_> {
    /// Every joint of a robot folder, with the range its URDF (tightened by robot.yaml)
    /// declares.
    pub fn of(model: &robot_model::RobotModel) -> Vec<RobotJoint<'_>> {
        model
            .spec
            .joints()
            .map(|j| RobotJoint {
                name: &j.name,
                lower_rad: j.lower_rad,
                upper_rad: j.upper_rad,
            })
            .collect()
    }
}

fn default_model() -> ServoModel {
    ServoModel::Xm430W350
}
fn default_usb_latency_ms() -> f64 {
    1.0
}
fn default_headroom() -> f64 {
    0.8
}
fn default_hw_period() -> u32 {
    10
}
fn default_startup_speed() -> f64 {
    0.3
}
fn default_max_speed() -> f64 {
    1.8
}
fn default_true() -> bool {
    true
}

/// The whole hardware configuration of one robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardwareConfig {
    /// Serial port, e.g. `/dev/ttyUSB0` (or a pty from the emulator).
    pub port: PathBuf,
    /// Must match the servos' Baud Rate register (the bridge does not change it).
    pub baud_rate: u32,
    /// Default `XM430-W350`; checked against the model number on ping.
    #[serde(default = "default_model")]
    pub servo_model: ServoModel,
    /// Cycles per second (one sync write + one sync read each).
    pub control_rate_hz: f64,
    /// Written to every servo's Return Delay Time (0..=508 us, even). Default 0.
    #[serde(default)]
    pub return_delay_us: u32,
    /// USB adapter latency used by the bus budget (set the FTDI latency timer to 1 ms).
    #[serde(default = "default_usb_latency_ms")]
    pub usb_latency_ms: f64,
    /// Fraction of each period the bus may be busy (the rest is margin). Default 0.8.
    #[serde(default = "default_headroom")]
    pub bus_headroom: f64,
    #[serde(default)]
    pub read: ReadConfig,
    /// Hardware Error Status (70) is read every this many cycles (and at once when a
    /// status packet carries the alert bit). Default 10.
    #[serde(default = "default_hw_period")]
    pub hardware_error_period_cycles: u32,
    #[serde(default)]
    pub comm: CommConfig,
    #[serde(default)]
    pub watchdog: WatchdogConfig,
    /// Speed of the start-up move from the present pose to the initial pose. Default 0.3.
    #[serde(default = "default_startup_speed")]
    pub startup_speed_rad_s: f64,
    /// Rate limit of goal positions (the simulation's joint speed cap). Default 1.8.
    #[serde(default = "default_max_speed")]
    pub max_speed_rad_s: f64,
    /// Also write the limits to the servos' Min/Max Position Limit (EEPROM), a second
    /// guard in the servo itself. Default true.
    #[serde(default = "default_true")]
    pub write_position_limits: bool,
    #[serde(default)]
    pub id_scheme: IdScheme,
    /// The servo calibration, a file written by `dxl_bridge_check calibrate` (relative to
    /// this file's folder): its `direction` and `zero_offset_ticks` of every joint replace
    /// the ones in `joints`. A missing or malformed file is an error naming it and the field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<PathBuf>,
    /// The reference pose of the guided calibration (rad), per joint role (the joint name
    /// after its last `_`, e.g. `tc`): the pose the user puts the legs in by hand.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub reference_pose_rad: BTreeMap<String, f64>,
    pub joints: Vec<JointConfig>,
}

/// A validated joint: its servo ID, leg and calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMap {
    pub name: String,
    pub id: u8,
    pub leg: String,
    pub calibration: JointCalibration,
}

impl HardwareConfig {
    /// Reads and validates `path`. `robot` are the robot's joints with their ranges (from
    /// its robot folder): every configured joint must be one of them, each of them must
    /// have a servo, and a joint's limits are the robot's range unless the file tightens
    /// it. `None` (a bus without a robot) skips that and needs the limits in the file.
    /// With `calibration` set, the calibration file is read and applied first.
    pub fn load(path: &Path, robot: Option<&[RobotJoint<'_>]>) -> Result<Self, DxlError> {
        let text = std::fs::read_to_string(path).map_err(|source| DxlError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_yaml_str(&text, path, robot)
    }

    /// [`Self::load`] without applying the calibration file (the directions and offsets of
    /// `joints`): what the guided calibration starts from.
    pub fn load_uncalibrated(
        path: &Path,
        robot: Option<&[RobotJoint<'_>]>,
    ) -> Result<Self, DxlError> {
        let text = std::fs::read_to_string(path).map_err(|source| DxlError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path, robot, false)
    }

    /// Parses and validates YAML text; `path` names the file in error messages, and a
    /// relative `calibration` is taken from its folder.
    pub fn from_yaml_str(
        text: &str,
        path: &Path,
        robot: Option<&[RobotJoint<'_>]>,
    ) -> Result<Self, DxlError> {
        Self::parse(text, path, robot, true)
    }

    fn parse(
        text: &str,
        path: &Path,
        robot: Option<&[RobotJoint<'_>]>,
        calibrated: bool,
    ) -> Result<Self, DxlError> {
        let mut config: Self = serde_yaml::from_str(text).map_err(|source| DxlError::Parse {
            path: path.to_path_buf(),
            line: source.location().map(|l| l.line()),
            source,
        })?;
        if calibrated && let Some(file) = config.calibration.clone() {
            let file = match path.parent() {
                Some(dir) if file.is_relative() => dir.join(file),
                _ => file,
            };
            let cal = crate::calibration::CalibrationFile::load(path, &file)?;
            cal.apply(&mut config, path, &file)?;
        }
        if let Some(robot) = robot {
            config.take_robot_ranges(path, robot)?;
        }
        let names: Option<Vec<&str>> = robot.map(|r| r.iter().map(|j| j.name).collect());
        config.validate(path, names.as_deref())?;
        Ok(config)
    }

    /// Fills each joint's missing limits from the robot's range and refuses limits that
    /// would widen it.
    fn take_robot_ranges(&mut self, path: &Path, robot: &[RobotJoint<'_>]) -> Result<(), DxlError> {
        for (i, j) in self.joints.iter_mut().enumerate() {
            let Some(r) = robot.iter().find(|r| r.name == j.name) else {
                continue; // validate() names the unknown joint
            };
            for (field, given, robot_limit, widens) in [
                ("min_rad", &mut j.min_rad, r.lower_rad, true),
                ("max_rad", &mut j.max_rad, r.upper_rad, false),
            ] {
                match *given {
                    None => *given = Some(robot_limit),
                    Some(v) if (widens && v < robot_limit) || (!widens && v > robot_limit) => {
                        return Err(DxlError::InvalidConfig {
                            path: path.to_path_buf(),
                            field: format!("joints[{i}] ({}).{field}", j.name),
                            reason: format!(
                                "{v} rad widens the robot's range [{}, {}] rad (its URDF limits); \
                                 leave it out to use the robot's range",
                                r.lower_rad, r.upper_rad
                            ),
                        });
                    }
                    Some(_) => {}
                }
            }
        }
        Ok(())
    }

    /// The control period: `1 / control_rate_hz`.
    pub fn period(&self) -> std::time::Duration {
        std::time::Duration::from_secs_f64(1.0 / self.control_rate_hz)
    }

    /// Profile Velocity (register 112, in the model's velocity units) written to every servo:
    /// the largest value at or below `max_speed_rad_s`, so that the servo's own limit is
    /// never looser than the bridge's rate limit (1.8 rad/s on an XM430: 75 units, 1.799
    /// rad/s). At least 1 (0 would mean no limit), which [`Self::validate`] guarantees is
    /// within `max_speed_rad_s`.
    pub fn profile_velocity_units(&self) -> u32 {
        let unit = self.servo_model.velocity_unit_rad_s();
        ((self.max_speed_rad_s / unit).floor() as u32).max(1)
    }

    /// The bus budget for this configuration.
    pub fn bus_budget(&self) -> BusBudget {
        let (_, read_len) = self.read.block();
        BusBudget::compute(BudgetInput {
            servos: self.joints.len(),
            baud_rate: self.baud_rate,
            return_delay_us: self.return_delay_us,
            usb_latency_ms: self.usb_latency_ms,
            read_len: usize::from(read_len),
            write_len: 4,
            hardware_error_period_cycles: self.hardware_error_period_cycles,
        })
    }

    /// The leg a joint belongs to.
    fn leg_of(joint: &JointConfig) -> String {
        joint
            .leg
            .clone()
            .unwrap_or_else(|| match joint.name.rsplit_once('_') {
                Some((leg, _)) => leg.to_uppercase(),
                None => joint.name.to_uppercase(),
            })
    }

    pub(crate) fn id_of(&self, joint: &JointConfig) -> Result<u8, String> {
        if let Some(id) = joint.id {
            return Ok(id);
        }
        let leg = Self::leg_of(joint);
        let role = joint.name.rsplit_once('_').map(|(_, r)| r).unwrap_or("");
        let l = self
            .id_scheme
            .legs
            .get(&leg)
            .ok_or_else(|| format!("no id given and id_scheme.legs has no leg {leg}"))?;
        let j = self
            .id_scheme
            .joints
            .get(role)
            .ok_or_else(|| format!("no id given and id_scheme.joints has no joint {role:?}"))?;
        u16::from(*l)
            .checked_mul(10)
            .and_then(|v| v.checked_add(u16::from(*j)))
            .and_then(|v| u8::try_from(v).ok())
            .ok_or_else(|| format!("id scheme gives {l} x 10 + {j}, not a servo id"))
    }

    /// The validated joints, in configuration order.
    pub fn joint_maps(&self) -> Vec<JointMap> {
        self.joints
            .iter()
            .map(|j| JointMap {
                name: j.name.clone(),
                id: self.id_of(j).unwrap_or(0),
                leg: Self::leg_of(j),
                calibration: JointCalibration {
                    model: self.servo_model,
                    direction: j.direction,
                    zero_offset_ticks: j.zero_offset_ticks,
                    min_rad: j.min_rad.unwrap_or(f64::NAN),
                    max_rad: j.max_rad.unwrap_or(f64::NAN),
                },
            })
            .collect()
    }

    /// Checks everything before any I/O; returns the first problem found.
    pub fn validate(&self, path: &Path, expected_joints: Option<&[&str]>) -> Result<(), DxlError> {
        let path_buf: PathBuf = path.to_path_buf();
        let bad = |field: &str, reason: String| DxlError::InvalidConfig {
            path: path_buf.clone(),
            field: field.to_string(),
            reason,
        };
        if self.port.as_os_str().is_empty() {
            return Err(bad("port", "is empty".into()));
        }
        if !SUPPORTED_BAUD_RATES.contains(&self.baud_rate) {
            return Err(bad(
                "baud_rate",
                format!(
                    "{} is not an X-series baud rate {SUPPORTED_BAUD_RATES:?}",
                    self.baud_rate
                ),
            ));
        }
        if !(self.control_rate_hz.is_finite() && self.control_rate_hz > 0.0) {
            return Err(bad(
                "control_rate_hz",
                format!("{} must be > 0", self.control_rate_hz),
            ));
        }
        if self.return_delay_us > 508 || !self.return_delay_us.is_multiple_of(2) {
            return Err(bad(
                "return_delay_us",
                format!(
                    "{} must be even and at most 508 (2 us units)",
                    self.return_delay_us
                ),
            ));
        }
        if !(self.usb_latency_ms.is_finite() && (0.0..=100.0).contains(&self.usb_latency_ms)) {
            return Err(bad(
                "usb_latency_ms",
                format!("{} must be in 0..=100", self.usb_latency_ms),
            ));
        }
        if !(self.bus_headroom > 0.0 && self.bus_headroom <= 1.0) {
            return Err(bad(
                "bus_headroom",
                format!("{} must be in (0, 1]", self.bus_headroom),
            ));
        }
        if self.comm.reply_timeout_us > 100_000 {
            return Err(bad(
                "comm.reply_timeout_us",
                format!(
                    "{} us: at most 100000 (each silent servo costs it once per cycle)",
                    self.comm.reply_timeout_us
                ),
            ));
        }
        if self.watchdog.hold_after_ms == 0 {
            return Err(bad("watchdog.hold_after_ms", "must be > 0".into()));
        }
        if self.watchdog.torque_off_after_ms <= self.watchdog.hold_after_ms {
            return Err(bad(
                "watchdog.torque_off_after_ms",
                format!(
                    "{} must be longer than hold_after_ms ({})",
                    self.watchdog.torque_off_after_ms, self.watchdog.hold_after_ms
                ),
            ));
        }
        let vmax = self.servo_model.no_load_speed_rad_s();
        for (field, v) in [
            ("startup_speed_rad_s", self.startup_speed_rad_s),
            ("max_speed_rad_s", self.max_speed_rad_s),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= vmax) {
                return Err(bad(
                    field,
                    format!(
                        "{v} must be > 0 and at most the {} no-load speed {vmax:.2} rad/s",
                        self.servo_model.name()
                    ),
                ));
            }
        }
        let unit = self.servo_model.velocity_unit_rad_s();
        if self.max_speed_rad_s < unit {
            return Err(bad(
                "max_speed_rad_s",
                format!(
                    "{} is below one Profile Velocity unit of the {} ({unit:.4} rad/s): the servo's own limit could not be set at or below it",
                    self.max_speed_rad_s,
                    self.servo_model.name()
                ),
            ));
        }
        if self.joints.is_empty() {
            return Err(bad("joints", "is empty".into()));
        }

        let mut names: HashMap<&str, usize> = HashMap::new();
        let mut ids: HashMap<u8, &str> = HashMap::new();
        let (range_lo, range_hi) = self.servo_model.position_range_ticks();
        for (i, j) in self.joints.iter().enumerate() {
            let at = |f: &str| format!("joints[{i}] ({}).{f}", j.name);
            if j.name.is_empty() {
                return Err(bad(&format!("joints[{i}].name"), "is empty".into()));
            }
            if let Some(prev) = names.insert(j.name.as_str(), i) {
                return Err(bad(
                    &at("name"),
                    format!("joint already configured at joints[{prev}]"),
                ));
            }
            if let Some(expected) = expected_joints
                && !expected.contains(&j.name.as_str())
            {
                return Err(DxlError::UnknownJoint {
                    path: path_buf.clone(),
                    field: at("name"),
                    joint: j.name.clone(),
                    reason: format!("{} is not a joint of the robot", j.name),
                });
            }
            let id = self.id_of(j).map_err(|r| bad(&at("id"), r))?;
            if id > 252 {
                return Err(bad(&at("id"), format!("{id} is not a servo id (0..=252)")));
            }
            if let Some(other) = ids.insert(id, j.name.as_str()) {
                return Err(DxlError::DuplicateId {
                    path: path_buf.clone(),
                    field: at("id"),
                    id,
                    joint: j.name.clone(),
                    other: other.to_string(),
                });
            }
            if j.zero_offset_ticks.abs() > 2047 {
                return Err(bad(
                    &at("zero_offset_ticks"),
                    format!(
                        "{} is more than half a turn (2047 ticks)",
                        j.zero_offset_ticks
                    ),
                ));
            }
            let (Some(min_rad), Some(max_rad)) = (j.min_rad, j.max_rad) else {
                return Err(bad(
                    &at("min_rad"),
                    "missing: without a robot (its URDF ranges) both min_rad and max_rad \
                     must be given"
                        .into(),
                ));
            };
            if !(min_rad.is_finite() && max_rad.is_finite() && min_rad < max_rad) {
                return Err(bad(
                    &at("min_rad"),
                    format!("limits [{min_rad}, {max_rad}] must be finite with min < max"),
                ));
            }
            let cal = JointCalibration {
                model: self.servo_model,
                direction: j.direction,
                zero_offset_ticks: j.zero_offset_ticks,
                min_rad,
                max_rad,
            };
            for (field, limit) in [("min_rad", min_rad), ("max_rad", max_rad)] {
                let ticks = cal.rad_to_ticks_f64(limit).round();
                if ticks < f64::from(range_lo) || ticks > f64::from(range_hi) {
                    return Err(DxlError::LimitOutsideServoRange {
                        path: path_buf.clone(),
                        field: at(field),
                        joint: j.name.clone(),
                        limit_rad: limit,
                        ticks: ticks as i64,
                        min_ticks: range_lo,
                        max_ticks: range_hi,
                    });
                }
            }
        }
        if let Some(expected) = expected_joints
            && let Some(missing) = expected.iter().find(|e| !names.contains_key(**e))
        {
            return Err(DxlError::UnknownJoint {
                path: path_buf.clone(),
                field: "joints".into(),
                joint: missing.to_string(),
                reason: format!("robot joint {missing} has no servo configured"),
            });
        }

        let budget = self.bus_budget();
        if !budget.fits(self.control_rate_hz, self.bus_headroom) {
            return Err(DxlError::RateTooHigh {
                path: path_buf,
                field: "control_rate_hz".into(),
                rate_hz: self.control_rate_hz,
                max_rate_hz: budget.max_rate_hz(self.bus_headroom),
                cycle_ms: budget.cycle_s * 1e3,
                budget: budget.to_string(),
            });
        }
        Ok(())
    }
}
