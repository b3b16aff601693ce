//! `/clock` has one type on the wire: sim_bridge publishes rosgraph_msgs/msg/Clock and
//! every node's ros2-client spinner subscribes it as that (patches/ros2-client), so rustdds
//! logs no "Inconsistent topic update" (it did in every node: the spinner subscribed
//! builtin_interfaces/msg/Time).

mod common;

use std::time::Duration;

use common::{NodeProcess, ON_SIM_TIME};

#[test]
fn no_node_logs_a_type_clash_on_clock() {
    let dir = tempfile::tempdir().unwrap();
    let domain = ros_glue::private_domain_id(175);
    let mut sim = NodeProcess::start(system_tests::exe("sim_bridge"), domain, &[], dir.path());
    let mut controller = NodeProcess::start(
        system_tests::exe("cpg_rbf_controller"),
        domain,
        ON_SIM_TIME,
        dir.path(),
    );
    let mut worker =
        NodeProcess::start(system_tests::exe("episode_worker"), domain, &[], dir.path());
    // Discovery of every endpoint (and its type) takes well under this on loopback.
    std::thread::sleep(Duration::from_secs(4));
    for p in [&mut sim, &mut controller, &mut worker] {
        p.assert_running();
        let log = p.log_text();
        assert!(
            log.contains("ROS_DOMAIN_ID"),
            "the node started and logs: {log}"
        );
        assert!(
            !log.contains("Inconsistent topic update"),
            "a type clash was logged:\n{log}"
        );
    }
}
