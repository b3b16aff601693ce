//! The trainer's pool of episode workers as executables, and the in-process run every pool
//! run must equal.

use std::path::{Path, PathBuf};

use pibb_training::testing::policy_and_checkpoint;
use pibb_training::{Experiment, ProgressMode, RunOptions};

use super::NodeProcess;

/// The pool tests' experiment `pool_test` (seed 9): `iterations` of MORF's rollouts, episodes
/// of `duration_s`.
pub fn experiment(iterations: u32, duration_s: f64) -> String {
    format!(
        "\
name: pool_test
robot: morf
controller: cpg_rbf
encoding: indirect
iterations: {iterations}
repeats: 1
seed: 9
evaluate_every: 3
episode: {{ duration_s: {duration_s}, settle_s: 0.05 }}
"
    )
}

/// An `episode_worker` named `name` that takes one episode at a time.
pub fn worker(domain: u16, name: &str, logs: &Path) -> NodeProcess {
    worker_in(None, domain, name, &[], logs)
}

/// [`worker`] in network namespace `netns` with extra environment variables `env`.
pub fn worker_in(
    netns: Option<&str>,
    domain: u16,
    name: &str,
    env: &[(&str, &str)],
    logs: &Path,
) -> NodeProcess {
    NodeProcess::start_in(
        netns,
        system_tests::exe("episode_worker"),
        domain,
        &[
            "--ros-args",
            "-r",
            &format!("__node:={name}"),
            "-p",
            "capacity:=1",
        ],
        env,
        logs,
    )
}

/// A `pibb_trainer` that trains the experiment in file `exp` into the folder `runs`.
pub fn trainer(domain: u16, exp: &Path, runs: &Path, logs: &Path) -> NodeProcess {
    trainer_in(None, domain, exp, runs, &[], logs)
}

/// [`trainer`] in network namespace `netns` with extra ROS arguments `extra` (`-p x:=1`).
pub fn trainer_in(
    netns: Option<&str>,
    domain: u16,
    exp: &Path,
    runs: &Path,
    extra: &[&str],
    logs: &Path,
) -> NodeProcess {
    let (exp, runs) = (
        format!("experiment:={}", exp.display()),
        format!("runs_dir:={}", runs.display()),
    );
    let args = [&["--ros-args", "-p", &exp, "-p", &runs], extra].concat();
    NodeProcess::start_in(
        netns,
        system_tests::exe("pibb_trainer"),
        domain,
        &args,
        &[],
        logs,
    )
}

/// A test's folder for one pool run: `logs/`, the experiment file `<name>.yaml` holding
/// `experiment`, and `dds/`, where the pool's runs go.
pub struct PoolFolder {
    pub dir: tempfile::TempDir,
    pub logs: PathBuf,
    pub exp: PathBuf,
    pub runs: PathBuf,
}

impl PoolFolder {
    pub fn new(name: &str, experiment: &str) -> PoolFolder {
        let dir = tempfile::tempdir().unwrap();
        let logs = dir.path().join("logs");
        std::fs::create_dir(&logs).unwrap();
        let exp = dir.path().join(format!("{name}.yaml"));
        std::fs::write(&exp, experiment).unwrap();
        let runs = dir.path().join("dds");
        PoolFolder {
            dir,
            logs,
            exp,
            runs,
        }
    }

    /// Trains the experiment in-process into `local/` and asserts that the pool's run
    /// ended with the same files ([`assert_equals_in_process`]).
    pub fn assert_equals_in_process(&self, what: &str) {
        assert_equals_in_process(&self.exp, &self.runs, &self.dir.path().join("local"), what);
    }
}

/// Quiet, uninterrupted training into `runs`.
fn quietly_into(runs: &Path) -> RunOptions {
    RunOptions {
        runs_dir: runs.to_path_buf(),
        progress: ProgressMode::Quiet,
        stop_after: None,
        observer: None,
    }
}

/// Trains the experiment in file `exp` in-process into `local` (the reference) and asserts
/// that its run under `pool_runs` ended with the same policy and checkpoint
/// ([`policy_and_checkpoint`]); `what` names the run.
pub fn assert_equals_in_process(exp: &Path, pool_runs: &Path, local: &Path, what: &str) {
    let exp = Experiment::load(exp).unwrap();
    let reference = quietly_into(local);
    pibb_training::train(&exp, &reference, 2).unwrap();
    let pool = pibb_training::run_dir(&quietly_into(pool_runs), &exp, exp.seed);
    assert_eq!(
        policy_and_checkpoint(&pool),
        policy_and_checkpoint(&pibb_training::run_dir(&reference, &exp, exp.seed)),
        "{what} differs from the in-process one"
    );
}
