//! `launch_scripts/sim.sh` as a user runs it, on this build's executables
//! (`CPG_RBF_BIN_DIR`) and a private ROS_DOMAIN_ID: a robot other than MORF starts on its own
//! policy, a policy that does not exist is refused before any node starts, a node that fails
//! on a bad parameter makes the script fail, and Ctrl-C stops it. `--record DIR` (sim.sh, and
//! morf_hardware.sh on the servo-bus emulator) leaves a closed bag; a used folder is refused.

mod common;

use std::path::Path;
use std::process::{Child, Command, ExitStatus};
use std::time::{Duration, Instant};

use common::{launch_script, wait_bounded};

/// sim.sh with `args`, `env` added, output to `log`.
fn sim_sh(args: &[&str], env: &[(&str, &str)], log: &Path) -> Child {
    let env = [&[("RUST_LOG", "info")], env].concat();
    launch_script("sim.sh", args, &env, ros_glue::private_domain_id(160), log)
}

/// Lets a recording suite run 2 s more, then Ctrl-C (SIGINT) to the script; its exit
/// status (within 30 s).
fn record_then_ctrl_c(child: &mut std::process::Child, log: &std::path::Path) -> ExitStatus {
    std::thread::sleep(Duration::from_secs(2));
    assert!(
        Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    wait_bounded(child, Duration::from_secs(30), log)
}

#[test]
fn another_robot_runs_its_own_policy_and_ctrl_c_stops_every_node() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("sim.log");
    let mut child = sim_sh(&["laikago"], &[], &log);
    let want = "policy laikago_indirect (robot laikago, cpg_rbf, indirect) active";
    let start = Instant::now();
    loop {
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        if text.contains(want) {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("sim.sh exited ({status}) before the controller ran a policy:\n{text}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no `{want}` in 60 s:\n{text}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = wait_bounded(&mut child, Duration::from_secs(30), &log);
    assert_eq!(status.code(), Some(130), "Ctrl-C: exit 130");
    // The script stops the nodes with SIGTERM: each stops cleanly.
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.contains("/sim_bridge: stopped"), "{text}");
    assert_eq!(
        text.matches("SIGTERM, stopping").count(),
        2,
        "controller and policy manager:\n{text}"
    );
}

#[test]
fn a_missing_policy_is_refused_before_any_node_starts() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("sim.log");
    let mut child = sim_sh(&["alpha"], &[("POLICY", "alpha_no_such_policy")], &log);
    let status = wait_bounded(&mut child, Duration::from_secs(30), &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(status.code(), Some(2), "{text}");
    assert!(
        text.contains("no policy config/policies/alpha_no_such_policy.yaml")
            && text.contains("alpha_semi_indirect"),
        "{text}"
    );
    assert!(!text.contains("--ros-args"), "a node was started:\n{text}");
}

#[test]
fn a_node_failing_on_a_bad_parameter_fails_the_script() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("sim.log");
    let mut child = sim_sh(&["morf", "--", "-p", "no_such_parameter:=1"], &[], &log);
    let status = wait_bounded(&mut child, Duration::from_secs(60), &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(status.code(), Some(1), "{text}");
    assert!(
        text.contains("no_such_parameter") && text.contains("a node exited with status 1"),
        "{text}"
    );
}

/// Waits (bounded) until `log` contains every one of `want`.
fn wait_for_log(child: &mut Child, log: &Path, want: &[&str], limit: Duration) {
    let start = Instant::now();
    loop {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        if want.iter().all(|w| text.contains(w)) {
            return;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the script exited ({status}) before {want:?}:\n{text}");
        }
        assert!(start.elapsed() < limit, "no {want:?} in {limit:?}:\n{text}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
fn sim_sh_record_writes_a_closed_bag_and_refuses_a_used_folder() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("sim.log");
    let bag = dir.path().join("walk_bag");
    let mut child = sim_sh(&["--record", bag.to_str().unwrap()], &[], &log);
    wait_for_log(
        &mut child,
        &log,
        &[
            "policy morf_indirect (robot morf, cpg_rbf, indirect) active",
            "recording /joint_trajectory (",
            "recording /active_policy (",
        ],
        Duration::from_secs(60),
    );
    let status = record_then_ctrl_c(&mut child, &log);
    assert_eq!(status.code(), Some(130), "Ctrl-C: exit 130");
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(
        text.matches("SIGTERM, stopping").count(),
        3,
        "controller, policy manager and recorder:\n{text}"
    );
    let b = bag_recorder::Bag::open(&bag).unwrap_or_else(|e| panic!("{e}:\n{text}"));
    let policies = b
        .decoded::<cpg_rbf_msgs::msg::Policy>("/active_policy")
        .unwrap();
    assert_eq!(policies.len(), 1);
    assert_eq!(policies[0].1.name, "morf_indirect");
    for t in ["/joint_trajectory", "/joint_states", "/odom", "/clock"] {
        assert!(b.on(t).count() > 60, "{t}: {} messages", b.on(t).count());
    }

    // The same folder again: refused before any node starts.
    let log2 = dir.path().join("sim2.log");
    let mut child = sim_sh(&["--record", bag.to_str().unwrap()], &[], &log2);
    let status = wait_bounded(&mut child, Duration::from_secs(30), &log2);
    let text = std::fs::read_to_string(&log2).unwrap();
    assert_eq!(status.code(), Some(2), "{text}");
    assert!(text.contains("exists and is not empty"), "{text}");
    assert!(!text.contains("--ros-args"), "a node was started:\n{text}");
}

#[test]
fn morf_hardware_sh_record_records_the_servo_bridge() {
    use servo_bus_emulator::{Emulator, EmulatorConfig};
    let ids: Vec<u8> = (1..=6u8)
        .flat_map(|leg| (1..=3u8).map(move |j| leg * 10 + j))
        .collect();
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350(ids)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("hw.log");
    let bag = dir.path().join("robot_bag");
    let mut child = launch_script(
        "morf_hardware.sh",
        &[
            emu.path().to_str().unwrap(),
            "--record",
            bag.to_str().unwrap(),
        ],
        &[("RUST_LOG", "info")],
        ros_glue::private_domain_id(160),
        &log,
    );
    wait_for_log(
        &mut child,
        &log,
        &["recording /joint_states (", "recording /active_policy ("],
        Duration::from_secs(60),
    );
    let status = record_then_ctrl_c(&mut child, &log);
    assert_eq!(status.code(), Some(130));
    let text = std::fs::read_to_string(&log).unwrap();
    let b = bag_recorder::Bag::open(&bag).unwrap_or_else(|e| panic!("{e}:\n{text}"));
    let states = b
        .decoded::<cpg_rbf_msgs::sensor_msgs::JointState>("/joint_states")
        .unwrap();
    assert!(states.len() > 10, "{} joint_states", states.len());
    assert_eq!(states[0].1.name.len(), 18, "every servo read");
    assert!(b.on("/diagnostics").count() > 0);
}
