//! `launch_scripts/sim.sh` as a user runs it, on this build's executables
//! (`CPG_RBF_BIN_DIR`) and a private ROS_DOMAIN_ID: a robot other than MORF starts on its own
//! policy, a policy that does not exist is refused before any node starts, a node that fails
//! on a bad parameter makes the script fail, and Ctrl-C stops it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../launch_scripts/sim.sh")
}

/// sim.sh with `args`, `env` added, output to `log`.
fn sim_sh(args: &[&str], env: &[(&str, &str)], log: &Path) -> Child {
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_sim_bridge"))
        .parent()
        .unwrap();
    let out = std::fs::File::create(log).unwrap();
    let mut cmd = Command::new("bash");
    cmd.arg(script())
        .args(args)
        .env("CPG_RBF_BIN_DIR", bin_dir)
        .env(
            "ROS_DOMAIN_ID",
            ros_glue::private_domain_id(160).to_string(),
        )
        .env("RUST_LOG", "info")
        .env_remove("POLICY")
        .stdin(Stdio::null())
        .stdout(out.try_clone().unwrap())
        .stderr(out);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.spawn().expect("bash")
}

fn wait_bounded(child: &mut Child, limit: Duration, log: &Path) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!(
                "sim.sh still running after {limit:?}:\n{}",
                std::fs::read_to_string(log).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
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
