//! Running the node executables in tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

/// A node executable that is killed when the test ends; its output goes to a log file.
pub struct NodeProcess {
    child: Child,
    log: PathBuf,
}

impl NodeProcess {
    pub fn start(exe: &str, domain: u16, args: &[&str], logs: &std::path::Path) -> NodeProcess {
        Self::start_in(None, exe, domain, args, &[], logs)
    }

    /// [`Self::start`] in network namespace `netns` (`ip netns exec`, which execs the
    /// node: the child's pid is the node's) with extra environment variables.
    pub fn start_in(
        netns: Option<&str>,
        exe: &str,
        domain: u16,
        args: &[&str],
        env: &[(&str, &str)],
        logs: &std::path::Path,
    ) -> NodeProcess {
        let name = std::path::Path::new(exe)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .to_string();
        // A restarted node logs to a second file (the first one is kept).
        let mut log = logs.join(format!("{name}.log"));
        let mut k = 1;
        while log.exists() {
            k += 1;
            log = logs.join(format!("{name}.{k}.log"));
        }
        let out = std::fs::File::create(&log).unwrap();
        let mut cmd = match netns {
            Some(ns) => {
                let mut c = Command::new("ip");
                c.args(["netns", "exec", ns, exe]);
                c
            }
            None => Command::new(exe),
        };
        let child = cmd
            .args(args)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("RUST_LOG", "info")
            // Files a node keeps (policy_manager's saved state) stay in the test's folder.
            .env("ROS_HOME", logs)
            .envs(env.iter().copied())
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .stdin(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {exe}: {e}"));
        NodeProcess { child, log }
    }

    /// The process id (the node's).
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Panics with the node's log if it has exited.
    pub fn assert_running(&mut self) {
        if let Some(status) = self.child.try_wait().unwrap() {
            let log = std::fs::read_to_string(&self.log).unwrap_or_default();
            panic!("{} exited ({status}):\n{log}", self.log.display());
        }
    }
}

impl NodeProcess {
    /// Sends `signal` (`"INT"`, `"TERM"`, `"KILL"`) to the process.
    pub fn signal(&self, signal: &str) {
        let ok = Command::new("kill")
            .args([&format!("-{signal}"), &self.child.id().to_string()])
            .status()
            .unwrap()
            .success();
        assert!(ok, "kill -{signal} {}", self.child.id());
    }

    /// Waits (bounded) for the process to exit; panics with its log if it does not.
    pub fn wait_exit(&mut self, limit: std::time::Duration) -> std::process::ExitStatus {
        let start = std::time::Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            if start.elapsed() > limit {
                panic!(
                    "{} still running after {limit:?}:\n{}",
                    self.log.display(),
                    self.log_text()
                );
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }

    /// The exit status if the process has exited (without waiting).
    pub fn try_exit(&mut self) -> Option<std::process::ExitStatus> {
        self.child.try_wait().unwrap()
    }

    /// The node's output so far.
    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for NodeProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The arguments of a node that runs on the simulation's `/clock`.
pub const ON_SIM_TIME: &[&str] = &["--ros-args", "-p", "use_sim_time:=true"];

/// The simulated suite as `launch_scripts/sim.sh` starts it: sim_bridge with `sim_args`,
/// then cpg_rbf_controller and policy_manager on its clock. (sim, controller, manager).
pub fn start_sim_suite(
    domain: u16,
    sim_args: &[&str],
    logs: &std::path::Path,
) -> (NodeProcess, NodeProcess, NodeProcess) {
    let sim = NodeProcess::start(system_tests::exe("sim_bridge"), domain, sim_args, logs);
    let controller = start_on_sim_time(system_tests::exe("cpg_rbf_controller"), domain, logs);
    let manager = start_on_sim_time(system_tests::exe("policy_manager"), domain, logs);
    (sim, controller, manager)
}

/// A node executable on the simulation's `/clock` ([`ON_SIM_TIME`]).
pub fn start_on_sim_time(exe: &str, domain: u16, logs: &std::path::Path) -> NodeProcess {
    NodeProcess::start(exe, domain, ON_SIM_TIME, logs)
}

/// The test's own node `name` on `domain`.
pub fn test_node(name: &str, domain: u16) -> ros_glue::RosNode {
    ros_glue::RosNode::builder(name)
        .domain_id(domain)
        .build()
        .unwrap()
}

/// Drops whatever `stream` has queued (samples received before now).
pub fn drain<S: futures::Stream + Unpin>(stream: &mut S) {
    while let Some(Some(_)) = futures::FutureExt::now_or_never(futures::StreamExt::next(stream)) {}
}
