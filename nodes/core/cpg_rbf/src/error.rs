//! The one error type of the core.

use std::path::PathBuf;

/// Everything that can go wrong in the core. Messages are lowercase and name the field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CoreError {
    /// A robot description that the network cannot drive.
    #[error("robot {robot}: {field} {reason}")]
    InvalidRobot {
        robot: String,
        field: String,
        reason: String,
    },
    /// A setting (network, PI^BB, reward) out of its range.
    #[error("setting {field}: {reason}")]
    InvalidSetting { field: String, reason: String },
    /// A policy that does not fit the robot or is not numerically sound.
    #[error("policy {field}: {reason}")]
    InvalidPolicy { field: String, reason: String },
    /// A policy file that could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file larger than such a file may be (it is not read).
    #[error("{}: {bytes} bytes, more than the limit {limit} bytes for a {what}; not read", path.display())]
    TooLarge {
        path: PathBuf,
        what: &'static str,
        bytes: u64,
        limit: u64,
    },
    /// A policy file that is not valid YAML for the format (unknown or missing keys...).
    #[error("{}: {message}", path.display())]
    Parse { path: PathBuf, message: String },
    /// A policy file whose content is wrong; `field` names the offending key.
    #[error("{}: {field}: {reason}", path.display())]
    InvalidFile {
        path: PathBuf,
        field: String,
        reason: String,
    },
}

impl CoreError {
    /// Attaches a file path to a content error, so the user knows which file to fix.
    pub fn in_file(self, path: impl Into<PathBuf>) -> CoreError {
        let path = path.into();
        match self {
            CoreError::InvalidPolicy { field, reason }
            | CoreError::InvalidSetting { field, reason }
            | CoreError::InvalidRobot { field, reason, .. } => CoreError::InvalidFile {
                path,
                field,
                reason,
            },
            other => other,
        }
    }
}
