#![doc = include_str!("../README.md")]

pub mod episode;
pub mod error;
pub mod gait;
pub mod mujoco;
pub mod sim;
mod world;

pub use episode::{
    Controller, EpisodeResult, EpisodeRunner, EpisodeSettings, MAX_EPISODE_S, RolloutSettings,
    run_episode, run_parallel,
};
pub use error::SimError;
pub use robot_model::{self, RobotModel};
pub use sim::{Imu, Sensors, SimSettings, Simulation};
pub use world::{MAX_LEGS, SPAWN_CLEARANCE_M};
