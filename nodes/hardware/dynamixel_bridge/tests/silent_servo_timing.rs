//! Issue 11, "Loop stalls": a servo that stops answering must not hold up the others.
//!
//! Two emulated MORF buses run on real ptys with their wire timing (1 Mbps, 1 ms USB
//! latency, as the shipped hardware.yaml assumes), each driven by a bridge in a 100 Hz loop
//! on the wall clock in its own thread (a late cycle is not made up by a burst): the
//! measured bus, on which servos are silenced mid-run, and a control bus on which every
//! servo keeps answering. The control bus sees the same machine load at the same time, so
//! the comparison is fair on a shared, loaded machine (a 1-s window of one bus alone varies
//! by 60-95 Hz there). For servos silenced in the middle of the sync read (22), last in it
//! (63: its silence ends the read on a timeout, the worst case), and three at once
//! (22, 41, 63), in [`ROUNDS`] rounds, the test measures:
//! - the rate of cycles in which all the other servos were read, on the measured bus from
//!   the silencing on for [`WINDOW`] (detection, exclusion and probe pings included), and on
//!   the control bus over the same interval: the median over the rounds of their ratio at
//!   least `1 - MAX_RATE_DROP`;
//! - the time from silencing to the leg faults (`Lost`): at most [`FAULT_BOUND`];
//! - that the servos are taken back after they answer again (a probe per probe period);
//! - and prints the median and longest cycle of each window (before issue 11: 75-160 ms
//!   for 3 cycles, then ~38 ms every 0.5 s). The longest cycle is not asserted: on a loaded
//!   machine it is set by the scheduler (over 100 ms seen with every servo answering).
//!
//! Run with `-- --nocapture` to see the figures. One `#[test]`, so that nothing else in this
//! binary competes for the CPU while it measures.

mod common;

use sample_stats::median;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use dynamixel_bridge::{Bridge, BridgeState, CommStatus, CycleReport, LegFaultReason};
use servo_bus_emulator::{Emulator, FaultBudget, WireTiming};

/// Each measuring window (from the silencing on).
const WINDOW: Duration = Duration::from_secs(1);
/// Rounds of (silence, measure, answer again, taken back); the ratio compared is the median
/// over the rounds.
const ROUNDS: usize = 5;
/// The silent servo must be a leg fault within this (the existing bound, ~0.4 s).
const FAULT_BOUND: Duration = Duration::from_millis(400);
/// The rate of the others may drop by at most this fraction.
const MAX_RATE_DROP: f64 = 0.10;

#[derive(Debug, Default)]
struct Window {
    cycles: usize,
    /// Cycles in which every servo but the silent ones was read.
    others_read: usize,
    worst: Duration,
    durations: Vec<Duration>,
    elapsed: Duration,
}

impl Window {
    fn others_hz(&self) -> f64 {
        self.others_read as f64 / self.elapsed.as_secs_f64()
    }

    fn median(&self) -> Duration {
        let mut d = self.durations.clone();
        d.sort();
        d.get(d.len() / 2).copied().unwrap_or_default()
    }
}

fn sleep_until(t: Instant) {
    let now = Instant::now();
    if t > now {
        std::thread::sleep(t - now);
    }
}

fn others_read(r: &CycleReport, silent: &[u8]) -> bool {
    r.joints
        .iter()
        .filter(|j| !silent.contains(&j.id))
        .all(|j| j.comm.is_ok())
}

/// Runs the 100 Hz loop until `each` returns true (or `limit` passes); `each` sees every
/// report.
fn run(
    bridge: &mut Bridge,
    silent: &[u8],
    limit: Duration,
    mut each: impl FnMut(&CycleReport) -> bool,
) -> Window {
    let names = common::MORF_JOINTS;
    let pose = common::morf_pose();
    let period = bridge.period();
    let start = Instant::now();
    let mut next = start;
    let mut w = Window::default();
    while start.elapsed() < limit {
        sleep_until(next);
        let t0 = Instant::now();
        bridge.command(t0, &names, &pose).expect("command");
        let r = bridge.cycle(t0).expect("cycle");
        let dt = t0.elapsed();
        w.worst = w.worst.max(dt);
        w.durations.push(dt);
        w.cycles += 1;
        if others_read(&r, silent) {
            w.others_read += 1;
        }
        assert_eq!(r.state, BridgeState::Active, "cycle {}", r.cycle);
        let stop = each(&r);
        next = (next + period).max(Instant::now());
        if stop {
            break;
        }
    }
    w.elapsed = start.elapsed();
    w
}

/// A MORF bus with wire timing and an active bridge on it.
fn active_bus() -> (Emulator, Bridge) {
    let mut emu_config = common::morf_emulator_config();
    emu_config.wire = Some(WireTiming {
        baud_rate: 1_000_000,
        usb_latency: Duration::from_millis(1),
    });
    let emu = Emulator::spawn(emu_config).expect("emulator");
    let config = common::morf_config(emu.path());
    assert_eq!(config.baud_rate, 1_000_000);
    assert_eq!(config.usb_latency_ms, 1.0);
    let mut bridge = Bridge::new(config, &common::morf_hardware_yaml()).expect("bridge");
    // Set-up uses the library's reads (34 ms per reply), which a loaded machine can miss
    // while the other bus runs; it is not what this test measures: up to 3 tries.
    let mut tries = 0;
    while let Err(e) = bridge.configure() {
        tries += 1;
        assert!(tries < 3, "configure: {e}");
        eprintln!("configure failed ({e}), again");
    }
    let r = bridge
        .activate_blocking(&common::morf_pose(), Duration::from_secs(10))
        .expect("activate");
    assert_eq!(r.state, BridgeState::Active);
    (emu, bridge)
}

/// The control bus: cycles at 100 Hz in its own thread until `stop`, recording when each
/// cycle ran and whether every servo but `silent` was read.
fn control(
    silent: Vec<u8>,
    stop: Arc<AtomicBool>,
    ready: std::sync::mpsc::Sender<()>,
) -> Vec<(Instant, bool)> {
    let (_emu, mut bridge) = active_bus();
    ready.send(()).expect("ready");
    let mut log = Vec::new();
    let names = common::MORF_JOINTS;
    let pose = common::morf_pose();
    let period = bridge.period();
    let mut next = Instant::now();
    while !stop.load(Ordering::SeqCst) {
        sleep_until(next);
        let t0 = Instant::now();
        bridge.command(t0, &names, &pose).expect("command");
        let r = bridge.cycle(t0).expect("cycle");
        log.push((t0, others_read(&r, &silent)));
        next = (next + period).max(Instant::now());
    }
    bridge.shutdown().expect("shutdown");
    log
}

/// One round on the measured bus.
struct Round {
    /// From the silencing on.
    after: Window,
    /// The interval of `after`.
    from: Instant,
    to: Instant,
    detect: Duration,
    back_after: Duration,
}

fn measure(silent: &[u8]) -> (Vec<Round>, Vec<(Instant, bool)>) {
    let stop = Arc::new(AtomicBool::new(false));
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let control_thread = {
        let stop = Arc::clone(&stop);
        let silent = silent.to_vec();
        std::thread::spawn(move || control(silent, stop, ready_tx))
    };
    ready_rx.recv().expect("control bus ready");
    let (emu, mut bridge) = active_bus();
    let joints: Vec<String> = silent
        .iter()
        .map(|s| {
            common::MORF_JOINTS[common::morf_ids()
                .iter()
                .position(|id| id == s)
                .expect("id")]
            .to_string()
        })
        .collect();
    let rounds = Mutex::new(Vec::new());
    for _ in 0..ROUNDS {
        for &id in silent {
            emu.set_silent(id, FaultBudget::Always);
        }
        let from = Instant::now();
        let mut detect = None;
        let after = run(&mut bridge, silent, WINDOW, |r| {
            let lost = joints.iter().all(|joint| {
                r.faulty_legs.iter().any(|l| {
                    l.reasons.contains(&LegFaultReason::Lost {
                        joint: joint.clone(),
                    })
                })
            });
            if lost && detect.is_none() {
                detect = Some(from.elapsed());
            }
            false
        });
        let to = Instant::now();
        let detect = detect.unwrap_or_else(|| panic!("{joints:?} never all reported lost"));

        for &id in silent {
            emu.set_silent(id, FaultBudget::Off);
        }
        let answering = Instant::now();
        let mut back = None;
        let mut last = String::new();
        // One excluded servo is probed per probe period (a little later when no period had
        // room for the ping); a ping whose reply a stalled machine delays fails, and the
        // servo waits for its next turn: 3 probe periods per servo, and 2 more.
        let probe = bridge.period() * (bridge.config().comm.probe_period_cycles + 5);
        let limit = probe * (3 * silent.len() as u32 + 2);
        run(&mut bridge, silent, limit, |r| {
            let ok = r
                .joints
                .iter()
                .filter(|j| silent.contains(&j.id))
                .all(|j| matches!(j.comm, CommStatus::Ok { .. }));
            last = format!(
                "{:?} {:?}",
                r.joints
                    .iter()
                    .filter(|j| silent.contains(&j.id))
                    .map(|j| &j.comm)
                    .collect::<Vec<_>>(),
                r.faulty_legs
            );
            if ok && r.faulty_legs.is_empty() {
                back = Some(answering.elapsed());
                return true;
            }
            false
        });
        let back_after = back.unwrap_or_else(|| panic!("{joints:?} never taken back: {last}"));
        rounds.lock().expect("rounds").push(Round {
            after,
            from,
            to,
            detect,
            back_after,
        });
    }
    bridge.shutdown().expect("shutdown");
    stop.store(true, Ordering::SeqCst);
    let log = control_thread.join().expect("control bus");
    (rounds.into_inner().expect("rounds"), log)
}

#[test]
fn a_silent_servo_does_not_slow_the_others() {
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    for silent in [&[22u8][..], &[63], &[22, 41, 63]] {
        let (rounds, control) = measure(silent);
        let mut ratios = Vec::new();
        for (k, f) in rounds.iter().enumerate() {
            let control_read = control
                .iter()
                .filter(|(t, ok)| *ok && (f.from..f.to).contains(t))
                .count();
            let control_hz = control_read as f64 / (f.to - f.from).as_secs_f64();
            ratios.push(f.after.others_hz() / control_hz);
            println!(
                "servos {silent:?} round {k}: others read at {:.1} Hz from the silencing on \
                 ({} of {} cycles, median/worst cycle {:.2}/{:.1} ms), control bus {:.1} Hz; \
                 leg fault after {:.0} ms; taken back {:.0} ms after answering again",
                f.after.others_hz(),
                f.after.others_read,
                f.after.cycles,
                ms(f.after.median()),
                ms(f.after.worst),
                control_hz,
                ms(f.detect),
                ms(f.back_after),
            );
        }
        let ratio = median(&ratios);
        let detect = rounds.iter().map(|r| r.detect).max().expect("rounds");
        println!(
            "servos {silent:?}: median rate of the others / control bus {ratio:.3}; slowest leg \
             fault {:.0} ms",
            ms(detect)
        );
        assert!(
            ratio >= 1.0 - MAX_RATE_DROP,
            "servos {silent:?}: the others' rate is {ratio:.3} of the control bus's"
        );
        assert!(
            detect <= FAULT_BOUND,
            "servos {silent:?}: leg fault after {:.0} ms",
            ms(detect)
        );
    }
}
