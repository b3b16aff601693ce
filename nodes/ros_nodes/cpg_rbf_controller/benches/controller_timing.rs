//! Controller timing over real DDS on loopback (a measurement, not a test):
//!
//! 1. 60 Hz tick jitter: the error of the interval between consecutive `joint_trajectory`
//!    messages against 1/60 s, measured at a subscriber (arrival, steady clock) and at the
//!    publisher (the header stamps, the node clock at each tick).
//! 2. Swap latency: from a `~/swap_policy` request to policy_manager to the first
//!    controller tick on the new policy, in ticks (1 + the ticks that started after the
//!    request, by their header stamps, and still ran the old policy), in ms to the start of
//!    that tick (its stamp; the bench and the nodes share the system clock) and in ms to
//!    that tick's `~/state` received.
//!
//! 3. The machine's floor, measured at the same time: a bare thread sleeping to 60 Hz
//!    deadlines (no DDS, no tokio), like `cyclictest` — its wake-up error is what no node
//!    on this machine can do better than.
//! 4. What recording costs: the tick jitter of 1. with and without a bag_recorder
//!    recording every topic of the run (on a thread and runtime of its own, as a separate
//!    process), in paired rounds (off/on, then on/off, ...; `RECORD_ROUNDS` x
//!    `RECORD_TICKS`); medians over rounds and the median of the per-round on/off ratios;
//!    the recorder's messages, losses and bytes/s per topic.
//!
//! `cargo bench -p cpg_rbf_controller --bench controller_timing` (env `TICKS`, `SWAPS`,
//! `RECORD_ROUNDS`, `RECORD_TICKS`).
//! Run it under `chrt -f 50` to see the effect of real-time scheduling.

use sample_stats::{quantile, quantile_of_sorted};
use std::{
    sync::{Arc, Mutex},
    time::{Duration, Instant},
};

use cpg_rbf::{ControllerKind, Encoding, NetworkSettings, Policy};
use cpg_rbf_msgs::{
    msg::{ControllerState, Policy as PolicyMsg},
    srv::{SwapPolicy, SwapPolicyRequest},
    trajectory_msgs::JointTrajectory,
};
use futures::StreamExt;
use ros_glue::{RosArgs, RosNode, private_domain_id, qos};
use tokio::sync::oneshot;

const WAIT: Duration = Duration::from_secs(30);

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn args(extra: &[&str]) -> RosArgs {
    let mut a = vec![
        "bench".to_string(),
        "--ros-args".to_string(),
        "--log-level".into(),
        "warn".into(),
    ];
    a.extend(extra.iter().map(|s| s.to_string()));
    RosArgs::parse(a).expect("args")
}

/// From consecutive ticks `a` (arrival, header stamp in ns) of period `period_ms`: each
/// interval's error (ms) at the subscriber and at the publisher, and the intervals over
/// 1.5 periods by the stamps (missed ticks).
fn interval_errors(a: &[(Instant, i64)], period_ms: f64) -> (Vec<f64>, Vec<f64>, usize) {
    let sub = a
        .windows(2)
        .map(|w| ((w[1].0 - w[0].0).as_secs_f64() * 1e3 - period_ms).abs())
        .collect();
    let publ = a
        .windows(2)
        .map(|w| ((w[1].1 - w[0].1) as f64 / 1e6 - period_ms).abs())
        .collect();
    let missed = a
        .windows(2)
        .filter(|w| w[1].1 - w[0].1 > (1.5 * period_ms * 1e6) as i64)
        .count();
    (sub, publ, missed)
}

/// System time, ns since the epoch (the clock of the nodes' header stamps).
fn now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

fn summary(name: &str, unit: &str, mut v: Vec<f64>) {
    v.sort_by(f64::total_cmp);
    println!(
        "{name:<58} n={:<5} p50 {:>8.3} {unit}  p90 {:>8.3}  p99 {:>8.3}  max {:>8.3}",
        v.len(),
        quantile_of_sorted(&v, 0.5),
        quantile_of_sorted(&v, 0.9),
        quantile_of_sorted(&v, 0.99),
        v.last().copied().unwrap_or(f64::NAN)
    );
}

#[derive(Clone, Debug)]
struct StateSeen {
    at: Instant,
    /// The tick's header stamp (the controller's clock, system time), ns.
    stamp_ns: i64,
    tick: u64,
    active: String,
}

fn main() -> anyhow::Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    rt.block_on(bench())
}

async fn bench() -> anyhow::Result<()> {
    let ticks = env_usize("TICKS", 1200);
    let swaps = env_usize("SWAPS", 40);
    let domain = private_domain_id(180);
    let lo: std::net::IpAddr = "127.0.0.1".parse()?;
    let dir = tempfile::tempdir()?;
    let n = NetworkSettings::default();
    let morf = robot_model::RobotModel::load_by_name("morf")?;
    let morf_d = robot_model::RobotModel::load_by_name("morf_d")?;
    Policy::random(
        &morf.spec,
        ControllerKind::CpgRbf,
        Encoding::Indirect,
        n,
        0.01,
        1,
    )
    .save(dir.path().join("morf_indirect.yaml"))?;
    Policy::random(
        &morf_d.spec,
        ControllerKind::CpgRbf,
        Encoding::SemiIndirect,
        n,
        0.01,
        2,
    )
    .save(dir.path().join("morf_d_semi_indirect.yaml"))?;

    let mut probe = RosNode::builder("bench_probe")
        .args(args(&[]))
        .domain_id(domain)
        .interfaces([lo])
        .build()?;
    let traj_sub = probe.subscription::<JointTrajectory>("joint_trajectory", qos::COMMAND)?;
    let state_sub =
        probe.subscription::<ControllerState>("/cpg_rbf_controller/state", qos::STATE)?;
    let swap = probe.client::<SwapPolicy>("/policy_manager/swap_policy")?;
    let policy_sub = probe.subscription::<PolicyMsg>("active_policy", qos::LATCHED)?;
    let policies: Arc<Mutex<Vec<(Instant, i64, String)>>> = Arc::default();
    let rec = policies.clone();
    let policy_task = tokio::spawn(async move {
        let s = policy_sub.async_stream();
        futures::pin_mut!(s);
        while let Some(Ok((m, _))) = s.next().await {
            rec.lock().unwrap().push((Instant::now(), now_ns(), m.name));
        }
    });

    let arrivals: Arc<Mutex<Vec<(Instant, i64)>>> = Arc::default();
    let states: Arc<Mutex<Vec<StateSeen>>> = Arc::default();
    let rec = arrivals.clone();
    let traj_task = tokio::spawn(async move {
        let s = traj_sub.async_stream();
        futures::pin_mut!(s);
        while let Some(Ok((m, _))) = s.next().await {
            let at = Instant::now();
            rec.lock().unwrap().push((at, m.header.stamp.to_nanos()));
        }
    });
    let rec = states.clone();
    let state_task = tokio::spawn(async move {
        let s = state_sub.async_stream();
        futures::pin_mut!(s);
        while let Some(Ok((m, _))) = s.next().await {
            let at = Instant::now();
            rec.lock().unwrap().push(StateSeen {
                at,
                stamp_ns: m.header.stamp.to_nanos(),
                tick: m.tick,
                active: m.active_policy,
            });
        }
    });

    let (stop_m, rx_m) = oneshot::channel::<()>();
    let (stop_c, rx_c) = oneshot::channel::<()>();
    let mgr = tokio::spawn(policy_manager::run_until(
        policy_manager::builder()
            .args(args(&[
                "-p",
                &format!("policy_dir:={}", dir.path().display()),
                "-p",
                "rescan_s:=0.0",
            ]))
            .domain_id(domain)
            .interfaces([lo]),
        async {
            let _ = rx_m.await;
        },
    ));
    let ctl = tokio::spawn(cpg_rbf_controller::run_until(
        cpg_rbf_controller::builder()
            .args(args(&[]))
            .domain_id(domain)
            .interfaces([lo]),
        async {
            let _ = rx_c.await;
        },
    ));

    // Warm-up: discovery, the initial policy, 2 s of ticks.
    let t0 = Instant::now();
    while states
        .lock()
        .unwrap()
        .last()
        .is_none_or(|s| s.active != "morf_indirect")
    {
        anyhow::ensure!(t0.elapsed() < WAIT, "no controller state on morf_indirect");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    tokio::time::sleep(Duration::from_secs(2)).await;

    // 1. Jitter, and the floor: a bare 60 Hz sleep loop in its own thread meanwhile.
    let floor_n = ticks;
    let floor = std::thread::spawn(move || {
        let period = Duration::from_secs_f64(1.0 / 60.0);
        let mut next = Instant::now() + period;
        let mut wake_ms = Vec::with_capacity(floor_n + 1);
        for _ in 0..=floor_n {
            let now = Instant::now();
            if next > now {
                std::thread::sleep(next - now);
            }
            wake_ms.push(Instant::now());
            next += period;
        }
        wake_ms
    });
    let start = arrivals.lock().unwrap().len();
    println!(
        "collecting {ticks} intervals at 60 Hz ({:.0} s)...",
        ticks as f64 / 60.0
    );
    while arrivals.lock().unwrap().len() < start + ticks + 1 {
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let period_ms = 1000.0 / 60.0;
    let a: Vec<(Instant, i64)> = arrivals.lock().unwrap()[start..start + ticks + 1].to_vec();
    let (sub_err, pub_err, gaps) = interval_errors(&a, period_ms);
    summary(
        "tick interval error at the subscriber (arrival)",
        "ms",
        sub_err,
    );
    summary(
        "tick interval error at the publisher (header stamps)",
        "ms",
        pub_err,
    );
    println!("missed ticks (stamp gaps > 1.5 periods): {gaps}");
    let wakes = floor.join().expect("floor thread");
    let floor_err: Vec<f64> = wakes
        .windows(2)
        .map(|w| ((w[1] - w[0]).as_secs_f64() * 1e3 - period_ms).abs())
        .collect();
    summary(
        "floor: bare sleep-loop interval error, same time",
        "ms",
        floor_err,
    );

    // 2. Swap latency.
    probe.wait_for_service(&swap, WAIT).await?;
    let mut lat_ms = Vec::new();
    let mut lat_ticks = Vec::new();
    let mut publish_ms = Vec::new();
    let mut effect_ms = Vec::new();
    let mut stale_ticks = 0usize;
    let targets = ["morf_d_semi_indirect", "morf_indirect"];
    for k in 0..swaps {
        // After the previous swap's cross-fade (blend_s, 1 s by default: a swap requested
        // during one is queued until it ends, which is not the latency measured here), at a
        // random-ish phase relative to the tick.
        tokio::time::sleep(Duration::from_millis(1300 + (k as u64 * 37) % 170)).await;
        let target = targets[k % 2];
        let sent = Instant::now();
        let sent_ns = now_ns();
        let reply = tokio::time::timeout(
            Duration::from_secs(5),
            swap.async_call_service(SwapPolicyRequest {
                name: target.into(),
            }),
        )
        .await;
        let reply = match reply {
            Ok(Ok(r)) => r,
            other => {
                println!("swap {k}: no reply ({other:?}); skipped");
                continue;
            }
        };
        anyhow::ensure!(reply.success, "swap refused: {reply:?}");
        let deadline = Instant::now() + WAIT;
        let first = loop {
            let seen = states
                .lock()
                .unwrap()
                .iter()
                .rev()
                .take_while(|s| s.at >= sent)
                .filter(|s| s.active == target)
                .map(|s| (s.at, s.tick, s.stamp_ns))
                .min_by_key(|(_, t, _)| *t);
            if let Some(f) = seen {
                break f;
            }
            anyhow::ensure!(Instant::now() < deadline, "no tick on {target}");
            tokio::time::sleep(Duration::from_millis(5)).await;
        };
        lat_ms.push((first.0 - sent).as_secs_f64() * 1e3);
        let arrived_ns = policies
            .lock()
            .unwrap()
            .iter()
            .find(|(at, _, name)| *at >= sent && name == target)
            .map(|(at, ns, _)| {
                publish_ms.push((*at - sent).as_secs_f64() * 1e3);
                *ns
            });
        let states_now = states.lock().unwrap();
        let old_after = states_now
            .iter()
            .filter(|s| s.stamp_ns > sent_ns && s.tick < first.1)
            .count();
        // Old-policy ticks that started after the new policy had reached a subscriber in
        // this process (the controller's own subscription gets it at the same moment).
        if let Some(arrived_ns) = arrived_ns {
            stale_ticks += states_now
                .iter()
                .filter(|s| s.stamp_ns > arrived_ns && s.tick < first.1)
                .count();
        }
        drop(states_now);
        lat_ticks.push((1 + old_after) as f64);
        effect_ms.push((first.2 - sent_ns) as f64 * 1e-6);
    }
    let within_one = lat_ticks.iter().filter(|t| **t <= 1.0).count();
    let period_ms = 1e3 / 60.0;
    let within_period = effect_ms.iter().filter(|t| **t <= period_ms).count();
    let n_effect = effect_ms.len();
    summary(
        "swap request -> start of the first tick on the new policy (stamps)",
        "ms",
        effect_ms,
    );
    summary(
        "swap request -> active_policy sample at a subscriber",
        "ms",
        publish_ms,
    );
    summary("swap request -> first tick on the new policy", "ms", lat_ms);
    summary(
        "swap request -> first tick on the new policy",
        "ticks",
        lat_ticks.clone(),
    );
    println!(
        "swaps on the first tick after the request: {within_one} of {}; new policy running \
         within one tick period ({period_ms:.1} ms) of the request: {within_period} of {n_effect}",
        lat_ticks.len()
    );
    println!(
        "ticks run on the old policy after the new one had arrived (at a subscriber in this \
         process): {stale_ticks}"
    );

    // 4. Recorder overhead.
    let rounds = env_usize("RECORD_ROUNDS", 6);
    let per_round = env_usize("RECORD_TICKS", 300);
    println!(
        "recorder overhead: {rounds} paired rounds of {per_round} intervals, without and with bag_recorder"
    );
    // (recording, p50 pub, p99 pub, p50 sub, p99 sub, missed) per round and condition.
    let mut rows: Vec<(bool, f64, f64, f64, f64, usize)> = Vec::new();
    let mut reports = Vec::new();
    for r in 0..rounds {
        for recording in bag_recorder::testing::paired_round(r) {
            let recorder = if recording {
                let mut topics = bag_recorder::default_topics();
                topics.push("/cpg_rbf_controller/state".into());
                Some(bag_recorder::RecorderThread::spawn(
                    bag_recorder::builder()
                        .args(args(&[]))
                        .domain_id(domain)
                        .interfaces([lo]),
                    bag_recorder::RecorderConfig {
                        topics,
                        output: dir.path().join(format!("bag_{r}")),
                        queue_depth: 10_000,
                        chunk_size_bytes: 1024 * 1024,
                        flush_period: Duration::from_secs(1),
                        discovery_period: Duration::from_millis(200),
                    },
                )?)
            } else {
                None
            };
            // Discovery and matching settle in both conditions alike.
            tokio::time::sleep(Duration::from_secs(1)).await;
            let start = arrivals.lock().unwrap().len();
            while arrivals.lock().unwrap().len() < start + per_round + 1 {
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
            let a: Vec<(Instant, i64)> =
                arrivals.lock().unwrap()[start..start + per_round + 1].to_vec();
            let (sub, publ, missed) = interval_errors(&a, period_ms);
            let q = |v: Vec<f64>, p: f64| quantile(&v, p);
            rows.push((
                recording,
                q(publ.clone(), 0.5),
                q(publ, 0.99),
                q(sub.clone(), 0.5),
                q(sub, 0.99),
                missed,
            ));
            if let Some(rec) = recorder {
                reports.push(tokio::task::spawn_blocking(move || rec.stop()).await??);
            }
        }
    }
    let median = |v: Vec<f64>| sample_stats::median(&v);
    for recording in [false, true] {
        let sel: Vec<_> = rows.iter().filter(|r| r.0 == recording).collect();
        println!(
            "{:<58} publisher p50 {:.3} ms p99 {:.3} ms | subscriber p50 {:.3} ms p99 {:.3} ms | missed {} (medians over rounds)",
            if recording {
                "  with bag_recorder"
            } else {
                "  without"
            },
            median(sel.iter().map(|r| r.1).collect()),
            median(sel.iter().map(|r| r.2).collect()),
            median(sel.iter().map(|r| r.3).collect()),
            median(sel.iter().map(|r| r.4).collect()),
            sel.iter().map(|r| r.5).sum::<usize>(),
        );
    }
    let ratio = |k: usize| {
        let v: Vec<f64> = (0..rounds)
            .map(|r| {
                let pick = |rec: bool| {
                    let row = rows[2 * r..2 * r + 2].iter().find(|x| x.0 == rec).unwrap();
                    [row.1, row.2, row.3, row.4][k]
                };
                pick(true) / pick(false)
            })
            .collect();
        median(v)
    };
    println!(
        "  with / without, median of per-round ratios: publisher p50 {:.2}x p99 {:.2}x, subscriber p50 {:.2}x p99 {:.2}x",
        ratio(0),
        ratio(1),
        ratio(2),
        ratio(3)
    );
    bag_recorder::testing::print_rounds(&reports);

    let _ = stop_c.send(());
    let _ = stop_m.send(());
    ctl.await??;
    mgr.await??;
    traj_task.abort();
    policy_task.abort();
    state_task.abort();
    Ok(())
}
