//! Bag files without DDS: a written bag reads back exactly; an existing output folder is
//! refused; a recording cut short (as a killed recorder leaves it) is readable up to its
//! last complete chunk and reindexed into a valid bag.

use std::path::Path;

use bag_recorder::{
    Bag, BagError, BagInfo, BagWriter, TopicId, TopicSpec, WriterOptions, decode,
    definitions::Definitions, metadata::QosProfileYaml, reindex, scan,
};
use cpg_rbf_msgs::{
    RosMessage, builtin_interfaces::Time, msg::Policy, nav_msgs::Odometry, std_msgs::Header,
};
use rustdds::{CDRSerializerAdapter, no_key::SerializerAdapter};

fn cdr<T: RosMessage>(v: &T) -> Vec<u8> {
    let payload = CDRSerializerAdapter::<T>::to_bytes(v).expect("serializes");
    let mut out = vec![0x00, 0x01, 0x00, 0x00];
    out.extend_from_slice(&payload);
    out
}

fn spec<T: RosMessage>(name: &str, reliable: bool, latched: bool) -> TopicSpec {
    let type_name = T::TYPE_NAME.as_str().to_string();
    TopicSpec {
        name: name.into(),
        definition: Definitions::suite().ros2msg(&type_name),
        type_name,
        offered_qos: vec![QosProfileYaml::offered(reliable, latched)],
    }
}

fn odom(i: u32) -> Odometry {
    let mut o = Odometry {
        header: Header {
            stamp: Time {
                sec: (i / 60) as i32,
                nanosec: (i % 60) * 16_666_667,
            },
            frame_id: "odom".into(),
        },
        child_frame_id: "base_link".into(),
        ..Default::default()
    };
    o.pose.pose.position.x = f64::from(i) * 0.002;
    o
}

fn policy() -> Policy {
    Policy {
        name: "morf_indirect".into(),
        robot: "morf".into(),
        controller: "cpg_rbf".into(),
        encoding: "indirect".into(),
        alpha: 1.01,
        phi_rad: 0.0314,
        rate_hz: 60.0,
        rbf_kernels: 20,
        rbf_variance: 0.04,
        output_map: "tanh".into(),
        max_excursion_rad: 1.0,
        groups: vec!["all".into()],
        joint_roles: vec!["TC".into(), "CF".into(), "FT".into()],
        weights: (0..60).map(|k| f64::from(k) * 0.01).collect(),
        seed: 3,
        iteration: 349,
        return_value: 0.88,
    }
}

/// Adds the bags' two topics: `/odom` (best effort, volatile) and `/active_policy`
/// (reliable, latched); returns their ids in that order.
fn odom_and_policy(w: &mut BagWriter) -> (TopicId, TopicId) {
    let o = w
        .add_topic(spec::<Odometry>("/odom", false, false))
        .unwrap();
    let p = w
        .add_topic(spec::<Policy>("/active_policy", true, true))
        .unwrap();
    (o, p)
}

const T0: u64 = 1_700_000_000_000_000_000;
const PERIOD_NS: u64 = 16_666_667;

#[test]
fn a_written_bag_reads_back_with_topics_types_counts_times_and_payloads() {
    let dir = tempfile::tempdir().unwrap();
    let bag_dir = dir.path().join("demo_bag");
    let mut w = BagWriter::create(&bag_dir, WriterOptions::default()).unwrap();
    let (o, p) = odom_and_policy(&mut w);
    w.write(p, T0, T0 - 1000, &cdr(&policy())).unwrap();
    for i in 0..300u32 {
        let t = T0 + u64::from(i) * PERIOD_NS;
        w.write(o, t, t - 50_000, &cdr(&odom(i))).unwrap();
    }
    let summary = w.finish().unwrap();
    assert_eq!(summary.info.message_count, 301);
    assert_eq!(
        summary.file.file_name().unwrap().to_string_lossy(),
        "demo_bag_0.mcap"
    );

    let bag = Bag::open(&bag_dir).unwrap();
    let info = &bag.info;
    assert_eq!(info.version, 9);
    assert_eq!(info.storage_identifier, "mcap");
    assert_eq!(info.relative_file_paths, ["demo_bag_0.mcap"]);
    assert_eq!(info.starting_time.nanoseconds_since_epoch, T0);
    assert_eq!(info.duration.nanoseconds, 299 * PERIOD_NS);
    let odom_meta = info.topic("/odom").expect("odom in metadata");
    assert_eq!(odom_meta.message_count, 300);
    assert_eq!(odom_meta.topic_metadata.type_name, "nav_msgs/msg/Odometry");
    assert_eq!(odom_meta.topic_metadata.serialization_format, "cdr");
    let latched = &info.topic("/active_policy").unwrap().topic_metadata;
    assert!(latched.offered_qos_profiles[0].is_transient_local());

    let odoms = bag.decoded::<Odometry>("/odom").unwrap();
    assert_eq!(odoms.len(), 300);
    for (i, (t, o)) in odoms.iter().enumerate() {
        assert_eq!(*t, T0 + i as u64 * PERIOD_NS);
        assert_eq!(*o, odom(i as u32), "message {i}");
    }
    let pub_times: Vec<u64> = bag.on("/odom").map(|m| m.publish_time_ns).collect();
    assert_eq!(pub_times[0], T0 - 50_000);
    let policies = bag.decoded::<Policy>("/active_policy").unwrap();
    assert_eq!(policies, vec![(T0, policy())]);
    // A payload decoded as the wrong type is an error naming the topic and the type.
    let err = bag.decoded::<Policy>("/odom").unwrap_err().to_string();
    assert!(
        err.contains("/odom") && err.contains("cpg_rbf_msgs/msg/Policy"),
        "{err}"
    );
    assert!(decode::<Odometry>(&[0, 1]).is_err());
}

#[test]
fn an_existing_output_folder_is_refused_and_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("keep.txt"), "x").unwrap();
    let err = BagWriter::create(dir.path(), WriterOptions::default()).unwrap_err();
    assert!(matches!(err, BagError::OutputExists { .. }), "{err}");
    assert!(err.to_string().contains(&dir.path().display().to_string()));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // An empty existing folder is fine.
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    BagWriter::create(&empty, WriterOptions::default())
        .unwrap()
        .finish()
        .unwrap();
    assert_eq!(BagInfo::read(&empty).unwrap().message_count, 0);
}

/// Copies the first `len` bytes of `src` into a fresh bag folder.
fn cut(src: &Path, len: usize, into: &Path) -> std::path::PathBuf {
    let bytes = std::fs::read(src).unwrap();
    std::fs::create_dir_all(into).unwrap();
    let file = into.join(src.file_name().unwrap());
    std::fs::write(&file, &bytes[..len.min(bytes.len())]).unwrap();
    file
}

#[test]
fn a_recording_cut_anywhere_is_read_up_to_its_last_complete_chunk_and_reindexed() {
    //! What a recorder killed with SIGKILL leaves: the chunks it had flushed, then maybe a
    //! partly written record, no summary, no footer, no metadata.yaml.
    let dir = tempfile::tempdir().unwrap();
    let live = dir.path().join("live");
    let mut w = BagWriter::create(
        &live,
        WriterOptions {
            chunk_size_bytes: 4096,
            ..WriterOptions::default()
        },
    )
    .unwrap();
    let (o, p) = odom_and_policy(&mut w);
    w.write(p, T0, T0, &cdr(&policy())).unwrap();
    let file = w.file_path().to_path_buf();
    // (file length, messages written) after each flush: complete chunks on disk.
    let mut flushed = vec![(std::fs::metadata(&file).unwrap().len(), 0u64)];
    for i in 0..200u32 {
        let t = T0 + u64::from(i + 1) * PERIOD_NS;
        w.write(o, t, t, &cdr(&odom(i))).unwrap();
        if i % 25 == 24 {
            w.flush().unwrap();
            flushed.push((std::fs::metadata(&file).unwrap().len(), w.message_count()));
        }
    }
    let snapshot = dir.path().join("killed.mcap");
    std::fs::copy(&file, &snapshot).unwrap();
    drop(w);
    let total = std::fs::metadata(&snapshot).unwrap().len();
    assert!(flushed.len() > 5 && flushed.last().unwrap().0 == total);

    let mut previous = 0;
    let mut lengths: Vec<u64> = (0..total).step_by(311).collect();
    lengths.extend(flushed.iter().map(|f| f.0));
    lengths.sort();
    for len in lengths.into_iter().filter(|&l| l >= 8) {
        let bag_dir = dir.path().join(format!("cut_{len}"));
        let f = cut(&snapshot, len as usize, &bag_dir);
        let s = scan(&f).unwrap();
        assert!(!s.closed, "cut at {len}: no footer");
        let n = s.messages.len() as u64;
        // At least every chunk that was on disk within `len`, at most the next one.
        let k = flushed.iter().rposition(|&(l, _)| l <= len).unwrap();
        let lo = flushed[k].1;
        let hi = flushed.get(k + 1).map_or(lo, |f| f.1);
        assert!(
            (lo..=hi).contains(&n),
            "cut at {len}: {n} messages, expected {lo}..={hi}"
        );
        assert!(
            n >= previous,
            "cut at {len}: fewer messages than a shorter cut"
        );
        previous = n;
        if flushed[k].0 == len {
            assert_eq!(n, lo, "cut exactly after a flush");
        }
        // Not closed: opening it says so and names the recovery.
        let err = Bag::open(&bag_dir).unwrap_err();
        assert!(matches!(err, BagError::NotClosed { .. }), "{err}");
        if len % 5 == 0 || flushed[k].0 == len {
            let r = reindex(&bag_dir).unwrap();
            assert_eq!(r.messages, n);
            let bag = Bag::open(&bag_dir).unwrap();
            assert_eq!(bag.messages().len() as u64, n, "cut at {len}");
            assert_eq!(bag.info.message_count, n);
            // Every recovered message is one that was written, in order.
            let odoms = bag.decoded::<Odometry>("/odom").unwrap();
            for (j, (_, m)) in odoms.iter().enumerate() {
                assert_eq!(*m, odom(j as u32), "cut at {len}, message {j}");
            }
            // Reindexing a closed bag changes nothing.
            assert!(reindex(&bag_dir).unwrap().already_closed);
        }
    }
    assert_eq!(previous, 201, "the whole file reads completely");
}
