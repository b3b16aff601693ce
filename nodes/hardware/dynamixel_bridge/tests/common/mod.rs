//! Shared test helpers: MORF's configuration pointed at an emulated bus on a pty.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use dynamixel_bridge::{Bridge, DxlError, HardwareConfig, RobotJoint};
use servo_bus_emulator::{Emulator, EmulatorConfig};

/// MORF's joint names in configuration order.
pub const MORF_JOINTS: [&str; 18] = [
    "l1_tc", "l1_cf", "l1_ft", "l2_tc", "l2_cf", "l2_ft", "l3_tc", "l3_cf", "l3_ft", "r1_tc",
    "r1_cf", "r1_ft", "r2_tc", "r2_cf", "r2_ft", "r3_tc", "r3_cf", "r3_ft",
];

/// MORF's servo IDs in configuration order.
pub fn morf_ids() -> Vec<u8> {
    (1..=6u8)
        .flat_map(|leg| (1..=3u8).map(move |j| leg * 10 + j))
        .collect()
}

/// The shipped hardware.yaml.
pub fn morf_hardware_yaml() -> PathBuf {
    cpg_rbf::workspace_root().join("robots/morf/hardware.yaml")
}

/// MORF's robot folder (its URDF holds the joint ranges).
pub fn morf_model() -> robot_model::RobotModel {
    robot_model::RobotModel::load_by_name("morf").expect("robots/morf")
}

/// Loads the shipped hardware.yaml (or `text` as if it were it) for MORF's joints.
pub fn load_for_morf(text: Option<&str>, path: &Path) -> Result<HardwareConfig, DxlError> {
    let model = morf_model();
    let joints = RobotJoint::of(&model);
    match text {
        Some(t) => HardwareConfig::from_yaml_str(t, path, Some(&joints)),
        None => HardwareConfig::load(path, Some(&joints)),
    }
}

/// The shipped MORF configuration with its port replaced by `port`.
pub fn morf_config(port: &Path) -> HardwareConfig {
    let mut c = load_for_morf(None, &morf_hardware_yaml()).expect("shipped config");
    c.port = port.to_path_buf();
    c
}

/// A pose inside every limit of the shipped configuration (rad): MORF's standing pose
/// but for the TCs at 0.
pub fn morf_pose() -> Vec<f64> {
    MORF_JOINTS
        .iter()
        .map(|j| match &j[3..] {
            "tc" => 0.0,
            "cf" => 0.35,
            _ => -1.75,
        })
        .collect()
}

/// MORF's 18 XM430-W350 servos resting at `morf_pose()` (direction 1, offset 0), as at
/// power-on: a joint outside its range (FT at 0 rad, a straight leg) is refused.
pub fn morf_emulator_config() -> EmulatorConfig {
    EmulatorConfig::xm430_w350_at(morf_ids().into_iter().zip(morf_pose()))
}

/// An emulated MORF bus at `morf_pose()` and a bridge on it.
pub fn morf_bridge() -> (Emulator, Bridge) {
    let emu = Emulator::spawn(morf_emulator_config()).expect("emulator");
    let config = morf_config(emu.path());
    let bridge = Bridge::new(config, &morf_hardware_yaml()).expect("bridge");
    (emu, bridge)
}

/// A configured and active bridge at `morf_pose()`, with `now` the time of the last cycle.
pub fn active_morf_bridge() -> (Emulator, Bridge, Instant) {
    let (emu, mut bridge) = morf_bridge();
    bridge.configure().expect("configure");
    let t0 = Instant::now();
    bridge.activate(&morf_pose(), t0).expect("activate");
    // Synthetic time: the start-up move is done after its duration, whatever the wall clock.
    let mut now = t0;
    for _ in 0..10_000 {
        now += bridge.period();
        let r = bridge.cycle(now).expect("cycle");
        if r.state == dynamixel_bridge::BridgeState::Active {
            return (emu, bridge, now);
        }
    }
    panic!("start-up move never finished");
}

/// Waits (wall clock, generously) until `f` holds on the emulator; panics with `what`.
pub fn eventually(what: &str, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(10) {
        if f() {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("timed out waiting until {what}");
}
