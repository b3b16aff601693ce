//! Every size the command line takes has a range: at 0, negative, NaN, 1e12 and 1e300 the
//! command stops at once with a message naming the argument and exit code 2 (a bad
//! argument) or 1 (a bad file), never an abort, a panic or a run. `--duration-s 1e12`
//! aborted allocating 1.4 PB, `--duration-s 1e300` panicked, `--threads 100000` spawned
//! over 6,000 threads; a seed range that does not fit in 64 bits wrapped to seed_0 and an
//! exploration variance of 1e308 failed later naming neither file nor setting.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    cpg_rbf::workspace_root()
}

const EXPERIMENT: &str = "\
name: bounds_test
robot: morf
controller: cpg_rbf
encoding: indirect
iterations: 2
repeats: 1
seed: 3
episode: { duration_s: 0.5, settle_s: 0.1 }
";

/// Runs `cpg-rbf args` (killed after 60 s); returns (exit code, stderr).
fn run(args: &[String]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cpg-rbf"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.code(), err);
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("cpg-rbf {args:?} still running after 60 s: the value was taken");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn every_size_argument_out_of_range_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let exp = dir.path().join("bounds_test.yaml");
    std::fs::write(&exp, EXPERIMENT).unwrap();
    let runs = dir.path().join("runs");
    let exp = exp.display().to_string();
    let runs = runs.display().to_string();
    let policy = repo()
        .join("config/policies/morf_indirect.yaml")
        .display()
        .to_string();
    let train = |flag: &str, v: &str| {
        vec![
            "train".into(),
            "--quiet".into(),
            "--runs".into(),
            runs.clone(),
            format!("--{flag}={v}"),
            exp.clone(),
        ]
    };
    let episode =
        |flag: &str, v: &str| vec!["episode".into(), policy.clone(), format!("--{flag}={v}")];
    let sim2sim = |flag: &str, v: &str| {
        vec![
            "sim2sim".into(),
            "--no-mujoco".into(),
            format!("--{flag}={v}"),
            policy.clone(),
        ]
    };
    let trajectories = |flag: &str, v: &str| {
        vec![
            "trajectories".into(),
            "--out".into(),
            dir.path().join("traj").display().to_string(),
            format!("--{flag}={v}"),
        ]
    };
    type Build<'a> = &'a dyn Fn(&str, &str) -> Vec<String>;
    // What no count (at least 1, at most a bound) and no length of time (positive, bounded)
    // may be.
    const BAD_COUNT: &[&str] = &["0", "-1", "NaN", "1e12", "1e300", "1000000000000"];
    const BAD_LENGTH: &[&str] = &["0", "-1", "NaN", "inf", "1e12", "1e300"];
    let cases: [(Build, &str, &[&str]); 8] = [
        // 0 threads is every core (documented), not an error.
        (
            &train,
            "threads",
            &["-1", "NaN", "1e12", "1e300", "1000000000000", "100000"],
        ),
        (&train, "iterations", BAD_COUNT),
        (&train, "repeats", BAD_COUNT),
        (&train, "stop-after", BAD_COUNT),
        (&episode, "duration-s", BAD_LENGTH),
        (&sim2sim, "seeds", BAD_COUNT),
        (&trajectories, "periods", BAD_LENGTH),
        // Seeds are any 64-bit number; a negative or fractional one is not.
        (
            &episode,
            "seed",
            &["-1", "NaN", "1e12", "1e300", "18446744073709551616"],
        ),
    ];
    let mut n = 0;
    for (build, flag, values) in cases {
        for v in values {
            let args = build(flag, v);
            let t0 = Instant::now();
            let (code, err) = run(&args);
            assert_eq!(code, Some(2), "{args:?}: exit {code:?}:\n{err}");
            assert!(
                err.contains(&format!("--{flag}")) && err.contains("error"),
                "{args:?}: the message does not name --{flag}:\n{err}"
            );
            assert!(!err.contains("panicked"), "{args:?}:\n{err}");
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "{args:?}: {:?}",
                t0.elapsed()
            );
            n += 1;
        }
    }
    eprintln!("{n} out-of-range arguments refused");
    assert!(!Path::new(&runs).exists(), "no training run was started");
}

#[test]
fn bad_settings_from_a_file_or_their_combination_name_the_file_and_setting() {
    let dir = tempfile::tempdir().unwrap();
    let runs = dir.path().join("runs");
    for (name, text, extra, needle) in [
        (
            "variance.yaml",
            format!("{EXPERIMENT}pibb: {{exploration_variance: 1.0e308}}\n"),
            vec![],
            "pibb.exploration_variance",
        ),
        (
            "long_episode.yaml",
            EXPERIMENT.replace("duration_s: 0.5", "duration_s: 1.0e12"),
            vec![],
            "episode.duration_s",
        ),
        (
            "seeds.yaml",
            EXPERIMENT.to_string(),
            vec!["--seed=18446744073709551615", "--repeats=2"],
            "do not fit in 64 bits",
        ),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let mut args: Vec<String> = vec!["train".into(), "--quiet".into(), "--runs".into()];
        args.push(runs.display().to_string());
        args.extend(extra.iter().map(|s| s.to_string()));
        args.push(path.display().to_string());
        let (code, err) = run(&args);
        assert_eq!(code, Some(1), "{args:?}:\n{err}");
        assert!(
            err.contains(name) && err.contains(needle),
            "{args:?}:\n{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(!runs.exists(), "no training run was started");
}
