//! Training speed and early learning on this machine (issue: "MORF indirect until walking
//! (20 iterations) <= 5 s; a full 350-iteration run <= 60 s").
//!
//! ```text
//! cargo bench -p pibb_training --bench training            # 20-iteration runs, 3 seeds
//! BENCH_FULL=1 cargo bench -p pibb_training --bench training  # also one 350-iteration run
//! ```
//!
//! For each seed: wall time of 20 iterations (K = 8 rollouts + the theta evaluation every
//! 10 iterations, all cores), then the policy theta after iteration 20 evaluated on 4 fresh
//! 5-s episodes: distance, body-ground contact, whether it walks (>= 0.25 m forward with the
//! body off the ground >= 90 % of the time). Also the time of one episode on one core, so
//! the figures can be split into physics and the rest.

use std::time::Instant;

use cpg_rbf::Policy;
use legged_sim::gait::NetworkController;
use pibb_training::{Experiment, ProgressMode, RunOptions};

fn experiment(iterations: u64, seed: u64) -> Experiment {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../config/experiments/morf_indirect.yaml");
    let mut e = Experiment::load(path).expect("the shipped experiment loads");
    e.iterations = iterations;
    e.repeats = 1;
    e.seed = seed;
    e
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "machine: {} cores, load average {}",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        load.trim()
    );
    let robot = robot_model::RobotModel::load_by_name("morf").unwrap();

    // One episode on one core.
    let e = experiment(1, 1);
    let p = e.initial_policy(&robot, 1).unwrap();
    let settings = e.rollout_settings(&robot);
    let mut one = Vec::new();
    for s in 0..7 {
        let t = Instant::now();
        settings.run(&robot, &p, s).unwrap();
        one.push(t.elapsed().as_secs_f64());
    }
    let episode_s = median(one);
    println!(
        "one 5-s MORF episode (+0.25 s settle), one core: {:.1} ms median (real-time factor {:.0})",
        1e3 * episode_s,
        5.25 / episode_s
    );

    let mut walls = Vec::new();
    let mut walking = 0;
    for seed in 1..=3u64 {
        let dir = tempfile::tempdir().unwrap();
        let opts = RunOptions {
            runs_dir: dir.path().to_path_buf(),
            progress: ProgressMode::Quiet,
            ..RunOptions::default()
        };
        let e = experiment(20, seed);
        let t = Instant::now();
        pibb_training::train(&e, &opts, 0).unwrap();
        let wall = t.elapsed().as_secs_f64();
        walls.push(wall);
        let theta = Policy::load(
            dir.path()
                .join(format!("morf_indirect/seed_{seed}/latest_policy.yaml")),
        )
        .unwrap();
        let eval = e.rollout_settings(&robot);
        let mut dist = Vec::new();
        let mut contact = Vec::new();
        for k in 0..4 {
            let mut c = NetworkController::new(&robot, &theta, eval.prerun).unwrap();
            let r = legged_sim::run_episode(
                &robot,
                eval.sim.as_ref().unwrap(),
                &eval.episode,
                &mut c,
                1000 + k,
            )
            .unwrap();
            dist.push(r.score.distance_m);
            contact.push(r.body_ground_contact_fraction);
        }
        let (d, c) = (
            dist.iter().sum::<f64>() / 4.0,
            contact.iter().sum::<f64>() / 4.0,
        );
        let walks = d >= 0.25 && c <= 0.1;
        walking += usize::from(walks);
        println!(
            "seed {seed}: 20 iterations in {wall:.1} s wall; theta_20 over 4 episodes: {d:.3} m per 5 s, body on the ground {:.0} % of ticks -> {}",
            100.0 * c,
            if walks { "walks" } else { "does not walk yet" }
        );
    }
    let w20 = median(walls);
    println!(
        "MORF indirect, 20 iterations: {w20:.1} s median wall (target <= 5 s: ratio {:.2}); walking by iteration 20: {walking} of 3 seeds",
        w20 / 5.0
    );
    // 20 iterations = 160 rollouts + 2 evaluations + 4 final episodes.
    let episodes = 166.0;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    println!(
        "  of which physics-bound episodes at the one-core rate: {:.1} s ({:.0} %)",
        episodes * episode_s / cores,
        100.0 * episodes * episode_s / cores / w20
    );

    if std::env::var_os("BENCH_FULL").is_some() {
        let dir = tempfile::tempdir().unwrap();
        let opts = RunOptions {
            runs_dir: dir.path().to_path_buf(),
            progress: ProgressMode::Quiet,
            ..RunOptions::default()
        };
        let t = Instant::now();
        pibb_training::train(&experiment(350, 1), &opts, 0).unwrap();
        let w = t.elapsed().as_secs_f64();
        println!(
            "MORF indirect, 350 iterations: {w:.1} s wall (target <= 60 s: ratio {:.2})",
            w / 60.0
        );
    }
}
