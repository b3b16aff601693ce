#![doc = include_str!("../README.md")]

pub mod config;
pub mod error;
pub mod faults;
pub mod library;
pub mod manager;
pub mod node;
mod outputs;
pub mod state;
#[cfg(feature = "testing")]
pub mod testing;
pub mod tracking;

pub use config::ManagerConfig;
pub use error::ManagerError;
pub use faults::{DIAG_KEY_JOINT, DIAG_KEY_LEG, FaultMap, FaultSource, LegSet};
pub use library::PolicyLibrary;
pub use manager::{ManagerCore, Outcome};
pub use node::{NODE_NAME, builder, run, run_until};
pub use tracking::{TrackingMonitor, TrackingSettings};
