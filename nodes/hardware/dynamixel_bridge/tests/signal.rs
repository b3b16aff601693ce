//! SIGTERM turns torque off before the process exits: `dxl_bridge_check --hold` runs as a
//! child process on the emulated bus, gets SIGTERM, and every servo must be limp after.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use servo_bus_emulator::{Emulator, Event};

fn hold_then_signal(signal: Signal) {
    let emu = Emulator::spawn(common::morf_emulator_config()).expect("emulator");
    let mut child = Command::new(env!("CARGO_BIN_EXE_dxl_bridge_check"))
        .arg(common::morf_hardware_yaml())
        .arg("--port")
        .arg(emu.path())
        .arg("--hold")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start dxl_bridge_check");
    common::eventually("every servo has torque", || {
        common::morf_ids()
            .into_iter()
            .all(|id| emu.servo(id).expect("servo").torque_enabled())
    });
    // Let it run some cycles.
    let before = emu.log().len();
    common::eventually("the hold loop cycles", || emu.log().len() > before + 100);
    kill(Pid::from_raw(child.id() as i32), signal).expect("send signal");
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "child did not exit after {signal:?}"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!(
        status.code(),
        Some(128 + signal as i32),
        "exit status {status:?}"
    );
    for id in common::morf_ids() {
        assert!(
            !emu.servo(id).expect("servo").torque_enabled(),
            "servo {id} still has torque"
        );
    }
    // The last Torque Enable write of every servo is 0.
    let log = emu.log();
    for id in common::morf_ids() {
        let last = log.iter().rev().find_map(|e| match e {
            Event::Write {
                id: i,
                address: 64,
                data,
                ..
            } if *i == id => Some(data[0]),
            _ => None,
        });
        assert_eq!(last, Some(0), "servo {id}");
    }
}

#[test]
fn sigterm_turns_torque_off_before_exit() {
    hold_then_signal(Signal::SIGTERM);
}

#[test]
fn sigint_turns_torque_off_before_exit() {
    hold_then_signal(Signal::SIGINT);
}
