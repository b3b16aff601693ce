//! What the manager must not forget when it is restarted (SIGKILL included) while the rest
//! of the suite runs: the active policy (an operator's swap) and the broken legs with the
//! source that broke each. Saved to a small file after every change (written to a
//! temporary file and renamed, so a kill never leaves half a file); read at start.
//!
//! A saved state is only resumed when it still describes the running system: the
//! controller's `~/state` says it runs the saved policy (see `node`). A stale file from
//! an earlier session is ignored.

use std::{
    collections::BTreeMap,
    path::{Path, PathBuf},
};

use serde::{Deserialize, Serialize};

/// Larger state files are refused (a real one is a few hundred bytes).
pub const MAX_STATE_FILE_BYTES: u64 = 64 * 1024;

/// The saved state.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedState {
    /// The active policy ("" if none).
    pub active_policy: String,
    /// Broken leg -> the source that broke it (`FaultSource::as_str`).
    pub broken_legs: BTreeMap<String, String>,
}

/// The default state file of a node: `$ROS_HOME/cpg_rbf/` (ROS_HOME defaults to
/// `~/.ros`), one file per domain id and node name, so that managers on other domains or
/// under other names do not share it.
pub fn default_state_file(domain_id: u16, fully_qualified_name: &str) -> PathBuf {
    let home = std::env::var_os("ROS_HOME")
        .filter(|h| !h.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".ros")))
        .unwrap_or_else(|| PathBuf::from(".ros"));
    let name: String = fully_qualified_name
        .trim_start_matches('/')
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    home.join("cpg_rbf")
        .join(format!("{name}_domain{domain_id}.state.json"))
}

/// Writes `state` to `path` atomically (a temporary file beside it, then a rename).
pub fn save(path: &Path, state: &SavedState) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let text = serde_json::to_string_pretty(state).map_err(std::io::Error::other)?;
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

/// Reads a saved state: `Ok(None)` if there is no file; an error naming the file for a
/// file that is too large or not a state.
pub fn load(path: &Path) -> Result<Option<SavedState>, String> {
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    if meta.len() > MAX_STATE_FILE_BYTES {
        return Err(format!(
            "{}: {} bytes, more than a state file may have ({MAX_STATE_FILE_BYTES})",
            path.display(),
            meta.len()
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saves_and_loads_and_refuses_bad_files_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/pm.state.json");
        assert_eq!(load(&path), Ok(None));
        let s = SavedState {
            active_policy: "morf_d_semi_indirect".into(),
            broken_legs: [("R2".to_string(), "joint_tracking".to_string())].into(),
        };
        save(&path, &s).unwrap();
        assert_eq!(load(&path), Ok(Some(s)));
        std::fs::write(&path, "{\"active\": 1}").unwrap();
        let e = load(&path).unwrap_err();
        assert!(e.contains("pm.state.json"), "{e}");
        std::fs::write(&path, vec![b' '; 100_000]).unwrap();
        let e = load(&path).unwrap_err();
        assert!(e.contains("more than"), "{e}");
    }

    #[test]
    fn the_default_file_is_per_domain_and_node() {
        let a = default_state_file(3, "/policy_manager");
        let b = default_state_file(4, "/policy_manager");
        let c = default_state_file(3, "/robot2/policy_manager");
        assert_ne!(a, b);
        assert_ne!(a, c);
        assert!(
            a.to_string_lossy()
                .ends_with("policy_manager_domain3.state.json")
        );
    }
}
