//! A training run killed with SIGKILL at arbitrary moments and started again with the same
//! command ends bit-identical to a run that was never interrupted (and on another thread
//! count); a finished run is not redone.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const EXPERIMENT: &str = "\
name: resume_test
robot: morf
controller: cpg_rbf
encoding: indirect
iterations: 9
repeats: 1
seed: 11
evaluate_every: 4
history_every: 2
episode: { duration_s: 1.0, settle_s: 0.1 }
";

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cpg-rbf"))
}

fn train(exp: &Path, runs: &Path, threads: &str) -> Command {
    let mut c = cli();
    c.args(["train", "--quiet", "--threads", threads, "--runs"])
        .arg(runs)
        .arg(exp)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

fn run_dir(runs: &Path) -> PathBuf {
    runs.join("resume_test/seed_11")
}

/// The run's files with the wall-clock columns and fields removed.
fn deterministic_files(runs: &Path) -> Vec<(String, String)> {
    let dir = run_dir(runs);
    let mut out = Vec::new();
    for name in [
        "latest_policy.yaml",
        "best_policy.yaml",
        "history.csv",
        "final.json",
    ] {
        let text =
            std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        out.push((name.to_string(), text));
    }
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let log: Vec<String> = log
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string()) // drop wall_time_s
        .collect();
    out.push(("log.csv".into(), log.join("\n")));
    out.push((
        "checkpoint.json".into(),
        pibb_training::testing::checkpoint_without_wall_time(&dir),
    ));
    out
}

fn committed_iteration(runs: &Path) -> u64 {
    std::fs::read_to_string(run_dir(runs).join("checkpoint.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["pibb"]["iteration"].as_u64())
        .unwrap_or(0)
}

#[test]
fn sigkilled_run_resumes_bit_identical_and_finished_run_is_not_redone() {
    let dir = tempfile::tempdir().unwrap();
    let exp = dir.path().join("resume_test.yaml");
    std::fs::write(&exp, EXPERIMENT).unwrap();

    let reference = dir.path().join("reference");
    let out = train(&exp, &reference, "1").output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Kill the run at several moments: right after start, mid-iteration, after commits.
    let resumed = dir.path().join("resumed");
    let delays_ms = [0u64, 150, 400, 90, 700, 250];
    let mut kills = 0;
    for delay in delays_ms {
        let mut child = train(&exp, &resumed, "2").spawn().unwrap();
        let start = Instant::now();
        let before = committed_iteration(&resumed);
        while start.elapsed() < Duration::from_millis(delay) {
            std::thread::sleep(Duration::from_millis(5));
        }
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        child.wait().unwrap();
        assert!(
            committed_iteration(&resumed) >= before,
            "a kill lost committed work"
        );
    }
    assert!(kills >= 3, "only {kills} runs were killed before finishing");
    let out = train(&exp, &resumed, "2").output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let (a, b) = (
        deterministic_files(&reference),
        deterministic_files(&resumed),
    );
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(
            x == y,
            "{name} differs between the uninterrupted and the killed-and-resumed run"
        );
    }

    // Finished: a new start does no work and changes nothing.
    let before = std::fs::read_to_string(run_dir(&resumed).join("checkpoint.json")).unwrap();
    let out = train(&exp, &resumed, "2").output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("9 iterations (resumed at 9)"), "{stdout}");
    let after = std::fs::read_to_string(run_dir(&resumed).join("checkpoint.json")).unwrap();
    assert_eq!(before, after, "a finished run was redone");
}

#[test]
fn a_different_experiment_in_the_same_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let exp = dir.path().join("e.yaml");
    std::fs::write(&exp, EXPERIMENT.replace("iterations: 9", "iterations: 1")).unwrap();
    let runs = dir.path().join("runs");
    assert!(train(&exp, &runs, "1").output().unwrap().status.success());
    std::fs::write(
        &exp,
        EXPERIMENT
            .replace("iterations: 9", "iterations: 1")
            .replace("seed: 11", "seed: 11\npibb: {temperature: 5}"),
    )
    .unwrap();
    let out = train(&exp, &runs, "1").output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("different experiment"), "{err}");
}
