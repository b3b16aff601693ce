//! sim_bridge against Eclipse Cyclone DDS (tests/python/cyclone_peer.py, the way
//! rmw_cyclonedds_cpp maps topics and services): a Cyclone subscriber receives
//! joint_states with the right names and positions; a Cyclone client calls
//! set_leg_broken and reset and gets the right answers. Needs `bash tests/python/setup.sh`.

use cpg_rbf_msgs::diagnostic_msgs::DiagnosticArray;
use futures::StreamExt;
use legged_sim::RobotModel;
use robot_bridge::testing::{Peer, WAIT, node, sensor_peer};
use ros_glue::{private_domain_id, qos};
use serde_json::Value;

const DOMAIN_BASE: u16 = 60;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cyclone_subscriber_receives_joint_states_with_the_right_values() {
    let domain = private_domain_id(DOMAIN_BASE);
    let running = sim_bridge::start(node("sim_bridge", domain, &[]), false).expect("starts");
    let mut peer = sensor_peer(
        domain,
        &[
            "sub",
            "/joint_states",
            "sensor_msgs/msg/JointState",
            "--count",
            "30",
        ],
    );
    let samples = tokio::task::spawn_blocking(move || {
        peer.wait_ready(WAIT);
        (0..30)
            .map(|_| peer.next_json(WAIT))
            .collect::<Vec<Value>>()
    })
    .await
    .expect("peer");
    let model = RobotModel::load_by_name("morf").expect("morf");
    let names: Vec<&str> = model.spec.joint_names();
    let last = &samples.last().expect("samples")["sample"];
    let got: Vec<&str> = last["name"]
        .as_array()
        .expect("name array")
        .iter()
        .map(|v| v.as_str().expect("string"))
        .collect();
    assert_eq!(got, names, "Cyclone decodes the joint names");
    let positions: Vec<f64> = last["position"]
        .as_array()
        .expect("position array")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect();
    for ((name, p), q0) in names
        .iter()
        .zip(positions)
        .zip(model.spec.initial_pose_rad())
    {
        assert!((p - q0).abs() < 0.05, "{name}: {p} rad, initial {q0} rad");
    }
    assert_eq!(last["velocity"].as_array().map(Vec::len), Some(18));
    let stamps: Vec<i64> = samples
        .iter()
        .map(|s| {
            let t = &s["sample"]["header"]["stamp"];
            t["sec"].as_i64().expect("sec") * 1_000_000_000 + t["nanosec"].as_i64().expect("ns")
        })
        .collect();
    assert!(
        stamps.windows(2).all(|w| w[1] > w[0]),
        "stamps (sim time) increase: {stamps:?}"
    );
    running.stop().await.expect("stop");
}

fn cyclone_call(domain: u16, service: &str, ty: &str, request: &str) -> Value {
    let mut peer = Peer::spawn(domain, &["--timeout", "30", "call", service, ty, request]);
    peer.wait_ready(WAIT);
    let v = peer.next_json(WAIT);
    v["response"].clone()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cyclone_client_calls_set_leg_broken_and_reset_like_rmw_cyclonedds() {
    let domain = private_domain_id(DOMAIN_BASE);
    let running = sim_bridge::start(
        node("sim_bridge", domain, &["-p", "diagnostics_period_s:=0.1"]),
        false,
    )
    .expect("starts");
    let mut listener = node("listener", domain, &[]);
    let diags = listener
        .subscription::<DiagnosticArray>("diagnostics", qos::STATE)
        .expect("diagnostics");
    let responses = tokio::task::spawn_blocking(move || {
        [
            cyclone_call(
                domain,
                "/sim_bridge/set_leg_broken",
                "cpg_rbf_msgs/srv/SetLegBroken",
                r#"{"leg": "R2", "broken": true}"#,
            ),
            cyclone_call(
                domain,
                "/sim_bridge/set_leg_broken",
                "cpg_rbf_msgs/srv/SetLegBroken",
                r#"{"leg": "middle", "broken": true}"#,
            ),
        ]
    })
    .await
    .expect("peer");
    assert_eq!(
        responses[0]["success"],
        Value::Bool(true),
        "{}",
        responses[0]
    );
    assert_eq!(
        responses[1]["success"],
        Value::Bool(false),
        "{}",
        responses[1]
    );
    assert!(
        responses[1]["message"]
            .as_str()
            .is_some_and(|m| m.contains("unknown leg `middle`")),
        "{}",
        responses[1]
    );
    let broken_legs = |a: &DiagnosticArray| {
        a.status
            .iter()
            .find(|s| s.name == "sim_bridge: loop")
            .and_then(|s| s.values.iter().find(|kv| kv.key == "broken_legs"))
            .map(|kv| kv.value.clone())
    };
    let stream = diags.async_stream();
    futures::pin_mut!(stream);
    let mut wait_for = async |want: &str| {
        tokio::time::timeout(WAIT, async {
            loop {
                let (a, _) = stream.next().await.expect("stream").expect("sample");
                if broken_legs(&a).as_deref() == Some(want) {
                    return;
                }
            }
        })
        .await
        .unwrap_or_else(|_| panic!("broken_legs never became {want:?}"))
    };
    wait_for("R2").await;
    let reset = tokio::task::spawn_blocking(move || {
        cyclone_call(domain, "/sim_bridge/reset", "std_srvs/srv/Trigger", "{}")
    })
    .await
    .expect("peer");
    assert_eq!(reset["success"], Value::Bool(true), "{reset}");
    wait_for("").await;
    running.stop().await.expect("stop");
}
