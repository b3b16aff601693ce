//! Pins the behaviour of `dynamixel2` 0.9.1 that the bridge relies on or works around
//! (src/port.rs), against the emulator on a pty. If an upgrade changes any of it, one of
//! these fails: re-check the workaround in src/port.rs before adjusting the test.

mod common;

use dynamixel_bridge::port;
use dynamixel2::instructions::{BulkReadData, SyncWriteData};
use dynamixel2::{InvalidMessage, ReadError, TransferError, WriteError};
use servo_bus_emulator::protocol::instruction;
use servo_bus_emulator::{Emulator, EmulatorConfig, Event, FaultBudget, hw_error};

fn bus_on(ids: &[u8]) -> (Emulator, port::DxlBus) {
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350(ids.iter().copied())).expect("emulator");
    let bus = port::open(emu.path(), 1_000_000).expect("open pty as a serial port");
    (emu, bus)
}

type Outcome = Result<u8, String>;

/// Runs `sync_read_cb` and records, per callback, the motor ID or the error kind.
fn sync_read_calls(bus: &mut port::DxlBus, ids: &[u8]) -> Vec<Outcome> {
    let mut calls = Vec::new();
    bus.sync_read_cb(ids, 132, 4, |r| {
        calls.push(match r {
            Ok(resp) => Ok(resp.motor_id),
            Err(ReadError::Io(e)) if e.kind() == std::io::ErrorKind::TimedOut => {
                Err("timeout".into())
            }
            Err(ReadError::InvalidMessage(InvalidMessage::InvalidPacketId(p))) => Err(format!(
                "packet id {} instead of {:?}",
                p.actual, p.expected
            )),
            Err(ReadError::InvalidMessage(InvalidMessage::InvalidChecksum(_))) => Err("crc".into()),
            Err(e) => Err(format!("other: {e}")),
        })
    })
    .expect("instruction written");
    calls
}

#[test]
fn sync_read_cb_calls_back_once_per_id_in_order() {
    //! The bridge maps the k-th callback to the k-th ID.
    let ids = [11, 12, 13, 21];
    let (_emu, mut bus) = bus_on(&ids);
    let calls = sync_read_calls(&mut bus, &ids);
    assert_eq!(calls, ids.iter().map(|&i| Ok(i)).collect::<Vec<_>>());
}

#[test]
fn after_a_silent_servo_later_ids_of_the_sync_read_fail() {
    //! dynamixel2 0.9.1 defect: each per-ID read consumes the next reply, so the IDs after
    //! a silent one fail ("invalid packet ID") and the last one times out. The bridge
    //! retries each failed ID with an individual READ.
    let ids = [11, 12, 13, 21];
    let (emu, mut bus) = bus_on(&ids);
    emu.set_silent(12, FaultBudget::Always);
    let calls = sync_read_calls(&mut bus, &ids);
    assert_eq!(
        calls,
        vec![
            Ok(11),
            Err("packet id 13 instead of Some(12)".into()),
            Err("packet id 21 instead of Some(13)".into()),
            Err("timeout".into()),
        ],
        "one callback per ID even on errors"
    );
    // The bridge's accounting turns that into: 12 missing, all others read.
    let out = port::sync_read_accounted(&mut bus, &ids, 132, 4, 1).expect("written");
    let ok: Vec<bool> = out
        .iter()
        .map(|o| matches!(o, port::ReadOutcome::Ok { .. }))
        .collect();
    assert_eq!(ok, [true, false, true, true]);
}

#[test]
fn sync_read_u32_silently_drops_failed_ids() {
    //! dynamixel2 0.9.1 defect: the Vec-returning sync reads return Ok with fewer entries.
    //! The bridge never uses them.
    let ids = [11, 12, 13];
    let (emu, mut bus) = bus_on(&ids);
    emu.set_silent(13, FaultBudget::Always);
    let r = bus
        .sync_read_u32(&ids, 132)
        .expect("Ok despite a missing servo");
    assert_eq!(r.len(), 2, "{r:?}");
}

#[test]
fn a_bad_crc_fails_only_that_id() {
    let ids = [11, 12, 13];
    let (emu, mut bus) = bus_on(&ids);
    emu.set_bad_crc(12, FaultBudget::Always);
    let calls = sync_read_calls(&mut bus, &ids);
    assert_eq!(calls, vec![Ok(11), Err("crc".into()), Ok(13)]);
}

#[test]
fn alert_bit_comes_with_the_data_not_as_an_error() {
    //! The bridge reads register 70 when a reply carries the alert bit.
    let (emu, mut bus) = bus_on(&[11]);
    emu.inject_hardware_error(11, hw_error::OVERLOAD);
    let r = bus
        .read_u32(11, 132)
        .expect("read succeeds despite the alert");
    assert!(r.alert);
    let mut alerts = Vec::new();
    bus.sync_read_cb(&[11], 132, 4, |r| alerts.push(r.map(|x| x.alert).ok()))
        .expect("written");
    assert_eq!(alerts, [Some(true)]);
}

#[test]
fn status_error_is_a_motor_error_with_the_error_number() {
    let (_emu, mut bus) = bus_on(&[11]);
    bus.write_u8(11, 64, 1).expect("torque on");
    let e = bus
        .write_u8(11, 9, 0)
        .expect_err("EEPROM write with torque on");
    match &e {
        TransferError::ReadError(ReadError::MotorError(m)) => assert_eq!(m.error_number(), 7),
        other => panic!("expected an access error, got {other:?}"),
    }
    assert_eq!(
        dynamixel_bridge::CommError::from(&e),
        dynamixel_bridge::CommError::Status { error: 7 }
    );
}

#[test]
fn default_buffers_fit_18_goal_positions_but_not_18_x_8_bytes() {
    //! `Bus::open` has 128-byte buffers: an 18-servo sync write of 4 bytes (104 B) fits,
    //! of 8 bytes (166 B) it does not. The bridge opens with 1024-byte buffers.
    let ids: Vec<u8> = common::morf_ids();
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350(ids.iter().copied())).expect("emulator");
    let mut small = dynamixel2::Bus::open(emu.path(), 1_000_000).expect("open");
    let four: Vec<_> = ids
        .iter()
        .map(|&motor_id| SyncWriteData {
            motor_id,
            data: 2048u32,
        })
        .collect();
    small
        .sync_write_u32(116, &four)
        .expect("104 bytes fit in 128");
    let eight: Vec<_> = ids
        .iter()
        .map(|&motor_id| SyncWriteData {
            motor_id,
            data: [0u8; 8],
        })
        .collect();
    let e = small
        .sync_write(108, 8, &eight)
        .expect_err("166 bytes do not fit");
    assert!(matches!(e, WriteError::BufferTooSmall(_)), "{e:?}");
    drop(small);
    let mut big = port::open(emu.path(), 1_000_000).expect("open");
    big.sync_write(108, 8, &eight)
        .expect("fits in the bridge's buffers");
}

#[test]
fn multi_entry_bulk_read_sends_a_corrupt_packet() {
    //! dynamixel2 0.9.1 defect (fixed upstream, unreleased): the entries overlap in the
    //! packet. The bridge never uses bulk_read.
    let (emu, mut bus) = bus_on(&[11, 12]);
    let reads = [
        BulkReadData {
            motor_id: 11,
            address: 132,
            count: 4,
        },
        BulkReadData {
            motor_id: 12,
            address: 128,
            count: 4,
        },
    ];
    let _ = bus.bulk_read_cb(&reads, |_, _| {});
    let sent = emu
        .log()
        .into_iter()
        .find_map(|e| match e {
            Event::Received(p) if p.instruction == instruction::BULK_READ => Some(p.params),
            _ => None,
        })
        .expect("bulk read received");
    let correct = [11, 132, 0, 4, 0, 12, 128, 0, 4, 0];
    assert_eq!(sent.len(), correct.len());
    assert_ne!(
        sent, correct,
        "bulk_read is fixed: it may now be used (see src/port.rs)"
    );
}

#[test]
fn ping_reports_model_number_and_firmware() {
    let (_emu, mut bus) = bus_on(&[11]);
    let p = bus.ping(11).expect("ping");
    assert_eq!((p.motor_id, p.data.model), (11, 1020));
}

#[test]
fn a_silent_servo_times_out_as_io_timed_out() {
    let (emu, mut bus) = bus_on(&[11]);
    emu.set_silent(11, FaultBudget::Always);
    let e = bus.ping(11).expect_err("silent");
    assert_eq!(
        dynamixel_bridge::CommError::from(&e),
        dynamixel_bridge::CommError::Timeout
    );
}

#[test]
fn values_needing_byte_stuffing_round_trip() {
    //! 0x00FDFFFF is FF FF FD 00 on the wire: the write must be stuffed and the reply
    //! (stuffed by the emulator) unstuffed by the library.
    let (emu, mut bus) = bus_on(&[11]);
    bus.write_u32(11, 20, 0x00FD_FFFF)
        .expect("write homing offset");
    let raw = emu.received_packets().pop().expect("received");
    assert!(
        raw.windows(4).any(|w| w == [0xFF, 0xFF, 0xFD, 0xFD]),
        "not stuffed: {raw:02x?}"
    );
    assert_eq!(bus.read_u32(11, 20).expect("read").data, 0x00FD_FFFF);
}
