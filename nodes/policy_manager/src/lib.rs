//! The policy_manager node: a library of policy files, the active policy latched on
//! `active_policy`, swaps by name, and a leg-fault interface mapped by configuration to
//! policies (the paper's online swap to the MORF-D policy when a middle leg is broken, and
//! back when it recovers; section VI-B-3), with automatic fault detection from joint
//! tracking and from servo errors on `diagnostics`.
//!
//! - [`library::PolicyLibrary`]: the policy folder, rescanned (training adds files).
//! - [`faults`]: the fault map, and the diagnostics format of servo faults
//!   ([`faults::DIAG_KEY_LEG`]) that a hardware bridge follows.
//! - [`tracking::TrackingMonitor`]: joints that do not follow their commands.
//! - [`manager::ManagerCore`]: every request as a pure method; refusals change nothing.
//! - [`run`] / [`run_until`]: the node on ros_glue.
//!
//! ## Endpoints (names relative to the node's namespace)
//!
//! | endpoint | type | QoS | `ros2` CLI |
//! |---|---|---|---|
//! | `active_policy` (pub) | cpg_rbf_msgs/Policy | reliable, transient local, depth 1 | `ros2 topic echo --qos-durability transient_local --qos-reliability reliable /active_policy` |
//! | `leg_faults` (pub) | cpg_rbf_msgs/LegFaults | reliable, transient local, depth 1 | `ros2 topic echo --qos-durability transient_local --qos-reliability reliable /leg_faults` |
//! | `leg_faults` (sub) | cpg_rbf_msgs/LegFaults | reliable, volatile, depth 10 (matches volatile and latched publishers) | `ros2 topic pub --once /leg_faults cpg_rbf_msgs/msg/LegFaults "{broken_legs: [R2], source: topic}"` |
//! | `leg_faults` (sub, latched) | cpg_rbf_msgs/LegFaults | reliable, transient local, depth 1 (a bridge's last sample reaches a manager started after it) | |
//! | `recovery.controller_state_topic` (sub, at start only) | cpg_rbf_msgs/ControllerState | reliable, volatile, depth 10 | `ros2 topic echo /cpg_rbf_controller/state` |
//! | `~/swap_policy` | cpg_rbf_msgs/SwapPolicy | reliable, depth 10 | `ros2 service call /policy_manager/swap_policy cpg_rbf_msgs/srv/SwapPolicy "{name: morf_d_semi_indirect}"` |
//! | `~/list_policies` | cpg_rbf_msgs/ListPolicies | reliable, depth 10 | `ros2 service call /policy_manager/list_policies cpg_rbf_msgs/srv/ListPolicies` |
//! | `~/set_leg_fault` | cpg_rbf_msgs/SetLegFault | reliable, depth 10 | `ros2 service call /policy_manager/set_leg_fault cpg_rbf_msgs/srv/SetLegFault "{legs: [R2], broken: true}"` |
//! | `joint_states` (sub) | sensor_msgs/JointState | best effort, depth 20 | |
//! | `joint_trajectory` (sub) | trajectory_msgs/JointTrajectory | best effort, depth 20 | |
//! | `diagnostics` (sub) | diagnostic_msgs/DiagnosticArray | best effort, depth 20 | see [`faults::DIAG_KEY_LEG`] |
//! | `diagnostics` (pub, on changes and every `rescan_s`) | diagnostic_msgs/DiagnosticArray | reliable, depth 10 | `ros2 topic echo /diagnostics` |
//!
//! `leg_faults` carries a whole set of broken legs. The node publishes its own (all broken
//! legs, the source of the latest change). A sample from another publisher (e.g. the robot
//! bridge, source `servo_error`) is the complete set *that source* considers broken: its
//! legs break, legs that source had broken and no longer names recover, legs broken by
//! other sources (the service, joint tracking) stay. The node ignores its own samples.
//!
//! ## Restarts ([`state`])
//!
//! The active policy and the broken legs (with their sources) are saved to `state_file`
//! after every change. At start the node listens `recovery.wait_s` (1.5 s) before it
//! publishes anything: for the bridges' latched `leg_faults` (taken in any case: they are
//! the bridges' servo faults now) and for the controller's state. If the controller runs
//! the saved policy, the manager was restarted under the running suite and resumes the
//! saved state; otherwise (a fresh launch, the controller not running) the file is an
//! earlier session's and the node starts from `initial_policy` / the fault map.

pub mod config;
pub mod error;
pub mod faults;
pub mod library;
pub mod manager;
pub mod node;
pub mod state;
pub mod tracking;

pub use config::ManagerConfig;
pub use error::ManagerError;
pub use faults::{DIAG_KEY_JOINT, DIAG_KEY_LEG, FaultMap, FaultSource, LegSet};
pub use library::PolicyLibrary;
pub use manager::{ManagerCore, Outcome};
pub use node::{NODE_NAME, builder, run, run_until};
pub use tracking::{TrackingMonitor, TrackingSettings};
