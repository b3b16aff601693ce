//! A complete small node on the glue: a parameter, a publisher, a subscription and a
//! service. Runs bare (`cargo run -p ros_glue --example demo_node`) or with ROS arguments:
//!
//! ```text
//! cargo run -p ros_glue --example demo_node -- --ros-args -r __ns:=/robot \
//!     -p rate_hz:=10.0 -p use_sim_time:=false --params-file my.yaml
//! ```
//!
//! Talk to it with the ROS 2 CLI (same ROS_DOMAIN_ID, Cyclone on loopback):
//! - `ros2 topic echo /joint_states` (best effort): a sine wave on two joints;
//! - `ros2 topic pub /joint_trajectory trajectory_msgs/msg/JointTrajectory "{...}"`:
//!   logged;
//! - `ros2 service call /demo_node/swap_policy cpg_rbf_msgs/srv/SwapPolicy "{name: x}"`;
//! - `ros2 param set /demo_node rate_hz 20.0`: the publishing rate follows.

use std::time::Duration;

use anyhow::Context as _;
use cpg_rbf_msgs::{
    sensor_msgs::JointState,
    srv::{SwapPolicy, SwapPolicyResponse},
    std_msgs::Header,
    trajectory_msgs::JointTrajectory,
};
use futures::StreamExt;
use ros_glue::{ParamValue, RosNode, qos};

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let mut node = RosNode::builder("demo_node")
        .build()
        .context("starting the node")?;
    let mut rate_hz: f64 = node
        .params()
        .declare("rate_hz", 2.0, "joint_states publishing rate in Hz")
        .range(0.1, 1000.0)
        .get()?;
    let run_for_s: f64 = node
        .params()
        .declare(
            "run_for_s",
            0.0,
            "stop after this many seconds (0 = run until Ctrl-C)",
        )
        .range(0.0, 1.0e6)
        .get()?;
    node.params().check_all_used()?;
    let mut param_changes = node.params().subscribe();

    // ros2 topic echo /joint_states
    let states = node.publisher::<JointState>("joint_states", qos::SENSOR)?;
    // ros2 topic pub /joint_trajectory trajectory_msgs/msg/JointTrajectory "{...}"
    let commands = node.subscription::<JointTrajectory>("joint_trajectory", qos::COMMAND)?;
    // ros2 service call /demo_node/swap_policy cpg_rbf_msgs/srv/SwapPolicy "{name: x}"
    let swap = node.server::<SwapPolicy>("~/swap_policy")?;
    let mut active = String::from("morf_indirect");

    let commands = commands.async_stream();
    let requests = swap.receive_request_stream();
    futures::pin_mut!(commands, requests);
    let mut ticker = node.clock().ticker(Duration::from_secs_f64(1.0 / rate_hz));
    let started = ros_glue::clock::steady_now();
    let mut t = 0.0_f64;
    log::info!(
        "{} up: publishing {} at {rate_hz} Hz",
        node.fully_qualified_name(),
        node.resolve("joint_states")?
    );
    loop {
        tokio::select! {
            tick = ticker.tick() => {
                let stamp = tick?;
                t += 1.0 / rate_hz;
                let msg = JointState {
                    header: Header { stamp, frame_id: "base_link".into() },
                    name: vec!["TC1".into(), "CF1".into()],
                    position: vec![t.sin() * 0.3, (t * 2.0).cos() * 0.2],
                    velocity: vec![],
                    effort: vec![],
                };
                if let Err(e) = states.publish(msg) {
                    log::warn!("joint_states: {e:?}");
                }
                if run_for_s > 0.0 && started.elapsed().as_secs_f64() >= run_for_s {
                    log::info!("ran {run_for_s} s, stopping");
                    return Ok(());
                }
            }
            Some(cmd) = commands.next() => match cmd {
                Ok((traj, _)) => log::info!(
                    "joint_trajectory: {} joints, {} points", traj.joint_names.len(), traj.points.len()
                ),
                Err(e) => log::warn!("joint_trajectory: {e:?}"),
            },
            Some(req) = requests.next() => match req {
                Ok((id, req)) => {
                    let ok = !req.name.is_empty();
                    if ok {
                        active = req.name.clone();
                    }
                    let reply = SwapPolicyResponse {
                        success: ok,
                        message: if ok { format!("active: {active}") } else { "empty name".into() },
                        active_policy: active.clone(),
                    };
                    ros_glue::send_reply(&swap, id, reply, "swap_policy").await;
                }
                Err(e) => log::warn!("swap_policy request: {e:?}"),
            },
            Ok(change) = param_changes.recv() => {
                if let (ParamValue::Double(hz), "rate_hz") = (&change.value, change.name.as_str()) {
                    rate_hz = *hz;
                    ticker = node.clock().ticker(Duration::from_secs_f64(1.0 / rate_hz));
                    log::info!("rate_hz is now {rate_hz}");
                }
            }
            _ = tokio::signal::ctrl_c() => {
                log::info!("Ctrl-C, stopping");
                return Ok(());
            }
        }
    }
}
