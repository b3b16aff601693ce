//! Start-up sequence on the emulated bus, checked on the emulator's log: ping and model
//! check, torque off before any EEPROM write, settings written, torque on only after
//! goal = present, slow move to the initial pose, commands refused until then.

mod common;

use std::time::{Duration, Instant};

use common::{morf_bridge, morf_ids, morf_pose};
use dynamixel_bridge::{BridgeState, DxlError, model::reg};
use servo_bus_emulator::protocol::{BROADCAST_ID, instruction};
use servo_bus_emulator::{Emulator, EmulatorConfig, Event, ServoSpec};

#[test]
fn configure_pings_every_id_then_torque_off_before_eeprom_writes() {
    let (emu, mut bridge) = morf_bridge();
    // Every servo in velocity mode (factory default is position mode, which is left alone).
    for id in morf_ids() {
        emu.with_servo(id, |s| {
            s.write(reg::OPERATING_MODE, &[1]).expect("velocity mode")
        });
    }
    let report = bridge.configure().expect("configure");
    assert_eq!(bridge.state(), BridgeState::Inactive);
    assert_eq!(report.firmware.len(), 18);
    assert!(
        report.eeprom_writes > 0,
        "factory settings differ from the config"
    );
    let log = emu.log();
    for id in morf_ids() {
        let pos = |pred: &dyn Fn(&Event) -> bool| log.iter().position(pred);
        let ping = pos(&|e| matches!(e, Event::Ping { id: i } if *i == id)).expect("pinged");
        let torque_off = pos(&|e| {
            matches!(e, Event::Write { id: i, address: 64, data, result: Ok(()), .. } if *i == id && data == &[0])
        })
        .expect("torque off written");
        assert!(ping < torque_off, "servo {id}: torque off before ping");
        let eeprom: Vec<(usize, u16, bool)> = log
            .iter()
            .enumerate()
            .filter_map(|(k, e)| match e {
                Event::Write {
                    id: i,
                    address,
                    torque_was_on,
                    result,
                    ..
                } if *i == id && *address < 64 => {
                    assert_eq!(
                        *result,
                        Ok(()),
                        "servo {id}: EEPROM write at {address} refused"
                    );
                    Some((k, *address, *torque_was_on))
                }
                _ => None,
            })
            .collect();
        let addresses: Vec<u16> = eeprom.iter().map(|e| e.1).collect();
        for a in [
            reg::OPERATING_MODE,
            reg::RETURN_DELAY_TIME,
            reg::MIN_POSITION_LIMIT,
            reg::MAX_POSITION_LIMIT,
        ] {
            assert!(
                addresses.contains(&a),
                "servo {id}: register {a} not written: {addresses:?}"
            );
        }
        for (k, a, torque_was_on) in eeprom {
            assert!(
                k > torque_off,
                "servo {id}: EEPROM {a} written before torque off"
            );
            assert!(
                !torque_was_on,
                "servo {id}: EEPROM {a} written with torque on"
            );
        }
        let s = emu.servo(id).expect("servo");
        assert_eq!(s.register_u8(reg::RETURN_DELAY_TIME), 0);
        assert_eq!(s.register_u8(reg::OPERATING_MODE), 3);
        assert!(!s.torque_enabled());
    }
}

#[test]
fn position_limits_in_eeprom_are_sorted_for_reversed_servos() {
    //! With direction -1 the joint's max_rad is the servo's low tick end.
    let emu = Emulator::spawn(common::morf_emulator_config()).expect("emulator");
    let mut config = common::morf_config(emu.path());
    config.joints[1].direction = dynamixel_bridge::Direction::Reverse; // l1_cf
    let mut bridge = dynamixel_bridge::Bridge::new(config.clone(), std::path::Path::new("hw.yaml"))
        .expect("bridge");
    bridge.configure().expect("configure");
    let s = emu.servo(12).expect("servo 12");
    let (lo, hi) = (
        s.register_u32(reg::MIN_POSITION_LIMIT),
        s.register_u32(reg::MAX_POSITION_LIMIT),
    );
    assert!(lo < hi, "min {lo} >= max {hi}");
    let cal = &bridge.joints()[1].calibration;
    assert_eq!(
        cal.ticks_to_rad(lo as i32).round(),
        config.joints[1].max_rad.expect("robot range").round()
    );
    assert!(
        (cal.ticks_to_rad(hi as i32) - config.joints[1].min_rad.expect("robot range")).abs()
            < 0.002
    );
}

#[test]
fn eeprom_is_not_rewritten_when_already_right() {
    let (emu, mut bridge) = morf_bridge();
    bridge.configure().expect("first configure");
    bridge.shutdown().expect("shutdown");
    emu.clear_log();
    let report = bridge.configure().expect("second configure");
    assert_eq!(report.eeprom_writes, 0);
    let eeprom_writes = emu
        .log()
        .iter()
        .filter(|e| matches!(e, Event::Write { address, .. } if *address < 64))
        .count();
    assert_eq!(eeprom_writes, 0);
}

#[test]
fn wrong_model_and_missing_servos_are_all_reported() {
    let mut cfg = EmulatorConfig::xm430_w350(morf_ids().into_iter().filter(|&id| id != 33));
    for s in &mut cfg.servos {
        if s.id == 52 {
            *s = ServoSpec {
                model_number: 1060,
                ..s.clone()
            }; // an XL430-W250
        }
    }
    let emu = Emulator::spawn(cfg).expect("emulator");
    let mut bridge = dynamixel_bridge::Bridge::new(
        common::morf_config(emu.path()),
        std::path::Path::new("hw.yaml"),
    )
    .expect("bridge");
    let e = bridge.configure().expect_err("must refuse");
    let msg = e.to_string();
    match &e {
        DxlError::Servos {
            operation: "ping",
            failures,
        } => assert_eq!(failures.len(), 2, "{msg}"),
        other => panic!("unexpected {other:?}"),
    }
    assert!(
        msg.contains("servo 33 (joint l3_ft): ping failed: timeout"),
        "{msg}"
    );
    assert!(
        msg.contains("servo 52 (joint r2_cf): model number 1060, expected 1020"),
        "{msg}"
    );
    assert_eq!(bridge.state(), BridgeState::Unconfigured);
    // Nothing was written to any servo.
    assert!(!emu.log().iter().any(|e| matches!(e, Event::Write { .. })));
}

#[test]
fn open_failure_is_an_error_not_a_panic() {
    let mut config = common::load_for_morf(None, &common::morf_hardware_yaml()).expect("valid");
    config.port = "/nonexistent/ttyUSB7".into();
    let mut bridge =
        dynamixel_bridge::Bridge::new(config, std::path::Path::new("hw.yaml")).expect("bridge");
    let e = bridge.configure().expect_err("no such port");
    assert!(
        e.to_string()
            .contains("cannot open serial port /nonexistent/ttyUSB7"),
        "{e}"
    );
}

#[test]
fn activate_sets_goal_to_present_before_torque_on_then_moves_slowly() {
    let (emu, mut bridge) = morf_bridge();
    // The robot lies in another pose: l1_cf at 0.1 rad (2048 + 67 ticks), every tibia
    // folded to -2.95 rad (2048 - 1923 ticks), 1.2 rad from the pose's -1.75.
    emu.with_servo(12, |s| s.set_shaft_position(2115));
    for leg in 1..=6u8 {
        emu.with_servo(leg * 10 + 3, |s| s.set_shaft_position(125));
    }
    let present = bridge.configure().expect("configure").present_rad;
    emu.clear_log();
    let t0 = Instant::now();
    let pose = morf_pose();
    bridge.activate(&pose, t0).expect("activate");
    assert_eq!(bridge.state(), BridgeState::Activating);
    let e = bridge
        .command(t0, &["l1_tc"], &[0.1])
        .expect_err("no commands while activating");
    assert!(matches!(e, DxlError::WrongState { .. }), "{e:?}");

    let log = emu.log();
    let goal_write = log
        .iter()
        .position(|e| {
            matches!(
                e,
                Event::Write {
                    id: 12,
                    address: 116,
                    ..
                }
            )
        })
        .expect("goal written");
    let torque_on = log
        .iter()
        .position(|e| matches!(e, Event::Write { id: 12, address: 64, data, .. } if data == &[1]))
        .expect("torque on");
    assert!(
        goal_write < torque_on,
        "goal must be set to present before torque on"
    );
    match &log[goal_write] {
        Event::Write { data, .. } => {
            let g = u32::from_le_bytes([data[0], data[1], data[2], data[3]]);
            assert_eq!(g, 2115, "first goal is the present position");
        }
        _ => unreachable!(),
    }

    // Synthetic time: the per-cycle step of every goal is bounded by the start-up speed,
    // the first one too (from the pose at torque-on), and a cycle late by 0.4 s moves
    // no further than any other.
    let speed = bridge.config().startup_speed_rad_s;
    let mut now = t0 + Duration::from_millis(500);
    let mut previous = present;
    let mut cycles = 0;
    loop {
        now += if cycles == 100 {
            Duration::from_millis(400)
        } else {
            bridge.period()
        };
        let r = bridge.cycle(now).expect("cycle");
        for (j, p) in r.joints.iter().zip(&mut previous) {
            if p.is_finite() {
                let step = (j.goal_rad - *p).abs();
                assert!(
                    step <= speed * bridge.period().as_secs_f64() + 1e-9,
                    "{}: step {step}",
                    j.name
                );
            }
            *p = j.goal_rad;
        }
        cycles += 1;
        if r.state == BridgeState::Active {
            break;
        }
        assert!(cycles < 10_000, "never became active");
    }
    // 1.2 rad for the FT joints at 0.3 rad/s is 4 s of moving: about 400 cycles at 100 Hz.
    assert!(cycles >= 350, "start-up move too fast: {cycles} cycles");
    for (g, p) in bridge
        .cycle(now + bridge.period())
        .expect("cycle")
        .joints
        .iter()
        .zip(&pose)
    {
        assert!(
            (g.goal_rad - p).abs() < 1e-9,
            "{} ends at {} not {p}",
            g.name,
            g.goal_rad
        );
    }
    bridge
        .command(now, &["l1_tc"], &[0.1])
        .expect("commands accepted once active");
}

#[test]
fn activate_refuses_an_initial_pose_outside_the_limits() {
    let (_emu, mut bridge) = morf_bridge();
    bridge.configure().expect("configure");
    let mut pose = morf_pose();
    pose[2] = 0.3; // l1_ft at +17 deg: past its 0 deg limit (folded the wrong way)
    let e = bridge.activate(&pose, Instant::now()).expect_err("refused");
    assert!(
        matches!(&e, DxlError::OutOfLimit { joint, .. } if joint == "l1_ft"),
        "{e:?}"
    );
    assert_eq!(bridge.state(), BridgeState::Inactive);
}

#[test]
fn activate_refuses_a_joint_lying_outside_its_limits() {
    //! A goal at the nearest limit would make that joint jump: move it by hand first.
    let (emu, mut bridge) = morf_bridge();
    emu.with_servo(13, |s| s.set_shaft_position(2048 + 400)); // l1_ft at +0.61 rad > 0
    bridge.configure().expect("configure");
    let e = bridge
        .activate(&morf_pose(), Instant::now())
        .expect_err("refused");
    assert!(
        matches!(&e, DxlError::OutOfLimit { joint, .. } if joint == "l1_ft"),
        "{e:?}"
    );
    assert!(!emu.servo(13).expect("servo").torque_enabled());
}

#[test]
fn nothing_is_broadcast_to_ids_outside_the_config() {
    let (emu, mut bridge) = morf_bridge();
    bridge.configure().expect("configure");
    for e in emu.log() {
        if let Event::Received(p) = e {
            assert!(p.crc_ok);
            if p.id == BROADCAST_ID {
                assert!(
                    [instruction::SYNC_READ, instruction::SYNC_WRITE].contains(&p.instruction),
                    "unexpected broadcast instruction {:#x}",
                    p.instruction
                );
            }
        }
    }
}
