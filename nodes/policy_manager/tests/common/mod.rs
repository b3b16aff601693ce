//! Helpers of the node tests: nodes run in-process as tokio tasks on private domain ids,
//! loopback only; a Cyclone DDS peer process
//! (`tests/python/cyclone_peer.py` in the venv made by `tests/python/setup.sh`); bounded
//! waits. The peer tests fail, never skip, when the venv is missing.

#![allow(dead_code)]

use std::{
    path::{Path, PathBuf},
    time::{Duration, Instant},
};

use cpg_rbf::{Controller, Encoding, NetworkSettings, Policy};
use cpg_rbf_msgs::RosService;
use ros_glue::{NodeBuilder, RosArgs, RosNode};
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
