//! The node over a [`RobotBackend`]: one loop that ticks the backend (paced on wall time,
//! or in lockstep with the commands), checks and applies commands, publishes state and
//! diagnostics, and serves the bridge services.
//!
//! Endpoints (names relative to the node's namespace, `~/` under the node):
//!
//! | endpoint | type | QoS | CLI |
//! |---|---|---|---|
//! | `joint_trajectory` (sub) | trajectory_msgs/msg/JointTrajectory | [`qos::COMMAND`] | `ros2 topic pub /joint_trajectory trajectory_msgs/msg/JointTrajectory "{joint_names: [l1_tc], points: [{positions: [0.1]}]}"` |
//! | `joint_states` | sensor_msgs/msg/JointState | [`qos::SENSOR`] | `ros2 topic echo /joint_states` |
//! | `imu` (if the backend has one) | sensor_msgs/msg/Imu | [`qos::SENSOR`] | `ros2 topic echo /imu` |
//! | `odom` (if the backend knows it) | nav_msgs/msg/Odometry | [`qos::SENSOR`] | `ros2 topic echo /odom` |
//! | `/clock` (backends with their own time) | rosgraph_msgs/msg/Clock | [`qos::CLOCK`] | `ros2 topic echo /clock` |
//! | `diagnostics` | diagnostic_msgs/msg/DiagnosticArray | [`qos::STATE`] | `ros2 topic echo /diagnostics` |
//! | `leg_faults` (on change) | cpg_rbf_msgs/msg/LegFaults | [`qos::LATCHED`] | `ros2 topic echo --qos-durability transient_local /leg_faults` |
//! | `~/reset` | std_srvs/srv/Trigger | services | `ros2 service call /sim_bridge/reset std_srvs/srv/Trigger` |
//! | `~/set_leg_broken` | cpg_rbf_msgs/srv/SetLegBroken | services | `ros2 service call /sim_bridge/set_leg_broken cpg_rbf_msgs/srv/SetLegBroken "{leg: L2, broken: true}"` |
//! | `~/<trigger>` (backend's) | std_srvs/srv/Trigger | services | `ros2 service call /hardware_bridge/estop std_srvs/srv/Trigger` |
//!
//! # Diagnostics format
//!
//! Every `diagnostics_period_s` (and at once when the set of faulty legs changes or a leg is
//! broken or repaired with `~/set_leg_broken`) one
//! `DiagnosticArray` stamped with the bridge's time, holding these `DiagnosticStatus`es
//! (`<node>` is the node's name, e.g. `hardware_bridge`):
//!
//! - `"<node>: commands"`: OK, or WARN when commands were dropped since the previous
//!   array, or when commands stopped (none applied for longer than `command_max_age_s`
//!   after the first one: the bridge holds the last targets; message starting
//!   `commands stopped`). Values: `accepted`, `clamped`, `refused_by_backend`,
//!   `dropped_total`, `dropped_<reason>` for every [`DropReason`] (`no_joints`,
//!   `unknown_joint`, `duplicate_joint`, `no_points`, `count_mismatch`, `non_finite`,
//!   `stale`, `future`), `last_drop_reason`, `last_drop_detail`, `command_max_age_s`,
//!   `command_max_future_s`, `last_command_age_s` (empty before the first command).
//! - `"<node>: loop"`: OK. Values: `mode` (`paced`/`lockstep`), `ticks`, `period_s`,
//!   `missed_ticks` (paced: ticks skipped because the loop was late), `lockstep_timeouts`,
//!   `time_s` (the bridge's time), `broken_legs` (comma-separated, virtual breakage).
//! - the backend's statuses, each named `"<node>: <component>"` (at least
//!   `"<node>: backend"`; hardware adds one per servo, `"<node>: servo <id> (<joint>)"`).
//! - one per faulty leg ([`RobotBackend::faults`], e.g. a servo hardware error or a lost
//!   servo): level ERROR, name `"<node>: leg <LEG>"`, message the causes joined by `; `,
//!   `hardware_id` empty, values `leg` = `<LEG>` (robot config leg name, the key to use),
//!   `source` = `servo_error`, `joints` = the joints involved (comma-separated), `reasons`.
//!   The same legs are published on `leg_faults` (`cpg_rbf_msgs/msg/LegFaults`, source
//!   `servo_error`, `broken_legs` = every faulty leg) whenever the set changes, including
//!   back to empty.

use std::sync::{
    Arc, Mutex, MutexGuard,
    atomic::{AtomicU64, Ordering},
};
use std::time::{Duration, Instant};

use cpg_rbf_msgs::{
    RosService,
    builtin_interfaces::Time,
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue},
    geometry_msgs::{
        Point, Pose, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance, Vector3,
    },
    msg::LegFaults,
    nav_msgs::Odometry,
    rosgraph_msgs::Clock,
    sensor_msgs::{Imu, JointState},
    srv::{SetLegBroken, SetLegBrokenResponse},
    std_msgs::Header,
    std_srvs::{Trigger, TriggerResponse},
    trajectory_msgs::JointTrajectory,
};
use ros_glue::diagnostics::DIAG_KEY_FOLLOWS_COMMANDS;
use ros_glue::{
    Params, RosNode, qos,
    ros2_client::{Publisher, Subscription},
};
use tokio::sync::{Notify, mpsc, oneshot};

use crate::backend::{Level, RobotBackend, SignalStop, StatusReport};
use crate::command::{
    AcceptedCommand, CommandChecker, DropReason, DropWarnings, InputCounters, Rejected,
};
use crate::error::BridgeError;

/// How the loop ticks the backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// One tick per backend period on wall time (real-time factor 1).
    Paced,
    /// As fast as possible: tick n+1 runs as soon as a command for tick n (stamp zero or
    /// not older than tick n's time) has been applied, or after `timeout` without one.
    Lockstep { timeout: Duration },
}

impl Pacing {
    /// `paced` or `lockstep`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Pacing::Paced => "paced",
            Pacing::Lockstep { .. } => "lockstep",
        }
    }
}

/// The settings every bridge node has (see [`BridgeSettings::declare`] for the
/// parameters).
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeSettings {
    /// Commands whose stamp is older than this (vs the bridge's time) are dropped; zero
    /// disables the check. Parameter `command_max_age_s`, default 0.5.
    pub command_max_age: Duration,
    /// Commands stamped ahead of the bridge's time by more than this are dropped; zero
    /// disables the check. Parameter `command_max_future_s`, default 0.5.
    pub command_max_future: Duration,
    /// Period of the diagnostics array. Parameter `diagnostics_period_s`, default 1.0.
    pub diagnostics_period: Duration,
    /// At most one warning per drop reason per this period. Parameter
    /// `drop_warning_period_s`, default 1.0.
    pub drop_warning_period: Duration,
    /// `header.frame_id` of `imu`. Parameter `imu_frame_id`, default `base_link` (the
    /// simulated IMU sits at the base link origin).
    pub imu_frame_id: String,
    /// Odometry pose frame. Parameter `odom_frame_id`, default `odom`.
    pub odom_frame_id: String,
    /// Odometry child frame. Parameter `base_frame_id`, default `base_link`.
    pub base_frame_id: String,
    /// Not a parameter of every bridge (sim_bridge's `mode`); default paced.
    pub pacing: Pacing,
    /// Stop on SIGINT/SIGTERM (calling the backend's [`SignalStop`] first). The
    /// executables set it; in-process tests leave it off. Default false.
    pub handle_signals: bool,
}

impl Default for BridgeSettings {
    fn default() -> Self {
        BridgeSettings {
            command_max_age: Duration::from_millis(500),
            command_max_future: Duration::from_millis(500),
            diagnostics_period: Duration::from_secs(1),
            drop_warning_period: Duration::from_secs(1),
            imu_frame_id: "base_link".into(),
            odom_frame_id: "odom".into(),
            base_frame_id: "base_link".into(),
            pacing: Pacing::Paced,
            handle_signals: false,
        }
    }
}

impl BridgeSettings {
    /// Declares the common bridge parameters (all read-only) and returns their values.
    pub fn declare(params: &Params) -> Result<BridgeSettings, BridgeError> {
        let d = BridgeSettings::default();
        let max_age: f64 = params
            .declare(
                "command_max_age_s",
                d.command_max_age.as_secs_f64(),
                "joint_trajectory commands older than this (header stamp vs the bridge's clock) are dropped; 0 = no check",
            )
            .range(0.0, 3600.0)
            .read_only()
            .get()?;
        let max_future: f64 = params
            .declare(
                "command_max_future_s",
                d.command_max_future.as_secs_f64(),
                "joint_trajectory commands stamped ahead of the bridge's clock by more than this are dropped; 0 = no check (a sender stamping with the system clock while the bridge runs on simulated time)",
            )
            .range(0.0, 3600.0)
            .read_only()
            .get()?;
        let diag: f64 = params
            .declare(
                "diagnostics_period_s",
                d.diagnostics_period.as_secs_f64(),
                "period of the diagnostics array in s (also published at once when a leg fault changes)",
            )
            .range(0.01, 3600.0)
            .read_only()
            .get()?;
        let warn: f64 = params
            .declare(
                "drop_warning_period_s",
                d.drop_warning_period.as_secs_f64(),
                "at most one warning per drop reason per this many seconds",
            )
            .range(0.0, 3600.0)
            .read_only()
            .get()?;
        let frame = |name: &str, default: &str, what: &str| {
            params
                .declare(name, default.to_string(), what)
                .read_only()
                .validate(|s: &String| {
                    if s.trim().is_empty() {
                        Err("a frame id cannot be empty".into())
                    } else {
                        Ok(())
                    }
                })
                .get()
        };
        Ok(BridgeSettings {
            command_max_age: Duration::from_secs_f64(max_age),
            command_max_future: Duration::from_secs_f64(max_future),
            diagnostics_period: Duration::from_secs_f64(diag),
            drop_warning_period: Duration::from_secs_f64(warn),
            imu_frame_id: frame("imu_frame_id", &d.imu_frame_id, "frame_id of imu messages")?,
            odom_frame_id: frame(
                "odom_frame_id",
                &d.odom_frame_id,
                "frame of the odometry pose (REP-105 odom)",
            )?,
            base_frame_id: frame(
                "base_frame_id",
                &d.base_frame_id,
                "child frame of the odometry (the body, REP-105 base_link)",
            )?,
            pacing: d.pacing,
            handle_signals: d.handle_signals,
        })
    }
}

/// A call of service `S` handed to the node's loop: answer it with [`ServiceCall::reply`].
#[derive(Debug)]
pub struct ServiceCall<S: RosService> {
    pub request: S::Request,
    reply: oneshot::Sender<S::Response>,
}

impl<S: RosService> ServiceCall<S> {
    /// Sends the response back to the caller.
    pub fn reply(self, response: S::Response) {
        // The serving task is gone only when the node stops.
        let _ = self.reply.send(response);
    }
}

/// Serves `S` on `service` (resolved) from a task that forwards each request into the
/// returned channel and sends back what the receiver replies (replies may be sent in any
/// order). For handlers that live in a node's loop or need `spawn_blocking`.
pub fn service_channel<S: RosService>(
    node: &mut RosNode,
    service: &str,
) -> Result<mpsc::Receiver<ServiceCall<S>>, BridgeError> {
    use futures::StreamExt;
    let server = Arc::new(node.server::<S>(service)?);
    let absolute = node.resolve(service)?;
    let (tx, rx) = mpsc::channel::<ServiceCall<S>>(16);
    let task = tokio::spawn(async move {
        let requests = server.receive_request_stream();
        futures::pin_mut!(requests);
        while let Some(request) = requests.next().await {
            match request {
                Ok((id, request)) => {
                    let (reply_tx, reply_rx) = oneshot::channel();
                    if tx
                        .send(ServiceCall {
                            request,
                            reply: reply_tx,
                        })
                        .await
                        .is_err()
                    {
                        break;
                    }
                    // Each reply on its own task: a slow handler (an episode) does not hold
                    // up the next request.
                    let server = Arc::clone(&server);
                    let absolute = absolute.clone();
                    tokio::spawn(async move {
                        let Ok(response) = reply_rx.await else { return };
                        if let Err(e) = server.async_send_response(id, response).await {
                            log::warn!("{absolute}: cannot send the reply: {e:?}");
                        }
                    });
                }
                Err(e) => log::warn!("{absolute}: bad request: {e:?}"),
            }
        }
    });
    node.attach_task(task);
    Ok(rx)
}

/// What the loop recorded for a benchmark ([`BridgeMonitor::start_recording`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// Per applied command: its header stamp and the system time it was applied at
    /// (Unix ns): the latency when the sender stamps with the system clock.
    pub applied: Vec<(Time, i64)>,
    /// Per paced tick: how late the loop started the tick after its scheduled instant.
    pub tick_lateness: Vec<Duration>,
    /// Per paced tick: the interval since the previous tick started.
    pub tick_intervals: Vec<Duration>,
}

#[derive(Debug, Default)]
struct MonitorInner {
    counters: InputCounters,
    ticks: u64,
    lockstep_timeouts: u64,
    recording: Option<Recording>,
    last_targets_rad: Vec<f64>,
    /// When the last command was applied (wall time).
    last_applied_at: Option<Instant>,
}

/// A view on a running bridge for tests and benchmarks: counters, ticks, recordings.
#[derive(Debug, Clone, Default)]
pub struct BridgeMonitor {
    inner: Arc<Mutex<MonitorInner>>,
    missed_ticks: Arc<AtomicU64>,
}

/// A snapshot of [`BridgeMonitor`]'s counters.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MonitorSnapshot {
    pub counters: InputCounters,
    /// Backend ticks since start.
    pub ticks: u64,
    /// Lockstep ticks taken after the timeout, without a command.
    pub lockstep_timeouts: u64,
    /// Paced ticks skipped because the loop was late.
    pub missed_ticks: u64,
}

const MAX_RECORDED: usize = 1_000_000;

impl BridgeMonitor {
    fn lock(&self) -> MutexGuard<'_, MonitorInner> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Counters now.
    pub fn snapshot(&self) -> MonitorSnapshot {
        let m = self.lock();
        MonitorSnapshot {
            counters: m.counters.clone(),
            ticks: m.ticks,
            lockstep_timeouts: m.lockstep_timeouts,
            missed_ticks: self.missed_ticks.load(Ordering::Relaxed),
        }
    }

    /// The targets (rad, joint-vector order) the node has handed to the backend so far
    /// (the initial pose until the first command; updated on every applied command).
    pub fn last_targets_rad(&self) -> Vec<f64> {
        self.lock().last_targets_rad.clone()
    }

    /// Starts (or restarts) recording latencies and tick times.
    pub fn start_recording(&self) {
        self.lock().recording = Some(Recording::default());
    }

    /// Stops recording and returns what was recorded.
    pub fn take_recording(&self) -> Recording {
        self.lock().recording.take().unwrap_or_default()
    }
}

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

/// A wall-clock ticker on its own thread (std sleeps have microsecond resolution; tokio's
/// timer has 1 ms): sends each tick's scheduled instant, skips ticks the loop missed.
fn spawn_ticker(
    period: Duration,
    missed: Arc<AtomicU64>,
) -> Result<mpsc::Receiver<Instant>, BridgeError> {
    let (tx, rx) = mpsc::channel::<Instant>(1);
    std::thread::Builder::new()
        .name("bridge-ticker".into())
        .spawn(move || {
            let start = Instant::now();
            let period_ns = period.as_nanos().max(1);
            let mut k: u128 = 1;
            loop {
                let next = start + Duration::from_nanos((k * period_ns) as u64);
                let now = Instant::now();
                if next > now {
                    std::thread::sleep(next - now);
                }
                match tx.try_send(next) {
                    Ok(()) => {}
                    Err(mpsc::error::TrySendError::Full(_)) => {
                        missed.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(mpsc::error::TrySendError::Closed(_)) => break,
                }
                k += 1;
                let elapsed = Instant::now().saturating_duration_since(start).as_nanos();
                let due = elapsed / period_ns + 1;
                if due > k {
                    missed.fetch_add((due - k) as u64, Ordering::Relaxed);
                    k = due;
                }
            }
        })
        .map_err(|e| BridgeError::backend("starting the ticker thread", e))?;
    Ok(rx)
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
            Pacing::Paced => Some(spawn_ticker(
                period,
                Arc::clone(&self.monitor.missed_ticks),
            )?),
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
                    Some(scheduled) = async { ticker.as_mut()?.recv().await }, if ticker.is_some() => {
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
        let readings = self.backend.joint_readings();
        let joints = self.backend.joints();
        let mut msg = JointState {
            header: Header {
                stamp,
                frame_id: String::new(),
            },
            ..Default::default()
        };
        let present: Vec<usize> = (0..joints.len().min(readings.len()))
            .filter(|&i| readings[i].position_rad.is_some())
            .collect();
        for &i in &present {
            msg.name.push(joints[i].name.clone());
            msg.position
                .push(readings[i].position_rad.unwrap_or(f64::NAN));
        }
        if present
            .iter()
            .all(|&i| readings[i].velocity_rad_s.is_some())
        {
            msg.velocity = present
                .iter()
                .map(|&i| readings[i].velocity_rad_s.unwrap_or(f64::NAN))
                .collect();
        }
        if present.iter().all(|&i| readings[i].effort_nm.is_some()) {
            msg.effort = present
                .iter()
                .map(|&i| readings[i].effort_nm.unwrap_or(f64::NAN))
                .collect();
        }
        // Nothing measured yet (hardware before its first cycle): no message.
        if !msg.name.is_empty()
            && let Err(e) = self.endpoints.joint_states.publish(msg)
        {
            log::debug!("joint_states: {e:?}");
        }
        if let (Some(p), Some(imu)) = (&self.endpoints.imu, self.backend.imu()) {
            let [x, y, z, w] = imu.orientation_xyzw;
            let msg = Imu {
                header: Header {
                    stamp,
                    frame_id: self.settings.imu_frame_id.clone(),
                },
                orientation: Quaternion { x, y, z, w },
                angular_velocity: vector3(imu.angular_velocity_rad_s),
                linear_acceleration: vector3(imu.linear_acceleration_m_s2),
                ..Default::default()
            };
            if let Err(e) = p.publish(msg) {
                log::debug!("imu: {e:?}");
            }
        }
        if let (Some(p), Some(o)) = (&self.endpoints.odom, self.backend.odometry()) {
            let [x, y, z, w] = o.orientation_xyzw;
            let [px, py, pz] = o.position_m;
            let msg = Odometry {
                header: Header {
                    stamp,
                    frame_id: self.settings.odom_frame_id.clone(),
                },
                child_frame_id: self.settings.base_frame_id.clone(),
                pose: PoseWithCovariance {
                    pose: Pose {
                        position: Point {
                            x: px,
                            y: py,
                            z: pz,
                        },
                        orientation: Quaternion { x, y, z, w },
                    },
                    covariance: [0.0; 36],
                },
                twist: TwistWithCovariance {
                    twist: Twist {
                        linear: vector3(o.linear_velocity_m_s),
                        angular: vector3(o.angular_velocity_rad_s),
                    },
                    covariance: [0.0; 36],
                },
            };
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
        let msg = LegFaults {
            header: Header {
                stamp: self.stamp(node),
                frame_id: String::new(),
            },
            broken_legs: now_faulty.clone(),
            source: LegFaults::SOURCE_SERVO_ERROR.into(),
        };
        if let Err(e) = self.endpoints.leg_faults.publish(msg) {
            log::warn!("leg_faults: {e:?}");
        }
        self.published_faults = now_faulty;
        self.publish_diagnostics(node);
    }

    fn status(
        &self,
        level: Level,
        name: &str,
        message: String,
        hardware_id: String,
        values: Vec<(String, String)>,
    ) -> DiagnosticStatus {
        DiagnosticStatus {
            level: level.as_byte(),
            name: format!("{}: {name}", self.node_name),
            message,
            hardware_id,
            values: values
                .into_iter()
                .map(|(key, value)| KeyValue { key, value })
                .collect(),
        }
    }

    fn publish_diagnostics(&mut self, node: &RosNode) {
        let snap = self.monitor.snapshot();
        let c = &snap.counters;
        let mut statuses = Vec::new();
        let dropped = c.dropped_total();
        let new_drops = dropped - self.drops_at_last_diagnostics.min(dropped);
        self.drops_at_last_diagnostics = dropped;
        let mut values = vec![
            ("accepted".to_string(), c.accepted.to_string()),
            ("clamped".into(), c.clamped.to_string()),
            (
                "refused_by_backend".into(),
                c.refused_by_backend.to_string(),
            ),
            ("dropped_total".into(), dropped.to_string()),
        ];
        for r in DropReason::ALL {
            values.push((format!("dropped_{}", r.as_str()), c.dropped(r).to_string()));
        }
        values.push((
            "last_drop_reason".into(),
            c.last_drop
                .as_ref()
                .map(|r| r.reason.as_str().to_string())
                .unwrap_or_default(),
        ));
        values.push((
            "last_drop_detail".into(),
            c.last_drop
                .as_ref()
                .map(|r| r.detail.clone())
                .unwrap_or_default(),
        ));
        values.push((
            "command_max_age_s".into(),
            self.settings.command_max_age.as_secs_f64().to_string(),
        ));
        values.push((
            "command_max_future_s".into(),
            self.settings.command_max_future.as_secs_f64().to_string(),
        ));
        // Commands stopped (the controller died): the targets are held, and said so once
        // they are older than the max age, as the hardware bridge's watchdog does.
        let age = self.monitor.lock().last_applied_at.map(|t| t.elapsed());
        values.push((
            "last_command_age_s".into(),
            age.map(|a| format!("{:.3}", a.as_secs_f64()))
                .unwrap_or_default(),
        ));
        let max_age = self.settings.command_max_age;
        let stopped = age.filter(|a| !max_age.is_zero() && *a > max_age);
        let (level, message) = match (stopped, new_drops) {
            (Some(a), n) => (
                Level::Warn,
                format!(
                    "commands stopped: none for {:.1} s (command_max_age_s {}), holding the last targets{}",
                    a.as_secs_f64(),
                    max_age.as_secs_f64(),
                    if n > 0 {
                        format!("; {n} command(s) dropped since the last report")
                    } else {
                        String::new()
                    }
                ),
            ),
            (None, n) if n > 0 => (
                Level::Warn,
                format!("{n} command(s) dropped since the last report"),
            ),
            (None, _) => (Level::Ok, format!("{} commands accepted", c.accepted)),
        };
        statuses.push(self.status(level, "commands", message, String::new(), values));

        let legs = self.backend.legs();
        let broken: Vec<String> = self
            .backend
            .broken_legs()
            .iter()
            .filter_map(|&l| legs.get(l).map(|l| l.name.clone()))
            .collect();
        let time_s = self.now(node).map(|t| t.as_secs_f64()).unwrap_or(0.0);
        statuses.push(self.status(
            Level::Ok,
            "loop",
            format!(
                "{} ticks, {} mode",
                snap.ticks,
                self.settings.pacing.as_str()
            ),
            String::new(),
            vec![
                ("mode".into(), self.settings.pacing.as_str().into()),
                ("ticks".into(), snap.ticks.to_string()),
                (
                    "period_s".into(),
                    self.backend.period().as_secs_f64().to_string(),
                ),
                ("missed_ticks".into(), snap.missed_ticks.to_string()),
                (
                    "lockstep_timeouts".into(),
                    snap.lockstep_timeouts.to_string(),
                ),
                ("time_s".into(), format!("{time_s:.6}")),
                ("broken_legs".into(), broken.join(",")),
                (
                    DIAG_KEY_FOLLOWS_COMMANDS.into(),
                    self.backend.follows_commands().to_string(),
                ),
            ],
        ));
        for s in self.backend.status() {
            let StatusReport {
                name,
                level,
                message,
                hardware_id,
                values,
            } = s;
            statuses.push(self.status(level, &name, message, hardware_id, values));
        }
        for f in self.backend.faults() {
            let Some(leg) = legs.get(f.leg) else { continue };
            statuses.push(self.status(
                Level::Error,
                &format!("leg {}", leg.name),
                f.reasons.join("; "),
                String::new(),
                vec![
                    ("leg".into(), leg.name.clone()),
                    ("source".into(), LegFaults::SOURCE_SERVO_ERROR.into()),
                    ("joints".into(), f.joints.join(",")),
                    ("reasons".into(), f.reasons.join("; ")),
                ],
            ));
        }
        let msg = DiagnosticArray {
            header: Header {
                stamp: self.stamp(node),
                frame_id: String::new(),
            },
            status: statuses,
        };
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

fn vector3([x, y, z]: [f64; 3]) -> Vector3 {
    Vector3 { x, y, z }
}

fn unix_now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        .unwrap_or(0)
}
