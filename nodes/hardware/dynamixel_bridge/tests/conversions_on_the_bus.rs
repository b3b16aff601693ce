//! Direction and zero offset applied end to end: what the emulated servo reports becomes
//! the joint angle, and a joint command becomes the goal ticks on the wire.

mod common;

use std::f64::consts::TAU;
use std::time::Instant;

use dynamixel_bridge::{Bridge, BridgeState, Direction};
use servo_bus_emulator::Emulator;

#[test]
fn reversed_servo_with_offset_reads_and_commands_in_joint_angles() {
    let emu = Emulator::spawn(common::morf_emulator_config()).expect("emulator");
    let mut config = common::morf_config(emu.path());
    config.joints[0].direction = Direction::Reverse; // l1_tc
    config.joints[0].zero_offset_ticks = 100;
    // Joint zero is at 2148 ticks; the shaft is 200 ticks below it (the other servos rest
    // at the pose).
    emu.with_servo(11, |s| s.set_shaft_position(1948));
    let mut bridge = Bridge::new(config, std::path::Path::new("hw.yaml")).expect("bridge");
    let report = bridge.configure().expect("configure");
    let expected = 200.0 * TAU / 4096.0; // reversed: fewer ticks = positive angle
    assert!(
        (report.present_rad[0] - expected).abs() < 1e-12,
        "{}",
        report.present_rad[0]
    );

    let mut pose = common::morf_pose();
    pose[0] = expected;
    let t0 = Instant::now();
    bridge.activate(&pose, t0).expect("activate");
    let mut now = t0;
    while bridge.cycle(now).expect("cycle").state != BridgeState::Active {
        now += bridge.period();
    }
    bridge.command(now, &["l1_tc"], &[-0.25]).expect("command");
    for _ in 0..100 {
        now += bridge.period();
        bridge.command(now, &["l1_tc"], &[-0.25]).expect("command");
        bridge.cycle(now).expect("cycle");
    }
    let goal = emu.servo(11).expect("servo").goal_position_ticks();
    let want = (2148.0 + 0.25 * 4096.0 / TAU).round() as i32; // reversed: -0.25 rad = more ticks
    assert_eq!(goal, want);
}

#[test]
fn velocity_and_current_are_read_when_configured() {
    //! One contiguous block 126..=135: current, velocity, position (offsets matter).
    let emu = Emulator::spawn(common::morf_emulator_config()).expect("emulator");
    let mut config = common::morf_config(emu.path());
    config.read.velocity = true;
    config.read.current = true;
    config.joints[3].direction = Direction::Reverse; // l2_tc
    let mut bridge = Bridge::new(config, std::path::Path::new("hw.yaml")).expect("bridge");
    bridge.configure().expect("configure");
    let pose = common::morf_pose();
    bridge
        .activate_blocking(&pose, std::time::Duration::from_secs(5))
        .expect("activate");
    let mut target = pose.clone();
    target[3] = 0.35; // l2_tc moves in the positive joint direction on a reversed servo
    let names = common::MORF_JOINTS;
    let mut seen = false;
    for _ in 0..400 {
        let now = Instant::now();
        bridge.command(now, &names, &target).expect("command");
        let r = bridge.cycle(now).expect("cycle");
        let j = &r.joints[3];
        assert!(j.position_rad.is_some() && j.velocity_rad_s.is_some() && j.current_a.is_some());
        let v = j.velocity_rad_s.unwrap_or(0.0);
        if v > 0.05 {
            assert!(
                j.current_a.unwrap_or(0.0) > 0.0,
                "current has the sign of the motion"
            );
            assert!(
                r.joints[0].velocity_rad_s.is_some_and(|v| v.abs() < 1e-9),
                "l1_tc is still"
            );
            seen = true;
            break;
        }
        assert!(v > -0.05, "velocity has the wrong sign: {v}");
        std::thread::sleep(bridge.period());
    }
    assert!(seen, "l2_tc never reported a positive velocity");
}
