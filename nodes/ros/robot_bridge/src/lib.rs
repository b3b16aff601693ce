#![doc = include_str!("../README.md")]

pub mod backend;
pub mod command;
pub mod diagnostics;
mod error;
pub mod messages;
pub mod mock;
pub mod monitor;
pub mod node;
pub mod settings;
#[cfg(feature = "testing")]
pub mod testing;

pub use backend::{
    ImuReading, JointInfo, JointReading, LegFaultInfo, LegInfo, Level, OdometryReading,
    RobotBackend, SignalStop, StatusReport, TriggerSpec,
};
pub use command::{CommandChecker, DropReason, InputCounters};
pub use error::BridgeError;
pub use monitor::{BridgeMonitor, MonitorSnapshot, Recording};
pub use node::{RunningBridge, spawn_bridge};
/// Defined in `ros_glue` (policy_manager reads it); re-exported where it is published.
pub use ros_glue::diagnostics::DIAG_KEY_FOLLOWS_COMMANDS;
/// Defined in `ros_glue` (any node may serve a service into its loop); re-exported for the
/// bridge crates that use it.
pub use ros_glue::service::{ServiceCall, service_channel};
pub use settings::{BridgeSettings, Pacing};

/// The default `broken_pose_rad` of both bridges: MORF-D's held pose of its broken leg
/// (robots/morf_d/robot.yaml), role order TC, CF, FT: femur 75 deg up, tibia 57 deg below
/// it, the foot ~0.2 m above the ground.
// MORF-D's pose written as robots/morf_d/robot.yaml and the config files write it.
#[allow(clippy::approx_constant)]
pub const DEFAULT_BROKEN_POSE_RAD: [f64; 3] = [0.0, 1.570796, -1.745329];
