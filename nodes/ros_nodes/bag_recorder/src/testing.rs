//! Test helpers (feature `testing`): a bag as the Python `rosbags` library reads it, and
//! the benchmarks' summary of the recordings of several rounds.

use sample_stats::median;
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

/// Whether to record in the two halves of round `r` of a paired benchmark: without and
/// with a recorder, the first half alternating, so that drift over the run favours neither.
pub fn paired_round(r: usize) -> [bool; 2] {
    if r.is_multiple_of(2) {
        [false, true]
    } else {
        [true, false]
    }
}

/// Prints per topic over the recorded `rounds`: the median message rate (Hz) and payload
/// (B/s), and the messages written, dropped and lost in all rounds together.
pub fn print_rounds(rounds: &[crate::RecordReport]) {
    let mut names: Vec<&str> = Vec::new();
    for t in rounds.iter().flat_map(|r| &r.topics) {
        if !names.contains(&t.name.as_str()) {
            names.push(&t.name);
        }
    }
    println!(
        "  recorded per round (median over {} rounds):",
        rounds.len()
    );
    for name in names {
        let (mut rate_hz, mut bytes_per_s) = (Vec::new(), Vec::new());
        let (mut written, mut dropped, mut lost) = (0, 0, 0);
        for r in rounds {
            if let Some(t) = r.topics.iter().find(|t| t.name == name) {
                rate_hz.push(if t.span_s > 0.0 {
                    t.written.saturating_sub(1) as f64 / t.span_s
                } else {
                    0.0
                });
                bytes_per_s.push(t.bytes_per_s(r.recording_s));
                written += t.written;
                dropped += t.dropped_queue_full;
                lost += t.lost_in_dds;
            }
        }
        println!(
            "    {name:<28} {:>6.1} msg/s {:>9.0} B/s  ({written} written, {dropped} dropped, {lost} lost)",
            median(&rate_hz),
            median(&bytes_per_s)
        );
    }
}
