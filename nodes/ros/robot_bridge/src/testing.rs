//! Helpers of the bridge crates' real-peer tests (feature `testing`): those of
//! `ros_glue::testing` plus diagnostics lookups.

use ros_glue::RosNode;

pub use ros_glue::testing::{
    Peer, WAIT, call, eventually, first_where, on_domain, repo_root, ros_args, venv_python,
};

/// A node on `domain`, loopback only, with `extra` ROS arguments (e.g. `-p x:=1`), not
/// logging to /rosout.
pub fn node(name: &str, domain: u16, extra: &[&str]) -> RosNode {
    on_domain(RosNode::builder(name), domain, extra)
        .rosout(false)
        .build()
        .expect("node builds")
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
