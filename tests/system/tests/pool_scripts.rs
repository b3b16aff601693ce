//! `launch_scripts/episode_workers.sh` and `launch_scripts/train_pool.sh` (and the argument
//! checks of `train_paper_experiments.sh --pool`) as a user runs
//! them, on this build's executables (`CPG_RBF_BIN_DIR`) and a private ROS_DOMAIN_ID: two
//! workers on this host and a trainer on them finish a short experiment (the run's files
//! written, the trainer's log naming both workers); SIGTERM stops the workers; bad
//! arguments are refused before anything starts.

mod common;

use std::path::Path;
use std::process::{Child, Command};
use std::time::Duration;

use common::{launch_script, wait_bounded};

/// `launch_scripts/<name>` with `args` and `env` on `domain`, logging at info to `log`.
fn run(name: &str, args: &[&str], env: &[(&str, &str)], domain: u16, log: &Path) -> Child {
    let env = [&[("RUST_LOG", "info")], env].concat();
    launch_script(name, args, &env, domain, log)
}

#[test]
fn workers_on_this_host_and_a_trainer_on_them_finish_an_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let exp = dir.path().join("script_pool.yaml");
    std::fs::write(
        &exp,
        "name: script_pool\nrobot: morf\ncontroller: cpg_rbf\nencoding: indirect\n\
         iterations: 2\nrepeats: 1\nseed: 3\nevaluate_every: 2\n\
         episode: { duration_s: 0.5, settle_s: 0.05 }\n",
    )
    .unwrap();
    let domain = ros_glue::private_domain_id(185);
    let wlog = dir.path().join("workers.log");
    let tlog = dir.path().join("trainer.log");
    let runs = dir.path().join("runs");
    let mut workers = run(
        "episode_workers.sh",
        &["2"],
        &[("CAPACITY", "1")],
        domain,
        &wlog,
    );
    let mut trainer = run(
        "train_pool.sh",
        &[exp.to_str().unwrap()],
        &[("RUNS_DIR", runs.to_str().unwrap())],
        domain,
        &tlog,
    );
    let status = wait_bounded(&mut trainer, Duration::from_secs(300), &tlog);
    let text = std::fs::read_to_string(&tlog).unwrap();
    assert!(status.success(), "train_pool.sh failed ({status}):\n{text}");
    assert!(
        runs.join("script_pool/seed_3/checkpoint.json").is_file(),
        "{text}"
    );
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap()
        .trim()
        .to_lowercase()
        .replace(|c: char| !c.is_ascii_alphanumeric() && c != '_', "_");
    for k in [1, 2] {
        let name = format!("worker_{host}_{k}");
        assert!(
            text.contains(&format!("episode worker /{name} joined")),
            "{name} was not used:\n{text}"
        );
    }
    // SIGTERM stops both workers and the script.
    let ok = Command::new("kill")
        .args(["-TERM", &workers.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
    let status = wait_bounded(&mut workers, Duration::from_secs(20), &wlog);
    assert_eq!(
        status.code(),
        Some(143),
        "{}",
        std::fs::read_to_string(&wlog).unwrap()
    );
}

#[test]
fn bad_arguments_are_refused_before_anything_starts() {
    let dir = tempfile::tempdir().unwrap();
    let domain = ros_glue::private_domain_id(185);
    for (script_name, args, env, needle) in [
        (
            "episode_workers.sh",
            vec!["0"],
            vec![],
            "COUNT must be 1..64",
        ),
        (
            "episode_workers.sh",
            vec!["two"],
            vec![],
            "COUNT must be 1..64",
        ),
        (
            "episode_workers.sh",
            vec![],
            vec![("CAPACITY", "all")],
            "CAPACITY must be a count",
        ),
        ("train_pool.sh", vec![], vec![], "usage"),
        (
            "train_pool.sh",
            vec!["no/such/experiment.yaml"],
            vec![],
            "no experiment file",
        ),
        (
            "train_paper_experiments.sh",
            vec!["--pool", "--concurrent", "0"],
            vec![],
            "--concurrent must be 1..17",
        ),
        (
            "train_paper_experiments.sh",
            vec!["--pool", "--concurrent", "18"],
            vec![],
            "--concurrent must be 1..17",
        ),
        (
            "train_paper_experiments.sh",
            vec!["--pool", "--iterations", "many"],
            vec![],
            "--iterations must be 1..100000",
        ),
        (
            "train_paper_experiments.sh",
            vec!["--pool", "--threads", "2"],
            vec![],
            "'--threads' is not an option of --pool",
        ),
    ] {
        let log = dir.path().join("refused.log");
        let mut child = run(script_name, &args, &env, domain, &log);
        let status = wait_bounded(&mut child, Duration::from_secs(20), &log);
        let text = std::fs::read_to_string(&log).unwrap();
        assert_eq!(status.code(), Some(2), "{script_name} {args:?}: {text}");
        assert!(text.contains(needle), "{script_name} {args:?}: {text}");
    }
}
