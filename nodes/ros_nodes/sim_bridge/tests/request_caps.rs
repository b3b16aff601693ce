//! `~/run_episode` refuses a request whose sizes are beyond their limits, at once, with a
//! failed response naming the field and the limit, and keeps serving: a policy of 100 000
//! weights, 100 000 groups, a 1 MB name; a 1 MB `settings_yaml`; a pre-run of 10^12 CPG
//! updates; a control rate of 10^9 Hz; a duration of 10^12 s; from Eclipse Cyclone DDS
//! (tests/python/cyclone_peer.py; run `bash tests/python/setup.sh` first) a 10 MB
//! `settings_yaml`. Over real DDS (loopback, a private domain) to the episode worker (the
//! same `run_episode::serve` as sim_bridge's). The Rust client's requests stay near 1 MB: from
//! rustdds to rustdds a 16 MB request took 36 s to arrive and a 10 MB one after it did not
//! arrive within 60 s (its fragment repair: "from_base_and_set: max size (256) exceeded"),
//! a transport limit, not the server's.

use std::time::{Duration, Instant};

use cpg_rbf::Policy;
use cpg_rbf_msgs::srv::{RunEpisode, RunEpisodeRequest};
use legged_sim::{RobotModel, gait};
use robot_bridge::testing::{Peer, WAIT, node};
use ros_glue::{convert::policy_to_msg, private_domain_id};
use serde_json::json;

const DOMAIN_BASE: u16 = 70;

fn reference() -> Policy {
    let model = RobotModel::load_by_name("morf").expect("morf");
    Policy::load_for(gait::reference_gait_path(&model), &model.spec).expect("policy")
}

fn good(seed: u64) -> RunEpisodeRequest {
    RunEpisodeRequest {
        policy: policy_to_msg("reference", &reference()),
        seed,
        duration_s: 0.2,
        settings_yaml: "episode: { duration_s: 0.2, settle_s: 0.05 }\n".into(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn oversized_run_episode_requests_are_refused_naming_the_field_and_the_limit() {
    let domain = private_domain_id(DOMAIN_BASE);
    let _worker = sim_bridge::worker::start(node("worker_caps", domain, &[])).expect("starts");
    let mut peer = node("trainer", domain, &[]);
    let client = peer
        .client::<RunEpisode>("/worker_caps/run_episode")
        .expect("client");
    peer.wait_for_service(&client, WAIT).await.expect("service");
    let call = |request: RunEpisodeRequest| {
        let client = &client;
        async move {
            tokio::time::timeout(Duration::from_secs(60), client.async_call_service(request))
                .await
                .expect("answered in time")
                .expect("answered")
        }
    };
    let baseline = call(good(1)).await;
    assert!(baseline.success, "{baseline:?}");

    let one_mb = "x".repeat(1 << 20);
    let mut cases: Vec<(&str, RunEpisodeRequest, &[&str])> = Vec::new();
    let mut r = good(2);
    r.policy.weights = vec![0.0; 100_000];
    cases.push((
        "100 000 weights",
        r,
        &["weights", "100000 entries", "limit 65536"],
    ));
    let mut r = good(3);
    r.policy.groups = (0..100_000).map(|i| format!("g{i}")).collect();
    cases.push(("100 000 groups", r, &["groups", "limit 64"]));
    let mut r = good(4);
    r.policy.name = one_mb.clone();
    cases.push((
        "a 1 MB policy name",
        r,
        &["name", "1048576 bytes", "limit 255"],
    ));
    let mut r = good(5);
    r.settings_yaml = one_mb.clone();
    cases.push((
        "a 1 MB settings_yaml",
        r,
        &["settings_yaml", "1048576 bytes", "limit 65536"],
    ));
    let mut r = good(6);
    r.settings_yaml = "prerun: { base: 1000000000000, spread: 0 }\n".into();
    cases.push((
        "a pre-run of 10^12 updates",
        r,
        &["prerun.base", "limit 100000"],
    ));
    let mut r = good(7);
    r.settings_yaml = "sim: { control_hz: 1.0e9 }\n".into();
    cases.push(("a control rate of 10^9 Hz", r, &["sim.control_hz", "1000"]));
    let mut r = good(8);
    r.duration_s = 1e12;
    cases.push((
        "a duration of 10^12 s",
        r,
        &["duration_s", "max_duration_s"],
    ));
    for (what, request, needles) in cases {
        let t0 = Instant::now();
        let r = call(request).await;
        let took = t0.elapsed();
        assert!(!r.success, "{what}: {r:?}");
        assert_eq!(r.termination, "error", "{what}");
        for needle in needles {
            assert!(
                r.message.contains(needle),
                "{what}: {needle:?} not in {:?}",
                r.message
            );
        }
        assert!(
            r.message.len() < 1000 && r.policy_name.len() < 100,
            "{what}: a small reply ({} + {} bytes)",
            r.message.len(),
            r.policy_name.len()
        );
        eprintln!("{what}: refused in {took:?}: {}", r.message);
    }
    // Nothing changed: the same episode again gives the same result.
    let again = call(good(1)).await;
    assert!(again.success, "{again:?}");
    assert_eq!(
        again.return_value.to_bits(),
        baseline.return_value.to_bits()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cyclone_client_with_a_10_mb_settings_yaml_is_refused_and_answered() {
    let domain = private_domain_id(DOMAIN_BASE);
    let _worker = sim_bridge::worker::start(node("worker_cyclone", domain, &[])).expect("starts");
    let policy = serde_json::to_value(policy_json(&reference())).expect("json");
    let calls = json!([
        {"policy": policy, "seed": 1, "duration_s": 0.2, "settings_yaml": "x".repeat(10 << 20)},
        {"policy": policy, "seed": 2, "duration_s": 0.2,
         "settings_yaml": "episode: { duration_s: 0.2, settle_s: 0.05 }\n"},
    ]);
    let file = tempfile::NamedTempFile::new().expect("temp file");
    std::fs::write(file.path(), calls.to_string()).expect("write");
    let arg = format!("@{}", file.path().display());
    let lines = tokio::task::spawn_blocking(move || {
        let mut peer = Peer::spawn(
            domain,
            &[
                "--timeout",
                "60",
                "call",
                "/worker_cyclone/run_episode",
                "cpg_rbf_msgs/srv/RunEpisode",
                &arg,
                "--resend-s",
                "10",
            ],
        );
        peer.wait_ready(WAIT);
        let lines = [
            peer.next_json(Duration::from_secs(60)),
            peer.next_json(Duration::from_secs(60)),
        ];
        peer.wait_success(WAIT);
        lines
    })
    .await
    .expect("peer");
    let refused = &lines[0]["response"];
    assert_eq!(refused["success"], json!(false), "{refused}");
    let message = refused["message"].as_str().expect("message");
    assert!(
        message.contains("settings_yaml") && message.contains("limit 65536"),
        "{message}"
    );
    let ran = &lines[1]["response"];
    assert_eq!(ran["success"], json!(true), "{ran}");
    assert_eq!(ran["seed"], json!(2));
}

/// The policy message as the peer's JSON (field names of cpg_rbf_msgs/msg/Policy).
fn policy_json(p: &Policy) -> serde_json::Value {
    let m = policy_to_msg("reference", p);
    json!({
        "name": m.name, "robot": m.robot, "controller": m.controller, "encoding": m.encoding,
        "alpha": m.alpha, "phi_rad": m.phi_rad, "rate_hz": m.rate_hz,
        "rbf_kernels": m.rbf_kernels, "rbf_variance": m.rbf_variance,
        "output_map": m.output_map, "max_excursion_rad": m.max_excursion_rad,
        "groups": m.groups, "joint_roles": m.joint_roles, "weights": m.weights,
        "seed": m.seed, "iteration": m.iteration, "return_value": m.return_value,
    })
}
