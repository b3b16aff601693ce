//! The one error type of the simulation library.

use std::path::PathBuf;

/// What can go wrong building or driving a simulation. Messages are lowercase.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The robot folder could not be loaded.
    #[error(transparent)]
    Model(#[from] robot_model::ModelError),
    /// The URDF holds something the simulator cannot honour (named element).
    #[error("{}: {element}: {reason}", path.display())]
    Unsupported {
        path: PathBuf,
        element: String,
        reason: String,
    },
    /// A setting out of its range.
    #[error("setting {field}: {reason}")]
    InvalidSetting { field: String, reason: String },
    /// A joint-target vector of the wrong length.
    #[error("joint targets: got {got} values, the robot has {expected} joints")]
    TargetLength { got: usize, expected: usize },
    /// A leg index or name that the robot does not have.
    #[error("leg {leg}: {reason}")]
    InvalidLeg { leg: String, reason: String },
}
