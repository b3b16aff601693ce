//! The training crate's error type.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {message}", path.display())]
    Parse { path: PathBuf, message: String },
    #[error("setting {field}: {reason}")]
    InvalidSetting { field: String, reason: String },
    /// Rollouts that could not be run (a pool of episode workers that failed at run time).
    #[error("episodes: {reason}")]
    Episodes { reason: String },
    #[error("{}: {field}: {reason}", path.display())]
    InvalidFile {
        path: PathBuf,
        field: String,
        reason: String,
    },
    /// A run folder that holds another experiment's run, or a damaged checkpoint.
    #[error("run {}: {reason}", dir.display())]
    Run { dir: PathBuf, reason: String },
    #[error(transparent)]
    Core(#[from] cpg_rbf::CoreError),
    #[error(transparent)]
    Model(#[from] robot_model::ModelError),
    #[error(transparent)]
    Sim(#[from] legged_sim::SimError),
}

impl TrainError {
    /// Attaches the file a setting error came from.
    pub fn in_file(self, path: &std::path::Path) -> TrainError {
        match self {
            TrainError::InvalidSetting { field, reason } => TrainError::InvalidFile {
                path: path.to_path_buf(),
                field,
                reason,
            },
            other => other,
        }
    }
}
