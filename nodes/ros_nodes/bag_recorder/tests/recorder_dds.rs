//! The recorder node over real DDS on a private domain: a latched topic published before it
//! starts, a reliable and a best-effort stream, and a topic no one publishes; what it wrote
//! is read back by this crate and by the Python `rosbags` library.

use std::time::Duration;

use bag_recorder::{Bag, Recorder, RecorderConfig};
use cpg_rbf_msgs::{
    builtin_interfaces::Time,
    msg::Policy,
    nav_msgs::Odometry,
    std_msgs::Header,
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use ros_glue::{
    private_domain_id, qos,
    testing::{WAIT, eventually, node, on_domain},
};

fn trajectory(i: u32) -> JointTrajectory {
    JointTrajectory {
        header: Header {
            stamp: Time {
                sec: 100 + (i / 60) as i32,
                nanosec: (i % 60) * 16_666_667,
            },
            frame_id: String::new(),
        },
        joint_names: vec!["l1_tc".into(), "l1_cf".into()],
        points: vec![JointTrajectoryPoint {
            positions: vec![f64::from(i) * 0.01, -f64::from(i) * 0.01],
            ..Default::default()
        }],
    }
}

fn odometry(i: u32) -> Odometry {
    let mut o = Odometry::default();
    o.header.stamp = trajectory(i).header.stamp;
    o.pose.pose.position.x = f64::from(i) * 0.001;
    o
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn records_each_qos_class_and_rosbags_reads_it_back() {
    let dir = tempfile::tempdir().unwrap();
    let bag_dir = dir.path().join("rec");
    let domain = private_domain_id(130);
    let mut publisher = node("publisher", domain, &[]);
    let latched = publisher
        .publisher::<Policy>("active_policy", qos::LATCHED)
        .unwrap();
    let policy = Policy {
        name: "morf_indirect".into(),
        return_value: 0.88,
        ..Default::default()
    };
    latched.publish(policy.clone()).unwrap();

    // The recorder starts after the latched sample was published.
    let rec_node = on_domain(bag_recorder::builder(), domain, &[])
        .build()
        .unwrap();
    let config = RecorderConfig {
        topics: vec![
            "active_policy".into(),
            "joint_trajectory".into(),
            "odom".into(),
            "/nobody_publishes_this".into(),
        ],
        output: bag_dir.clone(),
        queue_depth: 10_000,
        chunk_size_bytes: 64 * 1024,
        flush_period: Duration::from_millis(200),
        discovery_period: Duration::from_millis(50),
    };
    let recorder = Recorder::start(rec_node, config).await.unwrap();
    let commands = publisher
        .publisher::<JointTrajectory>("joint_trajectory", qos::COMMAND)
        .unwrap();
    let odom = publisher
        .publisher::<Odometry>("odom", qos::SENSOR)
        .unwrap();
    eventually("the recorder subscribes to all three", WAIT, || {
        (recorder.recorded_topics().len() == 3).then_some(())
    })
    .await;
    publisher
        .wait_for_subscriber(&commands, WAIT)
        .await
        .unwrap();
    publisher.wait_for_subscriber(&odom, WAIT).await.unwrap();
    const N: u32 = 300;
    for i in 0..N {
        commands.publish(trajectory(i)).unwrap();
        odom.publish(odometry(i)).unwrap();
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let report = recorder.stop().await.unwrap();
    eprintln!("{report}");
    let topic = |name: &str| {
        report
            .topics
            .iter()
            .find(|t| t.name == name)
            .unwrap_or_else(|| panic!("{name} not recorded: {report}"))
    };
    assert_eq!(topic("/active_policy").written, 1, "{report}");
    let cmd = topic("/joint_trajectory");
    assert_eq!(
        (cmd.written, cmd.dropped_queue_full, cmd.lost_in_dds),
        (u64::from(N), 0, 0),
        "reliable: every message"
    );
    let o = topic("/odom");
    assert_eq!(
        o.written + o.lost_in_dds,
        u64::from(N),
        "best effort: written + counted losses"
    );
    assert!(o.written >= u64::from(N) * 9 / 10, "{report}");
    assert_eq!(report.never_published, ["/nobody_publishes_this"]);
    assert_eq!(topic("/odom").type_name, "nav_msgs/msg/Odometry");

    // Read back here: payloads equal what was published, in order.
    let bag = Bag::open(&bag_dir).unwrap();
    let got: Vec<JointTrajectory> = bag
        .decoded::<JointTrajectory>("/joint_trajectory")
        .unwrap()
        .into_iter()
        .map(|(_, m)| m)
        .collect();
    assert_eq!(got, (0..N).map(trajectory).collect::<Vec<_>>());
    let policies = bag.decoded::<Policy>("/active_policy").unwrap();
    assert_eq!(policies.len(), 1);
    assert_eq!(policies[0].1, policy);
    let times: Vec<u64> = bag.messages().iter().map(|m| m.log_time_ns).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]));
    let publish_before_log = bag
        .on("/joint_trajectory")
        .all(|m| m.publish_time_ns <= m.log_time_ns);
    assert!(publish_before_log, "send time after receive time");

    // And by rosbags, with the types from the bag's own schemas.
    let r = bag_recorder::testing::rosbags(&bag_dir);
    assert_eq!(r["ok"], true, "{r}");
    let t = &r["topics"];
    assert_eq!(
        t["/joint_trajectory"]["type"],
        "trajectory_msgs/msg/JointTrajectory"
    );
    assert_eq!(t["/joint_trajectory"]["count"], N);
    assert_eq!(t["/joint_trajectory"]["count_meta"], N);
    assert_eq!(t["/joint_trajectory"]["header_monotonic"], true);
    assert_eq!(t["/odom"]["count"], o.written);
    assert_eq!(t["/odom"]["qos"][0]["reliability"], "best_effort");
    assert_eq!(
        t["/active_policy"]["qos"][0]["durability"],
        "transient_local"
    );
    assert_eq!(t["/active_policy"]["count"], 1);
    assert_eq!(r["log_monotonic"], true);
    let last = o.written as f64 - 1.0;
    let d = r["odom"]["distance_m"].as_f64().unwrap();
    assert!(d > 0.0 && d <= last * 0.001 + 1e-9, "{d}");
}
