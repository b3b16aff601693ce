//! Episodes per second on a pool of episode workers over DDS (loopback, workers in this
//! process, each with its own DDS participant) against the in-process backend at the same
//! parallelism, run in the same process, medians of rounds; and the per-episode overhead of
//! the pool (one worker, one slot, against one in-process thread). Every pool batch is
//! checked bit-identical to the in-process one.
//!
//! `cargo bench -p pibb_trainer --bench pool` (`BENCH_ROUNDS`, default 3; `BENCH_EPISODES`
//! per batch, default 8; the experiment's settings are config/experiments/morf_indirect.yaml's).

#[path = "../tests/common/mod.rs"]
mod common;

use sample_stats::median;
use std::time::{Duration, Instant};

use common::{node, worker};
use pibb_trainer::{ClientRequest, DdsBackend, PoolSettings, make_client};
use pibb_training::{EpisodeBackend, EpisodeJob, Experiment, LocalBackend};
use ros_glue::qos;
use tokio::sync::mpsc;

fn env_or(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Seconds per batch on a pool of workers with these capacities (fresh workers and trainer).
async fn pool_round(
    domain: u16,
    capacities: &[usize],
    exp: &Experiment,
    jobs: &[EpisodeJob],
    reference: &[pibb_training::Rollout],
) -> f64 {
    let robot = exp.load_robot().unwrap();
    let workers: Vec<_> = capacities
        .iter()
        .enumerate()
        .map(|(k, c)| worker(domain, &format!("bench_worker_{k}"), *c))
        .collect();
    let mut trainer = node("bench_trainer", domain, &[]);
    let pool = PoolSettings::default();
    let status = trainer
        .subscribe_channel(&pool.status_topic, qos::STATUS_READER, 4096)
        .unwrap();
    let (tx, mut rx) = mpsc::unbounded_channel::<ClientRequest>();
    let mut backend = DdsBackend::new(
        tokio::runtime::Handle::current(),
        status,
        tx,
        exp.rollout_settings(&robot),
        exp.robot.clone(),
        &pool,
    );
    let jobs_owned = jobs.to_vec();
    let expected = capacities.len();
    let batches = tokio::task::spawn_blocking(move || {
        // Batches to let every worker join and build its simulations (not timed), then
        // the timed one.
        while backend.tally().lock().unwrap().len() < expected {
            backend.run_batch(&jobs_owned[..1]).unwrap();
        }
        backend.run_batch(&jobs_owned).unwrap();
        let t = Instant::now();
        let out = backend.run_batch(&jobs_owned).unwrap();
        (t.elapsed().as_secs_f64(), out)
    });
    tokio::pin!(batches);
    let (seconds, out) = loop {
        tokio::select! {
            r = &mut batches => break r.unwrap(),
            Some(req) = rx.recv() => make_client(&mut trainer, req, Duration::from_secs(5)).await,
        }
    };
    assert_eq!(out, reference, "pool results differ from in-process");
    drop(workers);
    seconds
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let rounds = env_or("BENCH_ROUNDS", 3);
    let n = env_or("BENCH_EPISODES", 8);
    let root = ros_glue::workspace_root();
    let exp = Experiment::load(root.join("config/experiments/morf_indirect.yaml")).unwrap();
    let robot = exp.load_robot().unwrap();
    let policy = exp.initial_policy(&robot, exp.seed).unwrap();
    let jobs: Vec<EpisodeJob> = (0..n as u64)
        .map(|k| EpisodeJob::new(policy.clone(), 1000 + k))
        .collect();
    let local = |threads: usize| {
        let mut b = LocalBackend::new(
            robot.clone(),
            exp.sim_settings(&robot),
            exp.episode.clone(),
            exp.prerun.clone(),
            threads,
        )
        .unwrap();
        // A first batch builds the simulations (not timed).
        b.run_batch(&jobs).unwrap();
        let t = Instant::now();
        let out = b.run_batch(&jobs).unwrap();
        (t.elapsed().as_secs_f64(), out)
    };
    let reference = local(1).1;
    let mut rows: Vec<(&str, Vec<f64>)> = vec![
        ("in-process, 1 thread", vec![]),
        ("pool, 1 worker x 1 slot", vec![]),
        ("in-process, 2 threads", vec![]),
        ("pool, 1 worker x 2 slots", vec![]),
        ("pool, 2 workers x 1 slot", vec![]),
        ("pool, 4 workers x 1 slot", vec![]),
    ];
    for r in 0..rounds {
        let domain = ros_glue::private_domain_id(180);
        let (t, out) = local(1);
        assert_eq!(out, reference);
        rows[0].1.push(t);
        rows[1]
            .1
            .push(pool_round(domain, &[1], &exp, &jobs, &reference).await);
        let (t, out) = local(2);
        assert_eq!(out, reference);
        rows[2].1.push(t);
        rows[3]
            .1
            .push(pool_round(domain, &[2], &exp, &jobs, &reference).await);
        rows[4]
            .1
            .push(pool_round(domain, &[1, 1], &exp, &jobs, &reference).await);
        rows[5]
            .1
            .push(pool_round(domain, &[1, 1, 1, 1], &exp, &jobs, &reference).await);
        eprintln!("round {}/{rounds} done", r + 1);
    }
    let med: Vec<f64> = rows.iter().map(|(_, v)| median(v)).collect();
    println!(
        "pool bench: {n} MORF episodes of {:.1} s per batch, {rounds} rounds, medians",
        exp.episode.duration_s
    );
    for (k, (name, _)) in rows.iter().enumerate() {
        let base = if k < 2 { med[0] } else { med[2] };
        println!(
            "  {name:<26} {:>6.2} episodes/s  ({:.2} s per batch, {:.2}x the in-process time at the same parallelism)",
            n as f64 / med[k],
            med[k],
            med[k] / base
        );
    }
    println!(
        "  per-episode overhead of the pool (1 worker x 1 slot vs 1 thread): {:.1} ms",
        (med[1] - med[0]) / n as f64 * 1e3
    );
}
