//! Helpers of the real-peer tests: see `ros_glue::testing`.

#![allow(unused_imports)]

pub use ros_glue::testing::{
    Peer, WAIT, clock_peer, node, reply_reader_matches, repo_root, sensor_peer,
};
