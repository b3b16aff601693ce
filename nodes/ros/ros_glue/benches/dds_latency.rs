//! DDS latency on loopback for a JointTrajectory-sized message (18 joints, one point with
//! positions and velocities, 488 bytes of CDR), reliable QoS (`qos::COMMAND`), 1000 samples
//! after 100 warm-up ones, one sample in flight at a time:
//!
//! 1. Rust -> Rust one way (publisher and subscriber in this process, two participants);
//! 2. Rust -> Rust -> Rust round trip (a Rust echo node);
//! 3. Rust -> Cyclone -> Rust round trip (the Python Cyclone DDS peer echoing).
//!
//! `cargo bench -p ros_glue --bench dds_latency` (needs `tests/python/setup.sh` for 3; it
//! is skipped with a note if the venv is missing). Prints p50/p90/p99/max and the ratio of
//! the Cyclone echo to the Rust echo. A measurement, not a test: nothing is asserted.

use std::{
    path::PathBuf,
    process::{Command, Stdio},
    time::{Duration, Instant},
};

use cpg_rbf_msgs::{
    builtin_interfaces::{Duration as RosDuration, Time},
    std_msgs::Header,
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use futures::StreamExt;
use ros_glue::{
    RosArgs, RosNode, private_domain_id, qos,
    ros2_client::{Publisher, Subscription},
};

const SAMPLES: usize = 1000;
const WARMUP: usize = 100;
const TIMEOUT: Duration = Duration::from_secs(5);

fn message(seq: u32) -> JointTrajectory {
    JointTrajectory {
        header: Header {
            stamp: Time {
                sec: 0,
                nanosec: seq,
            },
            frame_id: String::new(),
        },
        joint_names: (1..=6)
            .flat_map(|leg| ["TC", "CF", "FT"].map(|j| format!("{j}{leg}")))
            .collect(),
        points: vec![JointTrajectoryPoint {
            positions: (0..18).map(|i| f64::from(i) * 0.01).collect(),
            velocities: vec![0.1; 18],
            accelerations: vec![],
            effort: vec![],
            time_from_start: RosDuration {
                sec: 0,
                nanosec: 16_666_667,
            },
        }],
    }
}

fn node(name: &str, domain: u16) -> RosNode {
    RosNode::builder(name)
        .args(RosArgs::parse(["bench", "--ros-args", "--log-level", "warn"]).expect("args"))
        .domain_id(domain)
        .interfaces(["127.0.0.1".parse().expect("ip")])
        .rosout(false)
        .build()
        .expect("node")
}

struct Stats {
    sorted_us: Vec<f64>,
}

impl Stats {
    fn new(mut samples: Vec<Duration>) -> Stats {
        let mut sorted_us: Vec<f64> = samples.drain(..).map(|d| d.as_secs_f64() * 1e6).collect();
        sorted_us.sort_by(f64::total_cmp);
        Stats { sorted_us }
    }
    fn pct(&self, p: f64) -> f64 {
        sample_stats::quantile_of_sorted(&self.sorted_us, p / 100.0)
    }
    fn print(&self, what: &str) {
        println!(
            "{what:<36} n={:>4}  p50 {:>7.1} us  p90 {:>7.1} us  p99 {:>7.1} us  max {:>8.1} us",
            self.sorted_us.len(),
            self.pct(50.0),
            self.pct(90.0),
            self.pct(99.0),
            self.pct(100.0)
        );
    }
}

/// Sends one message at a time on `out`, waits for the one with its sequence number on
/// `back`, and returns the round trips (or one-way times when `back` is the same topic).
async fn ping_pong(
    out: &Publisher<JointTrajectory>,
    back: &Subscription<JointTrajectory>,
) -> Option<Vec<Duration>> {
    let stream = back.async_stream();
    futures::pin_mut!(stream);
    let mut times = Vec::with_capacity(SAMPLES);
    for seq in 0..(WARMUP + SAMPLES) as u32 {
        let t0 = Instant::now();
        out.publish(message(seq)).ok()?;
        loop {
            let got = tokio::time::timeout(TIMEOUT, stream.next()).await.ok()??;
            if let Ok((msg, _)) = got
                && msg.header.stamp.nanosec == seq
            {
                break;
            }
        }
        if seq as usize >= WARMUP {
            times.push(t0.elapsed());
        }
    }
    Some(times)
}

fn venv_python() -> Option<PathBuf> {
    let venv = std::env::var_os("CPG_RBF_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| cpg_rbf::workspace_root().join(".venv"));
    let python = venv.join("bin/python");
    python.exists().then_some(python)
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let bytes = cdr_len(&message(0));
    println!(
        "DDS latency on loopback, JointTrajectory 18 joints ({bytes} bytes CDR), reliable keep-last 10, \
         {SAMPLES} samples after {WARMUP} warm-up"
    );

    // 1. one way, Rust -> Rust
    let domain = private_domain_id(150);
    let mut a = node("bench_pub", domain);
    let mut b = node("bench_sub", domain);
    let publisher = a
        .publisher::<JointTrajectory>("/bench/one_way", qos::COMMAND)
        .expect("pub");
    let sub = b
        .subscription::<JointTrajectory>("/bench/one_way", qos::COMMAND)
        .expect("sub");
    a.wait_for_subscriber(&publisher, Duration::from_secs(20))
        .await
        .expect("matched");
    tokio::time::sleep(Duration::from_millis(300)).await;
    let one_way = ping_pong(&publisher, &sub).await.map(Stats::new);
    print_or_timed_out("Rust -> Rust one way", &one_way);
    drop((publisher, sub, a, b));

    // 2. round trip through a Rust echo node
    let domain = private_domain_id(150);
    let mut a = node("bench_ping", domain);
    let mut echo = node("bench_echo", domain);
    let (ping, pong) = ping_and_pong(&mut a);
    let echo_in = echo
        .subscription::<JointTrajectory>("/bench/ping", qos::COMMAND)
        .expect("sub");
    let echo_out = echo
        .publisher::<JointTrajectory>("/bench/pong", qos::COMMAND)
        .expect("pub");
    let echo_task = tokio::spawn(async move {
        let stream = echo_in.async_stream();
        futures::pin_mut!(stream);
        while let Some(Ok((msg, _))) = stream.next().await {
            let _ = echo_out.publish(msg);
        }
    });
    a.wait_for_subscriber(&ping, Duration::from_secs(20))
        .await
        .expect("matched");
    a.wait_for_publisher(&pong, Duration::from_secs(20))
        .await
        .expect("matched");
    tokio::time::sleep(Duration::from_millis(300)).await;
    let rust_rtt = ping_pong(&ping, &pong).await.map(Stats::new);
    print_or_timed_out("Rust -> Rust -> Rust round trip", &rust_rtt);
    echo_task.abort();
    drop((ping, pong, a, echo));

    // 3. round trip through the Cyclone DDS peer
    let Some(python) = venv_python() else {
        println!("Rust -> Cyclone -> Rust: skipped, no venv (run tests/python/setup.sh)");
        return;
    };
    let domain = private_domain_id(150);
    let mut a = node("bench_ping", domain);
    let (ping, pong) = ping_and_pong(&mut a);
    let script = cpg_rbf::workspace_root().join("tests/python/cyclone_peer.py");
    let mut peer = Command::new(python)
        .arg(script)
        .args([
            "--domain",
            &domain.to_string(),
            "--timeout",
            "120",
            "echo",
            "/bench/ping",
            "/bench/pong",
        ])
        .arg("trajectory_msgs/msg/JointTrajectory")
        .args(["--count", &(SAMPLES + WARMUP).to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start the Cyclone peer");
    let matched = a
        .wait_for_subscriber(&ping, Duration::from_secs(20))
        .await
        .is_ok()
        && a.wait_for_publisher(&pong, Duration::from_secs(20))
            .await
            .is_ok();
    tokio::time::sleep(Duration::from_millis(500)).await;
    let cyclone_rtt = if matched {
        ping_pong(&ping, &pong).await.map(Stats::new)
    } else {
        None
    };
    let _ = peer.kill();
    let _ = peer.wait();
    match (&cyclone_rtt, &rust_rtt) {
        (Some(c), Some(r)) => {
            c.print("Rust -> Cyclone (Python) -> Rust");
            println!(
                "ratio Cyclone echo / Rust echo: p50 {:.2}x, p99 {:.2}x",
                c.pct(50.0) / r.pct(50.0),
                c.pct(99.0) / r.pct(99.0)
            );
        }
        (Some(c), None) => c.print("Rust -> Cyclone (Python) -> Rust"),
        (None, _) => println!("Rust -> Cyclone -> Rust: timed out (peer not matched or silent)"),
    }
}

/// The round-trip endpoints on `node`: a publisher on /bench/ping and a subscription to
/// /bench/pong, reliable (`qos::COMMAND`).
fn ping_and_pong(
    node: &mut RosNode,
) -> (Publisher<JointTrajectory>, Subscription<JointTrajectory>) {
    let ping = node
        .publisher::<JointTrajectory>("/bench/ping", qos::COMMAND)
        .expect("pub");
    let pong = node
        .subscription::<JointTrajectory>("/bench/pong", qos::COMMAND)
        .expect("sub");
    (ping, pong)
}

/// `stats` printed as `what`, or that `what` timed out.
fn print_or_timed_out(what: &str, stats: &Option<Stats>) {
    match stats {
        Some(s) => s.print(what),
        None => println!("{what}: timed out"),
    }
}

fn cdr_len(msg: &JointTrajectory) -> usize {
    // Size of the serialized payload as rustdds puts it on the wire (without the 4-byte
    // encapsulation header).
    cdr_encoding::to_vec::<_, byteorder::LittleEndian>(msg)
        .map(|v| v.len())
        .unwrap_or(0)
}
