//! The ROS 2 side shared by `sim_bridge` and `hardware_bridge`, so that the rest of the
//! suite cannot tell them apart:
//!
//! - [`backend::RobotBackend`]: what a robot behind a bridge offers (joints and legs,
//!   limits, targets, measured state, IMU and odometry where known, reset, break/repair a
//!   leg, faults, statuses, backend-specific trigger services);
//! - [`command`]: every `joint_trajectory` message checked (names, counts, finite values,
//!   stamp age) before anything reaches a joint, with counters and rate-limited warnings;
//! - [`node`]: the node loop over a backend: paced on wall time or in lockstep with the
//!   commands, topics `joint_states`, `imu`, `odom`, `/clock`, `diagnostics`,
//!   `leg_faults`, services `~/reset`, `~/set_leg_broken` and the backend's triggers
//!   (endpoint table and diagnostics format in [`node`]);
//! - [`mock::MockBackend`]: a test double of the trait.
//!
//! ```no_run
//! # async fn f() -> anyhow::Result<()> {
//! use robot_bridge::{BridgeSettings, mock::MockBackend, spawn_bridge};
//! let node = ros_glue::RosNode::builder("mock_bridge").build()?;
//! let settings = BridgeSettings::declare(node.params())?;
//! node.params().check_all_used()?;
//! let backend = MockBackend::new(6, 3, std::time::Duration::from_millis(10), true);
//! let running = spawn_bridge(node, backend, settings)?;
//! running.stop().await?;
//! # Ok(()) }
//! ```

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
