//! Safety: goals never outside the limits whatever the commands; rate limiting; watchdog
//! hold then torque off; e-stop; torque off from another thread.

mod common;

use std::time::Duration;

use common::{MORF_JOINTS, active_morf_bridge, morf_pose};
use dynamixel_bridge::{BridgeState, DxlError, WatchdogState, model::reg};
use servo_bus_emulator::Event;

/// xorshift64*: a deterministic source of arbitrary bit patterns.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn value(&mut self) -> f64 {
        match self.next() % 6 {
            0 => f64::from_bits(self.next()), // any bit pattern: NaN, Inf, subnormal, huge
            1 => [
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::MAX,
                f64::MIN,
                0.0,
                -0.0,
            ][(self.next() % 6) as usize],
            _ => (self.next() as f64 / u64::MAX as f64 - 0.5) * 8.0, // -4..4 rad
        }
    }
}

/// Goal positions the emulator received, per ID, in order.
fn goal_writes(log: &[Event]) -> Vec<(u8, i32)> {
    log.iter()
        .filter_map(|e| match e {
            Event::Write {
                id,
                address: 116,
                data,
                ..
            } => Some((
                *id,
                i32::from_le_bytes([data[0], data[1], data[2], data[3]]),
            )),
            _ => None,
        })
        .collect()
}

#[test]
fn fuzzed_commands_never_put_a_goal_outside_the_limits() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    emu.clear_log();
    let limits: Vec<(u8, (i32, i32))> = bridge
        .joints()
        .iter()
        .map(|j| (j.id, j.calibration.limit_ticks()))
        .collect();
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut rejected = 0;
    for _ in 0..400 {
        let values: Vec<f64> = (0..18).map(|_| rng.value()).collect();
        match bridge.command(now, &MORF_JOINTS, &values) {
            Ok(_) => {}
            Err(DxlError::NonFinite { .. }) => rejected += 1,
            Err(e) => panic!("unexpected {e}"),
        }
        now += bridge.period();
        bridge.cycle(now).expect("cycle");
    }
    assert!(
        rejected > 0,
        "the fuzzer produced no NaN: it is not testing that case"
    );
    let writes = goal_writes(&emu.log());
    assert!(
        writes.len() >= 400 * 18,
        "goals were written: {}",
        writes.len()
    );
    for (id, g) in writes {
        let (_, (lo, hi)) = limits.iter().find(|(i, _)| *i == id).expect("known id");
        assert!(
            (*lo..=*hi).contains(&g),
            "servo {id}: goal {g} outside {lo}..={hi}"
        );
    }
}

#[test]
fn goals_move_at_most_max_speed_per_cycle() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    emu.clear_log();
    let max_step_ticks = bridge.config().max_speed_rad_s * bridge.period().as_secs_f64() * 4096.0
        / std::f64::consts::TAU;
    let mut far = morf_pose();
    far[0] = -1.9; // l1_tc: 1.9 rad away in one command
    for _ in 0..200 {
        bridge.command(now, &MORF_JOINTS, &far).expect("command");
        now += bridge.period();
        bridge.cycle(now).expect("cycle");
    }
    let l1_tc: Vec<i32> = goal_writes(&emu.log())
        .into_iter()
        .filter(|(id, _)| *id == 11)
        .map(|(_, g)| g)
        .collect();
    for w in l1_tc.windows(2) {
        assert!(
            f64::from((w[1] - w[0]).abs()) <= max_step_ticks.ceil(),
            "jump of {} ticks",
            w[1] - w[0]
        );
    }
    let last = *l1_tc.last().expect("goals");
    let target = bridge.joints()[0].calibration.goal_ticks(-1.9, 0.0);
    assert_eq!(last, target, "reaches the target in the end");
}

#[test]
fn command_errors_leave_targets_alone() {
    let (_emu, mut bridge, now) = active_morf_bridge();
    let e = bridge
        .command(now, &["l1_tc", "tail"], &[0.1, 0.0])
        .expect_err("unknown joint");
    assert!(
        matches!(&e, DxlError::NoSuchJoint { joint } if joint == "tail"),
        "{e:?}"
    );
    let e = bridge
        .command(now, &["l1_tc"], &[0.1, 0.2])
        .expect_err("mismatch");
    assert!(
        matches!(
            e,
            DxlError::LengthMismatch {
                names: 1,
                values: 2
            }
        ),
        "{e:?}"
    );
    let out = bridge
        .command(now, &["l1_tc", "l1_ft"], &[9.0, f64::NEG_INFINITY])
        .expect("clamped");
    assert_eq!(out.clamped, ["l1_tc", "l1_ft"]);
}

#[test]
fn watchdog_holds_then_turns_torque_off() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    let wd = bridge.config().watchdog;
    // Start moving l1_tc, then go quiet.
    let mut pose = morf_pose();
    pose[0] = -1.5;
    bridge.command(now, &MORF_JOINTS, &pose).expect("command");
    let last_command = now;
    let mut held_goal = None;
    let mut saw_hold = false;
    loop {
        now += bridge.period();
        let r = bridge.cycle(now).expect("cycle");
        let since = now - last_command;
        if since < Duration::from_millis(wd.hold_after_ms) {
            assert_eq!(r.watchdog, WatchdogState::Fed);
        } else if since < Duration::from_millis(wd.torque_off_after_ms) {
            assert_eq!(r.watchdog, WatchdogState::Holding, "at {since:?}");
            saw_hold = true;
            // Holding the present position: the goal (which ran ahead of the lagging
            // servo toward -1.5) never moves further toward -1.5.
            let g = r.joints[0].goal_rad;
            if let Some(h) = held_goal {
                assert!(
                    g >= h - 1e-9,
                    "goal moves toward the old target while holding: {h} -> {g}"
                );
            }
            held_goal = Some(g);
            assert!(emu.servo(11).expect("servo").torque_enabled());
        } else {
            assert_eq!(r.watchdog, WatchdogState::TorqueOff);
            assert_eq!(r.state, BridgeState::Inactive);
            break;
        }
    }
    assert!(saw_hold);
    assert!(
        held_goal.is_some_and(|h| h > -1.5 + 0.1),
        "hold happened before reaching the target"
    );
    for id in common::morf_ids() {
        assert!(
            !emu.servo(id).expect("servo").torque_enabled(),
            "servo {id} still has torque"
        );
    }
    let e = bridge
        .command(now, &["l1_tc"], &[0.0])
        .expect_err("no commands after torque off");
    assert!(
        matches!(
            e,
            DxlError::WrongState {
                state: BridgeState::Inactive,
                ..
            }
        ),
        "{e:?}"
    );
    // Re-activation works.
    bridge.activate(&morf_pose(), now).expect("activate again");
}

#[test]
fn a_command_ends_the_hold() {
    let (_emu, mut bridge, mut now) = active_morf_bridge();
    now += Duration::from_millis(bridge.config().watchdog.hold_after_ms + 10);
    assert_eq!(
        bridge.cycle(now).expect("cycle").watchdog,
        WatchdogState::Holding
    );
    bridge
        .command(now, &MORF_JOINTS, &morf_pose())
        .expect("command");
    now += bridge.period();
    assert_eq!(
        bridge.cycle(now).expect("cycle").watchdog,
        WatchdogState::Fed
    );
}

#[test]
fn estop_turns_torque_off_and_refuses_everything_until_reset() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    let report = bridge.estop().expect("estop");
    assert_eq!(report.confirmed.len(), 18, "{report:?}");
    assert_eq!(bridge.state(), BridgeState::EStopped);
    for id in common::morf_ids() {
        assert!(!emu.servo(id).expect("servo").torque_enabled());
    }
    let e = bridge
        .command(now, &["l1_tc"], &[0.0])
        .expect_err("refused");
    assert!(matches!(e, DxlError::EStopped { .. }), "{e:?}");
    let e = bridge.activate(&morf_pose(), now).expect_err("refused");
    assert!(matches!(e, DxlError::EStopped { .. }), "{e:?}");
    // Cycles still read positions (joint_states keep flowing) but write no goal.
    emu.clear_log();
    now += bridge.period();
    let r = bridge.cycle(now).expect("cycle");
    assert!(r.all_read());
    assert!(
        goal_writes(&emu.log()).is_empty(),
        "goal written while e-stopped"
    );
    bridge.reset_estop().expect("reset");
    assert_eq!(bridge.state(), BridgeState::Inactive);
    for id in common::morf_ids() {
        assert!(
            !emu.servo(id).expect("servo").torque_enabled(),
            "reset must not enable torque"
        );
    }
    bridge
        .activate(&morf_pose(), now)
        .expect("activate after reset");
}

#[test]
fn torque_off_handle_works_from_another_thread_and_latches() {
    let (emu, mut bridge, mut now) = active_morf_bridge();
    let handle = bridge.torque_off_handle().expect("handle");
    std::thread::spawn(move || handle.torque_off().expect("torque off"))
        .join()
        .expect("thread");
    // A sync write has no reply: wait for the emulator to have executed it.
    common::eventually("every servo is limp", || {
        common::morf_ids()
            .into_iter()
            .all(|id| !emu.servo(id).expect("servo").torque_enabled())
    });
    now += bridge.period();
    assert_eq!(
        bridge.cycle(now).expect("cycle").state,
        BridgeState::EStopped
    );
    assert!(bridge.command(now, &["l1_tc"], &[0.0]).is_err());
    // Torque Enable was sent as one broadcast sync write (plus a repeat).
    let torque_writes = emu
        .log()
        .iter()
        .filter(|e| matches!(e, Event::Write { address, data, .. } if *address == reg::TORQUE_ENABLE && data == &[0]))
        .count();
    assert!(torque_writes >= 18);
}

#[test]
fn deactivate_and_shutdown_leave_every_servo_limp() {
    let (emu, mut bridge, _now) = active_morf_bridge();
    let r = bridge.deactivate().expect("deactivate");
    assert!(r.unconfirmed.is_empty(), "{r:?}");
    assert_eq!(bridge.state(), BridgeState::Inactive);
    bridge.shutdown().expect("shutdown");
    assert_eq!(bridge.state(), BridgeState::Unconfigured);
    for id in common::morf_ids() {
        assert!(!emu.servo(id).expect("servo").torque_enabled());
    }
    let e = bridge
        .cycle(std::time::Instant::now())
        .expect_err("no port");
    assert!(matches!(e, DxlError::WrongState { .. }), "{e:?}");
}
