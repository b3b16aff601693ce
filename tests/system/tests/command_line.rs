//! Every node executable refuses arguments outside `--ros-args` (`sim_bridge -p robot:=laikago`
//! would otherwise run MORF) and exits at once, naming them and the fix. The libraries do
//! not: a node built in a test or another program leaves them to that program.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const NODES: [&str; 6] = [
    "sim_bridge",
    "episode_worker",
    "hardware_bridge",
    "cpg_rbf_controller",
    "policy_manager",
    "pibb_trainer",
];

#[test]
fn every_node_refuses_settings_outside_ros_args() {
    for exe in NODES.map(system_tests::exe) {
        let logs = tempfile::tempdir().unwrap();
        let stderr = std::fs::File::create(logs.path().join("stderr")).unwrap();
        let mut child = Command::new(exe)
            .args(["-p", "robot:=laikago"])
            // Were it to start, it would be alone on this domain.
            .env(
                "ROS_DOMAIN_ID",
                ros_glue::private_domain_id(150).to_string(),
            )
            .stdout(Stdio::null())
            .stderr(stderr)
            .spawn()
            .unwrap();
        let start = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break status;
            }
            if start.elapsed() > Duration::from_secs(20) {
                let _ = child.kill();
                panic!("{exe} -p robot:=laikago is still running after 20 s");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let text = std::fs::read_to_string(logs.path().join("stderr")).unwrap();
        assert!(!status.success(), "{exe} exited 0:\n{text}");
        assert!(
            text.contains(r#"unexpected arguments ["-p", "robot:=laikago"]"#)
                && text.contains("--ros-args -p name:=value"),
            "{exe}:\n{text}"
        );
    }
}
