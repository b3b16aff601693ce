//! Reading bags back: a closed bag ([`Bag::open`], every message, typed decoding with the
//! suite's message types), a file of a recording that was killed ([`scan`]: what its
//! complete chunks hold), and [`reindex`], which turns such a file back into a valid,
//! indexed bag with `metadata.yaml` (as `ros2 bag reindex` does for rosbag2).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use cpg_rbf_msgs::RosMessage;
use rustdds::{CDRDeserializerAdapter, RepresentationIdentifier, no_key::DeserializerAdapter as _};

use crate::error::{BagError, Result};
use crate::metadata::{BagInfo, METADATA_FILE, QosProfileYaml};
use crate::writer::{BagWriter, TopicSpec, WriterOptions};

/// Largest MCAP file read into memory (the suite's bags are tens of MB).
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// One recorded message.
#[derive(Debug, Clone, PartialEq)]
pub struct BagMessage {
    /// Topic, e.g. `/odom`.
    pub topic: String,
    /// ROS type, e.g. `nav_msgs/msg/Odometry`.
    pub type_name: String,
    /// Receive time at the recorder, ns (system time, or sim time for a recorder on
    /// `use_sim_time`).
    pub log_time_ns: u64,
    /// The publisher's send time, ns (system time).
    pub publish_time_ns: u64,
    /// CDR with its 4-byte encapsulation header.
    pub data: Vec<u8>,
}

/// Decodes a CDR payload (with its encapsulation header) as `T`.
pub fn decode<T: RosMessage>(data: &[u8]) -> std::result::Result<T, String> {
    if data.len() < 4 {
        return Err(format!(
            "{} bytes: shorter than the 4-byte CDR header",
            data.len()
        ));
    }
    let rep = RepresentationIdentifier::from_bytes(&data[..2]).map_err(|e| e.to_string())?;
    if rep != RepresentationIdentifier::CDR_LE && rep != RepresentationIdentifier::CDR_BE {
        return Err(format!("encapsulation {:?} is not plain CDR", &data[..2]));
    }
    CDRDeserializerAdapter::<T>::from_bytes(&data[4..], rep).map_err(|e| e.to_string())
}

fn read_limited(path: &Path) -> Result<Vec<u8>> {
    let bytes = std::fs::metadata(path).map_err(BagError::io(path))?.len();
    if bytes > MAX_FILE_BYTES {
        return Err(BagError::TooLarge {
            path: path.to_path_buf(),
            bytes,
            limit: MAX_FILE_BYTES,
        });
    }
    std::fs::read(path).map_err(BagError::io(path))
}

/// A closed bag folder.
#[derive(Debug, Clone)]
pub struct Bag {
    /// The folder.
    pub dir: PathBuf,
    /// Its `metadata.yaml`.
    pub info: BagInfo,
    messages: Vec<BagMessage>,
}

impl Bag {
    /// Opens folder `dir`: its metadata and every message of its MCAP files, sorted by
    /// receive time (stable: equal times keep file order). A folder without
    /// `metadata.yaml` is [`BagError::NotClosed`]; a file without its summary and footer is
    /// an MCAP error.
    pub fn open(dir: &Path) -> Result<Bag> {
        let info = BagInfo::read(dir)?;
        let mut messages = Vec::new();
        for name in &info.relative_file_paths {
            let path = dir.join(name);
            let buf = read_limited(&path)?;
            // The summary must be there: a closed file.
            mcap::Summary::read(&buf)
                .map_err(BagError::mcap(&path))?
                .ok_or_else(|| BagError::BadMetadata {
                    path: path.clone(),
                    reason: "the MCAP file has no summary section".into(),
                })?;
            for m in mcap::MessageStream::new(&buf).map_err(BagError::mcap(&path))? {
                let m = m.map_err(BagError::mcap(&path))?;
                messages.push(BagMessage {
                    topic: m.channel.topic.clone(),
                    type_name: m
                        .channel
                        .schema
                        .as_ref()
                        .map(|s| s.name.clone())
                        .unwrap_or_default(),
                    log_time_ns: m.log_time,
                    publish_time_ns: m.publish_time,
                    data: m.data.into_owned(),
                });
            }
        }
        messages.sort_by_key(|m| m.log_time_ns);
        Ok(Bag {
            dir: dir.to_path_buf(),
            info,
            messages,
        })
    }

    /// Every message, by receive time.
    pub fn messages(&self) -> &[BagMessage] {
        &self.messages
    }

    /// The messages of `topic`, by receive time.
    pub fn on<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = &'a BagMessage> + 'a {
        self.messages.iter().filter(move |m| m.topic == topic)
    }

    /// The messages of `topic` decoded as `T`, with their receive times (ns).
    pub fn decoded<T: RosMessage>(&self, topic: &str) -> Result<Vec<(u64, T)>> {
        self.on(topic)
            .enumerate()
            .map(|(index, m)| {
                decode::<T>(&m.data)
                    .map(|v| (m.log_time_ns, v))
                    .map_err(|reason| BagError::Decode {
                        topic: topic.to_string(),
                        index,
                        type_name: T::TYPE_NAME.to_string(),
                        reason,
                    })
            })
            .collect()
    }
}

/// A schema record of a scanned file.
#[derive(Debug, Clone, PartialEq)]
pub struct ScannedSchema {
    /// ROS type.
    pub name: String,
    /// `ros2msg`.
    pub encoding: String,
    /// The definition.
    pub data: Vec<u8>,
}

/// A channel record of a scanned file.
#[derive(Debug, Clone, PartialEq)]
pub struct ScannedChannel {
    /// Topic.
    pub topic: String,
    /// Its schema's id.
    pub schema_id: u16,
    /// `cdr`.
    pub message_encoding: String,
    /// Channel metadata (`offered_qos_profiles`).
    pub metadata: BTreeMap<String, String>,
}

/// One message of a scanned file.
#[derive(Debug, Clone, PartialEq)]
pub struct ScannedMessage {
    /// Channel id.
    pub channel_id: u16,
    /// Receive time, ns.
    pub log_time_ns: u64,
    /// Send time, ns.
    pub publish_time_ns: u64,
    /// Payload.
    pub data: Vec<u8>,
}

/// What a linear read of an MCAP file found, up to the first record it could not read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scan {
    /// Schema records by id.
    pub schemas: BTreeMap<u16, ScannedSchema>,
    /// Channel records by id.
    pub channels: BTreeMap<u16, ScannedChannel>,
    /// Messages of complete chunks (and outside chunks), in file order.
    pub messages: Vec<ScannedMessage>,
    /// Complete chunks read.
    pub chunks: usize,
    /// Whether the file ends with its footer (it was closed).
    pub closed: bool,
    /// Why reading stopped before the end, if it did (a killed writer's last, partly
    /// written record).
    pub stopped: Option<String>,
}

impl Scan {
    /// The last receive time read, ns.
    pub fn last_log_time_ns(&self) -> Option<u64> {
        self.messages.iter().map(|m| m.log_time_ns).max()
    }
}

/// Reads `path` record by record (also a file without summary or footer) and keeps
/// everything up to the last complete chunk.
pub fn scan(path: &Path) -> Result<Scan> {
    let buf = read_limited(path)?;
    let mut out = Scan::default();
    let reader = mcap::read::LinearReader::new_with_options(
        &buf,
        mcap::read::Options::IgnoreEndMagic.into(),
    )
    .map_err(BagError::mcap(path))?;
    for record in reader {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                out.stopped = Some(e.to_string());
                break;
            }
        };
        match record {
            mcap::records::Record::Chunk { header, data } => {
                let mut schemas = Vec::new();
                let mut channels = Vec::new();
                let mut messages = Vec::new();
                let inner = mcap::read::ChunkReader::new(header, &data).and_then(|r| {
                    for rec in r {
                        match rec? {
                            mcap::records::Record::Schema { header, data } => {
                                schemas.push((header.id, schema(header, &data)))
                            }
                            mcap::records::Record::Channel(c) => channels.push(channel(c)),
                            mcap::records::Record::Message { header, data } => {
                                messages.push(message(header, &data))
                            }
                            _ => {}
                        }
                    }
                    Ok(())
                });
                if let Err(e) = inner {
                    out.stopped = Some(format!("a chunk cannot be read: {e}"));
                    break;
                }
                out.schemas.extend(schemas);
                out.channels.extend(channels);
                out.messages.extend(messages);
                out.chunks += 1;
            }
            mcap::records::Record::Schema { header, data } => {
                out.schemas.insert(header.id, schema(header, &data));
            }
            mcap::records::Record::Channel(c) => {
                let (id, c) = channel(c);
                out.channels.insert(id, c);
            }
            mcap::records::Record::Message { header, data } => {
                out.messages.push(message(header, &data));
            }
            mcap::records::Record::Footer(_) => out.closed = true,
            _ => {}
        }
    }
    Ok(out)
}

fn schema(header: mcap::records::SchemaHeader, data: &[u8]) -> ScannedSchema {
    ScannedSchema {
        name: header.name,
        encoding: header.encoding,
        data: data.to_vec(),
    }
}

fn channel(c: mcap::records::Channel) -> (u16, ScannedChannel) {
    (
        c.id,
        ScannedChannel {
            topic: c.topic,
            schema_id: c.schema_id,
            message_encoding: c.message_encoding,
            metadata: c.metadata,
        },
    )
}

fn message(header: mcap::records::MessageHeader, data: &[u8]) -> ScannedMessage {
    ScannedMessage {
        channel_id: header.channel_id,
        log_time_ns: header.log_time,
        publish_time_ns: header.publish_time,
        data: data.to_vec(),
    }
}

/// The one `.mcap` file of a bag folder.
pub fn mcap_file(dir: &Path) -> Result<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(BagError::io(dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    files.sort();
    match files.len() {
        1 => Ok(files.remove(0)),
        n => Err(BagError::BadMetadata {
            path: dir.to_path_buf(),
            reason: format!("expected one .mcap file in the folder, found {n}"),
        }),
    }
}

/// What [`reindex`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct ReindexReport {
    /// The MCAP file.
    pub file: PathBuf,
    /// The bag was closed already: nothing was changed.
    pub already_closed: bool,
    /// Complete chunks recovered.
    pub chunks: usize,
    /// Messages recovered.
    pub messages: u64,
    /// Per topic: messages recovered.
    pub topics: Vec<(String, u64)>,
    /// First and last receive time recovered, ns.
    pub first_ns: Option<u64>,
    /// Last receive time recovered, ns.
    pub last_ns: Option<u64>,
    /// Where the old file stopped being readable.
    pub stopped: Option<String>,
}

impl ReindexReport {
    /// What `scanned` recovered from `file` (`already_closed`: nothing was rewritten, and
    /// nothing stopped the scan).
    fn of(file: PathBuf, scanned: &Scan, already_closed: bool) -> ReindexReport {
        let topics = scanned
            .channels
            .iter()
            .map(|(id, c)| {
                let n = scanned
                    .messages
                    .iter()
                    .filter(|m| m.channel_id == *id)
                    .count() as u64;
                (c.topic.clone(), n)
            })
            .collect();
        ReindexReport {
            file,
            already_closed,
            chunks: scanned.chunks,
            messages: scanned.messages.len() as u64,
            topics,
            first_ns: scanned.messages.iter().map(|m| m.log_time_ns).min(),
            last_ns: scanned.last_log_time_ns(),
            stopped: if already_closed {
                None
            } else {
                scanned.stopped.clone()
            },
        }
    }
}

impl std::fmt::Display for ReindexReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.already_closed {
            return write!(
                f,
                "{}: closed already ({} messages); nothing to do",
                self.file.display(),
                self.messages
            );
        }
        write!(
            f,
            "{}: recovered {} messages from {} complete chunks",
            self.file.display(),
            self.messages,
            self.chunks
        )?;
        if let (Some(a), Some(b)) = (self.first_ns, self.last_ns) {
            write!(f, ", {:.3} s of recording", (b - a) as f64 * 1e-9)?;
        }
        if let Some(why) = &self.stopped {
            write!(f, "; the rest was not complete ({why})")?;
        }
        for (t, n) in &self.topics {
            write!(f, "\n  {t}: {n}")?;
        }
        Ok(())
    }
}

/// Makes the bag in `dir` valid again after its recorder was killed: the messages of every
/// complete chunk of its MCAP file are written to a new, closed and indexed file that
/// replaces it, and `metadata.yaml` is written. A closed bag is left alone.
pub fn reindex(dir: &Path) -> Result<ReindexReport> {
    let file = mcap_file(dir)?;
    let scanned = scan(&file)?;
    if scanned.closed && dir.join(METADATA_FILE).exists() {
        return Ok(ReindexReport::of(file, &scanned, true));
    }
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.reindex"));
    let mut writer = BagWriter::open_file(dir, tmp.clone(), name, WriterOptions::default())?;
    let mut ids = BTreeMap::new();
    for (id, c) in &scanned.channels {
        let s = scanned.schemas.get(&c.schema_id);
        let offered_qos: Vec<QosProfileYaml> = c
            .metadata
            .get("offered_qos_profiles")
            .and_then(|y| serde_yaml::from_str(y).ok())
            .unwrap_or_default();
        let spec = TopicSpec {
            name: c.topic.clone(),
            type_name: s.map(|s| s.name.clone()).unwrap_or_default(),
            offered_qos,
            definition: s
                .filter(|s| !s.data.is_empty())
                .map(|s| String::from_utf8_lossy(&s.data).to_string()),
        };
        ids.insert(*id, writer.add_topic(spec)?);
    }
    for m in &scanned.messages {
        if let Some(&t) = ids.get(&m.channel_id) {
            writer.write(t, m.log_time_ns, m.publish_time_ns, &m.data)?;
        }
    }
    writer.finish()?;
    std::fs::rename(&tmp, &file).map_err(BagError::io(&file))?;
    Ok(ReindexReport::of(file, &scanned, false))
}

/// A `ros2 bag info`-like description of the bag in `dir`; for a bag that was not closed,
/// what its complete chunks hold and how to recover them.
pub fn describe(dir: &Path) -> Result<String> {
    use std::fmt::Write as _;
    let mut out = String::new();
    match Bag::open(dir) {
        Ok(bag) => {
            let i = &bag.info;
            let size: u64 = i
                .relative_file_paths
                .iter()
                .filter_map(|p| std::fs::metadata(dir.join(p)).ok())
                .map(|m| m.len())
                .sum();
            let _ = writeln!(
                out,
                "Files:             {}",
                i.relative_file_paths.join(", ")
            );
            let _ = writeln!(out, "Bag size:          {:.1} MiB", size as f64 / 1048576.0);
            let _ = writeln!(out, "Storage id:        {}", i.storage_identifier);
            let _ = writeln!(out, "ROS Distro:        {}", i.ros_distro);
            let _ = writeln!(
                out,
                "Duration:          {:.3} s",
                i.duration.nanoseconds as f64 * 1e-9
            );
            let start = i.starting_time.nanoseconds_since_epoch;
            let _ = writeln!(out, "Start:             {:.3} s", start as f64 * 1e-9);
            let _ = writeln!(
                out,
                "End:               {:.3} s",
                (start + i.duration.nanoseconds) as f64 * 1e-9
            );
            let _ = writeln!(out, "Messages:          {}", i.message_count);
            let _ = writeln!(out, "Topic information:");
            for t in &i.topics_with_message_count {
                let _ = writeln!(
                    out,
                    "  Topic: {} | Type: {} | Count: {} | Serialization Format: {}",
                    t.topic_metadata.name,
                    t.topic_metadata.type_name,
                    t.message_count,
                    t.topic_metadata.serialization_format
                );
            }
        }
        Err(BagError::NotClosed { .. }) => {
            let file = mcap_file(dir)?;
            let s = scan(&file)?;
            let _ = writeln!(
                out,
                "{}: NOT CLOSED (no metadata.yaml{}): the recorder did not finish it.",
                dir.display(),
                if s.closed { "" } else { ", no MCAP footer" }
            );
            let _ = writeln!(
                out,
                "Readable: {} messages in {} complete chunks{}.",
                s.messages.len(),
                s.chunks,
                match (
                    s.messages.iter().map(|m| m.log_time_ns).min(),
                    s.last_log_time_ns()
                ) {
                    (Some(a), Some(b)) => format!(", {:.3} s of recording", (b - a) as f64 * 1e-9),
                    _ => String::new(),
                }
            );
            if let Some(why) = &s.stopped {
                let _ = writeln!(out, "Reading stopped at an incomplete record: {why}.");
            }
            let _ = writeln!(
                out,
                "Tools that need the index and footer (ros2 bag, rosbags) cannot open it as \
                 it is: `bag_recorder reindex {}` rewrites it as a valid bag.",
                dir.display()
            );
        }
        Err(e) => return Err(e),
    }
    Ok(out)
}
