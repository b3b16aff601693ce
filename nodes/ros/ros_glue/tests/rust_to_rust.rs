//! Two glue nodes (two DDS participants) over real DDS on loopback, on a private domain:
//! topics with each QoS profile, remaps, services with both service mappings, parameters
//! from files and the command line.

mod common;

use std::{io::Write, time::Duration};

use common::{WAIT, node, reply_reader_matches};
use cpg_rbf_msgs::{
    msg::Policy,
    srv::{SwapPolicy, SwapPolicyRequest, SwapPolicyResponse},
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use futures::StreamExt;
use ros_glue::{
    GlueError, RosArgs, RosNode, private_domain_id, qos,
    ros2_client::{Client, Subscription},
    send_reply,
};

const DOMAIN_BASE: u16 = 0;

async fn first<M: cpg_rbf_msgs::RosMessage>(sub: &Subscription<M>) -> M {
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    tokio::time::timeout(WAIT, stream.next())
        .await
        .expect("a sample in time")
        .expect("stream open")
        .expect("sample decodes")
        .0
}

fn trajectory(tag: f64) -> JointTrajectory {
    JointTrajectory {
        joint_names: vec!["TC1".into(), "CF1".into()],
        points: vec![JointTrajectoryPoint {
            positions: vec![tag, -tag],
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// `from` publishes `trajectory(tag)` on its `joint_trajectory` (as it resolves the name),
/// `to` subscribed to `topic` receives it unchanged.
async fn sent_and_received(from: &mut RosNode, to: &mut RosNode, topic: &str, tag: f64) {
    let publisher = from
        .publisher::<JointTrajectory>("joint_trajectory", qos::COMMAND)
        .expect("publisher");
    let sub = to
        .subscription::<JointTrajectory>(topic, qos::COMMAND)
        .expect("subscription");
    from.wait_for_subscriber(&publisher, WAIT)
        .await
        .unwrap_or_else(|e| panic!("matched on {topic}: {e}"));
    publisher.publish(trajectory(tag)).expect("publish");
    assert_eq!(first(&sub).await, trajectory(tag));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reliable_topic_carries_a_joint_trajectory() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut a = node("controller", domain, &[]);
    let mut b = node("sim_bridge", domain, &[]);
    sent_and_received(&mut a, &mut b, "/joint_trajectory", 0.25).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn latched_policy_reaches_a_late_subscriber() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut manager = node("policy_manager", domain, &[]);
    let publisher = manager
        .publisher::<Policy>("active_policy", qos::LATCHED)
        .expect("publisher");
    let policy = Policy {
        name: "morf_indirect".into(),
        encoding: Policy::ENCODING_INDIRECT.into(),
        weights: vec![0.5; 60],
        ..Default::default()
    };
    publisher
        .publish(policy.clone())
        .expect("publish before anyone listens");
    // A subscriber that starts later still gets the last policy (transient local).
    tokio::time::sleep(Duration::from_millis(200)).await;
    let mut controller = node("controller", domain, &[]);
    let sub = controller
        .subscription::<Policy>("active_policy", qos::LATCHED)
        .expect("subscription");
    assert_eq!(first(&sub).await, policy);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn remap_moves_a_topic() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut a = node(
        "controller",
        domain,
        &["-r", "__ns:=/robot", "-r", "joint_trajectory:=/sim/cmd"],
    );
    assert_eq!(a.resolve("joint_trajectory").expect("resolve"), "/sim/cmd");
    assert_eq!(
        a.resolve("~/state").expect("resolve"),
        "/robot/controller/state"
    );
    let mut b = node("listener", domain, &[]);
    sent_and_received(&mut a, &mut b, "/sim/cmd", 1.0).await;
}

/// A client of `/policy_manager/swap_policy` on `node`, once it has found the service.
async fn swap_policy_client(node: &mut RosNode) -> Client<SwapPolicyRequest, SwapPolicyResponse> {
    let client = node
        .client::<SwapPolicy>("/policy_manager/swap_policy")
        .expect("client");
    node.wait_for_service(&client, WAIT)
        .await
        .expect("service found");
    client
}

/// Serves `~/swap_policy` on `node` with `answer` until the task is aborted. With
/// `check_match`, every reply first asserts that the client's reply reader is matched
/// (the service mapping in use found it).
fn serve_swap_policy(
    node: &mut RosNode,
    check_match: bool,
    answer: impl Fn(SwapPolicyRequest) -> SwapPolicyResponse + Send + 'static,
) -> tokio::task::JoinHandle<()> {
    let server = node.server::<SwapPolicy>("~/swap_policy").expect("server");
    tokio::spawn(async move {
        let requests = server.receive_request_stream();
        futures::pin_mut!(requests);
        while let Some(Ok((id, req))) = requests.next().await {
            if check_match {
                assert!(reply_reader_matches(&server, &id).await, "{id:?}");
            }
            send_reply(&server, id, answer(req), "swap_policy").await;
        }
    })
}

async fn swap_round_trip(mapping: &str) {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut server_node = node(
        "policy_manager",
        domain,
        &["-p", &format!("service_mapping:={mapping}")],
    );
    let mut client_node = node(
        "cli",
        domain,
        &["-p", &format!("service_mapping:={mapping}")],
    );
    assert_eq!(server_node.service_mapping(), client_node.service_mapping());
    let serving = serve_swap_policy(&mut server_node, true, |req| SwapPolicyResponse {
        success: req.name == "morf_indirect",
        message: format!("asked for {}", req.name),
        active_policy: "morf_indirect".into(),
    });
    let client = swap_policy_client(&mut client_node).await;
    for (name, ok) in [("morf_indirect", true), ("bogus", false)] {
        let reply = tokio::time::timeout(
            WAIT,
            client.async_call_service(SwapPolicyRequest { name: name.into() }),
        )
        .await
        .expect("reply in time")
        .expect("call succeeds");
        assert_eq!(reply.success, ok, "{mapping}: {reply:?}");
        assert_eq!(reply.message, format!("asked for {name}"));
    }
    serving.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn service_round_trip_with_the_cyclone_mapping() {
    swap_round_trip("cyclone").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn service_round_trip_with_the_fast_dds_mapping() {
    swap_round_trip("fastdds").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn params_files_and_cli_set_parameters_with_precedence() {
    let dir = tempfile::tempdir().expect("tempdir");
    let common = dir.path().join("common.yaml");
    let specific = dir.path().join("controller.yaml");
    std::fs::File::create(&common)
        .and_then(|mut f| {
            f.write_all(
                b"/**:\n  ros__parameters:\n    rate_hz: 50\n    gait:\n      phi_rad: 0.02\n",
            )
        })
        .expect("write");
    std::fs::File::create(&specific)
        .and_then(|mut f| f.write_all(b"/robot/controller:\n  ros__parameters:\n    gait:\n      phi_rad: 0.04\n    joints: [TC1, CF1]\n"))
        .expect("write");
    let domain = private_domain_id(DOMAIN_BASE);
    let n = node(
        "controller",
        domain,
        &[
            "-r",
            "__ns:=/robot",
            "--params-file",
            common.to_str().expect("utf8"),
            "--params-file",
            specific.to_str().expect("utf8"),
            "-p",
            "rate_hz:=60",
        ],
    );
    let p = n.params();
    let rate: f64 = p.declare("rate_hz", 30.0, "Hz").get().expect("rate");
    let phi: f64 = p.declare("gait.phi_rad", 0.01, "rad").get().expect("phi");
    let joints: Vec<String> = p.declare("joints", vec![], "names").get().expect("joints");
    let kernels: u32 = p.declare("kernels", 20u32, "count").get().expect("default");
    p.check_all_used().expect("all used");
    assert_eq!((rate, phi, kernels), (60.0, 0.04, 20));
    assert_eq!(joints, ["TC1", "CF1"]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_parameter_values_are_errors_naming_parameter_and_source() {
    let domain = private_domain_id(DOMAIN_BASE);
    let n = node(
        "controller",
        domain,
        &["-p", "rate_hz:=fast", "-p", "typo:=1"],
    );
    let err = n
        .params()
        .declare("rate_hz", 60.0, "Hz")
        .get()
        .expect_err("string for a double");
    assert!(
        matches!(&err, GlueError::BadParam { name, .. } if name == "rate_hz"),
        "{err}"
    );
    assert!(err.to_string().contains("-p on the command line"), "{err}");
    let err = n.params().check_all_used().expect_err("typo");
    assert!(
        matches!(&err, GlueError::UnusedParams { given, .. } if given.len() == 2),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("`typo` (from -p on the command line)"),
        "{err}"
    );

    // A malformed command line is refused before any DDS entity exists.
    let err = RosArgs::parse(["x", "--ros-args", "-p", "novalue"]).expect_err("no :=");
    assert!(err.to_string().contains("novalue"), "{err}");
    let err = RosNode::builder("9bad")
        .args(RosArgs::default())
        .domain_id(domain)
        .build()
        .expect_err("invalid node name");
    assert!(matches!(err, GlueError::BadName { .. }), "{err}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn serve_and_subscribe_channel_helpers() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut server_node = node("policy_manager", domain, &[]);
    let mut client_node = node("controller", domain, &[]);
    server_node
        .serve::<SwapPolicy, _>("~/swap_policy", |req| SwapPolicyResponse {
            success: true,
            message: String::new(),
            active_policy: req.name,
        })
        .expect("serve");
    let client = swap_policy_client(&mut client_node).await;
    let reply = tokio::time::timeout(
        WAIT,
        client.async_call_service(SwapPolicyRequest {
            name: "morf_d".into(),
        }),
    )
    .await
    .expect("in time")
    .expect("reply");
    assert_eq!(reply.active_policy, "morf_d");

    let publisher = server_node
        .publisher::<JointTrajectory>("joint_trajectory", qos::COMMAND)
        .expect("publisher");
    let mut rx = client_node
        .subscribe_channel::<JointTrajectory>("joint_trajectory", qos::COMMAND, 4)
        .expect("channel");
    server_node
        .wait_for_subscriber(&publisher, WAIT)
        .await
        .expect("matched");
    publisher.publish(trajectory(0.5)).expect("publish");
    let got = tokio::time::timeout(WAIT, rx.recv())
        .await
        .expect("in time");
    assert_eq!(got, Some(trajectory(0.5)));
}

/// A channel subscription ends with its receiver: its DDS reader goes at once, not at the
/// publisher's next sample (pibb_trainer subscribes `/episode_workers` once per goal;
/// before, every goal's reader stayed until a worker's next status, and for ever with no
/// worker left).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dropped_channel_receiver_removes_its_reader() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut a = node("episode_worker", domain, &[]);
    let mut b = node("pibb_trainer", domain, &[]);
    let publisher = a
        .publisher::<JointTrajectory>("status", qos::LATCHED)
        .expect("publisher");
    let count = |a: &mut RosNode| publisher.get_subscription_count(a.ros2_node());
    for goal in 1..=3 {
        let rx = b
            .subscribe_channel::<JointTrajectory>("/status", qos::LATCHED, 4)
            .expect("channel");
        a.wait_for_subscriber(&publisher, WAIT)
            .await
            .expect("matched");
        assert_eq!(count(&mut a), 1, "goal {goal}: one reader");
        drop(rx);
        // No sample is published: the reader must go without one.
        let start = std::time::Instant::now();
        while count(&mut a) != 0 {
            assert!(
                start.elapsed() < WAIT,
                "goal {goal}: the dropped receiver's reader is still matched"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
}

/// A client that has just found the service calls at once: its reply reader may not be
/// matched by the server's reply writer yet, and a reliable volatile writer drops a reply
/// written before the match. The server waits for the match (`send_reply`), so the first
/// call of every fresh client is answered.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_first_call_of_every_fresh_client_is_answered() {
    const CLIENTS: usize = 16;
    let domain = private_domain_id(DOMAIN_BASE);
    let mut server_node = node("policy_manager", domain, &[]);
    let serving = serve_swap_policy(&mut server_node, false, |req| SwapPolicyResponse {
        success: true,
        message: req.name,
        active_policy: String::new(),
    });
    let mut unanswered = Vec::new();
    for i in 0..CLIENTS {
        let mut client_node = node(&format!("cli{i}"), domain, &[]);
        let client = swap_policy_client(&mut client_node).await;
        let name = format!("call {i}");
        let reply = tokio::time::timeout(
            Duration::from_secs(5),
            client.async_call_service(SwapPolicyRequest { name: name.clone() }),
        )
        .await;
        match reply {
            Ok(Ok(r)) => assert_eq!(r.message, name),
            _ => unanswered.push(i),
        }
    }
    serving.abort();
    assert!(
        unanswered.is_empty(),
        "first calls never answered: {unanswered:?}"
    );
}
