//! The one error type of the bridge crates.

/// What can go wrong in a bridge node. Messages are lowercase and name the parameter, leg
/// or operation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BridgeError {
    /// The ROS layer failed (node, endpoint, parameter).
    #[error(transparent)]
    Glue(#[from] ros_glue::GlueError),
    /// A parameter value that is well-typed but unusable for this robot.
    #[error("parameter `{name}`: {reason}")]
    BadParameter { name: String, reason: String },
    /// A leg name the robot does not have.
    #[error("unknown leg `{leg}` (the robot's legs: {})", known.join(", "))]
    UnknownLeg { leg: String, known: Vec<String> },
    /// A leg cannot be put in the requested state.
    #[error("leg {leg}: {reason}")]
    Leg { leg: String, reason: String },
    /// The backend refused or failed an operation.
    #[error("{operation}: {reason}")]
    Backend { operation: String, reason: String },
    /// The backend does not support the operation.
    #[error("{operation} is not supported by this backend")]
    Unsupported { operation: String },
}

impl BridgeError {
    /// A [`BridgeError::Backend`] for `operation` with the error's text as reason.
    pub fn backend(operation: impl Into<String>, reason: impl std::fmt::Display) -> BridgeError {
        BridgeError::Backend {
            operation: operation.into(),
            reason: reason.to_string(),
        }
    }
}
