//! The trainer's pool of episode workers with the real executables (`episode_worker`,
//! `pibb_trainer`) over DDS on loopback (a private domain): a worker SIGKILLed mid-run and
//! one started mid-run change nothing but the time; with every worker dead the trainer
//! waits, says so, and goes on when one comes back. Every run ends bit-identical to the
//! same experiment trained in-process.

mod common;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::NodeProcess;
use common::pool::{self, PoolFolder, experiment, worker};
use pibb_trainer::{Backend, PoolSettings};
use pibb_training::IterationEvent;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_killed_worker_and_a_joining_one_change_nothing_but_the_time() {
    let dir = tempfile::tempdir().unwrap();
    let logs = dir.path();
    let exp = dir.path().join("pool_test.yaml");
    // The paper's 5-s episodes (~0.1 s of wall each here): an iteration's 11 take ~0.7 s on
    // two workers, so b is running one when it is killed 150 ms into an iteration.
    std::fs::write(&exp, experiment(8, 5.0)).unwrap();
    let domain = ros_glue::private_domain_id(170);
    let _a = worker(domain, "worker_a", logs);
    let b = Arc::new(Mutex::new(Some(worker(domain, "worker_b", logs))));
    let c = Arc::new(Mutex::new(None::<NodeProcess>));
    let mut trainer = ros_glue::RosNode::builder("pibb_trainer")
        .domain_id(domain)
        .rosout(false)
        .build()
        .unwrap();

    // Kill b when iteration 2 is committed, start c when iteration 4 is.
    let commits = Arc::new(Mutex::new(Vec::<(u64, Instant)>::new()));
    let killed_at = Arc::new(Mutex::new(None::<Instant>));
    let observer = {
        let (commits, b, c, killed_at) = (commits.clone(), b.clone(), c.clone(), killed_at.clone());
        let logs = logs.to_path_buf();
        Arc::new(move |e: &IterationEvent| {
            commits.lock().unwrap().push((e.iteration, Instant::now()));
            if e.iteration == 2 {
                // Mid-iteration: 150 ms into the next one, from another thread (this one
                // trains).
                let (b, killed_at) = (b.clone(), killed_at.clone());
                std::thread::spawn(move || {
                    std::thread::sleep(Duration::from_millis(150));
                    b.lock().unwrap().as_ref().unwrap().signal("KILL");
                    *killed_at.lock().unwrap() = Some(Instant::now());
                });
            }
            if e.iteration == 4 {
                *c.lock().unwrap() = Some(worker(domain, "worker_c", &logs));
            }
        })
    };
    let pool = Backend::Dds(PoolSettings::default());
    let out = tokio::time::timeout(
        Duration::from_secs(600),
        pibb_trainer::train(
            &mut trainer,
            &pool,
            dir.path().join("dds"),
            exp.clone(),
            0,
            observer,
        ),
    )
    .await
    .expect("training on the pool finished in time")
    .unwrap();
    assert_eq!(out.iterations, 8);
    pool::assert_equals_in_process(
        &exp,
        &dir.path().join("dds"),
        &dir.path().join("local"),
        "the pool run",
    );

    let commits = commits.lock().unwrap().clone();
    let gaps: Vec<f64> = commits
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).as_secs_f64())
        .collect();
    let two_worker_iteration = gaps[0];
    let killed = killed_at.lock().unwrap().expect("b was killed");
    assert!(killed < commits[2].1, "b was killed during iteration 3");
    let after_kill = (commits[2].1 - killed).as_secs_f64();
    // The iteration under way when b died finishes on a alone: at most the heartbeat
    // timeout (1 s) + the episode b was running + a's share of b's episodes.
    let bound = 1.0 + 2.5 * two_worker_iteration + 1.0;
    println!(
        "pool: iterations every {gaps:.2?} s; the one b died in ended {after_kill:.2} s after \
         the kill (bound {bound:.2} s); tally {:?}",
        out.pool
    );
    assert!(after_kill <= bound, "{after_kill} s > {bound} s");
    assert!(
        after_kill > 0.9,
        "b was running an episode of the iteration when it died (which then waited for the \
         heartbeat timeout): {after_kill} s"
    );
    let tally = |w: &str| out.pool.get(w).cloned().unwrap_or_default();
    assert!(tally("/worker_b").episodes > 0, "b worked before it died");
    let c_tally = tally("/worker_c");
    assert!(c_tally.episodes > 0, "c was used: {:?}", out.pool);
    assert!(
        c_tally.first_result_batch.unwrap() <= c_tally.joined_batch + 1,
        "c got episodes within one iteration of joining: {c_tally:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_every_worker_dead_the_trainer_waits_says_so_and_goes_on() {
    let f = PoolFolder::new("pool_test", &experiment(4, 0.5));
    let domain = ros_glue::private_domain_id(170);
    let mut trainer = pool::trainer(domain, &f.exp, &f.runs, &f.logs);
    let limit = Duration::from_secs(120);
    // No worker yet: it waits and says so (and keeps running).
    trainer.wait_for_log("waiting for episode workers", 1, limit);
    std::thread::sleep(Duration::from_secs(2));
    trainer.assert_running();

    let a = worker(domain, "worker_a", &f.logs);
    // The first iteration committed (its checkpoint written).
    let checkpoint = f.runs.join("pool_test/seed_9/checkpoint.json");
    trainer.wait_until("an iteration", limit, || checkpoint.is_file());
    a.signal("KILL");
    let killed = Instant::now();
    trainer.wait_for_log("episode worker /worker_a lost", 1, limit);
    let noticed = killed.elapsed().as_secs_f64();
    trainer.wait_for_log("waiting for episode workers", 2, limit);
    std::thread::sleep(Duration::from_secs(3));
    trainer.assert_running();

    // The same worker name comes back (a new instance).
    let _a2 = worker(domain, "worker_a", &f.logs);
    let status = trainer.wait_exit(Duration::from_secs(300));
    let log = trainer.log_text();
    assert!(status.success(), "{log}");
    assert!(log.contains("episode workers are back"), "{log}");
    assert!(
        noticed < 2.5,
        "the dead worker was noticed {noticed:.2} s after the kill"
    );
    f.assert_equals_in_process("the pool run");
}
