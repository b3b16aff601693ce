//! Cycle time of the bridge for MORF's 18 servos with SIMULATED wire timing: the emulator
//! delays every reply by its bytes x 10 bits / baud plus the servo's return delay (and an
//! optional USB latency), on a half-duplex bus model; a bare pty has no timing of its own.
//! Prints medians (Hz), the ratio to the 150 Hz target, and the bus budget model.
//!
//! Run: `cargo bench -p dynamixel_bridge --bench cycle` (CYCLES=N to change the count).

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::{Duration, Instant};

use dynamixel_bridge::{Bridge, BridgeState};
use servo_bus_emulator::{Emulator, WireTiming};

const TARGET_HZ: f64 = 150.0;

struct Case {
    baud: u32,
    usb_latency_ms: f64,
}

/// Median and p90 of plain cycles, median of cycles with the status read, and the model
/// (plain, and with the status read amortised), all in s.
fn run(case: &Case, cycles: usize) -> (f64, f64, f64, f64, f64) {
    // The emulated servos stand at MORF's standing pose, inside every limit: no start-up
    // move needed.
    let mut emu_config = common::morf_emulator_config();
    emu_config.wire = Some(WireTiming {
        baud_rate: case.baud,
        usb_latency: Duration::from_secs_f64(case.usb_latency_ms * 1e-3),
    });
    let emu = Emulator::spawn(emu_config).expect("emulator");
    let mut config = common::morf_config(emu.path());
    config.baud_rate = case.baud;
    config.usb_latency_ms = case.usb_latency_ms;
    config.return_delay_us = 0;
    let model = config.bus_budget();
    let mut bridge = Bridge::new(config, &common::morf_hardware_yaml()).expect("bridge");
    bridge.configure().expect("configure");
    let stand = common::morf_pose();
    let r = bridge
        .activate_blocking(&stand, Duration::from_secs(5))
        .expect("activate");
    assert_eq!(r.state, BridgeState::Active);
    let names = common::MORF_JOINTS;
    let mut times = Vec::with_capacity(cycles);
    let mut status_times = Vec::new();
    let mut missed = 0usize;
    for k in 0..cycles {
        let t0 = Instant::now();
        let pose: Vec<f64> = (0..18)
            .map(|j| {
                if j % 3 == 1 {
                    stand[j] + 0.2 * ((k as f64) * 0.01).sin().abs()
                } else {
                    stand[j]
                }
            })
            .collect();
        bridge.command(t0, &names, &pose).expect("command");
        let r = bridge.cycle(t0).expect("cycle");
        if !r.all_read() {
            // A starved emulator thread (busy machine) makes a read time out: count it.
            missed += 1;
            continue;
        }
        let dt = t0.elapsed().as_secs_f64();
        if r.status_read {
            status_times.push(dt);
        } else {
            times.push(dt);
        }
    }
    bridge.shutdown().expect("shutdown");
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let p90 = times[times.len() * 9 / 10];
    status_times.sort_by(f64::total_cmp);
    let status_median = status_times
        .get(status_times.len() / 2)
        .copied()
        .unwrap_or(f64::NAN);
    // Model without the amortised status read, i.e. a plain cycle (what the median sees).
    let plain_model_s = model.cycle_s - model.hardware_error_s;
    if missed > 0 {
        eprintln!("  ({missed} cycles with a timed-out read left out: emulator thread starved)");
    }
    (median, p90, status_median, plain_model_s, model.cycle_s)
}

fn main() {
    // `cargo bench` passes --bench; anything else (cargo test --all-targets) runs briefly.
    let quick = !std::env::args().any(|a| a == "--bench");
    let cycles: usize = std::env::var("CYCLES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(if quick { 50 } else { 2000 });
    let cases = [
        Case {
            baud: 1_000_000,
            usb_latency_ms: 0.0,
        },
        Case {
            baud: 3_000_000,
            usb_latency_ms: 0.0,
        },
        Case {
            baud: 1_000_000,
            usb_latency_ms: 1.0,
        },
        Case {
            baud: 3_000_000,
            usb_latency_ms: 1.0,
        },
    ];
    println!(
        "dynamixel_bridge cycle: 18 servos, sync write goal + sync read position, return delay 0, {cycles} cycles"
    );
    println!(
        "{:>9} {:>6} | {:>9} {:>7} {:>9} {:>7} {:>13} | {:>8} {:>15}",
        "baud",
        "usb ms",
        "median ms",
        "p90 ms",
        "median Hz",
        "/150 Hz",
        "status-cyc ms",
        "model Hz",
        "model+status Hz"
    );
    for case in &cases {
        let (median, p90, status_median, model_s, model_status_s) = run(case, cycles);
        println!(
            "{:>9} {:>6.1} | {:>9.3} {:>7.3} {:>9.1} {:>7.2} {:>13.3} | {:>8.1} {:>15.1}",
            case.baud,
            case.usb_latency_ms,
            median * 1e3,
            p90 * 1e3,
            1.0 / median,
            1.0 / median / TARGET_HZ,
            status_median * 1e3,
            1.0 / model_s,
            1.0 / model_status_s
        );
    }
}
