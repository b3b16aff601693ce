//! sim_bridge on real DDS (loopback, private domains), with Rust peers: state topics of a
//! standing robot, a network command stream walking MORF in lockstep, bad commands,
//! services with good and bad arguments, run_episode against legged_sim, the shipped
//! config file.

use std::time::Duration;

use cpg_rbf::{LocomotionNetwork, Policy};
use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    diagnostic_msgs::{DiagnosticArray, DiagnosticStatus},
    nav_msgs::Odometry,
    rosgraph_msgs::Clock,
    sensor_msgs::{Imu, JointState},
    srv::{RunEpisode, RunEpisodeRequest, SetLegBroken},
    std_srvs::{Trigger, TriggerRequest},
    trajectory_msgs::JointTrajectory,
};
use legged_sim::{RobotModel, RolloutSettings, gait};
use robot_bridge::{
    DropReason, RunningBridge,
    testing::{
        BridgePeer, WAIT, call_once as call, commands_status_with_drops, diag_status, diag_value,
        dropped_once_each, eventually, first_where, node, repo_root, set_leg_broken,
        set_leg_broken_once, traj,
    },
};
use ros_glue::{RosNode, convert::policy_to_msg, private_domain_id, qos};

const DOMAIN_BASE: u16 = 20;

fn start_sim(domain: u16, extra: &[&str]) -> RunningBridge {
    sim_bridge::start(node("sim_bridge", domain, extra), false).expect("sim_bridge starts")
}

fn morf() -> RobotModel {
    RobotModel::load_by_name("morf").expect("morf")
}

/// MORF's joint names, robot.yaml order.
fn names(model: &RobotModel) -> Vec<String> {
    model
        .spec
        .joint_names()
        .iter()
        .map(|s| s.to_string())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn standing_morf_publishes_joint_states_imu_odom_and_clock() {
    let domain = private_domain_id(DOMAIN_BASE);
    let running = start_sim(domain, &[]);
    let mut peer = node("listener", domain, &[]);
    let clock = peer
        .subscription::<Clock>("/clock", qos::CLOCK)
        .expect("clock");
    let js = peer
        .subscription::<JointState>("joint_states", qos::SENSOR)
        .expect("joint_states");
    let imu = peer.subscription::<Imu>("imu", qos::SENSOR).expect("imu");
    let odom = peer
        .subscription::<Odometry>("odom", qos::SENSOR)
        .expect("odom");

    let c1 = first_where(&clock, "/clock", |_| true).await.clock;
    let c2 = first_where(&clock, "a later /clock", |c| c.clock > c1)
        .await
        .clock;
    assert!(c2 > c1);
    // Settled: 1 s of sim time in the initial pose.
    let settled = Time { sec: 1, nanosec: 0 };
    let state = first_where(&js, "joint_states after 1 s", |m| m.header.stamp >= settled).await;
    let model = morf();
    let names = names(&model);
    assert_eq!(state.name, names, "URDF joint names, robot.yaml order");
    assert_eq!(state.velocity.len(), 18);
    assert_eq!(state.effort.len(), 18);
    for ((name, &p), q0) in names
        .iter()
        .zip(&state.position)
        .zip(model.spec.initial_pose_rad())
    {
        assert!(
            (p - q0).abs() < 0.05,
            "{name}: {p} rad, initial pose {q0} rad"
        );
    }
    for (name, &v) in names.iter().zip(&state.velocity) {
        assert!(v.abs() < 0.2, "{name}: {v} rad/s while standing");
    }
    let i = first_where(&imu, "imu after 1 s", |m| m.header.stamp >= settled).await;
    assert_eq!(i.header.frame_id, "base_link");
    let a = i.linear_acceleration;
    assert!(
        (a.z - 9.81).abs() < 0.3 && a.x.abs() < 0.3 && a.y.abs() < 0.3,
        "specific force at rest is +g along z: {a:?}"
    );
    assert!((i.orientation.w.abs() - 1.0).abs() < 0.01, "upright");
    let o = first_where(&odom, "odom after 1 s", |m| m.header.stamp >= settled).await;
    assert_eq!(
        (o.header.frame_id.as_str(), o.child_frame_id.as_str()),
        ("odom", "base_link")
    );
    let p = o.pose.pose.position;
    assert!(p.z > 0.05 && p.z < 0.3, "standing height {p:?}");
    assert!(p.x.abs() < 0.01 && p.y.abs() < 0.01, "standing still {p:?}");
    assert!(o.twist.twist.linear.x.abs() < 0.05);
    running.stop().await.expect("stop");
}

/// Emulates cpg_rbf_controller with use_sim_time: ticks on /clock at 60 Hz and publishes
/// one JointTrajectory per tick from the core's network running `policy`.
async fn network_controller(mut node: RosNode, policy: Policy, ticks: usize) {
    let model = morf();
    let mut net = LocomotionNetwork::new(&model.spec, &policy).expect("network");
    net.prerun(300);
    let names = names(&model);
    let publisher = node
        .publisher::<JointTrajectory>("joint_trajectory", qos::COMMAND)
        .expect("publisher");
    node.wait_for_subscriber(&publisher, WAIT)
        .await
        .expect("bridge subscribed");
    let mut ticker = node.clock().ticker(Duration::from_secs_f64(1.0 / 60.0));
    let mut targets = vec![0.0; names.len()];
    for _ in 0..ticks {
        let stamp = tokio::time::timeout(WAIT, ticker.tick())
            .await
            .expect("a /clock tick")
            .expect("tick");
        net.step(&mut targets);
        publisher
            .publish(traj(&names, &targets, stamp))
            .expect("publish");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_network_command_stream_walks_morf_forward_in_lockstep() {
    let domain = private_domain_id(DOMAIN_BASE);
    let running = start_sim(domain, &["-p", "mode:=lockstep"]);
    let mut peer = node("odom_listener", domain, &[]);
    let odom = peer
        .subscription::<Odometry>("odom", qos::SENSOR)
        .expect("odom");
    let model = morf();
    let policy = Policy::load_for(gait::reference_gait_path(&model), &model.spec).expect("policy");
    let controller = node("cpg_rbf_controller", domain, &["-p", "use_sim_time:=true"]);
    let ticks = 240;
    let drive = tokio::spawn(network_controller(controller, policy, ticks));
    let start = first_where(&odom, "odom", |_| true).await;
    drive.await.expect("controller ran");
    let after = running.monitor().snapshot();
    assert!(
        after.counters.accepted >= ticks as u64 - 5,
        "the controller's commands were applied: {after:?}"
    );
    let later = Time::from_nanos(start.header.stamp.to_nanos() + 3_000_000_000);
    let end = first_where(&odom, "odom 3 s of sim time later", |m| {
        m.header.stamp >= later
    })
    .await;
    let dx = end.pose.pose.position.x - start.pose.pose.position.x;
    let dy = end.pose.pose.position.y - start.pose.pose.position.y;
    eprintln!(
        "lockstep walk: dx {dx:.3} m, dy {dy:.3} m in 3 s; {} commands applied, {} ticks, {} lockstep timeouts",
        after.counters.accepted, after.ticks, after.lockstep_timeouts
    );
    assert!(
        dx > 0.15 && dx > 3.0 * dy.abs(),
        "MORF walks forward in 3 s of lockstep: dx {dx:.3} m, dy {dy:.3} m"
    );
    running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_commands_are_dropped_counted_and_never_reach_a_joint() {
    let domain = private_domain_id(DOMAIN_BASE);
    let running = start_sim(domain, &["-p", "diagnostics_period_s:=0.2"]);
    let peer = BridgePeer::new("bad_controller", domain).await;
    let (publisher, js) = (&peer.commands, &peer.states);
    let model = morf();
    let names = names(&model);
    // Every bad command asks for a pose far from the initial one.
    let far = vec![0.3; 18];
    let mut wrong_name = names.clone();
    wrong_name[4] = "l2_knee".into();
    let mut nan = far.clone();
    nan[7] = f64::NAN;
    let zero = Time::default();
    // Stale: wait until the sim is past 1 s, then send a stamp of 0.1 s.
    first_where(js, "joint_states after 1 s", |m| m.header.stamp.sec >= 1).await;
    for m in [
        traj(&wrong_name, &far, zero),
        traj(&names, &far[..17], zero),
        traj(&names, &nan, zero),
        traj(&names, &far, Time::from_nanos(100_000_000)),
        // Stamped decades ahead of the sim time (it was accepted).
        traj(
            &names,
            &far,
            Time {
                sec: 30 * 365 * 86_400,
                nanosec: 0,
            },
        ),
    ] {
        publisher.publish(m).expect("publish");
    }
    let snap = dropped_once_each(
        &running,
        5,
        &[
            DropReason::UnknownJoint,
            DropReason::CountMismatch,
            DropReason::NonFinite,
            DropReason::Stale,
            DropReason::Future,
        ],
    )
    .await;
    assert_eq!(snap.counters.accepted, 0);
    assert!(
        running
            .monitor()
            .last_targets_rad()
            .iter()
            .all(|v| v.is_nan()),
        "no target was ever handed to the simulation"
    );
    let s = &commands_status_with_drops(&peer.diags, "sim_bridge", 5).await;
    assert_eq!(diag_value(s, "dropped_unknown_joint"), Some("1"));
    assert_eq!(diag_value(s, "dropped_count_mismatch"), Some("1"));
    assert_eq!(diag_value(s, "dropped_non_finite"), Some("1"));
    assert_eq!(diag_value(s, "dropped_stale"), Some("1"));
    assert_eq!(diag_value(s, "dropped_future"), Some("1"));
    // 0.5 s later the joints are still at the initial pose.
    let later = Time::from_nanos(snap.ticks as i64 * 16_666_667 + 500_000_000);
    let state = first_where(js, "joint_states 0.5 s later", |m| m.header.stamp >= later).await;
    for ((name, &p), q0) in names
        .iter()
        .zip(&state.position)
        .zip(model.spec.initial_pose_rad())
    {
        assert!((p - q0).abs() < 0.05, "{name}: {p} rad, initial {q0} rad");
    }
    running.stop().await.expect("stop");
}

/// Services are served while a controller drives the bridge in lockstep as fast as it can
/// (a command can be ready at every poll of the bridge's loop; services come first in it).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn services_answer_at_once_while_a_controller_drives_lockstep() {
    let domain = private_domain_id(DOMAIN_BASE);
    let running = start_sim(domain, &["-p", "mode:=lockstep"]);
    let mut peer = BridgePeer::new("service_caller", domain).await;
    let set_leg = peer
        .client::<SetLegBroken>("/sim_bridge/set_leg_broken")
        .await;
    let reset = peer.client::<Trigger>("/sim_bridge/reset").await;
    let model = morf();
    let policy = Policy::load_for(gait::reference_gait_path(&model), &model.spec).expect("policy");
    let controller = node("cpg_rbf_controller", domain, &["-p", "use_sim_time:=true"]);
    let drive = tokio::spawn(network_controller(controller, policy, 1_000_000));
    eventually("the controller driving the bridge", WAIT, || {
        (running.monitor().snapshot().counters.accepted > 120).then_some(())
    })
    .await;
    // `call` retries after 2 s (a reply sent before the server matched our reader is lost).
    for broken in [true, false] {
        let r = set_leg_broken(&peer.node, &set_leg, "R2", broken).await;
        assert!(r.success, "{r:?}");
    }
    let r =
        robot_bridge::testing::call::<Trigger>(&peer.node, &reset, TriggerRequest::default()).await;
    assert!(r.success, "{r:?}");
    let before = running.monitor().snapshot().counters.accepted;
    assert!(!drive.is_finished(), "the controller still drives");
    eventually("commands still applied after the calls", WAIT, || {
        (running.monitor().snapshot().counters.accepted > before + 60).then_some(())
    })
    .await;
    drive.abort();
    running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reset_and_set_leg_broken_with_good_and_bad_arguments() {
    let domain = private_domain_id(DOMAIN_BASE);
    let running = start_sim(domain, &["-p", "diagnostics_period_s:=0.1"]);
    let mut peer = BridgePeer::new("caller", domain).await;
    let set_leg = peer
        .client::<SetLegBroken>("/sim_bridge/set_leg_broken")
        .await;
    let reset = peer.client::<Trigger>("/sim_bridge/reset").await;
    let (js, diags) = (&peer.states, &peer.diags);
    let broken_legs = |a: &DiagnosticArray| {
        diag_status(a, "sim_bridge: loop")
            .and_then(|s| diag_value(s, "broken_legs"))
            .map(str::to_string)
    };

    let r = set_leg_broken_once(&set_leg, "L2", true).await;
    assert!(r.success, "{r:?}");
    let t_break = first_where(js, "joint_states", |_| true).await.header.stamp;
    let held_after = Time::from_nanos(t_break.to_nanos() + 2_000_000_000);
    let state = first_where(js, "joint_states 2 s after the break", |m| {
        m.header.stamp >= held_after
    })
    .await;
    for (k, target) in sim_bridge::DEFAULT_BROKEN_POSE_RAD.iter().enumerate() {
        let p = state.position[3 + k];
        assert!(
            (p - target).abs() < 0.1,
            "{}: {p} rad, held at {target} rad",
            state.name[3 + k]
        );
    }
    first_where(diags, "broken_legs L2 in diagnostics", |a| {
        broken_legs(a).as_deref() == Some("L2")
    })
    .await;

    for leg in ["L7", "", "l2"] {
        let r = set_leg_broken_once(&set_leg, leg, true).await;
        assert!(!r.success, "leg {leg:?}: {r:?}");
        assert!(r.message.contains("unknown leg"), "{r:?}");
    }
    let r = set_leg_broken_once(&set_leg, "R5", false).await;
    assert!(!r.success, "{r:?}");
    let a = first_where(diags, "a fresh diagnostics array", |_| true).await;
    let a = first_where(diags, "the next diagnostics array", |b| {
        b.header.stamp > a.header.stamp
    })
    .await;
    assert_eq!(
        broken_legs(&a).as_deref(),
        Some("L2"),
        "bad calls changed nothing"
    );

    let before = first_where(js, "joint_states", |_| true).await.header.stamp;
    let r = call::<Trigger>(&reset, TriggerRequest::default()).await;
    assert!(r.success, "{r:?}");
    first_where(diags, "no broken legs after reset", |a| {
        broken_legs(a).as_deref() == Some("")
    })
    .await;
    let after = first_where(js, "joint_states after reset", |_| true)
        .await
        .header
        .stamp;
    assert!(
        after >= before,
        "sim time never goes back: {before:?} -> {after:?}"
    );
    running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn run_episode_returns_what_legged_sim_computes_for_the_same_policy_and_seed() {
    let domain = private_domain_id(DOMAIN_BASE);
    let running = start_sim(domain, &[]);
    let mut peer = node("trainer", domain, &[]);
    let client = peer
        .client::<RunEpisode>("/sim_bridge/run_episode")
        .expect("client");
    peer.wait_for_service(&client, WAIT).await.expect("service");
    let model = morf();
    let policy = Policy::load_for(gait::reference_gait_path(&model), &model.spec).expect("policy");
    let settings_yaml =
        "episode: { duration_s: 1.0, settle_s: 0.1 }\nprerun: { base: 50, spread: 40 }\n";
    let seed = 7;
    let response = call::<RunEpisode>(
        &client,
        RunEpisodeRequest {
            policy: policy_to_msg("reference", &policy),
            seed,
            duration_s: 0.0,
            settings_yaml: settings_yaml.into(),
        },
    )
    .await;
    assert!(response.success, "{response:?}");
    let local = RolloutSettings::from_yaml(settings_yaml)
        .expect("settings")
        .run(&model, &policy, seed)
        .expect("local episode");
    let s = &local.score;
    assert_eq!(response.termination, "completed");
    assert_eq!(
        response.distance_m.to_bits(),
        s.distance_m.to_bits(),
        "{response:?} vs {s:?}"
    );
    assert_eq!(response.return_value.to_bits(), s.return_value.to_bits());
    assert_eq!(response.instability.to_bits(), s.instability.to_bits());
    assert_eq!(response.collision.to_bits(), s.collision.to_bits());
    assert_eq!(response.slippage.to_bits(), s.slippage.to_bits());
    assert_eq!(response.body_contact.to_bits(), s.body_contact.to_bits());
    assert_eq!(response.mean_power_w.to_bits(), s.mean_power_w.to_bits());
    assert_eq!(response.sim_time_s, local.sim_time_s);
    assert!(s.distance_m > 0.02, "the reference gait moves: {s:?}");

    // duration_s overrides the settings; a second call on the reused simulation agrees.
    let again = call::<RunEpisode>(
        &client,
        RunEpisodeRequest {
            policy: policy_to_msg("reference", &policy),
            seed,
            duration_s: 1.0,
            settings_yaml: settings_yaml.into(),
        },
    )
    .await;
    assert_eq!(
        again.return_value.to_bits(),
        response.return_value.to_bits()
    );

    // Bad requests: the reason, success false.
    let mut bad_policy = policy_to_msg("reference", &policy);
    bad_policy.weights[3] = f64::NAN;
    let mut other_robot = policy_to_msg("reference", &policy);
    other_robot.robot = "no_such_robot".into();
    for (what, request, needle) in [
        (
            "NaN weight",
            RunEpisodeRequest {
                policy: bad_policy,
                seed,
                duration_s: 1.0,
                settings_yaml: String::new(),
            },
            "weights",
        ),
        (
            "unknown robot",
            RunEpisodeRequest {
                policy: other_robot,
                seed,
                duration_s: 1.0,
                settings_yaml: String::new(),
            },
            "no_such_robot",
        ),
        (
            "bad settings",
            RunEpisodeRequest {
                policy: policy_to_msg("reference", &policy),
                seed,
                duration_s: 1.0,
                settings_yaml: "episode: { wobble: 3 }".into(),
            },
            "wobble",
        ),
        (
            "negative duration",
            RunEpisodeRequest {
                policy: policy_to_msg("reference", &policy),
                seed,
                duration_s: -1.0,
                settings_yaml: String::new(),
            },
            "duration_s",
        ),
        (
            "too long",
            RunEpisodeRequest {
                policy: policy_to_msg("reference", &policy),
                seed,
                duration_s: 1e6,
                settings_yaml: String::new(),
            },
            "episode.max_duration_s",
        ),
    ] {
        let r = call::<RunEpisode>(&client, request).await;
        assert!(!r.success, "{what}: {r:?}");
        assert_eq!(r.termination, "error", "{what}");
        assert!(r.message.contains(needle), "{what}: {:?}", r.message);
    }
    running.stop().await.expect("stop");
}

/// After the controller died, sim_bridge held the last targets with its diagnostics OK:
/// once no command came for longer than command_max_age_s the commands status is WARN
/// ("commands stopped"), and OK again when commands come back. Paced mode (wall time).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn diagnostics_say_commands_stopped_after_the_max_age_and_ok_when_they_resume() {
    let domain = private_domain_id(DOMAIN_BASE);
    let running = start_sim(domain, &["-p", "diagnostics_period_s:=0.1"]);
    let peer = BridgePeer::new("stopping_controller", domain).await;
    let (publisher, diags) = (&peer.commands, &peer.diags);
    let model = morf();
    let names = names(&model);
    let pose = model.spec.initial_pose_rad();
    let commands = |a: &DiagnosticArray| diag_status(a, "sim_bridge: commands").cloned();
    // Before the first command: OK (nothing has stopped).
    let before = first_where(diags, "diagnostics", |a| commands(a).is_some()).await;
    let before = commands(&before).unwrap();
    assert_eq!(before.level, DiagnosticStatus::OK, "{before:?}");
    assert_eq!(diag_value(&before, "last_command_age_s"), Some(""));
    // A controller at 60 Hz for 1 s: OK throughout.
    let send = |n: usize| {
        let names = &names;
        let pose = &pose;
        async move {
            for _ in 0..n {
                publisher
                    .publish(traj(names, pose, Time::default()))
                    .expect("publish");
                tokio::time::sleep(Duration::from_millis(16)).await;
            }
        }
    };
    send(60).await;
    let sending = first_where(diags, "diagnostics while commanded", |a| {
        commands(a).is_some_and(|s| diag_value(&s, "accepted").is_some_and(|v| v != "0"))
    })
    .await;
    let sending = commands(&sending).unwrap();
    assert_eq!(sending.level, DiagnosticStatus::OK, "{sending:?}");
    // The controller dies: WARN within the max age (0.5 s) and a diagnostics period.
    let died = std::time::Instant::now();
    let stopped = first_where(diags, "commands stopped", |a| {
        commands(a).is_some_and(|s| s.level == DiagnosticStatus::WARN)
    })
    .await;
    let after = died.elapsed();
    let s = commands(&stopped).unwrap();
    assert!(s.message.starts_with("commands stopped"), "{s:?}");
    let age: f64 = diag_value(&s, "last_command_age_s")
        .unwrap()
        .parse()
        .unwrap();
    assert!(age > 0.5, "{s:?}");
    assert!(
        after > Duration::from_millis(400) && after < Duration::from_millis(900),
        "WARN {after:?} after the last command (max age 0.5 s, period 0.1 s)"
    );
    eprintln!(
        "commands stopped: WARN {after:?} after the last command: {}",
        s.message
    );
    // Commands again: OK again (within the max age of the last one).
    send(20).await;
    let ok = first_where(diags, "OK again", |a| {
        commands(a).is_some_and(|s| s.level == DiagnosticStatus::OK)
    })
    .await;
    assert!(commands(&ok).unwrap().message.contains("accepted"));
    running.stop().await.expect("stop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_shipped_config_file_is_valid_and_complete() {
    let domain = private_domain_id(DOMAIN_BASE);
    let file = repo_root().join("config/sim_bridge.yaml");
    let file = file.to_str().expect("utf-8 path");
    // A typo in the file would fail here (every parameter must be declared by the node).
    let running = start_sim(domain, &["--params-file", file]);
    running.stop().await.expect("stop");
    let bad = sim_bridge::start(node("sim_bridge", domain, &["-p", "mode:=fast"]), false)
        .expect_err("mode must be paced or lockstep");
    assert!(bad.to_string().contains("mode"), "{bad}");
    let bad = sim_bridge::start(
        node("sim_bridge", domain, &["-p", "robot:=no_such_robot"]),
        false,
    )
    .expect_err("unknown robot");
    assert!(bad.to_string().contains("robot"), "{bad}");
}
