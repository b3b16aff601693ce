//! cpg_rbf_controller against Eclipse Cyclone DDS (PyPI `cyclonedds`, the DDS of
//! rmw_cyclonedds_cpp): a Cyclone subscriber receives joint_trajectory with the core
//! network's values, a Cyclone `/clock` (rosgraph_msgs/Clock) drives the controller's sim
//! time, and `ros2 param set` (a Cyclone client of rcl_interfaces/srv/SetParameters)
//! retunes phi live. Run `tests/python/setup.sh` first; without the venv these tests fail.

mod common;

use common::*;
use cpg_rbf::{Encoding, LocomotionNetwork};
use ros_glue::private_domain_id;
use serde_json::{Value, json};

const DOMAIN_BASE: u16 = 140;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cyclone_subscriber_receives_joint_trajectory_with_the_core_values() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    let robot = morf();
    let policy = gentle(&robot.spec, Encoding::SemiIndirect, 51);
    let file = save(dir.path(), "gentle_semi", &policy);
    let mut ctl = start_controller(domain, &["-p", &format!("policy_file:={}", file.display())]);
    let samples: Vec<Value> = tokio::task::spawn_blocking(move || {
        let mut peer = Peer::spawn(
            domain,
            &[
                "sub",
                "/joint_trajectory",
                "trajectory_msgs/msg/JointTrajectory",
                "--count",
                "30",
            ],
        );
        peer.wait_ready(WAIT);
        (0..30)
            .map(|_| peer.next_json(WAIT)["sample"].clone())
            .collect()
    })
    .await
    .unwrap();
    ctl.assert_running().await;
    let names: Vec<&str> = robot.spec.joint_names();
    // The Cyclone subscriber joined late: find the first sample's tick in the core's
    // sequence (an exact match of 18 doubles), then every later one follows in order.
    let mut core = LocomotionNetwork::new(&robot.spec, &policy).unwrap();
    let mut want = vec![0.0; 18];
    let mut tick = 0u64;
    let mut last_tick = None;
    for (i, s) in samples.iter().enumerate() {
        assert_eq!(s["joint_names"], json!(names), "sample {i}");
        let point = &s["points"][0];
        assert_eq!(s["points"].as_array().map(Vec::len), Some(1));
        assert_eq!(
            point["time_from_start"],
            json!({"sec": 0, "nanosec": period_ns(60.0)})
        );
        let got: Vec<f64> = serde_json::from_value(point["positions"].clone()).unwrap();
        let limit = if last_tick.is_none() {
            100_000
        } else {
            tick + 20
        };
        while got != want {
            core.step(&mut want);
            tick += 1;
            assert!(
                tick <= limit,
                "sample {i} {got:?} is no tick of the core network's (from {last_tick:?})"
            );
        }
        last_tick = Some(tick);
    }
    ctl.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cyclone_clock_drives_the_controller_sim_time() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut probe = Probe::new(domain);
    let mut ctl = start_controller(domain, &["-p", "use_sim_time:=true"]);
    let peer = tokio::task::spawn_blocking(move || {
        // rosgraph_msgs/Clock from 100 s, one 1/60-s step per sample, 60 samples a second.
        clock_peer(domain, 0.0166666667, 60.0, 3000)
    })
    .await
    .unwrap();
    let first = next_matching(&mut probe.state, "a tick on sim time", |_| true).await;
    let t0 = first.header.stamp.to_nanos();
    assert!(
        (100_000_000_000..150_000_000_000).contains(&t0),
        "the tick is stamped with Cyclone's sim time (from 100 s), not the system clock: {:?}",
        first.header.stamp
    );
    let mut last = first;
    for _ in 0..20 {
        let s = next_matching(&mut probe.state, "the next tick", |_| true).await;
        let dt = s.header.stamp.to_nanos() - last.header.stamp.to_nanos();
        assert!(s.tick > last.tick, "{s:?}");
        assert!(
            dt > 0 && dt % period_ns(60.0) == 0,
            "ticks fall on whole periods of sim time: {dt} ns"
        );
        last = s;
    }
    drop(peer);
    ctl.assert_running().await;
    ctl.stop().await;
}

fn set_double(name: &str, v: f64) -> String {
    json!({"parameters": [{"name": name, "value": {"type": 3, "double_value": v}}]}).to_string()
}

async fn ros2_param_set(domain: u16, request: String) -> Value {
    tokio::task::spawn_blocking(move || {
        let mut peer = Peer::spawn(
            domain,
            &[
                "call",
                "/cpg_rbf_controller/set_parameters",
                "rcl_interfaces/srv/SetParameters",
                &request,
            ],
        );
        peer.wait_ready(WAIT);
        peer.next_json(WAIT)["response"]["results"][0].clone()
    })
    .await
    .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ros2_param_set_retunes_phi_live_and_refuses_bad_values() {
    let domain = private_domain_id(DOMAIN_BASE);
    let mut probe = Probe::new(domain);
    let mut ctl = start_controller(domain, &[]);
    let default_phi = cpg_rbf::NetworkSettings::default().phi_rad;
    let s = next_matching(&mut probe.state, "state", |_| true).await;
    assert_eq!(s.phi_rad, default_phi);
    // ros2 param set /cpg_rbf_controller phi_scale 2.0
    let r = ros2_param_set(domain, set_double("phi_scale", 2.0)).await;
    assert_eq!(r, json!({"successful": true, "reason": ""}));
    let s = next_matching(&mut probe.state, "phi doubled", |s| {
        s.phi_rad != default_phi
    })
    .await;
    assert!((s.phi_rad - 2.0 * default_phi).abs() < 1e-15, "{s:?}");
    // ros2 param set /cpg_rbf_controller phi_rad 0.05
    let r = ros2_param_set(domain, set_double("phi_rad", 0.05)).await;
    assert_eq!(r["successful"], json!(true), "{r}");
    next_matching(&mut probe.state, "phi 0.05 x 2", |s| {
        (s.phi_rad - 0.1).abs() < 1e-15
    })
    .await;
    for (name, v) in [
        ("phi_scale", 50.0),
        ("phi_rad", 2.0),
        ("phi_rad", -0.1),
        ("rate_hz", 30.0),
        ("blend_s", 99.0),
    ] {
        let r = ros2_param_set(domain, set_double(name, v)).await;
        assert_eq!(r["successful"], json!(false), "{name} = {v}: {r}");
        assert!(
            r["reason"].as_str().is_some_and(|t| t.contains(name)),
            "{r}"
        );
    }
    let s = next_matching(&mut probe.state, "state", |_| true).await;
    assert!(
        (s.phi_rad - 0.1).abs() < 1e-15,
        "refused values changed nothing: {s:?}"
    );
    ctl.assert_running().await;
    ctl.stop().await;
}
