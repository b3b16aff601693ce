#![doc = include_str!("../README.md")]

pub mod bridge;
pub mod budget;
pub mod calibration;
pub mod config;
pub mod convert;
pub mod error;
pub mod goals;
pub mod model;
pub mod port;
pub mod signals;

pub use bridge::{
    Bridge, BridgeState, CommStatus, CommandOutcome, ConfigureReport, ConfigureTorque, CycleReport,
    EepromWrite, JointStatus, LegFault, LegFaultReason, RecoveryReport, TorqueOffHandle,
    TorqueOffReport, WatchdogState,
};
pub use budget::{BudgetInput, BusBudget};
pub use config::{HardwareConfig, JointConfig, JointMap, RobotJoint};
pub use convert::{Direction, JointCalibration};
pub use error::DxlError;
pub use model::{HardwareError, ServoModel};
pub use port::CommError;
