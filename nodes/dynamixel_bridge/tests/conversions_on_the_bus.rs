//! Direction and zero offset applied end to end: what the emulated servo reports becomes
//! the joint angle, and a joint command becomes the goal ticks on the wire.

mod common;

use std::f64::consts::TAU;
use std::time::Instant;

use dynamixel_bridge::{Bridge, BridgeState, Direction};
use servo_bus_emulator::{Emulator, EmulatorConfig};

#[test]
fn reversed_servo_with_offset_reads_and_commands_in_joint_angles() {
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350(common::morf_ids())).expect("emulator");
    let mut config = common::morf_config(emu.path());
    config.joints[0].direction = Direction::Reverse; // l1_tc
    config.joints[0].zero_offset_ticks = 100;
    // Joint zero is at 2148 ticks; the shaft is 200 ticks below it.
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
