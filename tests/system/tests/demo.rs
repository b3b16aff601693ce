//! The main job as a user runs it: `launch_scripts/demo.sh` (on this build's executables,
//! `CPG_RBF_BIN_DIR`, a private ROS_DOMAIN_ID, 8-s walks instead of 30). It must pass its own
//! checks (exit 0): the broken R2 found by joint tracking, the swap to the MORF-D policy,
//! MORF walking forward after it, the swap back, every node stopped cleanly. Then its bag is
//! read back with the Python `rosbags` library: topics, types, counts against the 60 Hz
//! rates, monotonic stamps, and the odom distance equal to the report's.

mod common;

use std::time::Duration;

use common::{launch_script, wait_bounded};

const WALK_S: f64 = 8.0;

#[test]
fn the_demo_finds_the_broken_leg_swaps_walks_on_and_its_bag_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let log = dir.path().join("demo.log");
    let mut child = launch_script(
        "demo.sh",
        &[
            "--walk-s",
            &WALK_S.to_string(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
        ros_glue::private_domain_id(60),
        &log,
    );
    let status = wait_bounded(&mut child, Duration::from_secs(300), &log);
    let text = std::fs::read_to_string(&log).unwrap();
    eprintln!("{text}");
    assert!(status.success(), "demo.sh: {status}\n{text}");
    // The phases, printed as they happen.
    for line in [
        "MORF walks on six legs",
        "R2 broken in the simulation at",
        "faulty by joint_tracking",
        "first tick on morf_d_semi_indirect",
        "R2 repaired in the simulation and the fault cleared",
        "first tick back on morf_indirect",
        "PASS in",
    ] {
        assert!(text.contains(line), "`{line}` not printed:\n{text}");
    }
    for node in [
        "cpg_rbf_controller",
        "policy_manager",
        "sim_bridge",
        "bag_recorder",
    ] {
        assert!(
            text.contains(&format!("{node}: stopped cleanly (exit 0)")),
            "{node}:\n{text}"
        );
    }

    // The report's numbers (from the bag).
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report/report.json")).unwrap())
            .unwrap();
    let checks = report["checks"].as_array().unwrap();
    assert!(checks.len() >= 6);
    for c in checks {
        assert_eq!(c["ok"], true, "{c}");
    }
    let e = &report["events"];
    assert_eq!(e["detected"]["source"], "joint_tracking");
    assert_eq!(e["detected"]["legs"][0], "R2");
    assert_eq!(e["swapped"]["to"], "morf_d_semi_indirect");
    let delay = e["detected"]["t_s"].as_f64().unwrap() - e["break_s"].as_f64().unwrap();
    assert!(
        (0.5..=5.0).contains(&delay),
        "detection {delay:.2} s after the break"
    );
    let five = report["phases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| {
            p["policy"] == "morf_d_semi_indirect" && p["name"].as_str().unwrap().contains("running")
        })
        .expect("the MORF-D phase");
    assert!(
        five["walked_m"].as_f64().unwrap() > 0.03 * WALK_S,
        "walked on after the swap: {five}"
    );
    for f in [
        "report/report.md",
        "report/walk.png",
        "report/walk.svg",
        "report/swap_1_morf_d_semi_indirect.png",
        "report/swap_2_morf_indirect.png",
        "bag/metadata.yaml",
        "bag/bag_0.mcap",
        "logs/sim_bridge.log",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }

    // The bag, read by rosbags with the types from its own schemas.
    let r = bag_recorder::testing::rosbags(&out.join("bag"));
    assert_eq!(r["ok"], true, "{r}");
    let t = r["topics"].as_object().unwrap();
    for (topic, ty) in [
        ("/joint_trajectory", "trajectory_msgs/msg/JointTrajectory"),
        ("/joint_states", "sensor_msgs/msg/JointState"),
        ("/imu", "sensor_msgs/msg/Imu"),
        ("/odom", "nav_msgs/msg/Odometry"),
        ("/active_policy", "cpg_rbf_msgs/msg/Policy"),
        ("/leg_faults", "cpg_rbf_msgs/msg/LegFaults"),
        ("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
        ("/clock", "rosgraph_msgs/msg/Clock"),
        (
            "/cpg_rbf_controller/state",
            "cpg_rbf_msgs/msg/ControllerState",
        ),
    ] {
        assert_eq!(t[topic]["type"], ty, "{topic}: {r}");
        assert_eq!(t[topic]["count"], t[topic]["count_meta"], "{topic}");
    }
    assert!(
        !t.contains_key("/tf"),
        "nothing publishes /tf in simulation"
    );
    assert_eq!(t.len(), 9, "{:?}", t.keys().collect::<Vec<_>>());
    // 60 Hz topics: one message per tick of their own stamps (the controller's ticks on
    // /clock, the bridge's state), none lost on loopback.
    for topic in [
        "/joint_states",
        "/imu",
        "/odom",
        "/joint_trajectory",
        "/cpg_rbf_controller/state",
    ] {
        let d = &t[topic];
        let span = d["last_stamp_s"].as_f64().unwrap() - d["first_stamp_s"].as_f64().unwrap();
        let count = d["count"].as_f64().unwrap();
        let expected = span * 60.0 + 1.0;
        assert!(
            span > 3.0 * WALK_S && (count - expected).abs() <= expected * 0.02 + 2.0,
            "{topic}: {count} messages over {span:.2} s of stamps, expected {expected:.0}"
        );
        assert_eq!(d["header_monotonic"], true, "{topic}");
    }
    // /clock: one per tick too, best effort, depth 1; on a busy machine DDS loses a few
    // (1 % of them in a 2-minute demo at load 6, counted from sequence gaps): within 5 %.
    let clock = &t["/clock"]["count"].as_f64().unwrap();
    let states = &t["/joint_states"]["count"].as_f64().unwrap();
    assert!(
        (clock - states).abs() <= states * 0.05 + 2.0,
        "/clock {clock} vs joint_states {states}"
    );
    // The latched topics: the first policy, the MORF-D one, back; the fault and its clearing.
    assert!(t["/active_policy"]["count"].as_u64().unwrap() >= 3);
    assert!(t["/leg_faults"]["count"].as_u64().unwrap() >= 2);
    // Diagnostics: bridge, controller and manager at about 1 Hz each (plus changes).
    let diag = t["/diagnostics"]["count"].as_f64().unwrap();
    assert!(diag >= 3.0 * WALK_S, "{diag} diagnostics");
    assert_eq!(r["log_monotonic"], true);
    let d_bag = r["odom"]["distance_m"].as_f64().unwrap();
    let d_report = report["distance_m"].as_f64().unwrap();
    assert!(
        (d_bag - d_report).abs() < 1e-9,
        "odom distance: rosbags {d_bag} m, report {d_report} m"
    );
    assert!(d_report > 0.3, "{d_report}");
}
