//! Servo models the bridge knows: model number, position range, units and the control
//! table addresses it uses (X-series, Protocol 2.0; from the ROBOTIS e-manual).

use serde::{Deserialize, Serialize};

/// Control table addresses shared by the X-series models below.
pub mod reg {
    pub const MODEL_NUMBER: u16 = 0;
    pub const RETURN_DELAY_TIME: u16 = 9;
    pub const OPERATING_MODE: u16 = 11;
    pub const MAX_POSITION_LIMIT: u16 = 48;
    pub const MIN_POSITION_LIMIT: u16 = 52;
    pub const TORQUE_ENABLE: u16 = 64;
    pub const STATUS_RETURN_LEVEL: u16 = 68;
    pub const HARDWARE_ERROR_STATUS: u16 = 70;
    pub const PROFILE_VELOCITY: u16 = 112;
    pub const GOAL_POSITION: u16 = 116;
    pub const PRESENT_CURRENT: u16 = 126;
    pub const PRESENT_VELOCITY: u16 = 128;
    pub const PRESENT_POSITION: u16 = 132;
    /// Operating Mode value for position control (one turn, 0..4095).
    pub const MODE_POSITION: u8 = 3;
    /// Status Return Level: reply to every instruction.
    pub const STATUS_RETURN_ALL: u8 = 2;
}

/// Hardware Error Status bits (register 70).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, Serialize, Deserialize)]
pub struct HardwareError(pub u8);

impl HardwareError {
    pub const INPUT_VOLTAGE: u8 = 1 << 0;
    pub const OVERHEATING: u8 = 1 << 2;
    pub const MOTOR_ENCODER: u8 = 1 << 3;
    pub const ELECTRICAL_SHOCK: u8 = 1 << 4;
    pub const OVERLOAD: u8 = 1 << 5;

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Names of the set bits, e.g. `["overload"]`.
    pub fn names(self) -> Vec<&'static str> {
        [
            (Self::INPUT_VOLTAGE, "input voltage"),
            (Self::OVERHEATING, "overheating"),
            (Self::MOTOR_ENCODER, "motor encoder"),
            (Self::ELECTRICAL_SHOCK, "electrical shock"),
            (Self::OVERLOAD, "overload"),
        ]
        .into_iter()
        .filter(|(bit, _)| self.0 & bit != 0)
        .map(|(_, n)| n)
        .collect()
    }
}

impl std::fmt::Display for HardwareError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0 == 0 {
            write!(f, "none")
        } else {
            write!(f, "{} (0x{:02x})", self.names().join(", "), self.0)
        }
    }
}

/// A supported servo model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[non_exhaustive]
pub enum ServoModel {
    /// ROBOTIS XM430-W350 (MORF's usual servo in this class). The default.
    #[default]
    #[serde(rename = "XM430-W350")]
    Xm430W350,
    /// ROBOTIS XM430-W210 (same size, faster, weaker).
    #[serde(rename = "XM430-W210")]
    Xm430W210,
}

impl ServoModel {
    pub fn name(self) -> &'static str {
        match self {
            ServoModel::Xm430W350 => "XM430-W350",
            ServoModel::Xm430W210 => "XM430-W210",
        }
    }

    /// Model number returned by PING.
    pub fn model_number(self) -> u16 {
        match self {
            ServoModel::Xm430W350 => 1020,
            ServoModel::Xm430W210 => 1030,
        }
    }

    /// Position ticks per revolution.
    pub fn ticks_per_rev(self) -> f64 {
        4096.0
    }

    /// Centre of the position range (ticks), the joint zero before calibration.
    pub fn centre_ticks(self) -> i32 {
        2048
    }

    /// Position range in position control mode (ticks).
    pub fn position_range_ticks(self) -> (i32, i32) {
        (0, 4095)
    }

    /// No-load speed at 12 V (rad/s): XM430-W350 46 rpm, XM430-W210 77 rpm.
    pub fn no_load_speed_rad_s(self) -> f64 {
        let rpm = match self {
            ServoModel::Xm430W350 => 46.0,
            ServoModel::Xm430W210 => 77.0,
        };
        rpm * std::f64::consts::TAU / 60.0
    }

    /// Present Velocity unit (rad/s): 0.229 rpm.
    pub fn velocity_unit_rad_s(self) -> f64 {
        0.229 * std::f64::consts::TAU / 60.0
    }

    /// Present Current unit (A): 2.69 mA.
    pub fn current_unit_a(self) -> f64 {
        0.00269
    }

    /// Rough linear torque estimate (N m per A): stall torque / stall current at 12 V
    /// (XM430-W350 4.1 N m / 2.3 A, XM430-W210 3.0 N m / 2.3 A). Only an estimate: the
    /// real curve is not linear.
    pub fn torque_per_amp_nm(self) -> f64 {
        match self {
            ServoModel::Xm430W350 => 4.1 / 2.3,
            ServoModel::Xm430W210 => 3.0 / 2.3,
        }
    }
}
