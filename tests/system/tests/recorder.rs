//! The bag_recorder executable with a real sim_bridge (paced, 60 Hz) on a private domain:
//! stopped with SIGINT it closes a valid bag that the Python `rosbags` library reads, with
//! counts at the bridge's rates; killed with SIGKILL it leaves a file that rosbags refuses
//! (no footer, no metadata.yaml), `bag_recorder info` says so, and `bag_recorder reindex`
//! recovers everything up to the last complete chunk (at most the last flush period lost).

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant, SystemTime};

use common::NodeProcess;

fn recorder_args(bag: &Path, flush_s: f64) -> Vec<String> {
    [
        "--ros-args",
        "-p",
        &format!("output:={}", bag.display()),
        "-p",
        &format!("flush_period_s:={flush_s}"),
        "-p",
        "discovery_period_s:=0.05",
    ]
    .map(String::from)
    .to_vec()
}

fn start(domain: u16, bag: &Path, flush_s: f64, logs: &Path) -> (NodeProcess, NodeProcess) {
    let recorder_args = recorder_args(bag, flush_s);
    let args: Vec<&str> = recorder_args.iter().map(String::as_str).collect();
    let recorder = NodeProcess::start(system_tests::exe("bag_recorder"), domain, &args, logs);
    let sim = NodeProcess::start(system_tests::exe("sim_bridge"), domain, &[], logs);
    (recorder, sim)
}

/// Waits until the recorder logs that it records `topic`.
fn wait_recording(recorder: &mut NodeProcess, sim: &mut NodeProcess, topic: &str) {
    let start = Instant::now();
    let want = format!("recording {topic} (");
    while !recorder.log_text().contains(&want) {
        recorder.assert_running();
        sim.assert_running();
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no `{want}` in 30 s:\n{}",
            recorder.log_text()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn bag_recorder(args: &[&str]) -> (bool, String) {
    let out = Command::new(system_tests::exe("bag_recorder"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ),
    )
}

fn unix_ns() -> u64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
}

#[test]
fn sigint_closes_a_bag_rosbags_reads_at_the_bridges_rates() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    let domain = ros_glue::private_domain_id(40);
    let (mut recorder, mut sim) = start(domain, &bag, 1.0, dir.path());
    wait_recording(&mut recorder, &mut sim, "/joint_states");
    std::thread::sleep(Duration::from_secs(4));
    recorder.signal("INT");
    let status = recorder.wait_exit(Duration::from_secs(20));
    let log = recorder.log_text();
    assert!(status.success(), "{status}:\n{log}");
    assert!(
        log.contains("SIGINT, stopping") && log.contains("messages"),
        "{log}"
    );
    // sim_bridge publishes no /tf: reported, not in the bag.
    let not_published = log
        .lines()
        .find(|l| l.contains("not published:"))
        .unwrap_or_else(|| panic!("no `not published` line:\n{log}"));
    assert!(not_published.contains("/tf"), "{not_published}");

    let r = bag_recorder::testing::rosbags(&bag);
    assert_eq!(r["ok"], true, "{r}");
    let t = r["topics"].as_object().unwrap();
    let mut names: Vec<&str> = t.keys().map(String::as_str).collect();
    names.sort();
    // sim_bridge offers leg_faults (latched) without publishing on it while no servo
    // fails: recorded, 0 messages, as `ros2 bag record` does.
    assert_eq!(
        names,
        [
            "/clock",
            "/diagnostics",
            "/imu",
            "/joint_states",
            "/leg_faults",
            "/odom"
        ],
        "{r}"
    );
    assert_eq!(t["/leg_faults"]["count"], 0);
    assert_eq!(t["/leg_faults"]["qos"][0]["durability"], "transient_local");
    for (topic, ty) in [
        ("/joint_states", "sensor_msgs/msg/JointState"),
        ("/imu", "sensor_msgs/msg/Imu"),
        ("/odom", "nav_msgs/msg/Odometry"),
        ("/clock", "rosgraph_msgs/msg/Clock"),
        ("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray"),
    ] {
        assert_eq!(t[topic]["type"], ty, "{topic}");
        assert_eq!(t[topic]["count"], t[topic]["count_meta"], "{topic}");
    }
    // 60 Hz by the bridge's stamps: one message per tick, none lost on loopback.
    for topic in ["/joint_states", "/imu", "/odom"] {
        let d = &t[topic];
        let span = d["last_stamp_s"].as_f64().unwrap() - d["first_stamp_s"].as_f64().unwrap();
        let count = d["count"].as_f64().unwrap();
        let expected = span * 60.0 + 1.0;
        assert!(
            span > 3.0 && (count - expected).abs() <= expected * 0.02 + 1.0,
            "{topic}: {count} messages over {span:.2} s of stamps, expected {expected:.0}"
        );
        assert_eq!(d["header_monotonic"], true, "{topic}");
    }
    assert_eq!(r["log_monotonic"], true);
    let (ok, info) = bag_recorder(&["info", bag.to_str().unwrap()]);
    assert!(ok, "{info}");
    assert!(
        info.contains("Topic: /joint_states | Type: sensor_msgs/msg/JointState")
            && info.contains("Storage id:        mcap"),
        "{info}"
    );
}

#[test]
fn sigkill_leaves_a_file_readable_up_to_its_last_complete_chunk_after_reindex() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    let domain = ros_glue::private_domain_id(40);
    let flush_s = 0.5;
    let (mut recorder, mut sim) = start(domain, &bag, flush_s, dir.path());
    wait_recording(&mut recorder, &mut sim, "/joint_states");
    std::thread::sleep(Duration::from_secs(4));
    let killed_ns = unix_ns();
    recorder.signal("KILL");
    recorder.wait_exit(Duration::from_secs(10));

    // What a killed recorder leaves: an MCAP file without footer, no metadata.yaml.
    assert!(!bag.join("metadata.yaml").exists());
    let file = bag.join("bag_0.mcap");
    assert!(std::fs::metadata(&file).unwrap().len() > 0);
    let r = bag_recorder::testing::rosbags(&file);
    assert_eq!(r["ok"], false, "rosbags opened a file without footer: {r}");
    assert!(
        r["error"].as_str().unwrap().contains("magic"),
        "rosbags' reason: {r}"
    );
    let r = bag_recorder::testing::rosbags(&bag);
    assert_eq!(
        r["ok"], false,
        "rosbags opened a folder without metadata: {r}"
    );
    let (ok, info) = bag_recorder(&["info", bag.to_str().unwrap()]);
    assert!(ok, "{info}");
    assert!(
        info.contains("NOT CLOSED") && info.contains("bag_recorder reindex"),
        "{info}"
    );

    let (ok, out) = bag_recorder(&["reindex", bag.to_str().unwrap()]);
    assert!(ok, "{out}");
    assert!(out.contains("recovered"), "{out}");
    let r = bag_recorder::testing::rosbags(&bag);
    assert_eq!(r["ok"], true, "{r}");
    let js = &r["topics"]["/joint_states"];
    let (first, last) = (
        js["first_ns"].as_u64().unwrap(),
        js["last_ns"].as_u64().unwrap(),
    );
    // Nothing after the kill; at most the last flush period (plus scheduling) lost.
    assert!(last <= killed_ns, "a message after the kill");
    let lost_s = (killed_ns - last) as f64 * 1e-9;
    assert!(
        lost_s <= flush_s + 0.5,
        "the last recovered message is {lost_s:.2} s before the kill (flush period {flush_s} s)"
    );
    let span = (last - first) as f64 * 1e-9;
    let count = js["count"].as_f64().unwrap();
    assert!(
        span > 2.5 && count >= span * 60.0 * 0.95,
        "{count} joint_states over {span:.2} s"
    );
    assert_eq!(js["header_monotonic"], true);
    // The recovered bag is complete: reindexing again changes nothing.
    let (ok, out) = bag_recorder(&["reindex", bag.to_str().unwrap()]);
    assert!(ok && out.contains("nothing to do"), "{out}");
    sim.assert_running();
}

#[test]
fn bad_arguments_are_refused_with_the_reason() {
    let (ok, out) = bag_recorder(&["reindex"]);
    assert!(
        !ok && out.contains("usage: bag_recorder reindex BAG_FOLDER"),
        "{out}"
    );
    let dir = tempfile::tempdir().unwrap();
    let (ok, out) = bag_recorder(&["info", dir.path().to_str().unwrap()]);
    assert!(!ok && out.contains("expected one .mcap file"), "{out}");
    let (ok, out) = bag_recorder(&["stray"]);
    assert!(!ok && out.contains("unexpected arguments"), "{out}");
    std::fs::write(dir.path().join("x"), "keep").unwrap();
    let (ok, out) = bag_recorder(&[
        "--ros-args",
        "-p",
        &format!("output:={}", dir.path().display()),
    ]);
    assert!(!ok && out.contains("exists and is not empty"), "{out}");
    assert!(dir.path().join("x").exists());
}
