//! Helpers of the bridge crates' real-peer tests (feature `testing`): test nodes on a
//! private domain pinned to loopback, the Cyclone DDS peer process
//! (`tests/python/cyclone_peer.py` in the venv made by `tests/python/setup.sh`), bounded
//! waits. The peer tests fail, never skip, when the venv is missing.

use std::{
    path::{Path, PathBuf},
    time::{Duration, Instant},
};

use ros_glue::{RosArgs, RosNode};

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

pub use cyclone_peer::{Peer, venv_python};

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
