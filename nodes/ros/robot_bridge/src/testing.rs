//! Helpers of the bridge crates' real-peer tests (feature `testing`): those of
//! `ros_glue::testing` plus the commands a controller sends, the peer every bridge test
//! talks through, and diagnostics lookups. The same checks run against the mock, the
//! simulated and the hardware backend.

use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    diagnostic_msgs::DiagnosticArray,
    msg::LegFaults,
    sensor_msgs::JointState,
    std_msgs::Header,
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use ros_glue::{RosNode, qos, ros2_client};

pub use ros_glue::testing::{
    Peer, WAIT, call, call_once, eventually, first_where, first_where_within, next_sample,
    on_domain, repo_root, ros_args, sensor_peer, venv_python,
};

/// A one-point trajectory (what a controller publishes each tick): `positions` (rad) for
/// `names`, stamped `stamp`.
pub fn traj<S: AsRef<str>>(names: &[S], positions: &[f64], stamp: Time) -> JointTrajectory {
    JointTrajectory {
        header: Header {
            stamp,
            frame_id: String::new(),
        },
        joint_names: names.iter().map(|s| s.as_ref().to_string()).collect(),
        points: vec![JointTrajectoryPoint {
            positions: positions.to_vec(),
            ..Default::default()
        }],
    }
}

/// A controller's view of a bridge: a node on the bridge's domain publishing
/// `joint_trajectory` and reading `joint_states`, `diagnostics` and `leg_faults` with the
/// bridge's QoS.
pub struct BridgePeer {
    pub node: RosNode,
    pub commands: ros2_client::Publisher<JointTrajectory>,
    pub states: ros2_client::Subscription<JointState>,
    pub diags: ros2_client::Subscription<DiagnosticArray>,
    pub faults: ros2_client::Subscription<LegFaults>,
}

impl std::fmt::Debug for BridgePeer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BridgePeer").finish_non_exhaustive()
    }
}

impl BridgePeer {
    /// The peer node `name` on `domain`, once the bridge has subscribed to its commands.
    pub async fn new(name: &str, domain: u16) -> BridgePeer {
        let mut node = node(name, domain, &[]);
        let commands = node
            .publisher::<JointTrajectory>("joint_trajectory", qos::COMMAND)
            .expect("publisher");
        let states = node
            .subscription::<JointState>("joint_states", qos::SENSOR)
            .expect("joint_states");
        let diags = node
            .subscription::<DiagnosticArray>("diagnostics", qos::STATE)
            .expect("diagnostics");
        let faults = node
            .subscription::<LegFaults>("leg_faults", qos::LATCHED)
            .expect("leg_faults");
        node.wait_for_subscriber(&commands, WAIT)
            .await
            .expect("bridge subscribed");
        BridgePeer {
            node,
            commands,
            states,
            diags,
            faults,
        }
    }

    /// A client of the service `name`, once the bridge serves it.
    pub async fn client<S: cpg_rbf_msgs::RosService>(
        &mut self,
        name: &str,
    ) -> ros2_client::Client<S::Request, S::Response> {
        let client = self.node.client::<S>(name).expect("client");
        self.node
            .wait_for_service(&client, WAIT)
            .await
            .unwrap_or_else(|e| panic!("service {name}: {e:?}"));
        client
    }
}

/// A node on `domain`, loopback only, with `extra` ROS arguments (e.g. `-p x:=1`), not
/// logging to /rosout.
pub fn node(name: &str, domain: u16, extra: &[&str]) -> RosNode {
    on_domain(RosNode::builder(name), domain, extra)
        .rosout(false)
        .build()
        .expect("node builds")
}

/// The value of `key` in a diagnostic status.
pub fn diag_value<'a>(
    status: &'a cpg_rbf_msgs::diagnostic_msgs::DiagnosticStatus,
    key: &str,
) -> Option<&'a str> {
    status
        .values
        .iter()
        .find(|kv| kv.key == key)
        .map(|kv| kv.value.as_str())
}

/// The status named `name` in a diagnostics array.
pub fn diag_status<'a>(
    array: &'a cpg_rbf_msgs::diagnostic_msgs::DiagnosticArray,
    name: &str,
) -> Option<&'a cpg_rbf_msgs::diagnostic_msgs::DiagnosticStatus> {
    array.status.iter().find(|s| s.name == name)
}

/// Waits until `bridge` has dropped at least `total` commands, then checks that it dropped
/// exactly one for each of `reasons`; the snapshot.
pub async fn dropped_once_each(
    bridge: &crate::RunningBridge,
    total: u64,
    reasons: &[crate::DropReason],
) -> crate::MonitorSnapshot {
    let snap = eventually("the drops", WAIT, || {
        let s = bridge.monitor().snapshot();
        (s.counters.dropped_total() >= total).then_some(s)
    })
    .await;
    for &r in reasons {
        assert_eq!(snap.counters.dropped(r), 1, "{r}: {snap:?}");
    }
    snap
}

/// The first `<node>: commands` status on `diags` whose `dropped_total` is `total`: the
/// drop counters on the wire.
pub async fn commands_status_with_drops(
    diags: &ros2_client::Subscription<DiagnosticArray>,
    node: &str,
    total: u64,
) -> cpg_rbf_msgs::diagnostic_msgs::DiagnosticStatus {
    let name = format!("{node}: commands");
    let total = total.to_string();
    let array = first_where(diags, "diagnostics with the drops", |a| {
        diag_status(a, &name).is_some_and(|s| diag_value(s, "dropped_total") == Some(&total))
    })
    .await;
    diag_status(&array, &name).expect("commands status").clone()
}

/// A client of a bridge's `~/set_leg_broken`.
pub type SetLegBrokenClient = ros2_client::Client<
    cpg_rbf_msgs::srv::SetLegBrokenRequest,
    cpg_rbf_msgs::srv::SetLegBrokenResponse,
>;

/// `~/set_leg_broken` for `leg`, one call (no retry), its reply within [`WAIT`]. The
/// future borrows only `client`.
pub fn set_leg_broken_once<'a>(
    client: &'a SetLegBrokenClient,
    leg: &str,
    broken: bool,
) -> impl std::future::Future<Output = cpg_rbf_msgs::srv::SetLegBrokenResponse> + use<'a> {
    let request = cpg_rbf_msgs::srv::SetLegBrokenRequest {
        leg: leg.into(),
        broken,
    };
    call_once::<cpg_rbf_msgs::srv::SetLegBroken>(client, request)
}

/// `~/set_leg_broken` for `leg` with [`call`]'s retries (the call is idempotent).
pub async fn set_leg_broken(
    node: &RosNode,
    client: &SetLegBrokenClient,
    leg: &str,
    broken: bool,
) -> cpg_rbf_msgs::srv::SetLegBrokenResponse {
    call::<cpg_rbf_msgs::srv::SetLegBroken>(
        node,
        client,
        cpg_rbf_msgs::srv::SetLegBrokenRequest {
            leg: leg.into(),
            broken,
        },
    )
    .await
}
