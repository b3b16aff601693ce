//! Helpers of the node tests: those of `ros_glue::testing` (nodes in-process as tokio tasks
//! on private domain ids, loopback only; the Cyclone DDS peer; bounded waits), the nodes
//! under test, and a probe node that talks to a controller.

#![allow(dead_code)]

use std::time::{Duration, Instant};

use cpg_rbf_msgs::{
    RosMessage, builtin_interfaces::Time, msg::ControllerState, rosgraph_msgs::Clock,
    trajectory_msgs::JointTrajectory,
};
use ros_glue::{RosNode, qos, ros2_client::Publisher};
use tokio::sync::mpsc;

#[allow(unused_imports)] // not every test binary uses every helper
pub use policy_manager::testing::start as start_manager;
#[allow(unused_imports)] // not every test binary uses every helper
pub use ros_glue::testing::{
    Peer, Running, WAIT, call, clock_peer, gentle, next_matching, node, on_domain, repo_root,
    ros_args, save, set_leg_fault, wild,
};

pub fn start_controller(domain: u16, extra: &[&str]) -> Running {
    let builder = on_domain(cpg_rbf_controller::builder(), domain, extra);
    Running::spawn("cpg_rbf_controller", |shutdown| {
        cpg_rbf_controller::run_until(builder, shutdown.wait())
    })
}

/// The controller on the simulation's `/clock` (use_sim_time), running the policy `file`
/// from the start.
pub fn start_on_sim_time_with(domain: u16, file: &std::path::Path) -> Running {
    start_controller(
        domain,
        &[
            "-p",
            "use_sim_time:=true",
            "-p",
            &format!("policy_file:={}", file.display()),
        ],
    )
}

/// Joint names in robot order.
pub fn names(robot: &robot_model::RobotModel) -> Vec<String> {
    robot
        .spec
        .joint_names()
        .iter()
        .map(|s| s.to_string())
        .collect()
}

pub fn morf() -> robot_model::RobotModel {
    robot_model::RobotModel::load_by_name("morf").expect("robots/morf")
}

pub fn morf_d() -> robot_model::RobotModel {
    robot_model::RobotModel::load_by_name("morf_d").expect("robots/morf_d")
}

/// The controller's tick period in ns, as it computes it.
pub fn period_ns(rate_hz: f64) -> i64 {
    Duration::from_secs_f64(1.0 / rate_hz).as_nanos() as i64
}

/// The probe's view of a controller: its commands and state as channels.
pub struct Probe {
    pub node: RosNode,
    pub traj: mpsc::Receiver<JointTrajectory>,
    pub state: mpsc::Receiver<ControllerState>,
}

impl Probe {
    pub fn new(domain: u16) -> Probe {
        let mut node = node("probe", domain, &[]);
        let traj = node
            .subscribe_channel::<JointTrajectory>("joint_trajectory", qos::COMMAND, 1000)
            .expect("sub");
        let state = node
            .subscribe_channel::<ControllerState>("/cpg_rbf_controller/state", qos::STATE, 1000)
            .expect("sub");
        Probe { node, traj, state }
    }

    pub fn publisher<M: RosMessage>(
        &mut self,
        topic: &str,
        q: ros_glue::ros2_client::QosProfile,
    ) -> Publisher<M> {
        self.node.publisher::<M>(topic, q).expect("publisher")
    }
}

/// Drives a `use_sim_time` controller tick by tick from a Rust `/clock` publisher.
pub struct SimDriver {
    clock: Publisher<Clock>,
    pub t_ns: i64,
    pub period_ns: i64,
    started: bool,
}

/// One tick as seen by the probe.
#[derive(Debug, Clone)]
pub struct Tick {
    pub traj: JointTrajectory,
    pub state: ControllerState,
}

impl SimDriver {
    pub fn new(probe: &mut Probe, start_s: i64, rate_hz: f64) -> SimDriver {
        SimDriver {
            clock: probe.publisher::<Clock>("/clock", qos::CLOCK),
            t_ns: start_s * 1_000_000_000,
            period_ns: period_ns(rate_hz),
            started: false,
        }
    }

    /// Sets the clock to the next tick time and returns that tick's command and state.
    /// Until the first tick is seen (discovery), unanswered times are skipped.
    pub async fn step(&mut self, probe: &mut Probe, running: &mut Running) -> Tick {
        let deadline = Instant::now() + WAIT;
        loop {
            let t = Time::from_nanos(self.t_ns);
            let tried = Instant::now();
            let mut traj: Option<JointTrajectory> = None;
            let mut state: Option<ControllerState> = None;
            while tried.elapsed() < Duration::from_millis(if self.started { 10_000 } else { 150 }) {
                self.clock
                    .publish(Clock { clock: t })
                    .expect("publish /clock");
                let wait = tokio::time::sleep(Duration::from_millis(10));
                tokio::pin!(wait);
                loop {
                    tokio::select! {
                        Some(m) = probe.traj.recv() => {
                            assert!(m.header.stamp <= t, "tick stamped {:?} after the clock {t:?}", m.header.stamp);
                            if m.header.stamp == t { traj = Some(m); }
                        }
                        Some(s) = probe.state.recv() => {
                            if s.header.stamp == t { state = Some(s); }
                        }
                        _ = &mut wait => break,
                    }
                    if traj.is_some() && state.is_some() {
                        break;
                    }
                }
                if let (Some(traj), Some(state)) = (traj.take(), state.take()) {
                    self.started = true;
                    self.t_ns += self.period_ns;
                    return Tick { traj, state };
                }
            }
            running.assert_running().await;
            assert!(
                Instant::now() < deadline,
                "no tick at sim time {t:?} within {WAIT:?}"
            );
            if self.started {
                panic!("the tick at {t:?} was lost (state or command) after the first tick");
            }
            self.t_ns += self.period_ns;
        }
    }
}
