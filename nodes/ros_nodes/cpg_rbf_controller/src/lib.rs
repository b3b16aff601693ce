#![doc = include_str!("../README.md")]

pub mod config;
pub mod error;
pub mod node;
pub mod runner;

pub use config::ControllerConfig;
pub use error::ControllerError;
pub use node::{NODE_NAME, builder, run, run_until, state_msg};
pub use rate_limiter::{LimitReport, RateLimiter};
pub use runner::{PolicyRunner, RunnerSettings, RunnerState, standing_policy};
