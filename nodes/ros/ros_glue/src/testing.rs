//! Helpers of the suite's DDS tests (feature `testing`, used as a dev-dependency): nodes on
//! a private domain id pinned to loopback, nodes under test run as tokio tasks, bounded
//! waits, service calls with retries, and the Cyclone DDS peer process
//! (`tests/python/cyclone_peer.py` in the venv made by `tests/python/setup.sh`). The peer
//! tests fail, never skip, when the venv is missing.

use std::{
    future::Future,
    path::{Path, PathBuf},
    time::{Duration, Instant},
};

use cpg_rbf::{ControllerKind, Encoding, NetworkSettings, Policy, RobotSpec};
use cpg_rbf_msgs::RosService;
use tokio::sync::{mpsc, oneshot};

pub use cyclone_peer::{Peer, venv_python};

use crate::{NodeBuilder, RosArgs, RosNode};

/// A bound for every wait of the tests (discovery takes 0.1-0.3 s; the machine is noisy).
pub const WAIT: Duration = Duration::from_secs(30);

/// The workspace root: [`crate::workspace_root`].
pub fn repo_root() -> PathBuf {
    crate::workspace_root()
}

/// ROS arguments `test --ros-args <extra...>`.
pub fn ros_args(extra: &[&str]) -> RosArgs {
    let mut args = vec!["test".to_string(), "--ros-args".to_string()];
    args.extend(extra.iter().map(|s| s.to_string()));
    RosArgs::parse(args).expect("ROS args")
}

/// `builder` on `domain`, loopback only, with `extra` ROS arguments (e.g. `-p x:=1`).
pub fn on_domain(builder: NodeBuilder, domain: u16, extra: &[&str]) -> NodeBuilder {
    builder
        .args(ros_args(extra))
        .domain_id(domain)
        .interfaces(["127.0.0.1".parse().expect("ip")])
}

/// A Cyclone peer on `domain` with [`crate::qos::SENSOR`]'s QoS (best effort, keep last 5)
/// running `command` (`sub <topic> <type>`, `pub <topic> <type> <json>`, ...).
pub fn sensor_peer(domain: u16, command: &[&str]) -> Peer {
    let mut args = vec!["--reliability", "best_effort", "--depth", "5"];
    args.extend_from_slice(command);
    Peer::spawn(domain, &args)
}

/// A Cyclone peer on `domain` publishing `/clock` from 100 s: `count` samples, `step_s`
/// apart in sim time, `rate_hz` of them a second; returned once it is ready.
pub fn clock_peer(domain: u16, step_s: f64, rate_hz: f64, count: u32) -> Peer {
    let (step, rate, count) = (step_s.to_string(), rate_hz.to_string(), count.to_string());
    let mut peer = Peer::spawn(
        domain,
        &[
            "clock",
            "--start-s",
            "100",
            "--step-s",
            &step,
            "--rate",
            &rate,
            "--count",
            &count,
        ],
    );
    peer.wait_ready(WAIT);
    peer
}

/// A plain node on `domain`, loopback only.
pub fn node(name: &str, domain: u16, extra: &[&str]) -> RosNode {
    on_domain(RosNode::builder(name), domain, extra)
        .build()
        .expect("node builds")
}

/// A node under test running as a tokio task until stopped.
#[derive(Debug)]
pub struct Running {
    what: &'static str,
    stop: Option<oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<anyhow::Result<()>>>,
}

impl Running {
    /// Spawns `run(shutdown)`, a node's `run_until`; [`Running::stop`] completes `shutdown`.
    pub fn spawn<F, E>(what: &'static str, run: impl FnOnce(Shutdown) -> F) -> Running
    where
        F: Future<Output = Result<(), E>> + Send + 'static,
        E: std::error::Error + Send + Sync + 'static,
    {
        let (tx, rx) = oneshot::channel();
        let running = run(Shutdown(rx));
        Running {
            what,
            stop: Some(tx),
            task: Some(tokio::spawn(async move {
                running.await.map_err(anyhow::Error::from)
            })),
        }
    }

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

/// The shutdown signal handed to a node under test: completes when [`Running::stop`] is
/// called (or the `Running` is dropped).
#[derive(Debug)]
pub struct Shutdown(oneshot::Receiver<()>);

impl Shutdown {
    pub async fn wait(self) {
        let _ = self.0.await;
    }
}

/// The next item on `rx` for which `pred` holds, within [`WAIT`]; panics naming `what`, how
/// many items were passed over and the last of them.
pub async fn next_matching<T: std::fmt::Debug>(
    rx: &mut mpsc::Receiver<T>,
    what: &str,
    mut pred: impl FnMut(&T) -> bool,
) -> T {
    let deadline = tokio::time::Instant::now() + WAIT;
    // What was passed over, for the failure message.
    let mut skipped = 0usize;
    let mut last_skipped = String::new();
    loop {
        match tokio::time::timeout_at(deadline, rx.recv()).await {
            Ok(Some(v)) if pred(&v) => return v,
            Ok(Some(v)) => {
                skipped += 1;
                last_skipped = format!("{v:?}").chars().take(600).collect();
            }
            Ok(None) => panic!("{what}: channel closed ({skipped} skipped, last {last_skipped})"),
            Err(_) => panic!(
                "{what}: nothing within {WAIT:?} ({skipped} samples skipped, the last: {last_skipped})"
            ),
        }
    }
}

/// Polls `f` every 10 ms until it returns `Some`, at most `timeout`; panics naming `what`.
pub async fn eventually<T>(what: &str, timeout: Duration, mut f: impl FnMut() -> Option<T>) -> T {
    let t0 = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(
            t0.elapsed() < timeout,
            "timed out after {:.1} s waiting for {what}",
            timeout.as_secs_f64()
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

/// The first sample on `sub` for which `keep` holds, within [`WAIT`]; panics naming
/// `what`.
pub async fn first_where<M: ros2_client::Message + 'static>(
    sub: &ros2_client::Subscription<M>,
    what: &str,
    keep: impl FnMut(&M) -> bool,
) -> M {
    first_where_within(sub, what, WAIT, keep).await
}

/// The first sample on `sub` for which `keep` holds, within `timeout`; panics naming
/// `what`.
pub async fn first_where_within<M: ros2_client::Message + 'static>(
    sub: &ros2_client::Subscription<M>,
    what: &str,
    timeout: Duration,
    mut keep: impl FnMut(&M) -> bool,
) -> M {
    use futures::StreamExt;
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    tokio::time::timeout(timeout, async {
        loop {
            let (m, _) = stream.next().await.expect("stream").expect("sample");
            if keep(&m) {
                return m;
            }
        }
    })
    .await
    .unwrap_or_else(|_| panic!("timed out after {timeout:?} waiting for {what}"))
}

/// The next sample on `sub`, within [`WAIT`]; panics naming `what`.
pub async fn next_sample<M: ros2_client::Message + 'static>(
    sub: &ros2_client::Subscription<M>,
    what: &str,
) -> M {
    first_where(sub, what, |_| true).await
}

/// One call of `client` (no retry), its reply within [`WAIT`].
pub async fn call_once<S: RosService>(
    client: &ros2_client::Client<S::Request, S::Response>,
    request: S::Request,
) -> S::Response {
    tokio::time::timeout(WAIT, client.async_call_service(request))
        .await
        .expect("reply in time")
        .expect("call succeeds")
}

/// Whether `server`'s reply writer matches the reply reader of the caller of `id` within
/// [`WAIT`]: what [`crate::send_reply`] waits for before it replies.
pub async fn reply_reader_matches<Req, Resp>(
    server: &ros2_client::Server<Req, Resp>,
    id: &ros2_client::RmwRequestId,
) -> bool
where
    Req: ros2_client::Message + 'static,
    Resp: ros2_client::Message + 'static,
{
    let deadline = Instant::now() + WAIT;
    while !server.response_reader_matched(id) {
        if Instant::now() >= deadline {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    true
}

/// Calls a service with retries, for a server that may reply before its reply writer has
/// matched our reader, a reply DDS then drops (servers of the suite wait for the match, see
/// [`crate::send_reply`]; other servers may not). The services of the suite are idempotent.
pub async fn call<S: RosService>(
    node: &RosNode,
    client: &ros2_client::Client<S::Request, S::Response>,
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

/// policy_manager's `~/set_leg_fault` for `legs`, with [`call`]'s retries.
pub async fn set_leg_fault(
    node: &RosNode,
    client: &ros2_client::Client<
        cpg_rbf_msgs::srv::SetLegFaultRequest,
        cpg_rbf_msgs::srv::SetLegFaultResponse,
    >,
    legs: &[&str],
    broken: bool,
) -> cpg_rbf_msgs::srv::SetLegFaultResponse {
    let legs = legs.iter().map(|s| s.to_string()).collect();
    call::<cpg_rbf_msgs::srv::SetLegFault>(
        node,
        client,
        cpg_rbf_msgs::srv::SetLegFaultRequest { legs, broken },
    )
    .await
}

/// A random CPG-RBF policy with small weights (~0.01 rad offsets): a controller's rate
/// limiter never acts, its outputs are exactly the core network's.
pub fn gentle(spec: &RobotSpec, encoding: Encoding, seed: u64) -> Policy {
    Policy::random(
        spec,
        ControllerKind::CpgRbf,
        encoding,
        NetworkSettings::default(),
        1e-5,
        seed,
    )
}

/// A random CPG-RBF policy with large weights: joints would jump without a rate limiter.
pub fn wild(spec: &RobotSpec, encoding: Encoding, seed: u64) -> Policy {
    Policy::random(
        spec,
        ControllerKind::CpgRbf,
        encoding,
        NetworkSettings::default(),
        0.5,
        seed,
    )
}

/// Saves `p` as `<dir>/<name>.yaml`.
pub fn save(dir: &Path, name: &str, p: &Policy) -> PathBuf {
    let path = dir.join(format!("{name}.yaml"));
    p.save(&path).expect("save policy");
    path
}
