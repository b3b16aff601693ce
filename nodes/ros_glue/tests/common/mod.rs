//! Helpers of the real-peer tests: private domain ids, a Cyclone DDS peer process
//! (`tests/python/cyclone_peer.py` in the venv made by `tests/python/setup.sh`), bounded
//! waits. The peer tests fail, never skip, when the venv is missing.

#![allow(dead_code)]

use std::{
    path::{Path, PathBuf},
    time::Duration,
};

use ros_glue::{RosArgs, RosNode};

/// The Cyclone DDS peer process (shared by every crate's real-peer tests).
#[allow(unused_imports)]
pub use cyclone_peer::Peer;

pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A node on `domain`, loopback only, with `extra` ROS arguments (e.g. `-p x:=1`).
pub fn node(name: &str, domain: u16, extra: &[&str]) -> RosNode {
    let mut args = vec!["test".to_string(), "--ros-args".to_string()];
    args.extend(extra.iter().map(|s| s.to_string()));
    RosNode::builder(name)
        .args(RosArgs::parse(args).expect("ROS args"))
        .domain_id(domain)
        .interfaces(["127.0.0.1".parse().expect("ip")])
        .build()
        .expect("node builds")
}

/// A bound for every wait of the tests (discovery takes 0.1-0.3 s; the machine is noisy).
pub const WAIT: Duration = Duration::from_secs(30);
