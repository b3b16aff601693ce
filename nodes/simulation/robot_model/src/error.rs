//! The one error type of the crate: every variant names the file and the element or field.

use std::path::PathBuf;

/// What can go wrong loading a robot folder. Messages are lowercase, start with the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// robot.yaml is not valid YAML for the format (syntax, unknown or mistyped keys).
    #[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}:{}", column.unwrap_or(0))).unwrap_or_default())]
    Yaml {
        path: PathBuf,
        /// 1-based line, when the parser knows it.
        line: Option<usize>,
        column: Option<usize>,
        message: String,
    },
    /// A required key is missing (after following `extends`).
    #[error("{}: missing key `{field}`", path.display())]
    MissingField { path: PathBuf, field: String },
    /// The URDF could not be parsed.
    #[error("{}: urdf parse error: {message}", path.display())]
    UrdfParse { path: PathBuf, message: String },
    /// The URDF parses but is not something this project can simulate (element named).
    #[error("{}: {element}: {reason}", path.display())]
    Urdf {
        path: PathBuf,
        /// e.g. `link "l1_tibia" inertial` or `joint "l1_cf" limit`.
        element: String,
        reason: String,
    },
    /// robot.yaml names a joint or link that the URDF does not have.
    #[error("{}: {field}: {kind} `{name}` is not in {}", path.display(), urdf.display())]
    NotInUrdf {
        path: PathBuf,
        field: String,
        /// "joint" or "link".
        kind: &'static str,
        name: String,
        urdf: PathBuf,
    },
    /// The same name twice where names must be unique.
    #[error("{}: {field}: `{name}` appears more than once", path.display())]
    Duplicate {
        path: PathBuf,
        field: String,
        name: String,
    },
    /// A value in robot.yaml that is out of range or inconsistent with the URDF.
    #[error("{}: {field}: {reason}", path.display())]
    InvalidValue {
        path: PathBuf,
        field: String,
        reason: String,
    },
    /// The assembled robot failed the core's own checks.
    #[error("{}: {source}", path.display())]
    Spec {
        path: PathBuf,
        #[source]
        source: cpg_rbf::CoreError,
    },
    /// `extends` chains that loop or go too deep.
    #[error("{}: extends: {reason}", path.display())]
    Extends { path: PathBuf, reason: String },
    /// No robot folder of that name.
    #[error("robot `{name}` not found (looked in {}); set CPG_RBF_ROBOTS_DIR to the robots/ folder", searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    RobotNotFound {
        name: String,
        searched: Vec<PathBuf>,
    },
}

impl ModelError {
    pub(crate) fn invalid(
        path: &std::path::Path,
        field: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        ModelError::InvalidValue {
            path: path.to_path_buf(),
            field: field.into(),
            reason: reason.into(),
        }
    }
}
