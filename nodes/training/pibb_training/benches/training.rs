//! How fast a real gait is learned on this machine: MORF indirect from scratch, 3 seeds.
//!
//! ```text
//! cargo bench -p pibb_training --bench training            # 3 seeds
//! BENCH_FULL=1 cargo bench -p pibb_training --bench training  # also one 350-iteration run
//! ```
//!
//! For each seed, the shipped experiment (config/experiments/morf_indirect.yaml) with theta
//! evaluated before every iteration on its 3 episodes, `BENCH_MAX_ITERATIONS` (default 30)
//! iterations: the iterations done when theta first got the "real gait" verdict on all
//! of them, and the wall time until that evaluation (evaluations included, from the log). Target: <= 20 iterations on 3 of 3 seeds (the
//! paper's 13 simulated minutes), in no more wall time than the baseline measured in the
//! same run: 20 iterations of the paper's form of the experiment (unbounded weights clamped
//! to the joint range, eq. (5) with the body-contact term only, theta evaluated every 10
//! iterations on one episode), as the suite trained before the gait work. Medians; the
//! ratio is the one to compare across days.

use sample_stats::median;
use std::time::Instant;

use cpg_rbf::OutputMap;
use pibb_training::{Experiment, ProgressMode, RunOptions};

fn shipped() -> Experiment {
    let path = cpg_rbf::workspace_root().join("config/experiments/morf_indirect.yaml");
    Experiment::load(path).expect("the shipped experiment loads")
}

/// The experiment as the suite trained it before the gait work: the paper's clamp, eq. (5)
/// plus body contact, one evaluation episode every 10 iterations.
fn baseline(iterations: u64, seed: u64) -> Experiment {
    let mut e = shipped();
    e.network.output = OutputMap::Clamp;
    let r = &mut e.episode.reward;
    r.limit_weight = 0.0;
    r.attitude_weight = 0.0;
    r.rate_limit_weight = 0.0;
    r.height_sd_weight = 0.0;
    r.gait_weight = 0.0;
    e.evaluate_every = 10;
    e.evaluation_episodes = 1;
    e.iterations = iterations;
    e.repeats = 1;
    e.seed = seed;
    e
}

fn opts(dir: &std::path::Path) -> RunOptions {
    RunOptions {
        runs_dir: dir.to_path_buf(),
        progress: ProgressMode::Quiet,
        ..RunOptions::default()
    }
}

fn main() {
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "machine: {} cores, load average {}",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        load.trim()
    );
    let max_iterations: u64 = std::env::var("BENCH_MAX_ITERATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(30);

    let mut base_walls = Vec::new();
    for seed in 1..=3u64 {
        let dir = tempfile::tempdir().unwrap();
        let t = Instant::now();
        pibb_training::train(&baseline(20, seed), &opts(dir.path()), 0).unwrap();
        base_walls.push(t.elapsed().as_secs_f64());
    }
    let base = median(&base_walls);
    println!(
        "baseline (the paper's form, as trained before): 20 iterations in {base:.1} s median wall ({:?} s)",
        base_walls
            .iter()
            .map(|w| (w * 10.0).round() / 10.0)
            .collect::<Vec<_>>()
    );

    let mut found = 0;
    let mut walls = Vec::new();
    for seed in 1..=3u64 {
        let dir = tempfile::tempdir().unwrap();
        let mut e = shipped();
        e.repeats = 1;
        e.seed = seed;
        e.evaluate_every = 1;
        e.iterations = max_iterations;
        let run = pibb_training::train(&e, &opts(dir.path()), 0)
            .unwrap()
            .remove(0);
        // Wall time up to the iteration whose evaluation found it, from the log (the
        // final evaluation after the last iteration is not counted).
        let log = pibb_training::results::read_runs(dir.path()).unwrap()[0].runs[0]
            .log
            .clone();
        let done = run.first_real_gait_iteration;
        let wall = done
            .and_then(|first| log.iter().find(|r| r.iteration == first + 1))
            .map_or(log.last().map_or(0.0, |r| r.wall_time_s), |r| r.wall_time_s);
        match done {
            Some(first) => {
                found += usize::from(first <= 20);
                walls.push(wall);
                println!(
                    "seed {seed}: theta is a real gait after {first} iterations, {wall:.1} s wall ({:.2}x the baseline's 20 iterations)",
                    wall / base
                );
            }
            None => println!(
                "seed {seed}: no real gait within {max_iterations} iterations ({wall:.1} s wall)"
            ),
        }
    }
    println!(
        "MORF indirect from scratch: a real gait within 20 iterations on {found} of 3 seeds (target 3); median wall to it {} (target <= 1.00x the baseline)",
        if walls.is_empty() {
            "-".to_string()
        } else {
            let w = median(&walls);
            format!("{w:.1} s = {:.2}x", w / base)
        }
    );

    if std::env::var_os("BENCH_FULL").is_some() {
        let dir = tempfile::tempdir().unwrap();
        let mut e = shipped();
        e.repeats = 1;
        let t = Instant::now();
        pibb_training::train(&e, &opts(dir.path()), 0).unwrap();
        println!(
            "MORF indirect, 350 iterations: {:.1} s wall",
            t.elapsed().as_secs_f64()
        );
    }
}
