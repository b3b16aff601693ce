//! Controller -> sim_bridge over real DDS (loopback, one process, a private domain):
//!
//! 1. paced mode: a controller-like publisher sends one 18-joint JointTrajectory per
//!    1/60 s stamped with the system clock; latency = system time when the bridge applied
//!    it (handed it to the simulation) minus the stamp;
//! 2. paced mode, same run: the bridge's tick jitter (lateness of each tick after its
//!    scheduled instant, and |tick interval - period|);
//!    For reference, the machine's noise floor: a bare thread sleeping to the same
//!    deadlines, in the same run;
//! 3. lockstep mode: round trip command for tick n -> joint_states of tick n+1 (what a
//!    closed loop on /clock costs per tick), and the resulting lockstep tick rate;
//! 4. paced mode, what recording costs: 1. and 2. with and without a bag_recorder
//!    recording the default topics (on a thread and runtime of its own, as a separate
//!    process), in paired rounds (off/on, on/off, ...; `RECORD_ROUNDS` x `RECORD_SAMPLES`),
//!    medians over rounds and of the per-round on/off ratios; the recorder's messages,
//!    losses and bytes/s per topic.
//!
//! `cargo bench -p sim_bridge --bench bridge_latency` (`--profile dev` avoids a release
//! build of every dependency; the dev profile optimises dependencies at opt-level 3).
//! `BENCH_SAMPLES` (default 1000) samples after 100 warm-up ones.

use std::time::{Duration, Instant};

use sample_stats::{quantile, quantile_of_sorted};

use cpg_rbf_msgs::{builtin_interfaces::Time, trajectory_msgs::JointTrajectory};
use futures::StreamExt;
use legged_sim::RobotModel;
use robot_bridge::testing::{BridgePeer, WAIT, node, traj};
use ros_glue::{private_domain_id, qos};

fn percentiles(label: &str, mut v: Vec<f64>, unit: &str, scale: f64) {
    if v.is_empty() {
        println!("{label}: no samples");
        return;
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| quantile_of_sorted(&v, q) * scale;
    println!(
        "{label:<58} n {:>5}  p50 {:>8.1} {unit}  p90 {:>8.1} {unit}  p99 {:>8.1} {unit}  max {:>8.1} {unit}",
        v.len(),
        at(0.5),
        at(0.9),
        at(0.99),
        at(1.0)
    );
}

fn unix_now() -> Time {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .expect("clock after 1970");
    Time::from_nanos(d.as_nanos() as i64)
}

/// A command near `pose_rad`; build it before taking the stamp.
fn trajectory(names: &[String], pose_rad: &[f64], stamp: Time, k: usize) -> JointTrajectory {
    let wiggle = 0.05 * (k as f64 * 0.1).sin();
    let q: Vec<f64> = pose_rad.iter().map(|v| v + wiggle).collect();
    traj(names, &q, stamp)
}

/// sim_bridge paced on `domain` and a controller's node publishing to it, matched. The
/// commands are stamped with the system clock, decades ahead of the sim time: no
/// future-stamp check.
async fn paced_bridge(domain: u16) -> (robot_bridge::RunningBridge, BridgePeer) {
    let running = sim_bridge::start(
        node("sim_bridge", domain, &["-p", "command_max_future_s:=0"]),
        false,
    )
    .expect("sim_bridge");
    (running, BridgePeer::new("controller", domain).await)
}

async fn paced(samples: usize, names: &[String], pose: &[f64]) {
    let domain = private_domain_id(150);
    let (running, peer) = paced_bridge(domain).await;
    let publisher = peer.commands;
    let period = Duration::from_secs_f64(1.0 / 60.0);
    let warmup = 100;
    // The machine's noise floor: a bare thread sleeping to the same 60-Hz deadlines.
    let floor = std::thread::spawn(move || {
        let start = Instant::now();
        (1..=(warmup + samples) as u32)
            .map(|k| {
                let due = start + period * k;
                if let Some(d) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(d);
                }
                Instant::now().saturating_duration_since(due).as_nanos() as f64
            })
            .skip(warmup)
            .collect::<Vec<f64>>()
    });
    let mut next = Instant::now();
    for k in 0..warmup + samples {
        if k == warmup {
            running.monitor().start_recording();
        }
        next += period;
        tokio::time::sleep_until(next.into()).await;
        let mut msg = trajectory(names, pose, Time::default(), k);
        msg.header.stamp = unix_now();
        publisher.publish(msg).expect("publish");
    }
    tokio::time::sleep(Duration::from_millis(200)).await;
    let rec = running.monitor().take_recording();
    let lat: Vec<f64> = rec
        .applied
        .iter()
        .map(|(stamp, applied_ns)| (applied_ns - stamp.to_nanos()) as f64)
        .collect();
    percentiles(
        "paced: JointTrajectory stamp -> applied (one way)",
        lat,
        "us",
        1e-3,
    );
    percentiles(
        "paced 60 Hz: tick lateness after its scheduled instant",
        rec.tick_lateness
            .iter()
            .map(|d| d.as_nanos() as f64)
            .collect(),
        "us",
        1e-3,
    );
    percentiles(
        "paced 60 Hz: |tick interval - 16.667 ms| (jitter)",
        rec.tick_intervals
            .iter()
            .map(|d| (d.as_secs_f64() - period.as_secs_f64()).abs() * 1e9)
            .collect(),
        "us",
        1e-3,
    );
    percentiles(
        "noise floor: a bare thread's lateness after 60-Hz sleeps",
        floor.join().expect("floor thread"),
        "us",
        1e-3,
    );
    let snap = running.monitor().snapshot();
    println!(
        "paced: {} commands applied, {} ticks, {} missed ticks",
        snap.counters.accepted, snap.ticks, snap.missed_ticks
    );
    running.stop().await.expect("stop");
}

async fn lockstep(samples: usize, names: &[String], pose: &[f64]) {
    let domain = private_domain_id(150);
    let running = sim_bridge::start(node("sim_bridge", domain, &["-p", "mode:=lockstep"]), false)
        .expect("sim_bridge");
    let BridgePeer {
        node: peer,
        commands: publisher,
        states,
        ..
    } = BridgePeer::new("controller", domain).await;
    peer.wait_for_publisher(&states, WAIT)
        .await
        .expect("matched");
    let stream = states.async_stream();
    futures::pin_mut!(stream);
    // The tick we are at: the latest joint_states stamp.
    let (first, _) = stream.next().await.expect("stream").expect("sample");
    let mut t = first.header.stamp;
    let warmup = 100;
    let mut rtt = Vec::with_capacity(samples);
    let t0 = Instant::now();
    let mut timeouts = 0;
    for k in 0..warmup + samples {
        if k == warmup {
            running.monitor().start_recording();
        }
        let msg = trajectory(names, pose, t, k);
        let sent = Instant::now();
        publisher.publish(msg).expect("publish");
        let next = tokio::time::timeout(Duration::from_secs(2), async {
            loop {
                let (s, _) = stream.next().await.expect("stream").expect("sample");
                if s.header.stamp > t {
                    return s.header.stamp;
                }
            }
        })
        .await;
        match next {
            Ok(stamp) => {
                if k >= warmup {
                    rtt.push(sent.elapsed().as_nanos() as f64);
                }
                t = stamp;
            }
            Err(_) => timeouts += 1,
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    percentiles(
        "lockstep: command(t_n) -> joint_states(t_n+1) round trip",
        rtt,
        "us",
        1e-3,
    );
    let snap = running.monitor().snapshot();
    println!(
        "lockstep: {:.0} ticks/s closed loop ({} ticks in {wall:.2} s), {} bridge timeouts, {timeouts} lost round trips",
        (warmup + samples) as f64 / wall,
        snap.ticks,
        snap.lockstep_timeouts
    );
    running.stop().await.expect("stop");
}

async fn paced_recording(rounds: usize, samples: usize, names: &[String], pose: &[f64]) {
    let domain = private_domain_id(150);
    let dir = tempfile::tempdir().expect("tempdir");
    let (running, peer) = paced_bridge(domain).await;
    // A plain subscriber counting what reaches it, with and without the recorder: the
    // bridge's ticks against the joint_states and /clock samples received.
    let BridgePeer {
        node: mut peer,
        commands: publisher,
        states: probe_states,
        ..
    } = peer;
    let probe_clock = peer
        .subscription::<cpg_rbf_msgs::rosgraph_msgs::Clock>("/clock", qos::CLOCK)
        .expect("/clock");
    peer.wait_for_publisher(&probe_states, WAIT)
        .await
        .expect("matched");
    let counts = std::sync::Arc::new([
        std::sync::atomic::AtomicU64::new(0),
        std::sync::atomic::AtomicU64::new(0),
    ]);
    let c = counts.clone();
    let probe = tokio::spawn(async move {
        let states = probe_states.async_stream();
        let clock = probe_clock.async_stream();
        futures::pin_mut!(states, clock);
        loop {
            tokio::select! {
                Some(_) = states.next() => { c[0].fetch_add(1, std::sync::atomic::Ordering::Relaxed); }
                Some(_) = clock.next() => { c[1].fetch_add(1, std::sync::atomic::Ordering::Relaxed); }
                else => break,
            }
        }
    });
    let period = Duration::from_secs_f64(1.0 / 60.0);
    println!(
        "paced, recorder overhead: {rounds} paired rounds of {samples} commands, without and with bag_recorder"
    );
    // (recording, bridge ticks, joint_states received, /clock received) per round.
    let mut delivered: Vec<(bool, u64, u64, u64)> = Vec::new();
    // (recording, latency p50, p99, jitter p50, p99, lateness p99) in us.
    let mut rows: Vec<(bool, [f64; 5])> = Vec::new();
    let mut reports = Vec::new();
    let mut k = 0;
    for r in 0..rounds {
        for recording in bag_recorder::testing::paired_round(r) {
            let recorder = recording.then(|| {
                bag_recorder::RecorderThread::spawn(
                    robot_bridge::testing::on_domain(bag_recorder::builder(), domain, &[]),
                    bag_recorder::RecorderConfig {
                        topics: bag_recorder::default_topics(),
                        output: dir.path().join(format!("bag_{r}")),
                        queue_depth: 10_000,
                        chunk_size_bytes: 1024 * 1024,
                        flush_period: Duration::from_secs(1),
                        discovery_period: Duration::from_millis(200),
                    },
                )
                .expect("recorder")
            });
            // Discovery settles, in both conditions alike (commands keep flowing).
            let mut next = Instant::now();
            let mut at_start = (0, 0, 0);
            for i in 0..60 + samples {
                if i == 60 {
                    running.monitor().start_recording();
                    at_start = (
                        running.monitor().snapshot().ticks,
                        counts[0].load(std::sync::atomic::Ordering::Relaxed),
                        counts[1].load(std::sync::atomic::Ordering::Relaxed),
                    );
                }
                next += period;
                tokio::time::sleep_until(next.into()).await;
                let mut msg = trajectory(names, pose, Time::default(), k);
                msg.header.stamp = unix_now();
                publisher.publish(msg).expect("publish");
                k += 1;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
            let ticks = running.monitor().snapshot().ticks - at_start.0;
            delivered.push((
                recording,
                ticks,
                counts[0].load(std::sync::atomic::Ordering::Relaxed) - at_start.1,
                counts[1].load(std::sync::atomic::Ordering::Relaxed) - at_start.2,
            ));
            let rec = running.monitor().take_recording();
            let lat: Vec<f64> = rec
                .applied
                .iter()
                .map(|(stamp, applied_ns)| (applied_ns - stamp.to_nanos()) as f64 * 1e-3)
                .collect();
            let jitter: Vec<f64> = rec
                .tick_intervals
                .iter()
                .map(|d| (d.as_secs_f64() - period.as_secs_f64()).abs() * 1e6)
                .collect();
            let late: Vec<f64> = rec
                .tick_lateness
                .iter()
                .map(|d| d.as_nanos() as f64 * 1e-3)
                .collect();
            rows.push((
                recording,
                [
                    quantile(&lat, 0.5),
                    quantile(&lat, 0.99),
                    quantile(&jitter, 0.5),
                    quantile(&jitter, 0.99),
                    quantile(&late, 0.99),
                ],
            ));
            if let Some(rec) = recorder {
                reports.push(
                    tokio::task::spawn_blocking(move || rec.stop())
                        .await
                        .expect("join")
                        .expect("recorder report"),
                );
            }
        }
    }
    let median = |v: Vec<f64>| sample_stats::median(&v);
    for recording in [false, true] {
        let sel: Vec<&[f64; 5]> = rows
            .iter()
            .filter(|r| r.0 == recording)
            .map(|r| &r.1)
            .collect();
        let m = |i: usize| median(sel.iter().map(|r| r[i]).collect());
        println!(
            "{:<24} one way p50 {:>7.1} us p99 {:>8.1} us | tick jitter p50 {:>6.1} us p99 {:>8.1} us | lateness p99 {:>8.1} us (medians over rounds)",
            if recording {
                "  with bag_recorder"
            } else {
                "  without"
            },
            m(0),
            m(1),
            m(2),
            m(3),
            m(4)
        );
    }
    let ratio = |i: usize| {
        median(
            (0..rounds)
                .map(|r| {
                    let pick = |rec: bool| {
                        rows[2 * r..2 * r + 2]
                            .iter()
                            .find(|x| x.0 == rec)
                            .map_or(f64::NAN, |x| x.1[i])
                    };
                    pick(true) / pick(false)
                })
                .collect(),
        )
    };
    println!(
        "  with / without, median of per-round ratios: one way p50 {:.2}x p99 {:.2}x, jitter p50 {:.2}x p99 {:.2}x",
        ratio(0),
        ratio(1),
        ratio(2),
        ratio(3)
    );
    for recording in [false, true] {
        let sel: Vec<_> = delivered.iter().filter(|d| d.0 == recording).collect();
        let ticks: u64 = sel.iter().map(|d| d.1).sum();
        let states: u64 = sel.iter().map(|d| d.2).sum();
        let clock: u64 = sel.iter().map(|d| d.3).sum();
        println!(
            "{:<24} a plain subscriber received {states} joint_states and {clock} /clock for {ticks} bridge ticks",
            if recording {
                "  with bag_recorder"
            } else {
                "  without"
            },
        );
    }
    probe.abort();
    bag_recorder::testing::print_rounds(&reports);
    running.stop().await.expect("stop");
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let samples: usize = std::env::var("BENCH_SAMPLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    quiet_logging();
    let model = RobotModel::load_by_name("morf").expect("morf");
    let names: Vec<String> = model
        .spec
        .joint_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let pose = model.spec.initial_pose_rad();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    println!(
        "sim_bridge over DDS (loopback, reliable JointTrajectory of 18 joints), {samples} samples after 100 warm-up"
    );
    rt.block_on(paced(samples, &names, &pose));
    rt.block_on(lockstep(samples, &names, &pose));
    let rounds: usize = std::env::var("RECORD_ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(6);
    let per_round: usize = std::env::var("RECORD_SAMPLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300);
    rt.block_on(paced_recording(rounds, per_round, &names, &pose));
}

/// Quiet logs unless RUST_LOG says otherwise (the bench prints a table).
fn quiet_logging() {
    if std::env::var_os("RUST_LOG").is_none() {
        ros_glue::logging::init_logging(Some(log::LevelFilter::Warn), true);
    }
}
