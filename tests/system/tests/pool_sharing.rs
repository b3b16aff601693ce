//! Several trainers on one pool of episode workers, and a trainer's pool over time, with the
//! real executables (`episode_worker`, `pibb_trainer`) over DDS on loopback (private
//! domains): two trainer processes sharing two workers both finish, each bit-identical to
//! its in-process run, with equal shares of the pool while both run; a worker flooded by
//! one caller still serves another in turn; goal after goal a trainer leaves no readers or
//! writers behind; a worker stopped (SIGSTOP) mid-iteration has its episodes run elsewhere
//! within the heartbeat timeout + one episode, and the run is unchanged.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::NodeProcess;
use common::pool::{self, PoolFolder, trainer, worker};
use pibb_trainer::{Backend, PoolSettings};
use pibb_training::IterationEvent;

/// A short experiment: `iterations` of 8 rollouts of `duration_s` episodes.
fn experiment(name: &str, seed: u64, iterations: u32, duration_s: f64) -> String {
    format!(
        "\
name: {name}
robot: morf
controller: cpg_rbf
encoding: indirect
iterations: {iterations}
repeats: 1
seed: {seed}
evaluate_every: {iterations}
episode: {{ duration_s: {duration_s}, settle_s: 0.05 }}
"
    )
}

fn run_dir(runs: &Path, name: &str, seed: u64) -> PathBuf {
    runs.join(format!("{name}/seed_{seed}"))
}

/// The episodes a run's checkpoint counts so far (0 before the first; a checkpoint being
/// written reads as the last value).
fn episodes_done(dir: &Path, last: u64) -> u64 {
    std::fs::read_to_string(dir.join("checkpoint.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["episodes"].as_u64())
        .unwrap_or(last)
}

#[test]
fn two_trainers_share_two_workers_fairly_and_each_equals_its_in_process_run() {
    let dir = tempfile::tempdir().unwrap();
    let logs = dir.path();
    let domain = ros_glue::private_domain_id(180);
    // Equal work for both: 5 iterations of 8 rollouts (+ the evaluation episodes), ~50 ms
    // of wall each here.
    let names = [("share_a", 21), ("share_b", 22)];
    let exps: Vec<PathBuf> = names
        .iter()
        .map(|(name, seed)| {
            let p = dir.path().join(format!("{name}.yaml"));
            std::fs::write(&p, experiment(name, *seed, 5, 2.0)).unwrap();
            p
        })
        .collect();
    let wa = worker(domain, "worker_a", logs);
    let wb = worker(domain, "worker_b", logs);
    for w in [&wa, &wb] {
        w.wait_for_log("episode(s) at once", 1, Duration::from_secs(30));
    }
    let runs = dir.path().join("dds");
    let start = Instant::now();
    let mut trainers: Vec<NodeProcess> = exps
        .iter()
        .map(|e| trainer(domain, e, &runs, logs))
        .collect();
    let dirs: Vec<PathBuf> = names.iter().map(|(n, s)| run_dir(&runs, n, *s)).collect();
    // Each trainer's episodes over time, every 20 ms, until both exit.
    let mut samples: Vec<(f64, [u64; 2])> = Vec::new();
    let mut finished: [Option<f64>; 2] = [None, None];
    let mut last = [0u64; 2];
    while finished.iter().any(Option::is_none) {
        let t = start.elapsed().as_secs_f64();
        assert!(t < 180.0, "the trainers did not finish in 180 s");
        for k in 0..2 {
            last[k] = episodes_done(&dirs[k], last[k]);
            if finished[k].is_none()
                && let Some(status) = trainers[k].try_exit()
            {
                assert!(status.success(), "{}", trainers[k].log_text());
                finished[k] = Some(t);
            }
        }
        samples.push((t, last));
        std::thread::sleep(Duration::from_millis(20));
    }
    let total = [last[0], last[1]];
    let [ta, tb] = [finished[0].unwrap(), finished[1].unwrap()];
    // The shares while both ran: each trainer's episodes when the first one finished.
    let first_end = ta.min(tb);
    let at_first_end = samples
        .iter()
        .rev()
        .find(|(t, _)| *t <= first_end)
        .map(|s| s.1)
        .unwrap();
    let slower = if ta <= tb { 1 } else { 0 };
    let share = at_first_end[slower] as f64 / (at_first_end[0] + at_first_end[1]) as f64;
    println!(
        "two trainers on two workers: episodes {total:?}, finished at {ta:.2} s and {tb:.2} s \
         (ratio {:.2}); when the first finished the other had {:?} of {} episodes: a share of \
         {share:.2} of the pool while both ran",
        ta.min(tb) / ta.max(tb),
        at_first_end[slower],
        total[slower]
    );
    // Equal work and equal turns at every worker: both progress at the same rate, so when
    // the first finishes the other is done but for what is in flight and the last
    // iteration's tail (an iteration's 8-11 episodes of ~50, about 0.2 of its run). A
    // trainer served only when the other is idle would have under 0.5 of its episodes
    // (share ~ 0.33) when the first finished; with equal shares it is ~0.5.
    assert!(
        share >= 0.40,
        "the later trainer got {share:.2} of the pool while both ran (fair: ~0.5)"
    );
    assert!(
        at_first_end[slower] as f64 >= 0.75 * total[slower] as f64,
        "the later trainer had {} of {} episodes when the first finished",
        at_first_end[slower],
        total[slower]
    );
    // Both trainers were served by both workers (their logs name them).
    for t in &trainers {
        let log = t.log_text();
        for w in ["/worker_a", "/worker_b"] {
            assert!(log.contains(&format!("episode worker {w}: ")), "{log}");
        }
    }
    for (e, (name, _)) in exps.iter().zip(&names) {
        pool::assert_equals_in_process(e, &runs, &dir.path().join("local"), name);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn goal_after_goal_a_trainer_leaves_no_reader_or_writer_behind() {
    use cpg_rbf_msgs::msg::EpisodeWorkerStatus;

    let f = PoolFolder::new("leak", &experiment("leak", 5, 3, 0.5));
    let (dir, exp) = (&f.dir, &f.exp);
    let domain = ros_glue::private_domain_id(180);
    let w = worker(domain, "worker_a", &f.logs);
    let mut trainer = ros_glue::RosNode::builder("pibb_trainer")
        .domain_id(domain)
        .rosout(false)
        .build()
        .unwrap();
    // A probe in another participant sees what the trainer's participant announces: its
    // readers of the workers' status (through a publisher that never publishes, so no
    // sample of it can end a reader) and its clients of worker_a's service (the request
    // writers and reply readers discovered).
    let mut probe = ros_glue::RosNode::builder("probe")
        .domain_id(domain)
        .rosout(false)
        .build()
        .unwrap();
    let silent = probe
        .publisher::<EpisodeWorkerStatus>("/episode_workers", ros_glue::qos::LATCHED)
        .unwrap();
    let participant = probe.dds_participant();
    // The trainer's side of worker_a's service: request writers on rq/..., reply readers
    // on rr/... (the worker's own reader and writer are on the other two).
    let count = |probe: &mut ros_glue::RosNode| {
        let readers = silent.get_subscription_count(probe.ros2_node());
        let writers = participant
            .discovered_writers()
            .iter()
            .filter(|w| w.publication_topic_data.topic_name == "rq/worker_a/run_episodeRequest")
            .count();
        let reply_readers = participant
            .discovered_readers()
            .iter()
            .filter(|r| r.subscription_topic_data.topic_name == "rr/worker_a/run_episodeReply")
            .count();
        (readers, writers, reply_readers)
    };
    let pool = Backend::Dds(PoolSettings::default());
    let goals = 4;
    let mut during = Vec::new();
    for goal in 1..=goals {
        let runs = dir.path().join(format!("goal_{goal}"));
        let seen = std::sync::Arc::new(std::sync::Mutex::new(0u64));
        let observer: pibb_training::Observer = {
            let seen = seen.clone();
            std::sync::Arc::new(move |e: &IterationEvent| *seen.lock().unwrap() = e.iteration)
        };
        let training = pibb_trainer::train(&mut trainer, &pool, runs, exp.clone(), 0, observer);
        tokio::pin!(training);
        // The most the probe sees while the goal runs.
        let mut most = (0, 0, 0);
        let deadline = tokio::time::sleep(Duration::from_secs(60));
        tokio::pin!(deadline);
        let out = loop {
            tokio::select! {
                out = &mut training => break out,
                _ = &mut deadline => panic!("goal {goal} did not finish in 60 s"),
                _ = tokio::time::sleep(Duration::from_millis(50)) => {
                    let c = count(&mut probe);
                    most = (most.0.max(c.0), most.1.max(c.1), most.2.max(c.2));
                }
            }
        };
        let out = out.unwrap();
        assert_eq!(out.iterations, 3);
        during.push(most);
        // One status reader and one client of worker_a while training, at most.
        assert!(
            most.0 <= 1 && most.1 <= 1 && most.2 <= 1,
            "goal {goal}: (status readers, request writers, reply readers) up to {most:?}"
        );
        // The worker stops announcing (no sample may end a reader): the trainer's readers
        // and writers of the goal still go.
        w.signal("STOP");
        let start = Instant::now();
        loop {
            let c = count(&mut probe);
            if c == (0, 0, 0) {
                break;
            }
            assert!(
                start.elapsed() < Duration::from_secs(5),
                "goal {goal}: {c:?} (status readers, request writers, reply readers) still \
                 there 5 s after the goal ended"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        w.signal("CONT");
    }
    println!(
        "{goals} goals of 3 iterations: at most {during:?} (status readers, request writers, \
         reply readers) during each, none after"
    );
}

#[test]
fn a_stopped_worker_s_episodes_run_elsewhere_within_the_heartbeat_timeout_and_one_episode() {
    // 5-s episodes, ~0.1 s of wall each here: an iteration's 8-11 take ~0.5 s on two.
    let f = PoolFolder::new("stopped", &experiment("stopped", 7, 12, 5.0));
    let domain = ros_glue::private_domain_id(180);
    let _a = worker(domain, "worker_a", &f.logs);
    let b = worker(domain, "worker_b", &f.logs);
    let runs = &f.runs;
    let mut t = trainer(domain, &f.exp, runs, &f.logs);
    let run = run_dir(runs, "stopped", 7);
    let limit = Duration::from_secs(120);
    // Iteration k committed = checkpoint counts its episodes; wait for 2, timing each.
    let mut last = 0;
    let mut commits: Vec<(u64, Instant)> = Vec::new();
    let poll = |last: &mut u64, commits: &mut Vec<(u64, Instant)>| {
        let e = episodes_done(&run, *last);
        if e != *last {
            commits.push((e, Instant::now()));
            *last = e;
        }
    };
    let start = Instant::now();
    while commits.len() < 2 {
        assert!(start.elapsed() < limit, "no progress:\n{}", t.log_text());
        poll(&mut last, &mut commits);
        std::thread::sleep(Duration::from_millis(5));
    }
    let two_worker_iteration = (commits[1].1 - commits[0].1).as_secs_f64();
    // Mid-iteration: b holds an episode when it stops.
    std::thread::sleep(Duration::from_secs_f64(two_worker_iteration * 0.3));
    b.signal("STOP");
    let stopped = Instant::now();
    let before = commits.len();
    t.wait_for_log("episode worker /worker_b lost", 1, limit);
    let noticed = stopped.elapsed().as_secs_f64();
    while commits.len() == before {
        assert!(stopped.elapsed() < limit, "stalled:\n{}", t.log_text());
        poll(&mut last, &mut commits);
        std::thread::sleep(Duration::from_millis(5));
    }
    let after_stop = (commits[before].1 - stopped).as_secs_f64();
    // b comes back (late, not dead): its late answer is dropped or taken first, it is
    // used again, nothing else changes.
    std::thread::sleep(Duration::from_secs(1));
    b.signal("CONT");
    t.wait_for_log(
        "episode worker /worker_b joined",
        2,
        Duration::from_secs(10),
    );
    let status = t.wait_exit(limit);
    let log = t.log_text();
    assert!(status.success(), "{log}");
    // Noticed within the heartbeat timeout (1 s) + the trainer's polling and this test's
    // (a few 10 ms under load), and the iteration under way then ended within the
    // heartbeat timeout + the episode b held (run again on a) + a's share of the rest: an
    // iteration on two workers bounds both.
    let bound = 1.0 + 2.0 * two_worker_iteration + 0.5;
    println!(
        "stopped worker: noticed {noticed:.2} s after SIGSTOP, its iteration ended {after_stop:.2} \
         s after it (bound {bound:.2} s; iterations on two workers {two_worker_iteration:.2} s)"
    );
    assert!(
        noticed < 1.6,
        "b's silence noticed {noticed:.2} s after it stopped"
    );
    assert!(after_stop <= bound, "{after_stop:.2} s > {bound:.2} s");
    assert!(log.contains("episode(s) go to others"), "{log}");
    f.assert_equals_in_process("the pool run");
}
