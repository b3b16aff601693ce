//! Runs an emulated servo bus on a pseudo-terminal and prints the slave path, so that a
//! bridge (or the Dynamixel Wizard, or the ROBOTIS SDK) can be pointed at it by hand:
//!
//! ```text
//! servo_bus_emulator            # MORF's 18 XM430-W350 servos, IDs 11..63
//! servo_bus_emulator 1 2 3      # these IDs
//! BAUD=1000000 servo_bus_emulator   # also simulate wire timing at that baud rate
//! ```
//! It stops when its standard input is closed (Ctrl-D) or on Ctrl-C.

use std::io::Read;
use std::time::Duration;

use servo_bus_emulator::{Emulator, EmulatorConfig, WireTiming};

fn main() {
    let args: Vec<u8> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let ids: Vec<u8> = if args.is_empty() {
        (1..=6u8)
            .flat_map(|leg| (1..=3u8).map(move |j| leg * 10 + j))
            .collect()
    } else {
        args
    };
    let mut config = EmulatorConfig::xm430_w350(ids.iter().copied());
    if let Some(baud) = std::env::var("BAUD").ok().and_then(|b| b.parse().ok()) {
        config.wire = Some(WireTiming {
            baud_rate: baud,
            usb_latency: Duration::ZERO,
        });
    }
    let emulator = match Emulator::spawn(config) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("servo_bus_emulator: {e}");
            std::process::exit(1);
        }
    };
    println!("{}", emulator.path().display());
    eprintln!(
        "servo_bus_emulator: {} servos {:?}; close stdin to stop",
        ids.len(),
        ids
    );
    let mut sink = Vec::new();
    let _ = std::io::stdin().read_to_end(&mut sink);
}
