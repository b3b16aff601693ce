//! The episode worker on real DDS (loopback, a private domain): its latched status is a
//! ~10 Hz heartbeat with its name, host, capacity and robots; its service answers what
//! legged_sim computes, echoing robot, policy name and seed; it publishes no `/clock` and
//! no robot state.

use std::time::{Duration, Instant};

use cpg_rbf::Policy;
use cpg_rbf_msgs::{
    msg::EpisodeWorkerStatus,
    rosgraph_msgs::Clock,
    sensor_msgs::JointState,
    srv::{RunEpisode, RunEpisodeRequest},
};
use legged_sim::{RobotModel, RolloutSettings, gait};
use robot_bridge::testing::{WAIT, node};
use ros_glue::{convert::policy_to_msg, private_domain_id, qos};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_announces_itself_and_runs_episodes_without_a_live_simulation() {
    let domain = private_domain_id(40);
    let worker = sim_bridge::worker::start(node(
        "worker_a",
        domain,
        &["-p", "capacity:=64", "-p", "robots:=[morf, laikago]"],
    ))
    .expect("the worker starts");
    let cores = sim_bridge::worker::cores();
    assert_eq!(worker.config.capacity, cores, "capped at the cores");

    let mut peer = node("trainer", domain, &[]);
    let mut status = peer
        .subscribe_channel::<EpisodeWorkerStatus>(
            sim_bridge::worker::STATUS_TOPIC,
            qos::LATCHED,
            64,
        )
        .expect("status subscription");
    let clock = peer
        .subscription::<Clock>("/clock", qos::CLOCK)
        .expect("clock");
    let states = peer
        .subscription::<JointState>("/joint_states", qos::SENSOR)
        .expect("joint_states");

    let first = tokio::time::timeout(WAIT, status.recv())
        .await
        .expect("a status in time")
        .expect("status");
    assert_eq!(first.name, "/worker_a");
    assert_eq!(first.service, "/worker_a/run_episode");
    assert_eq!(first.capacity as usize, cores);
    assert_eq!(first.robots, ["morf", "laikago"]);
    assert!(!first.host.is_empty());
    // Heartbeats: 10 more in ~1 s, sequence +1 each, same instance.
    let t0 = Instant::now();
    let mut last = first.sequence;
    for _ in 0..10 {
        let s = tokio::time::timeout(WAIT, status.recv())
            .await
            .expect("heartbeat")
            .expect("status");
        assert_eq!(s.sequence, last + 1);
        assert_eq!(s.instance, first.instance);
        last = s.sequence;
    }
    let period = t0.elapsed().as_secs_f64() / 10.0;
    assert!((0.05..0.2).contains(&period), "heartbeat every {period} s");

    let client = peer
        .client::<RunEpisode>("/worker_a/run_episode")
        .expect("client");
    peer.wait_for_service(&client, WAIT).await.expect("service");
    let model = RobotModel::load_by_name("morf").expect("morf");
    let policy = Policy::load_for(gait::reference_gait_path(&model), &model.spec).expect("policy");
    let settings_yaml = "episode: { duration_s: 0.5, settle_s: 0.1 }\n";
    let response = tokio::time::timeout(
        WAIT,
        client.async_call_service(RunEpisodeRequest {
            policy: policy_to_msg("rollout_3", &policy),
            seed: 11,
            duration_s: 0.0,
            settings_yaml: settings_yaml.into(),
        }),
    )
    .await
    .expect("in time")
    .expect("answered");
    assert!(response.success, "{response:?}");
    assert_eq!(
        (
            response.robot.as_str(),
            response.policy_name.as_str(),
            response.seed
        ),
        ("morf", "rollout_3", 11)
    );
    let local = RolloutSettings::from_yaml(settings_yaml)
        .unwrap()
        .run(&model, &policy, 11)
        .unwrap();
    assert_eq!(
        response.return_value.to_bits(),
        local.score.return_value.to_bits()
    );

    // No live simulation: nothing on /clock or /joint_states.
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert!(clock.take().ok().flatten().is_none(), "no /clock");
    assert!(states.take().ok().flatten().is_none(), "no joint_states");
    assert!(
        peer.wait_for_publisher(&clock, Duration::from_millis(300))
            .await
            .is_err(),
        "nobody publishes /clock"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_robot_list_is_a_clear_error() {
    let domain = private_domain_id(40);
    let err =
        sim_bridge::worker::start(node("worker_b", domain, &["-p", "robots:=[nope]"])).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("robots") && text.contains("nope"), "{text}");
}
