//! Helpers of the bridge crates' real-peer tests (feature `testing`): test nodes on a
//! private domain pinned to loopback, the Cyclone DDS peer process
//! (`tests/python/cyclone_peer.py` in the venv made by `tests/python/setup.sh`), bounded
//! waits. The peer tests fail, never skip, when the venv is missing.

use std::{
    io::{BufRead, BufReader, Read},
    path::{Path, PathBuf},
    process::{Child, Command, Stdio},
    sync::mpsc,
    time::{Duration, Instant},
};

use ros_glue::{RosArgs, RosNode};
use serde_json::Value;

/// A bound for every wait of the tests (discovery takes 0.1-0.3 s; the machine is noisy).
pub const WAIT: Duration = Duration::from_secs(30);

/// The workspace root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// ROS arguments `test --ros-args <extra...>`.
pub fn ros_args(extra: &[&str]) -> RosArgs {
    let mut args = vec!["test".to_string(), "--ros-args".to_string()];
    args.extend(extra.iter().map(|s| s.to_string()));
    RosArgs::parse(args).expect("ROS args")
}

/// A node on `domain`, loopback only, with `extra` ROS arguments (e.g. `-p x:=1`).
pub fn node(name: &str, domain: u16, extra: &[&str]) -> RosNode {
    RosNode::builder(name)
        .args(ros_args(extra))
        .domain_id(domain)
        .interfaces(["127.0.0.1".parse().expect("ip")])
        .rosout(false)
        .build()
        .expect("node builds")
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
#[derive(Debug)]
pub struct Peer {
    child: Child,
    lines: mpsc::Receiver<String>,
    stderr: mpsc::Receiver<String>,
    what: String,
}

impl Peer {
    /// Starts `cyclone_peer.py --domain <domain> <args...>` (type definitions from the
    /// repository's msgs/ and msgs/tests/reference/).
    pub fn spawn(domain: u16, args: &[&str]) -> Peer {
        let python = venv_python();
        let script = repo_root().join("tests/python/cyclone_peer.py");
        let mut child = Command::new(&python)
            .arg(&script)
            .arg("--domain")
            .arg(domain.to_string())
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", python.display()));
        let (tx, lines) = mpsc::channel();
        let stdout = child.stdout.take().expect("stdout");
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let (etx, stderr) = mpsc::channel();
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

    /// The next JSON line, or a panic naming the peer and its stderr. Blocks the calling
    /// thread: call it from `spawn_blocking` or a multi-threaded runtime.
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

/// The first sample on `sub` for which `keep` holds, within [`WAIT`]; panics naming
/// `what`.
pub async fn first_where<M: ros_glue::ros2_client::Message + 'static>(
    sub: &ros_glue::ros2_client::Subscription<M>,
    what: &str,
    mut keep: impl FnMut(&M) -> bool,
) -> M {
    use futures::StreamExt;
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    tokio::time::timeout(WAIT, async {
        loop {
            let (m, _) = stream.next().await.expect("stream").expect("sample");
            if keep(&m) {
                return m;
            }
        }
    })
    .await
    .unwrap_or_else(|_| panic!("timed out after {WAIT:?} waiting for {what}"))
}

/// The value of `key` in a diagnostic status.
pub fn diag_value<'a>(
    status: &'a cpg_rbf_msgs::diagnostic_msgs::DiagnosticStatus,
    key: &str,
) -> Option<&'a str> {
    status
        .values
        .iter()
        .find(|kv| kv.key == key)
        .map(|kv| kv.value.as_str())
}

/// The status named `name` in a diagnostics array.
pub fn diag_status<'a>(
    array: &'a cpg_rbf_msgs::diagnostic_msgs::DiagnosticArray,
    name: &str,
) -> Option<&'a cpg_rbf_msgs::diagnostic_msgs::DiagnosticStatus> {
    array.status.iter().find(|s| s.name == name)
}
