//! What the pool's test and its benchmark (`benches/pool.rs`) share: nodes on a private
//! domain and sim_bridge's episode workers in this process.
#![allow(dead_code)]

use ros_glue::{RosArgs, RosNode};

/// A node `name` on `domain` with `extra` ROS arguments (`-p x:=1`), without `/rosout`.
pub fn node(name: &str, domain: u16, extra: &[&str]) -> RosNode {
    let mut args = vec!["pool_test", "--ros-args"];
    args.extend_from_slice(extra);
    RosNode::builder(name)
        .domain_id(domain)
        .args(RosArgs::parse(args).unwrap())
        .rosout(false)
        .build()
        .unwrap()
}

/// sim_bridge's episode worker `name` in this process: MORF only, `capacity` episodes at once.
pub fn worker(domain: u16, name: &str, capacity: usize) -> sim_bridge::worker::RunningWorker {
    let capacity = format!("capacity:={capacity}");
    sim_bridge::worker::start(node(
        name,
        domain,
        &["-p", &capacity, "-p", "robots:=[morf]"],
    ))
    .expect("the worker starts")
}
