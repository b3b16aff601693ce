//! Running the node executables in tests.
#![allow(dead_code)]

pub mod pool;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// A node executable that is killed when the test ends; its output goes to a log file.
pub struct NodeProcess {
    child: Child,
    log: PathBuf,
}

impl NodeProcess {
    pub fn start(exe: &str, domain: u16, args: &[&str], logs: &Path) -> NodeProcess {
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
        logs: &Path,
    ) -> NodeProcess {
        let name = Path::new(exe)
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

    /// Waits (bounded) for the process to exit; kills it and panics with its log if it
    /// does not ([`wait_bounded`]).
    pub fn wait_exit(&mut self, limit: Duration) -> ExitStatus {
        wait_bounded(&mut self.child, limit, &self.log)
    }

    /// The exit status if the process has exited (without waiting).
    pub fn try_exit(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().unwrap()
    }

    /// The node's output so far.
    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Polls (bounded) until `cond` holds; panics naming `what`, with the node's log.
    pub fn wait_until(&self, what: &str, limit: Duration, mut cond: impl FnMut() -> bool) {
        let start = Instant::now();
        while !cond() {
            assert!(
                start.elapsed() < limit,
                "{what}: not after {limit:?}:\n{}",
                self.log_text()
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Waits (bounded) until the node's log contains `needle` `count` times.
    pub fn wait_for_log(&self, needle: &str, count: usize, limit: Duration) {
        self.wait_until(&format!("{needle:?} x{count} in the log"), limit, || {
            self.log_text().matches(needle).count() >= count
        });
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
    logs: &Path,
) -> (NodeProcess, NodeProcess, NodeProcess) {
    let sim = NodeProcess::start(system_tests::exe("sim_bridge"), domain, sim_args, logs);
    let controller = start_on_sim_time(system_tests::exe("cpg_rbf_controller"), domain, logs);
    let manager = start_on_sim_time(system_tests::exe("policy_manager"), domain, logs);
    (sim, controller, manager)
}

/// A node executable on the simulation's `/clock` ([`ON_SIM_TIME`]).
pub fn start_on_sim_time(exe: &str, domain: u16, logs: &Path) -> NodeProcess {
    NodeProcess::start(exe, domain, ON_SIM_TIME, logs)
}

/// The largest step (rad) any of `model`'s joints may make in one tick at `rate_hz`: its
/// fastest servo's speed limit over the rate.
pub fn max_step_rad(model: &robot_model::RobotModel, rate_hz: f64) -> f64 {
    let fastest = model
        .actuators
        .iter()
        .map(|a| a.speed_limit_rad_s)
        .fold(f64::MIN, f64::max);
    rate_limiter::max_step_rad(fastest, Duration::from_secs_f64(1.0 / rate_hz))
}

/// The test's own node `name` on `domain`.
pub fn test_node(name: &str, domain: u16) -> ros_glue::RosNode {
    ros_glue::RosNode::builder(name)
        .domain_id(domain)
        .build()
        .unwrap()
}

/// `launch_scripts/<name>` with `args`, run by bash as a user runs it, on this build's
/// executables (`CPG_RBF_BIN_DIR`) on `domain`: `POLICY` and `RUST_LOG` unset unless `env`
/// sets them; output to `log`, files the nodes keep (`ROS_HOME`) in `log`'s folder.
pub fn launch_script(
    name: &str,
    args: &[&str],
    env: &[(&str, &str)],
    domain: u16,
    log: &Path,
) -> Child {
    let bin_dir = Path::new(system_tests::exe("sim_bridge")).parent().unwrap();
    let out = std::fs::File::create(log).unwrap();
    // A shell started with SIGINT ignored (as `cargo test &` in a non-interactive shell
    // leaves it for its children) cannot trap it, so the scripts' Ctrl-C handling would not
    // run: GNU env (coreutils >= 8.31) starts bash with SIGINT at its default, as from a
    // terminal.
    Command::new("env")
        .args(["--default-signal=INT", "bash"])
        .arg(cpg_rbf::workspace_root().join("launch_scripts").join(name))
        .args(args)
        .env("CPG_RBF_BIN_DIR", bin_dir)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_HOME", log.parent().expect("a log file in a folder"))
        .env_remove("POLICY")
        .env_remove("RUST_LOG")
        .envs(env.iter().copied())
        .stdin(Stdio::null())
        .stdout(out.try_clone().unwrap())
        .stderr(out)
        .spawn()
        .expect("bash")
}

/// Waits (bounded) for `child` (a script) to exit; kills it and panics with its `log` if
/// it does not.
pub fn wait_bounded(child: &mut Child, limit: Duration, log: &Path) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!(
                "{} still running after {limit:?}:\n{}",
                log.display(),
                std::fs::read_to_string(log).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// What a restarted policy_manager latched, as [`watch_restarted_manager`] saw (and prints) it.
#[derive(Debug)]
pub struct RestartSeen {
    /// Its first latched active policy ...
    pub policy: String,
    /// ... this long after the restart, s.
    pub policy_after_s: f64,
    /// The first leg faults latched on `/leg_faults` after the restart.
    pub faults: Vec<String>,
    /// Controller states seen meanwhile; every one ran the expected policy, ticks rising.
    pub states: u32,
}

/// Watches a policy_manager restarted at `restarted` until `linger_s` after its first
/// latched policy and the first leg faults: every controller state meanwhile must run
/// `policy`, with rising ticks, and more than 60 of them; the first latched policy must be
/// `policy` and the first faults `broken`. Fails after 30 s, or when one of `nodes` exits;
/// the manager (`nodes[0]`) has its log in the failure.
pub async fn watch_restarted_manager<S, A, F, I, E>(
    restarted: Instant,
    (policy, broken): (&str, &[&str]),
    linger_s: f64,
    (states, active, faults): (&mut S, &mut A, &mut F),
    nodes: &mut [&mut NodeProcess],
) where
    S: futures::Stream<Item = Result<(cpg_rbf_msgs::msg::ControllerState, I), E>> + Unpin,
    A: futures::Stream<Item = Result<(cpg_rbf_msgs::msg::Policy, I), E>> + Unpin,
    F: futures::Stream<Item = Result<(cpg_rbf_msgs::msg::LegFaults, I), E>> + Unpin,
{
    use futures::StreamExt;
    let mut first_policy: Option<(String, f64)> = None;
    let mut first_faults: Option<Vec<String>> = None;
    let (mut states_seen, mut last_tick) = (0u32, 0u64);
    let deadline = Duration::from_secs(30);
    loop {
        if let (Some((_, at_s)), Some(_)) = (&first_policy, &first_faults)
            && restarted.elapsed().as_secs_f64() > at_s + linger_s
        {
            break;
        }
        assert!(
            restarted.elapsed() < deadline,
            "the restarted manager published no policy ({first_policy:?}) or faults ({first_faults:?}) within {deadline:?}:\n{}",
            nodes[0].log_text()
        );
        for n in nodes.iter_mut() {
            n.assert_running();
        }
        tokio::select! {
            Some(Ok((s, _))) = states.next() => {
                assert_eq!(
                    s.active_policy, policy,
                    "the controller ran another policy {:.2} s after the manager's restart:\n{}",
                    restarted.elapsed().as_secs_f64(),
                    nodes[0].log_text()
                );
                assert!(s.tick > last_tick, "the controller's ticks went back");
                last_tick = s.tick;
                states_seen += 1;
            }
            Some(Ok((p, _))) = active.next(), if first_policy.is_none() => {
                first_policy = Some((p.name, restarted.elapsed().as_secs_f64()));
            }
            Some(Ok((f, _))) = faults.next(), if first_faults.is_none() => {
                first_faults = Some(f.broken_legs);
            }
            () = tokio::time::sleep(Duration::from_millis(200)) => {}
        }
    }
    let (first, policy_after_s) = first_policy.expect("checked above");
    let seen = RestartSeen {
        policy: first,
        policy_after_s,
        faults: first_faults.expect("checked above"),
        states: states_seen,
    };
    eprintln!("restarted manager: {seen:?}");
    assert_eq!(seen.policy, policy);
    assert_eq!(seen.faults, broken);
    assert!(
        seen.states > 60,
        "the controller kept ticking ({} states)",
        seen.states
    );
}

/// Drops whatever `stream` has queued (samples received before now).
pub fn drain<S: futures::Stream + Unpin>(stream: &mut S) {
    while let Some(Some(_)) = futures::FutureExt::now_or_never(futures::StreamExt::next(stream)) {}
}

/// The suite's topics as a test's node subscribes to them: each with the type and QoS its
/// publisher uses (`topics::CONTROLLER_STATE.subscribe(&mut me)`).
pub mod topics {
    use std::marker::PhantomData;

    use cpg_rbf_msgs::RosMessage;
    use cpg_rbf_msgs::msg::{ControllerState, LegFaults, Policy};
    use cpg_rbf_msgs::nav_msgs::Odometry;
    use cpg_rbf_msgs::sensor_msgs::JointState;
    use cpg_rbf_msgs::trajectory_msgs::JointTrajectory;
    use ros_glue::ros2_client::{QosProfile, Subscription};
    use ros_glue::{RosNode, qos};

    /// A topic of messages `M`: its name and the QoS to read it with.
    pub struct Topic<M> {
        name: &'static str,
        qos: QosProfile,
        message: PhantomData<M>,
    }

    impl<M: RosMessage> Topic<M> {
        const fn new(name: &'static str, qos: QosProfile) -> Topic<M> {
            Topic {
                name,
                qos,
                message: PhantomData,
            }
        }

        /// `me`'s subscription to the topic.
        pub fn subscribe(&self, me: &mut RosNode) -> Subscription<M> {
            me.subscription::<M>(self.name, self.qos.clone())
                .unwrap_or_else(|e| panic!("subscribing to {}: {e}", self.name))
        }
    }

    /// The controller's state.
    pub const CONTROLLER_STATE: Topic<ControllerState> =
        Topic::new("/cpg_rbf_controller/state", qos::STATE);
    /// The policy policy_manager latches.
    pub const ACTIVE_POLICY: Topic<Policy> = Topic::new("active_policy", qos::LATCHED);
    /// The broken legs policy_manager latches.
    pub const LEG_FAULTS: Topic<LegFaults> = Topic::new("leg_faults", qos::LATCHED);
    /// The controller's joint targets.
    pub const JOINT_TRAJECTORY: Topic<JointTrajectory> =
        Topic::new("joint_trajectory", qos::COMMAND);
    /// The bridge's measured joints.
    pub const JOINT_STATES: Topic<JointState> = Topic::new("joint_states", qos::SENSOR);
    /// The bridge's odometry.
    pub const ODOM: Topic<Odometry> = Topic::new("odom", qos::SENSOR);
}

/// The suite's services as a test's node calls them
/// (`services::SET_LEG_FAULT.client(&mut me)`).
pub mod services {
    use std::marker::PhantomData;

    use cpg_rbf_msgs::RosService;
    use cpg_rbf_msgs::srv::{ListPolicies, SetLegBroken, SetLegFault, SwapPolicy};
    use ros_glue::RosNode;
    use ros_glue::ros2_client::Client;

    /// A service of type `S`: its name.
    pub struct Service<S> {
        name: &'static str,
        service: PhantomData<S>,
    }

    impl<S: RosService> Service<S> {
        const fn new(name: &'static str) -> Service<S> {
            Service {
                name,
                service: PhantomData,
            }
        }

        /// `me`'s client of the service.
        pub fn client(&self, me: &mut RosNode) -> Client<S::Request, S::Response> {
            me.client::<S>(self.name)
                .unwrap_or_else(|e| panic!("a client of {}: {e}", self.name))
        }
    }

    /// policy_manager's leg fault declarations.
    pub const SET_LEG_FAULT: Service<SetLegFault> = Service::new("/policy_manager/set_leg_fault");
    /// policy_manager's policy swaps.
    pub const SWAP_POLICY: Service<SwapPolicy> = Service::new("/policy_manager/swap_policy");
    /// policy_manager's library listing.
    pub const LIST_POLICIES: Service<ListPolicies> = Service::new("/policy_manager/list_policies");
    /// sim_bridge's leg breaking and repair in the simulation.
    pub const SET_LEG_BROKEN: Service<SetLegBroken> = Service::new("/sim_bridge/set_leg_broken");
}
