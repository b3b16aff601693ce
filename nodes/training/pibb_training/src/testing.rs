//! Helpers of the tests that compare training runs (feature `testing`, for dev-dependencies
//! only).

use std::path::Path;

/// The run folder `dir`'s `checkpoint.json` without its wall time (`wall_time_s`): what two
/// runs of the same experiment share however fast each ran.
pub fn checkpoint_without_wall_time(dir: &Path) -> String {
    let path = dir.join("checkpoint.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut ck: serde_json::Value = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()));
    ck["wall_time_s"] = serde_json::Value::Null;
    ck.to_string()
}

/// The run folder `dir`'s last policy (`latest_policy.yaml`) and
/// [`checkpoint_without_wall_time`]: what a run on a pool of workers shares with the same
/// experiment trained in-process.
pub fn policy_and_checkpoint(dir: &Path) -> (String, String) {
    let path = dir.join("latest_policy.yaml");
    let policy =
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (policy, checkpoint_without_wall_time(dir))
}
