//! The one error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong recording, reading or recovering a bag.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BagError {
    /// The output folder of a new recording exists and is not empty (as `ros2 bag record`,
    /// a recording never overwrites one).
    #[error(
        "output folder {} exists and is not empty: choose another `output` or remove it",
        path.display()
    )]
    OutputExists {
        /// The folder.
        path: PathBuf,
    },
    /// A file or folder could not be created, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The MCAP library refused to write or read a record.
    #[error("{}: MCAP: {source}", path.display())]
    Mcap {
        /// The MCAP file.
        path: PathBuf,
        /// The library's error.
        source: mcap::McapError,
    },
    /// A bag folder without `metadata.yaml`: a recorder that was killed (SIGKILL, power
    /// loss) never wrote it.
    #[error(
        "{} has no metadata.yaml: the recording was not closed (recorder killed?); \
         `bag_recorder reindex {}` recovers every complete chunk of its MCAP file",
        dir.display(),
        dir.display()
    )]
    NotClosed {
        /// The bag folder.
        dir: PathBuf,
    },
    /// `metadata.yaml` is not rosbag2 metadata.
    #[error("{}: not rosbag2 metadata: {reason}", path.display())]
    BadMetadata {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The bag uses a storage other than MCAP.
    #[error("{}: storage `{storage}` is not supported (only mcap)", path.display())]
    UnsupportedStorage {
        /// The metadata file.
        path: PathBuf,
        /// Its `storage_identifier`.
        storage: String,
    },
    /// A file is larger than this crate reads into memory.
    #[error("{}: {bytes} bytes is more than the {limit} bytes this reader loads", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// A message's payload is not CDR of the expected type.
    #[error("topic {topic}: message {index} is not a CDR {type_name}: {reason}")]
    Decode {
        /// The topic.
        topic: String,
        /// Index of the message on its topic (0-based).
        index: usize,
        /// The expected ROS type.
        type_name: String,
        /// The decoder's complaint.
        reason: String,
    },
    /// A recorder setting is out of range or malformed.
    #[error("parameter `{name}`: {reason}")]
    BadSetting {
        /// The parameter.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Too many topics for one MCAP file (65535 channels).
    #[error("too many topics: at most {limit} per bag")]
    TooManyTopics {
        /// The limit.
        limit: usize,
    },
    /// The DDS side (participant, topic, reader) refused.
    #[error("DDS: {what}: {reason}")]
    Dds {
        /// What was being created.
        what: String,
        /// The middleware's message.
        reason: String,
    },
    /// The ROS layer failed: the node, a parameter.
    #[error(transparent)]
    Ros(#[from] ros_glue::GlueError),
    /// The recorder's own thread ([`crate::RecorderThread`]) could not start or ended early.
    #[error("the recorder thread: {reason}")]
    Thread {
        /// What happened to it.
        reason: String,
    },
    /// The writer thread stopped before the recording ended (its own error is logged).
    #[error("the bag writer stopped unexpectedly: {reason}")]
    WriterGone {
        /// Why, as far as known.
        reason: String,
    },
}

impl BagError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> BagError {
        let path = path.into();
        move |source| BagError::Io { path, source }
    }

    pub(crate) fn mcap(path: impl Into<PathBuf>) -> impl FnOnce(mcap::McapError) -> BagError {
        let path = path.into();
        move |source| BagError::Mcap { path, source }
    }
}

/// Results of this crate.
pub type Result<T, E = BagError> = std::result::Result<T, E>;
