//! policy_manager against Eclipse Cyclone DDS (PyPI `cyclonedds`, the DDS of
//! rmw_cyclonedds_cpp): a Cyclone client calls the services the way rmw_cyclonedds does
//! (rq/rr topics, 16-byte request header) and gets the right answers, a Cyclone
//! subscriber gets the latched active policy, a Cyclone publisher of servo diagnostics
//! (the hardware bridge's format) breaks a leg. Run `tests/python/setup.sh` first; without
//! the venv these tests fail.

mod common;

use std::path::Path;

use common::*;
use cpg_rbf::Policy;
use cpg_rbf_msgs::msg::LegFaults;
use ros_glue::{private_domain_id, qos};
use serde_json::{Value, json};

const DOMAIN_BASE: u16 = 40;

fn library(dir: &Path) -> Policy {
    save_library(dir, &LIBRARY)
}

/// One rmw_cyclonedds-style call; returns the response JSON.
async fn cyclone_call(domain: u16, service: &str, ty: &str, request: Value) -> Value {
    let (service, ty) = (service.to_string(), ty.to_string());
    tokio::task::spawn_blocking(move || {
        let mut peer = Peer::spawn(domain, &["call", &service, &ty, &request.to_string()]);
        peer.wait_ready(WAIT);
        peer.next_json(WAIT)["response"].clone()
    })
    .await
    .expect("peer thread")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cyclone_client_calls_swap_list_and_set_leg_fault_like_rmw_cyclonedds() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    let healthy = library(dir.path());
    let mut mgr = start_manager(
        domain,
        &["-p", &format!("policy_dir:={}", dir.path().display())],
    );

    // ros2 topic echo --qos-durability transient_local /active_policy, from Cyclone.
    let latched = tokio::task::spawn_blocking(move || {
        let mut peer = Peer::spawn(
            domain,
            &[
                "--durability",
                "transient_local",
                "--depth",
                "1",
                "sub",
                "/active_policy",
                "cpg_rbf_msgs/msg/Policy",
            ],
        );
        peer.wait_ready(WAIT);
        peer.next_json(WAIT)["sample"].clone()
    })
    .await
    .unwrap();
    assert_eq!(latched["name"], json!("morf_indirect"));
    assert_eq!(latched["robot"], json!("morf"));
    assert_eq!(latched["encoding"], json!("indirect"));
    assert_eq!(
        latched["weights"],
        json!(healthy.params()),
        "weights exactly as in the file"
    );

    let list = cyclone_call(
        domain,
        "/policy_manager/list_policies",
        "cpg_rbf_msgs/srv/ListPolicies",
        json!({}),
    )
    .await;
    assert_eq!(
        list,
        json!({
            "names": ["laikago_indirect", "morf_d_semi_indirect", "morf_indirect"],
            "robots": ["laikago", "morf_d", "morf"],
            "encodings": ["indirect", "semi_indirect", "indirect"],
            "active_policy": "morf_indirect"
        })
    );
    let swap = "cpg_rbf_msgs/srv/SwapPolicy";
    // A 100 kB name (a peer argument is at most 128 kB): refused with a short reply (quoted back, the reply was fragmented
    // by rustdds and rejected by Cyclone, and that client got no replies afterwards).
    let huge = "x".repeat(100_000);
    for (name, ok, active) in [
        (huge.as_str(), false, "morf_indirect"),
        ("nope", false, "morf_indirect"),
        ("laikago_indirect", false, "morf_indirect"),
        ("", false, "morf_indirect"),
        ("morf_d_semi_indirect", true, "morf_d_semi_indirect"),
    ] {
        let r = cyclone_call(
            domain,
            "/policy_manager/swap_policy",
            swap,
            json!({"name": name}),
        )
        .await;
        let name = policy_manager::manager::shown(name);
        assert_eq!(r["success"], json!(ok), "swap {name:?}: {r}");
        assert_eq!(r["active_policy"], json!(active), "swap {name:?}: {r}");
        assert!(
            r["message"]
                .as_str()
                .is_some_and(|m| !m.is_empty() && m.len() < 1000),
            "{r}"
        );
    }
    let fault = "cpg_rbf_msgs/srv/SetLegFault";
    for (req, ok, active) in [
        (
            json!({"legs": [], "broken": true}),
            false,
            "morf_d_semi_indirect",
        ),
        (
            json!({"legs": ["R7"], "broken": false}),
            false,
            "morf_d_semi_indirect",
        ),
        (
            json!({"legs": [""], "broken": true}),
            false,
            "morf_d_semi_indirect",
        ),
        (
            json!({"legs": ["R2"], "broken": true}),
            true,
            "morf_d_semi_indirect",
        ),
        (
            json!({"legs": ["R2"], "broken": false}),
            true,
            "morf_indirect",
        ),
    ] {
        let r = cyclone_call(domain, "/policy_manager/set_leg_fault", fault, req.clone()).await;
        assert_eq!(r["success"], json!(ok), "{req}: {r}");
        assert_eq!(r["active_policy"], json!(active), "{req}: {r}");
    }
    mgr.assert_running().await;
    mgr.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cyclone_servo_error_diagnostic_breaks_the_leg() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    library(dir.path());
    let mut probe = node("probe", domain, &[]);
    let mut faults = probe
        .subscribe_channel::<LegFaults>("leg_faults", qos::LATCHED, 100)
        .unwrap();
    let mut mgr = start_manager(
        domain,
        &["-p", &format!("policy_dir:={}", dir.path().display())],
    );
    next_matching(&mut faults, "the initial leg_faults", |f| {
        f.broken_legs.is_empty()
    })
    .await;
    // What the hardware bridge publishes on a servo overload of R2's femur (1 Hz or so).
    let status = json!({"status": [{
        "level": 2, "name": "hardware_bridge: servo 52", "message": "overload error",
        "hardware_id": "dxl:52", "values": [{"key": "joint", "value": "r2_cf"}, {"key": "error", "value": "overload"}]
    }]});
    let peer = tokio::task::spawn_blocking(move || {
        let mut peer = Peer::spawn(
            domain,
            &[
                "pub",
                "/diagnostics",
                "diagnostic_msgs/msg/DiagnosticArray",
                &status.to_string(),
                "--count",
                "100",
                "--rate",
                "10",
            ],
        );
        peer.wait_ready(WAIT);
        peer
    })
    .await
    .unwrap();
    let f = next_matching(&mut faults, "R2 broken by the servo error", |f| {
        !f.broken_legs.is_empty()
    })
    .await;
    assert_eq!(f.broken_legs, ["R2"]);
    assert_eq!(f.source, "servo_error");
    drop(peer);
    mgr.assert_running().await;
    mgr.stop().await;
}
