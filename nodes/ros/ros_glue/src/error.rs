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
        /// The error behind `reason`, if another error caused it.
        #[source]
        cause: Option<BoxError>,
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
    /// A params file is not valid YAML.
    #[error("params file {path}: {source}")]
    ParamsYaml {
        /// The file.
        path: PathBuf,
        /// The YAML parser's error.
        source: serde_yaml::Error,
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
        /// The error behind `reason` (ros2-client's name check), if any.
        #[source]
        cause: Option<BoxError>,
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
        /// The error behind `reason` (e.g. a number that does not parse), if any.
        #[source]
        cause: Option<BoxError>,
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
    #[error("DDS: cannot create {what}: {source}")]
    Dds {
        /// What was being created (participant, topic `/x`, ...).
        what: String,
        /// The error of rustdds or ros2-client.
        source: BoxError,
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
    /// A thread of the node (a ticker) could not be started.
    #[error("cannot start {what}: {source}")]
    Thread {
        /// What was started.
        what: String,
        #[source]
        source: std::io::Error,
    },
    /// The node is shutting down, or its background task ended.
    #[error("{what} is no longer running")]
    Closed {
        /// What stopped.
        what: String,
    },
}

/// Another crate's error kept as the cause of a [`GlueError`].
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Result with [`GlueError`].
pub type Result<T, E = GlueError> = std::result::Result<T, E>;

impl GlueError {
    pub(crate) fn dds(
        what: impl Into<String>,
        e: impl std::error::Error + Send + Sync + 'static,
    ) -> GlueError {
        GlueError::Dds {
            what: what.into(),
            source: Box::new(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::error::Error as _;
    use std::path::Path;

    use super::*;

    #[test]
    fn wrapped_errors_keep_their_cause() {
        // Not YAML: the parser's error is the source, and still quoted in the message.
        let e = crate::params::parse_params_yaml("a: [", Path::new("x.yaml"), "/n").unwrap_err();
        assert!(matches!(e, GlueError::ParamsYaml { .. }), "{e:?}");
        let cause = e.source().expect("a source");
        assert!(cause.downcast_ref::<serde_yaml::Error>().is_some());
        assert_eq!(e.to_string(), format!("params file x.yaml: {cause}"));

        // Our own checks have no cause.
        let e = crate::names::resolve("a//b", "/", "n", &[]).unwrap_err();
        assert!(matches!(e, GlueError::BadName { .. }), "{e:?}");
        assert!(e.source().is_none());

        let e = GlueError::dds("topic /x", std::io::Error::other("refused"));
        assert_eq!(e.to_string(), "DDS: cannot create topic /x: refused");
        let cause = e.source().expect("a source");
        assert!(cause.downcast_ref::<std::io::Error>().is_some());
    }
}
