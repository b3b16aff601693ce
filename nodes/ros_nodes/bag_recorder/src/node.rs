//! The recorder node: finds each wanted topic's publishers by DDS discovery, subscribes with
//! a QoS that matches all of them (as `ros2 bag record` does), keeps every sample's
//! serialized bytes, and hands them over a bounded queue to a writer thread that owns the
//! bag file.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{
    Arc, Mutex,
    atomic::{AtomicU64, Ordering},
    mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError},
};
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros_glue::{GlueError, NodeBuilder, Params, RosClock, RosNode};
use rustdds::{
    DomainParticipant, QosPolicies, QosPolicyBuilder, Subscriber, TopicKind,
    discovery::DiscoveredWriterData, policy,
};

use crate::definitions::Definitions;
use crate::error::{BagError, Result};
use crate::metadata::QosProfileYaml;
use crate::raw::{RawAdapter, RawSample};
use crate::writer::{BagSummary, BagWriter, TopicId, TopicSpec, WriterOptions};

/// Default node name.
pub const NODE_NAME: &str = "bag_recorder";

/// The topics recorded by default: the suite's whole state (commands, measurements,
/// policies, faults, diagnostics, sim clock) and `/tf` if anything publishes it.
pub fn default_topics() -> Vec<String> {
    [
        "joint_trajectory",
        "joint_states",
        "imu",
        "odom",
        "active_policy",
        "leg_faults",
        "diagnostics",
        "/clock",
        "/tf",
    ]
    .map(String::from)
    .to_vec()
}

/// Parameter names.
pub mod names {
    /// Topics to record.
    pub const TOPICS: &str = "topics";
    /// Bag folder.
    pub const OUTPUT: &str = "output";
    /// Messages buffered between DDS and the writer thread.
    pub const QUEUE_DEPTH: &str = "queue_depth";
    /// Chunk size target.
    pub const CHUNK_SIZE_BYTES: &str = "chunk_size_bytes";
    /// Longest time a received message waits before its chunk is written.
    pub const FLUSH_PERIOD_S: &str = "flush_period_s";
    /// How often discovery is checked for new publishers.
    pub const DISCOVERY_PERIOD_S: &str = "discovery_period_s";
}

/// Everything the node reads from its parameters (all read-only).
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderConfig {
    /// `topics` ([`default_topics`]): names resolved like any topic of the node (relative
    /// ones under its namespace, remaps apply).
    pub topics: Vec<String>,
    /// `output` ("" = `rosbag2_<YYYY_MM_DD-HH_MM_SS>` in the working directory, as `ros2 bag
    /// record`): the bag folder; it must not exist or be empty.
    pub output: PathBuf,
    /// `queue_depth` (10000, 1..=1000000): messages waiting for the writer thread; when
    /// full, new messages are dropped and counted.
    pub queue_depth: usize,
    /// `chunk_size_bytes` (1 MiB, 1 KiB..=256 MiB): a chunk is closed at this size.
    pub chunk_size_bytes: u64,
    /// `flush_period_s` (1.0, 0.05..=60): a chunk is also closed and written at least this
    /// often, so a killed recorder loses at most this much.
    pub flush_period: Duration,
    /// `discovery_period_s` (0.2, 0.01..=10): how often new publishers are looked for (for
    /// topics still unpublished after 10 s, every 1 s at most).
    pub discovery_period: Duration,
}

impl RecorderConfig {
    /// Declares and reads the parameters.
    pub fn declare(params: &Params) -> std::result::Result<RecorderConfig, GlueError> {
        let topics: Vec<String> = params
            .declare(
                names::TOPICS,
                default_topics(),
                "topics to record (relative names resolve under the node's namespace)",
            )
            .read_only()
            .validate(|t: &Vec<String>| {
                if t.is_empty() {
                    return Err("at least one topic".into());
                }
                match t.iter().find(|n| n.trim().is_empty()) {
                    Some(_) => Err("an empty topic name".into()),
                    None => Ok(()),
                }
            })
            .get()?;
        let output: PathBuf = params
            .declare(
                names::OUTPUT,
                PathBuf::new(),
                "bag folder (must not exist or be empty); \"\" = rosbag2_<date-time> in the working directory",
            )
            .read_only()
            .get()?;
        let queue_depth: usize = params
            .declare(
                names::QUEUE_DEPTH,
                10_000usize,
                "messages buffered between DDS and the writer thread (dropped and counted when full)",
            )
            .read_only()
            .range(1.0, 1e6)
            .get()?;
        let chunk_size_bytes: u64 = params
            .declare(
                names::CHUNK_SIZE_BYTES,
                1024 * 1024u64,
                "MCAP chunk size target, bytes",
            )
            .read_only()
            .range(1024.0, 268_435_456.0)
            .get()?;
        let flush_s: f64 = params
            .declare(
                names::FLUSH_PERIOD_S,
                1.0,
                "a chunk is written at least this often, s (what a killed recorder can lose)",
            )
            .read_only()
            .range(0.05, 60.0)
            .get()?;
        let discovery_s: f64 = params
            .declare(
                names::DISCOVERY_PERIOD_S,
                0.2,
                "period of looking for new publishers, s",
            )
            .read_only()
            .range(0.01, 10.0)
            .get()?;
        let output = if output.as_os_str().is_empty() {
            PathBuf::from(default_bag_name(std::time::SystemTime::now()))
        } else {
            output
        };
        Ok(RecorderConfig {
            topics,
            output,
            queue_depth,
            chunk_size_bytes,
            flush_period: Duration::from_secs_f64(flush_s),
            discovery_period: Duration::from_secs_f64(discovery_s),
        })
    }
}

/// `rosbag2_YYYY_MM_DD-HH_MM_SS` (UTC), the name `ros2 bag record` gives a bag by default.
pub fn default_bag_name(at: std::time::SystemTime) -> String {
    let secs = at
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Civil date from days since 1970-01-01 (proleptic Gregorian).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "rosbag2_{year:04}_{month:02}_{day:02}-{:02}_{:02}_{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// `pkg::msg::dds_::Name_` -> `pkg/msg/Name` (ROS 2's DDS type names); other names as given.
pub fn ros_type_from_dds(dds: &str) -> String {
    let parts: Vec<&str> = dds.split("::").collect();
    match parts[..] {
        [pkg, kind, "dds_", name] if name.ends_with('_') => {
            format!("{pkg}/{kind}/{}", &name[..name.len() - 1])
        }
        _ => dds.to_string(),
    }
}

/// Counters of one recorded topic.
#[derive(Debug, Default)]
struct Counters {
    received: AtomicU64,
    dropped_queue_full: AtomicU64,
    lost_in_dds: AtomicU64,
}

/// What was recorded on one topic.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicReport {
    /// Absolute topic name.
    pub name: String,
    /// ROS type.
    pub type_name: String,
    /// Samples received from DDS.
    pub received: u64,
    /// Messages written to the bag.
    pub written: u64,
    /// Payload bytes written.
    pub bytes: u64,
    /// Dropped because the writer queue was full.
    pub dropped_queue_full: u64,
    /// Missing from the publishers' sequence numbers (best-effort loss, or published
    /// before the recorder matched).
    pub lost_in_dds: u64,
    /// First to last receive time on the topic, s.
    pub span_s: f64,
}

impl TopicReport {
    /// Payload bytes per second over the whole recording.
    pub fn bytes_per_s(&self, recording_s: f64) -> f64 {
        if recording_s > 0.0 {
            self.bytes as f64 / recording_s
        } else {
            0.0
        }
    }
}

/// What a recording produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordReport {
    /// The closed bag.
    pub bag: BagSummary,
    /// Per topic, in the order they were found.
    pub topics: Vec<TopicReport>,
    /// Wanted topics no publisher appeared on.
    pub never_published: Vec<String>,
    /// Recording time (start to stop), s.
    pub recording_s: f64,
}

impl std::fmt::Display for RecordReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "bag {} ({} messages, {:.2} MiB, {:.1} s)",
            self.bag.dir.display(),
            self.bag.info.message_count,
            self.bag.file_bytes as f64 / 1048576.0,
            self.recording_s
        )?;
        for t in &self.topics {
            writeln!(
                f,
                "  {:<28} {:<38} {:>7} msgs {:>9.0} B/s  dropped {} lost {}",
                t.name,
                t.type_name,
                t.written,
                t.bytes_per_s(self.recording_s),
                t.dropped_queue_full,
                t.lost_in_dds
            )?;
        }
        if !self.never_published.is_empty() {
            writeln!(f, "  not published: {}", self.never_published.join(", "))?;
        }
        Ok(())
    }
}

enum Cmd {
    Add(TopicSpec),
    Write {
        topic: usize,
        log_ns: u64,
        publish_ns: u64,
        data: Vec<u8>,
    },
    Finish,
}

struct Shared {
    tx: Mutex<Option<SyncSender<Cmd>>>,
    clock: RosClock,
}

impl Shared {
    /// Stamps and queues one message; the stamp is taken under the lock so that receive
    /// times are in queue (file) order.
    fn push(&self, topic: usize, publish_ns: u64, data: Vec<u8>, c: &Counters) -> bool {
        let guard = self.tx.lock().unwrap_or_else(|p| p.into_inner());
        let Some(tx) = guard.as_ref() else {
            return false;
        };
        let log_ns = u64::try_from(self.clock.now().to_nanos()).unwrap_or(0);
        let publish_ns = if publish_ns == 0 { log_ns } else { publish_ns };
        match tx.try_send(Cmd::Write {
            topic,
            log_ns,
            publish_ns,
            data,
        }) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) => {
                c.dropped_queue_full.fetch_add(1, Ordering::Relaxed);
                true
            }
            Err(TrySendError::Disconnected(_)) => false,
        }
    }
}

struct Live {
    name: String,
    type_name: String,
    counters: Arc<Counters>,
    task: tokio::task::JoinHandle<()>,
}

struct Wanted {
    ros_name: String,
    dds_name: String,
}

/// A recording in progress ([`Recorder::start`]); [`Recorder::stop`] closes the bag.
pub struct Recorder {
    node: RosNode,
    shared: Arc<Shared>,
    live: Arc<Mutex<Vec<Live>>>,
    pending: Arc<Mutex<Vec<String>>>,
    discovery: tokio::task::JoinHandle<()>,
    writer: Option<std::thread::JoinHandle<Result<BagSummary>>>,
    writer_done: Option<tokio::sync::oneshot::Receiver<()>>,
    started: Instant,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("node", &self.node.fully_qualified_name())
            .finish_non_exhaustive()
    }
}

fn reader_qos(reliable: bool, transient_local: bool) -> QosPolicies {
    QosPolicyBuilder::new()
        .reliability(if reliable {
            policy::Reliability::Reliable {
                max_blocking_time: rustdds::Duration::from_millis(100),
            }
        } else {
            policy::Reliability::BestEffort
        })
        .durability(if transient_local {
            policy::Durability::TransientLocal
        } else {
            policy::Durability::Volatile
        })
        .history(policy::History::KeepLast { depth: 100 })
        .build()
}

/// Whether a discovered publisher is reliable (DDS's writer default when not announced).
fn writer_reliable(w: &DiscoveredWriterData) -> bool {
    !matches!(
        w.publication_topic_data.reliability,
        Some(policy::Reliability::BestEffort)
    )
}

fn writer_transient_local(w: &DiscoveredWriterData) -> bool {
    matches!(
        w.publication_topic_data.durability,
        Some(policy::Durability::TransientLocal)
            | Some(policy::Durability::Transient)
            | Some(policy::Durability::Persistent)
    )
}

fn ts_to_ns(t: rustdds::Timestamp) -> u64 {
    u64::try_from(t.duration_since(rustdds::Timestamp::ZERO).to_nanoseconds()).unwrap_or(0)
}

impl Recorder {
    /// Creates the bag folder and starts recording on `node` (its clock stamps the
    /// messages: sim time under `use_sim_time`, then recording starts at the first
    /// `/clock`).
    pub async fn start(node: RosNode, config: RecorderConfig) -> Result<Recorder> {
        let wanted: Vec<Wanted> = config
            .topics
            .iter()
            .map(|t| {
                let ros_name = node.resolve(t).map_err(|e| BagError::BadSetting {
                    name: names::TOPICS,
                    reason: e.to_string(),
                })?;
                let dds_name = format!("rt{ros_name}");
                Ok(Wanted { ros_name, dds_name })
            })
            .collect::<Result<_>>()?;
        let bag = BagWriter::create(
            &config.output,
            WriterOptions {
                chunk_size_bytes: config.chunk_size_bytes,
                ..WriterOptions::default()
            },
        )?;
        if node.clock().is_simulated() && node.clock().try_now().is_none() {
            log::info!("waiting for /clock (use_sim_time)");
            loop {
                match node.clock().wait_for_time(Duration::from_secs(5)).await {
                    Ok(_) => break,
                    Err(GlueError::Timeout { .. }) => log::info!("still waiting for /clock"),
                    Err(e) => {
                        return Err(BagError::Dds {
                            what: "/clock".into(),
                            reason: e.to_string(),
                        });
                    }
                }
            }
        }
        let (tx, rx) = std::sync::mpsc::sync_channel(config.queue_depth);
        let (done_tx, done_rx) = tokio::sync::oneshot::channel();
        let flush = config.flush_period;
        let writer = std::thread::Builder::new()
            .name("bag_writer".into())
            .spawn(move || {
                let r = writer_loop(bag, rx, flush);
                let _ = done_tx.send(());
                r
            })
            .map_err(|e| BagError::WriterGone {
                reason: format!("cannot start the writer thread: {e}"),
            })?;
        let shared = Arc::new(Shared {
            tx: Mutex::new(Some(tx)),
            clock: node.clock().clone(),
        });
        let participant = node.dds_participant();
        let subscriber = participant
            .create_subscriber(&QosPolicyBuilder::new().build())
            .map_err(|e| BagError::Dds {
                what: "subscriber".into(),
                reason: e.to_string(),
            })?;
        let live = Arc::new(Mutex::new(Vec::new()));
        let pending = Arc::new(Mutex::new(
            wanted.iter().map(|w| w.ros_name.clone()).collect(),
        ));
        log::info!(
            "recording {} into {}",
            wanted
                .iter()
                .map(|w| w.ros_name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            config.output.display()
        );
        let discovery = tokio::spawn(discover(
            wanted,
            participant,
            subscriber,
            Arc::clone(&shared),
            Arc::clone(&live),
            Arc::clone(&pending),
            config.discovery_period,
        ));
        Ok(Recorder {
            node,
            shared,
            live,
            pending,
            discovery,
            writer: Some(writer),
            writer_done: Some(done_rx),
            started: Instant::now(),
        })
    }

    /// Topics being recorded so far.
    pub fn recorded_topics(&self) -> Vec<String> {
        self.live
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .iter()
            .map(|l| l.name.clone())
            .collect()
    }

    /// Resolves when the writer thread has stopped (an error, e.g. a full disk; or after
    /// [`Recorder::stop`]).
    pub async fn writer_stopped(&mut self) {
        match self.writer_done.as_mut() {
            Some(rx) => {
                let _ = rx.await;
                self.writer_done = None;
            }
            None => std::future::pending().await,
        }
    }

    /// Stops subscribing, writes what is queued, closes the bag (summary, footer,
    /// `metadata.yaml`) and reports.
    pub async fn stop(mut self) -> Result<RecordReport> {
        self.discovery.abort();
        let _ = (&mut self.discovery).await;
        let live: Vec<Live> =
            std::mem::take(&mut *self.live.lock().unwrap_or_else(|p| p.into_inner()));
        for l in &live {
            l.task.abort();
        }
        for l in &live {
            // Aborted tasks end at their next await.
            while !l.task.is_finished() {
                tokio::task::yield_now().await;
            }
        }
        let recording_s = self.started.elapsed().as_secs_f64();
        let tx = self
            .shared
            .tx
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take();
        let writer = self.writer.take();
        let summary = tokio::task::spawn_blocking(move || {
            if let Some(tx) = tx {
                // Blocks while the queue is full: every queued message is written first.
                let _ = tx.send(Cmd::Finish);
            }
            match writer {
                Some(w) => w.join().unwrap_or_else(|_| {
                    Err(BagError::WriterGone {
                        reason: "the writer thread panicked".into(),
                    })
                }),
                None => Err(BagError::WriterGone {
                    reason: "stopped twice".into(),
                }),
            }
        })
        .await
        .map_err(|e| BagError::WriterGone {
            reason: e.to_string(),
        })??;
        let topics = live
            .iter()
            .map(|l| {
                let w = summary
                    .topics
                    .iter()
                    .find(|t| t.spec.name == l.name)
                    .cloned();
                let (written, bytes, span_s) = w.map_or((0, 0, 0.0), |t| {
                    let span = match (t.first_ns, t.last_ns) {
                        (Some(a), Some(b)) => (b - a) as f64 * 1e-9,
                        _ => 0.0,
                    };
                    (t.messages, t.bytes, span)
                });
                TopicReport {
                    name: l.name.clone(),
                    type_name: l.type_name.clone(),
                    received: l.counters.received.load(Ordering::Relaxed),
                    written,
                    bytes,
                    dropped_queue_full: l.counters.dropped_queue_full.load(Ordering::Relaxed),
                    lost_in_dds: l.counters.lost_in_dds.load(Ordering::Relaxed),
                    span_s,
                }
            })
            .collect();
        let never_published = self
            .pending
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone();
        drop(self.node);
        Ok(RecordReport {
            bag: summary,
            topics,
            never_published,
            recording_s,
        })
    }
}

fn writer_loop(
    mut bag: BagWriter,
    rx: Receiver<Cmd>,
    flush_period: Duration,
) -> Result<BagSummary> {
    let mut ids: Vec<TopicId> = Vec::new();
    let mut next_flush = Instant::now() + flush_period;
    let result = (|| -> Result<()> {
        loop {
            let wait = next_flush.saturating_duration_since(Instant::now());
            match rx.recv_timeout(wait) {
                Ok(Cmd::Add(spec)) => ids.push(bag.add_topic(spec)?),
                Ok(Cmd::Write {
                    topic,
                    log_ns,
                    publish_ns,
                    data,
                }) => {
                    if let Some(&id) = ids.get(topic) {
                        bag.write(id, log_ns, publish_ns, &data)?;
                    }
                }
                Ok(Cmd::Finish) | Err(RecvTimeoutError::Disconnected) => return Ok(()),
                Err(RecvTimeoutError::Timeout) => {}
            }
            if Instant::now() >= next_flush {
                bag.flush()?;
                next_flush = Instant::now() + flush_period;
            }
        }
    })();
    match result {
        Ok(()) => bag.finish(),
        Err(e) => {
            log::error!(
                "writing {} failed: {e}; the file keeps every chunk written before \
                 (`bag_recorder reindex` makes it a valid bag)",
                bag.file_path().display()
            );
            Err(e)
        }
    }
}

/// After this long, topics still without a publisher are looked for every
/// [`SLOW_DISCOVERY_PERIOD`] instead of every `discovery_period_s`.
const SLOW_DISCOVERY_AFTER: Duration = Duration::from_secs(10);
const SLOW_DISCOVERY_PERIOD: Duration = Duration::from_secs(1);

#[allow(clippy::too_many_arguments)]
async fn discover(
    mut wanted: Vec<Wanted>,
    participant: DomainParticipant,
    subscriber: Subscriber,
    shared: Arc<Shared>,
    live: Arc<Mutex<Vec<Live>>>,
    pending: Arc<Mutex<Vec<String>>>,
    period: Duration,
) {
    let started = Instant::now();
    let mut tick = tokio::time::interval(period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    while !wanted.is_empty() {
        tick.tick().await;
        // Topics nobody has published for a while (e.g. /tf in simulation): look less often.
        if started.elapsed() > SLOW_DISCOVERY_AFTER && tick.period() < SLOW_DISCOVERY_PERIOD {
            tick = tokio::time::interval(SLOW_DISCOVERY_PERIOD);
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        }
        let writers = participant.discovered_writers();
        let mut still = Vec::new();
        for w in wanted.drain(..) {
            let found: Vec<&DiscoveredWriterData> = writers
                .iter()
                .filter(|d| d.publication_topic_data.topic_name == w.dds_name)
                .collect();
            if found.is_empty() {
                still.push(w);
                continue;
            }
            match subscribe(&w, &found, &participant, &subscriber, &shared, &live) {
                Ok(true) => {}
                Ok(false) => still.push(w),
                Err(e) => {
                    log::error!("{}: cannot record: {e}", w.ros_name);
                }
            }
        }
        wanted = still;
        *pending.lock().unwrap_or_else(|p| p.into_inner()) =
            wanted.iter().map(|w| w.ros_name.clone()).collect();
    }
}

/// Subscribes to one topic whose publishers were found; Ok(false): try again later.
fn subscribe(
    w: &Wanted,
    found: &[&DiscoveredWriterData],
    participant: &DomainParticipant,
    subscriber: &Subscriber,
    shared: &Arc<Shared>,
    live: &Arc<Mutex<Vec<Live>>>,
) -> Result<bool> {
    let dds_type = found[0].publication_topic_data.type_name.clone();
    let type_name = ros_type_from_dds(&dds_type);
    let reliable = found.iter().all(|d| writer_reliable(d));
    let transient_local = found.iter().all(|d| writer_transient_local(d));
    let qos = reader_qos(reliable, transient_local);
    let dds = |what: &str| {
        let what = format!("{what} for {}", w.ros_name);
        move |e: rustdds::dds::CreateError| BagError::Dds {
            what,
            reason: e.to_string(),
        }
    };
    let topic = participant
        .create_topic(w.dds_name.clone(), dds_type.clone(), &qos, TopicKind::NoKey)
        .map_err(dds("topic"))?;
    let reader = subscriber
        .create_simple_datareader_no_key::<RawSample, RawAdapter>(&topic, Some(qos))
        .map_err(dds("reader"))?;
    let definition = Definitions::suite().ros2msg(&type_name);
    if definition.is_none() {
        log::warn!(
            "{}: no message definition for {type_name}: recorded without one",
            w.ros_name
        );
    }
    let spec = TopicSpec {
        name: w.ros_name.clone(),
        type_name: type_name.clone(),
        offered_qos: found
            .iter()
            .map(|d| QosProfileYaml::offered(writer_reliable(d), writer_transient_local(d)))
            .collect(),
        definition,
    };
    let mut live_topics = live.lock().unwrap_or_else(|p| p.into_inner());
    let index = live_topics.len();
    {
        let guard = shared.tx.lock().unwrap_or_else(|p| p.into_inner());
        let Some(tx) = guard.as_ref() else {
            return Ok(true);
        };
        match tx.try_send(Cmd::Add(spec)) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => return Ok(false),
            Err(TrySendError::Disconnected(_)) => return Ok(true),
        }
    }
    log::info!(
        "recording {} ({type_name}, {}, {}; {} publisher{})",
        w.ros_name,
        if reliable { "reliable" } else { "best effort" },
        if transient_local {
            "transient local"
        } else {
            "volatile"
        },
        found.len(),
        if found.len() == 1 { "" } else { "s" }
    );
    let counters = Arc::new(Counters::default());
    let c = Arc::clone(&counters);
    let shared = Arc::clone(shared);
    let name = w.ros_name.clone();
    let task = tokio::spawn(async move {
        let stream = reader.as_async_stream();
        futures::pin_mut!(stream);
        let mut last_seq: HashMap<rustdds::GUID, i64> = HashMap::new();
        while let Some(item) = stream.next().await {
            match item {
                Ok(dcc) => {
                    c.received.fetch_add(1, Ordering::Relaxed);
                    let seq = i64::from(dcc.sequence_number);
                    if let Some(prev) = last_seq.insert(dcc.writer_guid, seq)
                        && seq > prev + 1
                    {
                        c.lost_in_dds
                            .fetch_add((seq - prev - 1) as u64, Ordering::Relaxed);
                    }
                    let publish_ns = dcc.source_timestamp().map_or(0, ts_to_ns);
                    let data = dcc.into_value().to_cdr();
                    if !shared.push(index, publish_ns, data, &c) {
                        break;
                    }
                }
                Err(e) => log::warn!("{name}: sample not read: {e}"),
            }
        }
    });
    live_topics.push(Live {
        name: w.ros_name.clone(),
        type_name,
        counters,
        task,
    });
    Ok(true)
}

/// Runs the node (built from `builder`) until SIGINT (Ctrl-C) or SIGTERM.
pub async fn run(builder: NodeBuilder) -> Result<()> {
    run_until(builder, async {
        let which = ros_glue::shutdown_signal().await;
        log::info!("{which}, stopping");
    })
    .await
}

/// Records until `shutdown` completes (or the writer fails), then closes the bag.
pub async fn run_until(
    builder: NodeBuilder,
    shutdown: impl std::future::Future<Output = ()>,
) -> Result<()> {
    let node = builder.build()?;
    let config = RecorderConfig::declare(node.params())?;
    node.params().check_all_used()?;
    let mut recorder = Recorder::start(node, config).await?;
    tokio::select! {
        _ = shutdown => {}
        _ = recorder.writer_stopped() => log::error!("the bag writer stopped; closing"),
    }
    let report = recorder.stop().await?;
    log::info!("{report}");
    Ok(())
}

/// A recorder node on a tokio runtime and thread of its own, as a separate process would
/// have it: for benchmarks that measure what recording costs the nodes next to it, and for
/// embedding in programs without a runtime.
#[derive(Debug)]
pub struct RecorderThread {
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    started: Option<std::sync::mpsc::Receiver<std::result::Result<(), String>>>,
    thread: Option<std::thread::JoinHandle<Result<RecordReport>>>,
}

impl RecorderThread {
    /// Builds the node from `builder` on the new thread and starts recording; waits until
    /// the bag exists (or starting failed).
    pub fn spawn(builder: NodeBuilder, config: RecorderConfig) -> Result<RecorderThread> {
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let (started_tx, started_rx) = std::sync::mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("bag_recorder".into())
            .spawn(move || -> Result<RecordReport> {
                let rt = tokio::runtime::Builder::new_multi_thread()
                    .worker_threads(1)
                    .enable_all()
                    .build()
                    .map_err(|e| BagError::Thread {
                        reason: format!("no tokio runtime: {e}"),
                    })?;
                rt.block_on(async move {
                    let started = async {
                        let node = builder.build()?;
                        Recorder::start(node, config).await
                    }
                    .await;
                    let recorder = match started {
                        Ok(r) => {
                            let _ = started_tx.send(Ok(()));
                            r
                        }
                        Err(e) => {
                            let _ = started_tx.send(Err(e.to_string()));
                            return Err(e);
                        }
                    };
                    let _ = stop_rx.await;
                    recorder.stop().await
                })
            })
            .map_err(|e| BagError::Thread {
                reason: format!("not started: {e}"),
            })?;
        let mut t = RecorderThread {
            stop: Some(stop_tx),
            started: Some(started_rx),
            thread: Some(thread),
        };
        if let Some(rx) = t.started.take() {
            match rx.recv() {
                Ok(Ok(())) => {}
                Ok(Err(e)) => {
                    return Err(BagError::Thread {
                        reason: format!("the recorder did not start: {e}"),
                    });
                }
                Err(_) => {
                    return Err(BagError::Thread {
                        reason: "it ended while starting".into(),
                    });
                }
            }
        }
        Ok(t)
    }

    /// Stops recording, closes the bag and reports (blocks until done).
    pub fn stop(mut self) -> Result<RecordReport> {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        match self.thread.take() {
            Some(t) => t.join().unwrap_or_else(|_| {
                Err(BagError::Thread {
                    reason: "it panicked".into(),
                })
            }),
            None => Err(BagError::Thread {
                reason: "stopped twice".into(),
            }),
        }
    }
}

/// `RosNode::builder("bag_recorder")`.
pub fn builder() -> NodeBuilder {
    RosNode::builder(NODE_NAME)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dds_type_names_become_ros_names() {
        assert_eq!(
            ros_type_from_dds("sensor_msgs::msg::dds_::JointState_"),
            "sensor_msgs/msg/JointState"
        );
        assert_eq!(
            ros_type_from_dds("cpg_rbf_msgs::msg::dds_::LegFaults_"),
            "cpg_rbf_msgs/msg/LegFaults"
        );
        assert_eq!(ros_type_from_dds("Plain"), "Plain");
    }

    #[test]
    fn default_bag_names_are_rosbag2_style_utc() {
        let t = std::time::UNIX_EPOCH + Duration::from_secs(1_700_000_000);
        assert_eq!(default_bag_name(t), "rosbag2_2023_11_14-22_13_20");
        let leap = std::time::UNIX_EPOCH + Duration::from_secs(951_782_400); // 2000-02-29
        assert_eq!(default_bag_name(leap), "rosbag2_2000_02_29-00_00_00");
    }

    #[test]
    fn the_shipped_config_file_holds_the_defaults_and_nothing_else() {
        use ros_glue::testing::{repo_root, ros_args};
        let file = repo_root().join("config/bag_recorder.yaml");
        let a = ros_args(&["--params-file", file.to_str().unwrap()]);
        let p = ros_glue::Params::new(
            "/bag_recorder",
            a.param_overrides("/bag_recorder", "bag_recorder").unwrap(),
        );
        let from_file = RecorderConfig::declare(&p).unwrap();
        p.check_all_used().expect("every entry is a parameter");
        let defaults = RecorderConfig::declare(&ros_glue::Params::new("/x", vec![])).unwrap();
        assert_eq!(
            RecorderConfig {
                output: PathBuf::new(),
                ..from_file
            },
            RecorderConfig {
                output: PathBuf::new(),
                ..defaults
            }
        );
    }

    #[test]
    fn parameters_default_and_bad_values_name_the_parameter() {
        use ros_glue::testing::ros_args;
        let p = ros_glue::Params::new("/bag_recorder", vec![]);
        let c = RecorderConfig::declare(&p).unwrap();
        assert_eq!(c.topics, default_topics());
        assert!(c.output.to_string_lossy().starts_with("rosbag2_"));
        assert_eq!(c.flush_period, Duration::from_secs(1));
        for (arg, name) in [
            ("topics:=[]", "topics"),
            ("flush_period_s:=0.0", "flush_period_s"),
            ("queue_depth:=0", "queue_depth"),
            ("chunk_size_bytes:=10", "chunk_size_bytes"),
        ] {
            let a = ros_args(&["-p", arg]);
            let p = ros_glue::Params::new(
                "/bag_recorder",
                a.param_overrides("/bag_recorder", "bag_recorder").unwrap(),
            );
            let err = RecorderConfig::declare(&p).unwrap_err().to_string();
            assert!(err.contains(name), "{arg}: {err}");
        }
    }
}
