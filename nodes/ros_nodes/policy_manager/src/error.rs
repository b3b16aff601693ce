//! The one error type of the crate.

use std::path::PathBuf;

/// What the policy manager refuses at start-up. Run-time refusals (bad service
/// arguments, misfit policies) are answers, not errors: see [`crate::manager::Outcome`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ManagerError {
    /// The ROS layer failed: the node, a parameter, an endpoint.
    #[error(transparent)]
    Ros(#[from] ros_glue::GlueError),
    /// The robot of parameter `robot` could not be loaded.
    #[error("parameter robot: robot `{name}`: {source}")]
    Robot {
        /// Robot name.
        name: String,
        /// What robot_model said.
        #[source]
        source: Box<robot_model::ModelError>,
    },
    /// An entry of parameter `fault_policies` is malformed or names an unknown leg.
    #[error("parameter fault_policies[{index}] `{entry}`: {reason}")]
    FaultMap {
        /// Index of the entry.
        index: usize,
        /// The entry as given.
        entry: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The policy folder is not a folder.
    #[error("parameter policy_dir: {} is not a directory", path.display())]
    PolicyDir {
        /// The path.
        path: PathBuf,
    },
}
