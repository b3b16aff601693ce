//! The node: parameters, endpoints and the control loop around a [`PolicyRunner`].

use std::{
    collections::HashMap,
    future::Future,
    sync::Arc,
    time::{Duration, Instant},
};

use cpg_rbf::{Policy, RobotSpec};
use cpg_rbf_msgs::{
    builtin_interfaces::{Duration as RosDuration, Time},
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus},
    msg::{ControllerState, Policy as PolicyMsg},
    sensor_msgs::JointState,
    std_msgs::Header,
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use robot_model::RobotModel;
use ros_glue::{
    NodeBuilder, ParamValue, RosNode, convert,
    diagnostics::{self, kv},
    qos,
};

use crate::{
    config::{ControllerConfig, names, resolve_path},
    error::ControllerError,
    runner::{Offered, PolicyRunner, RunnerState},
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
    /// The policy waiting for the running cross-fade to end ("" if none).
    pub const QUEUED_POLICY: &str = "queued_policy";
    /// Where the last start or restart moved from: `measured` (joint_states) or
    /// `last_command` (no joint_states in time: the initial pose at start).
    pub const STARTED_FROM: &str = "started_from";
    /// Times sim time jumped back (the simulation restarted) and the ticker reset.
    pub const CLOCK_JUMPS: &str = "clock_jumps";
}

/// How old (wall time) a `joint_states` sample may be to serve as the measured pose.
pub const MEASURED_MAX_AGE: Duration = Duration::from_millis(500);

/// A builder for this node with its default name (add `.args(..)`, `.domain_id(..)`...).
pub fn builder() -> NodeBuilder {
    RosNode::builder(NODE_NAME)
}

/// Runs the node (built from `builder`, which reads the command line unless given
/// `.args(..)`) until SIGINT (Ctrl-C) or SIGTERM.
pub async fn run(builder: NodeBuilder) -> Result<(), ControllerError> {
    run_until(builder, async {
        let which = ros_glue::shutdown_signal().await;
        log::info!("{which}, stopping");
    })
    .await
}

/// Robot models by name: the running robot, and variants named by policies (`morf_d`),
/// loaded from robots/ on first use.
#[derive(Debug)]
struct Specs {
    running: RobotModel,
    models: HashMap<String, RobotModel>,
}

impl Specs {
    /// The spec of robot `name` if a policy for it may drive the running robot: the running
    /// robot itself or a configuration of it (`RobotModel::same_robot_as`: same URDF and
    /// joints; MORF-D on MORF, never Alpha on MORF although its joints have MORF's names).
    fn get(&mut self, policy: &str, name: &str) -> Result<RobotSpec, ControllerError> {
        if !self.models.contains_key(name) {
            let model =
                RobotModel::load_by_name(name).map_err(|source| ControllerError::Robot {
                    name: name.to_string(),
                    source: Box::new(source),
                })?;
            self.models.insert(name.to_string(), model);
        }
        let model = &self.models[name];
        if !model.same_robot_as(&self.running) {
            return Err(ControllerError::Misfit {
                policy: policy.to_string(),
                robot: name.to_string(),
                reason: format!(
                    "robot {name} ({}) is not the running robot {} ({}) nor a configuration of it",
                    model.urdf_path.display(),
                    self.running.spec.name,
                    self.running.urdf_path.display()
                ),
            });
        }
        Ok(model.spec.clone())
    }
}

/// A policy message and its conversion, done on the subscription's task (off the loop).
type Converted = Arc<(PolicyMsg, Result<(String, Policy), Arc<cpg_rbf::CoreError>>)>;

/// The latest `joint_states` sample and when it arrived.
type Measured = (Instant, JointState);

/// Waiting for the measured pose before the first command of a start or restart.
#[derive(Debug, Clone, Copy)]
struct StartWait {
    /// Wall-time deadline: then start from the last command (the initial pose at start).
    deadline: Instant,
    /// Only samples stamped before this (sim time) count: after sim time jumped back, a
    /// sample of the old simulation is not the pose now.
    before_stamp: Option<Time>,
    what: &'static str,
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
) -> Result<(), ControllerError> {
    let mut node = builder.build()?;
    let config = ControllerConfig::declare(node.params())?;
    let robot =
        RobotModel::load_by_name(&config.robot).map_err(|source| ControllerError::Robot {
            name: config.robot.clone(),
            source: Box::new(source),
        })?;
    let mut runner = PolicyRunner::new(&robot, config.runner)?;
    let mut specs = Specs {
        running: robot.clone(),
        models: HashMap::from([(robot.spec.name.clone(), robot.clone())]),
    };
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
        let refused = |source| ControllerError::PolicyFileRefused {
            path: path.clone(),
            source: Box::new(source),
        };
        let spec = specs.get(&name, &policy.robot).map_err(refused)?;
        runner.start_with(&name, &policy, &spec).map_err(refused)?;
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
    // The latest sample only (a burst of swaps coalesces; the newest is never dropped),
    // converted on the subscription's task so that the loop's ticks are not held up.
    let mut policies =
        node.subscribe_latest::<PolicyMsg, Converted>("active_policy", qos::LATCHED, |msg| {
            let converted = convert::policy_from_msg(&msg).map_err(Arc::new);
            Arc::new((msg, converted))
        })?;
    // ros2 topic echo /joint_states: the measured pose a start or restart moves from.
    let joint_states =
        node.subscribe_latest::<JointState, Measured>("joint_states", qos::SENSOR, |msg| {
            (Instant::now(), msg)
        })?;
    // ros2 param set /cpg_rbf_controller phi_scale 1.5
    let mut param_changes = node.params().subscribe();
    let params = node.params().clone();

    // The suite's one tick rule (crate `ticker`): on the system clock a thread sleeping to
    // absolute deadlines (tokio's timer has 1 ms resolution), on sim time one tick per period
    // of /clock stamped with the scheduled tick time; lost ticks counted.
    let mut ticks = node
        .clock()
        .ticker(period)
        .with_thread_name("control-ticker");
    let joint_names = runner.joint_names();
    let mut refusals = Refusals::default();
    let mut last_accepted: Option<PolicyMsg> = None;
    let joint_index: HashMap<String, usize> = joint_names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.clone(), i))
        .collect();
    let mut starting = Some(StartWait {
        deadline: Instant::now() + config.start_wait,
        before_stamp: None,
        what: "start",
    });
    let mut restarts = Restarts::default();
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
                if let Some(jump) = ticks.take_jump() {
                    restarts.clock_jumps += 1;
                    log::warn!(
                        "sim time jumped back from {:.3} s to {:.3} s (the simulation restarted?): ticker reset; restarting from the measured pose",
                        jump.from.as_secs_f64(),
                        jump.to.as_secs_f64()
                    );
                    starting = Some(StartWait {
                        deadline: Instant::now() + config.start_wait,
                        before_stamp: Some(jump.from),
                        what: "restart after the clock jump",
                    });
                }
                if let Some(wait) = starting {
                    match measured_pose(&joint_states.borrow(), &joint_index, wait.before_stamp) {
                        Some(pose) => {
                            let n = runner.restart_from(&pose);
                            log::info!(
                                "{}: moving from the measured pose ({n} of {} joints on joint_states) within the speed limit",
                                wait.what,
                                joint_names.len()
                            );
                            restarts.started_from = "measured";
                            starting = None;
                        }
                        None if Instant::now() >= wait.deadline => {
                            log::info!(
                                "{}: no joint_states within {:.1} s: moving from the last command ({})",
                                wait.what,
                                config.start_wait.as_secs_f64(),
                                if runner.ticks() == 0 { "the initial pose" } else { "held" }
                            );
                            restarts.started_from = "last_command";
                            starting = None;
                        }
                        // Nothing sent until the pose is known (or the wait is over).
                        None => continue,
                    }
                }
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
                    publish_diagnostics(&diagnostics, &fqn, stamp, &runner, &refusals, &restarts, ticks.missed());
                }
            }
            Ok(()) = policies.changed() => {
                let Some(converted) = policies.borrow_and_update().clone() else { continue };
                let msg = &converted.0;
                if last_accepted.as_ref() == Some(msg) {
                    continue; // the same latched sample again (re-match): nothing to do
                }
                match offer(&mut runner, &mut specs, &converted) {
                    Ok(offered) => {
                        match offered {
                            Offered::Now => log::info!(
                                "policy {} (robot {}, {}, {}) active from the next tick, phase kept",
                                msg.name, msg.robot, msg.controller, msg.encoding
                            ),
                            Offered::Queued => log::info!(
                                "policy {} queued: it starts when the cross-fade to {} ends",
                                msg.name, runner.active_policy()
                            ),
                            Offered::AlreadyActive => log::info!(
                                "policy {} is running already", msg.name
                            ),
                        }
                        last_accepted = Some(msg.clone());
                        refusals.last = None;
                    }
                    Err(e) => {
                        log::warn!("refused {e}; keeping {:?}", runner.active_policy());
                        refusals.count += 1;
                        refusals.last = Some((msg.name.clone(), e.to_string()));
                        publish_diagnostics(
                            &diagnostics, &fqn, node.clock().now(), &runner, &refusals, &restarts, ticks.missed(),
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

/// Offers a converted policy message to the runner (nothing changes on error).
fn offer(
    runner: &mut PolicyRunner,
    specs: &mut Specs,
    converted: &Converted,
) -> Result<Offered, ControllerError> {
    let (msg, result) = &**converted;
    let (name, policy) = result
        .as_ref()
        .map_err(|source| ControllerError::BadPolicyMessage {
            name: msg.name.clone(),
            source: source.clone(),
        })?;
    let spec = specs.get(name, &policy.robot)?;
    runner.offer(name, policy, &spec)
}

/// The measured pose in the runner's joint order from the latest `joint_states` sample, if
/// it is fresh (at most [`MEASURED_MAX_AGE`] old, stamped before `before_stamp` if given)
/// and measures at least one of the joints.
fn measured_pose(
    latest: &Option<Measured>,
    index: &HashMap<String, usize>,
    before_stamp: Option<Time>,
) -> Option<Vec<Option<f64>>> {
    let (at, js) = latest.as_ref()?;
    if at.elapsed() > MEASURED_MAX_AGE || before_stamp.is_some_and(|t| js.header.stamp >= t) {
        return None;
    }
    let mut pose = vec![None; index.len()];
    for (name, &p) in js.name.iter().zip(&js.position) {
        if let Some(&i) = index.get(name)
            && p.is_finite()
        {
            pose[i] = Some(p);
        }
    }
    pose.iter().any(Option::is_some).then_some(pose)
}

/// Starts and restarts, for diagnostics.
#[derive(Debug, Default)]
struct Restarts {
    started_from: &'static str,
    clock_jumps: u64,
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
    restarts: &Restarts,
    missed: u64,
) {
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
        kv(diag_keys::QUEUED_POLICY, runner.queued_policy().to_string()),
        kv(diag_keys::STARTED_FROM, restarts.started_from.to_string()),
        kv(diag_keys::CLOCK_JUMPS, restarts.clock_jumps.to_string()),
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
    let msg = diagnostics::array(
        stamp,
        vec![diagnostics::status(
            level,
            format!("{fqn}: policy"),
            message,
            values,
        )],
    );
    if let Err(e) = publisher.publish(msg) {
        log::warn!("diagnostics: {e:?}");
    }
}
