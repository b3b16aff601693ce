//! The hardware_bridge node: MORF's Dynamixel servos (dynamixel_bridge) behind the
//! robot_bridge interface, with the same topics and services as sim_bridge, so that a
//! launch script picks one or the other and the rest of the suite cannot tell them apart.
//!
//! Start-up: `Bridge::configure_with(KeepIfSettingsMatch)` (open the port, ping and check
//! every servo, EEPROM settings written where they differ, with that servo's torque off;
//! a servo whose torque is on and whose settings match keeps it, so a restarted node does
//! not drop the legs; RAM set-up), then `Bridge::activate` to the robot's initial pose
//! (robot.yaml, the pose policies are trained from) with the bridge's slow start-up move. The node
//! cycles at hardware.yaml's `control_rate_hz`; each `joint_trajectory` point goes to
//! `Bridge::command` (clamped to the limits, rate limited, feeding the watchdog: no
//! command for `hold_after_ms` -> hold, for `torque_off_after_ms` -> torque off, then
//! `~/reset` stands up again). Until the first command after an activation the node
//! re-commands the initial pose (`hold_until_first_command`), so the robot stands while
//! the controller starts. SIGINT/SIGTERM: torque off at once through the bridge's
//! `TorqueOffHandle` from a tokio signal task (even while a bus transaction runs), then
//! the loop stops and shuts the bridge down (torque off again, port closed).
//!
//! Parameters (`hardware_bridge: ros__parameters:` in `config/hardware_bridge.yaml`, all
//! read-only):
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `robot` | `morf` | robot folder (joint names, legs, initial pose) |
//! | `hardware_config` | `robots/morf/hardware.yaml` | servo configuration; a relative path is looked up from the working directory, then beside the robot folders |
//! | `port` | `""` | serial port overriding the file's (`/dev/ttyUSB0`); empty = the file's |
//! | `hold_until_first_command` | true | see above |
//! | `broken_pose_rad` | `[0.0, 1.570796, -1.745329]` | role-order pose a leg broken by `~/set_leg_broken` is held at (MORF-D's) |
//! | common bridge parameters | | `command_max_age_s`, `command_max_future_s`, `diagnostics_period_s`, `drop_warning_period_s` ([`robot_bridge::BridgeSettings`]) |
//!
//! Endpoints: `joint_trajectory` (sub), `joint_states` (every cycle; joints not read this
//! cycle are left out; velocity when hardware.yaml reads it, effort = current x the
//! servo's torque constant when it reads current), `diagnostics`, `leg_faults`,
//! `~/reset`, `~/set_leg_broken` (virtual breakage: that leg's joints held at
//! `broken_pose_rad`, its commands ignored), `~/estop` and `~/reset_estop`
//! (std_srvs/srv/Trigger): see [`robot_bridge::node`] for the table and QoS. No `imu`,
//! `odom` or `/clock`.
//!
//! # Leg faults, for policy_manager
//!
//! A servo with a hardware error (register 70: overload, overheating, electrical shock,
//! encoder, input voltage; the servo shut down), a servo lost (excluded after missed
//! cycles) or a servo whose torque went off by itself while active makes its leg faulty.
//! The node then publishes, at once and whenever the set of faulty legs changes:
//!
//! - on `leg_faults` (`cpg_rbf_msgs/msg/LegFaults`, reliable, transient local, depth 1):
//!   `broken_legs` = every faulty leg (robot config names, e.g. `["L2"]`; empty when all
//!   recovered), `source` = `"servo_error"` (`LegFaults::SOURCE_SERVO_ERROR`);
//! - in every `diagnostics` array while the fault lasts, one `DiagnosticStatus` per faulty
//!   leg: `level` ERROR, `name` `"<node>: leg <LEG>"` (e.g. `"hardware_bridge: leg L2"`),
//!   `message` the causes joined by `"; "` (e.g. `"servo 23 (l2_ft): hardware error
//!   overload"`), values `leg` = `<LEG>` (match on this key, not on the name), `source` =
//!   `servo_error`, `joints` = comma-separated joint names, `reasons` = the causes;
//! - per servo, `"<node>: servo <id> (<joint>)"`, `hardware_id` `dynamixel:<id>`, ERROR
//!   for a hardware error or a missing servo, WARN after retries, values `joint`, `leg`,
//!   `id`, `comm`, `position_rad`, `goal_rad`, `hardware_error`, `torque_enabled`.
//!
//! `~/reset` recovers faulty servos (reboot, re-set-up, torque back on slowly) and brings
//! the robot back to its initial pose.

pub mod backend;

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use dynamixel_bridge::{Bridge, HardwareConfig};
use robot_bridge::{BridgeError, BridgeSettings, RunningBridge, spawn_bridge};
use robot_model::RobotModel;
use ros_glue::{Params, RosArgs, RosNode};

pub use backend::{HardwareBackend, HardwareOptions};

/// The node's default name.
pub const NODE_NAME: &str = "hardware_bridge";

/// The default `hardware_config`.
pub const DEFAULT_HARDWARE_CONFIG: &str = "robots/morf/hardware.yaml";

/// MORF-D's held pose of its broken leg (robots/morf_d/robot.yaml), role order TC, CF, FT.
// MORF-D's pose written as robots/morf_d/robot.yaml and the config files write it.
#[allow(clippy::approx_constant)]
pub const DEFAULT_BROKEN_POSE_RAD: [f64; 3] = [0.0, 1.570796, -1.745329];

/// Everything the node reads from its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct HardwareBridgeConfig {
    pub robot: String,
    pub hardware_config: PathBuf,
    /// Empty: the file's port.
    pub port: String,
    pub options: HardwareOptions,
    pub bridge: BridgeSettings,
}

impl HardwareBridgeConfig {
    /// Declares every parameter of the node (read-only).
    pub fn declare(params: &Params) -> Result<HardwareBridgeConfig, BridgeError> {
        let robot: String = params
            .declare(
                "robot",
                "morf".to_string(),
                "robot folder (joint names, legs, initial pose)",
            )
            .read_only()
            .get()?;
        let hardware_config: PathBuf = params
            .declare(
                "hardware_config",
                PathBuf::from(DEFAULT_HARDWARE_CONFIG),
                "servo configuration (hardware.yaml); relative: from the working directory, then beside the robot folders",
            )
            .read_only()
            .get()?;
        let port: String = params
            .declare(
                "port",
                String::new(),
                "serial port overriding hardware_config's (empty = the file's)",
            )
            .read_only()
            .get()?;
        let hold: bool = params
            .declare(
                "hold_until_first_command",
                true,
                "stand at the initial pose (feeding the watchdog) until the first command after an activation",
            )
            .read_only()
            .get()?;
        let broken_pose_rad: Vec<f64> = params
            .declare(
                "broken_pose_rad",
                DEFAULT_BROKEN_POSE_RAD.to_vec(),
                "pose (rad, joint-role order) a leg broken by ~/set_leg_broken is held at",
            )
            .read_only()
            .get()?;
        let bridge = BridgeSettings::declare(params)?;
        Ok(HardwareBridgeConfig {
            robot,
            hardware_config,
            port,
            options: HardwareOptions {
                hold_until_first_command: hold,
                broken_pose_rad,
            },
            bridge,
        })
    }
}

/// Finds `path`: as given if it exists (absolute or from the working directory), else
/// relative to the parent of each robots directory (`robots/morf/hardware.yaml` beside
/// the workspace's robots/).
pub fn resolve_hardware_config(path: &Path) -> Result<PathBuf, BridgeError> {
    if path.is_file() {
        return Ok(path.to_path_buf());
    }
    let mut tried = vec![path.to_path_buf()];
    if path.is_relative() {
        for dir in robot_model::robots_dirs() {
            let base = dir.parent().map(Path::to_path_buf).unwrap_or_default();
            let candidate = base.join(path);
            if candidate.is_file() {
                return Ok(candidate);
            }
            tried.push(candidate);
        }
    }
    Err(BridgeError::BadParameter {
        name: "hardware_config".into(),
        reason: format!(
            "no such file (tried {})",
            tried
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

/// Declares the parameters on `node`, loads the robot and the servo configuration
/// (validated before the port is opened), configures and activates the servos and starts
/// the bridge loop. `handle_signals`: torque off and stop on SIGINT/SIGTERM (the
/// executable).
pub fn start(node: RosNode, handle_signals: bool) -> Result<RunningBridge, BridgeError> {
    let mut config = HardwareBridgeConfig::declare(node.params())?;
    node.params().check_all_used()?;
    config.bridge.handle_signals = handle_signals;
    let model = RobotModel::load_by_name(&config.robot).map_err(|e| BridgeError::BadParameter {
        name: "robot".into(),
        reason: e.to_string(),
    })?;
    let path = resolve_hardware_config(&config.hardware_config)?;
    let joints = dynamixel_bridge::RobotJoint::of(&model);
    let mut hw =
        HardwareConfig::load(&path, Some(&joints)).map_err(|e| BridgeError::BadParameter {
            name: "hardware_config".into(),
            reason: e.to_string(),
        })?;
    if !config.port.trim().is_empty() {
        hw.port = PathBuf::from(config.port.trim());
    }
    let bridge = Bridge::new(hw, &path).map_err(|e| BridgeError::BadParameter {
        name: "hardware_config".into(),
        reason: e.to_string(),
    })?;
    let mut backend = HardwareBackend::new(bridge, &model, config.options.clone())?;
    let outcome = backend.start_up()?;
    log::info!(
        "{}: {} on {} ({}): {outcome}",
        node.fully_qualified_name(),
        model.spec.name,
        backend.bridge().config().port.display(),
        path.display()
    );
    spawn_bridge(node, backend, config.bridge)
}

/// The node as an executable: `--ros-args` from the process's arguments (nothing
/// else taken); runs until SIGINT/SIGTERM (torque off first).
pub async fn run() -> anyhow::Result<()> {
    run_with_args(RosArgs::for_program().context("reading the command line")?).await
}

/// [`run`] with the given arguments.
pub async fn run_with_args(args: RosArgs) -> anyhow::Result<()> {
    let node = RosNode::builder(NODE_NAME)
        .args(args)
        .build()
        .context("starting the hardware_bridge node")?;
    let running = start(node, true).context("starting hardware_bridge")?;
    running.wait().await.context("hardware_bridge")
}
