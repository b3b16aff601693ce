//! rapier3d simulation of a robot folder (`robots/<name>`, see the `robot_model` crate):
//!
//! * [`Simulation`]: the robot as one multibody (reduced coordinates, free base), Z up, a
//!   ground with friction, position servos with torque and speed limits, legs colliding with
//!   the ground, the body and each other, [`Sensors`] every control tick, simulated damage;
//! * [`EpisodeRunner`] / [`run_episode`] / [`run_parallel`]: the paper's 5-s episode with
//!   a settle period, scored with the core's reward (eq. 5) and cost of transport;
//! * [`gait`]: the core's network as a [`Controller`], and each robot's reference gait;
//! * [`mujoco`]: the same robot, targets and gait report in MuJoCo (sim-to-sim checks).
//!
//! ```no_run
//! use legged_sim::{EpisodeRunner, EpisodeSettings, SimSettings, Simulation, gait};
//! let mut sim = Simulation::for_robot("morf", SimSettings::default())?;
//! let mut runner = EpisodeRunner::new(&sim, EpisodeSettings::default())?;
//! let mut walk = gait::reference_gait(sim.model())?;
//! let result = runner.run(&mut sim, &mut walk, 1);
//! println!("{} m, return {}", result.score.distance_m, result.score.return_value);
//! # Ok::<(), legged_sim::SimError>(())
//! ```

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
