//! Shared helpers: MORF's servo bus emulated behind a real pty, the node pointed at it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use robot_bridge::{RunningBridge, testing::node};
use servo_bus_emulator::{Emulator, EmulatorConfig};

/// MORF's servo IDs (leg x 10 + joint).
pub fn morf_ids() -> Vec<u8> {
    (1..=6u8)
        .flat_map(|leg| (1..=3u8).map(move |j| leg * 10 + j))
        .collect()
}

/// 18 emulated XM430-W350 resting in MORF's standing pose (direction 1, offset 0), as a
/// robot put down before power-on: a joint outside its range (an FT at 0 rad, a straight
/// leg) would be refused.
pub fn emulator() -> Emulator {
    let pose = robot_model::RobotModel::load_by_name("morf")
        .expect("robots/morf")
        .spec
        .initial_pose_rad();
    Emulator::spawn(EmulatorConfig::xm430_w350_at(
        morf_ids().into_iter().zip(pose),
    ))
    .expect("emulator")
}

pub fn repo() -> PathBuf {
    cpg_rbf::workspace_root()
}

/// The shipped hardware.yaml with a faster start-up move (1.5 rad/s instead of 0.3) so
/// that tests do not wait six seconds for MORF to stand up; everything else as shipped.
pub fn test_hardware_yaml(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("robots/morf/hardware.yaml")).expect("read");
    assert!(
        text.contains("startup_speed_rad_s: 0.3"),
        "shipped start-up speed"
    );
    let text = text.replace("startup_speed_rad_s: 0.3", "startup_speed_rad_s: 1.5");
    let path = dir.join("hardware.yaml");
    std::fs::write(&path, text).expect("write");
    path
}

/// The ROS arguments that point the node at `emu` with the test hardware.yaml.
pub fn args(emu: &Emulator, yaml: &Path) -> Vec<String> {
    vec![
        "-p".into(),
        format!("hardware_config:={}", yaml.display()),
        "-p".into(),
        format!("port:={}", emu.path().display()),
    ]
}

/// hardware_bridge in this process on `domain`, on the emulated bus.
pub fn start(domain: u16, emu: &Emulator, yaml: &Path, extra: &[&str]) -> RunningBridge {
    let mut a = args(emu, yaml);
    a.extend(extra.iter().map(|s| s.to_string()));
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    hardware_bridge::start(node("hardware_bridge", domain, &a), false)
        .expect("hardware_bridge starts")
}

/// Servo ticks of a joint angle with the shipped calibration (direction 1, offset 0).
pub fn ticks(rad: f64) -> i32 {
    2048 + (rad * 4096.0 / std::f64::consts::TAU).round() as i32
}

/// MORF's initial pose (robot.yaml), spec order = ID order.
pub fn initial_pose() -> Vec<f64> {
    robot_model::RobotModel::load_by_name("morf")
        .expect("morf")
        .spec
        .initial_pose_rad()
}

/// Joint names, spec order.
pub fn joint_names() -> Vec<String> {
    robot_model::RobotModel::load_by_name("morf")
        .expect("morf")
        .spec
        .joint_names()
        .iter()
        .map(|s| s.to_string())
        .collect()
}
