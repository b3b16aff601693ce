//! The one error type of the crate.

use std::path::PathBuf;

/// Where a parameter value came from, for error messages and `ros2 param describe`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ParamSource {
    /// The node's own default.
    Default,
    /// A `--params-file` YAML file.
    File(PathBuf),
    /// A `-p name:=value` argument.
    CommandLine,
    /// Set at run time (`ros2 param set`, or the node itself).
    Runtime,
}

impl std::fmt::Display for ParamSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamSource::Default => write!(f, "the node's default"),
            ParamSource::File(p) => write!(f, "params file {}", p.display()),
            ParamSource::CommandLine => write!(f, "-p on the command line"),
            ParamSource::Runtime => write!(f, "a run-time set"),
        }
    }
}

/// Everything that can go wrong in the ROS glue.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GlueError {
    /// A `--ros-args` argument was not understood.
    #[error("bad ROS argument `{arg}`: {reason}")]
    BadRosArg {
        /// The argument as given.
        arg: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A params file could not be read.
    #[error("cannot read params file {path}: {source}")]
    ParamsFileIo {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A params file is not valid YAML, or not in `node: ros__parameters:` form.
    #[error("params file {path}: {reason}")]
    ParamsFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A parameter value has the wrong type or is out of range.
    #[error("parameter `{name}` (from {source_}): {reason}")]
    BadParam {
        /// The parameter name.
        name: String,
        /// Where the bad value came from.
        source_: ParamSource,
        /// What is wrong with it.
        reason: String,
    },
    /// A parameter was given (file or `-p`) that the node never declared.
    #[error("parameter `{name}` (from {source_}) is not a parameter of node {node}")]
    UndeclaredParam {
        /// The parameter name.
        name: String,
        /// Where it was given.
        source_: ParamSource,
        /// The node's fully qualified name.
        node: String,
    },
    /// Files or `-p` gave parameters the node never declared (typos, wrong node key).
    #[error("node {node} has no parameter(s) {}", .given.join(", "))]
    UnusedParams {
        /// The node's fully qualified name.
        node: String,
        /// Each unknown name with where it was given, e.g. `typo (from -p on the command line)`.
        given: Vec<String>,
    },
    /// A parameter was declared twice.
    #[error("parameter `{name}` is declared twice")]
    DuplicateParam {
        /// The parameter name.
        name: String,
    },
    /// A topic, service or node name is not a valid ROS 2 name.
    #[error("invalid ROS name `{name}`: {reason}")]
    BadName {
        /// The name as given.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An environment variable has an unusable value.
    #[error("environment variable {var}={value:?}: {reason}")]
    BadEnv {
        /// Variable name.
        var: &'static str,
        /// Its value.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A setting has an unusable value.
    #[error("setting `{name}` = {value:?}: {reason}")]
    BadSetting {
        /// Setting name.
        name: &'static str,
        /// Its value.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The DDS layer refused to create something.
    #[error("DDS: cannot create {what}: {reason}")]
    Dds {
        /// What was being created (participant, topic `/x`, ...).
        what: String,
        /// The DDS error, as text.
        reason: String,
    },
    /// A node needs a running tokio runtime (it spawns its background tasks there).
    #[error("no tokio runtime: build the node inside #[tokio::main] or Runtime::block_on")]
    NoRuntime,
    /// Waiting for something took too long.
    #[error("timed out after {seconds} s waiting for {what}")]
    Timeout {
        /// What was awaited.
        what: String,
        /// The timeout, in seconds.
        seconds: f64,
    },
    /// The node is shutting down, or its background task ended.
    #[error("{what} is no longer running")]
    Closed {
        /// What stopped.
        what: String,
    },
}

/// Result with [`GlueError`].
pub type Result<T, E = GlueError> = std::result::Result<T, E>;

impl GlueError {
    pub(crate) fn dds(what: impl Into<String>, e: impl std::fmt::Display) -> GlueError {
        GlueError::Dds {
            what: what.into(),
            reason: e.to_string(),
        }
    }
}
