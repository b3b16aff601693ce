//! A hardware_bridge executable killed (SIGKILL: no torque off, no clean-up) while it drives
//! the robot, and started again: the new process measures where the servos are and ramps
//! from there, so no goal on the wire steps more than `startup_speed_rad_s x period` (the
//! rate_limiter rule) from the previous one, across the restart. With the EEPROM settings
//! unchanged, torque never goes off (the legs do not drop); with one setting changed in
//! hardware.yaml, that servo alone gets torque off for the write (logged) and back on. The
//! process is this test binary re-run as a child calling `hardware_bridge::run`,
//! as the executable does; the servo bus emulator lives in the parent, behind a real pty,
//! and keeps its servos (torque on, holding the last goal) across the kill, as a real bus
//! would. The times printed (torque on/off) are from the emulator's event log.

mod common;

use std::collections::BTreeMap;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use common::*;
use dynamixel_bridge::HardwareConfig;
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use ros_glue::private_domain_id;
use servo_bus_emulator::{Emulator, EmulatorConfig, Event, reg};

const CHILD_ARGS: &str = "HARDWARE_BRIDGE_RESTART_CHILD_ARGS";

#[test]
#[ignore = "run as a child process by a_killed_hardware_bridge_restarts_without_a_joint_jump"]
fn child_hardware_bridge_for_restart() {
    child_process(CHILD_ARGS);
}

fn spawn(ros_args: &[String], domain: u16, stderr: Stdio) -> Child {
    spawn_child(
        "child_hardware_bridge_for_restart",
        CHILD_ARGS,
        ros_args,
        domain,
        stderr,
    )
}

fn wait_until(what: &str, limit: Duration, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(t0.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The largest goal step of each servo from `start` through `goals` (ticks).
fn largest_steps(start: &BTreeMap<u8, i32>, goals: &BTreeMap<u8, Vec<i32>>) -> Vec<(u8, f64)> {
    start
        .iter()
        .map(|(id, &s)| {
            let mut previous = s;
            let mut largest = 0.0f64;
            for &g in goals.get(id).map(Vec::as_slice).unwrap_or(&[]) {
                largest = largest.max(f64::from((g - previous).abs()));
                previous = g;
            }
            (*id, largest)
        })
        .collect()
}

/// Torque Enable writes that changed a servo's torque, in order: (time, id, on).
fn torque_changes(log: &[(Instant, Event)]) -> Vec<(Instant, u8, bool)> {
    log.iter()
        .filter_map(|(t, e)| match e {
            Event::Write {
                id,
                address,
                data,
                torque_was_on,
                result: Ok(()),
            } if *address == reg::TORQUE_ENABLE
                && data.len() == 1
                && (data[0] == 1) != *torque_was_on =>
            {
                Some((*t, *id, data[0] == 1))
            }
            _ => None,
        })
        .collect()
}

/// What the restart changes in hardware.yaml before the second process starts.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Restart {
    /// Nothing: every EEPROM setting matches.
    Unchanged,
    /// l2_tc (servo 21) tightened to max 0.3 rad: its Max Position Limit differs.
    LimitTightened,
}

const TIGHTENED_ID: u8 = 21;

fn killed_and_restarted(restart: Restart) {
    let model = robot_model::RobotModel::load_by_name("morf").expect("morf");
    let pose = model.spec.initial_pose_rad();
    // Lying away from the standing pose, so the first process is killed in the middle of its
    // start-up ramp.
    let lying = lying(&pose);
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350_at(lying.clone())).expect("emulator");
    // The shipped hardware.yaml (start-up speed 0.3 rad/s: the ramp takes ~1.7 s).
    let dir = tempfile::tempdir().expect("tempdir");
    let yaml = dir.path().join("hardware.yaml");
    std::fs::copy(repo().join("robots/morf/hardware.yaml"), &yaml).expect("copy");
    let hw = HardwareConfig::load(&yaml, Some(&dynamixel_bridge::RobotJoint::of(&model)))
        .expect("shipped");
    let period = Duration::from_secs_f64(1.0 / hw.control_rate_hz);
    let max_step_ticks =
        rate_limiter::max_step_rad(hw.startup_speed_rad_s, period) * 4096.0 / std::f64::consts::TAU;
    let domain = private_domain_id(match restart {
        Restart::Unchanged => 201,
        Restart::LimitTightened => 202,
    });
    let ros_args = child_ros_args(&emu, &yaml);

    // 1. The first process: killed 0.5 s into its ramp, torque on, holding a goal half way.
    let mut first = spawn(&ros_args, domain, Stdio::null());
    wait_until(
        "the first process's torque on",
        Duration::from_secs(60),
        || {
            morf_ids()
                .iter()
                .all(|&id| emu.servo(id).is_some_and(|s| s.torque_enabled()))
        },
    );
    std::thread::sleep(Duration::from_millis(500));
    kill(Pid::from_raw(first.id() as i32), Signal::SIGKILL).expect("SIGKILL");
    let _ = first.wait();
    let killed_at = Instant::now();
    let before = goal_writes(&emu);
    let lying_ticks: BTreeMap<u8, i32> = lying.iter().map(|&(id, q)| (id, ticks(q))).collect();
    for (id, step) in largest_steps(&lying_ticks, &before) {
        assert!(
            step <= max_step_ticks + 1.0,
            "first process, servo {id}: step {step} ticks"
        );
    }
    // Killed in the middle of the ramp: a servo still has far to go, and torque is on.
    let half_way = morf_ids().into_iter().any(|id| {
        let s = emu.servo(id).expect("servo");
        let q = pose[morf_ids().iter().position(|&x| x == id).expect("id")];
        s.torque_enabled() && (s.goal_position_ticks() - ticks(q)).abs() > 50
    });
    assert!(
        half_way,
        "the first process was not killed in the middle of its ramp"
    );
    let mut tightened_ticks = None;
    if restart == Restart::LimitTightened {
        let text = std::fs::read_to_string(&yaml).expect("read");
        let from = "{ name: l2_tc, id: 21, direction: 1, zero_offset_ticks: 0 }";
        assert!(text.contains(from), "shipped l2_tc line");
        let text = text.replace(
            from,
            "{ name: l2_tc, id: 21, direction: 1, zero_offset_ticks: 0, max_rad: 0.3 }",
        );
        std::fs::write(&yaml, text).expect("write");
        let hw = HardwareConfig::load(&yaml, Some(&dynamixel_bridge::RobotJoint::of(&model)))
            .expect("tightened");
        let j = hw
            .joint_maps()
            .into_iter()
            .find(|j| j.id == TIGHTENED_ID)
            .expect("l2_tc");
        let wanted = j.calibration.limit_ticks().1 as u32;
        let found = emu
            .servo(TIGHTENED_ID)
            .expect("servo")
            .register_u32(reg::MAX_POSITION_LIMIT);
        assert_ne!(
            found, wanted,
            "the tightened limit must differ from the servo's"
        );
        tightened_ticks = Some((found, wanted));
    }
    std::thread::sleep(Duration::from_millis(200));
    let at_restart: BTreeMap<u8, i32> = morf_ids()
        .into_iter()
        .map(|id| (id, emu.servo(id).expect("servo").present_position_ticks()))
        .collect();
    emu.clear_log();

    // 2. Started again: it ramps from where the servos are, to the standing pose.
    let stderr_path = dir.path().join("second.stderr");
    let stderr = std::fs::File::create(&stderr_path).expect("stderr file");
    let started_at = Instant::now();
    let mut second = spawn(&ros_args, domain, Stdio::from(stderr));
    wait_until(
        "the second process standing",
        Duration::from_secs(60),
        || standing(&emu, &pose, 1),
    );
    let log = emu.timed_log();
    let after = goal_writes(&emu);
    let _ = kill(Pid::from_raw(second.id() as i32), Signal::SIGTERM);
    let status = second.wait().expect("wait");
    assert!(status.success(), "second process exit {status}");
    let stderr = std::fs::read_to_string(&stderr_path).expect("stderr");

    let steps = largest_steps(&at_restart, &after);
    let largest = steps.iter().map(|s| s.1).fold(0.0, f64::max);
    eprintln!(
        "restart ({restart:?}): largest goal step {largest} ticks (limit {max_step_ticks:.2} \
         ticks = startup_speed_rad_s x period)"
    );
    for (id, step) in steps {
        // One tick of rounding either way.
        assert!(
            step <= max_step_ticks + 1.0,
            "after the restart, servo {id}: a goal steps {step} ticks (limit {max_step_ticks:.2})"
        );
        assert!(
            !after[&id].is_empty(),
            "servo {id}: no goal after the restart"
        );
    }
    let first_event = log.first().map(|e| e.0).expect("the second process talked");
    let first_goal = log
        .iter()
        .find(|(_, e)| matches!(e, Event::Write { address, .. } if *address == reg::GOAL_POSITION))
        .map(|e| e.0)
        .expect("a goal");
    let ms = |a: Instant, b: Instant| b.saturating_duration_since(a).as_secs_f64() * 1e3;
    eprintln!(
        "restart ({restart:?}): no bridge for {:.0} ms (kill to the second process's first \
         packet: 200 ms of it this test's wait, {:.0} ms the process starting), first goal \
         {:.0} ms after its first packet (emulator without wire timing)",
        ms(killed_at, first_event),
        ms(started_at, first_event),
        ms(first_event, first_goal)
    );
    let changes = torque_changes(&log);
    match restart {
        Restart::Unchanged => {
            assert!(
                changes.is_empty(),
                "torque changed during the restart: {changes:?}"
            );
            let eeprom_writes: Vec<&Event> = log
                .iter()
                .map(|(_, e)| e)
                .filter(
                    |e| matches!(e, Event::Write { address, .. } if *address < reg::TORQUE_ENABLE),
                )
                .collect();
            assert!(
                eeprom_writes.is_empty(),
                "no EEPROM write when every setting matches: {eeprom_writes:?}"
            );
            eprintln!(
                "restart ({restart:?}): torque stayed on on all 18 servos through the kill \
                 and the restart (0 ms off); on for {:.0} ms from the kill to standing",
                ms(killed_at, log.last().map(|e| e.0).expect("events"))
            );
        }
        Restart::LimitTightened => {
            let (found, wanted) = tightened_ticks.expect("tightened");
            // Only the tightened servo's torque changes: off, then on again.
            let ids: Vec<(u8, bool)> = changes.iter().map(|c| (c.1, c.2)).collect();
            assert_eq!(
                ids,
                [(TIGHTENED_ID, false), (TIGHTENED_ID, true)],
                "torque changes during the restart: {changes:?}"
            );
            let limit_write = log
                .iter()
                .find_map(|(t, e)| match e {
                    Event::Write {
                        id,
                        address,
                        data,
                        torque_was_on,
                        result,
                    } if *id == TIGHTENED_ID && *address == reg::MAX_POSITION_LIMIT => {
                        Some((*t, data.clone(), *torque_was_on, *result))
                    }
                    _ => None,
                })
                .expect("the max position limit written");
            assert_eq!(limit_write.1, wanted.to_le_bytes().to_vec());
            assert!(!limit_write.2, "EEPROM written with torque on");
            assert_eq!(limit_write.3, Ok(()), "the servo refused the write");
            assert!(changes[0].0 <= limit_write.0 && limit_write.0 <= changes[1].0);
            assert_eq!(
                emu.servo(TIGHTENED_ID)
                    .expect("servo")
                    .register_u32(reg::MAX_POSITION_LIMIT),
                wanted
            );
            let line = format!(
                "servo 21 (l2_tc): max position limit {found} -> {wanted} written with torque off"
            );
            assert!(
                stderr.contains(&line),
                "not logged ({line:?}); stderr:\n{stderr}"
            );
            eprintln!(
                "restart ({restart:?}): servo 21 torque off for {:.1} ms (off before the \
                 EEPROM write, on again at activation); the other 17 stayed on (0 ms off)",
                ms(changes[0].0, changes[1].0)
            );
        }
    }
}

#[test]
fn a_killed_hardware_bridge_restarts_without_a_joint_jump_or_torque_off() {
    killed_and_restarted(Restart::Unchanged);
}

#[test]
fn a_restart_with_a_changed_eeprom_setting_writes_it_with_that_servo_torque_off() {
    killed_and_restarted(Restart::LimitTightened);
}
