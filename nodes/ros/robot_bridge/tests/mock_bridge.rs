//! The bridge node over the mock backend, on real DDS (loopback, private domains): command
//! checks, diagnostics counters, services with good and bad arguments, leg faults.

use std::time::Duration;

use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus},
    msg::LegFaults,
    srv::SetLegBroken,
    std_srvs::{Trigger, TriggerRequest},
};
use robot_bridge::{
    BridgeSettings, DropReason, Pacing,
    mock::MockBackend,
    spawn_bridge,
    testing::{
        BridgePeer, WAIT, call_once, commands_status_with_drops, diag_status, diag_value,
        dropped_once_each, eventually, first_where, first_where_within, next_sample, node,
        set_leg_broken, set_leg_broken_once, traj,
    },
};
use ros_glue::private_domain_id;

const DOMAIN_BASE: u16 = 120;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_commands_never_reach_a_joint_and_are_counted_by_reason() {
    let domain = private_domain_id(DOMAIN_BASE);
    let bridge_node = node("mock_bridge", domain, &["-p", "diagnostics_period_s:=0.1"]);
    let mut settings = BridgeSettings::declare(bridge_node.params()).expect("settings");
    settings.pacing = Pacing::Paced;
    bridge_node.params().check_all_used().expect("params");
    // Simulated clock: 10 ms per step, so the bridge's time is small and stamps far in the
    // past are stale.
    let backend = MockBackend::new(2, 2, Duration::from_millis(10), true);
    let probe = backend.probe();
    let running = spawn_bridge(bridge_node, backend, settings).expect("bridge");

    let peer = BridgePeer::new("commander", domain).await;
    let publisher = &peer.commands;
    let zero = Time::default();
    let bad = [
        traj(&["l1_j0", "nope"], &[0.5, 0.5], zero),
        traj(&["l1_j0", "l1_j1"], &[0.5], zero),
        traj(&["l1_j0", "l1_j1"], &[0.5, f64::NAN], zero),
        traj(&["l1_j0", "l1_j0"], &[0.5, 0.5], zero),
        traj::<&str>(&[], &[], zero),
    ];
    for m in &bad {
        publisher.publish(m.clone()).expect("publish");
    }
    // Stale: wait until the bridge's clock is past 1 s, then send a stamp of 0.1 s.
    eventually("the bridge's clock past 1.2 s", WAIT, || {
        (probe.lock().unwrap().steps > 120).then_some(())
    })
    .await;
    publisher
        .publish(traj(&["l2_j1"], &[0.5], Time::from_nanos(100_000_000)))
        .expect("publish");
    // One good command, out of order and partly out of limits.
    publisher
        .publish(traj(&["l2_j0", "l1_j1"], &[0.25, 7.0], zero))
        .expect("publish");
    eventually("one accepted", WAIT, || {
        (running.monitor().snapshot().counters.accepted >= 1).then_some(())
    })
    .await;
    let snap = dropped_once_each(
        &running,
        6,
        &[
            DropReason::UnknownJoint,
            DropReason::CountMismatch,
            DropReason::NonFinite,
            DropReason::DuplicateJoint,
            DropReason::NoJoints,
            DropReason::Stale,
        ],
    )
    .await;
    assert_eq!(snap.counters.accepted, 1);
    assert_eq!(snap.counters.clamped, 1);
    {
        let s = probe.lock().unwrap();
        assert_eq!(
            s.applied,
            vec![vec![(2, 0.25), (1, 1.0)]],
            "only the good command reached the backend, clamped"
        );
        assert_eq!(s.positions_rad, vec![0.0, 1.0, 0.25, 0.0]);
    }
    // The counters are on the wire too.
    let status = commands_status_with_drops(&peer.diags, "mock_bridge", 6).await;
    assert_eq!(diag_value(&status, "dropped_stale"), Some("1"));
    assert_eq!(diag_value(&status, "dropped_non_finite"), Some("1"));
    assert_eq!(diag_value(&status, "accepted"), Some("1"));
    running.stop().await.expect("stop");
    assert!(probe.lock().unwrap().shut_down, "backend shut down");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn services_answer_bad_arguments_with_failure_and_change_nothing() {
    let domain = private_domain_id(DOMAIN_BASE);
    let bridge_node = node("mock_bridge", domain, &[]);
    let settings = BridgeSettings::declare(bridge_node.params()).expect("settings");
    let backend = MockBackend::new(3, 2, Duration::from_millis(10), false);
    let probe = backend.probe();
    let running = spawn_bridge(bridge_node, backend, settings).expect("bridge");
    let mut peer = BridgePeer::new("caller", domain).await;
    let set_leg = peer
        .client::<SetLegBroken>("/mock_bridge/set_leg_broken")
        .await;
    let reset = peer.client::<Trigger>("/mock_bridge/reset").await;
    let estop = peer.client::<Trigger>("/mock_bridge/estop").await;

    let call = |leg: &str, broken: bool| set_leg_broken_once(&set_leg, leg, broken);
    let r = call("L9", true).await;
    assert!(!r.success, "{r:?}");
    assert!(
        r.message.contains("L9") && r.message.contains("L1"),
        "{r:?}"
    );
    assert_eq!(
        probe.lock().unwrap().broken,
        vec![false; 3],
        "nothing changed"
    );
    // A 1 MB leg name is refused with a short message (not echoed back).
    let huge = "L".repeat(1 << 20);
    let r = call(&huge, true).await;
    assert!(!r.success, "{}", r.message);
    assert!(
        r.message.len() < 300 && r.message.contains("(1048576 bytes)"),
        "{}",
        r.message
    );
    let r = call("L2", true).await;
    assert!(r.success, "{r:?}");
    assert_eq!(probe.lock().unwrap().broken, vec![false, true, false]);
    let r = call_once::<Trigger>(&reset, TriggerRequest::default()).await;
    assert!(r.success, "{r:?}");
    assert_eq!(probe.lock().unwrap().resets, 1);
    assert_eq!(
        probe.lock().unwrap().broken,
        vec![false; 3],
        "reset repairs"
    );
    let r = call_once::<Trigger>(&estop, TriggerRequest::default()).await;
    assert!(r.success && r.message == "estop done", "{r:?}");
    assert_eq!(probe.lock().unwrap().triggers, vec!["estop".to_string()]);
    running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_backend_fault_is_published_on_leg_faults_and_as_error_diagnostics() {
    let domain = private_domain_id(DOMAIN_BASE);
    let bridge_node = node("mock_bridge", domain, &["-p", "diagnostics_period_s:=5.0"]);
    let settings = BridgeSettings::declare(bridge_node.params()).expect("settings");
    let backend = MockBackend::new(3, 2, Duration::from_millis(10), false);
    let probe = backend.probe();
    let running = spawn_bridge(bridge_node, backend, settings).expect("bridge");
    let peer = BridgePeer::new("policy_manager_stub", domain).await;
    let (faults, diags) = (&peer.faults, &peer.diags);
    peer.node
        .wait_for_publisher(diags, WAIT)
        .await
        .expect("matched");
    peer.node
        .wait_for_publisher(faults, WAIT)
        .await
        .expect("matched");
    let js = next_sample(&peer.states, "joint_states").await;
    assert_eq!(js.name.len(), 6);
    assert_eq!(js.velocity.len(), 6, "velocities when every joint has one");
    assert!(js.effort.is_empty(), "no effort when not measured");

    probe
        .lock()
        .unwrap()
        .faults
        .push((2, "servo 33 (l3_j1): hardware error overload".into()));
    let msg = next_sample(faults, "leg_faults").await;
    assert_eq!(msg.broken_legs, vec!["L3".to_string()]);
    assert_eq!(msg.source, LegFaults::SOURCE_SERVO_ERROR);
    let array = first_where(
        diags,
        "an ERROR status soon after the fault (not after the 5 s period)",
        |a| a.status.iter().any(|s| s.level == DiagnosticStatus::ERROR),
    )
    .await;
    let status = array
        .status
        .iter()
        .find(|s| s.level == DiagnosticStatus::ERROR)
        .expect("an ERROR status");
    assert_eq!(status.name, "mock_bridge: leg L3");
    assert_eq!(diag_value(status, "leg"), Some("L3"));
    assert_eq!(diag_value(status, "source"), Some("servo_error"));
    assert!(status.message.contains("overload"), "{status:?}");

    probe.lock().unwrap().faults.clear();
    let msg = next_sample(faults, "leg_faults on recovery").await;
    assert!(msg.broken_legs.is_empty(), "{msg:?}");
    running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_leg_broken_or_repaired_is_on_diagnostics_at_once_not_a_period_later() {
    //! A recording of the suite marked the break of a leg up to one diagnostics period
    //! (1 s) late: set_leg_broken changed `broken_legs` only in the next periodic array.
    let domain = private_domain_id(DOMAIN_BASE);
    let bridge_node = node(
        "mock_bridge",
        domain,
        &["-p", "diagnostics_period_s:=600.0"],
    );
    let settings = BridgeSettings::declare(bridge_node.params()).expect("settings");
    let backend = MockBackend::new(3, 2, Duration::from_millis(10), false);
    let running = spawn_bridge(bridge_node, backend, settings).expect("bridge");
    let mut peer = BridgePeer::new("caller", domain).await;
    let set_leg = peer
        .client::<SetLegBroken>("/mock_bridge/set_leg_broken")
        .await;
    peer.node
        .wait_for_publisher(&peer.diags, WAIT)
        .await
        .expect("diagnostics");
    let loop_broken = |a: &DiagnosticArray| {
        diag_status(a, "mock_bridge: loop")
            .and_then(|s| diag_value(s, "broken_legs"))
            .map(str::to_string)
    };
    for (broken, want) in [(true, "L2"), (false, "")] {
        let r = set_leg_broken(&peer.node, &set_leg, "L2", broken).await;
        assert!(r.success, "{r:?}");
        first_where_within(
            &peer.diags,
            &format!("diagnostics with broken_legs {want:?} within 5 s (period 600 s)"),
            Duration::from_secs(5),
            |a| loop_broken(a).as_deref() == Some(want),
        )
        .await;
    }
    running.stop().await.expect("stop");
}
