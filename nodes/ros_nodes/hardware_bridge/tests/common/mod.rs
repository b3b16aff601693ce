//! Shared helpers: MORF's servo bus emulated behind a real pty, the node pointed at it (in
//! this process or as a child process), what the bus saw.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use robot_bridge::{
    RunningBridge,
    testing::{BridgePeer, WAIT, eventually, node},
};
use ros_glue::{RosArgs, private_domain_id};
use servo_bus_emulator::{Emulator, EmulatorConfig, Event, reg};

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

/// `hardware_bridge --ros-args` pointed at `emu` with the test hardware.yaml: the command
/// line of a child process.
pub fn child_ros_args(emu: &Emulator, yaml: &Path) -> Vec<String> {
    let mut ros_args = vec!["hardware_bridge".to_string(), "--ros-args".to_string()];
    ros_args.extend(args(emu, yaml));
    ros_args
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

/// Whether every servo has torque on and its goal within `tolerance` ticks of `pose`.
pub fn standing(emu: &Emulator, pose: &[f64], tolerance: i32) -> bool {
    morf_ids().iter().zip(pose).all(|(&id, &q)| {
        emu.servo(id).is_some_and(|s| {
            s.torque_enabled() && (s.goal_position_ticks() - ticks(q)).abs() <= tolerance
        })
    })
}

/// Waits until every servo's goal is within 2 ticks of `pose` and its torque is on.
pub async fn wait_for_goals(emu: &Emulator, pose: &[f64], what: &str) {
    eventually(what, WAIT, || standing(emu, pose, 2).then_some(())).await;
}

/// Whether every servo's goal is within 2 ticks of `pose` (torque on or off).
pub fn goals_at(emu: &Emulator, pose: &[f64]) -> bool {
    morf_ids().iter().zip(pose).all(|(&id, &q)| {
        emu.servo(id)
            .is_some_and(|s| (s.goal_position_ticks() - ticks(q)).abs() <= 2)
    })
}

/// Whether every servo has torque on.
pub fn all_torque_on(emu: &Emulator) -> bool {
    morf_ids()
        .iter()
        .all(|&id| emu.servo(id).expect("servo").torque_enabled())
}

/// Whether every servo has torque off.
pub fn all_torque_off(emu: &Emulator) -> bool {
    morf_ids()
        .iter()
        .all(|&id| !emu.servo(id).expect("servo").torque_enabled())
}

/// Every servo's goal (ticks), in ID order.
pub fn goal_ticks(emu: &Emulator) -> Vec<i32> {
    morf_ids()
        .iter()
        .map(|&id| emu.servo(id).expect("servo").goal_position_ticks())
        .collect()
}

/// Goal Position writes per servo id, in order, from the emulator's log.
pub fn goal_writes(emu: &Emulator) -> BTreeMap<u8, Vec<i32>> {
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

/// MORF lying away from `pose` (spec order): every CF 0.5 rad higher, every FT 0.45 rad
/// more folded (all inside the joint ranges), so that a start-up ramp has 0.5 rad to go.
pub fn lying(pose: &[f64]) -> Vec<(u8, f64)> {
    morf_ids()
        .into_iter()
        .zip(pose)
        .map(|(id, &q)| match id % 10 {
            2 => (id, q + 0.5),
            3 => (id, q - 0.45),
            _ => (id, q),
        })
        .collect()
}

/// The test hardware.yaml in a temporary directory, the emulated bus, hardware_bridge on
/// it in this process (with `extra` ROS arguments) and a controller's peer on its domain.
pub struct Rig {
    _dir: tempfile::TempDir,
    pub emu: Emulator,
    pub running: RunningBridge,
    pub peer: BridgePeer,
}

/// A [`Rig`] on a private domain from `domain_base`.
pub async fn rig(domain_base: u16, extra: &[&str]) -> Rig {
    let dir = tempfile::tempdir().expect("tempdir");
    let yaml = test_hardware_yaml(dir.path());
    let emu = emulator();
    let domain = private_domain_id(domain_base);
    let running = start(domain, &emu, &yaml, extra);
    let peer = BridgePeer::new("tester", domain).await;
    Rig {
        _dir: dir,
        emu,
        running,
        peer,
    }
}

/// The body of a test that a parent runs as a child process: `hardware_bridge::run` with
/// the ROS arguments (JSON) in the environment variable `var`, as the executable runs it;
/// exits 0 on a clean stop, 1 on an error, 3 after 120 s (never outliving a parent that
/// died). Returns at once when `var` is not set (the test run on its own).
pub fn child_process(var: &str) {
    let Ok(json) = std::env::var(var) else {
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
    match rt.block_on(hardware_bridge::run(
        hardware_bridge::builder().args(RosArgs::parse(args).expect("ROS args")),
    )) {
        Ok(()) => std::process::exit(0),
        Err(e) => {
            eprintln!("child: {e:#}");
            std::process::exit(1);
        }
    }
}

/// This test binary re-run with only the ignored test `child_test` selected (which calls
/// [`child_process`] with `var`), `ros_args` handed over in `var`, on `domain`.
pub fn spawn_child(
    child_test: &str,
    var: &str,
    ros_args: &[String],
    domain: u16,
    stderr: Stdio,
) -> Child {
    Command::new(std::env::current_exe().expect("test binary"))
        .args([
            "--ignored",
            "--exact",
            child_test,
            "--nocapture",
            "--test-threads=1",
        ])
        .env(var, serde_json::to_string(ros_args).expect("json"))
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .expect("spawn the child")
}
