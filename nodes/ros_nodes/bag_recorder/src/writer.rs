//! Writing a rosbag2 folder: `<folder>/<folder name>_0.mcap` (profile `ros2`, one schema per
//! type in the `ros2msg` encoding, one channel per topic with message encoding `cdr` and the
//! publishers' QoS in the channel's `offered_qos_profiles`, messages stamped with receive
//! time (`log_time`) and the publisher's send time (`publish_time`), chunks with message
//! indexes, a summary with chunk indexes and statistics, a `rosbag2` metadata record) and,
//! when it is closed, `<folder>/metadata.yaml`.
//!
//! Chunks are built in memory and written whole: [`BagWriter::flush`] closes the open
//! chunk and hands it to the file, so a process killed at any moment leaves a file of
//! complete chunks (plus at most one partly written record that readers stop at), which
//! [`crate::reindex`] turns back into a valid bag.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::{BagError, Result};
use crate::metadata::{
    BagInfo, FileInfo, METADATA_VERSION, Nanoseconds, QosProfileYaml, SinceEpoch, TopicMetadata,
    TopicWithCount,
};

/// Largest number of topics in one bag (MCAP channel ids are 16 bits, 0 is reserved).
pub const MAX_TOPICS: usize = u16::MAX as usize - 1;

/// What the bag is written with.
#[derive(Debug, Clone, PartialEq)]
pub struct WriterOptions {
    /// A chunk is closed once it holds this many bytes of records (and at every flush).
    pub chunk_size_bytes: u64,
    /// `ros_distro` of the metadata.
    pub ros_distro: String,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            chunk_size_bytes: 1024 * 1024,
            ros_distro: ros_glue::node::ROS_DISTRO.to_string(),
        }
    }
}

/// A topic to record.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicSpec {
    /// Absolute ROS name, e.g. `/joint_states`.
    pub name: String,
    /// ROS type, e.g. `sensor_msgs/msg/JointState`.
    pub type_name: String,
    /// The publishers' QoS profiles (one per publisher).
    pub offered_qos: Vec<QosProfileYaml>,
    /// The `ros2msg` definition; `None` writes the schema without one (readers then need
    /// the type from elsewhere), as rosbag2 does for a type it cannot find.
    pub definition: Option<String>,
}

/// A topic added to a [`BagWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicId(pub(crate) usize);

/// What has been written on one topic.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicStats {
    /// The topic's spec.
    pub spec: TopicSpec,
    /// Messages written.
    pub messages: u64,
    /// Payload bytes written (CDR, header included).
    pub bytes: u64,
    /// First and last log time, ns.
    pub first_ns: Option<u64>,
    /// Last log time, ns.
    pub last_ns: Option<u64>,
}

#[derive(Debug)]
struct TopicEntry {
    stats: TopicStats,
    channel_id: u16,
    sequence: u32,
}

/// A closed bag.
#[derive(Debug, Clone, PartialEq)]
pub struct BagSummary {
    /// The bag folder.
    pub dir: PathBuf,
    /// The MCAP file.
    pub file: PathBuf,
    /// Its size, bytes.
    pub file_bytes: u64,
    /// The metadata written.
    pub info: BagInfo,
    /// Per topic, in the order added.
    pub topics: Vec<TopicStats>,
}

/// Writes one bag folder.
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    file_path: PathBuf,
    mcap: mcap::Writer<BufWriter<File>>,
    options: WriterOptions,
    topics: Vec<TopicEntry>,
    schemas: BTreeMap<String, u16>,
    first_ns: Option<u64>,
    last_ns: u64,
    messages: u64,
}

impl std::fmt::Debug for BagWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagWriter")
            .field("file", &self.file_path)
            .field("topics", &self.topics.len())
            .field("messages", &self.messages)
            .finish_non_exhaustive()
    }
}

/// The MCAP file name rosbag2 gives the first file of folder `dir`: `<name>_0.mcap`.
pub fn file_name_for(dir: &Path) -> String {
    let stem = dir
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .filter(|n| !n.is_empty())
        .unwrap_or_else(|| "rosbag2".into());
    format!("{stem}_0.mcap")
}

impl BagWriter {
    /// Creates folder `dir` (which must not exist, or be empty) and its MCAP file.
    pub fn create(dir: &Path, options: WriterOptions) -> Result<BagWriter> {
        if options.chunk_size_bytes == 0 {
            return Err(BagError::BadSetting {
                name: "chunk_size_bytes",
                reason: "must be at least 1".into(),
            });
        }
        if dir.exists() {
            let mut entries = std::fs::read_dir(dir).map_err(BagError::io(dir))?;
            if entries.next().is_some() {
                return Err(BagError::OutputExists {
                    path: dir.to_path_buf(),
                });
            }
        }
        std::fs::create_dir_all(dir).map_err(BagError::io(dir))?;
        let file_name = file_name_for(dir);
        BagWriter::open_file(dir, dir.join(&file_name), file_name, options)
    }

    /// A writer of `path` in bag folder `dir`, recorded in the metadata as `file_name`
    /// (reindexing writes a temporary file that then replaces `file_name`).
    pub(crate) fn open_file(
        dir: &Path,
        file_path: PathBuf,
        file_name: String,
        options: WriterOptions,
    ) -> Result<BagWriter> {
        if options.chunk_size_bytes == 0 {
            return Err(BagError::BadSetting {
                name: "chunk_size_bytes",
                reason: "must be at least 1".into(),
            });
        }
        let file = File::create(&file_path).map_err(BagError::io(&file_path))?;
        let mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!(
                "bag_recorder {} (cpg_rbf_ros2), mcap-rs",
                env!("CARGO_PKG_VERSION")
            ))
            .compression(None)
            .chunk_size(Some(options.chunk_size_bytes))
            // Chunks built in memory and written whole, so that a killed writer leaves only
            // complete chunks behind.
            .disable_seeking(true)
            .create(BufWriter::new(file))
            .map_err(BagError::mcap(&file_path))?;
        Ok(BagWriter {
            dir: dir.to_path_buf(),
            file_name,
            file_path,
            mcap,
            options,
            topics: Vec::new(),
            schemas: BTreeMap::new(),
            first_ns: None,
            last_ns: 0,
            messages: 0,
        })
    }

    /// The MCAP file.
    pub fn file_path(&self) -> &Path {
        &self.file_path
    }

    /// Adds a topic (its schema once per type, its channel).
    pub fn add_topic(&mut self, spec: TopicSpec) -> Result<TopicId> {
        if self.topics.len() >= MAX_TOPICS {
            return Err(BagError::TooManyTopics { limit: MAX_TOPICS });
        }
        let schema_id = match self.schemas.get(&spec.type_name) {
            Some(&id) => id,
            None => {
                let data = spec.definition.as_deref().unwrap_or("");
                let id = self
                    .mcap
                    .add_schema(&spec.type_name, "ros2msg", data.as_bytes())
                    .map_err(BagError::mcap(&self.file_path))?;
                self.schemas.insert(spec.type_name.clone(), id);
                id
            }
        };
        let qos_yaml = serde_yaml::to_string(&spec.offered_qos).unwrap_or_default();
        let metadata = BTreeMap::from([
            ("offered_qos_profiles".to_string(), qos_yaml),
            ("topic_type_hash".to_string(), String::new()),
        ]);
        let channel_id = self
            .mcap
            .add_channel(schema_id, &spec.name, "cdr", &metadata)
            .map_err(BagError::mcap(&self.file_path))?;
        self.topics.push(TopicEntry {
            stats: TopicStats {
                spec,
                messages: 0,
                bytes: 0,
                first_ns: None,
                last_ns: None,
            },
            channel_id,
            sequence: 0,
        });
        Ok(TopicId(self.topics.len() - 1))
    }

    /// Writes one serialized message (`data`: CDR with its 4-byte encapsulation header) with
    /// its receive time and the publisher's send time, ns.
    pub fn write(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<()> {
        let entry = self
            .topics
            .get_mut(topic.0)
            .ok_or_else(|| BagError::BadSetting {
                name: "topic",
                reason: format!("no topic {} in this bag", topic.0),
            })?;
        let header = mcap::records::MessageHeader {
            channel_id: entry.channel_id,
            sequence: entry.sequence,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        self.mcap
            .write_to_known_channel(&header, data)
            .map_err(BagError::mcap(&self.file_path))?;
        entry.sequence = entry.sequence.wrapping_add(1);
        let s = &mut entry.stats;
        s.messages += 1;
        s.bytes += data.len() as u64;
        s.first_ns = Some(s.first_ns.map_or(log_time_ns, |f| f.min(log_time_ns)));
        s.last_ns = Some(s.last_ns.map_or(log_time_ns, |l| l.max(log_time_ns)));
        self.first_ns = Some(self.first_ns.map_or(log_time_ns, |f| f.min(log_time_ns)));
        self.last_ns = self.last_ns.max(log_time_ns);
        self.messages += 1;
        Ok(())
    }

    /// Closes the open chunk and writes it to the file (the OS has it once this returns;
    /// a killed process no longer loses it).
    pub fn flush(&mut self) -> Result<()> {
        self.mcap.flush().map_err(BagError::mcap(&self.file_path))
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.messages
    }

    /// Per-topic statistics so far.
    pub fn topic_stats(&self) -> Vec<TopicStats> {
        self.topics.iter().map(|t| t.stats.clone()).collect()
    }

    /// The metadata of what has been written.
    pub fn info(&self) -> BagInfo {
        let start = self.first_ns.unwrap_or(0);
        let duration = Nanoseconds {
            nanoseconds: self.last_ns.saturating_sub(start),
        };
        let starting_time = SinceEpoch {
            nanoseconds_since_epoch: start,
        };
        BagInfo {
            version: METADATA_VERSION,
            storage_identifier: "mcap".into(),
            duration,
            starting_time,
            message_count: self.messages,
            topics_with_message_count: self
                .topics
                .iter()
                .map(|t| TopicWithCount {
                    topic_metadata: TopicMetadata {
                        name: t.stats.spec.name.clone(),
                        type_name: t.stats.spec.type_name.clone(),
                        serialization_format: "cdr".into(),
                        offered_qos_profiles: t.stats.spec.offered_qos.clone(),
                        type_description_hash: String::new(),
                    },
                    message_count: t.stats.messages,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![self.file_name.clone()],
            files: vec![FileInfo {
                path: self.file_name.clone(),
                starting_time,
                duration,
                message_count: self.messages,
            }],
            custom_data: None,
            ros_distro: self.options.ros_distro.clone(),
        }
    }

    /// Writes the summary (chunk indexes, statistics) and footer, then `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagSummary> {
        let info = self.info();
        let serialized = serde_yaml::to_string(&info).unwrap_or_default();
        self.mcap
            .write_metadata(&mcap::records::Metadata {
                name: "rosbag2".into(),
                metadata: BTreeMap::from([
                    ("serialized_metadata".to_string(), serialized),
                    ("ros_distro".to_string(), info.ros_distro.clone()),
                ]),
            })
            .map_err(BagError::mcap(&self.file_path))?;
        self.mcap
            .finish()
            .map_err(BagError::mcap(&self.file_path))?;
        let topics = self.topic_stats();
        let BagWriter {
            dir,
            file_path,
            mcap,
            ..
        } = self;
        let file = mcap
            .into_inner()
            .into_inner()
            .map_err(|e| BagError::io(&file_path)(e.into_error()))?;
        file.sync_all().map_err(BagError::io(&file_path))?;
        let file_bytes = file.metadata().map(|m| m.len()).unwrap_or(0);
        drop(file);
        info.write(&dir)?;
        sync_dir(&dir);
        Ok(BagSummary {
            dir,
            file: file_path,
            file_bytes,
            info,
            topics,
        })
    }
}

fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}
