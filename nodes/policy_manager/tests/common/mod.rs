//! Helpers of the node tests: nodes run in-process as tokio tasks on private domain ids,
//! loopback only; a Cyclone DDS peer process
//! (`tests/python/cyclone_peer.py` in the venv made by `tests/python/setup.sh`); bounded
//! waits. The peer tests fail, never skip, when the venv is missing.

#![allow(dead_code)]

use std::{
    io::{BufRead, BufReader, Read},
    path::{Path, PathBuf},
    process::{Child, Command, Stdio},
    sync::mpsc as std_mpsc,
    time::{Duration, Instant},
};

use cpg_rbf::{Controller, Encoding, NetworkSettings, Policy};
use cpg_rbf_msgs::RosService;
use ros_glue::{NodeBuilder, RosArgs, RosNode};
use serde_json::Value;
use tokio::sync::{mpsc, oneshot};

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

/// The venv's python: `$CPG_RBF_VENV/bin/python` or `<repo>/.venv/bin/python`.
pub fn venv_python() -> PathBuf {
    let venv = std::env::var_os("CPG_RBF_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_root().join(".venv"));
    let python = venv.join("bin/python");
    assert!(
        python.exists(),
        "the Cyclone DDS test peer needs the Python venv {}: run tests/python/setup.sh first",
        venv.display()
    );
    python
}

/// A running `cyclone_peer.py`; killed when dropped.
pub struct Peer {
    child: Child,
    lines: std_mpsc::Receiver<String>,
    stderr: std_mpsc::Receiver<String>,
    what: String,
}

impl Peer {
    /// Starts `cyclone_peer.py --domain <domain> <args...>` (with the rcl_interfaces
    /// definitions of ros_glue's tests, for `ros2 param` calls).
    pub fn spawn(domain: u16, args: &[&str]) -> Peer {
        let python = venv_python();
        let script = repo_root().join("tests/python/cyclone_peer.py");
        let interfaces = repo_root().join("nodes/ros_glue/tests/interfaces");
        let mut child = Command::new(&python)
            .arg(&script)
            .arg("--domain")
            .arg(domain.to_string())
            .arg("--root")
            .arg(&interfaces)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", python.display()));
        let (tx, lines) = std_mpsc::channel();
        let stdout = child.stdout.take().expect("stdout");
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let (etx, stderr) = std_mpsc::channel();
        let mut err = child.stderr.take().expect("stderr");
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = err.read_to_string(&mut text);
            let _ = etx.send(text);
        });
        Peer {
            child,
            lines,
            stderr,
            what: format!("cyclone_peer {}", args.join(" ")),
        }
    }

    fn stderr_text(&mut self) -> String {
        let _ = self.child.kill();
        let _ = self.child.wait();
        self.stderr
            .recv_timeout(Duration::from_secs(2))
            .unwrap_or_default()
    }

    /// The next JSON line, or a panic naming the peer and its stderr. Blocks the thread:
    /// call it from `spawn_blocking` or a multi-thread runtime.
    pub fn next_json(&mut self, timeout: Duration) -> Value {
        match self.lines.recv_timeout(timeout) {
            Ok(line) => serde_json::from_str(&line)
                .unwrap_or_else(|e| panic!("{}: bad JSON line {line:?}: {e}", self.what)),
            Err(_) => {
                let err = self.stderr_text();
                panic!(
                    "{}: nothing printed within {:.1} s; stderr:\n{err}",
                    self.what,
                    timeout.as_secs_f64()
                )
            }
        }
    }

    /// Waits for `{"ready": true}`.
    pub fn wait_ready(&mut self, timeout: Duration) {
        let v = self.next_json(timeout);
        assert_eq!(
            v["ready"],
            Value::Bool(true),
            "{}: expected ready, got {v}",
            self.what
        );
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
