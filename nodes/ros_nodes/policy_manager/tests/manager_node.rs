//! The policy_manager node over real DDS (loopback, private domain ids), in-process:
//! services with good and bad arguments (every bad call answers success false and changes
//! nothing), the leg_faults topic, automatic fault detection from joint tracking and from
//! servo diagnostics, and policies that appear in the folder while it runs.

mod common;

use std::path::Path;

use common::*;
use cpg_rbf::{Encoding, Policy};
use cpg_rbf_msgs::{
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue},
    msg::{LegFaults, Policy as PolicyMsg},
    sensor_msgs::JointState,
    srv::{
        ListPolicies, ListPoliciesRequest, SetLegFault, SetLegFaultRequest, SwapPolicy,
        SwapPolicyRequest,
    },
    std_msgs::Header,
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use ros_glue::{RosNode, convert::policy_to_msg, private_domain_id, qos, ros2_client::Client};
use tokio::sync::mpsc;

const DOMAIN_BASE: u16 = 20;

/// morf_indirect, morf_d_semi_indirect, laikago_indirect, and a bad file.
fn library(dir: &Path) {
    save_library(dir, &LIBRARY);
    std::fs::write(dir.join("broken_file.yaml"), "version: 1\nrobot: morf\n").unwrap();
}

struct Client_ {
    node: RosNode,
    active: mpsc::Receiver<PolicyMsg>,
    faults: mpsc::Receiver<LegFaults>,
    swap: Client<SwapPolicyRequest, cpg_rbf_msgs::srv::SwapPolicyResponse>,
    list: Client<ListPoliciesRequest, cpg_rbf_msgs::srv::ListPoliciesResponse>,
    fault: Client<SetLegFaultRequest, cpg_rbf_msgs::srv::SetLegFaultResponse>,
}

impl Client_ {
    fn new(domain: u16) -> Client_ {
        let mut node = node("client", domain, &[]);
        let active = node
            .subscribe_channel::<PolicyMsg>("active_policy", qos::LATCHED, 100)
            .unwrap();
        let faults = node
            .subscribe_channel::<LegFaults>("leg_faults", qos::LATCHED, 100)
            .unwrap();
        let swap = node
            .client::<SwapPolicy>("/policy_manager/swap_policy")
            .unwrap();
        let list = node
            .client::<ListPolicies>("/policy_manager/list_policies")
            .unwrap();
        let fault = node
            .client::<SetLegFault>("/policy_manager/set_leg_fault")
            .unwrap();
        Client_ {
            node,
            active,
            faults,
            swap,
            list,
            fault,
        }
    }

    async fn swap(&self, name: &str) -> cpg_rbf_msgs::srv::SwapPolicyResponse {
        call::<SwapPolicy>(
            &self.node,
            &self.swap,
            SwapPolicyRequest { name: name.into() },
        )
        .await
    }

    async fn set(&self, legs: &[&str], broken: bool) -> cpg_rbf_msgs::srv::SetLegFaultResponse {
        set_leg_fault(&self.node, &self.fault, legs, broken).await
    }

    async fn list(&self) -> cpg_rbf_msgs::srv::ListPoliciesResponse {
        call::<ListPolicies>(&self.node, &self.list, ListPoliciesRequest::default()).await
    }

    async fn next_active(&mut self) -> PolicyMsg {
        next_matching(&mut self.active, "active_policy", |_| true).await
    }

    async fn next_faults(&mut self) -> LegFaults {
        next_matching(&mut self.faults, "leg_faults", |_| true).await
    }
}

fn dir_arg(dir: &Path) -> String {
    format!("policy_dir:={}", dir.display())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn services_answer_right_and_every_bad_call_changes_nothing() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    library(dir.path());
    let mut c = Client_::new(domain);
    let mut mgr = start_manager(domain, &["-p", &dir_arg(dir.path())]);

    let first = c.next_active().await;
    let on_disk = Policy::load(dir.path().join("morf_indirect.yaml")).unwrap();
    assert_eq!(
        first,
        policy_to_msg("morf_indirect", &on_disk),
        "the healthy policy, latched"
    );
    let faults = c.next_faults().await;
    assert!(faults.broken_legs.is_empty(), "{faults:?}");
    mgr.assert_running().await;

    let l = c.list().await;
    assert_eq!(
        l.names,
        ["laikago_indirect", "morf_d_semi_indirect", "morf_indirect"],
        "the bad file is skipped"
    );
    assert_eq!(l.robots, ["laikago", "morf_d", "morf"]);
    assert_eq!(l.encodings, ["indirect", "semi_indirect", "indirect"]);
    assert_eq!(l.active_policy, "morf_indirect");

    for (name, why) in [
        ("", "empty"),
        ("nope", "no policy `nope`"),
        ("laikago_indirect", "robot laikago"),
        ("broken_file", "failed to load"),
    ] {
        let r = c.swap(name).await;
        assert!(!r.success, "swap {name:?}: {r:?}");
        assert!(r.message.contains(why), "swap {name:?}: {}", r.message);
        assert_eq!(r.active_policy, "morf_indirect");
    }
    for legs in [&[][..], &[""], &["X9"], &["R2", "bogus"], &["r2"]] {
        for broken in [true, false] {
            let r = c.set(legs, broken).await;
            assert!(!r.success, "set_leg_fault {legs:?} {broken}: {r:?}");
            assert_eq!(r.active_policy, "morf_indirect");
        }
    }
    // Nothing was published by the bad calls: the next samples are the good calls' ones.
    let r = c.swap("morf_d_semi_indirect").await;
    assert!(
        r.success && r.active_policy == "morf_d_semi_indirect",
        "{r:?}"
    );
    assert_eq!(c.next_active().await.name, "morf_d_semi_indirect");
    let r = c.set(&["R2"], true).await;
    assert!(
        r.success && r.active_policy == "morf_d_semi_indirect",
        "{r:?}"
    );
    let f = c.next_faults().await;
    assert_eq!(
        (f.broken_legs.as_slice(), f.source.as_str()),
        (&["R2".to_string()][..], "service")
    );
    let r = c.set(&["R2"], false).await;
    assert!(r.success && r.active_policy == "morf_indirect", "{r:?}");
    assert_eq!(c.next_active().await.name, "morf_indirect");
    assert!(c.next_faults().await.broken_legs.is_empty());
    // An unmapped set of broken legs keeps the policy and says so.
    let r = c.set(&["L1"], true).await;
    assert!(r.success && r.message.contains("no policy mapped"), "{r:?}");
    assert_eq!(r.active_policy, "morf_indirect");
    assert_eq!(c.list().await.active_policy, "morf_indirect");
    mgr.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_leg_faults_sample_from_another_node_swaps_to_the_mapped_policy() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    library(dir.path());
    let mut c = Client_::new(domain);
    // As `ros2 topic pub /leg_faults ...` does: reliable, volatile.
    let faults_pub = c
        .node
        .publisher::<LegFaults>("leg_faults", qos::COMMAND)
        .unwrap();
    let mut mgr = start_manager(domain, &["-p", &dir_arg(dir.path())]);
    assert_eq!(c.next_active().await.name, "morf_indirect");
    let sample = |legs: &[&str]| LegFaults {
        header: Header::default(),
        broken_legs: legs.iter().map(|s| s.to_string()).collect(),
        source: "topic".into(),
    };
    c.node.wait_for_subscriber(&faults_pub, WAIT).await.unwrap();
    // Unknown legs: ignored (no swap); the following valid sample is what swaps.
    faults_pub.publish(sample(&["Z1"])).unwrap();
    faults_pub.publish(sample(&["R2"])).unwrap();
    let a = next_matching(&mut c.active, "a swap", |_| true).await;
    assert_eq!(a.name, "morf_d_semi_indirect");
    next_matching(&mut c.faults, "leg_faults R2", |f| {
        f.broken_legs == ["R2"] && f.source == "topic"
    })
    .await;
    faults_pub.publish(sample(&[])).unwrap();
    assert_eq!(c.next_active().await.name, "morf_indirect");

    // Regression: a robot bridge's `leg_faults` sample (source servo_error, the bridge's
    // complete set) recovered legs that were declared broken on the service.
    let r = c.set(&["L1"], true).await;
    assert!(r.success, "{r:?}");
    next_matching(&mut c.faults, "L1 from the service", |f| {
        f.broken_legs == ["L1"]
    })
    .await;
    let bridge = |legs: &[&str]| LegFaults {
        source: "servo_error".into(),
        ..sample(legs)
    };
    faults_pub.publish(bridge(&[])).unwrap();
    faults_pub.publish(bridge(&["R2"])).unwrap();
    let f = next_matching(&mut c.faults, "R2 from the bridge", |f| {
        f.broken_legs.contains(&"R2".to_string())
    })
    .await;
    assert_eq!(
        f.broken_legs,
        ["L1", "R2"],
        "the bridge's empty set left L1 broken"
    );
    assert_eq!(f.source, "servo_error");
    mgr.assert_running().await;
    mgr.stop().await;
}

/// Publishes commands (the initial pose) and joint states (R2's CF stuck 1.2 rad away) at
/// 60 Hz until dropped.
fn stuck_leg_bridge(domain: u16) -> tokio::task::JoinHandle<()> {
    let mut n = node("bridge", domain, &[]);
    let cmd = n
        .publisher::<JointTrajectory>("joint_trajectory", qos::COMMAND)
        .unwrap();
    let js = n
        .publisher::<JointState>("joint_states", qos::SENSOR)
        .unwrap();
    let spec = morf().spec;
    let names: Vec<String> = spec.joint_names().iter().map(|s| s.to_string()).collect();
    let pose = spec.initial_pose_rad();
    tokio::spawn(async move {
        let _keep = n;
        let mut stuck = pose.clone();
        stuck[13] += 1.2;
        let mut every = tokio::time::interval(std::time::Duration::from_millis(16));
        // R2's CF follows for the first second, then sticks 1.2 rad off (tracking only
        // watches joints that have followed once).
        for tick in 0u32.. {
            every.tick().await;
            let measured = if tick < 60 { &pose } else { &stuck };
            let _ = cmd.publish(JointTrajectory {
                header: Header::default(),
                joint_names: names.clone(),
                points: vec![JointTrajectoryPoint {
                    positions: pose.clone(),
                    ..Default::default()
                }],
            });
            let _ = js.publish(JointState {
                header: Header::default(),
                name: names.clone(),
                position: measured.clone(),
                velocity: vec![],
                effort: vec![],
            });
        }
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_joint_that_does_not_follow_its_command_breaks_its_leg_and_swaps() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    library(dir.path());
    let mut c = Client_::new(domain);
    let mut mgr = start_manager(
        domain,
        // The fake bridge publishes no diagnostics: track without its report.
        &[
            "-p",
            &dir_arg(dir.path()),
            "-p",
            "tracking.time_s:=0.3",
            "-p",
            "tracking.needs_bridge_report:=false",
        ],
    );
    assert_eq!(c.next_active().await.name, "morf_indirect");
    let bridge = stuck_leg_bridge(domain);
    let f = next_matching(&mut c.faults, "a tracking fault", |f| {
        !f.broken_legs.is_empty()
    })
    .await;
    assert_eq!(f.broken_legs, ["R2"]);
    assert_eq!(f.source, "joint_tracking");
    assert_eq!(c.next_active().await.name, "morf_d_semi_indirect");
    bridge.abort();
    // Recovery is explicit.
    let r = c.set(&["R2"], false).await;
    assert!(r.success && r.active_policy == "morf_indirect", "{r:?}");
    mgr.assert_running().await;
    mgr.stop().await;
}

/// Re-publishes `msg` like a bridge's periodic diagnostics until `leg_faults` says `want`.
async fn publish_until(
    diag: &ros_glue::ros2_client::Publisher<DiagnosticArray>,
    faults: &mut mpsc::Receiver<LegFaults>,
    msg: DiagnosticArray,
    want: &[&str],
) -> LegFaults {
    let deadline = std::time::Instant::now() + WAIT;
    loop {
        diag.publish(msg.clone()).unwrap();
        if let Ok(Some(f)) =
            tokio::time::timeout(std::time::Duration::from_millis(100), faults.recv()).await
            && f.broken_legs == want
        {
            return f;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "no leg_faults {want:?}"
        );
    }
}

fn servo_status(level: u8, key: &str, value: &str) -> DiagnosticArray {
    DiagnosticArray {
        header: Header::default(),
        status: vec![DiagnosticStatus {
            level,
            name: "hardware_bridge: servo 52".into(),
            message: if level == DiagnosticStatus::OK {
                "ok".into()
            } else {
                "overload error".into()
            },
            hardware_id: "dxl:52".into(),
            values: vec![KeyValue {
                key: key.into(),
                value: value.into(),
            }],
        }],
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_servo_error_on_diagnostics_breaks_its_leg_and_ok_recovers_it() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    library(dir.path());
    let mut c = Client_::new(domain);
    let diag = c
        .node
        .publisher::<DiagnosticArray>("diagnostics", qos::STATE)
        .unwrap();
    let mut mgr = start_manager(domain, &["-p", &dir_arg(dir.path())]);
    assert_eq!(c.next_active().await.name, "morf_indirect");
    c.node.wait_for_subscriber(&diag, WAIT).await.unwrap();
    let f = publish_until(
        &diag,
        &mut c.faults,
        servo_status(DiagnosticStatus::ERROR, "leg", "R2"),
        &["R2"],
    )
    .await;
    assert_eq!(f.source, "servo_error");
    assert_eq!(c.next_active().await.name, "morf_d_semi_indirect");
    let f = publish_until(
        &diag,
        &mut c.faults,
        servo_status(DiagnosticStatus::OK, "leg", "R2"),
        &[],
    )
    .await;
    assert_eq!(f.source, "servo_error");
    assert_eq!(c.next_active().await.name, "morf_indirect");
    let f = publish_until(
        &diag,
        &mut c.faults,
        servo_status(DiagnosticStatus::ERROR, "joint", "r2_ft"),
        &["R2"],
    )
    .await;
    assert_eq!(f.source, "servo_error");
    mgr.assert_running().await;
    mgr.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn policies_written_while_it_runs_are_picked_up() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    let mut c = Client_::new(domain);
    let mut mgr = start_manager(domain, &["-p", &dir_arg(dir.path()), "-p", "rescan_s:=0.1"]);
    let l = c.list().await;
    assert!(l.names.is_empty() && l.active_policy.is_empty(), "{l:?}");
    let r = c.swap("morf_indirect").await;
    assert!(!r.success, "{r:?}");
    // Training writes the healthy policy: it becomes active (it was the initial one).
    std::fs::write(dir.path().join("morf_semi_indirect.yaml"), "version: 1\n").unwrap();
    let p = gentle(&morf().spec, Encoding::Indirect, 5);
    save(dir.path(), "morf_indirect", &p);
    let a = c.next_active().await;
    assert_eq!(a, policy_to_msg("morf_indirect", &p));
    assert_eq!(
        c.list().await.names,
        ["morf_indirect"],
        "the half-written file is skipped"
    );
    mgr.assert_running().await;
    mgr.stop().await;
}
