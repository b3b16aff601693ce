//! Every cycle accounts for every ID: a silent servo or bad CRC replies are retried and
//! then reported for that ID only; a hardware error marks the leg faulty; recovery.

mod common;

use common::{active_morf_bridge, morf_pose};
use dynamixel_bridge::{BridgeState, CommError, CommStatus, LegFaultReason};
use servo_bus_emulator::{FaultBudget, hw_error};

#[test]
fn silent_servo_is_reported_missing_and_every_other_id_is_read() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    emu.set_silent(22, FaultBudget::Always); // l2_cf, in the middle of the sync read
    now += bridge.period();
    let r = bridge.cycle(now).expect("cycle");
    assert_eq!(r.joints.len(), 18, "every joint is in the report");
    for j in &r.joints {
        if j.id == 22 {
            assert!(
                matches!(
                    j.comm,
                    CommStatus::Missing {
                        error: CommError::Timeout,
                        attempts: 1
                    }
                ),
                "{:?}",
                j.comm
            );
            assert_eq!(
                j.position_rad, None,
                "no stale position for a missing servo"
            );
        } else {
            // Replies are matched by ID: the IDs after the silent one are read in the sync
            // read itself, and the silent one is not retried (issue 11).
            assert_eq!(
                j.comm,
                CommStatus::Ok { attempts: 1 },
                "{} ({})",
                j.name,
                j.id
            );
            assert!(j.position_rad.is_some(), "{}", j.name);
        }
    }
    assert!(!r.all_read());
}

#[test]
fn silent_servo_is_excluded_then_taken_back_when_it_answers() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    emu.set_silent(41, FaultBudget::Always);
    let limit = bridge.config().comm.exclude_after_missed_cycles;
    let mut last = None;
    for _ in 0..limit + 1 {
        now += bridge.period();
        last = Some(bridge.cycle(now).expect("cycle"));
    }
    let r = last.expect("report");
    let j = r.joints.iter().find(|j| j.id == 41).expect("r1_tc");
    assert!(
        matches!(j.comm, CommStatus::Excluded { .. }),
        "{:?}",
        j.comm
    );
    let leg = r
        .faulty_legs
        .iter()
        .find(|l| l.leg == "R1")
        .expect("R1 faulty");
    assert!(
        leg.reasons.contains(&LegFaultReason::Lost {
            joint: "r1_tc".into()
        }),
        "{leg:?}"
    );
    assert!(
        r.joints
            .iter()
            .filter(|j| j.id != 41)
            .all(|j| j.comm.is_ok())
    );

    emu.set_silent(41, FaultBudget::Off);
    let probe = u64::from(bridge.config().comm.probe_period_cycles);
    let mut back = false;
    for _ in 0..=probe + 1 {
        now += bridge.period();
        let r = bridge.cycle(now).expect("cycle");
        if r.joints
            .iter()
            .find(|j| j.id == 41)
            .is_some_and(|j| j.comm.is_ok())
        {
            back = true;
            break;
        }
    }
    assert!(
        back,
        "servo 41 was not taken back after answering the probe ping"
    );
}

/// A bus on which no servo answers (adapter hiccup, this process stalled, cable or servo
/// power) is a bus fault, not 18 silent servos: none is excluded however long it lasts,
/// so all are read again in the first cycle after it (issue 11: a machine-load hiccup
/// must never turn a healthy bus into "all servos missing").
#[test]
fn a_whole_bus_silence_excludes_no_servo() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    let ids = common::morf_ids();
    for &id in &ids {
        emu.set_silent(id, FaultBudget::Always);
    }
    let cycles = bridge.config().comm.exclude_after_missed_cycles * 3;
    for k in 1..=cycles {
        now += bridge.period();
        let r = bridge.cycle(now).expect("cycle");
        assert_eq!(r.bus_missed_cycles, k, "cycle {k}");
        assert!(
            r.joints.iter().all(|j| matches!(
                j.comm,
                CommStatus::Missing {
                    error: CommError::Timeout,
                    ..
                }
            )),
            "cycle {k}: {:?}",
            r.joints.iter().map(|j| &j.comm).collect::<Vec<_>>()
        );
        assert!(r.faulty_legs.is_empty(), "cycle {k}: {:?}", r.faulty_legs);
    }
    for &id in &ids {
        emu.set_silent(id, FaultBudget::Off);
    }
    // The first cycle in which the bus answers (the next one, unless this machine stalls the
    // emulator beyond the reply timeout) reads every servo.
    let mut r;
    let mut k = 0;
    loop {
        now += bridge.period();
        r = bridge.cycle(now).expect("cycle");
        k += 1;
        if r.bus_missed_cycles == 0 || k == 50 {
            break;
        }
    }
    assert_eq!(r.bus_missed_cycles, 0, "the bus never answered again");
    assert!(
        r.all_read(),
        "{:?}",
        r.joints.iter().map(|j| &j.comm).collect::<Vec<_>>()
    );
    assert!(r.faulty_legs.is_empty(), "{:?}", r.faulty_legs);
}

/// One servo answering is enough for the others' silence to count: three silent servos of
/// one leg are excluded (leg fault `Lost`) while the other 15 are read.
#[test]
fn several_silent_servos_are_excluded_while_the_others_are_read() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    for id in [51, 52, 53] {
        emu.set_silent(id, FaultBudget::Always);
    }
    let limit = bridge.config().comm.exclude_after_missed_cycles;
    let mut last = None;
    for _ in 0..limit {
        now += bridge.period();
        last = Some(bridge.cycle(now).expect("cycle"));
    }
    let r = last.expect("report");
    assert_eq!(r.bus_missed_cycles, 0);
    let leg = r
        .faulty_legs
        .iter()
        .find(|l| l.leg == "R2")
        .expect("R2 faulty");
    assert_eq!(leg.reasons.len(), 3, "{leg:?}");
    assert_eq!(r.faulty_legs.len(), 1, "{:?}", r.faulty_legs);
    assert!(
        r.joints
            .iter()
            .filter(|j| ![51, 52, 53].contains(&j.id))
            .all(|j| j.comm == CommStatus::Ok { attempts: 1 })
    );
}

#[test]
fn bad_crc_once_is_retried_and_read() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    emu.set_bad_crc(33, FaultBudget::Next(1));
    now += bridge.period();
    let r = bridge.cycle(now).expect("cycle");
    let j = r.joints.iter().find(|j| j.id == 33).expect("l3_ft");
    assert_eq!(j.comm, CommStatus::Ok { attempts: 2 }, "read on the retry");
    assert!(r.all_read());
}

#[test]
fn bad_crc_always_is_reported_for_that_id_only() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    emu.set_bad_crc(11, FaultBudget::Always);
    now += bridge.period();
    let r = bridge.cycle(now).expect("cycle");
    for j in &r.joints {
        if j.id == 11 {
            assert!(
                matches!(
                    j.comm,
                    CommStatus::Missing {
                        error: CommError::Crc,
                        ..
                    }
                ),
                "{:?}",
                j.comm
            );
        } else {
            assert_eq!(j.comm, CommStatus::Ok { attempts: 1 }, "{}", j.name);
        }
    }
}

#[test]
fn overload_marks_the_leg_faulty_and_recovery_reboots_it() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    emu.inject_hardware_error(53, hw_error::OVERLOAD); // r2_ft
    assert!(!emu.servo(53).expect("servo").torque_enabled(), "shutdown");
    now += bridge.period();
    let r = bridge.cycle(now).expect("cycle");
    // The alert bit of the sync-read reply triggers the status read in the same cycle.
    assert!(r.status_read);
    let j = r.joints.iter().find(|j| j.id == 53).expect("r2_ft");
    assert_eq!(j.hardware_error.names(), ["overload"]);
    assert_eq!(r.faulty_legs.len(), 1, "{:?}", r.faulty_legs);
    assert_eq!(r.faulty_legs[0].leg, "R2");
    assert!(
        matches!(&r.faulty_legs[0].reasons[0], LegFaultReason::HardwareError { joint, .. } if joint == "r2_ft")
    );
    assert_eq!(r.state, BridgeState::Active, "the other legs keep going");

    emu.clear_log();
    let rec = bridge.recover(now).expect("recover");
    assert_eq!(rec.recovered, ["r2_ft"], "{rec:?}");
    assert!(rec.failed.is_empty(), "{rec:?}");
    let log = emu.log();
    assert!(
        log.iter()
            .any(|e| matches!(e, servo_bus_emulator::Event::Reboot { id: 53 })),
        "rebooted"
    );
    assert!(
        !log.iter()
            .any(|e| matches!(e, servo_bus_emulator::Event::Reboot { id } if *id != 53)),
        "only 53 rebooted"
    );
    let s = emu.servo(53).expect("servo");
    assert!(s.torque_enabled(), "torque back on");
    assert_eq!(s.hardware_error(), 0);
    for _ in 0..20 {
        now += bridge.period();
        let r = bridge.cycle(now).expect("cycle");
        assert!(r.faulty_legs.is_empty(), "{:?}", r.faulty_legs);
    }
}

#[test]
fn rejoining_servo_returns_to_its_target_at_the_startup_speed() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    // The overloaded servo falls: torque off, shaft 0.5 rad away.
    emu.inject_hardware_error(12, hw_error::OVERLOAD);
    emu.with_servo(12, |s| s.set_shaft_position(2048 + 800));
    now += bridge.period();
    bridge.cycle(now).expect("cycle");
    bridge.recover(now).expect("recover");
    let target = morf_pose()[1];
    let names = common::MORF_JOINTS;
    let speed = bridge.config().startup_speed_rad_s;
    let mut previous = None;
    for _ in 0..2000 {
        now += bridge.period();
        bridge.command(now, &names, &morf_pose()).expect("command");
        let r = bridge.cycle(now).expect("cycle");
        let g = r.joints[1].goal_rad;
        if let Some(p) = previous {
            let step: f64 = g - p;
            assert!(
                step.abs() <= speed * bridge.period().as_secs_f64() + 1e-9,
                "step {step}"
            );
        }
        previous = Some(g);
        if (g - target).abs() < 1e-9 {
            return;
        }
    }
    panic!("l1_cf never came back to its target");
}

#[test]
fn periodic_status_read_sees_a_torque_that_went_off() {
    //! A servo that rebooted by itself (brown-out) answers again but is limp.
    let (emu, mut bridge, mut now) = active_morf_bridge();
    emu.with_servo(61, |s| s.reset_ram());
    let period = bridge.config().hardware_error_period_cycles;
    let mut seen = false;
    for _ in 0..=period {
        now += bridge.period();
        let names = common::MORF_JOINTS;
        bridge.command(now, &names, &morf_pose()).expect("command");
        let r = bridge.cycle(now).expect("cycle");
        if r.faulty_legs.iter().any(|l| {
            l.leg == "R3"
                && l.reasons.contains(&LegFaultReason::TorqueLost {
                    joint: "r3_tc".into(),
                })
        }) {
            seen = true;
            break;
        }
    }
    assert!(seen, "torque loss of r3_tc never reported");
    let rec = bridge.recover(now).expect("recover");
    assert_eq!(rec.recovered, ["r3_tc"]);
    assert!(emu.servo(61).expect("servo").torque_enabled());
}
