//! The one error type of the crate.

use std::path::PathBuf;

/// Everything the controller can refuse or fail at. Messages are lowercase and name the
/// parameter, file or field to fix.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControllerError {
    /// The ROS layer failed: the node, a parameter, an endpoint, the clock.
    #[error(transparent)]
    Ros(#[from] ros_glue::GlueError),
    /// A robot folder could not be loaded (parameter `robot`, or a policy's `robot` field).
    #[error("robot `{name}`: {source}")]
    Robot {
        /// The robot name.
        name: String,
        /// What robot_model said.
        #[source]
        source: Box<robot_model::ModelError>,
    },
    /// The policy file of parameter `policy_file` could not be loaded.
    #[error("parameter policy_file: {source}")]
    PolicyFile {
        /// The file.
        path: PathBuf,
        /// What the core said (names the file and field).
        #[source]
        source: cpg_rbf::CoreError,
    },
    /// A `cpg_rbf_msgs/msg/Policy` message that is not a valid policy.
    #[error("policy message `{name}`: {source}")]
    BadPolicyMessage {
        /// The `name` field of the message.
        name: String,
        /// What is wrong (names the field).
        #[source]
        source: std::sync::Arc<cpg_rbf::CoreError>,
    },
    /// The policy of parameter `policy_file` loads but cannot be started on this robot.
    #[error("parameter policy_file {}: {source}", path.display())]
    PolicyFileRefused {
        /// The file.
        path: PathBuf,
        /// Why it cannot run (a misfit, another control rate).
        #[source]
        source: Box<ControllerError>,
    },
    /// A valid policy that cannot drive the running robot.
    #[error("policy `{policy}` (robot {robot}) does not fit: {reason}")]
    Misfit {
        /// Policy name.
        policy: String,
        /// The robot it was made for.
        robot: String,
        /// Why not.
        reason: String,
    },
    /// A policy trained at another control rate (it would walk at another frequency).
    #[error(
        "policy `{policy}` was trained at network.rate_hz = {policy_rate_hz} Hz, the controller runs at rate_hz = {rate_hz} Hz"
    )]
    RateMismatch {
        /// Policy name.
        policy: String,
        /// Its rate.
        policy_rate_hz: f64,
        /// The controller's `rate_hz` parameter.
        rate_hz: f64,
    },
    /// The rate limiter's settings (speed limits, joint limits) cannot be used.
    #[error(transparent)]
    RateLimit(#[from] rate_limiter::RateLimitError),
    /// A setting (parameter or derived value) out of its range.
    #[error("setting {name}: {reason}")]
    BadSetting {
        /// Parameter or field name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
}
