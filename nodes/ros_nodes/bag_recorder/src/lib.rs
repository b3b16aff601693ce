#![doc = include_str!("../README.md")]

pub mod definitions;
mod error;
pub mod metadata;
pub mod node;
pub mod raw;
pub mod reader;
#[cfg(feature = "testing")]
pub mod testing;
pub mod writer;

pub use definitions::Definitions;
pub use error::{BagError, Result};
pub use metadata::BagInfo;
pub use node::{
    NODE_NAME, RecordReport, Recorder, RecorderConfig, RecorderThread, TopicReport, builder,
    default_topics, run, run_until,
};
pub use reader::{Bag, BagMessage, ReindexReport, Scan, decode, describe, reindex, scan};
pub use writer::{BagSummary, BagWriter, TopicId, TopicSpec, TopicStats, WriterOptions};
