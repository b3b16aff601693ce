//! Helpers of the node tests: those of `ros_glue::testing` (nodes in-process as tokio tasks
//! on private domain ids, loopback only; the Cyclone DDS peer; bounded waits) and the nodes
//! under test.

#![allow(dead_code)]

#[allow(unused_imports)] // not every test binary uses every helper
pub use ros_glue::testing::{
    Peer, Running, WAIT, call, gentle, next_matching, node, on_domain, repo_root, ros_args, save,
    wild,
};

pub fn start_manager(domain: u16, extra: &[&str]) -> Running {
    let builder = on_domain(policy_manager::builder(), domain, extra);
    Running::spawn("policy_manager", |shutdown| {
        policy_manager::run_until(builder, shutdown.wait())
    })
}

pub fn morf() -> robot_model::RobotModel {
    robot_model::RobotModel::load_by_name("morf").expect("robots/morf")
}

pub fn morf_d() -> robot_model::RobotModel {
    robot_model::RobotModel::load_by_name("morf_d").expect("robots/morf_d")
}
