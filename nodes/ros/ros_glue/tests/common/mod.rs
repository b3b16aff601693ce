//! Helpers of the real-peer tests: see `ros_glue::testing`.

#![allow(unused_imports)]

pub use ros_glue::testing::{Peer, WAIT, node, reply_reader_matches, repo_root};
