#![doc = include_str!("../README.md")]

pub mod backend;

use std::path::{Path, PathBuf};

use dynamixel_bridge::{Bridge, HardwareConfig};
use robot_bridge::{BridgeError, BridgeSettings, RunningBridge, spawn_bridge};
use robot_model::RobotModel;
use ros_glue::{NodeBuilder, Params, RosNode};

pub use backend::{HardwareBackend, HardwareOptions};

/// The node's default name.
pub const NODE_NAME: &str = "hardware_bridge";

/// The default `hardware_config`.
pub const DEFAULT_HARDWARE_CONFIG: &str = "robots/morf/hardware.yaml";

/// MORF-D's held pose of its broken leg: [`robot_bridge::DEFAULT_BROKEN_POSE_RAD`].
pub use robot_bridge::DEFAULT_BROKEN_POSE_RAD;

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
        let broken_pose_rad = robot_bridge::settings::declare_broken_pose_rad(params)?;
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

/// A builder for this node with its default name (add `.args(..)`, `.domain_id(..)`...).
pub fn builder() -> NodeBuilder {
    RosNode::builder(NODE_NAME)
}

/// Runs the node (built from `builder`) until SIGINT (Ctrl-C) or SIGTERM (torque off
/// first).
pub async fn run(builder: NodeBuilder) -> Result<(), BridgeError> {
    start(builder.build()?, true)?.wait().await
}
