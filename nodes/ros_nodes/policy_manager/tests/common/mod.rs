//! Helpers of the node tests: those of `ros_glue::testing` (nodes in-process as tokio tasks
//! on private domain ids, loopback only; the Cyclone DDS peer; bounded waits) and the nodes
//! under test.

#![allow(dead_code)]

#[allow(unused_imports)] // not every test binary uses every helper
pub use policy_manager::testing::start as start_manager;
#[allow(unused_imports)] // not every test binary uses every helper
pub use ros_glue::testing::{
    Peer, Running, WAIT, call, gentle, next_matching, node, on_domain, repo_root, ros_args, save,
    set_leg_fault, wild,
};

pub fn morf() -> robot_model::RobotModel {
    robot_model::RobotModel::load_by_name("morf").expect("robots/morf")
}

pub fn morf_d() -> robot_model::RobotModel {
    robot_model::RobotModel::load_by_name("morf_d").expect("robots/morf_d")
}

/// The tests' policy library: (file name, robot, encoding, seed) of random CPG-RBF
/// policies with small weights.
pub const LIBRARY: [(&str, &str, cpg_rbf::Encoding, u64); 3] = [
    ("morf_indirect", "morf", cpg_rbf::Encoding::Indirect, 1),
    (
        "morf_d_semi_indirect",
        "morf_d",
        cpg_rbf::Encoding::SemiIndirect,
        2,
    ),
    (
        "laikago_indirect",
        "laikago",
        cpg_rbf::Encoding::Indirect,
        3,
    ),
];

/// Saves `policies` (rows of [`LIBRARY`]) as `<dir>/<name>.yaml`; returns the first.
pub fn save_library(
    dir: &std::path::Path,
    policies: &[(&str, &str, cpg_rbf::Encoding, u64)],
) -> cpg_rbf::Policy {
    let saved: Vec<cpg_rbf::Policy> = policies
        .iter()
        .map(|&(name, robot, encoding, seed)| {
            let spec = robot_model::RobotModel::load_by_name(robot).unwrap().spec;
            let p = cpg_rbf::Policy::random(
                &spec,
                cpg_rbf::ControllerKind::CpgRbf,
                encoding,
                cpg_rbf::NetworkSettings::default(),
                0.01,
                seed,
            );
            save(dir, name, &p);
            p
        })
        .collect();
    saved.into_iter().next().expect("a policy")
}
