//! Log records reach `/rosout` as rcl_interfaces/msg/Log, as `ros2 topic echo /rosout`
//! shows them (a Cyclone peer subscribes). Its own test binary: the process-wide logger
//! sends to the latest node only.

mod common;

use std::time::{Duration, Instant};

use common::{Peer, WAIT, node};
use ros_glue::private_domain_id;
use serde_json::json;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn log_records_are_published_on_rosout() {
    let domain = private_domain_id(200);
    let n = node("chatty", domain, &[]);
    let mut peer = Peer::spawn(
        domain,
        &[
            "--reliability",
            "reliable",
            "sub",
            "/rosout",
            "rcl_interfaces/msg/Log",
            "--count",
            "1000",
        ],
    );
    peer.wait_ready(WAIT);
    let deadline = Instant::now() + WAIT;
    let marker = format!("gait phase {}", std::process::id());
    loop {
        log::warn!("{marker}");
        while let Some(v) = peer.try_json(Duration::from_millis(100)) {
            let m = &v["sample"];
            if m["msg"] == json!(marker) {
                assert_eq!(m["level"], json!(30), "WARN is rcl level 30: {m}");
                assert_eq!(m["name"], json!("chatty"), "{m}");
                assert!(m["line"].as_u64().is_some_and(|l| l > 0), "{m}");
                drop(n);
                return;
            }
        }
        assert!(
            Instant::now() < deadline,
            "no rosout record within {WAIT:?}"
        );
    }
}
