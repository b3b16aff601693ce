#![doc = include_str!("../README.md")]

pub mod args;
pub mod clock;
pub mod convert;
pub mod diagnostics;
mod error;
pub mod executable;
pub mod logging;
pub mod names;
pub mod node;
pub mod param_services;
pub mod params;
pub mod qos;
pub mod service;
#[cfg(feature = "testing")]
pub mod testing;

pub use args::RosArgs;
pub use clock::{ClockJump, RosClock, Ticker};
pub use error::{BoxError, GlueError, ParamSource, Result};
pub use node::{NodeBuilder, RosNode, private_domain_id, shutdown_signal};
pub use params::{ParamValue, Params};
/// Re-exported so nodes need no direct dependency for the endpoint types.
pub use ros2_client;
pub use service::{ServiceCall, send_reply, service_channel};
/// The suite's one tick rule (crate `ticker`), re-exported for the nodes.
pub use ticker;

/// The source tree's root, where nodes look for shipped files by default (one home:
/// `cpg_rbf::workspace_root`).
pub use cpg_rbf::workspace_root;
