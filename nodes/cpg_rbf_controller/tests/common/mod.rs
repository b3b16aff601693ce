//! Helpers of the node tests: nodes run in-process as tokio tasks on private domain ids,
//! loopback only; a probe node that talks to them; a Cyclone DDS peer process
//! (`tests/python/cyclone_peer.py` in the venv made by `tests/python/setup.sh`); bounded
//! waits. The peer tests fail, never skip, when the venv is missing.

#![allow(dead_code)]

use std::{
    path::{Path, PathBuf},
    time::{Duration, Instant},
};

use cpg_rbf::{Controller, Encoding, NetworkSettings, Policy};
use cpg_rbf_msgs::{
    RosMessage, RosService, builtin_interfaces::Time, msg::ControllerState, rosgraph_msgs::Clock,
    trajectory_msgs::JointTrajectory,
};
use ros_glue::{NodeBuilder, RosArgs, RosNode, qos, ros2_client::Publisher};
use tokio::sync::{mpsc, oneshot};

/// The Cyclone DDS peer process (shared by every crate's real-peer tests).
#[allow(unused_imports)]
pub use cyclone_peer::Peer;

/// A bound for every wait (discovery takes 0.1-0.3 s; the machine is noisy).
pub const WAIT: Duration = Duration::from_secs(30);

pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn ros_args(extra: &[&str]) -> RosArgs {
    let mut args = vec!["test".to_string(), "--ros-args".to_string()];
    args.extend(extra.iter().map(|s| s.to_string()));
    RosArgs::parse(args).expect("ROS args")
}

pub fn on_domain(builder: NodeBuilder, domain: u16, extra: &[&str]) -> NodeBuilder {
    builder
        .args(ros_args(extra))
        .domain_id(domain)
        .interfaces(["127.0.0.1".parse().expect("ip")])
}

/// A plain node on `domain`, loopback only.
pub fn node(name: &str, domain: u16, extra: &[&str]) -> RosNode {
    on_domain(RosNode::builder(name), domain, extra)
        .build()
        .expect("node builds")
}

/// A node under test running as a tokio task.
pub struct Running {
    what: &'static str,
    stop: Option<oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<anyhow::Result<()>>>,
}

impl Running {
    pub fn is_finished(&self) -> bool {
        self.task.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Panics with the node's error if it has stopped.
    pub async fn assert_running(&mut self) {
        if self.is_finished() {
            let r = self.task.take().expect("task").await.expect("join");
            panic!("{} stopped: {r:?}", self.what);
        }
    }

    /// Stops the node and checks that it ran without error.
    pub async fn stop(mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        let r = tokio::time::timeout(WAIT, self.task.take().expect("task"))
            .await
            .expect("stops in time")
            .expect("join");
        r.unwrap_or_else(|e| panic!("{} failed: {e:?}", self.what));
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        if let Some(t) = &self.task {
            t.abort();
        }
    }
}

pub fn start_controller(domain: u16, extra: &[&str]) -> Running {
    let (tx, rx) = oneshot::channel();
    let builder = on_domain(cpg_rbf_controller::builder(), domain, extra);
    let task = tokio::spawn(cpg_rbf_controller::run_until(builder, async {
        let _ = rx.await;
    }));
    Running {
        what: "cpg_rbf_controller",
        stop: Some(tx),
        task: Some(task),
    }
}

pub fn start_manager(domain: u16, extra: &[&str]) -> Running {
    let (tx, rx) = oneshot::channel();
    let builder = on_domain(policy_manager::builder(), domain, extra);
    let task = tokio::spawn(policy_manager::run_until(builder, async {
        let _ = rx.await;
    }));
    Running {
        what: "policy_manager",
        stop: Some(tx),
        task: Some(task),
    }
}

/// The next sample for which `pred` holds, within [`WAIT`].
pub async fn next_matching<T>(
    rx: &mut mpsc::Receiver<T>,
    what: &str,
    mut pred: impl FnMut(&T) -> bool,
) -> T {
    let deadline = tokio::time::Instant::now() + WAIT;
    loop {
        match tokio::time::timeout_at(deadline, rx.recv()).await {
            Ok(Some(v)) if pred(&v) => return v,
            Ok(Some(_)) => {}
            Ok(None) => panic!("{what}: channel closed"),
            Err(_) => panic!("{what}: nothing within {WAIT:?}"),
        }
    }
}

/// Calls a service with retries (a reply sent before the server's reply writer matched
/// our reader is lost; the services of the suite are idempotent).
pub async fn call<S: RosService>(
    node: &RosNode,
    client: &ros_glue::ros2_client::Client<S::Request, S::Response>,
    request: S::Request,
) -> S::Response
where
    S::Request: Clone,
{
    node.wait_for_service(client, WAIT)
        .await
        .expect("service found");
    let deadline = Instant::now() + WAIT;
    loop {
        match tokio::time::timeout(
            Duration::from_secs(2),
            client.async_call_service(request.clone()),
        )
        .await
        {
            Ok(Ok(r)) => return r,
            Ok(Err(e)) => panic!("service call failed: {e:?}"),
            Err(_) => assert!(Instant::now() < deadline, "no reply within {WAIT:?}"),
        }
    }
}

pub fn morf() -> robot_model::RobotModel {
    robot_model::RobotModel::load_by_name("morf").expect("robots/morf")
}

pub fn morf_d() -> robot_model::RobotModel {
    robot_model::RobotModel::load_by_name("morf_d").expect("robots/morf_d")
}

/// Small weights (~0.01 rad offsets): the rate limiter never acts, outputs are exactly
/// the core network's.
pub fn gentle(spec: &cpg_rbf::RobotSpec, encoding: Encoding, seed: u64) -> Policy {
    Policy::random(
        spec,
        Controller::CpgRbf,
        encoding,
        NetworkSettings::default(),
        1e-5,
        seed,
    )
}

/// Large weights: joints would jump without the rate limiter.
pub fn wild(spec: &cpg_rbf::RobotSpec, encoding: Encoding, seed: u64) -> Policy {
    Policy::random(
        spec,
        Controller::CpgRbf,
        encoding,
        NetworkSettings::default(),
        0.5,
        seed,
    )
}

pub fn save(dir: &Path, name: &str, p: &Policy) -> PathBuf {
    let path = dir.join(format!("{name}.yaml"));
    p.save(&path).expect("save policy");
    path
}

/// The controller's tick period in ns, as it computes it.
pub fn period_ns(rate_hz: f64) -> i64 {
    Duration::from_secs_f64(1.0 / rate_hz).as_nanos() as i64
}

/// The probe's view of a controller: its commands and state as channels.
pub struct Probe {
    pub node: RosNode,
    pub traj: mpsc::Receiver<JointTrajectory>,
    pub state: mpsc::Receiver<ControllerState>,
}

impl Probe {
    pub fn new(domain: u16) -> Probe {
        let mut node = node("probe", domain, &[]);
        let traj = node
            .subscribe_channel::<JointTrajectory>("joint_trajectory", qos::COMMAND, 1000)
            .expect("sub");
        let state = node
            .subscribe_channel::<ControllerState>("/cpg_rbf_controller/state", qos::STATE, 1000)
            .expect("sub");
        Probe { node, traj, state }
    }

    pub fn publisher<M: RosMessage>(
        &mut self,
        topic: &str,
        q: ros_glue::ros2_client::QosProfile,
    ) -> Publisher<M> {
        self.node.publisher::<M>(topic, q).expect("publisher")
    }
}

/// Drives a `use_sim_time` controller tick by tick from a Rust `/clock` publisher.
pub struct SimDriver {
    clock: Publisher<Clock>,
    pub t_ns: i64,
    pub period_ns: i64,
    started: bool,
}

/// One tick as seen by the probe.
#[derive(Debug, Clone)]
pub struct Tick {
    pub traj: JointTrajectory,
    pub state: ControllerState,
}

impl SimDriver {
    pub fn new(probe: &mut Probe, start_s: i64, rate_hz: f64) -> SimDriver {
        SimDriver {
            clock: probe.publisher::<Clock>("/clock", qos::CLOCK),
            t_ns: start_s * 1_000_000_000,
            period_ns: period_ns(rate_hz),
            started: false,
        }
    }

    /// Sets the clock to the next tick time and returns that tick's command and state.
    /// Until the first tick is seen (discovery), unanswered times are skipped.
    pub async fn step(&mut self, probe: &mut Probe, running: &mut Running) -> Tick {
        let deadline = Instant::now() + WAIT;
        loop {
            let t = Time::from_nanos(self.t_ns);
            let tried = Instant::now();
            let mut traj: Option<JointTrajectory> = None;
            let mut state: Option<ControllerState> = None;
            while tried.elapsed() < Duration::from_millis(if self.started { 10_000 } else { 150 }) {
                self.clock
                    .publish(Clock { clock: t })
                    .expect("publish /clock");
                let wait = tokio::time::sleep(Duration::from_millis(10));
                tokio::pin!(wait);
                loop {
                    tokio::select! {
                        Some(m) = probe.traj.recv() => {
                            assert!(m.header.stamp <= t, "tick stamped {:?} after the clock {t:?}", m.header.stamp);
                            if m.header.stamp == t { traj = Some(m); }
                        }
                        Some(s) = probe.state.recv() => {
                            if s.header.stamp == t { state = Some(s); }
                        }
                        _ = &mut wait => break,
                    }
                    if traj.is_some() && state.is_some() {
                        break;
                    }
                }
                if let (Some(traj), Some(state)) = (traj.take(), state.take()) {
                    self.started = true;
                    self.t_ns += self.period_ns;
                    return Tick { traj, state };
                }
            }
            running.assert_running().await;
            assert!(
                Instant::now() < deadline,
                "no tick at sim time {t:?} within {WAIT:?}"
            );
            if self.started {
                panic!("the tick at {t:?} was lost (state or command) after the first tick");
            }
            self.t_ns += self.period_ns;
        }
    }
}
