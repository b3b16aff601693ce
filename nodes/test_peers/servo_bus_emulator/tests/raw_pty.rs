//! The emulator on its pty, driven with raw bytes (no Dynamixel library): framing, CRC,
//! stuffing and the X-series rules as seen from the wire.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::os::fd::AsFd;
use std::time::{Duration, Instant};

use nix::poll::{PollFd, PollFlags, PollTimeout, poll};
use servo_bus_emulator::protocol::{Packet, Parser, encode_instruction, instruction, status_error};
use servo_bus_emulator::{Emulator, EmulatorConfig, FaultBudget, hw_error, reg};

fn open(emu: &Emulator) -> File {
    OpenOptions::new()
        .read(true)
        .write(true)
        .open(emu.path())
        .expect("open pty slave")
}

/// Reads status packets until `n` arrived or 2 s passed.
fn replies(port: &mut File, n: usize) -> Vec<Packet> {
    let mut parser = Parser::new();
    let mut out = Vec::new();
    let t0 = Instant::now();
    while out.len() < n && t0.elapsed() < Duration::from_secs(2) {
        let mut fds = [PollFd::new(port.as_fd(), PollFlags::POLLIN)];
        if poll(&mut fds, PollTimeout::from(50u16)).expect("poll") == 0 {
            continue;
        }
        let mut buf = [0u8; 512];
        let k = port.read(&mut buf).expect("read");
        parser.push(&buf[..k]);
        while let Some(p) = parser.next_packet() {
            out.push(p);
        }
    }
    out
}

fn send(port: &mut File, id: u8, inst: u8, params: &[u8]) {
    port.write_all(&encode_instruction(id, inst, params))
        .expect("write");
}

#[test]
fn ping_read_and_write_over_the_pty() {
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350([1, 2])).expect("emulator");
    let mut port = open(&emu);
    send(&mut port, 2, instruction::PING, &[]);
    let r = replies(&mut port, 1);
    assert_eq!(r.len(), 1);
    assert!(r[0].crc_ok);
    assert_eq!(
        (r[0].id, r[0].params[0], &r[0].params[1..3]),
        (2, 0, &1020u16.to_le_bytes()[..])
    );

    send(&mut port, 1, instruction::READ, &[132, 0, 4, 0]);
    let r = replies(&mut port, 1);
    assert_eq!(r[0].params, [0, 0x00, 0x08, 0, 0], "no error, 2048 ticks");

    // EEPROM with torque on: Access Error.
    send(&mut port, 1, instruction::WRITE, &[64, 0, 1]);
    assert_eq!(replies(&mut port, 1)[0].params, [0]);
    send(&mut port, 1, instruction::WRITE, &[9, 0, 0]);
    assert_eq!(replies(&mut port, 1)[0].params, [status_error::ACCESS]);
    assert_eq!(
        emu.servo(1)
            .expect("servo")
            .register_u8(reg::RETURN_DELAY_TIME),
        250
    );
}

#[test]
fn sync_read_replies_in_order_and_a_silent_servo_is_skipped() {
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350([1, 2, 3])).expect("emulator");
    emu.set_silent(2, FaultBudget::Always);
    let mut port = open(&emu);
    send(
        &mut port,
        0xFE,
        instruction::SYNC_READ,
        &[132, 0, 4, 0, 3, 2, 1],
    );
    let r = replies(&mut port, 2);
    let ids: Vec<u8> = r.iter().map(|p| p.id).collect();
    assert_eq!(ids, [3, 1], "requested order, 2 silent");
}

#[test]
fn bad_crc_reply_and_bad_crc_instruction() {
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350([1])).expect("emulator");
    let mut port = open(&emu);
    emu.set_bad_crc(1, FaultBudget::Next(1));
    send(&mut port, 1, instruction::PING, &[]);
    assert!(!replies(&mut port, 1)[0].crc_ok, "injected bad CRC");
    send(&mut port, 1, instruction::PING, &[]);
    assert!(
        replies(&mut port, 1)[0].crc_ok,
        "only the next reply was corrupted"
    );
    let mut p = encode_instruction(1, instruction::PING, &[]);
    let n = p.len();
    p[n - 1] ^= 1;
    port.write_all(&p).expect("write");
    assert_eq!(replies(&mut port, 1)[0].params, [status_error::CRC]);
}

#[test]
fn overload_alert_until_reboot() {
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350([1])).expect("emulator");
    let mut port = open(&emu);
    send(&mut port, 1, instruction::WRITE, &[64, 0, 1]);
    replies(&mut port, 1);
    emu.inject_hardware_error(1, hw_error::OVERLOAD);
    send(&mut port, 1, instruction::READ, &[70, 0, 1, 0]);
    let r = replies(&mut port, 1);
    assert_eq!(r[0].params, [status_error::ALERT, hw_error::OVERLOAD]);
    assert!(!emu.servo(1).expect("servo").torque_enabled(), "shutdown");
    send(&mut port, 1, instruction::REBOOT, &[]);
    replies(&mut port, 1);
    send(&mut port, 1, instruction::READ, &[70, 0, 1, 0]);
    assert_eq!(replies(&mut port, 1)[0].params, [0, 0], "cleared by reboot");
}

#[test]
fn stuffed_reply_for_a_value_with_the_header_pattern() {
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350([1])).expect("emulator");
    let mut port = open(&emu);
    send(
        &mut port,
        1,
        instruction::WRITE,
        &[20, 0, 0xFF, 0xFF, 0xFD, 0x00],
    );
    replies(&mut port, 1);
    send(&mut port, 1, instruction::READ, &[20, 0, 4, 0]);
    let r = replies(&mut port, 1);
    assert!(
        r[0].raw.windows(4).any(|w| w == [0xFF, 0xFF, 0xFD, 0xFD]),
        "reply is stuffed"
    );
    assert_eq!(
        r[0].params,
        [0, 0xFF, 0xFF, 0xFD, 0x00],
        "and unstuffs to the value"
    );
}
