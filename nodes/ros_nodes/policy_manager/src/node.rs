//! The node: parameters, endpoints and the event loop around a [`ManagerCore`].

use std::{
    collections::HashMap,
    future::Future,
    time::{Duration, Instant},
};

use cpg_rbf_msgs::{
    diagnostic_msgs::DiagnosticArray,
    msg::{ControllerState, LegFaults, Policy as PolicyMsg},
    sensor_msgs::JointState,
    srv::{
        ListPolicies, ListPoliciesResponse, SetLegFault, SetLegFaultResponse, SwapPolicy,
        SwapPolicyResponse,
    },
    trajectory_msgs::JointTrajectory,
};
use futures::StreamExt;
use robot_model::RobotModel;
use ros_glue::{
    NodeBuilder, ParamValue, RosNode, ServiceCall,
    params::ParamChange,
    qos,
    ros2_client::{Gid, MessageInfo, QosProfile, Subscription, qos::History},
    service_channel,
};
use tokio::sync::{broadcast, mpsc};

use crate::{
    config::{ManagerConfig, names},
    error::ManagerError,
    faults::{FaultMap, FaultSource, bridge_follows_commands, format_legs, leg_reports},
    library::{PolicyLibrary, ScanReport},
    manager::ManagerCore,
    outputs::Outputs,
    state::{self, SavedState},
    tracking::TrackingMonitor,
};

/// The node's default name.
pub const NODE_NAME: &str = "policy_manager";

/// QoS of the monitoring subscriptions (`joint_states`, `joint_trajectory`,
/// `diagnostics`): best effort, so that they match reliable and best-effort writers alike,
/// keep last 20.
pub const MONITOR_QOS: QosProfile = qos::SENSOR.history(History::KeepLast { depth: 20 });

/// A builder for this node with its default name (add `.args(..)`, `.domain_id(..)`...).
pub fn builder() -> NodeBuilder {
    RosNode::builder(NODE_NAME)
}

/// Runs the node (built from `builder`) until SIGINT (Ctrl-C) or SIGTERM.
pub async fn run(builder: NodeBuilder) -> Result<(), ManagerError> {
    run_until(builder, async {
        let which = ros_glue::shutdown_signal().await;
        log::info!("{which}, stopping");
    })
    .await
}

async fn recv_opt<T>(rx: &mut Option<mpsc::Receiver<T>>) -> Option<T> {
    match rx {
        Some(rx) => rx.recv().await,
        None => std::future::pending().await,
    }
}

fn log_scan(report: &ScanReport) {
    if let Some(e) = &report.dir_error {
        log::warn!("{e}");
    }
    for name in &report.added {
        log::info!("policy library: added {name}");
    }
    for name in &report.updated {
        log::info!(
            "policy library: reloaded {name} (changed on disk; swap to it again to run the new version)"
        );
    }
    for name in &report.removed {
        log::warn!("policy library: {name} is gone");
    }
    for f in &report.failed {
        log::warn!("policy library: skipped {}: {}", f.path.display(), f.error);
    }
}

/// Runs the node until `shutdown` completes. Start-up errors (parameters, robot, fault
/// map) are returned; at run time bad requests are answered and bad input logged.
pub async fn run_until(
    builder: NodeBuilder,
    shutdown: impl Future<Output = ()>,
) -> Result<(), ManagerError> {
    let mut node = builder.build()?;
    let config = ManagerConfig::declare(node.params())?;
    let (robot, mut core) = start_core(&config)?;
    let fqn = node.fully_qualified_name().to_string();
    let clock = node.clock().clone();
    let Endpoints {
        out,
        mut swap_calls,
        mut list_calls,
        mut fault_calls,
        faults_in,
        faults_latched,
        controller_state,
        mut joint_states,
        mut commands,
        mut diagnostics,
    } = Endpoints::open(&mut node, &config, &fqn)?;
    let own_faults = out.faults.gid();
    // ros2 param set /policy_manager tracking.tolerance_rad 0.5
    let params = node.params().clone();
    let param_changes = params.subscribe();
    let mut rescan = tokio::time::interval(Duration::from_secs_f64(if config.rescan_s > 0.0 {
        config.rescan_s
    } else {
        3600.0
    }));
    rescan.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    rescan.tick().await; // the first tick is immediate: the library was just read

    let faults_stream = faults_in.async_stream();
    let latched_stream = faults_latched.async_stream();
    futures::pin_mut!(faults_stream, latched_stream);
    let seen = {
        let controller_stream = controller_state.async_stream();
        futures::pin_mut!(controller_stream);
        listen_for_running_state(
            Duration::from_secs_f64(config.recovery_wait_s),
            &mut latched_stream,
            &mut controller_stream,
            own_faults,
        )
        .await
    };
    recover(&mut core, &out, &seen);
    drop(controller_state);

    out.publish_policy(&core);
    out.publish_faults(&core, clock.now(), core.last_source().as_str());
    out.publish_status(&core, clock.now());
    out.save_state(&core);
    log::info!(
        "{fqn} up: robot {}, library {} ({} policies), active {:?}, fault map {:?}",
        config.robot,
        config.policy_dir.display(),
        core.library().len(),
        core.active_name(),
        config.fault_policies
    );

    let mut m = Manager {
        monitor: TrackingMonitor::new(&robot.spec, config.tracking),
        // What the bridges last said in `diagnostics` (follows_commands); until they say,
        // tracking waits unless told not to (tracking.needs_bridge_report).
        bridge_follows: !(config.tracking_needs_bridge_report && config.diagnostics_enabled),
        recover_on_ok: config.recover_on_ok,
        own_faults,
        faults_seen: seen_samples(&seen),
        core,
        out,
        clock,
        params,
        param_changes,
    };
    // Volatile and latched samples alike: a latched writer's sample comes on both, and
    // `Manager::faults_seen` applies each sample once, in its writer's order.
    let mut all_faults = futures::stream::select(faults_stream, latched_stream);
    tokio::pin!(shutdown);

    loop {
        tokio::select! {
            Some(call) = swap_calls.recv() => m.on_swap(call),
            Some(call) = list_calls.recv() => m.on_list(call),
            Some(call) = fault_calls.recv() => m.on_set_leg_fault(call),
            Some(sample) = all_faults.next() => m.on_leg_faults_sample(sample),
            Some(cmd) = recv_opt(&mut commands) => m.on_command(&cmd),
            Some(js) = recv_opt(&mut joint_states) => m.on_joint_states(&js),
            Some(d) = recv_opt(&mut diagnostics) => m.on_diagnostics(&d),
            _ = rescan.tick(), if config.rescan_s > 0.0 => m.on_rescan(),
            change = m.param_changes.recv() => m.on_param_event(change),
            () = &mut shutdown => break,
        }
    }
    log::info!("{fqn} stopping");
    Ok(())
}

/// The node's publishers, services and subscriptions, as [`Endpoints::open`] creates them.
struct Endpoints {
    out: Outputs,
    swap_calls: mpsc::Receiver<ServiceCall<SwapPolicy>>,
    list_calls: mpsc::Receiver<ServiceCall<ListPolicies>>,
    fault_calls: mpsc::Receiver<ServiceCall<SetLegFault>>,
    faults_in: Subscription<LegFaults>,
    faults_latched: Subscription<LegFaults>,
    controller_state: Subscription<ControllerState>,
    /// `None` unless `tracking.enabled`.
    joint_states: Option<mpsc::Receiver<JointState>>,
    /// `None` unless `tracking.enabled`.
    commands: Option<mpsc::Receiver<JointTrajectory>>,
    /// `None` unless `diagnostics.enabled`.
    diagnostics: Option<mpsc::Receiver<DiagnosticArray>>,
}

impl Endpoints {
    fn open(node: &mut RosNode, config: &ManagerConfig, fqn: &str) -> Result<Self, ManagerError> {
        let out = Outputs {
            // ros2 topic echo --qos-durability transient_local --qos-reliability reliable /active_policy
            policy: node.publisher::<PolicyMsg>("active_policy", qos::LATCHED)?,
            // ros2 topic echo --qos-durability transient_local --qos-reliability reliable /leg_faults
            faults: node.publisher::<LegFaults>("leg_faults", qos::LATCHED)?,
            // ros2 topic echo /diagnostics
            diagnostics: node.publisher::<DiagnosticArray>("diagnostics", qos::STATE)?,
            fqn: fqn.to_string(),
            state_file: config.state_file.as_ref().map(|f| {
                if f.as_os_str().is_empty() {
                    state::default_state_file(node.domain_id(), fqn)
                } else {
                    f.clone()
                }
            }),
        };
        Ok(Self {
            out,
            // ros2 service call /policy_manager/swap_policy cpg_rbf_msgs/srv/SwapPolicy "{name: morf_d_semi_indirect}"
            swap_calls: service_channel::<SwapPolicy>(node, "~/swap_policy")?,
            // ros2 service call /policy_manager/list_policies cpg_rbf_msgs/srv/ListPolicies
            list_calls: service_channel::<ListPolicies>(node, "~/list_policies")?,
            // ros2 service call /policy_manager/set_leg_fault cpg_rbf_msgs/srv/SetLegFault "{legs: [R2], broken: true}"
            fault_calls: service_channel::<SetLegFault>(node, "~/set_leg_fault")?,
            // ros2 topic pub --once /leg_faults cpg_rbf_msgs/msg/LegFaults "{broken_legs: [R2], source: topic}"
            // Reliable and volatile, so that it matches volatile (`ros2 topic pub`) and latched
            // publishers alike (a transient-local reader would not match a volatile writer).
            faults_in: node.subscription::<LegFaults>("leg_faults", qos::COMMAND)?,
            // The same topic latched: a bridge's last sample (its servo faults) reaches a
            // manager started (or restarted) after it.
            faults_latched: node.subscription::<LegFaults>("leg_faults", qos::LATCHED)?,
            // ros2 topic echo /cpg_rbf_controller/state: which policy the controller runs.
            controller_state: node
                .subscription::<ControllerState>(&config.controller_state_topic, qos::STATE)?,
            // ros2 topic pub /joint_states sensor_msgs/msg/JointState "{...}" (from the robot bridge)
            joint_states: if config.tracking_enabled {
                Some(node.subscribe_channel::<JointState>("joint_states", MONITOR_QOS, 64)?)
            } else {
                None
            },
            // the controller's commands, as on `ros2 topic echo /joint_trajectory`
            commands: if config.tracking_enabled {
                Some(node.subscribe_channel::<JointTrajectory>(
                    "joint_trajectory",
                    MONITOR_QOS,
                    64,
                )?)
            } else {
                None
            },
            // servo errors: ros2 topic pub --once /diagnostics diagnostic_msgs/msg/DiagnosticArray "{...}"
            diagnostics: if config.diagnostics_enabled {
                Some(node.subscribe_channel::<DiagnosticArray>("diagnostics", MONITOR_QOS, 64)?)
            } else {
                None
            },
        })
    }
}

/// The robot and the manager core from the configuration: the robot loaded, the policy
/// folder read, the fault map checked against the robot, the initial policy started.
fn start_core(config: &ManagerConfig) -> Result<(RobotModel, ManagerCore), ManagerError> {
    let robot = RobotModel::load_by_name(&config.robot).map_err(|source| ManagerError::Robot {
        name: config.robot.clone(),
        source: Box::new(source),
    })?;
    if config.policy_dir.exists() && !config.policy_dir.is_dir() {
        return Err(ManagerError::PolicyDir {
            path: config.policy_dir.clone(),
        });
    }
    let fault_map = FaultMap::parse(&config.fault_policies, &robot.spec)?;
    let mut core = ManagerCore::new(
        robot.clone(),
        PolicyLibrary::new(&config.policy_dir),
        fault_map,
    );
    let (report, _) = core.rescan();
    log_scan(&report);
    for (legs, name) in core.fault_map().entries() {
        if core.library().get(name).is_none() {
            log::warn!(
                "fault_policies: {}={name} is not in the library (yet)",
                format_legs(legs)
            );
        }
    }
    let started = core.start(&config.initial_policy);
    if started.success {
        log::info!("{}", started.message);
    } else {
        log::warn!("{}", started.message);
    }
    Ok((robot, core))
}

/// The running node's state: one method per kind of event of the loop in [`run_until`].
struct Manager {
    core: ManagerCore,
    out: Outputs,
    clock: ros_glue::RosClock,
    params: ros_glue::Params,
    /// `ros2 param set` of this node's parameters.
    param_changes: broadcast::Receiver<ParamChange>,
    /// Our own `leg_faults` publisher (its latched samples come back: ignored).
    own_faults: Gid,
    /// The `leg_faults` samples already applied, per publisher.
    faults_seen: NewestSamples,
    monitor: TrackingMonitor,
    /// Whether the bridges follow their commands (`follows_commands` in diagnostics).
    bridge_follows: bool,
    /// `diagnostics.recover_on_ok` (live).
    recover_on_ok: bool,
}

impl Manager {
    fn now_s(&self) -> f64 {
        self.clock.now().as_secs_f64()
    }

    fn rescan(&mut self) {
        rescan_now(&mut self.core, &self.out, &self.clock);
    }

    /// `~/swap_policy`.
    fn on_swap(&mut self, call: ServiceCall<SwapPolicy>) {
        let reply = self.swap(&call.request.name);
        call.reply(reply);
    }

    fn swap(&mut self, name: &str) -> SwapPolicyResponse {
        self.rescan();
        let o = self.core.swap(name);
        self.out.apply(
            &self.core,
            &o,
            self.clock.now(),
            self.core.last_source(),
            &format!("swap_policy {:?}", crate::manager::shown(name)),
        );
        SwapPolicyResponse {
            success: o.success,
            message: o.message,
            active_policy: o.active_policy,
        }
    }

    /// `~/list_policies`.
    fn on_list(&mut self, call: ServiceCall<ListPolicies>) {
        let reply = self.list();
        call.reply(reply);
    }

    fn list(&mut self) -> ListPoliciesResponse {
        self.rescan();
        let l = self.core.list();
        ListPoliciesResponse {
            names: l.names,
            robots: l.robots,
            encodings: l.encodings,
            active_policy: l.active_policy,
        }
    }

    /// `~/set_leg_fault`.
    fn on_set_leg_fault(&mut self, call: ServiceCall<SetLegFault>) {
        let reply = self.set_leg_fault(&call.request.legs, call.request.broken);
        call.reply(reply);
    }

    fn set_leg_fault(&mut self, legs: &[String], broken: bool) -> SetLegFaultResponse {
        self.rescan();
        let o = self.core.set_leg_fault(legs, broken, FaultSource::Service);
        self.out.apply(
            &self.core,
            &o,
            self.clock.now(),
            FaultSource::Service,
            &format!(
                "set_leg_fault {:?} broken={broken}",
                crate::manager::shown(&legs.join(","))
            ),
        );
        SetLegFaultResponse {
            success: o.success,
            message: o.message,
            active_policy: o.active_policy,
        }
    }

    /// A `leg_faults` sample (volatile or latched): another node's is applied, our own
    /// ignored.
    fn on_leg_faults_sample<E: std::fmt::Debug>(
        &mut self,
        sample: Result<(LegFaults, MessageInfo), E>,
    ) {
        match sample {
            Ok((msg, info))
                if info.publisher_gid() != self.own_faults
                    && self
                        .faults_seen
                        .is_new(info.publisher_gid(), info.sequence_number()) =>
            {
                self.on_leg_faults(&msg)
            }
            Ok(_) => {}
            Err(e) => log::warn!("leg_faults: undecodable sample: {e:?}"),
        }
    }

    /// A `leg_faults` sample of another node: the complete set its source finds broken.
    fn on_leg_faults(&mut self, msg: &LegFaults) {
        let source = FaultSource::from_msg(&msg.source);
        let o = self.core.set_broken_legs(&msg.broken_legs, source);
        self.out.apply(
            &self.core,
            &o,
            self.clock.now(),
            source,
            &format!(
                "leg_faults {:?} from {:?}",
                crate::manager::shown(&msg.broken_legs.join(",")),
                crate::manager::shown(&msg.source)
            ),
        );
    }

    /// The time a message describes, s: its stamp when that is within the tracking's
    /// `stale_s` of this node's clock (the same clock: sim time, or hosts kept in sync),
    /// else when it arrived (no stamp, or a host whose clock is off).
    fn message_time_s(&self, stamp: &cpg_rbf_msgs::builtin_interfaces::Time) -> f64 {
        let now_s = self.now_s();
        let t = stamp.as_secs_f64();
        if (t - now_s).abs() <= self.monitor.settings().stale_s {
            t
        } else {
            now_s
        }
    }

    /// A controller command (joint tracking's reference), for the time it is stamped with.
    fn on_command(&mut self, cmd: &JointTrajectory) {
        if let Some(point) = cmd.points.first() {
            let t_s = self.message_time_s(&cmd.header.stamp);
            self.monitor
                .on_command(&cmd.joint_names, &point.positions, t_s);
        }
    }

    /// Measured joints: legs whose joints do not follow their commands are faulty.
    fn on_joint_states(&mut self, js: &JointState) {
        // Joints that do not follow are no fault while the bridge is not following
        // commands at all (standing up, torque off, e-stop).
        let faults = if self.bridge_follows {
            let t_s = self.message_time_s(&js.header.stamp);
            self.monitor
                .on_state(&js.name, &js.position, t_s, &self.core.broken_legs())
        } else {
            Vec::new()
        };
        for f in faults {
            log::warn!("{f}: leg faulty");
            let o = self.core.set_leg_fault(
                std::slice::from_ref(&f.leg),
                true,
                FaultSource::JointTracking,
            );
            self.out.apply(
                &self.core,
                &o,
                self.clock.now(),
                FaultSource::JointTracking,
                "joint tracking",
            );
        }
    }

    /// A bridge's diagnostics: whether it follows commands, servo errors per leg.
    fn on_diagnostics(&mut self, d: &DiagnosticArray) {
        if let Some(follows) = bridge_follows_commands(d) {
            if self.bridge_follows && !follows {
                self.monitor.disarm();
            }
            self.bridge_follows = follows;
        }
        let (reports, warnings) = leg_reports(d, self.core.robot());
        for w in warnings {
            log::warn!("{w}");
        }
        let broken: Vec<String> = reports
            .iter()
            .filter(|r| r.broken)
            .map(|r| r.leg.clone())
            .collect();
        if !broken.is_empty() {
            let o = self
                .core
                .set_leg_fault(&broken, true, FaultSource::ServoError);
            if o.faults_changed {
                for r in reports.iter().filter(|r| r.broken) {
                    log::warn!("servo error on leg {}: {}", r.leg, r.what);
                }
            }
            self.out.apply(
                &self.core,
                &o,
                self.clock.now(),
                FaultSource::ServoError,
                "servo error",
            );
        }
        let cleared: Vec<String> = reports
            .iter()
            .filter(|r| !r.broken)
            .map(|r| r.leg.clone())
            .collect();
        if self.recover_on_ok
            && !cleared.is_empty()
            && let Some(o) = self.core.clear_servo_faults(&cleared)
        {
            self.out.apply(
                &self.core,
                &o,
                self.clock.now(),
                FaultSource::ServoError,
                "servo fault cleared",
            );
        }
    }

    /// The periodic rescan of the policy folder.
    fn on_rescan(&mut self) {
        self.rescan();
        self.out.publish_status(&self.core, self.clock.now());
    }

    /// What the parameter store said: a change, changes lost to a slow loop (the next one
    /// reads every setting again), or the store's sender gone (subscribed again).
    fn on_param_event(&mut self, event: Result<ParamChange, broadcast::error::RecvError>) {
        match event {
            Ok(change) => self.on_param_change(&change.name, &change.value),
            Err(broadcast::error::RecvError::Lagged(_)) => {}
            Err(broadcast::error::RecvError::Closed) => {
                self.param_changes = self.params.subscribe()
            }
        }
    }

    /// `ros2 param set`: the live tracking settings and `diagnostics.recover_on_ok`.
    fn on_param_change(&mut self, name: &str, value: &ParamValue) {
        match (name, value) {
            (
                names::TRACKING_TOLERANCE_RAD
                | names::TRACKING_TIME_S
                | names::TRACKING_FOLLOW_RATIO
                | names::TRACKING_STALE_S,
                ParamValue::Double(_),
            ) => {
                let p = &self.params;
                let mut s = self.monitor.settings();
                s.tolerance_rad = p
                    .get(names::TRACKING_TOLERANCE_RAD)
                    .unwrap_or(s.tolerance_rad);
                s.time_s = p.get(names::TRACKING_TIME_S).unwrap_or(s.time_s);
                s.follow_ratio = p
                    .get(names::TRACKING_FOLLOW_RATIO)
                    .unwrap_or(s.follow_ratio);
                s.stale_s = p.get(names::TRACKING_STALE_S).unwrap_or(s.stale_s);
                self.monitor.set_settings(s);
                log::info!("tracking settings now {s:?}");
            }
            (names::DIAGNOSTICS_RECOVER_ON_OK, ParamValue::Bool(b)) => self.recover_on_ok = *b,
            _ => {}
        }
    }
}

/// The newest sample sequence number applied per publisher. A latched writer's sample
/// reaches both `leg_faults` readers (volatile and latched), in any interleaving: a
/// sample is applied only when it is newer than every one applied from its publisher,
/// so a late copy of an old sample never undoes a newer one.
#[derive(Debug, Default)]
struct NewestSamples(HashMap<Gid, i64>);

impl NewestSamples {
    /// Whether `sequence` of `publisher` is newer than what was applied; if so it is
    /// recorded as applied.
    fn is_new(&mut self, publisher: Gid, sequence: i64) -> bool {
        match self.0.get(&publisher) {
            Some(&newest) if sequence <= newest => false,
            _ => {
                self.0.insert(publisher, sequence);
                true
            }
        }
    }
}

/// The samples a starting manager applied while it listened ([`recover`]).
fn seen_samples(seen: &RunningState) -> NewestSamples {
    let mut samples = NewestSamples::default();
    for (gid, sequence, _) in &seen.faults {
        samples.is_new(*gid, *sequence);
    }
    samples
}

/// What the running suite said while a starting manager listened.
#[derive(Debug, Default)]
struct RunningState {
    /// The last `leg_faults` sample of each other publisher (a bridge's latched servo
    /// faults) and its sequence number, in arrival order.
    faults: Vec<(Gid, i64, LegFaults)>,
    /// The policy the controller runs, if it said.
    controller_policy: Option<String>,
}

/// Listens up to `wait` for other nodes' latched `leg_faults` and the controller's state;
/// returns early once both were heard.
async fn listen_for_running_state<F, C, E1, E2>(
    wait: Duration,
    faults: &mut F,
    controller: &mut C,
    own_faults: Gid,
) -> RunningState
where
    F: futures::Stream<Item = Result<(LegFaults, MessageInfo), E1>> + Unpin,
    C: futures::Stream<Item = Result<(ControllerState, MessageInfo), E2>> + Unpin,
    E1: std::fmt::Debug,
    E2: std::fmt::Debug,
{
    let mut seen = RunningState::default();
    if wait.is_zero() {
        return seen;
    }
    let start = Instant::now();
    let deadline = tokio::time::sleep(wait);
    tokio::pin!(deadline);
    loop {
        tokio::select! {
            Some(item) = faults.next() => match item {
                Ok((msg, info)) => {
                    let gid = info.publisher_gid();
                    if gid != own_faults {
                        seen.faults.retain(|(g, _, _)| *g != gid);
                        seen.faults.push((gid, info.sequence_number(), msg));
                    }
                }
                Err(e) => log::warn!("leg_faults: undecodable sample: {e:?}"),
            },
            Some(item) = controller.next() => match item {
                Ok((msg, _)) => seen.controller_policy = Some(msg.active_policy),
                Err(e) => log::warn!("controller state: undecodable sample: {e:?}"),
            },
            () = &mut deadline => break,
        }
        if seen.controller_policy.is_some() && !seen.faults.is_empty() {
            break;
        }
    }
    log::info!(
        "listened {:.2} s for the running suite: controller runs {:?}, leg_faults from {} other publisher(s)",
        start.elapsed().as_secs_f64(),
        seen.controller_policy
            .as_deref()
            .unwrap_or("(no state heard)"),
        seen.faults.len()
    );
    seen
}

/// Resumes what a restarted manager must not forget before it publishes: its saved state
/// if the controller runs the saved policy (otherwise the file is from an earlier
/// session), then the servo faults the bridges latched on `leg_faults`.
fn recover(core: &mut ManagerCore, out: &Outputs, seen: &RunningState) {
    if let Some(path) = &out.state_file {
        match state::load(path) {
            Ok(None) => {}
            Ok(Some(saved)) => resume_saved(core, path, &saved, seen),
            Err(e) => log::warn!("state_file: not resumed: {e}"),
        }
    }
    for (_, _, msg) in &seen.faults {
        let source = FaultSource::from_msg(&msg.source);
        let o = core.set_broken_legs(&msg.broken_legs, source);
        if o.faults_changed || o.policy_changed {
            log::info!(
                "recovered leg_faults {:?} from {:?} (latched): {}",
                msg.broken_legs,
                msg.source,
                o.message
            );
        } else if !o.success {
            log::warn!(
                "latched leg_faults {:?} refused: {}",
                msg.broken_legs,
                o.message
            );
        }
    }
}

fn resume_saved(
    core: &mut ManagerCore,
    path: &std::path::Path,
    saved: &SavedState,
    seen: &RunningState,
) {
    match seen.controller_policy.as_deref() {
        Some(running) if !running.is_empty() && running == saved.active_policy => {
            let o = core.restore(saved);
            if o.success {
                log::info!("state_file {}: {}", path.display(), o.message);
            } else {
                log::warn!("state_file {}: {}", path.display(), o.message);
            }
        }
        running => log::info!(
            "state_file {}: not resumed (saved {:?} with broken legs [{}], the controller runs {:?}): a fresh start",
            path.display(),
            saved.active_policy,
            saved
                .broken_legs
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", "),
            running.unwrap_or("(no state heard)")
        ),
    }
}

/// Re-reads the policy folder, logs what changed, publishes a pending policy that just
/// became active.
fn rescan_now(core: &mut ManagerCore, out: &Outputs, clock: &ros_glue::RosClock) {
    let (report, outcome) = core.rescan();
    log_scan(&report);
    if let Some(o) = outcome {
        out.apply(core, &o, clock.now(), core.last_source(), "library rescan");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gid(n: u8) -> Gid {
        let mut bytes = [0u8; 16];
        bytes[0] = n;
        Gid::from(bytes)
    }

    #[test]
    fn a_late_copy_of_an_older_sample_is_not_applied_again() {
        let mut seen = NewestSamples::default();
        // Writer 1's samples 1 and 2 on the volatile reader, then both again on the latched.
        assert!(seen.is_new(gid(1), 1));
        assert!(seen.is_new(gid(1), 2));
        assert!(!seen.is_new(gid(1), 1));
        assert!(!seen.is_new(gid(1), 2));
        // Another writer's numbers are its own.
        assert!(seen.is_new(gid(2), 1));
        assert!(seen.is_new(gid(1), 3));
    }
}
