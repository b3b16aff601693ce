//! The node over a [`RobotBackend`]: one loop that ticks the backend (paced on wall time,
//! or in lockstep with the commands), checks and applies commands, publishes state and
//! diagnostics, and serves the bridge services. The endpoints, parameters and the
//! diagnostics format are written once, in the crate README (the crate doc).

use std::sync::Arc;
use std::time::{Duration, Instant};

use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    diagnostic_msgs::DiagnosticArray,
    msg::LegFaults,
    nav_msgs::Odometry,
    rosgraph_msgs::Clock,
    sensor_msgs::{Imu, JointState},
    srv::{SetLegBroken, SetLegBrokenResponse},
    std_srvs::{Trigger, TriggerResponse},
    trajectory_msgs::JointTrajectory,
};
use ros_glue::service::{ServiceCall, service_channel};
use ros_glue::{
    RosNode, qos,
    ros2_client::{Publisher, Subscription},
};
use ticker::SteadyTicker;
use tokio::sync::{Notify, mpsc};

use crate::backend::{RobotBackend, SignalStop, StatusReport};
use crate::command::{AcceptedCommand, CommandChecker, DropWarnings, Rejected};
use crate::error::BridgeError;
use crate::monitor::{BridgeMonitor, MAX_RECORDED};
use crate::settings::{BridgeSettings, Pacing};
use crate::{diagnostics, messages};

/// A bridge loop running on a tokio task.
#[derive(Debug)]
pub struct RunningBridge {
    monitor: BridgeMonitor,
    stop: Arc<Notify>,
    task: tokio::task::JoinHandle<Result<(), BridgeError>>,
    name: String,
}

impl RunningBridge {
    /// Counters and recordings.
    pub fn monitor(&self) -> &BridgeMonitor {
        &self.monitor
    }

    /// The node's fully qualified name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Asks the loop to stop (the backend's `shutdown` runs) and waits for it.
    pub async fn stop(self) -> Result<(), BridgeError> {
        self.stop.notify_one();
        self.wait().await
    }

    /// Waits until the loop ends by itself (a signal when `handle_signals`, a fatal error).
    pub async fn wait(self) -> Result<(), BridgeError> {
        match self.task.await {
            Ok(r) => r,
            Err(e) => Err(BridgeError::backend("the bridge loop", e)),
        }
    }
}

/// Creates the bridge's endpoints on `node` and starts its loop on a tokio task (must be
/// called inside a multi-threaded tokio runtime; the node moves into the task).
pub fn spawn_bridge<B: RobotBackend>(
    mut node: RosNode,
    backend: B,
    settings: BridgeSettings,
) -> Result<RunningBridge, BridgeError> {
    // ros2 topic pub /joint_trajectory trajectory_msgs/msg/JointTrajectory "{...}"
    // Polled directly by the loop (no forwarding task: one scheduling hop less per command).
    let commands = node.subscription::<JointTrajectory>("joint_trajectory", qos::COMMAND)?;
    // ros2 topic echo /joint_states
    let joint_states = node.publisher::<JointState>("joint_states", qos::SENSOR)?;
    // ros2 topic echo /imu
    let imu = if backend.has_imu() {
        Some(node.publisher::<Imu>("imu", qos::SENSOR)?)
    } else {
        None
    };
    // ros2 topic echo /odom
    let odom = if backend.has_odometry() {
        Some(node.publisher::<Odometry>("odom", qos::SENSOR)?)
    } else {
        None
    };
    // ros2 topic echo /clock
    let clock = if backend.sim_time().is_some() {
        Some(node.publisher::<Clock>("/clock", qos::CLOCK)?)
    } else {
        None
    };
    // ros2 topic echo /diagnostics
    let diagnostics = node.publisher::<DiagnosticArray>("diagnostics", qos::STATE)?;
    // ros2 topic echo --qos-durability transient_local /leg_faults
    let leg_faults = node.publisher::<LegFaults>("leg_faults", qos::LATCHED)?;
    // ros2 service call /<node>/reset std_srvs/srv/Trigger
    let reset = service_channel::<Trigger>(&mut node, "~/reset")?;
    // ros2 service call /<node>/set_leg_broken cpg_rbf_msgs/srv/SetLegBroken "{leg: L2, broken: true}"
    let set_leg = service_channel::<SetLegBroken>(&mut node, "~/set_leg_broken")?;
    // ros2 service call /<node>/<trigger> std_srvs/srv/Trigger (e.g. estop, reset_estop)
    let (trigger_tx, triggers) = mpsc::channel(16);
    let trigger_names: Vec<&'static str> = backend.triggers().iter().map(|t| t.name).collect();
    for (k, spec) in backend.triggers().into_iter().enumerate() {
        let mut rx = service_channel::<Trigger>(&mut node, &format!("~/{}", spec.name))?;
        let tx = trigger_tx.clone();
        let task = tokio::spawn(async move {
            while let Some(call) = rx.recv().await {
                if tx.send((k, call)).await.is_err() {
                    break;
                }
            }
        });
        node.attach_task(task);
        log::info!("service ~/{}: {}", spec.name, spec.description);
    }

    let monitor = BridgeMonitor::default();
    let stop = Arc::new(Notify::new());
    if settings.handle_signals {
        spawn_signal_task(backend.signal_stop(), Arc::clone(&stop))?;
    }
    let n = backend.joints().len();
    {
        let mut m = monitor.lock();
        m.last_targets_rad = vec![f64::NAN; n];
    }
    let name = node.fully_qualified_name().to_string();
    let node_name = node.name().to_string();
    let checker = CommandChecker::new(backend.joints(), settings.command_max_age)
        .with_max_future(settings.command_max_future);
    let bridge = Bridge {
        checker,
        warnings: DropWarnings::new(settings.drop_warning_period),
        endpoints: Endpoints {
            joint_states,
            imu,
            odom,
            clock,
            diagnostics,
            leg_faults,
        },
        node_name,
        trigger_names,
        backend,
        settings,
        monitor: monitor.clone(),
        drops_at_last_diagnostics: 0,
        published_faults: Vec::new(),
        published_follows: None,
        blocking: false,
    };
    let task = tokio::spawn(bridge.run(
        node,
        Inputs {
            commands,
            reset,
            set_leg,
            triggers,
            _trigger_tx: trigger_tx,
        },
        Arc::clone(&stop),
    ));
    Ok(RunningBridge {
        monitor,
        stop,
        task,
        name,
    })
}

fn spawn_signal_task(hook: Option<SignalStop>, stop: Arc<Notify>) -> Result<(), BridgeError> {
    use tokio::signal::unix::{SignalKind, signal};
    let mut term = signal(SignalKind::terminate())
        .map_err(|e| BridgeError::backend("installing the SIGTERM handler", e))?;
    let mut int = signal(SignalKind::interrupt())
        .map_err(|e| BridgeError::backend("installing the SIGINT handler", e))?;
    tokio::spawn(async move {
        let which = tokio::select! {
            _ = term.recv() => "SIGTERM",
            _ = int.recv() => "SIGINT",
        };
        log::warn!("{which}: stopping");
        if let Some(hook) = &hook {
            match hook() {
                Ok(()) => log::warn!("{which}: robot made safe"),
                Err(e) => log::error!("{which}: making the robot safe failed: {e}"),
            }
        }
        stop.notify_one();
    });
    Ok(())
}

struct Endpoints {
    joint_states: Publisher<JointState>,
    imu: Option<Publisher<Imu>>,
    odom: Option<Publisher<Odometry>>,
    clock: Option<Publisher<Clock>>,
    diagnostics: Publisher<DiagnosticArray>,
    leg_faults: Publisher<LegFaults>,
}

struct Inputs {
    commands: Subscription<JointTrajectory>,
    reset: mpsc::Receiver<ServiceCall<Trigger>>,
    set_leg: mpsc::Receiver<ServiceCall<SetLegBroken>>,
    triggers: mpsc::Receiver<(usize, ServiceCall<Trigger>)>,
    // Keeps `triggers` open when the backend has none.
    _trigger_tx: mpsc::Sender<(usize, ServiceCall<Trigger>)>,
}

struct Bridge<B> {
    backend: B,
    settings: BridgeSettings,
    checker: CommandChecker,
    warnings: DropWarnings,
    endpoints: Endpoints,
    node_name: String,
    trigger_names: Vec<&'static str>,
    monitor: BridgeMonitor,
    drops_at_last_diagnostics: u64,
    published_faults: Vec<String>,
    /// `follows_commands` as last published in diagnostics.
    published_follows: Option<bool>,
    blocking: bool,
}

/// What ended a wait phase of the loop.
enum Wake {
    Tick,
    Stop,
}

/// Re-publish `/clock` this often while a lockstep tick waits for its command (a
/// controller that missed the best-effort sample catches up without the timeout).
const CLOCK_REPUBLISH: Duration = Duration::from_millis(20);

impl<B: RobotBackend> Bridge<B> {
    async fn run(
        mut self,
        node: RosNode,
        mut inputs: Inputs,
        stop: Arc<Notify>,
    ) -> Result<(), BridgeError> {
        use futures::StreamExt;
        let commands = inputs.commands.async_stream();
        futures::pin_mut!(commands);
        self.blocking = self.backend_blocks();
        let period = self.backend.period();
        let mut ticker = match self.settings.pacing {
            // The suite's one tick rule (crate `ticker`): deadlines on a fixed grid, a late
            // tick fires once, the deadlines passed over counted in `missed_ticks`.
            Pacing::Paced => Some(
                SteadyTicker::start(
                    "bridge-ticker",
                    period,
                    Arc::clone(&self.monitor.missed_ticks),
                )
                .map_err(|e| BridgeError::backend("starting the ticker thread", e))?,
            ),
            Pacing::Lockstep { .. } => None,
        };
        let mut diag = tokio::time::interval(self.settings.diagnostics_period);
        diag.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        log::info!(
            "{}: robot {} with {} joints, {} mode, period {:.4} s",
            node.fully_qualified_name(),
            self.backend.robot(),
            self.backend.joints().len(),
            self.settings.pacing.as_str(),
            period.as_secs_f64()
        );
        self.publish_state(&node);
        let mut last_tick_at: Option<Instant> = None;
        let result = loop {
            // Wait for the next tick, handling commands and services meanwhile.
            let tick_time = self.now(&node);
            let lockstep_deadline = match self.settings.pacing {
                Pacing::Lockstep { timeout } => Some(tokio::time::Instant::now() + timeout),
                Pacing::Paced => None,
            };
            let mut clock_again = tokio::time::Instant::now() + CLOCK_REPUBLISH;
            let wake = loop {
                // Services and diagnostics before commands: they are rare and cheap, and in
                // lockstep a command can be ready at every poll (the controller answers each
                // tick at once), which would starve whatever is polled after it.
                tokio::select! {
                    biased;
                    _ = stop.notified() => break Wake::Stop,
                    Some(call) = inputs.reset.recv() => self.on_reset(call),
                    Some(call) = inputs.set_leg.recv() => self.on_set_leg(&node, call),
                    Some((k, call)) = inputs.triggers.recv() => self.on_trigger(k, call),
                    _ = diag.tick() => self.publish_diagnostics(&node),
                    Some(scheduled) = async { ticker.as_mut()?.tick().await }, if ticker.is_some() => {
                        let now = Instant::now();
                        if let Some(r) = self.monitor.lock().recording.as_mut()
                            && r.tick_lateness.len() < MAX_RECORDED
                        {
                            r.tick_lateness.push(now.saturating_duration_since(scheduled));
                            if let Some(prev) = last_tick_at {
                                r.tick_intervals.push(now.saturating_duration_since(prev));
                            }
                        }
                        last_tick_at = Some(now);
                        break Wake::Tick;
                    }
                    Some(item) = commands.next() => match item {
                        Ok((msg, _)) => {
                            let releases = self.on_command(&node, &msg, tick_time);
                            if releases && lockstep_deadline.is_some() {
                                break Wake::Tick;
                            }
                        }
                        Err(e) => log::warn!("joint_trajectory: undecodable sample dropped: {e:?}"),
                    },
                    _ = sleep_until_opt(lockstep_deadline) => {
                        self.monitor.lock().lockstep_timeouts += 1;
                        break Wake::Tick;
                    }
                    _ = tokio::time::sleep_until(clock_again), if lockstep_deadline.is_some() => {
                        self.publish_clock();
                        clock_again = tokio::time::Instant::now() + CLOCK_REPUBLISH;
                    }
                }
            };
            if matches!(wake, Wake::Stop) {
                break Ok(());
            }
            let now = Instant::now();
            let step = self.call(|b| b.step(now));
            if let Err(e) = step
                && let Some(n) = self.warnings.should_warn("tick_failed", now)
            {
                log::error!(
                    "{}: tick failed: {e}{}",
                    node.fully_qualified_name(),
                    suppressed(n)
                );
            }
            self.monitor.lock().ticks += 1;
            self.publish_state(&node);
            self.check_faults(&node);
        };
        match self.call(|b| b.shutdown()) {
            Ok(msg) => log::info!("{}: {msg}", node.fully_qualified_name()),
            Err(e) => log::error!("{}: shutdown: {e}", node.fully_qualified_name()),
        }
        drop(ticker.take());
        drop(node);
        result
    }

    fn backend_blocks(&self) -> bool {
        // Hardware backends block on the bus; with a multi-threaded runtime their calls go
        // through block_in_place so that DDS tasks keep running.
        matches!(
            tokio::runtime::Handle::try_current().map(|h| h.runtime_flavor()),
            Ok(tokio::runtime::RuntimeFlavor::MultiThread)
        ) && self.backend.blocks()
    }

    fn call<R>(&mut self, f: impl FnOnce(&mut B) -> R) -> R {
        if self.blocking {
            tokio::task::block_in_place(|| f(&mut self.backend))
        } else {
            f(&mut self.backend)
        }
    }

    /// The bridge's time: the backend's own, else the node's clock.
    fn now(&self, node: &RosNode) -> Option<Time> {
        self.backend.sim_time().or_else(|| node.clock().try_now())
    }

    fn stamp(&self, node: &RosNode) -> Time {
        self.now(node).unwrap_or_default()
    }

    /// Checks and applies one command; true if it releases a lockstep tick at `tick_time`.
    fn on_command(
        &mut self,
        node: &RosNode,
        msg: &JointTrajectory,
        tick_time: Option<Time>,
    ) -> bool {
        let now = self.now(node);
        match self.checker.check(msg, now) {
            Err(rejected) => {
                self.count_drop(node, rejected);
                false
            }
            Ok(cmd) => {
                let AcceptedCommand {
                    targets,
                    clamped,
                    stamp,
                } = cmd;
                let at = Instant::now();
                let applied = self.call(|b| b.apply_targets(at, &targets));
                let mut m = self.monitor.lock();
                match applied {
                    Ok(()) => {
                        m.counters.accepted += 1;
                        m.last_applied_at = Some(at);
                        if !clamped.is_empty() {
                            m.counters.clamped += 1;
                        }
                        for &(i, v) in &targets {
                            m.last_targets_rad[i] = v;
                        }
                        if let Some(r) = m.recording.as_mut()
                            && r.applied.len() < MAX_RECORDED
                        {
                            r.applied.push((stamp, unix_now_ns()));
                        }
                        drop(m);
                        let zero = stamp == Time::default();
                        zero || tick_time.is_none_or(|t| stamp >= t)
                    }
                    Err(e) => {
                        m.counters.refused_by_backend += 1;
                        drop(m);
                        if let Some(n) = self.warnings.should_warn("refused_by_backend", at) {
                            log::warn!(
                                "{}: command refused by the backend: {e}{}",
                                node.fully_qualified_name(),
                                suppressed(n)
                            );
                        }
                        false
                    }
                }
            }
        }
    }

    fn count_drop(&mut self, node: &RosNode, rejected: Rejected) {
        if let Some(n) = self
            .warnings
            .should_warn(rejected.reason.as_str(), Instant::now())
        {
            log::warn!(
                "{}: joint_trajectory dropped ({}): {}{}",
                node.fully_qualified_name(),
                rejected.reason,
                rejected.detail,
                suppressed(n)
            );
        }
        self.monitor.lock().counters.count_drop(rejected);
    }

    fn on_reset(&mut self, call: ServiceCall<Trigger>) {
        let now = Instant::now();
        let r = self.call(|b| b.reset(now));
        call.reply(trigger_response(r));
    }

    /// Breaks or repairs a leg; a change is published on `diagnostics` at once (the `loop`
    /// status's `broken_legs`), so recordings and monitors see the moment, not the next
    /// period.
    fn on_set_leg(&mut self, node: &RosNode, call: ServiceCall<SetLegBroken>) {
        let req = &call.request;
        let legs = self.backend.legs();
        let result = match legs.iter().position(|l| l.name == req.leg) {
            None => Err(BridgeError::UnknownLeg {
                // Not echoed in full: a huge name would make a huge reply.
                leg: ros_glue::names::shown(&req.leg),
                known: legs.iter().map(|l| l.name.clone()).collect(),
            }),
            Some(leg) => {
                let (now, broken) = (Instant::now(), req.broken);
                self.call(|b| b.set_leg_broken(now, leg, broken))
            }
        };
        let changed = result.is_ok();
        let response = match result {
            Ok(message) => SetLegBrokenResponse {
                success: true,
                message,
            },
            Err(e) => SetLegBrokenResponse {
                success: false,
                message: e.to_string(),
            },
        };
        call.reply(response);
        if changed {
            self.publish_diagnostics(node);
        }
    }

    fn on_trigger(&mut self, k: usize, call: ServiceCall<Trigger>) {
        let Some(name) = self.trigger_names.get(k).copied() else {
            call.reply(TriggerResponse {
                success: false,
                message: "unknown trigger".into(),
            });
            return;
        };
        let now = Instant::now();
        let r = self.call(|b| b.trigger(now, name));
        call.reply(trigger_response(r));
    }

    fn publish_clock(&self) {
        if let (Some(p), Some(t)) = (&self.endpoints.clock, self.backend.sim_time())
            && let Err(e) = p.publish(Clock { clock: t })
        {
            log::debug!("/clock: {e:?}");
        }
    }

    fn publish_state(&self, node: &RosNode) {
        self.publish_clock();
        let stamp = self.stamp(node);
        let joint_states =
            messages::joint_state(stamp, self.backend.joints(), &self.backend.joint_readings());
        if let Some(msg) = joint_states
            && let Err(e) = self.endpoints.joint_states.publish(msg)
        {
            log::debug!("joint_states: {e:?}");
        }
        if let (Some(p), Some(imu)) = (&self.endpoints.imu, self.backend.imu())
            && let Err(e) = p.publish(messages::imu(stamp, &self.settings.imu_frame_id, &imu))
        {
            log::debug!("imu: {e:?}");
        }
        if let (Some(p), Some(o)) = (&self.endpoints.odom, self.backend.odometry()) {
            let msg = messages::odometry(
                stamp,
                &self.settings.odom_frame_id,
                &self.settings.base_frame_id,
                &o,
            );
            if let Err(e) = p.publish(msg) {
                log::debug!("odom: {e:?}");
            }
        }
    }

    /// Publishes `leg_faults` and diagnostics at once when the set of faulty legs changed.
    fn check_faults(&mut self, node: &RosNode) {
        let legs = self.backend.legs();
        let mut now_faulty: Vec<String> = self
            .backend
            .faults()
            .iter()
            .filter_map(|f| legs.get(f.leg).map(|l| l.name.clone()))
            .collect();
        now_faulty.sort();
        now_faulty.dedup();
        let follows = self.backend.follows_commands();
        if self.published_follows != Some(follows) {
            self.published_follows = Some(follows);
            self.publish_diagnostics(node);
        }
        if now_faulty == self.published_faults {
            return;
        }
        log::warn!(
            "{}: faulty legs now [{}] (were [{}])",
            node.fully_qualified_name(),
            now_faulty.join(", "),
            self.published_faults.join(", ")
        );
        let msg = messages::leg_faults(self.stamp(node), now_faulty.clone());
        if let Err(e) = self.endpoints.leg_faults.publish(msg) {
            log::warn!("leg_faults: {e:?}");
        }
        self.published_faults = now_faulty;
        self.publish_diagnostics(node);
    }

    fn publish_diagnostics(&mut self, node: &RosNode) {
        let snap = self.monitor.snapshot();
        let dropped = snap.counters.dropped_total();
        let new_drops = dropped - self.drops_at_last_diagnostics.min(dropped);
        self.drops_at_last_diagnostics = dropped;
        let age = self.monitor.lock().last_applied_at.map(|t| t.elapsed());
        let name = &self.node_name;
        let mut statuses = vec![diagnostics::commands_status(
            name,
            &snap.counters,
            new_drops,
            &self.settings,
            age,
        )];
        let legs = self.backend.legs();
        let broken: Vec<String> = self
            .backend
            .broken_legs()
            .iter()
            .filter_map(|&l| legs.get(l).map(|l| l.name.clone()))
            .collect();
        let loop_state = diagnostics::LoopState {
            period: self.backend.period(),
            time_s: self.now(node).map(|t| t.as_secs_f64()).unwrap_or(0.0),
            broken_legs: &broken,
            follows_commands: self.backend.follows_commands(),
        };
        statuses.push(diagnostics::loop_status(
            name,
            &self.settings,
            &snap,
            &loop_state,
        ));
        for s in self.backend.status() {
            let StatusReport {
                name: component,
                level,
                message,
                hardware_id,
                values,
            } = s;
            statuses.push(diagnostics::status(
                name,
                level,
                &component,
                message,
                hardware_id,
                values,
            ));
        }
        for f in self.backend.faults() {
            if let Some(leg) = legs.get(f.leg) {
                statuses.push(diagnostics::leg_fault_status(name, &leg.name, &f));
            }
        }
        let msg = ros_glue::diagnostics::array(self.stamp(node), statuses);
        if let Err(e) = self.endpoints.diagnostics.publish(msg) {
            log::debug!("diagnostics: {e:?}");
        }
    }
}

async fn sleep_until_opt(deadline: Option<tokio::time::Instant>) {
    match deadline {
        Some(d) => tokio::time::sleep_until(d).await,
        None => std::future::pending().await,
    }
}

fn suppressed(n: u64) -> String {
    if n == 0 {
        String::new()
    } else {
        format!(" ({n} more since the last warning)")
    }
}

fn trigger_response(r: Result<String, BridgeError>) -> TriggerResponse {
    match r {
        Ok(message) => TriggerResponse {
            success: true,
            message,
        },
        Err(e) => TriggerResponse {
            success: false,
            message: e.to_string(),
        },
    }
}

fn unix_now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        .unwrap_or(0)
}
