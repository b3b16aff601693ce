#![doc = include_str!("../README.md")]

pub mod backend;
pub mod run_episode;
pub mod worker;

use std::time::Duration;

use legged_sim::{RobotModel, SimSettings};
use robot_bridge::{BridgeError, BridgeSettings, Pacing, RunningBridge, spawn_bridge};
use ros_glue::{NodeBuilder, Params, RosNode};

pub use backend::SimBackend;
pub use run_episode::EpisodeServiceSettings;

/// The node's default name.
pub const NODE_NAME: &str = "sim_bridge";

/// MORF-D's held pose of its broken leg: [`robot_bridge::DEFAULT_BROKEN_POSE_RAD`].
pub use robot_bridge::DEFAULT_BROKEN_POSE_RAD;

/// Everything the node reads from its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SimBridgeConfig {
    pub robot: String,
    pub pacing: Pacing,
    pub broken_pose_rad: Vec<f64>,
    /// As given: `substeps` and `pgs_iterations` 0 = the robot's recommendation.
    pub physics: SimSettings,
    pub episode: EpisodeServiceSettings,
    pub bridge: BridgeSettings,
}

impl SimBridgeConfig {
    /// Declares every parameter of the node (read-only) and checks the values.
    pub fn declare(params: &Params) -> Result<SimBridgeConfig, BridgeError> {
        let robot: String = params
            .declare(
                "robot",
                "morf".to_string(),
                "robot folder name (robots/<robot>) or path",
            )
            .read_only()
            .get()?;
        let mode: String = params
            .declare(
                "mode",
                "paced".to_string(),
                "paced (wall time, real-time factor 1) or lockstep (as fast as the commands come)",
            )
            .read_only()
            .validate(|m: &String| match m.as_str() {
                "paced" | "lockstep" => Ok(()),
                _ => Err("expected paced or lockstep".into()),
            })
            .get()?;
        let timeout_s: f64 = params
            .declare(
                "lockstep_timeout_s",
                0.5,
                "lockstep: tick anyway after this many wall seconds without a command",
            )
            .range(0.001, 3600.0)
            .read_only()
            .get()?;
        let broken_pose_rad = robot_bridge::settings::declare_broken_pose_rad(params)?;
        let physics = declare_physics(params)?;
        let e = EpisodeServiceSettings::default();
        let episode = EpisodeServiceSettings {
            physics: physics.clone(),
            max_duration_s: params
                .declare(
                    "episode.max_duration_s",
                    e.max_duration_s,
                    "run_episode: longest episode a request may ask for, s",
                )
                .range(0.01, 3600.0)
                .read_only()
                .get()?,
            workers: params
                .declare(
                    "episode.workers",
                    e.workers,
                    "run_episode: episodes run at the same time",
                )
                .range(1.0, 64.0)
                .read_only()
                .get()?,
        };
        let mut bridge = BridgeSettings::declare(params)?;
        bridge.pacing = match mode.as_str() {
            "lockstep" => Pacing::Lockstep {
                timeout: Duration::from_secs_f64(timeout_s),
            },
            _ => Pacing::Paced,
        };
        Ok(SimBridgeConfig {
            robot,
            pacing: bridge.pacing,
            broken_pose_rad,
            physics,
            episode,
            bridge,
        })
    }
}

/// Declares the `physics.*` parameters (read-only): `substeps` and `pgs_iterations` 0 =
/// the robot's recommendation. Shared by the node and the episode worker.
pub fn declare_physics(params: &Params) -> Result<SimSettings, BridgeError> {
    let d = SimSettings::default();
    Ok(SimSettings {
        control_hz: params
            .declare("physics.control_hz", d.control_hz, "control rate in Hz")
            .range(1.0, 10_000.0)
            .read_only()
            .get()?,
        substeps: params
            .declare(
                "physics.substeps",
                0usize,
                "physics steps per control tick (0 = the robot folder's recommendation)",
            )
            .range(0.0, 64.0)
            .read_only()
            .get()?,
        solver_iterations: params
            .declare(
                "physics.solver_iterations",
                d.solver_iterations,
                "rapier solver iterations per physics step",
            )
            .range(1.0, 64.0)
            .read_only()
            .get()?,
        pgs_iterations: params
            .declare(
                "physics.pgs_iterations",
                0usize,
                "PGS sweeps per solver iteration (0 = the robot folder's recommendation)",
            )
            .range(0.0, 64.0)
            .read_only()
            .get()?,
        ground_friction: params
            .declare(
                "physics.ground_friction",
                d.ground_friction,
                "Coulomb friction of the ground",
            )
            .range(0.0, 100.0)
            .read_only()
            .get()?,
        gravity_m_s2: params
            .declare("physics.gravity_m_s2", d.gravity_m_s2, "gravity in m/s^2")
            .range(0.0, 100.0)
            .read_only()
            .get()?,
        spawn_clearance_m: params
            .declare(
                "physics.spawn_clearance_m",
                d.spawn_clearance_m,
                "height of the lowest collision shape above the ground at spawn, m",
            )
            .range(0.0, 10.0)
            .read_only()
            .get()?,
        // The rest of the physics (contacts, damping, restitution) as declared by
        // SimSettings' defaults, the same as training's.
        ..d
    })
}

/// Loads a robot by folder name, or by path when the value contains a `/`.
pub fn load_robot(robot: &str) -> Result<RobotModel, BridgeError> {
    let loaded = if robot.contains('/') {
        RobotModel::load(robot)
    } else {
        RobotModel::load_by_name(robot)
    };
    loaded.map_err(|e| BridgeError::BadParameter {
        name: "robot".into(),
        reason: e.to_string(),
    })
}

/// Declares the parameters on `node`, builds the simulation and starts the bridge loop
/// and the `~/run_episode` server. `handle_signals`: stop on SIGINT/SIGTERM (the
/// executable); tests stop it with [`RunningBridge::stop`].
pub fn start(mut node: RosNode, handle_signals: bool) -> Result<RunningBridge, BridgeError> {
    let mut config = SimBridgeConfig::declare(node.params())?;
    node.params().check_all_used()?;
    config.bridge.handle_signals = handle_signals;
    let model = load_robot(&config.robot)?;
    let physics = run_episode::episode_sim_settings(&config.physics, &model);
    let backend = SimBackend::new(&model, physics.clone(), config.broken_pose_rad.clone())?;
    log::info!(
        "{}: {} in {} mode, {} Hz control, {} physics substep(s), {} PGS sweep(s)",
        node.fully_qualified_name(),
        model.spec.name,
        config.pacing.as_str(),
        physics.control_hz,
        physics.substeps,
        physics.pgs_iterations
    );
    // ros2 service call /sim_bridge/run_episode cpg_rbf_msgs/srv/RunEpisode "{...}"
    let calls =
        robot_bridge::service_channel::<cpg_rbf_msgs::srv::RunEpisode>(&mut node, "~/run_episode")?;
    let task = tokio::spawn(run_episode::serve(calls, config.episode.clone()));
    node.attach_task(task);
    spawn_bridge(node, backend, config.bridge)
}

/// A builder for this node with its default name (add `.args(..)`, `.domain_id(..)`...).
pub fn builder() -> NodeBuilder {
    RosNode::builder(NODE_NAME)
}

/// Runs the node (built from `builder`) until SIGINT (Ctrl-C) or SIGTERM.
pub async fn run(builder: NodeBuilder) -> Result<(), BridgeError> {
    start(builder.build()?, true)?.wait().await
}
