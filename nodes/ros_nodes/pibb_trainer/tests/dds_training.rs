//! PI^BB driven over DDS by a pool of episode workers (sim_bridge's worker, in this
//! process, on a private domain): the run ends bit-identical to the same experiment
//! trained in-process, with two honest workers, and with a worker that answers garbage
//! (rejected, re-run on the honest one).

mod common;

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use common::{node, worker};
use cpg_rbf_msgs::msg::EpisodeWorkerStatus;
use cpg_rbf_msgs::srv::{RunEpisode, RunEpisodeResponse};
use pibb_trainer::{Backend, PoolSettings, train};
use pibb_training::IterationEvent;
use ros_glue::{RosNode, qos};

const EXPERIMENT: &str = "\
name: dds_test
robot: morf
controller: cpg_rbf
encoding: indirect
iterations: 3
repeats: 1
seed: 5
evaluate_every: 2
physics_variation: true
episode: { duration_s: 0.5, settle_s: 0.05, reward: { body_contact_weight: 2.0 } }
";

/// A worker that announces itself like a real one and answers every request at once with
/// a non-finite return; counts the requests it got.
fn liar(domain: u16, asked: Arc<AtomicUsize>) -> RosNode {
    let mut n = node("liar", domain, &[]);
    let publisher = n
        .publisher::<EpisodeWorkerStatus>("/episode_workers", qos::LATCHED)
        .unwrap();
    n.serve::<RunEpisode, _>("~/run_episode", move |req| {
        asked.fetch_add(1, Ordering::SeqCst);
        RunEpisodeResponse {
            success: true,
            termination: "completed".into(),
            return_value: f64::NAN,
            robot: req.policy.robot.clone(),
            policy_name: req.policy.name.clone(),
            seed: req.seed,
            ..Default::default()
        }
    })
    .unwrap();
    let beat = tokio::spawn(async move {
        for sequence in 0.. {
            let status = EpisodeWorkerStatus {
                name: "/liar".into(),
                host: "test".into(),
                instance: 1,
                service: "/liar/run_episode".into(),
                capacity: 4,
                robots: vec!["morf".into()],
                sequence,
                ..Default::default()
            };
            let _ = publisher.async_publish(status).await;
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    });
    n.attach_task(beat);
    n
}

/// The run's last policy and checkpoint without its wall time.
fn files(runs: &Path) -> (String, String) {
    pibb_training::testing::policy_and_checkpoint(&runs.join("dds_test/seed_5"))
}

async fn train_both_ways(dir: &Path, trainer: &mut RosNode) -> Vec<u64> {
    let exp = dir.join("dds_test.yaml");
    std::fs::write(&exp, EXPERIMENT).unwrap();
    let events = Arc::new(std::sync::Mutex::new(Vec::<IterationEvent>::new()));
    let seen = events.clone();
    let dds = Backend::Dds(PoolSettings::default());
    let out = tokio::time::timeout(
        Duration::from_secs(300),
        train(
            trainer,
            &dds,
            dir.join("dds"),
            exp.clone(),
            0,
            Arc::new(move |e| seen.lock().unwrap().push(e.clone())),
        ),
    )
    .await
    .expect("training over DDS finished in time")
    .unwrap();
    assert_eq!(out.iterations, 3);
    assert!(out.best_policy_path.is_file());

    let local = Backend::Local { threads: 2 };
    let quiet = Arc::new(|_: &IterationEvent| {});
    train(trainer, &local, dir.join("local"), exp, 0, quiet)
        .await
        .unwrap();
    assert_eq!(
        files(&dir.join("dds")),
        files(&dir.join("local")),
        "DDS and in-process runs differ"
    );
    let iterations: Vec<u64> = events.lock().unwrap().iter().map(|e| e.iteration).collect();
    iterations
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn training_on_a_pool_of_two_equals_training_in_process() {
    let dir = tempfile::tempdir().unwrap();
    let domain = ros_glue::private_domain_id(150);
    let _a = worker(domain, "worker_a", 1);
    let _b = worker(domain, "worker_b", 1);
    let mut trainer = node("pibb_trainer", domain, &[]);
    let iterations = train_both_ways(dir.path(), &mut trainer).await;
    assert_eq!(
        iterations,
        [1, 2, 3],
        "one observer call per committed iteration"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn garbage_answers_are_rejected_and_run_elsewhere() {
    let dir = tempfile::tempdir().unwrap();
    let domain = ros_glue::private_domain_id(150);
    let asked = Arc::new(AtomicUsize::new(0));
    let _liar = liar(domain, asked.clone());
    let _honest = worker(domain, "honest", 1);
    let mut trainer = node("pibb_trainer", domain, &[]);
    train_both_ways(dir.path(), &mut trainer).await;
    assert!(
        asked.load(Ordering::SeqCst) > 0,
        "the liar was given episodes (and its answers were all rejected)"
    );
}
