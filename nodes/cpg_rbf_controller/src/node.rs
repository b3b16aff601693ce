//! The node: parameters, endpoints and the control loop around a [`PolicyRunner`].

use std::{collections::HashMap, future::Future, time::Duration};

use anyhow::Context as _;
use cpg_rbf::{Policy, RobotSpec};
use cpg_rbf_msgs::{
    builtin_interfaces::{Duration as RosDuration, Time},
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue},
    msg::{ControllerState, Policy as PolicyMsg},
    std_msgs::Header,
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use robot_model::RobotModel;
use ros_glue::{NodeBuilder, ParamValue, RosNode, convert, qos};

use crate::{
    config::{ControllerConfig, names, resolve_path},
    error::ControllerError,
    runner::{PolicyRunner, RunnerState},
    ticker::TickSource,
};

/// The node's default name.
pub const NODE_NAME: &str = "cpg_rbf_controller";

/// Key/values of the controller's status on `diagnostics` (one DiagnosticStatus named
/// `<node fqn>: policy`, level OK, or WARN after a refused policy until the next accepted).
pub mod diag_keys {
    /// Name of the running policy ("" while standing).
    pub const ACTIVE_POLICY: &str = "active_policy";
    /// Robot of the running policy.
    pub const ROBOT: &str = "robot";
    /// Ticks since start.
    pub const TICK: &str = "tick";
    /// Ticks lost (the loop was late by more than a period).
    pub const MISSED_TICKS: &str = "missed_ticks";
    /// Policies refused so far.
    pub const REFUSED_POLICIES: &str = "refused_policies";
    /// Name of the last refused policy.
    pub const LAST_REFUSED: &str = "last_refused_policy";
    /// Why it was refused.
    pub const LAST_REFUSAL: &str = "last_refusal";
    /// Joints held back by the rate limiter at the last tick.
    pub const RATE_LIMITED_JOINTS: &str = "rate_limited_joints";
}

/// A builder for this node with its default name (add `.args(..)`, `.domain_id(..)`...).
pub fn builder() -> NodeBuilder {
    RosNode::builder(NODE_NAME)
}

/// Runs the node (built from `builder`, which reads the command line unless given
/// `.args(..)`) until SIGINT (Ctrl-C) or SIGTERM.
pub async fn run(builder: NodeBuilder) -> anyhow::Result<()> {
    run_until(builder, async {
        let which = ros_glue::shutdown_signal().await;
        log::info!("{which}, stopping");
    })
    .await
}

/// Robot specs by name: the running robot, and variants named by policies (`morf_d`),
/// loaded from robots/ on first use.
#[derive(Debug)]
struct Specs(HashMap<String, RobotSpec>);

impl Specs {
    fn get(&mut self, name: &str) -> Result<RobotSpec, ControllerError> {
        if let Some(s) = self.0.get(name) {
            return Ok(s.clone());
        }
        let model = RobotModel::load_by_name(name).map_err(|source| ControllerError::Robot {
            name: name.to_string(),
            source: Box::new(source),
        })?;
        self.0.insert(name.to_string(), model.spec.clone());
        Ok(model.spec)
    }
}

/// The last refusal, for diagnostics.
#[derive(Debug, Default)]
struct Refusals {
    count: u64,
    last: Option<(String, String)>,
}

/// Runs the node until `shutdown` completes. Errors at start-up (bad parameters, robot or
/// policy file) are returned; at run time bad input is logged and reported, never fatal.
pub async fn run_until(
    builder: NodeBuilder,
    shutdown: impl Future<Output = ()>,
) -> anyhow::Result<()> {
    let mut node = builder.build().context("starting the node")?;
    let config = ControllerConfig::declare(node.params()).context("reading the parameters")?;
    let robot =
        RobotModel::load_by_name(&config.robot).map_err(|source| ControllerError::Robot {
            name: config.robot.clone(),
            source: Box::new(source),
        })?;
    let mut runner = PolicyRunner::new(&robot, config.runner)?;
    let mut specs = Specs(HashMap::from([(
        robot.spec.name.clone(),
        robot.spec.clone(),
    )]));
    if let Some(file) = &config.policy_file {
        let path = resolve_path(file);
        let policy = Policy::load(&path).map_err(|source| ControllerError::PolicyFile {
            path: path.clone(),
            source,
        })?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let spec = specs.get(&policy.robot)?;
        runner
            .start_with(&name, &policy, &spec)
            .with_context(|| format!("parameter policy_file {}", path.display()))?;
        log::info!("running policy {name} from {}", path.display());
    }
    let fqn = node.fully_qualified_name().to_string();
    let period = Duration::from_secs_f64(config.runner.dt_s());
    let tick_duration =
        RosDuration::from_nanos(i64::try_from(period.as_nanos()).unwrap_or(i64::MAX));

    // ros2 topic echo /joint_trajectory
    let commands = node.publisher::<JointTrajectory>("joint_trajectory", qos::COMMAND)?;
    // ros2 topic echo /cpg_rbf_controller/state
    let state_pub = node.publisher::<ControllerState>("~/state", qos::STATE)?;
    // ros2 topic echo /diagnostics
    let diagnostics = node.publisher::<DiagnosticArray>("diagnostics", qos::STATE)?;
    // ros2 topic echo --qos-durability transient_local --qos-reliability reliable /active_policy
    let mut policies = node.subscribe_channel::<PolicyMsg>("active_policy", qos::LATCHED, 4)?;
    // ros2 param set /cpg_rbf_controller phi_scale 1.5
    let mut param_changes = node.params().subscribe();
    let params = node.params().clone();

    let mut ticks = TickSource::new(node.clock(), period).context("starting the control ticker")?;
    let joint_names = runner.joint_names();
    let mut refusals = Refusals::default();
    let mut last_accepted: Option<PolicyMsg> = None;
    let diag_every = (config.runner.rate_hz.round() as u64).max(1);
    log::info!(
        "{fqn} up: robot {}, {} Hz on {} time, publishing {} ({} joints), policy {}",
        config.robot,
        config.runner.rate_hz,
        if node.clock().is_simulated() {
            "sim"
        } else {
            "steady"
        },
        node.resolve("joint_trajectory")?,
        joint_names.len(),
        if runner.active_policy().is_empty() {
            "none yet (standing; waiting for active_policy)"
        } else {
            runner.active_policy()
        }
    );

    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            biased;
            tick = ticks.tick() => {
                let stamp = tick?;
                let positions = runner.tick().to_vec();
                let header = Header { stamp, frame_id: String::new() };
                let traj = JointTrajectory {
                    header: header.clone(),
                    joint_names: joint_names.clone(),
                    points: vec![JointTrajectoryPoint {
                        positions,
                        velocities: vec![],
                        accelerations: vec![],
                        effort: vec![],
                        time_from_start: tick_duration,
                    }],
                };
                if let Err(e) = commands.publish(traj) {
                    log::warn!("joint_trajectory: {e:?}");
                }
                if let Err(e) = state_pub.publish(state_msg(header, runner.state())) {
                    log::warn!("~/state: {e:?}");
                }
                if runner.ticks() % diag_every == 1 || diag_every == 1 {
                    publish_diagnostics(&diagnostics, &fqn, stamp, &runner, &refusals, ticks.missed());
                }
            }
            Some(msg) = policies.recv() => {
                if last_accepted.as_ref() == Some(&msg) {
                    continue; // the same latched sample again (re-match): nothing to do
                }
                match offer(&mut runner, &mut specs, &msg) {
                    Ok(()) => {
                        log::info!(
                            "policy {} (robot {}, {}, {}) active from the next tick, phase kept",
                            msg.name, msg.robot, msg.controller, msg.encoding
                        );
                        last_accepted = Some(msg);
                        refusals.last = None;
                    }
                    Err(e) => {
                        log::warn!("refused {e}; keeping {:?}", runner.active_policy());
                        refusals.count += 1;
                        refusals.last = Some((msg.name.clone(), e.to_string()));
                        publish_diagnostics(
                            &diagnostics, &fqn, node.clock().now(), &runner, &refusals, ticks.missed(),
                        );
                    }
                }
            }
            change = param_changes.recv() => match change {
                Ok(change) => {
                    if let (ParamValue::Double(_), names::PHI_RAD | names::PHI_SCALE | names::BLEND_S) =
                        (&change.value, change.name.as_str())
                    {
                        let mut s = runner.settings();
                        s.phi_rad = params.get(names::PHI_RAD).unwrap_or(s.phi_rad);
                        s.phi_scale = params.get(names::PHI_SCALE).unwrap_or(s.phi_scale);
                        s.blend_s = params.get(names::BLEND_S).unwrap_or(s.blend_s);
                        match runner.set_settings(s) {
                            Ok(()) => log::info!(
                                "{} = {}: phi {} rad, {:.3} Hz",
                                change.name, change.value, runner.state().phi_rad, runner.state().frequency_hz
                            ),
                            Err(e) => log::warn!("{} = {} not applied: {e}", change.name, change.value),
                        }
                    }
                }
                Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => {}
                Err(tokio::sync::broadcast::error::RecvError::Closed) => {
                    param_changes = params.subscribe();
                }
            },
            () = &mut shutdown => {
                log::info!("{fqn} stopping after {} ticks", runner.ticks());
                return Ok(());
            }
        }
    }
}

/// Validates a policy message and offers it to the runner (nothing changes on error).
fn offer(
    runner: &mut PolicyRunner,
    specs: &mut Specs,
    msg: &PolicyMsg,
) -> Result<(), ControllerError> {
    let (name, policy) =
        convert::policy_from_msg(msg).map_err(|source| ControllerError::BadPolicyMessage {
            name: msg.name.clone(),
            source,
        })?;
    let spec = specs
        .get(&policy.robot)
        .map_err(|e| ControllerError::Misfit {
            policy: name.clone(),
            robot: policy.robot.clone(),
            reason: e.to_string(),
        })?;
    runner.offer(&name, &policy, &spec)
}

/// The `~/state` message of a tick.
pub fn state_msg(header: Header, s: RunnerState) -> ControllerState {
    ControllerState {
        header,
        active_policy: s.active_policy,
        phase_rad: s.phase_rad,
        cpg_outputs: s.cpg_outputs,
        phi_rad: s.phi_rad,
        frequency_hz: s.frequency_hz,
        tick: s.tick,
        blending: s.blending,
    }
}

fn publish_diagnostics(
    publisher: &ros_glue::ros2_client::Publisher<DiagnosticArray>,
    fqn: &str,
    stamp: Time,
    runner: &PolicyRunner,
    refusals: &Refusals,
    missed: u64,
) {
    let kv = |key: &str, value: String| KeyValue {
        key: key.to_string(),
        value,
    };
    let mut values = vec![
        kv(diag_keys::ACTIVE_POLICY, runner.active_policy().to_string()),
        kv(diag_keys::ROBOT, runner.network().spec().name.clone()),
        kv(diag_keys::TICK, runner.ticks().to_string()),
        kv(diag_keys::MISSED_TICKS, missed.to_string()),
        kv(diag_keys::REFUSED_POLICIES, refusals.count.to_string()),
        kv(
            diag_keys::RATE_LIMITED_JOINTS,
            runner.last_limits().rate_limited.to_string(),
        ),
    ];
    let (level, message) = match &refusals.last {
        Some((name, reason)) => {
            values.push(kv(diag_keys::LAST_REFUSED, name.clone()));
            values.push(kv(diag_keys::LAST_REFUSAL, reason.clone()));
            (
                DiagnosticStatus::WARN,
                format!(
                    "refused policy {name}; running {:?}",
                    runner.active_policy()
                ),
            )
        }
        None => (
            DiagnosticStatus::OK,
            format!("running {:?}", runner.active_policy()),
        ),
    };
    let msg = DiagnosticArray {
        header: Header {
            stamp,
            frame_id: String::new(),
        },
        status: vec![DiagnosticStatus {
            level,
            name: format!("{fqn}: policy"),
            message,
            hardware_id: String::new(),
            values,
        }],
    };
    if let Err(e) = publisher.publish(msg) {
        log::warn!("diagnostics: {e:?}");
    }
}
