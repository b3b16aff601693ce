//! ROS 2 glue shared by every node of the CPG-RBF suite, on ros2-client 0.12.1 / rustdds
//! 0.15.1, filling what ros2-client lacks so the nodes behave like rclcpp ones:
//!
//! - [`args`]: `--ros-args` (`--params-file`, `-p`, `-r __ns:=`, `-r __node:=`,
//!   `-r from:=to`, `--log-level`); the program's own arguments are handed back.
//! - [`params`]: `node: ros__parameters:` YAML with `/**` and namespaced keys, typed
//!   declaration with errors naming the parameter and file; precedence defaults < files <
//!   `-p`; [`param_services`] makes them visible and settable with `ros2 param`.
//! - [`names`]: relative names, `~/name`, namespaces, remaps.
//! - [`node`]: [`RosNode::builder`] pins the DDS participant to chosen interfaces
//!   (loopback by default), honours `ROS_DOMAIN_ID`, picks the service mapping of the
//!   peers' RMW (Cyclone or Fast DDS), and starts the spinner, `/clock` and parameter
//!   services as tokio tasks.
//! - [`qos`]: every QoS profile of the suite.
//! - [`clock`]: system time, or sim time from `/clock` as `rosgraph_msgs/msg/Clock`.
//! - [`logging`]: `RUST_LOG` logging to stderr and `/rosout`.
//! - [`diagnostics`]: diagnostics keys one node publishes and another reads.
//!
//! ```no_run
//! use cpg_rbf_msgs::{sensor_msgs::JointState, trajectory_msgs::JointTrajectory};
//! use ros_glue::{RosNode, qos};
//!
//! # async fn run() -> Result<(), ros_glue::GlueError> {
//! let mut node = RosNode::builder("cpg_rbf_controller").build()?;
//! let rate_hz: f64 = node.params().declare("rate_hz", 60.0, "control rate in Hz").get()?;
//! node.params().check_all_used()?;
//! // ros2 topic echo /joint_trajectory
//! let commands = node.publisher::<JointTrajectory>("joint_trajectory", qos::COMMAND)?;
//! // ros2 topic pub /joint_states sensor_msgs/msg/JointState "{...}"
//! let states = node.subscription::<JointState>("joint_states", qos::SENSOR)?;
//! # let _ = (rate_hz, commands, states); Ok(()) }
//! ```

pub mod args;
pub mod clock;
pub mod convert;
pub mod diagnostics;
mod error;
pub mod logging;
pub mod names;
pub mod node;
pub mod param_services;
pub mod params;
pub mod qos;
#[cfg(feature = "testing")]
pub mod testing;

pub use args::RosArgs;
pub use clock::{ClockJump, RosClock, Ticker};
pub use error::{BoxError, GlueError, ParamSource, Result};
pub use node::{NodeBuilder, RosNode, private_domain_id, shutdown_signal};
pub use params::{ParamValue, Params};
/// Re-exported so nodes need no direct dependency for the endpoint types.
pub use ros2_client;

/// The workspace root (the folder holding `config/` and `robots/`; every crate of the
/// suite sits at `nodes/<crate>`), where nodes look for shipped files by default.
pub fn workspace_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
