//! The cpg_rbf_controller node: runs the CPG-RBF network (paper sections III-IV) at the
//! control rate and publishes one `trajectory_msgs/JointTrajectory` point per tick.
//!
//! - [`RateLimiter`] (crate `rate_limiter`, shared with the Dynamixel bridge): every output moves at most servo speed limit x dt per
//!   tick and stays within the joint limits (pure, unit-tested).
//! - [`runner::PolicyRunner`]: the controller without middleware: stands in the initial
//!   pose until a policy arrives, swaps policies (and robot variants such as MORF-D, which
//!   holds its broken leg) keeping the CPG phase, cross-fades old and new targets, refuses
//!   policies that do not fit, retunes phi live.
//! - [`run`] / [`run_until`]: the node on ros_glue.
//!
//! ## Endpoints (names relative to the node's namespace)
//!
//! | endpoint | type | QoS | `ros2` CLI |
//! |---|---|---|---|
//! | `joint_trajectory` (pub) | trajectory_msgs/JointTrajectory | reliable, volatile, depth 10 | `ros2 topic echo /joint_trajectory` |
//! | `~/state` (pub) | cpg_rbf_msgs/ControllerState | reliable, volatile, depth 10 | `ros2 topic echo /cpg_rbf_controller/state` |
//! | `diagnostics` (pub, 1 Hz and on refusal) | diagnostic_msgs/DiagnosticArray | reliable, volatile, depth 10 | `ros2 topic echo /diagnostics` |
//! | `active_policy` (sub) | cpg_rbf_msgs/Policy | reliable, transient local, depth 1 | `ros2 topic echo --qos-durability transient_local /active_policy` |
//! | `/clock` (sub, `use_sim_time`) | rosgraph_msgs/Clock | best effort, depth 1 | `ros2 topic echo /clock` |
//!
//! Each `joint_trajectory` message: joint names from the robot's URDF (robot.yaml order),
//! one point with `positions` in rad and `time_from_start` = one tick, header stamp = the
//! node's clock at the tick (sim time under `use_sim_time`).
//!
//! ## Parameters (see [`config::ControllerConfig`], `config/cpg_rbf_controller.yaml`)
//!
//! `robot` (morf), `rate_hz` (60), `policy_file` ("" = stand until a policy arrives),
//! `blend_s` (1.0), `phi_rad` (0 = the policy's), `phi_scale` (1.0), `use_sim_time` (false).
//! `phi_rad`, `phi_scale`, `blend_s` are live: `ros2 param set /cpg_rbf_controller phi_scale 1.5`.

pub mod config;
pub mod error;
pub mod node;
pub mod runner;
pub mod ticker;

pub use config::ControllerConfig;
pub use error::ControllerError;
pub use node::{NODE_NAME, builder, run, run_until, state_msg};
pub use rate_limiter::{LimitReport, RateLimiter};
pub use runner::{PolicyRunner, RunnerSettings, RunnerState, standing_policy};
pub use ticker::{SteadyTicker, TickSource};
