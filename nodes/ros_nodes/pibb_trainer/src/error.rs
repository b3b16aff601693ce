//! The one error type of the crate.

use std::path::PathBuf;

/// What ends a training request or the node. A worker's bad answer is not one: it is
/// rejected and the episode re-run elsewhere (see [`crate::scheduler`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainerError {
    /// The ROS layer failed: the node, a parameter, an endpoint.
    #[error(transparent)]
    Ros(#[from] ros_glue::GlueError),
    /// The experiment file, its robot, a run folder or the episodes failed.
    #[error(transparent)]
    Training(#[from] pibb_training::TrainError),
    /// The blocking thread that runs the training panicked or was cancelled.
    #[error("the training thread: {0}")]
    Thread(#[from] tokio::task::JoinError),
    /// Every repeat ended without a policy.
    #[error("{}: no run produced a policy", experiment.display())]
    NoPolicy {
        /// The experiment file.
        experiment: PathBuf,
    },
}
