//! hardware_bridge on the servo-bus emulator behind a real pty (the port is opened exactly
//! like /dev/ttyUSB0), talking real DDS on loopback with private domains: start-up to the
//! initial pose, joint_states, commands to goal positions within limits, watchdog, e-stop,
//! virtual breakage, an injected servo fault -> LegFaults + ERROR diagnostics. No timing
//! is asserted.

mod common;

use std::time::{Duration, Instant};

use common::*;
use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus},
    msg::LegFaults,
    srv::SetLegBroken,
    std_srvs::{Trigger, TriggerRequest, TriggerResponse},
};
use robot_bridge::testing::{
    BridgePeer, WAIT, call_once, diag_status, diag_value, eventually, first_where, next_sample,
    node, set_leg_broken_once, traj,
};
use ros_glue::private_domain_id;
use servo_bus_emulator::hw_error;

const DOMAIN_BASE: u16 = 90;

fn backend_value(a: &DiagnosticArray, key: &str) -> Option<String> {
    diag_status(a, "hardware_bridge: backend")
        .and_then(|s| diag_value(s, key))
        .map(str::to_string)
}

async fn trigger(
    client: &ros_glue::ros2_client::Client<TriggerRequest, TriggerResponse>,
) -> TriggerResponse {
    call_once::<Trigger>(client, TriggerRequest::default()).await
}

/// Publishes `command` every 20 ms until every goal is within 2 ticks of `goal`, at most
/// `limit`; whether they got there.
async fn command_until(
    p: &BridgePeer,
    emu: &servo_bus_emulator::Emulator,
    command: &[f64],
    goal: &[f64],
    limit: Duration,
) -> bool {
    let names = joint_names();
    let t0 = Instant::now();
    loop {
        p.commands
            .publish(traj(&names, command, Time::default()))
            .expect("publish");
        tokio::time::sleep(Duration::from_millis(20)).await;
        let done = goals_at(emu, goal);
        if done || t0.elapsed() > limit {
            return done;
        }
    }
}

/// Every servo's goal within 2 ticks of `goal` (rad, spec order).
fn assert_goals(emu: &servo_bus_emulator::Emulator, goal: &[f64]) {
    let names = joint_names();
    for (k, (&g, &q)) in goal_ticks(emu).iter().zip(goal).enumerate() {
        assert!(
            (g - ticks(q)).abs() <= 2,
            "{}: goal {g} ticks, expected {} ({q} rad)",
            names[k],
            ticks(q)
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn starts_up_to_the_initial_pose_and_publishes_joint_states() {
    let r = rig(DOMAIN_BASE, &["-p", "diagnostics_period_s:=0.1"]).await;
    let (emu, p) = (&r.emu, &r.peer);
    let pose = initial_pose();
    wait_for_goals(emu, &pose, "the servos' goals at the initial pose").await;
    let state = first_where(&p.states, "joint_states at the initial pose", |m| {
        m.name.len() == 18
            && m.position
                .iter()
                .zip(&pose)
                .all(|(p, q)| (p - q).abs() < 0.01)
    })
    .await;
    assert_eq!(state.name, joint_names(), "URDF names in robot.yaml order");
    assert!(
        state.header.stamp.sec > 1_600_000_000,
        "system-clock stamps"
    );
    assert!(
        state.velocity.is_empty() && state.effort.is_empty(),
        "not read by the shipped config"
    );
    let a = first_where(&p.diags, "state active", |a| {
        backend_value(a, "state").as_deref() == Some("active")
    })
    .await;
    let servo = diag_status(&a, "hardware_bridge: servo 23 (l2_ft)").expect("per-servo status");
    assert_eq!(servo.level, DiagnosticStatus::OK);
    assert_eq!(servo.hardware_id, "dynamixel:23");
    assert_eq!(diag_value(servo, "leg"), Some("L2"));
    assert_eq!(diag_value(servo, "torque_enabled"), Some("true"));
    r.running.stop().await.expect("stop");
    assert!(all_torque_off(emu), "stopping the node turns torque off");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn commands_reach_the_goal_positions_within_the_limits() {
    let r = rig(DOMAIN_BASE, &[]).await;
    let (emu, p) = (&r.emu, &r.peer);
    let pose = initial_pose();
    wait_for_goals(emu, &pose, "standing").await;
    emu.clear_log();
    // l1_cf +0.3 rad, l2_tc far beyond its 0.384 rad limit, r3_ft towards its -175 deg end.
    let mut target = pose.clone();
    target[1] += 0.3;
    target[3] = 1.0;
    target[17] = -2.8;
    let mut expected = target.clone();
    expected[3] = 0.383972;
    command_until(p, emu, &target, &expected, Duration::from_secs(30)).await;
    assert_goals(emu, &expected);
    // Never beyond the limit on the wire, at any time.
    let limit = ticks(0.383972);
    let goals_21 = goal_writes(emu).remove(&21).unwrap_or_default();
    assert!(!goals_21.is_empty(), "goals were written to servo 21");
    assert!(
        goals_21.iter().all(|&g| g <= limit + 1),
        "l2_tc never beyond {limit} ticks: max {:?}",
        goals_21.iter().max()
    );
    let snap = r.running.monitor().snapshot();
    assert!(
        snap.counters.accepted > 0 && snap.counters.clamped > 0,
        "{snap:?}"
    );
    r.running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_watchdog_holds_then_turns_torque_off_when_commands_stop() {
    let mut r = rig(DOMAIN_BASE, &["-p", "diagnostics_period_s:=0.05"]).await;
    let reset = r.peer.client::<Trigger>("/hardware_bridge/reset").await;
    let (emu, p) = (&r.emu, &r.peer);
    let pose = initial_pose();
    let names = joint_names();
    wait_for_goals(emu, &pose, "standing").await;
    // Standing without a controller is not a watchdog case (hold_until_first_command).
    first_where(&p.diags, "standing until the first command", |a| {
        backend_value(a, "commanded").as_deref() == Some("false")
            && backend_value(a, "watchdog").as_deref() == Some("fed")
    })
    .await;
    for _ in 0..10 {
        p.commands
            .publish(traj(&names, &pose, Time::default()))
            .expect("publish");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    // Then silence: hold first, torque off later.
    first_where(&p.diags, "the watchdog holding", |a| {
        backend_value(a, "watchdog").as_deref() == Some("holding")
    })
    .await;
    assert!(all_torque_on(emu), "holding keeps torque on");
    first_where(&p.diags, "the watchdog turning torque off", |a| {
        backend_value(a, "watchdog").as_deref() == Some("torque_off")
            && backend_value(a, "state").as_deref() == Some("inactive")
    })
    .await;
    eventually("every servo torque off", WAIT, || {
        all_torque_off(emu).then_some(())
    })
    .await;
    // ~/reset stands up again.
    let reply = trigger(&reset).await;
    assert!(reply.success, "{reply:?}");
    wait_for_goals(emu, &pose, "standing again after reset").await;
    r.running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn estop_turns_torque_off_and_refuses_commands_until_reset() {
    let mut r = rig(DOMAIN_BASE, &[]).await;
    let estop = r.peer.client::<Trigger>("/hardware_bridge/estop").await;
    let reset_estop = r
        .peer
        .client::<Trigger>("/hardware_bridge/reset_estop")
        .await;
    let reset = r.peer.client::<Trigger>("/hardware_bridge/reset").await;
    let (emu, p) = (&r.emu, &r.peer);
    let pose = initial_pose();
    let names = joint_names();
    wait_for_goals(emu, &pose, "standing").await;

    let reply = trigger(&estop).await;
    assert!(reply.success, "{reply:?}");
    assert!(
        all_torque_off(emu),
        "e-stop: every servo torque off when the call returns"
    );
    let goals = goal_ticks(emu);
    let mut moved = pose.clone();
    moved[1] += 0.3;
    let refused_before = r.running.monitor().snapshot().counters.refused_by_backend;
    p.commands
        .publish(traj(&names, &moved, Time::default()))
        .expect("publish");
    eventually("the command refused", WAIT, || {
        (r.running.monitor().snapshot().counters.refused_by_backend > refused_before).then_some(())
    })
    .await;
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert_eq!(goals, goal_ticks(emu), "no goal written while e-stopped");
    assert!(all_torque_off(emu));
    let reply = trigger(&reset).await;
    assert!(
        !reply.success && reply.message.contains("reset_estop"),
        "{reply:?}"
    );
    let reply = trigger(&reset_estop).await;
    assert!(reply.success, "{reply:?}");
    assert!(all_torque_off(emu), "torque stays off after reset_estop");
    let reply = trigger(&reset_estop).await;
    assert!(!reply.success, "nothing to reset twice: {reply:?}");
    let reply = trigger(&reset).await;
    assert!(reply.success, "{reply:?}");
    wait_for_goals(emu, &pose, "standing after reset").await;
    r.running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_injected_servo_fault_publishes_leg_faults_and_error_diagnostics_naming_the_leg() {
    // A long diagnostics period: the fault must be published at once, not a period later.
    let mut r = rig(DOMAIN_BASE, &["-p", "diagnostics_period_s:=30.0"]).await;
    let reset = r.peer.client::<Trigger>("/hardware_bridge/reset").await;
    let (emu, p) = (&r.emu, &r.peer);
    let pose = initial_pose();
    wait_for_goals(emu, &pose, "standing").await;
    p.node
        .wait_for_publisher(&p.faults, WAIT)
        .await
        .expect("leg_faults matched");

    emu.inject_hardware_error(23, hw_error::OVERLOAD);
    let msg = next_sample(&p.faults, "leg_faults").await;
    assert_eq!(msg.broken_legs, vec!["L2".to_string()], "{msg:?}");
    assert_eq!(msg.source, LegFaults::SOURCE_SERVO_ERROR);
    let a = first_where(&p.diags, "an ERROR status for leg L2", |a| {
        diag_status(a, "hardware_bridge: leg L2").is_some()
    })
    .await;
    let leg = diag_status(&a, "hardware_bridge: leg L2").expect("leg status");
    assert_eq!(leg.level, DiagnosticStatus::ERROR);
    assert_eq!(diag_value(leg, "leg"), Some("L2"));
    assert_eq!(diag_value(leg, "source"), Some("servo_error"));
    assert_eq!(diag_value(leg, "joints"), Some("l2_ft"));
    assert!(
        leg.message.contains("servo 23 (l2_ft)") && leg.message.contains("overload"),
        "{leg:?}"
    );
    let servo = diag_status(&a, "hardware_bridge: servo 23 (l2_ft)").expect("servo status");
    assert_eq!(servo.level, DiagnosticStatus::ERROR);
    assert!(
        a.status
            .iter()
            .filter(|s| s.level == DiagnosticStatus::ERROR && s.name.contains(": leg "))
            .count()
            == 1,
        "only the faulty leg"
    );

    // ~/reset reboots the servo; the leg is healthy again and leg_faults says so.
    let reply = trigger(&reset).await;
    assert!(reply.success, "{reply:?}");
    let msg = next_sample(&p.faults, "leg_faults after recovery").await;
    assert!(msg.broken_legs.is_empty(), "{msg:?}");
    wait_for_goals(emu, &pose, "standing after recovery").await;
    r.running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn set_leg_broken_holds_the_leg_at_its_safe_pose_and_refuses_bad_arguments() {
    let mut r = rig(DOMAIN_BASE, &[]).await;
    let set_leg = r
        .peer
        .client::<SetLegBroken>("/hardware_bridge/set_leg_broken")
        .await;
    let (emu, p) = (&r.emu, &r.peer);
    let pose = initial_pose();
    wait_for_goals(emu, &pose, "standing").await;
    let call = |leg: &str, broken: bool| set_leg_broken_once(&set_leg, leg, broken);
    let reply = call("L4", true).await;
    assert!(
        !reply.success && reply.message.contains("unknown leg"),
        "{reply:?}"
    );
    let reply = call("L2", true).await;
    assert!(reply.success, "{reply:?}");
    // The controller keeps commanding the standing pose: L2 ignores it.
    let mut held = pose.clone();
    held[3..6].copy_from_slice(&hardware_bridge::DEFAULT_BROKEN_POSE_RAD);
    command_until(p, emu, &pose, &held, WAIT).await;
    assert_goals(emu, &held);
    let reply = call("L2", false).await;
    assert!(reply.success, "{reply:?}");
    let followed = command_until(p, emu, &pose, &pose, WAIT).await;
    assert!(followed, "repaired, L2 follows the commands again");
    r.running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_broken_pose_outside_the_hardware_limits_is_refused_and_changes_nothing() {
    // FT +0.5 rad is beyond its 0 rad limit.
    let mut r = rig(
        DOMAIN_BASE,
        &[
            "-p",
            "broken_pose_rad:=[0.0, 1.3, 0.5]",
            "-p",
            "diagnostics_period_s:=0.1",
        ],
    )
    .await;
    let set_leg = r
        .peer
        .client::<SetLegBroken>("/hardware_bridge/set_leg_broken")
        .await;
    let reply = set_leg_broken_once(&set_leg, "R2", true).await;
    assert!(
        !reply.success && reply.message.contains("r2_ft"),
        "{reply:?}"
    );
    let a = first_where(&r.peer.diags, "diagnostics", |_| true).await;
    let lp = diag_status(&a, "hardware_bridge: loop").expect("loop status");
    assert_eq!(diag_value(lp, "broken_legs"), Some(""), "nothing changed");
    r.running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_shipped_config_file_is_valid_and_complete() {
    let emu = emulator();
    let domain = private_domain_id(DOMAIN_BASE);
    let file = repo().join("config/hardware_bridge.yaml");
    let port = format!("port:={}", emu.path().display());
    let running = hardware_bridge::start(
        node(
            "hardware_bridge",
            domain,
            &["--params-file", file.to_str().expect("utf-8"), "-p", &port],
        ),
        false,
    )
    .expect("starts with the shipped config (relative hardware_config found beside robots/)");
    running.stop().await.expect("stop");
    let err = hardware_bridge::start(
        node(
            "hardware_bridge",
            domain,
            &["-p", &port, "-p", "hardware_config:=/no/such/hardware.yaml"],
        ),
        false,
    )
    .expect_err("missing file");
    assert!(err.to_string().contains("hardware_config"), "{err}");
    let err = hardware_bridge::start(
        node("hardware_bridge", domain, &["-p", "port:=/dev/no_such_tty"]),
        false,
    )
    .expect_err("no such port");
    assert!(err.to_string().contains("/dev/no_such_tty"), "{err}");
}

#[test]
fn regression_robot_yaml_stance_at_ft_minus_100_deg_fits_the_hardware_limits() {
    //! robots/morf/robot.yaml stands with FT at -100 deg, but hardware.yaml limited FT to
    //! the published -80..0 deg, so Bridge::activate refused the pose policies are trained
    //! from and hardware_bridge could never stand MORF up.
    use robot_bridge::RobotBackend;
    let model = robot_model::RobotModel::load_by_name("morf").expect("morf");
    let path = repo().join("robots/morf/hardware.yaml");
    let bridge =
        dynamixel_bridge::Bridge::from_file(&path, Some(&dynamixel_bridge::RobotJoint::of(&model)))
            .expect("config");
    let backend = hardware_bridge::HardwareBackend::new(
        bridge,
        &model,
        hardware_bridge::HardwareOptions {
            hold_until_first_command: true,
            broken_pose_rad: hardware_bridge::DEFAULT_BROKEN_POSE_RAD.to_vec(),
        },
    );
    let backend = backend.expect("hardware.yaml's limits hold MORF's initial pose");
    let initial = model.spec.initial_pose_rad();
    let joints = backend.joints();
    assert_eq!(joints.len(), 18);
    assert_eq!(initial.len(), joints.len());
    for (j, &q) in joints.iter().zip(&initial) {
        // The backend's limits (robot's range tightened by hardware.yaml's) hold the
        // initial pose Bridge::activate moves to.
        assert!(
            j.lower_rad <= q && q <= j.upper_rad,
            "{}: {q} rad outside [{}, {}]",
            j.name,
            j.lower_rad,
            j.upper_rad
        );
    }
    // The case of the regression: every FT joint stands bent beyond -90 deg, outside the
    // published -80..0 deg the old hardware.yaml used.
    let ft: Vec<f64> = joints
        .iter()
        .zip(&initial)
        .filter(|(j, _)| j.name.ends_with("_ft"))
        .map(|(_, &q)| q)
        .collect();
    assert_eq!(ft.len(), 6);
    assert!(ft.iter().all(|&q| q < (-90f64).to_radians()), "{ft:?}");
}
