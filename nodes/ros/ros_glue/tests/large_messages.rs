//! 1 MB samples between a Rust node and Eclipse Cyclone DDS (PyPI `cyclonedds`), both
//! directions, on a topic and through a service, compared byte for byte; after a large
//! call the same client's small calls are answered.
//!
//! A sample this large is sent as DATA_FRAG submessages. rustdds 0.15.1 wrote the inline
//! QoS of a DATA_FRAG (a service reply carries the related sample identity there) with a
//! one-byte tag in front, one byte more than the submessage header announced: Cyclone
//! dropped every fragment as malformed, and the reliable reply stream of that client stalled
//! behind the lost sample. `patches/rustdds` fixes it (patches/README.md). Run
//! `tests/python/setup.sh` first; without the venv these tests fail.

mod common;

use std::time::{Duration, Instant};

use common::{Peer, WAIT, node};
use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    sensor_msgs::JointState,
    srv::{SwapPolicy, SwapPolicyRequest, SwapPolicyResponse},
    std_msgs::Header,
};
use futures::StreamExt;
use ros_glue::{private_domain_id, qos};
use serde_json::{Value, json};

const DOMAIN_BASE: u16 = 140;

/// 1 MiB of printable ASCII that differs from sample to sample (`seed`), so a lost, doubled
/// or shifted fragment shows in the comparison.
fn big_text(seed: u64) -> String {
    let mut x = seed.wrapping_mul(6_364_136_223_846_793_005) | 1;
    (0..1 << 20)
        .map(|_| {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            char::from(b'!' + ((x >> 33) % 94) as u8)
        })
        .collect()
}

fn state_with_frame(frame_id: String) -> JointState {
    JointState {
        header: Header {
            stamp: Time { sec: 5, nanosec: 6 },
            frame_id,
        },
        name: vec!["TC1".into()],
        position: vec![0.25],
        velocity: vec![],
        effort: vec![],
    }
}

/// Asserts `got` (a JSON string from the peer) is exactly `want`, without printing 1 MB.
fn assert_same_text(got: &Value, want: &str, what: &str) {
    let got = got
        .as_str()
        .unwrap_or_else(|| panic!("{what}: not a string"));
    assert_eq!(got.len(), want.len(), "{what}: length");
    if let Some(i) = got.bytes().zip(want.bytes()).position(|(a, b)| a != b) {
        panic!("{what}: first difference at byte {i}");
    }
}

/// A JSON file for the peer's `@file` arguments (a 1 MB argument does not fit in argv).
fn json_file(value: &Value) -> tempfile::NamedTempFile {
    let file = tempfile::NamedTempFile::new().expect("temp file");
    std::fs::write(file.path(), value.to_string()).expect("write JSON");
    file
}

fn at(file: &tempfile::NamedTempFile) -> String {
    format!("@{}", file.path().display())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_1_mb_sample_from_rust_reaches_cyclone_intact_and_the_next_one_too() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut n = node("big_pub", domain, &[]);
    let publisher = n
        .publisher::<JointState>("big_states", qos::COMMAND)
        .expect("publisher");
    let mut peer = Peer::spawn(
        domain,
        &[
            "--timeout",
            "60",
            "sub",
            "/big_states",
            "sensor_msgs/msg/JointState",
            "--count",
            "2",
        ],
    );
    peer.wait_ready(WAIT);
    n.wait_for_subscriber(&publisher, WAIT)
        .await
        .expect("Cyclone's reader matched");
    let big = big_text(1);
    publisher
        .publish(state_with_frame(big.clone()))
        .expect("publish");
    publisher
        .publish(state_with_frame("small".into()))
        .expect("publish");
    let first = peer.next_json(WAIT);
    assert_same_text(&first["sample"]["header"]["frame_id"], &big, "frame_id");
    assert_eq!(first["sample"]["position"], json!([0.25]));
    let second = peer.next_json(WAIT);
    assert_eq!(second["sample"]["header"]["frame_id"], json!("small"));
    peer.wait_success(WAIT);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_1_mb_sample_from_cyclone_reaches_rust_intact() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut n = node("big_sub", domain, &[]);
    let sub = n
        .subscription::<JointState>("big_states", qos::COMMAND)
        .expect("subscription");
    let big = big_text(2);
    let sample = json_file(&json!({
        "header": {"stamp": {"sec": 5, "nanosec": 6}, "frame_id": big},
        "name": ["TC1"],
        "position": [0.25],
    }));
    let mut peer = Peer::spawn(
        domain,
        &[
            "--timeout",
            "60",
            "pub",
            "/big_states",
            "sensor_msgs/msg/JointState",
            &at(&sample),
            "--wait-matched",
            "--count",
            "2",
            "--rate",
            "2",
            "--linger",
            "5",
        ],
    );
    peer.wait_ready(WAIT);
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    for i in 0..2 {
        let (msg, _) = tokio::time::timeout(WAIT, stream.next())
            .await
            .unwrap_or_else(|_| panic!("sample {i} from Cyclone in time"))
            .expect("stream")
            .expect("decodes");
        assert_eq!(msg, state_with_frame(big.clone()), "sample {i}");
    }
}

/// The echo server of the service tests: the reply carries the request's name back.
fn echo(name: &str) -> SwapPolicyResponse {
    SwapPolicyResponse {
        success: true,
        message: format!("{} bytes", name.len()),
        active_policy: name.to_string(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cyclone_client_gets_a_1_mb_reply_and_its_later_calls_are_answered() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut n = node("policy_manager", domain, &[]);
    n.serve::<SwapPolicy, _>("~/swap_policy", |req| echo(&req.name))
        .expect("server");
    let big = big_text(3);
    // One client: a 1 MB request (1 MB reply), then four small ones.
    let calls = json_file(&json!([
        {"name": big},
        {"name": "morf_indirect"},
        {"name": "morf_direct"},
        {"name": "morf_d_indirect"},
        {"name": "laikago_direct"},
    ]));
    let mut peer = Peer::spawn(
        domain,
        &[
            "--timeout",
            "30",
            "call",
            "/policy_manager/swap_policy",
            "cpg_rbf_msgs/srv/SwapPolicy",
            &at(&calls),
            "--resend-s",
            "5",
        ],
    );
    peer.wait_ready(WAIT);
    let first = peer.next_json(Duration::from_secs(40));
    assert_eq!(first["seq"], json!(1));
    assert_same_text(&first["response"]["active_policy"], &big, "active_policy");
    assert_eq!(
        first["response"]["message"],
        json!(format!("{} bytes", big.len()))
    );
    for (seq, name) in [
        (2, "morf_indirect"),
        (3, "morf_direct"),
        (4, "morf_d_indirect"),
        (5, "laikago_direct"),
    ] {
        let started = Instant::now();
        let reply = peer.next_json(WAIT);
        assert_eq!(reply["seq"], json!(seq), "{reply}");
        assert_eq!(reply["response"]["active_policy"], json!(name));
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "call {seq} after the large one took {:?}",
            started.elapsed()
        );
    }
    peer.wait_success(WAIT);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_rust_client_gets_a_1_mb_reply_from_a_cyclone_server_and_later_calls_too() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut peer = Peer::spawn(
        domain,
        &[
            "--timeout",
            "60",
            "serve",
            "/policy_manager/swap_policy",
            "cpg_rbf_msgs/srv/SwapPolicy",
            r#"{"success": true, "message": "cyclone"}"#,
            "--copy",
            "name:active_policy",
            // The warm-up call may be sent more than once.
            "--count",
            "20",
        ],
    );
    peer.wait_ready(WAIT);
    let mut n = node("cli", domain, &[]);
    let client = n
        .client::<SwapPolicy>("/policy_manager/swap_policy")
        .expect("client");
    // A small call with retries first: a reply Cyclone writes before its reply writer has
    // matched our reader is lost (volatile), so the calls under test start after one answer.
    let warm = ros_glue::testing::call::<SwapPolicy>(
        &n,
        &client,
        SwapPolicyRequest {
            name: "warm_up".into(),
        },
    )
    .await;
    assert_eq!(warm.active_policy, "warm_up");
    let big = big_text(4);
    let names = [
        big.as_str(),
        "morf_indirect",
        "morf_direct",
        "morf_d_indirect",
        "laikago_direct",
    ];
    for (i, name) in names.into_iter().enumerate() {
        let reply = tokio::time::timeout(
            WAIT,
            client.async_call_service(SwapPolicyRequest { name: name.into() }),
        )
        .await
        .unwrap_or_else(|_| panic!("reply {i} in time"))
        .expect("call succeeds");
        assert!(reply.success && reply.message == "cyclone", "reply {i}");
        assert_eq!(reply.active_policy.len(), name.len(), "reply {i} length");
        assert!(reply.active_policy == name, "reply {i} differs");
        let request = loop {
            let line = peer.next_json(WAIT);
            if line["request"]["name"] != json!("warm_up") {
                break line;
            }
        };
        assert_same_text(
            &request["request"]["name"],
            name,
            "request as Cyclone read it",
        );
    }
}
