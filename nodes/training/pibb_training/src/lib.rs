#![doc = include_str!("../README.md")]

pub mod error;
pub mod experiment;
pub mod results;
pub mod rollouts;
pub mod run;
pub mod ship;
#[cfg(feature = "testing")]
pub mod testing;

pub use error::TrainError;
pub use experiment::{Experiment, InitialPolicy, MAX_ITERATIONS, MAX_REPEATS, Prerun};
pub use rollouts::{
    EpisodeBackend, EpisodeJob, LocalBackend, MAX_THREADS, Rollout, check_threads, cores,
};
pub use run::{
    BEST_GAIT_EVALUATION, BEST_GAIT_POLICY, BestGait, Checkpoint, FinalEvaluation, IterationEvent,
    Observer, ProgressMode, RunOptions, RunSummary, run_dir, train_repeat,
};

/// Trains every repeat of `exp` in turn on `threads` threads (0 = all cores).
pub fn train(
    exp: &Experiment,
    opts: &RunOptions,
    threads: usize,
) -> Result<Vec<RunSummary>, TrainError> {
    let robot = exp.load_robot()?;
    let mut backend = LocalBackend::new(
        robot.clone(),
        exp.sim_settings(&robot),
        exp.episode.clone(),
        exp.prerun.clone(),
        threads,
    )?;
    train_with(exp, &mut backend, &robot, opts)
}

/// Trains every repeat of `exp` in turn with any episode backend.
pub fn train_with(
    exp: &Experiment,
    backend: &mut dyn EpisodeBackend,
    robot: &robot_model::RobotModel,
    opts: &RunOptions,
) -> Result<Vec<RunSummary>, TrainError> {
    (0..exp.repeats)
        .map(|r| train_repeat(exp, backend, robot, exp.repeat_seed(r), opts))
        .collect()
}
