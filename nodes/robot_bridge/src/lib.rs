#![doc = include_str!("../README.md")]

pub mod backend;
pub mod command;
mod error;
pub mod mock;
pub mod node;
#[cfg(feature = "testing")]
pub mod testing;

pub use backend::{
    ImuReading, JointInfo, JointReading, LegFaultInfo, LegInfo, Level, OdometryReading,
    RobotBackend, SignalStop, StatusReport, TriggerSpec,
};
pub use command::{CommandChecker, DropReason, InputCounters};
pub use error::BridgeError;
pub use node::{
    BridgeMonitor, BridgeSettings, MonitorSnapshot, Pacing, Recording, RunningBridge, ServiceCall,
    service_channel, spawn_bridge,
};
/// Defined in `ros_glue` (policy_manager reads it); re-exported where it is published.
pub use ros_glue::diagnostics::DIAG_KEY_FOLLOWS_COMMANDS;
