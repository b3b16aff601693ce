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

/// Two callers of one worker (two trainers on one pool) are served in turn: a caller with
/// one request waiting goes next, not after the 8 another one sent before it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flooded_worker_serves_another_caller_in_turn() {
    let domain = private_domain_id(40);
    let _worker =
        sim_bridge::worker::start(node("worker_f", domain, &["-p", "capacity:=1"])).unwrap();
    let mut peer = node("trainers", domain, &[]);
    let flood = peer.client::<RunEpisode>("/worker_f/run_episode").unwrap();
    let other = peer.client::<RunEpisode>("/worker_f/run_episode").unwrap();
    for c in [&flood, &other] {
        peer.wait_for_service(c, WAIT).await.expect("service");
    }
    let model = RobotModel::load_by_name("morf").expect("morf");
    let policy = Policy::load_for(gait::reference_gait_path(&model), &model.spec).expect("policy");
    let request = |name: &str, seed: u64| RunEpisodeRequest {
        policy: policy_to_msg(name, &policy),
        seed,
        duration_s: 0.0,
        // Longer than the 150 ms below (~0.3 s of wall here).
        settings_yaml: "episode: { duration_s: 15.0, settle_s: 0.1 }\n".into(),
    };
    let floods = 8;
    let mut sent = std::collections::BTreeSet::new();
    for k in 0..floods {
        sent.insert(flood.async_send_request(request("flood", k)).await.unwrap());
    }
    // Each client reads every reply of the service: its own are those it sent.
    let mut order = Vec::new();
    let take = |sent: &mut std::collections::BTreeSet<_>, order: &mut Vec<String>| {
        let mut any = false;
        for c in [&flood, &other] {
            while let Some((id, r)) = c.receive_response().unwrap() {
                if sent.remove(&id) {
                    assert!(r.success, "{r:?}");
                    order.push(r.policy_name.clone());
                    any = true;
                }
            }
        }
        any
    };
    // The flood is at the worker (one running, the rest waiting) before the other asks.
    tokio::time::sleep(Duration::from_millis(150)).await;
    take(&mut sent, &mut order);
    let before = order.len();
    sent.insert(
        other
            .async_send_request(request("other", 100))
            .await
            .unwrap(),
    );
    let start = Instant::now();
    while order.len() < floods as usize + 1 {
        assert!(start.elapsed() < 4 * WAIT, "answers so far {order:?}");
        if !take(&mut sent, &mut order) {
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
    }
    let between = order.iter().position(|n| n == "other").unwrap() - before;
    println!("answers in order: {order:?}; {before} before the other asked");
    assert!(
        before + 4 <= floods as usize,
        "the flood was still waiting: {order:?}"
    );
    // First come first served would answer every flood request first (8 - before, 4 or
    // more); in turn the other waits for the episode running when it came and for the
    // flood's turn, which was queued before it (2; 3 if an episode ended as it was sent).
    assert!(
        between <= 3,
        "{between} flood answers came between the other's request and its answer: {order:?}"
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
