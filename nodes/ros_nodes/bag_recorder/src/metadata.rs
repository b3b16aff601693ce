//! `metadata.yaml` of a rosbag2 folder, version 9 (ROS 2 Jazzy's rosbag2): what `ros2 bag
//! info` prints and what `ros2 bag play` and the Python `rosbags` library open first.
//!
//! Written fields, in rosbag2's order: `version`, `storage_identifier`, `duration`,
//! `starting_time`, `message_count`, `topics_with_message_count` (name, type,
//! serialization format, offered QoS profiles, type description hash), `compression_format`,
//! `compression_mode`, `relative_file_paths`, `files`, `custom_data`, `ros_distro`. Reading is
//! lenient: fields of other versions are ignored, missing optional ones default.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{BagError, Result};

/// The rosbag2 metadata version written (Jazzy).
pub const METADATA_VERSION: u32 = 9;
/// The file name inside a bag folder.
pub const METADATA_FILE: &str = "metadata.yaml";
/// `RMW_DURATION_INFINITE` (i64::MAX ns) split as rosbag2 writes it.
pub const INFINITE: SecNsec = SecNsec {
    sec: 9_223_372_036,
    nsec: 854_775_807,
};

/// The whole file: one key, `rosbag2_bagfile_information`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetadataFile {
    /// The bag's metadata.
    pub rosbag2_bagfile_information: BagInfo,
}

/// Nanoseconds (`duration`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Nanoseconds {
    /// ns.
    pub nanoseconds: u64,
}

/// Nanoseconds since the Unix epoch (`starting_time`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SinceEpoch {
    /// ns since 1970-01-01 UTC (or since sim time 0 for a bag recorded on sim time).
    pub nanoseconds_since_epoch: u64,
}

/// A duration as rmw writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SecNsec {
    /// s.
    pub sec: u64,
    /// ns.
    pub nsec: u64,
}

/// One offered QoS profile of a topic (one per publisher seen), as rosbag2 v9 writes it.
/// `ros2 bag play` publishes with the recorded reliability and durability (a latched topic
/// is replayed transient local).
/// Older bags (v5-v8) write the policies as rmw's enum numbers; they are read as the names.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosProfileYaml {
    /// `keep_last`, `keep_all` or `unknown` (DDS discovery does not carry the history).
    #[serde(deserialize_with = "history_name")]
    pub history: String,
    /// History depth (0 when unknown).
    #[serde(default)]
    pub depth: u32,
    /// `reliable` or `best_effort`.
    #[serde(deserialize_with = "reliability_name")]
    pub reliability: String,
    /// `volatile` or `transient_local`.
    #[serde(deserialize_with = "durability_name")]
    pub durability: String,
    /// Deadline.
    #[serde(default)]
    pub deadline: SecNsec,
    /// Lifespan.
    #[serde(default)]
    pub lifespan: SecNsec,
    /// `automatic` or `manual_by_topic`.
    #[serde(default, deserialize_with = "liveliness_name")]
    pub liveliness: String,
    /// Liveliness lease.
    #[serde(default)]
    pub liveliness_lease_duration: SecNsec,
    /// false for every ROS 2 topic.
    #[serde(default)]
    pub avoid_ros_namespace_conventions: bool,
}

/// A policy given by name or by rmw's enum number (`names[i]` is number `i`).
fn policy_name<'de, D>(d: D, names: &[&str]) -> std::result::Result<String, D::Error>
where
    D: serde::Deserializer<'de>,
{
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum NameOrNumber {
        Name(String),
        Number(usize),
    }
    match NameOrNumber::deserialize(d)? {
        NameOrNumber::Name(n) => Ok(n.to_ascii_lowercase()),
        NameOrNumber::Number(i) => names.get(i).map(|s| s.to_string()).ok_or_else(|| {
            serde::de::Error::custom(format!("policy number {i} is not one of {names:?}"))
        }),
    }
}

fn history_name<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<String, D::Error> {
    policy_name(d, &["system_default", "keep_last", "keep_all", "unknown"])
}

fn reliability_name<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<String, D::Error> {
    policy_name(
        d,
        &[
            "system_default",
            "reliable",
            "best_effort",
            "unknown",
            "best_available",
        ],
    )
}

fn durability_name<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<String, D::Error> {
    policy_name(
        d,
        &[
            "system_default",
            "transient_local",
            "volatile",
            "unknown",
            "best_available",
        ],
    )
}

fn liveliness_name<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<String, D::Error> {
    policy_name(
        d,
        &[
            "system_default",
            "automatic",
            "manual_by_node",
            "manual_by_topic",
            "unknown",
        ],
    )
}

impl QosProfileYaml {
    /// A publisher's profile with the given reliability and durability, unknown history and
    /// infinite deadline, lifespan and lease (what discovery tells about a ROS 2 publisher).
    pub fn offered(reliable: bool, transient_local: bool) -> QosProfileYaml {
        QosProfileYaml {
            history: "unknown".into(),
            depth: 0,
            reliability: if reliable { "reliable" } else { "best_effort" }.into(),
            durability: if transient_local {
                "transient_local"
            } else {
                "volatile"
            }
            .into(),
            deadline: INFINITE,
            lifespan: INFINITE,
            liveliness: "automatic".into(),
            liveliness_lease_duration: INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }

    /// Whether this profile is reliable.
    pub fn is_reliable(&self) -> bool {
        self.reliability == "reliable"
    }

    /// Whether this profile is transient local (latched).
    pub fn is_transient_local(&self) -> bool {
        self.durability == "transient_local"
    }
}

/// A topic of the bag.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicMetadata {
    /// Absolute topic name, e.g. `/joint_states`.
    pub name: String,
    /// ROS type, e.g. `sensor_msgs/msg/JointState`.
    #[serde(rename = "type")]
    pub type_name: String,
    /// `cdr`.
    pub serialization_format: String,
    /// The publishers' QoS profiles.
    #[serde(default, deserialize_with = "qos_list_or_string")]
    pub offered_qos_profiles: Vec<QosProfileYaml>,
    /// RIHS01 type hash; empty (this recorder does not compute it).
    #[serde(default)]
    pub type_description_hash: String,
}

/// v9 writes the profiles as a list, v5-v8 as a YAML string holding the list.
fn qos_list_or_string<'de, D>(d: D) -> std::result::Result<Vec<QosProfileYaml>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either {
        List(Vec<QosProfileYaml>),
        Text(String),
    }
    match Either::deserialize(d)? {
        Either::List(l) => Ok(l),
        Either::Text(t) if t.trim().is_empty() => Ok(Vec::new()),
        Either::Text(t) => serde_yaml::from_str(&t).map_err(serde::de::Error::custom),
    }
}

/// A topic and its message count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicWithCount {
    /// The topic.
    pub topic_metadata: TopicMetadata,
    /// Messages recorded on it.
    pub message_count: u64,
}

/// One storage file of the bag.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileInfo {
    /// File name relative to the bag folder.
    pub path: String,
    /// First message.
    pub starting_time: SinceEpoch,
    /// Last minus first message.
    pub duration: Nanoseconds,
    /// Messages in the file.
    pub message_count: u64,
}

/// `rosbag2_bagfile_information`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BagInfo {
    /// Metadata version (9).
    pub version: u32,
    /// `mcap`.
    pub storage_identifier: String,
    /// Last minus first message time.
    pub duration: Nanoseconds,
    /// First message time.
    pub starting_time: SinceEpoch,
    /// Messages in the bag.
    pub message_count: u64,
    /// Topics.
    pub topics_with_message_count: Vec<TopicWithCount>,
    /// "" (no compression).
    #[serde(default)]
    pub compression_format: String,
    /// "" (no compression).
    #[serde(default)]
    pub compression_mode: String,
    /// Storage files relative to the folder.
    pub relative_file_paths: Vec<String>,
    /// Per-file details.
    #[serde(default)]
    pub files: Vec<FileInfo>,
    /// Free-form key/values.
    #[serde(default)]
    pub custom_data: Option<BTreeMap<String, String>>,
    /// ROS distro the recorder speaks (`jazzy`).
    #[serde(default)]
    pub ros_distro: String,
}

impl BagInfo {
    /// Reads `<dir>/metadata.yaml`; a missing file is [`BagError::NotClosed`].
    pub fn read(dir: &Path) -> Result<BagInfo> {
        let path = dir.join(METADATA_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(BagError::NotClosed {
                    dir: dir.to_path_buf(),
                });
            }
            Err(e) => return Err(BagError::io(&path)(e)),
        };
        let file: MetadataFile =
            serde_yaml::from_str(&text).map_err(|e| BagError::BadMetadata {
                path: path.clone(),
                reason: e.to_string(),
            })?;
        let info = file.rosbag2_bagfile_information;
        if info.storage_identifier != "mcap" {
            return Err(BagError::UnsupportedStorage {
                path,
                storage: info.storage_identifier,
            });
        }
        Ok(info)
    }

    /// The YAML text of the whole file.
    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(&MetadataFile {
            rosbag2_bagfile_information: self.clone(),
        })
        .unwrap_or_default()
    }

    /// Writes `<dir>/metadata.yaml` atomically (a temporary file renamed over it).
    pub fn write(&self, dir: &Path) -> Result<()> {
        let path = dir.join(METADATA_FILE);
        let tmp = dir.join(".metadata.yaml.tmp");
        std::fs::write(&tmp, self.to_yaml()).map_err(BagError::io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(BagError::io(&path))
    }

    /// The topic named `name`.
    pub fn topic(&self, name: &str) -> Option<&TopicWithCount> {
        self.topics_with_message_count
            .iter()
            .find(|t| t.topic_metadata.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> BagInfo {
        BagInfo {
            version: METADATA_VERSION,
            storage_identifier: "mcap".into(),
            duration: Nanoseconds { nanoseconds: 5 },
            starting_time: SinceEpoch {
                nanoseconds_since_epoch: 7,
            },
            message_count: 2,
            topics_with_message_count: vec![TopicWithCount {
                topic_metadata: TopicMetadata {
                    name: "/odom".into(),
                    type_name: "nav_msgs/msg/Odometry".into(),
                    serialization_format: "cdr".into(),
                    offered_qos_profiles: vec![QosProfileYaml::offered(false, false)],
                    type_description_hash: String::new(),
                },
                message_count: 2,
            }],
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec!["b_0.mcap".into()],
            files: vec![],
            custom_data: None,
            ros_distro: "jazzy".into(),
        }
    }

    #[test]
    fn round_trip_and_rosbag2_field_names() {
        let dir = tempfile::tempdir().unwrap();
        let info = sample();
        info.write(dir.path()).unwrap();
        let text = std::fs::read_to_string(dir.path().join(METADATA_FILE)).unwrap();
        assert!(
            text.starts_with("rosbag2_bagfile_information:\n  version: 9\n"),
            "{text}"
        );
        for key in [
            "storage_identifier: mcap",
            "nanoseconds_since_epoch: 7",
            "type: nav_msgs/msg/Odometry",
            "serialization_format: cdr",
            "reliability: best_effort",
            "durability: volatile",
            "sec: 9223372036",
            "relative_file_paths:",
        ] {
            assert!(text.contains(key), "{key} missing:\n{text}");
        }
        assert_eq!(BagInfo::read(dir.path()).unwrap(), info);
    }

    #[test]
    fn older_versions_with_qos_as_a_string_of_numbers_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let text = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  \
            duration: {nanoseconds: 1}\n  starting_time: {nanoseconds_since_epoch: 2}\n  \
            message_count: 0\n  topics_with_message_count:\n    - topic_metadata:\n        \
            name: /x\n        type: std_msgs/msg/Bool\n        serialization_format: cdr\n        \
            offered_qos_profiles: \"- history: 3\\n  depth: 0\\n  reliability: 1\\n  durability: 2\\n\"\n      \
            message_count: 0\n  relative_file_paths: [x_0.mcap]\n";
        std::fs::write(dir.path().join(METADATA_FILE), text).unwrap();
        let info = BagInfo::read(dir.path()).unwrap();
        assert_eq!(info.version, 5);
        let qos = &info.topics_with_message_count[0]
            .topic_metadata
            .offered_qos_profiles;
        assert_eq!(qos.len(), 1, "{qos:?}");
        assert_eq!(
            (
                qos[0].history.as_str(),
                qos[0].is_reliable(),
                qos[0].is_transient_local()
            ),
            ("unknown", true, false)
        );
        // A policy number rmw does not define is an error naming the file.
        std::fs::write(
            dir.path().join(METADATA_FILE),
            text.replace("reliability: 1", "reliability: 9"),
        )
        .unwrap();
        let err = BagInfo::read(dir.path()).unwrap_err();
        assert!(err.to_string().contains("metadata.yaml"), "{err}");
    }

    #[test]
    fn a_missing_file_means_not_closed_and_other_storage_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let err = BagInfo::read(dir.path()).unwrap_err();
        assert!(matches!(err, BagError::NotClosed { .. }), "{err}");
        assert!(err.to_string().contains("bag_recorder reindex"), "{err}");
        let mut info = sample();
        info.storage_identifier = "sqlite3".into();
        info.write(dir.path()).unwrap();
        let err = BagInfo::read(dir.path()).unwrap_err();
        assert!(matches!(err, BagError::UnsupportedStorage { .. }), "{err}");
    }
}
