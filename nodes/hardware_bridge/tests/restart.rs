//! A hardware_bridge executable killed (SIGKILL: no torque off, no clean-up) while it drives
//! the robot, and started again: the new process measures where the servos are and ramps
//! from there, so no goal on the wire steps more than `startup_speed_rad_s x period` (the
//! rate_limiter rule) from the previous one, across the restart. The process is this test
//! binary re-run as a child calling `hardware_bridge::run_with_args`, as the executable does;
//! the servo bus emulator lives in the parent, behind a real pty, and keeps its servos
//! (torque on, holding the last goal) across the kill, as a real bus would.

mod common;

use std::collections::BTreeMap;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::*;
use dynamixel_bridge::HardwareConfig;
use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use ros_glue::{RosArgs, private_domain_id};
use servo_bus_emulator::{Emulator, EmulatorConfig, Event, reg};

const CHILD_ARGS: &str = "HARDWARE_BRIDGE_RESTART_CHILD_ARGS";

#[test]
#[ignore = "run as a child process by a_killed_hardware_bridge_restarts_without_a_joint_jump"]
fn child_hardware_bridge_for_restart() {
    let Ok(json) = std::env::var(CHILD_ARGS) else {
        return;
    };
    let args: Vec<String> = serde_json::from_str(&json).expect("child args");
    std::thread::spawn(|| {
        std::thread::sleep(Duration::from_secs(120));
        eprintln!("child: still running after 120 s, exiting");
        std::process::exit(3);
    });
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    match rt.block_on(hardware_bridge::run_with_args(
        RosArgs::parse(args).expect("ROS args"),
    )) {
        Ok(()) => std::process::exit(0),
        Err(e) => {
            eprintln!("child: {e:#}");
            std::process::exit(1);
        }
    }
}

fn spawn(ros_args: &[String], domain: u16) -> Child {
    Command::new(std::env::current_exe().expect("test binary"))
        .args([
            "--ignored",
            "--exact",
            "child_hardware_bridge_for_restart",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ARGS, serde_json::to_string(ros_args).expect("json"))
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn the child")
}

fn wait_until(what: &str, limit: Duration, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(t0.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Goal Position writes per servo, in order.
fn goals(emu: &Emulator) -> BTreeMap<u8, Vec<i32>> {
    let mut out: BTreeMap<u8, Vec<i32>> = BTreeMap::new();
    for e in emu.log() {
        if let Event::Write {
            id, address, data, ..
        } = e
            && address == reg::GOAL_POSITION
            && data.len() == 4
        {
            out.entry(id)
                .or_default()
                .push(i32::from_le_bytes([data[0], data[1], data[2], data[3]]));
        }
    }
    out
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

#[test]
fn a_killed_hardware_bridge_restarts_without_a_joint_jump() {
    let model = robot_model::RobotModel::load_by_name("morf").expect("morf");
    let pose = model.spec.initial_pose_rad();
    // Lying away from the standing pose (CF 0.5 rad higher, FT 0.45 rad more folded), so the
    // first process is killed in the middle of its start-up ramp.
    let lying: Vec<(u8, f64)> = morf_ids()
        .into_iter()
        .zip(&pose)
        .map(|(id, &q)| match id % 10 {
            2 => (id, q + 0.5),
            3 => (id, q - 0.45),
            _ => (id, q),
        })
        .collect();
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
    let domain = private_domain_id(201);
    let mut ros_args = vec!["hardware_bridge".to_string(), "--ros-args".to_string()];
    ros_args.extend(args(&emu, &yaml));

    // 1. The first process: killed 0.5 s into its ramp, torque on, holding a goal half way.
    let mut first = spawn(&ros_args, domain);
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
    let before = goals(&emu);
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
    std::thread::sleep(Duration::from_millis(200));
    let at_restart: BTreeMap<u8, i32> = morf_ids()
        .into_iter()
        .map(|id| (id, emu.servo(id).expect("servo").present_position_ticks()))
        .collect();
    emu.clear_log();

    // 2. Started again: it ramps from where the servos are, to the standing pose.
    let mut second = spawn(&ros_args, domain);
    wait_until(
        "the second process standing",
        Duration::from_secs(60),
        || {
            morf_ids().iter().zip(&pose).all(|(&id, &q)| {
                emu.servo(id).is_some_and(|s| {
                    s.torque_enabled() && (s.goal_position_ticks() - ticks(q)).abs() <= 1
                })
            })
        },
    );
    let after = goals(&emu);
    let _ = kill(Pid::from_raw(second.id() as i32), Signal::SIGTERM);
    let status = second.wait().expect("wait");
    assert!(status.success(), "second process exit {status}");
    let steps = largest_steps(&at_restart, &after);
    let largest = steps.iter().map(|s| s.1).fold(0.0, f64::max);
    eprintln!(
        "restart: largest goal step {largest} ticks (limit {max_step_ticks:.2} ticks = \
         startup_speed_rad_s x period)"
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
}
