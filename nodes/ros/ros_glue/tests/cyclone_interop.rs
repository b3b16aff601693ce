//! The glue against Eclipse Cyclone DDS (PyPI `cyclonedds`), the DDS of rmw_cyclonedds_cpp:
//! a Cyclone peer that maps names, types and services the way ROS 2 does, with its message
//! types built from the repository's .msg/.srv files. Run `tests/python/setup.sh` first;
//! without the venv these tests fail.

mod common;

use std::time::{Duration, Instant};

use common::{Peer, WAIT, clock_peer, node, reply_reader_matches, sensor_peer};
use cpg_rbf_msgs::{
    builtin_interfaces::{Duration as RosDuration, Time},
    sensor_msgs::JointState,
    srv::{SwapPolicy, SwapPolicyResponse},
    std_msgs::Header,
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use futures::StreamExt;
use ros_glue::{ParamValue, private_domain_id, qos, send_reply};
use serde_json::{Value, json};

const DOMAIN_BASE: u16 = 100;

fn joint_state() -> JointState {
    JointState {
        header: Header {
            stamp: Time {
                sec: 12,
                nanosec: 345_678_901,
            },
            frame_id: "base_link".into(),
        },
        name: vec!["TC1".into(), "CF1".into(), "FT1".into()],
        position: vec![0.1, -0.25, 1.5],
        velocity: vec![0.0, 1.0e-3, -2.0],
        effort: vec![],
    }
}

fn trajectory() -> JointTrajectory {
    JointTrajectory {
        header: Header {
            stamp: Time { sec: 7, nanosec: 8 },
            frame_id: String::new(),
        },
        joint_names: (0..18).map(|i| format!("j{i}")).collect(),
        points: vec![JointTrajectoryPoint {
            positions: (0..18).map(|i| f64::from(i) * 0.01 - 0.05).collect(),
            velocities: vec![0.5; 18],
            accelerations: vec![],
            effort: vec![],
            time_from_start: RosDuration {
                sec: 0,
                nanosec: 16_666_667,
            },
        }],
    }
}

/// Publishes `msg` every 50 ms until the peer prints a sample; returns it.
fn publish_until_received<M: cpg_rbf_msgs::RosMessage>(
    publisher: &ros_glue::ros2_client::Publisher<M>,
    msg: &M,
    peer: &mut Peer,
) -> Value {
    let deadline = Instant::now() + WAIT;
    loop {
        publisher.publish(msg.clone()).expect("publish");
        if let Some(v) = peer.try_json(Duration::from_millis(50)) {
            return v["sample"].clone();
        }
        assert!(
            Instant::now() < deadline,
            "Cyclone received nothing within {WAIT:?}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cyclone_receives_joint_states_and_trajectories_with_the_right_values() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut n = node("pub_node", domain, &["-r", "__ns:=/robot"]);
    let states = n
        .publisher::<JointState>("joint_states", qos::SENSOR)
        .expect("publisher");
    let commands = n
        .publisher::<JointTrajectory>("joint_trajectory", qos::COMMAND)
        .expect("publisher");

    // Relative names resolve in the node's namespace: /robot/joint_states.
    let mut sub_states = sensor_peer(
        domain,
        &["sub", "/robot/joint_states", "sensor_msgs/msg/JointState"],
    );
    sub_states.wait_ready(WAIT);
    let got = publish_until_received(&states, &joint_state(), &mut sub_states);
    assert_eq!(
        got,
        json!({
            "header": {"stamp": {"sec": 12, "nanosec": 345678901}, "frame_id": "base_link"},
            "name": ["TC1", "CF1", "FT1"],
            "position": [0.1, -0.25, 1.5],
            "velocity": [0.0, 0.001, -2.0],
            "effort": []
        }),
        "JointState as Cyclone decoded it"
    );

    let mut sub_cmd = Peer::spawn(
        domain,
        &[
            "sub",
            "/robot/joint_trajectory",
            "trajectory_msgs/msg/JointTrajectory",
        ],
    );
    sub_cmd.wait_ready(WAIT);
    let got = publish_until_received(&commands, &trajectory(), &mut sub_cmd);
    let want = trajectory();
    assert_eq!(got["joint_names"], json!(want.joint_names));
    assert_eq!(got["header"]["stamp"], json!({"sec": 7, "nanosec": 8}));
    let point = &got["points"][0];
    assert_eq!(point["positions"], json!(want.points[0].positions));
    assert_eq!(point["velocities"], json!(want.points[0].velocities));
    assert_eq!(point["accelerations"], json!([]));
    assert_eq!(
        point["time_from_start"],
        json!({"sec": 0, "nanosec": 16666667})
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rust_receives_what_cyclone_publishes() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut n = node("sub_node", domain, &[]);
    let sub = n
        .subscription::<JointState>("joint_states", qos::SENSOR)
        .expect("subscription");
    let mut peer = sensor_peer(
        domain,
        &[
            "pub",
            "/joint_states",
            "sensor_msgs/msg/JointState",
            r#"{"header": {"stamp": {"sec": 3, "nanosec": 4}, "frame_id": "f"}, "name": ["a", "b"], "position": [1.5, -2.5]}"#,
            "--count",
            "400",
            "--rate",
            "20",
        ],
    );
    peer.wait_ready(WAIT);
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    let (msg, _) = tokio::time::timeout(WAIT, stream.next())
        .await
        .expect("a JointState from Cyclone in time")
        .expect("stream")
        .expect("decodes");
    assert_eq!(msg.header.stamp, Time { sec: 3, nanosec: 4 });
    assert_eq!(msg.name, ["a", "b"]);
    assert_eq!(msg.position, [1.5, -2.5]);
    assert!(msg.velocity.is_empty() && msg.effort.is_empty());
}

/// A SwapPolicy echo server: accepts names starting with `morf`, refuses others.
fn answer(name: &str) -> SwapPolicyResponse {
    if name.starts_with("morf") {
        SwapPolicyResponse {
            success: true,
            message: format!("now running {name}"),
            active_policy: name.to_string(),
        }
    } else {
        SwapPolicyResponse {
            success: false,
            message: format!("unknown policy {name}"),
            active_policy: "morf_indirect".into(),
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cyclone_client_calls_a_rust_service_the_rmw_cyclonedds_way() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut n = node("policy_manager", domain, &[]);
    let server = n.server::<SwapPolicy>("~/swap_policy").expect("server");
    let serving = tokio::spawn(async move {
        let requests = server.receive_request_stream();
        futures::pin_mut!(requests);
        while let Some(Ok((id, req))) = requests.next().await {
            // The Cyclone caller's reply reader is recognised (else every reply would wait
            // out REPLY_MATCH_WAIT).
            assert!(reply_reader_matches(&server, &id).await, "{id:?}");
            send_reply(&server, id, answer(&req.name), "swap_policy").await;
        }
    });

    for (name, want) in [("morf_d_semi_indirect", true), ("laikago_direct", false)] {
        let request = json!({ "name": name }).to_string();
        let mut peer = Peer::spawn(
            domain,
            &[
                "call",
                "/policy_manager/swap_policy",
                "cpg_rbf_msgs/srv/SwapPolicy",
                &request,
                "--count",
                "2",
            ],
        );
        peer.wait_ready(WAIT);
        for seq in 1..=2 {
            let reply = peer.next_json(WAIT);
            assert_eq!(reply["seq"], json!(seq), "replies match their requests");
            let expect = answer(name);
            assert_eq!(reply["response"]["success"], json!(want), "{reply}");
            assert_eq!(reply["response"]["message"], json!(expect.message));
            assert_eq!(
                reply["response"]["active_policy"],
                json!(expect.active_policy)
            );
        }
        peer.wait_success(WAIT);
    }
    serving.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cyclone_clock_drives_the_node_sim_time() {
    let domain = private_domain_id(DOMAIN_BASE);
    let n = node("sim_timed", domain, &["-p", "use_sim_time:=true"]);
    assert!(n.clock().is_simulated());
    assert_eq!(n.clock().try_now(), None, "no time before the first /clock");
    let _peer = clock_peer(domain, 0.01, 100.0, 6000);
    let first = n
        .clock()
        .wait_for_time(WAIT)
        .await
        .expect("a /clock from Cyclone");
    assert!(
        (100.0..160.0).contains(&first.as_secs_f64()),
        "sim time {first:?} comes from the peer (starts at 100 s), not the system clock"
    );
    // Sim time advances with the peer: wait for 0.5 simulated seconds more.
    let later = Time::from_nanos(first.to_nanos() + 500_000_000);
    tokio::time::timeout(WAIT, n.clock().wait_until(later))
        .await
        .expect("sim time advanced in time")
        .expect("clock alive");
    assert!(n.clock().now() >= later);
}

fn set_param_request(name: &str, ptype: u8, value: Value) -> String {
    let field = match ptype {
        1 => "bool_value",
        2 => "integer_value",
        3 => "double_value",
        4 => "string_value",
        _ => "double_array_value",
    };
    json!({"parameters": [{"name": name, "value": {"type": ptype, field: value}}]}).to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ros2_param_services_work_for_a_cyclone_client() {
    let domain = private_domain_id(DOMAIN_BASE);
    let n = node("tunable", domain, &["-p", "phi_rad:=0.03"]);
    let phi: f64 = n
        .params()
        .declare("phi_rad", 0.01, "CPG phi in rad per update")
        .range(0.0, 0.2)
        .get()
        .expect("declare");
    assert_eq!(phi, 0.03, "-p overrides the default");
    n.params().check_all_used().expect("every -p is declared");
    let mut changes = n.params().subscribe();

    // ros2 param list /tunable
    let mut peer = Peer::spawn(
        domain,
        &[
            "call",
            "/tunable/list_parameters",
            "rcl_interfaces/srv/ListParameters",
            "{}",
        ],
    );
    peer.wait_ready(WAIT);
    let names = peer.next_json(WAIT)["response"]["result"]["names"].clone();
    for want in [
        "phi_rad",
        "use_sim_time",
        "service_mapping",
        "dds_interfaces",
    ] {
        assert!(
            names.as_array().is_some_and(|a| a.contains(&json!(want))),
            "{want} listed in {names}"
        );
    }

    // ros2 param set /tunable phi_rad 0.05 -> accepted
    let mut peer = Peer::spawn(
        domain,
        &[
            "call",
            "/tunable/set_parameters",
            "rcl_interfaces/srv/SetParameters",
            &set_param_request("phi_rad", 3, json!(0.05)),
        ],
    );
    peer.wait_ready(WAIT);
    let results = peer.next_json(WAIT)["response"]["results"].clone();
    assert_eq!(results, json!([{"successful": true, "reason": ""}]));
    let change = tokio::time::timeout(WAIT, changes.recv())
        .await
        .expect("change in time")
        .expect("change");
    assert_eq!(change.value, ParamValue::Double(0.05));

    // Out of range, wrong type, read-only: refused with a reason, value unchanged.
    for (name, ptype, value) in [
        ("phi_rad", 3, json!(0.9)),
        ("phi_rad", 4, json!("fast")),
        ("use_sim_time", 1, json!(true)),
    ] {
        let mut peer = Peer::spawn(
            domain,
            &[
                "call",
                "/tunable/set_parameters",
                "rcl_interfaces/srv/SetParameters",
                &set_param_request(name, ptype, value),
            ],
        );
        peer.wait_ready(WAIT);
        let result = peer.next_json(WAIT)["response"]["results"][0].clone();
        assert_eq!(result["successful"], json!(false), "{name}: {result}");
        assert!(
            result["reason"].as_str().is_some_and(|r| r.contains(name)),
            "the reason names the parameter: {result}"
        );
    }
    assert_eq!(n.params().get::<f64>("phi_rad").expect("get"), 0.05);

    // ros2 param get /tunable phi_rad
    let mut peer = Peer::spawn(
        domain,
        &[
            "call",
            "/tunable/get_parameters",
            "rcl_interfaces/srv/GetParameters",
            r#"{"names": ["phi_rad", "nope"]}"#,
        ],
    );
    peer.wait_ready(WAIT);
    let values = peer.next_json(WAIT)["response"]["values"].clone();
    assert_eq!(values[0]["type"], json!(3));
    assert_eq!(values[0]["double_value"], json!(0.05));
    assert_eq!(
        values[1]["type"],
        json!(0),
        "unknown parameters are NOT_SET"
    );

    // ros2 param describe /tunable phi_rad
    let mut peer = Peer::spawn(
        domain,
        &[
            "call",
            "/tunable/describe_parameters",
            "rcl_interfaces/srv/DescribeParameters",
            r#"{"names": ["phi_rad"]}"#,
        ],
    );
    peer.wait_ready(WAIT);
    let d = peer.next_json(WAIT)["response"]["descriptors"][0].clone();
    assert_eq!(d["name"], json!("phi_rad"));
    assert_eq!(d["description"], json!("CPG phi in rad per update"));
    assert_eq!(d["floating_point_range"][0]["to_value"], json!(0.2));
}
