//! Test helpers (feature `testing`): a bag as the Python `rosbags` library reads it.

use std::path::Path;
use std::process::Command;

/// Runs `tests/python/bag_check.py BAG` with the test venv's python (`tests/python/setup.sh`
/// makes the venv, `tests/run_all.sh` installs `rosbags` into it) and returns its JSON.
/// Panics with the command's output when the script fails or rosbags is missing.
pub fn rosbags(bag: &Path) -> serde_json::Value {
    let python = ros_glue::testing::venv_python();
    let script = ros_glue::testing::repo_root().join("tests/python/bag_check.py");
    let out = Command::new(&python)
        .arg(&script)
        .arg(bag)
        .output()
        .unwrap_or_else(|e| panic!("running {}: {e}", python.display()));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{} {} failed ({}){}:\n{stderr}",
        script.display(),
        bag.display(),
        out.status,
        if stderr.contains("No module named 'rosbags'") {
            " - install it: .venv/bin/python -m pip install -r tests/python/bag_requirements.txt \
             (tests/run_all.sh does)"
        } else {
            ""
        }
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "bag_check.py output is not JSON ({e}):\n{}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}
